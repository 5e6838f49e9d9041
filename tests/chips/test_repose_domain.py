"""Symmetry domains of the repose scene (chips.repose.domain = half | quarter): the mirror plane
acts on a chip as its mirror image would, the insertion stays clear of the planes, the unfolded
heap is fitted like a full one."""
import math

import numpy as np
import pytest

import chips
from chips import packing as PK
from chips import repose as RP
from chips.engine import Simulation
from chips.materials import Interaction, pair_table
from chips.params import Repose
from chips.scenes import repose as R
from chips.timestep import hertz_contact_time
from chips.materials import effective_youngs_modulus

from chips_helpers import MAT, R as RAD, plane

CC = Interaction(restitution=0.5, friction=0.6, rolling_friction=0.3)


def _run(sim, n):
    for _ in range(n):
        sim.step()
    return sim.by_id("v"), sim.by_id("w")


@pytest.mark.parametrize("rolling", ["epsd2", "off"])
def test_mirror_plane_acts_as_the_mirror_image(rolling):
    """A chip thrown obliquely, spinning, at the mirror plane x = 0 leaves it as it leaves its
    own mirror image in a full domain: the pair (the chip and its image, velocities and spins
    mirrored: v_x and the in-plane spin components flip) slips by nothing at the contact, so the
    chip-chip friction (mu_s 0.6) gives no tangential force - the frictionless plane of
    `mirror_interaction` - and the normal rebound has the same restitution."""
    v0 = np.array([-0.1, 0.05, -0.03])       # towards the plane, with a tangential part
    w0 = np.array([20.0, -35.0, 50.0])       # rad/s
    gap = 1e-6
    x0 = np.array([RAD + gap, 0.0, 0.0])
    mir = np.array([-1.0, 1.0, 1.0])          # mirror in x = 0: polar vectors
    pmir = np.array([1.0, -1.0, -1.0])        # pseudo-vectors (spin)
    tc = hertz_contact_time(4.0 / 3.0 * math.pi * RAD ** 3 * MAT.density / 2, RAD / 2,
                            effective_youngs_modulus(MAT, MAT), 2 * abs(v0[0]))
    dt = tc / 400
    n = int(4 * tc / dt) + int(gap / abs(v0[0]) / dt) + 10
    tab2 = pair_table([MAT], {(0, 0): CC})
    pair = Simulation(np.array([x0, x0 * mir]), np.full(2, RAD), np.zeros(2, int), [MAT], tab2,
                      dt=dt, skin=0.1e-3, rolling=rolling, v=np.array([v0, v0 * mir]),
                      w=np.array([w0, w0 * pmir]))
    tab1 = pair_table([MAT, MAT], {(0, 0): CC, (0, 1): R.mirror_interaction(CC)})
    one = Simulation(x0[None, :], np.full(1, RAD), np.zeros(1, int), [MAT, MAT], tab1, dt=dt,
                     skin=0.1e-3, rolling=rolling, v=v0[None, :], w=w0[None, :],
                     planes=np.array([plane((0, 0, 0), (1, 0, 0), material=1)]))
    vp, wp = _run(pair, n)
    v1, w1 = _run(one, n)
    # the pair stays mirror-symmetric, and its contact carried no tangential force
    assert np.allclose(vp[1], vp[0] * mir, rtol=0, atol=1e-12)
    assert np.allclose(vp[0, 1:], v0[1:], rtol=0, atol=1e-9 * abs(v0[0]))
    # the plane: the same rebound
    assert v1[0, 0] > 0 and abs(v1[0, 0] / abs(v0[0]) - 0.5) <= 0.01 * 0.5
    assert abs(vp[0, 0] / abs(v0[0]) - 0.5) <= 0.01 * 0.5
    assert np.allclose(v1[0, 1:], v0[1:], rtol=0, atol=1e-9 * abs(v0[0]))
    # spin about the normal is kept by both; no friction, no torque on the in-plane spin
    # without rolling friction
    assert abs(wp[0, 0] - w0[0]) <= 1e-9 * abs(w0[0]) and abs(w1[0, 0] - w0[0]) <= 1e-9 * abs(w0[0])
    if rolling == "off":
        assert np.allclose(w1[0], w0, rtol=1e-12) and np.allclose(wp[0], w0, rtol=1e-12)


