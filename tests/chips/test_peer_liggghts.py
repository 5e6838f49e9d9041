"""LIGGGHTS-PUBLIC export of the transport scene (chips.peer, rpud export/peer liggghts).

Without LIGGGHTS: the deck defines every variable it uses and carries the scene's numbers to the
last bit, the data file round-trips the packing, the STL holds the mesh, the mesh is within its
stated distance of the analytic auger (and the measure sees a distortion), its open edges are
only where the flight meets the shaft and at the shaft's top, the reader applies rpud's ledger
rule. With LIGGGHTS (skipped otherwise): a few hundred steps of the exported default scene run,
the dump reads back, and the mesh turns and vibrates as rpud's tool does.
"""
import dataclasses
import math
import re
import shutil
import subprocess

import numpy as np
import pytest

import chips
from chips.auger import AugerGeometry
from chips.peer import PeerMaterial, PeerPair, PeerScene, read_back, scene_from_params
from chips.peer import liggghts as L
from chips.peer import mesh as M
from chips.peer import run as R

HAVE_LIGGGHTS = shutil.which("liggghts") is not None


def small_scene(**kw) -> PeerScene:
    """A hand-made scene: a short auger, 6 chips in the flute (no packing)."""
    geom = AugerGeometry(z_bottom=0.6e-3, flute_length=4.0e-3)
    r = np.array([0.2, 0.25, 0.3, 0.2, 0.35, 0.22]) * 1e-3
    z = np.array([0.3, 0.9, 1.5, 2.1, 2.9, 3.6]) * 1e-3
    th = np.linspace(0.0, 5.0, r.size)
    rho = 1.1e-3
    x = np.stack([rho * np.cos(th), rho * np.sin(th), z], 1)
    args = dict(x=x, radius=r, density=np.full(r.size, 2900.0),
                chip=PeerMaterial(1e7, 0.3, 2900.0), steel=PeerMaterial(7.9e10, 0.3, 7850.0),
                rock=PeerMaterial(1e7, 0.3, 2900.0), chip_chip=PeerPair(0.5, 0.6, 0.1),
                chip_steel=PeerPair(0.45, 0.3, 0.05), chip_rock=PeerPair(0.55, 0.8, 0.12),
                gravity=1.63, dt=2.3e-6, skin=1e-4, r_hole=1.65e-3, auger=geom,
                omega_rad_s=-12.566370614359172, amplitude_m=0.3e-3, frequency_hz=50.0,
                t_end=0.01, sample_dt=2e-3, z_exit=4.6e-3, z_d=2.0e-3, z_top=5.4e-3,
                tracked=np.array([0, 3, 5]), seed=7)
    args.update(kw)
    return PeerScene(**args)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    scene = small_scene()
    folder = tmp_path_factory.mktemp("peer")
    return scene, folder, L.export(scene, folder)


# ------------------------------------------------------------------------------ the deck
def test_deck_defines_every_variable_it_uses(exported):
    _, folder, _ = exported
    text = (folder / L.DECK).read_text()
    body = "\n".join(s.split("#")[0] if not s.lstrip().startswith("if") else s
                     for s in text.splitlines())
    defined = set(re.findall(r"^\s*variable\s+(\w+)\s+(?:index|equal|loop)", body, re.M))
    used = set(re.findall(r"\$\{(\w+)\}", body)) | set(re.findall(r"\bv_(\w+)", body))
    assert used, "the deck uses no variables: the parse found nothing"
    assert used - defined == set(), f"used but not defined: {sorted(used - defined)}"
    # every scene number a -var can override is an index variable at the top
    for name in ("t_end", "dt", "sample_dt", "gravity", "omega", "amplitude", "frequency",
                 "r_hole", "z_exit", "z_d", "skin"):
        assert re.search(rf"^variable\s+{name}\s+index\s", text, re.M), name


