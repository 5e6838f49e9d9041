"""``rpud tradeoff [STAGE]``: speed against accuracy for every stage (DESIGN.md s8).

Each stage's fidelity sweep is a function of the stage package that *times real runs* and
returns rows ``{"label", "wall_s", "error", "metric", "default"}`` (error relative to a
converged or analytic reference the stage names; ``metric`` says which). A row may carry
``"why"``: the stage's reason for its default fidelity, shown when the default is not on the
front (or a stage registers a ``reason(rows) -> {label: text}`` function). This module only
runs them, times each sweep call itself (a sweep whose rows claim more wall time than the call
took is flagged: those are not times measured in this call), finds the Pareto front per metric
(no other point of the same metric is both faster and more accurate; errors of different metrics
are not comparable), states for each default whether it lies on or near the front, and draws
error against wall time on log axes. Output: ``<stage>_tradeoff.png/.svg/.csv``,
``tradeoff.json`` (per stage: verdicts, timing check, files or the error of a sweep that raised)
and ``stability.json`` (each method's measured failure point); both JSON files are merged with
what the folder already holds, so sweeping one stage keeps the others' entries.

A sweep may instead return ``{"rows": [...], "series": {...}, ...}`` (the chips seed ensembles):
rows carrying ``ci_hw`` are drawn by :mod:`rpud.tradeoff_ensemble` (differences of ensemble
means with intervals and the scatter floor). A sweep whose signature takes ``cache_dir`` gets
``<folder>/cache/<stage>`` (its runs are cached there, so a stopped sweep resumes) and ``echo``
(progress). Rows may carry ``runs_wall_this_call_s``: the wall time of the runs done in this
call (cached ones are not), which the timing check uses instead of ``wall_s``.

``ship=True`` (``rpud tradeoff STAGE --ship``) rewrites the stage's entry of the accuracy table
(:func:`rpud.accuracy.write_entry`) from the stage's registered ``ship(result, measured=...)``.
"""
from __future__ import annotations

import csv
import datetime as _dt
import importlib
import inspect
import io
import json
import math
import time
from pathlib import Path
from typing import Callable

from .io import atomic_write_bytes, atomic_write_json, atomic_write_text

# stage -> (module, function) returning tradeoff rows; the stability rows; the default's reason.
SWEEPS: dict[str, tuple[str, str]] = {}
STABILITY: dict[str, tuple[str, str]] = {}
REASONS: dict[str, tuple[str, str]] = {}
SHIPS: dict[str, tuple[str, str]] = {}

SLACK = 2.0            # "near the front": within this factor of the front's time at its accuracy
NO_REASON = "no reason given"


def register(stage: str, module: str, func: str, stability: str | None = None,
             reason: str | None = None, ship: str | None = None) -> None:
    """Register ``module.func(quick=...) -> rows`` (and optional stability/reason functions, and
    ``ship(result, measured=text) -> the stage's accuracy-table entry``)."""
    SWEEPS[stage] = (module, func)
    if ship:
        SHIPS[stage] = (module, ship)
    if stability:
        STABILITY[stage] = (module, stability)
    if reason:
        REASONS[stage] = (module, reason)


def _load(spec: tuple[str, str]) -> Callable:
    mod, func = spec
    return getattr(importlib.import_module(mod), func)


def available_sweeps() -> list[str]:
    out = []
    for stage, spec in SWEEPS.items():
        try:
            _load(spec)
            out.append(stage)
        except (ImportError, AttributeError):
            continue
    return out


def _metric(r: dict) -> str:
    return str(r.get("metric") or "error")


def _dominates(o: dict, r: dict) -> bool:
    return (o["wall_s"] <= r["wall_s"] and o["error"] <= r["error"]
            and (o["wall_s"] < r["wall_s"] or o["error"] < r["error"]))


def pareto(rows: list[dict]) -> list[bool]:
    """``True`` for rows that no other row of the same metric beats in both wall time and error."""
    return [not any(_metric(o) == _metric(r) and _dominates(o, r) for o in rows) for r in rows]


def _point(r: dict) -> str:
    tag = ("; within the seed-scatter floor" if "resolved" in r and r["error"] > 0
           and not _truthy(r.get("resolved")) else "")
    return f"'{r['label']}' ({r['wall_s']:.3g} s, error {r['error']:.2g}{tag})"


def _relation(r: dict, d: dict) -> str:
    fast = "faster" if r["wall_s"] < d["wall_s"] else "as fast"
    acc = "more accurate" if r["error"] < d["error"] else "as accurate"
    return f"{fast} and {acc}"