@pytest.mark.parametrize("domain", ["half", "quarter"])
def test_sector_insertion_clear_of_planes(domain):
    wedge = R.DOMAINS[domain][0]
    rng = np.random.default_rng(3)
    d = rng.uniform(0.4e-3, 0.6e-3, 150)
    placed, x = PK.insert_spheres(d, None, 2e-3, 6e-3 * math.pi / wedge, rng, sector=wedge)
    assert placed.sum() >= 100
    x, r = x[placed], 0.5 * d[placed]
    th = np.arctan2(x[:, 1], x[:, 0])
    rho = np.hypot(x[:, 0], x[:, 1])
    assert np.all(rho * np.sin(th) >= r * (1 - 1e-12))          # clear of y = 0
    assert np.all(rho * np.sin(wedge - th) >= r * (1 - 1e-12))  # clear of the second plane
    assert np.all(rho + r <= 2e-3 * (1 + 1e-12))
    dd = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(x.shape[0])
    assert np.all(dd >= (r[:, None] + r[None]) * (1 - 1e-12))


def test_sector_refused_with_auger_or_too_wide():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="sector"):
        PK.insert_spheres(np.full(3, 1e-4), None, 1e-3, 1e-3, rng, sector=4.0)


def test_unfolded_cone_fits_like_the_full_cone():
    """Tops sampled on a 38 deg cone over the whole plate; only the quarter x, y >= 0 kept and
    unfolded: the fit returns the cone angle as the full sample does."""
    rng = np.random.default_rng(11)
    n = 20000
    rho = 5e-3 * np.sqrt(rng.random(n))
    ph = 2 * math.pi * rng.random(n)
    r = np.full(n, 0.1e-3)
    z = np.maximum(5e-3 * math.tan(math.radians(38.0)) * (1 - rho / 5e-3), 0.0) - r
    x = np.c_[rho * np.cos(ph), rho * np.sin(ph), z]
    full = RP.repose_angle(x[:, 0], x[:, 1], x[:, 2], r, mode="radial", centre=(0.0, 0.0))
    q = (x[:, 0] > 0) & (x[:, 1] > 0)
    xu, ru = R.unfold(x[q], r[q], "quarter")
    assert xu.shape[0] == 4 * q.sum()
    quarter = RP.repose_angle(xu[:, 0], xu[:, 1], xu[:, 2], ru, mode="radial", centre=(0, 0))
    assert abs(full.angle_deg - 38.0) < 0.5 and abs(quarter.angle_deg - 38.0) < 0.5


def test_domain_with_rough_base_refused():
    with pytest.raises(ValueError, match="base_cover"):
        Repose(domain="quarter", base_cover=0.2)


def test_quarter_pour_stays_in_its_quarter():
    """A small quarter pour: every chip stays in x, y >= 0 (the mirror planes hold it), none is
    lost, and the unfolded heap is fitted; it counts as a heap of 4 n_chips."""
    p = chips.Params(threads=1, seed=5)
    sec = Repose(n_chips=120, tube_radius=1.5e-3, lift_speed=0.04, domain="quarter",
                 v_stop=1e-2)
    out = R.pour(p, sec)
    s = out["summary"]
    assert s["settled"] and s["domain"] == "quarter" and s["heap_chips"] == 4 * s["n_chips"]
    assert out["r"].size == s["n_chips"] >= 100
    assert np.all(out["x"][:, 0] >= 0.95 * out["r"]) and np.all(out["x"][:, 1] >= 0.95 * out["r"])
    assert np.all(out["x"][:, 2] >= 0.9 * out["r"])
    # The band is the measured scatter of this pour: the packing seeds 1-10 gave 15.1 +- 2.2
    # deg (mean +- sample standard deviation; 10.3-18.1, seed 5: 15.8; issue 14), and the band
    # is mean +- 3 standard deviations. Its sigma is the fit error of one flank (the other is
    # its mirror image): 0.7-1.5 deg over the ten, bounded at twice the largest; it is much
    # less than the heap-to-heap scatter, since a quarter heap scatters as the 120 chips it
    # simulates, not as the 480 it stands for (docs/chips_transport.md s5.3).
    assert 8.3 < s["angle_deg"] < 21.8 and s["sigma_deg"] < 3.0
