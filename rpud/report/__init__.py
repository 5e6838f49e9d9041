"""Design-review report of a run folder: one self-contained ``report.html`` and a ``report.pdf``.

Everything comes from the run folder (``summary.json``, ``config.toml``, the stage folders'
exported figures, ``tradeoff/`` when ``rpud tradeoff --out RUN_DIR`` measured it), so
``rpud report RUN_DIR`` can rebuild it at any time. Sections: cover (design, date, config hash,
versions, command), requirements (pass/fail of the ``targets`` section), one section per stage
(key numbers with units read from the key names, its figures, a visible "figure missing" note
for each key figure of ``EXPECTED_FIGURES`` it did not export, the fidelity used),
speed-vs-accuracy per stage (chart, the verdict on the default fidelity in words - on, near or
off the Pareto front, what beats it and the stage's reason or "no reason given" - recomputed from
the chart's CSV; the error text of a sweep that raised), stability limits (one row per tested
failure point), assumptions with sources, warnings.

The PDF is printed from the same HTML by headless Chromium when it is installed (the report
says so); otherwise matplotlib lays the same content out page by page.
"""
from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..config import ConfigError, Targets, assumptions, resolve, to_dict
from ..io import atomic_write_bytes, atomic_write_text
from ..stages import available, params_classes
from ..tradeoff import NO_REASON, load_rows, verdicts

STAGE_TITLES = {
    "transducer": "Transducer (piezoelectric stack)",
    "impact": "Impact unit (free mass, tool, rock)",
    "rotary": "Rotary unit (V-oscillator, friction drive)",
    "chips": "Chip removal (DEM)",
}

# What each stage's figures show, for a reader without the code (by file-name stem fragment).
FIGURE_CAPTIONS = {
    "admittance": "Admittance |Y| and phase over frequency; f_r and f_a marked.",
    "mode": "Working longitudinal mode along the stack at the drive voltage: axial displacement and "
            "axial stress, sections shaded, electrode faces and nodal plane marked, tip and rear "
            "amplitudes annotated.",
    "raster": "Impact event raster: which pair hit when.",
    "interval": "Histogram of the intervals between tool impacts (the motion is not periodic).",
    "tool_displacement": "Tool displacement z_tool(t) passed to the chip stage.",
    "torque_speed": "Torque-speed curve of the friction drive with the operating point.",
    "ellipse": "Tip ellipse of the V-oscillator.",
    "k_re": ("Chip removal fraction K_re(t): mass fraction of the chips above the discharge "
             "height z_d (default: the top of the initial bed, chips.transport.h_bed)."),
    "trajector": "Trajectories of selected chips.",
    "tradeoff": "Speed against accuracy: error vs wall time over the stage's fidelity knobs.",
}


# The key figures DESIGN.md s9 / issue 9 ask of each stage (file-name stem fragment, what).
# A stage that ran without exporting one gets a visible "figure missing" note.
EXPECTED_FIGURES = {
    "transducer": [("admittance", "admittance and phase with f_r/f_a marked"),
                   ("mode", "working mode shape")],
    "impact": [("raster", "impact event raster"), ("interval", "histogram of impact intervals"),
               ("tool_displacement", "tool displacement")],
    "rotary": [("torque_speed", "torque-speed curve with the operating point")],
    "chips": [("k_re", "K_re(t)"), ("trajector", "a chip trajectory")],
}
STAGE_NOTES = {
    "chips": "The comparison of K_re(t) over tool motions (sinusoid, measured impact history, "
             "...) is a study: <code>rpud study motions</code> draws it; a single run has one motion.",
}

