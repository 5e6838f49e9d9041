"""The `transport` scene with bonded three-sphere agglomerates (fidelity "bonded").

Each chip is three touching equal spheres (`chips.bonds.bonded_agglomerate`: volume exactly
pi d^3/6 for the chip's PSD diameter d) held by Potyondy-Cundall parallel bonds (C3's kernel
`chips.kernels.bonds.bond_forces`: incremental normal/shear forces and twisting/bending moments,
breakage at the critical normal or shear stress, a broken bond never re-forms). The spheres are
ordinary engine particles (each integrated on its own; the Hertz contact of a bonded pair acts
in parallel with the bond and starts unloaded because the spheres touch). The bond forces enter
through an engine hook (`BondHook`, called after the walls and the auger in every force pass).

Packing: as for clumps (bounding sphere of each agglomerate inserted without overlap, random
orientation from the packing generator, rain-and-settle, gravity ramp, trim per chip); the
bonds are then formed anew, unloaded, in the settled configuration.

K_re, the discharge ledger and the parking act per SPHERE (mass-weighted): a chip that breaks
is followed fragment by fragment; for intact chips this differs from a centre-of-mass criterion
only while a chip straddles z_d. A parked sphere's bonds are broken at parking (they would
otherwise keep an incremental load that no longer describes anything). Broken bonds over time
are an output (`broken_bonds`, CSV column).
"""
from __future__ import annotations

import numpy as np

from ... import bonds as B
from ... import packing as PK
from ...clumps import shape_centres
from ...kernels import bonds as KB
from ...kernels import rigid as RG
from ...motion import RestMotion
from .charge import insert_chips, settle, settle_scale
from .fidelity import Charge, Spheres
from .world import MAT_CHIP, time_step


class BondHook:
    """Engine hook (moving-wall interface): parallel-bond forces on the spheres."""

    def __init__(self, bi_id, bj_id, tab):
        self.bi_id = np.ascontiguousarray(bi_id, dtype=np.int64)
        self.bj_id = np.ascontiguousarray(bj_id, dtype=np.int64)
        self.tab = np.ascontiguousarray(tab, dtype=np.float64)
        self.state, self.broken = B.new_state(self.bi_id.size)
        self.bi = self.bi_id.copy()
        self.bj = self.bj_id.copy()

    def advance(self, t):
        pass

    def rebuild(self, sim, perm):
        inv = np.empty(sim.n, dtype=np.int64)
        inv[sim.ids] = np.arange(sim.n)
        self.bi = inv[self.bi_id]
        self.bj = inv[self.bj_id]

    def add_forces(self, sim):
        if self.bi.size:
            KB.bond_forces(sim.x, sim.v, sim.w, sim.r, self.bi, self.bj, self.tab, self.state,
                          self.broken, sim.dt, sim.f, sim.t)

    def break_spheres(self, ids):
        """Break every bond of the spheres `ids` (input order)."""
        hit = np.isin(self.bi_id, ids) | np.isin(self.bj_id, ids)
        self.broken[hit] = 1
        self.state[hit] = 0.0

    @property
    def n_broken(self) -> int:
        return B.broken_count(self.broken)

    def memory_bytes(self):
        return self.state.nbytes + self.tab.nbytes + 4 * self.bi.nbytes

    def checkpoint_arrays(self) -> dict:
        return {"bond_bi_id": self.bi_id, "bond_bj_id": self.bj_id, "bond_tab": self.tab,
                "bond_state": self.state, "bond_broken": self.broken, "bond_bi": self.bi,
                "bond_bj": self.bj}

    @classmethod
    def from_checkpoint(cls, arr) -> "BondHook":
        b = cls(arr["bond_bi_id"], arr["bond_bj_id"], arr["bond_tab"])
        b.state = np.ascontiguousarray(arr["bond_state"], dtype=np.float64)
        b.broken = np.ascontiguousarray(arr["bond_broken"], dtype=np.uint8)
        b.bi = arr["bond_bi"].astype(np.int64)
        b.bj = arr["bond_bj"].astype(np.int64)
        return b


