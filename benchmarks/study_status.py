"""Where long studies stand: cases finished / total, wall time per finished case, the
projected rest (issue 19). Reads only the study folders (study.json, cases/*/result.json,
error.json), so it can watch studies that are running.

    python benchmarks/study_status.py /path/to/study [more study folders ...] [--workers 2]

A study folder is resumed by rerunning the command that made it (its summary.json, once
written, holds that command; finished cases are cached, `docs/studies.md`).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path


def status(folder: Path) -> dict:
    man = json.loads((folder / "study.json").read_text())
    ids = list(dict.fromkeys(c["case_id"] for c in man["cases"]))
    done, failed, walls, codes = 0, 0, [], set()
    for cid in ids:
        d = folder / "cases" / cid[:16]
        if (d / "result.json").exists():
            try:
                r = json.loads((d / "result.json").read_text())
            except ValueError:
                continue
            done += 1
            walls.append(float(r["payload"].get("wall_s", float("nan"))))
            codes.add(r["payload"].get("code_version", "?"))
        elif (d / "error.json").exists():
            failed += 1
    kind = man["study"]
    n = len(ids) + (man["spec"]["seeds"] if kind == "taguchi" else 0)   # + confirmation
    return {"study": kind, "folder": str(folder), "cases": n, "done": done, "failed": failed,
            "wall_median_s": statistics.median(walls) if walls else None,
            "finished": (folder / "summary.json").exists(), "code": sorted(codes)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--workers", type=int, default=2, help="for the projection")
    a = ap.parse_args(argv)
    total_left = 0.0
    for f in a.folders:
        if not (f / "study.json").exists():
            print(f"{f}: no study.json (not started)")
            continue
        s = status(f)
        left = s["cases"] - s["done"]
        w = s["wall_median_s"]
        proj = f"{left * w / a.workers / 3600:.1f} h on {a.workers} workers" if w else "-"
        total_left += left * w if w else 0.0
        print(f"{f.name}: {s['study']}, {s['done']}/{s['cases']} cases done, {s['failed']} failed"
              f"{', summary written' if s['finished'] else ''}; median case wall "
              f"{w / 60:.1f} min; rest ~{proj}; code {', '.join(s['code']) or '-'}"
              if w else f"{f.name}: {s['study']}, 0/{s['cases']} cases done")
    print(f"all listed: ~{total_left / a.workers / 3600:.1f} h left on {a.workers} workers "
          "(median case wall of each study, under this machine's load at the time)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
