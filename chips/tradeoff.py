"""Speed against accuracy of the chips transport scene, from real timed runs (DESIGN.md s8).

`sweep(quick=False)` runs the transport scene (prescribed reference motion: 0.3 mm at 50 Hz,
120 r/min, lunar gravity) with one setting changed at a time and compares K_re(t) against the
stiffest / finest run of that family (the reference, error 0 by definition):

- time step: dt = 0.2 (default), 0.1 x the Rayleigh time of the smallest chip; reference 0.05;
- stiffness reduction: chip shear modulus G = 3e6, 1e7 (default, DESIGN.md s6) Pa; reference
  3e7 Pa (dt follows G through the Rayleigh time: dt ~ sqrt(rho / G));
- PSD truncation: smallest chip d_min = 0.5, 0.4 (the fast preset) mm; reference 0.3 mm (the
  chip count and dt follow d_min: the cost lever of the size distribution);
- particle shape: spheres only for now (clumps and bonded chips are not wired into the engine);
- auger surface: the triangle mesh of the LIGGGHTS export (chips/mesh_wall.py) within
  mesh_fraction = 0.05 (default rule) and 0.02 (not quick) of d_min/2; reference the analytic
  surface (the default). The packing is the analytic one in all three, so the error is the
  surface's alone.
- crushing strength (chips.crushing, on): x0.3, x3 the reference strength; reference x1 (the
  default) - a sensitivity, not a cost lever: what the assumed rock strength does to K_re
  (docs/chips_crushing.md charts it with the stiffness reduction over the full fast run).
Every run has the crushing rule of the config (on by default): the stiffness family shows
where the stiffness reduction still moves K_re with the rule on.

Error = RMS over the common sample times of |K_re(t) - K_re,ref(t)| (a mass fraction, 0..1).
A different d_min draws a different packing, so that family's error includes the
packing-to-packing scatter (measured separately by `packing_scatter`). Each row:
{"label", "wall_s", "error", "metric", "default"}.

`stability(quick)` rows {"method", "what", "limit", "behaviour"}: the time-step limits of the
scene and what happens beyond them (runs above the limit under `unsafe_dt` and the watchdog).
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from . import ToolMotion
from .engine import BlowUpError
from .materials import Material
from .params import Params
from .scenes import transport as T

MOTION = ToolMotion(0.3e-3, 50.0, 120.0)
GRAVITY = 1.63


def _base(quick):
    if quick:
        return T.Transport(h_bed=2.0e-3, d_min=0.5e-3, d_max=0.8e-3, t_end=0.05,
                           sample_dt=2.5e-3)
    return T.Transport(d_min=0.4e-3, d_max=0.8e-3, t_end=0.4, sample_dt=5e-3)


def _run(params, sec):
    t0 = time.perf_counter()
    out = T.run(params, sec, T.Auger(), GRAVITY, MOTION)
    return out, time.perf_counter() - t0


def _err(out, ref):
    t = np.asarray(ref["t"])
    k = np.interp(t, out["t"], out["K_re"])
    return float(np.sqrt(np.mean((k - np.asarray(ref["K_re"])) ** 2)))


def _family(name, metric, runs, ref_label):
    """runs: list of (label, params, sec, default); the LAST one is the reference."""
    res = []
    for label, p, s, default in runs:
        out, wall = _run(p, s)
        res.append((label, out, wall, default))
    ref = res[-1][1]
    rows = []
    for label, out, wall, default in res:
        rows.append({"label": f"{name}: {label}", "wall_s": wall, "error": _err(out, ref),
                     "metric": f"{metric} vs {ref_label}", "default": default})
    return rows


def sweep(quick: bool = False) -> list[dict]:
    base = _base(quick)
    p0 = Params(threads=1, seed=11)
    metric = "RMS K_re(t) error"
    rows = []
    # time step
    fr = (0.2, 0.1, 0.05)
    rows += _family("dt", metric, [(f"{f:g} T_R", dataclasses.replace(p0, dt_fraction=f), base,
                                    f == 0.2) for f in fr], f"{fr[-1]:g} T_R")
    # stiffness reduction
    gs = (3e6, 1e7, 3e7)
    runs = []
    for g in gs:
        chip = Material(density=p0.chip.density, youngs_modulus=2 * g * 1.3,
                        poisson_ratio=p0.chip.poisson_ratio)
        # below ~5e6 Pa the Hertz limit (chip on steel) falls under 0.2 T_R: run at the limit
        frac = 0.19 if g < 5e6 else p0.dt_fraction
        runs.append((f"G {g:.0e} Pa" + (f" (dt {frac:g} T_R)" if frac != p0.dt_fraction else ""),
                     dataclasses.replace(p0, chip=chip, dt_fraction=frac), base, g == 1e7))
    rows += _family("stiffness", metric, runs, f"G {gs[-1]:.0e} Pa")
    # crushing strength (sensitivity; the default x1 is the reference)
    runs = [(f"strength x{x:g}", dataclasses.replace(
        p0, crushing=dataclasses.replace(p0.crushing, strength=p0.crushing.strength * x)),
        base, x == 1.0) for x in (0.3, 3.0, 1.0)]
    rows += _family("crushing strength", metric, runs, "x1 (10 MPa at 50 mm)")
    # PSD truncation
    dm = (0.6e-3, 0.5e-3) if quick else (0.5e-3, 0.4e-3, 0.3e-3)
    rows += _family("PSD d_min", metric,
                    [(f"{d * 1e3:g} mm", p0, dataclasses.replace(base, d_min=d),
                      d == base.d_min) for d in dm], f"d_min {dm[-1] * 1e3:g} mm")
    # auger surface: mesh against the analytic one
    fr = (0.05,) if quick else (0.05, 0.02)
    rows += _family("auger surface", metric,
                    [(f"mesh {f:g} r_min", p0,
                      dataclasses.replace(base, auger_surface="mesh", mesh_fraction=f), False)
                     for f in fr] + [("analytic", p0, base, True)], "analytic")
    return rows


def packing_scatter(quick: bool = False, seeds=(11, 12, 13)) -> dict:
    """RMS K_re(t) difference between packings (seeds) at the base settings: the noise floor of
    any comparison across packings."""
    base = _base(quick)
    outs = [_run(Params(threads=1, seed=s), base)[0] for s in seeds]
    errs = [_err(o, outs[0]) for o in outs[1:]]
    return {"seeds": list(seeds), "rms_vs_first": errs, "mean": float(np.mean(errs))}


def stability(quick: bool = False) -> list[dict]:
    base = _base(True)
    base = dataclasses.replace(base, t_end=0.02 if quick else 0.05)
    p0 = Params(threads=1, seed=11)
    world = T.build_world(p0, base, T.Auger(), MOTION)
    bed = T.prepare(p0, base, T.Auger(), MOTION, GRAVITY)
    mass = p0.chip.density * 4 / 3 * np.pi * bed.r ** 3
    _, lim, _ = T.time_step(p0, world, bed.r, mass)
    from .timestep import rayleigh_time
    c = p0.chip
    t_r = rayleigh_time(float(bed.r.min()), c.density, c.shear_modulus, c.poisson_ratio)
    rows = [{"method": "transport (velocity Verlet, Hertz-Mindlin)",
             "what": "time step limit = min(Rayleigh T_R, Hertz t_c/n) of the smallest chip",
             "limit": f"dt <= {lim['limit_dt_s']:.3g} s = {lim['limit_dt_s'] / t_r:.3g} T_R "
                      f"(T_R {t_r:.3g} s, Hertz {lim['hertz_dt_s']:.3g} s)",
             "behaviour": "refused above the limit (ValueError printing both limits) unless "
                          "unsafe_dt"}]
    for mult in ((2.0, 8.0) if quick else (1.5, 3.0, 8.0)):
        f = mult * lim["limit_dt_s"] / t_r
        p = dataclasses.replace(p0, dt_fraction=f, unsafe_dt=True)
        try:
            out = T.run(p, base, T.Auger(), GRAVITY, MOTION, bed=bed)
            beh = (f"ran (unsafe_dt), K_re_final {out['summary']['K_re_final']:.3f}, "
                   f"leaked {out['summary']['leaked']}")
        except BlowUpError as exc:
            beh = f"watchdog stopped it: {exc.reason[:80]}"
        except (RuntimeError, ValueError) as exc:
            beh = f"failed: {str(exc)[:80]}"
        rows.append({"method": "transport", "what": f"dt = {mult:g} x limit ({f:.3g} T_R)",
                     "limit": f"{lim['limit_dt_s']:.3g} s", "behaviour": beh})
    return rows
