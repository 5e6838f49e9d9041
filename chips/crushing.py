"""The crushing rule of the chips (`chips.crushing.rule = "strength"`): a chip breaks where a chip
of the REAL stiffness would, whatever the stiffness reduction of the simulation.

Why one threshold cannot do it (issue 16): the simulated chip is ~3000x softer than rock (G 1e7
Pa instead of 3e10 Pa). Under an imposed displacement the real force at the same overlap is
(E*_real / E*_sim) times the simulated one; under an imposed force the force is the same and
only the overlap differs; in a collision at a given speed the peak force scales as E*^(2/5). So
the rule judges each contact state by the quantity that does not depend on the stiffness:

* pinch - the chip belongs to a chain of touching chips that touches a moving rigid surface
  (the tool; a plane with a velocity) and a static one (the hole bottom, the borehole wall): the
  closure of the chain is imposed by the motion, the overlaps are geometric and the same at
  every stiffness. The chip breaks when an overlap of its contacts reaches the real crushing
  overlap delta_c (below).
* collision - a contact that began within the step, approaching at v_n: the chip breaks when
  the impact energy 1/2 m* v_n^2 exceeds the energy the real contact stores at the crushing
  force, U_c (the specific breakage energy U_c / m of the chip; an elastic estimate, losses
  before the peak neglected). The impact speed is set by the flow, not by the stiffness.
* load - any other contact: the chip breaks when the elastic Hertz force of a contact reaches
  its crushing force F_c (a force set by the loads - weight, a preload - is the same at every
  stiffness).

Each test is a lower bound of the real contact's load (the simulated force of a pinch is below
the real one, the simulated peak force of a collision too), so a chip crushed by one is crushed
in reality; the rule's one classification error is a force-loaded chain that touches the tool
and a wall (the whole bed does): it is judged by overlap, which is correct only while the
simulated overlap of the transport loads stays below delta_c - at the reference stiffness
reduction the overlaps of a resting bed's weight are ~500x below delta_c (0.0018 delta_c in the
3-layer bed of tests/chips/test_crushing.py), and the crushes of the transport runs happen at
F_sim / F_c = E*_sim / E*_real, in wedges and under the tool end (docs/chips_crushing.md
measures where the stiffness reduction still moves K_re).

Formulas (the one place of each; `kernels.crush` evaluates them per contact):

    sigma_0(d) = strength (d / d_ref)^(-3/m)     particle tensile strength with the Weibull size
                 effect: McDowell & Bolton 1998, Geotechnique 48(5):667, eq. 5; m for natural
                 grains 3-10: McDowell & Amon 2000, Soils Found. 40(5):133
    F_c(d)     = sigma_0(d) d^2                   crushing force of a particle in diametral
                 compression, the definition of its tensile strength: Jaeger 1967, Int. J. Rock
                 Mech. Min. Sci. 4:219; McDowell & Bolton 1998
    strength   = 10 MPa at d_ref = 50 mm          basalt (the lunar mare rock and the simulant's
                 parent rock), Brazilian tensile strength of intact specimens 6-29 MPa: Lama &
                 Vutukuri 1978, Handbook on Mechanical Properties of Rocks vol. II (a project
                 assumption at the low end for the fractured lunar rock; charted x0.3 .. x3)
    delta_c    = (3 F_c / (4 E*_real sqrt(R*)))^(2/3)   Hertz 1882 (Johnson 1985, Contact
                 Mechanics, eq. 4.23) with the real E* (1/E* = sum (1 - nu^2)/E, the chip's
                 real Young's modulus `youngs_modulus`, the steel's as configured)
    U_c        = 2/5 F_c delta_c                  elastic energy of that contact at F_c
                 (the integral of F = 4/3 E* sqrt(R*) delta^1.5)
    v_b        = sqrt(2 U_c / m*)                 breakage speed of a collision (m* = the
                 reduced mass; m of the chip on a wall)

With the reference values: d = 0.5 mm -> sigma_0 = 158 MPa, F_c = 40 N; on a rock wall
delta_c = 5 % of the radius (the simulated chip reaches 40 N only far beyond its radius),
v_b = 46 m/s (no collision of the scene comes close).

A crushed chip becomes fines: the scene removes it from the flow (parked like a discharged
chip, `chips.sink`) and keeps its mass in the ledger as fines left in the hole, by cause.
"""
from __future__ import annotations

