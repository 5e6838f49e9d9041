"""Analytic auger: its configuration (`AugerGeometry`), the packed form the kernels take
(`pack_auger`) and the surface mesh with its VTU / STL writers (visualisation only).


Geometry (tool frame, z along the tool axis, cylinder coordinates r, theta, z; see
docs/chips_auger.md for the figures and the derivations):

- lead per radian b = p / (2 pi), pitch p = pi D tan(alpha) (alpha: lift angle at the OUTER
  diameter D; DESIGN.md s6, the thread-lead relation of a helix: tan(alpha) = p / (pi D));
- shaft S = {r <= R_s, z >= z_b}, half-infinite upward (the shank continues above the flute);
- flight F = the rectangle [R_s, R_o] x [0, t] of the meridian half-plane swept along the helix
  z = z_b + h b phi, phi from 0 to h Phi, Phi = (L_f - t) / b (h = +1 right-handed: z rises with
  +theta; h = -1 left-handed), so F spans z_b .. z_b + L_f and its axial thickness is t.
  Its exposed faces: the lower helicoid z = z_b + h b phi, the upper helicoid (the same + t),
  the outer rim r = R_o, the end caps (rectangles in the half-planes phi = 0 and phi = h Phi);
  its inner face r = R_s is buried in the shaft;
- tip T = {r <= R_o, z_b - L_tip (1 - r/R_o) <= z <= z_b}: a cone of base radius R_o at z_b with
  its apex L_tip below; L_tip = 0 (the default) is a flat end, the disc r <= R_o at z = z_b.

The kernels on the packed geometry (frames, contacts, signed distance) are in
`chips.kernels.auger`, the closest point on a helicoid face in `chips.kernels.helicoid`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from rpud.fields import param

from .kernels import auger as ka
from .params import Auger

_TWO_PI = 2.0 * math.pi


# =============================================================================================
# configuration
# =============================================================================================
@dataclass(frozen=True)
class AugerGeometry(Auger):
    """Analytic auger (SI units; tool frame): the config section `chips.params.Auger` (its
    fields, bounds and checks, and the pitch) placed with its flute bottom at `z_bottom`. See
    the module docstring for the solid."""

    z_bottom: float = param(0.0, "m", "tool-frame z of the flute bottom (start of the flight, "
                            "top of the tip)", ge=-10.0, le=10.0)

    @classmethod
    def of(cls, auger: Auger, z_bottom: float) -> "AugerGeometry":
        """The auger of the config section `auger` with its flute bottom at `z_bottom`."""
        return cls(**{f.name: getattr(auger, f.name) for f in fields(Auger)},
                   z_bottom=z_bottom)

    @property
    def shaft_radius(self) -> float:
        return 0.5 * self.shaft_diameter

    @property
    def outer_radius(self) -> float:
        return 0.5 * self.outer_diameter

    @property
    def lead_per_radian(self) -> float:
        """b = p / (2 pi) (m/rad)."""
        return self.pitch / _TWO_PI

    @property
    def turns(self) -> float:
        """Number of helix turns of the flight, (L_f - t) / p."""
        return (self.flute_length - self.flight_thickness) / self.pitch

    @property
    def lifting_sense(self) -> int:
        """Sign of Omega (about +z) for which the flight conveys chips upward: -handedness.

        At a fixed world angle the face height of a tool turned by phi is z_b + h b (theta -
        phi), so it moves at dz/dt = -h b Omega: it lifts when h Omega < 0 (a right-handed auger
        turns clockwise seen from above, i.e. from the shank, as a right-hand drill does)."""
        return -self.handedness

    @property
    def max_sphere_radius(self) -> float:
        """Largest sphere radius for which the flight gives at most one contact per sphere:
        smaller than the least radius of curvature of the helicoid, (R_s^2 + b^2) / b, and than
        half the axial gap between turns, (p - t) / 2."""
        b = self.lead_per_radian
        return min((self.shaft_radius ** 2 + b * b) / b, 0.5 * (self.pitch - self.flight_thickness))


def pack_auger(geom: AugerGeometry) -> np.ndarray:
    """The geometry as a float64 array for numba kernels (indices G_*)."""
    g = np.zeros(ka.AUGER_PACK_SIZE)
    b = geom.lead_per_radian
    g[ka.G_RS] = geom.shaft_radius
    g[ka.G_RO] = geom.outer_radius
    g[ka.G_T] = geom.flight_thickness
    g[ka.G_B] = b
    g[ka.G_ZB] = geom.z_bottom
    g[ka.G_LF] = geom.flute_length
    g[ka.G_H] = float(geom.handedness)
    g[ka.G_LTIP] = geom.tip_length
    g[ka.G_PHI] = (geom.flute_length - geom.flight_thickness) / b
    g[ka.G_PITCH] = geom.pitch
    g[ka.G_CPHI] = math.cos(g[ka.G_PHI])
    g[ka.G_SPHI] = math.sin(g[ka.G_PHI])
    return g


# =============================================================================================
# surface mesh for ParaView (visualisation only; the contact kernels never use it)
# =============================================================================================
def _grid_tris(n_a: int, n_b: int, offset: int, flip: bool) -> np.ndarray:
    """Two triangles per cell of an (n_a, n_b) vertex grid numbered i * n_b + j."""
    i, j = np.meshgrid(np.arange(n_a - 1), np.arange(n_b - 1), indexing="ij")
    v00 = (i * n_b + j).ravel() + offset
    v10 = v00 + n_b
    v01 = v00 + 1
    v11 = v10 + 1
    t = np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])
    return t[:, ::-1] if flip else t


def auger_surface_mesh(geom: AugerGeometry, n_theta: int = 96, n_r: int = 8,
                       shaft_above: float | None = None, return_ids: bool = False):
    """Triangle mesh of the auger surface (tool frame): shaft (from z_b to the flute top plus
    `shaft_above`, default one pitch), lower and upper faces, rim, end caps, tip.

    n_theta: vertices per turn of the helix and around the shaft; n_r: radial vertices.
    Triangles are oriented with outward normals. Returns (points (N, 3), triangles (M, 3)) and
    with return_ids also the surface id of every triangle."""
    if n_theta < 8 or n_r < 2:
        raise ValueError(f"n_theta = {n_theta}, n_r = {n_r}: too coarse; allowed: n_theta >= 8, "
                         "n_r >= 2")
    rs, ro, t = geom.shaft_radius, geom.outer_radius, geom.flight_thickness
    b, zb, lt = geom.lead_per_radian, geom.z_bottom, geom.tip_length
    Phi = (geom.flute_length - t) / b
    zt = zb + geom.flute_length + (geom.pitch if shaft_above is None else shaft_above)
    pts: list[np.ndarray] = []
    tris: list[np.ndarray] = []
    ids: list[np.ndarray] = []
    count = 0

    def add(p, tr, sid):
        nonlocal count
        pts.append(p)
        tris.append(tr + count)
        ids.append(np.full(len(tr), sid))
        count += len(p)

    def grid(x, y, z):
        return np.stack([x.ravel(), y.ravel(), z.ravel()], 1)

    n_phi = max(int(math.ceil(n_theta * Phi / _TWO_PI)), 2) + 1
    phi = np.linspace(0.0, Phi, n_phi)
    rho = np.linspace(rs, ro, n_r)
    R, P = np.meshgrid(rho, phi, indexing="ij")
    # lower (outward -z-ish) and upper faces; (rho, phi) order gives normal +e_z for the grid
    add(grid(R * np.cos(P), R * np.sin(P), zb + b * P), _grid_tris(n_r, n_phi, 0, True),
        ka.SURF_LOWER)
    add(grid(R * np.cos(P), R * np.sin(P), zb + t + b * P), _grid_tris(n_r, n_phi, 0, False),
        ka.SURF_UPPER)
    # rim band: (phi, level)
    Pq, Lq = np.meshgrid(phi, np.array([0.0, t]), indexing="ij")
    add(grid(ro * np.cos(Pq), ro * np.sin(Pq), zb + b * Pq + Lq), _grid_tris(n_phi, 2, 0, True),
        ka.SURF_RIM)
    # caps
    for phc, flip in ((0.0, False), (Phi, True)):
        Rq, Zq = np.meshgrid(rho, np.array([0.0, t]), indexing="ij")
        add(grid(Rq * np.cos(phc), Rq * np.sin(phc), zb + b * phc + Zq),
            _grid_tris(n_r, 2, 0, flip), ka.SURF_CAP)
    # shaft
    th = np.linspace(0.0, _TWO_PI, n_theta + 1)
    n_z = max(int(math.ceil((zt - zb) / (_TWO_PI * rs / n_theta))), 2)
    zz = np.linspace(zb, zt, n_z)
    Tq, Zq = np.meshgrid(th, zz, indexing="ij")
    add(grid(rs * np.cos(Tq), rs * np.sin(Tq), Zq), _grid_tris(n_theta + 1, n_z, 0, False),
        ka.SURF_SHAFT)
    # tip: top (annulus rs..ro, hidden under the shaft inside rs) and cone side / bottom disc
    Rq, Tq = np.meshgrid(rho, th, indexing="ij")
    add(grid(Rq * np.cos(Tq), Rq * np.sin(Tq), np.full_like(Rq, zb)),
        _grid_tris(n_r, n_theta + 1, 0, False), ka.SURF_TIP)
    s = np.linspace(0.0, 1.0, n_r)
    S, Tq = np.meshgrid(s, th, indexing="ij")
    add(grid(ro * S * np.cos(Tq), ro * S * np.sin(Tq), zb - lt * (1.0 - S)),
        _grid_tris(n_r, n_theta + 1, 0, True), ka.SURF_TIP)
    points = np.concatenate(pts)
    triangles = np.concatenate(tris).astype(np.int64)
    sid = np.concatenate(ids)
    # drop the degenerate triangles at the axis (cone apex, disc centre)
    a, b_, c = (points[triangles[:, i]] for i in range(3))
    keep = np.linalg.norm(np.cross(b_ - a, c - a), axis=1) > 1e-12 * geom.outer_radius ** 2
    triangles, sid = triangles[keep], sid[keep]
    if geom.handedness < 0:
        points[:, 1] *= -1.0
        triangles = triangles[:, ::-1].copy()
    if return_ids:
        return points, triangles, sid
    return points, triangles


def write_auger_vtu(geom: AugerGeometry, path, **mesh_kw) -> None:
    """Write the auger surface as a VTU (ParaView) with a cell field `surface_id`."""
    import meshio

    points, triangles, sid = auger_surface_mesh(geom, return_ids=True, **mesh_kw)
    meshio.write(str(path), meshio.Mesh(points, [("triangle", triangles)],
                                        cell_data={"surface_id": [sid.astype(np.int32)]}))


def write_auger_stl(geom: AugerGeometry, path, **mesh_kw) -> None:
    """Write the auger surface as a binary STL."""
    import meshio

    points, triangles = auger_surface_mesh(geom, **mesh_kw)
    meshio.write(str(path), meshio.Mesh(points, [("triangle", triangles)]),
                 file_format="stl", binary=True)
