"""``rpud study motions``: rotary + impact vs impact only vs rotary only (DESIGN.md s7).

Same scene, same packing seeds; "impact only" zeroes the speed, "rotary only" zeroes the
impact amplitude (:data:`rpud.studies.factors.MOTIONS`), everything else at the study
reference. Outputs: ``motions.csv`` (final K_re per motion: mean, std, min, max over seeds, and
every seed), ``k_re_curves_motions.png`` (mean K_re(t) with a +-1 std band per motion),
``motions_effects.csv`` (are the motions' final K_re apart beyond the seed scatter? the one-way
ANOVA over the three motions and the three pairwise differences +- Welch SE with their p,
:func:`rpud.studies.analysis.one_way_anova`, :func:`~rpud.studies.analysis.welch_pair`; also
``summary.json["effects"]``).
``tool_motion = "history"`` (``--tool-motion history``) puts the impact stage's sampled tool
history on the two vibrating motions instead of the prescribed sinusoid (:data:`TOOL_MOTIONS`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import analysis as A
from . import factors as F
from .cases import Case, run_cases
from .common import figure, finals, finish, mean_curve, payloads, prepare_study_dir, save, write_csv, write_manifest

KIND = "motions"

#: the pairwise comparisons of the effects table (a - b)
PAIRS = (("rotary+impact", "impact only"), ("rotary+impact", "rotary only"), ("impact only", "rotary only"))
EFFECTS_HEADER = ["comparison", "test", "n", "effect", "effect_se", "sd_within", "statistic", "dof_1",
                  "dof_2", "p", "alpha", "beyond_scatter", "reason"]


#: --tool-motion: the axial tool motion of the two motions that vibrate
TOOL_MOTIONS = {
    "sinusoid": "the prescribed sinusoid (chips.tool.amplitude, chips.tool.frequency)",
    "history": "the impact stage's sampled z_tool(t) (chips.tool.source = 'coupled_axial', "
               "motion_shape = 'history'; the pipeline solves transducer -> impact first); the "
               "speed stays chips.tool.speed_rpm",
}
#: the overrides that put the impact stage's history on the tool (rpud.stages couples chips to
#: impact only; the rotation stays prescribed so the motions differ in the axial motion alone)
HISTORY = {"chips.tool.source": "coupled_axial", "chips.tool.motion_shape": "history"}


def make_cases(seeds: int, tool_motion: str = "sinusoid") -> list[Case]:
    """Every motion x seed. With ``tool_motion = "history"`` the vibrating motions (amplitude
    not zeroed) take the impact stage's history; "rotary only" has no axial motion either way
    (amplitude 0, prescribed), so it is the same case as in the sinusoid study."""
    if tool_motion not in TOOL_MOTIONS:
        raise ValueError(f"--tool-motion {tool_motion!r}: allowed: {', '.join(TOOL_MOTIONS)}")
    out = []
    for m, zeroed in F.MOTIONS.items():
        ov = F.factor_overrides(zeroed)
        if tool_motion == "history" and "amplitude" not in zeroed:
            ov.update(HISTORY)
        out += [Case.make(f"{m} seed {s}", ov, s, motion=m, rep=s) for s in range(1, seeds + 1)]
    return out


def check_args(seeds: int, factor_levels: dict | None) -> None:
    if factor_levels:
        raise ValueError("--factor: the motions study has fixed motions (rotary+impact, impact only, "
                         "rotary only); use --set to move the reference point")
    if seeds < 1:
        raise ValueError(f"--seeds {seeds}: must be >= 1")


def run(runner, out: Path, *, seeds: int = 3, factor_levels: dict | None = None,
        executor: str = "local", workers: int | None = None, scheduler: str | None = None,
        force: bool = False, progress: bool | None = None, echo=print,
        tool_motion: str = "sinusoid") -> dict:
    check_args(seeds, factor_levels)
    spec = {"seeds": seeds, "motions": {m: dict(z) for m, z in F.MOTIONS.items()}}
    if tool_motion != "sinusoid":      # the sinusoid study's spec (and folder) stay as before
        spec["tool_motion"] = tool_motion
    out = Path(out)
    cases = make_cases(seeds, tool_motion)
    prepare_study_dir(out, KIND, spec, force)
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
        stats = ({"mean": float(np.mean(ys)), "std": A.seed_sd(ys), "min": float(np.min(ys)),
                  "max": float(np.max(ys)), "n": len(ys), "seeds": ys} if ys else {"n": 0, "seeds": []})
        table[m] = stats
        rows.append([m, len(ys)] + ([stats["mean"], stats["std"], stats["min"], stats["max"]] if ys else [""] * 4)
                    + [";".join(f"{y:.6g}" for y in ys)])
    write_csv(out / "motions.csv", ["motion", "n_ok", "K_re_mean", "K_re_std", "K_re_min", "K_re_max",
                                    "K_re_seeds"], rows)
    effects = motion_effects({m: table[m]["seeds"] for m in F.MOTIONS})
    write_effects_csv(out / "motions_effects.csv", effects)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("K_re (mass fraction above z_d)")
    ax.set_title(f"Tool motions, mean +- std over {seeds} packing seeds"
                 + ("\n(axial motion: the impact stage's z_tool(t) history)"
                    if tool_motion == "history" else ""), fontsize=10)
    ax.legend()
    save(fig, out / "k_re_curves_motions.png")
    return finish(out, KIND, spec, rep, cases, {"K_re_final": table, "effects": effects,
                                                "figures": ["k_re_curves_motions.png"]})


def motion_effects(seeds: dict[str, list[float]], alpha: float = A.ALPHA) -> dict:
    """The one-way ANOVA over the motions and the pairwise differences of :data:`PAIRS`."""
    names = list(seeds)
    return {"anova": A.one_way_anova([seeds[m] for m in names], alpha, labels=names).to_dict(),
            "pairs": [A.welch_pair(seeds[a], seeds[b], a, b, alpha).to_dict() for a, b in PAIRS]}


def write_effects_csv(path: Path, effects: dict) -> Path:
    an = effects["anova"]
    rows = [[", ".join(an["labels"]), "one-way ANOVA", ";".join(map(str, an["n"])), an["R"], "",
             an["sd_within"], an["F"], an["dof_between"], an["dof_within"], an["p"], an["alpha"],
             A.verdict_word(an["beyond_scatter"]), an["reason"]]]
    for q in effects["pairs"]:
        rows.append([f"{q['a']} - {q['b']}", "Welch t", f"{q['n_a']};{q['n_b']}", q["diff"], q["se"], "",
                     q["t"], q["dof"], "", q["p"], q["alpha"], A.verdict_word(q["beyond_scatter"]),
                     q["reason"]])
    return write_csv(path, EFFECTS_HEADER, rows)