import math

import numpy as np

from .kernels import crush as kcr
from .materials import Material, effective_youngs_modulus

#: the causes of a crush, in the order the rule assigns them (a chip has one)
CAUSES = ("collision", "pinch", "load")


def particle_strength(d, sec) -> np.ndarray:
    """sigma_0(d) (Pa) of chips of diameter d (module docstring); sec: `params.Crushing`."""
    d = np.asarray(d, dtype=float)
    return sec.strength * (d / sec.d_ref) ** (-3.0 / sec.weibull_modulus)


def crushing_force(d, sec) -> np.ndarray:
    """F_c(d) = sigma_0(d) d^2 (N)."""
    d = np.asarray(d, dtype=float)
    return particle_strength(d, sec) * d * d


def crushing_overlap(f_crush: float, r_eff: float, e_star: float) -> float:
    """delta_c (m) of a contact (R*, real E*) at the crushing force."""
    return float(kcr.crushing_overlap(float(f_crush), float(r_eff), float(e_star)))


def breakage_energy(f_crush: float, r_eff: float, e_star: float) -> float:
    """U_c = 2/5 F_c delta_c (J)."""
    return 0.4 * f_crush * crushing_overlap(f_crush, r_eff, e_star)


def breakage_speed(f_crush: float, r_eff: float, e_star: float, m_eff: float) -> float:
    """v_b = sqrt(2 U_c / m*) (m/s)."""
    return math.sqrt(2.0 * breakage_energy(f_crush, r_eff, e_star) / m_eff)


def real_materials(materials, reduced: Material, youngs_modulus: float) -> list:
    """The materials with the reduced chip material (`reduced`, compared by value) at the real
    Young's modulus; the others (steel) as they are."""
    return [Material(m.density, youngs_modulus, m.poisson_ratio) if m == reduced else m
            for m in materials]


def real_pair_moduli(materials) -> np.ndarray:
    """E*_real of every material pair (n_materials, n_materials)."""
    k = len(materials)
    out = np.empty((k, k))
    for a in range(k):
        for b in range(k):
            out[a, b] = effective_youngs_modulus(materials[a], materials[b])
    return out