def test_deck_carries_the_scene_numbers_to_the_last_bit(exported):
    scene, folder, _ = exported
    v = L.deck_variables(folder / L.DECK)
    for name, value in (("t_end", scene.t_end), ("dt", scene.dt), ("omega", scene.omega_rad_s),
                        ("amplitude", scene.amplitude_m), ("gravity", scene.gravity),
                        ("G_steel", scene.steel.shear_modulus), ("z_exit", scene.z_exit)):
        assert float(v[name]) == value, name
    mu = np.array(v["mu_pairs"].split(), float).reshape(3, 3)
    # types 1 chip, 2 steel, 3 rock: chip-steel and chip-rock in row/column 1, symmetric
    assert mu[0, 1] == mu[1, 0] == scene.chip_steel.friction
    assert mu[0, 2] == mu[2, 0] == scene.chip_rock.friction
    assert mu[0, 0] == scene.chip_chip.friction
    e = np.array(v["e_pairs"].split(), float).reshape(3, 3)
    assert e[0, 2] == scene.chip_rock.restitution
    text = (folder / L.DECK).read_text()
    assert "E_steel   equal 2.0*${G_steel}*(1.0+${nu_steel})" in text
    assert "pair_style gran model hertz tangential history rolling_friction ${rolling}" in text


def test_rotation_sense_and_axial_motion_in_the_deck(exported):
    _, folder, _ = exported
    text = (folder / L.DECK).read_text()
    # LIGGGHTS turns by the right-hand rule about its axis: the axis follows sign(omega)
    assert "variable axis_z    equal (${omega}>=0)-(${omega}<0)" in text
    assert "rotate origin 0. 0. 0. axis 0. 0. ${axis_z} period $(2.0*PI/abs(v_omega))" in text
    assert "wiggle amplitude 0. 0. ${amplitude} period $(1.0/v_frequency)" in text


# ------------------------------------------------------------------------------ data file
def test_data_file_round_trips_the_packing(exported):
    scene, folder, _ = exported
    d = L.read_data(folder / L.DATA)
    assert np.array_equal(d["id"], np.arange(1, scene.n + 1))
    assert np.all(d["type"] == 1)
    assert np.array_equal(d["x"], scene.x)
    assert np.array_equal(d["radius"], scene.radius)
    assert np.array_equal(d["density"], scene.density)


# ------------------------------------------------------------------------------ the mesh
def test_stl_holds_the_mesh(exported):
    _, folder, out = exported
    mesh = out["mesh"]
    v, n = M.read_stl(folder / L.STL)
    assert v.shape == (len(mesh.triangles), 3, 3)
    assert np.allclose(v, mesh.points[mesh.triangles], rtol=0, atol=1e-15)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-8)


def test_mesh_within_its_stated_distance_of_the_analytic_auger(exported):
    scene, folder, out = exported
    mesh = out["mesh"]
    assert mesh.bound == 0.05 * scene.radius.min()
    assert 0 < mesh.deviation <= mesh.bound
    # measured again independently of the stored number, at a finer sampling (order 6)
    dev = M.deviation(mesh.points, mesh.triangles, mesh.surface_id, scene.auger, order=6)
    assert dev <= mesh.bound
    assert f"{mesh.deviation:.3g} m" in (folder / L.DECK).read_text()


def test_deviation_sees_a_coarse_or_distorted_mesh():
    geom = AugerGeometry(z_bottom=0.6e-3, flute_length=4.0e-3)
    p, t, s = M.bridge.auger_mesh(geom, 8, 2, 1e-3)
    p, t, s = M.clean(p, t, s, geom, 8)
    coarse = M.deviation(p, t, s, geom)
    # chord sag of an 8-gon of the rim: R_o (1 - cos(pi/8)) = 0.114 mm; the measure must see
    # at least that much
    assert coarse > 0.9 * geom.outer_radius * (1 - math.cos(math.pi / 8))
    p2, t2, s2 = M.bridge.auger_mesh(geom, 48, 5, 1e-3)
    p2, t2, s2 = M.clean(p2, t2, s2, geom, 48)
    base = M.deviation(p2, t2, s2, geom)
    p3 = p2.copy()
    # one vertex moved 50 um off its patch along its triangle's normal (within ~12 deg of the
    # surface normal there: max_dihedral_deg, so >= cos(12 deg) of the 50 um is off the patch)
    p3[t2[0, 0]] += 5e-5 * M.normals(p2, t2[:1])[0]
    assert M.deviation(p3, t2, s2, geom) >= 5e-5 * math.cos(math.radians(12)) > 5 * base


