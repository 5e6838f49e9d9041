"""Speed of the tm1d model on the reference stack (DESIGN.md s3).

Prints: time per frequency point of the admittance sweep (vectorised), resonance +
antiresonance search, full tm1d model (no circuit), and transducer.solve with the ngspice
circuit (AC sweep + transient). Run: python benchmarks/transducer_tm1d.py
"""
import os
import platform
import time

import numpy as np

import transducer as t
from transducer.transfer_matrix import admittance, build_stack, solve_tm1d, working_mode


def best(fn, n=25):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), float(np.median(ts))


def main():
    cpu = "?"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(l.split(":", 1)[1].strip() for l in fh if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(f"# transducer tm1d benchmark | nproc {os.cpu_count()} | {cpu} | "
          f"python {platform.python_version()} | numpy {np.__version__}")
    p = t.Params()
    st = build_stack(p)
    print(f"reference stack: {st.L.size} elements")
    for n in (1, 100, 801, 10000):
        f = np.linspace(18e3, 22e3, n)
        tmin, tmed = best(lambda: admittance(st, f))
        print(f"admittance sweep {n:6d} points: {tmin * 1e3:8.3f} ms  "
              f"({tmin / n * 1e6:8.3f} us/point, median {tmed / n * 1e6:8.3f} us/point)")
    tmin, tmed = best(lambda: working_mode(st, 20000.0))
    print(f"resonance + antiresonance search: {tmin * 1e3:.2f} ms (median {tmed * 1e3:.2f} ms)")
    tmin, tmed = best(lambda: build_stack(p))
    print(f"build_stack: {tmin * 1e3:.3f} ms")
    tmin, tmed = best(lambda: solve_tm1d(p))
    print(f"solve_tm1d (modes, sweep, modal mass, fit band): {tmin * 1e3:.2f} ms (median {tmed * 1e3:.2f})")
    tmin, tmed = best(lambda: t.solve(p, circuit_backend="analytic"), 10)
    print(f"transducer.solve, analytic circuit (incl. BVD fit): {tmin * 1e3:.1f} ms")
    tmin, tmed = best(lambda: t.solve(p), 3)
    r = t.solve(p)
    print(f"transducer.solve, {r.circuit_backend} circuit ({p.drive.transient_cycles} cycles x "
          f"{p.drive.transient_points_per_cycle} pts): {tmin * 1e3:.1f} ms (median {tmed * 1e3:.1f})")
    pf = t.Params(sweep=t.Sweep(points=201), tm1d=t.TM1DOptions(horn_slices=16),
                  drive=t.Drive(transient_cycles=20))
    tmin, _ = best(lambda: t.solve(pf), 3)
    print(f"transducer.solve, preset 'fast': {tmin * 1e3:.1f} ms")
    print(f"f_r = {r.f_r_hz:.2f} Hz, f_a = {r.f_a_hz:.2f} Hz, k_eff^2 = {r.k_eff2:.4f}")


if __name__ == "__main__":
    main()
