"""The transport scene as a LIGGGHTS-PUBLIC 3.8 deck (export), and its dumps read back.

`export(scene, folder)` writes into folder:
- `in.transport`: the deck; every scene number is a `variable NAME index VALUE` at the top, so
  `liggghts -var NAME VALUE` overrides it (e.g. `-var t_end 1e-3` for a short run);
- `chips.data`: the packed charge (read_data, atom_style granular: id type diameter density
  x y z; type 1 = chip material, at rest);
- `auger.stl`: the auger (chips.peer.mesh; ASCII STL, world frame at t = 0), its measured
  distance from the analytic auger in a comment of the deck;
- `dump/`: where the deck writes one snapshot per K_re sample
  (`chips_<step>.dump`: id type x y z vx vy vz radius mass).

The scene as LIGGGHTS sees it (chips/scenes/transport.py is the reference):
- atom types = rpud's pair-table materials + 1: 1 chip, 2 auger steel, 3 borehole rock;
  youngsModulus E = 2 G (1 + nu) of rpud's shear modulus; restitution, friction and rolling
  friction `peratomtypepair` (the pairs steel-steel, steel-rock, rock-rock never meet; they get
  the chip-chip values to satisfy the 3 x 3 table);
- `pair_style gran model hertz tangential history rolling_friction <rolling>` and the same
  model on every wall: the auger mesh (`fix mesh/surface` + `fix wall/gran ... mesh`), the
  borehole wall `zcylinder r_hole 0 0` and the hole bottom `zplane 0` (rock);
- the tool motion: `fix move/mesh rotate` about the z axis through the origin with the period
  2 pi / |Omega|, the axis along sign(Omega) e_z (LIGGGHTS turns by the right-hand rule about
  the axis, i.e. counter-clockwise about +z for axis +z: rpud's Omega > 0), then `wiggle` with
  amplitude (0, 0, A) and period 1/f (z_tool = A sin(2 pi f t), rpud's sinusoid); the sampled
  impact-stage history instead as `linear/variable` with a tabulated velocity, one `run` per
  velocity segment (chips/peer/axial.py: `axial_vz.txt`, `axial_ns.txt`);
- the run: ceil(t_end/dt) steps, in chunks of the K_re sample interval round(sample_dt/dt)
  (rpud's counts); a dump at each sample and at the end, then chips whose centre is above the
  exit height are deleted (rpud parks them at its sample: they have left the flute). Chips
  that leave the box otherwise are lost (`thermo_modify lost ignore`); the reader counts them
  as rpud counts a leak;
- the mesh `curvature` is LIGGGHTS' default (`CURVATURE`: a larger one broke the scene).

`read_dumps(folder)` and `peer_series(...)` turn the dumps into t, K_re(t) (rpud's ledger rule,
chips.metrics.DischargeLedger), the mean height of the chips in the borehole and the tracked
chips' trajectories.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from . import axial as AX
from . import mesh as M
from .scene import PeerScene

DECK = "in.transport"
DATA = "chips.data"
STL = "auger.stl"
DUMP_DIR = "dump"
META = "peer_scene.json"
ROLLING = {"epsd2": "epsd2", "cdt": "cdt", "off": "off"}
#: `fix mesh/surface ... curvature` (deg): LIGGGHTS' default. Neighbour triangles closer than
#: this are "coplanar": one contact among them, history handed on. Raised above the largest
#: angle inside one analytic patch (12.5 deg at n_theta 48, with curvature_tolerant yes), so
#: that the helicoid counts as one smooth surface, the fast default scene went wrong at once:
#: chips at 2.4 m/s after 2 ms (tool 0.094 m/s), mean height +0.34 mm; with the default the
#: first 3 ms follow rpud from the same packing to 3 um in mean height (1.909/1.986/2.058 mm
#: vs rpud 1.909/1.988/2.061 mm at 1/2/3 ms), fastest chip 0.18 m/s.
CURVATURE = 0.256235


def _g(v: float) -> str:
    """Shortest text that reads back to the same double."""
    return repr(float(v))


def write_data(path, scene: PeerScene, box) -> Path:
    """The packed charge as a read_data file (atom_style granular)."""
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = box
    lines = [f"LIGGGHTS data file: rpud transport scene, packed charge (seed {scene.seed})", "",
             f"{scene.n} atoms", "3 atom types", "",
             f"{_g(xlo)} {_g(xhi)} xlo xhi", f"{_g(ylo)} {_g(yhi)} ylo yhi",
             f"{_g(zlo)} {_g(zhi)} zlo zhi", "", "Atoms", ""]
    for i in range(scene.n):
        x = scene.x[i]
        lines.append(f"{i + 1} 1 {_g(2.0 * scene.radius[i])} {_g(scene.density[i])} "
                     f"{_g(x[0])} {_g(x[1])} {_g(x[2])}")
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


def read_data(path) -> dict:
    """ids, types, radius, density, x of a data file written by `write_data`."""
    text = Path(path).read_text().splitlines()
    k = next(i for i, s in enumerate(text) if s.strip().split("#")[0].strip() == "Atoms")
    rows = [s.split() for s in text[k + 1:] if s.strip()]
    a = np.array(rows, dtype=float)
    order = np.argsort(a[:, 0])
    a = a[order]
    return {"id": a[:, 0].astype(np.int64), "type": a[:, 1].astype(np.int64),
            "radius": 0.5 * a[:, 2], "density": a[:, 3], "x": a[:, 4:7]}


def _box(scene: PeerScene, mesh_top: float):
    """Simulation box: the borehole plus a chip diameter around it, from a chip diameter below
    the hole bottom to a chip diameter above the mesh at the tool's highest position."""
    d = 2.0 * float(scene.radius.max())
    r = scene.r_hole + d
    return (-r, r), (-r, r), (-d, mesh_top + scene.axial_max + d)


