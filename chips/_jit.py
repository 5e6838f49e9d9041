"""JIT settings of the chips stage: the one place that configures numba.

The OpenMP threading layer is fixed before any kernel compiles (TBB ran 13x slower on the
development machine). Every kernel module imports `njit` / `pjit` from here so the options
(`cache=True`, `fastmath=True`, no bounds checks) are set once.

`fastmath` lets LLVM reassociate sums and use fused multiply-adds: results stay deterministic for
a given machine, build and thread count, but differ in the last bits from a strict IEEE build.
NaN detection is therefore done in numpy (`np.isfinite`) outside the kernels, never inside them.
Setting NUMBA_DISABLE_JIT=1 runs every kernel as plain Python (slow, for debugging and coverage).
"""
from __future__ import annotations

import os
import types
from pathlib import Path

os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")
# Idle OpenMP threads sleep instead of spinning: on a shared 2-core machine spinning threads
# steal the time slice of the thread everyone waits for; measured 2 threads 0.5-2.3e6 vs
# 0.6-1.2e7 particle-steps/s (box_settle N = 5,000, loaded machine; docs/chips.md Performance)
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numba  # noqa: E402

from rpud.jitcache import cache_folder, jit  # noqa: E402

numba.config.THREADING_LAYER = "omp"

_HERE = Path(__file__).resolve().parent
#: the kernels' cache folder, by the digest of this file and chips/kernels/*.py (the kernels
#: import nothing else): a change to any of them compiles every kernel afresh once (numba's own
#: cache would keep a kernel whose inlined helper in another file changed; rpud/jitcache.py)
CACHE_FOLDER = cache_folder("chips", [_HERE / "_jit.py", *sorted((_HERE / "kernels").glob("*.py"))])

_OPTS = dict(cache=True, fastmath=True, nogil=True, error_model="numpy", boundscheck=False)

#: serial kernel decorator
njit = jit(CACHE_FOLDER, **_OPTS)
#: row functions called from kernels with many array arguments: inlined at the numba IR level
#: (a real call would pay the NRT reference counting of every array argument, per row)
njit_inline = jit(CACHE_FOLDER, inline="always", **_OPTS)
#: parallel kernel decorator (uses numba.prange)
pjit = jit(CACHE_FOLDER, parallel=True, **_OPTS)
#: parallel kernel whose floating-point results must not depend on how it is compiled or split:
#: fastmath without reassociation and without contraction into fused multiply-adds. With
#: `contract` LLVM fused different products in the parallel, serial and inlined builds of one
#: source (one ulp apart in w; docs/performance.md, session 13); without it every build rounds
#: each operation as written, so fused == unfused kicks and serial twin == parallel build
STRICT_FASTMATH = {"nnan", "ninf", "nsz", "arcp", "afn"}
_STRICT_OPTS = {**_OPTS, "fastmath": STRICT_FASTMATH}
pjit_strict = jit(CACHE_FOLDER, parallel=True, **_STRICT_OPTS)
#: serial kernel with pjit_strict's floating-point flags (called once per block from a parallel
#: kernel whose own flags allow reassociation: `kernels.forces.step_forces`)
njit_strict = jit(CACHE_FOLDER, **_STRICT_OPTS)
#: serial kernel that rounds as plain numpy code does (no fastmath: IEEE operations as written;
#: the observers that replaced numpy code whose figures the summaries report,
#: `kernels.observe`)
njit_ieee = jit(CACHE_FOLDER, **{**_OPTS, "fastmath": False})
#: serial kernel without reference counting (must not allocate; `_twin` says why it pays)
njit_serial = jit(CACHE_FOLDER, **{**_OPTS, "_nrt": False})
prange = numba.prange


def _twin(opts):
    """A parallel decorator with `opts` whose kernel carries `.serial` (`pjit_twin`): the
    serial build has no reference counting (a twin never allocates; numba's serial build
    increfs the arrays handed to inlined helpers inside the loops, which made the pair pass
    1.7x slower than its parallel build on one thread - docs/performance.md, session 12)."""
    def decorate(fn):
        par = jit(CACHE_FOLDER, parallel=True, **opts)(fn)
        twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_serial",
                                  fn.__defaults__, fn.__closure__)
        twin.__qualname__ = fn.__qualname__ + "_serial"     # its own cache files
        twin.__module__ = fn.__module__
        twin.__doc__ = fn.__doc__
        par.serial = jit(CACHE_FOLDER, **{**opts, "_nrt": False})(twin)
        return par
    return decorate


#: `pjit`, plus `.serial`: the same source compiled without `parallel` and without reference
#: counting (`_twin`), for a call that would run on one thread anyway - it skips the
#: OpenMP region's start and join (~2-3 us a call on one thread). Bit-identical to the parallel
#: build for the kernels it is used on (checked: the box_settle and transport runs, tests of
#: each twin; docs/performance.md); a twin's source must not allocate.
pjit_twin = _twin(_OPTS)
#: `pjit_strict` with a `.serial` twin (the integrate kernels): bit-identical by construction
#: (no reassociation, no contraction)
pjit_strict_twin = _twin(_STRICT_OPTS)

JIT_DISABLED = bool(numba.config.DISABLE_JIT)


def set_threads(n: int) -> int:
    """Set the numba thread count (0 = all cores numba sees); return the count in use."""
    if n <= 0:
        n = numba.config.NUMBA_NUM_THREADS
    n = min(n, numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n)
    return n


def num_threads() -> int:
    """The numba thread count in use now (set_threads is process-wide)."""
    return numba.get_num_threads()


def threading_layer() -> str:
    """Name of the threading layer numba actually uses (after a parallel kernel ran)."""
    try:
        return numba.threading_layer()
    except ValueError:
        return numba.config.THREADING_LAYER
