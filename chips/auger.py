"""Analytic auger in the tool frame: shaft, helical flight of finite thickness, end caps, tip.

Geometry (tool frame, z along the tool axis, cylinder coordinates r, theta, z; see
docs/chips_auger.md for the figures and the derivations):

- lead per radian b = p / (2 pi), pitch p = pi D tan(alpha) (alpha: lift angle at the OUTER
  diameter D; DESIGN.md s6, the thread-lead relation of a helix: tan(alpha) = p / (pi D));
- shaft S = {r <= R_s, z >= z_b}, half-infinite upward (the shank continues above the flute);
- flight F = the rectangle [R_s, R_o] x [0, t] of the meridian half-plane swept along the helix
  z = z_b + h b phi, phi from 0 to h Phi, Phi = (L_f - t) / b (h = +1 right-handed: z rises with
  +theta; h = -1 left-handed), so F spans z_b .. z_b + L_f and its axial thickness is t.
  Its exposed faces: the lower helicoid z = z_b + h b phi, the upper helicoid (the same + t),
  the outer rim r = R_o, the end caps (rectangles in the half-planes phi = 0 and phi = h Phi);
  its inner face r = R_s is buried in the shaft;
- tip T = {r <= R_o, z_b - L_tip (1 - r/R_o) <= z <= z_b}: a cone of base radius R_o at z_b with
  its apex L_tip below; L_tip = 0 (the default) is a flat end, the disc r <= R_o at z = z_b.

A left-handed auger is the mirror image (y -> -y) of the right-handed one, and a mirror is an
isometry: every kernel maps the point to y' = h y, works on the right-handed flight and maps
the contact point and normal back.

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

Contacts (`auger_contacts`): one row per component the sphere overlaps - shaft, flight, tip - with
the closest point of that component's exposed surface. The flight is a single component because
its edges (rim edges, cap edges) are convex: at a convex edge the faces on both sides return the
same point, and counting both would double the force. The flight row is labelled with the feature
that holds the closest point: upper face 1, lower face 2, rim 3 (it owns the rim edges), end cap
4 (it owns the cap edges). Shaft-flight, shaft-tip and flight-tip junctions are concave corners:
a sphere there gets one row per component, as it must.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from rpud.fields import param

from ._jit import njit
from .params import Auger

# --- packed geometry: indices into the float64 array returned by pack_auger -----------------
G_RS = 0  #: shaft radius R_s (m)
G_RO = 1  #: outer (flight) radius R_o (m)
G_T = 2  #: axial flight thickness t (m)
G_B = 3  #: lead per radian b = p / (2 pi) (m/rad)
G_ZB = 4  #: z of the flute bottom z_b (tool frame, m)
G_LF = 5  #: flute length L_f (m)
G_H = 6  #: handedness h (+1 right, -1 left)
G_LTIP = 7  #: tip (cone) length below z_b (m), 0 = flat end
G_PHI = 8  #: helix angle span of the lower face Phi = (L_f - t) / b (rad)
G_PITCH = 9  #: pitch p (m)
G_CPHI = 10  #: cos(Phi)
G_SPHI = 11  #: sin(Phi)
AUGER_PACK_SIZE = 12

# --- contact rows -----------------------------------------------------------------------------
MAX_AUGER_CONTACTS = 3  #: shaft, flight, tip
AUGER_CONTACT_COLS = 8  #: delta, nx, ny, nz, cx, cy, cz, surface_id
SURF_SHAFT = 0
SURF_UPPER = 1
SURF_LOWER = 2
SURF_RIM = 3
SURF_CAP = 4
SURF_TIP = 5
SURFACE_NAMES = ("shaft", "upper face", "lower face", "outer rim", "end cap", "tip")

TOL_U = 1e-9  #: Newton stops at a step |du| below this (rad); the error left is ~K du^2
MAX_ITER = 60
_BIG = 1e300
_TWO_PI = 2.0 * math.pi


# =============================================================================================
# configuration
# =============================================================================================
@dataclass(frozen=True)
class AugerGeometry(Auger):
    """Analytic auger (SI units; tool frame): the config section `chips.params.Auger` (its
    fields, bounds and checks, and the pitch) placed with its flute bottom at `z_bottom`. See
    the module docstring for the solid."""

    z_bottom: float = param(0.0, "m", "tool-frame z of the flute bottom (start of the flight, "
                            "top of the tip)", ge=-10.0, le=10.0)

    @classmethod
    def of(cls, auger: Auger, z_bottom: float) -> "AugerGeometry":
        """The auger of the config section `auger` with its flute bottom at `z_bottom`."""
        return cls(**{f.name: getattr(auger, f.name) for f in fields(Auger)},
                   z_bottom=z_bottom)

    @property
    def shaft_radius(self) -> float:
        return 0.5 * self.shaft_diameter

    @property
    def outer_radius(self) -> float:
        return 0.5 * self.outer_diameter

    @property
    def lead_per_radian(self) -> float:
        """b = p / (2 pi) (m/rad)."""
        return self.pitch / _TWO_PI

    @property
    def turns(self) -> float:
        """Number of helix turns of the flight, (L_f - t) / p."""
        return (self.flute_length - self.flight_thickness) / self.pitch

    @property
    def lifting_sense(self) -> int:
        """Sign of Omega (about +z) for which the flight conveys chips upward: -handedness.

        At a fixed world angle the face height of a tool turned by phi is z_b + h b (theta -
        phi), so it moves at dz/dt = -h b Omega: it lifts when h Omega < 0 (a right-handed auger
        turns clockwise seen from above, i.e. from the shank, as a right-hand drill does)."""
        return -self.handedness

    @property
    def max_sphere_radius(self) -> float:
        """Largest sphere radius for which the flight gives at most one contact per sphere:
        smaller than the least radius of curvature of the helicoid, (R_s^2 + b^2) / b, and than
        half the axial gap between turns, (p - t) / 2."""
        b = self.lead_per_radian
        return min((self.shaft_radius ** 2 + b * b) / b, 0.5 * (self.pitch - self.flight_thickness))


def pack_auger(geom: AugerGeometry) -> np.ndarray:
    """The geometry as a float64 array for numba kernels (indices G_*)."""
    g = np.zeros(AUGER_PACK_SIZE)
    b = geom.lead_per_radian
    g[G_RS] = geom.shaft_radius
    g[G_RO] = geom.outer_radius
    g[G_T] = geom.flight_thickness
    g[G_B] = b
    g[G_ZB] = geom.z_bottom
    g[G_LF] = geom.flute_length
    g[G_H] = float(geom.handedness)
    g[G_LTIP] = geom.tip_length
    g[G_PHI] = (geom.flute_length - geom.flight_thickness) / b
    g[G_PITCH] = geom.pitch
    g[G_CPHI] = math.cos(g[G_PHI])
    g[G_SPHI] = math.sin(g[G_PHI])
    return g


# =============================================================================================
# frames and wall velocity
# =============================================================================================
@njit
def world_to_tool(x, y, z, phi, ztool):
    """World point -> tool frame: rotate by -phi about z, subtract z_tool."""
    c = math.cos(phi)
    s = math.sin(phi)
    return c * x + s * y, -s * x + c * y, z - ztool


@njit
def tool_to_world(x, y, z, phi, ztool):
    """Tool-frame point -> world: rotate by +phi about z, add z_tool."""
    c = math.cos(phi)
    s = math.sin(phi)
    return c * x - s * y, s * x + c * y, z + ztool


@njit
def tool_to_world_vec(vx, vy, vz, phi):
    """Tool-frame vector (normal, force) -> world: rotate by +phi about z."""
    c = math.cos(phi)
    s = math.sin(phi)
    return c * vx - s * vy, s * vx + c * vy, vz


@njit
def wall_velocity(cx, cy, cz, omega, zdot):
    """Velocity of the tool surface at the world point c: Omega e_z x c + zdot e_z
    (rigid rotation about the z axis through the origin plus the axial translation)."""
    return -omega * cy, omega * cx, zdot


# =============================================================================================
# helicoid face: 1-D stationarity on one turn
# =============================================================================================
@njit
def _face_f(u, rp, w, b, rlo, rhi):
    """f = G'/2 and its derivative (one-sided at the clamp kinks)."""
    f, df, _, _ = _face_fcs(u, rp, w, b, rlo, rhi)
    return f, df


