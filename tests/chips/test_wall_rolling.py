"""Rolling friction on the turning auger (chips.kernels.auger_walls, chips.kernels.mesh_walls):
which spin the `epsd2` rolling spring sees (docs/chips_peer.md, Causes).

A chip pressed on the shaft and carried rigidly by the turning, axially moving tool (velocity
Omega e_z x x + zdot e_z, spin Omega e_z) does not roll on the wall: the rolling torque
vanishes (frame invariance) - the default rule (roll_wall_spin: the spring integrates
w - Omega e_z). Its slip velocity is not quite zero in the engine's convention (the spin's lever
arm is r, the contact point is at r - delta from the centre: v_t = Omega delta), so after one
step from an empty history the torque is that of the tangential force alone,
-Omega r (gamma_t + k_t dt) delta e_z. The LIGGGHTS-PUBLIC 3.8 rule (the particle's own omega; its wall
contacts pass no wall spin to the rolling model), kept as a diagnostic, instead winds the spring
by the chip's absolute spin: on the radial shaft normal all of Omega e_z is tangential, so after
one step from an empty history the torque is -k_r Omega dt e_z, k_r = k_t r^2, k_t = 8 G*
sqrt(r delta) (Mindlin 1949 as in LIGGGHTS `hertz`; Wensrich & Katterfeld 2012 `epsd2`), below
its cap mu_r F_n r. Both the analytic and the mesh wall, at the same point.
"""
import math

import numpy as np
import pytest

from chips.auger import AugerGeometry, pack_auger
from chips.kernels import auger as KA
from chips.kernels import auger_walls as kaw
from chips.kernels import mesh_walls as km
from chips.kernels.auger_walls import N_COMP
from chips.kernels.contact import N_HIST, ROLLING_CODES
from chips.materials import Interaction, Material, damping_beta, pair_table
from chips.mesh_wall import peer_auger_mesh
from chips.tool import new_skip

CHIP = Material(density=2900.0, youngs_modulus=2.6e7, poisson_ratio=0.3)
STEEL = Material(density=7800.0, youngs_modulus=2.0e11, poisson_ratio=0.29)
MU_R = 0.05
TAB = pair_table([CHIP, STEEL], {(0, 0): Interaction(), (0, 1): Interaction(0.5, 0.3, MU_R),
                                 (1, 1): Interaction()})
RS, DELTA, DT = 0.2e-3, 2e-6, 1e-7


def _g(mat):
    return mat.youngs_modulus / (2.0 * (1.0 + mat.poisson_ratio))


G_STAR = 1.0 / ((2 - CHIP.poisson_ratio) / _g(CHIP) + (2 - STEEL.poisson_ratio) / _g(STEEL))
E_STAR = 1.0 / ((1 - CHIP.poisson_ratio ** 2) / CHIP.youngs_modulus
                + (1 - STEEL.poisson_ratio ** 2) / STEEL.youngs_modulus)


def _shaft_point(geom, mesh):
    """A sphere centre on the radial line through a shaft vertex column, between two turns of
    the flight (tool frame): the faceted and the analytic shaft touch it at the same point."""
    p, tri_idx, comp = mesh.points, mesh.triangles, mesh.component
    shaft = np.unique(tri_idx[comp == 0])
    z_mid = geom.z_bottom + 0.5 * geom.flute_length
    k = shaft[np.argmin(np.abs(p[shaft, 2] - z_mid))]
    th = math.atan2(p[k, 1], p[k, 0])
    base = geom.z_bottom + geom.lead_per_radian * (geom.handedness * th % (2 * math.pi))
    z = base + 2 * geom.pitch + geom.flight_thickness + 0.5 * (geom.pitch - geom.flight_thickness)
    rs = geom.shaft_radius + RS - DELTA
    return (rs * math.cos(th), rs * math.sin(th), z)


def _torques(omega_roll):
    """Force and torque (analytic, mesh) on the co-moving chip after one step."""
    geom = AugerGeometry(z_bottom=0.4e-3)
    mesh = peer_auger_mesh(geom, 0.2e-3, 1e-3)
    phi, ztool, omega, zdot = 0.7, 0.2e-3, -12.0, 0.05
    x = np.array([KA.tool_to_world(*_shaft_point(geom, mesh), phi, ztool)])
    v = np.array([[-omega * x[0, 1], omega * x[0, 0], zdot]])
    w = np.array([[0.0, 0.0, omega]])
    m = np.array([CHIP.density * 4 / 3 * math.pi * RS ** 3])
    om_r = omega if omega_roll else 0.0
    roll = ROLLING_CODES["epsd2"]
    base = (x, v, w, np.array([RS]), m, np.zeros(1, np.int32), np.zeros(1, np.int64))
    fa, ta = np.zeros((1, 3)), np.zeros((1, 3))
    kaw.auger_forces(*base, np.zeros((N_COMP, N_HIST)),
                     np.zeros((1, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS)), new_skip(1),
                     pack_auger(geom), phi, ztool, omega, om_r, zdot, 1, TAB, roll, DT, fa, ta)
    tri = km.pack_triangles(mesh.points, mesh.triangles)
    lo, inv_h, dims, cs, ct = km.bin_triangles(tri, RS, 0.5 * RS)
    fm, tm = np.zeros((1, 3)), np.zeros((1, 3))
    km.mesh_forces(*base, np.zeros((N_COMP, N_HIST)), np.zeros((1, N_COMP, km.SCRATCH_COLS)),
                   tri, np.asarray(mesh.component, np.int64), lo, inv_h, dims, cs, ct, phi,
                   ztool, omega, om_r, zdot, 1, TAB, roll, DT, -2.0, fm, tm)
    return omega, (fa[0], ta[0]), (fm[0], tm[0])


def _closed_forms(omega):
    fn = 4.0 / 3.0 * E_STAR * math.sqrt(RS) * DELTA ** 1.5
    kt = 8.0 * G_STAR * math.sqrt(RS * DELTA)
    m = CHIP.density * 4 / 3 * math.pi * RS ** 3
    gammat = -2.0 * math.sqrt(5.0 / 6.0) * damping_beta(0.5) * math.sqrt(kt * m)
    t_slip = -omega * RS * (gammat + kt * DT) * DELTA      # the tangential force's torque
    return fn, kt, t_slip


def test_chip_carried_by_the_turning_tool_feels_no_rolling_torque():
    omega, *walls = _torques(omega_roll=True)
    fn, _, t_slip = _closed_forms(omega)
    for f, t in walls:
        assert np.linalg.norm(f) == pytest.approx(fn, rel=1e-6)     # the normal force
        np.testing.assert_allclose(t, [0.0, 0.0, t_slip], rtol=0, atol=1e-6 * abs(t_slip))


def test_liggghts_rule_winds_the_rolling_spring_by_the_absolute_spin():
    omega, *walls = _torques(omega_roll=False)
    fn, kt, t_slip = _closed_forms(omega)
    m = kt * RS ** 2 * omega * DT
    assert abs(m) < MU_R * fn * RS                                    # below the cap
    for f, t in walls:
        assert np.linalg.norm(f) == pytest.approx(fn, rel=1e-6)
        np.testing.assert_allclose(t, [0.0, 0.0, t_slip - m], rtol=0, atol=1e-6 * abs(m))
