"""Checkpoint/resume of the transport scene (chips/scenes/transport/ `Run`), its VTU frames
and the watchdog rule of docs/chips_checkpoint.md - on tiny beds (20-50 chips, 30 ms).

Restart equals continuous (STYLE.md): a run interrupted after a checkpoint and resumed gives
the uninterrupted run's K_re(t), load, trajectories and final state bit for bit (one thread)."""
import json
import os

import meshio
import numpy as np
import pytest

import chips
from chips import checkpoint as CK
from chips.engine import Watchdog
from chips.params import Crushing, Tool
from chips.motion import WorldMotion
from chips.scenes import transport as T

TOOL = Tool(source="prescribed", amplitude=0.1e-3, frequency=50.0, speed_rpm=300.0)
CKPT = 4000            # steps between checkpoints (the runs have 8,600-11,500 steps)


def _sec(fidelity):
    d = 0.5e-3 if fidelity == "bonded" else 0.6e-3
    return T.Transport(h_bed=1.5e-3, psd="mono", d_min=d, d_max=d, t_end=0.03, sample_dt=1e-3,
                       n_tracked=3, clearance=0.05e-3, frame_dt=0.005, fidelity=fidelity)


def _params(fidelity, out, **kw):
    return chips.Params(threads=1, seed=7, transport=_sec(fidelity), tool=TOOL,
                        output_dir=str(out), checkpoint_interval=CKPT, **kw)


class _Kill(Exception):
    pass


def _interrupted(params, at=0.8):
    """Run until the progress passes `at` (after at least one checkpoint), then 'kill' it."""
    def progress(frac, msg):
        if frac > at:
            raise _Kill()
    with pytest.raises(_Kill):
        chips.solve(params, progress=progress)


_CACHE = {}


def _runs(fid, tmp_path_factory):
    """(fidelity, folder, uninterrupted Result, resumed Result), computed once per module."""
    if fid not in _CACHE:
        base = tmp_path_factory.mktemp(fid)
        ref = chips.solve(_params(fid, base / "ref"))
        _interrupted(_params(fid, base / "killed"))
        ckpt = base / "killed" / "chips_checkpoint.npz"
        res = chips.resume(ckpt, output_dir=str(base / "resumed"))
        _CACHE[fid] = (fid, base, ref, res)
    return _CACHE[fid]


@pytest.fixture(scope="module", params=["spheres", "clumps", "bonded"])
def runs(request, tmp_path_factory):
    return _runs(request.param, tmp_path_factory)


@pytest.fixture(scope="module")
def sphere_runs(tmp_path_factory):
    return _runs("spheres", tmp_path_factory)


@pytest.fixture(scope="module")
def clump_runs(tmp_path_factory):
    return _runs("clumps", tmp_path_factory)


def test_resume_equals_uninterrupted_bit_for_bit(runs):
    fid, _, ref, res = runs
    steps = res.summary()["resumed_at_steps"]
    assert len(steps) == 1 and 0 < steps[0] < res.summary()["steps"]
    assert steps[0] % CKPT == 0
    for name in ("k_re", "load_torque_nm", "axial_force_n", "x_m", "v_m_s", "w_rad_s",
                 "parked", "chips_in_domain", "broken_bonds", "series_t_s"):
        np.testing.assert_array_equal(getattr(res, name), getattr(ref, name), err_msg=name)
    np.testing.assert_array_equal(res.traj_m, ref.traj_m)           # NaN where parked
    a, b = res.summary(), ref.summary()
    for k in ("K_re_final", "discharged", "leaked", "mass_balance", "v_max_m_s",
              "max_overlap_ratio", "broken_bonds", "neighbour_rebuilds", "n_chips"):
        assert a[k] == b[k], k
    # the run must have done something worth checking: chips moved and the tool was loaded
    assert np.max(np.abs(ref.x_m - ref.x_m[0])) > 0 and np.any(ref.load_torque_nm != 0)