@njit
def _face_G(u, rp, w, b, rlo, rhi):
    """Squared distance G(u) with the best rho, and that rho."""
    cu = math.cos(u)
    su = math.sin(u)
    c = rp * cu
    rho = c
    if rho > rhi:
        rho = rhi
    elif rho < rlo:
        rho = rlo
    return (rho - c) ** 2 + (rp * su) ** 2 + (b * u - w) ** 2, rho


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
    bestG = _BIG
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
def _face_min(rp, thp, zp, z0, b, rlo, rhi, Phi, cut2):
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


# =============================================================================================
# features of the flight, shaft and tip (right-handed frame; y already mirrored)
# =============================================================================================
@njit
def _cap_closest(xp, yp, zp, er0, er1, zc, rs, ro, t):
    """Closest point on the cap rectangle in the half-plane of direction (er0, er1) (= (cos,
    sin) of the cap angle), r in [rs, ro], z in [zc, zc + t]. Returns (d2, cx, cy, cz)."""
    s = xp * er0 + yp * er1
    q = -xp * er1 + yp * er0
    sc = s
    if sc < rs:
        sc = rs
    elif sc > ro:
        sc = ro
    zz = zp
    if zz < zc:
        zz = zc
    elif zz > zc + t:
        zz = zc + t
    d2 = (s - sc) ** 2 + q * q + (zp - zz) ** 2
    return d2, sc * er0, sc * er1, zz


