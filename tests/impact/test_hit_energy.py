"""Energy per tool hit: definition (impact.post.hit_energies) against two-body closed forms,
and the coupled reference drive (20 kHz, 17 um tip amplitude) without missed roots."""
import dataclasses as dc

import numpy as np
import pytest

import impact
from impact.event import run_event
from impact.post import finish
from impact.model import I1, IC, IVB, IVF, IZB, IZF, NX
from impact.params import Drive, Output, Params
from impact.result import HornDrive


def _one_hit(v_f, v_b):
    """Free mass (v_f) catches the tool (v_b) 1 um in front of it; no gravity, still horn."""
    p = Params(t_end=1e-4, settle=0.0, gravity=0.0,
               drive=Drive(source="prescribed", frequency=0.0, amplitude=0.0),
               output=Output(interval=1e-5))
    mdl = impact.build_model(p)
    x = np.zeros(NX)
    x[IZB] = mdl.z_R - 1e-7              # just off the rock, tool free between its stops
    x[IZF] = x[IZB] - 1e-6
    x[IVF], x[IVB], x[IC], x[I1] = v_f, v_b, 1.0, 1.0
    raw = run_event(p, mdl, initial=(x, 0, 0, 0, 0))
    return p, mdl, raw, finish(p, mdl, raw, "event")


def _closed_form(mdl, v_f, v_b):
    """Newton two-body impact: momentum + v_b+ - v_f+ = e (v_f- - v_b-)."""
    m_f, m_b, e = mdl.m_f, mdl.m_b, mdl.e_t
    return (m_f * v_f + m_b * v_b + e * m_f * (v_f - v_b)) / (m_f + m_b)


def test_blow_energy_of_a_single_hit_matches_closed_form():
    v_f, v_b = 3.0, 0.0
    p, mdl, raw, r = _one_hit(v_f, v_b)
    tool = (raw.ev_pair == 1) & (raw.ev_kind <= 1)
    assert tool.sum() == 1
    vp = _closed_form(mdl, v_f, v_b)
    assert raw.ev_vb[tool][0] == pytest.approx(vp, rel=1e-6)
    assert r.energy_per_hit_j == pytest.approx(0.5 * mdl.m_b * vp ** 2, rel=1e-6)
    assert r.tool_work_per_hit_j == pytest.approx(0.5 * mdl.m_b * (vp ** 2 - v_b ** 2), rel=1e-6)


def test_recoiling_tool_negative_impulse_work_but_blow_energy_nonnegative():
    """Tool still recoiling (v_b < 0) when caught: the impulse brakes it (work < 0, physical);
    the blow energy of the hit (tool launched backward) is 0, never negative."""
    v_f, v_b = 1.0, -1.0
    p, mdl, raw, r = _one_hit(v_f, v_b)
    vp = _closed_form(mdl, v_f, v_b)
    assert vp < 0
    assert r.tool_work_per_hit_j == pytest.approx(0.5 * mdl.m_b * (vp ** 2 - v_b ** 2), rel=1e-6)
    assert r.tool_work_per_hit_j < 0
    assert r.energy_per_hit_j == 0.0


def test_coupled_reference_drive_hit_energy_and_no_missed_roots():
    """20 kHz, 17 um (what `rpud run --only transducer,impact` feeds the stage): energy per
    hit >= 0 and = mean 0.5 m_b max(v+, 0)^2 over the logged tool hits; no overlap found
    (no missed root), no crawl-guard decision, no penetration at the outputs."""
    p = dc.replace(Params(), t_end=0.3, settle=0.05)
    r = impact.solve(p, drive=HornDrive(20000.0, 17e-6, 0.0))
    tool = (r.event_pair == 1) & (r.event_kind <= 1) & (r.event_t_s >= p.settle)
    assert tool.sum() > 100
    vp = np.maximum(r.event_tool_v_after_m_per_s[tool], 0.0)
    m_b = p.tool.mass
    assert r.energy_per_hit_j >= 0.0
    assert r.energy_per_hit_j == pytest.approx(np.mean(0.5 * m_b * vp ** 2), rel=1e-12)
    assert not [w for w in r.warnings if "overlapping" in w or "crawl" in w], r.warnings
    assert np.all(r.z_free_mass_m - r.z_horn_tip_m > -1e-11)
    assert np.all(r.z_tool_m - r.z_free_mass_m > -1e-11)
