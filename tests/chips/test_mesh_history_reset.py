"""The LIGGGHTS-like mesh-history diagnostic (chips.kernels.mesh_walls.mesh_forces, reset_cos;
chips.transport.mesh_history_reset_deg) against closed forms.

Two triangles share the edge x = 0: A in the plane z = 0 (x < 0), B folded up by ALPHA about
that edge (x > 0). A sphere at rest over B's face, pressed by delta along B's normal n_B, whose
slot carries a shear spring s from its last triangle A: with the history carried (the default,
or a tolerance above ALPHA) the tangential force is the spring projected onto B's tangent plane,
F_t = -k_t (s - (s.n_B) n_B), k_t = 8 G* sqrt(r delta) (contact.history); with a tolerance below
ALPHA the slot starts empty (LIGGGHTS' fix contact/history/mesh for a non-coplanar neighbour):
F_t = 0 at rest. Either way the normal force is Hertz, F_n = 4/3 E* sqrt(r) delta^1.5, and the
slot records B as its last triangle.
"""
import math

import numpy as np
import pytest

from chips.kernels import mesh_walls as km
from chips.kernels.auger_walls import N_COMP
from chips.kernels.contact import N_HIST, ROLLING_CODES
from chips.materials import Interaction, Material, pair_table

CHIP = Material(density=2900.0, youngs_modulus=2.6e7, poisson_ratio=0.3)
STEEL = Material(density=7800.0, youngs_modulus=2.0e11, poisson_ratio=0.29)
TAB = pair_table([CHIP, STEEL], {(0, 0): Interaction(), (0, 1): Interaction(0.5, 0.3, 0.0),
                                 (1, 1): Interaction()})
RS, DELTA, ALPHA = 0.2e-3, 2e-6, math.radians(10.0)
S0 = np.array([0.3e-7, -0.2e-7, 0.0])      # a spring well below the Coulomb cap


def _g(mat):
    return mat.youngs_modulus / (2.0 * (1.0 + mat.poisson_ratio))


G_STAR = 1.0 / ((2 - CHIP.poisson_ratio) / _g(CHIP) + (2 - STEEL.poisson_ratio) / _g(STEEL))
E_STAR = 1.0 / ((1 - CHIP.poisson_ratio ** 2) / CHIP.youngs_modulus
                + (1 - STEEL.poisson_ratio ** 2) / STEEL.youngs_modulus)


def _push(reset_cos):
    L = 2e-3
    ca, sa = math.cos(ALPHA), math.sin(ALPHA)
    pts = np.array([[-L, -L, 0.0], [0.0, -L, 0.0], [0.0, L, 0.0], [-L, L, 0.0],
                    [L * ca, -L, L * sa], [L * ca, L, L * sa]])
    tris = np.array([[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]])
    tri = km.pack_triangles(pts, tris)
    n_b = np.array([-sa, 0.0, ca])
    centre = np.array([0.5e-3 * ca, 0.1e-3, 0.5e-3 * sa]) + (RS - DELTA) * n_b
    lo, inv_h, dims, cs, ct = km.bin_triangles(tri, RS, 0.5 * RS)
    hist = np.zeros((N_COMP, N_HIST + 1))
    hist[0, 0:3] = S0
    hist[0, N_HIST] = 0 + 1.0              # last nearest triangle: 0, on A
    f, t = np.zeros((1, 3)), np.zeros((1, 3))
    m = np.array([CHIP.density * 4 / 3 * math.pi * RS ** 3])
    km.mesh_forces(np.array([centre]), np.zeros((1, 3)), np.zeros((1, 3)), np.array([RS]), m,
                   np.zeros(1, np.int32), np.zeros(1, np.int64), hist,
                   np.zeros((1, N_COMP, km.SCRATCH_COLS)), tri, np.zeros(4, np.int64), lo,
                   inv_h, dims, cs, ct, 0.0, 0.0, 0.0, 0.0, 0.0, 1, TAB, ROLLING_CODES["off"],
                   1e-7, reset_cos, f, t)
    fn = 4.0 / 3.0 * E_STAR * math.sqrt(RS) * DELTA ** 1.5
    return f[0], n_b, fn, hist


@pytest.mark.parametrize("tol_deg", [None, 15.0])
def test_history_carried_to_a_folded_triangle_within_the_tolerance(tol_deg):
    reset_cos = -2.0 if tol_deg is None else math.cos(math.radians(tol_deg))
    f, n_b, fn, hist = _push(reset_cos)
    kt = 8.0 * G_STAR * math.sqrt(RS * DELTA)
    s = S0 - (S0 @ n_b) * n_b
    np.testing.assert_allclose(f, fn * n_b - kt * s, rtol=0, atol=1e-9 * fn)
    assert int(hist[0, N_HIST]) - 1 in (2, 3)             # B's triangles


def test_history_reset_on_a_fold_beyond_the_tolerance():
    f, n_b, fn, hist = _push(math.cos(math.radians(5.0)))
    np.testing.assert_allclose(f, fn * n_b, rtol=0, atol=1e-9 * fn)
    np.testing.assert_allclose(hist[0, 0:N_HIST], 0.0, atol=0)
    assert int(hist[0, N_HIST]) - 1 in (2, 3)