# Unit of a summary key from its name (architecture.md: SI, unit in the key name); longest first.
KEY_UNITS = (("_n_per_m", "N/m"), ("_m_per_v", "m/V"), ("_m_per_s", "m/s"), ("_per_s", "1/s"),
             ("_m_s2", "m/s^2"), ("_rad_s", "rad/s"), ("_m_s", "m/s"), ("_n_s", "N s"),
             ("_nm", "N m"), ("_hz", "Hz"), ("_rpm", "r/min"), ("_deg", "deg"), ("_rad", "rad"),
             ("_ohm", "ohm"), ("_kg", "kg"), ("_pa", "Pa"), ("_m", "m"), ("_s", "s"), ("_v", "V"),
             ("_a", "A"), ("_w", "W"), ("_j", "J"), ("_n", "N"), ("_f", "F"), ("_h", "H"))


def key_unit(key: str) -> str:
    k = key.lower()
    return next((u for suf, u in KEY_UNITS if k.endswith(suf)), "")

@dataclass(frozen=True)
class Requirement:
    name: str
    target: str
    measured: float | None
    unit: str
    passed: bool | None  # None: not measured in this run

    @property
    def status(self) -> str:
        return "n/a" if self.passed is None else ("PASS" if self.passed else "FAIL")


def _get(summary: dict, stage: str, key: str) -> float | None:
    v = summary.get(stage, {}).get(key)
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def requirements(summary: dict, targets: dict) -> list[Requirement]:
    """Pass/fail of the config's ``targets`` against the run's measured figures (0 = no target)."""
    rows: list[Requirement] = []
    f_t, tol = float(targets.get("f_r_hz", 0.0)), float(targets.get("f_r_tolerance_hz", 0.0))
    if f_t > 0:
        f = _get(summary, "transducer", "f_r_hz")
        rows.append(Requirement("working resonance f_r", f"{f_t:.0f} +- {tol:.0f} Hz", f, "Hz",
                                None if f is None else abs(f - f_t) <= tol))
    for key, stage, skey, label, unit in (
            ("energy_per_hit_min_j", "impact", "energy_per_hit_j", "energy per tool hit", "J"),
            ("speed_min_rpm", "rotary", "speed_rpm", "rotor speed at the load torque", "r/min"),
            ("k_re_min", "chips", "K_re_final", "chip removal K_re at t_end", "")):
        lim = float(targets.get(key, 0.0))
        if lim > 0:
            v = _get(summary, stage, skey)
            rows.append(Requirement(label, f">= {lim:g} {unit}".strip(), v, unit,
                                    None if v is None else v >= lim))
    return rows


def _img_tag(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    mime = "image/svg+xml" if path.suffix == ".svg" else "image/png"
    return f'<img src="data:{mime};base64,{data}" alt="{html.escape(alt)}">'


def _caption(path: Path) -> str:
    stem = path.stem.lower()
    for frag, text in FIGURE_CAPTIONS.items():
        if frag in stem:
            return text
    return path.stem.replace("_", " ")


def _fmt(v: Any) -> str:
    if v is None:
        return '<span class="na">n/a</span>'
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, dict):
        return ", ".join(f"{k} = {_fmt(x)}" for k, x in v.items())
    return html.escape(str(v))


def _quantity(key: str, v: Any) -> str:
    """``contact_period_s = 2.3e-05`` -> ``contact period = 2.3e-05 s`` (unit from the key name)."""
    suf = next((suf for suf, _ in KEY_UNITS if key.lower().endswith(suf)), "") \
        if isinstance(v, (int, float)) and not isinstance(v, bool) else ""
    unit, name = (key_unit(key), key[:-len(suf)]) if suf else ("", key)
    return f"{html.escape(name.replace('_', ' '))} = {_fmt(v)}" + (f" {html.escape(unit)}" if unit else "")


def _breakable(key: str) -> str:
    """A dotted key that may wrap after '.' and '_' only (not letter by letter)."""
    return html.escape(key).replace(".", ".<wbr>").replace("_", "_<wbr>")


def _machine_rows(v: dict) -> list[list[str]]:
    """The cover's "machine" and "versions" rows from a ``versions()`` record (run and study
    reports alike); the compile target shows only where the record has it."""
    machine = f"{v.get('cpu', '?')}, {v.get('nproc', '?')} cores"
    if "cpu_target" in v:
        machine += f", kernels for {v['cpu_target']}"
    shown = {k: x for k, x in v.items() if k not in ("cpu", "cpu_target", "nproc", "platform")}
    return [["machine", _fmt(machine)], ["versions", _fmt(shown)]]


