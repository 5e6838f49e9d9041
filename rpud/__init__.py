"""rpud - design tool for rotary-percussive ultrasonic drills (top floor: config, pipeline, CLI).

The numba threading layer is fixed to OpenMP here, before any stage imports numba: on the
project's 2-core machines the default pick (TBB) ran 13x slower (docs/performance.md).
Set ``NUMBA_THREADING_LAYER`` yourself to override.
"""
import os as _os

_os.environ.setdefault("NUMBA_THREADING_LAYER", "omp")

__version__ = "0.1.0"
