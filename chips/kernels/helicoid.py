"""The helicoid faces of the auger's flight (numba kernels, called by `chips.kernels.auger`).

Closest point on a helicoid face z = z0 + b phi (right-handed), rho in [rho_lo, rho_hi]. For a
point P = (r_p, theta_p, z_p), one turn k of the face (phi = theta_p + 2 pi k + u, |u| <= pi) and
w = z_p - z0 - b (theta_p + 2 pi k), the squared distance is

    D^2(rho, u) = rho^2 + r_p^2 - 2 rho r_p cos u + (b u - w)^2.

For fixed u the best rho is rho*(u) = clamp(r_p cos u, rho_lo, rho_hi) and
G(u) = (rho* - r_p cos u)^2 + r_p^2 sin^2 u + (b u - w)^2. The 1-D stationarity condition is

    f(u) = G'(u) / 2 = rho*(u) r_p sin u + b^2 u - b w = 0.

For w >= 0 the minimiser lies in [0, min(w/b, pi)] (G falls on [-pi, 0] and rises on
[w/b, pi]); f is concave on [0, u_c] and on [u_c, pi] (u_c: r_p cos u_c = rho_lo), its maxima
on each piece are closed-form (cos 2u = -b^2/r_p^2, cos u = -b^2/(rho_lo r_p)), so each piece has
at most one sign change - to + (a local minimum of G), found by Newton from the left end, which
on a concave increasing function converges monotonically; a bisection guard keeps the iterate in
the bracket. The candidates (piece ends where G can have a minimum, the roots) are compared by
G: the result is the global minimum over the window, to the Newton stop |du| <= TOL_U. Turns are
visited outward from the nearest one (in z) and stopped by the exact bounds
|b u - w| >= |w| - b pi and G >= A((|w| - cut)/b). The derivation (and why each bound holds) is
in docs/chips_auger.md; the helicoid's parametrisation and normal (b sin phi, -b cos phi, rho)
are the textbook ones (do Carmo, Differential Geometry of Curves and Surfaces, 1976, s2-5).
"""
from __future__ import annotations

import math

from .._jit import njit

TOL_U = 1e-9  #: Newton stops at a step |du| below this (rad); the error left is ~K du^2
MAX_ITER = 60
BIG = 1e300  #: squared distance of "no point found yet"
_TWO_PI = 2.0 * math.pi


@njit
def _face_f(u, rp, w, b, rlo, rhi):
    """f = G'/2 and its derivative (one-sided at the clamp kinks)."""
    f, df, _, _ = _face_fcs(u, rp, w, b, rlo, rhi)
    return f, df


@njit
def _face_G(u, rp, w, b, rlo, rhi):
    """Squared distance G(u) with the best rho, and that rho."""
    return _G_cs(u, math.cos(u), math.sin(u), rp, w, b, rlo, rhi)


@njit
def _face_fcs(u, rp, w, b, rlo, rhi):
    """f, f' and cos u, sin u at u."""
    cu = math.cos(u)
    su = math.sin(u)
    c = rp * cu
    if c > rhi:
        rho = rhi
        df = rhi * c + b * b
    elif c < rlo:
        rho = rlo
        df = rlo * c + b * b
    else:
        rho = c
        df = c * c - (rp * su) ** 2 + b * b
    return rho * rp * su + b * b * u - b * w, df, cu, su


@njit
def _G_cs(u, cu, su, rp, w, b, rlo, rhi):
    """G(u) and rho*(u) from precomputed cos u, sin u."""
    c = rp * cu
    rho = c
    if rho > rhi:
        rho = rhi
    elif rho < rlo:
        rho = rlo
    return (rho - c) ** 2 + (rp * su) ** 2 + (b * u - w) ** 2, rho


