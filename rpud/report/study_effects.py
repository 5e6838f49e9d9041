"""The study report's "effect against the seed scatter" sections, and the CSV cell helpers.

Read from the study folder only: ``motions_effects.csv`` (one-way ANOVA over the motions and the
pairwise differences +- Welch SE), ``sweep_effects.csv`` (one-way ANOVA per swept factor) and the
``p`` / ``beyond_scatter`` columns of ``taguchi_anova.csv`` (written by :mod:`rpud.studies`;
the tests are :func:`rpud.studies.analysis.one_way_anova`, :func:`~rpud.studies.analysis.welch_pair`
and :func:`~rpud.studies.analysis.anova`). Each table comes with one plain-language line per
factor or pair, e.g. "amplitude: effect beyond the seed scatter (F = 12.3, p = 0.002)" or
"gravity: not resolved by 3 seeds (p = 0.41)". A study folder written before these files
existed still renders: the section says the effects were not computed and how to get them.
"""
from __future__ import annotations

import csv
import html
import math
from pathlib import Path

from . import _table

NOT_COMPUTED = ("not computed - rerun the study command; finished cases are cached, so only the "
                "tables are rewritten")


def read_csv(path: Path) -> tuple[list[str], list[list[str]]] | None:
    if not path.is_file():
        return None
    rows = list(csv.reader(path.read_text().splitlines()))
    return (rows[0], rows[1:]) if rows else None


def num(text: str):
    """The finite float in a CSV cell, or None."""
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def cell(text: str) -> str:
    v = num(text)
    if v is None:
        return html.escape(text) if text != "" else '<span class="na">-</span>'
    return f"{v:.4g}"


def _stat(text: str) -> str:
    """A table cell of the effects tables: nan (no test) shows as '-'."""
    return '<span class="na">-</span>' if text.strip().lower() == "nan" else cell(text)


def _g(text: str, digits: int = 3) -> str:
    """A statistic for a sentence: 3 significant digits, 'inf' kept (F of a zero error)."""
    try:
        v = float(text)
    except (TypeError, ValueError):
        return "?"
    return "inf" if math.isinf(v) else f"{v:.{digits}g}"


def _seeds(n_cell: str) -> str:
    """``3;3;3`` -> ``3 seeds``; ``3;2;3`` -> ``2-3 seeds``."""
    ns = sorted({int(x) for x in n_cell.split(";") if x.strip().isdigit()})
    if not ns:
        return "the seeds"
    return f"{ns[0]} seed{'s' if ns[0] != 1 else ''}" if len(ns) == 1 else f"{ns[0]}-{ns[-1]} seeds"


def verdict_line(name: str, row: dict[str, str], stats: str, scatter: str = "the seed scatter",
                 no_text: str | None = None) -> str:
    """One ``<li>``: ``name: effect beyond <scatter> (stats)`` / ``not resolved by N seeds``."""
    word = row.get("beyond_scatter", "")
    who = f"<b>{html.escape(name)}</b>: "
    if word == "yes":
        return f"<li>{who}<span class='on'>effect beyond {html.escape(scatter)}</span> ({stats})</li>"
    if word == "no":
        no = no_text or f"not resolved by {_seeds(row.get('n', ''))}"
        return f"<li>{who}<span class='off'>{html.escape(no)}</span> ({stats})</li>"
    if word == "no (pooled)":
        return (f"<li>{who}<span class='off'>not beyond {html.escape(scatter)}</span> (pooled into the "
                "error: F below the pooling threshold or SS ~ 0)</li>")
    reason = row.get("reason") or "no test possible"
    return f"<li>{who}<span class='na'>not tested: {html.escape(reason)}</span></li>"


def _rows(tab) -> list[dict[str, str]]:
    head, body = tab
    return [dict(zip(head, r)) for r in body]


def _intro(alpha: str) -> str:
    return ("<p>Is an effect larger than the packing-seed scatter? One-way ANOVA of the final K_re "
            "with the seeds of each group as replicates (Montgomery, <i>Design and Analysis of "
            "Experiments</i>, ch. 3): F = MS_between / MS_within, p = P(F &gt; F_observed); the "
            f"effect is beyond the seed scatter when p &lt; {html.escape(alpha)}. R = range of the "
            "group means, sd within = pooled sd of the seeds inside a group. Seeds are taken as "
            "independent (conservative: the same seed gives the same packing in every group, a "
            "paired test would resolve smaller effects).</p>")


def _missing(name: str) -> str:
    return f'<div class="warn">Effects against the seed scatter: {NOT_COMPUTED} (no <code>{name}</code>).</div>'


