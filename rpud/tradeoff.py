"""``rpud tradeoff [STAGE]``: speed against accuracy for every stage (DESIGN.md s8).

Each stage's fidelity sweep is a function of the stage package that *times real runs* and
returns rows ``{"label", "wall_s", "error", "metric", "default"}`` (error relative to a
converged or analytic reference the stage names). This module only runs them, finds the
Pareto front (no other point is both faster and more accurate), and draws error against wall
time on log axes with the default fidelity marked. Output: ``<stage>_tradeoff.png/.svg/.csv``
and ``stability.json`` (each method's measured failure point).
"""
from __future__ import annotations

import csv
import importlib
import io
import json
import math
from pathlib import Path
from typing import Callable

from .io import atomic_write_bytes, atomic_write_json, atomic_write_text

# stage -> (module, function) returning tradeoff rows; and the stability rows.
SWEEPS: dict[str, tuple[str, str]] = {}
STABILITY: dict[str, tuple[str, str]] = {}


def register(stage: str, module: str, func: str, stability: str | None = None) -> None:
    SWEEPS[stage] = (module, func)
    if stability:
        STABILITY[stage] = (module, stability)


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


def pareto(rows: list[dict]) -> list[bool]:
    """``True`` for rows that no other row beats in both wall time and error."""
    flags = []
    for r in rows:
        dominated = any((o["wall_s"] <= r["wall_s"] and o["error"] <= r["error"]) and
                        (o["wall_s"] < r["wall_s"] or o["error"] < r["error"]) for o in rows)
        flags.append(not dominated)
    return flags


def chart(stage: str, rows: list[dict], folder: Path) -> list[Path]:
    """Draw and save the chart and the CSV of one stage; returns the files."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    front = pareto(rows)
    floor = min((r["error"] for r in rows if r["error"] > 0), default=1e-16) / 10
    fig, ax = plt.subplots(figsize=(7.5, 5))
    metrics = sorted({r.get("metric", "error") for r in rows})
    markers = "osD^v<>p*h"
    for mi, metric in enumerate(metrics):
        sel = [(r, f) for r, f in zip(rows, front) if r.get("metric", "error") == metric]
        ax.scatter([r["wall_s"] for r, _ in sel], [max(r["error"], floor) for r, _ in sel],
                   marker=markers[mi % len(markers)], label=metric, zorder=3)
        for r, _ in sel:
            ax.annotate(r["label"], (r["wall_s"], max(r["error"], floor)), fontsize=7,
                        xytext=(4, 3), textcoords="offset points")
    pf = sorted([r for r, f in zip(rows, front) if f], key=lambda r: r["wall_s"])
    if pf:
        ax.step([r["wall_s"] for r in pf], [max(r["error"], floor) for r in pf], where="post",
                color="0.5", lw=1, ls="--", label="Pareto front", zorder=2)
    for r in rows:
        if r.get("default"):
            ax.scatter([r["wall_s"]], [max(r["error"], floor)], s=180, facecolors="none",
                       edgecolors="red", lw=2, zorder=4, label="default")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per run [s] (measured)")
    ax.set_ylabel("relative error vs reference")
    ax.set_title(f"{stage}: speed against accuracy")
    ax.grid(True, which="both", alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=8)
    fig.tight_layout()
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


def default_on_front(rows: list[dict], slack: float = 2.0) -> tuple[bool, str]:
    """Is the default on (or within ``slack`` x in time of) the Pareto front? With the reason."""
    front = [r for r, f in zip(rows, pareto(rows)) if f]
    defaults = [r for r in rows if r.get("default")]
    if not defaults:
        return False, "no default fidelity among the points"
    d = defaults[0]
    if any(r is d for r in front):
        return True, f"default {d['label']!r} is on the Pareto front"
    better = [r for r in front if r["error"] <= d["error"]]
    if better and min(r["wall_s"] for r in better) * slack >= d["wall_s"]:
        return True, f"default {d['label']!r} is within {slack:g}x of the front's time at its accuracy"
    return False, (f"default {d['label']!r} is off the front: "
                   + ", ".join(f"{r['label']} ({r['wall_s']:.3g} s, {r['error']:.2g})" for r in better[:3])
                   + " is faster at equal or better accuracy")


def run(stages: list[str] | None, folder: Path, *, quick: bool = False, echo=print) -> dict:
    todo = stages or available_sweeps()
    summary: dict = {}
    stability_rows: list[dict] = []
    for stage in todo:
        if stage not in SWEEPS:
            raise ValueError(f"no tradeoff sweep for stage {stage!r}; available: {', '.join(available_sweeps())}")
        echo(f"[tradeoff] {stage} ...")
        rows = [dict(r) for r in _load(SWEEPS[stage])(quick=quick)]
        for r in rows:
            if not (math.isfinite(r["wall_s"]) and r["wall_s"] > 0):
                raise ValueError(f"{stage}: row {r['label']!r} has no measured wall time")
        files = chart(stage, rows, folder)
        ok, why = default_on_front(rows)
        summary[stage] = {"points": len(rows), "default_on_front": ok, "why": why,
                          "files": [str(f) for f in files]}
        echo(f"    {len(rows)} points; {why}")
        if stage in STABILITY:
            for r in _load(STABILITY[stage])(quick=quick):
                stability_rows.append({"stage": stage, **r})
    if stability_rows:
        atomic_write_json(folder / "stability.json", stability_rows)
    atomic_write_text(folder / "tradeoff.json", json.dumps(summary, indent=2))
    return summary
