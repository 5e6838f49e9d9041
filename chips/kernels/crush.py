"""Kernels of the crushing rule (chips/crushing.py has the rule, its formulas and sources): scans
of the contacts of every sphere - pairs of the neighbour list, static walls of the wall list,
the auger - that give, per sphere,

    pinch[i]  = max over contacts c of delta_c / delta_crush(i, c)   (real crushing overlap)
    load[i]   = max over contacts c of F_el,c / F_crush(i)           (elastic Hertz force, the
                                                                      simulated stiffness)
    hit[i]    = max over contacts c that began within this step of
                (1/2 m*_c v_n,c^2) / U_crush(i, c)                   (impact energy)

with delta_crush(i, c) = (3 F_crush(i) / (4 E*_real,c sqrt(R*_c)))^(2/3) and U_crush = 2/5 F_crush
delta_crush (`crushing_overlap` below, the one place of these two formulas; chips/crushing.py
cites them); and the connected components of the touching contacts (union-find) with, for each
sphere, whether its component touches a moving surface (the tool, a plane with a velocity, a
spinning cylinder) and a static one: the pinch of the rule.

Contact geometry and conventions as in `contact` and `walls` (e_n from the partner to i,
v_n = (v_i - v_partner).e_n < 0 approaching). A contact "began within this step" when it is
approaching and its overlap is at most |v_n| dt: the relative speed at that instant is the
impact speed (no force has acted yet)."""
from __future__ import annotations

import math

import numpy as np

from .._jit import njit, njit_inline
from . import auger as A
from .crush_law import (APART, _new, _pinch_load_hit, crushing_overlap,  # noqa: F401
                        pair_hits, wall_hit)
from .walls import wall_geometry

#: surface touch bits of a component
TOUCH_STATIC = 1
TOUCH_MOVING = 2


@njit
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit
def _union(parent, a, b):
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra != rb:
        if ra < rb:
            parent[rb] = ra
        else:
            parent[ra] = rb


@njit_inline
def wall_hits(i, x, v, r, m, mat, planes, cylinders, wrowptr, wnbr, ptab, ereal, fc, dt):
    """The per-step collision scan of the static-wall slots of sphere i: the largest hit ratio
    of the contacts that began within this step (0 if none; `crush_law.wall_hit`)."""
    best = 0.0
    for k in range(wrowptr[i], wrowptr[i + 1]):
        delta, enx, eny, enz, vwx, vwy, vwz, wwz, wm = wall_geometry(
            planes, cylinders, wnbr[k], x[i, 0], x[i, 1], x[i, 2], r[i])
        if delta <= 0.0:
            continue
        best = max(best, wall_hit(i, v, r, m, mat, ptab, ereal, fc, dt, delta, enx, eny, enz,
                                  vwx, vwy, vwz, wm))
    return best


