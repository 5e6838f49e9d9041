"""The moving-auger wall kernels (chips.kernels.auger_walls) on single spheres, against closed
forms: a sphere pressed by delta onto the shaft or onto a helicoid face of the turned and
shifted tool feels the Hertz force of a sphere on a wall, F = 4/3 E* sqrt(r) delta^1.5 (R* = r;
Hertz 1882, Johnson 1985 eq. 4.23), along the surface normal turned into the world frame - the
helicoid normal (b sin phi, -b cos phi, rho) / sqrt(rho^2 + b^2) of the upper face (do Carmo
1976, s2-5). The distance to the surfaces against brute-force sampling is tests/chips/
test_auger.py; here the frames, the normal and the force of the kernel are checked."""
import math

import numpy as np
import pytest

from chips.auger import AugerGeometry, pack_auger
from chips.kernels import auger as KA
from chips.kernels import auger_walls as kaw
from chips.kernels.contact import N_HIST, ROLLING_CODES
from chips.materials import Interaction, Material, pair_table
from chips.tool import new_skip

CHIP = Material(density=2900.0, youngs_modulus=2.6e7, poisson_ratio=0.3)
STEEL = Material(density=7800.0, youngs_modulus=2.0e11, poisson_ratio=0.29)
TAB = pair_table([CHIP, STEEL], {(0, 0): Interaction(), (0, 1): Interaction(0.5, 0.3, 0.0),
                                 (1, 1): Interaction()})
E_STAR = 1.0 / ((1 - CHIP.poisson_ratio ** 2) / CHIP.youngs_modulus
                + (1 - STEEL.poisson_ratio ** 2) / STEEL.youngs_modulus)   # Johnson eq. 4.22
R = 0.2e-3
PHI, ZTOOL = 0.7, 0.2e-3          # the tool turned and lowered: frames are exercised
# the overlap comes from a distance ~1e-3 m: round-off ~1e-16 m against delta = 2e-6 m, and the
# helicoid solver stops at |du| <= TOL_U = 1e-9 rad (error ~K du^2): 1e-9 relative is ample
RTOL = 1e-9


def _push(p_tool, g, omega=0.0, zdot=0.0, dt=1e-7):
    """Force and torque of the auger on one sphere at rest centred at p_tool (tool frame)."""
    x = np.array([KA.tool_to_world(*p_tool, PHI, ZTOOL)])
    m = np.array([CHIP.density * 4 / 3 * math.pi * R ** 3])
    f = np.zeros((1, 3))
    t = np.zeros((1, 3))
    kaw.auger_forces(x, np.zeros((1, 3)), np.zeros((1, 3)), np.array([R]), m,
                     np.zeros(1, np.int32), np.zeros(1, np.int64),
                     np.zeros((kaw.N_COMP, N_HIST)),
                     np.zeros((1, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS)), new_skip(1), g, PHI,
                     ZTOOL, omega, omega, zdot, 1, TAB, ROLLING_CODES["off"], dt, f, t)
    return x[0], f[0], t[0]


def _hertz(delta):
    return 4.0 / 3.0 * E_STAR * math.sqrt(R) * delta ** 1.5


def _between_turns(geom, theta):
    """z (tool frame) halfway between the upper face of one turn and the next lower face at
    the angle theta (right-handed flight, first full turn above the bottom)."""
    b = geom.lead_per_radian
    zl = geom.z_bottom + b * (theta + 2 * math.pi)
    return zl + geom.flight_thickness + 0.5 * (geom.pitch - geom.flight_thickness)


@pytest.mark.parametrize("handedness", [1, -1])
def test_shaft_contact_is_hertz_along_the_radius(handedness):
    geom = AugerGeometry(handedness=handedness)
    g = pack_auger(geom)
    delta = 1e-2 * R
    theta = 1.0
    rho = geom.shaft_radius + R - delta
    z = _between_turns(geom, theta)
    p = (rho * math.cos(theta), handedness * rho * math.sin(theta), z)
    x, f, t = _push(p, g)
    radial = np.array([x[0], x[1], 0.0]) / math.hypot(x[0], x[1])
    np.testing.assert_allclose(f, _hertz(delta) * radial, rtol=RTOL, atol=RTOL * _hertz(delta))
    assert np.all(t == 0.0)


