"""Stage 1 - the piezoelectric (Langevin) transducer: stack + horn.

Public API (docs/architecture.md): :class:`Params`, :func:`solve`, :class:`Result`,
:data:`PRESETS`, plus the design helper :func:`tune`. See docs/transducer.md. The fe2d model is
the package ``transducer.fe2d``; speed against accuracy (``rpud tradeoff transducer``) is
``transducer.tradeoff``.
"""
from .materials import InlineMaterial, get_material
from .params import PRESETS, TUNED_HORN_LENGTH, Drive, Layer, Params, Sweep, TM1DOptions
from .result import Result
from .stage import solve
from .tune import TuneResult, tune

__all__ = ["Params", "Layer", "Drive", "Sweep", "TM1DOptions", "InlineMaterial", "PRESETS", "Result", "solve",
           "tune", "TuneResult", "get_material", "TUNED_HORN_LENGTH"]
