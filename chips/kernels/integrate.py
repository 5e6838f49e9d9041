"""Velocity-Verlet integration of sphere translation and rotation (LIGGGHTS `fix nve/sphere`;
Allen & Tildesley 1987 s3.2):

    first half:  v += dt/2 (F/m + g);  x += dt v;  w += dt/2 T/I
    (forces at the new positions)
    second half: v += dt/2 (F/m + g);  w += dt/2 T/I

with I = 2/5 m r^2 for a solid sphere. Second order in dt; symplectic for conservative forces,
so an elastic system's energy error stays bounded and falls as dt^2 (tests/chips/test_energy.py).
The kernels use fastmath without reassociation and without fused multiply-adds (`pjit_strict`),
so splitting or fusing the kicks (`second_then_first`) gives the same bits - needed for restart ==
continuous - and so do the serial twins (`.serial`, one thread) and the per-block rows of the
one-region step (`kick_kick_drift_rows`). The reductions go through `part`, a scratch array of
N_CHUNKS the caller owns (a serial twin must not allocate).
Orientations of spheres are not needed (isotropic); clumps will add quaternions.
"""
from __future__ import annotations

from .._jit import njit, njit_inline, njit_strict, pjit_strict_twin, prange

N_CHUNKS = 16  # fixed chunking of reductions: deterministic for any thread count


@njit_inline
def largest(part):
    """max(part) of squared displacements (all >= 0) as a loop: `ndarray.max` goes through an
    iterator that allocates, which a serial twin compiled without reference counting refuses
    (also the one-region step's max over its blocks, `kernels.forces`)."""
    best = 0.0
    for q in range(part.shape[0]):
        if part[q] > best:
            best = part[q]
    return best


@pjit_strict_twin
def first_half(x, v, w, f, t, inv_m, inv_i, g0, g1, g2, dt, x0, part, out_max_disp2):
    """Kick + drift; out_max_disp2[0] = max_i |x_i - x0_i|^2 (x0 = positions at the last
    neighbour build; part: scratch of N_CHUNKS)."""
    n = x.shape[0]
    h = 0.5 * dt
    size = (n + N_CHUNKS - 1) // N_CHUNKS
    for c in prange(N_CHUNKS):
        best = 0.0
        for i in range(c * size, min(n, (c + 1) * size)):
            im = inv_m[i]
            ii = inv_i[i]
            v0 = v[i, 0] + h * (f[i, 0] * im + g0)
            v1 = v[i, 1] + h * (f[i, 1] * im + g1)
            v2 = v[i, 2] + h * (f[i, 2] * im + g2)
            v[i, 0] = v0
            v[i, 1] = v1
            v[i, 2] = v2
            x[i, 0] += dt * v0
            x[i, 1] += dt * v1
            x[i, 2] += dt * v2
            w[i, 0] += h * t[i, 0] * ii
            w[i, 1] += h * t[i, 1] * ii
            w[i, 2] += h * t[i, 2] * ii
            d0 = x[i, 0] - x0[i, 0]
            d1 = x[i, 1] - x0[i, 1]
            d2 = x[i, 2] - x0[i, 2]
            dd = d0 * d0 + d1 * d1 + d2 * d2
            if dd > best:
                best = dd
        part[c] = best
    out_max_disp2[0] = largest(part)


@pjit_strict_twin
def second_half(v, w, f, t, inv_m, inv_i, g0, g1, g2, dt):
    """Kick with the new forces."""
    n = v.shape[0]
    h = 0.5 * dt
    for i in prange(n):
        im = inv_m[i]
        ii = inv_i[i]
        v[i, 0] += h * (f[i, 0] * im + g0)
        v[i, 1] += h * (f[i, 1] * im + g1)
        v[i, 2] += h * (f[i, 2] * im + g2)
        w[i, 0] += h * t[i, 0] * ii
        w[i, 1] += h * t[i, 1] * ii
        w[i, 2] += h * t[i, 2] * ii