def _table(header: list[str] | None, rows: list[list[str]], cls: str = "") -> str:
    if header is None:
        body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
        return f'<table class="{cls}"><tbody>{body}</tbody></table>'
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


CSS = """
body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:60rem;margin:1.5rem auto;padding:0 1rem;
color:#222;line-height:1.4}
h1{font-size:1.7rem;border-bottom:3px solid #345;padding-bottom:.3rem}h2{font-size:1.3rem;margin-top:2rem;
border-bottom:1px solid #aaa}table{border-collapse:collapse;margin:.6rem 0;max-width:100%;font-size:.88rem;
display:block;overflow-x:auto}td,th{border:1px solid #bbb;padding:.2rem .5rem;text-align:left;vertical-align:top;
word-break:break-word}th{background:#eef}figure{margin:1rem 0;page-break-inside:avoid}
img{max-width:100%;height:auto;border:1px solid #ddd}figcaption{font-size:.85rem;color:#555}
.PASS{color:#060;font-weight:bold}.FAIL{color:#b00;font-weight:bold}.na{color:#777}
.warn{background:#fff4e0;border-left:4px solid #e90;padding:.3rem .6rem;margin:.3rem 0}
.kv td:first-child{font-family:monospace;white-space:nowrap}.kv td:nth-child(3),.kv th{white-space:nowrap}
h2,h3{break-after:avoid;page-break-after:avoid}
.assume td{word-break:normal;overflow-wrap:normal}.assume td:nth-child(1){min-width:11rem}
.assume td:nth-child(2),.assume td:nth-child(3){white-space:nowrap}
.verdict li{margin:.25rem 0}.on{color:#060}.off{color:#b00}.near{color:#960}
.noreason{background:#fdd;color:#900;font-weight:bold;padding:0 .2rem}.note{font-size:.9rem;color:#444}
h3{font-size:1.1rem;margin-top:1.4rem}
.stab td{word-break:normal;overflow-wrap:anywhere}.stab td:nth-child(1){white-space:nowrap}
.stab td:nth-child(2){min-width:7rem}
"""


