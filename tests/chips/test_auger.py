"""Analytic auger geometry (chips/auger.py) against brute-force sampling of its surfaces.

Oracle. Each surface patch is sampled on a regular grid of its own parametrisation, written
out here from the definition of the solid (DESIGN.md s6, docs/chips_auger.md), independent of
the closest-point solver. For a point P with true distance d* to a patch, the nearest sample
distance d_s obeys

    d* <= d_s <= d* + delta,

where delta is the covering radius of the grid: any patch point reaches its nearest grid node
along a path of at most half a step in each parameter, so delta <= (du |X_u|max + dv |X_v|max)/2
(|X_u|, |X_v|: lengths of the tangent vectors; chord <= path length). With ~8 um grids delta is
~8 um, 1-2 % of the particle radii (0.05-0.6 mm) and far below the size of any geometric
mistake (wrong helix turn, wrong branch of the stationarity condition, missed end or edge:
tens of um and more). The analytic distance may not exceed ANY sample distance (up to
round-off) - this side is exact. Exact checks complete the picture: the returned point lies on
the surface (its equation to 1e-12 m), and at interior face points P - c is orthogonal to both
tangent vectors (stationarity) to round-off.
"""
import dataclasses
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial import cKDTree

from chips import auger as A
from chips.kernels import auger as KA
from chips.kernels.helicoid import TOL_U

REF = A.AugerGeometry()
ALT = A.AugerGeometry(shaft_diameter=1.4e-3, outer_diameter=3.0e-3, flight_thickness=0.6e-3,
                      lift_angle_deg=30.0, flute_length=6.0e-3, z_bottom=1.0e-3, handedness=-1,
                      tip_length=0.9e-3)
GEOMS = {"reference": REF, "left_cone_thick": ALT}
# stress mode (not in CI): RPUD_AUGER_POINTS=20000 pytest tests/chips/test_auger.py -k brute
N_POINTS = int(os.environ.get("RPUD_AUGER_POINTS", "500"))
if "RPUD_AUGER_POINTS" in os.environ:
    GEOMS["steep_left_cone"] = A.AugerGeometry(lift_angle_deg=45.0, flight_thickness=1e-3,
                                               shaft_diameter=0.4e-3, handedness=-1,
                                               tip_length=2e-3)
H = 8e-6  # target sample spacing (m)


# ------------------------------------------------------------------ parametric patches
def _n(length, h=H):
    return max(int(math.ceil(length / h)), 1) + 1


def patch_samples(geom):
    """{feature: (points (N, 3), covering radius delta)} for the six features."""
    rs, ro, t = geom.shaft_radius, geom.outer_radius, geom.flight_thickness
    b, zb, lt, hnd = geom.lead_per_radian, geom.z_bottom, geom.tip_length, geom.handedness
    Phi = (geom.flute_length - t) / b
    out = {}

    def xyz(r, ph, z):
        return np.stack([(r * np.cos(ph)).ravel(), (hnd * r * np.sin(ph)).ravel(),
                         np.broadcast_to(z, np.shape(r * ph)).ravel()], 1)

    # helicoid faces: (rho, phi), |X_rho| = 1, |X_phi| = sqrt(rho^2 + b^2)
    sq = math.hypot(ro, b)
    nr, nph = _n(ro - rs), _n(Phi * sq)
    rho, phi = np.linspace(rs, ro, nr), np.linspace(0.0, Phi, nph)
    R, P = np.meshgrid(rho, phi, indexing="ij")
    delta = 0.5 * ((ro - rs) / (nr - 1) + Phi / (nph - 1) * sq)
    out[KA.FEATURE_LOWER] = (xyz(R, P, zb + b * P), delta)
    out[KA.FEATURE_UPPER] = (xyz(R, P, zb + t + b * P), delta)
    # rim band: (phi, l), X = (ro cos, ro sin, zb + b phi + l)
    nl = _n(t)
    P2, L2 = np.meshgrid(phi, np.linspace(0.0, t, nl), indexing="ij")
    out[KA.FEATURE_RIM] = (xyz(np.full_like(P2, ro), P2, zb + b * P2 + L2),
                          0.5 * (Phi / (nph - 1) * sq + t / (nl - 1)))
    # end caps: flat rectangles (s, z)
    caps = []
    for phc in (0.0, Phi):
        S, Z = np.meshgrid(rho, np.linspace(0.0, t, nl), indexing="ij")
        caps.append(xyz(S, np.full_like(S, phc), zb + b * phc + Z))
    out[KA.FEATURE_CAPS] = (np.concatenate(caps), 0.5 * ((ro - rs) / (nr - 1) + t / (nl - 1)))
    # shaft r = rs, z in [zb, zb + L_f + 1.5 mm] (test points stay below zb + L_f + 1 mm)
    zs_top = zb + geom.flute_length + 1.5e-3
    nth, nz = _n(2 * math.pi * rs), _n(zs_top - zb)
    Th, Z = np.meshgrid(np.linspace(0, 2 * math.pi, nth), np.linspace(zb, zs_top, nz),
                        indexing="ij")
    out[KA.FEATURE_SHAFT] = (xyz(np.full_like(Th, rs), Th, Z),
                            0.5 * (2 * math.pi * rs / (nth - 1) + (zs_top - zb) / (nz - 1)))
    # tip: top disc (rho, theta) and cone side (s, theta)
    nth = _n(2 * math.pi * ro)
    nrt = _n(ro)
    th = np.linspace(0, 2 * math.pi, nth)
    Rq, Tq = np.meshgrid(np.linspace(0.0, ro, nrt), th, indexing="ij")
    pts = [xyz(Rq, Tq, np.full_like(Rq, zb))]
    d_tip = 0.5 * (ro / (nrt - 1) + 2 * math.pi * ro / (nth - 1))
    if lt > 0:
        slant = math.hypot(ro, lt)
        ns = _n(slant)
        S, Tq = np.meshgrid(np.linspace(0.0, 1.0, ns), th, indexing="ij")
        pts.append(xyz(ro * S, Tq, zb - lt * (1 - S)))
        d_tip = max(d_tip, 0.5 * (slant / (ns - 1) + 2 * math.pi * ro / (nth - 1)))
    out[KA.FEATURE_TIP] = (np.concatenate(pts), d_tip)
    return out


