"""Rigid three-sphere clumps inside the DEM engine: `ClumpSimulation` (a `chips.Simulation`).

The spheres of the clumps are the engine's particles for contact detection and forces (pair
list, walls, the auger - unchanged kernels); the bodies are integrated as rigid bodies:

    1. kick    v_b += dt/2 (F_b / M_b + g),  L_b += dt/2 T_b       (world frame)
    2. drift   x_b += dt v_b;  q_b, L_b by the NO_SQUISH splitting (`kernels.rigid.rotate_bodies`,
               Dullweber, Leimkuhler & McLachlan 1997; Miller et al. 2002)
    3. spheres x_s = x_b + R(q_b) d_s, v_s = v_b + w_b x R(q_b) d_s, w_s = w_b
               (`kernels.rigid.sphere_positions` / `sphere_velocities`); neighbour rebuild when a
               sphere moved more than skin/2
    4. forces  on the spheres (engine kernels), gathered onto the bodies:
               F_b = sum f_s, T_b = sum (t_s + R d_s x f_s) (`kernels.rigid.gather_wrench`)
    5. kick    as 1, with the new wrench

Mass and principal inertia of a body come from the union volume of its spheres
(`chips.clumps`, exact inclusion-exclusion), not from the sum of the spheres. Spheres of one
clump never interact: their pairs are removed from the pair list at every rebuild. In the
contact law (Tsuji dashpot) each sphere carries its share of the body's mass (body mass x its
volume fraction of the spheres). The body mass itself was tried first (as LIGGGHTS
`multisphere` does) and blew up the paper run after 0.23 s (watchdog: kinetic energy x130 in
100 steps): the effective mass of a contact on a rotating body is below M, so a dashpot sized
for M over-damps past the explicit stability limit.

Bodies can be frozen (`frozen[b] = True`): not integrated (the transport scene parks chips that
left the domain this way). Checkpoint/resume of clump runs: the transport scene (chips/scenes/transport/clumps.py) and
the repose pour save the rigid-body arrays beside the engine state (`chips.checkpoint.
clump_arrays`, restored by `chips.checkpoint.restore_simulation`; docs/chips_checkpoint.md).
"""
from __future__ import annotations

import numpy as np

from .engine import Simulation
from .kernels import integrate as ki
from .kernels import neighbours as kn
from .kernels import rigid as RG


