"""``rpud study sweep``: one factor at a time, others at the reference (DESIGN.md s7).

Factors and levels default to :data:`rpud.studies.factors.FACTORS` (``sweep`` levels);
``--factor name=l1,l2,...`` (or ``[study.factors]`` in the config file) replaces the list:
when any factor is given, only the given factors are swept. A factor name is one of the table's
names or any dotted config key. The reference point that every sweep passes through is one case
(same resolved config, same case id), run once.

Outputs: ``sweep.csv`` (factor, level, K_re mean/std over seeds), ``k_re_curves_<factor>.png``
(K_re(t) per level), ``sweep_finals.png`` (final K_re against each factor's level) and
``sweep_effects.csv`` (per factor, the one-way ANOVA of the final K_re across its levels with the
seeds as replicates: range R of the level means, pooled within-level sd, F, dofs, p and whether
the effect is beyond the seed scatter, :func:`rpud.studies.analysis.one_way_anova`; also
``summary.json["effects"]``).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import analysis as A
from . import factors as F
from .cases import Case, run_cases
from .common import figure, finals, finish, mean_curve, payloads, prepare_study_dir, save, write_csv, write_manifest

KIND = "sweep"
EFFECTS_HEADER = ["factor", "levels", "n", "R", "sd_within", "F", "dof_between", "dof_within", "p",
                  "alpha", "beyond_scatter", "reason"]


def plan(factor_levels: dict[str, tuple[float, ...]] | None) -> dict[str, tuple[float, ...]]:
    if factor_levels:
        for name in factor_levels:
            F.key_of(name)
        return {k: tuple(v) for k, v in factor_levels.items()}
    return {n: f.sweep for n, f in F.FACTORS.items()}


def make_cases(levels: dict[str, tuple[float, ...]], seeds: int) -> list[Case]:
    return [Case.make(f"{name}={v:g} seed {s}", F.factor_overrides({name: v}), s, factor=name, level=v, rep=s)
            for name, lv in levels.items() for v in lv for s in range(1, seeds + 1)]


def _fmt(name, v):
    return F.FACTORS[name].fmt(v) if name in F.FACTORS else f"{v:g}"


def check_args(seeds: int, factor_levels: dict | None) -> None:
    if seeds < 1:
        raise ValueError(f"--seeds {seeds}: must be >= 1")
    plan(factor_levels)


def run(runner, out: Path, *, seeds: int = 3, factor_levels: dict | None = None,
        executor: str = "local", workers: int | None = None, scheduler: str | None = None,
        force: bool = False, progress: bool | None = None, echo=print) -> dict:
    check_args(seeds, factor_levels)
    levels = plan(factor_levels)
    spec = {"seeds": seeds, "levels": {k: list(v) for k, v in levels.items()}}
    out = Path(out)
    prepare_study_dir(out, KIND, spec, force)
    cases = make_cases(levels, seeds)
    ids = [runner.case_id(c) for c in cases]
    write_manifest(out, KIND, spec, cases, ids)
    rep = run_cases(cases, runner, out, executor=executor, workers=workers, scheduler=scheduler,
                    force=force, progress=progress, label=KIND, echo=echo)
    plt = figure()
    rows, table, figs = [], {}, []
    fin_fig, fin_axes = plt.subplots(1, len(levels), figsize=(3.2 * len(levels), 3), squeeze=False)
    for (name, lv), fax in zip(levels.items(), fin_axes[0]):
        fig, ax = plt.subplots(figsize=(6, 4))
        table[name] = []
        means, sds = [], []
        for v in lv:
            idx = [i for i, c in enumerate(cases) if c.tags["factor"] == name and c.tags["level"] == v]
            ys = finals(rep, idx)
            t, mu, sd = mean_curve(payloads(rep, idx))
            if t.size:
                ax.plot(t, mu, label=_fmt(name, v))
                ax.fill_between(t, mu - sd, mu + sd, alpha=0.2)
            m = float(np.mean(ys)) if ys else float("nan")
            s = A.seed_sd(ys) if ys else float("nan")
            means.append(m)
            sds.append(s)
            table[name].append({"level": v, "n": len(ys), "mean": m, "std": s, "seeds": ys})
            rows.append([name, v, len(ys), m if ys else "", s if ys else "", ";".join(f"{y:.6g}" for y in ys)])
        ax.set_xlabel("t (s)")
        ax.set_ylabel("K_re")
        label = F.FACTORS[name].label if name in F.FACTORS else name
        ax.set_title(f"sweep of {label}, others at the reference")
        ax.legend()
        figs.append(save(fig, out / f"k_re_curves_{name.replace('.', '_')}.png").name)
        fax.errorbar(lv, means, yerr=sds, fmt="o-", capsize=3)
        fax.set_xlabel(f"{label} ({F.FACTORS[name].unit})" if name in F.FACTORS else name)
        fax.set_ylabel("final K_re")
    figs.append(save(fin_fig, out / "sweep_finals.png").name)
    write_csv(out / "sweep.csv", ["factor", "level", "n_ok", "K_re_mean", "K_re_std", "K_re_seeds"], rows)
    effects = factor_effects(table)
    write_effects_csv(out / "sweep_effects.csv", effects)
    return finish(out, KIND, spec, rep, cases, {"K_re_final": table, "effects": effects, "figures": figs})


def factor_effects(table: dict[str, list[dict]], alpha: float = A.ALPHA) -> dict[str, dict]:
    """Per swept factor, the one-way ANOVA of the seeds' final K_re across its levels."""
    return {name: A.one_way_anova([r["seeds"] for r in rows], alpha,
                                  labels=[_fmt(name, r["level"]) for r in rows]).to_dict()
            for name, rows in table.items()}


def write_effects_csv(path: Path, effects: dict[str, dict]) -> Path:
    return write_csv(path, EFFECTS_HEADER, [
        [name, len(e["labels"]), ";".join(map(str, e["n"])), e["R"], e["sd_within"], e["F"],
         e["dof_between"], e["dof_within"], e["p"], e["alpha"], A.verdict_word(e["beyond_scatter"]),
         e["reason"]] for name, e in effects.items()])
