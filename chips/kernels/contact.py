"""Contact law of spheres, composed of named pieces (LIGGGHTS names), and the pair-force kernels.

Convention (LIGGGHTS/LAMMPS): for a contact of sphere i with partner j (a sphere or a wall),
e_n points from j to i, delta = r_i + r_j - |x_i - x_j| > 0 is the overlap, v_r = v_i - v_j
the relative velocity of the centres, v_n = v_r . e_n (< 0 approaching).

`hertz` (normal; Hertz 1882; damping of Tsuji et al. 1992 as in LIGGGHTS `model hertz`):
    S_n = 2 E* sqrt(R* delta),  k_n = 4/3 E* sqrt(R* delta),  S_t = k_t = 8 G* sqrt(R* delta)
    gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),  gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*)
    F_n = k_n delta - gamma_n v_n            (= 4/3 E* sqrt(R*) delta^1.5 + dashpot)
`history` (tangential; Mindlin 1949 stiffness, Cundall & Strack 1979 spring history):
    v_t = v_r - v_n e_n + e_n x (r_i w_i + r_j w_j)          (slip velocity at the contact)
    s  <- s + v_t dt, then s projected onto the tangent plane (s <- s - (s.e_n) e_n)
    F_t = -k_t s - gamma_t v_t, and if k_t |s| > mu |F_n|: F_t = -mu |F_n| s/|s|, s = -F_t/k_t
    torque on i: -r_i e_n x F_t, on j: -r_j e_n x F_t
`epsd2` (rolling; Iwashita & Oda 1998 elastic-plastic spring, the LIGGGHTS `epsd2` variant of
    Wensrich & Katterfeld 2012, Powder Technol. 217:409):
    w_r = w_i - w_j, tangential part w_t = w_r - (w_r.e_n) e_n, k_r = k_t R*^2
    M <- M + k_r w_t dt, capped at |M| <= mu_r |F_n| R*; torque on i: -M, on j: +M
`cdt` (rolling; constant directional torque, Zhou et al. 1999):
    M = mu_r |F_n| R* w_t/|w_t|; torque on i: -M, on j: +M   (no history)

The pieces and `sphere_contact` are inlined at the numba IR level (`njit_inline`): as plain
`njit` functions LLVM kept `sphere_contact` a real call at its four call sites (24 scalar
arguments, the 9-tuple returned through memory, the history array passed on); inlined, the
box_settle dense phase ran 1.17x as fast on one thread (docs/performance.md, session 9).

History per contact: 6 float64 in the neighbour-list slot: shear s (3) and rolling spring M (3),
both as seen from i; a slot whose spheres do not touch has zero history.
"""
from __future__ import annotations

import math

from .._jit import njit, njit_inline, pjit, prange

ROLL_OFF = 0
ROLL_EPSD2 = 1
ROLL_CDT = 2
ROLLING_CODES = {"off": ROLL_OFF, "epsd2": ROLL_EPSD2, "cdt": ROLL_CDT}

N_HIST = 6
SQRT_5_6 = math.sqrt(5.0 / 6.0)


@njit_inline
def hertz(delta, vn, r_eff, m_eff, e_star, g_star, beta):
    """Normal force F_n (positive = repulsive) and the tangential stiffness/damping (k_t, gamma_t)
    of the `hertz` model (module docstring)."""
    sq = math.sqrt(r_eff * delta)
    sn = 2.0 * e_star * sq
    kn = (4.0 / 3.0) * e_star * sq
    kt = 8.0 * g_star * sq
    gamman = -2.0 * SQRT_5_6 * beta * math.sqrt(sn * m_eff)
    gammat = -2.0 * SQRT_5_6 * beta * math.sqrt(kt * m_eff)
    fn = kn * delta - gamman * vn
    return fn, kt, gammat


