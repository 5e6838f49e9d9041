"""Helpers for the chips tests: tiny systems built directly on the engine."""
import numpy as np

from chips.engine import Simulation
from chips.kernels.walls import PL_COLS
from chips.materials import Interaction, Material, pair_table

MAT = Material(density=2700.0, youngs_modulus=5.0e7, poisson_ratio=0.3)
R = 0.25e-3


def plane(point, normal, velocity=(0.0, 0.0, 0.0), material=0):
    row = np.zeros(PL_COLS)
    row[0:3] = point
    row[3:6] = np.asarray(normal, float) / np.linalg.norm(normal)
    row[6:9] = velocity
    row[9] = material
    return row


def make_sim(x, *, e=0.5, mu=0.5, mur=0.0, rolling="off", dt=1e-7, v=None, w=None,
             planes=None, gravity=(0, 0, 0), radius=R, material=MAT, skin=0.1e-3, threads=1,
             **kw):
    x = np.atleast_2d(np.asarray(x, float))
    n = x.shape[0]
    tab = pair_table([material], {(0, 0): Interaction(e, mu, mur)})
    r = np.full(n, radius) if np.isscalar(radius) else np.asarray(radius, float)
    return Simulation(x, r, np.zeros(n, int), [material], tab, planes=planes, gravity=gravity,
                      dt=dt, skin=skin, rolling=rolling, threads=threads, v=v, w=w, **kw)
