"""Seed ensembles of a chaotic DEM figure: means, confidence intervals, differences and the
scatter floor below which a difference is not resolved (issue 17; docs/chips_transport.md,
Speed against accuracy).

A granular flow is chaotic: two packings (seeds) at equal settings give different K_re(t). A
setting's error is therefore measured as the difference of ENSEMBLE means, with its interval:

* ensemble of n runs x_1..x_n: mean m = sum x_i / n, sample sd s = sqrt(sum (x_i - m)^2 / (n - 1)),
  95 % interval of the mean m +- t_{0.975, n-1} s / sqrt(n) (Student t; the runs are i.i.d.
  draws of the packing at one setting; normality of the mean is assumed);
* difference of two ensembles a (a setting) and b (the reference): d = m_a - m_b with Welch's
  interval d +- t_{0.975, nu} sqrt(s_a^2/n_a + s_b^2/n_b), nu the Welch-Satterthwaite degrees
  of freedom nu = (v_a + v_b)^2 / (v_a^2/(n_a - 1) + v_b^2/(n_b - 1)), v = s^2/n
  (Welch 1947, Biometrika 34:28). The settings share their seeds, so the runs are positively
  correlated pairs and this unpaired interval is conservative (wider than the paired one, which
  is given beside it for reference);
* the scatter floor: the seed-to-seed sd of one run at the reference setting (how far a SINGLE
  run is from its ensemble mean) and the half-width h_ref of the reference mean's interval. A
  setting's error is resolved only when |d| exceeds both its own interval half-width (the
  interval excludes 0) and h_ref;
* the seed scatter of a single run shipped to the error estimates is the sd pooled over all
  settings (each with n - 1 degrees of freedom): one setting's sd from 6 runs is uncertain by
  a factor ~0.6-1.6 (chi distribution, 5 dof).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

LEVEL = 0.95


def _samples(x, name: str = "samples") -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim < 1 or a.shape[0] < 2:
        raise ValueError(f"{name}: {a.shape[0] if a.ndim else 0} runs; allowed: >= 2 (an "
                         "interval needs a sample sd)")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite values; allowed: finite")
    return a


def t_quantile(dof, level: float = LEVEL):
    """Two-sided Student-t quantile t_{(1 + level)/2, dof}."""
    if not 0.0 < level < 1.0:
        raise ValueError(f"level = {level}: allowed: 0 < level < 1")
    return stats.t.ppf(0.5 * (1.0 + level), dof)


def mean_ci(x, level: float = LEVEL) -> dict:
    """Mean, sd and the t-interval half-width of the mean over axis 0 (runs); works on
    scalars per run (shape (n,)) and on time series (shape (n, n_t))."""
    a = _samples(x)
    n = a.shape[0]
    m = a.mean(axis=0)
    s = a.std(axis=0, ddof=1)
    hw = t_quantile(n - 1, level) * s / math.sqrt(n)
    return {"n": n, "mean": m, "sd": s, "hw": hw}


def diff_ci(a, b, level: float = LEVEL) -> dict:
    """Difference of means m_a - m_b with Welch's interval (and the paired one when the two
    ensembles have the same length: runs i of a and b share seed i)."""
    a, b = _samples(a, "a"), _samples(b, "b")
    na, nb = a.shape[0], b.shape[0]
    va, vb = a.var(axis=0, ddof=1) / na, b.var(axis=0, ddof=1) / nb
    d = a.mean(axis=0) - b.mean(axis=0)
    se = np.sqrt(va + vb)
    with np.errstate(invalid="ignore", divide="ignore"):
        nu = (va + vb) ** 2 / (va ** 2 / (na - 1) + vb ** 2 / (nb - 1))
    nu = np.where(np.isfinite(nu), nu, na + nb - 2)   # both sd 0: any dof, hw 0
    out = {"diff": d, "hw": t_quantile(nu, level) * se, "dof": nu}
    if na == nb and a.shape == b.shape:
        p = mean_ci(a - b, level)
        out["paired_hw"] = p["hw"]
    return out


def pooled_sd(groups) -> float:
    """sd of one run pooled over ensembles of equal spread: sqrt(sum (n_i - 1) s_i^2 /
    sum (n_i - 1)) - the seed scatter with the degrees of freedom of all settings."""
    num = den = 0.0
    for g in groups:
        a = _samples(g)
        num += (a.shape[0] - 1) * float(np.var(a, ddof=1))
        den += a.shape[0] - 1
    return math.sqrt(num / den)


def floor(ref, level: float = LEVEL) -> dict:
    """The scatter floor of a family from its reference ensemble: the sd of one run and the
    half-width of the reference mean's interval."""
    c = mean_ci(ref, level)
    return {"sd_one_run": c["sd"], "ref_hw": c["hw"], "n": c["n"]}


def resolved(diff: float, hw: float, ref_hw: float) -> bool:
    """A difference counts only beyond the floor: its interval excludes 0 (|d| > hw) and it
    exceeds the half-width of the reference mean (|d| > ref_hw)."""
    d = abs(float(diff))
    return bool(d > float(hw) and d > float(ref_hw))
