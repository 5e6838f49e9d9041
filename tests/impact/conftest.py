import math

import numpy as np
import pytest

import impact
from impact.model import I1, IC, IVF, IZB, IZF, NX
from impact.params import (Body, Drive, EventOptions, FreeMass, Output, Params, Restitution,
                           Rock, Tool)


@pytest.fixture(scope="session")
def prescribed():
    """Reference unit with the prescribed horn drive (no transducer)."""
    return impact.Params(drive=Drive(source="prescribed"))


@pytest.fixture(scope="session")
def bounce_case():
    """Free mass dropped from h0 = 3 mm on a still horn under gravity g (the tests of the
    bounce series of ``event`` and ``ivp``): heavy body whose preload balances the weight of
    body + tool, tool seated on its rear stop.

    ``bounce_case(e, method, v_stick=1e-3)`` -> (params, model, initial state (for ``run_*``),
    closed form): v0 = sqrt(2 g h0), first impact t1 = sqrt(2 h0 / g), then
    t_{n+1} = t_n + 2 e^n v0 / g with v_n = -e^n v0, sticking at the first n with
    e^(n+1) v0 < v_stick (``n_stick``; ``tn`` = the n_stick + 1 impact times)."""
    g, h0 = 9.81, 3e-3

    def make(e, method, v_stick=1e-3):
        p = Params(t_end=0.6, settle=0.0, gravity=-g, method=method,
                   drive=Drive(source="prescribed", frequency=0.0, amplitude=0.0),
                   body=Body(mass=1000.0, preload=(1000.0 + 0.015) * g),
                   free_mass=FreeMass(free_travel=10e-3), tool=Tool(spring=0.0, stroke_rear=1e-3),
                   restitution=Restitution(horn_free_mass=e), output=Output(interval=1e-3),
                   event=EventOptions(stick_velocity=v_stick))
        mdl = impact.build_model(p)
        x = np.zeros(NX)
        x[IZF], x[IZB], x[IC], x[I1] = h0, mdl.r_min, 1.0, 1.0
        v0, t1 = math.sqrt(2 * g * h0), math.sqrt(2 * h0 / g)
        n_stick = math.ceil(math.log(v_stick / (e * v0)) / math.log(e))
        tn = t1 + np.concatenate([[0.0], np.cumsum(2 * v0 * e ** np.arange(1, n_stick + 1) / g)])
        return p, mdl, (x, 0, 0, 1, 0), {"g": g, "v0": v0, "t1": t1, "n_stick": n_stick,
                                         "tn": tn, "t_zeno": t1 + 2 * v0 * e / (g * (1 - e))}
    return make


@pytest.fixture(scope="session")
def elastic_case():
    """e = 1 everywhere (impacts and stops), still horn, undamped rock, the free mass launched at
    3 m/s: ``elastic_case(method, t_end)`` -> (params, model, initial state for ``run_*``)."""
    def make(method, t_end):
        p = Params(t_end=t_end, settle=0.0, method=method,
                   drive=Drive(source="prescribed", frequency=0.0, amplitude=0.0),
                   restitution=Restitution(1.0, 1.0), tool=Tool(stop_restitution=1.0),
                   rock=Rock(damping=0.0), output=Output(interval=1e-3))
        mdl = impact.build_model(p)
        x, mode = mdl.initial_state()
        x[IVF] = 3.0
        return p, mdl, (x, 0, 0, 0, mode // 12)
    return make