_CACHE = {}


def trees(name):
    if name not in _CACHE:
        s = patch_samples(GEOMS[name])
        _CACHE[name] = {f: (cKDTree(p), d) for f, (p, d) in s.items()}
    return _CACHE[name]


# ------------------------------------------------------------------ test points
def sample_points(geom, n=500, seed=1):
    """Random points around the tool plus points at the awkward places: on the axis, in the
    shaft-flight corner, at the rim, at both flight ends, inside the flight, above, below."""
    rng = np.random.default_rng(seed)
    rs, ro, t, b = geom.shaft_radius, geom.outer_radius, geom.flight_thickness, \
        geom.lead_per_radian
    zb, lf, lt, hnd = geom.z_bottom, geom.flute_length, geom.tip_length, geom.handedness
    Phi = (lf - t) / b
    pts = []
    # uniform in the cylinder around the tool
    r = (ro + 1.2e-3) * np.sqrt(rng.random(n))
    th = rng.uniform(-math.pi, math.pi, n)
    z = rng.uniform(zb - lt - 1.0e-3, zb + lf + 1.0e-3, n)
    pts.append(np.stack([r * np.cos(th), r * np.sin(th), z], 1))

    def at(rr, ph, zz):  # flight helix coordinates -> Cartesian with handedness
        return np.stack([rr * np.cos(ph), hnd * rr * np.sin(ph), zz], 1)

    m = n // 5
    ph = rng.uniform(0, Phi, m)
    # near the upper / lower faces, off by up to +-0.6 mm, radially anywhere incl. the corner
    for z0, sgn in ((t, 1.0), (0.0, -1.0)):
        rr = rng.uniform(rs, ro + 0.3e-3, m)
        pts.append(at(rr, ph, zb + z0 + b * ph + sgn * rng.uniform(-0.1e-3, 0.6e-3, m)))
    # shaft-flight corner
    pts.append(at(rs + rng.uniform(0, 0.2e-3, m), ph,
                  zb + b * ph + rng.choice([-1.0, 1.0], m) * rng.uniform(0, 0.3e-3, m)
                  + (rng.random(m) < 0.5) * t))
    # rim: just outside and inside r = ro, level with the flight and above/below
    pts.append(at(ro + rng.uniform(-0.1e-3, 0.3e-3, m), ph,
                  zb + b * ph + rng.uniform(-0.4e-3, t + 0.4e-3, m)))
    # both ends
    for phc in (0.0, Phi):
        dph = rng.uniform(-0.6, 0.6, m)
        pts.append(at(rng.uniform(rs, ro + 0.3e-3, m), phc + dph,
                      zb + b * phc + rng.uniform(-0.5e-3, t + 0.5e-3, m)))
    # on the axis, and inside the flight
    pts.append(np.stack([np.zeros(m), np.zeros(m), rng.uniform(zb - lt - 0.7e-3, zb + lf, m)], 1))
    pts.append(at(rng.uniform(rs, ro, m), ph, zb + b * ph + rng.uniform(0, t, m)))
    return np.concatenate(pts)


