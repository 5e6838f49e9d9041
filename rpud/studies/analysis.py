"""Taguchi analysis: range analysis, ANOVA with pooling, larger-is-better S/N, additive prediction.

Notation: an orthogonal array with runs i = 1..n (here n = 27) and r_i replicates y_is (packing
seeds). For a factor on a 3-level column, K_l is the mean response over the runs at level l
(the "K1..K3" of the range method, as means, not sums), the range R = max K_l - min K_l, and
the ranking orders factors by R (Taguchi & Konishi 1987; Wu & Hamada, "Experiments", ch. 6).

ANOVA (Montgomery, "Design and Analysis of Experiments", ch. 9; Roy, "A Primer on the Taguchi
Method", ch. 5), on all N = n r observations when every run has r replicates (otherwise on the
run means, r = 1)::

    SS_T = sum_is (y_is - ybar)^2                                   dof N - 1
    SS_col = r (n / 3) sum_l (K_l - ybar)^2                         dof 2   (one 3-level column)
    SS_AxB = SS_col(i) + SS_col(j) for the two interaction columns  dof 4
    SS_e = SS_T - sum SS_terms                                      dof N - 1 - sum dof

Pooling: a term whose F = MS_term / MS_e is below ``pool_f`` (default 2, Roy's rule of thumb)
is pooled into the error, one pass, interactions first then main effects; a term with
SS <= 1e-12 SS_T is always pooled. Percent contribution is given both as the plain ratio
SS/SS_T and as Taguchi's "pure" rho = (SS - dof MS_e)/SS_T (the pooled error carries the rest).

Signal-to-noise ratio, larger-is-better (Taguchi; Phadke, "Quality Engineering Using Robust
Design", eq. 5.4)::

    S/N = -10 log10( (1/r) sum_s 1 / y_s^2 )    dB

K_re can be exactly 0 (nothing transported), where the formula is -inf. Guard: values below
``sn_floor`` (default 1e-3, i.e. 0.1 % of the initial chip charge; S/N = -60 dB)
are raised to the floor *for the S/N only*, and the floored runs are listed in the returned
warnings; the means and the ANOVA always use the raw values.

Predicted optimum (additive model, Phadke ch. 5): y_opt = ybar + sum_f (K_best(f) - ybar) over
the main effects that were not pooled; the same for the S/N. Each non-pooled term's F gets its
p-value against the pooled error (:func:`_term_p`).

Effects against the seed scatter (motions and sweep studies): :func:`one_way_anova` (one-way
ANOVA of the groups of seed replicates, Montgomery ch. 3) and :func:`welch_pair` (difference of
two means +- its Welch SE, Welch t-test); verdict ``beyond_scatter = p < alpha``, alpha =
:data:`ALPHA` = 0.05. Seeds are taken as independent replicates (conservative).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

SN_FLOOR = 1e-3
#: significance level of the "beyond the seed scatter" verdicts (ANOVA terms, one-way, pairs)
ALPHA = 0.05


def seed_sd(values, axis=None):
    """Seed scatter: the sample standard deviation (n - 1 in the denominator) of replicate
    values - the estimator the ANOVA's within-group mean square and the Welch tests use; the
    population sd (n) reads 18 % low with three seeds. NaN for fewer than two values."""
    v = np.asarray(values, dtype=float)
    n = v.size if axis is None else v.shape[axis]
    if n < 2:
        return np.full(v.mean(axis=axis).shape, np.nan) if axis is not None else float("nan")
    out = v.std(axis=axis, ddof=1)
    return float(out) if axis is None else out


def sn_larger_is_better(y, floor: float = SN_FLOOR) -> tuple[float, int]:
    """Larger-is-better S/N in dB of the replicates ``y``; returns (S/N, how many were floored).

    Values below ``floor`` are raised to it (see the module docstring); ``floor`` must be > 0.
    """
    if not floor > 0:
        raise ValueError(f"sn_floor = {floor}: must be > 0 (the S/N of y = 0 is -inf)")
    y = np.asarray(y, dtype=float)
    if y.size == 0:
        raise ValueError("S/N of an empty set of replicates")
    if np.any(~np.isfinite(y)):
        raise ValueError(f"S/N: non-finite response {y.tolist()}")
    n_floor = int(np.sum(y < floor))
    yy = np.maximum(y, floor)
    return float(-10.0 * math.log10(np.mean(1.0 / yy ** 2))), n_floor


@dataclass
class RangeRow:
    factor: str
    K: tuple[float, ...]
    R: float
    rank: int
    best_level: int          # 0-based


def range_analysis(array: np.ndarray, columns: dict[str, int], y: np.ndarray,
                   larger_is_better: bool = True) -> list[RangeRow]:
    """K_l (mean response at level l), range R, rank by R (1 = strongest), best level."""
    y = np.asarray(y, dtype=float)
    rows = []
    for f, col in columns.items():
        lv = array[:, col - 1]
        K = tuple(float(y[lv == l].mean()) for l in range(3))
        best = int(np.argmax(K) if larger_is_better else np.argmin(K))
        rows.append(RangeRow(f, K, max(K) - min(K), 0, best))
    for rank, row in enumerate(sorted(rows, key=lambda r: -r.R), start=1):
        row.rank = rank
    return rows


@dataclass
class AnovaRow:
    term: str
    ss: float
    dof: int
    ms: float
    F: float                  # nan when pooled or when the error is zero
    percent: float            # SS / SS_T * 100
    percent_pure: float       # (SS - dof MS_e) / SS_T * 100
    pooled: bool
    p: float = math.nan       # P(F_{dof, dof_e} > F); nan when pooled or F is not available
    beyond_scatter: str = ""  # "yes" (p < alpha), "no", "no (pooled)", "n/a" (no error dof)


@dataclass
class Anova:
    rows: list[AnovaRow]
    ss_error: float           # after pooling
    dof_error: int
    ms_error: float
    ss_total: float
    dof_total: int
    n_obs: int
    replicates: int
    notes: list[str] = field(default_factory=list)

    def row(self, term: str) -> AnovaRow:
        return next(r for r in self.rows if r.term == term)


def _ss_column(array, col, run_means, r):
    n = len(run_means)
    ybar = run_means.mean()
    lv = array[:, col - 1]
    return r * (n / 3.0) * sum((run_means[lv == l].mean() - ybar) ** 2 for l in range(3))


def anova(array: np.ndarray, columns: dict[str, int], y_runs: list[np.ndarray],
          interactions: dict[tuple[str, str], tuple[int, int]] | None = None,
          pool_f: float = 2.0, alpha: float = ALPHA) -> Anova:
    """ANOVA of replicated orthogonal-array data; ``y_runs[i]`` = replicates of run i.

    Each non-pooled term also gets p = P(F_{dof, dof_e} > F) (``scipy.stats.f.sf``) and the
    verdict ``beyond_scatter`` = "yes" if p < ``alpha``; see :func:`_term_p`."""
    reps = {len(v) for v in y_runs}
    if min(reps) < 1:
        raise ValueError("ANOVA: a run has no successful replicate")
    notes = []
    if len(reps) == 1:
        r = reps.pop()
        obs = np.concatenate([np.asarray(v, float) for v in y_runs])
    else:
        r = 1
        obs = np.array([np.mean(v) for v in y_runs], float)
        notes.append("replicate counts differ between runs (failed cases): ANOVA on run means")
    run_means = np.array([np.mean(v) for v in y_runs], float)
    ss_t = float(np.sum((obs - obs.mean()) ** 2))
    dof_t = obs.size - 1
    terms: list[tuple[str, float, int, bool]] = []      # name, ss, dof, is_interaction
    for f, col in columns.items():
        terms.append((f, _ss_column(array, col, run_means, r), 2, False))
    for (p, q), cols in (interactions or {}).items():
        terms.append((f"{p} x {q}", sum(_ss_column(array, c, run_means, r) for c in cols), 4, True))
    ss_e = ss_t - sum(t[1] for t in terms)
    dof_e = dof_t - sum(t[2] for t in terms)
    if dof_e < 0:
        raise ValueError(f"ANOVA: {sum(t[2] for t in terms)} term dof exceed the {dof_t} available")
    ss_e = max(ss_e, 0.0)                                # rounding: SS_e >= 0 by construction
    tiny = 1e-12 * ss_t if ss_t > 0 else 0.0
    pooled = {name for name, ss, dof, _ in terms if ss <= tiny}
    ss_pool = ss_e + sum(ss for name, ss, dof, _ in terms if name in pooled)
    dof_pool = dof_e + sum(dof for name, ss, dof, _ in terms if name in pooled)
    # one pass of F < pool_f pooling, interactions first, against the current error
    for want_inter in (True, False):
        for name, ss, dof, inter in terms:
            if name in pooled or inter != want_inter or dof_pool == 0:
                continue
            mse = ss_pool / dof_pool
            if mse > 0 and (ss / dof) / mse < pool_f:
                pooled.add(name)
                ss_pool += ss
                dof_pool += dof
    if pooled:
        notes.append(f"pooled into the error (F < {pool_f:g} or SS ~ 0): {', '.join(sorted(pooled))}")
    if ss_pool <= tiny:
        # exact (noise-free) data: what is left is rounding, the error is zero and F is infinite
        ss_pool = 0.0
    ms_e = ss_pool / dof_pool if dof_pool > 0 else math.nan
    if dof_pool == 0:
        notes.append("no error degrees of freedom: F not available")
    elif ms_e == 0.0:
        notes.append("the error sum of squares is zero (noise-free response): F is infinite")
    rows = []
    for name, ss, dof, _ in terms:
        ms = ss / dof
        is_pooled = name in pooled
        if is_pooled or not math.isfinite(ms_e):
            F = math.nan
        else:
            F = ms / ms_e if ms_e > 0 else math.inf
        pct = 100.0 * ss / ss_t if ss_t > 0 else 0.0
        pure = (100.0 * (ss - dof * (ms_e if math.isfinite(ms_e) else 0.0)) / ss_t
                if (ss_t > 0 and not is_pooled) else 0.0)
        p, verdict = _term_p(F, dof, dof_pool, is_pooled, alpha)
        rows.append(AnovaRow(name, float(ss), dof, float(ms), float(F), float(pct), float(pure), is_pooled,
                             p, verdict))
    if ss_t == 0:
        notes.append("the response is constant over all runs: no effect can be resolved")
    return Anova(rows, float(ss_pool), int(dof_pool), float(ms_e), ss_t, dof_t, int(obs.size), r, notes)


def _term_p(F: float, dof: int, dof_error: int, pooled: bool, alpha: float) -> tuple[float, str]:
    """p-value of a term's F against the error of the ANOVA and its verdict (Montgomery ch. 9).

    The error here is the *pooled* error: the empty columns, the terms pooled by the F rule and
    (K_re, with replicates) the seed scatter, not the seed scatter alone; for the S/N (one value
    per run) it has no seed part at all. Pooling on F < pool_f moves the smallest terms into the
    error, which lowers MS_e, so the p of the terms left is on the optimistic side. F = inf
    (zero error) gives p = 0; a pooled term is "no (pooled)"; without error dof "n/a".
    """
    if pooled:
        return math.nan, "no (pooled)"
    if dof_error <= 0 or math.isnan(F):
        return math.nan, "n/a"
    if math.isinf(F):
        return 0.0, "yes"
    from scipy.stats import f as f_dist
    p = float(f_dist.sf(F, dof, dof_error))
    return p, "yes" if p < alpha else "no"


def predict_optimum(range_rows: list[RangeRow], grand_mean: float,
                    exclude: set[str] | frozenset[str] = frozenset()) -> float:
    """Additive-model prediction at the best levels: ybar + sum_f (K_best - ybar)."""
    return float(grand_mean + sum(row.K[row.best_level] - grand_mean
                                  for row in range_rows if row.factor not in exclude))


# ----------------------------------------------------------------- effects against the seed scatter

def _tiny_ss(values: np.ndarray) -> float:
    """A sum of squares at or below this is rounding of identical numbers, not scatter."""
    scale = float(np.max(np.abs(values))) if values.size else 0.0
    return values.size * (1e-12 * scale) ** 2


def verdict_word(beyond: bool | None) -> str:
    """The ``beyond_scatter`` column of the effects tables: "yes", "no", "n/a" (not testable)."""
    return "n/a" if beyond is None else ("yes" if beyond else "no")


@dataclass
class OneWay:
    """One-way ANOVA of replicate groups (:func:`one_way_anova`)."""

    labels: list[str]
    means: list[float]            # nan for a group without replicates
    n: list[int]
    R: float                      # max mean - min mean over the groups with replicates
    sd_within: float              # pooled within-group sd = sqrt(MS_within)
    ss_between: float
    dof_between: int
    ss_within: float
    dof_within: int
    F: float                      # MS_between / MS_within; inf if MS_within = 0 < MS_between
    p: float                      # P(F_{dof_between, dof_within} > F)
    alpha: float
    beyond_scatter: bool | None   # p < alpha; None when the test cannot be made (see reason)
    reason: str = ""

    def to_dict(self) -> dict:
        return dict(vars(self))


def one_way_anova(groups, alpha: float = ALPHA, labels=None) -> OneWay:
    """Is the spread of the group means beyond the scatter of the replicates inside the groups?

    One-way fixed-effects ANOVA, unbalanced form (Montgomery, "Design and Analysis of
    Experiments", 8th ed., ch. 3, eqs. 3.6-3.10): a groups (the levels of one factor, or the
    motions), group i has n_i replicates y_ij (the K_re of its packing seeds), N = sum n_i::

        SS_between = sum_i n_i (ybar_i - ybar)^2            dof a - 1
        SS_within  = sum_i sum_j (y_ij - ybar_i)^2          dof N - a
        F = (SS_between / (a - 1)) / (SS_within / (N - a)),  p = P(F_{a-1, N-a} > F)

    and the verdict ``beyond_scatter = p < alpha``. Also returned: the group means and n, the
    range R of the means and the pooled within-group sd sqrt(MS_within).

    The seeds are treated as independent replicates. They are not quite: seed s gives the same
    packing at every level, so a paired (randomized complete block, Montgomery ch. 4) analysis
    with the seed as block would remove the packing-to-packing part of the scatter and be more
    powerful; the independent test is the conservative one (it can miss an effect, it does not
    invent one) and is the one made here.

    Groups without replicates (every seed failed) are left out and named in ``reason``. No
    verdict (None) with fewer than 2 groups left or with dof_within = 0 ("needs >= 2 seeds per
    level"). MS_within = 0 (identical seeds) with MS_between > 0 gives F = inf, p = 0; with
    both zero nothing differs: F and p are nan and the verdict is False.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha = {alpha}: must be in (0, 1)")
    groups = [np.asarray(g, dtype=float).ravel() for g in groups]
    labels = [str(x) for x in (labels if labels is not None else range(1, len(groups) + 1))]
    if len(labels) != len(groups):
        raise ValueError(f"one_way_anova: {len(labels)} labels for {len(groups)} groups")
    for lab, g in zip(labels, groups):
        if np.any(~np.isfinite(g)):
            raise ValueError(f"one_way_anova: group {lab} has a non-finite response {g.tolist()}")
    n = [int(g.size) for g in groups]
    means = [float(g.mean()) if g.size else math.nan for g in groups]
    kept = [g for g in groups if g.size]
    notes = [f"no result at {lab}: left out" for lab, g in zip(labels, groups) if not g.size]
    a, N = len(kept), sum(g.size for g in kept)
    R = (max(float(g.mean()) for g in kept) - min(float(g.mean()) for g in kept)) if kept else math.nan
    nan = math.nan
    if a < 2:
        return OneWay(labels, means, n, R, nan, nan, max(a - 1, 0), nan, N - a, nan, nan, alpha, None,
                      "; ".join(notes + ["needs >= 2 levels with results"]))
    y = np.concatenate(kept)
    ybar = float(y.mean())
    ss_b = float(sum(g.size * (g.mean() - ybar) ** 2 for g in kept))
    ss_w = float(sum(np.sum((g - g.mean()) ** 2) for g in kept))
    dof_b, dof_w = a - 1, N - a
    tiny = _tiny_ss(y)
    ss_b = 0.0 if ss_b <= tiny else ss_b
    ss_w = 0.0 if ss_w <= tiny else ss_w
    if dof_w == 0:
        return OneWay(labels, means, n, R, nan, ss_b, dof_b, ss_w, 0, nan, nan, alpha, None,
                      "; ".join(notes + ["needs >= 2 seeds per level"]))
    ms_b, ms_w = ss_b / dof_b, ss_w / dof_w
    if ms_w == 0.0:
        if ms_b > 0.0:
            F, p, verdict = math.inf, 0.0, True
            notes.append("no scatter between seeds (identical replicates)")
        else:
            F, p, verdict = nan, nan, False
            notes.append("every replicate equal: no effect and no scatter")
    else:
        from scipy.stats import f as f_dist
        F = ms_b / ms_w
        p = float(f_dist.sf(F, dof_b, dof_w))
        verdict = bool(p < alpha)
    return OneWay(labels, means, n, R, math.sqrt(ms_w), ss_b, dof_b, ss_w, dof_w, float(F), p,
                  alpha, verdict, "; ".join(notes))


@dataclass
class Pair:
    """Difference of two group means with its Welch standard error and t-test (:func:`welch_pair`)."""

    a: str
    b: str
    diff: float                   # mean(a) - mean(b)
    se: float                     # sqrt(s_a^2 / n_a + s_b^2 / n_b)
    t: float
    dof: float                    # Welch-Satterthwaite
    p: float                      # two-sided
    n_a: int
    n_b: int
    alpha: float
    beyond_scatter: bool | None
    reason: str = ""

    def to_dict(self) -> dict:
        return dict(vars(self))


def welch_pair(ya, yb, a: str = "a", b: str = "b", alpha: float = ALPHA) -> Pair:
    """mean(ya) - mean(yb) +- SE and Welch's unequal-variance t-test (Welch 1947; Montgomery,
    "Design and Analysis of Experiments", ch. 2.4.4)::

        SE = sqrt(s_a^2 / n_a + s_b^2 / n_b),   s^2 the sample variance (ddof 1)
        t = (ybar_a - ybar_b) / SE
        nu = SE^4 / ((s_a^2/n_a)^2 / (n_a - 1) + (s_b^2/n_b)^2 / (n_b - 1))
        p = 2 P(T_nu > |t|),   beyond_scatter = p < alpha

    (the same as ``scipy.stats.ttest_ind(equal_var=False)``). Seeds are taken as independent
    replicates; the same seed gives the same packing in both groups, so a paired t-test would be
    more powerful - see :func:`one_way_anova`. No verdict (None) with fewer than 2 replicates in
    either group; SE = 0 gives t = +-inf, p = 0 if the means differ, nan and False if they do not.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha = {alpha}: must be in (0, 1)")
    ya, yb = np.asarray(ya, float).ravel(), np.asarray(yb, float).ravel()
    na, nb = int(ya.size), int(yb.size)
    ma = float(ya.mean()) if na else math.nan
    mb = float(yb.mean()) if nb else math.nan
    diff, nan = ma - mb, math.nan
    if na < 2 or nb < 2:
        return Pair(a, b, diff, nan, nan, nan, nan, na, nb, alpha, None, "needs >= 2 seeds per group")
    va, vb = float(np.var(ya, ddof=1)), float(np.var(yb, ddof=1))
    tiny = _tiny_ss(np.concatenate([ya, yb]))
    va = 0.0 if va * (na - 1) <= tiny else va
    vb = 0.0 if vb * (nb - 1) <= tiny else vb
    qa, qb = va / na, vb / nb
    se = math.sqrt(qa + qb)
    if se == 0.0:
        if abs(diff) > 1e-12 * max(abs(ma), abs(mb)):
            return Pair(a, b, diff, 0.0, math.copysign(math.inf, diff), nan, 0.0, na, nb, alpha, True,
                        "no scatter between seeds (identical replicates)")
        return Pair(a, b, 0.0, 0.0, nan, nan, nan, na, nb, alpha, False,
                    "every replicate equal: no difference and no scatter")
    from scipy.stats import t as t_dist
    t = diff / se
    dof = (qa + qb) ** 2 / (qa ** 2 / (na - 1) + qb ** 2 / (nb - 1))
    p = float(2.0 * t_dist.sf(abs(t), dof))
    return Pair(a, b, diff, se, t, dof, p, na, nb, alpha, bool(p < alpha))
