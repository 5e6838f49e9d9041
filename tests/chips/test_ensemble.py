"""Seed-ensemble arithmetic of the DEM tradeoff (chips/ensemble.py, chips/tradeoff.analyse):
the t-interval and Welch's difference against closed forms and coverage on normal samples of
known mean, the floor logic, and the accuracy estimate read from a shipped entry."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from chips import ensemble as E
from chips import tradeoff as CT

T975_3 = 3.182446305284263      # Student t, 0.975 quantile, 3 dof (tables)
T975_6 = 2.446911848791681      # 6 dof


def test_mean_ci_closed_form():
    c = E.mean_ci([1.0, 2.0, 3.0, 4.0])
    sd = math.sqrt(5.0 / 3.0)
    assert c["mean"] == pytest.approx(2.5)
    assert c["sd"] == pytest.approx(sd)
    assert c["hw"] == pytest.approx(T975_3 * sd / 2.0)


def test_welch_equal_variances_is_pooled_t():
    # equal n and equal sample variances: Welch's dof is 2(n - 1) and the interval the pooled one
    a, b = np.array([1.0, 2.0, 3.0, 4.0]), np.array([11.0, 12.0, 13.0, 14.0])
    d = E.diff_ci(a, b)
    assert d["diff"] == pytest.approx(-10.0)
    assert d["dof"] == pytest.approx(6.0)
    assert d["hw"] == pytest.approx(T975_6 * math.sqrt(2 * (5.0 / 3.0) / 4))
    assert d["paired_hw"] == pytest.approx(0.0, abs=1e-12)     # a - b is constant


@pytest.mark.parametrize("n", [4, 8])
def test_coverage_on_normal_samples(n):
    """95 % intervals of the mean and of a difference (unequal sd) cover the known values in
    95 % of 4000 draws (binomial sd 0.0034: +-0.015 is over 4 sd)."""
    rng = np.random.default_rng(7)
    m = 4000
    a = rng.normal(0.3, 0.05, size=(n, m))
    b = rng.normal(0.2, 0.15, size=(n, m))
    c = E.mean_ci(a)
    assert np.mean(np.abs(c["mean"] - 0.3) <= c["hw"]) == pytest.approx(0.95, abs=0.015)
    d = E.diff_ci(a, b)
    assert np.mean(np.abs(d["diff"] - 0.1) <= d["hw"]) == pytest.approx(0.95, abs=0.015)


def test_floor_logic():
    assert E.resolved(0.10, 0.05, 0.03)
    assert not E.resolved(0.04, 0.05, 0.03)          # interval contains 0
    assert not E.resolved(-0.04, 0.03, 0.05)         # inside the reference mean's half-width
    assert E.resolved(-0.06, 0.03, 0.05)
    fl = E.floor([1.0, 2.0, 3.0, 4.0])
    assert fl["sd_one_run"] == pytest.approx(math.sqrt(5 / 3))
    assert fl["ref_hw"] == pytest.approx(T975_3 * math.sqrt(5 / 3) / 2)


def test_pooled_sd_closed_form():
    # (3 * 5/3 + 1 * 2) / (3 + 1) = 7/4
    assert E.pooled_sd([[1.0, 2.0, 3.0, 4.0], [0.0, 2.0]]) == pytest.approx(math.sqrt(7 / 4))


def test_too_few_runs_refused():
    with pytest.raises(ValueError, match="allowed: >= 2"):
        E.mean_ci([0.3])


def fake_ensemble(shift_dt=0.0, shift_dmin=0.0, n=6, sd=0.01, seed=3):
    """An ensemble shaped like chips.tradeoff.run_ensembles: two families sharing the default
    run set; K_re(t) = [0, x] with x ~ N(0.4 + shift, sd)."""
    rng = np.random.default_rng(seed)
    sec = SimpleNamespace(t_end=0.4)
    spec = [("dt_fraction", "0.2 T_R", 0.2, "D", True, False, 0.0),
            ("dt_fraction", "0.05 T_R", 0.05, "R1", False, True, shift_dt),
            ("transport.d_min (m)", "0.4 mm", 0.4e-3, "D", True, False, 0.0),
            ("transport.d_min (m)", "0.3 mm", 0.3e-3, "R2", False, True, shift_dmin)]
    sets, distinct = [], {}
    seeds = list(range(n))
    for fam, lab, v, key, default, ref, shift in spec:
        s = {"family": fam, "label": f"{fam}: {lab}", "value": v, "params": None, "sec": sec,
             "default": default, "reference": ref, "key": key}
        sets.append(s)
        if key not in distinct:
            x = rng.normal(0.4 + shift, sd, n)
            distinct[key] = {"setting": s, "fresh_wall_s": 1.0, "runs": {
                i: {"seed": i, "t": [0.0, 0.4], "K_re": [0.0, float(x[i])], "wall_s": 0.1,
                    "cpu_s": 0.05 * (1 + ref), "n_chips": 100, "K_re_final": float(x[i])}
                for i in seeds}}
    return {"distinct": distinct, "settings": sets, "seeds": seeds}


def test_analyse_resolves_only_beyond_the_floor():
    # the default differs from the dt reference by 10 sd (resolved), not from the d_min one
    res = CT.analyse(fake_ensemble(shift_dt=0.1, shift_dmin=0.0))
    rows = {r["label"]: r for r in res["rows"]}
    dt = rows["dt_fraction: 0.2 T_R"]
    assert dt["resolved"] and dt["diff"] == pytest.approx(-0.1, abs=0.03)
    assert not rows["transport.d_min (m): 0.4 mm"]["resolved"]
    assert not rows["dt_fraction: 0.05 T_R"]["resolved"]       # the reference itself
    assert rows["dt_fraction: 0.05 T_R"]["error"] == 0.0
    # the shared default run set is charged once to the call's timing
    assert sum(r["runs_wall_this_call_s"] for r in res["rows"]) == pytest.approx(3.0)


def test_cache_key_depends_on_every_parameter():
    from chips.params import Params
    sets = CT.settings(quick=True)
    keys = {CT._key(s["params"], s["sec"], None) for s in sets}
    assert len(keys) == len({id(s) for s in sets}) - (sum(s["default"] for s in sets) - 1)
    p = Params(threads=1)
    assert CT._key(p, sets[0]["sec"], 11) != CT._key(p, sets[0]["sec"], 12)


class Stopped(Exception):
    pass


def test_runs_are_cached_and_a_stopped_sweep_resumes(tmp_path, monkeypatch):
    calls, stop = [], [5]

    def fake_run(params, sec, seed):
        calls.append(seed)
        if len(calls) == stop[0]:
            raise Stopped                         # the sweep is stopped mid-way
        return {"seed": seed, "t": [0.0, sec.t_end], "K_re": [0.0, 0.4 + 0.01 * seed],
                "wall_s": 0.1, "cpu_s": 0.1, "n_chips": 10, "K_re_final": 0.4 + 0.01 * seed}

    monkeypatch.setattr(CT, "_run", fake_run)
    monkeypatch.setattr(CT, "_warm_up", lambda echo: None)
    n = len({CT._key(s["params"], s["sec"], None) for s in CT.settings(True)}) * 2
    with pytest.raises(Stopped):
        CT.run_ensembles(True, tmp_path, seeds=(1, 2), echo=lambda s: None)
    assert len(list(tmp_path.glob("*.json"))) == 4      # the 4 finished runs are kept
    calls.clear()
    stop[0] = -1
    ens = CT.run_ensembles(True, tmp_path, seeds=(1, 2), echo=lambda s: None)
    assert len(calls) == n - 4                          # goes on where it stopped
    calls.clear()
    CT.run_ensembles(True, tmp_path, seeds=(1, 2), echo=lambda s: None)
    assert calls == []                                  # finished: nothing re-run
    rows = CT.analyse(ens)["rows"]
    assert all(r["n_seeds"] == 2 for r in rows)


@pytest.mark.slow
def test_quick_sweep_runs_every_setting_over_its_seeds(tmp_path):
    """The real (quick) ensemble sweep: ~1 min on the shared machine."""
    res = CT.sweep(quick=True, cache_dir=tmp_path, echo=lambda s: None)
    assert {r["n_seeds"] for r in res["rows"]} == {len(CT.QUICK_SEEDS)}
    assert all(math.isfinite(r["ci_hw"]) and r["ci_hw"] >= 0 for r in res["rows"])
    assert all(r["error"] == 0 for r in res["rows"] if r["reference"])
    again = CT.sweep(quick=True, cache_dir=tmp_path, echo=lambda s: None)   # from the cache
    assert [r["diff"] for r in again["rows"]] == [r["diff"] for r in res["rows"]]