def agglomerate_charge(sec, d, com, rng, density):
    """Sphere centres/radii and bond arrays of agglomerates of diameters d at centres com."""
    bp = B.BondParams(**{k: getattr(sec, "bond_" + k) for k in
                         ("normal_stiffness", "shear_stiffness", "normal_strength",
                          "shear_strength", "scale")})
    x, r, bi, bj, tabs, owner = [], [], [], [], [], []
    q = rng.normal(size=(d.size, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    for c in range(d.size):
        ag = B.bonded_agglomerate(float(d[c]), sec.clump_shape, bp, density)
        rot = RG.quat_to_matrix(q[c])
        base = 3 * c
        x.append(com[c] + ag.offsets @ rot.T)
        r.append(ag.radii)
        bi.append(ag.bi + base)
        bj.append(ag.bj + base)
        tabs.append(ag.table)
        owner.append(np.full(3, c))
    return (np.concatenate(x), np.concatenate(r), np.concatenate(bi), np.concatenate(bj),
            np.concatenate(tabs), np.concatenate(owner), bp)


def bounding_unit(shape) -> float:
    """Bounding-sphere radius of an agglomerate / its d_eq (touching spheres, R = d/(2 3^1/3))."""
    R = 0.5 / 3.0 ** (1.0 / 3.0)
    c = shape_centres(shape, R, 2.0)
    c = c - c.mean(0)
    return float(np.max(np.linalg.norm(c, axis=1)) + R)


class Bonded(Spheres):
    """Fidelity "bonded" (module docstring)."""

    name = "bonded"

    def pack(self, z0, gravity, progress=None) -> Charge:
        """(Spheres of the agglomerates, their BondHook, chip of each sphere) - module
        docstring."""
        params, sec, world = self.params, self.sec, self.world
        rng = PK.rng_for(params.seed)
        d, com = insert_chips(params, sec, world, z0, bounding_unit(sec.clump_shape), rng,
                              "agglomerate")
        dens = world.materials[MAT_CHIP].density
        x, r, bi, bj, tab, owner, _ = agglomerate_charge(sec, d, com, rng, dens)
        mass = self.sphere_mass(r)
        dt, _, _ = time_step(params, world, r, mass)
        hook = BondHook(bi, bj, tab)
        sim, _, _ = self.simulation(x, r, RestMotion(z0), sec.settle_gravity, dt,
                                    settle_scale(mass.sum(), sec, world), measured=False,
                                    bonds=[hook])
        steps = settle(sim, sec, dt, gravity, lambda s: s.v, progress)
        xs, rs = sim.by_id("x"), sim.by_id("r")
        top = np.full(d.size, -np.inf)
        np.maximum.at(top, owner, xs[:, 2] + rs)
        keep_chip = top <= sec.h_bed
        keep = keep_chip[owner]
        new_id = -np.ones(r.size, dtype=np.int64)
        new_id[keep] = np.arange(int(keep.sum()))
        bk = keep[bi] & keep[bj]
        bed = PK.Bed(x=xs[keep].copy(), r=rs[keep].copy(), n_inserted=int(d.size),
                     settle_time_s=sim.time, settle_steps=steps, z_bottom=world.geom.z_bottom,
                     seed=int(params.seed))
        hook = BondHook(new_id[bi[bk]], new_id[bj[bk]], tab[bk])   # formed anew, unloaded
        new_chip = np.cumsum(keep_chip) - 1
        ch = self.charge_of(bed)
        ch.chip_of = new_chip[owner[keep]].astype(np.int64)
        ch.n_chips = int(keep_chip.sum())
        ch.bonds = hook
        return ch

    def start(self, ch: Charge, wmotion, gravity, dt, scale):
        sim, aug = super().start(ch, wmotion, gravity, dt, scale)
        m_s, i_s = sim.by_id("m"), sim.by_id("inertia")
        dt_b = B.bond_critical_dt(m_s, i_s, ch.bonds.bi_id, ch.bonds.bj_id, ch.bonds.tab)
        if dt > dt_b and not self.params.unsafe_dt:
            raise ValueError(f"dt = {dt:.4g} s exceeds the parallel-bond limit {dt_b:.4g} s "
                             "(chips.bonds.bond_critical_dt); allowed: dt <= that limit")
        return sim, aug

    def restore_bonds(self, arr):
        return BondHook.from_checkpoint(arr)

    def n_broken(self) -> int:
        return self.bonds.n_broken

    def checkpoint_arrays(self, sim) -> dict:
        return dict(super().checkpoint_arrays(sim), **self.bonds.checkpoint_arrays())

    def summary(self, run, s: dict) -> dict:
        s = super().summary(run, s)
        # bonds broken by the flow (parking breaks the bonds of discharged spheres too)
        s["K_re_basis"] = "sphere mass (bonded chips are followed fragment by fragment)"
        return s
