"""Seed-ensemble A/B of two checkouts: is a change to the chips engine that is not bit-identical
a change of the physics? (issue 18; docs/performance.md, the rotor lever)

A flow of chips is chaotic, so a change of the last bits gives each packing another K_re. The
question is answered the way chips/ensemble.py says: run the same seeds on both checkouts and
compare the ensemble means with their Welch interval (and the paired one beside it); a
difference is resolved only as `chips.ensemble.resolved` rules (its interval excludes 0 and it
exceeds the half-width of A's mean, A being the reference).

    python benchmarks/chips_ensemble_ab.py --a /path/to/old/checkout --b . --seeds 2-16
    python benchmarks/chips_ensemble_ab.py --a ../old --b . --preset fast \\
        --set 'chips.transport.fidelity="clumps"' --seeds 1-8 --out ab.jsonl

Each run is a subprocess with PYTHONPATH set to its checkout (one thread, the tool prescribed,
as in every study case); runs alternate A, B per seed so a changing machine load hits both. The
runs are appended to --out as JSON lines as they finish, and a rerun with the same --out skips
the (checkout, seed) pairs already there: a stopped comparison goes on where it stopped.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

FIGURES = ("K_re_final", "K_re_intact_final", "fines_fraction", "crushed")


def one(preset: str, seed: int, sets: list[str]) -> dict:
    """One transport run in this process (the checkout on sys.path); its summary figures."""
    import chips
    from chips.scenes import transport as T
    from rpud.config import resolve
    from rpud.stages import available, params_classes, presets
    st = available()
    sets = ['chips.tool.source="prescribed"', "chips.threads=1", f"chips.seed={seed}"] + sets
    p = resolve(params_classes(st), preset=preset, sets=sets,
                stage_presets=presets(st)).sections["chips"]
    t0 = time.perf_counter()
    out = T.run(p, p.transport, p.auger, p.gravity,
                chips.ToolMotion(p.tool.amplitude, p.tool.frequency, p.tool.speed_rpm))
    s = out["summary"]
    keep = {k: v for k, v in s.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    return {"seed": seed, "wall_s": time.perf_counter() - t0, **keep}


def seeds_of(text: str) -> list[int]:
    out = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    if not out or min(out) < 0:
        raise SystemExit(f"--seeds {text!r}: allowed: non-negative integers and ranges, e.g. 1-8")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", help="checkout A (the reference: the old build)")
    ap.add_argument("--b", help="checkout B (the change)")
    ap.add_argument("--preset", default="fast", choices=("fast", "paper"))
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--seeds", default="1-8")
    ap.add_argument("--out", default="ensemble_ab.jsonl")
    ap.add_argument("--one", type=int, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.one is not None:   # the child: one run, one JSON line
        print(json.dumps(one(a.preset, a.one, a.sets)), flush=True)
        return 0
    trees = {"A": a.a, "B": a.b}
    for tag, path in trees.items():
        if not path or not os.path.isfile(os.path.join(path, "chips", "__init__.py")):
            raise SystemExit(f"--{tag.lower()} {path!r}: not a checkout (no chips/__init__.py)")
    seeds = seeds_of(a.seeds)
    done = set()
    if os.path.exists(a.out):
        with open(a.out) as fh:
            done = {(r["tag"], r["seed"]) for r in map(json.loads, fh)}
    for seed in seeds:
        for tag, path in trees.items():
            if (tag, seed) in done:
                continue
            env = {**os.environ, "PYTHONPATH": os.path.abspath(path),
                   "NUMBA_THREADING_LAYER": "omp"}
            cmd = [sys.executable, os.path.abspath(__file__), "--one", str(seed),
                   "--preset", a.preset] + [f"--set={s}" for s in a.sets]
            res = subprocess.run(cmd, env=env, capture_output=True, text=True)
            line = [x for x in res.stdout.splitlines() if x.startswith("{")]
            if res.returncode or not line:
                raise SystemExit(f"{tag} seed {seed} failed (rc {res.returncode}):\n"
                                 f"{res.stderr[-2000:]}")
            rec = {"tag": tag, "tree": os.path.abspath(path), **json.loads(line[-1])}
            with open(a.out, "a") as fh:
                fh.write(json.dumps(rec) + "\n")
            print(f"{tag} seed {seed}: K_re {rec.get('K_re_final')}, "
                  f"{rec.get('particle_steps_per_s', 0):.3g} particle-steps/s", flush=True)
    report(a.out, seeds)
    return 0


def summary_equal(a: dict, b: dict) -> bool:
    """Every figure of two runs' summaries equal, timings (wall, rates) left out."""
    skip = ("tag", "tree")
    keys = [k for k in set(a) | set(b) if k not in skip and "wall" not in k
            and "per_s" not in k]
    return all(a.get(k) == b.get(k) for k in keys)


def report(path: str, seeds: list[int]):
    import numpy as np
    from chips import ensemble as E
    with open(path) as fh:
        rows = [json.loads(x) for x in fh]
    by = {t: {r["seed"]: r for r in rows if r["tag"] == t} for t in ("A", "B")}
    s = [k for k in seeds if k in by["A"] and k in by["B"]]
    print(f"\n{len(s)} seeds on both: {s}")
    same = [k for k in s if summary_equal(by["A"][k], by["B"][k])]
    print(f"bit-identical summaries (every figure but timings): {len(same)} of {len(s)}"
          + (f" (seeds {same})" if same and len(same) < len(s) else ""))
    if len(s) < 2:
        for k in s:
            print(f"seed {k}: " + ", ".join(f"{f} A {by['A'][k].get(f)} B {by['B'][k].get(f)}"
                                             for f in FIGURES))
        return
    print(f"{'figure':20s} {'A mean +- 95 %':>22s} {'B mean +- 95 %':>22s} "
          f"{'B - A (Welch)':>20s} {'paired':>9s}  resolved")
    for key in FIGURES + ("particle_steps_per_s",):
        if not all(key in by[t][k] for t in by for k in s):
            continue
        xa = np.array([by["A"][k][key] for k in s], float)
        xb = np.array([by["B"][k][key] for k in s], float)
        ma, mb, d = E.mean_ci(xa), E.mean_ci(xb), E.diff_ci(xb, xa)
        res = "yes" if E.resolved(d["diff"], d["hw"], ma["hw"]) else "no"
        print(f"{key:20s} {ma['mean']:11.4g} +- {ma['hw']:8.2g} {mb['mean']:11.4g} +- "
              f"{mb['hw']:8.2g} {d['diff']:+11.3g} +- {d['hw']:6.2g} {d['paired_hw']:9.2g}  {res}")
    steps = [k for k in s if by["A"][k].get("n_steps") != by["B"][k].get("n_steps")]
    if steps:
        print(f"step counts differ for seeds {steps}")


if __name__ == "__main__":
    sys.exit(main())
