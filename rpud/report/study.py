"""Study report: ``report.html`` (self-contained) and ``report.pdf`` of a study folder.

Written at the end of every ``rpud study taguchi|motions|sweep`` (:func:`rpud.studies.common.finish`)
and rebuilt by ``rpud report STUDY_DIR``. Everything comes from the files the study wrote
(``study.json``, ``summary.json``, the CSV tables, the PNG figures, ``cases/*/error.json``),
so the report can be rebuilt at any time and says the same. The HTML helpers, the style and the
PDF route (headless Chromium, matplotlib fallback) are the run report's (:mod:`rpud.report`).

Sections: cover (study kind, date, study hash, versions, command, case counts, settings),
warnings (failed cases, S/N floor, notes) right under the cover, then per kind

* taguchi: factors and column assignment, the L27 runs table (levels, K_re per seed, mean,
  std, S/N), range analysis (K1..K3, R, rank, best level; mean and S/N), ANOVA (SS, dof, MS, F,
  percent contribution, pooled, p, beyond the scatter) with one verdict line per term, S/N,
  main-effect plots, K_re(t) per level, confirmation (predicted vs simulated);
* motions: the K_re(t) comparison figure, the table of final K_re per motion and the motions
  against the seed scatter (ANOVA and pairwise differences, :mod:`rpud.report.study_effects`);
* sweep: the final-K_re figure, the table, each factor's effect against the seed scatter, the
  K_re(t) figure of each factor;

and the failed cases with their error (type, message, where the traceback is).
"""
from __future__ import annotations

import datetime as _dt
import html
import json
import math
import re
from pathlib import Path

from ..config import ConfigError, digest
from ..io import atomic_write_text
from . import CSS, _fmt, _img_tag, _machine_rows, _read_json, _table, html_to_pdf
from .study_effects import cell as _cell, motions_effects, num as _num, read_csv as _csv, \
    sweep_effects, taguchi_verdicts

KINDS = ("taguchi", "motions", "sweep")

#: the figures each study kind must have written (file name, what); a missing one is a warning
EXPECTED = {
    "taguchi": [("main_effects.png", "main-effect plots (mean K_re and S/N)"),
                ("k_re_curves_taguchi.png", "K_re(t) per level of each factor")],
    "motions": [("k_re_curves_motions.png", "K_re(t) of the tool motions")],
    "sweep": [("sweep_finals.png", "final K_re against each factor's level")],
}

CAPTIONS = {
    "main_effects.png": "Main effects: mean K_re (top) and larger-is-better S/N (bottom) at each "
                        "level of each factor; dashed: grand mean; R = range, rank 1 = strongest.",
    "k_re_curves_taguchi.png": "K_re(t) averaged over all L27 runs at each level of each factor "
                               "(band: +-1 std over those runs and seeds).",
    "k_re_curves_motions.png": "K_re(t): chip removal fraction (mass above the discharge height z_d) for "
                               "each tool motion, mean +-1 std over the packing seeds.",
    "sweep_finals.png": "Final K_re against each swept factor's level (others at the reference); "
                        "error bars +-1 std over the packing seeds.",
}


STUDY_CSS = (".runs{font-size:.72rem}.runs th,.runs td{word-break:normal;overflow-wrap:normal;"
             "padding:.15rem .3rem}.runs td{white-space:nowrap}")


def is_study_dir(folder: str | Path) -> bool:
    """A study folder holds ``study.json`` (written first by every study)."""
    return (Path(folder) / "study.json").is_file()


def _factor_fmt(name: str, value) -> str:
    from ..studies import factors as F
    v = _num(value) if isinstance(value, str) else value
    if v is None:
        return html.escape(str(value)) if value not in ("", None) else '<span class="na">-</span>'
    return html.escape(F.FACTORS[name].fmt(v) if name in F.FACTORS else f"{v:g}")