@njit
def _rim_interior(rp, thp, zp, zb, b, t, Phi):
    """Is (theta_p, z_p) inside the rim band (then the interior projection is closest)?"""
    p = _TWO_PI * b
    k = math.floor((zp - zb - b * thp) / p)
    ph = thp + _TWO_PI * k
    w = zp - zb - b * ph
    return (w <= t) and (ph >= 0.0) and (ph <= Phi)


@njit
def _flight_closest(xp, yp, zp, rp, thp, g, cut2):
    """Closest point of the flight's exposed surface (right-handed frame), among points with
    squared distance < cut2. Returns (d2, cx, cy, cz, surface_id); surface_id -1 if none."""
    rs = g[G_RS]
    ro = g[G_RO]
    t = g[G_T]
    b = g[G_B]
    zb = g[G_ZB]
    Phi = g[G_PHI]
    best = cut2
    cx = 0.0
    cy = 0.0
    cz = 0.0
    sid = -1
    cut = math.sqrt(cut2)
    # end caps (own their edges); cheap reject on the axial distance to the cap
    if zb - cut < zp < zb + t + cut:
        d2, x1, y1, z1 = _cap_closest(xp, yp, zp, 1.0, 0.0, zb, rs, ro, t)
        if d2 < best:
            best = d2
            cx = x1
            cy = y1
            cz = z1
            sid = SURF_CAP
    ze = zb + b * Phi
    if ze - cut < zp < ze + t + cut:
        d2, x1, y1, z1 = _cap_closest(xp, yp, zp, g[G_CPHI], g[G_SPHI], ze, rs, ro, t)
        if d2 < best:
            best = d2
            cx = x1
            cy = y1
            cz = z1
            sid = SURF_CAP
    # rim interior
    if (rp - ro) ** 2 < best and _rim_interior(rp, thp, zp, zb, b, t, Phi):
        best = (rp - ro) ** 2
        cx = ro * math.cos(thp)
        cy = ro * math.sin(thp)
        cz = zp
        sid = SURF_RIM
    # lower and upper helicoid faces (their rim edge is labelled rim, their end edges cap)
    p = _TWO_PI * b
    for face in range(2):
        z0 = zb if face == 0 else zb + t
        # cheap exact reject: F = z - z0 - b theta has |grad F| = sqrt(1 + b^2/r^2); on a segment
        # shorter than cut from P, r >= r_p - cut, so dist >= |w0| (r_p - cut) / sqrt(...)
        cut = math.sqrt(best)
        rm = rp - cut
        if rm > 0.0:
            q = (zp - z0 - b * thp) / p
            w0 = abs(q - math.floor(q + 0.5)) * p
            if w0 * rm >= cut * math.sqrt(rm * rm + b * b):
                continue
        G, ph, rho = _face_min(rp, thp, zp, z0, b, rs, ro, Phi, best)
        if rho >= 0.0 and G < best:
            best = G
            cx = rho * math.cos(ph)
            cy = rho * math.sin(ph)
            cz = z0 + b * ph
            if rho >= ro:
                sid = SURF_RIM
            elif ph <= 0.0 or ph >= Phi:
                sid = SURF_CAP
            else:
                sid = SURF_LOWER if face == 0 else SURF_UPPER
    return best, cx, cy, cz, sid


