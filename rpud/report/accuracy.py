"""The report section "Accuracy": each stage's error estimates and, for ``--accuracy``, what was
chosen, why, its expected error and cost, and what the most accurate setting would have cost."""
from __future__ import annotations

import html


def _e(v) -> str:
    try:
        return f"{float(v):.2g}"
    except (TypeError, ValueError):
        return html.escape(str(v))


def accuracy_section(summary: dict | None) -> str:
    summary = summary or {}
    out = ["<h2 id='accuracy'>Accuracy: error estimates and the chosen settings</h2>"]
    rows = []
    for name in summary.get("stages_run", []):
        for key, e in (summary.get(name, {}).get("error_estimates") or {}).items():
            if isinstance(e, dict):
                rows.append(f"<tr><td>{html.escape(name)}</td><td>{html.escape(key)}</td>"
                            f"<td>{_e(e.get('value'))}</td>"
                            f"<td>{html.escape(str(e.get('method', '')))}</td></tr>")
    if rows:
        out.append("<table><thead><tr><th>stage</th><th>figure</th><th>estimated relative "
                   "error</th><th>how it was obtained</th></tr></thead><tbody>"
                   + "".join(rows) + "</tbody></table>")
    acc = summary.get("accuracy")
    if not acc:
        out.append("<p>Settings as configured (no <code>--accuracy</code>).</p>")
        return "\n".join(out)
    timings = summary.get("timings_s", {})
    out.append(f"<p><code>--accuracy {acc['tolerance']:g}</code>: each stage ran the cheapest "
               "setting whose estimated error on its key figures is within it (table: "
               f"<code>{html.escape(str(acc.get('table', '')))}</code>).</p>")
    rows = []
    for name, r in acc.get("stages", {}).items():
        exp = r.get("expected_error") or {}
        worst = max((float(v) for v in exp.values()), default=float("nan"))
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in (
            html.escape(name), html.escape(str(r.get("chosen"))), _e(worst),
            _e(r.get("cost_s")), _e(timings.get(name, "-")),
            html.escape(str(r.get("most_accurate", "-"))), _e(r.get("most_accurate_cost_s", "-")),
            html.escape(str(r.get("note", ""))))) + "</tr>")
    out.append("<table><thead><tr><th>stage</th><th>chosen</th><th>expected error</th>"
               "<th>expected cost (s)</th><th>measured wall (s)</th><th>most accurate</th>"
               "<th>its cost (s)</th><th>why</th></tr></thead><tbody>" + "".join(rows)
               + "</tbody></table>")
    return "\n".join(out)
