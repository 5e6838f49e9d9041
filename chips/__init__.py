"""chips - stage 4 of rpud: DEM of rock chips (spheres; Hertz-Mindlin with history and rolling
friction), numba kernels under an engine with one visible step order. See docs/chips.md."""
from . import _jit  # noqa: F401  (fixes the numba threading layer before any kernel compiles)
from .engine import BlowUpError, Simulation
from .params import PRESETS, Params
from .motion import ToolMotion
from .preflight import preflight  # noqa: F401  (cross-field checks rpud runs before any stage)
from .stage import Result, resume, solve

__all__ = ["Params", "PRESETS", "solve", "resume", "Result", "ToolMotion", "Simulation",
           "BlowUpError"]
