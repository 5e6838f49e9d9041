"""``rpud report RUN_DIR``: (re)build the design-review report of a finished run folder."""
from __future__ import annotations

import argparse
from pathlib import Path


def add_parsers(sub) -> None:
    p = sub.add_parser("report", help="build report.html and report.pdf for a run folder",
                       description="Build the design-review report (self-contained HTML and PDF) "
                       "from a finished run folder.")
    p.add_argument("run_dir", type=Path, help="a run folder (holds summary.json)")
    p.add_argument("--no-pdf", dest="pdf", action="store_false", help="write only report.html")


def dispatch(args: argparse.Namespace) -> int | None:
    if args.command != "report":
        return None
    from . import build_report
    out = build_report(args.run_dir, pdf=args.pdf)
    print(f"report: {out['html'].resolve()}")
    if out["pdf"]:
        print(f"report: {out['pdf'].resolve()} (printed by {out['pdf_backend']})")
    return 0
