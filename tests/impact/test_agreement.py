"""``event`` (rigid Newton impacts, unilateral LCP) and ``penalty`` (stiff Hertz/Hunt-Crossley
contacts, explicit fixed step) agree on the impact statistics when the penalty is stiff: the
contact duration must be << the drive period (docs/impact.md "Cause of the disagreement").

Case: prescribed 20 kHz drive, 17 um tip amplitude (what the coupled transducer delivers),
2 s simulated, statistics over t >= 0.2 s (~1200 tool hits, horn and tool contacts both
active).  Penalty stiffness 1e13 N/m^1.5: free-mass/tool contact ~1.5 us at 10 m/s, i.e.
< 1/30 of the 50 us drive period; dt = its refusal limit (contact duration / 20).
Both runs are deterministic; wall ~0.5 s (event) + ~2 s (penalty).
"""
import dataclasses as dc

import pytest

import impact
from impact.params import Drive, Params
from impact.penalty import dt_limit


def _pair():
    base = Params(t_end=2.0, settle=0.2, drive=Drive(source="prescribed", amplitude=17e-6))
    ev = impact.solve(base)
    pen = dc.replace(base, method="penalty",
                     penalty=dc.replace(base.penalty, stiffness=1e13, max_impact_speed=10.0,
                                        dt=1e-9))
    lim, _ = dt_limit(pen, impact.build_model(pen))
    pe = impact.solve(dc.replace(pen, penalty=dc.replace(pen.penalty, dt=lim)))
    return ev, pe


@pytest.fixture(scope="module")
def runs():
    return _pair()


def test_event_and_stiff_penalty_agree_on_impact_rate(runs):
    ev, pe = runs
    assert ev.impact_rate_hz > 300.0 and ev.horn_impact_rate_hz > 300.0
    assert pe.impact_rate_hz == pytest.approx(ev.impact_rate_hz, rel=0.03)
    assert pe.horn_impact_rate_hz == pytest.approx(ev.horn_impact_rate_hz, rel=0.05)


def test_event_and_stiff_penalty_agree_on_energy_per_hit_and_drive_energy(runs):
    ev, pe = runs
    assert pe.energy_per_hit_j == pytest.approx(ev.energy_per_hit_j, rel=0.03)
    assert pe.energy_drive_j == pytest.approx(ev.energy_drive_j, rel=0.03)


def test_soft_penalty_contact_longer_than_the_drive_period_disagrees():
    """Steel-on-steel Hertz stiffness 1e10 N/m^1.5: a horn/free-mass contact at 0.5 m/s lasts
    ~40 us, nearly one 20 kHz period, so the horn's velocity reverses during the contact and
    the drive work averages out - far less energy enters than with instantaneous (Newton)
    impacts. The default penalty stiffness (1e13, the stiff limit) takes nearly all of it."""
    base = Params(t_end=0.05, settle=0.01, drive=Drive(source="prescribed"))
    ev = impact.solve(base)
    soft = impact.solve(dc.replace(base, method="penalty", penalty=dc.replace(
        base.penalty, stiffness=1e10, dt=1e-7, max_impact_speed=5.0)))
    stiff = impact.solve(dc.replace(base, method="penalty"))
    assert soft.energy_drive_j < 0.2 * ev.energy_drive_j
    assert stiff.energy_drive_j > 0.5 * ev.energy_drive_j
