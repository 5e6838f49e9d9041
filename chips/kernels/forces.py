"""Contact forces of one step in one parallel pass: pair rows (half list) and wall rows.

Threads own contiguous blocks of rows (particles are sorted by cell, so a block is a slab of
space). A pair (i, j > i) adds to j directly when j is in the same block and to the block's ghost
buffer otherwise; after the pass the ghost buffers are summed into f, t in a fixed order. Every
pair is computed once (Newton's third law) on any thread count, and the result is deterministic
for a given thread count (static blocks, fixed summation order). Blocks split the neighbour
slots evenly (`plan_blocks`).

`step_forces` runs a step's integration first half and this pass in one parallel region
(threads >= 2; `sync.barrier` between the drift and the forces), so a step pays one region
start and join instead of two (docs/performance.md, "one parallel region per step").
"""
from __future__ import annotations

import numpy as np

from .._jit import njit_inline, njit_serial, pjit, pjit_twin, prange
from .contact import add_row, add_to_i, pair_contact
from .crush_law import pair_hits
from .integrate import kick_kick_drift_rows, largest
from .sync import POISON, barrier
from .walls import wall_row


def plan_blocks(rowptr: np.ndarray, nbr: np.ndarray, nblocks: int):
    """Block bounds (nblocks + 1) splitting the slots evenly, and each block's ghost window:
    goff (nblocks + 1, prefix offsets into the ghost buffer); block c's ghost rows are
    bounds[c+1] .. bounds[c+1] + glen[c] - 1."""
    n = rowptr.size - 1
    targets = np.linspace(0, rowptr[-1], nblocks + 1)
    bounds = np.searchsorted(rowptr, targets).astype(np.int64)
    bounds[0] = 0
    bounds[-1] = n
    bounds = np.maximum.accumulate(np.minimum(bounds, n))
    glen = np.zeros(nblocks, dtype=np.int64)
    for c in range(nblocks):
        a, b = rowptr[bounds[c]], rowptr[bounds[c + 1]]
        if b > a:
            glen[c] = max(int(nbr[a:b].max()) + 1 - int(bounds[c + 1]), 0)
    goff = np.zeros(nblocks + 1, dtype=np.int64)
    np.cumsum(glen, out=goff[1:])
    return bounds, goff


@njit_inline
def block_forces(c, x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr,
                 wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t, scan, fc, ereal, hit,
                 gh):
    """Block c of the force pass: overwrite f, t of its rows and its ghost rows with the pair
    and static-wall forces of its rows (module docstring). With a crushing rule's arrays
    (scan: a constant at each call site, so the pass without it compiles without its code)
    the rule's per-step collision scan runs in the same pass:
    hit[i] = max(hit[i], ratio) of every touching contact that began within this step
    (`crush_law.pair_hits`, and `crush_law.wall_hit` in `walls.wall_row`; crushing force fc
    and real moduli ereal per sphere and material pair), j's ratios of other blocks through the
    ghost maxima gh."""
    lo = bounds[c]
    hi = bounds[c + 1]
    g0 = goff[c]
    for i in range(lo, hi):
        for d in range(3):
            f[i, d] = 0.0
            t[i, d] = 0.0
    for q in range(goff[c], goff[c + 1]):
        for d in range(3):
            gf[q, d] = 0.0
            gt[q, d] = 0.0
        if scan:
            gh[q] = 0.0
    for i in range(lo, hi):
        ri = r[i]
        fx = fy = fz = tx = ty = tz = 0.0
        for k in range(rowptr[i], rowptr[i + 1]):
            j = nbr[k]
            on, F0, F1, F2, c0, c1, c2, M0, M1, M2 = pair_contact(
                i, j, k, x, v, w, r, m, mat, hist, ptab, rolling, dt)
            if not on:
                if touch[k]:
                    for q in range(hist.shape[1]):
                        hist[k, q] = 0.0
                    touch[k] = 0
                continue
            touch[k] = 1
            fx, fy, fz, tx, ty, tz = add_to_i(fx, fy, fz, tx, ty, tz, ri, F0, F1, F2,
                                              c0, c1, c2, M0, M1, M2)
            rj = r[j]
            hj = 0.0
            if scan:
                dx = x[i, 0] - x[j, 0]
                dy = x[i, 1] - x[j, 1]
                dz = x[i, 2] - x[j, 2]
                h_i, hj = pair_hits(i, j, v, r, m, mat, ptab, ereal, fc, dt, dx, dy, dz,
                                    dx * dx + dy * dy + dz * dz)
                hit[i] = max(hit[i], h_i)
            if j < hi:
                f[j, 0] -= F0
                f[j, 1] -= F1
                f[j, 2] -= F2
                t[j, 0] += M0 - rj * c0
                t[j, 1] += M1 - rj * c1
                t[j, 2] += M2 - rj * c2
                if scan:
                    hit[j] = max(hit[j], hj)
            else:
                q = g0 + j - hi
                gf[q, 0] -= F0
                gf[q, 1] -= F1
                gf[q, 2] -= F2
                gt[q, 0] += M0 - rj * c0
                gt[q, 1] += M1 - rj * c1
                gt[q, 2] += M2 - rj * c2
                if scan:
                    gh[q] = max(gh[q], hj)
        add_row(f, t, i, fx, fy, fz, tx, ty, tz)
        # static walls of row i (planes, cylinders)
        if wrowptr[i + 1] > wrowptr[i]:
            fx, fy, fz, tx, ty, tz = wall_row(i, x, v, w, r, m, mat, planes, cylinders,
                                              ptab, rolling, dt, wrowptr, wnbr, whist, scan,
                                              fc, ereal, hit)
            add_row(f, t, i, fx, fy, fz, tx, ty, tz)


