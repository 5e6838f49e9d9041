"""Potyondy-Cundall parallel bonds against closed forms: breakage at the critical stress,
a bonded chain as an Euler-Bernoulli cantilever, momentum balance, no re-forming."""
import math

import numpy as np
import pytest

from chips import bonds as B
from chips.kernels import bonds as KB

R = 0.5e-3
RHO = 2900.0


def pair(params, gap=0.0):
    x = np.array([[0.0, 0.0, 0.0], [2 * R + gap, 0.0, 0.0]])
    radius = np.full(2, R)
    bi, bj = np.array([0]), np.array([1])
    tab = B.bond_table(bi, bj, radius, params)
    state, broken = B.new_state(1)
    return x, radius, bi, bj, tab, state, broken


def drive(params, v_j, w_j, dt, n_max):
    """Sphere 0 fixed, sphere 1 moved kinematically with v_j, w_j until the bond breaks.
    Returns the load history (state rows) and the step at which it broke."""
    x, radius, bi, bj, tab, state, broken = pair(params)
    v = np.zeros((2, 3))
    w = np.zeros((2, 3))
    v[1] = v_j
    w[1] = w_j
    hist = []
    for step in range(n_max):
        f = np.zeros((2, 3))
        t = np.zeros((2, 3))
        nb = KB.bond_forces(x, v, w, radius, bi, bj, tab, state, broken, dt, f, t)
        if nb:
            return np.array(hist), step, (x, v, w, radius, bi, bj, tab, state, broken)
        hist.append(state[0].copy())
        x += v * dt
    raise AssertionError("bond did not break")


def test_tension_breaks_at_sigma_c_pi_rbar2():
    """Slowly increasing tension: F_n = kn A v t rises linearly; it breaks at
    F = sigma_c pi R_bar^2 (to within the last load increment kn A v dt)."""
    p = B.BondParams()
    rbar = p.scale * R
    area = math.pi * rbar ** 2
    f_break = p.normal_strength * area
    v, dt = 1e-2, 1e-6  # 1e-8 m per step, ~1e4 steps to the breaking strain sigma_c/kn_bar
    hist, step, _ = drive(p, [v, 0, 0], [0, 0, 0], dt, 100000)
    dF = p.normal_stiffness * area * v * dt
    fn = hist[:, KB.S_FN]
    assert np.allclose(np.diff(fn), dF, rtol=1e-9)                 # linear loading
    assert f_break - dF <= fn[-1] < f_break                        # last intact load
    assert fn[-1] + dF >= f_break                                  # the next one breaks
    assert np.abs(hist[:, KB.S_FS:KB.S_FS + 3]).max() < 1e-12 * f_break  # round-off only


def test_shear_breaks_at_tau_c_area():
    p = B.BondParams(shear_strength=3e4)
    area = math.pi * (p.scale * R) ** 2
    v, dt = 1e-2, 1e-6
    hist, step, _ = drive(p, [0, v, 0], [0, 0, 0], dt, 100000)
    fs = np.linalg.norm(hist[:, KB.S_FS:KB.S_FS + 3], axis=1)
    # the sliding sphere also stretches the bond by (2R)(sqrt(1 + (y/2R)^2) - 1): tiny here
    assert fs[-1] == pytest.approx(p.shear_strength * area, rel=2e-3)


@pytest.mark.parametrize("mode", ["bending", "twist"])
def test_moment_breakage(mode):
    """Pure relative rotation: bending breaks at |M_b| = sigma_c I / R_bar, twisting at
    |M_t| = tau_c J / R_bar (the moment terms of the stresses)."""
    p = B.BondParams()
    rbar = p.scale * R
    i_b = math.pi * rbar ** 4 / 4
    w = [0, 0, 1.0] if mode == "bending" else [1.0, 0, 0]
    # the rotating sphere also shears the bond (w x (c - x_j)); keep the centre still:
    # for the twist no shear arises; for bending the shear is F_s = ks A (w R) t, bounded
    hist, step, _ = drive(p, [0, 0, 0], w, 1e-5, 200000)
    last = hist[-1]
    if mode == "twist":
        assert abs(last[KB.S_MT]) == pytest.approx(p.shear_strength * 2 * i_b / rbar, rel=1e-3)
    else:
        mb = np.linalg.norm(last[KB.S_MB:KB.S_MB + 3])
        fs = np.linalg.norm(last[KB.S_FS:KB.S_FS + 3])
        sig, tau = KB.bond_stresses(last[KB.S_FN], fs, last[KB.S_MT], mb, rbar)
        # whichever criterion failed first, the next increment crosses it
        assert max(sig / p.normal_strength, tau / p.shear_strength) == pytest.approx(1.0, rel=2e-3)


