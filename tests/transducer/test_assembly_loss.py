"""The assembly loss factor: the stack's Q is the strain-energy-weighted mean of its parts' losses,
so it lies between 1/eta_metal and the ceramic's Qm, and the resonant amplitude scales with Q."""
import dataclasses
import math

import pytest

import transducer


def _solve(eta):
    p = dataclasses.replace(transducer.Params(), assembly_loss_factor=eta)
    r = transducer.solve(p, circuit_backend="analytic")
    q = math.sqrt(r.bvd_L1_h / r.bvd_C1_f) / r.bvd_R1_ohm
    return r, q


@pytest.mark.parametrize("eta", [0.005, 0.01, 0.02])
def test_q_between_metal_and_ceramic(eta):
    _, q = _solve(eta)
    qm = transducer.get_material("PZT-8").Qm
    assert 1.0 / eta < q < qm


def test_amplitude_scales_with_q():
    (r1, q1), (r2, q2) = _solve(0.01), _solve(0.02)
    assert (r1.tip_m_per_v / q1) == pytest.approx(r2.tip_m_per_v / q2, rel=0.02)
    assert r1.f_r_hz == pytest.approx(r2.f_r_hz, rel=1e-4)      # losses barely move f_r
