"""Case cache, resume, corruption, failures, executors (local vs dask), CLI errors - synthetic runner."""
from __future__ import annotations

import json
import os

import pytest

from rpud.studies import SyntheticRunner, factors as F, motions, run_cases, sweep, taguchi
from rpud.studies.cases import Case, case_dir, read_result

EFF = {"amplitude": (-0.1, 0.0, 0.1), "speed": (0.0, 0.05, 0.2), "gravity": (0.05, 0.0, -0.05),
       "lift_angle": (0.01, 0.02, -0.03)}


def _logged(d):
    return sorted(p.split("-")[0] for p in os.listdir(d)) if os.path.isdir(d) else []


def _cases(n_seeds=2):
    return [Case.make(f"speed={v:g} seed {s}", F.factor_overrides({"speed": v}), s)
            for v in (0.0, 120.0, 240.0) for s in range(1, n_seeds + 1)]


def test_same_resolved_config_is_one_case():
    r = SyntheticRunner()
    ref = Case.make("ref", F.factor_overrides({}), 1)
    ref2 = Case.make("speed at reference", F.factor_overrides({"speed": F.FACTORS["speed"].reference}), 1)
    other_seed = Case.make("ref seed 2", F.factor_overrides({}), 2)
    assert r.case_id(ref) == r.case_id(ref2) != r.case_id(other_seed)


def test_resume_after_a_kill_runs_only_the_missing_cases(tmp_path):
    cases = _cases(4)                                  # 12 cases
    log1, log2 = tmp_path / "log1", tmp_path / "log2"
    seen = []

    def kill_after_4(cid, outcome):
        seen.append(cid)
        if len(seen) == 4:
            raise KeyboardInterrupt                  # the parent is stopped midway

    with pytest.raises(KeyboardInterrupt):
        run_cases(cases, SyntheticRunner(EFF, log_dir=str(log1), sleep_s=0.05), tmp_path / "s",
                  workers=2, progress=False, echo=lambda *a: None, on_result=kill_after_4)
    r2 = SyntheticRunner(EFF, log_dir=str(log2))
    ids = [r2.case_id(c) for c in cases]
    finished = [i for i in ids if read_result(case_dir(tmp_path / "s", i), i)[0] is not None]
    assert len(finished) == 4
    rep = run_cases(cases, r2, tmp_path / "s", workers=2, progress=False, echo=lambda *a: None)
    assert rep.cached == 4 and rep.ran == 8 and rep.failed == 0
    assert _logged(log2) == sorted(i[:16] for i in ids if i not in finished)
    for c, i in zip(cases, ids):
        assert rep.outcomes[i].payload["K_re_final"] == pytest.approx(r2.value(c))
    rep3 = run_cases(cases, SyntheticRunner(EFF, log_dir=str(tmp_path / "log3")), tmp_path / "s",
                     workers=2, progress=False, echo=lambda *a: None)
    assert rep3.ran == 0 and rep3.cached == 12 and _logged(tmp_path / "log3") == []


def test_corrupted_result_is_detected_and_rerun(tmp_path):
    cases = _cases(1)
    r = SyntheticRunner(EFF)
    rep = run_cases(cases, r, tmp_path, workers=1, progress=False, echo=lambda *a: None)
    ids = rep.ids
    # 1: a value edited (valid JSON, wrong checksum); 2: a truncated file
    p0 = case_dir(tmp_path, ids[0]) / "result.json"
    obj = json.loads(p0.read_text())
    obj["payload"]["K_re_final"] = 0.999
    p0.write_text(json.dumps(obj))
    p1 = case_dir(tmp_path, ids[1]) / "result.json"
    p1.write_text(p1.read_text()[:40])
    assert read_result(p0.parent, ids[0])[1] == "checksum mismatch"
    assert read_result(p1.parent, ids[1])[1].startswith("unreadable")
    log = tmp_path / "log"
    msgs = []
    rep2 = run_cases(cases, SyntheticRunner(EFF, log_dir=str(log)), tmp_path, workers=1,
                     progress=False, echo=msgs.append)
    assert sorted(rep2.corrupt) == sorted(ids[:2])
    assert rep2.ran == 2 and rep2.cached == 1
    assert _logged(log) == sorted(i[:16] for i in ids[:2])
    assert rep2.outcomes[ids[0]].payload["K_re_final"] == pytest.approx(r.value(cases[0]))
    assert (p0.parent / "result.json.corrupt").is_file()
    assert any("checksum mismatch" in m for m in msgs)


def test_a_failing_case_is_reported_and_the_others_finish(tmp_path):
    r = SyntheticRunner(EFF, fail_if={"chips.tool.speed_rpm": 240.0})
    s = sweep.run(r, tmp_path, seeds=2, factor_levels={"speed": (0.0, 120.0, 240.0)}, workers=2,
                  progress=False, echo=lambda *a: None)
    assert s["cases_failed"] == 2 and s["cases_ran"] == 4
    assert all("invalid level combination" in f["error"] for f in s["failures"])
    rows = {row["level"]: row for row in s["K_re_final"]["speed"]}
    assert rows[240.0]["n"] == 0 and rows[120.0]["n"] == 2
    err = [p for p in (tmp_path / "cases").glob("*/error.json")]
    assert len(err) == 2 and "ValueError" in err[0].read_text()
    assert (tmp_path / "summary.json").is_file()