@njit
def _face_root(al, be, fal, dfal, rp, w, b, rlo, rhi):
    """Root of f on [al, be] where f(al) < 0 <= f(be), f increasing and concave: Newton from
    the left (monotone: on a concave function the tangent lies above the graph, so no iterate
    passes the root), guarded by bisection against round-off. Returns (u, G(u), rho*(u))."""
    lo = al
    hi = be
    x = al
    fx = fal
    dfx = dfal
    cu = 1.0
    su = 0.0
    for _ in range(MAX_ITER):
        if dfx > 0.0:
            xn = x - fx / dfx
        else:
            xn = 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        fn, dfn, cu, su = _face_fcs(xn, rp, w, b, rlo, rhi)
        step = xn - x
        x = xn
        if fn < 0.0:
            lo = xn
        elif fn > 0.0:
            hi = xn
        else:
            break
        if abs(step) <= TOL_U or hi - lo <= TOL_U:
            break
        fx = fn
        dfx = dfn
    G, rho = _G_cs(x, cu, su, rp, w, b, rlo, rhi)
    return x, G, rho


@njit
def _piece_max(al, be, piece, rp, b, rlo, rhi):
    """Maximiser of f on the concave piece [al, be] (closed form, clamped):
    piece 1 (u <= u_c): f' = 0 at cos 2u = -b^2/r_p^2, f' > 0 where rho* = rho_hi;
    piece 2 (u >= u_c, rho* = rho_lo): f' = 0 at cos u = -b^2/(rho_lo r_p)."""
    b2 = b * b
    if piece == 1:
        q = -b2 / (rp * rp)
        if q < -1.0:
            q = -1.0
        m = 0.5 * math.acos(q)
        uo = math.acos(rhi / rp) if rp > rhi else 0.0
        if m < uo:
            m = uo
    else:
        if rlo * rp > b2:
            m = math.acos(-b2 / (rlo * rp))
        else:
            m = math.pi
    if m < al:
        m = al
    if m > be:
        m = be
    return m


@njit
def _piece(al, be, fal, dfal, fbe, piece, rp, wp, b, rlo, rhi, bestG, bestu, bestrho):
    """Fold the local minima of G on one concave piece [al, be] of f into the best so far.

    f concave: its sign pattern on the piece is a sub-sequence of (-, +, -), so the minima of G
    are al (if f(al) >= 0), the - to + root, and be (if f(be) <= 0)."""
    if fal >= 0.0:
        G, rho = _face_G(al, rp, wp, b, rlo, rhi)
        if G < bestG:
            bestG = G
            bestu = al
            bestrho = rho
    else:
        hi = be
        fhi = fbe
        if fbe < 0.0:
            hi = _piece_max(al, be, piece, rp, b, rlo, rhi)
            fhi, _ = _face_f(hi, rp, wp, b, rlo, rhi)
        if fhi >= 0.0:
            if fhi > 0.0:
                ur, G, rho = _face_root(al, hi, fal, dfal, rp, wp, b, rlo, rhi)
            else:
                ur = hi
                G, rho = _face_G(ur, rp, wp, b, rlo, rhi)
            if G < bestG:
                bestG = G
                bestu = ur
                bestrho = rho
    if fbe <= 0.0:
        G, rho = _face_G(be, rp, wp, b, rlo, rhi)
        if G < bestG:
            bestG = G
            bestu = be
            bestrho = rho
    return bestG, bestu, bestrho


