"""Error estimates in the summary and ``rpud run --accuracy TOL`` (issue 17; docs/user_guide.md
"Error estimates and --accuracy").

Each stage package may have a module ``<stage>.accuracy`` with three functions (the contract,
docs/architecture.md):

* ``error_estimates(params, result, table) -> {key: {"value": rel, "method": text,
  "cost_s": s, ...}}`` - the relative error of the stage's key figures (``key`` as in its
  summary) and how it was obtained; ``cost_s`` what computing the estimate itself took;
* ``range_warnings(params, estimates) -> [text]`` - a setting outside its range;
* ``options(params, table) -> [{"label", "set": {dotted key: value}, "error": {key: rel},
  "cost_s", "basis"}]`` - the candidate settings at this design with their estimated error and
  cost, from the stage's entry of the shipped table plus its cheap indicators.

``table`` is the stage's entry of ``rpud/accuracy_table.json`` (measured tradeoff data; each
entry names its source; ``rpud tradeoff STAGE --ship`` re-measures it for chips and transducer,
:func:`write_entry`; impact and rotary are hand-built from their docs) or of the file named by
``$RPUD_ACCURACY_TABLE``.

The choice (:func:`choose`): an option's error is the largest over its key figures; the cheapest
option with error <= TOL is chosen (ties: the more accurate); if none meets TOL the most accurate
is run (ties: the cheaper) and the choice says so. The options do not depend on TOL, so a looser
TOL selects from a superset and never picks a costlier setting.
"""
from __future__ import annotations

import importlib
import json
import math
import os
from pathlib import Path
from typing import Any

from .config import Config, ConfigError, build, in_section, set_key, to_dict

TABLE = Path(__file__).with_name("accuracy_table.json")


def table_path() -> Path:
    return Path(os.environ.get("RPUD_ACCURACY_TABLE") or TABLE)


def load_table() -> dict:
    try:
        return json.loads(table_path().read_text())
    except (OSError, ValueError):
        return {}


def write_entry(stage: str, entry: dict, path: Path | None = None) -> Path:
    """Replace ``stage``'s entry of the table (``rpud tradeoff STAGE --ship``); the others are
    kept. Written atomically to ``path`` (default :func:`table_path`)."""
    from .io import atomic_write_text
    path = Path(path) if path is not None else table_path()
    try:
        tab = json.loads(path.read_text())
    except (OSError, ValueError):
        tab = {}
    tab[stage] = entry
    return atomic_write_text(path, json.dumps(tab, indent=1) + "\n")


def module(stage: str):
    try:
        return importlib.import_module(f"{stage}.accuracy")
    except ModuleNotFoundError:
        return None


def estimates(stage: str, params: Any, result: Any, table: dict | None = None) -> tuple[dict, list]:
    """(estimates, warnings) of one stage's result; a failing estimate is reported, never
    raised (the run's figures stand without it)."""
    mod = module(stage)
    if mod is None:
        return {}, []
    tab = (load_table() if table is None else table).get(stage, {})
    try:
        est = mod.error_estimates(params, result, tab)
        return est, list(mod.range_warnings(params, est))
    except Exception as exc:  # noqa: BLE001
        return {"error": f"{type(exc).__name__}: {exc}"}, []


def _worst(err: dict) -> float:
    vals = [float(v) for v in err.values()]
    return max(vals) if vals and all(math.isfinite(v) for v in vals) else math.inf


def pick(options: list[dict], tol: float) -> tuple[dict, bool]:
    """The cheapest option within ``tol`` (ties: more accurate), or the most accurate."""
    ok = [o for o in options if _worst(o["error"]) <= tol]
    if ok:
        return min(ok, key=lambda o: (o["cost_s"], _worst(o["error"]))), True
    return min(options, key=lambda o: (_worst(o["error"]), o["cost_s"])), False


def _apply(cls: type, params: Any, name: str, sets: dict) -> Any:
    if not sets:
        return params
    tree = to_dict(params)
    for k, v in sets.items():
        set_key(tree, k, v)
    return build(cls, tree, name)


def choose(config: Config, stages: dict, names: list[str], tol: float,
           table: dict | None = None) -> tuple[Config, dict]:
    """The config with each stage's chosen setting, and per stage what was chosen and why."""
    if not (math.isfinite(tol) and tol > 0):
        raise ConfigError(f"run.accuracy = {tol}: allowed: > 0 (a relative error, e.g. 0.01)")
    table = load_table() if table is None else table
    sections = dict(config.sections)
    report: dict = {"tolerance": tol, "table": str(table_path()), "stages": {}}
    for name in names:
        mod = module(name)
        if mod is None:
            report["stages"][name] = {"chosen": "as configured", "note": "no error estimates"}
            continue
        opts = mod.options(sections[name], table.get(name, {}))
        if not opts:
            continue
        best, met = pick(opts, tol)
        most = min(opts, key=lambda o: (_worst(o["error"]), o["cost_s"]))
        try:
            sections[name] = _apply(stages[name].params_cls, sections[name], name, best["set"])
        except ConfigError as exc:
            raise ConfigError(in_section(name, str(exc))) from exc
        note = (f"cheapest setting with estimated error <= {tol:g}" if met else
                f"no setting meets {tol:g}: the most accurate one is run "
                f"(estimated {_worst(best['error']):.2g})")
        report["stages"][name] = {
            "chosen": best["label"], "set": best["set"], "met": met, "note": note,
            "expected_error": best["error"], "cost_s": best["cost_s"], "basis": best["basis"],
            "most_accurate": most["label"], "most_accurate_error": most["error"],
            "most_accurate_cost_s": most["cost_s"],
            "options": [{"label": o["label"], "error": _worst(o["error"]), "cost_s": o["cost_s"]}
                        for o in opts]}
    return Config(sections=sections), report


def lines(report: dict) -> list[str]:
    """The choice in words, one line per stage (CLI, run.log, report)."""
    out = [f"accuracy {report['tolerance']:g} (relative, on each stage's key figures):"]
    for name, r in report.get("stages", {}).items():
        if "expected_error" not in r:
            out.append(f"  {name}: {r['chosen']} ({r.get('note', '')})")
            continue
        e = _worst(r["expected_error"])
        out.append(f"  {name}: {r['chosen']} - expected error {e:.2g}, ~{r['cost_s']:.3g} s; "
                   f"most accurate '{r['most_accurate']}' ~{r['most_accurate_cost_s']:.3g} s; "
                   f"{r['note']}")
    return out