@pytest.mark.parametrize("handedness", [1, -1])
def test_upper_face_contact_is_hertz_along_the_helicoid_normal(handedness):
    geom = AugerGeometry(handedness=handedness)
    g = pack_auger(geom)
    b = geom.lead_per_radian
    rho, phi = 1.0e-3, 2.0 * math.pi + 0.9          # mid-face, second turn
    c = np.array([rho * math.cos(phi), rho * math.sin(phi),
                  geom.z_bottom + geom.flight_thickness + b * phi])
    n = np.array([b * math.sin(phi), -b * math.cos(phi), rho]) / math.hypot(rho, b)
    delta = 1e-2 * R
    p = c + (R - delta) * n
    mirror = np.array([1.0, handedness, 1.0])          # left-handed: the mirror y -> -y
    x, f, t = _push(tuple(p * mirror), g)
    n_world = np.array(KA.tool_to_world_vec(*(n * mirror), PHI))
    np.testing.assert_allclose(f, _hertz(delta) * n_world, rtol=RTOL,
                               atol=RTOL * _hertz(delta))


def test_turning_tool_drags_the_sphere_along():
    """A sphere at rest on the shaft of a tool turning at Omega: the tangential force points
    along the wall's velocity Omega e_z x c at the contact, acts at the contact point (torque
    (c - x) x F_t = -r e_n x F_t), and the normal force stays the static Hertz force."""
    geom = AugerGeometry()
    g = pack_auger(geom)
    delta = 1e-2 * R
    rho = geom.shaft_radius + R - delta
    x, f, t = _push((rho, 0.0, _between_turns(geom, 0.0)), g, omega=300.0)
    radial = np.array([x[0], x[1], 0.0]) / math.hypot(x[0], x[1])
    fn = f @ radial
    ft = f - fn * radial
    wall_dir = np.cross([0.0, 0.0, 1.0], radial)
    assert fn == pytest.approx(_hertz(delta), rel=1e-6)        # at rest: no normal dashpot
    assert ft @ wall_dir > 0.0
    np.testing.assert_allclose(t, -R * np.cross(radial, ft), rtol=1e-9,
                               atol=1e-9 * R * np.linalg.norm(ft))


def test_gather_tool_load_moves_forces_and_sums_the_tool_load():
    rng = np.random.default_rng(2)
    n = 9
    x = rng.normal(size=(n, 3))
    fa = rng.normal(size=(n, 3))
    ta = rng.normal(size=(n, 3))
    f = rng.normal(size=(n, 3))
    t = rng.normal(size=(n, 3))
    cand = np.array([1, 4, 5, 8], dtype=np.int64)
    fa0, ta0, f0, t0 = fa.copy(), ta.copy(), f.copy(), t.copy()
    acc = np.zeros(3)
    kaw.gather_tool_load(cand, new_skip(cand.size), x, fa, ta, f, t, acc)
    np.testing.assert_allclose(f[cand], f0[cand] + fa0[cand], rtol=1e-15)
    np.testing.assert_allclose(t[cand], t0[cand] + ta0[cand], rtol=1e-15)
    assert np.all(fa[cand] == 0.0) and np.all(ta[cand] == 0.0)
    others = np.setdiff1d(np.arange(n), cand)
    assert np.all(f[others] == f0[others]) and np.all(fa[others] == fa0[others])
    mz = np.sum(np.cross(x[cand], fa0[cand])[:, 2] + ta0[cand, 2])
    assert acc[0] == pytest.approx(mz, rel=1e-13)
    assert acc[1] == pytest.approx(fa0[cand, 2].sum(), rel=1e-13)
    assert acc[2] == 1.0