@njit_inline
def history(hist, k, enx, eny, enz, vtx, vty, vtz, kt, gammat, mu, fn, dt):
    """Tangential force of the `history` model; updates the shear spring hist[k, 0:3]."""
    s0 = hist[k, 0] + vtx * dt
    s1 = hist[k, 1] + vty * dt
    s2 = hist[k, 2] + vtz * dt
    rsht = s0 * enx + s1 * eny + s2 * enz
    s0 -= rsht * enx
    s1 -= rsht * eny
    s2 -= rsht * enz
    ft0 = -kt * s0
    ft1 = -kt * s1
    ft2 = -kt * s2
    ft_shear2 = ft0 * ft0 + ft1 * ft1 + ft2 * ft2
    ffric = mu * abs(fn)
    if ft_shear2 > ffric * ffric:
        ft_shear = math.sqrt(ft_shear2)
        ratio = ffric / ft_shear
        ft0 *= ratio
        ft1 *= ratio
        ft2 *= ratio
        s0 = -ft0 / kt
        s1 = -ft1 / kt
        s2 = -ft2 / kt
    else:
        ft0 -= gammat * vtx
        ft1 -= gammat * vty
        ft2 -= gammat * vtz
    hist[k, 0] = s0
    hist[k, 1] = s1
    hist[k, 2] = s2
    return ft0, ft1, ft2


@njit_inline
def epsd2(hist, k, enx, eny, enz, wrx, wry, wrz, kt, r_eff, mur, fn, dt):
    """Rolling-resistance torque M of the `epsd2` model (torque on i is -M); updates
    hist[k, 3:6]."""
    wn = wrx * enx + wry * eny + wrz * enz
    kr = kt * r_eff * r_eff * dt
    m0 = hist[k, 3] + kr * (wrx - wn * enx)
    m1 = hist[k, 4] + kr * (wry - wn * eny)
    m2 = hist[k, 5] + kr * (wrz - wn * enz)
    mag2 = m0 * m0 + m1 * m1 + m2 * m2
    mmax = abs(fn) * r_eff * mur
    if mag2 > mmax * mmax:
        f = mmax / math.sqrt(mag2)
        m0 *= f
        m1 *= f
        m2 *= f
    hist[k, 3] = m0
    hist[k, 4] = m1
    hist[k, 5] = m2
    return m0, m1, m2


@njit_inline
def cdt(enx, eny, enz, wrx, wry, wrz, r_eff, mur, fn):
    """Rolling-resistance torque M of the `cdt` model (torque on i is -M)."""
    wn = wrx * enx + wry * eny + wrz * enz
    tx = wrx - wn * enx
    ty = wry - wn * eny
    tz = wrz - wn * enz
    mag = math.sqrt(tx * tx + ty * ty + tz * tz)
    if mag == 0.0:
        return 0.0, 0.0, 0.0
    f = mur * abs(fn) * r_eff / mag
    return f * tx, f * ty, f * tz


@njit_inline
def sphere_contact(hist, k, enx, eny, enz, delta, vrx, vry, vrz, wsx, wsy, wsz,
                   wrx, wry, wrz, r_eff, m_eff, e_star, g_star, beta, mu, mur, rolling, dt):
    """One contact: hertz + history + rolling. Returns (F on i (3), e_n x F_t (3), M (3)):
    the caller adds F to i and -F to j, -r_i (e_n x F_t) - M to the torque of i and
    -r_j (e_n x F_t) + M to j. `ws` = r_i w_i + r_j w_j, `wr` = w_i - w_j."""
    vn = vrx * enx + vry * eny + vrz * enz
    fn, kt, gammat = hertz(delta, vn, r_eff, m_eff, e_star, g_star, beta)
    # slip velocity v_t = v_r - v_n e_n + e_n x ws
    vtx = vrx - vn * enx + (eny * wsz - enz * wsy)
    vty = vry - vn * eny + (enz * wsx - enx * wsz)
    vtz = vrz - vn * enz + (enx * wsy - eny * wsx)
    ft0, ft1, ft2 = history(hist, k, enx, eny, enz, vtx, vty, vtz, kt, gammat, mu, fn, dt)
    c0 = eny * ft2 - enz * ft1
    c1 = enz * ft0 - enx * ft2
    c2 = enx * ft1 - eny * ft0
    if rolling == ROLL_EPSD2:
        m0, m1, m2 = epsd2(hist, k, enx, eny, enz, wrx, wry, wrz, kt, r_eff, mur, fn, dt)
    elif rolling == ROLL_CDT:
        m0, m1, m2 = cdt(enx, eny, enz, wrx, wry, wrz, r_eff, mur, fn)
    else:
        m0 = 0.0
        m1 = 0.0
        m2 = 0.0
    return (fn * enx + ft0, fn * eny + ft1, fn * enz + ft2, c0, c1, c2, m0, m1, m2)


