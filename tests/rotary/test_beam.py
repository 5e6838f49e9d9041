"""Beam frame fidelity: element against closed-form beam theory; symmetry; tuning."""
import math

import numpy as np
import pytest
import scipy.linalg

import rotary
from rotary.beam_frame import cowper_kappa_rectangle, frame_element, frame_response
from rotary.geometry import VGeometry

E, NU, RHO = 210e9, 0.29, 7850.0


def _cantilever(L, h, n, timoshenko):
    G = E / (2 * (1 + NU))
    A, I = h * h, h ** 4 / 12
    k, m = frame_element(E, G, RHO, A, I, cowper_kappa_rectangle(NU), L / n,
                         timoshenko=timoshenko)
    nd = 3 * (n + 1)
    K = np.zeros((nd, nd))
    M = np.zeros((nd, nd))
    for e in range(n):
        d = slice(3 * e, 3 * e + 6)
        K[d, d] += k
        M[d, d] += m
    lam = scipy.linalg.eigh(K[3:, 3:], M[3:, 3:], eigvals_only=True)
    return np.sqrt(lam) / (2 * math.pi)


def test_cantilever_bending_and_axial_vs_closed_form():
    L, h = 0.3, 6e-3                                     # slender: L/h = 50
    f = _cantilever(L, h, 40, timoshenko=False)
    fb = 1.875104 ** 2 / (2 * math.pi * L ** 2) * math.sqrt(E * h ** 4 / 12 / (RHO * h * h))
    fl = math.sqrt(E / RHO) / (4 * L)
    assert f[0] == pytest.approx(fb, rel=1e-4)
    assert np.min(np.abs(f / fl - 1)) < 1e-3
    ft = _cantilever(L, h, 40, timoshenko=True)
    assert ft[0] == pytest.approx(fb, rel=3e-3)          # shear + rotary inertia: small
    assert ft[0] < f[0]


def test_timoshenko_lowers_stubby_leg():
    f_eb = _cantilever(0.03, 6e-3, 20, timoshenko=False)[0]
    f_t = _cantilever(0.03, 6e-3, 20, timoshenko=True)[0]
    assert 0.85 < f_t / f_eb < 0.99


def test_symmetric_V_has_no_tangential_tip_motion():
    g = VGeometry(0.028, 0.028, math.radians(30), 6e-3, 6e-3)
    r = frame_response(g, E, NU, RHO, 20000.0)
    assert abs(r["tip_per_base"][0]) < 1e-10 * abs(r["tip_per_base"][1])


def test_rigid_translation_far_below_resonance():
    g = VGeometry(0.028, 0.029, math.radians(30), 6e-3, 6e-3)
    r = frame_response(g, E, NU, RHO, 1.0, loss_factor=0.0)
    np.testing.assert_allclose(r["tip_per_base"], [0.0, 1.0], atol=1e-6)


def test_tune_puts_drive_mode_at_frequency_and_phase_near_quadrature():
    p = rotary.Params(fidelity="beam", base=rotary.BaseMotion(source="prescribed",
                                                              frequency=19500.0))
    r = rotary.solve(p)
    assert r.modes_hz[0] == pytest.approx(19500.0, rel=1e-5)
    assert r.leg_length_m > rotary.params.REFERENCE_LEG_LENGTH
    assert abs(math.degrees(r.tip_phase_rad) + 90) < 10
    off = rotary.solve(rotary.Params(fidelity="beam", oscillator=rotary.Oscillator(tune=False),
                                     base=rotary.BaseMotion(source="prescribed",
                                                            frequency=19500.0)))
    assert off.tip_At_m < 0.5 * r.tip_At_m
    assert any("off the drive frequency" in w for w in off.warnings)
