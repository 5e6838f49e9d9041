"""Error estimates of the transducer's key figures (f_r, tip amplitude) and the candidate
settings ``rpud run --accuracy`` chooses from (docs/transducer.md "Error estimates").

Two sources of error, estimated separately:

* **tm1d model error** - the 1D bar assumption at this geometry. :func:`tm1d_indicator` sums
  three cheap terms, each a first-order Rayleigh-quotient perturbation of the tm1d mode
  (delta f / f = delta U / 2U for a local change delta U of the strain energy U):

  - lateral (radial) inertia: |f_RL / f - 1|, the tm1d Rayleigh-Love run against the plain one
    (Graff 1975 s8.2) - exact to first order, computed by a second tm1d solve;
  - every cross-section change (horn step, the ring bore against a solid cover): a region of
    about one large diameter D_b next to the step does not carry the 1D stress (the shoulder
    bends, the stress spreads over ~D_b; Saint-Venant), which acts as an added compliance
    c_a (1 - A_s/A_b) D_b of the thin section:  0.5 c_a (1 - A_s/A_b) D_b e_j / U;
  - every interface between materials of different lateral contraction (nu_PZT,eff =
    -s13/s33 = 0.36 against 0.29 steel): a boundary layer about one diameter long that 1D
    cannot see, 0.5 c_p |nu_1 - nu_2| D e_j / U;

  with e_j the strain energy per unit length of the tm1d mode on the thin side of the interface
  and U = int e dz. c_a and c_p are calibrated on fe2d runs (:data:`CALIBRATION`,
  benchmarks/transducer_tm1d_model_error.py) and chosen so that the indicator is at or above
  the measured tm1d error on every calibration stack, f_r and tip amplitude alike.

* **fe2d discretisation error** - a posteriori Richardson on two meshes
  (:func:`fe2d_richardson`): one more mesh at 2h, modal analysis only (no sweep),
  err = |f_h - f_2h| / (2^p - 1) with p the *lower end* of the measured rates (P2 graded 1.79,
  P1 1.2-1.4 on the reference stack, docs/transducer_fe2d.md): p = 1.5 (P2), 1.0 (P1), so the
  estimate errs on the safe side (Richardson, Phil. Trans. R. Soc. A 210 (1911) 307).
  A priori (before a run, for the chooser): the error of the shipped tradeoff table at the same
  element size per bar wavelength (:func:`fe2d_a_priori`).
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

KEYS = ("f_r_hz", "tip_amplitude_m")

C_AREA = 0.15
"""Shoulder compliance per unit area change, in large diameters (fitted, see CALIBRATION)."""
C_POISSON = 0.22
"""Poisson-mismatch boundary layer per unit |nu_1 - nu_2|, in diameters (fitted)."""
C_RING, Q_RING = 0.022, 1.18
"""Tip amplitude only: laterally clamped rings, c (D_ring / t_ring)^q (fitted on the slender
D 2 mm stack and the bar with 0.5 mm rings, the two ends of the calibration range)."""

CALIBRATION = (
    # case, tm1d f_r error, tip error (measured against fe2d P2 h <= 2.5 mm, graded 0.25)
    ("steel bar L 100 mm D 5 mm (2 x 0.5 mm rings mid-length)", 3.45e-3, 3.01e-1),
    ("slender Langevin D 2 mm", 4.04e-4, 6.82e-3),
    ("slender Langevin D 6 mm", 9.00e-4, 1.85e-2),
    ("Langevin D 12 mm solid", 9.30e-4, 3.22e-2),
    ("Langevin D 25 mm solid", 1.23e-3, 5.92e-2),
    ("Langevin D 25 mm, rings with 10 mm bore", 1.24e-2, 7.53e-2),
    ("reference (bore + step horn 25/10)", 3.66e-2, 2.18e-2),
    ("reference, solid rings", 3.45e-2, 2.42e-2),
    ("reference, cone horn", 7.19e-3, 3.56e-2),
    ("reference, step horn 25/15", 2.42e-2, 3.16e-2),
    ("D 12 mm, step horn 12/5", 1.51e-2, 1.74e-2),
)
"""The fe2d calibration runs of the indicator (benchmarks/transducer_tm1d_model_error.py, which
prints the indicator beside each; docs/transducer.md has the table)."""

STUBBY = 0.01
"""tm1d indicator above which the stage warns that the 1D assumption does not hold."""

RATE = {1: 1.0, 2: 1.5}
"""Safe (low) convergence rates of f_r for the Richardson estimate, by element order."""


def _lateral_nu(mat) -> float:
    if hasattr(mat, "sE"):
        return float(-mat.sE[0, 2] / mat.sE[2, 2])
    return float(mat.nu)


def _area(seg, z) -> float:
    return float(seg.area(np.array([z]))[0])


def tm1d_indicator(params) -> dict:
    """The tm1d model-error indicator (relative, f_r and tip) of ``params`` (module doc).

    Returns ``{"value", "terms": {name: rel}, "wall_s"}``."""
    from .geometry import expand_layers
    from .transfer_matrix import solve_tm1d
    t0 = time.perf_counter()
    p = replace(params, fidelity="tm1d")
    out = solve_tm1d(p)
    alt = "rayleigh_love" if p.tm1d.lateral_inertia == "none" else "none"
    out_rl = solve_tm1d(replace(p, tm1d=replace(p.tm1d, lateral_inertia=alt)))
    terms = {"lateral inertia": abs(out_rl.f_r_hz / out.f_r_hz - 1.0)}
    segs = expand_layers(p)
    prof = out.profile
    z, T, S = prof.z_m, prof.stress_per_tip, prof.strain_per_tip
    # area at each sample, on its own element's side of a repeated interface point
    A = np.empty_like(z)
    bounds = np.array([s.z0 for s in segs] + [segs[-1].z1])
    for i in range(z.size):
        right = i + 1 < z.size and z[i + 1] > z[i]
        zp = z[i] + (1e-12 if right else -1e-12)
        k = int(np.clip(np.searchsorted(bounds, zp) - 1, 0, len(segs) - 1))
        A[i] = _area(segs[k], min(max(zp, segs[k].z0), segs[k].z1))
    e = np.abs(T * S) * A
    U = float(np.trapezoid(e, z)) if hasattr(np, "trapezoid") else float(np.trapz(e, z))
    area_t, pois_t = 0.0, 0.0
    for a, b in zip(segs[:-1], segs[1:]):
        zj = b.z0
        near = np.abs(z - zj) < 1e-9 * max(1.0, zj)
        ej = float(e[near].max()) if near.any() else float(np.interp(zj, z, e))
        Aa, Ab = _area(a, a.z1), _area(b, b.z0)
        big, small = max(Aa, Ab), min(Aa, Ab)
        D = 2.0 * max(a.r_outer1, b.r_outer0)
        area_t += 0.5 * C_AREA * (1.0 - small / big) * D * ej / U
        dnu = abs(_lateral_nu(p.material(a.material)) - _lateral_nu(p.material(b.material)))
        pois_t += 0.5 * C_POISSON * dnu * D * ej / U
    terms["cross-section changes"] = area_t
    terms["Poisson mismatch"] = pois_t
    x = max((2 * s.r_outer0 / s.length for s in segs if s.kind == "piezo"), default=0.0)
    f_r = float(sum(terms.values()))
    ring = C_RING * x ** Q_RING
    return {"value": f_r, "f_r_hz": f_r, "tip_amplitude_m": f_r + ring,
            "terms": {**terms, "clamped rings (tip only)": ring},
            "wall_s": time.perf_counter() - t0}


def _modal_f_r(params, h: float) -> float:
    from .fe2d import build_model, working_mode
    from .fe2d.blas import single_thread_blas
    from .geometry import expand_layers
    segs = expand_layers(params)
    opt = replace(params.fe, mesh_size=h)
    with single_thread_blas():
        model = build_model(segs, {s.material: params.material(s.material) for s in segs}, opt)
        sw = params.sweep
        return float(working_mode(model, params.target_frequency, opt.n_modes,
                                  band=(sw.search_low, sw.search_high)).f_r_hz)


def fe2d_richardson(params, f_r_h: float) -> dict:
    """A posteriori discretisation error of an fe2d f_r: one modal solve at twice the mesh
    size, err = |f_h - f_2h| / ((2^p - 1) f_h) with the safe rate :data:`RATE`."""
    t0 = time.perf_counter()
    h = params.fe.mesh_size
    p = RATE[params.fe.element_order]
    if 2.0 * h <= 0.05:     # the coarser mesh: f_h - f* = (f_2h - f_h) / (2^p - 1)
        h2 = 2.0 * h
        f2 = _modal_f_r(params, h2)
        err = abs(f_r_h - f2) / ((2.0 ** p - 1.0) * f_r_h)
    else:                   # at the top of the range, the finer: (f_h - f_h/2) 2^p / (2^p - 1)
        h2 = 0.5 * h
        f2 = _modal_f_r(params, h2)
        err = abs(f_r_h - f2) * 2.0 ** p / ((2.0 ** p - 1.0) * f_r_h)
    return {"value": float(err), "f_r_2h_hz": f2, "h2_m": h2, "rate": p,
            "wall_s": time.perf_counter() - t0}


def wavelength_scale(params) -> float:
    """The shortest bar wavelength of the stack at the target frequency (m)."""
    lam = []
    for lay in params.layers:
        mat = params.material(lay.material)
        c = float(mat.vE) if hasattr(mat, "vE") else float(math.sqrt(mat.E / mat.rho))
        lam.append(c / params.target_frequency)
    return min(lam)


def fe2d_a_priori(params, table: list[dict], order: int, h: float) -> float:
    """f_r error of fe2d P``order`` with mesh size ``h`` interpolated (log-log in h / lambda)
    from the shipped table rows ``{"order", "h_over_lambda", "f_r_err", "tip_err"}``,
    extrapolated beyond its ends with the safe rate :data:`RATE`."""
    rows = sorted((r for r in table if int(r["order"]) == order), key=lambda r: r["h_over_lambda"])
    if not rows:
        return math.inf
    x = h / wavelength_scale(params)
    xs = np.log([r["h_over_lambda"] for r in rows])
    ys = np.log([max(r["f_r_err"], r.get("tip_err", 0.0), 1e-9) for r in rows])
    lx, p = math.log(x), RATE[order]
    if lx < xs[0]:
        return float(math.exp(ys[0] + p * (lx - xs[0])))
    if lx > xs[-1]:
        return float(math.exp(ys[-1] + p * (lx - xs[-1])))
    return float(math.exp(np.interp(lx, xs, ys)))


# --------------------------------------------------------------------------- the stage's hooks
def error_estimates(params, result, table: dict) -> dict:
    """``{key: {"value": rel, "method": text, "cost_s": s}}`` of f_r and the tip amplitude
    (the shape of every stage's estimates: docs/architecture.md)."""
    out: dict = {}
    if result.fidelity == "tm1d":
        ind = tm1d_indicator(params)
        terms = ", ".join(f"{k} {v:.2g}" for k, v in ind["terms"].items())
        how = ("tm1d model error: 2D indicator (lateral inertia + shoulders + Poisson "
               f"mismatch; {terms}), calibrated on fe2d runs (docs/transducer.md)")
        for key in KEYS:
            out[key] = {"value": ind[key], "method": how, "cost_s": ind["wall_s"]}
    else:
        r = fe2d_richardson(params, result.f_r_hz)
        prior = fe2d_a_priori(params, table.get("fe2d", []), params.fe.element_order,
                              params.fe.mesh_size)
        how = (f"fe2d discretisation: max of Richardson on h and h' = {r['h2_m'] * 1e3:.3g} mm "
               f"(modal solve only, f_r' {r['f_r_2h_hz']:.1f} Hz, rate {r['rate']:g}: the low "
               f"end of the measured) = {r['value']:.2g} and the shipped table at this h / "
               f"wavelength = {prior:.2g}")
        for key in KEYS:
            out[key] = {"value": max(r["value"], prior), "method": how, "cost_s": r["wall_s"]}
    return out


def range_warnings(params, estimates: dict) -> list[str]:
    """A setting out of its range: tm1d on a stubby stack, an fe2d mesh too coarse."""
    v = estimates.get("f_r_hz", {}).get("value", 0.0)
    if not v > STUBBY:
        return []
    if params.fidelity == "tm1d":
        return [f"tm1d: the 1D assumption does not hold for this stack (2D indicator of f_r "
                f"{v:.2%} > {STUBBY:.0%}: shoulders, ring bore, lateral inertia); use "
                "transducer.fidelity = \"fe2d\" for f_r and the tip amplitude"]
    return [f"fe2d: mesh too coarse (h = {params.fe.mesh_size * 1e3:g} mm, "
            f"P{params.fe.element_order}): estimated discretisation error of f_r {v:.2%} > "
            f"{STUBBY:.0%}; refine transducer.fe.mesh_size"]


def options(params, table: dict) -> list[dict]:
    """Candidate settings at this design: ``{"label", "set": {key: value}, "error": {key: rel},
    "cost_s", "basis"}`` (cost from the shipped table's measured wall times)."""
    rows = table.get("fe2d", [])
    cost = {r["label"]: float(r["wall_s"]) for r in rows}
    ind = tm1d_indicator(params)
    opts = [{"label": "tm1d", "set": {"fidelity": "tm1d"},
             "error": {k: ind[k] for k in KEYS}, "cost_s": float(table.get("tm1d_wall_s", 0.03)),
             "basis": "tm1d 2D indicator at this design"}]
    for r in rows:
        o, h = int(r["order"]), float(r["mesh_size_m"])
        if h > 0.05:
            continue
        e = fe2d_a_priori(params, rows, o, h)
        opts.append({"label": f"fe2d P{o} h={h * 1e3:g} mm",
                     "set": {"fidelity": "fe2d", "fe.element_order": o, "fe.mesh_size": h},
                     "error": {k: e for k in KEYS}, "cost_s": cost[r["label"]],
                     "basis": "shipped fe2d table at the same h / wavelength"})
    return opts
