"""The `transport` scene with rigid three-sphere clumps (fidelity "clumps").

Same world, tool, K_re, ledger and load measurement as `transport` (read its docstring); the
chips are rigid clumps (`chips.clumps.three_sphere_clump`: union-volume mass and inertia, the
chip's volume-equivalent diameter from the PSD) integrated by `chips.clump_engine`.

Packing: each chip's bounding sphere (radius max_s |d_s| + r_s about its centre of mass) is
inserted without overlap (`chips.packing.insert_spheres`: so no two clumps and no clump and the
auger/walls overlap), with a uniformly random orientation (normalised 4-D Gaussian quaternion,
Shoemake 1992) from the packing generator; then rain-and-settle, gravity ramp and trim as for
spheres (a chip is kept when all its spheres' tops are at or below h_bed). A chip whose bounding
sphere does not fit between shaft and borehole is not inserted (the effective PSD is cut there:
`summary.d_max_m` reports the largest chip that went in).

K_re uses each chip's centre of mass. A chip leaves the flute when its centre of mass rises
above the exit height; it is then frozen (not integrated) at a parking slot outside the
borehole, so its spheres never touch anything again (also a chip crushed by the crushing rule,
counted as not removed).

Checkpoint/resume (`ClumpRun`): the engine state plus the rigid-body arrays (`CLUMP_STATE`);
the restored neighbour list is checked owner-aware (pairs inside a clump are not in it). VTU
frames: the spheres of the chips in the domain with their chip id (docs/chips_checkpoint.md).
"""
from __future__ import annotations

import math
import time

import numpy as np

from .. import auger as A
from .. import clumps as C
from .. import metrics as M
from .. import packing as PK
from .. import psd as P
from ..clump_engine import ClumpSimulation
from ..engine import Watchdog
from . import transport as T


class Charge:
    """Clump chips: body arrays and sphere arrays (by sphere id)."""

    def __init__(self, com, quat, mass, inertia, owner, offsets, radius, template):
        self.com, self.quat, self.mass, self.inertia = com, quat, mass, inertia
        self.owner, self.offsets, self.radius = owner, offsets, radius
        self.template = template

    @property
    def nb(self):
        return self.com.shape[0]

    def subset(self, keep):
        keep = np.asarray(keep, bool)
        new_id = -np.ones(self.nb, dtype=np.int64)
        new_id[keep] = np.arange(int(keep.sum()))
        sel = keep[self.owner]
        return Charge(self.com[keep], self.quat[keep], self.mass[keep], self.inertia[keep],
                      new_id[self.owner[sel]], self.offsets[sel], self.radius[sel],
                      self.template)


def template(sec, density):
    return C.three_sphere_clump(1.0e-3, sec.clump_shape, sec.clump_spacing, density)


def _sim(params, world, ch: Charge, motion, gravity, dt, scale, measured=True):
    cls = T.MeasuredAugerWall if measured else T.AugerWall
    aug = cls(world.geom, motion, T.MAT_STEEL)
    wd = Watchdog(params.watchdog_interval, params.watchdog_factor, energy_scale=scale)
    sim = ClumpSimulation(ch.com, ch.quat, ch.mass, ch.inertia, ch.owner, ch.offsets,
                          ch.radius, np.zeros(ch.radius.size, np.int32), world.materials,
                          world.ptab, planes=world.planes, cylinders=world.cylinders,
                          gravity=(0.0, 0.0, -gravity), dt=dt, skin=params.skin,
                          rolling=params.contact.rolling, threads=params.threads,
                          overlap_tolerance=params.overlap_tolerance, watchdog=wd,
                          augers=[aug])
    return sim, aug


