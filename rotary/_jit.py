"""JIT settings of the rotary stage: imported before any kernel compiles.

The OpenMP threading layer is fixed because TBB ran 13x slower on the project machine
(docs/architecture.md). ``NUMBA_DISABLE_JIT=1`` turns the kernels into plain Python.
"""
import os
from pathlib import Path

os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")

import numba  # noqa: E402

from rpud.jitcache import cache_folder, jit  # noqa: E402

numba.config.THREADING_LAYER = "omp"

#: the kernels' cache folder, by the digest of the sources they are built from (rpud/jitcache.py:
#: numba's own cache keeps a kernel whose helper or constants in another file changed)
_HERE = Path(__file__).resolve()
CACHE_FOLDER = cache_folder("rotary", [_HERE, _HERE.parent / "_kernels.py"])


def njit(**options):
    """numba.njit(**options); with cache=True the cache is kept in CACHE_FOLDER."""
    return jit(CACHE_FOLDER, **options)
