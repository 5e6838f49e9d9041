"""The runnable examples in docs/examples/ are tests: each computes one number, checked here
against a closed form or a physical bound stated in the example (never against a number the
code produced earlier). Each example is imported, not run: plotting lives under __main__."""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest
from scipy.optimize import brentq

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
EPS0 = 8.8541878128e-12


def load(name: str):
    path = EXAMPLES / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"rpud_docs_example_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_every_example_has_a_test():
    tested = {"transducer_resonance", "rotary_torque_speed", "config_and_pipeline"}
    assert {p.stem for p in EXAMPLES.glob("*.py")} == tested


def test_transducer_rod_antiresonance_matches_ieee176_closed_form():
    ex = load("transducer_resonance")
    # PZT-8 data-sheet values of DESIGN.md s3, typed here independently of transducer.materials
    rho, s33E, d33, eps33T = 7600.0, 13.5e-12, 225e-12, 1000.0 * EPS0
    k33sq = d33 ** 2 / (s33E * eps33T)
    vD = 1.0 / math.sqrt(rho * s33E * (1.0 - k33sq))
    f_a_exact = vD / (2.0 * ex.ROD_LENGTH_M)
    assert 0.42 < k33sq < 0.43                         # the DESIGN.md value 0.4235
    assert ex.antiresonance_hz() == pytest.approx(f_a_exact, rel=1e-6)


def test_rotary_no_load_speed_matches_stick_angle_closed_form_and_bounds():
    ex = load("rotary_torque_speed")
    p = ex.example_params()
    U = p.oscillator.leg_gain * ex.BASE_AMPLITUDE_M
    a = math.radians(p.oscillator.half_angle_deg)
    psi = math.radians(p.oscillator.leg_phase_deg)
    At = U * abs(math.sin(psi / 2)) / math.sin(a)
    An = U * abs(math.cos(psi / 2)) / math.cos(a)
    N = p.drive.spring_stiffness * p.drive.spring_compression
    kc, R = p.drive.contact_stiffness, p.drive.contact_radius
    w = 2 * math.pi * ex.FREQUENCY_HZ
    assert N < kc * An                                  # the tip lifts off: theta_a < pi
    th_a = brentq(lambda t: math.sin(t) - t * math.cos(t) - math.pi * N / (kc * An), 1e-9, math.pi)
    h = An * math.cos(th_a)
    assert th_a < math.pi / 2                           # the closed form's range (docs/rotary.md)
    F0a = An * math.sin(th_a) - h * th_a
    th_0 = brentq(lambda t: 2 * (An * math.sin(t) - h * t) - F0a, 1e-12, th_a)
    omega0 = At * w * math.cos(th_0) / R
    rpm = ex.no_load_speed_rpm()
    to_rpm = 60 / (2 * math.pi)
    assert At * w * math.cos(th_a) / R * to_rpm <= rpm <= At * w / R * to_rpm
    assert rpm == pytest.approx(omega0 * to_rpm, rel=1e-6)


def test_pipeline_tip_amplitude_is_linear_in_the_drive_voltage():
    ex = load("config_and_pipeline")
    assert ex.amplitude_ratio() == pytest.approx(100.0 / 200.0, rel=1e-9)
