"""impact - free-mass collision dynamics: horn tip -> free mass -> tool -> rock (DESIGN.md s4).

``solve(params, *, progress=None, drive=None) -> Result`` with ``params.method`` one of
``event`` (exact piecewise-linear flights + Newton restitution, numba), ``penalty``
(Hertz / Hunt-Crossley contacts, explicit fixed step, numba) and ``ivp`` (scipy solve_ivp with
events, slow reference).  See docs/impact.md.
"""
from .params import Params, PRESETS
from .preflight import preflight  # noqa: F401  (cross-field checks rpud runs before any stage)
from .result import HornDrive, Result
from .stage import solve, build_model
from . import sweeps  # noqa: F401

__all__ = ["Params", "PRESETS", "HornDrive", "Result", "solve", "build_model", "sweeps"]
