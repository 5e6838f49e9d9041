"""The transport scene's rest exit against integrating to t_end: a static tool (0 r/min, no
axial motion - the Taguchi L27's runs 1, 4, 7, 10, 19), the same packing seed run twice, with
the rest exit (transport.rest_tolerance, default 1e-3) and without (0). Prints, per seed, the
steps integrated, wall and CPU time of each, and the error of the held run against the
integrated one: K_re(t_end), the largest chip displacement between the two final states (as a
fraction of the smallest radius d_min / 2; the exit promises < rest_tolerance), the mean tool
torque and axial force. Same build, same seed: the two runs are identical up to the exit step,
so the difference is the held part's alone (docs/chips_transport.md, Rest exit).

    python benchmarks/chips_rest_exit.py --preset paper --seeds 1           # ~15 min a seed
    python benchmarks/chips_rest_exit.py --preset fast --seeds 1-3          # ~1 min a seed
    python benchmarks/chips_rest_exit.py --preset paper --set chips.gravity=3.26 --json out.json

CPU time is the figure to compare on a shared machine (the wall is inflated by other load).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")

from chips_ensemble_ab import seeds_of  # noqa: E402  (benchmarks/ is the script's folder)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="fast", choices=("fast", "paper"))
    ap.add_argument("--seeds", type=seeds_of, default=[1])
    ap.add_argument("--set", action="append", default=[], help="extra key=value (rpud --set)")
    ap.add_argument("--json", help="write the rows to this JSON file")
    a = ap.parse_args(argv)
    import numpy as np

    import chips
    from rpud.config import resolve
    from rpud.stages import available, params_classes, presets
    st = available()
    sets = ["chips.scene=transport", "chips.threads=1", "chips.tool.source=prescribed",
            "chips.tool.amplitude=0", "chips.tool.speed_rpm=0"] + a.set
    base = resolve(params_classes(st), preset=a.preset, sets=sets,
                   stage_presets=presets(st)).sections["chips"]
    tol = base.transport.rest_tolerance
    if tol <= 0:
        ap.error(f"chips.transport.rest_tolerance = {tol}: the comparison needs the exit on (> 0)")
    print(f"nproc {os.cpu_count()}, load {os.getloadavg()[0]:.1f}; preset {a.preset}, gravity "
          f"{base.gravity} m/s^2, t_end {base.transport.t_end} s, rest_tolerance {tol:g}, "
          f"rest_hold {base.transport.rest_hold} s", flush=True)
    rows = []
    for seed in a.seeds:
        out = {}
        for label, t in (("held", tol), ("integrated", 0.0)):
            p = dataclasses.replace(base, seed=seed, transport=dataclasses.replace(
                base.transport, rest_tolerance=t))
            c0, w0 = time.process_time(), time.perf_counter()
            r = chips.solve(p)
            out[label] = (r, r.summary(), time.perf_counter() - w0, time.process_time() - c0)
            s = out[label][1]
            print(f"  seed {seed} {label:10s}: steps {s['steps_integrated']} of {s['steps']}, "
                  f"rest exit at {s['rest_exit_t_s']} s, wall {out[label][2]:.1f} s, CPU "
                  f"{out[label][3]:.1f} s, K_re {s['K_re_final']:.6g}", flush=True)
        (rh, sh, wh, ch), (ri, si, wi, ci) = out["held"], out["integrated"]
        r_min = float(np.min(ri.radius_m))
        dx = float(np.max(np.abs(rh.x_m - ri.x_m)))
        row = {"seed": seed, "rest_exit_t_s": sh["rest_exit_t_s"],
               "steps": si["steps"], "steps_held_run": sh["steps_integrated"],
               "wall_s": [wh, wi], "cpu_s": [ch, ci], "cpu_ratio": ci / ch if ch > 0 else None,
               "K_re": [sh["K_re_final"], si["K_re_final"]],
               "dK_re": sh["K_re_final"] - si["K_re_final"],
               "dx_max_over_r_min": dx / r_min,
               "torque_nm": [sh["mean_torque_nm"], si["mean_torque_nm"]],
               "axial_force_n": [sh["mean_axial_force_n"], si["mean_axial_force_n"]]}
        rows.append(row)
        rel = lambda k: abs(row[k][0] - row[k][1]) / max(abs(row[k][1]), 1e-300)
        print(f"seed {seed}: CPU {ch:.1f} / {ci:.1f} s ({row['cpu_ratio']:.2f}x), dK_re "
              f"{row['dK_re']:.3g}, largest displacement difference {dx:.3g} m = "
              f"{row['dx_max_over_r_min']:.3g} r_min (bound {tol:g}), mean torque rel. diff "
              f"{rel('torque_nm'):.3g}, axial force {rel('axial_force_n'):.3g}", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"preset": a.preset, "sets": sets, "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
