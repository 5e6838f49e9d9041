"""Range analysis, ANOVA and S/N against closed forms of a synthetic additive response."""
from __future__ import annotations

import math

import numpy as np
import pytest

from rpud.studies import analysis as A
from rpud.studies import design as D

COLS = {"a": 1, "b": 2, "c": 5, "d": 9, "e": 10}
INTER = {("a", "b"): (3, 4), ("a", "c"): (6, 7), ("b", "c"): (8, 11)}
# zero-mean level effects: SS_f = r * 9 * sum(e^2) (9 runs per level, r replicates)
EFF = {"a": (-0.1, 0.0, 0.1), "b": (0.0, 0.0, 0.0), "c": (-0.05, -0.05, 0.1),
       "d": (0.02, -0.01, -0.01), "e": (0.0, 0.03, -0.03)}
MU = 0.4


def _response(array, eff=EFF, mu=MU):
    y = np.full(27, mu)
    for f, col in COLS.items():
        y += np.asarray(eff[f])[array[:, col - 1]]
    return y


def test_range_analysis_recovers_the_level_effects():
    arr = D.l27()
    rows = {r.factor: r for r in A.range_analysis(arr, COLS, _response(arr))}
    for f, e in EFF.items():
        assert rows[f].K == pytest.approx(tuple(MU + x for x in e), abs=1e-14)
        assert rows[f].R == pytest.approx(max(e) - min(e), abs=1e-14)
    assert rows["a"].rank == 1 and rows["c"].rank == 2
    assert rows["a"].best_level == 2 and rows["c"].best_level == 2 and rows["e"].best_level == 1


def test_anova_percent_contributions_equal_the_known_sums_of_squares():
    arr = D.l27()
    r = 3
    y = _response(arr)
    an = A.anova(arr, COLS, [np.full(r, v) for v in y], INTER)
    known = {f: r * 9 * sum(x * x for x in e) for f, e in EFF.items()}
    total = sum(known.values())
    assert an.ss_total == pytest.approx(total, rel=1e-12)
    assert an.dof_total == 27 * r - 1
    for f in ("a", "c", "d", "e"):
        row = an.row(f)
        assert row.ss == pytest.approx(known[f], rel=1e-12)
        assert row.percent == pytest.approx(100 * known[f] / total, rel=1e-10)
        assert not row.pooled and math.isinf(row.F)
    assert an.row("b").pooled and an.row("a x b").pooled
    assert an.ms_error == 0.0


def test_anova_error_term_is_the_replicate_scatter():
    # a seed offset u_s common to all runs: SS_e = 27 sum_s (u_s - ubar)^2 exactly
    arr = D.l27()
    u = np.array([0.01, -0.02, 0.004])
    y = _response(arr)
    an = A.anova(arr, COLS, [v + u for v in y], INTER, pool_f=0.0)
    ss_e_known = 27 * np.sum((u - u.mean()) ** 2)
    # nothing pooled except the exactly-zero terms (b and the three interactions)
    pooled = {r.term for r in an.rows if r.pooled}
    assert pooled == {"b", "a x b", "a x c", "b x c"}
    assert an.ss_error == pytest.approx(ss_e_known, rel=1e-9)
    assert an.dof_error == 81 - 1 - 2 * 4
    ms_e = ss_e_known / an.dof_error
    ss_a = 3 * 9 * 0.02
    assert an.row("a").F == pytest.approx((ss_a / 2) / ms_e, rel=1e-9)
    assert an.row("a").percent_pure == pytest.approx(100 * (ss_a - 2 * ms_e) / an.ss_total, rel=1e-9)


def test_small_effects_are_pooled_by_the_f_rule():
    arr = D.l27()
    rng = np.random.default_rng(3)
    eff = dict(EFF, e=(0.0, 1e-5, -1e-5))
    y = _response(arr, eff)
    an = A.anova(arr, COLS, [v + rng.normal(0, 0.01, 3) for v in y], INTER, pool_f=2.0)
    assert an.row("e").pooled and not an.row("a").pooled


def test_pure_interaction_is_attributed_to_its_term():
    arr = D.l27()
    w = np.array([[1.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 1.0]]) * 0.01
    y = MU + w[arr[:, 0], arr[:, 1]]
    an = A.anova(arr, COLS, [np.array([v]) for v in y], INTER, pool_f=0.0)
    assert an.row("a x b").ss == pytest.approx(3 * np.sum(w ** 2), rel=1e-12)   # 3 runs per cell
    assert an.row("a x b").percent == pytest.approx(100.0, rel=1e-12)


def test_sn_larger_is_better_formula():
    assert A.sn_larger_is_better([0.5, 0.5])[0] == pytest.approx(-20 * math.log10(2))
    assert A.sn_larger_is_better([1.0, 2.0])[0] == pytest.approx(-10 * math.log10((1 + 0.25) / 2))
    sn, n_floor = A.sn_larger_is_better([0.0, 1.0], floor=1e-3)
    assert n_floor == 1
    assert sn == pytest.approx(-10 * math.log10((1e6 + 1) / 2))
    assert math.isfinite(sn)
    with pytest.raises(ValueError, match="sn_floor"):
        A.sn_larger_is_better([0.0], floor=0.0)
    with pytest.raises(ValueError, match="non-finite"):
        A.sn_larger_is_better([float("nan")])


def test_additive_prediction_at_the_best_levels():
    arr = D.l27()
    rows = A.range_analysis(arr, COLS, _response(arr))
    pred = A.predict_optimum(rows, MU)
    assert pred == pytest.approx(MU + sum(max(e) for e in EFF.values()), abs=1e-14)