def inside_solid(geom, p):
    """Independent point-in-solid test from the definition of S, F, T."""
    rs, ro, t, b = geom.shaft_radius, geom.outer_radius, geom.flight_thickness, \
        geom.lead_per_radian
    zb, lt, hnd = geom.z_bottom, geom.tip_length, geom.handedness
    Phi = (geom.flute_length - t) / b
    x, y, z = p[:, 0], hnd * p[:, 1], p[:, 2]
    r = np.hypot(x, y)
    th = np.arctan2(y, x)
    shaft = (r <= rs) & (z >= zb)
    k = np.floor((z - zb - b * th) / (2 * math.pi * b))
    ph = th + 2 * math.pi * k
    fl = (r >= rs) & (r <= ro) & (ph >= 0) & (ph <= Phi) & (z - zb - b * ph <= t)
    if lt > 0:
        tip = (r <= ro) & (z <= zb) & (z >= zb - lt * (1 - r / ro))
    else:
        tip = np.zeros_like(r, bool)
    return shaft | fl | tip


def on_feature_residual(geom, feature, c):
    """Residual (m) of the surface equation of `feature` at the points c (0 on the patch)."""
    rs, ro, t, b = geom.shaft_radius, geom.outer_radius, geom.flight_thickness, \
        geom.lead_per_radian
    zb, lt, hnd = geom.z_bottom, geom.tip_length, geom.handedness
    Phi = (geom.flute_length - t) / b
    x, y, z = c[:, 0], hnd * c[:, 1], c[:, 2]
    r = np.hypot(x, y)
    th = np.arctan2(y, x)
    tol = 1e-12

    def helix(z0):  # distance in z to the nearest turn of z = z0 + b phi with phi in range
        k = np.round((z - z0 - b * th) / (2 * math.pi * b))
        ph = th + 2 * math.pi * k
        return np.abs(z - z0 - b * ph), ph

    if feature in (KA.FEATURE_UPPER, KA.FEATURE_LOWER):
        res, ph = helix(zb + (t if feature == KA.FEATURE_UPPER else 0.0))
        ok = (r >= rs - tol) & (r <= ro + tol) & (ph >= -1e-9) & (ph <= Phi + 1e-9)
        return np.where(ok, res, np.inf)
    if feature == KA.FEATURE_RIM:
        k = np.floor((z - zb - b * th + 1e-12) / (2 * math.pi * b))
        ph = th + 2 * math.pi * k
        w = z - zb - b * ph
        ok = (ph >= -1e-9) & (ph <= Phi + 1e-9) & (w >= -tol) & (w <= t + tol)
        return np.where(ok, np.abs(r - ro), np.inf)
    if feature == KA.FEATURE_CAPS:
        res = np.full(len(c), np.inf)
        for phc in (0.0, Phi):
            q = np.abs(-x * math.sin(phc) + y * math.cos(phc))
            s = x * math.cos(phc) + y * math.sin(phc)
            zc = zb + b * phc
            ok = (s >= rs - tol) & (s <= ro + tol) & (z >= zc - tol) & (z <= zc + t + tol)
            res = np.minimum(res, np.where(ok, q, np.inf))
        return res
    if feature == KA.FEATURE_SHAFT:
        return np.where(z >= zb - tol, np.abs(r - rs), np.inf)
    # tip
    top = np.where(r <= ro + tol, np.abs(z - zb), np.inf)
    if lt > 0:
        cone = np.abs((z - (zb - lt * (1 - r / ro)))) * ro / math.hypot(ro, lt)
        cone = np.where((r <= ro + tol), cone, np.inf)
        top = np.minimum(top, cone)
    return top


def closest(geom, p, feature):
    g = A.pack_auger(geom)
    res = np.array([KA.closest_on_feature(x, y, z, g, feature) for x, y, z in p])
    return res[:, 0], res[:, 1:]


