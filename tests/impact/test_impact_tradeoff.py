"""Impact tradeoff rows are real timed runs; penalty breaks where the measurement says."""
import math
import time

import pytest

from impact import tradeoff

TINY = dict(budget_s=30.0, ref_t_end=0.08, ref_settle=0.02, ref_spp=8, ref_stick=1e-4, t_end=0.05, settle=0.01,
            event_spp=(2, 4), event_stick=(1e-2,), event_t_end=(), penalty_dt=(1e-7,),
            penalty_k=(), ivp_rtol=(1e-6,), ivp_t_end=0.01, ivp_settle=0.002,
            pen_ratios=(20, 2), zeno_max_events=1000, zeno_t_end=0.01)


def test_sweep_rows_are_measured_runs(monkeypatch):
    monkeypatch.setitem(tradeoff.CONFIG, "quick", TINY)
    tradeoff._warm_up()
    t0 = time.perf_counter()
    rows = tradeoff.sweep(quick=True)
    elapsed = time.perf_counter() - t0
    assert rows
    for r in rows:
        assert {"label", "wall_s", "error", "metric", "default"} <= set(r)
        assert r["wall_s"] > 0 and math.isfinite(r["error"]) and r["error"] >= 0
    # every row is its own run inside this call: constants would not fit
    assert sum(r["wall_s"] for r in rows) <= elapsed
    methods = {r["method"] for r in rows}
    assert {"event", "ivp"} <= methods
    defaults = [r for r in rows if r["default"]]
    assert {r["label"] for r in defaults} == {"event spp=4"}
    assert {r["metric"] for r in defaults} == {"impact rate", "energy per hit"}
    # the slow reference method is slower per simulated second than the default
    ivp = min(r["wall_s"] / r["t_end_s"] for r in rows if r["method"] == "ivp")
    ev = max(r["wall_s"] / r["t_end_s"] for r in rows if r["default"])
    assert ivp > ev


def test_penalty_breaks_beyond_a_measured_dt_and_refuses_at_the_limit():
    """Isolated hit vs Newton v_b+ = (1 + e) m_f v0 / (m_f + m_b): accurate at dt = t_c / 20,
    wrong (energy gain) at t_c / 2; the default refusal limit is t_c / steps_per_contact."""
    pb = tradeoff.penalty_breakdown((20, 2))
    (r1, _, e1), (r2, _, e2) = pb["rows"]
    assert abs(e1) < 0.01
    assert e2 > 0.03                       # rebound faster than the closed form: energy gain
    assert pb["first_bad_ratio"] == pytest.approx(0.5)
    assert pb["refusal_ratio"] == pytest.approx(1 / 20, rel=1e-9)
    assert f"{pb['refusal_limit_s']:.4g}" in pb["refusal_message"]


def test_tradeoff_case_keeps_percussing():
    """The tradeoff case must not be the 5 um die-out (free mass at rest on the tool, horn tip
    0.5 mm away, no horn impacts): horn/free-mass and free-mass/tool impacts go on through the
    last third of a 0.3 s window at default gravity (toward the rock)."""
    import dataclasses as dc

    from impact.params import Params
    from impact.stage import solve
    p = tradeoff.base_params()
    assert p.gravity == Params().gravity > 0          # default gravity, toward the rock
    r = solve(dc.replace(p, t_end=0.3, settle=0.1))
    late = r.event_t_s >= 0.2
    horn = (r.event_pair == 0) & (r.event_kind <= 1) & late
    tool = (r.event_pair == 1) & (r.event_kind <= 1) & late
    assert horn.sum() >= 20 and tool.sum() >= 20      # >= 200 hits/s of each in the last 0.1 s