@njit_inline
def add_ghosts(bounds, goff, gf, gt, f, t, scan, hit, gh):
    """Sum the ghost buffers into f, t in block order (after every block has run); with the
    collision scan, the ghost hit maxima into hit."""
    for c in range(bounds.shape[0] - 1):
        hi = bounds[c + 1]
        for q in range(goff[c + 1] - goff[c]):
            j = hi + q
            for d in range(3):
                f[j, d] += gf[goff[c] + q, d]
                t[j, d] += gt[goff[c] + q, d]
            if scan:
                hit[j] = max(hit[j], gh[goff[c] + q])


@njit_inline
def _pass(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr, wnbr, whist,
          ptab, rolling, dt, bounds, goff, gf, gt, f, t, scan, fc, ereal, hit, gh):
    for c in prange(bounds.shape[0] - 1):
        block_forces(c, x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders,
                     wrowptr, wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t, scan,
                     fc, ereal, hit, gh)
    add_ghosts(bounds, goff, gf, gt, f, t, scan, hit, gh)


@pjit_twin
def contact_forces(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr,
                   wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t):
    """Overwrite f, t with all pair and static-wall contact forces and torques.
    touch[k] = 1 marks a slot whose history may be non-zero: open slots with touch 0 skip the
    history entirely (most listed pairs do not touch; this saves a cache line per slot)."""
    _pass(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr, wnbr, whist,
          ptab, rolling, dt, bounds, goff, gf, gt, f, t, False, r, gf, r, r)


@pjit_twin
def contact_forces_scan(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders,
                        wrowptr, wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t, fc,
                        ereal, hit, gh):
    """`contact_forces` with a crushing rule's per-step collision scan in the same pass
    (`block_forces`; fc, ereal, hit in the current order, gh the ghost maxima, one per ghost
    row). A kernel of its own so the pass without the scan carries none of its code (the
    runtime flag cost the box_settle pass ~10 % on one thread)."""
    _pass(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr, wnbr, whist,
          ptab, rolling, dt, bounds, goff, gf, gt, f, t, True, fc, ereal, hit, gh)


@njit_serial
def kick_and_forces(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr,
                    wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t, inv_m, inv_i,
                    g0, g1, g2, x0, lim2):
    """The one-region step on one block (one thread), serial: the pending second half and this
    step's first half of every row (`integrate.kick_kick_drift_rows`), then, if no particle
    has moved more than sqrt(lim2) since the last neighbour build, the force pass
    (`contact_forces`). Returns the largest squared displacement (the forces were computed iff
    it is <= lim2). The same bits as `integrate.second_then_first` followed by
    `contact_forces`, in one call instead of two (a kernel call costs ~1 us of dispatch and
    argument building on this scene size; docs/performance.md, session 13)."""
    best = kick_kick_drift_rows(0, x.shape[0], x, v, w, f, t, inv_m, inv_i, g0, g1, g2, dt, x0)
    if best > lim2:
        return best
    _pass(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr, wnbr, whist,
          ptab, rolling, dt, bounds, goff, gf, gt, f, t, False, r, gf, r, r)
    return best