def build_html(run_dir: Path) -> tuple[str, list[Path]]:
    """The report HTML (self-contained) and the figure files it embeds."""
    run_dir = Path(run_dir)
    summary_file = run_dir / "summary.json"
    if not summary_file.is_file():
        raise ConfigError(f"{run_dir}: no summary.json - not a finished run folder "
                          "(a run that stopped leaves FAILED.txt instead)")
    summary = json.loads(summary_file.read_text())
    stages = available()
    cfg = resolve(params_classes(stages), file=run_dir / "config.toml") \
        if (run_dir / "config.toml").is_file() else None
    targets = cfg.to_dict()["targets"] if cfg else to_dict(Targets())
    figures: list[Path] = []
    parts = [f"<h1>Design review: {html.escape(str(summary.get('design', '')))}</h1>"]
    v = summary.get("versions", {})
    cover = [["date of run (UTC)", _fmt(summary.get("started_utc", ""))],
             ["report made", _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")],
             ["config hash", f"<code>{_fmt(summary.get('config_hash', ''))}</code>"],
             ["command", f"<code>{html.escape(' '.join(summary.get('command', [])))}</code>"],
             ["stages run", _fmt(", ".join(summary.get("stages_run", [])))],
             ["stages available", _fmt(", ".join(summary.get("stages_available", [])))],
             ["seed", _fmt(summary.get("seed", ""))],
             *_machine_rows(v),
             ["total wall time", f"{summary.get('total_wall_s', float('nan')):.3g} s"]]
    parts.append(_table(None, cover, "kv"))

    reqs = requirements(summary, targets)
    parts.append("<h2 id='requirements'>Requirements</h2>")
    if reqs:
        parts.append(_table(["requirement", "target", "measured", "status"], [
            [html.escape(r.name), html.escape(r.target),
             "not measured" if r.measured is None else f"{r.measured:.6g} {html.escape(r.unit)}",
             f'<span class="{r.status if r.status != "n/a" else "na"}">{r.status}</span>'] for r in reqs]))
    else:
        parts.append("<p>No targets set in the config's <code>targets</code> section.</p>")

    for name in summary.get("stages_run", []):
        s = summary.get(name, {})
        parts.append(f"<h2 id='{name}'>{html.escape(STAGE_TITLES.get(name, name))}</h2>")
        how = s.get("fidelity") or s.get("method") or ""
        extra = f" (coupled to {', '.join(s.get('coupled_to', []))})" if s.get("coupled_to") else " (inputs prescribed)"
        parts.append(f"<p>Fidelity/method: <b>{html.escape(str(how))}</b>{html.escape(extra)}; "
                     f"wall time {float(s.get('wall_s', float('nan'))):.3g} s"
                     f"{' (reused from cache)' if s.get('cached') else ''}. How this fidelity compares "
                     f"with the others: <a href='#tradeoff-{name}'>speed against accuracy</a>.</p>")
        rows = [[html.escape(k), _fmt(x), html.escape(key_unit(k)) if isinstance(x, (int, float)) else ""]
                for k, x in s.items()
                if k not in ("warnings", "files", "coupled_to", "cached", "wall_s")
                and not isinstance(x, list)
                and not (isinstance(x, dict) and any(isinstance(v, (list, dict)) for v in x.values()))]
        parts.append(_table(["key figure", "value", "unit"], rows, "kv"))
        parts.append(_crushing_table(s))
        shown = []
        for rel in s.get("files", []):
            p = run_dir / rel
            if p.suffix.lower() in (".png", ".svg") and p.is_file():
                figures.append(p)
                shown.append(p.stem.lower())
                parts.append(f"<figure>{_img_tag(p, p.stem)}<figcaption>{html.escape(_caption(p))}"
                             f" <code>{html.escape(rel)}</code></figcaption></figure>")
        for frag, what in EXPECTED_FIGURES.get(name, []):
            if not any(frag in stem for stem in shown):
                parts.append(f'<div class="warn missing">Figure missing: {html.escape(what)} - the '
                             f'{html.escape(name)} stage exported no figure for it in this run '
                             f'(no file name containing <code>{html.escape(frag)}</code>).</div>')
        if name in STAGE_NOTES:
            parts.append(f"<p class='note'>{STAGE_NOTES[name]}</p>")

    parts.append(_tradeoff_section(run_dir, figures, summary))
    parts.append(_stability_section(run_dir))
    from .accuracy import accuracy_section
    parts.append(accuracy_section(summary))
    parts.append("<h2 id='assumptions'>Assumptions and sources</h2>")
    if cfg is not None:
        rows = [[f"<code>{_breakable(a['key'])}</code>", _fmt(a["value"]), html.escape(a["unit"]),
                 html.escape(a["doc"]), html.escape(a["source"])] for a in assumptions(cfg)]
        parts.append(_table(["key", "value", "unit", "meaning", "source"], rows, "assume") if rows
                     else "<p>No key is labelled as an assumption.</p>")
    parts.append("<h2 id='warnings'>Warnings raised during the run</h2>")
    warns = summary.get("warnings", [])
    parts.append("".join(f'<div class="warn">{html.escape(w)}</div>' for w in warns) if warns
                 else "<p>None.</p>")
    doc = ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
           f"<title>rpud report - {html.escape(str(summary.get('design', '')))}</title>"
           f"<style>{CSS}</style></head><body>{''.join(parts)}</body></html>")
    return doc, figures