@njit
def _flight_inside(rp, thp, zp, g):
    if rp < g[G_RS] or rp > g[G_RO]:
        return False
    return _rim_interior(rp, thp, zp, g[G_ZB], g[G_B], g[G_T], g[G_PHI])


@njit
def _seg2(pr, pz, ar, az, br, bz):
    """Closest point of the segment a-b to p in the (r, z) half-plane: (d2, cr, cz)."""
    dr = br - ar
    dz = bz - az
    l2 = dr * dr + dz * dz
    s = 0.0
    if l2 > 0.0:
        s = ((pr - ar) * dr + (pz - az) * dz) / l2
        if s < 0.0:
            s = 0.0
        elif s > 1.0:
            s = 1.0
    cr = ar + s * dr
    cz = az + s * dz
    return (pr - cr) ** 2 + (pz - cz) ** 2, cr, cz


@njit
def _tip_closest(rp, zp, g):
    """Closest point of the tip's exposed surface in the meridian half-plane of P:
    top disc (0..R_o at z_b) and cone side (R_o, z_b)-(0, z_b - L_tip).
    Returns (d2, cr, cz, inside, nr0, nz0): nr0, nz0 = outward normal of the feature (used when
    the point lies on the surface)."""
    ro = g[G_RO]
    zb = g[G_ZB]
    lt = g[G_LTIP]
    d2, cr, cz = _seg2(rp, zp, 0.0, zb, ro, zb)
    nr0 = 0.0
    nz0 = 1.0
    if lt > 0.0:
        d2b, crb, czb = _seg2(rp, zp, ro, zb, 0.0, zb - lt)
        if d2b < d2:
            d2 = d2b
            cr = crb
            cz = czb
            nl = math.sqrt(lt * lt + ro * ro)
            nr0 = lt / nl
            nz0 = -ro / nl
        inside = (rp < ro) and (zp < zb) and (zp > zb - lt * (1.0 - rp / ro))
    else:
        inside = False
        if zp < zb:
            nz0 = -1.0
    return d2, cr, cz, inside, nr0, nz0


# =============================================================================================
# public kernels
# =============================================================================================
@njit
def _unit(dx, dy, dz, fx, fy, fz):
    """(dx, dy, dz) normalised, or the fallback (fx, fy, fz) when it has zero length."""
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n > 0.0:
        return dx / n, dy / n, dz / n
    return fx, fy, fz


@njit
def _face_normal(cx, cy, rho, b, up):
    """Outward unit normal of a right-handed helicoid face at (cx, cy): upper face
    (b sin phi, -b cos phi, rho) / sqrt(rho^2 + b^2), lower face its negative."""
    s = 1.0 if up else -1.0
    n = math.sqrt(rho * rho + b * b)
    if rho > 0.0:
        return s * b * cy / (rho * n), -s * b * cx / (rho * n), s * rho / n
    return 0.0, 0.0, s


