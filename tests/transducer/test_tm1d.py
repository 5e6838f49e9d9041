"""tm1d against closed forms (bars, 33-mode rod, half-wave Langevin)."""
import numpy as np
import pytest
from scipy.optimize import brentq

import transducer as t
from transducer.geometry import Segment
from transducer.materials import InlineMaterial, get_material
from transducer.params import Layer, Params, Sweep, TM1DOptions
from transducer.transfer_matrix import (admittance, build_stack, receptance, working_mode)


def _poles(st, f_guess, rel=0.05, node=-2):
    """Short-circuit eigenfrequency near f_guess: zero of 1 / receptance at ``node`` (the
    free end of the metal; the vanishing ceramic after it is a massless appendix)."""
    g = lambda f: 1.0 / receptance(st, [f], node, node)[0]  # noqa: E731
    return brentq(g, f_guess * (1 - rel), f_guess * (1 + rel), xtol=1e-9, rtol=1e-14)


def test_uniform_bar_harmonics():
    """Free-free bar split in unequal elements: f_n = n c / 2L (c = sqrt(E / rho))."""
    steel = get_material("steel")
    L = 0.25
    cuts = [0.0, 0.031, 0.1, 0.177, L]
    segs = tuple(Segment("metal", "steel", a, b, 0.0, 0.01, 0.01) for a, b in zip(cuts, cuts[1:]))
    st = build_stack(Params(), segments=segs + (Segment("piezo", "PZT-8", L, L + 1e-9, 0.0,
                                                        1e-6, 1e-6, "uniform", 1),))
    c = steel.bar_velocity
    for n in (1, 2, 3, 4):
        fn = n * c / (2 * L)
        assert _poles(st, fn, rel=0.02) == pytest.approx(fn, rel=1e-6)


def test_cone_segmentation_converges_to_exact():
    """Conical horn: (x^2 u')' + k^2 x^2 u = 0 (x from the apex), u = (a sin kx + b cos kx)/x;
    free ends u'(x_a) = u'(x_b) = 0 give det [[g1(x_a), g2(x_a)], [g1(x_b), g2(x_b)]] = 0 with
    g1 = kx cos kx - sin kx, g2 = kx sin kx + cos kx (Graff 1975; Eisner 1967)."""
    r0, r1, L = 0.0125, 0.005, 0.12
    ti = get_material("Ti-6Al-4V")
    c = ti.bar_velocity
    xa, xb = r0 * L / (r0 - r1), r1 * L / (r0 - r1)

    def exact(f):
        k = 2 * np.pi * f / c
        g1 = lambda x: k * x * np.cos(k * x) - np.sin(k * x)  # noqa: E731
        g2 = lambda x: k * x * np.sin(k * x) + np.cos(k * x)  # noqa: E731
        return g1(xa) * g2(xb) - g1(xb) * g2(xa)

    fs = np.linspace(0.5, 2.0, 301) * c / (2 * L)
    v = exact(fs)
    i = np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0][0]
    f_exact = brentq(exact, fs[i], fs[i + 1], xtol=1e-10, rtol=1e-14)
    errs = []
    for n in (16, 64):
        p = Params(tm1d=TM1DOptions(horn_slices=n))
        segs = (Segment("metal", "Ti-6Al-4V", 0.0, L, 0.0, r0, r1, "cone"),
                Segment("piezo", "PZT-8", L, L + 1e-9, 0.0, 1e-6, 1e-6, "uniform", 1))
        st = build_stack(p, segments=segs)
        errs.append(abs(_poles(st, f_exact, 0.05) - f_exact) / f_exact)
    assert errs[1] < 2e-4
    assert errs[0] / errs[1] == pytest.approx(16.0, rel=0.3)   # second order in 1/n


def _rod(L=0.04, rings=1):
    lay = Layer(kind="piezo", material="PZT-8", length=L, outer_diameter=0.01, rings=rings)
    m = get_material("PZT-8")
    return Params(layers=(lay,), target_frequency=m.vD / (2 * L))


def test_33_rod_antiresonance_and_k33():
    """Free 33 bar, end electrodes: f_a L = v^D / 2 and IEEE 176 k33^2 =
    (pi/2)(f_r/f_a) tan((pi/2)(f_a - f_r)/f_a)."""
    L = 0.04
    p = _rod(L)
    m = get_material("PZT-8")
    st = build_stack(p)
    fr, fa, _ = working_mode(st, p.target_frequency)
    assert fa * L == pytest.approx(m.vD / 2, rel=1e-4)
    k2 = (np.pi / 2) * (fr / fa) * np.tan((np.pi / 2) * (fa - fr) / fa)
    assert k2 == pytest.approx(m.k33_2, rel=1e-4)
    # low-frequency capacitance = free capacitance eps33^T A / L
    from transducer.transfer_matrix import effective_capacitance
    A = np.pi * 0.005 ** 2
    assert effective_capacitance(st, [1.0])[0] == pytest.approx(m.epsT33 * A / L, rel=1e-6)


