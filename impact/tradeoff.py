"""Speed against accuracy of the impact methods, and where each method breaks (DESIGN.md s8).

``sweep(quick)`` -> rows ``{"label", "wall_s", "error", "metric", "default", ...}`` for
``rpud tradeoff impact``: every row is one real run of ``impact.solve`` timed with
``time.perf_counter`` around the call (numba kernels compiled beforehand, so JIT time is not
charged to a row).  Two metrics per run: the free-mass/tool impact rate and the tool energy per
hit, each as the relative error against a *converged event-driven reference*: ``event`` with a
fine step ladder (``steps_per_period`` = ``ref_spp``) and a small chatter threshold
(``stick_velocity`` = ``ref_stick``) over a long window (``ref_t_end``; see ``CONFIG``).
The case is the design's operating point (``base_params``): the reference unit driven as the
coupled transducer drives it at 200 V - prescribed 20 kHz, 17 um tip amplitude, default gravity
(+1.63 m/s^2, toward the rock) - where the percussion is sustained.  Method rows: ``event``
over steps_per_period, stick_velocity and simulated time, ``penalty`` over dt and contact
stiffness, ``ivp`` over rtol (shorter windows: it is the slow reference).

The motion is not periodic (chaotic impact sequence), so a finite window carries a statistical
error: each row carries ``stat_err`` (batch-means standard error of its own value, relative) and
the reference's ``ref_stat_err``; errors below about twice these are sampling noise, not method
error.

``stability(quick)`` -> rows ``{"method", "what", "limit", "behaviour", ...}``, all measured:

* penalty, dt against the contact duration t_c: one isolated free-mass/tool hit (no drive, tool
  clear of the rock) at dt = t_c / n for n from 400 down to 4, against the Newton closed form
  v_b+ = (1 + e) m_f v0 / (m_f + m_b); the ratio dt / t_c where the error first exceeds 3 %, the
  refusal limit (``penalty.steps_per_contact``) and the refusal message;
* event without its chatter rule (stick_velocity = 0): a free mass dropped on a still horn
  (geometric bounce series, Zeno time t_Z) and the prescribed reference case - what happens.
"""
from __future__ import annotations

import dataclasses as dc
import math
import time

import numpy as np

from .params import Drive, EventOptions, IvpOptions, Params, PenaltyOptions

CONFIG = {
    "full": dict(budget_s=60.0, ref_t_end=2.0, ref_settle=0.2, ref_spp=32, ref_stick=1e-4,
                 t_end=1.0, settle=0.2, event_spp=(2, 4, 8, 16),
                 event_stick=(1e-2, 1e-4),
                 event_t_end=(0.3,), penalty_dt=(5e-8, 2.5e-8, 1.25e-8),
                 penalty_k=(1e10, 1e11), ivp_rtol=(1e-6, 1e-8, 1e-10), ivp_t_end=0.2,
                 ivp_settle=0.05, pen_ratios=(400, 200, 100, 50, 20, 10, 6, 4, 3.5, 3, 2.5, 2, 1.5, 1.0),
                 zeno_max_events=200_000, zeno_t_end=0.25),
    "quick": dict(budget_s=8.0, ref_t_end=1.0, ref_settle=0.2, ref_spp=16, ref_stick=1e-4,
                  t_end=0.3, settle=0.1, event_spp=(2, 4, 8), event_stick=(1e-2, 1e-4),
                  event_t_end=(), penalty_dt=(5e-8, 2.5e-8), penalty_k=(),
                  ivp_rtol=(1e-7,), ivp_t_end=0.1, ivp_settle=0.02,
                  pen_ratios=(200, 20, 4, 3, 2, 1.0), zeno_max_events=50_000, zeno_t_end=0.125),
}

_COMPILED = [False]


def base_params() -> Params:
    """Design operating point: prescribed drive 20 kHz with the 17 um tip amplitude the coupled
    transducer delivers at 200 V, default gravity (+1.63 m/s^2, toward the rock).

    This is the case of ``tests/impact/test_agreement.py``; the percussion is sustained there
    (about 650-690 tool hits per second).  At the prescribed default of 5 um the reference unit
    stops percussing once the free mass comes to rest on the tool - the horn tip can never reach
    it across the 0.5 mm minimum clearance free_travel - stroke_rear (ivp: last impact at
    0.363 s) - so a window statistic there would measure a chaotic die-out time, not a method's
    accuracy."""
    return Params(drive=Drive(source="prescribed", amplitude=17e-6))


