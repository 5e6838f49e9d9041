"""The one-region step (chips.kernels.forces.step_forces with the barrier of chips.kernels.sync):
on two threads it must give the same bits as its two halves run one after the other - the
block kick-drift (`integrate.kick_kick_drift_rows`) over every row, then the force pass
(`forces.contact_forces`) - leave the forces alone when a rebuild is due, fail for every block
(never for some) when the team has fewer threads than blocks, and the engine must then finish
the step the ordinary way."""
import warnings

import numpy as np
import pytest

import chips
from chips import _jit
from chips.kernels import forces as kf
from chips.kernels import integrate as ki
from chips.kernels import sync as ksync
from chips.params import BoxSettle
from chips.scenes import box_settle as bs

two_threads = pytest.mark.skipif(
    not ksync.AVAILABLE or _jit.set_threads(2) < 2 or _jit.set_threads(1) != 1,
    reason="needs two numba threads and the futex barrier (Linux)")

STATE = ("x", "v", "w", "f", "t", "hist", "touch", "whist")


def _bed(threads, steps=10000):
    """A small box_settle bed (256 spheres) with contacts (pairs and the floor) after `steps`
    steps (none before ~6,000: the lattice falls)."""
    p = chips.Params(scene="box_settle", threads=threads,
                     box_settle=BoxSettle(nx=8, ny=8, nz=4, n_settle=steps, n_dense=0))
    sim = bs.simulation(p)[0]
    sim.run(steps)
    assert steps < 10000 or (np.count_nonzero(sim.touch) > 20 and np.any(sim.whist != 0.0))
    return sim


def _args(sim, state, bounds, goff):
    ng = int(goff[-1])
    return (state["x"], state["v"], state["w"], sim.r, sim.m, sim.mat, sim.rowptr, sim.nbr,
            state["hist"], state["touch"], sim.planes, sim.cylinders, sim.wrowptr, sim.wnbr,
            state["whist"], sim.ptab, sim._rolling_code, sim.dt, bounds, goff,
            np.zeros((ng, 3)), np.zeros((ng, 3)), state["f"], state["t"])


def _copy(sim):
    return {k: getattr(sim, k).copy() for k in STATE}


def _two_halves(sim, nblocks):
    """Reference: the kick-drift of every row, then the force pass (threads as set)."""
    s = _copy(sim)
    g = sim.gravity
    d2 = ki.kick_kick_drift_rows(0, sim.n, s["x"], s["v"], s["w"], s["f"], s["t"], sim.inv_m,
                                 sim.inv_i, g[0], g[1], g[2], sim.dt, sim.x0)
    bounds, goff = kf.plan_blocks(sim.rowptr, sim.nbr, nblocks)
    kf.contact_forces(*_args(sim, s, bounds, goff))
    return s, d2


def _one_region(sim, nblocks, lim2=np.inf, wait_ns=100_000_000, max_waits=50):
    s = _copy(sim)
    g = sim.gravity
    bounds, goff = kf.plan_blocks(sim.rowptr, sim.nbr, nblocks)
    sync = np.zeros(2, np.int32)
    out = np.zeros(2)
    kf.step_forces(*_args(sim, s, bounds, goff), sim.inv_m, sim.inv_i, g[0], g[1], g[2], sim.x0,
                   lim2, sync, np.zeros(nblocks), np.array([0, wait_ns], np.int64), 1000,
                   max_waits, out)
    return s, out, sync


@two_threads
def test_one_region_equals_its_two_halves_to_the_bit():
    sim = _bed(threads=2)
    ref, d2 = _two_halves(sim, 2)
    got, out, sync = _one_region(sim, 2)
    assert out[1] == 1.0 and not ksync.failed(sync)
    assert out[0] == d2
    for k in STATE:
        assert np.array_equal(got[k], ref[k]), k
    # and the bed's forces are in it (not all zero)
    assert np.abs(got["f"]).max() > 0.0


@two_threads
def test_a_due_rebuild_leaves_the_forces_and_keeps_the_drift():
    sim = _bed(threads=2)
    ref, d2 = _two_halves(sim, 2)
    got, out, sync = _one_region(sim, 2, lim2=0.0)
    assert out[1] == 0.0 and out[0] == d2 > 0.0 and not ksync.failed(sync)
    for k in ("x", "v", "w"):
        assert np.array_equal(got[k], ref[k]), k
    for k in ("f", "t", "hist", "touch", "whist"):
        assert np.array_equal(got[k], getattr(sim, k)), k