def test_mesh_open_edges_only_at_the_shaft():
    """Not watertight (module docstring of chips.peer.mesh): the flight's inner edge ends on
    the shaft, the shaft is open at its top, a flat end is a disc of no thickness (its rim is
    an edge) - and nowhere else. Edges held by more than 2 triangles only on the end plane
    z = z_b, where the shaft and the flight's first edge stand on the end face (when its
    vertex rings meet theirs)."""
    for tip, n_r in ((0.0, 4), (0.0, 5), (0.5e-3, 4)):
        geom = AugerGeometry(z_bottom=0.6e-3, flute_length=4.0e-3, tip_length=tip)
        p, t, s = M.bridge.auger_mesh(geom, 32, n_r, 1e-3)
        p, t, s = M.clean(p, t, s, geom, 32)
        uniq, cnt, _ = M.edges(t)
        eps = 1e-9 * geom.outer_diameter

        def where(e, r0, z0=None):
            q = p[e]
            ok = np.all(np.abs(np.hypot(q[..., 0], q[..., 1]) - r0) < eps, axis=1)
            if z0 is not None:
                ok &= np.all(np.abs(q[..., 2] - z0) < eps, axis=1)
            return ok

        assert cnt.max() <= 4
        many = p[uniq[cnt > 2]]
        assert np.all(np.abs(many[..., 2] - geom.z_bottom) < eps)
        open_ = M.boundary_edges(t)
        assert len(open_) > 0
        top = np.all(np.abs(p[open_][..., 2] - p[:, 2].max()) < eps, axis=1)
        ok = where(open_, geom.shaft_radius) | top
        if tip == 0.0:
            ok |= where(open_, geom.outer_radius, geom.z_bottom)
        assert np.all(ok)