def _header(h: str) -> str:
    """``K_re_seed2`` -> ``K_re seed 2``, ``SN_dB`` -> ``S/N dB`` (column names that can wrap)."""
    m = re.fullmatch(r"K_re_seed(\d+)", h)
    if m:
        return f"K_re seed {m.group(1)}"
    return {"SN_dB": "S/N dB", "K_re_mean": "K_re mean", "K_re_std": "K_re std", "n_ok": "seeds ok"}.get(h, h)


def _figure(folder: Path, name: str, figures: list[Path], caption: str | None = None) -> str:
    p = folder / name
    if not p.is_file():
        return ""
    figures.append(p)
    cap = caption or CAPTIONS.get(name) or p.stem.replace("_", " ")
    return (f"<figure>{_img_tag(p, p.stem)}<figcaption>{html.escape(cap)} "
            f"<code>{html.escape(name)}</code></figcaption></figure>")


def _missing(what: str, name: str) -> str:
    return (f'<div class="warn missing">Figure missing: {html.escape(what)} - the study wrote no '
            f'<code>{html.escape(name)}</code>.</div>')


def study_hash(manifest: dict) -> str:
    """SHA-256 of the study kind, its settings and its case ids (each case id is the SHA-256 of
    that case's resolved config), so two studies with the same hash ran the same configs."""
    return digest({"study": manifest.get("study"), "spec": manifest.get("spec"),
                   "case_ids": sorted(c.get("case_id", "") for c in manifest.get("cases", []))})


def _warnings(folder: Path, summary: dict) -> list[str]:
    out = []
    for f in summary.get("failures", []):
        out.append(f"case {f.get('label')} ({str(f.get('case_id', ''))[:16]}) FAILED: "
                   f"{f.get('type')}: {f.get('error')}")
    n_corrupt = summary.get("corrupt_results_rerun", 0)
    if n_corrupt:
        out.append(f"{n_corrupt} case result(s) were corrupt (checksum or format) and were rerun")
    out += [str(w) for w in summary.get("warnings", [])]
    if summary.get("study") == "taguchi":
        out += _sn_caveats(folder, summary)
    return out


def _sn_caveats(folder: Path, summary: dict) -> list[str]:
    """What the report adds to the study's own warnings about the S/N analysis (from its files):
    runs whose S/N is set by the floor, and a predicted S/N above 0 dB (K_re <= 1 caps the
    larger-is-better S/N at 20 log10(1) = 0 dB)."""
    out = []
    floor = (summary.get("spec") or {}).get("sn_floor")
    runs = _csv(folder / "taguchi_runs.csv")
    if runs and floor:
        head, body = runs
        seeds = [i for i, h in enumerate(head) if h.startswith("K_re_seed")]
        hit = [r[0] for r in body if any((_num(r[i]) is not None and _num(r[i]) < floor) for i in seeds)]
        if hit:
            out.append(f"S/N: {len(hit)} of {len(body)} runs have a seed below the floor {floor:g}, so "
                       f"their S/N comes from the floor ({20 * math.log10(floor):.0f} dB for a run "
                       "entirely at it), not from the physics; these runs weigh heavily in the S/N "
                       "range table, ANOVA and predicted S/N, which therefore depend on the chosen "
                       "floor (the K_re tables do not)")
    conf = ((summary.get("analysis") or {}).get("confirmation") or {})
    pred = conf.get("predicted_SN_dB")
    if isinstance(pred, (int, float)) and pred > 0.0:
        out.append(f"S/N: the additive model predicts {pred:.3g} dB at the optimum, above 0 dB "
                   "(the S/N of K_re = 1, its largest possible value): the S/N effects are not "
                   "additive here and that prediction is not physical")
    return out


