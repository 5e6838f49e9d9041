"""Stage API: summary, stalled rotor, npz round trip, export, speed at a fed-back torque."""
import math

import numpy as np
import pytest

import rotary

PRESC = rotary.BaseMotion(source="prescribed")


def test_summary_keys():
    s = rotary.solve(rotary.Params(base=PRESC)).summary()
    for k in ("no_load_speed_rpm", "stall_torque_nm", "speed_rpm", "load_torque_nm", "tip_An_m",
              "tip_At_m", "method", "fidelity", "warnings"):
        assert k in s
    import json
    json.dumps(s)


def test_load_beyond_stall_is_stalled_not_negative():
    p = rotary.Params(base=PRESC, drive=rotary.FrictionDrive(load_torque=0.5))
    for method in ("averaged", "time"):
        from dataclasses import replace
        q = replace(p, method=method, time=rotary.TimeOptions(steps_per_cycle=100, t_end=0.005))
        r = rotary.solve(q)
        assert r.stalled and r.speed_rad_s == 0.0 and r.summary()["speed_rpm"] == 0.0
        assert any("stalled" in w for w in r.warnings)
        assert r.power_out_w == 0.0


def test_operating_point_on_curve_and_speed_at_torque():
    r = rotary.solve(rotary.Params(base=PRESC, curve_points=100))
    assert r.torque_curve_nm[0] == pytest.approx(r.stall_torque_nm)
    assert abs(r.torque_curve_nm[-1]) < 1e-9
    tq = np.interp(r.speed_rad_s, r.omega_curve_rad_s, r.torque_curve_nm)
    assert tq == pytest.approx(r.load_torque_nm, abs=1e-3 * r.stall_torque_nm)
    assert rotary.solve_speed_at_torque(r, r.load_torque_nm) == pytest.approx(r.speed_rpm,
                                                                              rel=1e-9)
    assert rotary.solve_speed_at_torque(r, 0.0) == pytest.approx(
        r.no_load_speed_rad_s * 60 / (2 * math.pi), rel=1e-9)
    assert rotary.solve_speed_at_torque(r, 1.0) == 0.0
    with pytest.raises(ValueError, match="torque = -1"):
        rotary.solve_speed_at_torque(r, -1.0)


def test_power_and_efficiency_from_coupled_base():
    p = rotary.Params()
    base = rotary.BaseDrive(frequency_hz=20000.0, amplitude_m=2e-6, phase_rad=0.0,
                            electrical_power_w=10.0)
    r = rotary.solve(p, base=base)
    assert r.power_out_w == pytest.approx(r.load_torque_nm * r.speed_rad_s)
    assert r.efficiency == pytest.approx(r.power_out_w / 10.0)
    assert 0 < r.friction_efficiency < 1                  # output <= power through the contact
    assert not any("coupled" in w for w in r.warnings)
    r2 = rotary.solve(rotary.Params(base=PRESC))
    assert math.isnan(r2.efficiency)


def test_no_load_speed_scales_with_tip_speed():
    """Omega_0 = (A_t w / R) cos(theta_0): doubling A_t at fixed A_n doubles it (c_b = 0)."""
    d = rotary.FrictionDrive(bearing_damping=0.0)
    r1 = rotary.solve(rotary.Params(fidelity="prescribed", base=PRESC, drive=d,
                                    tip=rotary.TipEllipse(tangential_amplitude=2e-6)))
    r2 = rotary.solve(rotary.Params(fidelity="prescribed", base=PRESC, drive=d,
                                    tip=rotary.TipEllipse(tangential_amplitude=4e-6)))
    assert r2.no_load_speed_rad_s == pytest.approx(2 * r1.no_load_speed_rad_s, rel=1e-9)


def test_reversed_ellipse_turns_rotor_other_way():
    r = rotary.solve(rotary.Params(fidelity="prescribed", base=PRESC,
                                   tip=rotary.TipEllipse(phase_deg=90.0)))
    assert r.rotation_sense == -1 and r.speed_rad_s > 0


def test_npz_roundtrip_and_export(tmp_path):
    r = rotary.solve(rotary.Params(base=PRESC, method="time",
                                   time=rotary.TimeOptions(steps_per_cycle=100, t_end=0.01)))
    path = r.to_npz(tmp_path / "rotary.npz")
    r2 = rotary.Result.from_npz(path)
    assert r2.summary() == r.summary()
    np.testing.assert_array_equal(r2.omega_t_rad_s, r.omega_t_rad_s)
    files = r.export(tmp_path / "out")
    names = {f.name for f in files}
    assert {"rotary_torque_speed.csv", "rotary_torque_speed.png", "rotary_tip_ellipse.png",
            "rotary_startup.csv"} <= names
    data = np.loadtxt(tmp_path / "out" / "rotary_torque_speed.csv", delimiter=",", skiprows=1)
    assert data.shape == (r.omega_curve_rad_s.size, 4)


def test_startup_time_closed_form_on_plateau():
    """Constant torque on the plateau: t = J Omega / (mu N R - T_L) (c_b = 0)."""
    from rotary.solve import startup_time_averaged
    shaft = lambda om: 0.12 + 0.0 * om   # noqa: E731
    t = startup_time_averaged(shaft, 2e-5, 2e-3, 10.0, 20.0)
    assert t == pytest.approx(2e-5 * 10.0 / (0.12 - 2e-3), rel=1e-12)


def test_startup_time_averaged_matches_time_method():
    from dataclasses import replace
    p = rotary.Params(base=PRESC)
    ra = rotary.solve(p)
    rt = rotary.solve(replace(p, method="time",
                              time=rotary.TimeOptions(steps_per_cycle=400, t_end=0.03)))
    # time method resolves the start-up to one cycle (50 us)
    assert rt.startup_time_s == pytest.approx(ra.startup_time_s, abs=1e-4)


def test_progress_reports_fractions():
    seen = []
    rotary.solve(rotary.Params(base=PRESC, method="time",
                               time=rotary.TimeOptions(steps_per_cycle=100, t_end=0.005)),
                 progress=lambda f, m: seen.append((f, m)))
    fr = [f for f, _ in seen]
    assert fr[0] == 0.0 and fr[-1] == 1.0 and all(0.0 <= f <= 1.0 for f in fr)
    assert fr == sorted(fr)
