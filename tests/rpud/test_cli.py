"""The command line as a new user meets it: rpud run, config show/check, bad input."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from rpud.cli import main

TRANSDUCER_KEYS = {"f_r_hz", "f_a_hz", "k_eff2", "tip_amplitude_m", "rear_amplitude_m", "tip_phase_rad",
                   "current_a", "power_w", "bvd", "fidelity", "wall_s"}


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch):
    monkeypatch.setenv("RPUD_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)


def test_run_transducer_writes_summary(tmp_path, capsys):
    assert main(["run", "--only", "transducer", "--out", "r", "--no-report"]) == 0
    out = capsys.readouterr().out
    assert "run folder:" in out and "f_r_hz" in out
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert TRANSDUCER_KEYS <= set(s["transducer"]), TRANSDUCER_KEYS - set(s["transducer"])
    assert set(s["transducer"]["bvd"]) >= {"C0_f", "R1_ohm", "L1_h", "C1_f"}
    assert abs(s["transducer"]["f_r_hz"] - 20000.0) <= 100.0      # the tuned reference design
    # the same config again into a new folder comes from the cache; the old folder is protected
    assert main(["run", "--only", "transducer", "--out", "r2", "--no-report", "--quiet"]) == 0
    assert json.loads((tmp_path / "r2" / "summary.json").read_text())["transducer"]["cached"] is True
    assert main(["run", "--only", "transducer", "--out", "r", "--no-report", "--quiet"]) == 2
    assert "--force" in capsys.readouterr().err


@pytest.mark.parametrize("setting, words", [
    ("transducer.drive.voltag=3", ["unknown key", "transducer.drive.voltag", "voltage_amplitude"]),
    ("transducer.layers[0].length=-0.01", ["transducer.layers[0].length = -0.01", "> 0"]),
    ("transducer.drive.voltage_amplitude=0", ["voltage_amplitude = 0.0", "> 0"]),
    ("transducer.drive.voltage_amplitude=nan", ["voltage_amplitude = nan", "finite"]),
    ("transducer.layers[3].outlet_diameter=0.04", ["outlet_diameter", "0.04"]),
])
def test_bad_input_is_refused_before_any_work(tmp_path, capsys, setting, words):
    assert main(["run", "--only", "transducer", "--out", "bad", "--set", setting]) == 2
    err = capsys.readouterr().err
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "bad").exists()


def test_non_positive_definite_material_is_refused(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[transducer.materials.rubbery]\nkind = "isotropic"\nrho = 1000.0\nE = 1e9\nnu = 0.7\n'
                   '[[transducer.layers]]\nkind = "metal"\nmaterial = "rubbery"\nlength = 0.05\n'
                   'outer_diameter = 0.025\n')
    assert main(["config", "check", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "rubbery" in err and "nu" in err
    assert main(["run", str(cfg), "--only", "transducer", "--out", "bad"]) == 2
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize("tune, words", [("horn.lengthx", ["--tune horn.lengthx", "allowed: horn.length"]),
                                         ("layers[9].length", ["--tune layers[9].length", "out of range"])])
def test_tune_errors_are_one_line(tmp_path, capsys, tune, words):
    assert main(["transducer", "--tune", tune, "--out", "t", "--no-report"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rpud: error: "), err
    for w in words:
        assert w in err[0], (w, err)
    assert not (tmp_path / "t").exists()


def test_config_show_roundtrips(tmp_path, capsys):
    assert main(["config", "show", "--set", "transducer.drive.voltage_amplitude=150"]) == 0
    text = capsys.readouterr().out
    (tmp_path / "shown.toml").write_text(text)
    assert main(["config", "check", str(tmp_path / "shown.toml")]) == 0
    assert "voltage_amplitude = 150.0" in text


def test_console_script_help():
    out = subprocess.run([sys.executable, "-m", "rpud.cli", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "rpud run" in out.stdout


@pytest.mark.parametrize("flag, value", [("--jobs", "0"), ("--seeds", "0")])
def test_calibrate_repose_refuses_bad_counts(capsys, flag, value):
    assert main(["calibrate", "repose", flag, value, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{flag[2:]} = {value}" in err and "allowed: integer >= 1" in err


def test_calibrate_repose_tiny_in_two_processes(tmp_path, capfd):
    """A tiny calibration with both bracket ends poured in two processes: exit 1 (a 200-chip
    heap does not reach 41.5 deg), the fragment and a 2-line log written, the hint printed,
    and --quiet keeps the worker processes quiet too."""
    sets = ["--set", "chips.repose.n_chips=200", "--set", "chips.repose.tube_radius=1.5e-3",
            "--set", "chips.repose.lift_speed=0.05", "--set", "chips.repose.v_stop=0.01"]
    rc = main(["calibrate", "repose", *sets, "--max-iter", "3", "--jobs", "2", "--quiet",
               "--out", str(tmp_path / "cal.toml")])
    out, err = capfd.readouterr()        # file descriptors: the workers' output too
    assert rc == 1 and "not bracketed" in out and "hint:" in err, err
    assert "pour (" not in err
    assert (tmp_path / "cal.toml").read_text().count("[chips.chip_chip]") == 1
    log = (tmp_path / "cal.log.jsonl").read_text().splitlines()
    assert sorted(json.loads(x)["rolling_friction"] for x in log) == [0.0, 2.0]