def _cover(folder: Path, manifest: dict, summary: dict) -> list[str]:
    from ..pipeline import versions
    kind = summary.get("study", manifest.get("study", "?"))
    v = summary.get("versions") or {}
    made = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    finished = summary.get("finished_utc") or _dt.datetime.fromtimestamp(
        (folder / "summary.json").stat().st_mtime, _dt.timezone.utc).isoformat(timespec="seconds") \
        + " (file time)"
    if not v:
        v = {**versions(), "note": "recorded at report time (the study did not record them)"}
    spec = summary.get("spec", manifest.get("spec", {}))
    cmd = summary.get("command")
    rows = [["study", html.escape(str(kind))],
            ["finished (UTC)", _fmt(finished)],
            ["report made", _fmt(made)],
            ["study hash", f"<code>{study_hash(manifest)}</code>"],
            ["command", f"<code>{html.escape(' '.join(cmd))}</code>" if cmd else
             '<span class="na">not recorded</span>'],
            ["cases", f"{summary.get('cases_total', '?')} in the design"
                      f"{' (plus the confirmation runs)' if kind == 'taguchi' else ''}; "
                      f"{summary.get('cases_unique', '?')} distinct configs: "
                      f"{summary.get('cases_ran', '?')} ran, {summary.get('cases_cached', '?')} "
                      f"cached, <span class=\"{'FAIL' if summary.get('cases_failed') else 'PASS'}\">"
                      f"{summary.get('cases_failed', '?')} failed</span>"],
            ["wall time (this invocation)", f"{float(summary.get('wall_s', float('nan'))):.3g} s"
             + (" - cases taken from earlier invocations or the cache cost their own wall time"
                " (next rows)" if summary.get('cases_cached') else "")],
            *_machine_rows(v),
            ["settings", _fmt({k: x for k, x in spec.items() if k not in ("levels", "columns", "motions")})]]
    walls = [w for w in summary.get("case_wall_s", []) if isinstance(w, (int, float))]
    if walls:
        rows.append(["case wall time", f"mean {sum(walls) / len(walls):.3g} s, max {max(walls):.3g} s "
                                       f"over {len(walls)} cases"])
        rows.append(["cases' wall time, summed", f"{sum(walls) / 3600:.3g} h (one worker's time; "
                                                 f"divide by the workers that ran them in parallel)"])
    titles = {"taguchi": "Taguchi L27 study", "motions": "Tool-motion study", "sweep": "One-factor sweep study"}
    return [f"<h1 id='cover'>{html.escape(titles.get(kind, f'{kind} study'))}: "
            f"<code>{html.escape(folder.resolve().name)}</code></h1>", _table(None, rows, "kv")]


def _failures_section(folder: Path, summary: dict) -> str:
    out = ["<h2 id='failures'>Failed cases</h2>"]
    fails = summary.get("failures", [])
    if not fails:
        out.append("<p>None: every case finished.</p>")
        return "".join(out)
    out.append("<p>A failed case is recorded and does not stop the others; rerunning the study "
               "retries it. The traceback is in the case folder's <code>error.json</code>.</p>")
    rows = []
    for f in fails:
        cid = str(f.get("case_id", ""))
        err = folder / "cases" / cid[:16] / "error.json"
        rows.append([html.escape(str(f.get("label", ""))), f"<code>{html.escape(cid[:16])}</code>",
                     f'<span class="FAIL">{html.escape(str(f.get("type", "")))}</span>',
                     html.escape(str(f.get("error", ""))),
                     f"<code>{html.escape(str(err.relative_to(folder)))}</code>" if err.is_file()
                     else '<span class="na">no error.json</span>'])
    out.append(_table(["case", "case id", "error type", "reason", "traceback"], rows))
    return "".join(out)


