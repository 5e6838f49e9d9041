"""``ivp`` reference method against closed forms, conservation laws, and against ``event``."""
import dataclasses as dc
import math

import numpy as np
import pytest

import impact
from impact.ivp import PAIRS, System, run_ivp
from impact.model import I1, IC, IVB, IX, IZB, IZF, NX
from impact.params import Body, Drive, Horn, IvpOptions, Output, Params, Tool


def _sys(**kw):
    return System(impact.build_model(Params(drive=Drive(source="prescribed"), **kw)))


NONE = (False,) * PAIRS


@pytest.mark.parametrize("horn", ["rigid", "compliant"])
@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("pair", [0, 1])
def test_single_impact_momentum_and_restitution(horn, e, pair):
    """Newton impact of two free bodies: momentum conserved, v_rel+ = -e v_rel-, loss
    (1 - e^2) mu v^2 / 2 with mu the reduced mass (horn side: M_T in series with m_h)."""
    sy = _sys(horn=Horn(model=horn))
    mdl = sy.mdl
    rng = np.random.default_rng(7)
    for _ in range(10):
        v = rng.normal(0.0, 1.0, sy.n)
        t = rng.uniform(0, 1e-4)
        vp, Pd, rm, rp = sy.impact(t, v, pair, e, NONE)
        if rm[pair] >= 0:
            continue
        if pair == 0:
            m_tip = mdl.M_T if horn == "rigid" else 1 / (1 / mdl.M_T + 1 / mdl.m_h)
            ma, mb = m_tip, mdl.m_f
            # physical momentum: the elastic mode of a free body carries none
            mom = lambda w: mdl.M_T * w[0] + mdl.m_f * w[1]  # noqa: E731
        else:
            ma, mb = mdl.m_f, mdl.m_b
            mom = lambda w: mdl.m_f * w[1] + mdl.m_b * w[2]  # noqa: E731
        assert mom(vp) == pytest.approx(mom(v), rel=1e-12, abs=1e-14)
        assert rp[pair] == pytest.approx(-e * rm[pair], rel=1e-12, abs=1e-14)
        mu = ma * mb / (ma + mb)
        loss, wd = sy.energy_split(t, Pd, rm, rp)
        scale = mu * rm[pair] ** 2
        assert loss.sum() == pytest.approx(0.5 * (1 - e * e) * scale, rel=1e-10,
                                           abs=1e-13 * scale)
        ke = lambda w: 0.5 * float(np.sum(sy.mass * w * w))  # noqa: E731
        assert ke(vp) - ke(v) == pytest.approx(-loss.sum() + wd, rel=1e-10, abs=1e-13 * ke(v))


@pytest.mark.parametrize("e", [0.5, 0.8])
def test_heavy_horn_limit(e):
    """M_T -> inf: v_f+ = -e v_f- + (1 + e) v_tip (v_tip = X' + u')."""
    mdl = impact.build_model(Params(drive=Drive(source="prescribed")))
    sy = System(dc.replace(mdl, M_T=1e15))
    v = np.array([0.2, -1.3, 0.0])
    t = 3e-6
    vp, *_ = sy.impact(t, v, 0, e, NONE)
    v_tip = v[0] + sy.ud(t)
    assert vp[1] == pytest.approx(-e * v[1] + (1 + e) * v_tip, rel=1e-10)


def test_stuck_pair_is_never_pulled():
    """Tool resting on its rear stop (stuck) when the free mass hits it: the stop opens with
    zero impulse and the free-mass/tool pair follows the two-body law; on the front stop the
    stop holds with a compressive impulse and the tool side weighs m_b + M_T."""
    sy = _sys()
    mdl = sy.mdl
    e = 0.7
    v = np.array([0.0, 1.0, 0.0])
    rear = (False, False, True, False)
    vp, Pd, rm, rp = sy.impact(0.0, v, 1, e, rear)
    assert Pd[2] == 0.0 and rp[2] > 0.0            # released, not dragged
    assert vp[0] == 0.0                             # the body does not move
    mu = mdl.m_f * mdl.m_b / (mdl.m_f + mdl.m_b)
    assert Pd[1] == pytest.approx((1 + e) * mu * 1.0, rel=1e-12)
    front = (False, False, False, True)
    vp, Pd, rm, rp = sy.impact(0.0, v, 1, e, front)
    assert Pd[3] > 0.0 and rp[3] == pytest.approx(0.0, abs=1e-14)
    m2 = mdl.m_b + mdl.M_T
    assert Pd[1] == pytest.approx((1 + e) * mdl.m_f * m2 / (mdl.m_f + m2), rel=1e-12)
    assert vp[0] == pytest.approx(vp[2], rel=1e-12)


