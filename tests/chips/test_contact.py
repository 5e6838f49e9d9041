"""Contact law against closed forms: Hertz force, restitution, contact duration."""
import math

import numpy as np
import pytest

from chips.kernels import contact as kc
from chips.materials import damping_beta, effective_youngs_modulus
from chips.timestep import hertz_contact_time

from chips_helpers import MAT, R, make_sim, plane

E_STAR_PP = effective_youngs_modulus(MAT, MAT)


@pytest.mark.parametrize("rel", [1e-4, 1e-3, 1e-2, 5e-2])
def test_hertz_force_vs_overlap(rel):
    """Two touching, resting spheres: F = 4/3 E* sqrt(R*) delta^1.5 to 1e-10 (relative)."""
    delta = rel * R
    sim = make_sim([[0, 0, 0], [2 * R - delta, 0, 0]], e=0.5, overlap_tolerance=1.0)
    f = sim.by_id("f")
    closed = 4.0 / 3.0 * E_STAR_PP * math.sqrt(R / 2) * delta ** 1.5
    assert abs(-f[0, 0] - closed) <= 1e-10 * closed
    assert abs(f[1, 0] - closed) <= 1e-10 * closed
    assert np.all(f[:, 1:] == 0.0)
    # the named piece gives the same number
    fn, _, _ = kc.hertz(delta, 0.0, R / 2, 1.0, E_STAR_PP, 1.0, damping_beta(0.5))
    assert abs(fn - closed) <= 1e-10 * closed


def _collide(e, wall, v0=0.1, mu=0.0):
    gap = 1e-6
    if wall:
        sim = make_sim([[0, 0, R + gap]], e=e, mu=mu, v=[[0, 0, -v0]],
                       planes=[plane((0, 0, 0), (0, 0, 1))])
        m_eff, r_eff, es = sim.m[0], R, effective_youngs_modulus(MAT, MAT)
    else:
        sim = make_sim([[0, 0, 0], [2 * R + gap, 0, 0]], e=e, mu=mu,
                       v=[[v0 / 2, 0, 0], [-v0 / 2, 0, 0]])
        m_eff, r_eff, es = sim.m[0] / 2, R / 2, E_STAR_PP
    tc = hertz_contact_time(m_eff, r_eff, es, v0)
    sim.dt = tc / 400
    t_start = t_end = None
    for k in range(int(3 * tc / sim.dt) + int(gap / v0 / sim.dt) + 10):
        sim.step()
        touching = sim.f[0].any()
        if touching and t_start is None:
            t_start = sim.time - sim.dt / 2
        if t_start is not None and not touching:
            t_end = sim.time - sim.dt / 2
            break
    v = sim.by_id("v")
    v_out = v[0, 2] if wall else v[1, 0] - v[0, 0]
    return v_out / v0, t_end - t_start, tc


@pytest.mark.parametrize("wall", [False, True], ids=["head_on", "sphere_plane"])
@pytest.mark.parametrize("e", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_restitution(e, wall):
    e_sim, _, _ = _collide(e, wall)
    assert abs(e_sim - e) <= 0.01 * e


@pytest.mark.parametrize("wall", [False, True], ids=["head_on", "sphere_plane"])
def test_contact_duration_elastic(wall):
    """e = 1: the contact lasts the Hertz time 2.868 (m*^2/(R* E*^2 v))^(1/5) within 1 %."""
    e_sim, t_contact, tc = _collide(1.0, wall)
    assert abs(e_sim - 1.0) < 1e-3
    assert abs(t_contact - tc) <= 0.01 * tc