# ------------------------------------------------------------------------------- taguchi
def _taguchi(folder: Path, summary: dict, figures: list[Path]) -> list[str]:
    from ..studies import factors as F
    spec = summary.get("spec", {})
    levels = summary.get("levels") or spec.get("levels", {})
    columns = summary.get("columns") or spec.get("columns", {})
    letter = {name: lt for lt, name in zip("ABCDE", F.TAGUCHI_ORDER)}
    parts = ["<h2 id='design'>Factors and the L27 design</h2>",
             "<p>L27(3^13) orthogonal array, five factors at three levels; response K_re at t_end "
             f"(mean over {spec.get('seeds', '?')} packing seed(s) per run).</p>"]
    rows = [[letter.get(n, "?"), html.escape(n), html.escape(F.FACTORS[n].label if n in F.FACTORS else n),
             str(columns.get(n, columns.get(letter.get(n), "?"))), ", ".join(_factor_fmt(n, x) for x in lv)]
            for n, lv in levels.items()]
    parts.append(_table(["letter", "factor", "meaning", "L27 column", "levels 1, 2, 3"], rows))
    parts.append(f"<p>Kept interactions: {html.escape(', '.join(summary.get('interactions_kept', [])) or 'none')}; "
                 f"empty columns (error): {html.escape(str(summary.get('empty_columns', [])))}.</p>")
    runs = _csv(folder / "taguchi_runs.csv")
    if runs is None:
        parts.append('<div class="warn">No taguchi_runs.csv in the study folder.</div>')
    else:
        head, body = runs
        names = []
        for h in head:
            n = h.split("_", 1)[1] if h.startswith("col") and "_" in h else h
            names.append(n if n in F.FACTORS else None)
        # the unit goes into the header, the cells hold the number (27 rows x up to 14 columns
        # must fit an A4 page: a scrolled table is cut off in the PDF)
        unit = {n: F.FACTORS[n].fmt(0.0).split(" ", 1)[1] for n in names if n}
        nice = [(f"{letter[n]} {n} ({unit[n]}, col {h[3:].split('_')[0]})" if n and h.startswith("col") else
                 (f"{letter[n]} {n} ({unit[n]})" if n else _header(h))) for h, n in zip(head, names)]
        trs = [[_factor_fmt(n, c).split(" ", 1)[0] if n else _cell(c) for c, n in zip(r, names)] for r in body]
        parts.append("<h3 id='runs'>The 27 runs</h3>")
        parts.append(_table(nice, trs, "runs"))
    an = summary.get("analysis")
    if not an:
        parts.append('<div class="warn">No range analysis, ANOVA or confirmation: the orthogonal '
                     "analysis needs every one of the 27 runs to have at least one successful seed "
                     "(see the warnings and the failed cases).</div>")
        return parts
    rng = _csv(folder / "taguchi_range.csv")
    parts.append("<h2 id='range'>Range analysis</h2><p>K_i: mean response over the 9 runs at level i; "
                 "R = max K - min K; rank 1 = largest range; best level: the largest K (larger is "
                 "better).</p>")
    if rng:
        head, body = rng
        for resp in dict.fromkeys(r[0] for r in body):
            parts.append(f"<h3>{html.escape(resp)}</h3>")
            parts.append(_table(head[1:], [[_cell(c) for c in r[1:]] for r in body if r[0] == resp]))
    anova = _csv(folder / "taguchi_anova.csv")
    parts.append("<h2 id='anova'>ANOVA</h2><p>percent = SS_term / SS_total (percent contribution); "
                 "percent_pure subtracts the error share dof x MS_error; a term whose F is below the "
                 f"pooling threshold (F &lt; {html.escape(str(spec.get('pool_f', '?')))}) is pooled into the "
                 "error and left out of the prediction.</p>")
    if anova:
        head, body = anova
        for resp in dict.fromkeys(r[0] for r in body):
            parts.append(f"<h3>{html.escape(resp)}</h3>")
            parts.append(_table(head[1:], [[_cell(c) for c in r[1:]] for r in body if r[0] == resp], "anova"))
        parts.append(taguchi_verdicts(folder, spec.get("seeds", "?")))
    for key, title in (("anova_mean", "K_re"), ("anova_sn", "S/N")):
        notes = (an.get(key) or {}).get("notes") or []
        if notes:
            parts.append(f"<p class='note'>{html.escape(title)} ANOVA: "
                         + "; ".join(html.escape(n) for n in notes) + "</p>")
    parts.append("<h2 id='sn'>Signal-to-noise ratio</h2>"
                 "<p>Larger-is-better S/N = -10 log10(mean over seeds of 1 / K_re^2) in dB (Taguchi); "
                 f"K_re below the floor {html.escape(str(spec.get('sn_floor', '?')))} is raised to it "
                 "(K_re = 0 would give -inf; the floored runs are listed under Warnings). "
                 f"Grand mean S/N = {float(an.get('grand_mean_SN_dB', float('nan'))):.4g} dB, grand mean "
                 f"K_re = {float(an.get('grand_mean_K_re', float('nan'))):.4g}. The S/N of each run is "
                 "the last column of the runs table; its range analysis and ANOVA are above.</p>")
    parts += [f'<div class="warn">{html.escape(w)}</div>' for w in _sn_caveats(folder, summary)]
    parts.append("<h2 id='main-effects'>Main effects</h2>")
    parts.append(_figure(folder, "main_effects.png", figures) or _missing(*EXPECTED["taguchi"][0][::-1]))
    parts.append("<h2 id='curves'>K_re(t) per level</h2>")
    parts.append(_figure(folder, "k_re_curves_taguchi.png", figures) or _missing(*EXPECTED["taguchi"][1][::-1]))
    parts.append(_confirmation(folder, an.get("confirmation") or {}))
    return parts


