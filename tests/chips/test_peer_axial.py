"""The sampled tool history in the LIGGGHTS export (chips.peer.axial): the exported velocity
integrates back to rpud's z_tool(t) (chips.motion.WorldMotion, the reference), the deck defines
every variable it uses, the bridge exports the coupled history at its t = 0 pose, and (with
LIGGGHTS) the mesh LIGGGHTS moves is where rpud's tool is."""
import dataclasses
import re
import shutil
import subprocess

import numpy as np
import pytest

import chips
from chips.motion import ToolMotion, WorldMotion
from chips.peer import axial as AX
from chips.peer import liggghts as L
from chips.peer import mesh as M
from chips.peer import scene_from_params

from test_peer_liggghts import small_scene

HAVE_LIGGGHTS = shutil.which("liggghts") is not None


def impulsive_history(t_len=4e-3, n=401, drift=1e-5):
    """A history like the impact stage's: |sin| bounces (velocity jumps at every impact) plus
    a drift, shorter than the run (so it is repeated)."""
    ts = np.linspace(0.0, t_len, n)
    return ts, 2e-4 * np.abs(np.sin(2 * np.pi * 250 * ts)) + drift * ts / t_len + 3e-4


def history_scene(t_end=0.01, **kw):
    ts, zs = impulsive_history()
    wm = WorldMotion(ToolMotion(0.0, 0.0, 120.0, t_s=ts, z_m=zs), 1, t_end)
    return small_scene(t_end=t_end, axial_t=wm.t_s, axial_z=wm.z_m, axial_period=wm.period,
                       **kw), wm


def test_scene_offset_is_rpuds_world_motion():
    scene, wm = history_scene()
    t = np.linspace(0.0, 0.0123, 2001)           # three wraps of the 4 ms history
    assert np.array_equal(scene.axial_offset(t), np.array([wm.z(s) for s in t]))
    assert scene.axial_max == pytest.approx(wm.z_m.max() - wm.z(0.0))
    assert scene.axial_min == pytest.approx(wm.z_m.min() - wm.z(0.0))


@pytest.mark.parametrize("seg", [1, 4, 9])
def test_velocity_integrates_back_to_the_history(seg):
    scene, wm = history_scene()
    steps, v = AX.segments(scene, seg)
    assert steps.sum() == scene.n_steps and steps.min() >= 1 and steps.max() <= seg
    nb = np.r_[0, np.cumsum(steps)]
    # every sample step and the last step are segment ends (the deck removes chips there)
    assert set(range(0, scene.n_steps, scene.sample_interval)) <= set(nb.tolist())
    z = AX.integrate(scene, steps, v)
    ref = np.array([wm.z(n * scene.dt) for n in range(scene.n_steps + 1)])
    # at the segment ends the sum of v dt is rpud's z_tool to round-off
    assert np.abs(z[nb] - ref[nb]).max() < 1e-15
    # in between, the chord: exact with one step a segment, else within the stated deviation,
    # which is at most the velocity jump x the segment time
    dev = AX.deviation(scene, steps, v)
    assert dev == pytest.approx(np.abs(z - ref).max())
    if seg == 1:
        assert dev < 1e-15
    else:
        vmax = np.abs(np.diff(wm.z_m) / np.diff(wm.t_s)).max()
        assert 0 < dev <= 2 * vmax * seg * scene.dt


def test_history_deck_defines_every_variable_it_uses(tmp_path):
    scene, _ = history_scene()
    L.export(scene, tmp_path, seg_steps=4)
    text = (tmp_path / L.DECK).read_text()
    body = "\n".join(s.split("#")[0] if not s.lstrip().startswith("if") else s
                     for s in text.splitlines())
    defined = set(re.findall(r"^\s*variable\s+(\w+)\s+(?:index|equal|loop|file|string)",
                             body, re.M))
    used = set(re.findall(r"\$\{(\w+)\}", body)) | set(re.findall(r"\bv_(\w+)", body))
    assert {"vzf", "nsf", "vz", "nrun"} <= used
    assert used - defined == set(), f"used but not defined: {sorted(used - defined)}"
    assert "linear/variable v_v0 v_v0 v_vz" in text and "wiggle" not in text
    # the tables: one segment a line and one unused closing line
    steps, v = AX.segments(scene, 4)
    back_v = np.loadtxt(tmp_path / AX.VZ_FILE)
    back_n = np.loadtxt(tmp_path / AX.NS_FILE, dtype=np.int64)
    assert np.array_equal(back_v[:-1], v) and np.array_equal(back_n[:-1], steps)
    assert back_v.size == steps.size + 1


def test_bridge_exports_the_coupled_history_at_its_start_pose():
    p = chips.Params()
    p = dataclasses.replace(p, tool=dataclasses.replace(p.tool, source="coupled",
                                                        motion_shape="history"),
                            transport=dataclasses.replace(p.transport, d_min=0.6e-3,
                                                          d_max=0.8e-3, t_end=0.02))
    ts, zs = impulsive_history()
    motion = ToolMotion(3e-4, 250.0, 120.0, t_s=ts, z_m=zs)
    scene = scene_from_params(p, motion)
    from chips.scenes import transport as T
    world = T.build_world(p, p.transport, p.auger, motion)
    wm = WorldMotion(motion, world.geom.lifting_sense, p.transport.t_end)
    assert scene.has_history and scene.axial_period == wm.period
    assert np.array_equal(scene.axial_z, wm.z_m)
    # the exported auger is rpud's wall at t = 0: z_bottom + z_tool(0)
    assert scene.auger.z_bottom == pytest.approx(world.geom.z_bottom + wm.z(0.0), abs=1e-18)


@pytest.mark.skipif(not HAVE_LIGGGHTS, reason="LIGGGHTS (Debian package liggghts) not installed")
def test_liggghts_moves_the_mesh_along_the_history(tmp_path):
    """The mesh LIGGGHTS has moved after n steps is the exported one lifted by z_tool(n dt) -
    z_tool(0) (read from a mesh/stl dump; the ASCII STL's %g digits and one step of motion
    bound the comparison)."""
    scene, wm = history_scene(t_end=0.0065)
    L.export(scene, tmp_path, seg_steps=4)
    text = (tmp_path / L.DECK).read_text().replace(
        "\nrun 0\nvariable pre", "\ndump dm all mesh/stl 1000 mesh_*.stl\nrun 0\nvariable pre")
    (tmp_path / "in.check").write_text(text)
    subprocess.run(["liggghts", "-in", "in.check", "-log", "log.check"], cwd=tmp_path,
                   check=True, capture_output=True)
    v0, _ = M.read_stl(tmp_path / L.STL)
    vmax = np.abs(np.diff(wm.z_m) / np.diff(wm.t_s)).max()
    for n in (1000, 2000):
        v1, _ = M.read_stl(tmp_path / f"mesh_{n}.stl")
        dz = v1[:, :, 2].mean() - v0[:, :, 2].mean()
        want = wm.z(n * scene.dt) - wm.z(0.0)
        assert abs(want) > 5e-5
        assert abs(dz - want) < vmax * scene.dt + 1e-8
    # the run went to its end and sampled as rpud does
    back = L.read_back(tmp_path)
    assert back["t"][-1] == pytest.approx(scene.n_steps * scene.dt)
    assert np.allclose(np.diff(back["t"])[:-1], scene.sample_interval * scene.dt)
