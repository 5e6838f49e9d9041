"""Event-driven method against closed forms and conservation laws."""
import math

import numpy as np
import pytest

import impact
from impact.event import run_event
from impact.lcp import impact_lcp, impact_map
from impact.model import I1, IC, IS, IV, IVB, IVF, IZB, IZF, NX, gap_rows
from impact.params import Drive, FreeMass, Horn, Params, Restitution


def _model(**kw):
    return impact.build_model(Params(drive=Drive(source="prescribed"), **kw))


@pytest.mark.parametrize("e", [0.0, 0.35, 0.8, 1.0])
@pytest.mark.parametrize("pair", [0, 1])
def test_impact_momentum_and_restitution(e, pair):
    """Two-body Newton impact: momentum conserved, v_rel+ = -e v_rel-, loss (1-e^2) mu v^2/2."""
    mdl = _model()
    rng = np.random.default_rng(3)
    GR = gap_rows(mdl)
    M = mdl.masses
    n_app = 0
    for _ in range(40):
        x = np.zeros(NX)
        x[IV], x[IVF], x[IVB] = rng.normal(0, 1, 3)
        x[IS], x[IC], x[I1] = 0.3, math.sqrt(1 - 0.09), 1.0
        y = x.copy()
        P, vm, loss, wd = impact_map(y, 0, 0, 0, False, pair, e, M, GR, mdl.omega)
        if pair == 0:        # horn (body M_T + drive u') / free mass
            a, b, ma, mb = IV, IVF, mdl.M_T, mdl.m_f
            ud = mdl.U * mdl.omega * x[IC]
            v_rel = lambda z: z[IVF] - z[IV] - ud  # noqa: E731
        else:
            a, b, ma, mb = IVF, IVB, mdl.m_f, mdl.m_b
            v_rel = lambda z: z[IVB] - z[IVF]      # noqa: E731
        assert ma * y[a] + mb * y[b] == pytest.approx(ma * x[a] + mb * x[b], rel=1e-13,
                                                      abs=1e-15)
        if v_rel(x) >= 0.0:
            # separating pair: a unilateral contact transmits no impulse (it cannot pull)
            assert P == 0.0 and loss == 0.0 and np.array_equal(y, x)
            continue
        n_app += 1
        assert v_rel(y) == pytest.approx(-e * v_rel(x), rel=1e-12, abs=1e-14)
        mu = ma * mb / (ma + mb)
        assert loss == pytest.approx(0.5 * (1 - e * e) * mu * v_rel(x) ** 2, rel=1e-12, abs=1e-18)
        dke = 0.5 * (ma * (y[a] ** 2 - x[a] ** 2) + mb * (y[b] ** 2 - x[b] ** 2))
        assert dke == pytest.approx(-loss + wd, rel=1e-10, abs=1e-15)
    assert n_app >= 10


@pytest.mark.parametrize("e", [0.5, 0.8])
def test_heavy_horn_limit(e):
    """M_T -> inf: free-mass rebound v+ = -e v- + (1 + e) v_tip."""
    mdl = _model()
    M = mdl.masses.copy()
    M[0] = 1e15
    GR = gap_rows(mdl)
    x = np.zeros(NX)
    x[IV], x[IVF], x[IC], x[I1] = 0.2, -1.3, 0.6, 1.0
    x[IS] = 0.8
    v_tip = x[IV] + mdl.U * mdl.omega * x[IC]
    y = x.copy()
    impact_map(y, 0, 0, 0, False, 0, e, M, GR, mdl.omega)
    assert y[IVF] == pytest.approx(-e * x[IVF] + (1 + e) * v_tip, rel=1e-12)
    assert y[IV] == pytest.approx(x[IV], abs=1e-13)


def _stuck_state(mdl, stop):
    """Tool seated on a travel-limit stop (stop 1 rear, 2 front), body at rest."""
    x = np.zeros(NX)
    x[IZB] = mdl.r_min if stop == 1 else mdl.r_max
    x[IZF] = 0.5 * mdl.r_min
    x[IS], x[IC], x[I1] = 0.0, 1.0, 1.0
    return x