@njit
def scan_contacts(x, v, r, m, mat, rowptr, nbr, planes, cylinders, wrowptr, wnbr, ptab, ereal,
                  fc, dt, pinch, load, hit, touch, parent):
    """Pairs and static walls of every sphere: pinch, load and hit ratios (max into the arrays),
    the union-find `parent` of touching pairs (initialised by the caller to arange(n)) and the
    surface bits `touch` per sphere (TOUCH_STATIC / TOUCH_MOVING); with an empty `parent`
    (size 0) only the hit ratios of the contacts that began within this step (the per-step
    collision scan: it skips every other contact after its overlap and normal speed)."""
    n = x.shape[0]
    npl = planes.shape[0]
    if parent.shape[0] == 0:        # the per-step collision scan (crush_law.pair_hits, wall_hit)
        for i in range(n):
            for k in range(rowptr[i], rowptr[i + 1]):
                j = nbr[k]
                dx = x[i, 0] - x[j, 0]
                dy = x[i, 1] - x[j, 1]
                dz = x[i, 2] - x[j, 2]
                hi, hj = pair_hits(i, j, v, r, m, mat, ptab, ereal, fc, dt, dx, dy, dz,
                                   dx * dx + dy * dy + dz * dz)
                hit[i] = max(hit[i], hi)
                hit[j] = max(hit[j], hj)
            hit[i] = max(hit[i], wall_hits(i, x, v, r, m, mat, planes, cylinders, wrowptr,
                                           wnbr, ptab, ereal, fc, dt))
        return
    for i in range(n):
        for k in range(rowptr[i], rowptr[i + 1]):
            j = nbr[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            dd = dx * dx + dy * dy + dz * dz
            rs = r[i] + r[j]
            if dd > APART * rs * rs:    # certainly apart: the test below would skip it too
                continue
            d = math.sqrt(dd)
            delta = rs - d
            if delta <= 0.0 or d == 0.0:
                continue
            vn = ((v[i, 0] - v[j, 0]) * dx + (v[i, 1] - v[j, 1]) * dy
                  + (v[i, 2] - v[j, 2]) * dz) / d
            new = _new(delta, vn, dt)
            r_eff = r[i] * r[j] / (r[i] + r[j])
            m_eff = m[i] * m[j] / (m[i] + m[j])
            a = mat[i]
            b = mat[j]
            for s in range(2):
                p = i if s == 0 else j
                pq, lq, hq = _pinch_load_hit(delta, vn, r_eff, m_eff, ereal[a, b], ptab[a, b, 0],
                                             fc[p], new)
                hit[p] = max(hit[p], hq)
                pinch[p] = max(pinch[p], pq)
                load[p] = max(load[p], lq)
            _union(parent, i, j)
        for k in range(wrowptr[i], wrowptr[i + 1]):
            wi = wnbr[k]
            delta, enx, eny, enz, vwx, vwy, vwz, wwz, wm = wall_geometry(
                planes, cylinders, wi, x[i, 0], x[i, 1], x[i, 2], r[i])
            if delta <= 0.0:
                continue
            vn = (v[i, 0] - vwx) * enx + (v[i, 1] - vwy) * eny + (v[i, 2] - vwz) * enz
            new = _new(delta, vn, dt)
            a = mat[i]
            pq, lq, hq = _pinch_load_hit(delta, vn, r[i], m[i], ereal[a, wm], ptab[a, wm, 0],
                                         fc[i], new)
            hit[i] = max(hit[i], hq)
            pinch[i] = max(pinch[i], pq)
            load[i] = max(load[i], lq)
            if wi < npl:
                moving = (planes[wi, 6] != 0.0 or planes[wi, 7] != 0.0
                          or planes[wi, 8] != 0.0)
            else:
                moving = wwz != 0.0
            touch[i] |= TOUCH_MOVING if moving else TOUCH_STATIC


@njit
def scan_tool(x, r, mat, cand, g, phi, ztool, wmat, ptab, ereal, fc, scratch, pinch, load,
              touch, skip):
    """The auger's contacts of the candidate spheres: pinch and load ratios, TOUCH_MOVING.
    skip: the tool's free-candidate rows (`auger_walls`, one per candidate: p0, gap), or an
    empty array (no skipping): a candidate whose tool-frame centre is within gap of p0 touches
    nothing (the solid is rigid in the tool frame, its distance 1-Lipschitz) and is passed over
    after a 3-component test - exactly what the full test would find."""
    use_skip = skip.shape[0] == cand.shape[0]
    for q in range(cand.shape[0]):
        i = cand[q]
        xt, yt, zt = A.world_to_tool(x[i, 0], x[i, 1], x[i, 2], phi, ztool)
        if use_skip and skip[q, 3] > 0.0:
            dx = xt - skip[q, 0]
            dy = yt - skip[q, 1]
            dz = zt - skip[q, 2]
            if dx * dx + dy * dy + dz * dz < skip[q, 3] * skip[q, 3]:
                continue
        nc = A.auger_contacts(xt, yt, zt, r[i], g, scratch)
        a = mat[i]
        for c in range(nc):
            delta = scratch[c, 0]
            if delta <= 0.0:
                continue
            pq, lq, hq = _pinch_load_hit(delta, 0.0, r[i], 1.0, ereal[a, wmat],
                                         ptab[a, wmat, 0], fc[i], False)
            pinch[i] = max(pinch[i], pq)
            load[i] = max(load[i], lq)
            touch[i] |= TOUCH_MOVING


@njit
def pinched(parent, touch, out):
    """out[i] = 1 when the component of sphere i touches a moving and a static surface."""
    n = parent.shape[0]
    comp = np.zeros(n, dtype=np.int64)
    for i in range(n):
        root = _find(parent, i)
        comp[root] |= touch[i]
    both = TOUCH_STATIC | TOUCH_MOVING
    for i in range(n):
        out[i] = 1 if comp[_find(parent, i)] & both == both else 0


@njit
def union_bodies(parent, body):
    """Join the spheres of one rigid body (body[i] >= 0 its index; < 0: a free sphere) in the
    union-find: a clump's spheres carry load to each other without a pair contact."""
    n = parent.shape[0]
    first = np.full(body.max() + 1 if n else 0, -1, dtype=np.int64)
    for i in range(n):
        b = body[i]
        if b < 0:
            continue
        if first[b] < 0:
            first[b] = i
        else:
            _union(parent, first[b], i)


@njit
def classify(hit, pinch, load, pin, live, peak, cause):
    """The rule's verdict per sphere (chips/crushing.py, `CrushRule.__call__`): with the ratios
    of the live spheres - collision hit[i], pinch[i] where the sphere is pinched (else 0), load[i]
    - the largest of each is kept in peak (0 collision, 1 pinch, 2 load; >= its value on entry)
    and cause[i] is the first of the three that is >= 1 (-1: none, or not live). Comparisons and
    maxima only, no arithmetic: the same verdicts as the array expressions it replaces. Returns
    the number of spheres that break."""
    n = hit.shape[0]
    p0, p1, p2 = peak[0], peak[1], peak[2]
    nb = 0
    for i in range(n):
        if not live[i]:
            cause[i] = -1
            continue
        r0 = hit[i]
        r1 = pinch[i] if pin[i] else 0.0
        r2 = load[i]
        if r0 > p0:
            p0 = r0
        if r1 > p1:
            p1 = r1
        if r2 > p2:
            p2 = r2
        if r0 >= 1.0:
            c = 0
        elif r1 >= 1.0:
            c = 1
        elif r2 >= 1.0:
            c = 2
        else:
            c = -1
        cause[i] = c
        if c >= 0:
            nb += 1
    peak[0], peak[1], peak[2] = p0, p1, p2
    return nb
