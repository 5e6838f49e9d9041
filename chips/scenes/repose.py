"""Scene `repose`: chips poured onto a plate; the heap's angle of repose (lifting-cylinder test).

Pour (the lifting-cylinder method, e.g. Zhou et al. 2002, Powder Technol. 125:45): the chips
(diameters from the scene's PSD, packing seed `chips.seed`) are placed without overlap
(`chips.packing.insert_spheres`, no auger) in a vertical tube of radius `tube_radius` standing
on the plate, from `pour_height` up; they rain down under gravity and settle inside the tube
(phase 1, until the fastest chip is slower than `v_stop`). Then the tube is removed at once
(phase 2: the same chips at rest, without the tube wall; the contact history starts afresh)
and the column collapses into a heap that comes to rest (v_stop, or t_max). The plate (z = 0)
is rough: sliding friction `plate_friction`, rolling friction `plate_rolling_friction` (high:
with the borehole rock's 0.1 the bottom chips roll away on the plate, the heap's base spreads
and the heap ends flat whatever the chip-chip friction - measured below 2 deg); the tube wall
has the chip-steel pair; chip-chip contacts `chips.chip_chip`.
A free fall from a tall column onto the plate was tried first and rejected: the chips arrive at
0.5-0.6 m/s and spread as a single layer over tens of millimetres (angle < 2 deg) - the test must
build the heap slowly, as a real funnel pour does.

(The tube is lifted at `lift_speed` between the two phases unless lift_speed = 0.)

Chips (`shape`): spheres with rolling friction, or rigid three-sphere clumps as in the
transport scene (`chips.clumps.three_sphere_clump`: union-volume mass and inertia, d_eq from
the PSD; `chips.clump_engine.ClumpSimulation`); a clump's bounding sphere is inserted, with a
uniformly random orientation. The settling test uses the chips' centre speeds (a clump's spin
about its contact normal is undamped: the contact law has no twisting resistance).
Rough base (`base_cover` > 0): one layer of glued chips (PSD spheres, fixed) on the plate.

Symmetry domain (`domain` = "half" | "quarter"): only the wedge y >= 0, or x, y >= 0, of the
tube and heap is simulated, between mirror planes through the axis (`mirror_planes`; the
chip-plane pair `mirror_interaction`: frictionless, as a chip's contact with its own mirror
image is), and the heap is unfolded by its mirror images for the fit (`unfold`). The angle of
a heap of 2 or 4 times n_chips for the cost of n_chips - the angle grows with the heap's size
(docs/chips_transport.md s5), so this is how a calibration affords a big heap.

Angle: `chips.repose.repose_angle` in radial mode about the plate centre (x = y = 0): the
profile of the highest tops per bin of signed radius, a robust line on each flank in the 15-85 %
height band, the mean of both sides with its uncertainty (docs/chips_particles.md s6); heights
from the plate, or from the mean top of the glued layer. Measured angles and why they stay
below 41.5 deg: docs/chips_transport.md s5.

Checkpoint/resume of a pour (`pour(checkpoint=...)`): the pour is a state machine of engine runs
(fill -> lift -> collapse -> done) whose state and engine are saved between two runs. The
friction calibration that pours many heaps is the driver above this scene,
`chips.calibrate_repose`.
"""
from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np


from .. import clump_engine as CE
from .. import clumps as C
from .. import packing as PK
from .. import psd as P
from .. import repose as RP
from ..engine import Simulation, Watchdog
from ..kernels.walls import CY_COLS, PL_COLS
from ..materials import Interaction, pair_table
from ..timestep import check_dt, rayleigh_time, time_step_limits
from ..params import DOMAINS, Repose
from ..sink import Sink



def _diameters(sec, n, rng):
    return P.chip_diameters(sec, n, rng)


class _Chips:
    """The poured chips: spheres (body = sphere) or rigid clumps (bodies and their spheres)."""

    def __init__(self, shape, x, r, mass, quat=None, inertia=None, owner=None, offsets=None,
                 radius=None, template=None):
        self.shape, self.x, self.r, self.mass = shape, x, r, mass
        self.quat, self.inertia, self.owner, self.offsets = quat, inertia, owner, offsets
        self.radius, self.template = radius, template
        self.xb, self.rb = np.zeros((0, 3)), np.zeros(0)   # glued base spheres (fixed)
        self.density = float(mass[0] / (np.pi / 6 * (2 * r[0]) ** 3)) if len(r) else 0.0

    @property
    def nb_base(self):
        return self.rb.size

    @property
    def sphere_radius(self):
        return self.r if self.shape == "spheres" else self.radius

    @property
    def sphere_mass(self):
        """Contact mass of each sphere (clumps: the share of the body, as the engine uses)."""
        if self.shape == "spheres":
            return self.mass
        return CE.sphere_share_mass(self.mass, self.owner, self.radius)


