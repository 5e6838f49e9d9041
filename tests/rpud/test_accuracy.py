"""rpud --accuracy: monotone in TOL, slender stack -> tm1d and the reference -> fe2d at 1 %,
and the estimates bracket the measured error on closed-form cases (issue 17)."""
from __future__ import annotations

import math
from dataclasses import replace

import pytest

from rpud.accuracy import choose, load_table, pick
from rpud.config import resolve
from rpud.stages import available, params_classes, presets
from transducer import Params
from transducer.accuracy import tm1d_indicator
from transducer.params import Layer

STAGES = available()


def _config(**sections):
    c = resolve(params_classes(STAGES), stage_presets=presets(STAGES))
    return c if not sections else type(c)(sections={**c.sections, **sections})


def _slender():
    D = 0.002
    return Params(layers=(
        Layer(kind="metal", material="steel", length=0.03, outer_diameter=D),
        Layer(kind="piezo", material="PZT-8", length=0.005, outer_diameter=D, rings=4, poling=1),
        Layer(kind="metal", material="Ti-6Al-4V", length=0.05, outer_diameter=D)),
        target_frequency=20897.5)


def test_looser_tolerance_never_costs_more():
    names = [n for n in ("transducer", "impact", "rotary", "chips") if n in STAGES]
    cfg = _config()
    prev = None
    for tol in (0.003, 0.01, 0.02, 0.05, 0.1, 0.3, 1.0):
        _, rep = choose(cfg, STAGES, names, tol)
        costs = {n: r["cost_s"] for n, r in rep["stages"].items()}
        if prev is not None:
            for n in costs:
                assert costs[n] <= prev[n] + 1e-12, (n, tol)
        prev = costs


def test_pick_cheapest_within_tol_else_most_accurate():
    opts = [{"label": "a", "error": {"x": 0.1}, "cost_s": 1.0},
            {"label": "b", "error": {"x": 0.01}, "cost_s": 5.0},
            {"label": "c", "error": {"x": 0.02, "y": 0.005}, "cost_s": 2.0}]
    assert pick(opts, 0.05)[0]["label"] == "c"
    assert pick(opts, 0.2)[0]["label"] == "a"
    best, met = pick(opts, 0.001)
    assert best["label"] == "b" and not met


def test_one_percent_picks_tm1d_for_slender_and_fe2d_for_reference():
    table = load_table()
    _, rep = choose(_config(transducer=_slender()), STAGES, ["transducer"], 0.01, table)
    assert rep["stages"]["transducer"]["chosen"] == "tm1d"
    cfg, rep = choose(_config(), STAGES, ["transducer"], 0.01, table)
    assert rep["stages"]["transducer"]["chosen"].startswith("fe2d")
    assert cfg.transducer.fidelity == "fe2d"


def test_tm1d_indicator_brackets_bar_and_slender_langevin():
    """Closed forms: the Rayleigh-Love bar (its lateral-inertia term is the exact first-order
    correction) and the slender Langevin stack against the 1D half-wave equation (tm1d is that
    equation); the measured fe2d differences are in transducer.accuracy.CALIBRATION."""
    from transducer.accuracy import CALIBRATION
    from transducer.materials import get_material
    st = get_material("steel")
    L, a = 0.1, 0.0025
    c0 = math.sqrt(st.E / st.rho)
    k = math.pi / L
    rl = 1 / math.sqrt(1 + st.nu ** 2 * k ** 2 * a ** 2 / 2) - 1      # Rayleigh-Love vs 1D
    bar = Params(layers=(Layer(kind="metal", material="steel", length=L / 2, outer_diameter=2 * a),
                         Layer(kind="piezo", material="PZT-8", length=0.0005,
                               outer_diameter=2 * a, rings=2),
                         Layer(kind="metal", material="steel", length=L / 2, outer_diameter=2 * a)),
                 target_frequency=c0 / (2 * L))
    ind = tm1d_indicator(bar)
    assert ind["f_r_hz"] >= abs(rl)
    measured = dict((c[0][:20], c[1:]) for c in CALIBRATION)
    assert ind["f_r_hz"] >= measured["steel bar L 100 mm D"][0]
    s = tm1d_indicator(_slender())
    assert s["f_r_hz"] >= measured["slender Langevin D 2"][0]
    assert s["tip_amplitude_m"] >= measured["slender Langevin D 2"][1]
    assert s["tip_amplitude_m"] < 0.01 and s["f_r_hz"] < 1e-3


