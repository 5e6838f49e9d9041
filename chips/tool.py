"""The moving auger as an engine wall: geometry (chips.auger), kinematics (ToolMotion), material.

The engine calls `rebuild(sim, perm)` at each neighbour rebuild, `advance(t)` before the force
computation of a step and `add_forces(sim)` after the static walls."""
from __future__ import annotations

import numpy as np

from . import auger as A
from .kernels import auger as KA
from .kernels import auger_walls as ka
from .kernels.contact import N_HIST


class AugerWall:
    #: the rolling model sees the chip's spin relative to the tool's (True: frame-invariant,
    #: rpud's rule) or the chip's absolute spin (False: LIGGGHTS-PUBLIC 3.8's wall contacts,
    #: whose surface model passes only the particle's omega to the rolling model; a
    #: diagnostic, chips.transport.wall_rolling = "absolute", docs/chips_peer.md Causes)
    roll_wall_spin = True
    hist_cols = N_HIST    #: history columns per contact slot

    def __init__(self, geom: A.AugerGeometry, motion, material: int):
        self.geom = geom
        self.g = A.pack_auger(geom)
        self.ro = float(self.g[KA.G_RO])    #: candidate radius: the surface's largest rho
        self.motion = motion
        self.material = int(material)
        self.cand = np.zeros(0, dtype=np.int64)
        self.ahist = np.zeros((0, N_HIST))
        self.scratch = np.zeros((0, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS))
        self.skip = new_skip(0)
        if motion.t_s is not None:
            zmin = float(np.min(motion.z_m))
        else:
            zmin = -abs(motion.amplitude_m)
        self.zlow = geom.z_bottom - geom.tip_length + zmin
        self.advance(0.0)

    def advance(self, t: float):
        m = self.motion
        self.phi = m.phi(t)
        self.ztool = m.z(t)
        self.zdot = m.dz_dt(t)
        self.omega = m.omega_rad_s
        self.omega_roll = self.omega if self.roll_wall_spin else 0.0

    def rebuild(self, sim, perm):
        flags = np.zeros(sim.n, dtype=np.int8)
        ka.auger_candidates(sim.x, sim.r, sim.skin, self.ro, self.zlow, flags)
        cand = np.flatnonzero(flags).astype(np.int64)
        ahist = np.zeros((cand.size * ka.N_COMP, self.hist_cols))
        if self.cand.size and perm is not None:
            old_slot = np.full(sim.n, -1, dtype=np.int64)
            old_slot[self.cand] = np.arange(self.cand.size)
            ka.remap_auger_history(cand, ahist, old_slot, perm.astype(np.int64), self.ahist)
        self.cand, self.ahist = cand, ahist
        self.scratch = self.new_scratch(cand.size)
        self.skip = new_skip(cand.size)

    def new_scratch(self, n: int) -> np.ndarray:
        """The contact kernel's work rows for n candidates."""
        return np.zeros((n, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS))

    def add_forces(self, sim):
        if self.cand.size == 0:
            return
        self.contact_forces(sim, sim.f, sim.t)

    def contact_forces(self, sim, f, t):
        """Add the auger's contact forces on the candidates to f, t (the analytic surface;
        `chips.mesh_wall.MeshAugerWall` overrides this with the triangle mesh)."""
        # one block (one thread): the serial build, as the engine's pair pass
        kern = ka.auger_forces.serial if sim.bounds.size == 2 else ka.auger_forces
        kern(sim.x, sim.v, sim.w, sim.r, sim.m, sim.mat, self.cand, self.ahist, self.scratch,
             self.skip, self.g, self.phi, self.ztool, self.omega, self.omega_roll, self.zdot,
             self.material, sim.ptab, sim._rolling_code, sim.dt, f, t)

    def memory_bytes(self) -> int:
        return self.cand.nbytes + self.ahist.nbytes + self.scratch.nbytes + self.skip.nbytes


def new_skip(n: int) -> np.ndarray:
    """The free-candidate rows of n candidates, all 'test fully' (`auger_walls` docstring)."""
    out = np.zeros((n, ka.SKIP_COLS))
    out[:, 3] = -1.0
    return out
