"""Kernels of the analytic auger in the tool frame (the solid: `chips.auger` docstring):
indices of the packed geometry, frames and wall velocity, closest points of the shaft, flight
and tip, the contacts of a sphere and the signed distance. The helicoid faces of the flight:
`chips.kernels.helicoid`.

A left-handed auger is the mirror image (y -> -y) of the right-handed one, and a mirror is an
isometry: every kernel maps the point to y' = h y, works on the right-handed flight and maps
the contact point and normal back.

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

from .._jit import njit
from .helicoid import BIG, face_min

# --- packed geometry: indices into the float64 array of chips.auger.pack_auger ------------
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

_TWO_PI = 2.0 * math.pi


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
    rs, ro, t, b, zb, Phi = g[G_RS], g[G_RO], g[G_T], g[G_B], g[G_ZB], g[G_PHI]
    best, cx, cy, cz, sid = cut2, 0.0, 0.0, 0.0, -1
    cut = math.sqrt(cut2)
    # end caps (own their edges); cheap reject on the axial distance to the cap
    if zb - cut < zp < zb + t + cut:
        d2, x1, y1, z1 = _cap_closest(xp, yp, zp, 1.0, 0.0, zb, rs, ro, t)
        if d2 < best:
            best, cx, cy, cz, sid = d2, x1, y1, z1, SURF_CAP
    ze = zb + b * Phi
    if ze - cut < zp < ze + t + cut:
        d2, x1, y1, z1 = _cap_closest(xp, yp, zp, g[G_CPHI], g[G_SPHI], ze, rs, ro, t)
        if d2 < best:
            best, cx, cy, cz, sid = d2, x1, y1, z1, SURF_CAP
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
        G, ph, rho = face_min(rp, thp, zp, z0, b, rs, ro, Phi, best)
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
def _meridian(x, y, h):
    """The point in the right-handed frame (y' = h y): (y', r_p, theta_p, e_r), e_r the radial
    unit vector (x, y') / r_p (e_x on the axis)."""
    yp = h * y
    rp = math.sqrt(x * x + yp * yp)
    thp = math.atan2(yp, x)
    if rp > 0.0:
        return yp, rp, thp, x / rp, yp / rp
    return yp, rp, thp, 1.0, 0.0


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
    yp, rp, thp, ex, ey = _meridian(x, y, h)
    n = 0
    # --- shaft (lateral surface; its bottom is covered by the tip) ---
    if z >= zb and rp - rs < radius:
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
        cut2 = BIG if inside else radius * radius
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
    yp, rp, thp, ex, ey = _meridian(x, y, h)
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
        cut2 = BIG if inside else best * best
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
    rs, ro, t, b, zb, Phi = g[G_RS], g[G_RO], g[G_T], g[G_B], g[G_ZB], g[G_PHI]
    yp, rp, thp, _, _ = _meridian(x, y, h)
    ex = math.cos(thp)
    ey = math.sin(thp)
    d2 = BIG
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
        G, ph, rho = face_min(rp, thp, z, z0, b, rs, ro, Phi, BIG)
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
            G, ph, rho = face_min(rp, thp, z, z0, b, ro, ro, Phi, d2)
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
                d2, cx, cy, cz = d2c, x1, y1, z1
    elif feature == FEATURE_CAPS:
        for end in range(2):
            phc = 0.0 if end == 0 else Phi
            d2c, x1, y1, z1 = _cap_closest(x, yp, z, math.cos(phc), math.sin(phc),
                                           zb + b * phc, rs, ro, t)
            if d2c < d2:
                d2, cx, cy, cz = d2c, x1, y1, z1
    else:
        d2, cr, czt, inside, nr0, nz0 = _tip_closest(rp, z, g)
        cx = cr * ex
        cy = cr * ey
        cz = czt
    return math.sqrt(d2), cx, h * cy, cz
