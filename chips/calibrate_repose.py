"""The repose calibration driver: `chips.repose.calibrate`'s search run on DEM pours of the
`repose` scene (`chips.scenes.repose.pour`), with an evaluation log to resume from, several
packings per evaluation and pours side by side in worker processes (`calibrate`).

An evaluation of (mu_s, mu_r) is K pours with the packing seeds chips.seed, ..., +K-1; its angle
and uncertainty are `evaluation_stats` (the fit errors of the mean and the standard error of
the heap-to-heap scatter). Used by `rpud calibrate repose` (rpud/calibrate.py); the search and
the heap fit themselves are `chips.repose`, the pour is the scene's.
"""
from __future__ import annotations

import hashlib
import json
import math
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import repose as RP
from .scenes.repose import DOMAINS, pour, run_key

if TYPE_CHECKING:
    from .params import Repose

__all__ = ["DOMAINS", "calibrate", "evaluation_stats", "heap_chips", "run_key"]


def heap_chips(sec) -> int:
    """Chips of the whole heap a pour of the `chips.repose` section `sec` stands for: n_chips
    times the mirror copies of its symmetry domain (DOMAINS)."""
    return int(sec.n_chips * DOMAINS[sec.domain][1])


def _pour_id(mu_s, mu_r, seed) -> tuple[str, str, int]:
    """A pour of the search: its frictions (as their exact repr) and packing seed."""
    return repr(float(mu_s)), repr(float(mu_r)), int(seed)


def _read_log(log_path: Path, key: str, seed: int) -> dict:
    """The finished pours of an evaluation log (JSON lines) with this run key, by `_pour_id`
    (entries without a seed are of the packing `seed`)."""
    done = {}
    if log_path.exists():
        for line in log_path.read_text().splitlines():
            if not line.strip():
                continue
            e = json.loads(line)
            if e.get("run_key") == key:
                done[_pour_id(e["static_friction"], e["rolling_friction"],
                              e.get("seed", seed))] = e
    return done


def _own_checkpoint(checkpoint, p) -> Path | None:
    """The checkpoint file of one pour `p` of a parallel search: CHECKPOINT.<hash>.npz."""
    if checkpoint is None:
        return None
    h = hashlib.sha1(repr(p).encode()).hexdigest()[:10]
    return Path(checkpoint).with_suffix(f".{h}.npz")


def _log_entry(key, sec, mu_s, mu_r, seed, out) -> dict:
    fit = out["fit"]
    return {"run_key": key, "static_friction": float(mu_s), "rolling_friction": float(mu_r),
            "seed": int(seed), "angle_deg": fit.angle_deg, "sigma_deg": fit.sigma_deg,
            "left_deg": fit.left_deg, "right_deg": fit.right_deg,
            "wall_s": out["summary"]["wall_s"], "shape": sec.shape}


def _parallel_pour(job):
    """One pour in a worker process of `calibrate(jobs > 1)`; returns its log entry. Progress
    goes to stderr, tagged with the pour's frictions and seed."""
    params, sec, cc, key, checkpoint, interval, verbose = job
    tag = f"mu_s={cc.friction:.4g} mu_r={cc.rolling_friction:.4g} seed {params.seed}"
    last = [-1.0]

    def prog(frac, msg):
        if verbose and frac - last[0] >= 0.01:
            last[0] = frac
            print(f"  [{frac * 100:5.1f} %] pour ({tag}): {msg}", file=sys.stderr, flush=True)

    out = pour(params, sec, cc, progress=prog, checkpoint=checkpoint,
               checkpoint_interval=interval)
    return _log_entry(key, sec, cc.friction, cc.rolling_friction, params.seed, out)


def evaluation_stats(angles, sigmas) -> tuple[float, float]:
    """Angle and uncertainty of one calibration evaluation made of K pours (packings): the mean
    angle, and sqrt(sum sigma_i^2 / K^2 + s^2 / K) - the fit errors of the mean plus the
    standard error of the heap-to-heap scatter (s: sample standard deviation of the K angles;
    K = 1: the pour's own fit)."""
    a = np.asarray(angles, float)
    sg = np.asarray(sigmas, float)
    k = a.size
    if k == 1:
        return float(a[0]), float(sg[0])
    return float(a.mean()), float(math.sqrt(np.sum(sg ** 2) / k ** 2 + a.var(ddof=1) / k))


