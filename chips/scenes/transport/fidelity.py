"""The chip fidelities of the transport scene as strategies of one run (`run.Run`): what a
fidelity changes is here - the charge (packing), the engine (the ONE place each fidelity builds
its simulation, and restores it from a checkpoint), the bodies K_re counts and how they are
parked, the checkpoint arrays of its own state and the summary's extra keys.

- `Spheres`: spheres with rolling friction; a body is a sphere; a parked sphere is moved to a
  slot of the parking lattice and held there by the `chips.sink.Sink` hook.
- `Bonded` (chips/scenes/transport/bonded.py): three touching spheres per chip held by
  parallel bonds (`BondHook`); K_re, the ledger and the parking act per SPHERE.
- `Clumps` (chips/scenes/transport/clumps.py): rigid three-sphere clumps; a body is a clump
  (K_re by its centre of mass); a parked clump is frozen at its slot.
"""
from __future__ import annotations

import numpy as np

from ... import packing as PK
from ...checkpoint import restore_simulation
from ...engine import Simulation, Watchdog
from ...motion import RestMotion
from ...sink import Sink
from .charge import insert_chips, settle, settle_scale
from .load import auger_wall, restore_auger_wall
from .world import MAT_CHIP, MAT_STEEL, time_step


class Charge:
    """A packed charge of sphere chips: positions and radii by sphere id, the chip of each
    sphere, the packing's meta data (`bed`) and the engine hooks it brings (bonds)."""

    def __init__(self, x, r, bed: dict, chip_of=None, n_chips=None, bonds=None):
        self.x, self.r, self.bed = x, r, bed
        self.chip_of = np.arange(r.size, dtype=np.int64) if chip_of is None else chip_of
        self.n_chips = int(r.size if n_chips is None else n_chips)
        self.bonds = bonds


def bed_meta(bed: PK.Bed) -> dict:
    return {"top": float(bed.top), "n_inserted": int(bed.n_inserted),
            "settle_steps": int(bed.settle_steps), "settle_time_s": float(bed.settle_time_s)}