@njit_serial
def kick_and_forces_scan(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders,
                         wrowptr, wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t, fc,
                         ereal, hit, gh, inv_m, inv_i, g0, g1, g2, x0, lim2):
    """`kick_and_forces` with the crushing rule's per-step collision scan in the force pass
    (`contact_forces_scan`). Written out twice, as `step_forces`: a shared inlined body holding
    `_pass` fails with numba's "calling a closure with *args" in a fresh process (it compiled
    in one where the other kernels had compiled first)."""
    best = kick_kick_drift_rows(0, x.shape[0], x, v, w, f, t, inv_m, inv_i, g0, g1, g2, dt, x0)
    if best > lim2:
        return best
    _pass(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr, wnbr, whist,
          ptab, rolling, dt, bounds, goff, gf, gt, f, t, True, fc, ereal, hit, gh)
    return best


@pjit
def step_forces(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr,
                wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t,
                inv_m, inv_i, g0, g1, g2, x0, lim2, sync, part, ts, spin, max_waits, out):
    """One parallel region for a step's first half and its forces (threads >= 2): each block
    kicks twice and drifts its rows (`integrate.kick_kick_drift_rows`: the pending second half
    and this step's first half), waits at `sync.barrier` for every block, and, if no particle
    has moved more than sqrt(lim2) since the last neighbour build, runs `block_forces`; then
    the ghosts are summed. out[0] = the largest squared displacement, out[1] = 1 if the forces
    were computed, 0 if not (a rebuild is due, or the barrier failed: `sync.failed(sync)`);
    the drift is done either way. sync (int32[2]) is zeroed here; part (float64[nblocks]) is
    scratch. Needs at least as many threads as blocks (else the barrier times out after
    max_waits x ts and the forces are left to the caller)."""
    nb = bounds.shape[0] - 1
    sync[0] = 0
    sync[1] = 0
    for c in prange(nb):
        part[c] = kick_kick_drift_rows(bounds[c], bounds[c + 1], x, v, w, f, t, inv_m, inv_i,
                                       g0, g1, g2, dt, x0)
        if not barrier(sync, nb, ts, spin, max_waits):
            continue
        if largest(part) > lim2:
            continue
        block_forces(c, x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders,
                     wrowptr, wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t, False,
                     r, gf, r, r)
    best = largest(part)
    out[0] = best
    if best > lim2 or sync[0] >= POISON:
        out[1] = 0.0
        return
    add_ghosts(bounds, goff, gf, gt, f, t, False, r, r)
    out[1] = 1.0


@pjit
def step_forces_scan(x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders, wrowptr,
                     wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t, fc, ereal, hit,
                     gh, inv_m, inv_i, g0, g1, g2, x0, lim2, sync, part, ts, spin, max_waits,
                     out):
    """`step_forces` with a crushing rule's per-step collision scan in its force pass
    (`contact_forces_scan`; the same loop with the scan compiled in - written twice because an
    inlined helper holding the prange loop does not compile: numba refuses "calling a closure
    with *args" for it)."""
    nb = bounds.shape[0] - 1
    sync[0] = 0
    sync[1] = 0
    for c in prange(nb):
        part[c] = kick_kick_drift_rows(bounds[c], bounds[c + 1], x, v, w, f, t, inv_m, inv_i,
                                       g0, g1, g2, dt, x0)
        if not barrier(sync, nb, ts, spin, max_waits):
            continue
        if largest(part) > lim2:
            continue
        block_forces(c, x, v, w, r, m, mat, rowptr, nbr, hist, touch, planes, cylinders,
                     wrowptr, wnbr, whist, ptab, rolling, dt, bounds, goff, gf, gt, f, t, True,
                     fc, ereal, hit, gh)
    best = largest(part)
    out[0] = best
    if best > lim2 or sync[0] >= POISON:
        out[1] = 0.0
        return
    add_ghosts(bounds, goff, gf, gt, f, t, True, hit, gh)
    out[1] = 1.0