def calibrate(params, sec: Repose, target_deg: float = 41.5, *, method: str = "rolling",
              max_iter: int = 8, tol_deg: float = 0.5, bounds=None, progress=None,
              log_path=None, checkpoint=None, checkpoint_interval: int = 20000,
              jobs: int = 1, seeds: int = 1, executor=None):
    """`chips.repose.calibrate` on DEM pours: response(mu_s, mu_r) pours a heap with those
    chip-chip frictions (the same packing seeds every time, so the search sees the friction
    and not the packing) and returns its angle and uncertainty.

    seeds K > 1: an evaluation is K pours with the packing seeds chips.seed, +1, ..., +K-1, its
    angle their mean, its uncertainty `evaluation_stats` (the heap-to-heap scatter counted: it
    is larger than one fit's error, docs/chips_transport.md s5).

    Resume: with `log_path` every finished pour is appended to that JSON-lines file (run key,
    mu_s, mu_r, seed, angle, sigma, wall time); a later call with the same file and the same
    run key (`run_key`: every other setting equal) takes finished pours from it instead of
    pouring again (the result's message then says how many, naming the log file - by its name
    only, so that a fragment written from it records no machine's path). The pours are
    deterministic for a seed and the search is a deterministic function of its evaluations,
    so an interrupted calibration continues where it stopped and ends with the same result. With `checkpoint` (a .npz path) each pour also checkpoints
    itself every `checkpoint_interval` steps (`pour`), so the pour that was interrupted
    continues from its last checkpoint too.

    jobs > 1: the pours known to be needed are poured at the same time in `jobs` processes:
    first the 2K pours of both bracket ends (`chips.repose.bracket_ends`; the 1-D methods pour
    both ends first whatever they give), then the K pours of each evaluation. Each of these
    pours checkpoints into its own file CHECKPOINT.<hash of its frictions and seed>.npz (a
    resumed search that pours it alone continues from that file). The search itself is
    unchanged, and so is its result. `executor`: a concurrent.futures executor to use instead
    (default: processes, spawned)."""
    for name, val in (("jobs", jobs), ("seeds", seeds)):
        if not (isinstance(val, (int, np.integer)) and val >= 1):
            raise ValueError(f"{name} = {val!r}: allowed: integer >= 1")
    cc = params.chip_chip
    key = run_key(params, sec)
    seed_list = [int(params.seed) + i for i in range(seeds)]

    done = {}
    if log_path is not None:
        log_path = Path(log_path)
        done = _read_log(log_path, key, params.seed)
    from_log = set(done)
    used_log = set()
    n_poured = [0]

    def record(p, e):
        if log_path is not None:
            log_path.parent.mkdir(parents=True, exist_ok=True)
            with open(log_path, "a") as fh:
                fh.write(json.dumps(e) + "\n")
        done[p] = e
        n_poured[0] += 1

    def pour_all(points):
        """Pour the missing ones of `points` ((mu_s, mu_r, seed) each)."""
        todo = [_pour_id(*p) for p in points if _pour_id(*p) not in done]
        if jobs > 1 and len(todo) > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor
            if progress is not None:
                progress(min(1.0, n_poured[0] / (max_iter * seeds)),
                         f"{len(todo)} pours in {min(jobs, len(todo))} processes: "
                         + ", ".join(f"(mu_s={float(a):.4g} mu_r={float(b):.4g} seed {s})"
                                     for a, b, s in todo))
            work = [(replace(params, seed=s), sec,
                     replace(cc, friction=float(a), rolling_friction=float(b)), key,
                     _own_checkpoint(checkpoint, (a, b, s)), checkpoint_interval,
                     progress is not None)
                    for a, b, s in todo]
            ex = executor or ProcessPoolExecutor(
                max_workers=min(jobs, len(todo)), mp_context=multiprocessing.get_context("spawn"))
            try:
                for p, e in zip(todo, ex.map(_parallel_pour, work)):
                    record(p, e)
            finally:
                if executor is None:
                    ex.shutdown()
            return
        for a, b, s in todo:
            i = n_poured[0]

            def pour_progress(frac, msg, a=a, b=b, s=s, i=i):
                progress(min(1.0, (i + frac) / (max_iter * seeds)), f"pour {i + 1} "
                         f"(mu_s={float(a):.4g} mu_r={float(b):.4g} seed {s}): {msg}")

            own = _own_checkpoint(checkpoint, (a, b, s))
            out = pour(replace(params, seed=s), sec,
                       replace(cc, friction=float(a), rolling_friction=float(b)),
                       progress=pour_progress if progress is not None else None,
                       checkpoint=own if own is not None and own.exists() else checkpoint,
                       checkpoint_interval=checkpoint_interval)
            record((a, b, s), _log_entry(key, sec, a, b, s, out))

    if jobs > 1:
        pour_all([(a, b, s) for a, b in RP.bracket_ends(method, bounds, cc.friction,
                                                        cc.rolling_friction)
                  for s in seed_list])

    def response(mu_s, mu_r):
        pts = [_pour_id(mu_s, mu_r, s) for s in seed_list]
        pour_all(pts)
        used_log.update(p for p in pts if p in from_log)
        es = [done[p] for p in pts]
        return evaluation_stats([e["angle_deg"] for e in es], [e["sigma_deg"] for e in es])

    res = RP.calibrate(response, target_deg, method=method, bounds=bounds,
                       static_friction=cc.friction, rolling_friction=cc.rolling_friction,
                       max_iter=max_iter, tol_deg=tol_deg, progress=progress)
    if used_log:
        res = replace(res, message=f"{res.message} ({len(used_log)} of "
                      f"{res.n_evals * seeds} pours taken from {log_path.name})")
    return res