def _time_step(params, world, ch):
    """Limits with each sphere's share of its body's mass (the contact mass of the engine)."""
    r3 = ch.radius ** 3
    tot = np.zeros(ch.nb)
    np.add.at(tot, ch.owner, r3)
    m = ch.mass[ch.owner] * r3 / tot[ch.owner]
    import dataclasses
    from ..timestep import rayleigh_time, time_step_limits
    lim = time_step_limits(ch.radius, m, np.zeros(ch.radius.size, int), world.materials,
                           world.ptab, [T.MAT_STEEL, T.MAT_ROCK], params.impact_velocity,
                           params.hertz_steps_per_contact)
    c = world.materials[T.MAT_CHIP]
    t_r = rayleigh_time(float(ch.radius.min()), c.density, c.shear_modulus, c.poisson_ratio)
    if params.dt_fraction * t_r > lim["limit_dt_s"] and not params.unsafe_dt:
        # the clump spheres' small contact mass puts the Hertz limit below dt_fraction T_R:
        # run at the limit (said in the warnings and the summary's dt_s / limit_dt_s)
        frac = lim["limit_dt_s"] / t_r * (1.0 - 1e-9)
        dt, lim2, warn = T.time_step(dataclasses.replace(params, dt_fraction=frac), world,
                                     ch.radius, m)
        return dt, lim2, list(warn) + [
            f"clumps: dt = {dt:.4g} s = the Hertz limit ({frac:.3g} T_R; dt_fraction "
            f"{params.dt_fraction:g} T_R = {params.dt_fraction * t_r:.4g} s is above it)"]
    return T.time_step(params, world, ch.radius, m)