# ------------------------------------------------------------------ tests: closest points
FEATURES = [KA.FEATURE_SHAFT, KA.FEATURE_UPPER, KA.FEATURE_LOWER, KA.FEATURE_RIM, KA.FEATURE_CAPS,
            KA.FEATURE_TIP]


@pytest.mark.parametrize("name", list(GEOMS))
@pytest.mark.parametrize("feature", FEATURES)
def test_closest_point_against_brute_force(name, feature):
    geom = GEOMS[name]
    p = sample_points(geom, n=N_POINTS)
    tree, delta = trees(name)[feature]
    d_s, _ = tree.query(p)
    d, c = closest(geom, p, feature)
    # exact side: no sample is closer than the analytic closest point
    assert np.all(d <= d_s + 1e-12), np.max(d - d_s)
    # sampling side: the analytic point is at most the covering radius closer
    assert np.all(d_s - d <= delta + 1e-12), (np.max(d_s - d), delta)
    # the point lies on the patch and is at the reported distance
    assert np.all(on_feature_residual(geom, feature, c) < 1e-12)
    assert np.allclose(np.linalg.norm(p - c, axis=1), d, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", list(GEOMS))
def test_face_stationarity(name):
    """At interior face points, P - c is orthogonal to X_rho and X_phi (exact optimality)."""
    geom = GEOMS[name]
    b, hnd = geom.lead_per_radian, geom.handedness
    p = sample_points(geom, n=300, seed=7)
    for feature in (KA.FEATURE_UPPER, KA.FEATURE_LOWER):
        d, c = closest(geom, p, feature)
        rho = np.hypot(c[:, 0], c[:, 1])
        ph = np.arctan2(hnd * c[:, 1], c[:, 0])
        interior = (rho > geom.shaft_radius + 1e-9) & (rho < geom.outer_radius - 1e-9)
        # tangents with the handedness mirror:
        # X_rho = (cos, h sin, 0), X_phi = (-rho sin, h rho cos, b)
        Xr = np.stack([np.cos(ph), hnd * np.sin(ph), 0 * ph], 1)
        Xp = np.stack([-rho * np.sin(ph), hnd * rho * np.cos(ph), b + 0 * ph], 1)
        v = p - c
        # cap edges are not interior: drop points whose phi sits at an end
        Phi = (geom.flute_length - geom.flight_thickness) / b
        z0 = geom.z_bottom + (geom.flight_thickness if feature == KA.FEATURE_UPPER else 0.0)
        phu = (c[:, 2] - z0) / b
        interior &= (phu > 1e-9) & (phu < Phi - 1e-9)
        assert interior.sum() > 100
        # rho: solved in closed form (rho = r_p cos u); phi: Newton stopped at a step below
        # TOL_U, so the tangential offset along X_phi is below ~TOL_U |X_phi| (the error after
        # a quadratically converging step is far smaller; the bound covers double roots)
        assert np.max(np.abs((v * Xr).sum(1))[interior]) < 1e-15
        res_phi = np.abs((v * Xp).sum(1))[interior] / np.hypot(rho, b)[interior]
        assert np.max(res_phi) < 2 * TOL_U * math.hypot(geom.outer_radius, b)
        assert np.median(res_phi) < 1e-18  # typical: converged to round-off


@pytest.mark.parametrize("name", list(GEOMS))
def test_signed_distance(name):
    """auger_distance: sign = independent inside test; outside, |d| equals the brute-force
    distance to the union of all patches; the normal is unit and points from the surface to P."""
    geom = GEOMS[name]
    g = A.pack_auger(geom)
    p = sample_points(geom, seed=3)
    tr = trees(name)
    d_s = np.full(len(p), np.inf)
    delta = 0.0
    for tree, dl in tr.values():
        d_s = np.minimum(d_s, tree.query(p)[0])
        delta = max(delta, dl)
    res = np.array([KA.auger_distance(x, y, z, g) for x, y, z in p])
    d, n = res[:, 0], res[:, 1:]
    ins = inside_solid(geom, p)
    on = np.abs(d) < 1e-12
    assert np.all((d < 0)[~on] == ins[~on])
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    out = ~ins
    assert np.all(d[out] <= d_s[out] + 1e-12)
    assert np.all(d_s[out] - d[out] <= delta + 1e-12)
    # the normal points from the surface toward the point: P - d n lies on the surface
    foot = p[out] - d[out, None] * n[out]
    dfoot = np.array([KA.auger_distance(x, y, z, g)[0] for x, y, z in foot])
    assert np.max(np.abs(dfoot)) < 1e-12


# ------------------------------------------------------------------ tests: contacts
@pytest.mark.parametrize("name", list(GEOMS))
def test_contacts(name):
    """Every overlapping component gives exactly one row; the row's overlap, normal and
    contact point agree with the brute-force distance to that component's surface."""
    geom = GEOMS[name]
    g = A.pack_auger(geom)
    rng = np.random.default_rng(11)
    p = sample_points(geom, n=400, seed=5)
    p = p[~inside_solid(geom, p)]
    rad = rng.uniform(0.05e-3, 0.6e-3, len(p))
    tr = trees(name)
    comp = {0: [KA.FEATURE_SHAFT], 1: [KA.FEATURE_UPPER, KA.FEATURE_LOWER, KA.FEATURE_RIM,
                                      KA.FEATURE_CAPS], 2: [KA.FEATURE_TIP]}
    d_comp = {}
    for k, feats in comp.items():
        dk = np.full(len(p), np.inf)
        delta = 0.0
        for f in feats:
            tree, dl = tr[f]
            dk = np.minimum(dk, tree.query(p)[0])
            delta = max(delta, dl)
        d_comp[k] = (dk, delta)
    # the shaft component is its lateral surface above z_b only (the tip covers its bottom)
    d_comp[0][0][p[:, 2] < geom.z_bottom] = np.inf
    out = np.zeros((KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS))
    n_rows = {0: 0, 1: 0, 2: 0}
    for i, (x, y, z) in enumerate(p):
        n = KA.auger_contacts(x, y, z, rad[i], g, out)
        seen = set()
        for row in out[:n]:
            delta_c, nv, c, sid = row[0], row[1:4], row[4:7], int(row[7])
            k = 0 if sid == KA.SURF_SHAFT else (2 if sid == KA.SURF_TIP else 1)
            assert k not in seen
            seen.add(k)
            n_rows[k] += 1
            assert delta_c > 0
            assert abs(np.linalg.norm(nv) - 1) < 1e-12
            v = p[i] - c
            dist = np.linalg.norm(v)
            assert abs(rad[i] - dist - delta_c) < 1e-15
            assert np.allclose(v, dist * nv, atol=1e-15)  # normal points from c to the centre
            feats = comp[k]
            assert min(on_feature_residual(geom, f, c[None])[0] for f in feats) < 1e-12
            dk, dl = d_comp[k]
            assert dist <= dk[i] + 1e-12 and dk[i] - dist <= dl + 1e-12
        for k, (dk, dl) in d_comp.items():
            if dk[i] < rad[i] - dl - 1e-12:
                assert k in seen, (k, p[i], rad[i], dk[i])
            if dk[i] - dl > rad[i] + 1e-12:
                assert k not in seen
    assert min(n_rows.values()) > 10  # every component was exercised


def test_corner_sphere_gets_two_rows_and_edge_sphere_one():
    """A sphere in the shaft-flight corner touches both (two rows); a sphere on the convex rim
    edge touches the flight once (no double count), labelled rim."""
    g = A.pack_auger(REF)
    b, rs, ro, t = REF.lead_per_radian, REF.shaft_radius, REF.outer_radius, REF.flight_thickness
    out = np.zeros((KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS))
    ph = 5.0
    R = 0.2e-3
    # centre on the upper face normal through the point (rs + 0.19 mm, ph), 0.19 mm off
    rho = rs + 0.19e-3
    nrm = np.array([b * math.sin(ph), -b * math.cos(ph), rho]) / math.hypot(rho, b)
    c0 = np.array([rho * math.cos(ph), rho * math.sin(ph), t + b * ph])
    P = c0 + 0.19e-3 * nrm
    n = KA.auger_contacts(*P, R, g, out)
    assert n == 2 and sorted(out[:n, 7]) == [KA.SURF_SHAFT, KA.SURF_UPPER]
    row = out[list(out[:n, 7]).index(KA.SURF_UPPER)]
    assert abs(row[0] - 0.01e-3) < 1e-15 and np.allclose(row[1:4], nrm, atol=1e-12)
    # on the rim edge: centre diagonally outside the upper rim edge
    e = np.array([ro * math.cos(ph), ro * math.sin(ph), t + b * ph])
    er = np.array([math.cos(ph), math.sin(ph), 0.0])
    nu = np.array([b * math.sin(ph), -b * math.cos(ph), ro]) / math.hypot(ro, b)
    dirn = (er + nu) / np.linalg.norm(er + nu)
    n = KA.auger_contacts(*(e + 0.15e-3 * dirn), R, g, out)
    assert n == 1 and out[0, 7] == KA.SURF_RIM
    assert abs(out[0, 0] - 0.05e-3) < 1e-12 and np.allclose(out[0, 4:7], e, atol=1e-12)


def test_sphere_larger_than_flight_thickness_sees_the_near_face_only():
    """R = 0.6 mm > t = 0.25 mm resting on the upper face: one row, the upper face; the lower
    face 0.25 mm further is not a second contact."""
    g = A.pack_auger(REF)
    b, t = REF.lead_per_radian, REF.flight_thickness
    ph, rho, R = 9.0, 1.1e-3, 0.6e-3
    nrm = np.array([b * math.sin(ph), -b * math.cos(ph), rho]) / math.hypot(rho, b)
    P = np.array([rho * math.cos(ph), rho * math.sin(ph), t + b * ph]) + 0.59e-3 * nrm
    out = np.zeros((KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS))
    n = KA.auger_contacts(*P, R, g, out)
    assert n == 1 and out[0, 7] == KA.SURF_UPPER and abs(out[0, 0] - 0.01e-3) < 1e-12


# ------------------------------------------------------------------ geometry and kinematics
def test_pitch_equals_pi_D_tan_alpha_measured_on_the_solid():
    """The flight crosses a vertical line once per pitch: find the entry heights by bisection
    on the sign of auger_distance and compare their spacing with pi D tan(alpha)."""
    for geom in GEOMS.values():
        geom = dataclasses.replace(geom, flute_length=20e-3)
        g = A.pack_auger(geom)
        x, y = 1.2e-3 * math.cos(0.7), 1.2e-3 * math.sin(0.7)
        zs = np.linspace(geom.z_bottom, geom.z_bottom + geom.flute_length, 20001)
        inside = np.array([KA.auger_distance(x, y, z, g)[0] < 0 for z in zs])
        starts = np.nonzero(~inside[:-1] & inside[1:])[0]
        entries = []
        for i in starts:
            lo, hi = zs[i], zs[i + 1]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if KA.auger_distance(x, y, mid, g)[0] < 0:
                    hi = mid
                else:
                    lo = mid
            entries.append(hi)
        pitch = math.pi * geom.outer_diameter * math.tan(math.radians(geom.lift_angle_deg))
        assert len(entries) >= 2
        assert np.allclose(np.diff(entries), pitch, rtol=0, atol=1e-12)
        assert abs(geom.pitch - pitch) < 1e-15


@pytest.mark.parametrize("hnd", [1, -1])
def test_handedness(hnd):
    """A right-handed flight rises with +theta (z = z_b + b theta), a left-handed one falls."""
    geom = A.AugerGeometry(handedness=hnd)
    g = A.pack_auger(geom)
    b, t, r = geom.lead_per_radian, geom.flight_thickness, 1.0e-3
    for th in (0.5, 2.0, 4.0):
        z = b * th + 0.5 * t  # mid-thickness of a flight rising with +theta
        d_plus = KA.auger_distance(r * math.cos(th), r * math.sin(th), z, g)[0]
        d_minus = KA.auger_distance(r * math.cos(-th), r * math.sin(-th), z, g)[0]
        if hnd == 1:
            assert d_plus < 0 < d_minus
        else:
            assert d_minus < 0 < d_plus


@pytest.mark.parametrize("hnd", [1, -1])
def test_lifting_sense_raises_the_face(hnd):
    """Turning the tool in `lifting_sense` moves the upper face up under a fixed world point at
    the rate h b Omega-sign: the distance from the point to the face falls by b |dphi| cos(beta)
    to first order (beta: lead angle at the point's radius)."""
    geom = A.AugerGeometry(handedness=hnd)
    g = A.pack_auger(geom)
    b, t, r = geom.lead_per_radian, geom.flight_thickness, 1.2e-3
    th = 3.0
    P = (r * math.cos(th), hnd * r * math.sin(th), t + b * th + 0.3e-3)
    d0 = KA.auger_distance(*P, g)[0]
    dphi = 1e-6 * geom.lifting_sense
    d1 = KA.auger_distance(*KA.world_to_tool(*P, dphi, 0.0), g)[0]
    assert d1 < d0
    # a helicoid turned by dphi is the helicoid shifted axially by b dphi: to first order the
    # distance falls by b dphi n_z, n_z = rho_c / sqrt(rho_c^2 + b^2) at the foot point
    d, nx, ny, nz = KA.auger_distance(*P, g)
    foot = np.array(P) - d * np.array([nx, ny, nz])
    rc = math.hypot(foot[0], foot[1])
    assert abs((d0 - d1) / 1e-6 - b * rc / math.hypot(rc, b)) < 1e-5 * b


def test_frames_and_wall_velocity():
    """world_to_tool inverts tool_to_world; the velocity of a tool-fixed point, by central
    differences of tool_to_world along phi(t), z_tool(t), equals Omega e_z x c + zdot e_z."""
    rng = np.random.default_rng(2)
    for _ in range(20):
        c = rng.normal(size=3) * 1e-3
        phi, zt = rng.uniform(-7, 7), rng.normal() * 1e-3
        q = KA.world_to_tool(*KA.tool_to_world(*c, phi, zt), phi, zt)
        assert np.allclose(q, c, atol=1e-18)
        om, zd = rng.normal() * 20, rng.normal() * 0.1
        dt = 1e-7

        def world(tt):
            return np.array(KA.tool_to_world(*c, phi + om * tt, zt + zd * tt))

        v_fd = (world(dt) - world(-dt)) / (2 * dt)
        cw = world(0.0)
        v = np.array(KA.wall_velocity(*cw, om, zd))
        assert np.allclose(v, v_fd, rtol=0, atol=1e-9 * (abs(om) * 1e-3 + abs(zd) + 1e-3))
        assert abs(v[2] - zd) < 1e-15
        n = np.array(KA.tool_to_world_vec(*(c / np.linalg.norm(c)), phi))
        assert abs(np.linalg.norm(n) - 1) < 1e-15


# ------------------------------------------------------------------ validation
@pytest.mark.parametrize("kw, key", [
    (dict(flight_thickness=4.0e-3), "flight_thickness"),   # pitch of the reference is 3.43 mm
    (dict(lift_angle_deg=5.0, flight_thickness=0.9e-3), "flight_thickness"),
    (dict(outer_diameter=1.0e-3), "outer_diameter"),
    (dict(outer_diameter=0.8e-3), "outer_diameter"),
    (dict(shaft_diameter=0.0), "shaft_diameter"),
    (dict(shaft_diameter=-1e-3), "shaft_diameter"),
    (dict(flight_thickness=0.0), "flight_thickness"),
    (dict(flute_length=-1.0), "flute_length"),
    (dict(flute_length=0.2e-3), "flute_length"),
    (dict(lift_angle_deg=0.0), "lift_angle_deg"),
    (dict(lift_angle_deg=90.0), "lift_angle_deg"),
    (dict(tip_length=-1e-3), "tip_length"),
    (dict(handedness=0), "handedness"),
    (dict(shaft_diameter=float("nan")), "shaft_diameter"),
])
def test_bad_geometry_is_refused(kw, key):
    with pytest.raises(ValueError) as e:
        A.AugerGeometry(**kw)
    msg = str(e.value)
    assert msg.startswith(key + " = ") and "allowed" in msg


def test_flight_thicker_than_pitch_message_names_the_pitch():
    with pytest.raises(ValueError, match=r"flight_thickness = 0.004 m: thicker than the pitch"):
        A.AugerGeometry(flight_thickness=4e-3)


def test_pack_layout():
    g = A.pack_auger(REF)
    assert g.dtype == np.float64 and g.shape == (KA.AUGER_PACK_SIZE,)
    assert g[KA.G_PITCH] == REF.pitch and g[KA.G_B] * 2 * math.pi == pytest.approx(REF.pitch)
    assert g[KA.G_PHI] * g[KA.G_B] == pytest.approx(REF.flute_length - REF.flight_thickness)
    assert REF.max_sphere_radius > 0.6e-3  # the reference chips (<= 0.6 mm radius) qualify


# ------------------------------------------------------------------ mesh and files
@pytest.mark.parametrize("name", list(GEOMS))
def test_surface_mesh(name, tmp_path):
    """Mesh vertices lie on their surfaces; exposed triangles face outward; files are written."""
    import meshio

    geom = GEOMS[name]
    g = A.pack_auger(geom)
    pts, tri, sid = A.auger_surface_mesh(geom, n_theta=48, n_r=5, return_ids=True)
    fmap = {KA.SURF_SHAFT: KA.FEATURE_SHAFT, KA.SURF_UPPER: KA.FEATURE_UPPER,
            KA.SURF_LOWER: KA.FEATURE_LOWER, KA.SURF_RIM: KA.FEATURE_RIM, KA.SURF_CAP: KA.FEATURE_CAPS,
            KA.SURF_TIP: KA.FEATURE_TIP}
    for s, f in fmap.items():
        v = np.unique(tri[sid == s])
        assert len(v) > 0
        assert np.all(on_feature_residual(geom, f, pts[v]) < 1e-12)
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    nt = np.cross(b - a, c - a)
    area = np.linalg.norm(nt, axis=1)
    keep = area > 0
    nt = nt[keep] / area[keep, None]
    cen = ((a + b + c) / 3)[keep]
    eps = 2e-6
    dp = np.array([KA.auger_distance(*q, g)[0] for q in cen + eps * nt])
    dm = np.array([KA.auger_distance(*q, g)[0] for q in cen - eps * nt])
    assert not np.any((dp < 0) & (dm > 0))  # no inward-facing triangle
    assert np.mean((dp > 0) & (dm < 0)) > 0.6  # most triangles are exposed and face outward
    A.write_auger_vtu(geom, tmp_path / "auger.vtu", n_theta=24, n_r=3)
    A.write_auger_stl(geom, tmp_path / "auger.stl", n_theta=24, n_r=3)
    m = meshio.read(tmp_path / "auger.vtu")
    assert "surface_id" in m.cell_data and len(m.cells_dict["triangle"]) > 100
    assert len(meshio.read(tmp_path / "auger.stl").cells_dict["triangle"]) > 100


# ------------------------------------------------------------------ pure-Python path
def test_runs_without_jit():
    """NUMBA_DISABLE_JIT=1 gives the same contacts as the compiled kernels."""
    code = (
        "import numpy as np\n"
        "from chips import auger as A\n"
        "from chips.kernels import auger as KA\n"
        "g = A.pack_auger(A.AugerGeometry())\n"
        "rng = np.random.default_rng(0)\n"
        "out = np.zeros((KA.MAX_AUGER_CONTACTS, 8)); rows = []\n"
        "for i in range(60):\n"
        "    p = rng.uniform([-2e-3, -2e-3, -0.5e-3], [2e-3, 2e-3, 12.5e-3])\n"
        "    n = KA.auger_contacts(p[0], p[1], p[2], 0.6e-3, g, out)\n"
        "    rows.append(np.concatenate([[n], out[:n].ravel()]))\n"
        "print(repr(np.concatenate(rows).tolist()))\n")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    nojit = np.array(eval(r.stdout))
    g = A.pack_auger(REF)
    rng = np.random.default_rng(0)
    out = np.zeros((KA.MAX_AUGER_CONTACTS, 8))
    rows = []
    for _ in range(60):
        p = rng.uniform([-2e-3, -2e-3, -0.5e-3], [2e-3, 2e-3, 12.5e-3])
        n = KA.auger_contacts(p[0], p[1], p[2], 0.6e-3, g, out)
        rows.append(np.concatenate([[n], out[:n].ravel()]))
    jit = np.concatenate(rows)
    assert jit.shape == nojit.shape
    # same branch choices: counts and surface ids identical; the converged values differ only
    # by the Newton stopping point (|du| < TOL_U -> ~TOL_U R_o in position; fastmath vs IEEE)
    tol = 10 * TOL_U * REF.outer_radius
    k = 0
    while k < len(jit):
        n = int(jit[k])
        assert int(nojit[k]) == n
        a = jit[k + 1:k + 1 + 8 * n].reshape(n, 8)
        b = nojit[k + 1:k + 1 + 8 * n].reshape(n, 8)
        assert np.array_equal(a[:, 7], b[:, 7])
        assert np.allclose(a[:, [0, 4, 5, 6]], b[:, [0, 4, 5, 6]], rtol=0, atol=tol)
        gap_a = (0.6e-3 - a[:, :1]) * a[:, 1:4]  # centre - contact point
        gap_b = (0.6e-3 - b[:, :1]) * b[:, 1:4]
        assert np.allclose(gap_a, gap_b, rtol=0, atol=tol)
        k += 1 + 8 * n
    assert len(jit) > 60 + 8 * 20  # at least 20 contacts were compared