def verdicts(rows: list[dict], slack: float = SLACK) -> list[dict]:
    """For each default row: is it on, near (within ``slack`` x in time) or off the front?

    Returns dicts ``{"metric", "default", "status" ("on"|"near"|"off"|"no default"),
    "dominated_by" [labels], "why" (the stage's reason or None), "text"}``; ``text`` says it in
    plain words: which front points are faster and at least as accurate, and why the stage keeps
    its default (or, visibly, that it gave no reason).
    """
    front = pareto(rows)
    defaults = [r for r in rows if _truthy(r.get("default"))]
    if not defaults:
        return [{"metric": None, "default": None, "status": "no default", "dominated_by": [],
                 "why": None, "text": "No point of this sweep is marked as the default fidelity, "
                                      "so there is no default to place on the front."}]
    out = []
    for d in defaults:
        m = _metric(d)
        same = [(r, f) for r, f in zip(rows, front) if _metric(r) == m]
        on = any(r is d and f for r, f in same)
        beat = sorted((r for r, f in same if f and _dominates(r, d)), key=lambda r: r["wall_s"])
        why = str(d["why"]).strip().rstrip(".") if d.get("why") not in (None, "") else None
        head = f"Default {_point(d)} [{m}]"
        if on:
            status, text = "on", f"{head} is on the Pareto front: no other point is both faster and more accurate."
            if d["error"] == 0:
                text += " (It is this metric's reference itself: error 0 by definition, so this says nothing about its accuracy.)"
        else:
            acc = [r for r, f in same if f and r["error"] <= d["error"]]
            near = bool(acc) and min(r["wall_s"] for r in acc) * slack >= d["wall_s"]
            status = "near" if near else "off"
            where = (f"is near the Pareto front (not on it, but within {slack:g}x of the front's "
                     "time at its accuracy)" if near else "is off the Pareto front")
            text = (f"{head} {where}: " + "; ".join(f"{_point(r)} is {_relation(r, d)}" for r in beat[:3])
                    + ". Why the default is kept: " + (why or NO_REASON) + ".")
        if "resolved" in d and not _truthy(d.get("resolved")) and d["error"] > 0:
            text += (" Its difference to the reference is within the seed-scatter floor (not "
                     "resolved), so its place on the front is not measured either.")
        out.append({"metric": m, "default": d["label"], "status": status,
                    "dominated_by": [r["label"] for r in beat], "why": why, "text": text})
    return out


def default_on_front(rows: list[dict], slack: float = SLACK) -> tuple[bool, str]:
    """Are all defaults on or near the front? With the verdicts in words."""
    v = verdicts(rows, slack)
    return all(x["status"] in ("on", "near") for x in v), " ".join(x["text"] for x in v)


def _truthy(v) -> bool:
    """``default`` as given by a stage (bool, numpy bool) or read back from the CSV ("True")."""
    if isinstance(v, str):
        return v.strip().lower() in ("true", "1", "yes")
    return bool(v) if v is not None else False


def load_rows(csv_file: Path) -> list[dict]:
    """The rows of a ``<stage>_tradeoff.csv`` back as dicts (floats and booleans restored)."""
    rows = []
    with open(csv_file, newline="") as fh:
        for r in csv.DictReader(fh):
            r = dict(r)
            r["wall_s"], r["error"] = float(r["wall_s"]), float(r["error"])
            r["default"] = _truthy(r.get("default"))
            r["pareto"] = _truthy(r.get("pareto"))
            if not r.get("why"):
                r.pop("why", None)
            rows.append(r)
    return rows