@pytest.mark.parametrize("e", [0.5, 0.8])
def test_bounce_sequence_and_sticking_time_geometric_series(e, bounce_case):
    """Free mass dropped from h0 on a still horn: t_{n+1} = t_n + 2 e^n v0 / g, v_n = -e^n v0;
    the chatter rule sticks it at the first impact with e |v-| < v_stick, before the Zeno
    time t1 + 2 e v0 / (g (1 - e)) (body frame: inertial, the preload balances the weight)."""
    v_stick = 1e-3
    p, mdl, initial, cf = bounce_case(e, "ivp", v_stick)
    raw = run_ivp(p, mdl, initial=initial)
    horn = (raw.ev_pair == 0) & (raw.ev_kind <= 1)
    t_ev, kinds, v_ev = raw.ev_t[horn], raw.ev_kind[horn], raw.ev_v[horn]
    k, g = cf["n_stick"] + 1, cf["g"]
    assert np.all(kinds[:k - 1] == 0) and kinds[k - 1] == 1      # bounces, then stick
    np.testing.assert_allclose(t_ev[:k], cf["tn"], rtol=1e-8)
    np.testing.assert_allclose(v_ev[:k], -cf["v0"] * e ** np.arange(k), rtol=1e-6)
    t_zeno = cf["t_zeno"]
    assert t_ev[k - 1] < t_zeno and t_zeno - t_ev[k - 1] < 2 * v_stick / (g * (1 - e))
    # afterwards only re-sticks at the recoil speed of the 1000 kg body (the body's recoil lifts
    # the rear stop off the tool - unilateral - and the stop's plastic re-impact lifts the horn
    # off the free mass by ~1e-7 m/s), all within microseconds of the stick; no Zeno cascade
    assert np.all(np.abs(v_ev[k:]) < 1e-6) and np.all(kinds[k:] == 1)
    assert np.all(t_ev[k:] - t_ev[k - 1] < 1e-6)
    assert raw.x_end[IZF] - raw.x_end[IX] == pytest.approx(0.0, abs=1e-9)   # rides the horn


def test_elastic_run_conserves_energy(elastic_case):
    """e = 1 everywhere, still horn, elastic rock: E_mech - W_pre - W_g + W_rock constant to the
    integrator tolerance over ~1000 impacts."""
    p, mdl, initial = elastic_case("ivp", 1.0)
    raw = run_ivp(p, mdl, initial=initial)
    assert np.sum(raw.ev_kind <= 1) >= 500
    assert raw.acc[3:7].sum() == pytest.approx(0.0, abs=1e-15)
    w_pre, w_g = mdl.position_work(raw.x0, raw.x_end)
    e0 = mdl.mech_energy(raw.x0)[0]
    e1 = mdl.mech_energy(raw.x_end)[0]
    assert abs(e1 - e0 - w_pre - w_g + raw.acc[1]) < 1e-7 * e0


@pytest.fixture(scope="module", params=["rigid", "compliant"])
def short_pair(request):
    p = Params(drive=Drive(source="prescribed"), horn=Horn(model=request.param), t_end=0.016,
               settle=0.005)
    r_ev = impact.solve(p)
    r_iv = impact.solve(dc.replace(p, method="ivp"))
    return r_ev, r_iv


def test_ivp_ledger_closes(short_pair):
    _, r = short_pair
    assert r.energy_drive_j > 0 and r.loss_horn_j > 0
    assert abs(r.ledger_residual_j) < 1e-7 * r.energy_drive_j
    assert not r.warnings


def _first(r, n):
    imp = r.event_kind <= 1
    return r.event_t_s[imp][:n], r.event_pair[imp][:n], r.event_v_rel_m_per_s[imp][:n]


