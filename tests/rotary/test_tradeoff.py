"""Tradeoff rows and the time method's failure points."""
import rotary
from rotary.tradeoff import time_breakdown, tradeoff_rows


def test_tradeoff_rows_shape_and_trend():
    rows = tradeoff_rows(steps=(8, 512), cycles=(20, 1000), t_end=0.03)
    for r in rows:
        assert set(r) == {"method", "fidelity", "knob", "value", "wall_s", "error"}
    by = {(r["knob"], r["value"]): r["error"] for r in rows}
    assert by[("steps_per_cycle", 8)] > 0.01 > by[("steps_per_cycle", 512)]
    assert by[("cycles", 20)] > 0.1 > 0.01 > by[("cycles", 1000)]   # start-up not finished


def test_time_breakdown_finds_limits():
    b = time_breakdown(rotary.Params(base=rotary.BaseMotion(source="prescribed")),
                       steps=(4, 8, 16, 64, 128, 256, 512), t_end=0.03)
    errs = dict((n, e) for n, _, e in b["rows"])
    assert errs[4] > 0.05                 # fewer than ~2 steps per contact: aliased
    assert errs[512] < 0.01
    assert b["coarsest_ok_steps_per_cycle"] is not None
    assert b["refusal_steps_per_cycle"] <= b["coarsest_ok_steps_per_cycle"]
    ch = {(u, n): fl for u, n, fl, _, _ in b["chatter"]}
    assert ch[("explicit", 1600)] > 50 and ch[("implicit", 1600)] <= 2.0 + 1e-9


def test_rpud_tradeoff_adapters_quick():
    import math
    from rotary.tradeoff import stability, sweep
    rows = sweep(quick=True)
    assert sum(r["default"] for r in rows) == 1
    for r in rows:
        assert {"label", "wall_s", "error", "metric", "default"} <= set(r)
        assert math.isfinite(r["wall_s"]) and r["wall_s"] > 0 and r["error"] >= 0
    st = stability(quick=True)
    assert st[0]["refused_below_steps_per_cycle"] > 0
