"""The transport scene on the mesh auger (chips.transport.auger_surface = "mesh",
chips/mesh_wall.py): the mesh is the peer export's, within mesh_fraction of d_min/2 of the
analytic surface; an STL of it read back gives the same components; restart equals
continuous on the mesh wall (its history and load accumulator are checkpointed); the run
from the analytic packing stays close to the analytic run; bad input names the key. The
fast-preset comparison with the packing-seed spread is the slow test at the end."""
import numpy as np
import pytest

import chips
from chips.mesh_wall import components, nearest_surface
from chips.params import Tool
from chips.scenes import transport as T

TOOL = Tool(source="prescribed", amplitude=0.1e-3, frequency=50.0, speed_rpm=300.0)
BASE = dict(h_bed=1.5e-3, psd="mono", d_min=0.6e-3, d_max=0.6e-3, t_end=0.03, sample_dt=1e-3,
            n_tracked=3, clearance=0.05e-3, frame_dt=0.0)
MOTION = chips.ToolMotion(0.1e-3, 50.0, 300.0)


def _world(**kw):
    sec = T.Transport(**{**BASE, "auger_surface": "mesh", **kw})
    return T.build_world(chips.Params(), sec, T.Auger(), MOTION), sec


def test_mesh_is_within_its_bound_and_labelled_by_the_nearest_analytic_surface():
    world, sec = _world()
    mesh = world.mesh
    assert mesh.deviation <= sec.mesh_fraction * 0.5 * sec.d_min
    assert mesh.bound == pytest.approx(sec.mesh_fraction * 0.5 * sec.d_min)
    # the component of every triangle is that of the analytic patch nearest its centroid
    cen = mesh.points[mesh.triangles].mean(axis=1)
    sid, d = nearest_surface(cen, world.geom)
    assert d.max() <= mesh.deviation * (1 + 1e-9)
    np.testing.assert_array_equal(components(sid), mesh.component)
    # the shaft reaches above the borehole wall's top at the tool's lowest point
    assert mesh.points[:, 2].max() - MOTION.amplitude_m >= world.z_top


def test_stl_of_the_mesh_reads_back_with_the_same_components(tmp_path):
    from chips.peer.mesh import write_stl
    world, sec = _world()
    path = write_stl(tmp_path / "auger.stl", world.mesh.points, world.mesh.triangles)
    w2, _ = _world(mesh_file=str(path))
    np.testing.assert_array_equal(w2.mesh.component, world.mesh.component)
    assert w2.mesh.n_triangles == world.mesh.n_triangles
    assert w2.mesh.deviation == pytest.approx(world.mesh.deviation, rel=1e-6)


def test_bad_mesh_input_names_the_key(tmp_path):
    with pytest.raises(ValueError, match="auger_surface"):
        T.Transport(auger_surface="stl")
    with pytest.raises(ValueError, match="mesh_file"):
        T.Transport(mesh_file="a.stl")                   # with the analytic surface
    with pytest.raises(ValueError, match="mesh_fraction"):
        T.Transport(mesh_fraction=0.0)
    with pytest.raises(ValueError, match="mesh_history_reset_deg"):
        T.Transport(mesh_history_reset_deg=0.25)         # with the analytic surface
    with pytest.raises(ValueError, match="mesh_history_reset_deg"):
        T.Transport(auger_surface="mesh", mesh_history_reset_deg=-1.0)
    with pytest.raises(ValueError, match="wall_rolling"):
        T.Transport(wall_rolling="lab")
    with pytest.raises(ValueError, match="mesh_file"):
        _world(mesh_file=str(tmp_path / "missing.stl"))


class _Kill(Exception):
    pass


def _params(out, **kw):
    sec = T.Transport(**{**BASE, "auger_surface": "mesh"})
    return chips.Params(threads=1, seed=7, transport=sec, tool=TOOL, output_dir=str(out),
                        checkpoint_interval=4000, **kw)


