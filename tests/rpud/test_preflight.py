"""Cross-field checks before anything runs (DESIGN.md s10): the seven inputs that used to pass
`rpud config check`, run the upstream stages and end in a traceback are now one line
`rpud: error: KEY = VALUE ...; allowed: ...` from `config check`, `run` and the stage commands,
before any stage starts (every stage's solve is replaced by one that fails the test)."""
from __future__ import annotations

import re
import socket
import time

import pytest

import chips
import impact
from rpud.cli import main
from rpud.config import ConfigError, resolve
from rpud.pipeline import preflight
from rpud.stages import available, params_classes, presets


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch):
    monkeypatch.setenv("RPUD_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def nothing_runs(monkeypatch):
    """Every stage's solve replaced by one that fails the test: a refusal must come first."""
    for st in available().values():
        monkeypatch.setattr(st.module, "solve", _must_not_run)


def _must_not_run(*args, **kwargs):
    raise AssertionError("a stage ran although its input was refused")


def _one_error(capsys) -> str:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rpud: error: "), cap.err
    assert cap.out == "", cap.out                 # nothing printed: no stage, no "running"
    return lines[0]


def _allowed(line: str) -> tuple[str, float]:
    """('<=' or '<' or '>', number) of the message's 'allowed: OP NUMBER' (the limit it quotes)."""
    m = re.search(r"allowed: (<=|<|>) (?:[\w.]+ = )?([-+0-9.e]+)", line)
    assert m, line
    return m.group(1), float(m.group(2))


def _config(*sets: str):
    stages = available()
    return resolve(params_classes(stages), sets=list(sets), stage_presets=presets(stages)), stages


# key, bad value, the stage command, the words of the message
CASES = {
    "borehole": ("chips.transport.borehole_diameter", "2.5e-3", "chips",
                 ["chips.transport.borehole_diameter = 0.0025 m", "allowed: > ", "0.003 m"]),
    # the reference flute: radial gap (3.3 - 1.0) / 2 mm = 1.15 mm between shaft and wall
    "d_max": ("chips.transport.d_max", "1.5e-3", "chips",
              ["chips.transport.d_max = 0.0015 m", "allowed: < 0.00115 m"]),
    # flute top at rest = clearance (d_max = 1 mm) + 12 mm flute (coupled tool: amplitude 0)
    "h_bed": ("chips.transport.h_bed", "15e-3", "chips",
              ["chips.transport.h_bed = 0.015 m", "flute", "allowed: < 0.013 m"]),
    "penalty_dt": ("impact.penalty.dt", "1e-7", "impact",
                   ["impact.penalty.dt = 1e-07 s", "contact", "allowed: <= "]),
    "dt_fraction": ("chips.dt_fraction", "0.3", "chips",
                    ["chips.dt_fraction = 0.3", "Rayleigh", "Hertz", "allowed: <= 0.2223"]),
}
EXTRA = {"penalty_dt": ['impact.method="penalty"']}


def _sets(name: str, value: str | None = None) -> list[str]:
    key, bad = CASES[name][:2]
    return EXTRA.get(name, []) + [f"{key}={bad if value is None else value}"]


def _argv_sets(name: str, value: str | None = None) -> list[str]:
    return [a for s in _sets(name, value) for a in ("--set", s)]


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("how", ["config check", "run", "stage"])
def test_bad_input_is_one_error_before_any_stage(tmp_path, capsys, nothing_runs, name, how):
    key, bad, stage, words = CASES[name]
    cfg = tmp_path / "c.toml"
    cfg.write_text("")
    argv = {"config check": ["config", "check", str(cfg)],
            "run": ["run", "--out", "r", "--no-report"],
            "stage": [stage, "--out", "r", "--no-report"]}[how] + _argv_sets(name)
    t0 = time.perf_counter()
    assert main(argv) == 2
    wall = time.perf_counter() - t0
    line = _one_error(capsys)
    for w in words:
        assert w in line, (w, line)
    assert not (tmp_path / "r").exists()
    # no stage ran: the upstream stages took ~45 s before a chips refusal; the check is a few
    # closed-form limits (the impact contact-law fit is ~1 s of root finding)
    assert wall < 20.0, wall


@pytest.mark.parametrize("name", CASES)
def test_the_quoted_limit_is_the_boundary(name):
    """The quoted limit passes (it is rounded to 4 digits toward the allowed side, so a user who
    types it is not refused) and 2e-3 beyond it is refused (the rounding moves it by < 1e-3):
    the message's range is the check itself, not a neighbour of it."""
    config, stages = _config(*_sets(name))
    with pytest.raises(ConfigError) as err:
        preflight(config, stages)
    op, lim = _allowed(str(err.value))
    sign = 1.0 if op in ("<", "<=") else -1.0
    inside = lim if op in ("<=", ">=") else lim * (1 - sign * 1e-9)
    preflight(*_config(*_sets(name, repr(inside))))
    with pytest.raises(ConfigError):
        preflight(*_config(*_sets(name, repr(lim * (1 + sign * 2e-3)))))


def test_penalty_limit_is_where_the_stage_itself_refuses():
    """The limit preflight quotes (prescribed drive: every candidate known) is the one the
    penalty driver refuses above - the stage's own failure point, not a second guess."""
    p = impact.Params(method="penalty", t_end=1e-3, settle=0.0)
    p = _replace(p, drive=_replace(p.drive, source="prescribed"),
                 penalty=_replace(p.penalty, dt=1e-6))
    with pytest.raises(ValueError) as err:
        impact.preflight(p)
    _, lim = _allowed(str(err.value))
    with pytest.raises(ValueError, match="penalty.dt"):
        impact.solve(_replace(p, penalty=_replace(p.penalty, dt=lim * 1.001)))


def test_dt_fraction_limit_is_where_the_scene_itself_refuses():
    """box_settle checks its step before its first step: above the quoted fraction it refuses."""
    p = chips.Params(scene="box_settle", dt_fraction=0.5)
    with pytest.raises(ValueError) as err:
        chips.preflight(p)
    _, lim = _allowed(str(err.value))
    with pytest.raises(ValueError, match="exceeds the stable limit"):
        chips.solve(_replace(p, dt_fraction=lim * 1.001))
    chips.preflight(_replace(p, dt_fraction=0.5, unsafe_dt=True))     # the user's override


def _replace(obj, **kw):
    import dataclasses
    return dataclasses.replace(obj, **kw)


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_is_refused_fast(tmp_path, capsys, nothing_runs):
    addr = f"tcp://127.0.0.1:{_closed_port()}"
    t0 = time.perf_counter()
    assert main(["study", "motions", "--preset", "fast", "--executor", "dask", "--scheduler",
                 addr, "--out", "s"]) == 2
    wall = time.perf_counter() - t0
    line = _one_error(capsys)
    assert f"--scheduler = {addr}" in line and "allowed: " in line, line
    assert not (tmp_path / "s").exists()
    assert wall < 15.0, wall      # was dask's 30 s connect timeout; now a refused connect


def test_scheduler_without_dask_executor_is_refused(tmp_path, capsys):
    assert main(["study", "motions", "--scheduler", "tcp://127.0.0.1:8786", "--out", "s"]) == 2
    assert "--scheduler is only for --executor dask" in _one_error(capsys)
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("argv", [["run", "--no-report"], ["transducer", "--no-report"],
                                  ["study", "motions", "--preset", "fast"]])
@pytest.mark.parametrize("out, words", [("afile/sub", ["--out = afile/sub", "below the file afile"]),
                                        ("afile", ["--out = afile", "is a file"])])
def test_out_below_a_file_is_refused(tmp_path, capsys, nothing_runs, argv, out, words):
    (tmp_path / "afile").write_text("not a folder")
    assert main(argv + ["--out", out]) == 2
    line = _one_error(capsys)
    for w in words + ["allowed: "]:
        assert w in line, (w, line)
    assert (tmp_path / "afile").read_text() == "not a folder"


def test_finished_run_folder_is_refused_before_anything_prints(tmp_path, capsys, nothing_runs):
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "summary.json").write_text("{}")
    assert main(["run", "--out", "r"]) == 2
    assert "--force" in _one_error(capsys)


