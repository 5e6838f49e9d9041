"""`PeerScene`: the transport scene as plain numbers, the one input of the peer-engine export.

Everything an external DEM engine needs to rerun rpud's transport scene (DESIGN.md s6,
chips/scenes/transport.py) from the same initial state, in SI units and the WORLD frame:

- the packed charge: chip centres x (n, 3), radii, densities (spheres only);
- three materials, in rpud's pair-table order (chips/scenes/transport.py: 0 chip, 1 auger
  steel, 2 borehole rock), each as shear modulus G, Poisson ratio nu, density; the Young's
  modulus an engine wants is E = 2 G (1 + nu) (isotropic elasticity; `PeerMaterial.youngs`);
- the pair values (restitution, friction, rolling friction) of chip-chip, chip-steel and
  chip-rock (the walls never meet each other);
- the contact law names (Hertz, tangential history, rolling model), gravity (-z), dt, skin;
- the borehole: wall rho = r_hole (rock), hole bottom z = 0 (rock);
- the auger (`chips.auger.AugerGeometry`, its flute bottom z_b in the world frame at t = 0) and
  its motion: rotation about +z at `omega_rad_s` (signed: > 0 counter-clockwise seen from +z;
  rpud's lifting sense is already applied) and the axial motion z_tool(t): the sinusoid
  A sin(2 pi f t), or the sampled impact-stage history (`axial_t`, `axial_z`: z_tool linearly
  interpolated between samples, as chips.motion.ToolMotion; with `axial_period` = (t0, T) it
  repeats with period T from t0, as chips.motion.WorldMotion repeats a history shorter than the
  run after removing its drift - the samples here are the drift-removed ones); the auger above
  is at its t = 0 pose, z_bottom including z_tool(0);
- the run: t_end, the K_re sample interval, the exit height (chips above it have left the
  flute), the discharge height z_d of K_re, the top of the borehole wall, the tracked chips.

`chips.peer.bridge.scene_from_params` builds one from a `chips.Params` with rpud's own code.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class PeerMaterial:
    """An elastic solid: shear modulus G (Pa), Poisson ratio nu, density (kg/m^3)."""

    shear_modulus: float
    poisson_ratio: float
    density: float

    @property
    def youngs_modulus(self) -> float:
        """E = 2 G (1 + nu) (isotropic linear elasticity)."""
        return 2.0 * self.shear_modulus * (1.0 + self.poisson_ratio)


@dataclass(frozen=True)
class PeerPair:
    """The contact values of one material pair."""

    restitution: float
    friction: float
    rolling_friction: float


@dataclass(frozen=True, eq=False)
class PeerScene:
    """The transport scene as plain inputs (module docstring). Arrays are read-only copies."""

    x: np.ndarray
    radius: np.ndarray
    density: np.ndarray
    chip: PeerMaterial
    steel: PeerMaterial
    rock: PeerMaterial
    chip_chip: PeerPair
    chip_steel: PeerPair
    chip_rock: PeerPair
    gravity: float
    dt: float
    skin: float
    r_hole: float
    auger: object            # chips.auger.AugerGeometry (world frame at t = 0)
    omega_rad_s: float
    amplitude_m: float
    frequency_hz: float
    t_end: float
    sample_dt: float
    z_exit: float
    z_d: float
    z_top: float
    tracked: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    axial_t: np.ndarray | None = None
    axial_z: np.ndarray | None = None
    axial_period: tuple | None = None
    rolling: str = "epsd2"
    normal: str = "hertz"
    tangential: str = "history"
    seed: int = 0
    notes: tuple = ()

    def __post_init__(self):
        x = np.array(self.x, dtype=np.float64).reshape(-1, 3)
        r = np.array(self.radius, dtype=np.float64).reshape(-1)
        rho = np.array(self.density, dtype=np.float64).reshape(-1)
        tr = np.array(self.tracked, dtype=np.int64).reshape(-1)
        if x.shape[0] == 0 or r.shape != (x.shape[0],) or rho.shape != r.shape:
            raise ValueError(f"x, radius, density: shapes {x.shape}, {r.shape}, {rho.shape}; "
                             "allowed: (n, 3), (n,), (n,) with n >= 1")
        if not (np.all(np.isfinite(x)) and np.all(r > 0) and np.all(rho > 0)):
            raise ValueError("x, radius, density: allowed: finite positions, radii > 0, "
                             "densities > 0")
        if tr.size and (tr.min() < 0 or tr.max() >= r.size):
            raise ValueError(f"tracked: allowed: chip indices in [0, {r.size - 1}]")
        for key in ("gravity", "dt", "skin", "r_hole", "t_end", "sample_dt", "z_exit", "z_d",
                    "z_top", "omega_rad_s", "amplitude_m", "frequency_hz"):
            if not math.isfinite(getattr(self, key)):
                raise ValueError(f"{key} = {getattr(self, key)}: allowed: finite")
        for key in ("dt", "t_end", "sample_dt", "r_hole"):
            if not getattr(self, key) > 0:
                raise ValueError(f"{key} = {getattr(self, key)}: allowed: > 0")
        if (self.axial_t is None) != (self.axial_z is None):
            raise ValueError("axial_t / axial_z: give both or neither")
        if self.axial_t is not None:
            at = np.array(self.axial_t, dtype=np.float64).reshape(-1)
            az = np.array(self.axial_z, dtype=np.float64).reshape(-1)
            if at.size < 2 or az.shape != at.shape or np.any(np.diff(at) <= 0) or not (
                    np.all(np.isfinite(at)) and np.all(np.isfinite(az))):
                raise ValueError(f"axial_t / axial_z: shapes {at.shape} / {az.shape}; allowed: "
                                 "finite, strictly increasing times, >= 2 samples, one z each")
            if self.axial_period is not None:
                t0, T = (float(v) for v in self.axial_period)
                if not (math.isfinite(t0) and T > 0):
                    raise ValueError(f"axial_period = {self.axial_period}: allowed: (t0, T) "
                                     "with T > 0")
                object.__setattr__(self, "axial_period", (t0, T))
            for a in (at, az):
                a.setflags(write=False)
            object.__setattr__(self, "axial_t", at)
            object.__setattr__(self, "axial_z", az)
        for a in (x, r, rho, tr):
            a.setflags(write=False)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "radius", r)
        object.__setattr__(self, "density", rho)
        object.__setattr__(self, "tracked", tr)
        object.__setattr__(self, "notes", tuple(str(n) for n in self.notes))

    @property
    def n(self) -> int:
        return int(self.radius.size)

    @property
    def mass(self) -> np.ndarray:
        """Chip masses rho 4/3 pi r^3 (kg)."""
        return self.density * 4.0 / 3.0 * math.pi * self.radius ** 3

    @property
    def materials(self) -> tuple:
        """(chip, steel, rock): rpud's pair-table order (engine material types 1, 2, 3)."""
        return (self.chip, self.steel, self.rock)

    @property
    def sample_interval(self) -> int:
        """Steps between K_re samples, as rpud counts them: max(1, round(sample_dt / dt))."""
        return max(1, int(round(self.sample_dt / self.dt)))

    @property
    def n_steps(self) -> int:
        """Steps of the run, as rpud counts them: ceil(t_end / dt)."""
        return int(math.ceil(self.t_end / self.dt))

    @property
    def has_history(self) -> bool:
        """True when the axial motion is the sampled history, not the sinusoid."""
        return self.axial_t is not None

    def axial_offset(self, t) -> np.ndarray:
        """z_tool(t) (m): the sinusoid A sin(2 pi f t), or the sampled history linearly
        interpolated (np.interp, its end values held outside it), its time wrapped into
        [t0, t0 + T) when it repeats (module docstring)."""
        t = np.asarray(t, dtype=np.float64)
        if not self.has_history:
            return self.amplitude_m * np.sin(2.0 * math.pi * self.frequency_hz * t)
        if self.axial_period is not None:
            t0, T = self.axial_period
            t = t0 + np.mod(t - t0, T)
        return np.interp(t, self.axial_t, self.axial_z)

    @property
    def axial_max(self) -> float:
        """Highest axial offset of the tool over the run relative to its t = 0 pose: |A| for
        the sinusoid, max z - z(0) of the sampled history."""
        if self.has_history:
            return float(self.axial_z.max() - self.axial_offset(0.0))
        return abs(self.amplitude_m)

    @property
    def axial_min(self) -> float:
        """Lowest axial offset of the tool over the run, relative to its t = 0 pose: -|A| for
        the sinusoid (0 without vibration), min z - z(0) of the sampled history."""
        if self.has_history:
            return float(self.axial_z.min() - self.axial_offset(0.0))
        return -abs(self.amplitude_m) if self.frequency_hz > 0 else 0.0