class Spheres:
    """Fidelity "spheres" (module docstring)."""

    name = "spheres"
    label = "transport"
    method = "analytic auger"
    park_pitch = 1.2          #: parking lattice pitch / d_max

    def __init__(self, params, sec, world):
        self.params, self.sec, self.world = params, sec, world
        self.sink = None
        self.bonds = None

    # -- engine: the one place this fidelity builds (and restores) its simulation
    def simulation(self, x, r, motion, gravity, dt, energy_scale, measured=True, bonds=()):
        """(engine, auger wall, sink) of spheres at x, r (input order); measured = False:
        the packing's (no load measurement, `World.packing_cylinders`)."""
        p, world = self.params, self.world
        aug = auger_wall(world, motion, MAT_STEEL, measured)
        sink = Sink(r.size)
        wd = Watchdog(p.watchdog_interval, p.watchdog_factor, energy_scale=energy_scale)
        sim = Simulation(x, r, np.zeros(r.size, dtype=np.int32), world.materials, world.ptab,
                         planes=world.planes,
                         cylinders=world.cylinders if measured else world.packing_cylinders(),
                         gravity=(0.0, 0.0, -gravity), dt=dt, skin=p.skin,
                         rolling=p.contact.rolling, threads=p.threads,
                         overlap_tolerance=p.overlap_tolerance, watchdog=wd,
                         tool=aug, bonds=list(bonds), sinks=[sink])
        return sim, aug, sink

    def restore(self, st, arr, wmotion, threads, warnings):
        aug = restore_auger_wall(self.world, wmotion, MAT_STEEL, arr)
        self.sink = Sink.from_checkpoint(arr)
        self.bonds = self.restore_bonds(arr)
        sim = restore_simulation(Simulation, st, self.world.materials, threads=threads,
                                 tool=aug, bonds=[self.bonds] if self.bonds is not None else [],
                                 sinks=[self.sink], warnings=warnings)
        return sim, aug

    def restore_bonds(self, arr):
        return None

    # -- charge
    def sphere_mass(self, r):
        return self.world.materials[MAT_CHIP].density * 4.0 / 3.0 * np.pi * r ** 3

    def pack(self, z0, gravity, progress=None) -> Charge:
        """Insertion, rain-and-settle with the tool at rest at z_tool = z0, trim to h_bed."""
        return self.charge_of(self.pack_bed(z0, gravity, progress))

    def pack_bed(self, z0, gravity, progress=None) -> PK.Bed:
        params, sec, world = self.params, self.sec, self.world
        rng = PK.rng_for(params.seed)
        d, x = insert_chips(params, sec, world, z0, 0.5, rng)
        r = 0.5 * d
        mass = self.sphere_mass(r)
        dt, _, _ = time_step(params, world, r, mass)
        sim, _, _ = self.simulation(x, r, RestMotion(z0), sec.settle_gravity, dt,
                                    settle_scale(mass.sum(), sec, world), measured=False)
        steps = settle(sim, sec, dt, gravity, lambda s: s.v, progress)
        xs, rs = sim.by_id("x"), sim.by_id("r")
        keep = PK.trim_to_height(xs, rs, sec.h_bed)
        return PK.Bed(x=xs[keep].copy(), r=rs[keep].copy(), n_inserted=int(r.size),
                      settle_time_s=sim.time, settle_steps=steps, z_bottom=world.geom.z_bottom,
                      seed=int(params.seed))

    def charge_of(self, bed: PK.Bed) -> Charge:
        return Charge(bed.x, bed.r, bed_meta(bed))

    def start(self, ch: Charge, wmotion, gravity, dt, scale):
        """The run's engine and auger wall for the charge (the sink and bonds kept here)."""
        sim, aug, self.sink = self.simulation(ch.x, ch.r, wmotion, gravity, dt, scale,
                                              bonds=[ch.bonds] if ch.bonds is not None else [])
        self.bonds = ch.bonds
        return sim, aug

    def time_step(self, ch: Charge):
        return time_step(self.params, self.world, ch.r, self.sphere_mass(ch.r))

    def masses(self, ch: Charge):
        """(mass of each K_re body, mass of the largest chip)."""
        mass = self.sphere_mass(ch.r)
        m_chip = np.zeros(int(ch.chip_of.max()) + 1)
        np.add.at(m_chip, ch.chip_of, mass)
        return mass, float(m_chip.max())

    def initial_positions(self, ch: Charge, sim):
        return ch.x

    # -- bodies
    def positions(self, sim):
        return sim.by_id("x")

    def parked(self, sim):
        return self.sink.parked

    def outside(self, sim):
        x, r = sim.by_id("x"), sim.by_id("r")
        rho = np.hypot(x[:, 0], x[:, 1])
        return (rho > self.world.r_hole + 0.5 * r) | (x[:, 2] < -0.5 * r)

    def live_spheres(self, sim):
        return ~self.sink.parked[sim.ids]

    def crush_bodies(self, sim, idx):
        return np.unique(sim.ids[idx])

    def park(self, sim, ids, pos):
        inv = np.empty(sim.n, dtype=np.int64)
        inv[sim.ids] = np.arange(sim.n)
        k = inv[ids]
        sim.x[k] = pos
        sim.v[k] = 0.0
        sim.w[k] = 0.0
        sim.f[k] = -sim.m[k, None] * sim.gravity[None, :]
        sim.t[k] = 0.0
        self.sink.parked[ids] = True
        if self.bonds is not None:
            self.bonds.break_spheres(ids)
        self.sink.idx = np.flatnonzero(self.sink.parked[sim.ids]).astype(np.int64)

    def n_broken(self) -> int:
        return 0

    # -- checkpoint, output
    def checkpoint_arrays(self, sim) -> dict:
        return dict(self.sink.checkpoint_arrays())

    def sphere_parked(self, sim):
        return self.sink.parked.copy()

    def summary(self, run, s: dict) -> dict:
        """The summary with this fidelity's keys (s: the common summary)."""
        r_id = run.sim.by_id("r")
        s.update(d_min_m=float(r_id.min() * 2), d_max_m=float(r_id.max() * 2))
        return s