def test_taguchi_with_a_failed_run_reports_instead_of_analysing(tmp_path):
    r = SyntheticRunner(EFF, fail_if={"chips.tool.speed_rpm": 240.0})
    s = taguchi.run(r, tmp_path, seeds=1, workers=2, progress=False, echo=lambda *a: None)
    assert s["analysis"] is None and s["cases_failed"] == 9
    assert "no successful seed" in s["warnings"][0]


def test_taguchi_study_recovers_the_synthetic_optimum(tmp_path):
    r = SyntheticRunner(EFF)
    s = taguchi.run(r, tmp_path, seeds=2, workers=2, progress=False, echo=lambda *a: None)
    an = s["analysis"]
    best = an["confirmation"]["best_levels"]
    assert best["amplitude"] == 0.6e-3 and best["speed"] == 240.0 and best["gravity"] == 0.0
    assert best["lift_angle"] == 20.0
    opt = 0.4 + sum(max(e) for e in EFF.values())
    assert an["confirmation"]["predicted_K_re"] == pytest.approx(opt, abs=1e-12)
    assert an["confirmation"]["simulated_K_re"] == pytest.approx(opt, abs=1e-12)
    ss = {row["term"]: row["ss"] for row in an["anova_mean"]["rows"]}
    known = {f: 2 * 9 * sum((x - sum(e) / 3) ** 2 for x in e) for f, e in EFF.items()}  # r n/3 sum dev^2
    for f, v in known.items():
        assert ss[f] == pytest.approx(v, rel=1e-10)
    for name in ("taguchi_range.csv", "taguchi_anova.csv", "taguchi_runs.csv", "taguchi_confirmation.csv",
                 "main_effects.png", "k_re_curves_taguchi.png", "report.md", "summary.json"):
        assert (tmp_path / name).is_file(), name
    # a rerun reuses every case
    s2 = taguchi.run(r, tmp_path, seeds=2, workers=2, progress=False, echo=lambda *a: None)
    assert s2["cases_ran"] == 0 and s2["analysis"]["confirmation"] == an["confirmation"]


def test_motions_study_zeroes_speed_and_amplitude(tmp_path):
    r = SyntheticRunner(EFF)
    s = motions.run(r, tmp_path, seeds=2, workers=2, progress=False, echo=lambda *a: None)
    k = s["K_re_final"]
    ref = 0.4 + EFF["amplitude"][1] + EFF["speed"][1] + EFF["gravity"][1] + EFF["lift_angle"][1]
    assert k["rotary+impact"]["mean"] == pytest.approx(ref)
    assert k["impact only"]["mean"] == pytest.approx(ref - EFF["speed"][1] + EFF["speed"][0])
    assert k["rotary only"]["mean"] == pytest.approx(ref - EFF["amplitude"][1] + EFF["amplitude"][0])
    assert (tmp_path / "k_re_curves_motions.png").is_file()


def test_a_different_finished_study_is_not_overwritten_without_force(tmp_path):
    r = SyntheticRunner(EFF)
    sweep.run(r, tmp_path, seeds=1, factor_levels={"speed": (0.0, 240.0)}, workers=1,
              progress=False, echo=lambda *a: None)
    with pytest.raises(ValueError, match="--force"):
        sweep.run(r, tmp_path, seeds=1, factor_levels={"speed": (0.0, 120.0)}, workers=1,
                  progress=False, echo=lambda *a: None)


def test_dask_local_cluster_gives_the_same_numbers_as_local(tmp_path):
    pytest.importorskip("dask.distributed")
    r = SyntheticRunner(EFF, noise=0.01)
    kw = dict(seeds=1, workers=2, progress=False, echo=lambda *a: None)
    loc = taguchi.run(r, tmp_path / "local", executor="local", **kw)
    dsk = taguchi.run(r, tmp_path / "dask", executor="dask", **kw)
    assert dsk["cases_ran"] == loc["cases_ran"] == 28
    a, b = loc["analysis"], dsk["analysis"]
    assert a["range_mean"] == b["range_mean"] and a["anova_mean"] == b["anova_mean"]
    assert a["confirmation"]["simulated_K_re"] == b["confirmation"]["simulated_K_re"]
    assert (tmp_path / "local" / "taguchi_anova.csv").read_text() == \
        (tmp_path / "dask" / "taguchi_anova.csv").read_text()


def test_cli_rejects_bad_factor_flags(capsys):
    from rpud.cli import main
    assert main(["study", "sweep", "--factor", "nosuch=1,2"]) == 2
    assert "not a known factor" in capsys.readouterr().err
    assert main(["study", "taguchi", "--factor", "speed=0,240"]) == 2
    assert "exactly 3" in capsys.readouterr().err
    assert main(["study", "motions", "--factor", "speed=0,240"]) == 2
    assert main(["study", "taguchi", "--seeds", "0"]) == 2
    assert "--seeds 0" in capsys.readouterr().err
    assert main(["study", "sweep", "--factor", "speed"]) == 2
    assert "name=level" in capsys.readouterr().err


