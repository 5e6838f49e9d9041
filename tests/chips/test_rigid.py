"""Quaternion helpers and the NO_SQUISH rotation splitting against conservation laws and
closed forms (torque-free top, principal-axis stability, a clump on an incline)."""
import math

import numpy as np
import pytest

from chips import clumps as C
from chips.kernels import rigid as R


def rand_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def test_quaternion_algebra_against_matrices():
    rng = np.random.default_rng(0)
    a, b = rand_quat(rng), rand_quat(rng)
    v = rng.normal(size=3)
    ma, mb = R.quat_to_matrix(a), R.quat_to_matrix(b)
    assert np.allclose(ma @ ma.T, np.eye(3), atol=1e-14)
    assert np.allclose(R.quat_to_matrix(R.quat_mul(a, b)), ma @ mb, atol=1e-14)
    assert np.allclose(R.quat_rotate(a, v), ma @ v, atol=1e-14)
    assert np.allclose(R.quat_rotate_inv(a, v), ma.T @ v, atol=1e-14)
    assert np.allclose(R.quat_from_matrix(ma), a * np.sign(a[0]), atol=1e-12)
    # 90 deg about z takes e_x to e_y (right-handed)
    qz = R.quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), math.pi / 2)
    assert np.allclose(R.quat_rotate(qz, np.array([1.0, 0, 0])), [0, 1, 0], atol=1e-15)
    assert np.linalg.norm(R.quat_normalize(3.0 * a)) == pytest.approx(1.0, abs=1e-15)


def run_free(inertia, l_body0, q0, dt, n):
    quat = q0.reshape(1, 4).copy()
    lw = R.quat_rotate(q0, l_body0).reshape(1, 3)
    ine = np.asarray(inertia, float).reshape(1, 3)
    e0 = R.rotational_energy(quat, lw, ine)[0]
    l0 = lw[0].copy()
    de = 0.0
    for _ in range(n):
        R.rotate_bodies(quat, lw, ine, dt)
        de = max(de, abs(R.rotational_energy(quat, lw, ine)[0] / e0 - 1.0))
    return quat, lw, l0, de


def min_alignment(inertia, l_body0, axis, dt, n):
    """Smallest cosine between body axis `axis` and the world angular momentum over a run."""
    quat = np.array([[1.0, 0, 0, 0]])
    lw = l_body0.reshape(1, 3).copy()
    ine = np.asarray(inertia, float).reshape(1, 3)
    e = np.zeros(3)
    e[axis] = 1.0
    lhat = lw[0] / np.linalg.norm(lw[0])
    cmin = 1.0
    for _ in range(n):
        R.rotate_bodies(quat, lw, ine, dt)
        cmin = min(cmin, np.dot(R.quat_rotate(quat[0], e), lhat))
    return cmin


def test_free_asymmetric_clump_conserves_L_and_energy_second_order():
    """Torque-free triangular clump (I1 < I2 < I3 after a small distortion): world angular
    momentum conserved to round-off, |q| = 1, energy error bounded and O(dt^2)."""
    c = C.shape_centres("triangle", 1.0, 1.5)
    c[2] *= 1.3  # break the symmetry: three distinct principal moments
    p = C.clump_properties(c, np.ones(3), 1.0)
    ine = p.principal_moments
    assert np.min(np.diff(ine)) > 0.05 * ine[0]
    lb0 = np.array([0.3, 1.0, 0.2]) * ine
    q0 = rand_quat(np.random.default_rng(1))
    t_rot = 2 * math.pi / np.linalg.norm(lb0 / ine)
    errs = []
    for dt in (t_rot / 100, t_rot / 200):
        n = int(round(20 * t_rot / dt))
        quat, lw, l0, de = run_free(ine, lb0, q0, dt, n)
        # round-off only: each step rotates L_w to the body frame and back (~1e-16 per step)
        assert np.allclose(lw[0], l0, rtol=0, atol=1e-15 * n * np.linalg.norm(l0))
        assert abs(np.linalg.norm(quat[0]) - 1.0) < 1e-14
        errs.append(de)
    assert errs[0] < 5e-3
    assert 3.0 < errs[0] / errs[1] < 5.0  # second order: halving dt quarters the error


def test_symmetric_top_precession_closed_form():
    """I1 = I2: body-frame omega precesses at Omega = (I3 - I1) w3 / I1 (Euler's equations)."""
    i1, i3 = 1.0, 2.5
    w0 = np.array([0.2, 0.0, 3.0])
    ine = np.array([i1, i1, i3])
    om = (i3 - i1) * w0[2] / i1
    t_end = 2.0
    for n in (400, 800):
        dt = t_end / n
        quat, lw, l0, _ = run_free(ine, w0 * ine, np.array([1.0, 0, 0, 0]), dt, n)
        wb = R.quat_rotate_inv(quat[0], lw[0]) / ine
        exact = np.array([w0[0] * math.cos(om * t_end), w0[0] * math.sin(om * t_end), w0[2]])
        err = np.linalg.norm(wb - exact)
        if n == 400:
            e400 = err
    assert err < 2e-3 * w0[0]
    assert 3.0 < e400 / err < 5.0


