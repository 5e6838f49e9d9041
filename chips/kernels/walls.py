"""Wall contacts: planes and z-axis cylinders (world frame), same contact law and mixing as
sphere pairs (`contact.sphere_contact` with R* = r_i, m* = m_i, the pair-table row of the wall's
material).

Geometry, for a sphere of centre x and radius r:
- plane (point p, unit normal n pointing into the region of the particles):
  d = (x - p).n, contact when d < r, overlap r - d, e_n = n, contact point x - d n.
- cylinder about the vertical line (c_x, c_y), radius R, z in [z_min, z_max]:
  rho = |x_h - c| (horizontal); particles inside (side = +1): d = R - rho, e_n = -e_rho;
  outside (side = -1): d = rho - R, e_n = +e_rho. Contact when d < r. The wall may spin
  about its axis at omega_z (surface velocity omega_z e_z x (c - axis)).
A wall's surface velocity at the contact point enters the relative velocity v_r = v_i - v_wall;
the rolling model sees w_r = w_i - w_wall.

Wall contacts live in a wall list built with the pair list (same skin and rebuild rule, so a
static wall never needs checking against far particles): row i of (wrowptr, wnbr) holds the walls
within r_i + skin of sphere i, and whist[k] the contact history of that slot (6 float64, as in
`contact`), carried across rebuilds by `remap_wall_history`. Moving walls (the auger) have
their own kernel and list.
"""
from __future__ import annotations

import math

from .._jit import njit, njit_inline, pjit, prange
import numpy as np

from .contact import add_row, add_to_i, clear_history, sphere_contact
from .crush_law import wall_hit

# plane rows: px py pz nx ny nz vx vy vz material
PL_COLS = 10
# cylinder rows: cx cy R side zmin zmax omega_z material
CY_COLS = 8


@njit
def plane_distance(planes, p, x, i):
    """Signed distance of sphere centre i from plane p."""
    return ((x[i, 0] - planes[p, 0]) * planes[p, 3] + (x[i, 1] - planes[p, 1]) * planes[p, 4]
            + (x[i, 2] - planes[p, 2]) * planes[p, 5])


@njit
def cylinder_distance(cylinders, q, x, i):
    """(distance of sphere centre i from cylinder q's surface (inf outside its z range),
    horizontal unit vector from the axis (e_x, e_y))."""
    z = x[i, 2]
    if z < cylinders[q, 4] or z > cylinders[q, 5]:
        return np.inf, 1.0, 0.0
    hx = x[i, 0] - cylinders[q, 0]
    hy = x[i, 1] - cylinders[q, 1]
    rho = math.sqrt(hx * hx + hy * hy)
    if rho == 0.0:
        return cylinders[q, 3] * cylinders[q, 2], 1.0, 0.0
    return cylinders[q, 3] * (cylinders[q, 2] - rho), hx / rho, hy / rho


@njit
def _wall_count(x, r, planes, cylinders, reach, i, fill, wnbr, k0):
    cnt = 0
    for p in range(planes.shape[0]):
        if plane_distance(planes, p, x, i) < r[i] + reach:
            if fill:
                wnbr[k0 + cnt] = p
            cnt += 1
    for q in range(cylinders.shape[0]):
        d, _, _ = cylinder_distance(cylinders, q, x, i)
        if d < r[i] + reach:
            if fill:
                wnbr[k0 + cnt] = planes.shape[0] + q
            cnt += 1
    return cnt


@pjit
def count_wall_candidates(x, r, planes, cylinders, reach, counts):
    """counts[i] = walls within r_i + reach of sphere i."""
    for i in prange(x.shape[0]):
        counts[i] = _wall_count(x, r, planes, cylinders, reach, i, False, counts, 0)


@pjit
def fill_wall_candidates(x, r, planes, cylinders, reach, wrowptr, wnbr):
    for i in prange(x.shape[0]):
        _wall_count(x, r, planes, cylinders, reach, i, True, wnbr, wrowptr[i])


@pjit
def remap_wall_history(wrowptr, wnbr, whist, old_wrowptr, old_wnbr, old_whist, perm):
    """Carry wall-contact history to the new wall list (perm[new] = old particle index)."""
    nh = whist.shape[1]
    for i in prange(wrowptr.shape[0] - 1):
        oi = perm[i]
        for k in range(wrowptr[i], wrowptr[i + 1]):
            found = -1
            for q in range(old_wrowptr[oi], old_wrowptr[oi + 1]):
                if old_wnbr[q] == wnbr[k]:
                    found = q
                    break
            for c in range(nh):
                whist[k, c] = old_whist[found, c] if found >= 0 else 0.0


