"""Error estimates of the chips transport figure K_re and the settings ``rpud run --accuracy``
chooses from (docs/chips_transport.md "Error estimates").

From the shipped, already measured tradeoff data only (no new DEM ensembles): the time step,
stiffness reduction and PSD truncation differences of single runs against the finest of each
family, and the packing-to-packing (seed) scatter of one run at equal settings. Every
difference lies within that scatter, so none of them is a resolved error of its setting: the
estimate of a single run's K_re is the scatter, and the entries say so. Finer settings than the
measured default are not shown to be more accurate, and coarser ones are never offered.
"""
from __future__ import annotations

import math

KEYS = ("K_re_final",)


def _diff(table: dict, family: str, value: float) -> float | None:
    for r in table.get("families", {}).get(family, []):
        if math.isclose(float(r["value"]), value, rel_tol=1e-6):
            return float(r["diff"])
    return None


def _setting(params) -> dict:
    g = params.chip.youngs_modulus / (2 * (1 + params.chip.poisson_ratio))
    return {"dt_fraction": params.dt_fraction, "chip shear modulus G (Pa)": g,
            "transport.d_min (m)": params.transport.d_min}


def error_estimates(params, result, table: dict) -> dict:
    sc = float(table.get("scatter", {}).get("value", math.nan))
    parts = {"seed scatter (one packing)": sc}
    for fam, v in _setting(params).items():
        d = _diff(table, fam, float(v))
        parts[f"{fam} = {v:.3g}"] = d if d is not None else "not measured"
    return {"K_re_final": {
        "value": sc, "resolved": False, "parts": parts,
        "method": (f"packing-to-packing scatter of a single run ({sc:.3g}, seeds "
                   f"{table.get('scatter', {}).get('seeds')}) - it dominates: the time-step, "
                   "stiffness and PSD differences of the shipped tradeoff data are all within it, "
                   "so they are not resolved errors (fast bed, 0.4 s; no new ensembles)"),
        "cost_s": 0.0}}


def range_warnings(params, estimates: dict) -> list[str]:
    if params.dt_fraction > 0.2:
        return [f"chips: dt_fraction = {params.dt_fraction:g} is above the measured range "
                "(0.05-0.2 T_R) of the shipped tradeoff data; its error is not estimated"]
    return []


def options(params, table: dict) -> list[dict]:
    sc = float(table.get("scatter", {}).get("value", math.nan))
    fam = table.get("families", {})
    walls = {k: {float(r["value"]): float(r["wall_s"]) for r in v} for k, v in fam.items()}
    cur = _setting(params)
    scale = params.transport.t_end / float(table.get("simulated_s", 0.4))
    dts = walls.get("dt_fraction", {})
    now = next((w for v, w in dts.items() if math.isclose(v, cur["dt_fraction"])), None)
    base = (now or dts.get(0.2, 6.7)) * scale
    fine = min(dts) if dts else 0.05
    out = [{"label": "as configured", "set": {}, "error": {"K_re_final": sc},
            "cost_s": base, "basis": "seed scatter (unresolved setting errors); cost scaled "
                                     "from the fast-bed table by t_end"}]
    out.append({"label": f"dt {fine:g} T_R (finest measured)", "set": {"dt_fraction": fine},
                "error": {"K_re_final": sc},
                "cost_s": dts.get(fine, math.inf) * scale,
                "basis": "seed scatter: not shown more accurate than the default"})
    return out
