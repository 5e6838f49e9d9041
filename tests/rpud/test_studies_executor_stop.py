"""A study stopped from outside (SIGTERM, or SIGKILL of the parent) leaves no worker running
its case on: such a worker burns a core for nothing (the parent writes the results) and races a
restarted study in the same case folder."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

SCRIPT = textwrap.dedent("""
    import os, sys, time
    from rpud.studies.executors import run_local

    def slow(path):
        open(path, "w").write(str(os.getpid()))
        time.sleep(120)
        return True, {}

    if __name__ == "__main__":
        run_local(slow, [("a", (sys.argv[1],))], lambda *a: None, workers=1)
""")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:                                    # a zombie is dead for our purpose
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return True


def _start(tmp_path):
    script = tmp_path / "study.py"
    script.write_text(SCRIPT)
    pidfile = tmp_path / "worker.pid"
    parent = subprocess.Popen([sys.executable, str(script), str(pidfile)],
                              env={**os.environ, "PYTHONPATH": os.getcwd()})
    t0 = time.time()
    while not (pidfile.is_file() and pidfile.read_text()):
        assert time.time() - t0 < 120, "the worker never started"
        assert parent.poll() is None, "the study script died"
        time.sleep(0.2)
    return parent, int(pidfile.read_text())


def _gone_within(pid: int, seconds: float) -> bool:
    t0 = time.time()
    while time.time() - t0 < seconds:
        if not _alive(pid):
            return True
        time.sleep(0.2)
    return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals and /proc: Linux")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_stopping_the_study_stops_its_worker(tmp_path, sig):
    parent, worker = _start(tmp_path)
    assert _alive(worker)
    parent.send_signal(sig)
    parent.wait(timeout=30)
    try:
        assert _gone_within(worker, 15), f"the worker {worker} outlived its study ({sig.name})"
    finally:
        if _alive(worker):
            os.kill(worker, signal.SIGKILL)