def test_skipping_free_candidates_gives_the_full_test_forces_bit_for_bit():
    """The skip rows (auger_walls docstring) only pass over spheres that cannot touch: spheres
    on straight lines through the flute - some of them into the flight, shaft or tip - while the
    tool turns and vibrates give the same forces at every step whether the rows are carried from
    step to step or reset (every candidate fully tested), and the kernel's serial twin
    (`chips._jit.pjit_twin`) the same bits, and the tool load gathered past the free rows
    (`gather_tool_load`) the same as over every row; and the short path was really taken."""
    rng = np.random.default_rng(5)
    geom = AugerGeometry()
    g = pack_auger(geom)
    n, steps, dt = 60, 400, 2e-6
    rad = rng.uniform(0.1e-3, 0.4e-3, n)
    rho = rng.uniform(geom.shaft_radius, geom.outer_radius + 0.2e-3, n)
    th = rng.uniform(-math.pi, math.pi, n)
    z = rng.uniform(geom.z_bottom - 0.5e-3, geom.z_bottom + 4e-3, n)
    x0 = np.stack([rho * np.cos(th), rho * np.sin(th), z], 1)
    vel = rng.normal(scale=0.5, size=(n, 3))                  # ~1 mm over the run
    m = CHIP.density * 4 / 3 * math.pi * rad ** 3
    cand = np.arange(n, dtype=np.int64)
    zero = np.zeros((n, 3))
    kept = new_skip(n)
    h_kept = np.zeros((n * kaw.N_COMP, N_HIST))
    h_full = np.zeros((n * kaw.N_COMP, N_HIST))
    skipped = touched = 0
    omega, amp, freq = 12.0, 0.3e-3, 50.0
    for k in range(steps):
        t_ = k * dt
        phi, zt = omega * t_, amp * math.sin(2 * math.pi * freq * t_)
        zdot = amp * 2 * math.pi * freq * math.cos(2 * math.pi * freq * t_)
        x = x0 + vel * t_
        p = np.array([KA.world_to_tool(*xi, phi, zt) for xi in x])
        free = kept[:, 3] > 0
        skipped += int(np.sum(free & (np.sum((p - kept[:, :3]) ** 2, 1) < kept[:, 3] ** 2)))
        out = []
        h_twin = h_full.copy()
        for kern, skip, hist in ((kaw.auger_forces, kept, h_kept),
                                 (kaw.auger_forces, new_skip(n), h_full),
                                 (kaw.auger_forces.serial, new_skip(n), h_twin)):
            f, t = np.zeros((n, 3)), np.zeros((n, 3))
            kern(x, vel, zero, rad, m, np.zeros(n, np.int32), cand, hist,
                 np.zeros((n, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS)), skip, g, phi, zt,
                 omega, omega, zdot, 1, TAB, ROLLING_CODES["epsd2"], dt, f, t)
            out.append((f, t))
        for k in (1, 2):        # carried rows = reset rows; the serial twin = the parallel build
            np.testing.assert_array_equal(out[0][0], out[k][0])
            np.testing.assert_array_equal(out[0][1], out[k][1])
        np.testing.assert_array_equal(h_kept, h_full)
        np.testing.assert_array_equal(h_twin, h_full)
        touched += int(np.sum(np.any(out[1][0] != 0, axis=1)))
        loads = []      # the tool load gathered past the free rows = gathered over every row
        for rows in (kept, new_skip(n)):
            fa, ta = out[0][0].copy(), out[0][1].copy()
            fe, te, acc = np.ones((n, 3)), np.ones((n, 3)), np.zeros(3)
            kaw.gather_tool_load(cand, rows, x, fa, ta, fe, te, acc)
            assert not fa.any() and not ta.any()
            loads.append((fe, te, acc))
        for a, b in zip(*loads):
            np.testing.assert_array_equal(a, b)
        for q in np.flatnonzero(kept[:, 3] > 0):       # a free row holds the exact clearance
            d = KA.auger_distance(*kept[q, :3], g)[0]
            assert kept[q, 3] == pytest.approx(d - rad[q], abs=1e-12)
    assert touched > 100                     # contacts happened (and matched)
    assert skipped > 0.5 * n * steps         # most candidate-steps took the short path