@pytest.mark.parametrize("axis, stable", [(0, True), (2, True), (1, False)])
def test_principal_axis_stability(axis, stable):
    """Rotation about the least/greatest principal axis is stable, about the intermediate
    one it is not (Dzhanibekov effect) - the integrator must reproduce both."""
    ine = np.array([1.0, 2.0, 3.0])
    w = np.full(3, 1e-4)
    w[axis] = 2.0
    t_end, dt = 40.0, 0.01
    cmin = min_alignment(ine, w * ine, axis, dt, int(t_end / dt))
    if stable:
        assert cmin > 1.0 - 1e-6
    else:  # the intermediate axis flips over (periodically) within t_end
        assert cmin < -0.9


# --- incline: sliding and tipping thresholds (closed forms) ----------------------------------

def incline_run(p, beta, mu, t_end, k=2e4):
    """Clump resting on the plane z = 0 of an incline frame (gravity g (sin b, 0, -cos b),
    g = 1), line axis along the slope; linear spring-dashpot normal contact and a Coulomb-capped
    tangential spring at each sphere-plane contact. Returns (com x-displacement, tilt deg)."""
    g = np.array([math.sin(beta), 0.0, -math.cos(beta)])
    m = p.mass
    r = p.radii
    n_s = 3
    # body x (least inertia) along the slope (+x), lying down
    quat = np.array([[1.0, 0.0, 0.0, 0.0]])
    com = np.array([[0.0, 0.0, r[0] - m * math.cos(beta) / (3 * k)]])
    vel = np.zeros((1, 3))
    lw = np.zeros((1, 3))
    ine = p.principal_moments.reshape(1, 3)
    owner = np.zeros(n_s, np.int64)
    offs = p.offsets.copy()
    ms = m / n_s
    cn = 2.0 * math.sqrt(k * ms) * 0.7
    kt = 0.5 * k
    ct = 2.0 * math.sqrt(kt * ms) * 0.7
    spring = np.zeros((n_s, 3))
    dt = 0.05 * math.sqrt(ms / k)
    x = np.zeros((n_s, 3))
    vs = np.zeros((n_s, 3))
    om = np.zeros((1, 3))
    F = np.zeros((1, 3))
    T = np.zeros((1, 3))

    def forces():
        R.sphere_positions(com, quat, owner, offs, x)
        R.angular_velocity(quat, lw, ine, om)
        R.sphere_velocities(com, vel, om, quat, owner, offs, vs)
        fs = np.zeros((n_s, 3))
        ts = np.zeros((n_s, 3))
        for s in range(n_s):
            d = r[s] - x[s, 2]
            if d <= 0:
                spring[s] = 0
                continue
            # contact point velocity: v + w x (-r e_z)
            vc = vs[s] + np.cross(om[0], np.array([0, 0, -r[s]]))
            fn = max(k * d - cn * vc[2], 0.0)
            vt = np.array([vc[0], vc[1], 0.0])
            spring[s] += vt * dt
            ft = -kt * spring[s] - ct * vt
            if np.linalg.norm(ft) > mu * fn:
                ft = -mu * fn * spring[s] / max(np.linalg.norm(spring[s]), 1e-300)
                spring[s] = -ft / kt
            f = np.array([ft[0], ft[1], fn])
            fs[s] = f
            ts[s] = np.cross(np.array([0, 0, -r[s]]), f)  # force at the contact point
        R.gather_wrench(com, quat, owner, offs, fs, ts, F, T)
        F[0] += m * g

    forces()
    x0 = com[0, 0]
    for _ in range(int(t_end / dt)):
        vel += 0.5 * dt * F / m
        lw += 0.5 * dt * T
        com += dt * vel
        R.rotate_bodies(quat, lw, ine, dt)
        forces()
        vel += 0.5 * dt * F / m
        lw += 0.5 * dt * T
    axis = R.quat_rotate(quat[0], np.array([1.0, 0, 0]))
    return com[0, 0] - x0, math.degrees(math.asin(min(1.0, abs(axis[2]))))


def line_clump(spacing):
    return C.clump_properties(C.shape_centres("line", 1.0, spacing), np.ones(3), 1.0)