def _warm_up() -> None:
    """Compile the numba kernels once (JIT time must not be charged to a row)."""
    if _COMPILED[0]:
        return
    from .stage import solve
    p = dc.replace(base_params(), t_end=0.002, settle=0.001)
    solve(p)
    solve(dc.replace(p, method="penalty"))
    _COMPILED[0] = True


class RunTooLong(RuntimeError):
    """A tradeoff run exceeded its wall budget (checked at the solver's progress calls)."""


def _timed(p: Params, budget_s: float | None = None):
    """Run and time ``impact.solve``; abort (RunTooLong) once ``budget_s`` is exceeded - the
    check happens at the solver's progress calls (every t_end / 10 for event and penalty)."""
    from .stage import solve
    t0 = time.perf_counter()

    def guard(frac, msg):
        if budget_s is not None and time.perf_counter() - t0 > budget_s:
            raise RunTooLong(f"wall budget {budget_s:g} s exceeded at {frac:.0%} of t_end = "
                             f"{p.t_end:g} s ({msg}); "
                             f"{time.perf_counter() - t0:.3g} s so far")
    r = solve(p, progress=guard if budget_s is not None else None)
    return time.perf_counter() - t0, r


def stat_err(r, nb: int = 5) -> tuple[float, float]:
    """Relative batch-means standard error of (impact rate, energy per hit) of a Result."""
    tool = (r.event_kind <= 1) & (r.event_pair == 1) & (r.event_t_s >= r.settle_s)
    t = r.event_t_s[tool]
    vb = np.maximum(r.event_tool_v_after_m_per_s[tool], 0.0)
    e = 0.5 * vb * vb
    edges = np.linspace(r.settle_s, r.t_end_s, nb + 1)
    rates, ens = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        s = (t >= a) & (t < b)
        rates.append(s.sum() / (b - a))
        if s.any():
            ens.append(e[s].mean())
    def rel(v):
        v = np.asarray(v, dtype=float)
        if v.size < 2 or v.mean() == 0:
            return math.nan
        return float(v.std(ddof=1) / math.sqrt(v.size) / abs(v.mean()))
    return rel(rates), rel(ens)


def reference(cfg: dict):
    """The converged event-driven reference run (wall, Result, (stat errors))."""
    p = base_params()
    p = dc.replace(p, t_end=cfg["ref_t_end"], settle=cfg["ref_settle"],
                   event=EventOptions(steps_per_period=cfg["ref_spp"],
                                      stick_velocity=cfg["ref_stick"]))
    w, r = _timed(p, cfg["budget_s"] * 2)
    return w, r, stat_err(r)


METRICS = (("impact rate", "impact_rate_hz", 0), ("energy per hit", "energy_per_hit_j", 1))


def _row(label, metric, key, k, w, r, ref, ref_se, default, method, **extra):
    se = stat_err(r)
    val, rv = getattr(r, key), getattr(ref, key)
    err = abs(val / rv - 1.0) if (rv and math.isfinite(val)) else math.inf
    row = {"label": label, "wall_s": w, "error": err, "metric": metric,
           "default": default, "method": method, "value": val, "reference": rv,
           "stat_err": se[k], "ref_stat_err": ref_se[k], "t_end_s": r.t_end_s,
           "warnings": len(r.warnings), **extra}
    if default:
        row["why"] = ("default event options (steps_per_period 4, stick_velocity 1e-3 m/s): the "
                      "exact-flow method's error is set by the chatter threshold and the "
                      "statistics window, not by the step ladder")
    return row


FAILURES: list[dict] = []