def _crushing_table(s: dict) -> str:
    """The chips stage's crushed chips and fines by cause (chips.crushing), K_re of the initial
    charge and of the intact chips; empty for other stages."""
    by = s.get("crushed_by_cause")
    if not isinstance(by, dict):
        return ""
    total = float(s.get("charge_mass_kg") or 0.0)
    rows = [[html.escape(c), _fmt(int(v.get("chips", 0))), _fmt(float(v.get("mass_kg", 0.0))),
             _fmt(float(v.get("mass_kg", 0.0)) / total if total > 0 else None)]
            for c, v in by.items() if isinstance(v, dict)]
    rows.append(["all (fines left in the hole)", _fmt(int(s.get("crushed", 0))),
                 _fmt(float(s.get("crushed_mass_kg", 0.0))), _fmt(s.get("fines_fraction"))])
    k = (f"<p>Crushing rule <b>{html.escape(str(s.get('crushing_rule', '')))}</b>: K_re of the "
         f"initial charge {_fmt(s.get('K_re_charge_final', s.get('K_re_final')))}, of the intact "
         f"chips {_fmt(s.get('K_re_intact_final'))}; largest overlap "
         f"{_fmt(s.get('max_overlap_ratio'))} of the radius, fastest chip "
         f"{_fmt(s.get('v_max_m_s'))} m/s.</p>")
    return "<h3>Crushed chips (fines) by cause</h3>" + k + _table(
        ["cause", "chips", "mass (kg)", "fraction of the charge"], rows, "kv")


def _stage_order(names) -> list[str]:
    names = list(dict.fromkeys(names))
    return [n for n in STAGE_TITLES if n in names] + [n for n in names if n not in STAGE_TITLES]


def _read_json(path: Path, empty):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return empty


DOCS_IMG = Path(__file__).resolve().parents[2] / "docs" / "img"


def _charts(folder: Path) -> dict[str, Path]:
    return {p.name[:-len("_tradeoff.png")]: p for p in sorted(folder.glob("*_tradeoff.png"))} \
        if folder.is_dir() else {}


def _verdict_html(v: dict) -> str:
    text = html.escape(v["text"])
    if v.get("status") in ("near", "off") and not v.get("why"):
        text = text.replace(html.escape(NO_REASON), f'<span class="noreason">{html.escape(NO_REASON)}</span>')
    cls = {"on": "on", "near": "near", "off": "off"}.get(v.get("status"), "na")
    return f'<li class="{cls}">{text}</li>'