def test_horn_impact_releases_a_tool_stuck_on_the_rear_stop():
    """Unilateral contacts (LCP): the horn impulse pushes the body away from the tool seated on
    its rear stop; a stop cannot pull, so the stop impulse is 0, the tool keeps its velocity
    and the free mass / body pair obeys the two-body law with M_T alone."""
    mdl = _model()
    GR, M, e = gap_rows(mdl), mdl.masses, mdl.e_h
    x = _stuck_state(mdl, 1)
    x[IVF] = -2.0                                     # free mass flies at the (still) horn
    y = x.copy()
    Pc, Lc = np.zeros(4), np.zeros(4)
    P, vm, loss, wd, rel, held = impact_lcp(y, 0, 0, 1, False, 0, e, M, GR, mdl.omega, Pc, Lc)
    ud = mdl.U * mdl.omega * x[IC]
    v_rel = lambda z: z[IVF] - z[IV] - ud  # noqa: E731
    assert rel == 1 << 2 and Pc[2] == 0.0            # rear stop released, no tensile impulse
    assert y[IVB] == x[IVB]
    assert y[IVB] - y[IV] > 0.0                       # stop gap opens
    assert v_rel(y) == pytest.approx(-e * v_rel(x), rel=1e-12)
    assert mdl.M_T * y[IV] + mdl.m_f * y[IVF] == pytest.approx(mdl.m_f * x[IVF], rel=1e-13)
    mu = mdl.M_T * mdl.m_f / (mdl.M_T + mdl.m_f)
    assert loss == pytest.approx(0.5 * (1 - e * e) * mu * v_rel(x) ** 2, rel=1e-12)


def test_tool_hit_on_front_stop_drives_body_and_tool_together():
    """Free mass hits the tool seated on its front stop: the stop is compressed (impulse > 0,
    the contact stays closed), body and tool move as one mass M_T + m_b after the hit."""
    mdl = _model()
    GR, M, e = gap_rows(mdl), mdl.masses, mdl.e_t
    x = _stuck_state(mdl, 2)
    x[IZF] = x[IZB]
    x[IVF] = 3.0
    y = x.copy()
    Pc, Lc = np.zeros(4), np.zeros(4)
    P, vm, loss, wd, rel, held = impact_lcp(y, 0, 0, 2, False, 1, e, M, GR, mdl.omega, Pc, Lc)
    m2 = mdl.M_T + mdl.m_b
    assert rel == 0 and Pc[3] > 0.0 and Pc[1] == P > 0.0
    assert y[IVB] == pytest.approx(y[IV], abs=1e-15)
    assert y[IVB] - y[IVF] == pytest.approx(e * 3.0, rel=1e-12)
    assert m2 * y[IVB] + mdl.m_f * y[IVF] == pytest.approx(mdl.m_f * 3.0, rel=1e-12)
    mu = m2 * mdl.m_f / (m2 + mdl.m_f)
    assert loss == pytest.approx(0.5 * (1 - e * e) * mu * 9.0, rel=1e-12)
    assert Lc[3] == pytest.approx(0.0, abs=1e-18)     # the held stop does not dissipate


@pytest.mark.parametrize("e", [0.5, 0.8])
def test_bounce_sequence_and_sticking_time_geometric_series(e, bounce_case):
    """Free mass dropped on a still horn under gravity: t_{n+1} = t_n + 2 e^n v0 / g; the
    chatter rule sticks it at the first impact with e |v-| < v_stick (no Zeno hang)."""
    v_stick = 1e-3
    p, mdl, initial, cf = bounce_case(e, "event", v_stick)
    raw = run_event(p, mdl, initial=initial)
    horn = raw.ev_pair == 0
    t_ev, kinds, v_ev = raw.ev_t[horn], raw.ev_kind[horn], raw.ev_v[horn]
    n_stick, g = cf["n_stick"], cf["g"]
    assert t_ev.size == n_stick + 1
    assert np.all(kinds[:-1] == 0) and kinds[-1] == 1            # bounces, then stick
    np.testing.assert_allclose(t_ev, cf["tn"], rtol=1e-9)
    np.testing.assert_allclose(v_ev, -cf["v0"] * e ** np.arange(n_stick + 1), rtol=1e-8)
    t_zeno = cf["t_zeno"]
    assert t_ev[-1] < t_zeno and t_zeno - t_ev[-1] < 2 * v_stick / (g * (1 - e))
    # after sticking nothing happens any more, and the free mass rides the horn
    assert not np.any(raw.ev_t[raw.ev_pair == 0] > t_ev[-1])
    assert raw.x_end[IZF] - raw.x_end[0] == pytest.approx(0.0, abs=1e-12)


