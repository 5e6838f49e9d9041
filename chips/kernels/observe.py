"""Kernels of the transport observers (`chips.scenes.transport.observe`): the fastest live sphere
and the deepest contact of each sphere, every watchdog check. They round as the numpy code they
replace did (`njit_ieee`: no fastmath; sums in the same order), so the summary figures they feed
(v_max_m_s, max_overlap_ratio) and the crushing they may trigger keep their bits. As numpy
(fancy indexing and `np.maximum.at` over the neighbour list) the speed monitor cost ~180 us a
call, ~4.6 % of a paper transport step (docs/performance.md, session 13)."""
from __future__ import annotations

import math

from .._jit import njit_ieee


@njit_ieee
def fastest(v, live):
    """(speed, index) of the fastest live sphere, the first of equals; (0, -1) if none is live."""
    best = -1.0
    k = -1
    for i in range(v.shape[0]):
        if live[i]:
            s = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2])
            if s > best:
                best = s
                k = i
    if k < 0:
        return 0.0, -1
    return best, k


@njit_ieee
def overlap_ratios(x, r, rowptr, nbr, live, r_hole, z_lo, z_hi, q, what):
    """q[i] = the deepest overlap / r_i of sphere i's contacts, what[i] = with what (0 another
    sphere of the neighbour list - both live -, 1 the hole bottom z = 0, 2 the borehole wall
    rho = r_hole where z_lo <= z_i <= z_hi); q = 0 for spheres not live (`what` is left as
    found for them). q and what are overwritten."""
    n = r.shape[0]
    for i in range(n):
        q[i] = 0.0
        what[i] = 0
    for i in range(n):
        for s in range(rowptr[i], rowptr[i + 1]):
            j = nbr[s]
            if not (live[i] and live[j]):
                continue
            d0 = x[i, 0] - x[j, 0]
            d1 = x[i, 1] - x[j, 1]
            d2 = x[i, 2] - x[j, 2]
            delta = r[i] + r[j] - math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            qi = delta / r[i]
            if qi > q[i]:
                q[i] = qi
            qj = delta / r[j]
            if qj > q[j]:
                q[j] = qj
    for i in range(n):
        qb = (r[i] - x[i, 2]) / r[i]
        if qb > q[i]:
            q[i] = qb
            what[i] = 1
        qw = 0.0
        if x[i, 2] >= z_lo and x[i, 2] <= z_hi:
            qw = (math.hypot(x[i, 0], x[i, 1]) + r[i] - r_hole) / r[i]
        if qw > q[i]:
            q[i] = qw
            what[i] = 2
        if not live[i]:
            q[i] = 0.0
