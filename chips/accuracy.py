"""Error estimates of the chips transport figure K_re and the settings ``rpud run --accuracy``
chooses from (docs/chips_transport.md "Error estimates"), from the shipped seed-ensemble
tradeoff (``rpud tradeoff chips --ship`` -> the ``chips`` entry of rpud/accuracy_table.json;
chips/tradeoff.py, chips/ensemble.py).

The table holds, per knob family (dt_fraction, chip shear modulus G, transport.d_min, auger
surface), each setting's difference of ensemble means of K_re(t_end) to the family's reference
(``diff``), its 95 % half-width (``ci_hw``) and whether it is ``resolved`` (beyond the scatter
floor), plus the seed-to-seed sd of one run at the default setting (``scatter.value``).

Estimate of a single run's K_re_final (absolute, a mass fraction):
    e = sqrt(sd^2 + sum over families of the RESOLVED |diff|^2 of this run's setting)
- the scatter of one packing always counts; a setting's bias counts only where the ensembles
resolved it (an unresolved difference is listed in the parts with its interval, not added).
The options are the configured setting and the finer measured time steps / PSD truncations
(coarser ones are never offered: an unresolved difference is not a shown zero).
"""
from __future__ import annotations

import math

KEYS = ("K_re_final",)
FAMILIES = {"dt_fraction": "dt_fraction", "transport.d_min (m)": "transport.d_min"}


def _setting(params) -> dict:
    g = params.chip.youngs_modulus / (2 * (1 + params.chip.poisson_ratio))
    return {"dt_fraction": params.dt_fraction, "chip shear modulus G (Pa)": g,
            "transport.d_min (m)": params.transport.d_min,
            "auger surface": (params.transport.mesh_fraction
                              if params.transport.auger_surface == "mesh" else 0.0)}


def _row(table: dict, family: str, value: float) -> dict | None:
    for r in table.get("families", {}).get(family, []):
        if math.isclose(float(r["value"]), float(value), rel_tol=1e-6, abs_tol=1e-15):
            return r
    return None


def _scatter(table: dict) -> float:
    return float(table.get("scatter", {}).get("value", math.nan))


def estimate(table: dict, setting: dict) -> tuple[float, dict, bool]:
    """(e, parts, any resolved) for a setting {family: value} (formula: module docstring)."""
    sd = _scatter(table)
    parts: dict = {"seed scatter (sd of one run)": sd}
    e2, res = sd ** 2, False
    for fam, v in setting.items():
        r = _row(table, fam, v)
        name = f"{fam} = {v:.3g}"
        if r is None:
            parts[name] = "not measured"
        elif r.get("reference"):
            parts[name] = "the family's reference"
        else:
            d, hw = float(r["diff"]), float(r["ci_hw"])
            if r.get("resolved"):
                e2 += d * d
                res = True
                parts[name] = f"{d:+.3g} +- {hw:.2g} (resolved)"
            else:
                parts[name] = f"{d:+.3g} +- {hw:.2g} (within the scatter floor: not resolved)"
    return math.sqrt(e2), parts, res


def error_estimates(params, result, table: dict) -> dict:
    e, parts, res = estimate(table, _setting(params))
    seeds = table.get("scatter", {}).get("seeds")
    how = (f"seed ensembles ({seeds}, t_end {table.get('simulated_s')} s): seed scatter of one "
           f"run {_scatter(table):.3g} (sd)" + (" combined with the resolved setting "
                                                 "differences" if res else
                                                 " - it dominates: no difference of this "
                                                 "setting is resolved beyond the floor"))
    return {"K_re_final": {"value": e, "resolved": res, "parts": parts, "method": how,
                           "cost_s": 0.0}}


def range_warnings(params, estimates: dict) -> list[str]:
    if params.dt_fraction > 0.2:
        return [f"chips: dt_fraction = {params.dt_fraction:g} is above the measured range "
                "(0.05-0.2 T_R) of the shipped tradeoff data; its error is not estimated"]
    return []


def options(params, table: dict) -> list[dict]:
    cur = _setting(params)
    sim = float(table.get("simulated_s", 0.4))
    scale = params.transport.t_end / sim
    fams = table.get("families", {})

    def cpu(fam, v):
        r = _row(table, fam, v)
        return float(r.get("cpu_s", r["wall_s"])) if r else math.nan

    base = next((float(r.get("cpu_s", r["wall_s"])) for r in fams.get("dt_fraction", [])
                 if r.get("default")), math.nan)

    def cost(setting):
        """CPU per run: the default run's, times each measured knob's ratio to it (the knobs
        act on dt and the chip count independently), scaled by t_end."""
        c = base
        for fam in FAMILIES:
            x = cpu(fam, setting[fam])
            if math.isfinite(x) and math.isfinite(base):
                c *= x / base
        return c * scale

    e, _, _ = estimate(table, cur)
    out = [{"label": "as configured", "set": {}, "error": {"K_re_final": e}, "cost_s": cost(cur),
            "basis": "seed-ensemble tradeoff: scatter of one run + resolved differences; CPU "
                     "per run scaled by t_end"}]
    for fam, key in FAMILIES.items():
        for r in fams.get(fam, []):
            v = float(r["value"])
            if v >= cur[fam] * (1 - 1e-9):
                continue                               # coarser or equal: not offered
            e, _, _ = estimate(table, {**cur, fam: v})
            what = ("the family's reference" if r.get("reference") else
                    "resolved" if r.get("resolved") else "not resolved")
            out.append({"label": f"{key} {v:.3g}", "set": {key: v},
                        "error": {"K_re_final": e}, "cost_s": cost({**cur, fam: v}),
                        "basis": f"seed-ensemble tradeoff ({fam} {v:.3g}: {what})"})
    return out
