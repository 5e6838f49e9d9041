"""fe2d (axisymmetric piezoelectric FE) against closed forms, tm1d and mesh convergence.

Oracles:
* uniform bar, free-free: Rayleigh-Love c/2L / sqrt(1 + nu^2 k^2 r_g^2), r_g^2 = a^2/2
  (Love, "A treatise on the mathematical theory of elasticity", 1927, s 278);
* 33-mode rod (end electrodes): f_a L = v^D / 2 and the IEEE-176 relation
  k33^2 = (pi/2)(f_r/f_a) tan((pi/2)(f_a - f_r)/f_a) (IEEE Std 176-1987, eq. 97 / s 6.3);
* thin disc, thickness-poled, short-circuited faces: eta J0(eta) = (1 - sigma^E) J1(eta),
  eta = w a / c_p, c_p = 1 / sqrt(rho s11^E (1 - sigma^2)), sigma = -s12^E / s11^E
  (IEEE Std 176-1987, planar mode; Meitzler, O'Bryan & Tiersten 1973);
* static capacitance of a free / clamped homogeneous piezo body with full end electrodes:
  C^T = eps33^T A / L (T = 0 is an exact solution), C^S = eps33^S A / L (u = 0);
* the 1D transfer-matrix model (tm1d) on a slender Langevin stack.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import j0, j1

from transducer.fe_params import FEOptions
from transducer.fe2d import (build_model, capacitance, clamped_capacitance,
                             harmonic_direct, harmonic_modal, solve_fe2d, working_mode)
from transducer.geometry import Segment
from transducer.materials import get_material
from transducer.mesh import build_mesh
from transducer.params import Layer, Params

PZT = get_material("PZT-8")
STEEL = get_material("steel")


def _rod(mat, L, a, h, order=2, *, kind=None, grading=1.0, n_min=1):
    kind = kind or ("piezo" if hasattr(mat, "epsS") else "metal")
    segs = [Segment(kind, mat.name, 0.0, L, 0.0, a, a, poling=1 if kind == "piezo" else 0)]
    mesh = build_mesh(segs, h, grading=grading, min_layer_elements=n_min,
                      electrodes=kind == "piezo")
    return build_model(segs, {mat.name: mat}, FEOptions(mesh_size=h, element_order=order),
                       mesh=mesh)


def _ieee176_rod(mat, L):
    """(f_r, f_a) of a slender end-electroded 33 rod (IEEE 176)."""
    f_a = mat.vD / (2 * L)
    k2 = mat.k33_2
    g = lambda fr: 0.5 * math.pi * fr / f_a * math.tan(0.5 * math.pi * (f_a - fr) / f_a) - k2
    return brentq(g, 0.5 * f_a, f_a * (1 - 1e-12)), f_a


def test_steel_bar_rayleigh_love():
    L, a = 0.1, 0.0025
    c0 = math.sqrt(STEEL.E / STEEL.rho)
    k = math.pi / L
    f_rl = c0 / (2 * L) / math.sqrt(1 + STEEL.nu ** 2 * k ** 2 * a ** 2 / 2)
    m = _rod(STEEL, L, a, 2.5e-3)
    f = working_mode(m, c0 / (2 * L), 4).f_r_hz
    assert abs(f / f_rl - 1) < 1e-4
    # the correction matters at this tolerance: plain c/2L is off by more than 1e-4
    assert abs(f / (c0 / (2 * L)) - 1) > 1e-4


def test_pzt8_rod_33_mode_ieee176():
    L, a = 0.1, 0.0025
    fr0, fa0 = _ieee176_rod(PZT, L)
    wm = working_mode(_rod(PZT, L, a, 2.5e-3), fr0, 6)
    assert wm.sc.kinds[wm.index] == "longitudinal"
    assert abs(wm.f_r_hz / fr0 - 1) < 1e-3
    assert abs(wm.f_a_hz / fa0 - 1) < 1e-3
    k2 = PZT.k33_2
    # effective coupling of the fundamental below the material k33^2 (IEEE 176, s 6.3)
    assert 0.8 * k2 < wm.k_eff2 < k2


def test_thin_disc_radial_mode_among_flexural():
    R, t = 0.0125, 0.0005
    s11, s12 = PZT.sE[0, 0], PZT.sE[0, 1]
    sigma = -s12 / s11
    cp = 1.0 / math.sqrt(PZT.rho * s11 * (1 - sigma ** 2))
    eta = brentq(lambda x: x * j0(x) - (1 - sigma) * j1(x), 1.0, 3.0)
    f0 = eta * cp / (2 * math.pi * R)
    segs = [Segment("piezo", "PZT-8", 0.0, t, 0.0, R, R, poling=1)]
    mesh = build_mesh(segs, 0.5e-3, grading=1.0, min_layer_elements=2)
    m = build_model(segs, {"PZT-8": PZT}, FEOptions(mesh_size=0.5e-3), mesh=mesh)
    wm = working_mode(m, f0, 10, kind="radial")
    assert abs(wm.f_r_hz / f0 - 1) < 1e-3
    # flexural modes crowd the radial one: within +-10 % there are some, and they are
    # classified as flexural, not radial
    near = [(f, k) for f, k in zip(wm.sc.freq_hz, wm.sc.kinds) if abs(f / f0 - 1) < 0.1]
    assert any(k == "flexural" for _, k in near)
    assert sum(k == "radial" for _, k in near) == 1
    # the longitudinal search refuses this target: no longitudinal mode near it
    with pytest.raises(ValueError, match="target_frequency"):
        working_mode(m, f0, 10, band=(0.9, 1.1))


def test_capacitance_free_and_clamped():
    L, a = 0.02, 0.005
    A = math.pi * a * a
    m = _rod(PZT, L, a, 2.5e-3)
    fr0, _ = _ieee176_rod(PZT, L)
    C_free = capacitance(m, fr0 / 1000.0)
    C_clamped = clamped_capacitance(m)
    assert abs(C_free / (PZT.epsT33 * A / L) - 1) < 1e-3
    assert abs(C_clamped / (PZT.epsS33 * A / L) - 1) < 1e-6


def test_admittance_extrema_at_eigen_fr_fa():
    L, a = 0.05, 0.0025
    m = _rod(PZT, L, a, 2.5e-3)
    fr0, _ = _ieee176_rod(PZT, L)
    wm = working_mode(m, fr0, 6)
    f = np.linspace(wm.f_r_hz * 0.98, wm.f_a_hz * 1.02, 4001)
    Y, _, _ = harmonic_modal(m, f, wm.sc)
    df = f[1] - f[0]
    assert abs(f[np.argmax(np.abs(Y))] - wm.f_r_hz) <= 1.5 * df
    assert abs(f[np.argmin(np.abs(Y))] - wm.f_a_hz) <= 1.5 * df + 1e-4 * wm.f_a_hz
    # positive conductance everywhere (losses dissipate power)
    assert np.all(Y.real > 0)


def test_modal_sweep_matches_direct():
    L, a = 0.05, 0.0025
    m = _rod(PZT, L, a, 2.5e-3)
    fr0, _ = _ieee176_rod(PZT, L)
    wm = working_mode(m, fr0, 8)
    f = np.linspace(0.95 * wm.f_r_hz, 1.05 * wm.f_a_hz, 9)
    Yd, td, _ = harmonic_direct(m, f)
    Ym, tm, _ = harmonic_modal(m, f, wm.sc)
    # residual vectors at the band edges + full projection: exact at the edges, ~1e-7 inside
    assert np.max(np.abs(Ym - Yd) / np.abs(Yd)) < 1e-5
    assert np.max(np.abs(tm - td) / np.abs(td)) < 1e-5
    assert abs(Ym[0] / Yd[0] - 1) < 1e-9


@pytest.mark.parametrize("order, rate_min", [(2, 3.5), (1, 1.7)])
def test_mesh_convergence_rate(order, rate_min):
    """Eigenvalue error ~ h^(2p) for smooth solutions (Strang & Fix 1973, ch. 6)."""
    L, a = 0.1, 0.0025
    fr0, _ = _ieee176_rod(PZT, L)
    hs = (25e-3, 12.5e-3, 6.25e-3) if order == 2 else (12.5e-3, 6.25e-3, 3.125e-3)
    f = [working_mode(_rod(PZT, L, a, h, order), fr0, 4).f_r_hz for h in hs]
    rate = math.log2((f[0] - f[1]) / (f[1] - f[2]))
    assert rate > rate_min
    assert f[0] > f[1] > f[2]          # conforming FE converges from above


def _slender_layers(D):
    return (Layer(kind="metal", material="steel", length=0.03, outer_diameter=D),
            Layer(kind="piezo", material="PZT-8", length=0.005, outer_diameter=D, rings=4,
                  poling=1),
            Layer(kind="metal", material="Ti-6Al-4V", length=0.05, outer_diameter=D))


def test_slender_stack_fe2d_vs_tm1d():
    from transducer.transfer_matrix import solve_tm1d
    p = Params(layers=_slender_layers(0.002), fidelity="fe2d",
               fe=FEOptions(mesh_size=2e-3, grading=1.0))
    o1, o2 = solve_tm1d(p), solve_fe2d(p)
    assert abs(o2.f_r_hz / o1.f_r_hz - 1) < 1e-3
    assert abs(o2.f_a_hz / o1.f_a_hz - 1) < 1e-3
    assert abs(abs(o2.tip_displacement_per_volt) / abs(o1.tip_displacement_per_volt) - 1) < 0.02


def test_reference_design_fe2d_vs_tm1d_reported(capsys):
    """Not asserted equal: radial inertia and the step/shoulder are real (DESIGN.md s3)."""
    from transducer.transfer_matrix import solve_tm1d
    p = Params(fidelity="fe2d")
    o1, o2 = solve_tm1d(p), solve_fe2d(p)
    d = o2.f_r_hz / o1.f_r_hz - 1
    with capsys.disabled():
        print(f"\nreference design: tm1d f_r {o1.f_r_hz:.1f} Hz, fe2d f_r {o2.f_r_hz:.1f} Hz "
              f"({100 * d:+.2f} %); f_a {o1.f_a_hz:.1f} / {o2.f_a_hz:.1f} Hz; tip "
              f"{abs(o1.tip_displacement_per_volt) * 1e6:.3f} / "
              f"{abs(o2.tip_displacement_per_volt) * 1e6:.3f} um/V")
    # How the bound was chosen: the FE adds radial inertia and the compliance of the horn
    # shoulder and ring bore, so its f_r is lower. Converged (P2 Richardson over h = 2.5, 1.25,
    # 0.625 mm: 19280.65 Hz, rate 1.79) d = -3.597 %; the conforming FE converges from above,
    # so the default mesh (h 2.5 mm) gives -3.535 % and h 5 mm -3.404 % (measured,
    # docs/transducer_fe2d.md). The band [-3.65 %, -3.35 %] holds every mesh from 5 mm to
    # converged with a 0.05 % margin; the eigensolver (tol 1e-12) adds nothing visible. A model
    # regression of the size of the lateral inertia alone (tm1d Rayleigh-Love: -0.19 %) or of a
    # 0.5 % error in every modulus (f ~ sqrt(E): 0.25 %) leaves the band.
    assert -0.0365 < d < -0.0335
    assert o2.mode_kinds[list(o2.modes_hz).index(o2.f_r_hz)] == "longitudinal"
    # the nodal plane lies in the Langevin half (flange), between rear face and horn
    assert 0.0 < o2.nodal_plane_z_m < 0.1
    assert np.isfinite(o2.modal_mass_kg) and o2.modal_mass_kg > 0
    # the FE free capacitance lies between the clamped and free closed forms of the rings
    A = math.pi * (0.0125 ** 2 - 0.005 ** 2)
    assert 4 * PZT.epsS33 * A / 0.005 < o2.capacitance_f < 4 * PZT.epsT33 * A / 0.005


def test_fe_fields_for_vtu():
    p = Params(fidelity="fe2d", fe=FEOptions(mesh_size=5e-3))
    o = solve_fe2d(p)
    n = o.fe_points.shape[0]
    assert o.fe_points.shape == (n, 2) and o.fe_cell_type == "triangle6"
    assert o.fe_cells.max() < n and o.fe_cells.shape[1] == 6
    assert o.fe_point_data["mode_shape"].shape == (n, 2)
    assert o.fe_point_data["displacement"].shape == (n, 2)
    # the hot electrode faces carry the drive voltage (2 faces x the ring's radial nodes)
    V = p.drive.voltage_amplitude
    phi = o.fe_point_data["potential"]
    on_hot = np.abs(phi - V) < 1e-9 * V
    z_hot = np.unique(np.round(o.fe_points[on_hot, 1], 9))
    assert np.allclose(z_hot, [0.035, 0.045])
    # metal (outside the ceramic) is ground
    assert np.all(phi[o.fe_points[:, 1] < 0.03 - 1e-9] == 0)
    assert np.all(o.fe_point_data["von_mises"] > -1e-6 * o.fe_point_data["von_mises"].max())


def test_stage_fe2d_summary_and_vtu(tmp_path):
    """transducer.solve with fidelity fe2d: figures from the FE, VTU written and readable."""
    import meshio
    import transducer
    p = Params(fidelity="fe2d", fe=FEOptions(mesh_size=5e-3))
    res = transducer.solve(p, circuit_backend="analytic")
    s = res.summary()
    assert s["fidelity"] == "fe2d"
    direct = solve_fe2d(p)
    assert s["f_r_hz"] == pytest.approx(direct.f_r_hz, rel=1e-12)
    assert s["tip_amplitude_m"] == pytest.approx(
        abs(direct.tip_displacement_per_volt) * p.drive.voltage_amplitude, rel=1e-9)
    files = res.export(tmp_path)
    vtu = [f for f in files if str(f).endswith(".vtu")]
    assert len(vtu) == 1
    m = meshio.read(vtu[0])
    assert "von_mises" in m.point_data and "mode_shape" in m.point_data
    assert m.points.shape[1] == 3 and np.all(m.points[:, 2] == 0)


def test_copper_shim_electrodes_join_their_electrode():
    """0.2 mm copper shims between rings (DESIGN.md s3 option): a shim between two hot faces
    is part of the hot electrode, so the four rings stay in parallel - the capacitance is the
    same four rings' (within the shims' small clamping change), not a short circuit."""
    from transducer.params import reference_layers
    r = list(reference_layers())
    pz = lambda pol: Layer(kind="piezo", material="PZT-8", length=0.005, outer_diameter=0.025,
                           inner_diameter=0.010, rings=1, poling=pol)
    cu = Layer(kind="metal", material="copper", length=0.0002, outer_diameter=0.025,
               inner_diameter=0.010)
    opt = FEOptions(mesh_size=5e-3)
    shim = solve_fe2d(Params(layers=(r[0], pz(1), cu, pz(-1), cu, pz(1), cu, pz(-1), r[2], r[3]),
                             fidelity="fe2d", fe=opt))
    plain = solve_fe2d(Params(fidelity="fe2d", fe=opt))
    assert abs(shim.capacitance_f / plain.capacitance_f - 1) < 0.02
    assert abs(shim.k_eff2 / plain.k_eff2 - 1) < 0.05
