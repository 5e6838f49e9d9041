"""Spheres on the moving analytic auger: carried around at Omega by the flight; dragged along
by the axial motion of the shaft (the wall velocity includes dz_tool/dt)."""
import math

import numpy as np

from chips.auger import AugerGeometry
from chips.engine import Simulation
from chips.materials import Interaction, Material, pair_table
from chips.stage import ToolMotion
from chips.tool import AugerWall
from chips.timestep import rayleigh_time

CHIP = Material()
STEEL = Material(density=7850.0, youngs_modulus=2 * 7.9e10 * 1.3, poisson_ratio=0.3)
RADIUS = 0.2e-3


def _sim(x0, motion, gravity, mu=2.0, mur=2.0):
    tab = pair_table([CHIP, STEEL], {(0, 0): Interaction(0.5, mu, mur),
                                     (0, 1): Interaction(0.5, mu, mur)})
    geom = AugerGeometry()
    aug = AugerWall(geom, motion, material=1)
    dt = 0.2 * rayleigh_time(RADIUS, CHIP.density, CHIP.shear_modulus, CHIP.poisson_ratio)
    return Simulation(np.array([x0]), np.array([RADIUS]), np.zeros(1, int), [CHIP, STEEL], tab,
                      gravity=gravity, dt=dt, skin=0.1e-3, rolling="epsd2", tool=aug,
                      overlap_tolerance=0.2), geom


def test_sphere_on_rotating_flight_is_carried_at_omega():
    """A sphere resting (sticking, mu and mu_r large) on the upper flight face of a turning
    auger co-rotates: its world angle advances at Omega, its height stays."""
    omega_rpm = 120.0
    geom = AugerGeometry()
    b = geom.lead_per_radian
    rho = 1.0e-3
    th = math.pi
    z_face = geom.z_bottom + geom.flight_thickness + b * th
    slope = math.atan(b / rho)
    x0 = (rho * math.cos(th), rho * math.sin(th), z_face + 1.05 * RADIUS / math.cos(slope))
    motion = ToolMotion(amplitude_m=0.0, frequency_hz=0.0, speed_rpm=omega_rpm)
    sim, _ = _sim(x0, motion, (0.0, 0.0, -9.81))
    sim.run(int(0.05 / sim.dt))        # land and settle while turning
    ang, zs, ts = [], [], []
    for _ in range(40):
        sim.run(int(0.0025 / sim.dt))
        ang.append(math.atan2(sim.x[0, 1], sim.x[0, 0]))
        zs.append(sim.x[0, 2])
        ts.append(sim.time)
    rate = np.polyfit(ts, np.unwrap(ang), 1)[0]
    omega = omega_rpm * 2 * math.pi / 60
    assert abs(rate - omega) <= 0.01 * omega
    assert np.ptp(zs) < 0.01 * RADIUS
    assert abs(math.hypot(sim.x[0, 0], sim.x[0, 1]) - rho) < 0.1 * RADIUS


def test_axial_tool_motion_drags_sphere_on_shaft():
    """A sphere pressed sideways against the shaft above the flight, no vertical gravity: only
    the axial surface velocity of the shaft (dz_tool/dt e_z) can move it along z; sticking
    friction makes it ride at the tool's speed."""
    geom = AugerGeometry()
    vz = 5e-3
    motion = ToolMotion(amplitude_m=0.0, frequency_hz=0.0, speed_rpm=0.0,
                        t_s=np.array([0.0, 10.0]), z_m=np.array([0.0, 10.0 * vz]))
    x0 = (geom.shaft_radius + RADIUS * 0.999, 0.0, geom.flute_length + 2e-3)
    sim, _ = _sim(x0, motion, (-9.81, 0.0, 0.0))
    sim.run(int(0.02 / sim.dt))
    assert abs(sim.v[0, 2] - vz) <= 0.01 * vz
    z0 = sim.x[0, 2]
    t0 = sim.time
    sim.run(int(0.01 / sim.dt))
    assert abs((sim.x[0, 2] - z0) / (sim.time - t0) - vz) <= 0.01 * vz