@njit_inline
def pair_contact(i, j, k, x, v, w, r, m, mat, hist, ptab, rolling, dt):
    """One listed pair: sphere i and its partner j in slot k of a neighbour list (full or half;
    the one pair-force computation of both list kernels). Returns (touching, then F on i (3),
    e_n x F_t (3), M (3) as `sphere_contact`); a pair that does not touch gives False and
    zeros and leaves the history of slot k to the caller."""
    d0 = x[i, 0] - x[j, 0]
    d1 = x[i, 1] - x[j, 1]
    d2 = x[i, 2] - x[j, 2]
    ri = r[i]
    rj = r[j]
    rsum = ri + rj
    dd = d0 * d0 + d1 * d1 + d2 * d2
    if dd >= rsum * rsum:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dist = math.sqrt(dd)
    inv = 1.0 / dist
    mi = m[i]
    mj = m[j]
    ai = mat[i]
    aj = mat[j]
    F0, F1, F2, c0, c1, c2, M0, M1, M2 = sphere_contact(
        hist, k, d0 * inv, d1 * inv, d2 * inv, rsum - dist,
        v[i, 0] - v[j, 0], v[i, 1] - v[j, 1], v[i, 2] - v[j, 2],
        ri * w[i, 0] + rj * w[j, 0], ri * w[i, 1] + rj * w[j, 1],
        ri * w[i, 2] + rj * w[j, 2],
        w[i, 0] - w[j, 0], w[i, 1] - w[j, 1], w[i, 2] - w[j, 2],
        ri * rj / rsum, mi * mj / (mi + mj),
        ptab[ai, aj, 0], ptab[ai, aj, 1], ptab[ai, aj, 2], ptab[ai, aj, 3],
        ptab[ai, aj, 4], rolling, dt)
    return True, F0, F1, F2, c0, c1, c2, M0, M1, M2


@njit_inline
def add_to_i(fx, fy, fz, tx, ty, tz, ri, F0, F1, F2, c0, c1, c2, M0, M1, M2):
    """The running force and torque sums on sphere i after one more contact of
    `sphere_contact`: F, and the torque -r_i (e_n x F_t) - M."""
    return (fx + F0, fy + F1, fz + F2,
            tx - (ri * c0 + M0), ty - (ri * c1 + M1), tz - (ri * c2 + M2))


@njit_inline
def add_row(f, t, i, fx, fy, fz, tx, ty, tz):
    """f[i] += (fx, fy, fz), t[i] += (tx, ty, tz)."""
    f[i, 0] += fx
    f[i, 1] += fy
    f[i, 2] += fz
    t[i, 0] += tx
    t[i, 1] += ty
    t[i, 2] += tz


@njit
def clear_history(hist, k):
    if (hist[k, 0] != 0.0 or hist[k, 1] != 0.0 or hist[k, 2] != 0.0 or hist[k, 3] != 0.0
            or hist[k, 4] != 0.0 or hist[k, 5] != 0.0):
        for c in range(N_HIST):
            hist[k, c] = 0.0


@pjit
def pair_forces_full(x, v, w, r, m, mat, rowptr, nbr, hist, ptab, rolling, dt, f, t):
    """Pair forces from a full neighbour list (each pair in both rows), threads over particles:
    each thread writes only its own rows, no atomics. Overwrites f and t. (The engine's default
    is the half list of `forces.contact_forces`; this is the measured alternative.)"""
    n = x.shape[0]
    for i in prange(n):
        ri = r[i]
        fx = fy = fz = tx = ty = tz = 0.0
        for k in range(rowptr[i], rowptr[i + 1]):
            on, F0, F1, F2, c0, c1, c2, M0, M1, M2 = pair_contact(
                i, nbr[k], k, x, v, w, r, m, mat, hist, ptab, rolling, dt)
            if not on:
                clear_history(hist, k)
                continue
            fx, fy, fz, tx, ty, tz = add_to_i(fx, fy, fz, tx, ty, tz, ri, F0, F1, F2,
                                              c0, c1, c2, M0, M1, M2)
        f[i, 0] = fx
        f[i, 1] = fy
        f[i, 2] = fz
        t[i, 0] = tx
        t[i, 1] = ty
        t[i, 2] = tz