def _charge(params, sec, rng) -> tuple[_Chips, float]:
    """Chips drawn from the PSD and inserted without overlap into the tube (module docstring).
    Clumps: each chip's bounding sphere is inserted, with a random orientation; the column
    height is set by the bounding-sphere volume. Returns the chips and the column height."""
    d = np.sort(_diameters(sec, sec.n_chips, rng))[::-1]
    rho = params.chip.density
    if sec.shape == "spheres":
        scale, tpl = 1.0, None
    else:
        tpl = C.three_sphere_clump(1.0e-3, sec.clump_shape, sec.clump_spacing, rho)
        scale = 2.0 * float(np.max(np.linalg.norm(tpl.offsets, axis=1) + tpl.radii)) / tpl.d_eq
    db = scale * d
    if not db.max() < 2.0 * sec.tube_radius:
        raise ValueError(f"tube_radius = {sec.tube_radius} m: allowed: > the largest chip's "
                         f"bounding radius {0.5 * db.max():.4g} m")
    vol = P.sphere_volume(db).sum()
    wedge = DOMAINS[sec.domain][0]
    h_col = vol / (sec.column_solid_fraction * 0.5 * wedge * sec.tube_radius ** 2) + db.max()
    placed, x = PK.insert_spheres(db, None, sec.tube_radius, h_col, rng, max_tries=200,
                                  sector=None if sec.domain == "full" else wedge)
    x, d = x[placed], d[placed]
    x[:, 2] += sec.pour_height
    if sec.shape == "spheres":
        r = 0.5 * d
        return _Chips("spheres", x, r, rho * 4.0 / 3.0 * np.pi * r ** 3), h_col
    quat = CE.random_quaternions(d.size, rng)
    mass, inertia, owner, offsets, radius = CE.scaled_bodies(tpl, d)
    return _Chips("clumps", x, 0.5 * d, mass, quat, inertia, owner, offsets, radius,
                  tpl), h_col


def _base(sec, rng, max_tries: int = 60):
    """The glued layer of a rough base: sphere diameters from the PSD, placed by random
    sequential insertion (2-D) on the plate (centres at z = r) inside the disk of base_radius
    until base_cover of its area is covered (or the insertion jams, ~0.547 for equal disks);
    none within its radius of the tube wall, so the tube never touches them."""
    if sec.base_cover <= 0.0:
        return np.zeros((0, 3)), np.zeros(0)
    rb_disk = sec.base_radius if sec.base_radius > 0 else 3.0 * sec.tube_radius
    d_mean2 = float(np.mean(_diameters(sec, 256, rng) ** 2))
    n_goal = int(math.ceil(sec.base_cover * rb_disk ** 2 / (0.25 * d_mean2)))
    d = np.sort(_diameters(sec, n_goal, rng))[::-1]
    pos = np.empty((n_goal, 2))
    rad = np.empty(n_goal)
    m = 0
    area = 0.0
    for di in d:
        ri = 0.5 * di
        u = rng.random((max_tries, 2))
        rho = (rb_disk - ri) * np.sqrt(u[:, 0])
        ph = 2.0 * math.pi * u[:, 1]
        cand = np.c_[rho * np.cos(ph), rho * np.sin(ph)]
        ok = np.abs(rho - sec.tube_radius) > 1.01 * ri
        if m:
            dd = np.linalg.norm(cand[:, None, :] - pos[None, :m, :], axis=2)
            ok &= np.all(dd > 1.001 * (ri + rad[None, :m]), axis=1)
        k = np.flatnonzero(ok)
        if k.size:
            pos[m], rad[m] = cand[k[0]], ri
            m += 1
            area += math.pi * ri * ri
            if area >= sec.base_cover * math.pi * rb_disk ** 2:
                break
    xb = np.c_[pos[:m], rad[:m]]
    return xb, rad[:m].copy()


