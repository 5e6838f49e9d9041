"""`impact.preflight(params)`: the cross-field checks of an impact config that need no run.

DESIGN.md s10: unstable time steps are refused before work starts. With ``method = "penalty"``
the fixed step ``penalty.dt`` must resolve the shortest contact by ``steps_per_contact``
steps: ``impact.penalty.dt_limit`` (the Hertz contact duration of each pair at
``max_impact_speed``, the rock contact, the drive period and the horn mode, each over n).

The model is built from Params alone (``impact.stage.build_model`` without a drive: the
prescribed drive values). With ``drive.source = "coupled"`` the drive frequency and the horn's
modal data come from the transducer after this check, so the candidates that depend on them
(drive period, horn mode, the horn side of the horn/free-mass contact) are left out here: the
limit checked is then never below the true one (dropping candidates raises a minimum, and the
rigid body mass M_T is heavier than its series with the horn's modal mass, so that contact
lasts longer), and the run checks the coupled limit again.
"""
from __future__ import annotations

import dataclasses
import math

from rpud.fields import allowed_range

from .penalty import dt_limit
from .stage import build_model


def preflight(params) -> None:
    """Raise ValueError("penalty.dt = ... s: ...; allowed: <= ... s") for a step above the limit."""
    if params.method != "penalty":
        return
    mdl = build_model(params)
    if params.drive.source == "coupled":
        mdl = dataclasses.replace(mdl, omega=0.0, compliant=False)
    lim, why = dt_limit(params, mdl)
    dt = params.penalty.dt
    if dt > lim:
        # quoted to 4 digits rounded down: the value it prints as allowed passes
        q = 10.0 ** (math.floor(math.log10(lim)) - 3)
        quoted = float(f"{math.floor(lim / q) * q:.4g}")
        raise ValueError(f"penalty.dt = {dt:g} s: above the contact limit {lim:.4g} s ({why}); "
                         f"allowed: {allowed_range({'le': quoted})} s")
