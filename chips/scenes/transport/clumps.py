"""Fidelity "clumps" of the transport scene: rigid three-sphere clumps.

Same world, tool, K_re, ledger and load measurement as the sphere run (the scene docstring);
the chips are rigid clumps (`chips.clumps.three_sphere_clump`: union-volume mass and inertia,
the chip's volume-equivalent diameter from the PSD) integrated by `chips.clump_engine`.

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

Checkpoint: the engine state plus the rigid-body arrays (`chips.checkpoint.CLUMP_STATE`); the
restored neighbour list is checked owner-aware (pairs inside a clump are not in it).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ... import clump_engine as CE
from ... import clumps as C
from ... import packing as PK
from ...checkpoint import clump_arrays, restore_simulation
from ...engine import Watchdog
from ...motion import RestMotion
from ...timestep import rayleigh_time, time_step_limits
from .charge import insert_chips, settle, settle_scale
from .fidelity import Spheres
from .load import auger_wall, restore_auger_wall
from .world import MAT_CHIP, MAT_ROCK, MAT_STEEL, time_step


class ClumpCharge:
    """Clump chips: body arrays and sphere arrays (by sphere id), the packing's meta data."""

    def __init__(self, com, quat, mass, inertia, owner, offsets, radius, template, bed=None):
        self.com, self.quat, self.mass, self.inertia = com, quat, mass, inertia
        self.owner, self.offsets, self.radius = owner, offsets, radius
        self.template = template
        self.bed = bed or {}

    @property
    def nb(self):
        return self.com.shape[0]

    @property
    def n_chips(self):
        return self.nb

    @property
    def chip_of(self):
        return self.owner

    def subset(self, keep):
        keep = np.asarray(keep, bool)
        new_id = -np.ones(self.nb, dtype=np.int64)
        new_id[keep] = np.arange(int(keep.sum()))
        sel = keep[self.owner]
        return ClumpCharge(self.com[keep], self.quat[keep], self.mass[keep], self.inertia[keep],
                           new_id[self.owner[sel]], self.offsets[sel], self.radius[sel],
                           self.template)


def template(sec, density):
    return C.three_sphere_clump(1.0e-3, sec.clump_shape, sec.clump_spacing, density)