@njit
def auger_contacts(x, y, z, radius, g, out):
    """Contacts of the sphere (centre (x, y, z) IN THE TOOL FRAME, radius) with the auger.

    Fills rows of out (shape (MAX_AUGER_CONTACTS, 8)): [delta > 0, nx, ny, nz, cx, cy, cz,
    surface_id], the unit normal pointing from the surface toward the sphere centre (for a
    centre inside the solid: the outward normal at the nearest surface point), c the closest
    point of the surface, delta = radius - signed distance; at most one row per component
    (shaft, flight, tip). Returns the number of rows filled."""
    h = g[G_H]
    rs = g[G_RS]
    ro = g[G_RO]
    zb = g[G_ZB]
    yp = h * y
    rp = math.sqrt(x * x + yp * yp)
    thp = math.atan2(yp, x)
    n = 0
    # --- shaft (lateral surface; its bottom is covered by the tip) ---
    if z >= zb and rp - rs < radius:
        if rp > 0.0:
            ex = x / rp
            ey = yp / rp
        else:
            ex = 1.0
            ey = 0.0
        out[n, 0] = radius - (rp - rs)
        out[n, 1] = ex
        out[n, 2] = h * ey
        out[n, 3] = 0.0
        out[n, 4] = rs * ex
        out[n, 5] = h * rs * ey
        out[n, 6] = z
        out[n, 7] = SURF_SHAFT
        n += 1
    # --- flight ---
    zt = zb + g[G_LF]
    if rp - radius < ro and z + radius > zb and z - radius < zt:
        inside = _flight_inside(rp, thp, z, g)
        cut2 = _BIG if inside else radius * radius
        d2, cx, cy, cz, sid = _flight_closest(x, yp, z, rp, thp, g, cut2)
        if sid >= 0:
            d = math.sqrt(d2)
            sd = -d if inside else d
            if sd < radius:
                # fallback normal (point on the surface): analytic normal of the feature
                if sid == SURF_UPPER or sid == SURF_LOWER:
                    rho = math.sqrt(cx * cx + cy * cy)
                    fx, fy, fz = _face_normal(cx, cy, rho, g[G_B], sid == SURF_UPPER)
                elif sid == SURF_RIM:
                    fx = cx / ro
                    fy = cy / ro
                    fz = 0.0
                else:
                    ph = 0.0 if cz < zb + 0.5 * (g[G_T] + g[G_B] * g[G_PHI]) else g[G_PHI]
                    sg = -1.0 if ph == 0.0 else 1.0
                    fx = -sg * math.sin(ph)
                    fy = sg * math.cos(ph)
                    fz = 0.0
                sgn = -1.0 if inside else 1.0
                nx, ny, nz = _unit(sgn * (x - cx), sgn * (yp - cy), sgn * (z - cz), fx, fy, fz)
                out[n, 0] = radius - sd
                out[n, 1] = nx
                out[n, 2] = h * ny
                out[n, 3] = nz
                out[n, 4] = cx
                out[n, 5] = h * cy
                out[n, 6] = cz
                out[n, 7] = sid
                n += 1
    # --- tip ---
    if z - radius < zb and rp - radius < ro and z + radius > zb - g[G_LTIP]:
        d2, cr, czt, inside, nr0, nz0 = _tip_closest(rp, z, g)
        d = math.sqrt(d2)
        sd = -d if inside else d
        if sd < radius:
            if rp > 0.0:
                ex = x / rp
                ey = yp / rp
            else:
                ex = 1.0
                ey = 0.0
            sgn = -1.0 if inside else 1.0
            nr, nzz, _ = _unit(sgn * (rp - cr), sgn * (z - czt), 0.0, nr0, nz0, 0.0)
            out[n, 0] = radius - sd
            out[n, 1] = nr * ex
            out[n, 2] = h * nr * ey
            out[n, 3] = nzz
            out[n, 4] = cr * ex
            out[n, 5] = h * cr * ey
            out[n, 6] = czt
            out[n, 7] = SURF_TIP
            n += 1
    return n


