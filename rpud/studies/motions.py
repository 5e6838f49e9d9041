"""``rpud study motions``: rotary + impact vs impact only vs rotary only (DESIGN.md s7).

Same scene, same packing seeds; "impact only" zeroes the speed, "rotary only" zeroes the
impact amplitude (:data:`rpud.studies.factors.MOTIONS`), everything else at the study
reference. Outputs: ``motions.csv`` (final K_re per motion: mean, std, min, max over seeds, and
every seed), ``k_re_curves_motions.png`` (mean K_re(t) with a +-1 std band per motion).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import factors as F
from .cases import Case, run_cases
from .common import figure, finals, finish, mean_curve, payloads, prepare_study_dir, save, write_csv, write_manifest

KIND = "motions"


def make_cases(seeds: int) -> list[Case]:
    return [Case.make(f"{m} seed {s}", F.factor_overrides(zeroed), s, motion=m, rep=s)
            for m, zeroed in F.MOTIONS.items() for s in range(1, seeds + 1)]


def check_args(seeds: int, factor_levels: dict | None) -> None:
    if factor_levels:
        raise ValueError("--factor: the motions study has fixed motions (rotary+impact, impact only, "
                         "rotary only); use --set to move the reference point")
    if seeds < 1:
        raise ValueError(f"--seeds {seeds}: must be >= 1")


def run(runner, out: Path, *, seeds: int = 3, factor_levels: dict | None = None,
        executor: str = "local", workers: int | None = None, scheduler: str | None = None,
        force: bool = False, progress: bool | None = None, echo=print) -> dict:
    check_args(seeds, factor_levels)
    spec = {"seeds": seeds, "motions": {m: dict(z) for m, z in F.MOTIONS.items()}}
    out = Path(out)
    prepare_study_dir(out, KIND, spec, force)
    cases = make_cases(seeds)
    ids = [runner.case_id(c) for c in cases]
    write_manifest(out, KIND, spec, cases, ids)
    rep = run_cases(cases, runner, out, executor=executor, workers=workers, scheduler=scheduler,
                    force=force, progress=progress, label=KIND, echo=echo)
    rows, table = [], {}
    plt = figure()
    fig, ax = plt.subplots(figsize=(6, 4))
    for m in F.MOTIONS:
        idx = [i for i, c in enumerate(cases) if c.tags["motion"] == m]
        ys = finals(rep, idx)
        t, mu, sd = mean_curve(payloads(rep, idx))
        if t.size:
            ax.plot(t, mu, label=m)
            ax.fill_between(t, mu - sd, mu + sd, alpha=0.2)
        stats = ({"mean": float(np.mean(ys)), "std": float(np.std(ys)), "min": float(np.min(ys)),
                  "max": float(np.max(ys)), "n": len(ys), "seeds": ys} if ys else {"n": 0, "seeds": []})
        table[m] = stats
        rows.append([m, len(ys)] + ([stats["mean"], stats["std"], stats["min"], stats["max"]] if ys else [""] * 4)
                    + [";".join(f"{y:.6g}" for y in ys)])
    write_csv(out / "motions.csv", ["motion", "n_ok", "K_re_mean", "K_re_std", "K_re_min", "K_re_max",
                                    "K_re_seeds"], rows)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("K_re (mass fraction above z_d)")
    ax.set_title(f"Tool motions, mean +- std over {seeds} packing seeds")
    ax.legend()
    save(fig, out / "k_re_curves_motions.png")
    return finish(out, KIND, spec, rep, cases, {"K_re_final": table,
                                                "figures": ["k_re_curves_motions.png"]})