@njit
def wall_geometry(planes, cylinders, wi, px, py, pz, ri):
    """Contact of a sphere (centre p, radius ri) with static wall wi (planes first, then
    cylinders): (overlap delta (<= 0: no contact), e_n (3), surface velocity at the contact (3),
    wall spin about z, wall material)."""
    npl = planes.shape[0]
    if wi < npl:
        d = ((px - planes[wi, 0]) * planes[wi, 3] + (py - planes[wi, 1]) * planes[wi, 4]
             + (pz - planes[wi, 2]) * planes[wi, 5])
        return (ri - d, planes[wi, 3], planes[wi, 4], planes[wi, 5], planes[wi, 6],
                planes[wi, 7], planes[wi, 8], 0.0, int(planes[wi, 9]))
    q = wi - npl
    if pz < cylinders[q, 4] or pz > cylinders[q, 5]:
        return -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0
    hx = px - cylinders[q, 0]
    hy = py - cylinders[q, 1]
    rho = math.sqrt(hx * hx + hy * hy)
    erx = 1.0
    ery = 0.0
    if rho > 0.0:
        erx = hx / rho
        ery = hy / rho
    side = cylinders[q, 3]
    d = side * (cylinders[q, 2] - rho)
    om = cylinders[q, 6]
    return (ri - d, -side * erx, -side * ery, 0.0, -om * cylinders[q, 2] * ery,
            om * cylinders[q, 2] * erx, 0.0, om, int(cylinders[q, 7]))


@njit_inline
def wall_row(i, x, v, w, r, m, mat, planes, cylinders, ptab, rolling, dt, wrowptr, wnbr,
             whist, scan, fc, ereal, hit):
    """Sum of the static-wall contacts of sphere i: (F (3), T (3)). With scan (a constant at
    each call site) also a crushing rule's per-step collision test of each contact
    (`crush_law.wall_hit`): hit[i] = max(hit[i], ratio)."""
    ri = r[i]
    mi = m[i]
    a = mat[i]
    fx = fy = fz = tx = ty = tz = 0.0
    for k in range(wrowptr[i], wrowptr[i + 1]):
        delta, enx, eny, enz, vwx, vwy, vwz, wwz, wm = wall_geometry(
            planes, cylinders, wnbr[k], x[i, 0], x[i, 1], x[i, 2], ri)
        if delta <= 0.0:
            clear_history(whist, k)
            continue
        if scan:
            hit[i] = max(hit[i], wall_hit(i, v, r, m, mat, ptab, ereal, fc, dt, delta, enx, eny,
                                          enz, vwx, vwy, vwz, wm))
        F0, F1, F2, c0, c1, c2, M0, M1, M2 = sphere_contact(
            whist, k, enx, eny, enz, delta,
            v[i, 0] - vwx, v[i, 1] - vwy, v[i, 2] - vwz,
            ri * w[i, 0], ri * w[i, 1], ri * w[i, 2],
            w[i, 0], w[i, 1], w[i, 2] - wwz,
            ri, mi, ptab[a, wm, 0], ptab[a, wm, 1], ptab[a, wm, 2], ptab[a, wm, 3],
            ptab[a, wm, 4], rolling, dt)
        fx, fy, fz, tx, ty, tz = add_to_i(fx, fy, fz, tx, ty, tz, ri, F0, F1, F2,
                                          c0, c1, c2, M0, M1, M2)
    return fx, fy, fz, tx, ty, tz


@pjit
def wall_forces(x, v, w, r, m, mat, planes, cylinders, ptab, rolling, dt, wrowptr, wnbr,
                whist, f, t):
    """Add plane and cylinder forces to f, t (rows of the wall list; one thread per row)."""
    for i in prange(x.shape[0]):
        if wrowptr[i + 1] == wrowptr[i]:
            continue
        fx, fy, fz, tx, ty, tz = wall_row(i, x, v, w, r, m, mat, planes, cylinders, ptab,
                                          rolling, dt, wrowptr, wnbr, whist, False, r, f, r)
        add_row(f, t, i, fx, fy, fz, tx, ty, tz)