def _hooks(ch: _Chips) -> list:
    """The engine hooks of a pour: spheres on a glued base hold the base by a parking
    `transport.Sink` (the base spheres come after the chips in the input order)."""
    if ch.shape != "spheres" or not ch.nb_base:
        return []
    sink = Sink(ch.r.size + ch.nb_base)
    sink.parked[ch.r.size:] = True
    return [sink]


def _simulation(ch: _Chips, state, mats, tab, kw, cylinders=None, overlap_tolerance=None, *,
                saved=None):
    """The engine of a pour (every engine of the scene is built here): the chips and the glued
    base (fixed spheres after the chips in the input order; spheres: held by the `_hooks`
    sink, clumps: frozen one-sphere bodies). `state` = None (the inserted chips) or the
    positions (spheres: x; clumps: (com, quat)) the new engine starts from, at rest.
    `saved` = (engine state, rigid-body arrays) of a checkpoint (`_save`): the engine rebuilt
    from it instead (state, tab, cylinders, overlap_tolerance unused)."""
    if saved is not None:
        from .. import checkpoint as CK
        sst, arrays = saved
        hooks = _hooks(ch)
        cls = Simulation if ch.shape == "spheres" else CE.ClumpSimulation
        sim = CK.restore_simulation(cls, sst, mats, threads=kw["threads"], sinks=hooks,
                                    arrays=arrays)
        for h in hooks:
            h.rebuild(sim, None)
        sim.watchdog = kw["watchdog"]
        return sim
    kw = dict(kw)
    if overlap_tolerance is not None:
        kw["overlap_tolerance"] = overlap_tolerance
    nbb = ch.nb_base
    mb = 4.0 / 3.0 * np.pi * ch.rb ** 3 * ch.density
    if ch.shape == "spheres":
        x = ch.x if state is None else state[:ch.r.size]
        n = ch.r.size
        hooks = _hooks(ch)
        return Simulation(np.vstack([x, ch.xb]), np.concatenate([ch.r, ch.rb]),
                          np.zeros(n + nbb, int), mats, tab, cylinders=cylinders,
                          sinks=hooks, **kw)
    com, quat = (ch.x, ch.quat) if state is None else (state[0][:ch.mass.size],
                                                       state[1][:ch.mass.size])
    nb = ch.mass.size
    q1 = np.zeros((nbb, 4))
    q1[:, 0] = 1.0
    sim = CE.ClumpSimulation(
        np.vstack([com, ch.xb]), np.vstack([quat, q1]), np.concatenate([ch.mass, mb]),
        np.vstack([ch.inertia, np.repeat((0.4 * mb * ch.rb ** 2)[:, None], 3, axis=1)]),
        np.concatenate([ch.owner, nb + np.arange(nbb)]),
        np.vstack([ch.offsets, np.zeros((nbb, 3))]), np.concatenate([ch.radius, ch.rb]),
        np.zeros(ch.radius.size + nbb, np.int32), mats, tab, cylinders=cylinders, **kw)
    sim.frozen[nb:] = True
    return sim


def mirror_interaction(cc: Interaction) -> Interaction:
    """Chip - mirror-plane pair of a symmetry domain. A chip touching a mirror plane touches
    its own mirror image: the two move as mirror images, so their contact slips by nothing and,
    by Newton's third law between mirror-image forces, carries no tangential force - the plane
    is frictionless. The rolling torques of the pair may differ from zero; the image contact
    (r_eff = r / 2) limits the torque at mu_r (r / 2) F_n, which the plane (r_eff = r) gives
    with mu_r / 2 (`kernels.contact.epsd2`: M_max = mu_r r_eff |F_n|). Restitution as the
    chip-chip pair. (Not mirrored exactly: the normal stiffness - the image overlap is twice the
    plane's - and the EPSD2 spring; both matter little to a heap at rest.)"""
    return Interaction(cc.restitution, 0.0, 0.5 * cc.rolling_friction)