class Clumps(Spheres):
    """Fidelity "clumps" (module docstring)."""

    name = "clumps"
    label = "transport (clumps)"
    method = "rigid three-sphere clumps (NO_SQUISH), analytic auger"
    park_pitch = 2.5

    # -- engine: the one place this fidelity builds (and restores) its simulation
    def simulation(self, ch: ClumpCharge, motion, gravity, dt, scale, measured=True):
        p, world = self.params, self.world
        aug = auger_wall(world, motion, MAT_STEEL, measured)
        wd = Watchdog(p.watchdog_interval, p.watchdog_factor, energy_scale=scale)
        sim = CE.ClumpSimulation(ch.com, ch.quat, ch.mass, ch.inertia, ch.owner, ch.offsets,
                                 ch.radius, np.zeros(ch.radius.size, np.int32), world.materials,
                                 world.ptab, planes=world.planes,
                                 cylinders=world.cylinders if measured
                                 else world.packing_cylinders(),
                                 gravity=(0.0, 0.0, -gravity), dt=dt, skin=p.skin,
                                 rolling=p.contact.rolling, threads=p.threads,
                                 overlap_tolerance=p.overlap_tolerance, watchdog=wd,
                                 tool=aug)
        return sim, aug

    def restore(self, st, arr, wmotion, threads, warnings):
        aug = restore_auger_wall(self.world, wmotion, MAT_STEEL, arr)
        sim = restore_simulation(CE.ClumpSimulation, st, self.world.materials, threads=threads,
                                 tool=aug, arrays=arr, warnings=warnings)
        return sim, aug

    # -- charge
    def time_step(self, ch: ClumpCharge):
        """Limits with each sphere's share of its body's mass (the contact mass of the
        engine); where that puts the Hertz limit below dt_fraction T_R the run takes the
        limit (said in the warnings and the summary's dt_s / limit_dt_s)."""
        params, world = self.params, self.world
        m = CE.sphere_share_mass(ch.mass, ch.owner, ch.radius)
        lim = time_step_limits(ch.radius, m, np.zeros(ch.radius.size, int), world.materials,
                               world.ptab, [MAT_STEEL, MAT_ROCK], params.impact_velocity,
                               params.hertz_steps_per_contact)
        c = world.materials[MAT_CHIP]
        t_r = rayleigh_time(float(ch.radius.min()), c.density, c.shear_modulus,
                            c.poisson_ratio)
        if params.dt_fraction * t_r > lim["limit_dt_s"] and not params.unsafe_dt:
            frac = lim["limit_dt_s"] / t_r * (1.0 - 1e-9)
            dt, lim2, warn = time_step(dataclasses.replace(params, dt_fraction=frac), world,
                                       ch.radius, m)
            return dt, lim2, list(warn) + [
                f"clumps: dt = {dt:.4g} s = the Hertz limit ({frac:.3g} T_R; dt_fraction "
                f"{params.dt_fraction:g} T_R = {params.dt_fraction * t_r:.4g} s is above it)"]
        return time_step(params, world, ch.radius, m)

    def pack(self, z0, gravity, progress=None) -> ClumpCharge:
        params, sec, world = self.params, self.sec, self.world
        rng = PK.rng_for(params.seed)
        tpl = template(sec, world.materials[MAT_CHIP].density)
        rb_unit = float(np.max(np.linalg.norm(tpl.offsets, axis=1) + tpl.radii)) / tpl.d_eq
        d, x = insert_chips(params, sec, world, z0, rb_unit, rng, "clump")
        q = CE.random_quaternions(d.size, rng)
        mass, inertia, owner, offsets, radius = CE.scaled_bodies(tpl, d)
        ch = ClumpCharge(x, q, mass, inertia, owner, offsets, radius, tpl)
        dt, _, _ = self.time_step(ch)
        sim, _ = self.simulation(ch, RestMotion(z0), sec.settle_gravity, dt,
                                 settle_scale(mass.sum(), sec, world), False)
        steps = settle(sim, sec, dt, gravity, lambda s: s.vel, progress, "packing clumps")
        xs = sim.by_id("x")
        top = np.full(d.size, -np.inf)
        np.maximum.at(top, owner, xs[:, 2] + radius)
        keep = top <= sec.h_bed
        settled = ClumpCharge(sim.com.copy(), sim.quat.copy(), mass, inertia, owner, offsets,
                              radius, tpl)
        out = settled.subset(keep)
        out.bed = {"n_inserted": int(d.size), "settle_steps": int(steps),
                   "settle_time_s": float(sim.time),
                   "naive_mass_error": float(tpl.naive_error["mass"])}
        return out

    def start(self, ch: ClumpCharge, wmotion, gravity, dt, scale):
        sim, aug = self.simulation(ch, wmotion, gravity, dt, scale)
        ch.bed = {"top": float(np.max(sim.x[:, 2] + sim.r)), **ch.bed}
        return sim, aug

    def masses(self, ch: ClumpCharge):
        return ch.mass, float(ch.mass.max())

    def initial_positions(self, ch: ClumpCharge, sim):
        return sim.com.copy()

    # -- bodies
    def positions(self, sim):
        return sim.com

    def parked(self, sim):
        return sim.frozen

    def outside(self, sim):
        xs, rs = sim.by_id("x"), sim.by_id("r")
        out_s = (np.hypot(xs[:, 0], xs[:, 1]) > self.world.r_hole + 0.5 * rs) | \
            (xs[:, 2] < -0.5 * rs)
        leak_b = np.zeros(sim.nb, bool)
        np.logical_or.at(leak_b, sim.owner_id, out_s)
        return leak_b

    def live_spheres(self, sim):
        return ~sim.frozen[sim._own]

    def crush_bodies(self, sim, idx):
        bodies = np.unique(sim._own[idx])
        return bodies[~sim.frozen[bodies]]

    def park(self, sim, bodies, pos):
        """Freeze the bodies at parking slots outside the borehole (never touched again)."""
        for b, p in zip(bodies, pos):
            sim.com[b] = p
            sim.vel[b] = 0.0
            sim.lw[b] = 0.0
            sim.frozen[b] = True
        if len(bodies):
            sim.sync_spheres()

    # -- checkpoint, output
    def checkpoint_arrays(self, sim) -> dict:
        return clump_arrays(sim)

    def sphere_parked(self, sim):
        return sim.frozen[sim.owner_id]

    def summary(self, run, s: dict) -> dict:
        sec = self.sec
        d_eq = (6 * run.mass / (self.world.materials[MAT_CHIP].density * np.pi)) ** (1 / 3)
        s.update(clump_shape=sec.clump_shape, clump_spacing=sec.clump_spacing,
                 clump_naive_mass_error=float(run.bed["naive_mass_error"]),
                 d_min_m=float(d_eq.min()), d_max_m=float(d_eq.max()),
                 chip_steps_per_s=float(run.mass.size * run.steps_integrated / run.run_wall)
                 if run.run_wall > 0 else 0.0)
        return s
