"""Benchmark of the fe2d (axisymmetric piezoelectric FE) fidelity of the transducer stage.

    python benchmarks/transducer_fe2d.py            # figures
    python benchmarks/transducer_fe2d.py --plot     # + tradeoff chart docs/img/transducer_tradeoff.png

1. modal convergence of the reference stack: f_r for P2 on h = 5, 2.5, 1.25, 0.625 mm
   (grading 0.25), Richardson-extrapolated reference, wall time of mesh + assembly + both
   eigenproblems per size; the first size within 0.1 % of the extrapolation (target <= 3 s);
2. 200-point admittance sweep over f_r (1 +- 8 %) at the default mesh: ``direct`` (one LU per
   frequency) against ``modal`` (modes + residual vectors), wall and max relative difference.
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from transducer.fe2d import build_model, harmonic_direct, harmonic_modal, materials_of, solve_fe2d, working_mode
from transducer.tradeoff import plot_tradeoff, richardson, tradeoff
from transducer.geometry import expand_layers
from transducer.params import Params


def _cpu() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def modal_convergence(params, sizes=(5e-3, 2.5e-3, 1.25e-3, 0.625e-3)):
    segs = expand_layers(params)
    mats = materials_of(segs, params.materials)
    rows = []
    for h in sizes:
        opt = replace(params.fe, mesh_size=h, element_order=2)
        t0 = time.perf_counter()
        model = build_model(segs, mats, opt)
        wm = working_mode(model, params.target_frequency, opt.n_modes)
        rows.append((h, model.N, time.perf_counter() - t0, wm.f_r_hz, wm.f_a_hz))
    f_ref, rate = richardson(np.array(sizes[-3:]), np.array([r[3] for r in rows[-3:]]))
    return rows, f_ref, rate


def harmonic_compare(params, n=200):
    segs = expand_layers(params)
    model = build_model(segs, materials_of(segs, params.materials), params.fe)
    wm = working_mode(model, params.target_frequency, params.fe.n_modes)
    f = np.linspace(wm.f_r_hz * 0.92, wm.f_r_hz * 1.08, n)
    t0 = time.perf_counter()
    Yd, td, _ = harmonic_direct(model, f)
    t_direct = time.perf_counter() - t0
    t0 = time.perf_counter()
    Ym, tm, _ = harmonic_modal(model, f, wm.sc)
    t_modal = time.perf_counter() - t0
    eY = np.max(np.abs(Ym - Yd) / np.abs(Yd))
    et = np.max(np.abs(tm - td) / np.abs(td))
    return model.N, t_direct, t_modal, eY, et


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot", action="store_true", help="also run the tradeoff sweep and "
                    "save docs/img/transducer_tradeoff.png")
    args = ap.parse_args(argv)
    print(f"nproc {os.cpu_count()}, CPU {_cpu()}")
    params = Params(fidelity="fe2d")
    rows, f_ref, rate = modal_convergence(params)
    print("\n[1] reference stack, modal analysis (P2, grading 0.25): mesh+assembly+SC+OC eigen")
    print(f"{'h_mm':>6} {'dofs':>7} {'wall_s':>7} {'f_r_hz':>11} {'err_%':>8} {'f_a_hz':>11}")
    first = None
    for h, n, w, fr, fa in rows:
        err = abs(fr / f_ref - 1)
        print(f"{h * 1e3:6.3f} {n:7d} {w:7.2f} {fr:11.2f} {100 * err:8.4f} {fa:11.2f}")
        if first is None and err < 1e-3:
            first = (h, w, err)
    print(f"Richardson reference f_r = {f_ref:.2f} Hz (observed rate {rate:.2f})")
    if first:
        print(f"converged to 0.1 %: h = {first[0] * 1e3:.3g} mm in {first[1]:.2f} s "
              f"(error {100 * first[2]:.3f} %; target <= 3 s)")
    n, td, tm, eY, et = harmonic_compare(params)
    print(f"\n[2] 200-point admittance sweep, default mesh ({n} dofs)")
    print(f"direct (LU per frequency): {td:.2f} s")
    print(f"modal + residual vectors : {tm:.2f} s (incl. 2 LU), max rel. diff |Y| {eY:.2e}, "
          f"tip {et:.2e}")
    t0 = time.perf_counter()
    out = solve_fe2d(params)
    print(f"\n[3] full solve_fe2d (default options, {out.freq_hz.size}-point sweep, fields): "
          f"{time.perf_counter() - t0:.2f} s; f_r {out.f_r_hz:.2f} Hz, f_a {out.f_a_hz:.2f} Hz, "
          f"k_eff^2 {out.k_eff2:.4f}, tip {abs(out.tip_displacement_per_volt) * 1e6:.3f} um/V")
    if args.plot:
        rows, ref = tradeoff(params)
        print("\n[4] tradeoff (wall = solve_fe2d / solve_tm1d)")
        print(f"{'label':<22} {'dofs':>7} {'wall_s':>7} {'f_r_err':>9} {'tip_err':>9}")
        for r in rows:
            print(f"{r['label']:<22} {r['n_dofs']:7d} {r['wall_s']:7.3f} {r['f_r_err']:9.2e} "
                  f"{r['tip_err']:9.2e}")
        path = Path(__file__).resolve().parents[1] / "docs" / "img" / "transducer_tradeoff.png"
        plot_tradeoff(rows, ref, path)
        print(f"saved {path}")


if __name__ == "__main__":
    main()