def pack(params, sec, world, z0, gravity, progress=None) -> Charge:
    rng = PK.rng_for(params.seed)
    tpl = template(sec, world.materials[T.MAT_CHIP].density)
    rb_unit = float(np.max(np.linalg.norm(tpl.offsets, axis=1) + tpl.radii)) / tpl.d_eq
    h_fill = sec.fill_factor * sec.h_bed
    vmean = P.chip_mean_volume(sec)
    # bounding spheres pack at ~0.36 of the column, the chips fill V_chip / V_bound of them
    n = max(1, int(math.ceil(PK.annulus_volume(world.geom.shaft_radius, world.r_hole, h_fill)
                             * 0.36 / (vmean * (2 * rb_unit) ** 3))))
    d = P.chip_diameters(sec, n, rng)
    g = A.pack_auger(world.geom)
    placed, x = PK.insert_spheres(2 * rb_unit * d, g, world.r_hole, h_fill, rng, ztool=z0,
                                  max_tries=sec.insert_tries)
    d, x = d[placed], x[placed]
    nb = d.size
    if nb == 0:
        raise ValueError("transport packing: no clump fits between the shaft and the borehole")
    q = rng.normal(size=(nb, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    k = d / tpl.d_eq
    mass = tpl.mass * k ** 3
    inertia = tpl.principal_moments[None, :] * (k ** 5)[:, None]
    owner = np.repeat(np.arange(nb), 3)
    offsets = (tpl.offsets[None, :, :] * k[:, None, None]).reshape(-1, 3)
    radius = (tpl.radii[None, :] * k[:, None]).reshape(-1)
    ch = Charge(x, q, mass, inertia, owner, offsets, radius, tpl)
    dt, _, _ = _time_step(params, world, ch)
    scale = float(mass.sum() * sec.settle_gravity * h_fill)
    sim, _ = _sim(params, world, ch, T._Rest(z0), sec.settle_gravity, dt, scale, False)
    chunk = max(1, int(round(2e-3 / dt)))
    n_max = int(math.ceil(sec.settle_time_max / dt))
    steps = 0
    while steps < n_max:
        kk = min(chunk, n_max - steps)
        sim.run(kk)
        steps += kk
        v = float(np.sqrt((sim.vel ** 2).sum(axis=1).max()))
        if progress is not None:
            progress(min(1.0, steps / n_max), f"packing clumps: t = {sim.time:.3g} s, "
                     f"v_max = {v:.3g} m/s")
        if v < sec.settle_v_stop and steps * dt > 0.02:
            break
    n_ramp = T.ramp_gravity(sim, sec, dt, gravity)
    sim.run(n_ramp)
    steps += 2 * n_ramp
    xs = sim.by_id("x")
    top = np.full(nb, -np.inf)
    np.maximum.at(top, owner, xs[:, 2] + radius)
    keep = top <= sec.h_bed
    settled = Charge(sim.com.copy(), sim.quat.copy(), mass, inertia, owner, offsets, radius, tpl)
    out = settled.subset(keep)
    out.n_inserted = nb
    out.settle_steps = steps
    out.settle_time = sim.time
    return out


class _Sampler(T._Sampler):
    """Observer (clumps): discharge/leak check by centre of mass, K_re, tool load, tracked
    trajectories of the centres of mass. A discharged chip is frozen at a
    parking slot outside the borehole."""

    SERIES = ("t", "kre", "mz", "fz", "traj", "n_in")

    def __init__(self, interval, world, ledger, aug, tracked, d_max, owner):
        self.interval = interval
        self.world, self.ledger, self.aug, self.tracked = world, ledger, aug, tracked
        self.owner = owner
        for k in self.SERIES:
            setattr(self, k, [])
        self.broken = []
        self.leaks = 0
        self.crushed = 0
        self.crushed_kg = 0.0
        self.slot = 0
        self.pitch = 2.5 * d_max
        self.park_z = world.z_top + 4 * d_max

    def __call__(self, sim):
        com = sim.com
        live = ~sim.frozen
        xs = sim.by_id("x")
        rs = sim.by_id("r")
        own = self.owner
        out_s = (np.hypot(xs[:, 0], xs[:, 1]) > self.world.r_hole + 0.5 * rs) | \
            (xs[:, 2] < -0.5 * rs)
        leak_b = np.zeros(sim.nb, bool)
        np.logical_or.at(leak_b, own, out_s)
        up = live & (com[:, 2] > self.world.z_exit)
        leak = live & ~up & leak_b
        iu, il = np.flatnonzero(up), np.flatnonzero(leak)
        if iu.size:
            self.ledger.record_exit(sim.time, iu, com[iu, 2])
        if il.size:
            self.ledger.record_exit(sim.time, il, np.minimum(com[il, 2], self.ledger.z_d - 1.0))
            self.leaks += int(il.size)
        self.park(sim, np.concatenate([iu, il]))
        z = np.where(sim.frozen, np.nan, com[:, 2])
        self.t.append(sim.time)
        self.kre.append(self.ledger.k_re(z))
        mz, fz = self.aug.take_mean()
        self.mz.append(mz)
        self.fz.append(fz)
        self.traj.append(np.where(sim.frozen[self.tracked, None], np.nan, com[self.tracked]))
        self.n_in.append(int((~sim.frozen).sum()))

    def park(self, sim, bodies):
        """Freeze the bodies at parking slots outside the borehole (never touched again)."""
        for b in bodies:
            row, col = divmod(self.slot, 32)
            self.slot += 1
            sim.com[b] = [self.world.r_hole + 3 * self.pitch + col * self.pitch,
                          row * self.pitch, self.park_z]
            sim.vel[b] = 0.0
            sim.lw[b] = 0.0
            sim.frozen[b] = True
        if len(bodies):
            sim._spheres()


class _ResumedClumps(ClumpSimulation):
    """A ClumpSimulation rebuilt from a checkpoint (`ClumpRun.from_checkpoint`): the engine's
    own list check expects the pairs inside a clump, which a clump list leaves out - the
    resumed run checks its list with `transport._check_list` (owner-aware) instead."""

    def _verify_list(self):
        pass


#: the rigid-body arrays of a ClumpSimulation beyond the engine's own state (checkpointed)
CLUMP_STATE = ("com", "quat", "bmass", "binv", "binertia", "vel", "lw", "frozen", "owner_id",
               "offsets_id", "omega", "bforce", "btorque", "_own", "_off")


class ClumpRun(T.Run):
    """A transport run of rigid clumps (`transport.Run`; engine ClumpSimulation)."""

    fidelity = "clumps"

    def live_spheres(self, sim):
        return ~sim.frozen[sim._own]

    def crush(self, sim, idx):
        """The crushing rule for clumps: the chips (bodies) of the spheres `idx` are crushed."""
        bodies = np.unique(sim._own[idx])
        bodies = bodies[~sim.frozen[bodies]]
        smp = self.sampler
        smp.ledger.record_exit(sim.time, bodies, np.full(bodies.size, smp.ledger.z_d - 1.0))
        smp.crushed += int(bodies.size)
        smp.crushed_kg += float(smp.ledger.mass[bodies].sum())
        smp.park(sim, bodies)

    def _engine(self):
        aug = self.aug
        arrays = aug.checkpoint_arrays()
        for k in CLUMP_STATE:
            arrays["clump" + k] = getattr(self.sim, k)
        return self.sim.state(), arrays

    @classmethod
    def from_checkpoint(cls, st, meta, *, threads=None, output_dir=None) -> "ClumpRun":
        ctx = T._restore_context(meta, output_dir)
        arr = meta["arrays"]
        world, wmotion = ctx["world"], ctx["wmotion"]
        aug = T.MeasuredAugerWall.from_checkpoint(world.geom, wmotion, T.MAT_STEEL, arr)
        sim = _ResumedClumps.from_state(st, world.materials, threads=threads, augers=[aug])
        for k in CLUMP_STATE:
            a = arr["clump" + k]
            setattr(sim, k, np.ascontiguousarray(a, dtype=np.bool_ if k == "frozen" else a.dtype))
        sim.nb = int(sim.com.shape[0])
        aug.advance(sim.time)
        run = cls(**ctx["common"], world=world, wmotion=wmotion, sim=sim, aug=aug, sink=None,
                  bonds=None, chip_of=sim.owner_id.copy())
        run.ledger = M.DischargeLedger(run.mass, run.z_d)
        run.sampler = _Sampler(run.interval, world, run.ledger, aug, run.tracked, run.sec.d_max,
                               sim.owner_id)
        run.sampler.restore(arr, meta["sampler"])
        run.frames = T._restore_frames(run, meta, run.live_spheres)
        T._check_list(run, sim, sim.owner_id)
        return run

    def finish(self) -> dict:
        sim, sampler, ledger = self.sim, self.sampler, self.ledger
        params, sec, world, bed = self.params, self.sec, self.world, self.bed
        nsteps, interval, nb = self.nsteps, self.interval, self.mass.size
        if nsteps % interval:
            sampler(sim)
        live = ~sim.frozen
        bal = ledger.mass_balance(live)
        t = np.array(sampler.t)
        kre = np.array(sampler.kre)
        td, kd = M.decimate(t, kre, sec.n_summary)
        mz, fz = np.array(sampler.mz), np.array(sampler.fz)
        om = self.wmotion.omega_rad_s
        load = -mz * (np.sign(om) if om != 0 else 1.0)
        d_eq = (6 * self.mass / (world.materials[T.MAT_CHIP].density * np.pi)) ** (1 / 3)
        ns = sim.n
        lim, dt, run_wall = self.lim, self.dt, self.run_wall
        summary = {
            "scene": "transport", "method": f"DEM hertz/history/{params.contact.rolling}, rigid "
            "three-sphere clumps (NO_SQUISH), analytic auger", "fidelity": "clumps",
            "clump_shape": sec.clump_shape, "clump_spacing": sec.clump_spacing,
            "clump_naive_mass_error": float(bed["naive_mass_error"]),
            "K_re_final": float(kre[-1]), "K_re_t": {"t_s": td.tolist(), "value": kd.tolist()},
            "z_d_m": self.z_d, "h_bed_m": sec.h_bed,
            "bed_top_m": bed["top"],
            "t_end_s": float(sim.time), "n_chips": int(nb), "n_spheres": int(ns),
            "n_inserted": int(bed["n_inserted"]), "charge_mass_kg": float(self.mass.sum()),
            "discharged": int(ledger.left.sum() - sampler.leaks - sampler.crushed),
            "leaked": int(sampler.leaks), "crushed": int(sampler.crushed),
            "crushed_mass_kg": self.crushed_mass(), "mass_balance": bal, "dt_s": dt,
            "rayleigh_dt_s": lim["rayleigh_dt_s"],
            "hertz_dt_s": lim["hertz_dt_s"], "limit_dt_s": lim["limit_dt_s"],
            "steps": int(nsteps),
            "packing_steps": int(bed["settle_steps"]),
            "packing_time_s": float(bed["settle_time_s"]),
            "particle_steps_per_s": float(ns * nsteps / run_wall) if run_wall > 0 else 0.0,
            "chip_steps_per_s": float(nb * nsteps / run_wall) if run_wall > 0 else 0.0,
            "mean_torque_nm": float(np.mean(load[1:])) if load.size > 1 else 0.0,
            "mean_axial_force_n": float(np.mean(-fz[1:])) if fz.size > 1 else 0.0,
            "omega_rad_s": om, "lifting_sense": int(world.geom.lifting_sense),
            "z_flute_bottom_m": world.geom.z_bottom, "exit_height_m": world.z_exit,
            "d_min_m": float(d_eq.min()), "d_max_m": float(d_eq.max()),
            "broken_bonds": 0, "threads": sim.threads, "neighbour_rebuilds": sim.rebuilds,
            "run_wall_s": run_wall, "wall_s": self.setup_wall + run_wall,
        }
        warnings = list(self.warnings) + self.speed_summary(summary, t)
        if self.resumed_at:
            summary["resumed_at_steps"] = list(self.resumed_at)
        parked_s = sim.frozen[sim.owner_id]
        return {"summary": summary, "warnings": warnings, "x": sim.by_id("x"),
                "v": sim.by_id("v"), "w": sim.by_id("w"), "r": sim.by_id("r"), "x0": self.x0,
                "mass": self.mass, "parked": parked_s, "parked_chips": sim.frozen.copy(),
                "com": sim.com.copy(), "t": t, "K_re": kre, "torque": load, "axial_force": -fz,
                "n_in": np.array(sampler.n_in), "tracked": self.tracked,
                "traj": np.array(sampler.traj).reshape(len(sampler.t), self.tracked.size, 3),
                "t_left": ledger.t_left.copy(), "z_left": ledger.z_left.copy(),
                "frames": self.frames.frames if self.frames else [], "geom": world.geom,
                "r_hole": world.r_hole, "chip_of": sim.owner_id.copy()}


def run(params, sec, auger, gravity, motion, *, progress=None, output_dir=None,
        stage_meta=None) -> dict:
    wall0 = time.perf_counter()
    if not (math.isfinite(gravity) and gravity >= 0):
        raise ValueError(f"gravity = {gravity} m/s^2: allowed: >= 0 and finite")
    world = T.build_world(params, sec, auger, motion)
    sense = world.geom.lifting_sense
    wmotion = T._Motion(motion, sense, sec.t_end)
    z0 = float(wmotion.z(0.0))

    def prog_pack(frac, msg):
        if progress is not None:
            progress(0.1 * frac, msg)

    ch = pack(params, sec, world, z0, gravity, prog_pack if progress else None)
    dt, lim, warnings = _time_step(params, world, ch)
    if wmotion.periodic:
        warnings = list(warnings) + [f"tool history: linear drift removed, repeated "
                                     f"periodically over t_end = {sec.t_end:.4g} s (step at "
                                     f"each wrap {wmotion.jump_m:.3g} m)"]
    scale = T.watchdog_energy_scale(params, world, wmotion, motion, gravity,
                                    float(ch.mass.sum()), float(ch.mass.max()))
    sim, aug = _sim(params, world, ch, wmotion, gravity, dt, scale)
    z_d = sec.z_d if sec.z_d > 0 else sec.h_bed
    ledger = M.DischargeLedger(ch.mass, z_d)
    nb = ch.nb
    ntr = min(sec.n_tracked, nb)
    tracked = np.unique(np.linspace(0, nb - 1, ntr).round().astype(np.int64)) if ntr else \
        np.zeros(0, np.int64)
    interval = max(1, int(round(sec.sample_dt / dt)))
    sampler = _Sampler(interval, world, ledger, aug, tracked, sec.d_max, ch.owner)
    x0 = sim.com.copy()
    bed = {"top": float(np.max(sim.x[:, 2] + sim.r)), "n_inserted": int(ch.n_inserted),
           "settle_steps": int(ch.settle_steps), "settle_time_s": float(ch.settle_time),
           "naive_mass_error": float(ch.template.naive_error["mass"])}
    sampler(sim)
    R = ClumpRun(params=params, sec=sec, auger=auger, gravity=float(gravity), motion=motion,
                 world=world, wmotion=wmotion, sim=sim, aug=aug, sink=None, bonds=None,
                 ledger=ledger, sampler=sampler, frames=None, tracked=tracked,
                 interval=interval, nsteps=int(math.ceil(sec.t_end / dt)), dt=dt, lim=lim,
                 warnings=list(warnings), bed=bed, x0=x0, mass=ch.mass, z_d=z_d, n_chips=nb,
                 chip_of=ch.owner.copy(), output_dir=output_dir or None, run_wall=0.0,
                 setup_wall=0.0, stage_meta=dict(stage_meta or {}))
    if output_dir and sec.frame_dt > 0:
        R.frames = T._Frames(output_dir + "/frames", max(1, int(round(sec.frame_dt / dt))),
                             R.live_spheres, ch.owner)
        R.frames(sim)
    R.setup_wall = time.perf_counter() - wall0
    R.advance(progress, label="transport (clumps)")
    return R.finish()