def test_flat_end_is_one_disc():
    geom = AugerGeometry(z_bottom=0.6e-3, flute_length=4.0e-3, tip_length=0.0)
    nt = 32
    p, t, s = M.bridge.auger_mesh(geom, nt, 4, 1e-3)
    p, t, s = M.clean(p, t, s, geom, nt)
    tip = t[s == M.bridge.tip_surface_id()]
    a, b, c = (p[tip[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    # the inscribed nt-gon of the outer radius, once (the annulus drawn twice would add
    # (R_o^2 - R_s^2) pi)
    poly = 0.5 * nt * geom.outer_radius ** 2 * math.sin(2 * math.pi / nt)
    assert area == pytest.approx(poly, rel=1e-9)


def test_sphere_triangle_overlap_in_every_region():
    """chips.peer.mesh.overlaps against distances worked by hand for one right triangle
    (0,0,0)-(1,0,0)-(0,1,0) mm: above the face, beyond an edge, beyond a vertex."""
    mm = 1e-3
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float) * mm
    t = np.array([[0, 1, 2]])
    x = np.array([[0.2, 0.2, 0.1],          # over the face: distance 0.1
                  [0.5, -0.3, 0.4],         # beyond edge y = 0: sqrt(0.3^2 + 0.4^2) = 0.5
                  [1.3, -0.4, 0.0],         # beyond vertex (1, 0, 0): 0.5
                  [0.8, 0.8, 0.0]]) * mm    # beyond the hypotenuse: 0.6 / sqrt(2)
    r = np.full(4, 0.45) * mm
    ov = M.overlaps(x, r, p, t, 1.0 * mm)
    want = r - np.array([0.1, 0.5, 0.5, 0.6 / math.sqrt(2)]) * mm
    assert np.allclose(ov, want, rtol=0, atol=1e-15)


def test_deck_states_the_initial_contacts(exported):
    _, folder, _ = exported
    text = (folder / L.DECK).read_text()
    assert "# Initial state on the analytic auger:" in text
    assert "# Initial state on the mesh auger:" in text


# ------------------------------------------------------------------------------ read-back
def _write_dump(path, step, rows):
    lines = ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(len(rows)),
             "ITEM: BOX BOUNDS ff ff ff", "-1 1", "-1 1", "-1 1",
             "ITEM: ATOMS id type x y z vx vy vz radius mass"]
    lines += [" ".join(str(v) for v in (i, 1, x, y, z, 0, 0, 0, r, 1.0))
              for i, x, y, z, r in rows]
    path.write_text("\n".join(lines) + "\n")


def test_reader_applies_rpuds_ledger_rule(tmp_path):
    (tmp_path / L.DUMP_DIR).mkdir()
    r = 1e-4
    mass = np.array([1.0, 2.0, 3.0, 4.0])
    z_d, z_exit, r_hole = 2e-3, 5e-3, 1.6e-3
    # chip 1 rises above z_exit at step 20 and is deleted; chip 2 sits above z_d; chip 3 is
    # lost from the box after step 10 (a leak); chip 4 leaves through the wall at step 20
    snaps = {0: [(1, 1e-3, 0, 1e-3, r), (2, 0, 1e-3, 3e-3, r), (3, -1e-3, 0, 1e-3, r),
                 (4, 0, -1e-3, 1e-3, r)],
             10: [(1, 1e-3, 0, 4e-3, r), (2, 0, 1e-3, 3e-3, r), (3, -1e-3, 0, 1e-3, r),
                  (4, 0, -1e-3, 1e-3, r)],
             20: [(1, 1e-3, 0, 6e-3, r), (2, 0, 1e-3, 3e-3, r), (4, 0, -1.8e-3, 1e-3, r)],
             30: [(2, 0, 1e-3, 1e-3, r), (4, 0, -1e-3, 1e-3, r)]}
    for step, rows in snaps.items():
        _write_dump(tmp_path / L.DUMP_DIR / f"chips_{step}.dump", step, rows)
    out = L.peer_series(L.read_dumps(tmp_path), mass, 1e-3, z_d, z_exit, r_hole, [0, 3])
    assert np.allclose(out["t"], [0, 0.01, 0.02, 0.03])
    m = mass.sum()
    # t=0: chip 2 above z_d; 0.01: 1 and 2; 0.02: 1 left above (counts), 2 above, 3 and 4
    # leaks; 0.03: 1 still counts, 2 has dropped below z_d
    assert np.allclose(out["k_re"], [2 / m, 3 / m, 3 / m, 1 / m])
    assert list(out["n_in"]) == [4, 4, 1, 1]
    assert list(out["leaks"]) == [0, 0, 2, 2]
    assert out["mean_z"][2] == pytest.approx(3e-3)
    assert out["traj"].shape == (4, 2, 3)
    assert np.isnan(out["traj"][2, 1]).all() and out["traj"][1, 0, 2] == 4e-3
    paths = R.write_outputs(tmp_path, out)
    back = np.genfromtxt(paths[0], delimiter=",", names=True)
    assert np.array_equal(back["K_re"], out["k_re"])      # %.10g of fractions with m = 10
    tr = np.genfromtxt(paths[2], delimiter=",", names=True)
    assert tr.size == 4 * 2 and tr["chip"][1] == 3 and tr["z_m"][2] == 4e-3


# ------------------------------------------------------------------------------ refusals
def test_refuses_clumps_and_bonded():
    p = chips.Params()
    for fid in ("clumps", "bonded"):
        q = dataclasses.replace(p, transport=dataclasses.replace(p.transport, fidelity=fid))
        with pytest.raises(ValueError, match="chips.transport.fidelity"):
            scene_from_params(q)


def test_cli_parses_and_leaves_other_commands_alone():
    from rpud import peer
    from rpud.cli import build_parser
    a = build_parser().parse_args(["export", "liggghts", "--preset", "fast", "--out", "d"])
    assert (a.command, a.export_what, a.preset) == ("export", "liggghts", "fast")
    a = build_parser().parse_args(["peer", "liggghts", "d", "--ranks", "2", "--var", "t_end",
                                   "1e-3"])
    assert a.ranks == 2 and a.var == [["t_end", "1e-3"]]
    assert peer.dispatch(build_parser().parse_args(["stages"])) is None
    assert R.command(2, {"t_end": 1e-3})[:3] == ["mpirun", "-np", "2"]
    assert R.command(1)[0] == "liggghts"


# ------------------------------------------------------------------------------ LIGGGHTS
@pytest.fixture(scope="module")
def default_export(tmp_path_factory):
    from rpud.config import resolve
    from rpud.stages import available, params_classes, presets
    st = available()
    params = resolve(params_classes(st), preset="fast",
                     stage_presets=presets(st)).sections["chips"]
    scene = scene_from_params(params)
    folder = tmp_path_factory.mktemp("peer_default")
    L.export(scene, folder)
    return scene, folder


@pytest.mark.skipif(not HAVE_LIGGGHTS, reason="LIGGGHTS (Debian package liggghts) not installed")
def test_default_scene_runs_and_reads_back(default_export):
    scene, folder = default_export
    n = 880
    over = {"t_end": repr(n * scene.dt), "sample_dt": repr(430 * scene.dt)}
    info = R.run_liggghts(folder, 1, over)
    assert info["steps"] in (n, n + 1)      # ceil(t_end / dt) of a rounded product
    series = read_back(folder, over)
    # samples every 430 steps and at the end (as rpud's sampler)
    assert np.allclose(series["t"], np.r_[0, 430, 860, info["steps"]] * scene.dt, rtol=1e-12)
    assert list(series["n_in"]) == [scene.n] * 4
    # the t = 0 dump is the exported packing (dump format %.12g: 1e-12 relative)
    step, d = L.read_dump(folder / L.DUMP_DIR / "chips_0.dump")
    assert step == 0
    x = np.stack([d["x"], d["y"], d["z"]], 1)
    assert np.abs(x - scene.x).max() < 1e-14
    assert np.allclose(d["mass"], scene.mass, rtol=1e-11)
    assert series["mean_z"][0] == pytest.approx(scene.x[:, 2].mean(), rel=1e-12)
    # 2 ms: the tool rises by A sin(2 pi f t) = 0.18 mm and its flight faces lift the chips
    # resting on them (most of the bed; lunar gravity pulls the others down by only
    # g t^2 / 2 = 3 um): the mean height rises by a good part of the lift, never more
    # (measured: 0.15 mm in LIGGGHTS and rpud alike from the same packing)
    lift = scene.amplitude_m * math.sin(2 * math.pi * scene.frequency_hz * series["t"][-1])
    rise = series["mean_z"][-1] - series["mean_z"][0]
    assert 0.25 * lift < rise < lift
    # nothing flies: the fastest chip stays near the tool's peak speed A 2 pi f = 0.094 m/s
    # (measured 0.18 m/s; 2.4 m/s with the helicoid merged into one surface by a mesh
    # curvature of 18.7 deg - chips/peer/liggghts.py CURVATURE)
    _, d = L.read_dump(sorted((folder / L.DUMP_DIR).glob("chips_*.dump"),
                              key=lambda f: int(f.stem.split("_")[1]))[-1])
    v = np.sqrt(d["vx"] ** 2 + d["vy"] ** 2 + d["vz"] ** 2)
    assert v.max() < 3 * scene.amplitude_m * 2 * math.pi * scene.frequency_hz


@pytest.mark.skipif(not HAVE_LIGGGHTS, reason="LIGGGHTS (Debian package liggghts) not installed")
def test_mesh_turns_and_vibrates_as_rpuds_tool(default_export):
    """The mesh LIGGGHTS has moved after n steps is the exported one turned by Omega t about +z
    (counter-clockwise for Omega > 0) and lifted by A sin(2 pi f t) - checked with a fast
    motion that turns 0.7 rad, against the opposite sense."""
    scene, folder = default_export
    text = (folder / L.DECK).read_text().replace("\nrun 0\n",
                                                 "\ndump dm all mesh/stl 300 mesh_*.stl\nrun 0\n")
    (folder / "in.check").write_text(text)
    omega, amp, f = 1000.0, 1e-3, 200.0
    cmd = ["liggghts", "-in", "in.check", "-log", "log.check", "-var", "t_end",
           repr(300 * scene.dt), "-var", "sample_dt", repr(100 * scene.dt), "-var", "omega",
           repr(omega), "-var", "amplitude", repr(amp), "-var", "frequency", repr(f)]
    subprocess.run(cmd, cwd=folder, check=True, capture_output=True)
    v0, _ = M.read_stl(folder / L.STL)
    v1, _ = M.read_stl(folder / "mesh_300.stl")
    t = 300 * scene.dt
    p0 = v0.reshape(-1, 3)
    p1 = v1.reshape(-1, 3)

    def moved(ang, dz):
        c, s = math.cos(ang), math.sin(ang)
        return np.stack([c * p0[:, 0] - s * p0[:, 1], s * p0[:, 0] + c * p0[:, 1],
                         p0[:, 2] + dz], 1)

    from scipy.spatial import cKDTree
    tree = cKDTree(p1)
    dz = amp * math.sin(2 * math.pi * f * t)
    # the motion of one step (omega dt R_o ~ 3.5 um, A 2 pi f dt ~ 3 um) bounds the timing
    # difference of the mesh update; each moved vertex is compared with the nearest dumped one
    step_motion = omega * scene.dt * scene.auger.outer_radius + amp * 2 * math.pi * f * scene.dt
    assert tree.query(moved(omega * t, dz))[0].max() < step_motion
    assert tree.query(moved(-omega * t, dz))[0].max() > 100 * step_motion
