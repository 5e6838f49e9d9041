"""Materials derivation (DESIGN.md s3 values) and refusal of bad input."""
import math

import numpy as np
import pytest

import transducer as t
from transducer.materials import EPS0, InlineMaterial, IsotropicMaterial, get_material
from transducer.params import Drive, Layer, Params


def test_pzt8_derived_constants_match_design_to_4_digits():
    m = get_material("PZT-8")
    expect_c = {(0, 0): 1.4688e11, (0, 1): 8.109e10, (0, 2): 8.105e10, (2, 2): 1.3171e11,
                (3, 3): 3.135e10}
    for (i, j), v in expect_c.items():
        assert m.cE[i, j] == pytest.approx(v, rel=1e-4)
    assert m.e[2, 0] == pytest.approx(-3.875, rel=1e-4)
    assert m.e[2, 2] == pytest.approx(13.911, rel=1e-4)
    assert m.e[0, 4] == pytest.approx(10.345, rel=1e-4)
    assert m.epsS[0, 0] / EPS0 == pytest.approx(904.4, rel=1e-4)
    assert m.epsS[2, 2] / EPS0 == pytest.approx(561.6, rel=1e-4)


def test_pzt8_round_trip_to_data_sheet_set():
    m = get_material("PZT-8")
    assert m.s33E == pytest.approx(13.5e-12, rel=1e-12)
    assert m.d33 == pytest.approx(225e-12, rel=1e-12)
    assert m.d31 == pytest.approx(-97e-12, rel=1e-12)
    assert m.epsT33 / EPS0 == pytest.approx(1000.0, rel=1e-12)
    # IEEE 176 rod relations
    assert m.s33D == pytest.approx(m.s33E - m.d33 ** 2 / m.epsT33, rel=1e-12)
    assert m.h33 == pytest.approx(m.g33 / m.s33D, rel=1e-12)


def test_isotropic_lame_and_axisym():
    s = get_material("steel")
    lam, mu = s.lame()
    c = s.c_voigt_axisym()
    assert c.shape == (4, 4)
    assert c[0, 0] == pytest.approx(lam + 2 * mu)
    assert c[3, 3] == pytest.approx(mu)
    # E from the stiffness: uniaxial stress -> E
    sE = np.linalg.inv(s.c_voigt())
    assert 1.0 / sE[2, 2] == pytest.approx(s.E, rel=1e-12)


@pytest.mark.parametrize("kw", [dict(nu=0.6), dict(E=-1e9), dict(rho=-10.0)])
def test_non_physical_isotropic_refused(kw):
    base = dict(name="x", rho=7800.0, E=200e9, nu=0.3)
    base.update(kw)
    with pytest.raises(ValueError, match="material 'x'"):
        IsotropicMaterial(**base)


def test_non_positive_definite_piezo_refused_in_params():
    bad = InlineMaterial(kind="piezo", rho=7600, s11E=11.5e-12, s12E=-3.7e-12, s13E=-12e-12,
                         s33E=13.5e-12, s44E=31.9e-12, d31=-97e-12, d33=225e-12, d15=330e-12,
                         eps11T_rel=1290, eps33T_rel=1000)
    layers = list(t.Params().layers)
    layers[1] = Layer(kind="piezo", material="badpzt", length=0.005, outer_diameter=0.025,
                      inner_diameter=0.01, rings=4)
    with pytest.raises(ValueError, match=r"materials\.badpzt.*positive definite"):
        Params(layers=tuple(layers), materials={"badpzt": bad})


def test_negative_length_refused():
    with pytest.raises(ValueError, match=r"length = -0.01 m.*allowed: > 0"):
        Layer(kind="metal", material="steel", length=-0.01)


def test_horn_outlet_larger_than_inlet_refused():
    with pytest.raises(ValueError, match=r"outlet_diameter = 0.03 m.*<= 0.025 m"):
        Layer(kind="horn", material="Ti-6Al-4V", length=0.1, outer_diameter=0.025,
              inlet_diameter=0.025, outlet_diameter=0.03)


def test_bore_not_smaller_than_outer_refused():
    with pytest.raises(ValueError, match="inner_diameter = 0.03"):
        Layer(kind="metal", material="steel", length=0.01, outer_diameter=0.025,
              inner_diameter=0.03)


@pytest.mark.parametrize("v", [0.0, math.nan, -5.0])
def test_bad_voltage_refused(v):
    with pytest.raises(ValueError, match="voltage_amplitude"):
        Drive(voltage_amplitude=v)


def test_unknown_material_and_kind_mismatch():
    layers = list(t.Params().layers)
    layers[0] = Layer(kind="metal", material="unobtainium", length=0.03)
    with pytest.raises(ValueError, match=r"layers\[0\]\.material = 'unobtainium'"):
        Params(layers=tuple(layers))
    layers[0] = Layer(kind="metal", material="PZT-8", length=0.03)
    with pytest.raises(ValueError, match=r"layers\[0\]\.material"):
        Params(layers=tuple(layers))


def test_reference_geometry_expansion():
    from transducer.geometry import electrode_signs, expand_layers
    segs = expand_layers(t.Params())
    pz = [s for s in segs if s.kind == "piezo"]
    assert [s.poling for s in pz] == [1, -1, 1, -1]
    assert list(electrode_signs(segs) * [s.poling for s in pz]) == [-1, -1, -1, -1]
    # steel 30 + 4 x 5 + Ti 50 + horn (two equal sections)
    assert segs[-1].z1 == pytest.approx(0.030 + 0.020 + 0.050 + t.TUNED_HORN_LENGTH)
    assert segs[-1].r_outer0 == pytest.approx(0.005)
    assert segs[-2].length == pytest.approx(segs[-1].length)


def test_unused_bad_inline_material_refused():
    bad = InlineMaterial(kind="isotropic", rho=2000.0, E=1e9, nu=0.7)
    with pytest.raises(ValueError, match=r"materials\.foam.*nu = 0.7.*-1 < nu < 0.5"):
        Params(materials={"foam": bad})


def test_inline_material_used_in_a_layer():
    alu = InlineMaterial(kind="isotropic", rho=2700.0, E=70e9, nu=0.33)
    layers = list(t.Params().layers)
    layers[0] = Layer(kind="metal", material="alu", length=0.03, outer_diameter=0.025)
    p = Params(layers=tuple(layers), materials={"alu": alu})
    m = get_material("alu", p.materials)
    assert m.bar_velocity == pytest.approx((70e9 / 2700.0) ** 0.5)
