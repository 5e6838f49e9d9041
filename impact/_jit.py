"""JIT settings of the impact stage: imported before any kernel compiles.

The OpenMP threading layer is fixed because TBB ran 13x slower on the project machine
(docs/architecture.md). ``NUMBA_DISABLE_JIT=1`` turns the kernels into plain Python.
"""
import os

os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")

import numba  # noqa: E402

numba.config.THREADING_LAYER = "omp"

njit = numba.njit