def test_ivp_and_event_agree_on_the_first_impacts(short_pair):
    """Prescribed case, two independent implementations: the body lands on the tool's rear
    stop (8 bounces, stick), horn impacts release the stop (unilateral), free-mass/tool hits,
    rock contacts ... - the first 15 impacts (to 14 ms) coincide in pair, time (1e-8 relative)
    and approach speed.  Beyond that the sequence is chaotic: a 1e-13 s difference in an early
    root is amplified at every horn impact by the tip acceleration U w^2 = 8e4 m/s^2 (measured:
    6e-8 s apart at the 16th impact, with ivp converged to 4e-11 s in rtol 1e-10 -> 1e-12), so
    only the statistics can be compared later on (test_..._statistics, slow)."""
    r_ev, r_iv = short_pair
    t_e, p_e, v_e = _first(r_ev, 15)
    t_i, p_i, v_i = _first(r_iv, 15)
    assert t_e.size == 15 and t_i.size == 15
    np.testing.assert_array_equal(p_i, p_e)
    np.testing.assert_allclose(t_i, t_e, rtol=1e-8)
    np.testing.assert_allclose(v_i, v_e, rtol=1e-4)


@pytest.mark.slow
def test_ivp_and_event_agree_on_rate_and_energy_statistics():
    """Sustained percussion (horn below the free mass, gravity -1.63 m/s^2), 0.3 s window: rate
    and energy per hit agree within 3 % or 3 combined batch-means standard errors (the motion
    is chaotic, so a finite window has sampling noise)."""
    from impact.tradeoff import stat_err
    p = Params(drive=Drive(source="prescribed"), gravity=-1.63, t_end=0.35, settle=0.05)
    r_ev = impact.solve(p)
    r_iv = impact.solve(dc.replace(p, method="ivp"))
    se_e, se_i = stat_err(r_ev), stat_err(r_iv)
    for k, key in enumerate(("impact_rate_hz", "energy_per_hit_j")):
        a, b = getattr(r_ev, key), getattr(r_iv, key)
        tol = max(0.03, 3 * math.hypot(se_e[k], se_i[k]))
        assert b == pytest.approx(a, rel=tol), key


def test_progress_reported():
    p = Params(drive=Drive(source="prescribed"), t_end=0.002, settle=0.0005, method="ivp",
               ivp=IvpOptions(rtol=1e-8))
    seen = []
    impact.solve(p, progress=lambda f, m: seen.append(f))
    assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)


def test_rock_kelvin_voigt_contact_opens_at_zero_force_closed_form():
    """Tool thrown at the rock (no gravity, springs, drive): m x'' + c x' + k x = 0 from x = 0,
    x' = v0 until the force k x + c x' returns to 0, at t* = (pi - atan(c w_d / (k - c^2/2m)))
    / w_d, with the exit speed v(t*) = v0 e^(-zeta w t*) (cos w_d t* - zeta w / w_d sin w_d t*)
    (underdamped free vibration); the work on the rock is the kinetic energy lost."""
    p = Params(t_end=5e-4, settle=0.0, gravity=0.0, method="ivp",
               drive=Drive(source="prescribed", frequency=0.0, amplitude=0.0),
               body=Body(preload=0.0), tool=Tool(spring=0.0), output=Output(interval=1e-5))
    mdl = impact.build_model(p)
    v0 = 1.0
    x = np.zeros(NX)
    x[IZF], x[IZB], x[IVB], x[IC], x[I1] = 0.5 * mdl.d, mdl.z_R, v0, 1.0, 1.0
    raw = run_ivp(p, mdl, initial=(x, 0, 0, 0, 0))
    m, k, c = mdl.m_b, mdl.k_r, mdl.c_r
    w = math.sqrt(k / m)
    zw = c / (2 * m)
    wd = math.sqrt(w * w - zw * zw)
    ts = (math.pi - math.atan(c * wd / (k - c * c / (2 * m)))) / wd
    v_exit = v0 * math.exp(-zw * ts) * (math.cos(wd * ts) - zw / wd * math.sin(wd * ts))
    closes = raw.ev_t[raw.ev_kind == 3]
    opens = raw.ev_kind == 4
    assert closes.size == 1 and closes[0] < 1e-12     # at once (event offset 1e-15 m)
    assert raw.ev_t[opens].size == 1
    assert raw.ev_t[opens][0] == pytest.approx(ts, rel=1e-8)
    assert raw.ev_v[opens][0] == pytest.approx(v_exit, rel=1e-7)
    assert raw.x_end[IVB] == pytest.approx(v_exit, rel=1e-7)
    assert raw.acc[1] == pytest.approx(0.5 * m * (v0 ** 2 - v_exit ** 2), rel=1e-7)
