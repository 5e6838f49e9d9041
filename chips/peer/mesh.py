"""The auger as a triangle mesh for a peer engine, with its measured distance from the analytic
auger (chips.auger), and ASCII STL in and out.

The mesh is chips.auger.auger_surface_mesh (the visualisation mesh of the analytic solid: shaft,
both helicoid faces, outer rim, end caps, tip) with three changes; the first two are needed by
an engine that takes every triangle as a two-sided contact surface, the third by its speed:
- a flat end (tip_length = 0) is ONE disc: auger_surface_mesh draws the tip's top annulus and
  its bottom disc, which then coincide (two contacts for one touch); the upward annulus is
  dropped;
- coincident vertices of neighbouring patches are merged (one node per point), so that the
  engine sees the patches as neighbours;
- the shaft is redrawn with the same angular sampling but long cells along the axis (a
  cylinder's facets are exact along z, so this costs no accuracy): auger_surface_mesh draws it
  in square cells, ~80 % of all triangles, and LIGGGHTS moves every triangle of a moving mesh
  at every step (the run time of the 100-chip scene was 99 % mesh motion).

It is NOT watertight, and need not be: the flight's inner edge ends on the shaft surface
(the buried face r = R_s is not drawn), the shaft is open at its top (the shank continues above
the borehole) and its part inside the flight is kept (buried, a chip cannot reach it without
overlapping the flight by more than its radius). `boundary_edges` lists the open edges; the
tests check that every one of them lies on the shaft cylinder or at the shaft's top.

Resolution (`peer_mesh`): n_theta vertices per turn (and around the shaft), n_r radial ones,
refined until the largest distance of the mesh from the analytic surface is within
`fraction` of the smallest chip radius. The distance is measured, not estimated: at 15
barycentric points of every triangle (the vertices, edge thirds and interior points of the
order-4 grid; a chord's sag is largest mid-edge or mid-diagonal, both on the grid) against the
triangle's own analytic patch (chips.auger.closest_on_feature, the patch with its edges).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import bridge

#: refinement ladder of (n_theta, n_r)
LADDER = ((24, 3), (32, 4), (40, 4), (48, 5), (64, 6), (80, 7), (96, 8), (128, 10), (192, 14),
          (256, 18))
#: the redrawn shaft's cell length along z / its cell width along the circumference
SHAFT_ASPECT = 8.0


@dataclass(frozen=True, eq=False)
class PeerMesh:
    points: np.ndarray        # (N, 3) tool frame = world frame at t = 0 (m)
    triangles: np.ndarray     # (M, 3) vertex indices, outward normals
    surface_id: np.ndarray    # (M,) chips.auger.SURF_*
    n_theta: int
    n_r: int
    deviation: float          # largest measured distance from the analytic surface (m)
    bound: float              # the bound it was refined to (m)
    max_dihedral_deg: float   # largest angle between edge neighbours of one smooth patch


def _barycentric(order: int = 4) -> np.ndarray:
    w = [(i / order, j / order, (order - i - j) / order)
         for i in range(order + 1) for j in range(order + 1 - i)]
    return np.array(w)


def deviation(points, triangles, surface_id, geom, order: int = 4) -> float:
    """Largest distance (m) of the mesh from the analytic auger (module docstring)."""
    feat = bridge.surface_features()
    w = _barycentric(order)
    worst = 0.0
    for sid in np.unique(surface_id):
        tri = triangles[surface_id == sid]
        p = np.einsum("kv,mvc->mkc", w, points[tri]).reshape(-1, 3)
        worst = max(worst, float(bridge.patch_distance(p, feat[int(sid)], geom).max()))
    return worst


def normals(points, triangles) -> np.ndarray:
    a, b, c = (points[triangles[:, i]] for i in range(3))
    n = np.cross(b - a, c - a)
    return n / np.linalg.norm(n, axis=1)[:, None]


def merge_vertices(points, triangles, tol: float):
    """Points closer than ~tol (on a grid of cell tol) become one node."""
    key = np.round(points / tol).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return points[first], inv.reshape(-1)[triangles]


def shaft_patch(geom, n_theta: int, z_top: float):
    """The shaft r = R_s from z_b to z_top: n_theta cells around (auger_surface_mesh's angular
    sampling), cells SHAFT_ASPECT times longer along z than wide; outward normals."""
    rs, zb = geom.shaft_radius, geom.z_bottom
    n_z = max(2, int(math.ceil((z_top - zb) / (SHAFT_ASPECT * 2.0 * math.pi * rs / n_theta)))
              + 1)
    th = np.linspace(0.0, 2.0 * math.pi, n_theta + 1)
    T, Z = np.meshgrid(th, np.linspace(zb, z_top, n_z), indexing="ij")
    p = np.stack([rs * np.cos(T).ravel(), rs * np.sin(T).ravel(), Z.ravel()], 1)
    i, j = np.meshgrid(np.arange(n_theta), np.arange(n_z - 1), indexing="ij")
    v00 = (i * n_z + j).ravel()
    v10, v01 = v00 + n_z, v00 + 1
    t = np.concatenate([np.stack([v00, v10, v10 + 1], 1), np.stack([v00, v10 + 1, v01], 1)])
    return p, t


def clean(points, triangles, surface_id, geom, n_theta: int):
    """The three changes of the module docstring."""
    shaft_id = bridge.shaft_surface_id()
    keep = surface_id != shaft_id
    if geom.tip_length == 0.0:
        n = normals(points, triangles)
        keep &= ~((surface_id == bridge.tip_surface_id()) & (n[:, 2] > 0.0))
    z_top = float(points[triangles[surface_id == shaft_id]][..., 2].max())
    ps, ts = shaft_patch(geom, n_theta, z_top)
    triangles = np.concatenate([triangles[keep], ts + len(points)])
    surface_id = np.concatenate([surface_id[keep], np.full(len(ts), shaft_id)])
    p, t = merge_vertices(np.concatenate([points, ps]), triangles, 1e-9 * geom.outer_diameter)
    used = np.unique(t)
    remap = np.full(len(p), -1, np.int64)
    remap[used] = np.arange(used.size)
    return p[used], remap[t], surface_id


def edges(triangles):
    """(unique undirected edges (E, 2), how many triangles hold each, edge of every triangle
    side (M, 3))."""
    e = np.sort(np.stack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]],
                         axis=1).reshape(-1, 2), axis=1)
    uniq, inv, cnt = np.unique(e, axis=0, return_inverse=True, return_counts=True)
    return uniq, cnt, inv.reshape(-1, 3)


def boundary_edges(triangles) -> np.ndarray:
    """Edges held by one triangle only (E_open, 2)."""
    uniq, cnt, _ = edges(triangles)
    return uniq[cnt == 1]


def max_dihedral_deg(points, triangles, surface_id) -> float:
    """Largest angle between the normals of two triangles of one patch sharing an edge."""
    _, cnt, side = edges(triangles)
    n = normals(points, triangles)
    m = len(triangles)
    owner = np.repeat(np.arange(m), 3)
    e = side.reshape(-1)
    order = np.argsort(e, kind="stable")
    e_sorted, o_sorted = e[order], owner[order]
    pair = np.flatnonzero(e_sorted[1:] == e_sorted[:-1])
    a, b = o_sorted[pair], o_sorted[pair + 1]
    same = surface_id[a] == surface_id[b]
    if not np.any(same):
        return 0.0
    c = np.clip(np.sum(n[a[same]] * n[b[same]], axis=1), -1.0, 1.0)
    return float(np.degrees(np.arccos(c)).max())


def peer_mesh(geom, r_min: float, shaft_above: float, fraction: float = 0.05) -> PeerMesh:
    """The coarsest mesh of LADDER within fraction * r_min of the analytic auger."""
    bound = fraction * r_min
    for n_theta, n_r in LADDER:
        p, t, s = bridge.auger_mesh(geom, n_theta, n_r, shaft_above)
        p, t, s = clean(p, t, s, geom, n_theta)
        dev = deviation(p, t, s, geom)
        if dev <= bound:
            return PeerMesh(p, t, s, n_theta, n_r, dev, bound, max_dihedral_deg(p, t, s))
    raise ValueError(f"auger mesh: {LADDER[-1]} (n_theta, n_r) is still {dev:.3g} m from the "
                     f"analytic auger; allowed: <= {fraction:g} of the smallest chip radius "
                     f"{r_min:.3g} m - raise the fraction")


def write_stl(path, points, triangles, name: str = "auger") -> Path:
    """ASCII STL (LIGGGHTS-PUBLIC 3.8 reads ASCII STL only)."""
    path = Path(path)
    n = normals(points, triangles)
    lines = [f"solid {name}"]
    for k, tri in enumerate(triangles):
        lines.append("  facet normal {:.9e} {:.9e} {:.9e}".format(*n[k]))
        lines.append("    outer loop")
        for v in tri:
            lines.append("      vertex {:.12e} {:.12e} {:.12e}".format(*points[v]))
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append(f"endsolid {name}")
    path.write_text("\n".join(lines) + "\n")
    return path


def read_stl(path):
    """(vertices (M, 3, 3), normals (M, 3)) of an ASCII STL."""
    verts, norms = [], []
    for line in Path(path).read_text().splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] == "vertex":
            verts.append([float(v) for v in w[1:4]])
        elif w[0] == "facet":
            norms.append([float(v) for v in w[2:5]])
    v = np.array(verts).reshape(-1, 3, 3)
    if len(norms) != len(v):
        raise ValueError(f"{path}: {len(norms)} facets but {len(v)} vertex triples")
    return v, np.array(norms)


def shaft_above(scene) -> float:
    """Shaft length above the flute top so that the mesh shaft reaches a chip diameter above
    the borehole wall's top at the tool's lowest position."""
    d_max = 2.0 * float(scene.radius.max())
    top = scene.auger.z_bottom + scene.auger.flute_length
    return max(d_max, scene.z_top + d_max - scene.axial_min - top)


def smallest_angle_deg(points, triangles) -> float:
    """Smallest interior angle of any triangle (deg)."""
    a, b, c = (points[triangles[:, i]] for i in range(3))
    out = np.inf
    for p, q, r in ((a, b, c), (b, c, a), (c, a, b)):
        u, v = q - p, r - p
        cs = np.sum(u * v, 1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        out = min(out, float(np.degrees(np.arccos(np.clip(cs, -1, 1))).min()))
    return out if math.isfinite(out) else 0.0


def closest_on_triangles(p, a, b, c):
    """Closest points of the triangles (a, b, c) (each (M, 3)) to the point p (3,): the
    Voronoi-region walk of Ericson, Real-Time Collision Detection (2005), s5.1.5."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.sum(ab * ap, 1), np.sum(ac * ap, 1)
    bp = p - b
    d3, d4 = np.sum(ab * bp, 1), np.sum(ac * bp, 1)
    cp = p - c
    d5, d6 = np.sum(ab * cp, 1), np.sum(ac * cp, 1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    denom = va + vb + vc
    with np.errstate(invalid="ignore", divide="ignore"):
        v = vb / denom
        w = vc / denom
        out = a + ab * v[:, None] + ac * w[:, None]           # interior
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    cases = [
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + (c - b) * t_bc[:, None]),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * t_ac[:, None]),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * t_ab[:, None]),
        ((d6 >= 0) & (d5 <= d6), c), ((d3 >= 0) & (d4 <= d3), b), ((d1 <= 0) & (d2 <= 0), a)]
    for sel, q in cases:                 # the vertex regions last: they win
        out = np.where(sel[:, None], q, out)
    return out


def overlaps(x, r, points, triangles, near: float) -> np.ndarray:
    """Overlap r - distance of each sphere (x (n, 3), r (n,)) with the mesh (<= 0: no
    contact); triangles farther than `near` from a centre (by their vertices' bounding
    spheres) are skipped."""
    a, b, c = (points[triangles[:, i]] for i in range(3))
    cen = (a + b + c) / 3.0
    rad = np.sqrt(np.max([np.sum((v - cen) ** 2, 1) for v in (a, b, c)], axis=0))
    out = np.full(len(r), -np.inf)
    for i in range(len(r)):
        sel = np.linalg.norm(cen - x[i], axis=1) - rad < r[i] + near
        if np.any(sel):
            q = closest_on_triangles(x[i], a[sel], b[sel], c[sel])
            out[i] = r[i] - float(np.linalg.norm(q - x[i], axis=1).min())
    return out