def figure(stage: str, rows: list[dict]):
    """The chart as a matplotlib figure (one marker and one dashed front per metric)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    front = pareto(rows)
    floor = min((r["error"] for r in rows if r["error"] > 0), default=1e-16) / 10
    fig, ax = plt.subplots(figsize=(8, 6))
    metrics = list(dict.fromkeys(_metric(r) for r in rows))
    markers = "osD^v<>p*h"
    for mi, metric in enumerate(metrics):
        sel = [(r, f) for r, f in zip(rows, front) if _metric(r) == metric]
        sc = ax.scatter([r["wall_s"] for r, _ in sel], [max(r["error"], floor) for r, _ in sel],
                        marker=markers[mi % len(markers)], label=metric, zorder=3)
        for r, _ in sel:
            ax.annotate(r["label"] + (" (=0)" if r["error"] <= 0 else ""),
                        (r["wall_s"], max(r["error"], floor)), fontsize=7,
                        xytext=(4, 3), textcoords="offset points")
        pf = sorted([r for r, f in sel if f], key=lambda r: r["wall_s"])
        if len(pf) > 1:
            ax.step([r["wall_s"] for r in pf], [max(r["error"], floor) for r in pf], where="post",
                    color=sc.get_facecolor()[0], lw=1, ls="--", zorder=2,
                    label="Pareto front" if len(metrics) == 1 else f"Pareto front ({metric})")
    for r in rows:
        if _truthy(r.get("default")):
            ax.scatter([r["wall_s"]], [max(r["error"], floor)], s=180, facecolors="none",
                       edgecolors="red", lw=2, zorder=4, label="default")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per run [s] (measured)")
    ax.set_ylabel("relative error vs reference [-]")
    if any(r["error"] <= 0 for r in rows):
        ax.text(0.01, 0.01, f"error 0 (the reference itself) drawn at {floor:.1g}",
                transform=ax.transAxes, fontsize=7, color="0.4")
    ax.set_title(f"{stage}: speed against accuracy")
    ax.grid(True, which="both", alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    # below the axes: inside, the legend hid points of the busier charts
    ax.legend(uniq.values(), uniq.keys(), fontsize=7, loc="upper center", ncol=2,
              bbox_to_anchor=(0.5, -0.13), frameon=False)
    fig.tight_layout()
    return fig


def chart(stage: str, rows: list[dict], folder: Path, series: dict | None = None,
          note: str = "") -> list[Path]:
    """Draw and save the chart and the CSV of one stage; returns the files. Rows of seed
    ensembles (``ci_hw``) get the ensemble chart (:mod:`rpud.tradeoff_ensemble`)."""
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    front = pareto(rows)
    if all("ci_hw" in r for r in rows):
        from .tradeoff_ensemble import figure as ensemble_figure
        fig = ensemble_figure(stage, rows, series, note)
    else:
        fig = figure(stage, rows)
    files = []
    for ext in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=110)
        files.append(atomic_write_bytes(folder / f"{stage}_tradeoff.{ext}", buf.getvalue()))
    plt.close(fig)
    out = io.StringIO()
    keys = ["label", "wall_s", "error", "metric", "default", "pareto"]
    extra = sorted({k for r in rows for k in r} - set(keys))
    w = csv.DictWriter(out, fieldnames=keys + extra)
    w.writeheader()
    for r, f in zip(rows, front):
        w.writerow({**r, "pareto": f})
    files.append(atomic_write_text(folder / f"{stage}_tradeoff.csv", out.getvalue()))
    return files


def _check_rows(stage: str, rows: list[dict]) -> None:
    if not rows:
        raise ValueError(f"{stage}: the sweep returned no rows")
    for r in rows:
        missing = {"label", "wall_s", "error"} - set(r)
        if missing:
            raise ValueError(f"{stage}: row {r!r} lacks {', '.join(sorted(missing))}")
        if not (math.isfinite(r["wall_s"]) and r["wall_s"] > 0):
            raise ValueError(f"{stage}: row {r['label']!r} has no measured wall time "
                             f"(wall_s = {r['wall_s']!r}; allowed: finite > 0)")
        if not (math.isfinite(r["error"]) and r["error"] >= 0):
            raise ValueError(f"{stage}: row {r['label']!r} error = {r['error']!r}; allowed: finite >= 0")


def timing_check(rows: list[dict], call_wall_s: float) -> str | None:
    """The rows' wall times must fit inside the measured wall time of the sweep call."""
    claimed = sum(float(r.get("runs_wall_this_call_s", r["wall_s"])) for r in rows)
    if claimed > call_wall_s * (1 + 1e-3) + 1e-4:
        return (f"the rows claim {claimed:.3g} s of wall time in total but the sweep call took "
                f"only {call_wall_s:.3g} s: these points are not times measured in this call "
                "(constants or cached numbers), unless the sweep ran its points in parallel")
    return None


def _ship(stage: str, result: dict, info: dict, echo) -> str | None:
    """Write the stage's accuracy-table entry from this call's result; the file written."""
    msg = None
    if stage not in SHIPS:
        msg = (f"{stage}: no ship function registered: its accuracy-table entry stays as it is "
               "(hand-built from its documentation)")
    elif info["quick"]:
        msg = (f"{stage}: --ship with --quick refused: the shipped table is measured by the full "
               "sweep (the quick one has fewer, cheaper points); the entry stays as it is")
    if msg:
        info["warnings"].append(msg)
        echo(f"    WARNING: {msg}")
        return None
    from .accuracy import write_entry
    entry = _load(SHIPS[stage])(result, measured=f"measured {info['measured_utc']}, "
                                f"quick={info['quick']}, sweep {info['sweep_wall_s']:.0f} s")
    path = write_entry(stage, entry)
    echo(f"    shipped: {stage} entry of {path}")
    return str(path)


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _read_json(path: Path, empty):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return empty


