"""A study case stopped mid-run goes on from its last chips checkpoint when the study is run
again, and its result equals the uninterrupted run's bit for bit (issue 19: the paper-preset
cases take minutes, and a stopped work period must not throw a half-finished case away)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rpud.studies import PipelineRunner
from rpud.studies import factors as F
from rpud.studies.cases import RUN_MARK, Case

SETS = ("chips.transport.t_end=0.06", "chips.checkpoint_interval=3000")


def _runner():
    return PipelineRunner(preset="fast", sets=SETS)


def _case():
    return Case.make("rotary+impact seed 1", F.factor_overrides({}), 1)


CHILD = """
import sys
from pathlib import Path
sys.path.insert(0, {root!r})
from tests.rpud.test_studies_case_resume import _runner, _case
_runner().run(_case(), Path({folder!r}))
"""


def test_a_stopped_case_resumes_from_its_checkpoint_to_the_same_result(tmp_path, monkeypatch):
    monkeypatch.setenv("RPUD_CACHE", str(tmp_path / "cache"))
    whole = _runner().run(_case(), tmp_path / "whole" / "run")
    assert "resumed_at_steps" not in whole
    folder = tmp_path / "stopped" / "run"
    env = {**os.environ, "RPUD_CACHE": str(tmp_path / "cache-child"),  # no cache hit
           "NUMBA_NUM_THREADS": "1"}
    root = str(Path(__file__).resolve().parents[2])
    child = subprocess.Popen([sys.executable, "-c", CHILD.format(root=root, folder=str(folder))],
                             env=env, cwd=root)
    ckpt = folder / "chips" / "chips_checkpoint.npz"
    t0 = time.monotonic()
    while not ckpt.exists() and child.poll() is None and time.monotonic() - t0 < 240:
        time.sleep(0.05)
    if child.poll() is not None:
        pytest.fail(f"the case finished (rc {child.returncode}) before it could be stopped")
    time.sleep(0.3)                                      # let the checkpoint's rename land
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert (folder.parent / RUN_MARK).is_file() and ckpt.is_file()
    assert not (folder / "summary.json").exists()        # it was stopped, not finished
    monkeypatch.setenv("RPUD_CACHE", str(tmp_path / "cache-resume"))   # empty: no hit
    again = _runner().run(_case(), folder)
    assert again.get("resumed_at_steps"), "the second run started over instead of resuming"
    assert again["K_re_final"] == whole["K_re_final"]
    assert again["K_re_t"] == whole["K_re_t"]
    # the resumed result went to the stage cache: the same case elsewhere is read from it
    third = tmp_path / "third" / "run"
    from_cache = _runner().run(_case(), third)
    assert json.loads((third / "summary.json").read_text())["chips"]["cached"] is True
    assert from_cache["K_re_final"] == whole["K_re_final"]
    assert from_cache["K_re_t"] == whole["K_re_t"]


def test_a_checkpoint_of_other_code_is_not_resumed(tmp_path, monkeypatch):
    """The mark names the code; a run started by other code starts over."""
    runner = _runner()
    case = _case()
    folder = tmp_path / "c" / "run"
    (folder / "chips").mkdir(parents=True)
    (folder / "chips" / "chips_checkpoint.npz").write_bytes(b"not a checkpoint")
    cid = runner.config(case)[0].hash()
    (folder.parent / RUN_MARK).write_text(json.dumps({"case_id": cid, "code_version": "old"}))
    assert runner._resumable(folder, cid, case) is None
    (folder.parent / RUN_MARK).write_text(json.dumps({"case_id": cid,
                                                      "code_version": runner.code_version(case)}))
    assert runner._resumable(folder, cid, case) == folder.parent / "chips_checkpoint.npz"
    assert runner._resumable(folder, "another id", case) is None