def _pairs(scene: PeerScene, key: str) -> str:
    """The 3 x 3 peratomtypepair table of one pair property (row-major, types 1..3)."""
    cc, cs, cr = (getattr(p, key) for p in (scene.chip_chip, scene.chip_steel, scene.chip_rock))
    tab = [[cc, cs, cr], [cs, cc, cc], [cr, cc, cc]]
    return " ".join(_g(v) for row in tab for v in row)


def scene_variables(scene: PeerScene, mesh: M.PeerMesh, box) -> list[tuple[str, str, str]]:
    """(name, value, comment) of every index variable at the top of the deck."""
    ch, st, ro = scene.materials
    return [
        ("t_end", _g(scene.t_end), "simulated time (s)"),
        ("dt", _g(scene.dt), "time step (s), rpud's: dt_fraction x Rayleigh time of the "
         "smallest chip"),
        ("sample_dt", _g(scene.sample_dt), "K_re sample / dump interval (s)"),
        ("skin", _g(scene.skin), "neighbour skin (m)"),
        ("gravity", _g(scene.gravity), "gravity along -z (m/s^2)"),
        ("r_hole", _g(scene.r_hole), "borehole radius (m); hole bottom at z = 0"),
        ("z_exit", _g(scene.z_exit), "chips above this height have left the flute (m)"),
        ("z_d", _g(scene.z_d), "discharge height of K_re (m; read back by rpud peer)"),
        ("omega", _g(scene.omega_rad_s), "tool angular velocity about +z (rad/s, > 0 "
         "counter-clockwise seen from +z; rpud's lifting sense applied)"),
        ("amplitude", _g(scene.amplitude_m), "axial sinusoid amplitude A (m)"),
        ("frequency", _g(scene.frequency_hz), "axial sinusoid frequency f (Hz)"),
        ("G_chip", _g(ch.shear_modulus), "chip shear modulus (Pa)"),
        ("nu_chip", _g(ch.poisson_ratio), "chip Poisson ratio"),
        ("G_steel", _g(st.shear_modulus), "auger steel shear modulus (Pa)"),
        ("nu_steel", _g(st.poisson_ratio), "auger steel Poisson ratio"),
        ("G_rock", _g(ro.shear_modulus), "borehole rock shear modulus (Pa)"),
        ("nu_rock", _g(ro.poisson_ratio), "borehole rock Poisson ratio"),
        ("e_pairs", f'"{_pairs(scene, "restitution")}"', "restitution, types 1 chip 2 steel "
         "3 rock, row-major 3 x 3"),
        ("mu_pairs", f'"{_pairs(scene, "friction")}"', "sliding friction, 3 x 3"),
        ("mur_pairs", f'"{_pairs(scene, "rolling_friction")}"', "rolling friction, 3 x 3"),
        ("rolling", ROLLING[scene.rolling], "rolling friction model"),
        ("curvature", _g(CURVATURE), "mesh: neighbour triangles closer than this angle "
         "(deg) are one surface (LIGGGHTS' default; see chips/peer/liggghts.py CURVATURE)"),
        ("data_file", DATA, "packed charge"), ("stl_file", STL, "auger mesh"),
        ("dump_dir", DUMP_DIR, "dump folder (must exist)"),
    ] + ([("vz_file", AX.VZ_FILE, "sampled tool history: axial velocity per segment (m/s)"),
          ("ns_file", AX.NS_FILE, "sampled tool history: steps per segment")]
         if scene.has_history else [])