def test_preflight_in_a_study_reference_is_refused(tmp_path, capsys, nothing_runs):
    assert main(["study", "sweep", "--preset", "fast", "--set", "chips.dt_fraction=0.3",
                 "--out", "s"]) == 2
    assert "chips.dt_fraction = 0.3" in _one_error(capsys)
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("preset", [None, "fast", "paper"])
def test_default_config_passes_preflight(tmp_path, capsys, preset):
    stages = available()
    config = resolve(params_classes(stages), preset=preset, stage_presets=presets(stages))
    preflight(config, stages)
    cfg = tmp_path / "empty.toml"
    cfg.write_text("")
    assert main(["config", "check", str(cfg)] + (["--preset", preset] if preset else [])) == 0
    assert capsys.readouterr().out.strip() == f"{cfg}: OK"


@pytest.mark.parametrize("sets", [
    ['impact.method="penalty"'],                                       # the default penalty dt
    ["chips.transport.fidelity=clumps", "chips.dt_fraction=0.3"],      # clumps adapt their dt
    ["chips.unsafe_dt=true", "chips.dt_fraction=0.3"],                 # the user's override
    ['chips.tool.source="prescribed"', "chips.tool.amplitude=0.0",     # rotary-only, long flute
     "chips.auger.flute_length=15e-3", "chips.transport.h_bed=8e-3"],
])
def test_physical_scenes_pass(sets):
    preflight(*_config(*sets))
