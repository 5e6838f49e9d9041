"""`rpud study motions --tool-motion history`: the vibrating cases take the impact stage's
sampled history through chips.tool.source = 'coupled_axial' (chips coupled to impact only, the
speed prescribed), rotary only stays the prescribed amplitude-0 case."""
from __future__ import annotations

import types

import numpy as np
import pytest

import chips
from chips.params import Tool
from chips.transport_stage import tool_motion
from rpud.stages import available
from rpud.studies import factors as F
from rpud.studies import motions


def test_history_cases_couple_the_vibrating_motions_only():
    sin = motions.make_cases(2)
    his = motions.make_cases(2, "history")
    assert [c.label for c in sin] == [c.label for c in his]
    for a, b in zip(sin, his):
        ov_a, ov_b = dict(a.overrides), dict(b.overrides)
        if a.tags["motion"] == "rotary only":
            assert ov_a == ov_b and ov_b["chips.tool.source"] == "prescribed"
        else:
            assert ov_b["chips.tool.source"] == "coupled_axial"
            assert ov_b["chips.tool.motion_shape"] == "history"
            assert {k: v for k, v in ov_b.items() if k not in motions.HISTORY} == \
                {k: v for k, v in ov_a.items() if k not in motions.HISTORY}
    assert dict(his[3].overrides)[F.key_of("speed")] == 0.0    # impact only: no rotation


def test_unknown_tool_motion_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match="--tool-motion 'zigzag': allowed: sinusoid, history"):
        motions.make_cases(1, "zigzag")


@pytest.mark.parametrize("source, wanted", [("coupled", ("impact", "rotary")),
                                            ("coupled_axial", ("impact",)),
                                            ("prescribed", ())])
def test_chips_couples_to_the_stages_its_source_names(source, wanted):
    stage = available()["chips"]
    p = chips.Params(scene="transport", tool=Tool(source=source))
    assert stage.needs(p) == wanted


def test_coupled_axial_motion_is_the_impact_history_at_the_prescribed_speed():
    stage = available()["chips"]
    p = chips.Params(scene="transport", tool=Tool(source="coupled_axial", motion_shape="history",
                                                  speed_rpm=0.0, amplitude=0.3e-3))
    t = np.linspace(0.0, 0.02, 201)
    z = 1e-5 * np.abs(np.sin(2 * np.pi * 100.0 * t))
    imp = types.SimpleNamespace(tool_amplitude_m=5e-6, tool_frequency_hz=100.0, t_s=t, z_tool_m=z)
    motion = stage.adapter(p, {"impact": imp})["motion"]
    assert motion.speed_rpm == 0.0 and motion.amplitude_m == 5e-6
    np.testing.assert_array_equal(motion.t_s, t)
    m, source = tool_motion(p, motion)
    assert source == "coupled_axial" and m.t_s is not None and m.speed_rpm == 0.0


def test_history_enters_the_chips_frame_with_the_tool_lowest_on_the_rock():
    """The impact stage's +z points toward the rock, the chips scene's up the hole: the tool
    touching the rock (every rock event of a real impact run) must be at the bottom of the
    chips tool's stroke, and a tool thrown off the rock higher up the hole (it was the other
    way round before: the history entered unflipped and the auger plunged into the bed)."""
    import impact
    from impact.params import Drive, Params
    r = impact.solve(Params(t_end=0.3, settle=0.05,
                            drive=Drive(source="prescribed", amplitude=10e-6, frequency=20000.0)))
    rock = r.event_t_s[r.event_pair == 4]
    assert rock.size > 20                                   # the tool hits the rock many times
    p = chips.Params(scene="transport", tool=Tool(source="coupled_axial", motion_shape="history"))
    motion = available()["chips"].adapter(p, {"impact": r})["motion"]
    z = np.asarray(motion.z_m)
    span = np.ptp(z)
    assert span > 1e-3                                      # thrown off the rock by > 1 mm
    height_at_rock = np.interp(rock, motion.t_s, z) - z.min()
    assert height_at_rock.max() < 0.1 * span                # on the rock = lowest in the hole
    np.testing.assert_array_equal(z, -r.z_tool_m)


def test_coupled_results_rest_on_the_coupling_code(monkeypatch):
    """A change of the coupling code (rpud/stages.py) must make a coupled stage's cache entry
    and a coupled study case stale, and leave prescribed ones alone (their results do not pass
    through it): the frame fix above did not touch chips/, so the chips digest alone missed it."""
    import rpud.pipeline as P
    from rpud.studies import PipelineRunner
    stage = available()["chips"]
    p = chips.Params(scene="transport")
    keys = {}
    for w in ("a", "b"):
        monkeypatch.setattr(P, "wiring_digest", lambda w=w: w * 64)
        keys[w] = (P.stage_key(stage, p, {"impact": "k1"}), P.stage_key(stage, p, {}))
    assert keys["a"][0] != keys["b"][0]                       # coupled: stale
    assert keys["a"][1] == keys["b"][1]                       # uncoupled: untouched
    runner = PipelineRunner()
    cases = {c.tags["motion"]: c for c in motions.make_cases(1, "history")}
    base = runner.code_version()
    assert runner.code_version(cases["rotary only"]) == base
    assert runner.code_version(cases["impact only"]) == base + "; wiring " + "b" * 16