@njit
def _face_window(rp, w, b, rlo, rhi, lo, hi):
    """Global minimum of G over u in [lo, hi] (a sub-window of one turn, |u| <= pi).

    Returns (G, u, rho)."""
    if w < 0.0:
        sg = -1.0
        wp = -w
        lo2 = -hi
        hi2 = -lo
    else:
        sg = 1.0
        wp = w
        lo2 = lo
        hi2 = hi
    W = wp / b
    if W > math.pi:
        W = math.pi
    if hi2 <= 0.0 or lo2 >= W:
        a = hi2 if hi2 <= 0.0 else lo2
        G, rho = _face_G(a, rp, wp, b, rlo, rhi)
        return G, sg * a, rho
    a = lo2 if lo2 > 0.0 else 0.0
    c = hi2 if hi2 < W else W
    if a == 0.0:  # f(0) = -b w, f'(0) = rho*(0) r_p + b^2
        fa = -b * wp
        r0 = rp if rp < rhi else rhi
        if r0 < rlo:
            r0 = rlo
        dfa = r0 * rp + b * b
    else:
        fa, dfa = _face_f(a, rp, wp, b, rlo, rhi)
    fc, _, cosc, _ = _face_fcs(c, rp, wp, b, rlo, rhi)
    bestG = BIG
    bestu = a
    bestrho = rlo
    # pieces: [0, u_c] (rho* = r_p cos u or rho_hi) and [u_c, pi] (rho* = rho_lo), with
    # r_p cos u_c = rho_lo; f is concave on each, with a convex kink at u_c
    if rp <= rlo:
        bestG, bestu, bestrho = _piece(a, c, fa, dfa, fc, 2, rp, wp, b, rlo, rhi,
                                       bestG, bestu, bestrho)
    elif rp * cosc >= rlo:
        bestG, bestu, bestrho = _piece(a, c, fa, dfa, fc, 1, rp, wp, b, rlo, rhi,
                                       bestG, bestu, bestrho)
    else:
        uc = math.acos(rlo / rp)
        if uc <= a:
            bestG, bestu, bestrho = _piece(a, c, fa, dfa, fc, 2, rp, wp, b, rlo, rhi,
                                           bestG, bestu, bestrho)
        else:
            fuc, dfuc = _face_f(uc, rp, wp, b, rlo, rhi)
            bestG, bestu, bestrho = _piece(a, uc, fa, dfa, fuc, 1, rp, wp, b, rlo, rhi,
                                           bestG, bestu, bestrho)
            # right-hand derivative at the kink (rho* = rho_lo side)
            dfuc = rlo * rlo + b * b
            bestG, bestu, bestrho = _piece(uc, c, fuc, dfuc, fc, 2, rp, wp, b, rlo, rhi,
                                           bestG, bestu, bestrho)
    return bestG, sg * bestu, bestrho


@njit
def _face_A(u, rp, rlo, rhi):
    """Radial part of G at u (nondecreasing in |u| on [0, pi])."""
    c = rp * math.cos(u)
    rho = c
    if rho > rhi:
        rho = rhi
    elif rho < rlo:
        rho = rlo
    return (rho - c) ** 2 + (rp * math.sin(u)) ** 2


@njit
def face_min(rp, thp, zp, z0, b, rlo, rhi, Phi, cut2):
    """Closest point on the right-handed helicoid patch z = z0 + b phi, phi in [0, Phi],
    rho in [rlo, rhi], among points with squared distance < cut2.

    Returns (G, phi, rho); G = cut2 and phi = rho = -1 when none is closer than sqrt(cut2)."""
    p = _TWO_PI * b
    kmin = math.ceil((-math.pi - thp) / _TWO_PI)
    kmax = math.floor((Phi - thp + math.pi) / _TWO_PI)
    k0 = math.floor((zp - z0 - b * thp) / p + 0.5)
    if k0 < kmin:
        k0 = kmin
    if k0 > kmax:
        k0 = kmax
    bestG = cut2
    bphi = -1.0
    brho = -1.0
    bpi = b * math.pi
    # visit turns outward from k0: direction +1 then -1; |w| grows monotonically in each
    # bounded loops: a non-finite point (garbage kmin/kmax) cannot hang the kernel
    nmax = int(Phi / _TWO_PI) + 3
    for d in range(2):
        step = 1 if d == 0 else -1
        k = k0 if d == 0 else k0 - 1
        for _ in range(nmax):
            if k < kmin or k > kmax:
                break
            ph0 = thp + _TWO_PI * k
            w = zp - z0 - b * ph0
            aw = abs(w)
            if aw > bpi and (aw - bpi) ** 2 >= bestG:
                break
            cut = math.sqrt(bestG)
            u0 = (aw - cut) / b
            skip = False
            if u0 > 0.0:
                if u0 >= math.pi:
                    skip = True
                elif _face_A(u0, rp, rlo, rhi) >= bestG:
                    skip = True
            if not skip:
                lo = -ph0
                if lo < -math.pi:
                    lo = -math.pi
                hi = Phi - ph0
                if hi > math.pi:
                    hi = math.pi
                if lo <= hi:
                    G, u, rho = _face_window(rp, w, b, rlo, rhi, lo, hi)
                    if G < bestG:
                        bestG = G
                        bphi = ph0 + u
                        brho = rho
            k += step
    return bestG, bphi, brho