BODY = """
# ---- derived ---------------------------------------------------------------
variable E_chip    equal 2.0*${G_chip}*(1.0+${nu_chip})
variable E_steel   equal 2.0*${G_steel}*(1.0+${nu_steel})
variable E_rock    equal 2.0*${G_rock}*(1.0+${nu_rock})
variable nsteps    equal ceil(${t_end}/${dt})
variable nsample   equal round(${sample_dt}/${dt})
variable nchunks   equal floor(${nsteps}/${nsample})
variable nrest     equal ${nsteps}-${nchunks}*${nsample}

# ---- box and chips -----------------------------------------------------------
atom_style      granular
atom_modify     map array
boundary        f f f
newton          off
communicate     single vel yes
units           si
hard_particles  yes
processors      * * 1
read_data       ${data_file}
neighbor        ${skin} bin
neigh_modify    delay 0

# ---- materials and contact law --------------------------------------------------
fix m1 all property/global youngsModulus peratomtype ${E_chip} ${E_steel} ${E_rock}
fix m2 all property/global poissonsRatio peratomtype ${nu_chip} ${nu_steel} ${nu_rock}
fix m3 all property/global coefficientRestitution peratomtypepair 3 ${e_pairs}
fix m4 all property/global coefficientFriction peratomtypepair 3 ${mu_pairs}
fix m5 all property/global coefficientRollingFriction peratomtypepair 3 ${mur_pairs}
pair_style gran model hertz tangential history rolling_friction ${rolling}
pair_coeff * *
timestep        ${dt}

# ---- walls: the auger (steel, type 2), borehole wall and hole bottom (rock, type 3) -----
fix auger all mesh/surface file ${stl_file} type 2 curvature ${curvature}
fix wauger all wall/gran model hertz tangential history rolling_friction ${rolling} mesh n_meshes 1 meshes auger
fix whole all wall/gran model hertz tangential history rolling_friction ${rolling} primitive type 3 zcylinder ${r_hole} 0.0 0.0
fix wbottom all wall/gran model hertz tangential history rolling_friction ${rolling} primitive type 3 zplane 0.0

"""

#: the tool motion of a sinusoid deck
MOTION = """
# ---- tool motion: rotation about the z axis (sense of omega), then the axial sinusoid -------
variable axis_z    equal (${omega}>=0)-(${omega}<0)
if "${omega} != 0" then "fix spin all move/mesh mesh auger rotate origin 0. 0. 0. axis 0. 0. ${axis_z} period $(2.0*PI/abs(v_omega))"
if "${amplitude} != 0 && ${frequency} > 0" then "fix vib all move/mesh mesh auger wiggle amplitude 0. 0. ${amplitude} period $(1.0/v_frequency)"

"""

