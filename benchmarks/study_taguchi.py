"""Benchmark: wall time of the fast-preset Taguchi study (27 runs x 3 seeds) with 1 and 2 workers.

    python benchmarks/study_taguchi.py                    # the 81 DEM cases, 1 and 2 workers
    python benchmarks/study_taguchi.py --cases 6          # only the first 6 cases (a quick estimate)
    python benchmarks/study_taguchi.py --paper-cases 1    # plus one paper-preset case (estimate)
    python benchmarks/study_taguchi.py --synthetic 0.5    # executor overhead only: 0.5 s no-DEM cases
    python benchmarks/study_taguchi.py --executor dask    # the same on a dask LocalCluster

Needs the chips transport scene (issue 7); when it is not there it says so and stops (exit 0).
Each worker count runs in a fresh study folder with a fresh pipeline cache (``RPUD_CACHE``), so
no case is reused. Prints the wall time per case (mean, min, max), the study wall time, the
speed-up T1/T2 and the parallel efficiency, the projected time of the full 84-case study
(81 + 3 confirmation), and writes everything to ``<out>/study_taguchi_benchmark.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rpud.studies import PipelineRunner, SyntheticRunner, factors as F, taguchi  # noqa: E402
from rpud.pipeline import cpu_model  # noqa: E402
from rpud.studies.cases import Case, run_cases  # noqa: E402

FULL = 27 * 3 + 3      # the array with 3 seeds, plus the 3-seed confirmation run


def transport_available(preset: str) -> str | None:
    """None if the chips transport scene resolves with the study keys, else the reason."""
    try:
        PipelineRunner(preset=preset).config(Case.make("probe", F.factor_overrides({}), 1))
    except Exception as exc:  # noqa: BLE001 - any reason is reported as is
        return f"{type(exc).__name__}: {exc}"
    return None


def time_cases(runner, cases, workers: int, root: Path, label: str, executor: str = "local") -> dict:
    folder = root / f"{label}-w{workers}"
    os.environ["RPUD_CACHE"] = str(root / f"cache-{label}-w{workers}")
    t0 = time.perf_counter()
    rep = run_cases(cases, runner, folder, workers=workers, executor=executor, progress=None,
                    label=f"{label} w={workers}")
    wall = time.perf_counter() - t0
    per = [o.payload["wall_s"] for o in rep.outcomes.values() if o.ok]
    out = {"workers": workers, "executor": executor, "cases": len(cases), "failed": rep.failed, "wall_s": wall,
           "case_wall_s": per,
           "case_wall_mean_s": statistics.mean(per) if per else None,
           "case_wall_min_s": min(per) if per else None, "case_wall_max_s": max(per) if per else None}
    print(f"  {label}: {workers} worker(s): {len(cases)} cases in {wall:.1f} s"
          + (f"; per case mean {out['case_wall_mean_s']:.2f} s (min {out['case_wall_min_s']:.2f}, "
             f"max {out['case_wall_max_s']:.2f})" if per else "") + (f"; {rep.failed} FAILED" if rep.failed else ""))
    for o in rep.outcomes.values():
        if not o.ok:
            print(f"    failed: {o.error.get('type')}: {o.error.get('error')}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=81, help="first N cases of the 81 (default all)")
    ap.add_argument("--workers", default="1,2", help="worker counts to time (default 1,2)")
    ap.add_argument("--paper-cases", type=int, default=0, help="also time N paper-preset cases (1 worker)")
    ap.add_argument("--synthetic", type=float, metavar="SECONDS",
                    help="no DEM: synthetic cases that sleep this long (executor overhead)")
    ap.add_argument("--executor", choices=("local", "dask"), default="local")
    ap.add_argument("--out", type=Path, help="folder for the study folders and the JSON (default: a temp dir)")
    args = ap.parse_args(argv)
    root = args.out or Path(tempfile.mkdtemp(prefix="rpud-bench-taguchi-"))
    root.mkdir(parents=True, exist_ok=True)
    print(f"machine: nproc={os.cpu_count()}, cpu: {cpu_model()}")
    cases = taguchi.make_cases(taguchi.levels_table(), 3)[:args.cases]
    result: dict = {"nproc": os.cpu_count(), "cpu": cpu_model(), "cases": len(cases)}
    if args.synthetic is not None:
        runner, label = SyntheticRunner(sleep_s=args.synthetic), f"synthetic-{args.synthetic:g}s"
        result["mode"] = f"synthetic cases sleeping {args.synthetic} s (no DEM)"
    else:
        why = transport_available("fast")
        if why:
            print("the chips transport scene is not available yet - nothing to time.\n"
                  f"  reason: {why}\n  (rerun when issue 7 has landed; "
                  "`--synthetic 0.5` times the executors alone)")
            return 0
        runner, label = PipelineRunner(preset="fast"), "fast"
        result["mode"] = "fast preset, chips transport scene"
    runs = [time_cases(runner, cases, int(w), root, label, args.executor) for w in args.workers.split(",")]
    result["runs"] = runs
    if len(runs) >= 2 and runs[0]["workers"] == 1:
        t1 = runs[0]["wall_s"]
        for r in runs[1:]:
            r["speedup"] = t1 / r["wall_s"]
            r["efficiency"] = r["speedup"] / r["workers"]
            print(f"  speed-up 1 -> {r['workers']} workers: {r['speedup']:.2f} "
                  f"(efficiency {100 * r['efficiency']:.0f} %)")
    for r in runs:
        r["projected_full_study_s"] = r["wall_s"] / len(cases) * FULL
        print(f"  projected full Taguchi study ({FULL} cases) on {r['workers']} worker(s): "
              f"{r['projected_full_study_s'] / 60:.1f} min")
    if args.paper_cases and args.synthetic is None:
        prun = time_cases(PipelineRunner(preset="paper"), cases[:args.paper_cases], 1, root, "paper")
        result["paper"] = prun
        if prun["case_wall_mean_s"]:
            w = max(r["workers"] for r in runs)
            eff = runs[-1].get("efficiency", 1.0)
            est = prun["case_wall_mean_s"] * FULL / (w * eff)
            result["paper_projected_full_study_s"] = est
            print(f"  paper preset: {prun['case_wall_mean_s']:.1f} s per case -> full study ~ "
                  f"{est / 3600:.1f} h on {w} worker(s) at the measured efficiency")
    out = root / "study_taguchi_benchmark.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"results: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