def test_broken_bond_never_reforms():
    p = B.BondParams()
    hist, step, (x, v, w, radius, bi, bj, tab, state, broken) = drive(
        p, [1e-2, 0, 0], [0, 0, 0], 1e-6, 100000)
    assert B.broken_count(broken) == 1
    # bring the spheres back together, then compress and pull again: nothing comes back
    x[1] = [2 * R, 0, 0]
    for vv in ([-1e-3, 0, 0], [1e-3, 0, 0], [0, 1e-3, 0]):
        v[1] = vv
        for _ in range(200):
            f = np.zeros((2, 3))
            t = np.zeros((2, 3))
            assert KB.bond_forces(x, v, w, radius, bi, bj, tab, state, broken, 1e-6, f, t) == 0
            assert not f.any() and not t.any()
            x += v * 1e-6
    assert broken[0] == 1 and not state.any() and B.broken_count(broken) == 1


def test_momentum_balance_random_motion():
    """Internal forces: sum F = 0 and sum (x x F + T) = 0 for arbitrary motion."""
    rng = np.random.default_rng(0)
    n = 6
    x = np.cumsum(rng.normal(scale=0.3 * R, size=(n, 3)) + [2 * R, 0, 0], axis=0)
    radius = np.full(n, R)
    bi = np.arange(n - 1)
    bj = bi + 1
    p = B.BondParams(normal_strength=1e12 / 1e3, shear_strength=1e9)
    tab = B.bond_table(bi, bj, radius, p)
    state, broken = B.new_state(n - 1)
    for _ in range(20):
        v = rng.normal(size=(n, 3)) * 1e-3
        w = rng.normal(size=(n, 3))
        f = np.zeros((n, 3))
        t = np.zeros((n, 3))
        KB.bond_forces(x, v, w, radius, bi, bj, tab, state, broken, 1e-5, f, t)
        scale = np.abs(f).max()
        assert np.abs(f.sum(0)).max() < 1e-12 * scale
        assert np.abs((np.cross(x, f) + t).sum(0)).max() < 1e-12 * scale * R * n
        x += v * 1e-5
    assert not broken.any()


def test_rigid_rotation_makes_no_load():
    """A bonded pair spinning rigidly about its centre: no bond load to first order in dt."""
    p = B.BondParams()
    x, radius, bi, bj, tab, state, broken = pair(p)
    om = 50.0
    ctr = x.mean(0)
    w = np.tile([0.0, 0.0, om], (2, 1))
    dt = 1e-6
    for _ in range(2000):  # 0.1 rad
        v = np.cross(w, x - ctr)
        f = np.zeros((2, 3))
        t = np.zeros((2, 3))
        KB.bond_forces(x, v, w, radius, bi, bj, tab, state, broken, dt, f, t)
        # exact rigid rotation of the positions over dt
        c, s = math.cos(om * dt), math.sin(om * dt)
        rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        x = ctr + (x - ctr) @ rot.T
    area = math.pi * (p.scale * R) ** 2
    # compare with the load of a shear displacement of one step's arc
    assert np.abs(state[0]).max() < p.shear_stiffness * area * (om * R * dt) * 1e-2


