"""Error estimates of the rotary stage's key figures (speed at the load, tip A_t) and the
settings ``rpud run --accuracy`` chooses from (docs/rotary.md "Error estimates").

* tip ellipse: kinematic and beam are model forms - their A_t differs from fe3d by ~2x at the
  reference (docs/rotary.md s2) - so their error is that spread; fe3d has its mesh error. Both
  against the Richardson extrapolation of fe3d h = 2, 1.5, 1 mm (the shipped table, measured at
  the reference V; other meshes interpolated log-log in h, coarser ones extrapolated with the
  fitted rate). A prescribed tip has no oscillator error.
* speed: the tip error (the no-load speed is (A_t w / R) cos theta_0: linear in A_t) plus the
  method's: averaged 0.08 % from a converged time run, time at its steps per cycle 0.1 %.
"""
from __future__ import annotations

import math

import numpy as np

KEYS = ("speed_rpm", "tip_At_m")


def fe3d_error(h: float, table: dict) -> float:
    rows = sorted(table.get("fe3d", []), key=lambda r: r["mesh_size_m"])
    if not rows:
        return math.nan
    xs = np.log([r["mesh_size_m"] for r in rows])
    ys = np.log([r["at_err"] for r in rows])
    p, lx = float(table.get("fe3d_rate", 1.0)), math.log(h)
    if lx < xs[0]:
        return float(math.exp(ys[0] + p * (lx - xs[0])))
    if lx > xs[-1]:
        return float(math.exp(ys[-1] + p * (lx - xs[-1])))
    return float(math.exp(np.interp(lx, xs, ys)))


def tip_error(params, table: dict) -> tuple[float, str]:
    fid = params.fidelity
    if fid == "prescribed":
        return 0.0, "prescribed tip ellipse"
    if fid == "fe3d":
        e = fe3d_error(params.fe.mesh_size, table)
        return e, (f"fe3d mesh error at h = {params.fe.mesh_size * 1e3:g} mm vs the extrapolated "
                   "fe3d (shipped table, reference V)")
    e = float(table.get("fidelity", {}).get(fid, {}).get("at_err", math.nan))
    return e, f"{fid}: model-form spread of A_t against the extrapolated fe3d (reference V)"


def error_estimates(params, result, table: dict) -> dict:
    et, how = tip_error(params, table)
    em = float(table.get("method", {}).get(params.method, {}).get("speed_err", math.nan))
    return {"tip_At_m": {"value": et, "method": how, "cost_s": 0.0},
            "speed_rpm": {"value": et + em, "method": f"tip A_t error ({how}) + {params.method} "
                          f"method {em:.2g} (against a converged time run)", "cost_s": 0.0}}


def range_warnings(params, estimates: dict) -> list[str]:
    e = estimates.get("tip_At_m", {}).get("value", 0.0)
    if params.fidelity in ("kinematic", "beam") and e > 0.1:
        return [f"rotary: the {params.fidelity} tip ellipse is a model form whose A_t differs "
                f"from fe3d by {e:.0%} at the reference V; use rotary.fidelity = \"fe3d\" for the "
                "design number"]
    return []


def options(params, table: dict) -> list[dict]:
    if params.fidelity == "prescribed":
        fids = [("prescribed", {}, 0.0, 0.0)]
    else:
        fids = [(f, {"fidelity": f}, float(v["at_err"]), float(v["wall_s"]))
                for f, v in table.get("fidelity", {}).items()]
        fids += [(f"fe3d h={r['mesh_size_m'] * 1e3:g} mm",
                  {"fidelity": "fe3d", "fe.mesh_size": r["mesh_size_m"]}, float(r["at_err"]),
                  float(r["wall_s"])) for r in table.get("fe3d", [])]
    out = []
    for lab, st, et, wt in fids:
        for m, mv in table.get("method", {}).items():
            out.append({"label": f"{lab}, {m}", "set": {**st, "method": m},
                        "error": {"tip_At_m": et, "speed_rpm": et + float(mv["speed_err"])},
                        "cost_s": wt + float(mv["wall_s"]),
                        "basis": "shipped rotary table (reference V)"})
    return out
