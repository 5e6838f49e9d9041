"""The transport scene's rest exit (chips/scenes/transport/run.py `Run.hold_to_end`,
observe.py `RestDetector`): with a static tool the run stops integrating once the bed is at
rest and holds that state to t_end. Checked against the same run integrated to t_end (the
rest exit off): same sample times, K_re, tool load and final state within the bound the exit
promises (no chip moves by rest_tolerance of the smallest radius); resumed from a checkpoint
written inside the hold window it gives the uninterrupted run bit for bit; a moving tool never
exits. Tiny beds (40 chips, 0.3 s, a few seconds each)."""
import math

import numpy as np
import pytest

import chips
from chips.motion import ToolMotion
from chips.params import Tool
from chips.scenes import transport as T
from chips.scenes.transport.observe import RestDetector, rest_speed

D = 0.6e-3                  # mono chips: d_min = d_max
T_END = 0.3
STATIC = Tool(source="prescribed", amplitude=0.0, frequency=50.0, speed_rpm=0.0)


def _params(tol, tool=STATIC, out=None, ckpt=0, fidelity="spheres"):
    sec = T.Transport(h_bed=1.5e-3, psd="mono", d_min=D, d_max=D, t_end=T_END, sample_dt=1e-3,
                      n_tracked=3, clearance=0.05e-3, frame_dt=0.0, fidelity=fidelity,
                      rest_tolerance=tol, rest_hold=0.02)
    return chips.Params(threads=1, seed=7, transport=sec, tool=tool, gravity=1.63,
                        output_dir=str(out) if out else "", checkpoint_interval=ckpt)


_CACHE = {}


def _solve(key, params):
    if key not in _CACHE:
        _CACHE[key] = chips.solve(params)
    return _CACHE[key]


@pytest.mark.parametrize("fidelity", ["spheres", "clumps"])
def test_rest_exit_holds_what_integrating_to_t_end_gives(fidelity):
    held = _solve(("held", fidelity), _params(1e-3, fidelity=fidelity))
    full = _solve(("full", fidelity), _params(0.0, fidelity=fidelity))
    a, b = held.summary(), full.summary()
    # the exit fired well before t_end, and the full run is the same scene integrated
    assert b["rest_exit_t_s"] is None and b["steps_integrated"] == b["steps"]
    assert 0 < a["rest_exit_t_s"] < 0.5 * T_END
    assert a["steps_integrated"] < 0.5 * a["steps"] and a["steps"] == b["steps"]
    assert a["t_end_s"] == b["t_end_s"]                       # the clock summed step by step
    np.testing.assert_array_equal(held.series_t_s, full.series_t_s)
    np.testing.assert_array_equal(held.k_re, full.k_re)
    # the promise: no chip moves by rest_tolerance x d_min / 2 from the exit to t_end
    assert np.max(np.abs(held.x_m - full.x_m)) < 1e-3 * 0.5 * D
    np.testing.assert_allclose(held.traj_m, full.traj_m, rtol=0, atol=1e-3 * 0.5 * D)
    # the tool load of the bed at rest: the held samples repeat it
    for name in ("load_torque_nm", "axial_force_n"):
        h, f = getattr(held, name), getattr(full, name)
        assert np.any(f != 0), name
        np.testing.assert_allclose(h, f, rtol=0, atol=1e-4 * np.max(np.abs(f)), err_msg=name)
    assert math.isclose(a["mean_axial_force_n"], b["mean_axial_force_n"], rel_tol=1e-4)
    # the bed must have been moving at first, or the check would be empty
    assert a["v_max_m_s"] > 100 * rest_speed(1e-3, D, T_END)


def test_a_moving_tool_never_exits():
    turning = Tool(source="prescribed", amplitude=0.0, frequency=50.0, speed_rpm=1.0)
    s = chips.solve(_params(1e-3, tool=turning)).summary()
    assert s["rest_exit_t_s"] is None and s["steps_integrated"] == s["steps"]


def test_resumed_inside_the_hold_equals_the_uninterrupted_run(tmp_path):
    ref = _solve(("held", "spheres"), _params(1e-3))
    s = ref.summary()
    exit_step = s["steps_integrated"]
    dt = s["dt_s"]
    hold_steps = int(0.02 / dt)
    ckpt = max(100, (hold_steps // 3) // 100 * 100)      # a multiple of the watchdog interval
    # interrupt after a checkpoint that falls inside the hold window, before the exit
    stop_step = exit_step - ckpt // 2
    assert (stop_step // ckpt) * ckpt > exit_step - hold_steps

    class Kill(Exception):
        pass

    def progress(frac, msg):
        if frac > 0.1 + 0.9 * stop_step / s["steps"]:
            raise Kill()
    with pytest.raises(Kill):
        chips.solve(_params(1e-3, out=tmp_path / "killed", ckpt=ckpt), progress=progress)
    res = chips.resume(tmp_path / "killed" / "chips_checkpoint.npz",
                       output_dir=str(tmp_path / "resumed"))
    r = res.summary()
    assert r["resumed_at_steps"][0] > exit_step - hold_steps
    assert r["steps_integrated"] == exit_step and r["rest_exit_t_s"] == s["rest_exit_t_s"]
    for name in ("k_re", "load_torque_nm", "axial_force_n", "x_m", "v_m_s", "series_t_s"):
        np.testing.assert_array_equal(getattr(res, name), getattr(ref, name), err_msg=name)


class _Sim:
    def __init__(self, v, step, dt=1e-3):
        self.v = np.array(v, float)
        self.w = np.zeros_like(self.v)
        self.r = np.full(len(v), 1e-3)
        self.step_count, self.time = step, step * dt
        self.stop_requested = False


def test_detector_needs_the_whole_hold_below_the_rest_speed():
    live = lambda sim: np.ones(len(sim.v), bool)
    det = RestDetector(100, live, v_rest=1e-6, hold=0.25)
    det(_Sim([[0, 0, 5e-7]], 0))
    det(_Sim([[0, 0, 2e-6]], 100))                 # one check above: the hold starts again
    assert det.since is None
    for k in (200, 300, 400):
        sim = _Sim([[5e-7, 0, 0]], k)
        det(sim)
        assert not sim.stop_requested
    sim = _Sim([[5e-7, 0, 0]], 450)
    det(sim)
    assert sim.stop_requested and det.exit_step == 450 and det.exit_t == sim.time
    # spin counts: |w| r above the rest speed is not rest
    det = RestDetector(100, live, v_rest=1e-6, hold=0.0)
    sim = _Sim([[0, 0, 0]], 0)
    sim.w[0] = [0, 0, 2e-3]                         # |w| r = 2e-6 m/s
    det(sim)
    assert det.since is None
    # parked (not live) spheres do not count
    det = RestDetector(100, lambda sim: np.array([True, False]), v_rest=1e-6, hold=0.0)
    det(_Sim([[0, 0, 0], [0, 0, 1.0]], 0))
    assert det.since == 0.0


def test_tool_motion_is_static_only_without_rotation_and_axial_motion():
    assert ToolMotion(0.0, 50.0, 0.0).is_static
    assert ToolMotion(3e-4, 0.0, 0.0).is_static
    assert not ToolMotion(3e-4, 50.0, 0.0).is_static
    assert not ToolMotion(0.0, 0.0, 1.0).is_static
    assert not ToolMotion(0.0, 0.0, 0.0, t_s=np.array([0.0, 1.0]),
                          z_m=np.array([0.0, 0.0])).is_static
