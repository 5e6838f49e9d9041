"""The study report (rpud.report.study) on synthetic studies: sections, figures, failures, PDF, CLI."""
from __future__ import annotations

import base64
import csv
import json
import re
import shutil

import pytest

import rpud.report
from rpud.report.study import build_study_report, is_study_dir
from rpud.studies import SyntheticRunner, motions, sweep, taguchi

EFF = {"amplitude": (-0.1, 0.0, 0.1), "speed": (0.0, 0.05, 0.2), "gravity": (0.05, 0.0, -0.05),
       "lift_angle": (0.01, 0.02, -0.03)}
QUIET = dict(workers=1, progress=False, echo=lambda *a: None)
FAILED_LABEL = "L27 run 5 seed 2"


class FailOneCase(SyntheticRunner):
    """The synthetic response, except that one case raises (as a DEM case that blew up would)."""

    def run(self, case, folder):
        if case.label == FAILED_LABEL:
            raise RuntimeError("overlap exceeded 5 % of the radius (synthetic)")
        return super().run(case, folder)


def _pages(pdf: bytes) -> int:
    return len(re.findall(rb"/Type\s*/Page[^s]", pdf))


@pytest.fixture(scope="module")
def tag(tmp_path_factory):
    # mu = 0.05 puts some runs' K_re below the S/N floor -> the floor warning
    folder = tmp_path_factory.mktemp("study") / "taguchi"
    summary = taguchi.run(FailOneCase(EFF, mu=0.05), folder, seeds=3, **QUIET)   # the default 3
    return folder, summary


def test_taguchi_study_ends_with_a_full_report(tag):
    folder, summary = tag
    assert summary["report"]["html"] == str(folder / "report.html")
    text = (folder / "report.html").read_text()
    for sec in ("cover", "warnings", "design", "runs", "range", "anova", "sn", "main-effects",
                "curves", "confirmation", "failures"):
        assert f"id='{sec}'" in text, sec
    # cover: kind, date, hash, versions, command
    assert "Taguchi L27 study" in text and summary["finished_utc"] in text
    assert re.search(r"study hash</td><td><code>[0-9a-f]{64}</code>", text)
    assert "numpy = " in text and "<td>command</td><td><code>" in text
    # every L27 run is a row; the failed case's missing seed shows as '-', not as a number
    runs = text[text.index("id='runs'"):text.index("id='range'")]
    assert len(re.findall(r"<tr><td>\d+</td>", runs)) == 27
    # ANOVA with percent contribution, for both responses; its total is 100 %
    anova = text[text.index("id='anova'"):text.index("id='sn'")]
    assert "percent" in anova and anova.count("<td>total</td>") == 2
    rows = list(csv.reader((folder / "taguchi_anova.csv").read_text().splitlines()))[1:]
    share = sum(float(r[6]) for r in rows if r[0] == "K_re" and r[1] != "total")
    assert share == pytest.approx(100.0, abs=1e-3)   # terms + error add up (CSV: 6 digits)
    # the failed case with its reason, in the warnings and in the failures table
    warn = text[text.index("id='warnings'"):text.index("id='design'")]
    assert FAILED_LABEL in warn and "overlap exceeded 5 %" in warn
    assert "S/N: K_re &lt; 0.001 raised to the floor" in warn
    sn_warn = next(w for w in summary["warnings"] if w.startswith("S/N: K_re <"))
    floored = sn_warn.split("runs ")[1].split(" (")[0]                     # e.g. "[4, 5, 7]"
    assert f"S/N: {len(json.loads(floored))} of 27 runs have a seed below the floor" in warn
    assert summary["analysis"]["confirmation"]["predicted_SN_dB"] > 0       # additive S/N overshoots
    assert "above 0 dB" in warn and "not physical" in warn
    fails = text[text.index("id='failures'"):]
    assert FAILED_LABEL in fails and "RuntimeError" in fails and "error.json" in fails
    # confirmation: predicted vs simulated (the synthetic response is additive: they agree)
    conf = summary["analysis"]["confirmation"]
    assert conf["simulated_K_re"] == pytest.approx(conf["predicted_K_re"], abs=1e-9)
    assert "predicted" in text[text.index("id='confirmation'"):]


