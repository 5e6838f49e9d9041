"""The design-review report, from a small hand-made run folder (no physics needed)."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from rpud.report import CHROMIUM_FLAGS, build_report, chromium, requirements  # noqa: E402


def _run_folder(tmp_path, f_r=20800.0):
    run = tmp_path / "run"
    (run / "transducer").mkdir(parents=True)
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot([1, 2, 3], [1, 4, 9])
    fig.savefig(run / "transducer" / "admittance.png", dpi=80)
    plt.close(fig)
    summary = {"design": "test drill", "config_hash": "abc123", "command": ["rpud", "run"],
               "stages_run": ["transducer"], "stages_available": ["transducer"], "seed": 1,
               "started_utc": "2026-12-13T00:00:00+00:00", "total_wall_s": 0.5,
               "versions": {"rpud": "0.1.0", "cpu": "test cpu", "nproc": "2",
                            "cpu_target": "testcpu9 (avx2, fma)"},
               "warnings": ["transducer: analytic BVD used because ngspice was missing"],
               "transducer": {"f_r_hz": f_r, "fidelity": "tm1d", "wall_s": 0.1, "warnings": [],
                              "files": ["transducer/admittance.png"], "coupled_to": []}}
    (run / "summary.json").write_text(json.dumps(summary))
    return run


def test_requirements_fail_and_pass():
    t = {"f_r_hz": 20000.0, "f_r_tolerance_hz": 500.0, "speed_min_rpm": 100.0}
    rows = requirements({"transducer": {"f_r_hz": 20800.0}}, t)
    assert [r.status for r in rows] == ["FAIL", "n/a"]        # off target; rotary not run
    rows = requirements({"transducer": {"f_r_hz": 20100.0}, "rotary": {"speed_rpm": 120.0}}, t)
    assert [r.status for r in rows] == ["PASS", "PASS"]


def test_report_has_every_section_and_figure(tmp_path):
    run = _run_folder(tmp_path)
    out = build_report(run)
    text = out["html"].read_text()
    for sec in ("requirements", "transducer", "tradeoff", "stability", "assumptions", "warnings"):
        assert f"id='{sec}'" in text, sec
    assert '<span class="FAIL">FAIL</span>' in text         # 20.8 kHz is outside 20 kHz +- 0.5 kHz
    assert text.count("data:image/png;base64,") >= 1 and "analytic BVD" in text
    assert all(p.is_file() for p in out["figures"])
    pdf = out["pdf"].read_bytes()
    assert pdf.startswith(b"%PDF") and len(re.findall(rb"/Type\s*/Page[^s]", pdf)) >= 1
    assert re.search(rb"/Subtype\s*/Image", pdf)             # the figure is embedded


def test_machine_line_names_the_kernels_target(tmp_path):
    """The machine line carries what numba compiled for (one model name, other bits:
    docs/performance.md), and versions() reads it from LLVM's host CPU."""
    import llvmlite.binding as llvm
    from rpud.pipeline import versions
    text = build_report(_run_folder(tmp_path), pdf=False)["html"].read_text()
    assert "test cpu, 2 cores, kernels for testcpu9 (avx2, fma)" in text
    name = os.environ.get("NUMBA_CPU_NAME") or llvm.get_host_cpu_name()
    assert versions()["cpu_target"].startswith(name + " (")


def test_passing_target_reads_pass(tmp_path):
    text = build_report(_run_folder(tmp_path, f_r=20100.0), pdf=False)["html"].read_text()
    assert '<span class="PASS">PASS</span>' in text and '<span class="FAIL">' not in text


def test_unfinished_run_is_refused(tmp_path):
    (tmp_path / "half").mkdir()
    with pytest.raises(ValueError, match="summary.json"):
        build_report(tmp_path / "half")


CHECK = """<script>window.addEventListener('load', () => {
 const imgs = [...document.images];
 const ok = imgs.every(i => i.complete && i.naturalWidth > 0);
 const over = document.documentElement.scrollWidth > window.innerWidth + 1;
 document.body.setAttribute('data-check', `imgs=${imgs.length} loaded=${ok} overflow=${over}`);
});</script></body>"""


@pytest.mark.skipif(chromium() is None and not os.environ.get("CI"), reason="chromium not installed")
def test_report_renders_in_a_real_browser(tmp_path):
    exe = chromium()
    assert exe, "CI must install chromium (see README)"
    run = _run_folder(tmp_path)
    html_file = build_report(run, pdf=False)["html"]
    probe = tmp_path / "probe.html"
    probe.write_text(html_file.read_text().replace("</body>", CHECK))
    prof = tmp_path / "profile"
    dom = subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={prof}", "--window-size=1280,900",
                          "--virtual-time-budget=5000", "--dump-dom", probe.as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    m = re.search(r'data-check="imgs=(\d+) loaded=(\w+) overflow=(\w+)"', dom)
    assert m, dom[-2000:]
    assert int(m.group(1)) >= 1 and m.group(2) == "true" and m.group(3) == "false"
    shot = tmp_path / "shot.png"
    subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={prof}", "--window-size=1280,900",
                    f"--screenshot={shot}", html_file.as_uri()], capture_output=True, timeout=120)
    assert shot.is_file() and shot.stat().st_size > 5000
    shutil.copy(shot, tmp_path / "kept.png")


# --- speed against accuracy in the report: verdicts in words, failed sweeps, stability rows ---

