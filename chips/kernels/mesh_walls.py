"""Contacts of spheres with a moving triangle mesh (the auger as the STL the peer export
writes, `chips.mesh_wall`): the same frames, contact law, history slots and load measurement
as the analytic auger (`chips.kernels.auger_walls`), with the analytic closest point replaced
by the closest point on the mesh.

Geometry (tool frame). Triangle j is a row of `tri` (TRI_COLS): vertices a, b, c, centroid
g_j, bounding radius rho_j = max |v - g_j| over its vertices, unit normal (b - a) x (c - a)
normalised. Every triangle is a two-sided surface (as LIGGGHTS' mesh walls): for a sphere of
centre p and radius r, q_j the closest point of triangle j to p (Ericson, Real-Time Collision
Detection, 2005, s5.1.5: the Voronoi regions of the vertices, edges and face) and
d_j = |p - q_j|, the triangle is touched when d_j < r; overlap delta = r - d_j, e_n =
(p - q_j) / d_j (the face normal, oriented toward p, when d_j ~ 0), contact point q_j.

One contact per component. Each triangle carries a component `comp[j]` in 0..N_COMP - 1 (for
the auger: shaft 0, flight 1, tip 2 - `auger_walls.component_of` of its surface id), and a
sphere has at most ONE contact per component: that of the nearest triangle of the component.
This is what makes the mesh act as one surface:
- a sphere on an edge or a vertex shared by several triangles has the same closest point (the
  edge or vertex point) on each of them - one contact, not one per triangle;
- on a smooth (convex or slightly curved) patch cut into triangles a sphere sliding across an
  edge changes its nearest triangle but not its contact: the history lives in the slot
  (sphere, component), not (sphere, triangle), so it survives triangle-to-triangle sliding
  (the shear spring is projected onto the new tangent plane, `contact.history`, as on the
  curved analytic surfaces);
- on a slightly concave fold of one patch (helicoid faces cut into planar triangles, dihedral
  angles of a few degrees) two nearly coincident contacts would double the force: the nearer
  one is kept.
The rule requires that no component holds a concave edge a sphere can touch on both sides -
the auger's components hold only convex edges and near-flat folds (its concave corners,
shaft-flight, shaft-tip, flight-tip, are between components), the analytic kernel's own rule
(`chips.kernels.auger` docstring). Contacts of DIFFERENT components at the same point (a vertex
or edge where two components meet at a convex junction) are deduplicated: the lower component
keeps it (points within DEDUP_TOL r).

Triangle binning: a uniform grid of cubic cells of size h over the mesh's box inflated by
`reach` (>= the largest sphere radius); cell C lists every triangle whose bounding box,
inflated by reach, meets C. A centre p in cell C can only touch triangles listed in C (a
triangle within r <= reach of p has p in its inflated box); a centre outside the grid touches
nothing. Per sphere and step: one cell, a plane-distance and bounding-sphere reject per listed
triangle, the closest point of the survivors - not N_spheres x N_triangles.

Moving tool, candidates, history slots (3 per candidate, q N_COMP + comp) and their carry at
rebuilds, tool load: exactly as `auger_walls` (its `auger_candidates`, `remap_auger_history`,
`gather_tool_load` are used unchanged).
"""
from __future__ import annotations

import math

import numpy as np

from .._jit import njit, pjit, prange
from . import auger as A
from .auger_walls import N_COMP
from .contact import N_HIST, clear_history, sphere_contact

TRI_COLS = 16          #: a(3) b(3) c(3) centroid(3) bounding radius(1) unit normal(3)
T_A, T_B, T_C, T_G, T_RHO, T_N = 0, 3, 6, 9, 12, 13
#: scratch columns per (candidate, component): d^2, qx, qy, qz, triangle index
SCRATCH_COLS = 5
#: two components' contact points closer than this fraction of r are one contact
DEDUP_TOL = 1e-6
#: below this distance (fraction of r) the normal is the triangle's own
NORMAL_EPS = 1e-9


