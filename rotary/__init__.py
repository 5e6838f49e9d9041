"""rpud stage 3 - ``rotary``: V-coupled oscillator tip ellipse and friction-drive rotor.

Public API (docs/architecture.md): ``Params`` (the ``[rotary]`` config schema), ``solve``,
``Result``, ``BaseDrive`` (coupled input from the transducer), ``PRESETS``, and
``solve_speed_at_torque`` (speed at a fed-back load torque). Model and sources: docs/rotary.md.
"""
from .params import (PRESETS, BaseMotion, FEOptions, FrictionDrive, Oscillator, Params,
                     TimeOptions, TipEllipse)
from .result import BaseDrive, Result
from .solve import solve, solve_speed_at_torque

__all__ = ["Params", "BaseMotion", "Oscillator", "TipEllipse", "FrictionDrive", "TimeOptions",
           "FEOptions", "PRESETS", "BaseDrive", "Result", "solve", "solve_speed_at_torque"]