def _confirmation(folder: Path, conf: dict) -> str:
    from ..studies import factors as F
    out = ["<h2 id='confirmation'>Confirmation at the predicted optimum</h2>"]
    if not conf:
        out.append('<div class="warn">No confirmation recorded.</div>')
        return "".join(out)
    best = conf.get("best_levels", {})
    out.append("<p>Best levels: " + ", ".join(f"{html.escape(k)} = {_factor_fmt(k, v)}" for k, v in best.items())
               + ". Factors in the additive prediction: "
               + html.escape(", ".join(conf.get("factors_in_prediction", [])) or "none")
               + "; pooled (not significant, set to their best observed level): "
               + html.escape(", ".join(conf.get("pooled_factors", [])) or "none") + ".</p>")
    tab = _csv(folder / "taguchi_confirmation.csv")
    if tab:
        head, body = tab
        out.append(_table(head, [[_cell(c) for c in r] for r in body], "confirm"))
    sim = conf.get("simulated_K_re")
    if sim is None:
        out.append('<div class="warn">The confirmation run gave no result (disabled or every seed '
                   "failed): the predicted optimum is not confirmed.</div>")
    else:
        seeds = ", ".join(f"{y:.4g}" for y in conf.get("simulated_K_re_seeds", []))
        err = conf.get("error_K_re", float("nan"))
        pred = conf.get("predicted_K_re", float("nan"))
        rel = abs(err) / abs(pred) if pred else float("nan")
        out.append(f"<p>Simulated K_re per seed: {seeds}; simulated - predicted = {err:+.4g} "
                   f"({100 * rel:.3g} % of the prediction). The optimum "
                   f"{'is' if conf.get('optimum_is_an_array_run') else 'is not'} one of the 27 array runs.</p>")
    return "".join(out)


# ------------------------------------------------------------------------------- motions, sweep
def _motions(folder: Path, summary: dict, figures: list[Path]) -> list[str]:
    parts = ["<h2 id='motions'>Tool motions: K_re(t)</h2>",
             "<p>Same scene and packing seeds; \"impact only\" zeroes the rotary speed, \"rotary only\" "
             "the impact amplitude, everything else at the study reference.</p>"]
    parts.append(_figure(folder, "k_re_curves_motions.png", figures) or _missing(*EXPECTED["motions"][0][::-1]))
    tab = _csv(folder / "motions.csv")
    if tab:
        head, body = tab
        parts.append(_table(head, [[_cell(c) if h != "K_re_seeds" else html.escape(c.replace(";", ", "))
                                    for h, c in zip(head, r)] for r in body]))
    else:
        parts.append('<div class="warn">No motions.csv in the study folder.</div>')
    parts.append(motions_effects(folder))
    return parts


