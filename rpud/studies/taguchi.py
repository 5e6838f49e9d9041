"""``rpud study taguchi``: the L27(3^13) study of five factors at three levels (DESIGN.md s7).

Cases: the 27 runs of :func:`rpud.studies.design.l27` with the factors on the columns of
:data:`rpud.studies.design.COLUMNS`, each with ``seeds`` packing seeds (default 3), plus a
confirmation run (``seeds`` seeds) at the predicted optimum. The response is K_re at t_end.

Outputs (study folder): ``taguchi_runs.csv`` (the array with levels, per-seed K_re, mean, std,
S/N), ``taguchi_range.csv`` (K1..K3, R, rank, best level; for the means and the S/N),
``taguchi_anova.csv`` (SS, dof, MS, F, percent, pooled, then p of F and beyond_scatter, p <
0.05 against the pooled error = empty columns + pooled terms + seed scatter, see
:func:`rpud.studies.analysis._term_p`; for the means and the S/N),
``taguchi_confirmation.csv`` (predicted vs simulated), ``main_effects.png`` (means and S/N),
``k_re_curves_taguchi.png`` (K_re(t) averaged at each level of each factor), ``report.md``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import analysis as A
from . import design as D
from . import factors as F
from .cases import Case, run_cases
from .common import (figure, finish, mean_curve, payloads, prepare_study_dir, save, table_markdown,
                     write_csv, write_manifest)

KIND = "taguchi"


def letters() -> dict[str, str]:
    return dict(zip("ABCDE", F.TAGUCHI_ORDER))


def levels_table(overrides: dict[str, tuple[float, ...]] | None = None) -> dict[str, tuple[float, ...]]:
    lv = {n: F.FACTORS[n].taguchi for n in F.TAGUCHI_ORDER}
    for name, vals in (overrides or {}).items():
        if name not in lv:
            raise ValueError(f"--factor {name}: the Taguchi study has the factors "
                             f"{', '.join(F.TAGUCHI_ORDER)}")
        if len(vals) != 3:
            raise ValueError(f"--factor {name}={','.join(map(str, vals))}: the L27 needs exactly 3 "
                             f"levels, got {len(vals)}")
        lv[name] = tuple(vals)
    return lv


def run_values(levels: dict[str, tuple[float, ...]]) -> list[dict[str, float]]:
    arr = D.l27()
    out = []
    for i in range(27):
        out.append({name: levels[name][arr[i, D.COLUMNS[letter] - 1]] for letter, name in letters().items()})
    return out


def make_cases(levels, seeds: int) -> list[Case]:
    cases = []
    for i, vals in enumerate(run_values(levels)):
        for s in range(1, seeds + 1):
            cases.append(Case.make(f"L27 run {i + 1} seed {s}", F.factor_overrides(vals), s, run=i, rep=s))
    return cases


def analyse(arr, y_runs: list[list[float]], sn_floor: float, pool_f: float):
    cols = {name: D.COLUMNS[letter] for letter, name in letters().items()}
    inter = {(letters()[p], letters()[q]): c for (p, q), c in D.interaction_map().items()}
    means = np.array([np.mean(v) for v in y_runs])
    sn, floored = [], []
    for i, v in enumerate(y_runs):
        s, nf = A.sn_larger_is_better(v, sn_floor)
        sn.append(s)
        if nf:
            floored.append(i + 1)
    sn = np.array(sn)
    rng_mean = A.range_analysis(arr, cols, means)
    rng_sn = A.range_analysis(arr, cols, sn)
    an_mean = A.anova(arr, cols, [np.asarray(v) for v in y_runs], inter, pool_f=pool_f)
    an_sn = A.anova(arr, cols, [np.array([s]) for s in sn], inter, pool_f=pool_f)
    return cols, means, sn, floored, rng_mean, rng_sn, an_mean, an_sn


def check_args(seeds: int, factor_levels: dict | None) -> None:
    if seeds < 1:
        raise ValueError(f"--seeds {seeds}: must be >= 1")
    levels_table(factor_levels)


def run(runner, out: Path, *, seeds: int = 3, factor_levels: dict | None = None,
        executor: str = "local", workers: int | None = None, scheduler: str | None = None,
        force: bool = False, progress: bool | None = None, echo=print,
        sn_floor: float = A.SN_FLOOR, pool_f: float = 2.0, confirm: bool = True) -> dict:
    check_args(seeds, factor_levels)
    D.check_assignment()
    levels = levels_table(factor_levels)
    spec = {"seeds": seeds, "levels": {k: list(v) for k, v in levels.items()},
            "columns": {letters()[k]: v for k, v in D.COLUMNS.items()},
            "sn_floor": sn_floor, "pool_f": pool_f}
    out = Path(out)
    prepare_study_dir(out, KIND, spec, force)
    cases = make_cases(levels, seeds)
    ids = [runner.case_id(c) for c in cases]
    write_manifest(out, KIND, spec, cases, ids)
    rep = run_cases(cases, runner, out, executor=executor, workers=workers, scheduler=scheduler,
                    force=force, progress=progress, label=KIND, echo=echo)
    arr = D.l27()
    y_runs = [[] for _ in range(27)]
    for c, cid in zip(cases, ids):
        o = rep.outcomes[cid]
        if o.ok:
            y_runs[c.tags["run"]].append(float(o.payload["K_re_final"]))
    missing = [i + 1 for i, v in enumerate(y_runs) if not v]
    body: dict = {"levels": spec["levels"], "columns": spec["columns"],
                  "interactions_kept": [f"{letters()[p]} x {letters()[q]}" for p, q in D.INTERACTIONS],
                  "empty_columns": D.empty_columns(), "warnings": []}
    if missing:
        body["warnings"].append(f"L27 runs {missing} have no successful seed: the orthogonal "
                                "analysis needs all 27; rerun the study after fixing the failures")
        body["analysis"] = None
        write_csv(out / "taguchi_runs.csv", ["run"] + list(F.TAGUCHI_ORDER) + ["n_ok", "K_re_mean"],
                  [[i + 1] + [vals[n] for n in F.TAGUCHI_ORDER] + [len(y_runs[i]),
                   float(np.mean(y_runs[i])) if y_runs[i] else ""] for i, vals in enumerate(run_values(levels))])
        return finish(out, KIND, spec, rep, cases, body)
    cols, means, sn, floored, rng_mean, rng_sn, an_mean, an_sn = analyse(arr, y_runs, sn_floor, pool_f)
    if floored:
        body["warnings"].append(f"S/N: K_re < {sn_floor:g} raised to the floor {sn_floor:g} in runs "
                                f"{floored} (K_re = 0 would give S/N = -inf)")
    body["notes"] = [f"K_re ANOVA: {n}" for n in an_mean.notes] + [f"S/N ANOVA: {n}" for n in an_sn.notes]
    # tables
    rv = run_values(levels)
    write_csv(out / "taguchi_runs.csv",
              ["run"] + [f"col{D.COLUMNS[l]}_{n}" for l, n in letters().items()]
              + [f"K_re_seed{s}" for s in range(1, seeds + 1)] + ["K_re_mean", "K_re_std", "SN_dB"],
              [[i + 1] + [rv[i][n] for n in F.TAGUCHI_ORDER]
               + [y_runs[i][s] if s < len(y_runs[i]) else "" for s in range(seeds)]
               + [float(means[i]), A.seed_sd(y_runs[i]), float(sn[i])] for i in range(27)])
    rng_header = ["response", "factor", "K1", "K2", "K3", "R", "rank", "best_level"]
    rng_rows = [[resp, r.factor, *r.K, r.R, r.rank, F.FACTORS[r.factor].fmt(levels[r.factor][r.best_level])]
                for resp, rows in (("K_re mean", rng_mean), ("S/N dB", rng_sn)) for r in rows]
    write_csv(out / "taguchi_range.csv", rng_header, rng_rows)
    an_header = ["response", "term", "SS", "dof", "MS", "F", "percent", "percent_pure", "pooled",
                 "p", "beyond_scatter"]
    an_rows = []
    for resp, a in (("K_re", an_mean), ("S/N dB", an_sn)):
        an_rows += [[resp, r.term, r.ss, r.dof, r.ms, r.F, r.percent, r.percent_pure, r.pooled,
                     "" if r.pooled else r.p, r.beyond_scatter] for r in a.rows]
        an_rows.append([resp, "error (pooled)", a.ss_error, a.dof_error, a.ms_error, "",
                        100.0 * a.ss_error / a.ss_total if a.ss_total else 0.0, "", "", "", ""])
        an_rows.append([resp, "total", a.ss_total, a.dof_total, "", "", 100.0, "", "", "", ""])
    write_csv(out / "taguchi_anova.csv", an_header, an_rows)
    # prediction and confirmation
    pooled_mean = {r.term for r in an_mean.rows if r.pooled}
    pooled_sn = {r.term for r in an_sn.rows if r.pooled}
    grand = float(means.mean())
    pred = A.predict_optimum(rng_mean, grand, exclude=pooled_mean)
    pred_sn = A.predict_optimum(rng_sn, float(sn.mean()), exclude=pooled_sn)
    best = {r.factor: levels[r.factor][r.best_level] for r in rng_mean}
    # a pooled (not significant) factor's level does not enter the prediction; it is still set
    # to its best observed level in the confirmation run (any level would do)
    conf: dict = {"best_levels": best, "predicted_K_re": pred, "predicted_SN_dB": pred_sn,
                  "pooled_factors": sorted(pooled_mean & set(best)),
                  "factors_in_prediction": [r.factor for r in rng_mean if r.factor not in pooled_mean]}
    if pred > 1.0:
        body["warnings"].append(f"the additive model predicts K_re = {pred:.3g} > 1 at the optimum "
                                "(K_re is a fraction): the effects are not additive near saturation")
    if confirm:
        ccases = [Case.make(f"confirmation seed {s}", F.factor_overrides(best), s, confirmation=True, rep=s)
                  for s in range(1, seeds + 1)]
        crep = run_cases(ccases, runner, out, executor=executor, workers=workers, scheduler=scheduler,
                         force=force, progress=progress, label=f"{KIND} confirmation", echo=echo)
        ys = [float(crep.outcomes[i].payload["K_re_final"]) for i in crep.ids if crep.outcomes[i].ok]
        conf["simulated_K_re_seeds"] = ys
        conf["confirmation_case_ids"] = crep.ids
        if ys:
            conf["simulated_K_re"] = float(np.mean(ys))
            conf["simulated_SN_dB"] = A.sn_larger_is_better(ys, sn_floor)[0]
            conf["error_K_re"] = conf["simulated_K_re"] - pred
            in_array = any(all(rv[i][n] == best[n] for n in best) for i in range(27))
            conf["optimum_is_an_array_run"] = in_array
        else:
            body["warnings"].append("the confirmation run failed for every seed")
        rep.ran += crep.ran
        rep.cached += crep.cached
        rep.failed += crep.failed
        rep.outcomes.update(crep.outcomes)
        write_csv(out / "taguchi_confirmation.csv", ["quantity", "predicted", "simulated"],
                  [["K_re", pred, conf.get("simulated_K_re", "")],
                   ["S/N dB", pred_sn, conf.get("simulated_SN_dB", "")]])
    body["analysis"] = {
        "grand_mean_K_re": grand, "grand_mean_SN_dB": float(sn.mean()),
        "range_mean": [vars(r) for r in rng_mean], "range_sn": [vars(r) for r in rng_sn],
        "anova_mean": _anova_dict(an_mean), "anova_sn": _anova_dict(an_sn),
        "confirmation": conf}
    figs = [main_effects_figure(levels, rng_mean, rng_sn, grand, float(sn.mean()), out / "main_effects.png"),
            curves_figure(levels, cases, ids, rep, out / "k_re_curves_taguchi.png")]
    body["figures"] = [p.name for p in figs if p]
    _report_md(out, rng_header, rng_rows, an_header, an_rows, conf, body)
    return finish(out, KIND, spec, rep, cases, body)


def _anova_dict(a: A.Anova) -> dict:
    return {"rows": [vars(r) for r in a.rows], "ss_error": a.ss_error, "dof_error": a.dof_error,
            "ms_error": a.ms_error, "ss_total": a.ss_total, "dof_total": a.dof_total,
            "n_obs": a.n_obs, "replicates": a.replicates, "notes": a.notes}


def main_effects_figure(levels, rng_mean, rng_sn, grand, grand_sn, path: Path) -> Path:
    plt = figure()
    fig, axes = plt.subplots(2, 5, figsize=(15, 6.5), sharey="row", constrained_layout=True)
    for row, (rows, g, ylab) in enumerate(((rng_mean, grand, "mean K_re"), (rng_sn, grand_sn, "S/N (dB)"))):
        for ax, r in zip(axes[row], rows):
            f = F.FACTORS[r.factor]
            scale = 1e3 if f.name == "amplitude" else 1.0
            x = [v * scale for v in levels[r.factor]]
            ax.plot(x, r.K, "o-")
            ax.set_xticks(x)
            ax.set_xticklabels([f"{v:g}" for v in x])
            ax.set_xlabel(f"{f.label} ({'mm' if scale != 1.0 else f.unit})", fontsize=9)
            ax.axhline(g, color="0.6", ls="--", lw=0.8)
            R = r.R if r.R > 1e-9 * max(1e-300, max(abs(k) for k in r.K)) else 0.0
            ax.set_title(f"R = {R:.3g}, rank {r.rank}", fontsize=9)
            if ax is axes[row][0]:
                ax.set_ylabel(ylab)
    fig.suptitle("Taguchi L27: main effects (larger is better)")
    return save(fig, path)


def curves_figure(levels, cases, ids, rep, path: Path) -> Path | None:
    plt = figure()
    arr = D.l27()
    fig, axes = plt.subplots(1, 5, figsize=(16, 3.5), sharey=True)
    drew = False
    for ax, (letter, name) in zip(axes, letters().items()):
        col = D.COLUMNS[letter] - 1
        for lv in range(3):
            idx = [k for k, c in enumerate(cases) if arr[c.tags["run"], col] == lv]
            t, m, s = mean_curve(payloads(rep, idx))
            if t.size:
                drew = True
                ax.plot(t, m, label=F.FACTORS[name].fmt(levels[name][lv]))
                ax.fill_between(t, m - s, m + s, alpha=0.15)
        ax.set_title(F.FACTORS[name].label, fontsize=9)
        ax.set_xlabel("t (s)")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("K_re (mean over runs at the level)")
    if not drew:
        plt.close(fig)
        return None
    return save(fig, path)


def _report_md(out, rng_header, rng_rows, an_header, an_rows, conf, body) -> None:
    from ..io import atomic_write_text
    cols = ", ".join(f"{k} on column {v}" for k, v in body["columns"].items())
    txt = [f"# Taguchi L27 study", "", f"Columns: {cols}; kept interactions "
           f"{', '.join(body['interactions_kept'])}; empty columns {body['empty_columns']}.", "",
           "## Range analysis", "", table_markdown(rng_header, rng_rows), "",
           "## ANOVA", "", table_markdown(an_header, an_rows), "",
           "## Confirmation at the predicted optimum", "",
           "best levels: " + ", ".join(f"{k} = {F.FACTORS[k].fmt(v)}" for k, v in conf["best_levels"].items()),
           "", f"not significant (pooled; their level does not enter the prediction): "
           f"{', '.join(conf['pooled_factors']) or 'none'}", "",
           f"predicted K_re = {conf['predicted_K_re']:.4g}, simulated K_re = "
           f"{conf.get('simulated_K_re', float('nan')):.4g}", ""]
    if body.get("notes"):
        txt += ["## Notes", ""] + [f"- {n}" for n in body["notes"]] + [""]
    if body["warnings"]:
        txt += ["## Warnings", ""] + [f"- {w}" for w in body["warnings"]]
    atomic_write_text(out / "report.md", "\n".join(txt) + "\n")
