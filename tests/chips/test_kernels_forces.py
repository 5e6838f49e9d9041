"""Pair-force kernels (chips.kernels.contact / forces) on a few spheres, against closed forms:
the Hertz normal force F = 4/3 E* sqrt(R*) delta^1.5 (Hertz 1882; Johnson 1985, eq. 4.23),
Newton's third law, the torque of a tangential contact force, and the half list (each pair once,
the engine's default) against the full list (each pair in both rows)."""
import math

import numpy as np
import pytest

from chips.kernels import contact as kc
from chips.kernels import forces as kf
from chips.kernels.neighbours import sorted_list
from chips.kernels.walls import CY_COLS, PL_COLS
from chips.materials import Interaction, Material, pair_table

MAT = Material(density=2700.0, youngs_modulus=5.0e7, poisson_ratio=0.3)
OTHER = Material(density=7800.0, youngs_modulus=2.0e8, poisson_ratio=0.25)
# round-off bound: a force is a sum of a few O(1)-conditioned terms in float64 (fastmath may
# reassociate them): 1e-12 relative is ~4500 ulp, far below any modelling error it guards
RTOL = 1e-12


def _state(x, r, v=None, w=None, mats=(MAT,), mat=None):
    x = np.ascontiguousarray(x, float)
    n = x.shape[0]
    mat = np.zeros(n, np.int32) if mat is None else np.asarray(mat, np.int32)
    m = np.array([mats[k].density for k in mat]) * 4 / 3 * np.pi * np.asarray(r) ** 3
    return dict(x=x, v=np.zeros((n, 3)) if v is None else np.array(v, float),
                w=np.zeros((n, 3)) if w is None else np.array(w, float),
                r=np.asarray(r, float), m=m, mat=mat)


def _forces(s, ptab, half, rolling="off", dt=1e-7, threads=1):
    """f, t (input order) from the half-list kernel (kf.contact_forces) or the full one
    (kc.pair_forces_full), on the cell-list search with zero skin (sorted by cell, as the
    engine keeps its particles)."""
    n = s["x"].shape[0]
    perm, rp, nb = sorted_list(s["x"], s["r"], 0.0, 2 * s["r"].max(), half)
    a = tuple(np.ascontiguousarray(s[k][perm]) for k in ("x", "v", "w", "r", "m", "mat"))
    hist = np.zeros((nb.size, kc.N_HIST))
    f = np.zeros((n, 3))
    t = np.zeros((n, 3))
    code = kc.ROLLING_CODES[rolling]
    if half:
        bounds, goff = kf.plan_blocks(rp, nb, threads)
        ng = int(goff[-1])
        kf.contact_forces(*a, rp, nb, hist, np.zeros(nb.size, np.uint8),
                          np.zeros((0, PL_COLS)), np.zeros((0, CY_COLS)),
                          np.zeros(n + 1, np.int64), np.zeros(0, np.int32),
                          np.zeros((0, kc.N_HIST)), ptab, code, dt, bounds, goff,
                          np.zeros((ng, 3)), np.zeros((ng, 3)), f, t)
    else:
        kc.pair_forces_full(*a, rp, nb, hist, ptab, code, dt, f, t)
    fo = np.empty_like(f)
    to = np.empty_like(t)
    fo[perm] = f
    to[perm] = t
    return fo, to


def _e_star(a, b):
    """Johnson 1985 eq. 4.22: 1/E* = (1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2."""
    return 1.0 / ((1 - a.poisson_ratio ** 2) / a.youngs_modulus
                  + (1 - b.poisson_ratio ** 2) / b.youngs_modulus)


@pytest.mark.parametrize("half", [True, False])
@pytest.mark.parametrize("delta_rel", [1e-4, 1e-2])
def test_two_sphere_hertz_normal_force(half, delta_rel):
    r1, r2 = 0.25e-3, 0.4e-3
    e = np.array([0.3, -0.5, 0.81])
    e /= np.linalg.norm(e)
    delta = delta_rel * r1
    x = np.array([[0.0, 0.0, 0.0], (r1 + r2 - delta) * e])
    s = _state(x, [r1, r2], mats=(MAT, OTHER), mat=[0, 1])
    ptab = pair_table([MAT, OTHER], {(0, 1): Interaction(0.5, 0.5, 0.0),
                                     (0, 0): Interaction(), (1, 1): Interaction()})
    f, t = _forces(s, ptab, half)
    r_eff = r1 * r2 / (r1 + r2)
    fn = 4.0 / 3.0 * _e_star(MAT, OTHER) * math.sqrt(r_eff) * delta ** 1.5
    # the overlap is a difference of lengths ~(r1 + r2): its relative round-off is
    # ~eps (r1 + r2) / delta, amplified 1.5 times by delta^1.5 (4x margin)
    tol = RTOL + 6 * np.finfo(float).eps * (r1 + r2) / delta
    np.testing.assert_allclose(f[1], fn * e, rtol=tol, atol=tol * fn)   # on j: along e_n
    np.testing.assert_allclose(f[0], -fn * e, rtol=tol, atol=tol * fn)
    assert np.all(t == 0.0)          # at rest: no tangential force, no torque


