"""Averaged friction drive: closed form against mu N R, the plateau, and brute-force averaging."""
import math

import numpy as np
import pytest

from rotary.friction_averaged import (contact_half_angle, drive_state,
                                      instantaneous_friction_torque)

F = 20000.0
W = 2 * math.pi * F
BASE = dict(frequency_hz=F, preload=20.0, contact_stiffness=5e7, mu=0.3, radius=0.02)


def _brute(omega, An, At, phase, n=2 ** 23, chunks=8):
    """Midpoint average over one period of the instantaneous torque and power (no closed form)."""
    th_a, h = contact_half_angle(BASE["preload"], BASE["contact_stiffness"], An)
    T = 1.0 / F
    tq = pw = nsum = 0.0
    m = n // chunks
    for c in range(chunks):
        t = (np.arange(c * m, (c + 1) * m) + 0.5) * (T / n)
        tau = instantaneous_friction_torque(t, omega, frequency_hz=F, An=An, At=At, phi_n=0.0,
                                            phi_t=phase, h=h,
                                            contact_stiffness=BASE["contact_stiffness"],
                                            mu=BASE["mu"], radius=BASE["radius"])
        vt = -At * W * np.sin(W * t + phase)
        N = BASE["contact_stiffness"] * np.maximum(An * np.cos(W * t) - h, 0.0)
        tq += tau.sum()
        pw += (tau / BASE["radius"] * vt).sum()
        nsum += N.sum()
    return tq / n, pw / n, nsum / n


def _closed(omega, An, At, phase):
    t, p = drive_state(np.array([omega]), An=An, At=At, phase_rad=phase, **BASE)
    return float(t[0]), float(p[0])


def test_preload_balance_mean_normal_force():
    An = 2e-6
    _, _, nmean = _brute(0.0, An, 3e-6, -math.pi / 2, n=2 ** 20, chunks=1)
    assert nmean == pytest.approx(BASE["preload"], rel=1e-6)


def test_stall_torque_is_mu_N_R():
    t0, _ = _closed(0.0, 2e-6, 3e-6, -math.pi / 2)
    assert t0 == pytest.approx(0.3 * 20.0 * 0.02, rel=1e-12)


def test_plateau_up_to_At_w_cos_theta_a():
    An, At = 2e-6, 3e-6
    th_a, _ = contact_half_angle(BASE["preload"], BASE["contact_stiffness"], An)
    assert th_a < math.pi / 2
    om_end = At * W * math.cos(th_a) / BASE["radius"]
    mnr = 0.3 * 20.0 * 0.02
    om = np.linspace(0.0, om_end * (1 - 1e-9), 50)
    t, _ = drive_state(om, An=An, At=At, phase_rad=-math.pi / 2, **BASE)
    np.testing.assert_allclose(t, mnr, rtol=1e-12)
    # beyond the end the brake zone opens at the contact edge, where N -> 0: the torque falls
    # quadratically, strictly below mu N R
    t_after, _ = drive_state(om_end * np.array([1.01, 1.1]), An=An, At=At,
                             phase_rad=-math.pi / 2, **BASE)
    assert t_after[0] < mnr * (1 - 1e-6)
    assert t_after[1] < mnr * (1 - 1e-3)


@pytest.mark.parametrize("omega_frac,phase_deg,An", [
    (0.0, -90.0, 2e-6), (0.5, -90.0, 2e-6), (0.8, -90.0, 2e-6), (0.95, -60.0, 2e-6),
    (0.3, -120.0, 1.0e-6),      # theta_a > 90 deg
    (0.6, -90.0, 0.3e-6),       # permanent contact (preload > k_c A_n)
])
def test_closed_form_equals_brute_force_average(omega_frac, phase_deg, An):
    At = 3e-6
    omega = omega_frac * At * W / BASE["radius"]
    ph = math.radians(phase_deg)
    t_c, p_c = _closed(omega, An, At, ph)
    t_b, p_b, _ = _brute(omega, An, At, ph)
    scale = BASE["mu"] * BASE["preload"] * BASE["radius"]
    assert abs(t_c - t_b) < 1e-6 * scale
    assert abs(p_c - p_b) < 1e-6 * BASE["mu"] * BASE["preload"] * At * W


def test_no_load_stick_angle_balances_drive_and_brake():
    """Omega_0 = (A_t w / R) cos(theta_0) with 2 F(0, theta_0) = F(0, theta_a) (c_b = 0)."""
    from scipy.optimize import brentq
    An, At = 2e-6, 3e-6
    th_a, h = contact_half_angle(BASE["preload"], BASE["contact_stiffness"], An)
    Fint = lambda b: An * math.sin(b) - h * b   # noqa: E731
    th0 = brentq(lambda b: 2 * Fint(b) - Fint(th_a), 1e-9, th_a)
    om0 = At * W * math.cos(th0) / BASE["radius"]
    t_c, _ = _closed(om0, An, At, -math.pi / 2)
    assert abs(t_c) < 1e-12
    t_b, _, _ = _brute(om0, An, At, -math.pi / 2, n=2 ** 21, chunks=2)
    assert abs(t_b) < 1e-5 * BASE["mu"] * BASE["preload"] * BASE["radius"]
    # the cos(theta_a) speed is the END of the plateau, below the no-load speed
    assert math.cos(th_a) < math.cos(th0)


def test_reversed_ellipse_drives_backward():
    t_f, _ = _closed(0.0, 2e-6, 3e-6, -math.pi / 2)
    t_r, _ = _closed(0.0, 2e-6, 3e-6, +math.pi / 2)
    assert t_r == pytest.approx(-t_f, rel=1e-12)


def test_torque_non_increasing_in_speed():
    om = np.linspace(-50, 100, 400)
    t, _ = drive_state(om, An=1.5e-6, At=3e-6, phase_rad=math.radians(-70), **BASE)
    assert np.all(np.diff(t) <= 1e-15)