def test_stubby_reference_warns_on_tm1d():
    from transducer.accuracy import error_estimates, range_warnings
    p = Params()
    est = error_estimates(p, type("R", (), {"fidelity": "tm1d"})(), {})
    assert est["f_r_hz"]["value"] > 0.0366          # measured tm1d - fe2d on the reference
    assert any("1D assumption" in w for w in range_warnings(p, est))


def test_fe2d_richardson_brackets_the_pzt_rod():
    """33 rod, P2: the estimate of the h = 12.5 mm run brackets its error against IEEE 176."""
    from transducer.accuracy import fe2d_richardson
    from tests.transducer.test_fe2d import PZT, _ieee176_rod, _rod
    from transducer.fe2d import working_mode
    L, a, h = 0.1, 0.0025, 12.5e-3
    fr0, _ = _ieee176_rod(PZT, L)
    f = working_mode(_rod(PZT, L, a, h), fr0, 4).f_r_hz
    p = Params(layers=(Layer(kind="piezo", material="PZT-8", length=L / 2, outer_diameter=2 * a,
                             rings=2),), target_frequency=fr0, fidelity="fe2d")
    p = replace(p, fe=replace(p.fe, mesh_size=h, grading=1.0))
    est = fe2d_richardson(p, f)["value"]
    # the 1D closed form itself is off by the rod's lateral inertia (~2e-4, test_fe2d.py)
    assert est >= abs(f / fr0 - 1) - 3e-4


def test_coarse_fe_mesh_warns():
    from transducer.accuracy import range_warnings
    p = replace(Params(fidelity="fe2d"), fe=replace(Params().fe, mesh_size=0.05))
    w = range_warnings(p, {"f_r_hz": {"value": 0.04}})
    assert w and "mesh too coarse" in w[0]


def test_penalty_hit_estimate_brackets_hertz_newton():
    """One penalty hit against the Newton closed form at ratios between the tabulated ones."""
    from impact.accuracy import penalty_hit_error
    from impact.tradeoff import _single_hit
    from impact.contact import contact_duration, fit_damping
    from impact.penalty import pair_masses
    table = load_table()["impact"]
    _, _, p, mk = _single_hit(1e-8, 20)
    _, tau = fit_damping(mk.e_t, p.penalty.contact_law)
    tc = contact_duration(pair_masses(mk)[1], p.penalty.stiffness, 1.0, tau)
    for r in (0.03, 0.2, 0.3):
        vb, exact, _, _ = _single_hit(tc * r, 4, v_check=1e-6)
        assert penalty_hit_error(r, table) >= abs(vb / exact - 1), r


def test_impact_stat_error_shrinks_with_window():
    from impact.accuracy import stat_err_at
    t = load_table()["impact"]
    a, b = stat_err_at(0.8, t), stat_err_at(8.0, t)
    for k in a:
        assert b[k] == pytest.approx(a[k] / math.sqrt(10))


def test_chips_estimate_says_scatter_dominates():
    """No difference resolved beyond the floor: the estimate is the scatter of one run alone
    (the shipped entry's shape, chips.tradeoff.table_entry)."""
    from chips import Params as CP
    from chips.accuracy import error_estimates
    p = CP()
    fam = [{"value": p.dt_fraction, "diff": 0.02, "ci_hw": 0.05, "resolved": False},
           {"value": 0.05, "diff": 0.0, "ci_hw": 0.04, "resolved": False, "reference": True}]
    tab = {"scatter": {"value": 0.05, "seeds": [1, 2, 3, 4]}, "simulated_s": 0.4,
           "families": {"dt_fraction": fam}}
    e = error_estimates(p, None, tab)["K_re_final"]
    assert e["resolved"] is False and "scatter" in e["method"] and "dominates" in e["method"]
    assert e["value"] == pytest.approx(0.05)
    assert "not resolved" in e["parts"][f"dt_fraction = {p.dt_fraction:.3g}"]
    assert set(load_table()["chips"]) >= {"scatter", "families", "simulated_s"}