def test_resumed_folder_has_the_whole_frame_series(runs):
    fid, base, ref, _ = runs
    listed = {}
    for run in ("ref", "resumed"):
        frames = base / run / "frames"
        pvd = (frames / "transport.pvd").read_text()
        listed[run] = [s.split('"')[0] for s in pvd.split('file="')[1:]]
        assert all((frames / n).is_file() for n in listed[run])
    assert listed["resumed"] == listed["ref"] and len(listed["ref"]) >= 5   # every ~5 ms
    ref_names = sorted(os.listdir(base / "ref" / "frames"))
    assert sorted(os.listdir(base / "resumed" / "frames")) == ref_names
    last = ref_names[-2]                             # written after the checkpoint
    a = meshio.read(base / "ref" / "frames" / last)
    b = meshio.read(base / "resumed" / "frames" / last)
    np.testing.assert_array_equal(a.points, b.points)


def test_frames_readable_by_meshio_with_chip_ids(runs):
    fid, base, ref, _ = runs
    frames = base / "ref" / "frames"
    m = meshio.read(frames / "transport_000000000.vtu")
    n_sph = ref.summary()["n_spheres"]
    assert m.points.shape == (n_sph, 3)
    assert m.cells[0].type == "vertex"
    for key in ("chip_id", "axial_velocity", "radius", "velocity", "id"):
        assert key in m.point_data, key
    pd = m.point_data
    np.testing.assert_array_equal(pd["axial_velocity"], pd["velocity"][:, 2])
    counts = np.bincount(pd["chip_id"])
    per_chip = 1 if fid == "spheres" else 3
    assert np.all(counts == per_chip)                # every chip's spheres, each once
    np.testing.assert_allclose(pd["radius"], ref.radius_m[pd["id"]])
    if fid != "spheres":
        # the spheres of one chip sit within one chip size of each other
        for c in range(counts.size):
            p = m.points[pd["chip_id"] == c]
            assert np.max(np.linalg.norm(p - p.mean(0), axis=1)) < _sec(fid).d_max
    ref.export(base / "export")
    final = meshio.read(base / "export" / "chips_final.vtu")
    live = ~ref.parked
    assert final.points.shape == (int(live.sum()), 3)
    np.testing.assert_array_equal(final.point_data["chip_id"], ref.chip_of_sphere[live])


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "chips_checkpoint.npz"
    CK.save(path, {"x": np.arange(3.0), "rolling": "epsd2"}, {"step": 1,
                                                              "arrays": {"a": np.ones(2)}})
    good = path.read_bytes()

    def dies_half_way(fh, **arrays):          # a kill in the middle of writing the archive
        fh.write(b"PK\x03\x04 half an archive")
        raise KeyboardInterrupt
    monkeypatch.setattr(CK.np, "savez", dies_half_way)
    with pytest.raises(KeyboardInterrupt):
        CK.save(path, {"x": np.arange(4.0), "rolling": "epsd2"}, {"step": 2})
    monkeypatch.undo()
    assert path.read_bytes() == good                 # the finished checkpoint still stands
    st, meta = CK.load(path)
    assert meta["step"] == 1 and np.array_equal(st["x"], np.arange(3.0))
    # the half-written file is never taken for a checkpoint
    half = tmp_path / "half.npz"
    half.write_bytes(good[: len(good) // 2])
    with pytest.raises(ValueError, match="not a readable checkpoint"):
        CK.load(half)
    with pytest.raises(ValueError, match="not a readable checkpoint"):
        chips.resume(tmp_path / "chips_checkpoint.npz.tmp.npz")


def test_resume_through_the_cli(sphere_runs, tmp_path):
    fid, base, ref, _ = sphere_runs
    cli = pytest.importorskip("rpud.cli")
    ckpt = base / "killed" / "chips_checkpoint.npz"
    assert cli.main(["chips", "--scene", "transport", "--resume", str(ckpt), "--out",
                     str(tmp_path / "run"), "--quiet"]) == 0
    res = chips.Result.from_npz(tmp_path / "run" / "chips" / "result.npz")
    np.testing.assert_array_equal(res.k_re, ref.k_re)
    np.testing.assert_array_equal(res.x_m, ref.x_m)
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["chips"]["resumed_from"] == str(ckpt)


def test_restored_list_check_finds_a_missing_pair():
    # two touching spheres and a list that lacks their pair: the resume check must see it
    x = np.array([[0.0, 0.0, 0.0], [0.9e-3, 0.0, 0.0], [5e-3, 0.0, 0.0]])
    r = np.full(3, 0.5e-3)
    empty = np.zeros(4, dtype=np.int64)
    assert CK.missing_touching_pairs(x, r, empty, np.zeros(0, np.int32), True) == 1
    ok = np.array([0, 1, 1, 1])
    assert CK.missing_touching_pairs(x, r, ok, np.array([1], np.int32), True) == 0
    # spheres of one rigid clump are not expected in the list
    assert CK.missing_touching_pairs(x, r, empty, np.zeros(0, np.int32), True,
                                     owner=np.array([0, 0, 1])) == 0


def test_deepest_overlap_closed_form():
    # sphere 0 sinks 0.1 mm into the bottom, sphere 1 presses 0.2 mm into the wall, spheres
    # 2 and 3 overlap by 0.15 mm: ratios to each sphere's own radius
    r = np.array([0.5e-3, 0.4e-3, 0.3e-3, 0.6e-3])
    x = np.array([[0.0, 0.0, 0.4e-3], [1.45e-3, 0.0, 2e-3], [0.0, 0.0, 4e-3],
                  [0.0, 0.0, 4e-3 + 0.75e-3]])
    rowptr = np.array([0, 0, 0, 1, 1])
    nbr = np.array([3], np.int32)
    live = np.ones(4, bool)
    q, k, what = T.deepest_overlap(x, r, rowptr, nbr, live, 1.65e-3)
    assert (k, what) == (2, "chip") and q == pytest.approx(0.15 / 0.3)
    live[2] = False
    q, k, what = T.deepest_overlap(x, r, rowptr, nbr, live, 1.65e-3)
    assert (k, what) == (1, "wall") and q == pytest.approx(0.2 / 0.4)
    # above the wall's top (z 2 mm > 1.9 mm: a chip flung past the exit) no wall is touched
    q, what = T.overlap_ratios(x, r, rowptr, nbr, live, 1.65e-3, (-1.0, 1.9e-3))
    assert what[1] != 2 and q[1] == 0.0
    live[1] = False
    q, k, what = T.deepest_overlap(x, r, rowptr, nbr, live, 1.65e-3)
    assert (k, what) == (0, "bottom") and q == pytest.approx(0.1 / 0.5)


def test_watchdog_admits_one_chip_at_the_design_speed():
    # the rule of transport.watchdog_energy_scale: from rest, one largest chip reaching the
    # impact speed the time step is sized for passes a check; sqrt(factor + 1) x faster stops
    from chips.engine import BlowUpError
    p = chips.Params(threads=1)
    world = T.build_world(p, _sec("spheres"), T.Auger(), chips.ToolMotion(0.0, 0.0, 0.0))
    rest = WorldMotion(chips.ToolMotion(0.0, 0.0, 0.0), 1)
    m = np.array([1e-7, 3e-7])
    scale = T.watchdog_energy_scale(p, world, rest, chips.ToolMotion(0.0, 0.0, 0.0), 0.0,
                                    m.sum(), m.max())
    own = m.sum() * 1e-3 * world.z_top
    assert scale == pytest.approx(own + 0.5 * m.max() * p.impact_velocity ** 2, rel=1e-12)

    class _KE:
        watchdog = Watchdog(100, p.watchdog_factor, scale)
        step_count = 100
        x = np.zeros((2, 3))
        _ke_last = 0.0

        def __init__(self, v):
            self.v = v

        def kinetic_energy(self):
            return 0.5 * m[1] * self.v ** 2, 0.0

    chips.Simulation.check_energy(_KE(p.impact_velocity))          # passes
    with pytest.raises(BlowUpError):
        chips.Simulation.check_energy(_KE(p.impact_velocity * np.sqrt(p.watchdog_factor + 1.0)
                                          * 1.01))


def test_crushing_rule_removes_pinched_chips_and_conserves_mass():
    # a tool end that comes down to 0.05 mm above the bottom onto 0.6 mm chips: the chips
    # under it are pinched by at least (d - clearance) / 2 per contact, i.e. 0.92 r (closed
    # form: a rigid sphere between two rigid planes 0.05 mm apart) - with the rule off the
    # deepest contact exceeds that; with crush_overlap = 0.3 those chips (and only chips that
    # started under the tool end) are crushed, counted below z_d, and the mass balance holds
    d, c = 0.6e-3, 0.05e-3
    motion = chips.ToolMotion(0.6e-3, 100.0, 0.0)
    p = chips.Params(threads=1, seed=7, crushing=Crushing(rule="off"))   # the geometric rule
    out = {}
    for crush in (0.0, 0.3):
        sec = T.Transport(h_bed=1.5e-3, psd="mono", d_min=d, d_max=d, t_end=0.01,
                          sample_dt=1e-3, n_tracked=0, clearance=c, frame_dt=0.0,
                          crush_overlap=crush)
        out[crush] = T.run(p, sec, T.Auger(), 1.63, motion)
    off, on = out[0.0]["summary"], out[0.3]["summary"]
    assert off["max_overlap_ratio"] > (d - c) / d and off["crushed"] == 0
    assert on["crushed"] >= 1
    # caught at the first watchdog check above 0.3 r: the tool moves <= A 2 pi f 100 dt
    step = 0.6e-3 * 2 * np.pi * 100.0 * 100 * on["dt_s"] / (0.5 * d)
    assert on["max_overlap_ratio"] <= 0.3 + step
    o = out[0.3]
    crushed = o["parked"] & (o["z_left"] < on["z_d_m"])
    assert crushed.sum() == on["crushed"]
    tool_end_t0 = on["z_flute_bottom_m"]                  # z_tool(0) = 0
    assert np.all(o["x0"][crushed, 2] < tool_end_t0)      # they started under the tool end
    bal = on["mass_balance"]
    assert bal["left_below_kg"] == pytest.approx(on["crushed_mass_kg"], rel=1e-12)
    assert bal["in_domain_kg"] + bal["left_above_kg"] + bal["left_below_kg"] == \
        pytest.approx(bal["total_kg"], rel=1e-12)
    assert any("crushed" in w for w in o["warnings"])


@pytest.mark.slow
def test_taguchi_l27_run20_completes_and_the_strength_rule_stops_wedge_releases():
    # the fast-preset study case stopped by the watchdog before docs/chips_checkpoint.md's fix:
    # A = 0.6 mm, f = 0 (no vibration), 120 r/min, g = 0, lift angle 25 deg. On the machine it
    # was found on, seed 1's chips wedged between the shaft and the wall are released at
    # t = 0.333 s at 1.2 m/s (65 x the rim speed): physical, within the time step's design
    # speed -> runs, and says so with the crushing rule off (the case as first found); with the
    # strength rule (the default since issue 16) the wall-side chip of the wedge breaks by pinch
    # before the wedge stores its energy: no burst, overlaps within the real crushing overlap.
    # Whether a packing wedges is chaotic - another machine's last bits give seed 1 another
    # packing (no wedge on the AMD EPYC AVX2 machine of 2026-12-24) - so the seeds are searched
    # for the first release; every run on the way must complete.
    def run(seed, rule):
        p = chips.Params(threads=1, seed=seed, gravity=0.0,
                         tool=Tool(source="prescribed", amplitude=0.6e-3, frequency=0.0,
                                   speed_rpm=120.0),
                         auger=T.Auger(lift_angle_deg=25.0),
                         transport=T.Transport(d_min=0.4e-3, d_max=0.8e-3, t_end=0.5,
                                               sample_dt=5e-3),
                         crushing=Crushing(rule=rule))
        s = chips.solve(p).summary()
        assert s["t_end_s"] >= 0.5 and s["leaked"] == 0
        assert s["v_max_m_s"] < p.impact_velocity * np.sqrt(p.watchdog_factor)
        return s
    for seed in range(1, 7):
        off = run(seed, "off")
        if off["v_max_m_s"] > 10 * off["scene_speed_m_s"]:
            break
    else:
        pytest.skip("no wedge release in seeds 1-6 with these last bits (every run completed)")
    assert off["crushed"] == 0
    assert any("released" in w and "m/s" in w for w in off["warnings"])
    on = run(seed, "strength")
    assert on["crushed_by_cause"]["pinch"]["chips"] >= 1
    # no release with the rule: the fastest chip stays below the warning's 10 x the scene's
    # speed (a ratio to the release itself, once 0.25, depends on how violent the first
    # release of these last bits is: 65 x on the machine it was found on, 12 x with the
    # inlined contact law of a1dee8c at seed 5, where the rule's run peaks at 7.8 x)
    assert not any("released" in w for w in on["warnings"])
    assert on["v_max_m_s"] < min(off["v_max_m_s"], 10 * on["scene_speed_m_s"])
    assert on["max_overlap_ratio"] < 0.1


def test_watchdog_stop_names_the_fastest_chip(clump_runs):
    # a resumed run whose chip is kicked to 5 m/s: the watchdog's error says which chip, how
    # fast and where (what a user needs to see a pinch or a release)
    from chips.engine import BlowUpError
    fid, base, ref, _ = clump_runs
    st, meta = CK.load(base / "killed" / "chips_checkpoint.npz")
    R = T.Run.from_checkpoint(st, meta, output_dir=str(base / "kicked"))
    b = int(np.flatnonzero(~R.sim.frozen)[0])
    R.sim.vel[b] = [0.0, 0.0, 2.0]
    R.sim.sync_spheres()
    R.sim.watchdog = Watchdog(R.sim.watchdog.interval, 2.0, 0.0)   # a strict watchdog
    with pytest.raises(BlowUpError, match=r"fastest chip sphere \d+ \(radius .*\) at "
                       r"[0-9.]+ m/s, .* from the axis, z = .*, gap to the borehole wall .*"):
        R.advance()


def test_restore_simulation_checks_the_stored_list_and_rebuilds_a_bad_one():
    # the one resume helper of box_settle and transport: a stored list that holds the touching
    # pair is kept as it is (bit-identical continuation); one that lost it is rebuilt, said
    from chips.engine import Simulation
    from chips_helpers import MAT, make_sim
    sim = make_sim([[0.0, 0.0, 1e-3], [0.4999e-3, 0.0, 1e-3], [3e-3, 0.0, 1e-3]])
    st = sim.state()
    warn = []
    same = CK.restore_simulation(Simulation, st, [MAT], warnings=warn)
    assert warn == [] and np.array_equal(same.nbr, sim.nbr) and same.nbr.size >= 1
    bad = dict(st, rowptr=np.zeros_like(st["rowptr"]), nbr=st["nbr"][:0], hist=st["hist"][:0])
    fixed = CK.restore_simulation(Simulation, bad, [MAT], warnings=warn)
    assert len(warn) == 1 and "missed 1 touching pairs" in warn[0]
    assert CK.missing_touching_pairs(fixed.x, fixed.r, fixed.rowptr, fixed.nbr,
                                     bool(st["half"])) == 0