def _langevin(pz_mat, Lm, Lp, rings, dm=0.025, dpo=0.025, dpi=0.010):
    """Symmetric half-wave Langevin: steel | PZT rings | steel."""
    return (Layer(kind="metal", material="steel", length=Lm, outer_diameter=dm),
            Layer(kind="piezo", material=pz_mat, length=Lp / rings, outer_diameter=dpo,
                  inner_diameter=dpi, rings=rings),
            Layer(kind="metal", material="steel", length=Lm, outer_diameter=dm))


def _langevin_equation(Lm, Lp, rho_p, c_p, A_p, steel, A_m):
    """Root of tan(k_m L_m) tan(k_p L_p / 2) = Z_p / Z_m (first mode), Z = rho c A."""
    Zp, Zm = rho_p * c_p * A_p, steel.rho * steel.bar_velocity * A_m
    cm = steel.bar_velocity

    def g(f):
        w = 2 * np.pi * f
        return np.tan(w * Lm / cm) * np.tan(w * Lp / (2 * c_p)) - Zp / Zm

    f_hi = min(cm / (4 * Lm), c_p / (2 * Lp)) * 0.999999
    return brentq(g, 1.0, f_hi, xtol=1e-9, rtol=1e-14)


def test_half_wave_langevin_equation_weak_coupling():
    """With a (nearly) uncoupled ceramic the TM f_r is the Langevin-equation root."""
    weak = InlineMaterial(kind="piezo", rho=7600, s11E=11.5e-12, s12E=-3.7e-12, s13E=-4.8e-12,
                          s33E=13.5e-12, s44E=31.9e-12, d31=-1e-15, d33=1e-15, d15=1e-15,
                          eps11T_rel=1290, eps33T_rel=1000)
    Lm, Lp = 0.03, 0.02
    p = Params(layers=_langevin("weak", Lm, Lp, 4), materials={"weak": weak},
               target_frequency=30000.0)
    m = get_material("weak", p.materials)
    steel = get_material("steel")
    A_p, A_m = np.pi * (0.0125 ** 2 - 0.005 ** 2), np.pi * 0.0125 ** 2
    f_eq = _langevin_equation(Lm, Lp, m.rho, m.vE, A_p, steel, A_m)
    st = build_stack(p)
    # resonance and antiresonance coincide to ~k^2 ~ 1e-8: take the short-circuit pole
    fr = _poles(st, f_eq, 0.05, node=-1)
    assert fr == pytest.approx(f_eq, rel=1e-6)


def test_half_wave_langevin_pzt8_between_E_and_D_bounds():
    """PZT-8 rings: the short-circuit stack is stiffer than c^E bars and softer than c^D
    bars, so f_r lies between the two Langevin-equation roots; more rings -> closer to c^E."""
    Lm, Lp = 0.03, 0.02
    m = get_material("PZT-8")
    steel = get_material("steel")
    A_p, A_m = np.pi * (0.0125 ** 2 - 0.005 ** 2), np.pi * 0.0125 ** 2
    fE = _langevin_equation(Lm, Lp, m.rho, m.vE, A_p, steel, A_m)
    fD = _langevin_equation(Lm, Lp, m.rho, m.vD, A_p, steel, A_m)
    frs = []
    for rings in (2, 4, 16):
        p = Params(layers=_langevin("PZT-8", Lm, Lp, rings), target_frequency=fE)
        fr, fa, _ = working_mode(build_stack(p), fE)
        assert fE < fr < fD
        assert fr < fa
        frs.append(fr)
    assert frs[0] > frs[1] > frs[2]
    assert (frs[2] - fE) / fE < 5e-3


def test_reference_design_outputs_consistent():
    out = t.solve(t.Params(), circuit_backend="analytic")
    assert 19900 < out.f_r_hz < 20100
    assert out.f_a_hz > out.f_r_hz
    assert out.k_eff2 == pytest.approx((out.f_a_hz ** 2 - out.f_r_hz ** 2) / out.f_a_hz ** 2)
    # power = V^2 Re(Y) / 2 must equal the mechanical + dielectric loss; here check the
    # electrical identity and passivity
    assert out.power_w > 0
    assert out.current_a == pytest.approx(abs(out.admittance_at_drive_s) * 200.0)
    # modal oscillator: k = m w^2
    w = 2 * np.pi * out.f_r_hz
    assert out.modal_stiffness_n_per_m == pytest.approx(out.modal_mass_kg * w * w)
    # modal mass is below the total mass and positive
    from transducer.geometry import expand_layers
    mass = sum(get_material(s.material).rho * float(s.area(s.z0)) * s.length
               for s in expand_layers(t.Params()))
    assert 0 < out.modal_mass_kg < mass
    # a nodal plane sits near the stack (flange position)
    assert 0.02 < out.nodal_plane_z_m < 0.1
    # at resonance the tip displacement lags the voltage by ~90 deg (velocity in phase)
    assert abs(abs(out.tip_phase_rad) - np.pi / 2) < 0.05