def mirror_planes(domain: str) -> np.ndarray:
    """Plane rows (chips.kernels.walls: point, normal, velocity, material): the plate z = 0
    (material 1) and the domain's mirror planes through the axis (material 3): half y = 0
    (normal +y), quarter also x = 0 (normal +x)."""
    normals = [(0.0, 0.0, 1.0)] + {"full": [], "half": [(0.0, 1.0, 0.0)],
                                   "quarter": [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]}[domain]
    pl = np.zeros((len(normals), PL_COLS))
    for i, nrm in enumerate(normals):
        pl[i, 3:6] = nrm
        pl[i, 9] = 1 if i == 0 else 3
    return pl


def unfold(x, r, domain: str):
    """The whole heap from the simulated part: the chips and their mirror images in the
    planes y = 0 (half) or y = 0 and x = 0 (quarter). The radial profile fit then sees a full
    heap: its left flank (x < 0) is the mirror of the right one in a quarter domain (the
    uncertainty is then the fit error of one flank), the other half of the half-domain heap
    in a half domain."""
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    if domain == "full":
        return x, r
    flips = [(1.0, 1.0), (1.0, -1.0)] if domain == "half" else \
        [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)]
    xs = [x * np.array([fx, fy, 1.0]) for fx, fy in flips]
    return np.vstack(xs), np.tile(r, len(flips))


def _vmax(ch, sim) -> float:
    """Fastest chip centre (clumps: centre of mass; their spin is not counted, as a sphere's
    is not: a clump can spin about the vertical on its contact point for ever - the contact
    law has no twisting resistance - and its sphere velocities would never fall below
    v_stop)."""
    v = sim.v if ch.shape == "spheres" else sim.vel
    return float(np.sqrt((v ** 2).sum(axis=1).max()))   # the fixed base is at rest


def _state(ch, sim):
    return sim.by_id("x") if ch.shape == "spheres" else (sim.com.copy(), sim.quat.copy())


