"""Where long studies stand: cases finished / total, wall time per finished case, the
projected rest (issue 19). Reads only the study folders (study.json, cases/*/result.json,
error.json), so it can watch studies that are running.

    python benchmarks/study_status.py /path/to/study [more study folders ...] [--workers 2]
    python benchmarks/study_status.py S/motions_clumps --markdown   # the finished cases as a table

`--markdown` prints, per group of cases (motion, or factor = level), K_re of the charge (mean
+- standard error of the mean over the seeds, [min..max]), K_re of the intact chips, the fines
fraction and the median DEM wall time per case (the chips run's own, also for a case taken
from the stage cache): the numbers docs/studies.md quotes. `--late T0` adds the K_re averaged
over t >= T0 of each seed's K_re(t) (a steadier figure than the one sample at t_end, whose
fluctuation is of the order of the seed scatter) and, for a sweep, each factor's one-way ANOVA
(`rpud.studies.analysis.one_way_anova`, the study's own) of both figures - a check of which
verdicts depend on the instant.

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
            # the DEM run's own wall time: a case taken from the stage cache (RPUD_CACHE) is
            # done in ~1 s but cost its first run chips_wall_s, which is what a missing case costs
            pl = r["payload"]
            walls.append(float(pl.get("chips_wall_s", pl.get("wall_s", float("nan")))))
            codes.add(r["payload"].get("code_version", "?"))
        elif (d / "error.json").exists():
            failed += 1
    kind = man["study"]
    n = len(ids) + (man["spec"]["seeds"] if kind == "taguchi" else 0)   # + confirmation
    return {"study": kind, "folder": str(folder), "cases": n, "done": done, "failed": failed,
            "wall_median_s": statistics.median(walls) if walls else None,
            "finished": (folder / "summary.json").exists(), "code": sorted(codes)}


def late_mean(payload: dict, t0: float) -> float:
    """Mean of the K_re(t) samples at t >= t0."""
    c = payload["K_re_t"]
    vals = [v for t, v in zip(c["t_s"], c["value"]) if t >= t0 - 1e-9]
    return sum(vals) / len(vals) if vals else float("nan")


def markdown(folder: Path, late: float | None = None) -> str:
    """The finished cases of a study, grouped by their tags (motion / factor=level / L27 run)."""
    import math
    man = json.loads((folder / "study.json").read_text())
    groups: dict[str, list[dict]] = {}
    by_factor: dict[str, dict[float, list[dict]]] = {}
    for c in man["cases"]:
        tags = c.get("tags", {})
        key = (tags.get("motion") or (f"{tags['factor']} = {tags['level']:g}" if "factor" in tags
                                      else f"L27 run {tags.get('run', 0) + 1}"
                                      if "run" in tags else c["label"]))
        r = folder / "cases" / c["case_id"][:16] / "result.json"
        if r.exists():
            pl = json.loads(r.read_text())["payload"]
            groups.setdefault(key, []).append(pl)
            if "factor" in tags:
                by_factor.setdefault(tags["factor"], {}).setdefault(tags["level"], []).append(pl)
        else:
            groups.setdefault(key, [])

    def ms(vals):
        vals = [v for v in vals if v is not None and math.isfinite(v)]
        if not vals:
            return "-"
        m = sum(vals) / len(vals)
        if len(vals) < 2:
            return f"{m:.3f} (1 seed)"
        se = statistics.stdev(vals) / math.sqrt(len(vals))
        return f"{m:.3f} +- {se:.3f} [{min(vals):.3f}..{max(vals):.3f}]"
    lc = f" K_re mean over t >= {late:g} s |" if late is not None else ""
    out = ["| case group | seeds done | K_re (charge) |" + lc + " K_re (intact chips) | "
           "fines fraction | median DEM wall per case |",
           "|---|---|---|" + ("---|" if lc else "") + "---|---|---|"]
    for key, ps in groups.items():
        walls = [p.get("chips_wall_s", p.get("wall_s")) for p in ps
                 if p.get("chips_wall_s", p.get("wall_s"))]
        lv = f" {ms([late_mean(p, late) for p in ps])} |" if lc else ""
        out.append(f"| {key} | {len(ps)} | {ms([p['K_re_final'] for p in ps])} |{lv} "
                   f"{ms([p.get('K_re_intact_final') for p in ps])} | "
                   f"{ms([p.get('fines_fraction') for p in ps])} | "
                   f"{statistics.median(walls) / 60:.1f} min |" if walls else
                   f"| {key} | 0 | - |" + (" - |" if lc else "") + " - | - | - |")
    if late is not None and by_factor:
        from rpud.studies.analysis import one_way_anova
        out += ["", f"| factor | ANOVA of K_re at t_end: F, p | ANOVA of the mean over t >= "
                    f"{late:g} s: F, p |", "|---|---|---|"]
        for name, levels in by_factor.items():
            if len(levels) < 2 or min(len(v) for v in levels.values()) < 2:
                continue
            a = one_way_anova([[p["K_re_final"] for p in v] for v in levels.values()])
            b = one_way_anova([[late_mean(p, late) for p in v] for v in levels.values()])
            out.append(f"| {name} | {a.F:.3g}, {a.p:.2g} | {b.F:.3g}, {b.p:.2g} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--workers", type=int, default=2, help="for the projection")
    ap.add_argument("--markdown", action="store_true", help="print the finished cases as a table")
    ap.add_argument("--late", type=float, default=None, metavar="T0",
                    help="with --markdown: also K_re averaged over t >= T0 (s) and, for a sweep, "
                         "the ANOVA of both figures")
    a = ap.parse_args(argv)
    if a.markdown:
        for f in a.folders:
            print(f"{f.name}:\n{markdown(f, a.late)}\n")
        return 0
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
              f"{', summary written' if s['finished'] else ''}; median DEM wall per case "
              f"{w / 60:.1f} min; rest ~{proj}; code {', '.join(s['code']) or '-'}"
              if w else f"{f.name}: {s['study']}, 0/{s['cases']} cases done")
    print(f"all listed: ~{total_left / a.workers / 3600:.1f} h left on {a.workers} workers "
          "(median DEM wall per case of each study, under this machine's load at the time)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
