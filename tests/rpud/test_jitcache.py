"""The kernel cache follows the sources a kernel is built from (rpud/jitcache.py): a kernel that
calls a compiled helper of another file runs the new helper after that file changes. numba's own
cache does not (the control case below reproduces it), which is why rpud/jitcache.py exists."""
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import rpud

REPO = str(Path(rpud.__file__).resolve().parent.parent)   # the rpud under test, in the child too

PKG_JIT = """
from pathlib import Path
import numba
from rpud.jitcache import cache_folder, jit
HERE = Path(__file__).resolve().parent
FOLDER = cache_folder("pkg", sorted(HERE.glob("*.py")))
njit = jit(FOLDER, cache=True) if {ours} else numba.njit(cache=True)
"""
HELPER = """
from ._jit import njit

@njit
def helper():
    return {value}
"""
KERNEL = """
from ._jit import njit
from .helper import helper

@njit
def kernel():
    return helper() + 1.0
"""


def _write(d, name, text):
    (d / name).write_text(textwrap.dedent(text))


def _run(root, env):
    out = subprocess.run([sys.executable, "-c", "import pkg.kernel as k; print(k.kernel())"],
                         cwd=root, env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1])


def _edit_helper_then_rerun(tmp_path, ours: bool):
    root = tmp_path / ("ours" if ours else "numba")
    pkg = root / "pkg"
    pkg.mkdir(parents=True)
    _write(pkg, "__init__.py", "")
    _write(pkg, "_jit.py", PKG_JIT.format(ours=ours))
    _write(pkg, "helper.py", HELPER.format(value="1.0"))
    _write(pkg, "kernel.py", KERNEL)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONDONTWRITEBYTECODE": "1",
           "PYTHONPATH": os.pathsep.join([str(root), REPO, os.environ.get("PYTHONPATH", "")])}
    first = _run(root, env)                    # compiles and caches kernel (with helper inside)
    _write(pkg, "helper.py", HELPER.format(value="5.0"))   # only the helper's file changes
    st = (pkg / "helper.py").stat()
    os.utime(pkg / "helper.py", (st.st_atime, st.st_mtime + 10))   # a later stamp, surely
    return first, _run(root, env)


def test_a_kernel_runs_the_new_helper_after_the_helpers_file_changes(tmp_path):
    first, second = _edit_helper_then_rerun(tmp_path, ours=True)
    assert (first, second) == (2.0, 6.0)


def test_control_numbas_own_cache_keeps_the_old_helper(tmp_path):
    # the hazard rpud/jitcache.py guards against; if this starts failing, numba tracks a kernel's
    # dependencies itself and the per-digest folders may be retired
    first, second = _edit_helper_then_rerun(tmp_path, ours=False)
    assert (first, second) == (2.0, 2.0), "numba's cache now follows the helper's file"
