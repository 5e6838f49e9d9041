"""BVD closed forms and the fit."""
import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

import transducer as t
from transducer.bvd import BVD, bvd_admittance, fit_bvd
from transducer.transfer_matrix import solve_tm1d

REF = BVD(C0=2.8e-9, R1=12.0, L1=0.44, C1=1.45e-10)


def test_series_resonance_is_conductance_peak():
    b = REF
    res = minimize_scalar(lambda f: -bvd_admittance(f, b.C0, b.R1, b.L1, b.C1).real,
                          bracket=(0.99 * b.f_s, b.f_s, 1.01 * b.f_s), tol=1e-12)
    assert res.x == pytest.approx(1 / (2 * np.pi * np.sqrt(b.L1 * b.C1)), rel=1e-9)


def test_parallel_resonance_is_admittance_zero_lossless():
    b = BVD(REF.C0, 0.0, REF.L1, REF.C1)
    g = lambda f: bvd_admittance(f, b.C0, 1e-300, b.L1, b.C1).imag  # noqa: E731
    fp = brentq(g, b.f_s * 1.0001, b.f_s * 1.5, xtol=1e-9, rtol=1e-15)
    assert fp == pytest.approx(b.f_s * np.sqrt(1 + b.C1 / b.C0), rel=1e-10)
    assert b.f_p == pytest.approx(fp, rel=1e-10)


def test_quality_factor_is_half_power_bandwidth():
    b = REF
    G = lambda f: bvd_admittance(f, 0.0, b.R1, b.L1, b.C1).real  # noqa: E731
    half = 0.5 / b.R1
    f1 = brentq(lambda f: G(f) - half, 0.9 * b.f_s, b.f_s)
    f2 = brentq(lambda f: G(f) - half, b.f_s, 1.1 * b.f_s)
    assert b.f_s / (f2 - f1) == pytest.approx(b.Q, rel=1e-9)
    assert b.Q == pytest.approx(2 * np.pi * b.f_s * b.L1 / b.R1, rel=1e-12)


def test_fit_recovers_known_bvd():
    b = REF
    f = np.linspace(b.f_s - 800, b.f_p + 800, 4001)
    fit = fit_bvd(f, b.admittance(f))
    for a, e in zip((fit.C0, fit.R1, fit.L1, fit.C1), (b.C0, b.R1, b.L1, b.C1)):
        assert a == pytest.approx(e, rel=1e-6)


def test_fitted_bvd_reproduces_tm1d_near_resonance():
    out = solve_tm1d(t.Params())
    fit = fit_bvd(out.fit_freq_hz, out.fit_admittance_s)
    f = np.linspace(fit.f_s - 3 * fit.f_s / fit.Q, fit.f_s + 3 * fit.f_s / fit.Q, 201)
    from transducer.transfer_matrix import admittance, build_stack
    Y, _ = admittance(build_stack(t.Params()), f)
    err = np.abs(fit.admittance(f) - Y) / np.abs(Y).max()
    assert err.max() < 0.02
    assert fit.f_s == pytest.approx(out.f_r_hz, rel=1e-4)
    # k_eff^2 of the circuit vs the model's resonance/antiresonance
    assert fit.k_eff2 == pytest.approx(out.k_eff2, rel=0.05)


def test_fit_refuses_garbage():
    with pytest.raises(ValueError, match="admittance"):
        fit_bvd(np.linspace(1, 2, 5), np.ones(5))
