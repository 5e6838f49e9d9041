"""The speed-vs-accuracy points are real timed runs, not constants (issue 9).

* rotary: every charted wall time is the measured duration of the very run that produced the
  point (checked by timing the stage's own ``run_time``/``solve`` calls from outside), the rows
  fit inside the measured wall time of the sweep call, and the rows plus the named reference
  run account for most of it;
* the generic machinery (``rpud.tradeoff.run``) carries measured times into the CSV and the
  chart: a fake stage that sleeps in proportion to its fidelity;
* a sweep that returns constant wall times longer than the call took is flagged.
"""
from __future__ import annotations

import csv
import time

import pytest

from rpud import tradeoff

UNIT_S = 0.02                 # fake stage: sleep UNIT_S * k for fidelity k
FIDELITIES = (1, 2, 4, 8)


def slow_sweep(quick: bool = False) -> list[dict]:
    """Fake stage: cost proportional to the fidelity k, error ~ 1/k^2 (a 2nd-order method)."""
    rows = []
    for k in FIDELITIES:
        t0 = time.perf_counter()
        time.sleep(UNIT_S * k)
        rows.append({"label": f"k={k}", "wall_s": time.perf_counter() - t0, "error": 1.0 / k ** 2,
                     "metric": "toy error", "default": k == 2})
    return rows


def constant_sweep(quick: bool = False) -> list[dict]:
    """A sweep that 'reports' stored wall times instead of timing anything."""
    return [{"label": f"p{i}", "wall_s": 0.5 * (i + 1), "error": 10.0 ** -i, "metric": "toy",
             "default": i == 1} for i in range(4)]


def test_rotary_points_are_the_timed_runs(monkeypatch):
    import rotary.tradeoff as rt
    rt.sweep(quick=True)                       # JIT / cache warm-up outside the measurement
    calls: list[tuple[str, float]] = []
    real_run, real_solve = rt.run_time, rt.solve

    def run_time(*a, **kw):
        t0 = time.perf_counter()
        out = real_run(*a, **kw)
        calls.append(("run_time", time.perf_counter() - t0))
        return out

    def solve(*a, **kw):
        t0 = time.perf_counter()
        out = real_solve(*a, **kw)
        calls.append(("solve", time.perf_counter() - t0))
        return out
    monkeypatch.setattr(rt, "run_time", run_time)
    monkeypatch.setattr(rt, "solve", solve)
    t0 = time.perf_counter()
    rows = rt.sweep(quick=True)
    elapsed = time.perf_counter() - t0

    walls = [r["wall_s"] for r in rows]
    assert all(w > 0 for w in walls) and len(set(walls)) > 1
    assert sum(walls) <= elapsed
    # call order in the sweep: solve (the averaged point), the converged reference run, then
    # one run_time per time-resolved point, in row order
    assert [c[0] for c in calls] == ["solve"] + ["run_time"] * len(rows)
    inner = [calls[0][1]] + [w for _, w in calls[2:]]
    for r, w in zip(rows, inner):
        # the row's time brackets the run it charts: at least the run, at most run + timer overhead
        assert w <= r["wall_s"] <= 1.5 * w + 2e-3, (r["label"], r["wall_s"], w)
    # what the rows do not account for is the reference run (the rest is Python glue)
    reference = calls[1][1]
    assert sum(walls) + reference >= 0.8 * elapsed, (sum(walls), reference, elapsed)


def test_machinery_charts_measured_times(tmp_path, monkeypatch):
    monkeypatch.setitem(tradeoff.SWEEPS, "toy_slow", (__name__, "slow_sweep"))
    drawn = []
    real_figure = tradeoff.figure

    def figure(stage, rows):
        fig = real_figure(stage, rows)
        drawn.append(fig)
        return fig
    monkeypatch.setattr(tradeoff, "figure", figure)
    lines: list[str] = []
    t0 = time.perf_counter()
    summary = tradeoff.run(["toy_slow"], tmp_path, echo=lines.append)
    elapsed = time.perf_counter() - t0

    with open(tmp_path / "toy_slow_tradeoff.csv", newline="") as fh:
        walls = [float(r["wall_s"]) for r in csv.DictReader(fh)]
    for k, w in zip(FIDELITIES, walls):
        assert UNIT_S * k <= w <= UNIT_S * k * 1.5 + 0.05, (k, w)     # the sleep, measured
    assert walls[-1] / walls[0] > 4                                    # cost follows fidelity
    assert sum(walls) <= summary["toy_slow"]["sweep_wall_s"] <= elapsed
    assert summary["toy_slow"]["warnings"] == []
    # the chart's points are the measured times (first scatter = the sweep's points)
    xs = list(drawn[0].axes[0].collections[0].get_offsets()[:, 0])
    assert xs == pytest.approx(walls, rel=1e-6)
    assert any("on the Pareto front" in ln for ln in lines)


def test_constant_wall_times_are_caught(tmp_path, monkeypatch):
    monkeypatch.setitem(tradeoff.SWEEPS, "toy_const", (__name__, "constant_sweep"))
    lines: list[str] = []
    summary = tradeoff.run(["toy_const"], tmp_path, echo=lines.append)
    (w,) = summary["toy_const"]["warnings"]
    assert "not times measured" in w and "5 s" in w                  # 0.5+1+1.5+2 s claimed
    assert any(ln.strip().startswith("WARNING") for ln in lines)
    assert tradeoff.timing_check(slow_sweep(), 10.0) is None           # real timings pass


def test_unmeasured_wall_time_is_refused(tmp_path, monkeypatch):
    monkeypatch.setitem(tradeoff.SWEEPS, "toy_zero", (__name__, "zero_sweep"))
    summary = tradeoff.run(["toy_zero"], tmp_path, echo=lambda *_: None)
    assert "no measured wall time" in summary["toy_zero"]["error"] and "wall_s = 0.0" in summary["toy_zero"]["error"]


def zero_sweep(quick: bool = False) -> list[dict]:
    return [{"label": "a", "wall_s": 0.0, "error": 0.1, "metric": "toy", "default": True}]