def test_admittance_of_lossless_model_is_reactive():
    p = Params()
    st = build_stack(p)
    f = np.linspace(15e3, 25e3, 101)
    Y, _ = admittance(st, f, lossless=True)
    assert np.max(np.abs(Y.real)) < 1e-12 * np.max(np.abs(Y))


@pytest.mark.parametrize("n", [1, 2, 3])
def test_uniform_bar_modal_mass_and_nodes(n):
    """Free-free uniform bar, mode n: phi = cos(n pi z / L), so the tip modal mass is
    rho A L / 2 for every n, k = m w_n^2, and the nodes sit at (2j + 1) L / (2n)."""
    from transducer.transfer_matrix import modal_tip_oscillator
    steel = get_material("steel")
    L, r = 0.2, 0.01
    cuts = [0.0, 0.05, 0.13, L]
    segs = tuple(Segment("metal", "steel", a, b, 0.0, r, r) for a, b in zip(cuts, cuts[1:]))
    # the ceramic sliver at the rear end gives the electrical load vector; it is massless
    pz = Segment("piezo", "PZT-8", -1e-9, 0.0, 0.0, 1e-6, 1e-6, "uniform", 1)
    st = build_stack(Params(), segments=(pz,) + segs)
    fn = _poles(st, n * steel.bar_velocity / (2 * L), 0.02, node=-1)
    m, k, nodes, _ = modal_tip_oscillator(st, fn)
    assert m == pytest.approx(steel.rho * np.pi * r * r * L / 2, rel=1e-5)
    assert k == pytest.approx(m * (2 * np.pi * fn) ** 2, rel=1e-12)
    expect = (2 * np.arange(n) + 1) * L / (2 * n) - 1e-9
    assert nodes == pytest.approx(expect, abs=1e-6)


def test_exponential_horn_segmentation_converges_to_exact():
    """Solid exponential horn, A = A0 exp(-2 m z), m = ln(r0/r1)/L: u'' - 2 m u' + k^2 u = 0
    with free ends gives sin(qL) = 0, q^2 = k^2 - m^2, so f_1 = (c / 2 pi) sqrt((pi/L)^2 + m^2)
    (Eisner 1967)."""
    r0, r1, L = 0.0125, 0.005, 0.12
    c = get_material("Ti-6Al-4V").bar_velocity
    m = np.log(r0 / r1) / L
    f_exact = c / (2 * np.pi) * np.sqrt((np.pi / L) ** 2 + m * m)
    errs = []
    for n in (16, 64):
        segs = (Segment("metal", "Ti-6Al-4V", 0.0, L, 0.0, r0, r1, "exponential"),
                Segment("piezo", "PZT-8", L, L + 1e-9, 0.0, 1e-6, 1e-6, "uniform", 1))
        st = build_stack(Params(tm1d=TM1DOptions(horn_slices=n)), segments=segs)
        errs.append(abs(_poles(st, f_exact, 0.05) - f_exact) / f_exact)
    assert errs[1] < 2e-4
    assert errs[0] / errs[1] == pytest.approx(16.0, rel=0.3)


@pytest.mark.parametrize("n", [1, 3])
def test_rayleigh_love_bar(n):
    """Rayleigh-Love bar: w^2 = k^2 E / (rho (1 + nu^2 r_g^2 k^2)) with k = n pi / L."""
    steel = get_material("steel")
    L, r = 0.1, 0.0125
    segs = (Segment("metal", "steel", 0.0, 0.04, 0.0, r, r),
            Segment("metal", "steel", 0.04, L, 0.0, r, r),
            Segment("piezo", "PZT-8", L, L + 1e-9, 0.0, 1e-6, 1e-6, "uniform", 1))
    st = build_stack(Params(tm1d=TM1DOptions(lateral_inertia="rayleigh_love")), segments=segs)
    k = n * np.pi / L
    f_rl = n * steel.bar_velocity / (2 * L) / np.sqrt(1 + steel.nu ** 2 * (r * r / 2) * k * k)
    assert _poles(st, f_rl, 0.02) == pytest.approx(f_rl, rel=1e-9)
    assert f_rl < n * steel.bar_velocity / (2 * L)