def off_front_sweep(quick=False):
    """Toy stage: the default 'slow' is beaten by 'fast' and says why it is kept anyway."""
    import time
    rows = []
    # 10x apart: a loaded machine can overrun a short sleep by tens of ms
    for label, n, err in (("fast", 1, 1e-3), ("slow", 10, 2e-3), ("fine", 20, 1e-5)):
        t0 = time.perf_counter()
        time.sleep(0.01 * n)
        rows.append({"label": label, "wall_s": time.perf_counter() - t0, "error": err,
                     "metric": "toy", "default": label == "slow"})
    rows[1]["why"] = "the only method that also gives the torque-speed curve"
    return rows


def silent_sweep(quick=False):
    """Same points, but the stage gives no reason for its default."""
    return [{k: v for k, v in r.items() if k != "why"} for r in off_front_sweep(quick)]


def broken_sweep(quick=False):
    raise RuntimeError("mesher crashed: element quality 0.01 < 0.1")


def broken_stability(quick=False):
    raise ValueError("dt search diverged at dt = 3e-6 s")


def toy_stability(quick=False):
    return [{"method": "toy", "what": "dt beyond the CFL limit", "limit": "dt <= 1e-6 s",
             "behaviour": "refused (ValueError)"}]


def test_report_states_the_default_verdict_and_failed_sweeps(tmp_path, monkeypatch):
    from rpud import tradeoff
    for name, fn in (("toyA", "off_front_sweep"), ("toyB", "silent_sweep"), ("toyC", "broken_sweep")):
        monkeypatch.setitem(tradeoff.SWEEPS, name, (__name__, fn))
    monkeypatch.setitem(tradeoff.STABILITY, "toyA", (__name__, "toy_stability"))
    monkeypatch.setitem(tradeoff.STABILITY, "toyC", (__name__, "broken_stability"))
    run = _run_folder(tmp_path)
    lines = []
    summary = tradeoff.run(["toyA", "toyB", "toyC"], run / "tradeoff", echo=lines.append)
    assert summary["toyA"]["verdicts"][0]["status"] in ("off", "near")
    assert summary["toyA"]["verdicts"][0]["dominated_by"] == ["fast"]
    assert "RuntimeError: mesher crashed" in summary["toyC"]["error"]
    out = "\n".join(lines)
    assert "'fast'" in out and "torque-speed curve" in out and "no reason given" in out
    text = build_report(run, pdf=False)["html"].read_text()
    sec = text[text.index("id='tradeoff'"):text.index("id='stability'")]
    a = sec[sec.index("id='tradeoff-toyA'"):sec.index("id='tradeoff-toyB'")]
    b = sec[sec.index("id='tradeoff-toyB'"):sec.index("id='tradeoff-toyC'")]
    c = sec[sec.index("id='tradeoff-toyC'"):]
    assert "Default &#x27;slow&#x27;" in a and "&#x27;fast&#x27;" in a and "faster and" in a
    assert "also gives the torque-speed curve" in a and "no reason given" not in a
    assert '<span class="noreason">no reason given</span>' in b
    assert "mesher crashed: element quality 0.01" in c and "data:image" not in c
    stab = text[text.index("id='stability'"):text.index("id='assumptions'")]
    assert "dt &lt;= 1e-6 s" in stab and "dt search diverged" in stab
    assert "toyB" in stab and "no failure-point function" in stab


def test_report_names_missing_key_figures_and_units(tmp_path):
    text = build_report(_run_folder(tmp_path), pdf=False)["html"].read_text()
    assert "Figure missing: working mode shape" in text             # only the admittance exported
    assert "Figure missing: admittance" not in text
    assert "<td>f_r_hz</td><td>20800</td><td>Hz</td>" in text


def test_tradeoff_cli_prints_verdict_and_fails_on_a_raising_sweep(tmp_path, monkeypatch, capsys):
    from rpud import tradeoff
    from rpud.cli import main
    monkeypatch.setitem(tradeoff.SWEEPS, "toyA", (__name__, "off_front_sweep"))
    monkeypatch.setitem(tradeoff.SWEEPS, "toyC", (__name__, "broken_sweep"))
    assert main(["tradeoff", "toyA", "--out", str(tmp_path)]) == 0
    assert "Default 'slow'" in capsys.readouterr().out
    assert main(["tradeoff", "toyC", "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "FAILED: RuntimeError: mesher crashed" in out
    info = json.loads((tmp_path / "tradeoff" / "tradeoff.json").read_text())
    assert set(info) == {"toyA", "toyC"}                               # merged, not overwritten


def test_report_shows_crushed_chips_by_cause(tmp_path):
    from rpud.report import _crushing_table
    s = {"crushing_rule": "strength", "charge_mass_kg": 1e-5, "crushed": 3,
         "crushed_mass_kg": 4e-6, "fines_fraction": 0.4, "K_re_final": 0.3,
         "K_re_intact_final": 0.5, "max_overlap_ratio": 0.06, "v_max_m_s": 0.5,
         "crushed_by_cause": {"collision": {"chips": 0, "mass_kg": 0.0},
                              "pinch": {"chips": 2, "mass_kg": 3e-6},
                              "load": {"chips": 1, "mass_kg": 1e-6}}}
    html = _crushing_table(s)
    assert "Crushed chips (fines) by cause" in html and "of the intact chips 0.5" in html
    assert "<td>pinch</td><td>2</td><td>3e-06</td><td>0.3</td>" in html
    assert "<td>load</td><td>1</td><td>1e-06</td><td>0.1</td>" in html
    assert _crushing_table({"K_re_final": 0.3}) == ""