@two_threads
def test_more_blocks_than_threads_fail_the_barrier_for_every_block():
    """Three blocks on two threads: one thread runs two blocks, the first waits for the second
    and gives up after max_waits timeouts; then no block may have computed forces."""
    sim = _bed(threads=2)
    ref, _ = _two_halves(sim, 3)
    _jit.set_threads(2)
    got, out, sync = _one_region(sim, 3, wait_ns=5_000_000, max_waits=4)
    assert ksync.failed(sync) and out[1] == 0.0
    for k in ("x", "v", "w"):
        assert np.array_equal(got[k], ref[k]), k
    for k in ("f", "t", "hist", "touch", "whist"):
        assert np.array_equal(got[k], getattr(sim, k)), k


@two_threads
def test_the_engine_finishes_a_step_whose_barrier_failed(monkeypatch):
    sim = _bed(threads=2)
    assert sim._fused
    # three blocks on the two threads, and the engine told three threads run
    sim.bounds, sim.goff = kf.plan_blocks(sim.rowptr, sim.nbr, 3)
    sim.gf = np.zeros((int(sim.goff[-1]), 3))
    sim.gt = np.zeros((int(sim.goff[-1]), 3))
    sim._part = np.zeros(3)
    sim._fused_ts[:] = (0, 5_000_000)
    monkeypatch.setattr(sim, "FUSED_MAX_WAITS", 4)
    monkeypatch.setattr(_jit, "num_threads", lambda: 3)
    ref, _ = _two_halves(sim, 3)
    # the reference for the whole step: its second half with the new forces
    g = sim.gravity
    ki.second_half(ref["v"], ref["w"], ref["f"], ref["t"], sim.inv_m, sim.inv_i,
                   g[0], g[1], g[2], sim.dt)
    with pytest.warns(RuntimeWarning, match="barrier of the one-region step timed out"):
        sim._step(fused_first=True, sync=True)
    assert not sim._fused
    for k in STATE:
        assert np.array_equal(getattr(sim, k), ref[k]), k
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.run(50)


def test_the_one_region_step_is_used_where_it_can_be(monkeypatch):
    one = _bed(threads=1, steps=10)
    assert not one._fused and one._fused_one
    if _jit.set_threads(2) >= 2 and ksync.AVAILABLE:
        assert _bed(threads=2, steps=10)._fused
        monkeypatch.setenv("RPUD_FUSED_STEP", "0")
        assert not _bed(threads=2, steps=10)._fused
        assert not _bed(threads=1, steps=10)._fused_one
    from chips.clump_engine import ClumpSimulation
    assert ClumpSimulation._fuse_step is False


@two_threads
def test_one_region_and_two_region_runs_agree_to_the_bit(monkeypatch):
    """The one-region step runs the same per-row formulas as the two-region step (the kick of
    `integrate.kick_kick_drift_rows` = `second_then_first`: neither reassociates nor fuses
    multiply-adds; the same contact functions in the force pass), so after ~3,000 contact
    steps of this bed the two runs agree in every bit. (Until session 13 the kick kernels
    allowed fused multiply-adds and the runs were 1e-17 of the coordinates apart.)"""
    a = _bed(threads=2)
    monkeypatch.setenv("RPUD_FUSED_STEP", "0")
    b = _bed(threads=2)
    assert a._fused and not b._fused
    assert a.step_count == b.step_count
    assert np.abs(b.v).max() > 0.0
    for k in ("x", "v", "w"):
        assert np.array_equal(a.by_id(k), b.by_id(k)), k


def test_the_one_block_step_equals_the_two_kernels_to_the_bit(monkeypatch):
    """One thread: phases 1, 3 and 4 as one serial call (`forces.kick_and_forces`) give the
    bits of `integrate.second_then_first` followed by `forces.contact_forces` (RPUD_FUSED_STEP=0)
    after the ~3,000 contact steps of this bed, rebuilds included."""
    a = _bed(threads=1)
    monkeypatch.setenv("RPUD_FUSED_STEP", "0")
    b = _bed(threads=1)
    assert a._fused_one and not b._fused_one and a.rebuilds == b.rebuilds > 1
    assert np.abs(b.v).max() > 0.0
    for k in STATE:
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