def _tradeoff_section(run_dir: Path, figures: list[Path], summary: dict | None = None) -> str:
    """Per stage: the chart, the verdict on the default fidelity in words (from the chart's
    CSV, so a rebuilt report says the same), the measurement's timing, the fidelity this run
    used; a stage whose sweep raised shows the error instead."""
    summary = summary or {}
    out = ["<h2 id='tradeoff'>Speed against accuracy</h2>"]
    own_dir = run_dir / "tradeoff"
    info_all = _read_json(own_dir / "tradeoff.json", {})
    info_all = info_all if isinstance(info_all, dict) else {}
    own, docs = _charts(own_dir), _charts(DOCS_IMG)
    stages = _stage_order([*info_all, *own, *docs, *summary.get("stages_run", [])])
    if not own:
        out.append("<p>No sweep was measured in this run folder: the charts below come from the project "
                   "documentation (<code>docs/img</code>). <code>rpud tradeoff --out RUN_DIR</code> then "
                   "<code>rpud report RUN_DIR</code> measures them on this machine and adds the verdicts.</p>")
    if not stages:
        out.append("<p>No speed-vs-accuracy chart available: run <code>rpud tradeoff --out RUN_DIR</code>.</p>")
    for stage in stages:
        info = info_all.get(stage, {}) if isinstance(info_all.get(stage), dict) else {}
        out.append(f"<h3 id='tradeoff-{html.escape(stage)}'>{html.escape(STAGE_TITLES.get(stage, stage))}</h3>")
        if info.get("error"):
            out.append(f'<div class="warn">The {html.escape(stage)} sweep raised an error, so there is no '
                       f'chart or verdict from this measurement ({html.escape(str(info.get("measured_utc", "")))}): '
                       f'<code>{html.escape(str(info["error"]))}</code></div>')
        elif stage not in own and stage not in docs:
            out.append(f"<p class='na'>No speed-vs-accuracy chart for this stage (neither in this run "
                       f"folder nor in docs/img): <code>rpud tradeoff {html.escape(stage)} --out RUN_DIR</code> "
                       "measures it once the stage registers a sweep (<code>rpud/report/sweeps.py</code>).</p>")
        else:
            folder = own_dir if stage in own else DOCS_IMG
            if stage not in own and own:
                out.append("<p class='note'>Not swept in this run folder; chart from <code>docs/img</code>.</p>")
            charts = own if stage in own else docs
            p = charts[stage]
            figures.append(p)
            out.append(f"<figure>{_img_tag(p, p.stem)}<figcaption>{html.escape(_caption(p))} "
                       f"<code>{html.escape(p.name)}</code></figcaption></figure>")
            csv_file = folder / f"{stage}_tradeoff.csv"
            if csv_file.is_file():
                try:
                    vs = verdicts(load_rows(csv_file))
                    out.append("<p>Is the default fidelity on the Pareto front (no point both faster and "
                               "more accurate)?</p><ul class='verdict'>"
                               + "".join(_verdict_html(v) for v in vs) + "</ul>")
                except (KeyError, ValueError) as exc:
                    out.append(f'<div class="warn">Verdict not available: {html.escape(csv_file.name)} '
                               f'is unreadable ({html.escape(str(exc))}).</div>')
            else:
                out.append(f'<p class="na">Verdict on the default not available: no data file '
                           f'<code>{html.escape(stage)}_tradeoff.csv</code> next to this chart (drawn by '
                           f'the stage\'s benchmark); <code>rpud tradeoff {html.escape(stage)} --out RUN_DIR</code> '
                           'measures it.</p>')
        if info.get("sweep_wall_s") is not None and not info.get("error"):
            out.append(f"<p class='note'>Measured {html.escape(str(info.get('measured_utc', '?')))}"
                       f"{' with --quick (fewer, cheaper points)' if info.get('quick') else ''}: "
                       f"{info.get('points', '?')} points; the sweep call took {float(info['sweep_wall_s']):.3g} s, "
                       f"{float(info.get('rows_wall_sum_s', float('nan'))):.3g} s of it in the charted runs "
                       "(the rest: reference runs and JIT warm-up).</p>")
        for w in info.get("warnings", []):
            out.append(f'<div class="warn">{html.escape(str(w))}</div>')
        used = summary.get(stage, {})
        if isinstance(used, dict) and (used.get("fidelity") or used.get("method")):
            how = ", ".join(str(used[k]) for k in ("fidelity", "method") if used.get(k))
            out.append(f"<p>This run used <b>{html.escape(how)}</b>.</p>")
    return "".join(out)


