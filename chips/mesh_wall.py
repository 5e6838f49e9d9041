"""The auger as a triangle mesh wall: the option `chips.transport.auger_surface = "mesh"` runs the
transport scene on the mesh the LIGGGHTS export writes as its STL instead of the analytic
helicoid, so that "analytic vs mesh" can be told apart from "rpud vs LIGGGHTS" (issue 15).

- `AugerMesh`: triangles in the tool frame (= the world frame at t = 0) with the contact
  component of each (shaft 0, flight 1, tip 2: `chips.kernels.auger_walls.component_of` of the
  analytic surface it approximates), the measured largest distance from the analytic surface
  and the bound it was refined to.
- `peer_auger_mesh`: the mesh of the peer export (`chips.peer.mesh.peer_mesh`: the coarsest
  mesh of its ladder within `fraction` of the smallest chip radius of the analytic auger, the
  same triangles `rpud export liggghts` writes), built once per geometry in a process.
- `stl_auger_mesh`: any ASCII STL in the tool frame (the exported auger.stl, or a hand-made
  mesh); its vertices are merged and each triangle is given the surface (and component) of the
  analytic patch nearest to its centroid, its distance from the analytic auger measured as the
  peer export measures its own (chips.peer.mesh.deviation: 15 points of every triangle against
  its patch).
- `MeshAugerWall`: the engine hook (`chips.engine.Tool`, same interface, history layout,
  candidates and load measurement as `chips.tool.AugerWall`); its contacts are
  `chips.kernels.mesh_walls` (one contact per sphere and component, history per component, so
  it survives a chip sliding from one triangle to the next; triangles binned in a grid).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .kernels import auger as KA
from .kernels import mesh_walls as km
from .kernels.auger_walls import N_COMP
from .kernels.contact import N_HIST
from .tool import AugerWall

#: chips.kernels.auger surface id -> contact component (auger_walls.component_of)
COMPONENT_OF_SURFACE = {KA.SURF_SHAFT: 0, KA.SURF_UPPER: 1, KA.SURF_LOWER: 1, KA.SURF_RIM: 1,
                        KA.SURF_CAP: 1, KA.SURF_TIP: 2}
#: analytic patches (chips.kernels.auger FEATURE_*) -> surface id, for an STL's triangles
_FEATURE_SURFACE = ((KA.FEATURE_SHAFT, KA.SURF_SHAFT), (KA.FEATURE_UPPER, KA.SURF_UPPER),
                    (KA.FEATURE_LOWER, KA.SURF_LOWER), (KA.FEATURE_RIM, KA.SURF_RIM),
                    (KA.FEATURE_CAPS, KA.SURF_CAP), (KA.FEATURE_TIP, KA.SURF_TIP))
#: grid cell / the largest sphere radius (measured: docs/performance.md, mesh wall)
CELL_PER_REACH = 0.5


@dataclass(frozen=True, eq=False)
class AugerMesh:
    points: np.ndarray      # (N, 3) tool frame (m)
    triangles: np.ndarray   # (M, 3) vertex indices
    component: np.ndarray   # (M,) contact component 0..N_COMP - 1
    deviation: float        # largest measured distance from the analytic auger (m)
    bound: float            # the bound the mesh was refined to (m; 0: not refined)
    source: str             # where it came from (for the summary)

    def __post_init__(self):
        c = np.asarray(self.component)
        if c.shape != (len(self.triangles),) or c.min(initial=0) < 0 or \
                c.max(initial=0) >= N_COMP:
            raise ValueError(f"mesh component: one per triangle, allowed: 0..{N_COMP - 1}")

    @property
    def n_triangles(self) -> int:
        return int(len(self.triangles))


def components(surface_id) -> np.ndarray:
    """Contact component of each triangle from its chips.kernels.auger surface id."""
    return np.array([COMPONENT_OF_SURFACE[int(s)] for s in surface_id], dtype=np.int64)


def shaft_above(geom, z_top: float, d_max: float, z_tool_min: float) -> float:
    """Mesh shaft length above the flute top: it reaches a largest chip's diameter d_max above
    the borehole wall's top z_top at the tool's lowest position z_tool_min (the analytic shaft
    is half-infinite; chips.peer.mesh.shaft_above's rule)."""
    top = geom.z_bottom + geom.flute_length
    return max(d_max, z_top + d_max - z_tool_min - top)


@functools.lru_cache(maxsize=8)
def _peer_mesh(geom, r_min: float, above: float, fraction: float):
    from .peer.mesh import peer_mesh
    return peer_mesh(geom, r_min, above, fraction)


def peer_auger_mesh(geom, r_min: float, above: float, fraction: float = 0.05) -> AugerMesh:
    """The peer export's mesh (module docstring), cached per (geometry, r_min, shaft, fraction)."""
    pm = _peer_mesh(geom, float(r_min), float(above), float(fraction))
    return AugerMesh(pm.points, pm.triangles, components(pm.surface_id), float(pm.deviation),
                     float(pm.bound), f"chips.peer.mesh (n_theta {pm.n_theta}, n_r {pm.n_r})")


def nearest_surface(points, geom) -> np.ndarray:
    """chips.kernels.auger surface id of the analytic patch nearest each tool-frame point, and
    the distance to it ((k,), (k,))."""
    from .auger import pack_auger
    g = pack_auger(geom)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    d = np.array([[KA.closest_on_feature(a, b, c, g, f)[0] for f, _ in _FEATURE_SURFACE]
                  for a, b, c in p])
    k = np.argmin(d, axis=1)
    return np.array([_FEATURE_SURFACE[j][1] for j in k]), d[np.arange(len(k)), k]


def stl_auger_mesh(path, geom) -> AugerMesh:
    """An ASCII STL in the tool frame as an AugerMesh (module docstring)."""
    from .peer.mesh import deviation, merge_vertices, read_stl
    v, _ = read_stl(path)
    if v.size == 0:
        raise ValueError(f"chips.transport.mesh_file = {str(path)!r}: no facets; allowed: an "
                         "ASCII STL of the auger")
    pts, tris = merge_vertices(v.reshape(-1, 3), np.arange(v.shape[0] * 3).reshape(-1, 3),
                               1e-9 * geom.outer_diameter)
    sid, _ = nearest_surface(pts[tris].mean(axis=1), geom)
    return AugerMesh(pts, tris, components(sid), float(deviation(pts, tris, sid, geom)), 0.0,
                     f"STL {path} ({len(tris)} triangles)")


class MeshAugerWall(AugerWall):
    """The moving auger as the triangle mesh `mesh` (module docstring)."""

    #: > 0: reset a contact's history when its nearest triangle turns by more than this angle
    #: (deg; LIGGGHTS' mesh-history rule, a diagnostic: chips.transport.mesh_history_reset_deg,
    #: kernels.mesh_walls.mesh_forces); set before the first rebuild
    reset_deg = 0.0

    @property
    def hist_cols(self) -> int:
        return N_HIST + 1 if self.reset_deg > 0.0 else N_HIST

    @property
    def reset_cos(self) -> float:
        return math.cos(math.radians(self.reset_deg)) if self.reset_deg > 0.0 else -2.0

    def __init__(self, geom, motion, material: int, *, mesh: AugerMesh):
        super().__init__(geom, motion, material)
        self.mesh = mesh
        self.tri = km.pack_triangles(mesh.points, mesh.triangles)
        self.comp = np.ascontiguousarray(mesh.component, dtype=np.int64)
        p = np.asarray(mesh.points, dtype=np.float64)
        # candidates: the mesh's own reach (it lies within its deviation of the analytic one)
        self.ro = max(self.ro, float(np.hypot(p[:, 0], p[:, 1]).max()))
        self.zlow += float(p[:, 2].min()) - (geom.z_bottom - geom.tip_length)
        self.reach = 0.0
        self.grid = None

    def new_scratch(self, n: int) -> np.ndarray:
        return np.zeros((n, N_COMP, km.SCRATCH_COLS))

    def ensure_grid(self, r_max: float):
        """(Re)bin the triangles when a sphere is larger than the grid's reach."""
        if self.grid is None or r_max > self.reach:
            self.reach = float(r_max)
            self.grid = km.bin_triangles(self.tri, self.reach, CELL_PER_REACH * self.reach)

    def rebuild(self, sim, perm):
        super().rebuild(sim, perm)
        self.ensure_grid(float(sim.r.max()))

    def contact_forces(self, sim, f, t):
        if self.grid is None:
            self.ensure_grid(float(sim.r.max()))
        lo, inv_h, dims, cell_start, cell_tris = self.grid
        km.mesh_forces(sim.x, sim.v, sim.w, sim.r, sim.m, sim.mat, self.cand, self.ahist,
                       self.scratch, self.tri, self.comp, lo, inv_h, dims, cell_start,
                       cell_tris, self.phi, self.ztool, self.omega, self.omega_roll, self.zdot,
                       self.material, sim.ptab, sim._rolling_code, sim.dt, self.reset_cos, f, t)

    def overlaps(self, x, r) -> np.ndarray:
        """Deepest overlap of each sphere (x (n, 3) world, r (n,)) with the mesh now."""
        self.ensure_grid(float(np.max(r)))
        out = np.zeros(len(r))
        lo, inv_h, dims, cell_start, cell_tris = self.grid
        km.mesh_overlaps(np.ascontiguousarray(x, dtype=np.float64),
                         np.ascontiguousarray(r, dtype=np.float64), self.tri, self.comp, lo,
                         inv_h, dims, cell_start, cell_tris, self.phi, self.ztool, out)
        return out

    def memory_bytes(self) -> int:
        grid = sum(a.nbytes for a in self.grid if isinstance(a, np.ndarray)) if self.grid else 0
        return super().memory_bytes() + self.tri.nbytes + self.comp.nbytes + grid


def mesh_summary(mesh: AugerMesh, r_min: float) -> dict:
    """Summary keys of a run on the mesh."""
    return {"auger_mesh_triangles": mesh.n_triangles, "auger_mesh_deviation_m": mesh.deviation,
            "auger_mesh_deviation_per_r_min": mesh.deviation / r_min if r_min > 0 else math.nan,
            "auger_mesh_source": mesh.source}
