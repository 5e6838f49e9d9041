"""``penalty`` method: time-step limit (contact duration / steps_per_contact)."""
import dataclasses as dc
import math
import re

import pytest

import impact
from impact.params import Drive, Params
from impact.penalty import dt_limit, pair_masses


def _params(dt):
    p = Params(t_end=0.01, settle=0.002, drive=Drive(source="prescribed"), method="penalty")
    return dc.replace(p, penalty=dc.replace(p.penalty, dt=dt))


def test_dt_limit_is_contact_duration_over_steps():
    """Limit = shortest Hertz contact duration / steps_per_contact.  Undamped Hertz contact
    duration (Johnson, Contact Mechanics 1985, s11.4): t_c = 2.87 (m*^2 / (k^2 v))^(1/5)."""
    p = _params(1e-8)
    mdl = impact.build_model(p)
    lim, why = dt_limit(p, mdl)
    k, v, n = p.penalty.stiffness, p.penalty.max_impact_speed, p.penalty.steps_per_contact
    tc_hertz = [2.8683 * (m ** 2 / (k ** 2 * v)) ** 0.2 for m in pair_masses(mdl)]
    # the damped (Hunt-Crossley) contact is not shorter than about the undamped one
    assert lim <= min(tc_hertz) / n * 1.5
    assert lim >= min(tc_hertz) / n * 0.5
    assert "contact duration" in why or "period" in why


def test_dt_above_limit_refused_with_limit_printed():
    p = _params(1e-8)
    lim, _ = dt_limit(p, impact.build_model(p))
    bad = _params(2.0 * lim)
    with pytest.raises(ValueError) as ei:
        impact.solve(bad)
    msg = str(ei.value)
    assert "penalty.dt" in msg
    nums = [float(s) for s in re.findall(r"\d+(?:\.\d+)?e-\d+", msg)]
    assert any(math.isclose(x, lim, rel_tol=1e-3) for x in nums), msg


def test_dt_at_limit_runs_without_energy_gain():
    """At the limit the ledger closes (tolerance 1e-2 of the largest input, else a warning)."""
    p = _params(1e-8)
    lim, _ = dt_limit(p, impact.build_model(p))
    r = impact.solve(_params(0.99 * lim))
    assert not [w for w in r.warnings if "ledger" in w], r.warnings
    assert abs(r.ledger_residual_j) < 1e-2 * max(abs(r.energy_drive_j), abs(r.work_preload_j))


def test_stiff_penalty_never_gains_energy():
    """Sustained percussion (17 um drive), stiff contacts, dt = t_c / n for n = 20 and 4: the
    ledger residual dE - (inputs - outputs) is the integrator's energy error; it must not be
    positive (no numerical energy gain), and it must shrink with dt (consistency)."""
    base = Params(t_end=0.2, settle=0.05, drive=Drive(source="prescribed", amplitude=17e-6),
                  method="penalty")
    rel = {}
    for n in (20, 4):
        pen = dc.replace(base, penalty=dc.replace(base.penalty, stiffness=1e13,
                                                  max_impact_speed=10.0, steps_per_contact=n))
        lim, _ = dt_limit(pen, impact.build_model(pen))
        r = impact.solve(dc.replace(pen, penalty=dc.replace(pen.penalty, dt=lim)))
        assert r.impact_rate_hz > 300.0
        assert r.ledger_residual_j < 0.0
        rel[n] = abs(r.ledger_residual_j) / r.energy_drive_j
    assert rel[20] < 0.5 * rel[4]