@njit
def auger_distance(x, y, z, g):
    """Signed distance (negative inside) from the tool-frame point (x, y, z) to the solid
    auger S u F u T, and the unit outward normal (pointing from the surface toward the point).

    Exact outside the solid (minimum over the components' exact distances); inside, the
    minimum of the components' signed distances (its magnitude is a lower bound on the depth
    below the union's surface). Returns (dist, nx, ny, nz)."""
    h = g[G_H]
    rs = g[G_RS]
    zb = g[G_ZB]
    yp = h * y
    rp = math.sqrt(x * x + yp * yp)
    thp = math.atan2(yp, x)
    if rp > 0.0:
        ex = x / rp
        ey = yp / rp
    else:
        ex = 1.0
        ey = 0.0
    # shaft solid {r <= R_s, z >= z_b}
    dr = rp - rs
    dz = zb - z
    if dr <= 0.0 and dz <= 0.0:
        if dr > dz:
            best = dr
            nx = ex
            ny = ey
            nz = 0.0
        else:
            best = dz
            nx = 0.0
            ny = 0.0
            nz = -1.0
    else:
        a = dr if dr > 0.0 else 0.0
        c = dz if dz > 0.0 else 0.0
        best = math.sqrt(a * a + c * c)
        nr, nzz, _ = _unit(a, -c, 0.0, 1.0, 0.0, 0.0)
        nx = nr * ex
        ny = nr * ey
        nz = nzz
    # tip
    d2, cr, czt, inside, nr0, nz0 = _tip_closest(rp, z, g)
    d = math.sqrt(d2)
    sd = -d if inside else d
    if sd < best:
        best = sd
        sgn = -1.0 if inside else 1.0
        nr, nzz, _ = _unit(sgn * (rp - cr), sgn * (z - czt), 0.0, nr0, nz0, 0.0)
        nx = nr * ex
        ny = nr * ey
        nz = nzz
    # flight
    # (outside the flight its distance only matters if below the best so far)
    inside = _flight_inside(rp, thp, z, g)
    sid = -1
    if inside or best > 0.0:
        cut2 = _BIG if inside else best * best
        d2, cx, cy, cz, sid = _flight_closest(x, yp, z, rp, thp, g, cut2)
    if sid >= 0:
        d = math.sqrt(d2)
        sd = -d if inside else d
        if sd < best:
            best = sd
            sgn = -1.0 if inside else 1.0
            nx, ny, nz = _unit(sgn * (x - cx), sgn * (yp - cy), sgn * (z - cz), nx, ny, nz)
    return best, nx, h * ny, nz


FEATURE_SHAFT = 0
FEATURE_UPPER = 1
FEATURE_LOWER = 2
FEATURE_RIM = 3
FEATURE_CAPS = 4
FEATURE_TIP = 5


