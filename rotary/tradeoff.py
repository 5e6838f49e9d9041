"""Speed against accuracy of the rotary stage, and where the time-resolved method breaks.

``tradeoff_rows`` charts error against wall time over the fidelity knobs (DESIGN.md s8):

* ``time`` vs ``averaged``: steady speed of the time-resolved run against the closed-form
  operating speed, over steps per cycle (dt against the contact period 2 theta_a / w) and the
  number of simulated cycles (start-up transient not finished -> error);
* tip ellipse: kinematic / beam / fe3d (mesh sizes) against the finest fe3d (optional, slow).

``time_breakdown`` finds the failure points: the coarsest steps_per_cycle that still agrees with
``averaged`` within ``tol``, the refusal limit, and stick-slip chattering of the explicit
friction update on a rotor light enough to stick to the tip (and the averaged model's own
breakdown there: it assumes a rotor speed constant within a cycle).
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import replace

from .friction_averaged import contact_half_angle
from .friction_time import run_time, steps_per_cycle_limit
from .params import Params
from .solve import solve


def _time_kwargs(res, drive):
    ph = res.tip_phase_rad + (math.pi if res.rotation_sense < 0 else 0.0)
    return dict(frequency_hz=res.frequency_hz, An=res.tip_An_m, At=res.tip_At_m, phase_rad=ph,
                preload=drive.preload, contact_stiffness=drive.contact_stiffness, mu=drive.mu,
                radius=drive.contact_radius, inertia=drive.inertia,
                bearing_damping=drive.bearing_damping, load_torque=drive.load_torque)


def tradeoff_rows(params: Params | None = None, *, steps=(4, 8, 16, 32, 64, 128, 256, 512),
                  cycles=(20, 50, 100, 300, 1000), t_end=0.05, fe3d_mesh=(), progress=None):
    """Rows {method, fidelity, knob, value, wall_s, error} (error relative, see module doc)."""
    p = params or Params(fidelity="kinematic", method="averaged")
    p = replace(p, method="averaged")
    t0 = _time.perf_counter()
    ref = solve(p)
    rows = [{"method": "averaged", "fidelity": p.fidelity, "knob": "closed form", "value": 0,
             "wall_s": _time.perf_counter() - t0, "error": 0.0}]
    kw = _time_kwargs(ref, p.drive)
    om_ref = ref.averaged_speed_rad_s
    run_time(**kw, steps_per_cycle=16, t_end=1e-3, check=False)      # JIT warm-up
    for n in steps:
        t0 = _time.perf_counter()
        r = run_time(**kw, steps_per_cycle=n, t_end=t_end, check=False,
                     average_cycles=p.time.average_cycles)
        rows.append({"method": "time", "fidelity": p.fidelity, "knob": "steps_per_cycle",
                     "value": n, "wall_s": _time.perf_counter() - t0,
                     "error": abs(r["steady_omega_rad_s"] / om_ref - 1.0)})
    for nc in cycles:
        t0 = _time.perf_counter()
        r = run_time(**kw, steps_per_cycle=p.time.steps_per_cycle, t_end=nc / ref.frequency_hz,
                     check=False, average_cycles=max(1, min(p.time.average_cycles, nc // 5)))
        rows.append({"method": "time", "fidelity": p.fidelity, "knob": "cycles", "value": nc,
                     "wall_s": _time.perf_counter() - t0,
                     "error": abs(r["steady_omega_rad_s"] / om_ref - 1.0)})
    if fe3d_mesh:
        tips = []
        for fid, h in [("kinematic", None), ("beam", None)] + [("fe3d", h) for h in fe3d_mesh]:
            q = replace(p, fidelity=fid)
            if h is not None:
                q = replace(q, fe=replace(q.fe, mesh_size=h))
            t0 = _time.perf_counter()
            r = solve(q)
            tips.append((fid, h, _time.perf_counter() - t0, r.tip_At_m, r.tip_An_m))
            if progress is not None:
                progress(len(tips) / (2 + len(fe3d_mesh)), f"tradeoff: {fid} {h}")
        at_ref = tips[-1][3]
        for fid, h, wall, at, an in tips:
            rows.append({"method": "tip ellipse", "fidelity": fid, "knob": "mesh_size",
                         "value": h if h is not None else 0, "wall_s": wall,
                         "error": abs(at / at_ref - 1.0)})
    return rows


def time_breakdown(params: Params | None = None, *, tol=0.01, t_end=0.05,
                   steps=(4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 256, 512),
                   light_inertia=1e-7):
    """Failure points of the time-resolved method (dict, see the module docstring).

    Keys: theta_a_rad, contact_period_s, refusal_steps_per_cycle, rows [(n, steps_in_contact,
    error)], coarsest_ok_steps_per_cycle (all n >= it within tol), chatter [(update, n,
    flips_per_cycle, stick_fraction, speed_vs_averaged)] for a rotor of ``light_inertia``.
    """
    p = replace(params or Params(), method="averaged")
    ref = solve(p)
    kw = _time_kwargs(ref, p.drive)
    th_a, _ = contact_half_angle(p.drive.preload, p.drive.contact_stiffness, ref.tip_An_m)
    om_ref = ref.averaged_speed_rad_s
    rows = []
    for n in steps:
        r = run_time(**kw, steps_per_cycle=n, t_end=t_end, check=False)
        rows.append((n, n * min(th_a, math.pi) / math.pi,
                     abs(r["steady_omega_rad_s"] / om_ref - 1.0)))
    ok = None
    for n, _, err in reversed(rows):
        if err > tol:
            break
        ok = n
    kw_l = dict(kw, inertia=light_inertia)
    chatter = []
    for upd in ("implicit", "explicit"):
        for n in (100, 400, 1600):
            r = run_time(**kw_l, steps_per_cycle=n, t_end=min(t_end, 0.01), check=False,
                         explicit=upd == "explicit")
            chatter.append((upd, n, r["flips_per_cycle"], r["stick_fraction"],
                            r["steady_omega_rad_s"] / om_ref))
    return {"theta_a_rad": th_a, "contact_period_s": 2 * th_a / (2 * math.pi * ref.frequency_hz),
            "refusal_steps_per_cycle": steps_per_cycle_limit(th_a, p.time.min_steps_per_contact),
            "rows": rows, "coarsest_ok_steps_per_cycle": ok, "chatter": chatter}


def sweep(quick=False):
    """Rows for ``rpud tradeoff rotary``: {label, wall_s, error, metric, default}.

    Rotor speed: ``averaged`` and ``time`` (over steps per cycle and cycles) against a converged
    time run (2048 steps per cycle, 0.05 s) at the reference; tip ellipse A_t: kinematic, beam
    and fe3d meshes against the finest fe3d (not in ``quick``). The default fidelity/method
    (kinematic, averaged) is marked.
    """
    p = Params(base=replace(Params().base, source="prescribed"))
    t0 = _time.perf_counter()
    ref = solve(p)
    wall_avg = _time.perf_counter() - t0
    kw = _time_kwargs(ref, p.drive)
    conv = run_time(**kw, steps_per_cycle=2048, t_end=0.05, check=False)["steady_omega_rad_s"]
    rows = [{"label": "averaged", "wall_s": wall_avg, "metric": "speed vs converged time run",
             "error": abs(ref.averaged_speed_rad_s / conv - 1.0), "default": True,
             "why": "its wall time is the whole stage solve (tip ellipse, the full torque-speed "
                    "curve, the operating point), while each time row computes one speed at one "
                    "load; a time-resolved curve costs one such run per load point"}]
    steps = (16, 64, 400) if quick else (8, 16, 32, 64, 128, 256, 400, 1024)
    for n in steps:
        t0 = _time.perf_counter()
        r = run_time(**kw, steps_per_cycle=n, t_end=0.05, check=False)
        rows.append({"label": f"time n={n}", "wall_s": _time.perf_counter() - t0,
                     "metric": "speed vs converged time run",
                     "error": abs(r["steady_omega_rad_s"] / conv - 1.0), "default": False})
    for nc in ((50, 300) if quick else (20, 50, 100, 300, 1000)):
        t0 = _time.perf_counter()
        r = run_time(**kw, steps_per_cycle=400, t_end=nc / ref.frequency_hz, check=False,
                     average_cycles=max(1, nc // 5))
        rows.append({"label": f"time {nc} cycles", "wall_s": _time.perf_counter() - t0,
                     "metric": "speed vs converged time run",
                     "error": abs(r["steady_omega_rad_s"] / conv - 1.0), "default": False})
    if not quick:
        for row in tradeoff_rows(p, steps=(), cycles=(), fe3d_mesh=(3e-3, 2e-3, 1.5e-3, 1e-3)):
            if row["method"] != "tip ellipse" or row["error"] == 0.0:
                continue
            lab = row["fidelity"] + (f" h={row['value'] * 1e3:g} mm" if row["value"] else "")
            rows.append({"label": lab, "wall_s": row["wall_s"],
                         "metric": "tip A_t vs fe3d h=1 mm", "error": row["error"],
                         "default": False})
    return rows


def stability(quick=False):
    """Failure points of the time method as rows for ``stability.json``."""
    b = time_breakdown(Params(base=replace(Params().base, source="prescribed")),
                       t_end=0.03 if quick else 0.05)
    rows = [{"method": "time", "failure": "dt against the contact period",
             "refused_below_steps_per_cycle": b["refusal_steps_per_cycle"],
             "within_1pct_from_steps_per_cycle": b["coarsest_ok_steps_per_cycle"],
             "contact_period_s": b["contact_period_s"],
             "errors": [[n, nc, e] for n, nc, e in b["rows"]]}]
    for upd, n, fl, st, sp in b["chatter"]:
        rows.append({"method": f"time/{upd}", "failure": "stick-slip chattering (J = 1e-7)",
                     "steps_per_cycle": n, "slip_reversals_per_cycle": fl,
                     "stick_fraction": st, "speed_over_averaged": sp})
    return rows
