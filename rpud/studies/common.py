"""What the three studies share: the study folder, the manifest, curves, CSV and figures.

Study folder::

    STUDY/study.json     which study, its arguments and the case list (written first)
    STUDY/cases/...      one folder per case (rpud.studies.cases)
    STUDY/*.csv, *.png   the tables and figures of the study
    STUDY/summary.json   written LAST and atomically: a folder without it is not finished
    STUDY/report.html    the study report (and report.pdf), built from the files above after
                         summary.json (rpud.report.study; ``rpud report STUDY`` rebuilds it)

Rerunning a study into the same folder reuses every finished case and rewrites the tables;
``--force`` reruns every case. A folder that holds a *different* finished study is refused
without ``--force`` (nothing finished is overwritten silently, DESIGN.md s10).
"""
from __future__ import annotations

import csv
import datetime as _dt
import io
import json
import sys
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..io import atomic_write_json, atomic_write_text
from . import analysis as A
from ..pipeline import versions
from .cases import Case, RunReport


class StudyError(ValueError):
    """A study that cannot start (message says why and what to do)."""


def prepare_study_dir(folder: Path, kind: str, spec: dict, force: bool) -> None:
    folder = Path(folder)
    summary = folder / "summary.json"
    if summary.exists() and not force:
        try:
            old = json.loads(summary.read_text())
        except ValueError:
            old = {}
        if old.get("study") != kind or old.get("spec") != json.loads(json.dumps(spec, default=str)):
            raise StudyError(f"{folder} holds a finished {old.get('study', 'other')} study with other "
                             "settings; use --force to overwrite it or --out to pick another folder")
    folder.mkdir(parents=True, exist_ok=True)
    summary.unlink(missing_ok=True)


def write_manifest(folder: Path, kind: str, spec: dict, cases: list[Case], ids: list[str]) -> None:
    atomic_write_json(Path(folder) / "study.json", {
        "study": kind, "spec": spec,
        "cases": [{"case_id": i, "label": c.label, "seed": c.seed, "overrides": dict(c.overrides),
                   "tags": c.tags} for c, i in zip(cases, ids)]})


def write_csv(path: Path, header: list[str], rows: Iterable[Iterable[Any]]) -> Path:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([f"{x:.6g}" if isinstance(x, float) else x for x in r])
    return atomic_write_text(path, buf.getvalue())


def table_markdown(header: list[str], rows: Iterable[Iterable[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(f"{x:.4g}" if isinstance(x, float) else str(x) for x in r) + " |")
    return "\n".join(lines)


def mean_curve(payloads: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and seed sd (`analysis.seed_sd`) of K_re(t) over replicates, on the time grid of the
    first (others interpolated)."""
    curves = [(np.asarray(p["K_re_t"]["t_s"], float), np.asarray(p["K_re_t"]["value"], float))
              for p in payloads if p.get("K_re_t") and len(p["K_re_t"].get("t_s", [])) > 1]
    if not curves:
        return np.array([]), np.array([]), np.array([])
    t = curves[0][0]
    vals = np.array([np.interp(t, tc, vc) for tc, vc in curves])
    return t, vals.mean(axis=0), A.seed_sd(vals, axis=0)


def finals(report: RunReport, idx: Iterable[int]) -> list[float]:
    out = []
    for i in idx:
        o = report.outcomes[report.ids[i]]
        if o.ok:
            out.append(float(o.payload["K_re_final"]))
    return out


def payloads(report: RunReport, idx: Iterable[int]) -> list[dict]:
    return [report.outcomes[report.ids[i]].payload for i in idx if report.outcomes[report.ids[i]].ok]


def failures(report: RunReport, cases: list[Case]) -> list[dict]:
    out, seen = [], set()
    for c, cid in zip(cases, report.ids):
        o = report.outcomes[cid]
        if not o.ok and cid not in seen:
            seen.add(cid)
            out.append({"case_id": cid, "label": c.label, "type": o.error.get("type"),
                        "error": o.error.get("error")})
    return out


def figure():
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    return plt


def save(fig, path: Path) -> Path:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=120, bbox_inches="tight")
    import matplotlib.pyplot as plt
    plt.close(fig)
    tmp.replace(path)
    return path


def finish(folder: Path, kind: str, spec: dict, report: RunReport, cases: list[Case], body: dict) -> dict:
    summary = {"study": kind, "spec": spec, "cases_total": len(cases), "cases_unique": len(report.outcomes),
               "cases_ran": report.ran, "cases_cached": report.cached, "cases_failed": report.failed,
               "corrupt_results_rerun": len(report.corrupt), "wall_s": report.wall_s,
               "failures": failures(report, cases),
               "case_wall_s": [o.payload.get("wall_s") for o in report.outcomes.values()
                               if o.ok and o.payload.get("wall_s") is not None],
               "finished_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
               "command": [Path(sys.argv[0]).name, *sys.argv[1:]] if sys.argv and sys.argv[0] else [],
               "versions": versions(),
               **body}
    atomic_write_json(Path(folder) / "summary.json", summary)
    write_report(folder, summary)
    return summary


def write_report(folder: Path, summary: dict, echo=print) -> None:
    """``report.html`` + ``report.pdf`` of the finished study (:mod:`rpud.report.study`). A report
    that cannot be built does not undo the study: the error goes into ``summary["report"]`` and
    is printed; ``rpud report STUDY_DIR`` retries."""
    from ..report.study import build_study_report
    try:
        rep = build_study_report(folder)
        summary["report"] = {"html": str(rep["html"]), "pdf": str(rep["pdf"]),
                             "pdf_backend": rep["pdf_backend"]}
    except Exception as exc:  # noqa: BLE001 - the study's results stand without the report
        summary["report"] = {"error": f"{type(exc).__name__}: {exc}"}
        echo(f"study report failed ({type(exc).__name__}: {exc}); retry with: rpud report {folder}")