def relax_chain(n_bonds, tip_force, params, n_steps):
    """Cantilever: n_bonds + 1 touching spheres along x, sphere 0 clamped, a tip force
    tip_force on the last one; damped dynamic relaxation to the static state."""
    n = n_bonds + 1
    x = np.zeros((n, 3))
    x[:, 0] = 2 * R * np.arange(n)
    radius = np.full(n, R)
    m = RHO * 4 / 3 * math.pi * R ** 3
    ine = 0.4 * m * R * R
    bi = np.arange(n - 1)
    bj = bi + 1
    tab = B.bond_table(bi, bj, radius, params)
    state, broken = B.new_state(n - 1)
    dt = 0.2 * B.bond_critical_dt(np.full(n, m), np.full(n, ine), bi, bj, tab)
    # lowest bending mode of the continuous beam (E = kn L) sets the damping
    rbar = params.scale * R
    ei = params.normal_stiffness * 2 * R * math.pi * rbar ** 4 / 4
    ell = 2 * R * n_bonds
    w1 = 1.875 ** 2 * math.sqrt(ei / (m / (2 * R) * ell ** 4))
    c = 2.0 * w1
    v = np.zeros((n, 3))
    w = np.zeros((n, 3))
    for _ in range(n_steps):
        f = np.zeros((n, 3))
        t = np.zeros((n, 3))
        KB.bond_forces(x, v, w, radius, bi, bj, tab, state, broken, dt, f, t)
        f[-1] += tip_force
        v += dt * (f / m - c * v)
        w += dt * (t / ine - c * w)
        v[0] = 0.0
        w[0] = 0.0
        x += dt * v
    assert not broken.any()
    return x, v


def test_chain_cantilever_against_euler_bernoulli():
    """Tip deflection of a bonded chain against Euler-Bernoulli P l^3 / (3 E I) with
    E = kn_bar L and I = pi R_bar^4 / 4. The lumped chain differs from the continuum by the
    closed-form discretisation terms -1/(4 n^2) (hinges at the bond points) and
    3 kn I / (ks A L^2 n^2) (shear springs); the test checks the lumped closed form to 1e-4
    and Euler-Bernoulli within those terms + 0.3 %."""
    p = B.BondParams(normal_strength=1e9, shear_strength=1e9)
    nb = 10
    L = 2 * R
    ell = nb * L
    rbar = p.scale * R
    i_b = math.pi * rbar ** 4 / 4
    area = math.pi * rbar ** 2
    P = 1e-6
    x, v = relax_chain(nb, np.array([0.0, P, 0.0]), p, 12000)
    delta = x[-1, 1]
    delta_eb = P * ell ** 3 / (3 * p.normal_stiffness * L * i_b)
    delta_lumped = (P * L ** 2 * (nb ** 3 / 3 - nb / 12) / (p.normal_stiffness * i_b)
                    + nb * P / (p.shear_stiffness * area))
    assert abs(delta / delta_lumped - 1) < 1e-4
    disc = (1 / (4 * nb ** 2)
            + 3 * p.normal_stiffness * i_b / (p.shear_stiffness * area * L ** 2 * nb ** 2))
    assert abs(delta / delta_eb - 1) < disc + 3e-3
    assert np.abs(v).max() * 1e-3 < abs(delta)  # settled


def test_chain_axial_stiffness():
    """Axial tip displacement of the chain = n P / (kn_bar A), i.e. E A / l with E = kn L."""
    p = B.BondParams(normal_strength=1e9, shear_strength=1e9)
    nb = 5
    area = math.pi * (p.scale * R) ** 2
    P = 1e-3
    x, v = relax_chain(nb, np.array([P, 0.0, 0.0]), p, 6000)
    assert (x[-1, 0] - 2 * R * nb) == pytest.approx(nb * P / (p.normal_stiffness * area), rel=3e-3)


@pytest.mark.parametrize("shape, nb", [("line", 2), ("triangle", 3)])
def test_agglomerate_volume_and_touching(shape, nb):
    d_eq = 0.6e-3
    a = B.bonded_agglomerate(d_eq, shape, B.BondParams())
    assert a.masses.sum() == pytest.approx(RHO * math.pi * d_eq ** 3 / 6, rel=1e-12)
    assert a.bi.size == nb
    gaps = np.linalg.norm(a.offsets[a.bj] - a.offsets[a.bi], axis=1) - 2 * a.radii[0]
    assert np.allclose(gaps, 0.0, atol=1e-15)
    assert np.allclose(a.table[:, KB.B_RBAR], 0.8 * a.radii[0])


def test_bad_input():
    with pytest.raises(ValueError, match="scale"):
        B.BondParams(scale=1.5)
    with pytest.raises(ValueError, match="normal_strength"):
        B.BondParams(normal_strength=-1.0)
    with pytest.raises(ValueError, match="itself"):
        B.bond_table([0], [0], np.ones(2), B.BondParams())
