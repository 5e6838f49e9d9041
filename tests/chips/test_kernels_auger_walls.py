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
                     np.zeros((1, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS)), g, PHI,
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
    kaw.gather_tool_load(cand, x, fa, ta, f, t, acc)
    np.testing.assert_allclose(f[cand], f0[cand] + fa0[cand], rtol=1e-15)
    np.testing.assert_allclose(t[cand], t0[cand] + ta0[cand], rtol=1e-15)
    assert np.all(fa[cand] == 0.0) and np.all(ta[cand] == 0.0)
    others = np.setdiff1d(np.arange(n), cand)
    assert np.all(f[others] == f0[others]) and np.all(fa[others] == fa0[others])
    mz = np.sum(np.cross(x[cand], fa0[cand])[:, 2] + ta0[cand, 2])
    assert acc[0] == pytest.approx(mz, rel=1e-13)
    assert acc[1] == pytest.approx(fa0[cand, 2].sum(), rel=1e-13)
    assert acc[2] == 1.0