def pack_triangles(points, triangles) -> np.ndarray:
    """The TRI_COLS rows of the triangles (M, 3) of `points` (N, 3) (module docstring)."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    g = (a + b + c) / 3.0
    rho = np.sqrt(np.max([np.sum((v - g) ** 2, axis=1) for v in (a, b, c)], axis=0))
    n = np.cross(b - a, c - a)
    area2 = np.linalg.norm(n, axis=1)
    if np.any(area2 <= 0.0):
        k = int(np.flatnonzero(area2 <= 0.0)[0])
        raise ValueError(f"triangle {k}: zero area (vertices {t[k].tolist()}); allowed: "
                         "non-degenerate triangles")
    out = np.empty((t.shape[0], TRI_COLS))
    out[:, T_A:T_A + 3], out[:, T_B:T_B + 3], out[:, T_C:T_C + 3] = a, b, c
    out[:, T_G:T_G + 3] = g
    out[:, T_RHO] = rho
    out[:, T_N:T_N + 3] = n / area2[:, None]
    return out


@njit
def closest_on_triangle(px, py, pz, tri, j):
    """Closest point of triangle j (row of `tri`) to p: Ericson (2005) s5.1.5, the point's
    Voronoi region (vertex, edge or face) decides."""
    ax, ay, az = tri[j, 0], tri[j, 1], tri[j, 2]
    abx, aby, abz = tri[j, 3] - ax, tri[j, 4] - ay, tri[j, 5] - az
    acx, acy, acz = tri[j, 6] - ax, tri[j, 7] - ay, tri[j, 8] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az                                        # vertex a
    bpx, bpy, bpz = px - tri[j, 3], py - tri[j, 4], pz - tri[j, 5]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return tri[j, 3], tri[j, 4], tri[j, 5]                   # vertex b
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        s = d1 / (d1 - d3)                                       # edge ab
        return ax + s * abx, ay + s * aby, az + s * abz
    cpx, cpy, cpz = px - tri[j, 6], py - tri[j, 7], pz - tri[j, 8]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return tri[j, 6], tri[j, 7], tri[j, 8]                   # vertex c
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        s = d2 / (d2 - d6)                                       # edge ac
        return ax + s * acx, ay + s * acy, az + s * acz
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        s = (d4 - d3) / ((d4 - d3) + (d5 - d6))                  # edge bc
        bx, by, bz = tri[j, 3], tri[j, 4], tri[j, 5]
        return (bx + s * (tri[j, 6] - bx), by + s * (tri[j, 7] - by),
                bz + s * (tri[j, 8] - bz))
    den = 1.0 / (va + vb + vc)                                   # face
    v = vb * den
    w = vc * den
    return (ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w)


# =============================================================================================
# triangle binning
# =============================================================================================
@njit
def _cell_range(lo_c, hi_c, lo, inv_h, n):
    a = int(math.floor((lo_c - lo) * inv_h))
    b = int(math.floor((hi_c - lo) * inv_h))
    if a < 0:
        a = 0
    if b > n - 1:
        b = n - 1
    return a, b


@njit
def _bin(tri, reach, lo, inv_h, dims, counts, cell_start, cell_tris, fill):
    nx, ny, nz = dims[0], dims[1], dims[2]
    for j in range(tri.shape[0]):
        bmin0 = min(tri[j, 0], tri[j, 3], tri[j, 6]) - reach
        bmin1 = min(tri[j, 1], tri[j, 4], tri[j, 7]) - reach
        bmin2 = min(tri[j, 2], tri[j, 5], tri[j, 8]) - reach
        bmax0 = max(tri[j, 0], tri[j, 3], tri[j, 6]) + reach
        bmax1 = max(tri[j, 1], tri[j, 4], tri[j, 7]) + reach
        bmax2 = max(tri[j, 2], tri[j, 5], tri[j, 8]) + reach
        i0, i1 = _cell_range(bmin0, bmax0, lo[0], inv_h, nx)
        j0, j1 = _cell_range(bmin1, bmax1, lo[1], inv_h, ny)
        k0, k1 = _cell_range(bmin2, bmax2, lo[2], inv_h, nz)
        for ix in range(i0, i1 + 1):
            for iy in range(j0, j1 + 1):
                for iz in range(k0, k1 + 1):
                    c = (ix * ny + iy) * nz + iz
                    if fill:
                        cell_tris[cell_start[c] + counts[c]] = j
                    counts[c] += 1


def bin_triangles(tri, reach: float, cell: float):
    """(lo (3,), 1/h, dims (3,) int64, cell_start (n_cells + 1,), cell_tris) of the grid of
    the module docstring: cells of size `cell` over the triangles' box inflated by `reach`."""
    if not (reach > 0 and cell > 0):
        raise ValueError(f"reach = {reach} m, cell = {cell} m: allowed: > 0")
    pts = tri[:, :9].reshape(-1, 3, 3).reshape(-1, 3)
    lo = pts.min(axis=0) - reach
    hi = pts.max(axis=0) + reach
    dims = np.maximum(1, np.ceil((hi - lo) / cell).astype(np.int64))
    inv_h = 1.0 / cell
    ncell = int(np.prod(dims))
    counts = np.zeros(ncell, dtype=np.int64)
    dummy = np.zeros(0, dtype=np.int64)
    _bin(tri, reach, lo, inv_h, dims, counts, np.zeros(ncell + 1, np.int64), dummy, False)
    cell_start = np.zeros(ncell + 1, dtype=np.int64)
    np.cumsum(counts, out=cell_start[1:])
    cell_tris = np.empty(int(cell_start[-1]), dtype=np.int64)
    counts[:] = 0
    _bin(tri, reach, lo, inv_h, dims, counts, cell_start, cell_tris, True)
    return lo, inv_h, dims, cell_start, cell_tris


