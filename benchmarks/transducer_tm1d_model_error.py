"""Calibration data of the tm1d model-error indicator (transducer/accuracy.py).

For a set of stacks - a uniform bar, slender Langevin stacks, 25 mm stacks with and without the
ring bore and the horn step - this runs tm1d and fe2d (P2, graded, fine enough that the mesh
error is < 1e-3 of f_r) and prints the measured tm1d error on f_r and on the tip amplitude per
volt next to the indicator ``transducer.accuracy.tm1d_indicator``. Writes
``benchmarks/out/tm1d_model_error.json``. Command::

    PYTHONPATH=$PWD python benchmarks/transducer_tm1d_model_error.py
"""
from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

from transducer.fe_params import FEOptions
from transducer.params import Layer, Params, reference_layers
from transducer.transfer_matrix import solve_tm1d


def _langevin(D, bore=0.0, horn=None):
    lays = [Layer(kind="metal", material="steel", length=0.03, outer_diameter=D),
            Layer(kind="piezo", material="PZT-8", length=0.005, outer_diameter=D,
                  inner_diameter=bore, rings=4, poling=1),
            Layer(kind="metal", material="Ti-6Al-4V", length=0.05, outer_diameter=D)]
    if horn is not None:
        lays.append(horn)
    return tuple(lays)


def _horn(D, d, profile="step", L=0.126755):
    return Layer(kind="horn", material="Ti-6Al-4V", length=L, outer_diameter=D, profile=profile,
                 inlet_diameter=D, outlet_diameter=d)


def cases():
    ref = reference_layers()
    return {
        "steel bar L 100 mm D 5 mm": (Layer(kind="metal", material="steel", length=0.05,
                                            outer_diameter=0.005),
                                      Layer(kind="piezo", material="PZT-8", length=0.0005,
                                            outer_diameter=0.005, rings=2),
                                      Layer(kind="metal", material="steel", length=0.05,
                                            outer_diameter=0.005)),
        "slender Langevin D 2 mm": _langevin(0.002),
        "slender Langevin D 6 mm": _langevin(0.006),
        "Langevin D 12 mm solid": _langevin(0.012),
        "Langevin D 25 mm solid": _langevin(0.025),
        "Langevin D 25 mm bore 10 mm": _langevin(0.025, 0.010),
        "reference (bore + step horn 25/10)": ref,
        "reference, solid rings": _langevin(0.025, 0.0, _horn(0.025, 0.010)),
        "reference, cone horn": _langevin(0.025, 0.010, _horn(0.025, 0.010, "cone")),
        "reference, step horn 25/15": _langevin(0.025, 0.010, _horn(0.025, 0.015)),
        "D 12 mm, step horn 12/5": _langevin(0.012, 0.0, _horn(0.012, 0.005)),
    }


def half_wave_estimate(p):
    """1 / (2 sum L_i / c_i): the bar estimate of the first longitudinal resonance."""
    t = 0.0
    for lay in p.layers:
        m = p.material(lay.material)
        c = float(m.vE) if hasattr(m, "vE") else (m.E / m.rho) ** 0.5
        t += lay.total_length / c
    f = 1.0 / (2.0 * t)
    return f if f > 15e3 else 2 * f     # a full-wave (horn) design: the second mode


def run(names=None):
    from transducer.accuracy import tm1d_indicator
    from transducer.fe2d import solve_fe2d
    out = []
    for name, layers in cases().items():
        if names and name not in names:
            continue
        p = Params(layers=layers)
        p = replace(p, target_frequency=half_wave_estimate(p),
                    sweep=replace(p.sweep, search_low=0.4, search_high=2.0))
        t1 = solve_tm1d(p)
        p = replace(p, target_frequency=t1.f_r_hz)
        t1 = solve_tm1d(p)
        dmin = min(l.outlet_diameter or l.outer_diameter for l in layers)
        h = min(2.5e-3, max(dmin / 2, 0.5e-3))
        q = replace(p, fidelity="fe2d", fe=FEOptions(mesh_size=h))
        t0 = time.perf_counter()
        fe = solve_fe2d(q)
        wall = time.perf_counter() - t0
        ind = tm1d_indicator(p)
        row = dict(case=name, h_m=h, tm1d_f_r_hz=t1.f_r_hz, fe2d_f_r_hz=fe.f_r_hz,
                   f_r_err=abs(t1.f_r_hz / fe.f_r_hz - 1),
                   tip_err=abs(abs(t1.tip_displacement_per_volt)
                               / abs(fe.tip_displacement_per_volt) - 1),
                   indicator=ind["f_r_hz"], tip_indicator=ind["tip_amplitude_m"],
                   terms=ind["terms"], fe2d_wall_s=wall)
        print(f"{name:38s} tm1d {t1.f_r_hz:9.1f} fe2d {fe.f_r_hz:9.1f} Hz  f_r err "
              f"{row['f_r_err']:.2e} tip err {row['tip_err']:.2e} indicator {ind['f_r_hz']:.2e} / {ind['tip_amplitude_m']:.2e} "
              f"({wall:.1f} s)", flush=True)
        out.append(row)
    return out


if __name__ == "__main__":
    rows = run()
    Path("benchmarks/out").mkdir(parents=True, exist_ok=True)
    Path("benchmarks/out/tm1d_model_error.json").write_text(json.dumps(rows, indent=1))
