"""Error estimates of the impact stage's key figures (impact rate, tool energy per hit) and the
settings ``rpud run --accuracy`` chooses from (docs/impact_methods.md "Error estimates").

The motion is chaotic, so the figures are window statistics and carry two errors:

* **statistical**: the batch-means standard error of the run itself (``impact.tradeoff.stat_err``,
  5 batches over t >= settle); it falls as 1 / sqrt(t_end - settle). This dominates at the
  reference: the event step-ladder and chatter-threshold changes of the tradeoff table
  (docs/img/impact_tradeoff.csv) all lie within two of these standard errors.
* **method**: ``event`` integrates the flights exactly (0 beyond the statistics); ``penalty`` has
  the error of one stiff contact resolved with dt = t_c / n, taken from the measured single-hit
  breakdown against the Newton closed form v_b+ = (1 + e) m_f v0 / (m_f + m_b)
  (``impact.tradeoff.penalty_breakdown``, table ``penalty_hit``), interpolated in dt / t_c at the
  free-mass/tool contact duration t_c of this design (Hertz, impact.contact); ``ivp`` its
  integrator tolerance (negligible at the default rtol).

Both are added (a bound, not a combination in quadrature).
"""
from __future__ import annotations

import math

import numpy as np

KEYS = ("impact_rate_hz", "energy_per_hit_j")
MARGIN = 1.25
"""Safety factor on the measured single-hit errors (:func:`penalty_hit_error`)."""


def contact_ratio(params) -> float:
    """dt / t_c of the free-mass/tool contact at penalty.max_impact_speed."""
    from .contact import contact_duration, fit_damping
    from .penalty import pair_masses
    from .stage import build_model
    mdl = build_model(params)
    ms = pair_masses(mdl)[1]
    _, tau = fit_damping(float(mdl.restitutions[1]), params.penalty.contact_law)
    tc = contact_duration(ms, params.penalty.stiffness, params.penalty.max_impact_speed, tau)
    return params.penalty.dt / tc


def penalty_hit_error(ratio: float, table: dict) -> float:
    """Error of one penalty hit at dt / t_c = ``ratio`` from the measured breakdown rows
    ``[[dt/t_c, rel error], ...]``: the upper envelope - the largest error measured at any
    ratio up to the first measured ratio >= ``ratio`` inside the converged band (errors within 2x
    the small-dt floor), times :data:`MARGIN` (the small-dt floor, ~1.5e-3,
    is the damping fit of the restitution, and it varies by a few % from step to step); beyond
    the band the largest error measured, at least 100 % (not resolved)."""
    rows = sorted((float(a), abs(float(e))) for a, e in table.get("penalty_hit", []))
    if not rows:
        return math.nan
    xs = np.array([r[0] for r in rows])
    ys = np.array([r[1] for r in rows])
    ok = int(np.nonzero(np.cumprod(ys <= 2.0 * ys[0]))[0][-1])   # end of the converged band
    if ratio > xs[ok] * (1 + 1e-12):
        # beyond the converged band the breakdown is erratic (measured 0.9 % at t_c/3, 4.6 % at
        # t_c/3.3, 197 % at t_c/2): not resolved
        return float(max(ys.max(), 1.0))
    up = int(np.searchsorted(xs, ratio * (1 - 1e-12)))
    return float(MARGIN * ys[: up + 1].max())


def stat_err_at(window_s: float, table: dict) -> dict:
    """A priori batch-means standard error at a statistics window, from the measured one of
    the default run (``stat_err`` at ``window_s`` in the table), scaled by 1 / sqrt(window)."""
    ref = table.get("event_stat_err", {})
    w0 = float(ref.get("window_s", 0.8))
    return {k: float(ref.get(k, math.nan)) * math.sqrt(w0 / window_s) for k in KEYS}


def error_estimates(params, result, table: dict) -> dict:
    """``{key: {"value", "method", "cost_s"}}`` (module doc)."""
    from .tradeoff import stat_err
    rate_se, en_se = stat_err(result)
    se = {"impact_rate_hz": rate_se, "energy_per_hit_j": en_se}
    meth, why = 0.0, "event: exact flights (0 beyond the statistics)"
    if params.method == "penalty":
        r = contact_ratio(params)
        meth = penalty_hit_error(r, table)
        why = (f"penalty: one contact at dt/t_c = {r:.3g} is {meth:.2g} off the Newton closed "
               "form (measured single-hit breakdown)")
    elif params.method == "ivp":
        why = f"ivp: integrator rtol {params.ivp.rtol:g}"
        meth = params.ivp.rtol
    out = {}
    for k in KEYS:
        s = se[k] if math.isfinite(se[k]) else 1.0
        out[k] = {"value": float(s + meth),
                  "method": f"batch-means standard error of the window "
                            f"{result.t_end_s - result.settle_s:g} s ({s:.2g}) + {why}",
                  "cost_s": 0.0}
    return out


def range_warnings(params, estimates: dict) -> list[str]:
    """A penalty step beyond the measured 3 % point of one hit."""
    if params.method != "penalty":
        return []
    r = contact_ratio(params)
    if r > 0.25:
        return [f"penalty: dt = {params.penalty.dt:g} s is t_c / {1 / r:.3g} of the free-mass/tool "
                "contact; one hit is off the Newton law by more than 3 % beyond t_c / 4 "
                "(docs/impact.md)"]
    return []


WINDOWS = (1.0, 2.0, 5.0, 10.0, 30.0, 100.0)
"""Simulated times t_end (s) the chooser offers for ``event`` (statistics from settle)."""


def options(params, table: dict) -> list[dict]:
    """Candidate settings: event over the statistics window (cost: measured wall per simulated
    second), penalty at its configured dt over the default window."""
    per_s = table.get("wall_per_sim_s", {})
    out = []
    for te in WINDOWS:
        te = max(te, params.settle * 1.5)
        se = stat_err_at(te - params.settle, table)
        out.append({"label": f"event t_end={te:g} s", "set": {"method": "event", "t_end": te},
                    "error": se, "cost_s": float(per_s.get("event", 0.045)) * te,
                    "basis": "batch-means SE of the default run scaled by 1/sqrt(window)"})
    r = contact_ratio(params)
    m = penalty_hit_error(r, table)
    se = stat_err_at(params.t_end - params.settle, table)
    cost = float(per_s.get("penalty_dt_2.5e-8", 1.83)) * 2.5e-8 / params.penalty.dt
    out.append({"label": f"penalty dt={params.penalty.dt:g} t_end={params.t_end:g} s",
                "set": {"method": "penalty", "t_end": params.t_end},
                "error": {k: se[k] + m for k in KEYS}, "cost_s": cost * params.t_end,
                "basis": "statistics as event + the single-hit error at this dt / t_c"})
    return out