@njit
def closest_on_feature(x, y, z, g, feature):
    """Closest point of ONE surface patch (with its edges) to the tool-frame point (x, y, z):
    0 shaft lateral surface r = R_s, z >= z_b; 1 upper face; 2 lower face; 3 outer rim band;
    4 both end caps; 5 tip surface (top disc and cone side). For tests and diagnostics.
    Returns (unsigned distance, cx, cy, cz)."""
    h = g[G_H]
    rs = g[G_RS]
    ro = g[G_RO]
    t = g[G_T]
    b = g[G_B]
    zb = g[G_ZB]
    Phi = g[G_PHI]
    yp = h * y
    rp = math.sqrt(x * x + yp * yp)
    thp = math.atan2(yp, x)
    ex = math.cos(thp)
    ey = math.sin(thp)
    d2 = _BIG
    cx = 0.0
    cy = 0.0
    cz = 0.0
    if feature == FEATURE_SHAFT:
        zc = z if z > zb else zb
        d2 = (rp - rs) ** 2 + (z - zc) ** 2
        cx = rs * ex
        cy = rs * ey
        cz = zc
    elif feature == FEATURE_UPPER or feature == FEATURE_LOWER:
        z0 = zb + t if feature == FEATURE_UPPER else zb
        G, ph, rho = _face_min(rp, thp, z, z0, b, rs, ro, Phi, _BIG)
        d2 = G
        cx = rho * math.cos(ph)
        cy = rho * math.sin(ph)
        cz = z0 + b * ph
    elif feature == FEATURE_RIM:
        if _rim_interior(rp, thp, z, zb, b, t, Phi):
            d2 = (rp - ro) ** 2
            cx = ro * ex
            cy = ro * ey
            cz = z
        for face in range(2):
            z0 = zb + t if face == 1 else zb
            G, ph, rho = _face_min(rp, thp, z, z0, b, ro, ro, Phi, d2)
            if rho >= 0.0 and G < d2:
                d2 = G
                cx = rho * math.cos(ph)
                cy = rho * math.sin(ph)
                cz = z0 + b * ph
        for end in range(2):
            phc = 0.0 if end == 0 else Phi
            zc0 = zb + b * phc
            d2c, x1, y1, z1 = _cap_closest(x, yp, z, math.cos(phc), math.sin(phc), zc0, ro, ro,
                                           t)
            if d2c < d2:
                d2 = d2c
                cx = x1
                cy = y1
                cz = z1
    elif feature == FEATURE_CAPS:
        for end in range(2):
            phc = 0.0 if end == 0 else Phi
            d2c, x1, y1, z1 = _cap_closest(x, yp, z, math.cos(phc), math.sin(phc),
                                           zb + b * phc, rs, ro, t)
            if d2c < d2:
                d2 = d2c
                cx = x1
                cy = y1
                cz = z1
    else:
        d2, cr, czt, inside, nr0, nz0 = _tip_closest(rp, z, g)
        cx = cr * ex
        cy = cr * ey
        cz = czt
    return math.sqrt(d2), cx, h * cy, cz


# =============================================================================================
# surface mesh for ParaView (visualisation only; the contact kernels never use it)
# =============================================================================================
def _grid_tris(n_a: int, n_b: int, offset: int, flip: bool) -> np.ndarray:
    """Two triangles per cell of an (n_a, n_b) vertex grid numbered i * n_b + j."""
    i, j = np.meshgrid(np.arange(n_a - 1), np.arange(n_b - 1), indexing="ij")
    v00 = (i * n_b + j).ravel() + offset
    v10 = v00 + n_b
    v01 = v00 + 1
    v11 = v10 + 1
    t = np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])
    return t[:, ::-1] if flip else t


