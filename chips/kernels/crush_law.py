"""The per-contact formulas of the crushing rule (chips/crushing.py has the rule and its sources;
`kernels.crush` the scans): the real crushing overlap and the pinch, load and hit ratios of one
contact, and the per-step collision test of a listed pair and of a static-wall contact. Shared by
the rule's own scans (`kernels.crush`) and the force pass that runs the per-step collision scan
(`kernels.forces.block_forces`, `kernels.walls.wall_row`): one code, the same bits either way.
Conventions of `kernels.crush` (e_n from the partner to i, v_n < 0 approaching; a contact "began
within this step" when it approaches and its overlap is at most |v_n| dt)."""
from __future__ import annotations

import math

from .._jit import njit, njit_inline

#: a listed pair with |x_i - x_j|^2 > APART (r_i + r_j)^2 is apart by a relative margin of 5e-10,
#: far beyond round-off (~1e-16): skipped before the square root, exactly as the overlap test
#: after it would skip it (most listed pairs do not touch; the per-step scan was 10 % of a
#: paper step, docs/performance.md)
APART = 1.0 + 1e-9


@njit
def crushing_overlap(f_crush, r_eff, e_star):
    """Hertz overlap at the force f_crush: delta = (3 F / (4 E* sqrt(R*)))^(2/3)."""
    return (0.75 * f_crush / (e_star * math.sqrt(r_eff))) ** (2.0 / 3.0)


@njit
def _pinch_load_hit(delta, vn, r_eff, m_eff, e_real, e_sim, fc, new):
    """(pinch, load, hit) ratios of one contact for a sphere of crushing force fc."""
    dc = crushing_overlap(fc, r_eff, e_real)
    pinch = delta / dc
    load = (4.0 / 3.0) * e_sim * math.sqrt(r_eff) * delta ** 1.5 / fc
    hit = 0.0
    if new:
        hit = 0.5 * m_eff * vn * vn / (0.4 * fc * dc)
    return pinch, load, hit


@njit
def _new(delta, vn, dt):
    return vn < 0.0 and delta <= -vn * dt


@njit_inline
def pair_hits(i, j, v, r, m, mat, ptab, ereal, fc, dt, dx, dy, dz, dd):
    """The per-step collision scan of one listed pair (i, j) at x_i - x_j = (dx, dy, dz), dd =
    its square: the hit ratios (of i, of j) if their contact began within this step, else (0,
    0). The one code of this test: `scan_contacts` (per-step mode) and the force pass
    (`kernels.forces.block_forces`, where the scan runs inside the pass) both call it."""
    rs = r[i] + r[j]
    if dd > APART * rs * rs:    # certainly apart: the test below would skip it too
        return 0.0, 0.0
    d = math.sqrt(dd)
    delta = rs - d
    if delta <= 0.0 or d == 0.0:
        return 0.0, 0.0
    vn = ((v[i, 0] - v[j, 0]) * dx + (v[i, 1] - v[j, 1]) * dy + (v[i, 2] - v[j, 2]) * dz) / d
    if not _new(delta, vn, dt):
        return 0.0, 0.0
    r_eff = r[i] * r[j] / (r[i] + r[j])
    m_eff = m[i] * m[j] / (m[i] + m[j])
    a = mat[i]
    b = mat[j]
    hi = _pinch_load_hit(delta, vn, r_eff, m_eff, ereal[a, b], ptab[a, b, 0], fc[i], True)[2]
    hj = _pinch_load_hit(delta, vn, r_eff, m_eff, ereal[a, b], ptab[a, b, 0], fc[j], True)[2]
    return hi, hj


@njit_inline
def wall_hit(i, v, r, m, mat, ptab, ereal, fc, dt, delta, enx, eny, enz, vwx, vwy, vwz, wm):
    """The per-step collision test of sphere i on a static wall it overlaps by delta > 0
    (normal e_n, surface velocity vw, wall material wm: `walls.wall_geometry`): its hit ratio if
    the contact began within this step, else 0."""
    vn = (v[i, 0] - vwx) * enx + (v[i, 1] - vwy) * eny + (v[i, 2] - vwz) * enz
    if not _new(delta, vn, dt):
        return 0.0
    a = mat[i]
    return _pinch_load_hit(delta, vn, r[i], m[i], ereal[a, wm], ptab[a, wm, 0], fc[i], True)[2]
