"""``rpud report RUN_DIR|STUDY_DIR``: (re)build the design-review report of a finished run
folder, or the study report of a study folder (:mod:`rpud.report.study`)."""
from __future__ import annotations

import argparse
from pathlib import Path


def add_parsers(sub) -> None:
    p = sub.add_parser("report", help="build report.html and report.pdf for a run or study folder",
                       description="Build the design-review report (self-contained HTML and PDF) "
                       "from a finished run folder, or the study report from a study folder.")
    p.add_argument("run_dir", type=Path, help="a run folder (holds summary.json) or a study "
                   "folder (holds study.json)")
    p.add_argument("--no-pdf", dest="pdf", action="store_false", help="write only report.html")

    t = sub.add_parser("tradeoff", help="chart speed against accuracy for each stage",
                       description="Run each stage's fidelity sweep (real timed runs), draw error "
                       "against wall time on log axes with the Pareto front and the default marked.")
    t.add_argument("stages", nargs="*", help="stages to sweep (default: all that have a sweep)")
    t.add_argument("--out", type=Path, default=None,
                   help="run folder to write into (charts go to OUT/tradeoff; default: ./runs/tradeoff)")
    t.add_argument("--docs", action="store_true", help="also copy the charts to docs/img")
    t.add_argument("--quick", action="store_true", help="fewer, cheaper points (for a first look)")
    t.add_argument("--ship", action="store_true", help="rewrite the swept stages' entries of the "
                   "accuracy table (rpud/accuracy_table.json, or $RPUD_ACCURACY_TABLE) from the "
                   "measured tradeoff (stages with a ship function: chips, transducer)")


def dispatch(args: argparse.Namespace) -> int | None:
    if args.command == "tradeoff":
        return _tradeoff(args)
    if args.command != "report":
        return None
    from . import build_report
    out = build_report(args.run_dir, pdf=args.pdf)
    print(f"report: {out['html'].resolve()}")
    if out["pdf"]:
        print(f"report: {out['pdf'].resolve()} (printed by {out['pdf_backend']})")
    return 0


def _tradeoff(args: argparse.Namespace) -> int:
    import shutil

    from .. import tradeoff
    from . import sweeps  # noqa: F401  (registers the stages' sweeps)
    folder = args.out / "tradeoff" if args.out else Path("runs") / "tradeoff"
    summary = tradeoff.run(args.stages or None, folder, quick=args.quick, ship=args.ship)  # prints the verdicts
    if args.docs:
        docs = Path(__file__).resolve().parents[2] / "docs" / "img"
        docs.mkdir(parents=True, exist_ok=True)
        for stage, info in summary.items():
            for f in info.get("files", []):
                shutil.copy(f, docs / Path(f).name)
    print(f"tradeoff charts: {folder.resolve()}")
    failed = [s for s, info in summary.items() if info.get("error")]
    if failed:
        print(f"tradeoff: the sweep of {', '.join(failed)} raised (recorded in tradeoff.json; "
              "the report shows the error)")
        return 1
    return 0