def test_apart_spheres_feel_nothing():
    s = _state([[0.0, 0.0, 0.0], [0.5e-3 + 1e-9, 0.0, 0.0]], [0.25e-3, 0.25e-3])
    f, t = _forces(s, pair_table([MAT], {(0, 0): Interaction()}), True)
    assert np.all(f == 0.0) and np.all(t == 0.0)


def _cluster(seed=11, n=40):
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.2e-3, 0.3e-3, n)
    x = rng.uniform(0.0, 1.6e-3, (n, 3))          # dense: many overlapping pairs
    return _state(x, r, v=rng.normal(0, 0.05, (n, 3)), w=rng.normal(0, 50.0, (n, 3)))


@pytest.mark.parametrize("rolling", ["off", "epsd2", "cdt"])
def test_third_law_and_half_equals_full(rolling):
    s = _cluster()
    ptab = pair_table([MAT], {(0, 0): Interaction(0.5, 0.5, 0.1)})
    fh, th = _forces(s, ptab, True, rolling)
    ff, tf = _forces(s, ptab, False, rolling)
    scale = np.abs(fh).max()
    assert scale > 0
    np.testing.assert_allclose(fh.sum(axis=0), 0.0, atol=RTOL * scale * s["r"].size)
    np.testing.assert_allclose(fh, ff, rtol=0, atol=RTOL * scale)
    np.testing.assert_allclose(th, tf, rtol=0, atol=RTOL * np.abs(th).max())


def test_half_list_same_on_two_threads():
    s = _cluster(seed=12, n=60)
    ptab = pair_table([MAT], {(0, 0): Interaction(0.5, 0.5, 0.1)})
    f1, t1 = _forces(s, ptab, True, "epsd2", threads=1)
    f2, t2 = _forces(s, ptab, True, "epsd2", threads=2)     # ghost buffers between blocks
    scale = np.abs(f1).max()
    np.testing.assert_allclose(f2, f1, rtol=0, atol=RTOL * scale)
    np.testing.assert_allclose(t2, t1, rtol=0, atol=RTOL * np.abs(t1).max())


def test_sliding_pair_torque_is_the_lever_of_the_tangential_force():
    """Two spheres sliding past each other (no rolling resistance): the torques are
    T_i = -r_i e_n x F_t and T_j = -r_j e_n x F_t with F_t the tangential part of F on i."""
    r1, r2, delta = 0.25e-3, 0.3e-3, 2e-6
    x = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, r1 + r2 - delta]])
    s = _state(x, [r1, r2], v=[[0.01, 0.0, 0.0], [0.0, 0.02, 0.0]])
    f, t = _forces(s, pair_table([MAT], {(0, 0): Interaction(0.5, 0.5, 0.0)}), False)
    en = np.array([0.0, 0.0, -1.0])                    # from j to i
    ft = f[0] - (f[0] @ en) * en
    assert np.linalg.norm(ft) > 0
    np.testing.assert_allclose(t[0], -r1 * np.cross(en, ft), rtol=1e-10)
    np.testing.assert_allclose(t[1], -r2 * np.cross(en, ft), rtol=1e-10)


@pytest.mark.parametrize("nblocks", [1, 3])
def test_serial_twin_of_the_pass_gives_the_parallel_builds_bits(nblocks):
    # chips._jit.pjit_twin: the engine runs the serial build of the pass on one block; it must
    # give the parallel build's forces, torques and histories bit for bit (a bed that touches:
    # pairs, walls, rolling springs)
    import chips
    from chips.params import BoxSettle
    from chips.scenes import box_settle as bs
    sim = bs.simulation(chips.Params(scene="box_settle", threads=1, box_settle=BoxSettle(
        nx=8, ny=8, nz=4, n_settle=1, n_dense=0)))[0]
    sim.run(10000)
    assert np.count_nonzero(sim.touch) > 20
    bounds, goff = kf.plan_blocks(sim.rowptr, sim.nbr, nblocks)
    ng = int(goff[-1])
    out = []
    for kern in (kf.contact_forces, kf.contact_forces.serial):
        st = [sim.hist.copy(), sim.touch.copy(), sim.whist.copy(), np.zeros((sim.n, 3)),
              np.zeros((sim.n, 3))]
        kern(sim.x, sim.v, sim.w, sim.r, sim.m, sim.mat, sim.rowptr, sim.nbr, st[0], st[1],
             sim.planes, sim.cylinders, sim.wrowptr, sim.wnbr, st[2], sim.ptab,
             sim._rolling_code, sim.dt, bounds, goff, np.zeros((ng, 3)), np.zeros((ng, 3)),
             st[3], st[4])
        out.append(st)
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)
    assert np.any(out[0][3] != 0.0)
