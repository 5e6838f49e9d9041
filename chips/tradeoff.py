"""Speed against accuracy of the chips transport scene from seed ENSEMBLES (DESIGN.md s8,
issue 17; the statistics in chips/ensemble.py).

`sweep(quick=False, cache_dir=None)` runs the transport scene (prescribed reference motion:
0.3 mm at 50 Hz, 120 r/min, lunar gravity; the fast bed d 0.4-0.8 mm over a SHORT t_end of
0.4 s: the cost of 6 seeds x 9 settings, ~25 min on a shared 2-core machine) with one knob
changed at a time, each setting over the packing seeds `SEEDS`:

- time step: dt = 0.2 (default), 0.1 x the Rayleigh time of the smallest chip; reference 0.05;
- stiffness reduction: chip shear modulus G = 3e6, 1e7 (default, DESIGN.md s6) Pa; reference
  3e7 Pa (dt follows G through the Rayleigh time: dt ~ sqrt(rho / G));
- PSD truncation: smallest chip d_min = 0.5, 0.4 (the fast preset) mm; reference 0.3 mm (the
  chip count and dt follow d_min: the cost lever of the size distribution);
- auger surface: the triangle mesh of the LIGGGHTS export (chips/mesh_wall.py) at
  mesh_fraction 0.05 (default rule) and 0.02 of d_min/2; reference the analytic surface (the
  default; the packing is the analytic one in both, so the difference is the surface's alone);
- particle shape: spheres only (the clump / bonded fidelities are separate scenes).
- crushing strength (chips.crushing, on by default): x0.3, x3 the default strength; reference
  x1 (the default) - a sensitivity, not a cost lever: what the assumed rock strength does to K_re
  (docs/chips_crushing.md charts it with the stiffness reduction over the full fast run).
Every run has the crushing rule of the config (on by default), so the stiffness family shows
where the stiffness reduction still moves K_re with the rule on.

The default setting (dt 0.2, G 1e7, d_min 0.4 mm, analytic, strength x1) is one run set shared
by all five families. Error of a setting = |m - m_ref| of the ensemble means of K_re(t_end) (mass fraction)
with Welch's 95 % t-interval; the floor of its family = the reference ensemble's sd of one run
and the half-width of the reference mean; `resolved` only beyond it (chips.ensemble). Rows also
carry the RMS over the sample times of the mean-curve difference (`rms_t`).

Every run is cached under `cache_dir` (one JSON per setting and seed, keyed by a hash of all
parameters), so a stopped sweep goes on where it stopped and a finished one re-charts at once.
Cost = wall and CPU time per run (mean over the seeds; CPU is what the shared machine's load does
not inflate). `table_entry(result)` is the stage's entry of rpud/accuracy_table.json
(`rpud tradeoff chips --ship`). `stability(quick)`: the time-step limits and what happens beyond.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

from rpud.io import atomic_write_json

from . import ToolMotion
from . import ensemble as E
from .engine import BlowUpError
from .materials import Material
from .params import Params
from .scenes import transport as T

MOTION = ToolMotion(0.3e-3, 50.0, 120.0)
GRAVITY = 1.63
SEEDS = (11, 12, 13, 14, 15, 16)
QUICK_SEEDS = (11, 12, 13)
CACHE_VERSION = 1
METRIC = "|dK_re(t_end)| of ensemble means"


def _base(quick):
    if quick:
        return T.Transport(h_bed=2.0e-3, d_min=0.5e-3, d_max=0.8e-3, t_end=0.05,
                           sample_dt=2.5e-3)
    return T.Transport(d_min=0.4e-3, d_max=0.8e-3, t_end=0.4, sample_dt=5e-3)


def _chip(p0, g):
    c = p0.chip
    return Material(density=c.density, youngs_modulus=2 * g * (1 + c.poisson_ratio),
                    poisson_ratio=c.poisson_ratio)


def settings(quick: bool = False) -> list[dict]:
    """The knob settings: {"family", "label", "value", "params", "sec", "default", "reference"}
    with the seed still to be set; the default setting appears once per family."""
    base, p0 = _base(quick), Params(threads=1)
    g0 = p0.chip.youngs_modulus / (2 * (1 + p0.chip.poisson_ratio))
    out = []

    def add(family, label, value, params, sec, reference=False):
        default = params == p0 and sec == base
        out.append({"family": family, "label": f"{family}: {label}", "value": value,
                    "params": params, "sec": sec, "default": default, "reference": reference})

    for f in (0.2, 0.1, 0.05):
        add("dt_fraction", f"{f:g} T_R", f, dataclasses.replace(p0, dt_fraction=f), base,
            f == 0.05)
    for g in (3e6, 1e7, 3e7):
        # below ~5e6 Pa the Hertz limit (chip on steel) falls under 0.2 T_R: run at the limit
        frac = 0.19 if g < 5e6 else p0.dt_fraction
        p = p0 if math.isclose(g, g0, rel_tol=1e-9) else \
            dataclasses.replace(p0, chip=_chip(p0, g), dt_fraction=frac)
        add("chip shear modulus G (Pa)",
            f"G {g:.0e} Pa" + (f" (dt {frac:g} T_R)" if frac != p0.dt_fraction else ""),
            g, p, base, g == 3e7)
    dms = (0.6e-3, 0.5e-3) if quick else (0.5e-3, 0.4e-3, 0.3e-3)
    for d in dms:
        add("transport.d_min (m)", f"{d * 1e3:g} mm", d, p0,
            dataclasses.replace(base, d_min=d), d == dms[-1])
    for f in ((0.05,) if quick else (0.05, 0.02)):
        add("auger surface", f"mesh {f:g} r_min", f, p0,
            dataclasses.replace(base, auger_surface="mesh", mesh_fraction=f))
    add("auger surface", "analytic", 0.0, p0, base, True)
    for x in (0.3, 3.0, 1.0):
        p = p0 if x == 1.0 else dataclasses.replace(
            p0, crushing=dataclasses.replace(p0.crushing, strength=p0.crushing.strength * x))
        add("crushing strength (x default)", f"strength x{x:g}", x, p, base, x == 1.0)
    return out


def _key(params, sec, seed) -> str:
    pd = dataclasses.asdict(params)
    pd.pop("seed")                       # the run's seed is `seed` (None: the setting's key)
    blob = json.dumps({"v": CACHE_VERSION, "seed": seed, "gravity": GRAVITY,
                       "motion": dataclasses.asdict(MOTION), "params": pd,
                       "sec": dataclasses.asdict(sec)}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:20]


def _run(params, sec, seed) -> dict:
    p = dataclasses.replace(params, seed=seed)
    w0, c0 = time.perf_counter(), time.process_time()
    out = T.run(p, sec, T.Auger(), GRAVITY, MOTION)
    return {"seed": seed, "t": np.asarray(out["t"]).tolist(),
            "K_re": np.asarray(out["K_re"]).tolist(), "wall_s": time.perf_counter() - w0,
            "cpu_s": time.process_time() - c0, "n_chips": int(out["summary"].get("n_chips", 0)),
            "K_re_final": float(out["summary"]["K_re_final"])}


def _warm_up(echo):
    """Load the compiled kernels (analytic and mesh auger) before the first timed run."""
    t0 = time.perf_counter()
    sec = dataclasses.replace(_base(True), t_end=2.5e-3)
    for s in (sec, dataclasses.replace(sec, auger_surface="mesh")):
        T.run(Params(threads=1, seed=1), s, T.Auger(), GRAVITY, MOTION)
    echo(f"[chips ensemble] kernels loaded in {time.perf_counter() - t0:.3g} s (not charted)")


def run_ensembles(quick: bool = False, cache_dir=None, seeds=None, echo=print) -> dict:
    """Every distinct setting over every seed, seed by seed (a stopped sweep has whole seeds
    done); runs found in `cache_dir` are read, not repeated. Returns {key: {"setting", "runs",
    "fresh_wall_s"}} for the distinct settings, and the settings list."""
    seeds = tuple(seeds or (QUICK_SEEDS if quick else SEEDS))
    sets = settings(quick)
    distinct: dict = {}
    for s in sets:
        k = _key(s["params"], s["sec"], None)
        s["key"] = k
        distinct.setdefault(k, {"setting": s, "runs": {}, "fresh_wall_s": 0.0})
    cache = Path(cache_dir) if cache_dir else None
    total, done, warm = len(distinct) * len(seeds), 0, False
    fresh, spent = 0, 0.0
    for seed in seeds:
        for k, d in distinct.items():
            s = d["setting"]
            f = cache / f"{_key(s['params'], s['sec'], seed)}.json" if cache else None
            rec = None
            if f is not None and f.exists():
                try:
                    rec = json.loads(f.read_text())
                except ValueError:
                    rec = None
            done += 1
            if rec is None:
                if not warm:
                    _warm_up(echo)
                    warm = True
                rec = _run(s["params"], s["sec"], seed)
                d["fresh_wall_s"] += rec["wall_s"]
                fresh += 1
                if f is not None:
                    atomic_write_json(f, {**rec, "label": s["label"]})
                spent += rec["wall_s"]
                eta = spent / fresh * (total - done)
                echo(f"[chips ensemble] {done}/{total} {s['label']} seed {seed}: "
                     f"{rec['wall_s']:.3g} s wall, {rec['cpu_s']:.3g} s CPU, K_re(t_end) "
                     f"{rec['K_re_final']:.3f} (ETA <= {eta / 60:.3g} min)")
            else:
                echo(f"[chips ensemble] {done}/{total} {s['label']} seed {seed}: cached")
            d["runs"][seed] = rec
    return {"distinct": distinct, "settings": sets, "seeds": list(seeds)}


def _curves(runs: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(runs[0]["t"])
    return t, np.array([np.interp(t, r["t"], r["K_re"]) for r in runs])


def analyse(ens: dict) -> dict:
    """Rows for rpud.tradeoff (error = |difference of ensemble means| of K_re(t_end), its
    interval, floor and verdict) and the K_re(t) mean curves with intervals per family."""
    distinct, seeds = ens["distinct"], ens["seeds"]

    def runs_of(s):
        r = distinct[s["key"]]["runs"]
        return [r[x] for x in seeds if x in r]

    rows, series, counted = [], {}, set()
    fams = list(dict.fromkeys(s["family"] for s in ens["settings"]))
    for fam in fams:
        mem = [s for s in ens["settings"] if s["family"] == fam]
        ref = next(s for s in mem if s["reference"])
        rr = runs_of(ref)
        t, kref = _curves(rr)
        fl = E.floor(kref[:, -1])
        series[fam] = {"t": t.tolist(), "floor": {k: float(v) for k, v in fl.items()},
                       "curves": {}}
        for s in mem:
            rs = runs_of(s)
            _, k = _curves(rs)
            k = np.array([np.interp(t, r["t"], r["K_re"]) for r in rs])
            c = E.mean_ci(k)
            series[fam]["curves"][s["label"]] = {"mean": c["mean"].tolist(),
                                                 "hw": c["hw"].tolist()}
            dc = E.diff_ci(k[:, -1], kref[:, -1])
            d, hw = float(dc["diff"]), float(dc["hw"])
            if s["reference"]:                 # its own bar: the interval of its mean
                d, hw = 0.0, float(fl["ref_hw"])
            dk = distinct[s["key"]]
            # the shared default run set is charged to the call once
            fresh = 0.0 if s["key"] in counted else dk["fresh_wall_s"]
            counted.add(s["key"])
            rows.append({
                "label": s["label"], "family": fam, "value": s["value"],
                "wall_s": float(np.mean([r["wall_s"] for r in rs])),
                "cpu_s": float(np.mean([r["cpu_s"] for r in rs])),
                "error": 0.0 if s["reference"] else abs(d), "diff": d, "ci_hw": hw,
                "paired_hw": float(dc.get("paired_hw", math.nan)),
                "mean": float(c["mean"][-1]), "sd": float(c["sd"][-1]),
                "mean_hw": float(c["hw"][-1]),
                "rms_t": float(np.sqrt(np.mean((c["mean"] - kref.mean(axis=0)) ** 2))),
                "floor_sd": float(fl["sd_one_run"]), "floor_hw": float(fl["ref_hw"]),
                "resolved": (not s["reference"]) and E.resolved(d, hw, fl["ref_hw"]),
                "reference": s["reference"], "default": s["default"], "n_seeds": len(rs),
                "seeds": "/".join(str(r["seed"]) for r in rs),
                "n_chips": int(np.mean([r["n_chips"] for r in rs])),
                "metric": f"{METRIC} vs {ref['label'].split(': ', 1)[1]}",
                "runs_wall_this_call_s": fresh})
    finals = [[r["K_re_final"] for r in d["runs"].values()] for d in distinct.values()]
    allr = [r for d in distinct.values() for r in d["runs"].values()]
    cost = {"n_runs": len(allr), "wall_s": float(sum(r["wall_s"] for r in allr)),
            "cpu_s": float(sum(r["cpu_s"] for r in allr))}
    return {"rows": rows, "series": series, "seeds": seeds, "pooled_sd": E.pooled_sd(finals),
            "runs_total": cost,
            "t_end_s": float(ens["settings"][0]["sec"].t_end)}


def sweep(quick: bool = False, cache_dir=None, echo=print) -> dict:
    """Run (or read from the cache) the ensembles and analyse them: {"rows", "series", ...}."""
    res = analyse(run_ensembles(quick, cache_dir, echo=echo))
    res["ensemble"] = {"figure": "K_re(t_end)", "level": E.LEVEL, "interval": "Student t "
                       "(mean), Welch t (difference)", "seeds": res["seeds"],
                       "t_end_s": res["t_end_s"]}
    return res


def table_entry(result: dict, measured: str = "") -> dict:
    """The chips entry of rpud/accuracy_table.json from a `sweep` result (read by
    chips.accuracy)."""
    rows = result["rows"]
    fams: dict = {}
    for r in rows:
        fams.setdefault(r["family"], []).append(
            {k: r[k] for k in ("value", "diff", "ci_hw", "paired_hw", "wall_s", "cpu_s", "mean",
                               "sd", "n_seeds", "resolved", "default", "reference")})
    d = next(r for r in rows if r["default"])
    return {
        "source": (f"rpud tradeoff chips --ship ({measured}): chips.tradeoff.sweep, transport "
                   f"scene, fast bed d 0.4-0.8 mm, t_end {result['t_end_s']:g} s, prescribed "
                   f"0.3 mm / 50 Hz / 120 r/min, seeds {result['seeds']} per setting; diff = "
                   "difference of ensemble means of K_re(t_end) to the family's reference with "
                   "Welch's 95 % t half-width ci_hw; resolved only beyond the floor "
                   f"(chips/ensemble.py); {result['runs_total']['n_runs']} runs, "
                   f"{result['runs_total']['wall_s']:.0f} s wall / "
                   f"{result['runs_total']['cpu_s']:.0f} s CPU in all (cached runs included)"),
        "metric": "K_re(t_end) difference of ensemble means (mass fraction)",
        "simulated_s": result["t_end_s"], "level": E.LEVEL,
        "scatter": {"value": result["pooled_sd"], "what": "sd of one run (seed to seed) "
                    "pooled over all settings", "default_sd": d["sd"],
                    "default_mean_hw": d["mean_hw"], "seeds": result["seeds"]},
        "families": fams}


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
