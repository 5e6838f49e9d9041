"""Rigid-link V kinematics."""
import math

import numpy as np
import pytest

import rotary
from rotary.kinematic_v import kinematic_tip


@pytest.mark.parametrize("alpha_deg", [15.0, 30.0, 45.0, 70.0])
def test_psi_90_closed_form(alpha_deg):
    U, a = 1.7e-6, math.radians(alpha_deg)
    d_t, d_n = kinematic_tip(U, a, math.radians(90.0), 0.3)
    assert abs(d_t) == pytest.approx(U / (math.sqrt(2) * math.sin(a)), rel=1e-12)
    assert abs(d_n) == pytest.approx(U / (math.sqrt(2) * math.cos(a)), rel=1e-12)
    ph = math.degrees(np.angle(d_t) - np.angle(d_n))
    assert ((ph + 180) % 360 - 180) == pytest.approx(-90.0, abs=1e-9)


def test_leg_extensions_are_recovered():
    """d . e_i = u_i for both legs (the definition of the rigid-link model)."""
    U, a, psi = 1e-6, math.radians(30), math.radians(55)
    d_t, d_n = kinematic_tip(U, a, psi, 0.0)
    u1 = (d_t * math.sin(a) + d_n * math.cos(a))
    u2 = (-d_t * math.sin(a) + d_n * math.cos(a))
    assert u2 == pytest.approx(U, rel=1e-12)
    assert u1 == pytest.approx(U * np.exp(-1j * psi), rel=1e-12)


def test_stage_kinematic_tip_from_base():
    p = rotary.Params(fidelity="kinematic", base=rotary.BaseMotion(source="prescribed",
                                                                    amplitude=2e-6))
    r = rotary.solve(p)
    assert r.tip_At_m == pytest.approx(2e-6 / (math.sqrt(2) * 0.5), rel=1e-12)
    assert r.tip_An_m == pytest.approx(2e-6 / (math.sqrt(2) * math.cos(math.radians(30))),
                                       rel=1e-12)
    assert math.degrees(r.tip_phase_rad) == pytest.approx(-90.0, abs=1e-9)