#: integration and output (both decks)
OUTPUT = """
fix integr all nve/sphere
fix grav all gravity ${gravity} vector 0.0 0.0 -1.0

# ---- output: a dump at every K_re sample ---------------------------------------------
region exit block INF INF INF INF ${z_exit} INF units box
thermo_style    custom step atoms ke
thermo          ${nsample}
thermo_modify   lost ignore norm no
dump dchips all custom ${nsample} ${dump_dir}/chips_*.dump id type x y z vx vy vz radius mass
dump_modify dchips sort id format "%d %d %.12g %.12g %.12g %.12g %.12g %.12g %.12g %.12g"

print "PEER N=$(count(all)) dt=${dt} nsteps=${nsteps} nsample=${nsample} nchunks=${nchunks}"

"""

#: the run of a sinusoid deck
RUN = """
# ---- run: sample, then remove the chips that left the flute (rpud parks them) ------------
run 0
if "${nchunks} < 1" then "jump SELF rest"
label chunk
variable k loop ${nchunks}
run ${nsample} post no
delete_atoms region exit compress no
next k
jump SELF chunk
label rest
if "${nrest} > 0" then "jump SELF last"
print "PEER done"
jump SELF end
# the last sample at the end of the run (rpud samples there too when nsteps is not a
# multiple of the sample interval)
label last
run ${nrest} post no
"""

#: the end of every deck, after its `label last`: the final sample dump (the format
#: `read_dump` reads) and the done mark
LAST_DUMP = """undump dchips
dump dlast all custom 1 ${dump_dir}/chips_*.dump id type x y z vx vy vz radius mass
dump_modify dlast sort id format "%d %d %.12g %.12g %.12g %.12g %.12g %.12g %.12g %.12g"
run 0
print "PEER done"
label end
"""


def deck_text(scene: PeerScene, mesh: M.PeerMesh, box, contact=None, axial=None) -> str:
    """The deck; `axial` = {"segments", "seg_steps", "deviation"} of a history deck."""
    g = scene.auger
    head = [
        "# rpud transport scene for LIGGGHTS-PUBLIC 3.8 (written by `rpud export liggghts`;",
        "# run in this folder: liggghts -in in.transport, or mpirun -np N liggghts -in "
        "in.transport).",
        "# Reference: chips/scenes/transport.py; the export: chips/peer/liggghts.py.",
        f"# Charge: {scene.n} spheres (packing seed {scene.seed}), radii "
        f"{scene.radius.min():.4g}..{scene.radius.max():.4g} m, mass "
        f"{scene.mass.sum():.6g} kg.",
        f"# Auger: shaft {g.shaft_diameter:g} m, outer {g.outer_diameter:g} m, flight "
        f"{g.flight_thickness:g} m, lift {g.lift_angle_deg:g} deg, flute {g.flute_length:g} m "
        f"from z_b = {g.z_bottom:.6g} m, handedness {g.handedness:+d}, tip {g.tip_length:g} m.",
        f"# auger.stl: {len(mesh.triangles)} triangles (n_theta {mesh.n_theta}, n_r "
        f"{mesh.n_r}); largest distance from the analytic auger {mesh.deviation:.3g} m = "
        f"{mesh.deviation / scene.radius.min() * 100:.2f} % of the smallest chip radius (bound "
        f"{mesh.bound:.3g} m = {mesh.bound / scene.radius.min() * 100:.3g} %), measured at 15 "
        "points per triangle",
        "#   against chips.auger.closest_on_feature of the triangle's own patch. Not "
        "watertight: the flight's inner edge ends on the shaft, the shaft is open at its top.",
        "# Materials: type 1 chip, 2 auger steel, 3 borehole rock; E = 2 G (1 + nu).",
    ]
    for k, ov in (contact or {}).items():
        head.append(f"# Initial state on the {k} auger: {int((ov > 0).sum())} chips touch it, "
                    f"deepest overlap {max(float(ov.max()), 0.0):.3g} m")
    if axial is not None:
        head += [f"# Tool axial motion: the sampled history as {axial['segments']} velocity "
                 f"segments of ~{axial['seg_steps']} steps (chips/peer/axial.py; fixed sample "
                 "interval - do not -var sample_dt);",
                 f"#   largest distance from rpud's z_tool over every step: "
                 f"{axial['deviation']:.3g} m (exact at segment ends)."]
    head += [f"# note: {n}" for n in scene.notes]
    head.append("")
    width = 12
    for name, value, comment in scene_variables(scene, mesh, box):
        c = f"  # {comment}" if comment else ""
        head.append(f"variable {name:<{width}s} index {value}{c}")
    motion, run = (AX.MOTION, AX.RUN) if scene.has_history else (MOTION, RUN)
    return "\n".join(head) + "\n" + BODY + motion + OUTPUT + run + LAST_DUMP


