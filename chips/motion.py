"""Tool motion: what the auger does in the world, for every scene that moves it.

`ToolMotion` is the stage's input (the pipeline builds it from the impact and rotary stages, or
the config's `chips.tool` gives it): rotation at `speed_rpm` and the axial motion z_tool(t),
either the sinusoid A sin(2 pi f t) or a sampled history (t_s, z_m), linearly interpolated.

`WorldMotion` is that motion as the scene applies it: Omega about +z with the sense that lifts
chips for the flight's handedness (`chips.auger.AugerGeometry.lifting_sense`; a positive
`speed_rpm` is the drilling sense), and a sampled history shorter than the run repeated with its
own period after its linear drift is removed (a drifting history repeated as is would jump back
by the whole drift at every wrap; the repetition is continuous in z, not in dz/dt).
`RestMotion` is the tool at rest at its t = 0 pose (packing).

All three have the interface the moving auger wall reads (`chips.tool.AugerWall`):
`omega_rad_s`, `phi(t)`, `z(t)`, `dz_dt(t)`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ToolMotion:
    """Tool kinematics: rotation at speed_rpm and axial motion z_tool(t), either the sinusoid
    amplitude sin(2 pi f t) or the sampled history (t_s, z_m), linearly interpolated."""

    amplitude_m: float
    frequency_hz: float
    speed_rpm: float
    t_s: np.ndarray | None = None
    z_m: np.ndarray | None = None

    def __post_init__(self):
        if (self.t_s is None) != (self.z_m is None):
            raise ValueError("t_s / z_m: give both or neither")
        if self.t_s is not None:
            t = np.asarray(self.t_s, float)
            if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
                raise ValueError("t_s: allowed: strictly increasing, >= 2 samples")
            if np.shape(self.z_m) != t.shape:
                raise ValueError(f"z_m shape = {np.shape(self.z_m)}: allowed: {t.shape}")

    @property
    def omega_rad_s(self) -> float:
        return self.speed_rpm * 2.0 * np.pi / 60.0

    def z(self, t: float) -> float:
        if self.t_s is not None:
            return float(np.interp(t, self.t_s, self.z_m))
        return self.amplitude_m * np.sin(2.0 * np.pi * self.frequency_hz * t)

    def dz_dt(self, t: float) -> float:
        if self.t_s is not None:
            ts = np.asarray(self.t_s)
            k = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, ts.size - 2))
            return float((self.z_m[k + 1] - self.z_m[k]) / (ts[k + 1] - ts[k]))
        w = 2.0 * np.pi * self.frequency_hz
        return self.amplitude_m * w * np.cos(w * t)

    def phi(self, t: float) -> float:
        return self.omega_rad_s * t

    @property
    def is_static(self) -> bool:
        """The tool neither turns nor moves axially (0 r/min and a zero-amplitude or
        zero-frequency sinusoid, no sampled history): every wall of the scene is at rest."""
        return (self.t_s is None and self.speed_rpm == 0.0
                and (self.amplitude_m == 0.0 or self.frequency_hz == 0.0))


class WorldMotion:
    """The tool motion in the world (module docstring): Omega = sense x the motion's speed
    about +z; a sampled history shorter than the run (or starting after t = 0) is repeated with
    its own period (`periodic`, `period` = (t0, T), `jump_m` = the step in z left at a wrap)."""

    def __init__(self, motion: ToolMotion, sense: int, t_end: float = 0.0):
        self.m = motion
        self.omega_rad_s = sense * motion.omega_rad_s
        self.t_s = motion.t_s
        self.z_m = motion.z_m
        self.amplitude_m = motion.amplitude_m
        self.period = None
        self.jump_m = 0.0
        if motion.t_s is not None:
            ts = np.asarray(motion.t_s, float)
            zs = np.asarray(motion.z_m, float)
            t0, t1 = float(ts[0]), float(ts[-1])
            if t1 < t_end or t0 > 0.0:
                b = (zs[-1] - zs[0]) / (t1 - t0)
                zs = zs - b * (ts - ts.mean())
                self.m = type(motion)(motion.amplitude_m, motion.frequency_hz,
                                      motion.speed_rpm, t_s=ts, z_m=zs)
                self.z_m = zs
                self.period = (t0, t1 - t0)
                self.jump_m = float(abs(zs[-1] - zs[0]))

    @property
    def periodic(self) -> bool:
        return self.period is not None

    def _wrap(self, t):
        if self.period is None:
            return t
        t0, T = self.period
        return t0 + (t - t0) % T

    def phi(self, t):
        return self.omega_rad_s * t

    def z(self, t):
        return self.m.z(self._wrap(t))

    def dz_dt(self, t):
        return self.m.dz_dt(self._wrap(t))


class RestMotion:
    """The tool at rest at its t = 0 pose z0 (packing)."""

    def __init__(self, z0: float):
        self.omega_rad_s = 0.0
        self.t_s = None
        self.z_m = None
        self.amplitude_m = 0.0
        self.z0 = z0

    def phi(self, t):
        return 0.0

    def z(self, t):
        return self.z0

    def dz_dt(self, t):
        return 0.0


def z_tool_min(motion: ToolMotion, t_end: float = 0.0) -> float:
    """Lowest tool position over the run: -|A| for the sinusoid, the minimum of the (drift
    removed, when repeated) history."""
    if motion.t_s is not None:
        return float(np.min(WorldMotion(motion, 1, t_end).z_m))
    return -abs(float(motion.amplitude_m))


def tool_speed(motion: ToolMotion) -> float:
    """Peak axial tool speed: A 2 pi f for the sinusoid, max |dz/dt| of a sampled history."""
    if motion.t_s is None:
        return abs(motion.amplitude_m) * 2 * np.pi * motion.frequency_hz
    return float(np.max(np.abs(np.diff(motion.z_m) / np.diff(motion.t_s))))
