"""Rigid clumps in the engine (chips/clump_engine.py): a free clump keeps its angular
momentum and shape; a dropped clump comes to rest on a plane with no force between its own
spheres; a clump on a plane touches it with its spheres, not its bounding sphere."""
import math

import numpy as np

from chips import clumps as C
from chips.kernels import rigid as RG
from chips.clump_engine import ClumpSimulation
from chips.engine import Watchdog
from chips.kernels.walls import PL_COLS
from chips.materials import Interaction, Material, pair_table
from chips.timestep import rayleigh_time

CHIP = Material()
TAB = pair_table([CHIP], {(0, 0): Interaction(0.5, 0.6, 0.1)})


def _clump(d=0.5e-3, shape="line", spacing=1.0):
    return C.three_sphere_clump(d, shape, spacing, CHIP.density)


def _sim(cp, com, quat, lw=None, vel=None, planes=None, gravity=(0, 0, 0)):
    nb = len(com)
    owner = np.repeat(np.arange(nb), 3)
    off = np.tile(cp.offsets, (nb, 1))
    rad = np.tile(cp.radii, nb)
    dt = 0.2 * rayleigh_time(cp.radii.min(), CHIP.density, CHIP.shear_modulus,
                             CHIP.poisson_ratio)
    return ClumpSimulation(com, quat, np.full(nb, cp.mass), np.tile(cp.principal_moments,
                                                                     (nb, 1)),
                           owner, off, rad, np.zeros(3 * nb, int), [CHIP], TAB, lw=lw, vel=vel,
                           planes=planes, gravity=gravity, dt=dt, skin=0.1e-3,
                           rolling="epsd2", watchdog=Watchdog(100, 10.0, 1e-9))


def test_free_clump_keeps_angular_momentum_and_shape():
    cp = _clump(shape="triangle", spacing=1.2)
    q = RG.quat_from_axis_angle(np.array([1.0, 2.0, 0.5]) / math.sqrt(5.25), 0.7)
    lw = np.array([[3e-12, -1e-12, 2e-12]])
    sim = _sim(cp, [[0.0, 0.0, 0.0]], [q], lw=lw, vel=[[1e-3, 0, 0]])
    d0 = np.linalg.norm(sim.by_id("x")[:, None] - sim.by_id("x")[None], axis=2)
    sim.run(2000)
    np.testing.assert_allclose(sim.lw[0], lw[0], rtol=1e-12, atol=1e-25)
    assert np.max(np.abs(sim.bforce)) == 0.0          # its own spheres never interact
    d1 = np.linalg.norm(sim.by_id("x")[:, None] - sim.by_id("x")[None], axis=2)
    np.testing.assert_allclose(d1, d0, atol=1e-15)
    np.testing.assert_allclose(sim.com[0], [1e-3 * sim.time, 0, 0], atol=1e-15)
    assert sim.rebuilds >= 1
    w = np.empty((1, 3))
    RG.angular_velocity(sim.quat, sim.lw, sim.binertia, w)
    assert np.linalg.norm(w) > 0.1                      # it did rotate


def test_dropped_line_clump_rests_flat_on_plane():
    cp = _clump()
    pl = np.zeros((1, PL_COLS))
    pl[0, 5] = 1.0
    q = RG.quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), 0.3)     # tilted 17 deg
    r = cp.radii[0]
    sim = _sim(cp, [[0.0, 0.0, 2.5 * r]], [q], planes=pl, gravity=(0, 0, -9.81))
    sim.run(int(0.08 / sim.dt))
    x = sim.by_id("x")
    # at rest lying flat: all three spheres on the plane (a line clump has no stable tilt)
    np.testing.assert_allclose(x[:, 2], r, rtol=0.01)
    assert np.linalg.norm(sim.vel[0]) < 1e-3
    # resting: the plane carries the weight M g (to 1 %)
    assert math.isclose(sim.bforce[0, 2], cp.mass * 9.81, rel_tol=0.01)
