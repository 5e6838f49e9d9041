"""Design-review report of a run folder: one self-contained ``report.html`` and a ``report.pdf``.

Everything comes from the run folder (``summary.json``, ``config.toml``, the stage folders'
exported figures), so ``rpud report RUN_DIR`` can rebuild it at any time. Sections:
cover (design, date, config hash, versions, command), requirements (pass/fail of the
``targets`` section), one section per stage (key figures, its key numbers, the fidelity used),
speed-vs-accuracy charts, stability limits, assumptions with sources, warnings.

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

STAGE_TITLES = {
    "transducer": "Transducer (piezoelectric stack)",
    "impact": "Impact unit (free mass, tool, rock)",
    "rotary": "Rotary unit (V-oscillator, friction drive)",
    "chips": "Chip removal (DEM)",
}

# What each stage's figures show, for a reader without the code (by file-name stem fragment).
FIGURE_CAPTIONS = {
    "admittance": "Admittance |Y| and phase over frequency; f_r and f_a marked.",
    "mode": "Working longitudinal mode shape.",
    "raster": "Impact event raster: which pair hit when.",
    "interval": "Histogram of the intervals between tool impacts (the motion is not periodic).",
    "tool_displacement": "Tool displacement z_tool(t) passed to the chip stage.",
    "torque_speed": "Torque-speed curve of the friction drive with the operating point.",
    "ellipse": "Tip ellipse of the V-oscillator.",
    "k_re": "Chip removal fraction K_re(t).",
    "trajectory": "Trajectory of selected chips.",
    "tradeoff": "Speed against accuracy: error vs wall time over the stage's fidelity knobs.",
}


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
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, dict):
        return ", ".join(f"{k} = {_fmt(x)}" for k, x in v.items())
    return html.escape(str(v))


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
.kv td:first-child{font-family:monospace;white-space:nowrap}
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
             ["machine", _fmt(f"{v.get('cpu', '?')}, {v.get('nproc', '?')} cores")],
             ["versions", _fmt({k: x for k, x in v.items() if k not in ("cpu", "nproc", "platform")})],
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
                     f"{' (reused from cache)' if s.get('cached') else ''}.</p>")
        rows = [[html.escape(k), _fmt(x)] for k, x in s.items()
                if k not in ("warnings", "files", "coupled_to", "cached", "wall_s")
                and not isinstance(x, list)
                and not (isinstance(x, dict) and any(isinstance(v, (list, dict)) for v in x.values()))]
        parts.append(_table(["figure", "value"], rows, "kv"))
        for rel in s.get("files", []):
            p = run_dir / rel
            if p.suffix.lower() in (".png", ".svg") and p.is_file():
                figures.append(p)
                parts.append(f"<figure>{_img_tag(p, p.stem)}<figcaption>{html.escape(_caption(p))}"
                             f" <code>{html.escape(rel)}</code></figcaption></figure>")

    parts.append(_tradeoff_section(run_dir, figures))
    parts.append(_stability_section(run_dir))
    parts.append("<h2 id='assumptions'>Assumptions and sources</h2>")
    if cfg is not None:
        rows = [[f"<code>{html.escape(a['key'])}</code>", _fmt(a["value"]), html.escape(a["unit"]),
                 html.escape(a["doc"]), html.escape(a["source"])] for a in assumptions(cfg)]
        parts.append(_table(["key", "value", "unit", "meaning", "source"], rows) if rows
                     else "<p>No key is labelled as an assumption.</p>")
    parts.append("<h2 id='warnings'>Warnings raised during the run</h2>")
    warns = summary.get("warnings", [])
    parts.append("".join(f'<div class="warn">{html.escape(w)}</div>' for w in warns) if warns
                 else "<p>None.</p>")
    doc = ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
           f"<title>rpud report - {html.escape(str(summary.get('design', '')))}</title>"
           f"<style>{CSS}</style></head><body>{''.join(parts)}</body></html>")
    return doc, figures


def _tradeoff_section(run_dir: Path, figures: list[Path]) -> str:
    out = ["<h2 id='tradeoff'>Speed against accuracy</h2>"]
    found = sorted((run_dir / "tradeoff").glob("*.png")) if (run_dir / "tradeoff").is_dir() else []
    if not found:
        docs_img = Path(__file__).resolve().parents[2] / "docs" / "img"
        found = sorted(docs_img.glob("*tradeoff*.png")) if docs_img.is_dir() else []
        if found:
            out.append("<p>Charts from the project documentation (<code>docs/img</code>); "
                       "run <code>rpud tradeoff --out RUN_DIR</code> to measure them on this machine.</p>")
    if not found:
        out.append("<p>No speed-vs-accuracy chart available: run <code>rpud tradeoff</code>.</p>")
    for p in found:
        figures.append(p)
        out.append(f"<figure>{_img_tag(p, p.stem)}<figcaption>{html.escape(_caption(p))} "
                   f"<code>{html.escape(p.name)}</code></figcaption></figure>")
    return "".join(out)


def _stability_section(run_dir: Path) -> str:
    out = ["<h2 id='stability'>Stability: where each method fails</h2>"]
    f = run_dir / "tradeoff" / "stability.json"
    if not f.is_file():
        out.append("<p>Not measured for this run: <code>rpud tradeoff</code> finds and records each "
                   "method's failure point.</p>")
        return "".join(out)
    rows = json.loads(f.read_text())
    named = ("stage", "method", "what", "failure", "limit", "behaviour")

    def measured(r: dict) -> str:
        if r.get("limit") is not None:
            return _fmt(r["limit"])
        return "; ".join(f"{k.replace('_', ' ')} = {_fmt(v)}" for k, v in r.items()
                         if k not in named and not isinstance(v, (list, dict)))
    out.append(_table(["stage", "method", "failure point", "measured limit", "how it fails"],
                      [[_fmt(r.get("stage")), _fmt(r.get("method")), _fmt(r.get("what", r.get("failure"))),
                        measured(r), _fmt(r.get("behaviour", ""))] for r in rows]))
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
    """Write ``report.html`` (and ``report.pdf``) into ``run_dir``; returns paths and backend."""
    run_dir = Path(run_dir)
    doc, figures = build_html(run_dir)
    html_file = atomic_write_text(run_dir / "report.html", doc)
    out = {"html": html_file, "figures": figures, "pdf": None, "pdf_backend": None}
    if pdf:
        out["pdf_backend"] = html_to_pdf(html_file, run_dir / "report.pdf")
        out["pdf"] = run_dir / "report.pdf"
    return out