def auger_surface_mesh(geom: AugerGeometry, n_theta: int = 96, n_r: int = 8,
                       shaft_above: float | None = None, return_ids: bool = False):
    """Triangle mesh of the auger surface (tool frame): shaft (from z_b to the flute top plus
    `shaft_above`, default one pitch), lower and upper faces, rim, end caps, tip.

    n_theta: vertices per turn of the helix and around the shaft; n_r: radial vertices.
    Triangles are oriented with outward normals. Returns (points (N, 3), triangles (M, 3)) and
    with return_ids also the surface id of every triangle."""
    if n_theta < 8 or n_r < 2:
        raise ValueError(f"n_theta = {n_theta}, n_r = {n_r}: too coarse; allowed: n_theta >= 8, "
                         "n_r >= 2")
    rs, ro, t = geom.shaft_radius, geom.outer_radius, geom.flight_thickness
    b, zb, lt = geom.lead_per_radian, geom.z_bottom, geom.tip_length
    Phi = (geom.flute_length - t) / b
    zt = zb + geom.flute_length + (geom.pitch if shaft_above is None else shaft_above)
    pts: list[np.ndarray] = []
    tris: list[np.ndarray] = []
    ids: list[np.ndarray] = []
    count = 0

    def add(p, tr, sid):
        nonlocal count
        pts.append(p)
        tris.append(tr + count)
        ids.append(np.full(len(tr), sid))
        count += len(p)

    def grid(x, y, z):
        return np.stack([x.ravel(), y.ravel(), z.ravel()], 1)

    n_phi = max(int(math.ceil(n_theta * Phi / _TWO_PI)), 2) + 1
    phi = np.linspace(0.0, Phi, n_phi)
    rho = np.linspace(rs, ro, n_r)
    R, P = np.meshgrid(rho, phi, indexing="ij")
    # lower (outward -z-ish) and upper faces; (rho, phi) order gives normal +e_z for the grid
    add(grid(R * np.cos(P), R * np.sin(P), zb + b * P), _grid_tris(n_r, n_phi, 0, True),
        SURF_LOWER)
    add(grid(R * np.cos(P), R * np.sin(P), zb + t + b * P), _grid_tris(n_r, n_phi, 0, False),
        SURF_UPPER)
    # rim band: (phi, level)
    Pq, Lq = np.meshgrid(phi, np.array([0.0, t]), indexing="ij")
    add(grid(ro * np.cos(Pq), ro * np.sin(Pq), zb + b * Pq + Lq), _grid_tris(n_phi, 2, 0, True),
        SURF_RIM)
    # caps
    for phc, flip in ((0.0, False), (Phi, True)):
        Rq, Zq = np.meshgrid(rho, np.array([0.0, t]), indexing="ij")
        add(grid(Rq * np.cos(phc), Rq * np.sin(phc), zb + b * phc + Zq),
            _grid_tris(n_r, 2, 0, flip), SURF_CAP)
    # shaft
    th = np.linspace(0.0, _TWO_PI, n_theta + 1)
    n_z = max(int(math.ceil((zt - zb) / (_TWO_PI * rs / n_theta))), 2)
    zz = np.linspace(zb, zt, n_z)
    Tq, Zq = np.meshgrid(th, zz, indexing="ij")
    add(grid(rs * np.cos(Tq), rs * np.sin(Tq), Zq), _grid_tris(n_theta + 1, n_z, 0, False),
        SURF_SHAFT)
    # tip: top (annulus rs..ro, hidden under the shaft inside rs) and cone side / bottom disc
    Rq, Tq = np.meshgrid(rho, th, indexing="ij")
    add(grid(Rq * np.cos(Tq), Rq * np.sin(Tq), np.full_like(Rq, zb)),
        _grid_tris(n_r, n_theta + 1, 0, False), SURF_TIP)
    s = np.linspace(0.0, 1.0, n_r)
    S, Tq = np.meshgrid(s, th, indexing="ij")
    add(grid(ro * S * np.cos(Tq), ro * S * np.sin(Tq), zb - lt * (1.0 - S)),
        _grid_tris(n_r, n_theta + 1, 0, True), SURF_TIP)
    points = np.concatenate(pts)
    triangles = np.concatenate(tris).astype(np.int64)
    sid = np.concatenate(ids)
    # drop the degenerate triangles at the axis (cone apex, disc centre)
    a, b_, c = (points[triangles[:, i]] for i in range(3))
    keep = np.linalg.norm(np.cross(b_ - a, c - a), axis=1) > 1e-12 * geom.outer_radius ** 2
    triangles, sid = triangles[keep], sid[keep]
    if geom.handedness < 0:
        points[:, 1] *= -1.0
        triangles = triangles[:, ::-1].copy()
    if return_ids:
        return points, triangles, sid
    return points, triangles


def write_auger_vtu(geom: AugerGeometry, path, **mesh_kw) -> None:
    """Write the auger surface as a VTU (ParaView) with a cell field `surface_id`."""
    import meshio

    points, triangles, sid = auger_surface_mesh(geom, return_ids=True, **mesh_kw)
    meshio.write(str(path), meshio.Mesh(points, [("triangle", triangles)],
                                        cell_data={"surface_id": [sid.astype(np.int32)]}))


def write_auger_stl(geom: AugerGeometry, path, **mesh_kw) -> None:
    """Write the auger surface as a binary STL."""
    import meshio

    points, triangles = auger_surface_mesh(geom, **mesh_kw)
    meshio.write(str(path), meshio.Mesh(points, [("triangle", triangles)]),
                 file_format="stl", binary=True)