class ClumpSimulation(Simulation):
    """Rigid clumps of spheres (module docstring).

    com (nb, 3), quat (nb, 4) (w, x, y, z; body -> world), body_mass (nb,), body_inertia
    (nb, 3) principal moments, owner (ns,) body of each sphere, offsets (ns, 3) sphere centres in
    the body (principal) frame, radius (ns,), material (ns,); other keywords as Simulation
    (without x, r, v, w)."""

    #: the bodies are integrated here, not by the sphere kernels: no one-region step
    _fuse_step = False

    def __init__(self, com, quat, body_mass, body_inertia, owner, offsets, radius, material,
                 materials, ptab, *, vel=None, lw=None, **kw):
        self.nb = int(np.asarray(com).shape[0])
        self.com = np.array(com, dtype=np.float64).reshape(self.nb, 3)
        q = np.array(quat, dtype=np.float64).reshape(self.nb, 4)
        self.quat = q / np.linalg.norm(q, axis=1)[:, None]
        self.bmass = np.asarray(body_mass, dtype=np.float64).reshape(self.nb)
        self.binv = 1.0 / self.bmass
        self.binertia = np.asarray(body_inertia, dtype=np.float64).reshape(self.nb, 3)
        self.vel = np.zeros((self.nb, 3)) if vel is None else np.array(vel, float).reshape(-1, 3)
        self.lw = np.zeros((self.nb, 3)) if lw is None else np.array(lw, float).reshape(-1, 3)
        self.frozen = np.zeros(self.nb, dtype=np.bool_)
        self.owner_id = np.ascontiguousarray(owner, dtype=np.int64)
        self.offsets_id = np.ascontiguousarray(offsets, dtype=np.float64).reshape(-1, 3)
        ns = self.owner_id.size
        if self.owner_id.min() < 0 or self.owner_id.max() >= self.nb:
            raise ValueError(f"owner: allowed: body indices 0..{self.nb - 1}")
        bad = ~(np.isfinite(self.bmass) & (self.bmass > 0))
        if bad.any():
            raise ValueError(f"body_mass[{np.flatnonzero(bad)[0]}]: allowed: finite, > 0")
        self.omega = np.zeros((self.nb, 3))
        RG.angular_velocity(self.quat, self.lw, self.binertia, self.omega)
        x = np.empty((ns, 3))
        RG.sphere_positions(self.com, self.quat, self.owner_id, self.offsets_id, x)
        v = np.empty((ns, 3))
        RG.sphere_velocities(self.com, self.vel, self.omega, self.quat, self.owner_id,
                             self.offsets_id, v)
        self.bforce = np.zeros((self.nb, 3))
        self.btorque = np.zeros((self.nb, 3))
        self._own = self.owner_id
        self._off = self.offsets_id
        super().__init__(x, radius, material, materials, ptab, v=v, w=self.omega[self.owner_id],
                         **kw)
        # contact effective mass: each sphere's share of its body's mass (module docstring)
        share_id = sphere_share_mass(self.bmass, self.owner_id, radius)
        self.m = share_id[self.ids].copy()
        self.inv_m = 1.0 / self.m
        self.compute_forces()
        self._gather()

    # ---------------------------------------------------------------- lists
    def rebuild(self, carry_history=True):
        super().rebuild(carry_history)
        own = self.owner_id[self.ids]
        keep = np.empty(self.nbr.size, dtype=np.bool_)
        counts = kn.keep_inter_body(self.rowptr, self.nbr, own, keep)
        rowptr = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(counts, out=rowptr[1:])
        self.rowptr = rowptr
        self.nbr = np.ascontiguousarray(self.nbr[keep])
        self.hist = np.ascontiguousarray(self.hist[keep])
        self._plan_blocks()
        self._own = np.ascontiguousarray(own)
        self._off = np.ascontiguousarray(self.offsets_id[self.ids])

    # ---------------------------------------------------------------- step
    def _gather(self):
        RG.gather_wrench(self.com, self.quat, self._own, self._off, self.f, self.t,
                         self.bforce, self.btorque)

    def sync_spheres(self):
        """The spheres follow the bodies: their positions, velocities and spins from the body
        state (after every body drift, and after a body state was set by hand)."""
        RG.sync_spheres(self.com, self.vel, self.quat, self.lw, self.binertia, self._own,
                        self._off, self.omega, self.x, self.v, self.w)

    # the integrate phases of the engine step (chips.engine docstring: 1, 2 and 8), one kernel
    # call each (`chips.kernels.rigid`, the fused phases)
    def _integrate_first(self, pending: bool):
        """Phase 1 for the bodies: kick, drift, rotation, then the spheres follow (module
        docstring, 1-3). A pending second half of the last step is done first."""
        g = self.gravity
        RG.integrate_first(self.com, self.vel, self.quat, self.lw, self.binv, self.binertia,
                           self.frozen, self._own, self._off, self.f, self.t, self.bforce,
                           self.btorque, self.omega, self.x, self.v, self.w,
                           g[0], g[1], g[2], self.dt, pending)

    def _displacement2(self) -> float:
        return ki.max_displacement2(self.x, self.x0)

    def _integrate_second(self):
        """Phase 8 for the bodies: gather the sphere forces, kick, sphere velocities (module
        docstring, 4-5)."""
        g = self.gravity
        RG.integrate_second(self.com, self.vel, self.quat, self.lw, self.binv, self.binertia,
                            self.frozen, self._own, self._off, self.f, self.t, self.bforce,
                            self.btorque, self.omega, self.v, self.w, g[0], g[1], g[2], self.dt)

    # ---------------------------------------------------------------- diagnostics
    def kinetic_energy(self) -> tuple[float, float]:
        live = ~self.frozen
        et = 0.5 * float(np.sum(self.bmass[live] * np.sum(self.vel[live] ** 2, axis=1)))
        er = float(np.sum(RG.rotational_energy(self.quat[live], self.lw[live],
                                               self.binertia[live])))
        return et, er

    def body_positions_of_spheres(self) -> np.ndarray:
        return self.com[self.owner_id]


def scaled_bodies(template, d_eq):
    """Bodies of chips that are `template` (a `chips.clumps.ClumpProperties`) scaled to the
    volume-equivalent diameters d_eq (N,): mass ~ k^3, principal inertia ~ k^5, offsets and
    radii ~ k with k = d_eq / template.d_eq (geometric similarity of the rigid body).
    Returns (mass (N,), inertia (N, 3), owner (3N,), offsets (3N, 3), radius (3N,))."""
    d = np.asarray(d_eq, dtype=np.float64).reshape(-1)
    k = d / template.d_eq
    ns = template.radii.size
    mass = template.mass * k ** 3
    inertia = template.principal_moments[None, :] * (k ** 5)[:, None]
    owner = np.repeat(np.arange(d.size), ns)
    offsets = (template.offsets[None, :, :] * k[:, None, None]).reshape(-1, 3)
    radius = (template.radii[None, :] * k[:, None]).reshape(-1)
    return mass, inertia, owner, offsets, radius


def sphere_share_mass(body_mass, owner, radius):
    """Each sphere's share of its body's mass by sphere volume: the contact mass the engine
    uses for clumps (ClumpSimulation) and hence the mass of the Hertz time-step limit."""
    r3 = np.asarray(radius, dtype=np.float64) ** 3
    tot = np.zeros(np.asarray(body_mass).size)
    np.add.at(tot, owner, r3)
    return np.asarray(body_mass)[owner] * r3 / tot[owner]


def random_quaternions(n, rng):
    """n uniformly random orientations (normalised 4-D Gaussian, Shoemake 1992)."""
    q = rng.normal(size=(int(n), 4))
    return q / np.linalg.norm(q, axis=1)[:, None]