def motions_effects(folder: Path) -> str:
    out = ["<h2 id='motions-effects'>Motions against the seed scatter</h2>"]
    tab = read_csv(folder / "motions_effects.csv")
    if tab is None:
        return "".join(out + [_missing("motions_effects.csv")])
    rows = _rows(tab)
    out.append(_intro(rows[0].get("alpha", "0.05") if rows else "0.05"))
    out.append("<p>Pairs: difference of the means +- its standard error sqrt(s1^2/n1 + s2^2/n2) and "
               "Welch's t-test.</p>")
    lines = []
    for r in rows:
        if r.get("test") == "one-way ANOVA":
            stats = f"R = {_g(r['effect'])}, F = {_g(r['statistic'])}, p = {_g(r['p'], 2)}"
            lines.append(verdict_line("the three motions", r, stats))
        else:
            stats = (f"difference {_g(r['effect'])} +- {_g(r['effect_se'], 2)}, Welch t = "
                     f"{_g(r['statistic'])}, p = {_g(r['p'], 2)}")
            lines.append(verdict_line(r.get("comparison", "?").replace(" - ", " vs "), r, stats))
    out.append("<ul class='verdict'>" + "".join(lines) + "</ul>")
    head = ["comparison", "test", "seeds", "effect (R or a - b)", "SE", "sd within", "F or t", "dof",
            "p", "beyond scatter"]
    body = [[html.escape(r.get("comparison", "")), html.escape(r.get("test", "")),
             html.escape(r.get("n", "").replace(";", ", ")), _stat(r.get("effect", "")),
             _stat(r.get("effect_se", "")), _stat(r.get("sd_within", "")), _stat(r.get("statistic", "")),
             html.escape(", ".join(d for d in (r.get("dof_1", ""), r.get("dof_2", "")) if d)),
             _stat(r.get("p", "")), html.escape(r.get("beyond_scatter", ""))] for r in rows]
    out.append(_table(head, body))
    return "".join(out)


def sweep_effects(folder: Path) -> str:
    out = ["<h2 id='sweep-effects'>Factor effects against the seed scatter</h2>"]
    tab = read_csv(folder / "sweep_effects.csv")
    if tab is None:
        return "".join(out + [_missing("sweep_effects.csv")])
    rows = _rows(tab)
    out.append(_intro(rows[0].get("alpha", "0.05") if rows else "0.05"))
    lines = [verdict_line(r.get("factor", "?"), r, f"R = {_g(r['R'])}, F = {_g(r['F'])}, "
                                                    f"p = {_g(r['p'], 2)}") for r in rows]
    out.append("<ul class='verdict'>" + "".join(lines) + "</ul>")
    head = ["factor", "levels", "seeds per level", "R", "sd within", "F", "dof", "p", "beyond scatter"]
    body = [[html.escape(r.get("factor", "")), html.escape(r.get("levels", "")),
             html.escape(r.get("n", "").replace(";", ", ")), _stat(r.get("R", "")), _stat(r.get("sd_within", "")),
             _stat(r.get("F", "")), html.escape(f"{r.get('dof_between', '')}, {r.get('dof_within', '')}"),
             _stat(r.get("p", "")), html.escape(r.get("beyond_scatter", ""))] for r in rows]
    out.append(_table(head, body))
    return "".join(out)


def taguchi_verdicts(folder: Path, seeds) -> str:
    """Verdict lines from the ``p`` and ``beyond_scatter`` columns of ``taguchi_anova.csv``."""
    out = ["<h3 id='anova-verdicts'>Which terms are beyond the scatter</h3>"]
    tab = read_csv(folder / "taguchi_anova.csv")
    if tab is None:
        return ""
    if "beyond_scatter" not in tab[0] or "p" not in tab[0]:
        return "".join(out + [f'<div class="warn">p-values and verdicts: {NOT_COMPUTED}.</div>'])
    out.append("<p>p = P(F &gt; F_term) against the pooled error (degrees of freedom of the term "
               "and of the error); beyond the scatter when p &lt; 0.05. For K_re the error holds the "
               "seed scatter, the empty columns and the pooled terms; for the S/N (one value per run) "
               "the empty columns and the pooled terms only. Pooling the smallest terms lowers the "
               "error, so these p are on the optimistic side.</p>")
    rows = _rows(tab)
    for resp in dict.fromkeys(r.get("response", "") for r in rows):
        lines = []
        for r in rows:
            if r.get("response") != resp or r.get("term") in ("error (pooled)", "total"):
                continue
            r = {"n": str(seeds), "reason": "no error degrees of freedom", **r}
            kre = resp == "K_re"
            lines.append(verdict_line(r.get("term", "?"), r, f"F = {_g(r.get('F', ''))}, "
                                                             f"p = {_g(r.get('p', ''), 2)}",
                                      "the seed scatter" if kre else "the error",
                                      None if kre else "not beyond the error"))
        out.append(f"<p><b>{html.escape(resp)}</b></p><ul class='verdict'>" + "".join(lines) + "</ul>")
    return "".join(out)