def test_resume_on_the_mesh_equals_uninterrupted_bit_for_bit(tmp_path):
    ref = chips.solve(_params(tmp_path / "ref"))

    def progress(frac, msg):
        if frac > 0.8:
            raise _Kill()
    with pytest.raises(_Kill):
        chips.solve(_params(tmp_path / "killed"), progress=progress)
    res = chips.resume(tmp_path / "killed" / "chips_checkpoint.npz",
                       output_dir=str(tmp_path / "resumed"))
    assert len(res.summary()["resumed_at_steps"]) == 1
    for name in ("k_re", "load_torque_nm", "axial_force_n", "x_m", "v_m_s", "w_rad_s"):
        np.testing.assert_array_equal(getattr(res, name), getattr(ref, name), err_msg=name)
    s = ref.summary()
    assert s["auger_surface"] == "mesh" and s["auger_mesh_triangles"] > 1000
    assert s["auger_mesh_deviation_per_r_min"] <= 0.05
    assert np.any(ref.load_torque_nm != 0)


def test_mesh_run_from_the_analytic_packing_stays_close():
    """Same packing, 40 ms of rotation + vibration: the mesh run's K_re within 2 of 25 chips
    and its mean load torque within a factor 2 of the analytic run's (the surfaces differ by
    < 0.05 r; a run that lost the mesh's contacts would drop chips through the flight)."""
    p = chips.Params(threads=1, seed=7)
    m = chips.ToolMotion(0.3e-3, 50.0, 300.0)
    sec_a = T.Transport(**{**BASE, "t_end": 0.04})
    bed = T.prepare(p, sec_a, T.Auger(), m, 1.63)
    a = T.run(p, sec_a, T.Auger(), 1.63, m, bed=bed)["summary"]
    b = T.run(p, T.Transport(**{**BASE, "t_end": 0.04, "auger_surface": "mesh"}), T.Auger(),
              1.63, m, bed=bed)["summary"]
    assert b["method"].endswith("mesh auger") and a["method"].endswith("analytic auger")
    assert abs(a["K_re_final"] - b["K_re_final"]) <= 2.0 / a["n_chips"] + 1e-12
    assert b["leaked"] == 0
    assert 0.5 < b["mean_torque_nm"] / a["mean_torque_nm"] < 2.0


@pytest.mark.slow
def test_fast_preset_mesh_k_re_within_the_seed_spread():
    """fast preset (spheres 0.4-0.8 mm), 0.15 s, three packing seeds, each run on both
    surfaces from its packing: the mean K_re of the mesh runs is within the analytic runs' seed
    spread (max - min) of their mean. (Run by run the two surfaces part as any two
    realisations do - a chaotic granular flow amplifies the < 0.05 r difference - measured
    |dK_re| 0.003-0.041 against a spread of 0.031: docs/chips_transport.md, Mesh auger.)"""
    from chips.params import PRESETS
    fast = {k.split(".", 1)[1]: v for k, v in PRESETS["fast"].items()
            if k.startswith("transport.")}
    kre_a, kre_m = [], []
    for seed in (1, 2, 3):
        p = chips.Params(threads=1, seed=seed)
        sec = T.Transport(**{**fast, "t_end": 0.15, "frame_dt": 0.0})
        m = chips.ToolMotion(0.3e-3, 50.0, 120.0)
        bed = T.prepare(p, sec, T.Auger(), m, 1.63)
        kre_a.append(T.run(p, sec, T.Auger(), 1.63, m, bed=bed)["summary"]["K_re_final"])
        ms = T.Transport(**{**sec.__dict__, "auger_surface": "mesh"})
        out = T.run(p, ms, T.Auger(), 1.63, m, bed=bed)["summary"]
        assert out["leaked"] == 0
        kre_m.append(out["K_re_final"])
    spread = max(kre_a) - min(kre_a)
    assert spread > 0
    assert abs(np.mean(kre_m) - np.mean(kre_a)) <= spread, (kre_a, kre_m)