def export(scene: PeerScene, folder, fraction: float = 0.05, seg_steps: int | None = None
           ) -> dict:
    """Write the deck, data file and mesh into `folder` (module docstring); returns the paths
    and the mesh numbers. A sampled tool history is written as velocity segments of ~seg_steps
    steps (chips.peer.axial; default: its sample spacing)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / DUMP_DIR).mkdir(exist_ok=True)
    for old in (folder / DUMP_DIR).glob("chips_*.dump"):
        old.unlink()
    mesh = M.peer_mesh(scene.auger, float(scene.radius.min()), M.shaft_above(scene), fraction)
    box = _box(scene, float(mesh.points[:, 2].max()))
    d_max = 2.0 * float(scene.radius.max())
    contact = {"analytic": M.bridge.analytic_overlaps(scene.x, scene.radius, scene.auger),
               "mesh": M.overlaps(scene.x, scene.radius, mesh.points, mesh.triangles, d_max)}
    lo, hi = np.array([b[0] for b in box]), np.array([b[1] for b in box])
    if np.any(scene.x - scene.radius[:, None] < lo) or np.any(scene.x + scene.radius[:, None]
                                                             > hi):
        raise ValueError("export: a chip lies outside the simulation box")
    paths = {"deck": folder / DECK, "data": write_data(folder / DATA, scene, box),
             "stl": M.write_stl(folder / STL, mesh.points, mesh.triangles)}
    axial = None
    if scene.has_history:
        seg = seg_steps or AX.default_seg_steps(scene)
        steps, v = AX.segments(scene, seg)
        paths["vz"], paths["ns"] = AX.write_tables(folder, steps, v)
        axial = {"segments": int(steps.size), "seg_steps": int(seg),
                 "deviation": AX.deviation(scene, steps, v)}
    paths["deck"].write_text(deck_text(scene, mesh, box, contact, axial))
    meta = {"n_chips": scene.n, "tracked": scene.tracked.tolist(), "dt": scene.dt,
            "z_d": scene.z_d, "z_exit": scene.z_exit, "r_hole": scene.r_hole,
            "mesh": {"triangles": int(len(mesh.triangles)), "n_theta": mesh.n_theta,
                     "n_r": mesh.n_r, "deviation_m": mesh.deviation, "bound_m": mesh.bound,
                     "max_dihedral_deg": mesh.max_dihedral_deg},
            "initial_contacts": {k: {"chips": int((ov > 0).sum()),
                                     "max_overlap_m": max(float(ov.max()), 0.0)}
                                 for k, ov in contact.items()},
            "axial": axial, "notes": list(scene.notes)}
    (folder / META).write_text(json.dumps(meta, indent=1))
    paths["meta"] = folder / META
    return {"paths": paths, "mesh": mesh, "box": box}


# ------------------------------------------------------------------------------ read back
_VAR = re.compile(r"^\s*variable\s+(\w+)\s+index\s+(\"[^\"]*\"|\S+)")


def deck_variables(path) -> dict:
    """{name: text} of the deck's `variable NAME index VALUE` lines."""
    out = {}
    for line in Path(path).read_text().splitlines():
        m = _VAR.match(line)
        if m:
            out[m.group(1)] = m.group(2).strip('"')
    return out


def read_dump(path) -> tuple[int, dict]:
    """(timestep, {column: array}) of one LAMMPS custom dump snapshot, sorted by id."""
    lines = Path(path).read_text().splitlines()
    step = int(lines[lines.index("ITEM: TIMESTEP") + 1])
    k = next(i for i, s in enumerate(lines) if s.startswith("ITEM: ATOMS"))
    cols = lines[k].split()[2:]
    rows = [s.split() for s in lines[k + 1:] if s.strip()]
    a = np.array(rows, dtype=float).reshape(-1, len(cols))
    d = {c: a[:, j] for j, c in enumerate(cols)}
    order = np.argsort(d["id"])
    d = {c: v[order] for c, v in d.items()}
    d["id"] = d["id"].astype(np.int64)
    return step, d


