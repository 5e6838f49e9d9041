"""The kernels of a default transport run compile from an empty kernel cache in a fresh process.

The rest of the suite compiles kernels in one process, where what compiles can depend on what
compiled before: numba's inliner refused a shared body for `forces.kick_and_forces` and its
scan twin ("calling a closure with *args") in every fresh run while the tests that call it
passed, and a serial twin that allocates passes once the parallel build typed the allocating
helper first (docs/performance.md, session 13). A fresh `rpud run` on a new machine is such a
process, so one short transport run (the fast preset, one thread, 2 ms) is compiled here in a
subprocess with an empty NUMBA_CACHE_DIR (~1 min)."""
import os
import subprocess
import sys

CODE = """
import chips
from chips.scenes import transport as T
from rpud.config import resolve
from rpud.stages import available, params_classes, presets
st = available()
sets = ['chips.tool.source="prescribed"', "chips.transport.t_end=0.002", "chips.threads=1"]
p = resolve(params_classes(st), preset="fast", sets=sets,
            stage_presets=presets(st)).sections["chips"]
out = T.run(p, p.transport, p.auger, p.gravity,
            chips.ToolMotion(p.tool.amplitude, p.tool.frequency, p.tool.speed_rpm))
assert out["summary"]["t_end_s"] > 0.0019, out["summary"]["t_end_s"]
"""


def test_a_transport_run_compiles_from_an_empty_kernel_cache(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    run = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True,
                         timeout=900, env=env, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
