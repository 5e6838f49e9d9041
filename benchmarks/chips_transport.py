"""Speed of the chips `transport` scene: particle-steps/s, dt and wall time of the `fast`
configuration, and (with --paper) a short run of the `paper` configuration extrapolated to its
3 s of simulated time.

    python benchmarks/chips_transport.py                 # fast (spheres, d 0.4-0.8 mm)
    python benchmarks/chips_transport.py --paper         # + paper (clumps), 0.1 s measured, x30
    python benchmarks/chips_transport.py --paper --paper-time 3.0   # the full paper run

Peer figure (issue 7): LIGGGHTS 3.8 reaches 1.3e6 particle-steps/s on an equivalent scene on
this machine (442 chips, a 2,398-triangle mesh auger rotating and vibrating).
"""
from __future__ import annotations

import argparse
import os
import platform
import time

import chips
from chips.scenes import transport as T

LIGGGHTS_RATE = 1.3e6

FAST = dict(d_min=0.4e-3, d_max=0.8e-3, t_end=0.5, sample_dt=5e-3)
PAPER = dict(fidelity="clumps", d_min=0.25e-3, d_max=1.0e-3, t_end=3.0, sample_dt=5e-3)


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def measure(label, sec_kw, threads, t_end=None):
    p = chips.Params(threads=threads)
    kw = dict(sec_kw)
    full = kw["t_end"]
    if t_end is not None:
        kw["t_end"] = t_end
    sec = T.Transport(**kw)
    motion = chips.ToolMotion(0.3e-3, 50.0, 120.0)
    t0 = time.perf_counter()
    out = T.run(p, sec, T.Auger(), 1.63, motion)
    wall = time.perf_counter() - t0
    s = out["summary"]
    pack_wall = wall - s["run_wall_s"]
    scale = full / s["t_end_s"] if abs(full - s["t_end_s"]) > 1e-3 * full else 1.0
    est = pack_wall + s["run_wall_s"] * scale
    print(f"{label}: {s['fidelity']}, n_chips {s['n_chips']} ({s['n_spheres']} spheres), dt {s['dt_s']:.4g} s (limit {s['limit_dt_s']:.4g} s),"
          f" steps {s['steps']}, simulated {s['t_end_s']:.4g} s")
    print(f"  packing {pack_wall:.2f} s wall ({s['packing_steps']} steps), run "
          f"{s['run_wall_s']:.2f} s wall, {s['particle_steps_per_s']:.4g} particle-steps/s "
          f"({s['particle_steps_per_s'] / LIGGGHTS_RATE:.2f} x LIGGGHTS 1.3e6)")
    print(f"  K_re_final {s['K_re_final']:.4f}, mean load torque {s['mean_torque_nm']:.4g} N m")
    if scale != 1.0:
        print(f"  extrapolated to t_end = {full} s: {est:.0f} s wall (packing + run x {scale:.3g})")
    else:
        print(f"  wall total {wall:.2f} s")
    return s, wall, est


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paper", action="store_true", help="also run the paper configuration")
    ap.add_argument("--paper-time", type=float, default=0.1,
                    help="simulated time of the paper measurement (s); 3.0 = the full run")
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args(argv)
    print(f"CPU {cpu_model()}, nproc {os.cpu_count()}, load {os.getloadavg()[0]:.1f}, "
          f"threads {a.threads}")
    measure("fast", FAST, a.threads)
    if a.paper:
        measure("paper", PAPER, a.threads, t_end=a.paper_time)


if __name__ == "__main__":
    main()