def pour(params, sec: Repose, chip_chip: Interaction | None = None, progress=None, *,
         checkpoint=None, checkpoint_interval: int = 0) -> dict:
    """Pour the heap and fit its angle. `chip_chip` overrides params.chip_chip (calibration).

    Checkpoint/resume: with `checkpoint` (a .npz path) and `checkpoint_interval` > 0 the pour
    writes its whole state there (`chips.checkpoint.save`, atomic) every that many steps, at
    the end of an engine run; a pour started with an existing checkpoint of the same pour
    (`_pour_key`: every setting and both frictions) continues from it and ends bit for bit
    where the uninterrupted pour ends. A checkpoint of another pour is ignored (and
    overwritten); the checkpoint is removed when the pour is done.
    Returns {"fit": ReposeFit, "x", "r", "v" (of the chips' spheres), "com" (of the chips),
    "x_base", "r_base" (the glued layer), "summary", "warnings", "sim" (the final engine)}."""
    wall0 = time.perf_counter()
    if not (isinstance(checkpoint_interval, (int, np.integer)) and checkpoint_interval >= 0):
        raise ValueError(f"checkpoint_interval = {checkpoint_interval!r}: allowed: integer "
                         ">= 0 (steps; 0 = no checkpoints)")
    cc = chip_chip or params.chip_chip
    rng = PK.rng_for(params.seed)
    ch, _ = _charge(params, sec, rng)
    ch.xb, ch.rb = _base(sec, rng)
    base_top = float(np.mean(2.0 * ch.rb)) if ch.nb_base else 0.0
    if ch.nb_base:
        ch.x[:, 2] += float(2.0 * ch.rb.max())   # the column stands on the glued layer
    rs0, ms0 = ch.sphere_radius, ch.sphere_mass
    n, ns = ch.mass.size, rs0.size
    mats = [params.chip, params.chip, params.steel]
    plate = Interaction(params.chip_rock.restitution, sec.plate_friction,
                        sec.plate_rolling_friction)
    pairs = {(0, 0): cc, (0, 1): plate, (0, 2): params.chip_steel}
    if sec.domain != "full":
        mats.append(params.chip)          # material 3: the mirror planes
        pairs[(0, 3)] = mirror_interaction(cc)
    tab = pair_table(mats, pairs)
    lim = time_step_limits(rs0, ms0, np.zeros(ns, int), mats, tab, list(range(1, len(mats))),
                           params.impact_velocity, params.hertz_steps_per_contact)
    c = params.chip
    dt = sec.dt_fraction * rayleigh_time(float(rs0.min()), c.density, c.shear_modulus,
                                         c.poisson_ratio)
    warnings = check_dt(dt, lim, params.unsafe_dt)
    plane = mirror_planes(sec.domain)
    tube = np.zeros((1, CY_COLS))
    tube[0] = [0.0, 0.0, sec.tube_radius, 1.0, -sec.d_max, 10.0, 0.0, 2]
    top = float(ch.x[:, 2].max())
    wd = Watchdog(params.watchdog_interval, params.watchdog_factor,
                  energy_scale=float(ch.mass.sum() * sec.gravity * top))
    kw = dict(planes=plane, gravity=(0.0, 0.0, -sec.gravity), dt=dt, skin=params.skin,
              rolling=params.contact.rolling, threads=params.threads,
              overlap_tolerance=params.overlap_tolerance, watchdog=wd)
    sim = _simulation(ch, None, mats, tab, kw, cylinders=tube)
    t_fall = math.sqrt(2 * top / sec.gravity)
    chunk = max(1, int(round(5e-3 / dt)))
    n_max = int(math.ceil(sec.t_max / dt))
    sub = max(1, int(round(1e-3 / dt)))
    # the pour as a state machine (phases fill -> lift -> collapse -> done), so that a
    # checkpoint taken between two engine runs can continue it
    st = {"phase": "fill", "k": 0, "done": 0, "n_lift": 0, "steps": 0, "settled": [],
          "t_sim": 0.0}
    ck_key = _pour_key(params, sec, cc)
    ck = None if checkpoint is None else Path(checkpoint)
    resumed = False
    if ck is not None and ck.exists():
        got = _restore(ck, ck_key, ch, mats, kw)
        if got is not None:
            sim, st = got
            resumed = True
    since = 0

    def remove_tube(sim):
        # the tube is gone: the same chips, at rest, without the tube wall
        st["t_sim"] += sim.time
        st.update(phase="collapse", k=0)
        return _simulation(ch, _state(ch, sim), mats, tab, kw, overlap_tolerance=0.5)

    while st["phase"] != "done":
        ph = st["phase"]
        ran = 0
        if ph in ("fill", "collapse"):
            over = False
            if st["k"] < n_max:
                ran = min(chunk, n_max - st["k"])
                sim.run(ran)
                st["k"] += ran
                vmax = _vmax(ch, sim)
                if progress is not None:
                    # fill 0-20 %, lift 20-90 %, collapse 90-100 % (fill and collapse end
                    # when the chips rest, at the latest after t_max)
                    frac = 0.9 + 0.1 * st["k"] / n_max if ph == "collapse" else \
                        0.2 * min(1.0, st["k"] * dt / (1.5 * t_fall))
                    progress(min(1.0, frac), f"repose {ph}: t = {st['t_sim'] + sim.time:.3g} "
                             f"s, v_max = {vmax:.3g} m/s")
                over = st["k"] * dt > (1.5 * t_fall if ph == "fill" else 0.02) and \
                    vmax < sec.v_stop
            if st["k"] >= n_max or over:
                st["steps"] += st["k"]
                st["settled"].append(st["k"] < n_max)
                if ph == "collapse":
                    st["phase"] = "done"
                elif sec.lift_speed > 0:
                    # lift the tube: its lower edge rises at lift_speed (no drag on the
                    # chips: the wall has no axial surface velocity) until it clears the
                    # column
                    xs, rr = sim.by_id("x"), sim.by_id("r")
                    h_top = float((xs[:, 2] + rr).max())
                    st.update(phase="lift", done=0,
                              n_lift=int(math.ceil(h_top / sec.lift_speed / dt)))
                else:
                    sim = remove_tube(sim)
        else:  # lift
            if st["done"] < st["n_lift"]:
                ran = min(sub, st["n_lift"] - st["done"])
                st["done"] += ran
                sim.cylinders[0, 4] = -sec.d_max + sec.lift_speed * st["done"] * dt
                sim.run(ran)
                if progress is not None and (st["done"] // sub) % 5 == 0:
                    progress(0.2 + 0.7 * st["done"] / st["n_lift"],
                             f"repose lift: t = {st['t_sim'] + sim.time:.3g} s, tube edge "
                             f"{sim.cylinders[0, 4] * 1e3:.3g} mm")
            if st["done"] >= st["n_lift"]:
                st["steps"] += st["n_lift"]
                sim = remove_tube(sim)
        since += ran
        if ck is not None and checkpoint_interval > 0 and since >= checkpoint_interval and \
                st["phase"] != "done":
            _save(ck, ck_key, ch, sim, st)
            since = 0
    steps, settled, t_sim = st["steps"], st["settled"], st["t_sim"]
    if ck is not None and ck.exists():
        ck.unlink()
    t_sim += sim.time
    xf, rf = sim.by_id("x")[:ns], sim.by_id("r")[:ns]
    com = xf if ch.shape == "spheres" else sim.com[:n].copy()
    xu, ru = unfold(xf, rf, sec.domain)
    try:
        fit = RP.repose_angle(xu[:, 0], xu[:, 1], xu[:, 2], ru, mode="radial",
                              centre=(0.0, 0.0), z_plate=base_top)
    except ValueError as exc:
        raise ValueError(f"repose: the heap of n_chips = {n} chips cannot be fitted ({exc}); "
                         "allowed: a heap with >= 4 profile points on each flank - more "
                         "chips (chips.repose.n_chips) or a narrower tube") from exc
    summary = {"scene": "repose", "shape": sec.shape, "angle_deg": fit.angle_deg,
               "sigma_deg": fit.sigma_deg, "left_deg": fit.left_deg,
               "right_deg": fit.right_deg, "heap_height_m": fit.height_m,
               "n_chips": int(n), "n_spheres": int(ns), "n_drawn": int(sec.n_chips),
               "domain": sec.domain, "heap_chips": int(n * DOMAINS[sec.domain][1]),
               "n_base": int(ch.nb_base), "base_top_m": base_top,
               "chip_mass_kg": float(ch.mass.sum()), "dt_s": float(dt),
               "limit_dt_s": float(lim["limit_dt_s"]), "simulated_time_s": float(t_sim),
               "steps": int(steps), "static_friction": cc.friction,
               "rolling_friction": cc.rolling_friction, "settled": bool(all(settled)),
               "resumed": bool(resumed),
               "particle_steps_per_s": float(ns * steps / max(time.perf_counter() - wall0,
                                                              1e-9)),
               "wall_s": time.perf_counter() - wall0}
    if ch.shape == "clumps":
        summary.update(clump_shape=sec.clump_shape, clump_spacing=sec.clump_spacing)
    return {"fit": fit, "x": xf, "r": rf, "v": sim.by_id("v")[:ns], "com": com,
            "x_base": ch.xb, "r_base": ch.rb,
            "summary": summary, "warnings": warnings, "sim": sim}


# --- checkpoint / resume of a pour ----------------------------------------------------------

def _pour_key(params, sec, cc) -> str:
    return run_key(params, sec) + f":{float(cc.friction)!r}:{float(cc.rolling_friction)!r}:" \
        f"{float(cc.restitution)!r}"


def _save(path, key, ch, sim, st):
    from .. import checkpoint as CK
    arrays = CK.clump_arrays(sim) if ch.shape == "clumps" else {}
    CK.save(path, sim.state(), {"scene": "repose", "pour_key": key, "pour": st,
                                "arrays": arrays})


def _restore(path, key, ch, mats, kw):
    """(engine, pour state) from a checkpoint of this pour, or None (another pour's)."""
    from .. import checkpoint as CK
    sst, meta = CK.load(path)
    if meta.get("scene") != "repose" or meta.get("pour_key") != key:
        return None
    sim = _simulation(ch, None, mats, None, kw, saved=(sst, meta["arrays"]))
    return sim, meta["pour"]


def run_key(params, sec: Repose) -> str:
    """Identity of a pour apart from the searched chip-chip frictions: a hash of everything
    else that decides it (the chips config section without the output/thread settings, and
    the repose section). A pour's checkpoint (`_pour_key`, with the frictions) and an entry of
    the calibration's evaluation log (`chips.calibrate_repose`) are reused only under the same
    key."""
    p = asdict(params)
    for k in ("output_dir", "threads", "checkpoint_interval", "frame_interval",
              "series_interval", "scene"):
        p.pop(k, None)
    p["chip_chip"].pop("friction", None)
    p["chip_chip"].pop("rolling_friction", None)
    p["repose_section"] = asdict(sec)
    return hashlib.sha256(json.dumps(p, sort_keys=True, default=str).encode()).hexdigest()[:16]