def read_dumps(folder) -> list[tuple[int, dict]]:
    """Every snapshot of folder/dump, in time order."""
    files = sorted(Path(folder, DUMP_DIR).glob("chips_*.dump"))
    snaps = [read_dump(f) for f in files]
    return sorted(snaps, key=lambda s: s[0])


def peer_series(snaps, mass, dt: float, z_d: float, z_exit: float, r_hole: float,
                tracked=()) -> dict:
    """t, K_re(t), mean height, chips in the borehole and tracked trajectories from the dumps.

    The ledger rule of rpud's transport sampler (chips/scenes/transport.py `_Sampler`), with
    chips.metrics.DischargeLedger: at each sample a chip whose centre is above z_exit has left
    the flute (recorded at its height: above z_d); a chip outside the borehole (rho > r_hole +
    r/2 or z < -r/2) or missing from the dump without having left is a leak (recorded below
    z_d). Chips are numbered by data-file id - 1 (the index of the PeerScene)."""
    from chips.metrics import DischargeLedger   # chips' own ledger (its K_re, its rules)
    mass = np.asarray(mass, float)
    n = mass.size
    ledger = DischargeLedger(mass, z_d)
    tracked = np.asarray(tracked, dtype=np.int64)
    out = {k: [] for k in ("t", "k_re", "mean_z", "n_in", "leaks")}
    traj = []
    leaks = 0
    for step, d in snaps:
        t = step * dt
        idx = d["id"] - 1
        x = np.full((n, 3), np.nan)
        r = np.full(n, np.nan)
        x[idx] = np.stack([d["x"], d["y"], d["z"]], 1)
        r[idx] = d["radius"]
        seen = np.zeros(n, bool)
        seen[idx] = True
        live = ~ledger.left
        rho = np.hypot(x[:, 0], x[:, 1])
        up = live & seen & (x[:, 2] > z_exit)
        leak = live & ~up & (~seen | (rho > r_hole + 0.5 * r) | (x[:, 2] < -0.5 * r))
        if up.any():
            ledger.record_exit(t, np.flatnonzero(up), x[up, 2])
        if leak.any():
            zl = np.where(seen[leak], x[leak, 2], z_d - 1.0)
            ledger.record_exit(t, np.flatnonzero(leak), np.minimum(zl, z_d - 1.0))
            leaks += int(leak.sum())
        inside = ~ledger.left
        z = np.where(inside, x[:, 2], np.nan)
        out["t"].append(t)
        out["k_re"].append(ledger.k_re(z))
        out["mean_z"].append(float(np.mean(x[inside, 2])) if inside.any() else math.nan)
        out["n_in"].append(int(inside.sum()))
        out["leaks"].append(leaks)
        traj.append(np.where(inside[tracked, None], x[tracked], np.nan))
    res = {k: np.asarray(v) for k, v in out.items()}
    res["traj"] = np.asarray(traj, float).reshape(len(traj), tracked.size, 3)
    res["tracked"] = tracked
    return res


def read_back(folder, overrides: dict | None = None) -> dict:
    """The peer series of an exported, run folder (`peer_series` with the deck's numbers and
    the initial masses of its data file; `overrides`: the -var values the run used)."""
    folder = Path(folder)
    v = deck_variables(folder / DECK)
    v.update({k: str(val) for k, val in (overrides or {}).items()})
    data = read_data(folder / v.get("data_file", DATA))
    mass = data["density"] * 4.0 / 3.0 * math.pi * data["radius"] ** 3
    meta = json.loads((folder / META).read_text()) if (folder / META).is_file() else {}
    return peer_series(read_dumps(folder), mass, float(v["dt"]), float(v["z_d"]),
                       float(v["z_exit"]), float(v["r_hole"]), meta.get("tracked", ()))