def sweep(quick: bool = False) -> list[dict]:
    """Error (rate, energy per hit vs the converged event reference) against measured wall."""
    cfg = CONFIG["quick" if quick else "full"]
    _warm_up()
    FAILURES.clear()
    _, ref, ref_se = reference(cfg)
    base = dc.replace(base_params(), t_end=cfg["t_end"], settle=cfg["settle"])
    dflt = Params()
    rows: list[dict] = []

    def add(label, p, method, **extra):
        # one timed run per metric: every row's wall time is its own measured run
        default = (p.method == dflt.method and p.event == dflt.event
                   and p.t_end == base.t_end)
        for metric, key, k in METRICS:
            try:
                w, r = _timed(p, cfg["budget_s"])
            except (RuntimeError, ValueError) as exc:
                FAILURES.append({"label": label, "error": f"{type(exc).__name__}: "
                                                          f"{str(exc)[:300]}"})
                return
            row = _row(label, metric, key, k, w, r, ref, ref_se, default, method, **extra)
            if math.isfinite(row["error"]):
                rows.append(row)
            else:
                FAILURES.append({"label": f"{label} [{metric}]",
                                 "error": f"no finite {key} (value {row['value']})"})

    for n in cfg["event_spp"]:
        add(f"event spp={n}", dc.replace(base, event=dc.replace(base.event, steps_per_period=n)),
            "event", steps_per_period=n)
    for vs in cfg["event_stick"]:
        add(f"event v_stick={vs:g}",
            dc.replace(base, event=dc.replace(base.event, stick_velocity=vs)), "event",
            stick_velocity=vs)
    for te in cfg["event_t_end"]:
        add(f"event {te:g} s", dc.replace(base, t_end=te, settle=min(cfg["settle"], te / 3)),
            "event", t_end=te)
    pen = dc.replace(base, method="penalty")
    for dt in cfg["penalty_dt"]:
        add(f"penalty dt={dt:g}", dc.replace(pen, penalty=dc.replace(pen.penalty, dt=dt)),
            "penalty", dt=dt)
    for k in cfg["penalty_k"]:
        from .penalty import dt_limit
        from .stage import build_model
        q = dc.replace(pen, penalty=dc.replace(pen.penalty, stiffness=k))
        lim, _ = dt_limit(q, build_model(q))
        dt = min(1e-7, lim)
        add(f"penalty k={k:g} dt={dt:.2g}",
            dc.replace(q, penalty=dc.replace(q.penalty, dt=dt)), "penalty", stiffness=k, dt=dt)
    ivp = dc.replace(base, method="ivp", t_end=cfg["ivp_t_end"], settle=cfg["ivp_settle"])
    for rt in cfg["ivp_rtol"]:
        add(f"ivp rtol={rt:g} ({cfg['ivp_t_end']:g} s)",
            dc.replace(ivp, ivp=IvpOptions(rtol=rt, atol=min(1e-14, rt * 1e-4))), "ivp",
            rtol=rt)
    return rows


# ----------------------------------------------------------------------------- stability
def _single_hit(dt: float, steps_per_contact: int, v0: float = 1.0, v_check: float = 1.0):
    """One penalty free-mass/tool hit at v0 (no drive, no gravity, tool 0.2 mm clear of the
    rock): tool velocity after the contact, the Newton closed form, params, model.

    ``v_check`` is the ``penalty.max_impact_speed`` the refusal limit is computed for; a tiny
    value (t_c ~ v^-0.2 grows) moves the refusal limit above t_c so that the breakdown beyond
    it can be measured at all (the run then also warns that contacts were faster)."""
    from .model import IVF, IZB, Model
    from .penalty import run_penalty
    from .stage import build_model
    p = dc.replace(base_params(), t_end=1.2e-3, settle=1e-4, gravity=0.0,
                   drive=Drive(source="prescribed", frequency=100.0, amplitude=0.0),
                   body=dc.replace(base_params().body, preload=0.0),
                   penalty=PenaltyOptions(dt=dt, steps_per_contact=steps_per_contact,
                                          max_impact_speed=v_check))
    m = build_model(p)

    class Kick(Model):
        def initial_state(self):
            x, mode = Model.initial_state(self)
            x[IZB] = self.z_R - 0.2e-3
            x[IVF] = v0
            return x, 0

    mk = Kick(**{f: getattr(m, f) for f in m.__dataclass_fields__})
    raw = run_penalty(p, mk)
    hits = raw.ev_pair == 1
    vb = float(raw.ev_vb[hits][0]) if hits.any() else math.nan
    exact = (1 + m.e_t) * m.m_f * v0 / (m.m_f + m.m_b)
    return vb, exact, p, mk