def test_factor_table_matches_design_md():
    assert F.FACTORS["amplitude"].taguchi == (0.0, 0.3e-3, 0.6e-3)
    assert F.FACTORS["frequency"].taguchi == (0.0, 50.0, 100.0)
    assert F.FACTORS["speed"].taguchi == (0.0, 120.0, 240.0)
    assert F.FACTORS["speed"].sweep == (0.0, 80.0, 160.0, 240.0)
    assert F.FACTORS["gravity"].taguchi == (0.0, 1.63, 3.26)
    assert F.FACTORS["lift_angle"].taguchi == (15.0, 20.0, 25.0)
    assert F.factor_overrides({})["chips.tool.source"] == "prescribed"
    assert F.reference_overrides()["chips.auger.lift_angle_deg"] == 20.0
    assert F.parse_factor_arg("speed=0,80,160,240") == ("speed", (0.0, 80.0, 160.0, 240.0))


def test_workers_run_numba_with_one_thread(tmp_path):
    # local (spawned pool) and an existing dask cluster reached by --scheduler ADDR, started
    # here *without* any worker environment: worker_init must cap numba on its own
    distributed = pytest.importorskip("dask.distributed")
    cases = _cases(1)[:2]
    r = SyntheticRunner(EFF, probe_numba=True)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        for ex, sched in (("local", None), ("dask", cluster.scheduler_address)):
            rep = run_cases(cases, r, tmp_path / ex, executor=ex, workers=2, scheduler=sched,
                            progress=False, echo=lambda *a: None)
            assert rep.ran == 2
            for o in rep.outcomes.values():
                assert o.payload["worker"]["numba_threads"] == 1
                assert o.payload["worker"]["NUMBA_NUM_THREADS"] == "1"
                assert o.payload["worker"]["pid"] != os.getpid()


class NewCode(SyntheticRunner):
    """The synthetic runner after a code change (module level: the spawned workers unpickle it)."""

    def code_version(self):
        return "synthetic v2"


def test_a_result_from_older_code_is_rerun(tmp_path):
    cases = _cases(1)[:1]
    run_cases(cases, SyntheticRunner(EFF), tmp_path, workers=1, progress=False, echo=lambda *a: None)
    rep = run_cases(cases, NewCode(EFF), tmp_path, workers=1, progress=False, echo=lambda *a: None)
    assert rep.ran == 1 and rep.corrupt == []
    assert rep.outcomes[rep.ids[0]].payload["code_version"] == "synthetic v2"


def test_default_sweep_runs_the_shared_reference_point_once(tmp_path):
    s = sweep.run(SyntheticRunner(EFF), tmp_path, seeds=1, workers=2, progress=False, echo=lambda *a: None)
    # 3 + 3 + 4 + 3 + 3 = 16 level points; the reference (0.3 mm, 50 Hz, 1.63, 20 deg) is one
    # of the levels of four sweeps (speed's sweep levels 0/80/160/240 miss 120): 16 - 3 = 13
    assert s["cases_total"] == 16 and s["cases_unique"] == 13 and s["cases_ran"] == 13
    ref = {row["level"]: row["mean"] for row in s["K_re_final"]["amplitude"]}[0.3e-3]
    assert ref == pytest.approx({row["level"]: row["mean"] for row in s["K_re_final"]["gravity"]}[1.63])
    assert (tmp_path / "k_re_curves_speed.png").is_file() and (tmp_path / "sweep_finals.png").is_file()


def test_progress_line_counts_and_is_off_without_a_tty():
    import io
    buf = io.StringIO()
    from rpud.studies.executors import CaseProgress
    p = CaseProgress(5, 2, label="t", enabled=True, stream=buf)
    p.update(True)
    p.update(False)
    p.show(force=True)
    line = buf.getvalue().split("\r")[-1]
    assert "1/5 done, 2 running, 1 failed, ETA" in line
    quiet = io.StringIO()                       # StringIO is not a TTY: off by default
    q = CaseProgress(5, 2, stream=quiet)
    q.update(True)
    q.close()
    assert quiet.getvalue() == ""


def test_study_table_in_the_config_file(tmp_path):
    from rpud.studies.cli import _load
    cfg = tmp_path / "c.toml"
    cfg.write_text('[study]\nseeds = 2\n[study.factors]\nspeed = [0, 80]\n[design]\nseed = 5\n')
    data, table = _load(type("A", (), {"config": str(cfg)})())
    assert data == {"design": {"seed": 5}} and table == {"seeds": 2, "factors": {"speed": [0, 80]}}
    cfg.write_text('[study]\nseed = 2\n')
    with pytest.raises(ValueError, match="study.seed"):
        _load(type("A", (), {"config": str(cfg)})())
