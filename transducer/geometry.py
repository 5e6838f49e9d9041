"""Stack geometry: the config layers expanded into axial segments (shared by tm1d and fe2d).

z is in metres from the rear face (z = 0) toward the rock (+z). Piezo layers with ``rings``
are expanded into single rings with alternating poling (first ring: the layer's ``poling``).
A step horn becomes two uniform segments (inlet diameter up to ``step_position * length``,
outlet diameter after); cone and exponential horns stay one segment each with their profile.

Electrodes: the faces between consecutive rings (counted over the whole stack) alternate
ground / hot, starting with **ground at the rear face of the first ring**; all metal is ground.
So ring j (0-based over the stack) has its hot electrode at the front for even j and at the
rear for odd j; with alternating poling every ring sees the field along the same direction
relative to its polarisation and all rings add (electrically in parallel).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Segment:
    """An axially uniform or smoothly tapered piece of the stack (SI, m)."""

    kind: str          # "metal" | "piezo"
    material: str
    z0: float
    z1: float
    r_inner: float
    r_outer0: float    # outer radius at z0
    r_outer1: float    # outer radius at z1
    profile: str = "uniform"   # "uniform" | "cone" | "exponential"
    poling: int = 0            # +1 / -1 for piezo rings, 0 for metal

    @property
    def length(self) -> float:
        return self.z1 - self.z0

    def r_outer(self, z) -> np.ndarray:
        """Outer radius at axial position(s) z (m): linear for a cone, r0 (r1/r0)^s for an
        exponential horn (s = (z - z0) / length)."""
        s = (np.asarray(z, dtype=float) - self.z0) / self.length
        if self.profile == "cone":
            return self.r_outer0 + (self.r_outer1 - self.r_outer0) * s
        if self.profile == "exponential":
            return self.r_outer0 * (self.r_outer1 / self.r_outer0) ** s
        return np.full_like(s, self.r_outer0)

    def area(self, z) -> np.ndarray:
        """Cross-section area pi (r_o(z)^2 - r_i^2) in m^2."""
        return np.pi * (self.r_outer(z) ** 2 - self.r_inner ** 2)


def expand_layers(params) -> tuple[Segment, ...]:
    """Segments of ``params.layers`` (a :class:`transducer.Params`), rear to front."""
    segs: list[Segment] = []
    z = 0.0
    for lay in params.layers:
        ri = 0.5 * lay.inner_diameter
        if lay.kind == "piezo":
            for j in range(lay.rings):
                pol = lay.poling if j % 2 == 0 else -lay.poling
                segs.append(Segment("piezo", lay.material, z, z + lay.length, ri,
                                    0.5 * lay.outer_diameter, 0.5 * lay.outer_diameter,
                                    "uniform", pol))
                z += lay.length
        elif lay.kind == "metal":
            r = 0.5 * lay.outer_diameter
            segs.append(Segment("metal", lay.material, z, z + lay.length, ri, r, r))
            z += lay.length
        else:  # horn
            r_in, r_out = 0.5 * lay.inlet, 0.5 * lay.outlet_diameter
            if lay.profile == "step":
                zs = z + lay.step_position * lay.length
                segs.append(Segment("metal", lay.material, z, zs, ri, r_in, r_in))
                segs.append(Segment("metal", lay.material, zs, z + lay.length, ri, r_out, r_out))
            else:
                segs.append(Segment("metal", lay.material, z, z + lay.length, ri, r_in, r_out,
                                    lay.profile))
            z += lay.length
    return tuple(segs)


def electrode_signs(segments) -> np.ndarray:
    """sigma_j = V_rear - V_front of ring j per volt of drive (-1 even j, +1 odd j)."""
    n = sum(1 for s in segments if s.kind == "piezo")
    return np.array([-1.0 if j % 2 == 0 else 1.0 for j in range(n)])


def total_length(segments) -> float:
    return segments[-1].z1 - segments[0].z0


def layer_sections(params) -> tuple[tuple[str, float, float], ...]:
    """(label, z0, z1) of every config layer, rear to front, for figures: metal before the first
    piezo layer is the back mass, metal after it the front mass, piezo layers the ceramics."""
    out = []
    z = 0.0
    seen_piezo = False
    for lay in params.layers:
        if lay.kind == "piezo":
            seen_piezo = True
            label = f"ceramics ({lay.rings} ring{'s' if lay.rings > 1 else ''})"
        elif lay.kind == "horn":
            label = "horn"
        else:
            label = "front mass" if seen_piezo else "back mass"
        out.append((label, z, z + lay.total_length))
        z += lay.total_length
    return tuple(out)


def electrode_planes(segments) -> np.ndarray:
    """Axial positions (m) of the electrode faces: both faces of every ring (shared faces once)."""
    zs = sorted({round(v, 15) for s in segments if s.kind == "piezo" for v in (s.z0, s.z1)})
    return np.array(zs, dtype=float)


def figure_sections(params) -> dict:
    """Result keyword arguments that shade a mode-shape figure: ``section_labels``,
    ``section_z_m`` (n, 2) from :func:`layer_sections` and the ``electrode_z_m`` faces."""
    sec = layer_sections(params)
    return dict(section_labels=tuple(s[0] for s in sec),
                section_z_m=np.array([[s[1], s[2]] for s in sec]),
                electrode_z_m=electrode_planes(expand_layers(params)))