def penalty_breakdown(ratios=(400, 200, 100, 50, 20, 8, 4, 2, 1.5, 1.0), tol: float = 0.03
                      ) -> dict:
    """Error of one isolated hit against dt / t_c (module docstring)."""
    from .contact import contact_duration, fit_damping
    from .penalty import dt_limit, pair_masses
    _, _, p, mk = _single_hit(1e-8, 20)
    ms = pair_masses(mk)[1]
    _, tau = fit_damping(mk.e_t, p.penalty.contact_law)
    tc = contact_duration(ms, p.penalty.stiffness, 1.0, tau)
    rows = []
    for n in ratios:
        dt = tc / n * (1 - 1e-9)
        vb, exact, _, _ = _single_hit(dt, 4, v_check=1e-6)
        rows.append((1.0 / n, dt, vb / exact - 1.0 if math.isfinite(vb) else math.inf))
    bad = [r for r in rows if not abs(r[2]) <= tol]
    first_bad = min((r[0] for r in bad), default=math.nan)
    ok = [r[0] for r in rows if abs(r[2]) <= tol and not r[0] >= first_bad]
    lim, why = dt_limit(p, mk)
    try:
        _single_hit(lim * 1.5, 20)
        refused = "not refused"
    except ValueError as exc:
        refused = str(exc)
    return {"contact_duration_s": tc, "rows": rows, "first_bad_ratio": first_bad,
            "last_ok_ratio": max(ok, default=math.nan), "refusal_limit_s": lim,
            "refusal_ratio": lim / tc, "refusal_message": refused, "why": why}


def _bounce_no_rule(quick: bool = False) -> dict:
    """Free mass dropped on a still horn with stick_velocity = 0 (child-process body)."""
    from .model import I1, IC, IZB, IZF, NX
    from .event import run_event
    from .stage import build_model
    cfg = CONFIG["quick" if quick else "full"]
    g, h0, e = 9.81, 3e-3, 0.8
    p = Params(t_end=cfg["zeno_t_end"], settle=0.0, gravity=-g,
               drive=Drive(source="prescribed", frequency=0.0, amplitude=0.0),
               body=dc.replace(Params().body, mass=1000.0, preload=(1000.0 + 0.015) * g),
               free_mass=dc.replace(Params().free_mass, free_travel=10e-3),
               tool=dc.replace(Params().tool, spring=0.0, stroke_rear=1e-3),
               restitution=dc.replace(Params().restitution, horn_free_mass=e),
               output=dc.replace(Params().output, interval=1e-3),
               event=EventOptions(stick_velocity=0.0, max_events=cfg["zeno_max_events"]))
    mdl = build_model(p)
    x = np.zeros(NX)
    x[IZF], x[IZB], x[IC], x[I1] = h0, mdl.r_min, 1.0, 1.0
    t0 = time.perf_counter()
    try:
        raw = run_event(p, mdl, initial=(x, 0, 0, 1, 0))
        horn = (raw.ev_pair == 0) & (raw.ev_kind <= 1)
        out = (f"finished: {int(horn.sum())} horn impacts, last at "
               f"{raw.ev_t[horn][-1]:.6g} s, kinds {sorted(set(raw.ev_kind[horn].tolist()))}")
        if raw.warnings:
            out += "; " + "; ".join(raw.warnings)[:200]
    except RuntimeError as exc:
        out = f"RuntimeError: {str(exc)[:200]}"
    return {"bounce": out, "bounce_wall_s": time.perf_counter() - t0}


def _prescribed_no_rule(quick: bool = False) -> dict:
    """The tradeoff case (0.05 s) with stick_velocity = 0 vs the default rule (child body)."""
    cfg = CONFIG["quick" if quick else "full"]
    q = dc.replace(base_params(), t_end=0.05, settle=0.01,
                   event=EventOptions(stick_velocity=0.0, max_events=cfg["zeno_max_events"]))
    t0 = time.perf_counter()
    try:
        wq, r = _timed(q)
        wd, rd = _timed(dc.replace(q, event=EventOptions()))
        out = (f"finished in {wq:.3g} s wall ({r.n_steps} steps, {r.event_t_s.size} events, "
               f"rate {r.impact_rate_hz:.4g} Hz) vs default rule {wd:.3g} s ({rd.n_steps} "
               f"steps, {rd.event_t_s.size} events, rate {rd.impact_rate_hz:.4g} Hz)")
    except RuntimeError as exc:
        out = f"RuntimeError after {time.perf_counter() - t0:.3g} s: {str(exc)[:200]}"
    return {"prescribed": out}


