"""Effects against the seed scatter: one-way ANOVA and Welch pairs on hand-computable groups, and
the verdicts the studies write on the synthetic runner (no DEM)."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from scipy import stats

from rpud.studies import SyntheticRunner, motions, sweep, taguchi
from rpud.studies import analysis as A
from rpud.studies import factors as F

QUIET = dict(workers=1, progress=False, echo=lambda *a: None)


def _csv(path):
    rows = list(csv.reader(path.read_text().splitlines()))
    return rows[0], [dict(zip(rows[0], r)) for r in rows[1:]]


def test_one_way_anova_of_a_hand_example():
    # means 2 and 3, grand mean 2.5: SSB = 3 (0.25 + 0.25) = 1.5; SSW = 2 + 2 = 4
    r = A.one_way_anova([[1, 2, 3], [2, 3, 4]], labels=["a", "b"])
    assert r.means == [2.0, 3.0] and r.n == [3, 3] and r.R == 1.0
    assert r.ss_between == pytest.approx(1.5) and r.dof_between == 1
    assert r.ss_within == pytest.approx(4.0) and r.dof_within == 4
    assert r.sd_within == pytest.approx(1.0)                      # sqrt(4 / 4)
    assert r.F == pytest.approx(1.5)
    assert r.p == pytest.approx(stats.f.sf(1.5, 1, 4), rel=1e-12)
    assert r.beyond_scatter is False and r.reason == ""
    assert A.one_way_anova([[1, 2, 3], [2, 3, 4]], alpha=0.5).beyond_scatter is True   # p = 0.29


def test_one_way_anova_unbalanced_matches_scipy():
    rng = np.random.default_rng(1)
    g = [rng.normal(0, 1, 3), rng.normal(1, 1, 5), rng.normal(3, 1, 2)]
    r = A.one_way_anova(g)
    ref = stats.f_oneway(*g)
    assert r.F == pytest.approx(ref.statistic, rel=1e-12) and r.p == pytest.approx(ref.pvalue, rel=1e-10)
    assert (r.dof_between, r.dof_within) == (2, 7)


def test_one_way_anova_without_within_dof_gives_no_verdict():
    r = A.one_way_anova([[0.1], [0.5], [0.9]])
    assert r.dof_within == 0 and r.beyond_scatter is None
    assert "needs >= 2 seeds per level" in r.reason and math.isnan(r.p)
    assert r.R == pytest.approx(0.8)


def test_one_way_anova_with_identical_seeds():
    r = A.one_way_anova([[0.2, 0.2], [0.5, 0.5]])
    assert r.ss_within == 0.0 and math.isinf(r.F) and r.p == 0.0 and r.beyond_scatter is True
    flat = A.one_way_anova([[0.2, 0.2], [0.2, 0.2]])
    assert flat.beyond_scatter is False and math.isnan(flat.F) and "no effect" in flat.reason


def test_one_way_anova_leaves_out_a_level_without_results():
    r = A.one_way_anova([[1, 2, 3], [], [2, 3, 4]], labels=["x", "y", "z"])
    assert r.F == pytest.approx(1.5) and r.n == [3, 0, 3] and math.isnan(r.means[1])
    assert "no result at y" in r.reason
    none = A.one_way_anova([[1, 2], []])
    assert none.beyond_scatter is None and "needs >= 2 levels" in none.reason
    with pytest.raises(ValueError, match="alpha"):
        A.one_way_anova([[1, 2], [3, 4]], alpha=1.5)


def test_welch_pair_of_a_hand_example():
    # s_a^2 = 1, s_b^2 = 14.75 / 3: SE = sqrt(1/3 + 14.75/12) = sqrt(1.5625) = 1.25
    q = A.welch_pair([1, 2, 3], [2, 3, 5, 7], "a", "b")
    assert q.diff == pytest.approx(-2.25) and q.se == pytest.approx(1.25, rel=1e-14)
    assert q.t == pytest.approx(-1.8)
    ref = stats.ttest_ind([1, 2, 3], [2, 3, 5, 7], equal_var=False)
    assert q.p == pytest.approx(ref.pvalue, rel=1e-10) and q.dof == pytest.approx(ref.df, rel=1e-12)
    assert q.beyond_scatter is False
    assert A.welch_pair([1], [2, 3]).beyond_scatter is None
    same = A.welch_pair([0.3, 0.3], [0.1, 0.1])
    assert same.se == 0.0 and same.p == 0.0 and same.beyond_scatter is True


def test_sweep_says_a_large_effect_is_beyond_the_scatter_and_a_zero_one_is_not(tmp_path):
    eff = {"amplitude": (-0.1, 0.0, 0.1)}                    # gravity: no effect at all
    lv = {n: F.FACTORS[n].taguchi for n in ("amplitude", "gravity")}
    s = sweep.run(SyntheticRunner(eff, noise=0.01), tmp_path, seeds=3, factor_levels=lv, **QUIET)
    e = s["effects"]
    assert e["amplitude"]["R"] == pytest.approx(0.2, abs=1e-12) and e["amplitude"]["beyond_scatter"] is True
    assert e["gravity"]["R"] == pytest.approx(0.0, abs=1e-12) and e["gravity"]["beyond_scatter"] is False
    assert e["gravity"]["p"] == pytest.approx(1.0)
    groups = [r["seeds"] for r in s["K_re_final"]["amplitude"]]
    assert e["amplitude"]["p"] == pytest.approx(stats.f_oneway(*groups).pvalue, rel=1e-9)
    head, rows = _csv(tmp_path / "sweep_effects.csv")
    assert head == sweep.EFFECTS_HEADER
    assert {r["factor"]: r["beyond_scatter"] for r in rows} == {"amplitude": "yes", "gravity": "no"}
    assert [r["n"] for r in rows] == ["3;3;3", "3;3;3"]


def test_motions_pairs_are_the_known_differences_with_their_welch_se(tmp_path):
    eff = {"amplitude": (-0.1, 0.0, 0.1), "speed": (0.0, 0.05, 0.2)}
    s = motions.run(SyntheticRunner(eff, noise=0.01), tmp_path, seeds=3, **QUIET)
    ys = {m: s["K_re_final"][m]["seeds"] for m in F.MOTIONS}
    known = {("rotary+impact", "impact only"): 0.05, ("rotary+impact", "rotary only"): 0.1,
             ("impact only", "rotary only"): 0.05}
    pairs = {(q["a"], q["b"]): q for q in s["effects"]["pairs"]}
    assert set(pairs) == set(known) == set(motions.PAIRS)
    for (a, b), d in known.items():
        q = pairs[(a, b)]
        assert q["diff"] == pytest.approx(d, abs=1e-12)
        se = math.sqrt(np.var(ys[a], ddof=1) / 3 + np.var(ys[b], ddof=1) / 3)
        assert q["se"] == pytest.approx(se, rel=1e-12)
        assert q["p"] == pytest.approx(stats.ttest_ind(ys[a], ys[b], equal_var=False).pvalue, rel=1e-9)
        assert q["beyond_scatter"] is True
    an = s["effects"]["anova"]
    assert an["p"] == pytest.approx(stats.f_oneway(*ys.values()).pvalue, rel=1e-9)
    head, rows = _csv(tmp_path / "motions_effects.csv")
    assert head == motions.EFFECTS_HEADER and len(rows) == 4
    assert rows[0]["test"] == "one-way ANOVA" and all(r["beyond_scatter"] == "yes" for r in rows)


def test_taguchi_p_column_is_the_f_tail_against_the_error(tmp_path):
    eff = {"amplitude": (-0.1, 0.0, 0.1), "speed": (0.0, 0.05, 0.2), "gravity": (0.0, 0.0, 0.001)}
    # pool_f = 0: only the exactly-zero terms are pooled, gravity's tiny effect stays a term
    s = taguchi.run(SyntheticRunner(eff, noise=0.02), tmp_path, seeds=3, confirm=False, pool_f=0.0, **QUIET)
    an = s["analysis"]["anova_mean"]
    rows = {r["term"]: r for r in an["rows"]}
    for r in rows.values():
        if r["pooled"]:
            assert r["beyond_scatter"] == "no (pooled)" and math.isnan(r["p"])
        else:
            assert r["p"] == pytest.approx(stats.f.sf(r["F"], r["dof"], an["dof_error"]), rel=1e-12)
            assert r["beyond_scatter"] == ("yes" if r["p"] < 0.05 else "no")
    assert rows["amplitude"]["beyond_scatter"] == "yes" and rows["speed"]["beyond_scatter"] == "yes"
    assert rows["gravity"]["beyond_scatter"] == "no" and rows["frequency"]["beyond_scatter"] == "no (pooled)"
    head, body = _csv(tmp_path / "taguchi_anova.csv")
    assert head == ["response", "term", "SS", "dof", "MS", "F", "percent", "percent_pure", "pooled",
                    "p", "beyond_scatter"]                   # the two new columns at the end
    amp = next(r for r in body if r["response"] == "K_re" and r["term"] == "amplitude")
    assert float(amp["p"]) == pytest.approx(rows["amplitude"]["p"], rel=1e-5)
    assert "| p | beyond_scatter |" in (tmp_path / "report.md").read_text()


def test_anova_term_p_edge_cases():
    assert A._term_p(math.inf, 2, 10, False, 0.05) == (0.0, "yes")
    assert A._term_p(1.0, 2, 10, True, 0.05)[1] == "no (pooled)"
    assert A._term_p(math.nan, 2, 0, False, 0.05)[1] == "n/a"
    p, v = A._term_p(3.0, 2, 10, False, 0.05)
    assert p == pytest.approx(stats.f.sf(3.0, 2, 10)) and v == "no"    # p = 0.096


def test_seed_scatter_is_the_sample_sd():
    """The study tables' and bands' std is the sample sd: 1, 2, 3 -> exactly 1 (the population
    sd would give sqrt(2/3)); one seed has no scatter (NaN), per time sample along an axis."""
    from rpud.studies.analysis import seed_sd
    assert seed_sd([1.0, 2.0, 3.0]) == 1.0
    assert math.isnan(seed_sd([0.4]))
    np.testing.assert_array_equal(seed_sd(np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]), axis=0),
                                  [1.0, 0.0])
    assert np.all(np.isnan(seed_sd(np.array([[1.0, 2.0]]), axis=0)))