class CrushRule:
    """The rule on a `Simulation`: an engine hook (put it in `sim.sinks`, before a sink) whose
    force phase scans the contacts that began within the step for collisions, and an observer
    (every `sec.interval` steps) that classifies the contacts (pinch / load, module docstring)
    and calls on_crush(sim, idx, cause) with the current indices of the spheres that break and
    their cause (one of CAUSES).

    Arguments: sec (`params.Crushing`), the radius of each sphere by input id, the real
    materials (`real_materials`: same indices as the simulation's), the tool (an `AugerWall`
    or None), live(sim) -> bool per sphere in the current order (parked spheres are False),
    body_of (the rigid body of each sphere by input id, clumps; None for free spheres)."""

    def __init__(self, sec, r_by_id, materials_real, on_crush, *, tool=None, live=None,
                 body_of=None):
        self.sec = sec
        self.interval = int(sec.interval)
        self.fc = crushing_force(2.0 * np.asarray(r_by_id, dtype=float), sec)
        self.ereal = real_pair_moduli(materials_real)
        self.on_crush = on_crush
        self.tool = tool
        self.live = live
        #: rigid body of each sphere by input id (clumps: their spheres share load without a
        #: pair contact) or None
        self.body_of = None if body_of is None else np.asarray(body_of, dtype=np.int64)
        self.hit = np.zeros(self.fc.size)        # latched collision ratio, current order
        self.peak = {c: 0.0 for c in CAUSES}     # largest ratio seen (1 = crushing)
        self._fc_cur = None
        self._body_cur = None
        self._ids = None
        self._empty = np.zeros(0, dtype=np.int64)
        self._touch0 = np.zeros(0, dtype=np.uint8)

    # -- hook (phase 7 of the step, before the sink)
    def advance(self, t):
        pass

    def rebuild(self, sim, perm):
        if perm is not None:
            self.hit = np.ascontiguousarray(self.hit[perm])
        self._fc_cur = np.ascontiguousarray(self.fc[sim.ids])
        self._body_cur = None

    def _fc(self, sim):
        if self._fc_cur is None or self._fc_cur.size != sim.n:
            self._fc_cur = np.ascontiguousarray(self.fc[sim.ids])
        return self._fc_cur

    def _body(self, sim):
        """body_of in the current order (the order changes only at a neighbour rebuild)."""
        if self._body_cur is None or self._body_cur.size != sim.n:
            self._body_cur = np.ascontiguousarray(self.body_of[sim.ids])
        return self._body_cur

    def collision_arrays(self, sim):
        """(fc, ereal, hit) in the current order, for the engine's force pass."""
        return self._fc(sim), self.ereal, self.hit

    def add_forces(self, sim):
        """The per-step collision scan (no force is changed). From the second step on it runs
        inside the engine's half-list force pass (`Simulation.scan_in_force_pass`: the same
        per-contact code, `kernels.crush.pair_hits` and `wall_hits`, without a second pass over
        the list); here on the first step, and every step of a full-list engine."""
        if sim.collision_hook is self and sim.half:
            return
        sim.scan_in_force_pass(self)
        kcr.scan_contacts(sim.x, sim.v, sim.r, sim.m, sim.mat, sim.rowptr, sim.nbr, sim.planes,
                          sim.cylinders, sim.wrowptr, sim.wnbr, sim.ptab, self.ereal,
                          self._fc(sim), sim.dt, self.hit, self.hit, self.hit,
                          self._touch0, self._empty)

    def memory_bytes(self) -> int:
        return self.fc.nbytes + self.hit.nbytes

    # -- observer
    def ratios(self, sim) -> dict:
        """Per sphere (current order): the pinch, load and collision ratios (>= 1 breaks), and
        whether it is pinched."""
        n = sim.n
        fc = self._fc(sim)
        pinch, load, hit = np.zeros(n), np.zeros(n), self.hit.copy()
        touch = np.zeros(n, dtype=np.uint8)
        parent = np.arange(n, dtype=np.int64)
        kcr.scan_contacts(sim.x, sim.v, sim.r, sim.m, sim.mat, sim.rowptr, sim.nbr, sim.planes,
                          sim.cylinders, sim.wrowptr, sim.wnbr, sim.ptab, self.ereal, fc,
                          sim.dt, pinch, load, hit, touch, parent)
        t = self.tool
        if t is not None and t.cand.size:
            kcr.scan_tool(sim.x, sim.r, sim.mat, t.cand, t.g, t.phi, t.ztool, t.material,
                          sim.ptab, self.ereal, fc, np.zeros((3, 8)), pinch, load, touch,
                          t.skip)
        if self.body_of is not None:
            kcr.union_bodies(parent, self._body(sim))
        pin = np.zeros(n, dtype=np.uint8)
        kcr.pinched(parent, touch, pin)
        return {"pinch": pinch, "load": load, "collision": hit, "pinched": pin.view(bool)}

    def __call__(self, sim):
        """The observer: classify (`kernels.crush.classify`: the largest ratio of each cause
        over the live spheres into peak, each sphere's first cause >= 1), reset the latched
        collisions and crush what breaks, cause by cause."""
        q = self.ratios(sim)
        live = np.ones(sim.n, np.bool_) if self.live is None else \
            np.ascontiguousarray(self.live(sim), dtype=np.bool_)
        peak = np.array([self.peak[c] for c in CAUSES])
        cause = np.empty(sim.n, dtype=np.int64)
        nb = kcr.classify(q["collision"], q["pinch"], q["load"], q["pinched"], live, peak, cause)
        self.peak = dict(zip(CAUSES, (float(v) for v in peak)))
        self.hit[:] = 0.0
        if nb == 0:
            return
        for code, name in enumerate(CAUSES):
            idx = np.flatnonzero(cause == code)
            if idx.size:
                self.on_crush(sim, idx, name)

    # -- checkpoint
    def checkpoint_arrays(self) -> dict:
        return {"crush_hit": self.hit, "crush_peak": np.array([self.peak[c] for c in CAUSES])}

    def restore(self, arr):
        if "crush_hit" in arr:
            self.hit = np.ascontiguousarray(arr["crush_hit"], dtype=np.float64)
            self.peak = dict(zip(CAUSES, (float(v) for v in arr["crush_peak"])))
