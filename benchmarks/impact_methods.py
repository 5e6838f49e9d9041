"""Impact stage speed: event (1 s simulated, after JIT) and penalty; prints wall times.

Run: python benchmarks/impact_methods.py
ivp is not implemented yet (method="ivp" raises ImportError), so no ivp ratio is printed.
"""
import dataclasses as dc
import os
import time

import impact
from impact.params import Drive, Params
from impact.result import HornDrive


def timed(p, **kw):
    t = time.perf_counter()
    r = impact.solve(p, **kw)
    return time.perf_counter() - t, r


def main():
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo")
                if ln.startswith("model name")), "?")
    print(f"nproc {os.cpu_count()}, CPU {cpu}")
    pre = Params(drive=Drive(source="prescribed"))          # 20 kHz, 5 um, t_end 1 s
    timed(dc.replace(pre, t_end=0.01, settle=0.001))         # JIT warm-up
    w, r = timed(pre)
    print(f"event, prescribed 20 kHz 5 um, 1 s simulated: {w:.3f} s wall, {r.n_steps} steps, "
          f"rate {r.impact_rate_hz:.1f} Hz, E/hit {r.energy_per_hit_j:.3g} J, warnings {len(r.warnings)}")
    w, r = timed(Params(), drive=HornDrive(20000.0, 17e-6, 0.0))
    print(f"event, coupled drive 20 kHz 17 um, 1 s simulated: {w:.3f} s wall, {r.n_steps} steps, "
          f"rate {r.impact_rate_hz:.1f} Hz, E/hit {r.energy_per_hit_j:.3g} J, warnings {list(r.warnings)}")
    pen = dc.replace(pre, method="penalty", t_end=0.1, settle=0.02)
    for dt in (1e-7, 5e-8):
        pp = dc.replace(pen, penalty=dc.replace(pen.penalty, dt=dt))
        timed(dc.replace(pp, t_end=0.001, settle=0.0001))
        w, r = timed(pp)
        print(f"penalty dt {dt:g} s, 0.1 s simulated: {w:.3f} s wall -> {10 * w:.2f} s per "
              f"simulated s; rate {r.impact_rate_hz:.1f} Hz, E/hit {r.energy_per_hit_j:.3g} J")


if __name__ == "__main__":
    main()
