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
the main effects that were not pooled; the same for the S/N.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

SN_FLOOR = 1e-3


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
          pool_f: float = 2.0) -> Anova:
    """ANOVA of replicated orthogonal-array data; ``y_runs[i]`` = replicates of run i."""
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
        rows.append(AnovaRow(name, float(ss), dof, float(ms), float(F), float(pct), float(pure), is_pooled))
    if ss_t == 0:
        notes.append("the response is constant over all runs: no effect can be resolved")
    return Anova(rows, float(ss_pool), int(dof_pool), float(ms_e), ss_t, dof_t, int(obs.size), r, notes)


def predict_optimum(range_rows: list[RangeRow], grand_mean: float,
                    exclude: set[str] | frozenset[str] = frozenset()) -> float:
    """Additive-model prediction at the best levels: ybar + sum_f (K_best - ybar)."""
    return float(grand_mean + sum(row.K[row.best_level] - grand_mean
                                  for row in range_rows if row.factor not in exclude))