def _in_child(func: str, quick: bool, timeout_s: float) -> dict:
    """Run ``impact.tradeoff.<func>(quick)`` in a child process, killed after ``timeout_s``:
    a numba kernel that crawls cannot be interrupted from inside, and without its chatter rule
    the event method may crawl for good - that outcome is then the measurement."""
    import json
    import subprocess
    import sys
    code = (f"import json, impact.tradeoff as T; print('@@' + json.dumps(T.{func}({quick!r})))")
    t0 = time.perf_counter()
    try:
        cp = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return {"timeout": f"no result: killed after {timeout_s:g} s wall (still running)"}
    w = time.perf_counter() - t0
    for ln in cp.stdout.splitlines():
        if ln.startswith("@@"):
            d = json.loads(ln[2:])
            d["child_wall_s"] = w
            return d
    return {"timeout": f"child failed (rc {cp.returncode}): {cp.stderr[-300:]}"}


def event_without_chatter_rule(quick: bool = False) -> dict:
    """stick_velocity = 0: bounce on a still horn (Zeno) and the tradeoff case, each in a
    child process with a wall limit of 2 x the run budget."""
    cfg = CONFIG["quick" if quick else "full"]
    g, h0, e = 9.81, 3e-3, 0.8
    v0 = math.sqrt(2 * g * h0)
    t_zeno = math.sqrt(2 * h0 / g) + 2 * v0 * e / (g * (1 - e))
    lim = 2 * cfg["budget_s"]
    b = _in_child("_bounce_no_rule", quick, lim)
    q = _in_child("_prescribed_no_rule", quick, lim)
    return {"t_zeno_s": t_zeno, "bounce": b.get("bounce", b.get("timeout")),
            "bounce_wall_s": b.get("bounce_wall_s", lim),
            "prescribed": q.get("prescribed", q.get("timeout"))}


def stability(quick: bool = False) -> list[dict]:
    cfg = CONFIG["quick" if quick else "full"]
    _warm_up()
    pb = penalty_breakdown(cfg["pen_ratios"])
    errs = ", ".join(f"dt/t_c={r:.3g}: {e:+.2%}" for r, _, e in pb["rows"])
    rows = [{"method": "penalty", "what": "dt against the contact duration t_c (isolated "
             "free-mass/tool hit at 1 m/s vs Newton closed form)",
             "limit": (f"error > 3 % from dt/t_c = {pb['first_bad_ratio']:.3g} (ok up to "
                       f"{pb['last_ok_ratio']:.3g}); refused above dt = "
                       f"{pb['refusal_limit_s']:.3g} s = t_c x {pb['refusal_ratio']:.3g}"),
             "behaviour": f"t_c = {pb['contact_duration_s']:.3g} s; {errs}; above the limit: "
                          f"{pb['refusal_message'][:160]}",
             "contact_duration_s": pb["contact_duration_s"],
             "first_bad_ratio": pb["first_bad_ratio"], "refusal_ratio": pb["refusal_ratio"],
             "errors": [[r, dt, e] for r, dt, e in pb["rows"]]}]
    ev = event_without_chatter_rule(quick)
    rows.append({"method": "event", "what": "chatter rule off (stick_velocity = 0): free mass "
                 "dropped on a still horn, e = 0.8 (Zeno time t_Z)",
                 "limit": "needs stick_velocity > 0 (default 1e-3 m/s: sticks after "
                          "log(v_stick / v0) / log(e) bounces)",
                 "behaviour": f"t_Z = {ev['t_zeno_s']:.6g} s; {ev['bounce']} "
                              f"({ev['bounce_wall_s']:.3g} s wall)"})
    rows.append({"method": "event", "what": "chatter rule off on the prescribed case (0.05 s)",
                 "limit": "stick_velocity > 0", "behaviour": ev["prescribed"]})
    for f in FAILURES:
        rows.append({"method": f["label"], "what": "tradeoff run failed", "limit": "-",
                     "behaviour": f["error"]})
    return rows
