"""Time-resolved stick-slip: convergence to the averaged closed form and failure points."""
import math
import os
import subprocess
import sys

import pytest

import rotary
from rotary.friction_averaged import drive_state, speed_at_torque
from rotary.friction_time import run_time

KW = dict(frequency_hz=20000.0, An=2e-6, At=3e-6, phase_rad=-math.pi / 2, preload=20.0,
          contact_stiffness=5e7, mu=0.3, radius=0.02)


def _averaged_speed(cb, TL):
    f = lambda om: float(drive_state(om, **KW)[0][0]) - cb * om   # noqa: E731
    return speed_at_torque(f, TL, KW["At"] * 2 * math.pi * 2e4 / 0.02)[0]


@pytest.mark.parametrize("TL", [0.0, 2e-3, 0.06])
def test_time_converges_to_averaged(TL):
    ref = _averaged_speed(1e-6, TL)
    errs = []
    for n in (200, 800):
        r = run_time(**KW, inertia=2e-5, bearing_damping=1e-6, load_torque=TL,
                     steps_per_cycle=n, t_end=0.04, average_cycles=100)
        errs.append(abs(r["steady_omega_rad_s"] / ref - 1.0))
        assert r["drift"] < 1e-3
    assert errs[-1] < 0.01


def test_heavier_rotor_less_ripple_bias():
    """The averaged model assumes constant speed within a cycle: exact as J -> infinity."""
    ref = _averaged_speed(1e-6, 2e-3)
    light = run_time(**KW, inertia=1e-6, bearing_damping=1e-6, load_torque=2e-3,
                     steps_per_cycle=800, t_end=0.01)
    heavy = run_time(**KW, inertia=2e-5, bearing_damping=1e-6, load_torque=2e-3,
                     steps_per_cycle=800, t_end=0.04)
    e_l = abs(light["steady_omega_rad_s"] / ref - 1)
    e_h = abs(heavy["steady_omega_rad_s"] / ref - 1)
    assert e_h < e_l


def test_startup_transient_from_rest():
    r = run_time(**KW, inertia=2e-5, bearing_damping=1e-6, load_torque=2e-3,
                 steps_per_cycle=200, t_end=0.03)
    om = r["omega_rad_s"]
    assert om[0] < 0.2 * r["steady_omega_rad_s"]
    # early on the rotor is on the plateau: J dOmega/dt = mu N R - T_L - c_b Omega
    t1 = r["t_s"][9]
    expect = (0.3 * 20 * 0.02 - 2e-3) * t1 / 2e-5
    assert om[9] == pytest.approx(expect, rel=0.05)
    assert 0 < r["startup_time_s"] < 0.03


def test_time_load_beyond_stall_never_runs_backward():
    """Mean drive torque mu N R = 0.12 N m < T_L: at most a ratcheting creep (the friction peaks
    exceed the dry load for part of each cycle), never a backward speed."""
    r = run_time(**KW, inertia=2e-5, bearing_damping=1e-6, load_torque=0.2,
                 steps_per_cycle=100, t_end=0.005)
    assert (r["omega_rad_s"] >= 0).all()
    assert r["steady_omega_rad_s"] < 0.01 * _averaged_speed(1e-6, 0.0)
    r = run_time(**KW, inertia=2e-5, bearing_damping=1e-6, load_torque=0.5,
                 steps_per_cycle=100, t_end=0.005)   # above the peak friction torque: at rest
    assert r["steady_omega_rad_s"] == 0.0


def test_explicit_friction_chatters_where_rotor_sticks():
    """Light rotor (it can follow the tip): the explicit sign(v_rel) update flips the slip
    direction every few steps (more with smaller dt); the implicit update sticks instead."""
    light = dict(KW, inertia=1e-7, bearing_damping=1e-6, load_torque=2e-3, t_end=0.003)
    flips_e = [run_time(**light, steps_per_cycle=n, explicit=True)["flips_per_cycle"]
               for n in (100, 400)]
    imp = run_time(**light, steps_per_cycle=400, explicit=False)
    assert flips_e[0] > 10 and flips_e[1] > 3 * flips_e[0]
    assert imp["flips_per_cycle"] <= 2.0 + 1e-9
    assert imp["stick_fraction"] > 0.3
    # the heavy reference rotor never sticks: both updates agree
    heavy = dict(KW, inertia=2e-5, bearing_damping=1e-6, load_torque=2e-3, t_end=0.03,
                 steps_per_cycle=200)
    a = run_time(**heavy, explicit=True)["steady_omega_rad_s"]
    b = run_time(**heavy, explicit=False)["steady_omega_rad_s"]
    assert a == pytest.approx(b, rel=2e-3)


def test_stage_time_method_summary():
    p = rotary.Params(method="time", base=rotary.BaseMotion(source="prescribed"),
                      time=rotary.TimeOptions(steps_per_cycle=200, t_end=0.03))
    r = rotary.solve(p)
    s = r.summary()
    assert s["method"] == "time"
    assert s["speed_rpm"] == pytest.approx(s["averaged_speed_rpm"], rel=0.01)
    assert r.t_s.size == 600 and s["startup_time_s"] > 0


def test_runs_without_jit():
    code = ("import math; from rotary.friction_time import run_time;"
            "r = run_time(frequency_hz=2e4, An=2e-6, At=3e-6, phase_rad=-math.pi/2, preload=20.,"
            " contact_stiffness=5e7, mu=0.3, radius=0.02, inertia=2e-5, bearing_damping=1e-6,"
            " load_torque=2e-3, steps_per_cycle=40, t_end=5e-4, average_cycles=2);"
            "assert r['steady_omega_rad_s'] > 0; print('ok')")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert "ok" in out.stdout