def test_elastic_run_conserves_energy_over_1e4_impacts(elastic_case):
    """e = 1 everywhere, still horn, elastic rock: E_mech - W_preload - W_gravity constant."""
    p, mdl, initial = elastic_case("event", 10.0)
    raw = run_event(p, mdl, initial=initial)
    n_imp = int(np.sum(raw.ev_kind <= 1))
    assert n_imp >= 10_000
    assert np.all(raw.ev_loss == 0.0) and raw.acc[3:7].sum() == 0.0
    w_pre, w_g = mdl.position_work(raw.x0, raw.x_end)
    e0 = mdl.mech_energy(raw.x0)[0]
    e1 = mdl.mech_energy(raw.x_end)[0]
    # round-off of ~1e6 exact-flow steps: ~1e-16 x 1e6
    assert abs(e1 - e0 - w_pre - w_g - (-raw.acc[1])) < 1e-9 * e0
    dr = raw.x_end[IZB] - mdl.z_R       # the elastic rock stores energy, it does not lose it
    assert raw.acc[1] == pytest.approx(0.5 * mdl.k_r * max(dr, 0.0) ** 2, abs=1e-8 * e0)


@pytest.mark.parametrize("horn", ["rigid", "compliant"])
def test_energy_ledger_closes_to_round_off(horn):
    p = Params(t_end=0.3, settle=0.1, drive=Drive(source="prescribed"), horn=Horn(model=horn))
    r = impact.solve(p)
    scale = max(r.energy_drive_j, r.work_preload_j)
    assert r.energy_drive_j > 0 and r.loss_horn_j > 0 and r.work_rock_j > 0
    assert abs(r.ledger_residual_j) < 1e-10 * scale
    if horn == "compliant":
        assert r.loss_horn_damping_j > 0


def test_no_penetration_at_any_output(prescribed):
    r = impact.solve(prescribed)
    assert np.all(r.z_free_mass_m - r.z_horn_tip_m > -1e-11)
    assert np.all(r.z_tool_m - r.z_free_mass_m > -1e-11)
    rel = r.z_tool_m - r.z_body_m
    p = prescribed
    d = p.free_mass.free_travel
    assert np.all(rel > d - p.tool.stroke_rear - 1e-11)
    assert np.all(rel < d + p.tool.stroke_front + 1e-11)
    assert not r.warnings


def _stats(**kw):
    # 17 um tip amplitude (the coupled drive): a sustained impact regime.  The 5 um reference
    # drive is a start-up transient (horn impacts stop after ~0.3 s), no basis for a trend.
    p = Params(t_end=1.0, settle=0.2, drive=Drive(source="prescribed", amplitude=17e-6), **kw)
    return impact.solve(p)


def test_trend_heavier_free_mass_more_energy_per_hit():
    light, heavy = _stats(free_mass=FreeMass(mass=0.002)), _stats(free_mass=FreeMass(mass=0.008))
    ke = lambda r: np.mean(np.abs(r.event_tool_dke_j[(r.event_pair == 1) & (r.event_kind <= 1)]))  # noqa
    assert heavy.impulse_per_hit_n_s > 1.5 * light.impulse_per_hit_n_s
    assert ke(heavy) > 1.5 * ke(light)
    assert heavy.energy_per_hit_j > light.energy_per_hit_j
    assert not light.warnings and not heavy.warnings


def test_trend_lower_restitution_fewer_impacts_less_energy():
    hi = _stats(restitution=Restitution(0.8, 0.7))
    lo = _stats(restitution=Restitution(0.4, 0.35))
    assert lo.impact_rate_hz < hi.impact_rate_hz
    assert lo.power_w < hi.power_w
    assert not lo.warnings and not hi.warnings
