"""Rigid three-sphere clumps: mass, centre of mass and inertia from the UNION volume.

Moments of a solid B (density rho):  V = int_B dV,  S = int_B x dV,  Q = int_B x x^T dV;
centre of mass c = S / V, inertia about c:  I = rho (tr(Q_c) 1 - Q_c),  Q_c = Q - V c c^T.

Union of three balls by inclusion-exclusion (all moments are additive over disjoint pieces):

    M(B1 u B2 u B3) = sum_i M(B_i) - sum_{i<j} M(B_i n B_j) + M(B1 n B2 n B3)

* ball (radius R, centre x0): V = 4/3 pi R^3, S = V x0, Q = V x0 x0^T + (4 pi R^5 / 15) 1.
* lens B_i n B_j (centres d apart, d < R_i + R_j): two spherical caps cut by the radical plane
  at a_i = (d^2 + R_i^2 - R_j^2) / (2 d) from x_i. A cap {a <= xi <= R} of a ball (xi the
  coordinate along the unit axis u from its centre) has, with rho^2 = R^2 - xi^2,
      V = pi int rho^2 dxi,  S_u = pi int xi rho^2 dxi,
      Q_uu = pi int xi^2 rho^2 dxi,  Q_tt = (pi/4) int rho^4 dxi   (each transverse axis),
  polynomials in xi integrated exactly (Harris & Stocker 1998, Handbook of Mathematics and
  Computational Science, s4.8 for V; the others by the same disk slicing).
  d <= |R_i - R_j|: the lens is the smaller ball.
* triple region T = B1 n B2 n B3:
  - empty: it is empty iff no point lies in all three balls; for centres in a plane the
    deepest candidate is the radical centre p (equal power r_i^2 - |p - x_i|^2 = P for all i):
    T is empty iff P <= 0 or the pairwise test fails. Collinear centres: T is empty iff the
    outer pair does not overlap.
  - contained: if a lens B_j n B_k lies inside the third ball, T = that lens (exact). For a
    COLLINEAR clump of equal spheres with spacing s < R the outer lens lies inside the middle
    ball (any x in both outer balls has |x - x_mid|^2 <= R^2 - s^2), so collinear clumps are
    always exact.
  - otherwise (triangular clumps with spacing s <= sqrt(3) R for equal spheres) T is convex
    and symmetric about the plane of the centres; its half-height above a point p of that
    plane is h(p) = min_i sqrt(R_i^2 - |p - x_i|^2), so
        V = int 2h dA, S = int p 2h dA, Q_pp = int p p^T 2h dA, Q_zz = int 2h^3/3 dA
    evaluated in polar coordinates about the radical centre: radial Gauss-Legendre between the
    kinks of the min (radical lines, linear in the radius), sqrt endpoint removed by the
    substitution rho = b - (b - a) t^2, trapezoid in angle (second order: the integrand has
    kinks in angle). Relative error of the clump moments < 1e-6 at the default resolution
    (1440 angles x 24 points; measured 1.2e-7 to 3e-7 against 4x the resolution)
    (tests/chips/test_clumps.py checks it against an analytic limit and a Monte-Carlo integral).

Naive sum of spheres (what a clump without overlap correction would use): V = sum V_i, I = sum
(2/5 m_i R_i^2 + parallel axis). `ClumpProperties.naive_error` reports its relative error.

Shapes (`three_sphere_clump`): equal spheres of radius r, centre spacing s = `spacing` * r
(0 < spacing <= 2; 2 = touching), arranged "line" (collinear along x) or "triangle"
(equilateral, in the x-y plane). r is chosen so that the union volume equals pi d_eq^3 / 6.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SHAPES = ("line", "triangle")


@dataclass(frozen=True)
class Moments:
    """Zeroth, first and second volume moments of a solid (about the frame origin)."""

    volume: float
    first: np.ndarray   # (3,)
    second: np.ndarray  # (3, 3)

    def __add__(self, o):
        return Moments(self.volume + o.volume, self.first + o.first, self.second + o.second)

    def __sub__(self, o):
        return Moments(self.volume - o.volume, self.first - o.first, self.second - o.second)

    def __mul__(self, f: float):
        return Moments(self.volume * f, self.first * f, self.second * f)

    @staticmethod
    def zero():
        return Moments(0.0, np.zeros(3), np.zeros((3, 3)))


def ball_moments(centre, radius: float) -> Moments:
    """Moments of a ball (module docstring)."""
    c = np.asarray(centre, dtype=float)
    v = 4.0 / 3.0 * math.pi * radius ** 3
    return Moments(v, v * c, v * np.outer(c, c) + (4.0 * math.pi * radius ** 5 / 15.0) * np.eye(3))


def _cap_local(radius: float, a: float):
    """(V, S_u, Q_uu, Q_tt) of the cap a <= xi <= R (exact polynomial integrals)."""
    r2 = radius * radius

    def F(x):  # antiderivatives at x
        v = r2 * x - x ** 3 / 3.0
        s = r2 * x ** 2 / 2.0 - x ** 4 / 4.0
        quu = r2 * x ** 3 / 3.0 - x ** 5 / 5.0
        qtt = r2 * r2 * x - 2.0 * r2 * x ** 3 / 3.0 + x ** 5 / 5.0
        return np.array([v, s, quu, qtt / 4.0])

    return math.pi * (F(radius) - F(a))


def cap_moments(centre, radius: float, axis, a: float) -> Moments:
    """Moments of the cap {x : (x - centre).axis >= a} of a ball (|axis| = 1)."""
    c = np.asarray(centre, dtype=float)
    u = np.asarray(axis, dtype=float)
    v, su, quu, qtt = _cap_local(radius, a)
    s_loc = su * u
    q_loc = quu * np.outer(u, u) + qtt * (np.eye(3) - np.outer(u, u))
    return Moments(v, v * c + s_loc, v * np.outer(c, c) + np.outer(c, s_loc)
                   + np.outer(s_loc, c) + q_loc)


def lens_moments(c1, r1: float, c2, r2: float) -> Moments:
    """Moments of the intersection of two balls (module docstring)."""
    c1 = np.asarray(c1, dtype=float)
    c2 = np.asarray(c2, dtype=float)
    d = float(np.linalg.norm(c2 - c1))
    if d >= r1 + r2:
        return Moments.zero()
    if d <= abs(r1 - r2):
        return ball_moments(c1, r1) if r1 <= r2 else ball_moments(c2, r2)
    u = (c2 - c1) / d
    a1 = (d * d + r1 * r1 - r2 * r2) / (2.0 * d)
    a2 = d - a1
    return cap_moments(c1, r1, u, a1) + cap_moments(c2, r2, -u, a2)


def _gauss(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w  # on [0, 1]


def _ball_contains_lens(cj, rj, ck, rk, ci, ri, n=64) -> bool:
    """Whether lens B_j n B_k lies inside ball B_i: the farthest lens point from x_i lies on
    the lens boundary; check its two cap surfaces on a dense meridian set (the lens is
    axisymmetric, so the farthest point is in the plane of x_i and the lens axis)."""
    d = np.linalg.norm(ck - cj)
    u = (ck - cj) / d
    w = ci - cj - np.dot(ci - cj, u) * u
    nw = np.linalg.norm(w)
    e = w / nw if nw > 1e-300 else (np.array([1.0, 0, 0]) if abs(u[0]) < 0.9
                                    else np.array([0, 1.0, 0]))
    e = e - np.dot(e, u) * u
    e /= np.linalg.norm(e)
    aj = (d * d + rj * rj - rk * rk) / (2.0 * d)
    for c, r, a, ax in ((cj, rj, aj, u), (ck, rk, d - aj, -u)):
        t = np.linspace(-math.pi, math.pi, 8 * n + 1)
        pts = c + r * (np.cos(t)[:, None] * ax + np.sin(t)[:, None] * e)
        on = (pts - c) @ ax >= a
        if np.any(np.linalg.norm(pts[on] - ci, axis=1) > ri * (1.0 + 1e-12)):
            return False
    return True


def triple_moments(centres, radii, n_angle: int = 1440, n_gauss: int = 24) -> Moments:
    """Moments of B1 n B2 n B3 (module docstring: empty, contained or planar quadrature)."""
    c = np.asarray(centres, dtype=float)
    r = np.asarray(radii, dtype=float)
    for i, j in ((0, 1), (0, 2), (1, 2)):
        if np.linalg.norm(c[i] - c[j]) >= r[i] + r[j]:
            return Moments.zero()
    for i, j, k in ((0, 1, 2), (1, 0, 2), (2, 0, 1)):
        if _ball_contains_lens(c[j], r[j], c[k], r[k], c[i], r[i]):
            return lens_moments(c[j], r[j], c[k], r[k])
    # frame with origin at x_0, e1 along x_1 - x_0, e3 normal to the plane of the centres
    e1 = c[1] - c[0]
    e1 /= np.linalg.norm(e1)
    w = c[2] - c[0] - np.dot(c[2] - c[0], e1) * e1
    if np.linalg.norm(w) < 1e-12 * np.max(r):
        raise ValueError("collinear centres with a triple region not inside one ball: only"
                         " equal-radius collinear clumps are supported")
    e2 = w / np.linalg.norm(w)
    e3 = np.cross(e1, e2)
    R = np.stack([e1, e2, e3])  # rows: local axes
    p2 = (c - c[0]) @ R[:2].T   # (3, 2) centres in the plane
    # radical centre: |p - p_i|^2 - r_i^2 equal for all i -> 2 p.(p_i - p_0) = ...
    A = 2.0 * (p2[1:] - p2[0])
    b = (p2[1:] ** 2).sum(1) - (p2[0] ** 2).sum() - (r[1:] ** 2 - r[0] ** 2)
    p0 = np.linalg.solve(A, b)
    power = r ** 2 - ((p0 - p2) ** 2).sum(1)
    if np.min(power) <= 0.0:
        return Moments.zero()  # all powers are equal here; <= 0 means no common point
    tg, wg = _gauss(n_gauss)
    th = np.linspace(0.0, 2.0 * math.pi, n_angle, endpoint=False)
    dth = 2.0 * math.pi / n_angle
    vol = 0.0
    s = np.zeros(2)
    qpp = np.zeros((2, 2))
    qzz = 0.0
    for t in th:
        uvec = np.array([math.cos(t), math.sin(t)])
        # exit distance of the ray p0 + rho u from each disc
        g = p0 - p2
        bb = g @ uvec
        cc = (g ** 2).sum(1) - r ** 2
        rho_exit = -bb + np.sqrt(bb * bb - cc)
        rmax = rho_exit.min()
        # kinks: power_i = power_j along the ray (linear in rho)
        brk = [0.0]
        for i, j in ((0, 1), (0, 2), (1, 2)):
            # r_i^2 - |g_i + rho u|^2 - (r_j^2 - |g_j + rho u|^2) = A0 + A1 rho
            a0 = r[i] ** 2 - r[j] ** 2 - (g[i] ** 2).sum() + (g[j] ** 2).sum()
            a1 = -2.0 * (bb[i] - bb[j])
            if a1 != 0.0:
                x = -a0 / a1
                if 0.0 < x < rmax:
                    brk.append(x)
        brk = sorted(brk) + [rmax]
        for m in range(len(brk) - 1):
            lo, hi = brk[m], brk[m + 1]
            if hi <= lo:
                continue
            if m == len(brk) - 2:  # last piece: h ~ sqrt(rmax - rho)
                rho = hi - (hi - lo) * tg ** 2
                jac = 2.0 * (hi - lo) * tg * wg
            else:
                rho = lo + (hi - lo) * tg
                jac = (hi - lo) * wg
            pts = p0 + rho[:, None] * uvec
            h2 = (r ** 2)[None, :] - ((pts[:, None, :] - p2[None]) ** 2).sum(2)
            h = np.sqrt(np.clip(h2.min(1), 0.0, None))
            wt = jac * rho * dth
            vol += np.sum(wt * 2.0 * h)
            s += (wt * 2.0 * h) @ pts
            qpp += (pts * (wt * 2.0 * h)[:, None]).T @ pts
            qzz += np.sum(wt * 2.0 * h ** 3 / 3.0)
    s3 = np.array([s[0], s[1], 0.0])
    q3 = np.zeros((3, 3))
    q3[:2, :2] = qpp
    q3[2, 2] = qzz
    # back to the original frame: x = x_0 + R^T y
    first = vol * c[0] + R.T @ s3
    second = (vol * np.outer(c[0], c[0]) + np.outer(c[0], R.T @ s3) + np.outer(R.T @ s3, c[0])
              + R.T @ q3 @ R)
    return Moments(vol, first, second)


def union_moments(centres, radii) -> Moments:
    """Moments of the union of three balls by inclusion-exclusion (module docstring)."""
    c = np.asarray(centres, dtype=float)
    r = np.asarray(radii, dtype=float)
    if c.shape != (3, 3) or r.shape != (3,):
        raise ValueError(f"centres/radii: need shapes (3, 3) and (3,), got {c.shape}, {r.shape}")
    if not np.all(r > 0):
        raise ValueError(f"radii = {r}: must be > 0")
    m = Moments.zero()
    for i in range(3):
        m = m + ball_moments(c[i], r[i])
    for i, j in ((0, 1), (0, 2), (1, 2)):
        m = m - lens_moments(c[i], r[i], c[j], r[j])
    return m + triple_moments(c, r)


def inertia_about_com(m: Moments, density: float):
    """(mass, centre of mass, inertia tensor about it) of a solid of `density`."""
    com = m.first / m.volume
    qc = m.second - m.volume * np.outer(com, com)
    return density * m.volume, com, density * (np.trace(qc) * np.eye(3) - qc)


@dataclass(frozen=True)
class ClumpProperties:
    """A rigid clump in its principal body frame."""

    mass: float                  # kg
    volume: float                # m^3 (union)
    com: np.ndarray              # (3,) centre of mass in the construction frame
    inertia: np.ndarray          # (3, 3) about com, construction frame
    principal_moments: np.ndarray  # (3,) ascending
    axes: np.ndarray             # (3, 3) columns: principal axes in the construction frame
    offsets: np.ndarray          # (3, 3) sphere centres in the body (principal) frame
    radii: np.ndarray            # (3,)
    naive_error: dict            # relative error of the sum-of-spheres values

    @property
    def d_eq(self) -> float:
        """Volume-equivalent diameter (6 V / pi)^(1/3)."""
        return (6.0 * self.volume / math.pi) ** (1.0 / 3.0)

    def scaled(self, d_eq: float) -> "ClumpProperties":
        """The same shape at another d_eq, by exact similarity (lengths ~ k, mass ~ k^3,
        inertia ~ k^5): one union integral serves a whole PSD sample."""
        if not (np.isfinite(d_eq) and d_eq > 0.0):
            raise ValueError(f"d_eq = {d_eq} m: must be finite and > 0")
        k = d_eq / self.d_eq
        return ClumpProperties(self.mass * k ** 3, self.volume * k ** 3, self.com * k,
                               self.inertia * k ** 5, self.principal_moments * k ** 5,
                               self.axes.copy(), self.offsets * k, self.radii * k,
                               dict(self.naive_error,
                                    com_shift_m=self.naive_error["com_shift_m"] * k))


def clump_properties(centres, radii, density: float) -> ClumpProperties:
    """Mass, centre of mass, inertia and principal frame of the union of three spheres."""
    if not (np.isfinite(density) and density > 0.0):
        raise ValueError(f"density = {density} kg/m^3: must be finite and > 0")
    c = np.asarray(centres, dtype=float)
    r = np.asarray(radii, dtype=float)
    mass, com, inertia = inertia_about_com(union_moments(c, r), density)
    lam, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1.0  # right-handed body frame
    offsets = (c - com) @ axes
    naive = Moments.zero()
    for i in range(3):
        naive = naive + ball_moments(c[i], r[i])
    m_n, com_n, i_n = inertia_about_com(naive, density)
    lam_n = np.linalg.eigvalsh(i_n)
    err = {"mass": m_n / mass - 1.0,
           "inertia": (lam_n / lam - 1.0).tolist(),
           "com_shift_m": float(np.linalg.norm(com_n - com))}
    return ClumpProperties(mass, mass / density, com, inertia, lam, axes, offsets, r, err)


def shape_centres(shape: str, radius: float, spacing: float) -> np.ndarray:
    """Centres of the three equal spheres of `shape` (module docstring)."""
    if shape not in SHAPES:
        raise ValueError(f"shape = {shape!r}: allowed: {SHAPES}")
    if not (np.isfinite(spacing) and 0.0 < spacing <= 2.0):
        raise ValueError(f"spacing = {spacing}: centre distance / sphere radius; allowed: (0, 2]")
    s = spacing * radius
    if shape == "line":
        return np.array([[-s, 0.0, 0.0], [0.0, 0.0, 0.0], [s, 0.0, 0.0]])
    rc = s / math.sqrt(3.0)  # circumradius of the equilateral triangle
    ang = np.array([90.0, 210.0, 330.0]) * math.pi / 180.0
    return np.stack([rc * np.cos(ang), rc * np.sin(ang), np.zeros(3)], axis=1)


def three_sphere_clump(d_eq: float, shape: str = "line", spacing: float = 1.0,
                       density: float = 2900.0) -> ClumpProperties:
    """Clump of three equal spheres whose UNION volume is that of a sphere of diameter d_eq."""
    if not (np.isfinite(d_eq) and d_eq > 0.0):
        raise ValueError(f"d_eq = {d_eq} m: must be finite and > 0")
    v_unit = union_moments(shape_centres(shape, 1.0, spacing), np.ones(3)).volume
    radius = (math.pi * d_eq ** 3 / 6.0 / v_unit) ** (1.0 / 3.0)
    return clump_properties(shape_centres(shape, radius, spacing), np.full(3, radius), density)
