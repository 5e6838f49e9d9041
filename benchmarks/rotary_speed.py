"""Speed of the rotary stage (issue 5 targets): python benchmarks/rotary_speed.py

* averaged: 100-point torque-speed curve (closed form)             target <= 10 ms
* averaged: whole solve() (kinematic tip, curve, operating point, start-up quadrature)
* time: 0.2 s of simulated time after JIT (400 steps per cycle)    target <= 5 s
* fe3d: modal analysis of the reference V-block (mesh, assembly, eigsh)  target <= 60 s
"""
from __future__ import annotations

import math
import os
import platform
import time

import numpy as np


def _best(fn, repeat=20):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    import rotary
    from rotary.friction_averaged import drive_state
    from rotary.friction_time import run_time
    from rotary.fe3d import v_block_modal
    from rotary.oscillator import _geometry, _material

    cpu = "?"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if "model name" in line)
    except (OSError, StopIteration):
        pass
    print(f"# rotary benchmarks - nproc {os.cpu_count()}, CPU {cpu}, python "
          f"{platform.python_version()}")
    p = rotary.Params(base=rotary.BaseMotion(source="prescribed"))
    r = rotary.solve(p)
    kw = dict(frequency_hz=r.frequency_hz, An=r.tip_An_m, At=r.tip_At_m,
              phase_rad=r.tip_phase_rad, preload=p.drive.preload,
              contact_stiffness=p.drive.contact_stiffness, mu=p.drive.mu,
              radius=p.drive.contact_radius)
    om = np.linspace(0, r.no_load_speed_rad_s, 100)
    t_curve = _best(lambda: drive_state(om, **kw))
    print(f"averaged: 100-point torque-speed curve      {t_curve * 1e3:8.3f} ms  (target <= 10 ms)")
    t_solve = _best(lambda: rotary.solve(p), repeat=10)
    print(f"averaged: full solve() (kinematic)          {t_solve * 1e3:8.3f} ms")

    tkw = dict(kw, phase_rad=r.tip_phase_rad, inertia=p.drive.inertia,
               bearing_damping=p.drive.bearing_damping, load_torque=p.drive.load_torque)
    run_time(**tkw, steps_per_cycle=400, t_end=1e-3)       # JIT (cached after the first run)
    t0 = time.perf_counter()
    rt = run_time(**tkw, steps_per_cycle=400, t_end=0.2)
    t_time = time.perf_counter() - t0
    print(f"time: 0.2 s simulated (4000 cycles x 400)   {t_time:8.3f} s   (target <= 5 s); "
          f"speed {rt['steady_omega_rad_s'] * 60 / (2 * math.pi):.2f} r/min vs averaged "
          f"{r.speed_rpm:.2f} r/min")

    osc = p.oscillator
    mat = _material(osc.material)
    g = _geometry(osc, osc.leg_length)
    for h in (p.fe.mesh_size, 1.0e-3):
        t0 = time.perf_counter()
        mo = v_block_modal(g, mat.E, mat.nu, mat.rho, h=h, order=p.fe.element_order,
                           n_modes=p.fe.n_modes)
        t_mod = time.perf_counter() - t0
        f = np.sqrt(mo["lam"]) / (2 * math.pi)
        print(f"fe3d: modal, reference V-block, h = {h * 1e3:.1f} mm, {mo['K'].shape[0]} DOFs "
              f"(P{p.fe.element_order} tetra): {t_mod:6.2f} s (target <= 60 s); modes "
              + ", ".join(f"{x:.0f}" for x in f[:5]) + " Hz")
    t0 = time.perf_counter()
    rf = rotary.solve(rotary.Params(fidelity="fe3d", base=rotary.BaseMotion(source="prescribed")))
    print(f"fe3d: full solve() with tune (h = {p.fe.mesh_size * 1e3:.1f} mm)     "
          f"{time.perf_counter() - t0:8.2f} s; A_t {rf.tip_At_m * 1e6:.3f} um, "
          f"A_n {rf.tip_An_m * 1e6:.3f} um, leg {rf.leg_length_m * 1e3:.3f} mm")


if __name__ == "__main__":
    main()