# =============================================================================================
# contacts and forces
# =============================================================================================
@njit
def nearest_per_component(px, py, pz, ri, tri, comp, lo, inv_h, dims, cell_start, cell_tris,
                          best):
    """Fill best (N_COMP, SCRATCH_COLS) with the nearest touching triangle of each component
    (index -1: none) for the tool-frame centre p of a sphere of radius ri; then drop a
    component's contact that coincides with a lower component's (module docstring). Returns
    the number of contacts."""
    r2 = ri * ri
    for c in range(N_COMP):
        best[c, 0] = r2
        best[c, 4] = -1.0
    ix = int(math.floor((px - lo[0]) * inv_h))
    iy = int(math.floor((py - lo[1]) * inv_h))
    iz = int(math.floor((pz - lo[2]) * inv_h))
    if ix < 0 or iy < 0 or iz < 0 or ix >= dims[0] or iy >= dims[1] or iz >= dims[2]:
        return 0
    cell = (ix * dims[1] + iy) * dims[2] + iz
    for k in range(cell_start[cell], cell_start[cell + 1]):
        j = cell_tris[k]
        # plane and bounding-sphere rejects, then the exact closest point
        hn = ((px - tri[j, 0]) * tri[j, 13] + (py - tri[j, 1]) * tri[j, 14]
              + (pz - tri[j, 2]) * tri[j, 15])
        if hn * hn >= r2:
            continue
        gx, gy, gz = px - tri[j, 9], py - tri[j, 10], pz - tri[j, 11]
        rr = ri + tri[j, 12]
        if gx * gx + gy * gy + gz * gz >= rr * rr:
            continue
        qx, qy, qz = closest_on_triangle(px, py, pz, tri, j)
        d2 = (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2
        c = comp[j]
        if d2 < best[c, 0]:
            best[c, 0] = d2
            best[c, 1] = qx
            best[c, 2] = qy
            best[c, 3] = qz
            best[c, 4] = j
    n = 0
    tol2 = (DEDUP_TOL * ri) ** 2
    for c in range(N_COMP):
        if best[c, 4] < 0.0:
            continue
        for c2 in range(c):
            if best[c2, 4] >= 0.0 and ((best[c, 1] - best[c2, 1]) ** 2
                                       + (best[c, 2] - best[c2, 2]) ** 2
                                       + (best[c, 3] - best[c2, 3]) ** 2) <= tol2:
                best[c, 4] = -1.0
                break
        if best[c, 4] >= 0.0:
            n += 1
    return n


@njit
def contact_normal(px, py, pz, ri, row, tri):
    """(delta, unit normal from the surface toward the centre) of a `best` row."""
    d = math.sqrt(row[0])
    j = int(row[4])
    if d > NORMAL_EPS * ri:
        return ri - d, (px - row[1]) / d, (py - row[2]) / d, (pz - row[3]) / d
    nx, ny, nz = tri[j, 13], tri[j, 14], tri[j, 15]
    return ri - d, nx, ny, nz


@pjit
def mesh_forces(x, v, w, r, m, mat, cand, ahist, scratch, tri, comp, lo, inv_h, dims,
                cell_start, cell_tris, phi, ztool, omega, omega_roll, zdot, wmat, ptab, rolling,
                dt, reset_cos, f, t):
    """Add the mesh's contact forces on the candidate spheres to f, t (the tool turned by phi
    about +z, moved by ztool; surface velocity Omega e_z x c + zdot e_z; the rolling model on
    w - omega_roll e_z; `auger_walls.auger_forces`).

    A diagnostic of LIGGGHTS-PUBLIC 3.8's mesh history (fix contact/history/mesh keys it by
    (particle, triangle) and carries it to a newly touched triangle only from a coplanar
    neighbour): when `ahist` has a column N_HIST (1 + the slot's last nearest triangle, 0 =
    none), a slot whose nearest triangle changes to one whose unit normal n satisfies
    |n_old . n_new| < reset_cos starts from an empty history (spring and rolling torque 0).
    Without that column the history lives in the slot whatever the triangle (the default)."""
    track = ahist.shape[1] > N_HIST
    for q in prange(cand.shape[0]):
        i = cand[q]
        ri = r[i]
        px, py, pz = A.world_to_tool(x[i, 0], x[i, 1], x[i, 2], phi, ztool)
        best = scratch[q]
        nearest_per_component(px, py, pz, ri, tri, comp, lo, inv_h, dims, cell_start,
                              cell_tris, best)
        a = mat[i]
        for c in range(N_COMP):
            k = q * N_COMP + c
            if best[c, 4] < 0.0:
                clear_history(ahist, k)
                if track:
                    ahist[k, N_HIST] = 0.0
                continue
            if track:
                j, j0 = int(best[c, 4]), int(ahist[k, N_HIST]) - 1
                if j0 >= 0 and j0 != j and abs(tri[j0, T_N] * tri[j, T_N]
                                               + tri[j0, T_N + 1] * tri[j, T_N + 1]
                                               + tri[j0, T_N + 2] * tri[j, T_N + 2]) < reset_cos:
                    clear_history(ahist, k)
                ahist[k, N_HIST] = j + 1.0
            delta, nx, ny, nz = contact_normal(px, py, pz, ri, best[c], tri)
            enx, eny, enz = A.tool_to_world_vec(nx, ny, nz, phi)
            cx, cy, cz = A.tool_to_world(best[c, 1], best[c, 2], best[c, 3], phi, ztool)
            vwx, vwy, vwz = A.wall_velocity(cx, cy, cz, omega, zdot)
            F0, F1, F2, c0, c1, c2, M0, M1, M2 = sphere_contact(
                ahist, k, enx, eny, enz, delta,
                v[i, 0] - vwx, v[i, 1] - vwy, v[i, 2] - vwz,
                ri * w[i, 0], ri * w[i, 1], ri * w[i, 2],
                w[i, 0], w[i, 1], w[i, 2] - omega_roll,
                ri, m[i], ptab[a, wmat, 0], ptab[a, wmat, 1], ptab[a, wmat, 2],
                ptab[a, wmat, 3], ptab[a, wmat, 4], rolling, dt)
            f[i, 0] += F0
            f[i, 1] += F1
            f[i, 2] += F2
            t[i, 0] -= ri * c0 + M0
            t[i, 1] -= ri * c1 + M1
            t[i, 2] -= ri * c2 + M2


@njit
def mesh_overlaps(x, r, tri, comp, lo, inv_h, dims, cell_start, cell_tris, phi, ztool, out):
    """out[i] = the deepest overlap r_i - d of sphere i with the mesh (0 when none)."""
    best = np.empty((N_COMP, SCRATCH_COLS))
    for i in range(x.shape[0]):
        px, py, pz = A.world_to_tool(x[i, 0], x[i, 1], x[i, 2], phi, ztool)
        nearest_per_component(px, py, pz, r[i], tri, comp, lo, inv_h, dims, cell_start,
                              cell_tris, best)
        o = 0.0
        for c in range(N_COMP):
            if best[c, 4] >= 0.0:
                o = max(o, r[i] - math.sqrt(best[c, 0]))
        out[i] = o
