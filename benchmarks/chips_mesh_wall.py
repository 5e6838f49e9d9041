"""Speed of the mesh auger against the analytic one (chips.transport.auger_surface, issue 15):
the `fast` transport scene (spheres 0.4-0.8 mm, reference motion 0.3 mm at 50 Hz, 120 r/min,
lunar gravity) from ONE packing, run on the analytic surface and on the peer export's mesh
(mesh_fraction 0.05 and, with --fine, 0.02 of d_min/2), printing particle-steps/s, the mesh
size and build time, K_re and the mean load torque; --cells also times the triangle grid's
cell size (chips.mesh_wall.CELL_PER_REACH).

    python benchmarks/chips_mesh_wall.py                   # 0.2 s simulated per run
    python benchmarks/chips_mesh_wall.py --t-end 0.5 --fine --cells
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import time

import chips
from chips import mesh_wall as MW
from chips.params import PRESETS
from chips.scenes import transport as T

MOTION = chips.ToolMotion(0.3e-3, 50.0, 120.0)


def fast_section(t_end: float) -> T.Transport:
    kw = {k.split(".", 1)[1]: v for k, v in PRESETS["fast"].items()
          if k.startswith("transport.")}
    return T.Transport(**{**kw, "t_end": t_end, "frame_dt": 0.0})


def one(label, p, sec, bed):
    t0 = time.perf_counter()
    out = T.run(p, sec, T.Auger(), 1.63, MOTION, bed=bed)
    wall = time.perf_counter() - t0
    s = out["summary"]
    extra = ""
    if "auger_mesh_triangles" in s:
        extra = (f", {s['auger_mesh_triangles']} triangles, deviation "
                 f"{s['auger_mesh_deviation_per_r_min']:.3f} r_min")
    print(f"{label:<28s} {s['particle_steps_per_s']:10.4g} particle-steps/s, run "
          f"{s['run_wall_s']:6.2f} s, setup {wall - s['run_wall_s']:5.2f} s, K_re "
          f"{s['K_re_final']:.4f}, torque {s['mean_torque_nm']:.4g} N m{extra}")
    return s


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=0.2)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--fine", action="store_true", help="also mesh_fraction 0.02")
    ap.add_argument("--cells", action="store_true", help="also cell sizes 0.5 and 2 x r_max")
    a = ap.parse_args(argv)
    p = chips.Params(threads=a.threads, seed=a.seed)
    sec = fast_section(a.t_end)
    print(f"nproc {os.cpu_count()}, load {os.getloadavg()[0]:.1f}, threads {a.threads}, "
          f"t_end {a.t_end} s, seed {a.seed}")
    bed = T.prepare(p, sec, T.Auger(), MOTION, 1.63)
    print(f"packing: {bed.r.size} chips")
    ref = one("analytic", p, sec, bed)
    rows = [("analytic", ref)]
    for f in ((0.05, 0.02) if a.fine else (0.05,)):
        t0 = time.perf_counter()
        T.build_world(p, dataclasses.replace(sec, auger_surface="mesh", mesh_fraction=f),
                      T.Auger(), MOTION)
        print(f"  mesh {f:g} r_min built (or cached) in {time.perf_counter() - t0:.2f} s")
        ms = dataclasses.replace(sec, auger_surface="mesh", mesh_fraction=f)
        rows.append((f"mesh {f:g}", one(f"mesh {f:g} r_min", p, ms, bed)))
        if a.cells and f == 0.05:
            keep = MW.CELL_PER_REACH
            for c in (0.5, 2.0):
                MW.CELL_PER_REACH = c
                one(f"mesh {f:g}, cell {c:g} r_max", p, ms, bed)
            MW.CELL_PER_REACH = keep
    for label, s in rows[1:]:
        print(f"{label}: {s['particle_steps_per_s'] / ref['particle_steps_per_s']:.2f} x the "
              f"analytic rate, K_re {s['K_re_final'] - ref['K_re_final']:+.4f}")


if __name__ == "__main__":
    main()
