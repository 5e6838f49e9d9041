"""Tangential and rolling laws against rigid-body closed forms."""
import math

import numpy as np
import pytest

from chips.materials import effective_youngs_modulus

from chips_helpers import MAT, R, make_sim, plane

G = 9.81


def _rest_height(g_normal, radius=R):
    """Centre height of a sphere resting on a plane: Hertz m g = 4/3 E* sqrt(R) delta^1.5."""
    m = MAT.density * 4 / 3 * math.pi * radius ** 3
    es = effective_youngs_modulus(MAT, MAT)
    delta = (m * g_normal / (4 / 3 * es * math.sqrt(radius))) ** (2 / 3)
    return radius - delta


def test_sliding_sphere_decelerates_at_mu_g():
    """A sphere launched without spin slides with dv/dt = -mu g until rolling sets in at
    t = 2 v0 / (7 mu g); then v = 5/7 v0 (rolling without slip)."""
    mu, v0 = 0.3, 0.1
    sim = make_sim([[0, 0, _rest_height(G)]], e=0.5, mu=mu, dt=2e-6, v=[[v0, 0, 0]],
                   planes=[plane((0, 0, 0), (0, 0, 1))], gravity=(0, 0, -G))
    t_roll = 2 * v0 / (7 * mu * G)
    ts, vs = [], []
    while sim.time < 0.8 * t_roll:
        sim.step()
        if sim.time > 0.1 * t_roll:
            ts.append(sim.time)
            vs.append(sim.v[0, 0])
    a = np.polyfit(ts, vs, 1)[0]
    assert abs(a + mu * G) <= 0.01 * mu * G
    sim.run(int(1.0 * t_roll / sim.dt))
    assert abs(sim.v[0, 0] - 5 / 7 * v0) <= 0.01 * 5 / 7 * v0
    assert abs(sim.w[0, 1] * R - sim.v[0, 0]) <= 1e-3 * v0


def test_rolling_on_incline_without_slip():
    """On an incline below the friction limit (tan theta < 7/2 mu) a sphere rolls without
    slip: a = 5/7 g sin theta and v = w R."""
    th = math.radians(20.0)
    g = (G * math.sin(th), 0.0, -G * math.cos(th))
    sim = make_sim([[0, 0, _rest_height(G * math.cos(th))]], e=0.5, mu=0.5, dt=2e-6,
                   planes=[plane((0, 0, 0), (0, 0, 1))], gravity=g)
    ts, xs = [], []
    for _ in range(100):
        sim.run(100)
        ts.append(sim.time)
        xs.append(sim.x[0, 0])
    a = 2 * np.polyfit(ts, xs, 2)[0]
    a_exact = 5 / 7 * G * math.sin(th)
    assert abs(a - a_exact) <= 0.01 * a_exact
    assert abs(sim.w[0, 1] * R - sim.v[0, 0]) <= 1e-3 * abs(sim.v[0, 0])


@pytest.mark.parametrize("rolling, tol", [("cdt", 0.01), ("epsd2", 0.02)])
def test_rolling_friction_stop_distance(rolling, tol):
    """A sphere rolling at v0 under a rolling-resistance torque mu_r F_n R decelerates at
    5/7 mu_r g and stops after s = 7 v0^2 / (10 mu_r g)."""
    mur, v0 = 0.1, 0.04
    sim = make_sim([[0, 0, _rest_height(G)]], e=0.5, mu=0.5, mur=mur, rolling=rolling,
                   dt=2e-6, v=[[v0, 0, 0]], w=[[0, v0 / R, 0]],
                   planes=[plane((0, 0, 0), (0, 0, 1))], gravity=(0, 0, -G))
    s_exact = 7 * v0 ** 2 / (10 * mur * G)
    while sim.v[0, 0] > 0 and sim.time < 0.2:
        sim.step()
    assert abs(sim.x[0, 0] - s_exact) <= tol * s_exact


def _sphere_on_fixed_sphere(alpha_deg, mur, mu, t_end=0.02):
    """Displacement of a sphere resting on a fixed equal sphere (EPSD2 rolling friction), the
    contact normal alpha off the vertical (gravity tilted by alpha)."""
    from chips import clump_engine as CE
    from chips.engine import Watchdog
    from chips.materials import Interaction, pair_table
    m = MAT.density * 4 / 3 * math.pi * R ** 3
    a = math.radians(alpha_deg)
    com = np.array([[0, 0, 0], [0, 0, 2 * R - 1e-9]])
    q = np.zeros((2, 4))
    q[:, 0] = 1
    tab = pair_table([MAT], {(0, 0): Interaction(0.5, mu, mur)})
    sim = CE.ClumpSimulation(com, q, np.full(2, m), np.full((2, 3), 0.4 * m * R * R),
                             np.arange(2), np.zeros((2, 3)), np.full(2, R),
                             np.zeros(2, np.int32), [MAT], tab,
                             gravity=(G * math.sin(a), 0.0, -G * math.cos(a)), dt=4e-7,
                             skin=0.1e-3, rolling="epsd2", threads=1,
                             watchdog=Watchdog(energy_scale=m * G * R))
    sim.frozen[0] = True
    sim.run(int(t_end / sim.dt))
    return float(np.linalg.norm(sim.com[1] - com[1]))


@pytest.mark.parametrize("mur, mu, alpha_hold, alpha_roll", [(1.0, 0.6, 24.0, 29.0),
                                                             (1.6, 1.2, 36.0, 41.0)])
def test_sphere_on_sphere_rolls_off_at_tan_alpha_mur_half(mur, mu, alpha_hold, alpha_roll):
    """Statics of a sphere on an equal sphere, the normal alpha off gravity: no sliding while
    tan(alpha) < mu; no rolling while the rolling torque, R F_t = R m g sin(alpha), is below
    the EPSD2 limit mu_r r_eff F_n with r_eff = R / 2: tan(alpha) < mu_r / 2. So mu_r = 1 holds
    a sphere on a sphere only to 26.6 deg (below atan 0.6 = 31 deg), and mu_r = 2 - a lever arm
    mu_r r_eff equal to the radius, the normal force at the edge of the particle - is the
    physical end of the range (docs/chips_transport.md s5.3)."""
    assert math.tan(math.radians(alpha_hold)) < mur / 2 < math.tan(math.radians(alpha_roll)) \
        < mu
    assert _sphere_on_fixed_sphere(alpha_hold, mur, mu) < 1e-2 * R      # elastic springs only
    assert _sphere_on_fixed_sphere(alpha_roll, mur, mu) > 0.2 * R       # rolling off
