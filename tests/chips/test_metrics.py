"""K_re bookkeeping, decimation and velocity helpers against hand-computable cases."""
import numpy as np
import pytest

from chips import metrics as M


def test_k_re_counts_mass_above_z_d():
    m = np.array([1.0, 2.0, 3.0, 4.0])
    z = np.array([0.0, 5.0, 3.9, 4.1])
    assert M.k_re(z, m, 4.0) == pytest.approx((2.0 + 4.0) / 10.0)
    assert M.k_re(np.zeros(4), m, 4.0) == 0.0
    # a chip exactly at z_d is not above it
    assert M.k_re(np.full(4, 4.0), m, 4.0) == 0.0


def test_ledger_exits_are_kept_and_mass_conserved():
    m = np.array([1.0, 2.0, 3.0, 4.0])
    led = M.DischargeLedger(m, z_d=4.0)
    z = np.array([1.0, 1.0, 1.0, 1.0])
    assert led.k_re(z) == 0.0
    led.record_exit(0.5, [3], 20.0)   # left through the top
    led.record_exit(0.7, [0], -1.0)   # left through the bottom
    z = np.array([np.nan, 4.5, 1.0, np.nan])
    assert led.k_re(z) == pytest.approx((4.0 + 2.0) / 10.0)
    bal = led.mass_balance([False, True, True, False])
    assert bal["in_domain_kg"] + bal["left_above_kg"] + bal["left_below_kg"] == bal["total_kg"]
    assert bal["left_above_kg"] == 4.0 and bal["left_below_kg"] == 1.0
    with pytest.raises(ValueError, match="twice"):
        led.record_exit(0.9, [3], 20.0)
    with pytest.raises(ValueError, match="mass balance"):
        led.mass_balance([True, True, True, False])  # chip 0 both left and inside


def test_k_re_never_exceeds_one_and_discharge_count():
    rng = np.random.default_rng(0)
    m = rng.random(100) + 0.1
    led = M.DischargeLedger(m, 0.0)
    led.record_exit(1.0, np.arange(50), 1.0)
    z = np.full(100, 2.0)
    assert led.k_re(z) == pytest.approx(1.0)
    assert np.count_nonzero(led.left) <= led.n_chips


def test_decimate_keeps_ends_and_bounds_count():
    t = np.sort(np.random.default_rng(1).random(1000))
    y = np.sin(t)
    td, yd = M.decimate(t, y, 50)
    assert td.size <= 50 and td[0] == t[0] and td[-1] == t[-1]
    assert np.all(np.diff(td) > 0)
    assert np.allclose(yd, np.sin(td))
    # spacing close to uniform: no gap beyond two grid cells plus the largest data gap
    assert np.diff(td).max() <= 2 * (t[-1] - t[0]) / 49 + np.diff(t).max()
    t2, y2 = M.decimate(t[:10], np.c_[y[:10], y[:10]], 50)
    assert t2.size == 10 and y2.shape == (10, 2)
    with pytest.raises(ValueError, match="n_max"):
        M.decimate(t, y, 1)


def test_cylindrical_velocity_of_rigid_rotation():
    """Rigid rotation w e_z plus axial drift: v_r = 0, v_theta = w r, v_z = drift."""
    rng = np.random.default_rng(2)
    x = rng.normal(size=(50, 3))
    w, vz = 3.0, 0.2
    v = np.cross([0, 0, w], x) + [0, 0, vz]
    vr, vt, vzz = M.cylindrical_velocity(x, v)
    assert np.allclose(vr, 0, atol=1e-14)
    assert np.allclose(vt, w * np.hypot(x[:, 0], x[:, 1]))
    assert np.allclose(vzz, vz)


def test_profile_and_broadcast():
    z = np.array([0.1, 0.2, 1.5, 1.6])
    vz = np.array([1.0, 3.0, -1.0, -1.0])
    m = np.array([1.0, 1.0, 1.0, 3.0])
    mean, mass = M.axial_velocity_profile(z, vz, m, [0, 1, 2, 3])
    assert mean[0] == pytest.approx(2.0) and mean[1] == pytest.approx(-1.0)
    assert np.isnan(mean[2]) and mass.tolist() == [2.0, 4.0, 0.0]
    assert M.per_sphere(np.array([5.0, 7.0]), [0, 0, 0, 1, 1, 1]).tolist() == [5, 5, 5, 7, 7, 7]
    c = M.velocity_colours(np.array([-1.0, 0.0, 1.0]), -1.0, 1.0)
    assert c.shape == (3, 4)