@njit
def kinetic_energy(v, w, m, inertia):
    """(translational, rotational) kinetic energy, summed in index order (deterministic)."""
    et = 0.0
    er = 0.0
    for i in range(v.shape[0]):
        et += m[i] * (v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2])
        er += inertia[i] * (w[i, 0] * w[i, 0] + w[i, 1] * w[i, 1] + w[i, 2] * w[i, 2])
    return 0.5 * et, 0.5 * er


@pjit_strict_twin
def second_then_first(x, v, w, f, t, inv_m, inv_i, g0, g1, g2, dt, x0, part, out_max_disp2):
    """`second_half` of one step fused with `first_half` of the next (one pass over memory),
    chunk by chunk (`kick_kick_drift_rows`). The two half kicks are applied one after the
    other, as in the unfused pair of kernels, so the result is the same to the bit (the
    integrate kernels allow neither reassociation nor contraction)."""
    n = x.shape[0]
    size = (n + N_CHUNKS - 1) // N_CHUNKS
    for c in prange(N_CHUNKS):
        part[c] = kick_kick_drift_rows(min(n, c * size), min(n, (c + 1) * size), x, v, w, f, t,
                                       inv_m, inv_i, g0, g1, g2, dt, x0)
    out_max_disp2[0] = largest(part)


@njit_strict
def kick_kick_drift_rows(lo, hi, x, v, w, f, t, inv_m, inv_i, g0, g1, g2, dt, x0):
    """The kicks and drift of `second_then_first` for the rows lo..hi-1 (its chunks, and one
    block of the one-region step, `kernels.forces.step_forces`); returns their max
    |x_i - x0_i|^2 (0 for no rows)."""
    h = 0.5 * dt
    best = 0.0
    for i in range(lo, hi):
        im = inv_m[i]
        ii = inv_i[i]
        a0 = f[i, 0] * im + g0
        a1 = f[i, 1] * im + g1
        a2 = f[i, 2] * im + g2
        v0 = v[i, 0] + h * a0
        v1 = v[i, 1] + h * a1
        v2 = v[i, 2] + h * a2
        v0 = v0 + h * a0
        v1 = v1 + h * a1
        v2 = v2 + h * a2
        v[i, 0] = v0
        v[i, 1] = v1
        v[i, 2] = v2
        x[i, 0] += dt * v0
        x[i, 1] += dt * v1
        x[i, 2] += dt * v2
        w0 = w[i, 0] + h * t[i, 0] * ii
        w1 = w[i, 1] + h * t[i, 1] * ii
        w2 = w[i, 2] + h * t[i, 2] * ii
        w[i, 0] = w0 + h * t[i, 0] * ii
        w[i, 1] = w1 + h * t[i, 1] * ii
        w[i, 2] = w2 + h * t[i, 2] * ii
        d0 = x[i, 0] - x0[i, 0]
        d1 = x[i, 1] - x0[i, 1]
        d2 = x[i, 2] - x0[i, 2]
        dd = d0 * d0 + d1 * d1 + d2 * d2
        if dd > best:
            best = dd
    return best


@njit
def max_displacement2(x, x0):
    """max_i |x_i - x0_i|^2 (serial; the clump engine's rebuild criterion)."""
    best = 0.0
    for i in range(x.shape[0]):
        d = (x[i, 0] - x0[i, 0]) ** 2 + (x[i, 1] - x0[i, 1]) ** 2 + (x[i, 2] - x0[i, 2]) ** 2
        if d > best:
            best = d
    return best


@njit
def hold_at_rest(idx, m, g, f, t):
    """f_i = -m_i g, t_i = 0 for the spheres idx: the force that cancels gravity in the kicks
    above, so a sphere at rest stays at rest (`chips.sink.Sink`; compiled: as numpy fancy
    indexing it cost 7-14 us a step, 30-200 parked spheres, docs/performance.md)."""
    for k in range(idx.shape[0]):
        i = idx[k]
        f[i, 0] = -m[i] * g[0]
        f[i, 1] = -m[i] * g[1]
        f[i, 2] = -m[i] * g[2]
        t[i, 0] = 0.0
        t[i, 1] = 0.0
        t[i, 2] = 0.0