def test_every_figure_the_study_wrote_is_embedded(tag):
    folder, summary = tag
    text = (folder / "report.html").read_text()
    assert "src=\"file:" not in text and "Figure missing" not in text
    embedded = [base64.b64decode(m) for m in re.findall(r'src="data:image/png;base64,([^"]+)"', text)]
    for name in summary["figures"]:
        assert (folder / name).is_file()
        assert (folder / name).read_bytes() in embedded, name
    pdf = (folder / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and _pages(pdf) >= 1


def test_pdf_falls_back_to_matplotlib_without_chromium(tag, monkeypatch, tmp_path):
    import shutil
    folder = tmp_path / "copy"
    shutil.copytree(tag[0], folder)
    monkeypatch.setattr(rpud.report, "chromium", lambda: None)
    out = build_study_report(folder)
    assert out["pdf_backend"] == "matplotlib"
    pdf = out["pdf"].read_bytes()
    assert pdf.startswith(b"%PDF") and _pages(pdf) >= 1 + len(out["figures"])   # text + one per figure
    assert re.search(rb"/Subtype\s*/Image", pdf)


def test_rpud_report_on_a_study_folder_rebuilds_it(tag, capsys):
    from rpud.cli import main
    folder, _ = tag
    (folder / "report.html").unlink()
    assert is_study_dir(folder)
    assert main(["report", str(folder), "--no-pdf"]) == 0
    assert str((folder / "report.html").resolve()) in capsys.readouterr().out
    assert "id='anova'" in (folder / "report.html").read_text()


def test_taguchi_without_analysis_says_why(tmp_path):
    r = SyntheticRunner(EFF, fail_if={"chips.tool.speed_rpm": 240.0})
    s = taguchi.run(r, tmp_path, seeds=1, confirm=False, **QUIET)
    assert s["analysis"] is None
    text = (tmp_path / "report.html").read_text()
    assert "No range analysis, ANOVA or confirmation" in text and "have no successful seed" in text
    fails = text[text.index("id='failures'"):]
    assert s["cases_failed"] == 9 and fails.count("<tr><td>L27 run ") == 9   # speed = 240 in 9 runs


def test_motions_and_sweep_reports(tmp_path):
    m = motions.run(SyntheticRunner(EFF), tmp_path / "m", seeds=1, **QUIET)
    text = (tmp_path / "m" / "report.html").read_text()
    assert "id='motions'" in text and text.count("data:image/png;base64,") == 1
    for motion, stats in m["K_re_final"].items():
        assert f"<td>{motion}</td>" in text and f"{stats['mean']:.4g}" in text
    sweep.run(SyntheticRunner(EFF), tmp_path / "s", seeds=1, factor_levels={"speed": (0.0, 240.0)}, **QUIET)
    text = (tmp_path / "s" / "report.html").read_text()
    assert "id='sweep'" in text and text.count("data:image/png;base64,") == 2   # finals + K_re(t)
    assert "<td>240 r/min</td>" in text


def test_unfinished_study_is_refused(tmp_path):
    (tmp_path / "study.json").write_text(json.dumps({"study": "taguchi", "spec": {}, "cases": []}))
    with pytest.raises(ValueError, match="not finished"):
        build_study_report(tmp_path)


PROBE = """<script>window.addEventListener('load', () => {
 const imgs = [...document.images];
 const ok = imgs.every(i => i.complete && i.naturalWidth > 0);
 const over = document.documentElement.scrollWidth > window.innerWidth + 1;
 const clipped = [...document.querySelectorAll('table')].filter(t => t.scrollWidth > t.clientWidth + 1).length;
 document.body.setAttribute('data-check', `imgs=${imgs.length} loaded=${ok} overflow=${over} clipped=${clipped}`);
});</script></body>"""


@pytest.mark.skipif(rpud.report.chromium() is None, reason="chromium not installed")
def test_study_report_renders_in_a_real_browser(tag, tmp_path):
    """Every figure loads, the page does not overflow and no table needs a scroll bar (a
    scrolled table would be cut off in the PDF) at the width of an A4 page (794 px less the print margins)."""
    import subprocess
    folder, summary = tag
    probe = tmp_path / "probe.html"
    probe.write_text((folder / "report.html").read_text().replace("</body>", PROBE))
    dom = subprocess.run([rpud.report.chromium(), *rpud.report.CHROMIUM_FLAGS,
                          f"--user-data-dir={tmp_path / 'prof'}", "--window-size=760,900",
                          "--virtual-time-budget=5000", "--dump-dom", probe.as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    m = re.search(r'data-check="imgs=(\d+) loaded=(\w+) overflow=(\w+) clipped=(\d+)"', dom)
    assert m, dom[-2000:]
    assert int(m.group(1)) == len(summary["figures"]) and m.group(2) == "true"
    assert m.group(3) == "false" and m.group(4) == "0"


def _text(html_text: str, start: str, end: str) -> str:
    """The plain text of the report between two anchors (tags dropped, spaces collapsed)."""
    part = html_text[html_text.index(start):html_text.index(end, html_text.index(start))]
    import html
    return html.unescape(re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", part)).replace(" :", ":"))


def test_sweep_and_motions_reports_say_which_effects_are_beyond_the_seed_scatter(tmp_path):
    lv = {"amplitude": (0.0, 0.3e-3, 0.6e-3), "gravity": (0.0, 1.63, 3.26)}
    sweep.run(SyntheticRunner({"amplitude": (-0.1, 0.0, 0.1)}, noise=0.01), tmp_path / "s", seeds=3,
              factor_levels=lv, **QUIET)
    html_text = (tmp_path / "s" / "report.html").read_text()
    text = _text(html_text, "id='sweep-effects'", "</table>")
    assert re.search(r"amplitude: effect beyond the seed scatter \(R = 0\.2, F = \S+, p = \S+\)", text)
    assert "gravity: not resolved by 3 seeds (R = 0, F = 0, p = 1)" in text
    assert "Montgomery" in text and "p < 0.05" in text
    motions.run(SyntheticRunner(EFF, noise=0.01), tmp_path / "m", seeds=3, **QUIET)
    text = _text((tmp_path / "m" / "report.html").read_text(), "id='motions-effects'", "id='failures'")
    assert "the three motions: effect beyond the seed scatter (R = " in text
    for a, b in motions.PAIRS:
        assert re.search(rf"{re.escape(a)} vs {re.escape(b)}: effect beyond the seed scatter "
                         r"\(difference -?[\d.]+ \+- [\d.e-]+, Welch t = ", text), (a, b)


def test_one_seed_gives_no_verdict_and_says_why(tmp_path):
    motions.run(SyntheticRunner(EFF), tmp_path, seeds=1, **QUIET)
    text = _text((tmp_path / "report.html").read_text(), "id='motions-effects'", "id='failures'")
    assert "the three motions: not tested: needs >= 2 seeds per level" in text
    assert "rotary+impact vs impact only: not tested: needs >= 2 seeds per group" in text


def test_taguchi_report_has_a_verdict_per_term(tag):
    folder, _ = tag
    text = _text((folder / "report.html").read_text(), "id='anova-verdicts'", "id='sn'")
    head = (folder / "taguchi_anova.csv").read_text().splitlines()[0]
    assert head.endswith(",pooled,p,beyond_scatter")
    for term in ("amplitude", "speed", "amplitude x speed"):
        assert f"{term}: " in text
    assert re.search(r"amplitude: (effect beyond the seed scatter \(F = \S+, p = \S+\)|not beyond)", text)


def test_a_study_folder_from_before_the_effects_still_renders(tag, tmp_path):
    import shutil
    m = tmp_path / "m"
    motions.run(SyntheticRunner(EFF, noise=0.01), m, seeds=2, **QUIET)
    s = tmp_path / "s"
    sweep.run(SyntheticRunner(EFF, noise=0.01), s, seeds=2, factor_levels={"speed": (0.0, 240.0)}, **QUIET)
    for folder, name in ((m, "motions_effects.csv"), (s, "sweep_effects.csv")):
        (folder / name).unlink()
        build_study_report(folder, pdf=False)
        text = (folder / "report.html").read_text()
        assert "not computed - rerun the study command; finished cases are cached" in text
        assert "beyond the seed scatter (" not in text
    old = tmp_path / "t"
    shutil.copytree(tag[0], old)
    rows = list(csv.reader((old / "taguchi_anova.csv").read_text().splitlines()))
    (old / "taguchi_anova.csv").write_text("\n".join(",".join(r[:9]) for r in rows) + "\n")   # old layout
    build_study_report(old, pdf=False)
    text = (old / "report.html").read_text()
    assert "id='anova'" in text and "p-values and verdicts: not computed - rerun the study command" in text


def test_cover_separates_this_invocations_wall_from_the_cases_wall(tag, tmp_path):
    # a study rerun from its finished cases takes ~1 s; the cover must not present that as
    # the study's cost: it says what the wall time is and sums the cases' own wall times
    folder, summary = tag
    walls = [w for w in summary["case_wall_s"] if isinstance(w, (int, float))]
    assert walls
    text = (folder / "report.html").read_text()
    assert "wall time (this invocation)" in text
    m = re.search(r"cases' wall time, summed</td><td>([0-9.e+-]+) h", text)
    assert m and float(m.group(1)) == pytest.approx(sum(walls) / 3600, rel=1e-2)
    copy = tmp_path / "rerun"                          # the module's folder stays as it is
    shutil.copytree(folder, copy)
    again = taguchi.run(FailOneCase(EFF, mu=0.05), copy, seeds=3, **QUIET)     # all cached
    assert again["cases_cached"] > 0
    assert "cost their own wall time" in (copy / "report.html").read_text()
