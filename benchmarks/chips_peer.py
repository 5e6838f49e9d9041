"""rpud against LIGGGHTS 3.8 on the transport scene, from the same packings (issue 15).

For every motion (rotation only, vibration only, rotation + vibration) and packing seed: the
config (preset, --set) is resolved as `rpud run` resolves it, with chips.tool.source =
'prescribed'; `chips.peer.scene_from_params` packs the charge with rpud's code and the deck is
exported (`rpud export liggghts`) and run under LIGGGHTS on one rank; rpud runs the same scene
(chips.scenes.transport.run) from the same charge (the packing is deterministic for a seed; the
initial positions are compared). K_re and the mean chip height at 0.5/1/2/3 s (those <= t_end)
per engine as mean and seed spread (min..max), a CSV of every series and a chart of both
engines with their spread. The rates: particle-steps/s of rpud (1 thread) and LIGGGHTS (1 rank),
and once with 2 threads / 2 ranks on a short rotation + vibration run.

    python benchmarks/chips_peer.py                       # fast preset, t_end 1 s, seeds 1 2
    python benchmarks/chips_peer.py --t-end 3 --seeds 1 2 3 --out /tmp/peer_runs/bench3
    python benchmarks/chips_peer.py --set chips.chip_steel.friction=0.3 ...   # variants

Long: 5-18 min of LIGGGHTS per simulated second of the fast scene on one core of a shared 2-core
machine (its moving-mesh update dominates; docs/chips_peer.md); --jobs runs that many LIGGGHTS
decks at once. Measured in docs/chips_peer.md: --t-end 0.2 --jobs 2 --no-scaling.

Resume: every finished run (engine, motion, seed) is kept as OUT/results/<case>_<engine>.json,
written atomically, with the settings it ran with; the same command run again (after a stop)
reads the finished ones and runs only the others. A file whose settings differ from the new
command's is ignored and rerun.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

MOTIONS = {"rotation": ["chips.tool.amplitude=0"],
           "vibration": ["chips.tool.speed_rpm=0"],
           "rotation+vibration": []}
TIMES = (0.5, 1.0, 2.0, 3.0)


def params_for(preset, sets):
    from rpud.config import resolve
    from rpud.stages import available, params_classes, presets
    st = available()
    return resolve(params_classes(st), preset=preset, sets=sets,
                   stage_presets=presets(st)).sections["chips"]


def case_sets(motion, seed, t_end, extra, threads=1):
    # LIGGGHTS-PUBLIC has no crushing: both engines run with rpud's crushing rule off
    return (["chips.tool.source=prescribed", 'chips.crushing.rule="off"',
             f"chips.transport.t_end={t_end}",
             f"chips.seed={seed}", f"chips.threads={threads}"] + MOTIONS[motion] + list(extra))


def export_case(folder, params):
    from chips.peer import export_liggghts, scene_from_params
    scene = scene_from_params(params)
    export_liggghts(scene, folder)
    return scene


def run_liggghts(folder, ranks=1, variables=None):
    from chips.peer import read_back
    from chips.peer import run as R
    info = R.run_liggghts(folder, ranks, variables)
    s = read_back(folder, variables)
    return {"t": s["t"], "k_re": s["k_re"], "mean_z": s["mean_z"],
            "rate": info["particle_steps_per_s"], "wall": info["wall_s"]}


def run_rpud(params, scene=None):
    import chips
    from chips.scenes import transport as T
    tool = params.tool
    out = T.run(params, params.transport, params.auger, params.gravity,
                chips.ToolMotion(tool.amplitude, tool.frequency, tool.speed_rpm))
    same = None
    if scene is not None:
        same = float(np.abs(np.asarray(out["x0"]) - scene.x).max())
    return {"t": out["t"], "k_re": out["K_re"], "mean_z": out["mean_z"],
            "rate": out["summary"]["particle_steps_per_s"],
            "wall": out["summary"]["run_wall_s"], "x0_diff": same}


def cached(out, case, engine, key, fn):
    """The result of fn() kept as OUT/results/<case>_<engine>.json (atomic write), reused when
    its recorded key (the case's settings) equals this one's."""
    path = out / "results" / f"{case}_{engine}.json"
    if path.exists():
        try:
            d = json.loads(path.read_text())
            if d.get("key") == key:
                print(f"{engine} {case}: finished run read from {path}", flush=True)
                return d["result"]
        except (ValueError, KeyError):
            pass
    r = fn()
    r = {k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else v) for k, v in r.items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps({"key": key, "result": r}))
    os.replace(tmp, path)
    return r


def at(series, t):
    """The sample at the time nearest t."""
    k = int(np.argmin(np.abs(np.asarray(series["t"]) - t)))
    return float(series["k_re"][k]), float(series["mean_z"][k])


def table(results, times):
    """Rows (motion, engine, t, K_re mean, min, max, mean height mean, min, max)."""
    rows = []
    for motion in results:
        for eng in ("rpud", "liggghts"):
            runs = [r[eng] for r in results[motion].values()]
            for t in times:
                v = np.array([at(r, t) for r in runs])
                rows.append((motion, eng, t, v[:, 0].mean(), v[:, 0].min(), v[:, 0].max(),
                             v[:, 1].mean(), v[:, 1].min(), v[:, 1].max()))
    return rows


def chart(results, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    motions = list(results)
    fig, ax = plt.subplots(2, len(motions), figsize=(4.2 * len(motions), 6.0), sharex=True,
                           squeeze=False)
    for j, motion in enumerate(motions):
        for eng, c, lab in (("rpud", "C0", "rpud"), ("liggghts", "C1", "LIGGGHTS 3.8")):
            runs = [r[eng] for r in results[motion].values()]
            n = min(len(r["t"]) for r in runs)
            t = np.asarray(runs[0]["t"])[:n]
            for row, key, scale in ((0, "k_re", 1.0), (1, "mean_z", 1e3)):
                y = np.array([np.asarray(r[key])[:n] for r in runs]) * scale
                ax[row, j].fill_between(t, y.min(0), y.max(0), color=c, alpha=0.25, lw=0)
                ax[row, j].plot(t, y.mean(0), c + "-", lw=1.2,
                                label=f"{lab} (mean, {len(runs)} seeds: band = min..max)")
        ax[0, j].set_title(motion, fontsize=10)
        ax[0, j].set_ylim(-0.02, 1.02)
        ax[1, j].set_xlabel("t (s)")
        for a in ax[:, j]:
            a.grid(alpha=0.3)
    ax[0, 0].set_ylabel("K_re (mass fraction above z_d)")
    ax[1, 0].set_ylabel("mean chip height (mm)")
    ax[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="fast", choices=("fast", "paper", "none"))
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--motions", nargs="+", default=list(MOTIONS), choices=list(MOTIONS))
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", type=Path, default=Path("/tmp/peer_runs/bench"))
    ap.add_argument("--jobs", type=int, default=1, help="LIGGGHTS decks run at once")
    ap.add_argument("--no-scaling", dest="scaling", action="store_false",
                    help="skip the 2 threads / 2 ranks rate measurement")
    ap.add_argument("--scaling-t", type=float, default=0.05,
                    help="simulated time of the 1/2 thread and 1/2 rank rate runs (s)")
    a = ap.parse_args(argv)
    preset = None if a.preset == "none" else a.preset
    a.out.mkdir(parents=True, exist_ok=True)
    print(f"nproc {os.cpu_count()}, load {os.getloadavg()[0]:.1f}; preset {a.preset}, "
          f"t_end {a.t_end} s, seeds {a.seeds}, sets {a.sets}", flush=True)
    cases = [(m, s) for m in a.motions for s in a.seeds]
    scenes, folders, params, keys = {}, {}, {}, {}
    for m, s in cases:
        sets = case_sets(m, s, a.t_end, a.sets)
        p = params_for(preset, sets)
        f = a.out / f"{m.replace('+', '_')}_seed{s}"
        scenes[m, s], folders[m, s], params[m, s] = export_case(f, p), f, p
        keys[m, s] = {"preset": a.preset, "sets": sets}
        print(f"exported {f}: {scenes[m, s].n} chips, dt {scenes[m, s].dt:.4g} s", flush=True)
    results = {m: {} for m in a.motions}
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futs = {c: pool.submit(cached, a.out, folders[c].name, "liggghts", keys[c],
                               lambda c=c: run_liggghts(folders[c])) for c in cases}
        for c in cases:       # rpud runs here while LIGGGHTS runs in the pool
            r = cached(a.out, folders[c].name, "rpud", keys[c],
                       lambda c=c: run_rpud(params[c], scenes[c]))
            results[c[0]][c[1]] = {"rpud": r}
            print(f"rpud {c}: K_re end {r['k_re'][-1]:.4f}, {r['rate']:.3g} p-steps/s, "
                  f"initial state differs by {r['x0_diff']:.3g} m", flush=True)
        for c in cases:
            r = futs[c].result()
            results[c[0]][c[1]]["liggghts"] = r
            print(f"liggghts {c}: K_re end {r['k_re'][-1]:.4f}, {r['rate']:.3g} p-steps/s",
                  flush=True)
    print(f"all runs: {time.perf_counter() - t0:.0f} s wall", flush=True)
    times = [t for t in TIMES if t <= a.t_end + 1e-9] or [a.t_end]
    rows = table(results, times)
    print("\nmotion              engine     t (s)  K_re mean [min..max]      "
          "mean height (mm) [min..max]")
    for m, e, t, k, kl, kh, z, zl, zh in rows:
        print(f"{m:19s} {e:9s} {t:5.2f}  {k:.3f} [{kl:.3f}..{kh:.3f}]        "
              f"{z * 1e3:.3f} [{zl * 1e3:.3f}..{zh * 1e3:.3f}]")
    with open(a.out / "chips_peer_table.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["motion", "engine", "t_s", "K_re_mean", "K_re_min", "K_re_max",
                    "mean_height_m", "mean_height_min_m", "mean_height_max_m"])
        w.writerows(rows)
    with open(a.out / "chips_peer_series.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["motion", "seed", "engine", "t_s", "K_re", "mean_height_m"])
        for m in results:
            for s, r in results[m].items():
                for e in ("rpud", "liggghts"):
                    for t, k, z in zip(r[e]["t"], r[e]["k_re"], r[e]["mean_z"]):
                        w.writerow([m, s, e, f"{t:.6g}", f"{k:.6g}", f"{z:.6g}"])
    n = scenes[cases[0]].n
    title = (f"transport, preset {a.preset}, {n} chips, t_end {a.t_end} s, seeds {a.seeds}"
             + (f", {' '.join(a.sets)}" if a.sets else ""))
    chart(results, a.out / "chips_peer.png", title)
    rates = {e: [r[e]["rate"] for m in results for r in results[m].values()]
             for e in ("rpud", "liggghts")}
    print(f"\nrates over the runs above (particle-steps/s): rpud 1 thread "
          f"{np.median(rates['rpud']):.3g} (median), LIGGGHTS 1 rank "
          f"{np.median(rates['liggghts']):.3g}")
    scaling = {}
    if a.scaling:
        m, s = "rotation+vibration", a.seeds[0]
        for th in (1, 2):
            p = params_for(preset, case_sets(m, s, a.scaling_t, a.sets, threads=th))
            scaling[f"rpud_{th}_threads"] = run_rpud(p)["rate"]
        f = a.out / "scaling"
        export_case(f, params_for(preset, case_sets(m, s, a.scaling_t, a.sets)))
        for nr in (1, 2):
            scaling[f"liggghts_{nr}_ranks"] = run_liggghts(f, nr)["rate"]
        print("rates, rotation+vibration, "
              f"{a.scaling_t} s (particle-steps/s): " +
              ", ".join(f"{k} {v:.3g}" for k, v in scaling.items()))
    (a.out / "chips_peer_rates.json").write_text(json.dumps(
        {"median_1": {k: float(np.median(v)) for k, v in rates.items()}, "scaling": scaling},
        indent=1))
    print(f"wrote {a.out / 'chips_peer_table.csv'}, {a.out / 'chips_peer_series.csv'}, "
          f"{a.out / 'chips_peer.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