def _sweep(folder: Path, summary: dict, figures: list[Path]) -> list[str]:
    parts = ["<h2 id='sweep'>One factor at a time</h2>",
             "<p>Each factor swept over its levels, the others at the reference; the shared reference "
             "point is one case.</p>"]
    parts.append(_figure(folder, "sweep_finals.png", figures) or _missing(*EXPECTED["sweep"][0][::-1]))
    tab = _csv(folder / "sweep.csv")
    if tab:
        head, body = tab
        i_f = head.index("factor") if "factor" in head else None
        rows = []
        for r in body:
            cells = []
            for h, c in zip(head, r):
                if h == "level" and i_f is not None:
                    cells.append(_factor_fmt(r[i_f], c))
                elif h == "K_re_seeds":
                    cells.append(html.escape(c.replace(";", ", ")))
                else:
                    cells.append(_cell(c))
            rows.append(cells)
        parts.append(_table(head, rows))
    else:
        parts.append('<div class="warn">No sweep.csv in the study folder.</div>')
    parts.append(sweep_effects(folder))
    for name in summary.get("figures", []):
        if name.startswith("k_re_curves_"):
            factor = name[len("k_re_curves_"):-4]
            parts.append(_figure(folder, name, figures, f"K_re(t) at each level of {factor}, others at "
                                                       "the reference (band: +-1 std over seeds)."))
    return parts


BUILDERS = {"taguchi": _taguchi, "motions": _motions, "sweep": _sweep}


def build_study_html(folder: str | Path) -> tuple[str, list[Path]]:
    """The study report HTML (self-contained) and the figure files it embeds."""
    folder = Path(folder)
    if not is_study_dir(folder):
        raise ConfigError(f"{folder}: no study.json - not a study folder")
    if not (folder / "summary.json").is_file():
        raise ConfigError(f"{folder}: no summary.json - the study has not finished (rerun it: "
                          "finished cases are reused)")
    manifest = _read_json(folder / "study.json", {})
    summary = json.loads((folder / "summary.json").read_text())
    kind = summary.get("study", manifest.get("study"))
    if kind not in BUILDERS:
        raise ConfigError(f"{folder}: unknown study kind {kind!r}; allowed: {', '.join(KINDS)}")
    figures: list[Path] = []
    parts = _cover(folder, manifest, summary)
    warns = _warnings(folder, summary)
    parts.append("<h2 id='warnings'>Warnings</h2>")
    parts.append("".join(f'<div class="warn">{html.escape(w)}</div>' for w in warns) if warns
                 else "<p>None.</p>")
    parts += BUILDERS[kind](folder, summary, figures)
    parts.append(_failures_section(folder, summary))
    shown = {p.name for p in figures}
    extra = [n for n in summary.get("figures", []) if n not in shown and (folder / n).is_file()]
    if extra:
        parts.append("<h2 id='other-figures'>Other figures</h2>")
        parts += [_figure(folder, n, figures) for n in extra]
    doc = ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
           f"<title>rpud {html.escape(str(kind))} study - {html.escape(folder.resolve().name)}</title>"
           f"<style>{CSS}{STUDY_CSS}</style></head><body>{''.join(parts)}</body></html>")
    return doc, figures


def build_study_report(folder: str | Path, *, pdf: bool = True) -> dict:
    """Write ``report.html`` (and ``report.pdf``) into the study folder; returns paths and backend."""
    folder = Path(folder)
    doc, figures = build_study_html(folder)
    html_file = atomic_write_text(folder / "report.html", doc)
    out = {"html": html_file, "figures": figures, "pdf": None, "pdf_backend": None}
    if pdf:
        out["pdf_backend"] = html_to_pdf(html_file, folder / "report.pdf")
        out["pdf"] = folder / "report.pdf"
    return out