def _call_sweep(stage: str, folder: Path, quick: bool, echo):
    fn = _load(SWEEPS[stage])
    kw = {"quick": quick}
    sig = inspect.signature(fn).parameters
    if "cache_dir" in sig:
        kw["cache_dir"] = folder / "cache" / stage
    if "echo" in sig:
        kw["echo"] = echo
    out = fn(**kw)
    if isinstance(out, dict):
        return [dict(r) for r in out["rows"]], out
    return [dict(r) for r in out], {"rows": out}


def run(stages: list[str] | None, folder: Path, *, quick: bool = False, echo=print,
        ship: bool = False) -> dict:
    """Sweep ``stages`` (default: all registered); a stage whose sweep raises is recorded with
    its error (and the others still run). With ``ship`` each stage's accuracy-table entry is
    rewritten from its measured result (a stage without a ``ship`` function is reported).
    Returns this call's ``tradeoff.json`` entries."""
    todo = stages or available_sweeps()
    for stage in todo:
        if stage not in SWEEPS:
            raise ValueError(f"no tradeoff sweep for stage {stage!r}; available: {', '.join(available_sweeps())}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    summary: dict = {}
    stability_rows: list[dict] = []
    for stage in todo:
        echo(f"[tradeoff] {stage} ...")
        info: dict = {"measured_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                      "quick": quick, "warnings": []}
        t0 = time.perf_counter()
        try:
            rows, result = _call_sweep(stage, folder, quick, echo)
            info["sweep_wall_s"] = time.perf_counter() - t0
            _check_rows(stage, rows)
        except Exception as exc:  # noqa: BLE001 - a failed sweep is reported, the others still run
            info.update(error=_error_text(exc), sweep_wall_s=time.perf_counter() - t0)
            summary[stage] = info
            echo(f"    FAILED: {info['error']}")
        else:
            if stage in REASONS:
                reasons = _load(REASONS[stage])(rows) or {}
                for r in rows:
                    if _truthy(r.get("default")) and not r.get("why") and reasons.get(r["label"]):
                        r["why"] = reasons[r["label"]]
            info["rows_wall_sum_s"] = sum(float(r.get("runs_wall_this_call_s", r["wall_s"]))
                                          for r in rows)
            bad = timing_check(rows, info["sweep_wall_s"])
            if bad:
                info["warnings"].append(bad)
                echo(f"    WARNING: {bad}")
            note = ""
            if result.get("ensemble"):
                e = result["ensemble"]
                note = (f"{e['figure']} over seeds {e['seeds']} per setting, t_end "
                        f"{e['t_end_s']:g} s (short: the fast preset's bed); intervals "
                        f"{e['interval']}")
                info["ensemble"] = e
            files = chart(stage, rows, folder, result.get("series"), note)
            v = verdicts(rows)
            info.update(points=len(rows), verdicts=v,
                        default_on_front=all(x["status"] in ("on", "near") for x in v),
                        files=[str(f) for f in files])
            summary[stage] = info
            echo(f"    {len(rows)} points in {info['sweep_wall_s']:.3g} s "
                 f"({info['rows_wall_sum_s']:.3g} s of it in the charted runs)")
            for x in v:
                echo(f"    {x['text']}")
            if ship:
                info["shipped"] = _ship(stage, result, info, echo)
        if stage in STABILITY:
            try:
                for r in _load(STABILITY[stage])(quick=quick):
                    stability_rows.append({"stage": stage, **r})
            except Exception as exc:  # noqa: BLE001
                stability_rows.append({"stage": stage, "method": "(stability run)",
                                       "what": "the failure-point search raised",
                                       "error": _error_text(exc)})
                echo(f"    stability FAILED: {_error_text(exc)}")
        else:
            stability_rows.append({"stage": stage, "method": "-", "what": "not measured",
                                   "behaviour": "the stage registers no failure-point function"})
    old = [r for r in _read_json(folder / "stability.json", [])
           if isinstance(r, dict) and r.get("stage") not in todo]
    atomic_write_json(folder / "stability.json", old + stability_rows)
    merged = _read_json(folder / "tradeoff.json", {})
    merged = {k: v for k, v in merged.items() if isinstance(v, dict)} if isinstance(merged, dict) else {}
    merged.update(summary)
    atomic_write_json(folder / "tradeoff.json", merged)
    return summary