def _stability_section(run_dir: Path) -> str:
    out = ["<h2 id='stability'>Stability: where each method fails</h2>"]
    f = run_dir / "tradeoff" / "stability.json"
    if not f.is_file():
        out.append("<p>Not measured for this run: <code>rpud tradeoff --out RUN_DIR</code> finds and records "
                   "each method's failure point (see also each stage's page in <code>docs/</code>).</p>")
        return "".join(out)
    rows = _read_json(f, None)
    if not isinstance(rows, list):
        out.append(f'<div class="warn">{html.escape(str(f))} is unreadable.</div>')
        return "".join(out)
    rows = [r for r in rows if isinstance(r, dict)]
    order = _stage_order(r.get("stage", "") for r in rows)
    rows.sort(key=lambda r: order.index(r.get("stage", "")))
    named = ("stage", "method", "what", "failure", "limit", "behaviour", "error")

    def measured(r: dict) -> str:
        if r.get("limit") is not None:
            return _fmt(r["limit"])
        return "; ".join(_quantity(k, v) for k, v in r.items()
                         if k not in named and not isinstance(v, (list, dict))) or _fmt(None)

    def how(r: dict) -> str:
        if r.get("error"):
            return f'<span class="FAIL">raised:</span> <code>{html.escape(str(r["error"]))}</code>'
        return _fmt(r["behaviour"]) if r.get("behaviour") else '<span class="na">not stated by the stage</span>'
    out.append(_table(["stage", "method", "failure point", "measured limit", "how it fails"],
                      [[_fmt(r.get("stage")), _fmt(r.get("method")), _fmt(r.get("what", r.get("failure"))),
                        measured(r), how(r)] for r in rows], "stab"))
    return "".join(out)


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def html_to_pdf(html_file: Path, pdf_file: Path) -> str:
    """Print ``html_file`` to PDF; returns the backend used ("chromium" or "matplotlib")."""
    exe = chromium()
    if exe:
        with tempfile.TemporaryDirectory() as profile, tempfile.TemporaryDirectory() as outdir:
            tmp_pdf = Path(outdir) / "report.pdf"
            cmd = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--no-pdf-header-footer",
                   f"--print-to-pdf={tmp_pdf}", html_file.resolve().as_uri()]
            try:
                subprocess.run(cmd, check=True, capture_output=True, timeout=120)
                if tmp_pdf.is_file() and tmp_pdf.stat().st_size > 0:
                    atomic_write_bytes(pdf_file, tmp_pdf.read_bytes())
                    return "chromium"
            except (subprocess.SubprocessError, OSError):
                pass
    return _pdf_matplotlib(html_file, pdf_file)


def _pdf_matplotlib(html_file: Path, pdf_file: Path) -> str:
    """Fallback PDF: the summary text page plus one page per embedded figure."""
    import io
    import re

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_pdf import PdfPages

    text = html_file.read_text()
    plain = re.sub(r"<img[^>]*>", "", text)
    plain = re.sub(r"<(br|/p|/tr|/h\d|/div)>", "\n", plain)
    plain = html.unescape(re.sub(r"<[^>]+>", " ", re.sub(r"<style>.*?</style>", "", plain, flags=re.S)))
    lines = [ln.strip() for ln in plain.splitlines() if ln.strip()]
    buf = io.BytesIO()
    with PdfPages(buf) as pdf:
        for i in range(0, max(1, len(lines)), 60):
            fig = plt.figure(figsize=(8.27, 11.69))
            fig.text(0.05, 0.97, "\n".join(lines[i:i + 60]), va="top", family="monospace", fontsize=6.5)
            pdf.savefig(fig)
            plt.close(fig)
        for m in re.finditer(r'src="data:image/png;base64,([^"]+)"', text):
            img = mpimg.imread(io.BytesIO(base64.b64decode(m.group(1))), format="png")
            fig = plt.figure(figsize=(8.27, 11.69))
            ax = fig.add_axes([0.05, 0.3, 0.9, 0.65])
            ax.imshow(img)
            ax.axis("off")
            pdf.savefig(fig)
            plt.close(fig)
    atomic_write_bytes(pdf_file, buf.getvalue())
    return "matplotlib"


def build_report(run_dir: str | Path, *, pdf: bool = True) -> dict:
    """Write ``report.html`` (and ``report.pdf``) into ``run_dir``; returns paths and backend.

    A study folder (it holds ``study.json``) gets the study report (:mod:`rpud.report.study`)."""
    run_dir = Path(run_dir)
    if (run_dir / "study.json").is_file():
        from .study import build_study_report
        return build_study_report(run_dir, pdf=pdf)
    doc, figures = build_html(run_dir)
    html_file = atomic_write_text(run_dir / "report.html", doc)
    out = {"html": html_file, "figures": figures, "pdf": None, "pdf_backend": None}
    if pdf:
        out["pdf_backend"] = html_to_pdf(html_file, run_dir / "report.pdf")
        out["pdf"] = run_dir / "report.pdf"
    return out