def test_incline_sliding_threshold_and_acceleration():
    """Sliding starts at tan(beta) = mu; when sliding, a = g (sin b - mu cos b)."""
    p = line_clump(1.9)  # tipping only above atan(1.9) = 62 deg
    mu = 0.5             # sliding above atan(0.5) = 26.6 deg
    t = 4.0
    dx, tilt = incline_run(p, math.radians(25.0), mu, t)  # 1.6 deg below: sticks
    assert abs(dx) < 1e-3 and tilt < 0.1
    dx, tilt = incline_run(p, math.radians(28.0), mu, t)  # 1.4 deg above: slides
    assert dx > 0.05
    b = math.radians(32.0)
    dx, tilt = incline_run(p, b, mu, t)
    expect = 0.5 * (math.sin(b) - mu * math.cos(b)) * t * t
    assert dx == pytest.approx(expect, rel=0.03)
    assert tilt < 0.5


def test_incline_tipping_threshold():
    """Tipping over the downhill sphere starts when the gravity line through the centre of
    mass (height r above the plane) leaves the support: tan(beta) = s / r (s = spacing r);
    spacing 1 -> 45 deg. mu = 2 keeps it from sliding (63 deg)."""
    p = line_clump(1.0)
    dx, tilt = incline_run(p, math.radians(43.0), 2.0, 5.0)
    assert tilt < 0.2 and abs(dx) < 5e-3  # static deflection of the compliant contacts only
    dx, tilt = incline_run(p, math.radians(47.0), 2.0, 5.0)
    assert tilt > 5.0  # (the overturning torque starts from zero at the threshold: slow start)


def test_small_half_angle_cos_sin_within_one_ulp_of_libm():
    """The rotor's cos/sin of a half-angle (Taylor polynomials below SMALL_HALF_ANGLE, libm
    above) against math.cos/sin: within 1 ulp on both sides of the switch, and exactly libm's
    above it (a wrong coefficient or a missing term gives >> 1 ulp near the switch)."""
    rng = np.random.default_rng(3)
    a0 = R.SMALL_HALF_ANGLE
    small = np.concatenate([rng.uniform(-a0, a0, 20000), 10.0 ** rng.uniform(-12, np.log10(a0),
                                                                            20000),
                            [a0, -a0, 0.0, 1e-300]])
    for a in small:
        c, s = R.cos_sin_half(a)
        assert abs(c - math.cos(a)) <= np.spacing(math.cos(a))
        assert abs(s - math.sin(a)) <= np.spacing(abs(math.sin(a))) or s == math.sin(a)
    for a in (np.nextafter(a0, 1.0), 0.01, -0.3, 2.0):
        assert R.cos_sin_half(a) == (math.cos(a), math.sin(a))


def test_frozen_bodies_are_not_integrated_and_their_spheres_stay():
    """integrate_first leaves a frozen (parked) body and its spheres exactly as parked, and
    integrates the others as rotate_bodies + sync_spheres would (to round-off)."""
    rng = np.random.default_rng(5)
    nb = 6
    quat = np.array([rand_quat(rng) for _ in range(nb)])
    com = rng.normal(size=(nb, 3))
    vel = rng.normal(size=(nb, 3))
    ine = 1.0 + rng.random((nb, 3))
    lw = rng.normal(size=(nb, 3))
    frozen = np.zeros(nb, dtype=np.bool_)
    frozen[[1, 4]] = True   # moving and spinning: "not integrated" must hold whatever they carry
    owner = np.repeat(np.arange(nb), 2)
    off = 0.1 * rng.normal(size=(2 * nb, 3))
    z3 = lambda n: np.zeros((n, 3))  # noqa: E731
    omega, x, v, w = z3(nb), z3(2 * nb), z3(2 * nb), z3(2 * nb)
    R.sync_spheres(com, vel, quat, lw, ine, owner, off, omega, x, v, w)
    before = [a.copy() for a in (quat, com, x, v, w)]
    before_lw = lw.copy()
    q_ref, lw_ref = quat.copy(), lw.copy()
    dt = 1e-3
    R.rotate_bodies(q_ref, lw_ref, ine, dt)
    R.integrate_first(com, vel, quat, lw, np.ones(nb), ine, frozen, owner, off, z3(2 * nb),
                      z3(2 * nb), z3(nb), z3(nb), omega, x, v, w, 0.0, 0.0, 0.0, dt, False)
    sf = frozen[owner]
    for a, b in zip((quat, com), before[:2]):
        assert np.array_equal(a[frozen], b[frozen])
    assert np.array_equal(lw[frozen], before_lw[frozen])
    for a, b in zip((x, v, w), before[2:]):
        assert np.array_equal(a[sf], b[sf])
    live = ~frozen
    assert np.allclose(quat[live], q_ref[live], rtol=0, atol=1e-15)
    assert np.allclose(lw[live], lw_ref[live], rtol=0, atol=1e-14)
    xs, vs, ws = z3(2 * nb), z3(2 * nb), z3(2 * nb)
    R.sync_spheres(com, vel, quat, lw, ine, owner, off, z3(nb), xs, vs, ws)
    for a, b in ((x, xs), (v, vs), (w, ws)):
        assert np.allclose(a[~sf], b[~sf], rtol=0, atol=1e-14)
