"""The DEM engine: particle state (structure of arrays) and the step loop.

One step (`Simulation._step`; velocity Verlet, `kernels.integrate`), in this order and nowhere
else (as the fixes of a LIGGGHTS input run in their order):

    1. integrate, first half   kick + drift, track the largest displacement since the last build
    2. neighbours              rebuild (re-sort by cell, new list, carry the contact history)
                               only when a particle has moved more than skin/2
    3. pair forces             hertz + history + rolling over the neighbour list
    4. walls                   planes, cylinders (fused with 3 into one pass on the half list)
    5. tool                    the moving wall (the auger): moved to the step's time, its contacts
    6. bonds                   bonded-particle forces (parallel bonds of agglomerates)
    7. sinks                   act last on the summed forces: hold their particles at rest
    8. integrate, second half  kick with the new forces (gravity added here and in 1)
    9. output                  time series, watchdog, frames, checkpoints (every k steps; `run`)

The hooks are named keywords of `Simulation`, each with a small protocol (`Tool`, `Hook`):
`tool` (one, or None), `bonds` and `sinks` (sequences). A fidelity with other bodies overrides
only the integrate phases 1, 2 (its displacement) and 8 (`chips.clump_engine`: rigid clumps).

Python orchestrates; the numba kernels under `chips.kernels` do the work on plain arrays.
The pair list is a half list (each pair once, Newton's third law) on any thread count: threads
own slabs of rows and write partners outside their slab to ghost buffers (`kernels.forces`).
`full_list=True` selects the full list (each pair in both rows; kept as a measured alternative).
On two or more threads a step whose first half is fused with the pending second half runs
phases 1, 3 and 4 in one parallel region (`kernels.forces.step_forces`: kick-drift, a barrier
inside the region, the force pass; the rebuild check of phase 2 between them, and a due rebuild
leaves the forces to the ordinary phases): one region start and join per step instead of two
(docs/performance.md, "one parallel region per step"; `chips.one_region`). On one block (one
thread) the same phases are one serial call (`kernels.forces.kick_and_forces`): the same bits
as the two kernels (the kicks neither reassociate nor fuse multiply-adds), one call's dispatch
less per step.
A hook that scans the contacts every step without changing forces (the crushing rule's
collision scan) may ask the half-list pass of phases 3 + 4 to run its scan inside the pass
(`Simulation.scan_in_force_pass`): the same per-contact code, no second pass over the list.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from . import _jit
from .kernels import contact as kc
from .kernels import forces as kf
from .kernels import integrate as ki
from .kernels import neighbours as kn
from .kernels import walls as kw
from .one_region import OneRegionStep


class BlowUpError(RuntimeError):
    """The watchdog stopped a run (kinetic energy NaN or jumping); carries step and reason."""

    def __init__(self, step: int, reason: str):
        super().__init__(f"watchdog stopped the run at step {step}: {reason}")
        self.step = step
        self.reason = reason


@dataclass
class Watchdog:
    """Stops a run whose kinetic energy turns non-finite or grows by more than `factor` times
    (previous value + `energy_scale`) between two checks `interval` steps apart."""

    interval: int = 100
    factor: float = 10.0
    energy_scale: float = 0.0


class Hook(Protocol):
    """A bond set or a sink of the step (phases 6, 7 of the module docstring)."""

    def rebuild(self, sim: "Simulation", perm) -> None:
        """At every neighbour rebuild, after the particles were re-sorted: perm[new] = old
        index (None at the first build: nothing to carry)."""

    def add_forces(self, sim: "Simulation") -> None:
        """Its phase of the step: bonds add to sim.f / sim.t; a sink sets them for the
        particles it holds (it runs after every other force)."""

    def memory_bytes(self) -> int:
        """Bytes of its persistent arrays."""


class Tool(Hook, Protocol):
    """The moving wall of the step (phase 5): a `Hook` that also moves with time."""

    def advance(self, t: float) -> None:
        """Move to the time t (the engine calls it before the tool's add_forces)."""


class Simulation(OneRegionStep):
    """Spheres between walls. All arrays SI, shape (N, 3) or (N,).

    Parameters: positions x, radii r, material index per particle (into `materials`), the pair
    table `ptab` (`materials.pair_table`), `planes` (rows of `kernels.walls` PL_COLS),
    `cylinders` (CY_COLS rows), gravity vector, dt, skin, rolling model name, threads,
    domain box (lo, hi) that must contain every particle, initial overlap tolerance (fraction of
    the smaller radius); the hooks of the step (module docstring): `tool` (a `Tool`, the moving
    auger, or None), `bonds` and `sinks` (sequences of `Hook`).
    """

    def __init__(self, x, r, material, materials, ptab, *, planes=None, cylinders=None,
                 gravity=(0.0, 0.0, 0.0), dt, skin, rolling="epsd2", threads=1,
                 domain=None, v=None, w=None, overlap_tolerance=0.01, watchdog=None, tool=None,
                 bonds=(), sinks=(), full_list=False):
        x = np.ascontiguousarray(x, dtype=np.float64)
        r = np.ascontiguousarray(r, dtype=np.float64)
        n = x.shape[0]
        if x.ndim != 2 or x.shape[1] != 3:
            raise ValueError(f"positions shape = {x.shape}: allowed: (N, 3)")
        if r.shape != (n,):
            raise ValueError(f"radius shape = {r.shape}: allowed: ({n},)")
        if not np.all(np.isfinite(x)):
            raise ValueError("positions: contain NaN or inf; allowed: finite")
        bad = np.flatnonzero(~(r > 0) | ~np.isfinite(r))
        if bad.size:
            raise ValueError(f"radius[{bad[0]}] = {r[bad[0]]} m: allowed: > 0 and finite")
        if rolling not in kc.ROLLING_CODES:
            raise ValueError(f"rolling = {rolling!r}: allowed: {sorted(kc.ROLLING_CODES)}")
        if not (skin > 0):
            raise ValueError(f"skin = {skin} m: allowed: > 0")
        self.n = n
        self.materials = list(materials)
        self.ptab = np.ascontiguousarray(ptab, dtype=np.float64)
        mat = np.ascontiguousarray(material, dtype=np.int32).reshape(-1)
        if mat.shape != (n,) or mat.min(initial=0) < 0 or mat.max(initial=0) >= len(materials):
            raise ValueError(f"material index: allowed: 0..{len(materials) - 1} per particle")
        rho = np.array([materials[k].density for k in mat])
        self.planes = np.zeros((0, kw.PL_COLS)) if planes is None else np.ascontiguousarray(
            planes, dtype=np.float64).reshape(-1, kw.PL_COLS)
        self.cylinders = np.zeros((0, kw.CY_COLS)) if cylinders is None else \
            np.ascontiguousarray(cylinders, dtype=np.float64).reshape(-1, kw.CY_COLS)
        self._set_hooks(tool, bonds, sinks)
        self.gravity = np.asarray(gravity, dtype=np.float64).reshape(3)
        self.dt = float(dt)
        self.skin = float(skin)
        self.rolling = rolling
        self._rolling_code = kc.ROLLING_CODES[rolling]
        self.threads = _jit.set_threads(int(threads))
        self.half = not full_list
        self._init_fused()
        self.domain = None if domain is None else (np.asarray(domain[0], float),
                                                   np.asarray(domain[1], float))
        self.overlap_tolerance = float(overlap_tolerance)
        self.watchdog = watchdog or Watchdog()
        # particle state (kept sorted by cell; `ids` maps back to the input order)
        self.ids = np.arange(n, dtype=np.int64)
        self.x = x.copy()
        self.r = r.copy()
        self.mat = mat.copy()
        self.m = rho * (4.0 / 3.0) * np.pi * r ** 3
        self.inv_m = 1.0 / self.m
        self.inertia = 0.4 * self.m * r ** 2
        self.inv_i = 1.0 / self.inertia
        self.v = np.zeros((n, 3)) if v is None else np.array(v, dtype=np.float64).reshape(n, 3)
        self.w = np.zeros((n, 3)) if w is None else np.array(w, dtype=np.float64).reshape(n, 3)
        self.f = np.zeros((n, 3))
        self.t = np.zeros((n, 3))
        self.x0 = self.x.copy()
        self.wrowptr = np.zeros(n + 1, dtype=np.int64)
        self.wnbr = np.zeros(0, dtype=np.int32)
        self.whist = np.zeros((0, kc.N_HIST))
        self._disp = np.zeros(1)
        self.rowptr = np.zeros(n + 1, dtype=np.int64)
        self.nbr = np.zeros(0, dtype=np.int32)
        self.hist = np.zeros((0, kc.N_HIST))
        self.touch = np.zeros(0, dtype=np.uint8)
        self.step_count = 0
        self.time = 0.0
        self.rebuilds = 0
        self._ke_last = None
        self._check_inside()
        self.rebuild(carry_history=False)
        q, i, j = kn.max_overlap_ratio(self.x, self.r, self.rowptr, self.nbr)
        if q > self.overlap_tolerance:
            raise ValueError(
                f"initial overlap of particles {self.ids[i]} and {self.ids[j]} = {q:.3g} of the "
                f"smaller radius: allowed: <= overlap_tolerance = {self.overlap_tolerance}")
        self.compute_forces()

    def _set_hooks(self, tool, bonds, sinks):
        self.tool = tool
        self.bonds = list(bonds)
        self.sinks = list(sinks)

    def _hooks(self) -> list:
        """The hooks in the order of the step."""
        return ([] if self.tool is None else [self.tool]) + self.bonds + self.sinks

    # ------------------------------------------------------------------ checks
    def _check_inside(self):
        x, r = self.x, self.r
        if self.domain is not None:
            lo, hi = self.domain
            out = np.flatnonzero(np.any((x < lo) | (x > hi), axis=1))
            if out.size:
                k = out[0]
                raise ValueError(f"particle {self.ids[k]} at {x[k].tolist()} m is outside the "
                                 f"domain; allowed: {lo.tolist()} .. {hi.tolist()} m")
        for p, pl in enumerate(self.planes):
            d = (x - pl[:3]) @ pl[3:6]
            bad = np.flatnonzero(d < (1.0 - self.overlap_tolerance) * r)
            if bad.size:
                k = bad[0]
                raise ValueError(f"particle {self.ids[k]} at {x[k].tolist()} m: distance "
                                 f"{d[k]:.4g} m to plane {p}; allowed: >= its radius "
                                 f"{r[k]:.4g} m (less overlap_tolerance)")

    def _check_escape(self):
        """Watchdog at each rebuild: every centre finite and inside the domain (if one is set).
        The bounding box answers the common case (all inside); the particle is searched only
        when it fails."""
        lo_x, hi_x = self.x.min(axis=0), self.x.max(axis=0)
        if not (np.all(np.isfinite(lo_x)) and np.all(np.isfinite(hi_x))):
            bad = np.flatnonzero(~np.all(np.isfinite(self.x), axis=1))
            raise BlowUpError(self.step_count, f"particle {self.ids[bad[0]]} has a non-finite "
                              "position")
        if self.domain is not None and self.step_count > 0:
            lo, hi = self.domain
            if np.all(lo_x >= lo - self.skin) and np.all(hi_x <= hi + self.skin):
                return
            out = np.flatnonzero(np.any((self.x < lo - self.skin) | (self.x > hi + self.skin),
                                        axis=1))
            if out.size:
                k = out[0]
                raise BlowUpError(self.step_count, f"particle {self.ids[k]} left the domain "
                                  f"(at {self.x[k].tolist()} m)")

    # ------------------------------------------------------------------ neighbours
    @property
    def cell_size(self) -> float:
        return 2.0 * float(self.r.max()) + self.skin

    def rebuild(self, carry_history=True):
        """Re-sort particles by cell, build the neighbour list, carry the contact history."""
        self._check_escape()
        perm, rowptr, nbr = kn.sorted_list(self.x, self.r, self.skin, self.cell_size, self.half)
        (self.x, self.v, self.w, self.f, self.t, self.r, self.mat, self.m, self.inv_m,
         self.inertia, self.inv_i, self.ids) = kn.gather_state(
            perm, self.x, self.v, self.w, self.f, self.t, self.r, self.mat, self.m, self.inv_m,
            self.inertia, self.inv_i, self.ids)
        hist = np.zeros((nbr.size, kc.N_HIST))
        if carry_history and self.hist.size:
            kn.remap_history(rowptr, nbr, hist, self.rowptr, self.nbr, self.hist,
                             perm, self._list_half)
        self.rowptr, self.nbr, self.hist = rowptr, nbr, hist
        self.touch = np.empty(nbr.size, dtype=np.uint8)
        kn.touched_slots(hist, self.touch)
        # wall list: walls within r + skin of each sphere
        counts = np.empty(self.n, dtype=np.int64)
        kw.count_wall_candidates(self.x, self.r, self.planes, self.cylinders, self.skin, counts)
        wrowptr = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(counts, out=wrowptr[1:])
        wnbr = np.empty(int(wrowptr[-1]), dtype=np.int32)
        kw.fill_wall_candidates(self.x, self.r, self.planes, self.cylinders, self.skin, wrowptr,
                                wnbr)
        whist = np.zeros((wnbr.size, kc.N_HIST))
        if carry_history and self.whist.size:
            kw.remap_wall_history(wrowptr, wnbr, whist, self.wrowptr, self.wnbr, self.whist,
                                  perm)
        self.wrowptr, self.wnbr, self.whist = wrowptr, wnbr, whist
        self._plan_blocks()
        for hook in self._hooks():
            hook.rebuild(self, perm if carry_history else None)
        self._list_half = self.half
        self.x0 = self.x.copy()
        self.rebuilds += 1

    _list_half = True

    def _plan_blocks(self):
        """Thread blocks of the fused force pass and their ghost buffers (kernels.forces)."""
        self.bounds, self.goff = kf.plan_blocks(self.rowptr, self.nbr, self.threads)
        ng = int(self.goff[-1])
        self.gf = np.zeros((ng, 3))
        self.gt = np.zeros((ng, 3))
        self.gh = np.zeros(ng)
        self._part = np.zeros(self.bounds.size - 1)
        self._ipart = np.zeros(ki.N_CHUNKS)     # the integrate kernels' reduction scratch

    # ------------------------------------------------------------------ step
    def step(self):
        """One time step; the order of work is the module docstring's."""
        self._step(fused_first=False, sync=True)

    def _step(self, fused_first: bool, sync: bool):
        """One step, phases 1-8 of the module docstring. `fused_first`: the previous step's
        second half is still pending and is fused with this step's first half; `sync`: finish
        with the second half (velocities at the step end), else leave it pending."""
        one = fused_first and self._fused_one and self.bounds.size == 2
        fused = one or (fused_first and self._fused)
        if fused and (self._first_half_and_forces_one() if one else
                      self._first_half_and_forces()):
            self.time += self.dt                                        # 1, 3, 4 in one region
        else:
            if not fused:
                self._integrate_first(fused_first)                      # 1 integrate
            if self._displacement2() > 0.25 * self.skin * self.skin:    # 2 neighbours
                self.rebuild()
            self.time += self.dt
            self._pair_and_wall_forces()                                # 3 pairs + 4 walls
        self._tool_forces()                                             # 5 tool
        self._bond_forces()                                             # 6 bonds
        self._sink_forces()                                             # 7 sinks
        if sync:
            self._integrate_second()                                    # 8 integrate
        self.step_count += 1

    def compute_forces(self):
        """Phases 3-7 at the current time (the forces a run starts from)."""
        self._pair_and_wall_forces()
        self._tool_forces()
        self._bond_forces()
        self._sink_forces()

    # ------------------------------------------------------------------ phases
    def _integrate_first(self, pending: bool):
        """Phase 1: kick + drift (fused with the pending second half of the last step)."""
        g = self.gravity
        integ = ki.second_then_first if pending else ki.first_half
        if self.bounds.size == 2:           # one block: the serial twin (the same bits)
            integ = integ.serial
        integ(self.x, self.v, self.w, self.f, self.t, self.inv_m, self.inv_i,
              g[0], g[1], g[2], self.dt, self.x0, self._ipart, self._disp)

    def _displacement2(self) -> float:
        """Phase 2's criterion: the largest squared displacement since the last build."""
        return self._disp[0]

    def _integrate_second(self):
        """Phase 8: kick with the new forces."""
        g = self.gravity
        kern = ki.second_half.serial if self.bounds.size == 2 else ki.second_half
        kern(self.v, self.w, self.f, self.t, self.inv_m, self.inv_i, g[0], g[1], g[2], self.dt)

    def _pair_and_wall_forces(self):
        """Phases 3 + 4: pair forces, then wall forces, into self.f / self.t (they are
        overwritten; gravity is in the integrator)."""
        if self.half:
            h = self.collision_hook
            kern, scan = (kf.contact_forces, ()) if h is None else \
                (kf.contact_forces_scan, (*h.collision_arrays(self), self.gh))
            if self.bounds.size == 2:       # one block: the serial build, no parallel region
                kern = kern.serial
            kern(self.x, self.v, self.w, self.r, self.m, self.mat, self.rowptr, self.nbr,
                 self.hist, self.touch, self.planes, self.cylinders, self.wrowptr, self.wnbr,
                 self.whist, self.ptab, self._rolling_code, self.dt, self.bounds, self.goff,
                 self.gf, self.gt, self.f, self.t, *scan)
        else:
            kc.pair_forces_full(self.x, self.v, self.w, self.r, self.m, self.mat, self.rowptr,
                                self.nbr, self.hist, self.ptab, self._rolling_code, self.dt,
                                self.f, self.t)
            kw.wall_forces(self.x, self.v, self.w, self.r, self.m, self.mat, self.planes,
                           self.cylinders, self.ptab, self._rolling_code, self.dt, self.wrowptr,
                           self.wnbr, self.whist, self.f, self.t)

    #: the hook whose per-step collision scan runs inside the half-list force pass (a
    #: `chips.crushing.CrushRule` registers itself on its first step: `scan_in_force_pass`)
    collision_hook = None

    def scan_in_force_pass(self, hook) -> bool:
        """Let the force pass run `hook`'s per-step collision scan from the next step on
        (kernels.forces.block_forces; hook.collision_arrays(sim) -> (fc, ereal, hit) in the
        current order). Only the half-list pass does; returns whether this engine will."""
        if not self.half or self.collision_hook not in (None, hook):
            return False
        self.collision_hook = hook
        return True

    def _tool_forces(self):
        """Phase 5: the tool moves to the current time and adds its contact forces."""
        if self.tool is not None:
            self.tool.advance(self.time)
            self.tool.add_forces(self)

    def _bond_forces(self):
        """Phase 6."""
        for bonds in self.bonds:
            bonds.add_forces(self)

    def _sink_forces(self):
        """Phase 7 (last of the forces)."""
        for sink in self.sinks:
            sink.add_forces(self)

    def run(self, nsteps: int, *, observers=(), progress=None, label=""):
        """Advance `nsteps` steps; call each observer(sim) every its `interval` steps
        (watchdog, time series, frames, checkpoints: phase 9). Between those steps the second
        half of the integration is fused with the next first half. An observer may end the run
        early by setting `stop_requested` (the transport scene's rest exit); the state is then
        synchronised, as at every observer step. Returns the wall time (s)."""
        wd = self.watchdog
        self.stop_requested = False
        every = [(o, max(1, int(o.interval))) for o in observers if o.interval > 0]
        ivs = [wd.interval] + [iv for _, iv in every]
        t0 = time.perf_counter()
        c0 = time.process_time()
        t_last = t0
        pending = False
        k_end = self.step_count + nsteps

        def next_sync(k):       # the first step after k that ends on an observer's multiple
            return min([k_end] + [(k // iv + 1) * iv for iv in ivs])
        k_sync = next_sync(self.step_count)
        for s in range(nsteps):
            k = self.step_count + 1
            sync = k == k_sync
            self._step(fused_first=pending, sync=sync)
            pending = not sync
            if sync:            # observers and the watchdog run on synchronised steps only
                k_sync = next_sync(k)
                if k % wd.interval == 0 or k == k_end:
                    self.check_energy()
                for o, iv in every:
                    if k % iv == 0:
                        o(self)
                if self.stop_requested:
                    break
            if progress is not None:
                now = time.perf_counter()
                if now - t_last > 0.1 or s == nsteps - 1:
                    t_last = now
                    rate = self.n * (s + 1) / max(now - t0, 1e-12)
                    progress((s + 1) / nsteps, f"{label} t = {self.time:.4g} s, "
                             f"{rate:.3g} particle-steps/s")
        self.last_run_cpu_s = time.process_time() - c0
        return time.perf_counter() - t0

    last_run_cpu_s = 0.0
    stop_requested = False

    # ------------------------------------------------------------------ diagnostics
    def kinetic_energy(self) -> tuple[float, float]:
        return ki.kinetic_energy(self.v, self.w, self.m, self.inertia)

    def check_energy(self):
        et, er = self.kinetic_energy()
        ke = et + er
        if not math.isfinite(ke) or not np.all(np.isfinite(self.x[:, 2])):
            raise BlowUpError(self.step_count, f"kinetic energy is {ke} (not finite)")
        if self._ke_last is not None:
            lim = self.watchdog.factor * (self._ke_last + self.watchdog.energy_scale)
            if ke > lim:
                raise BlowUpError(self.step_count,
                                  f"kinetic energy jumped from {self._ke_last:.4g} J to "
                                  f"{ke:.4g} J within {self.watchdog.interval} steps "
                                  f"(limit {lim:.4g} J)")
        self._ke_last = ke

    def contacts(self) -> int:
        """Number of touching particle pairs (each counted once)."""
        c = int(np.count_nonzero(np.any(self.hist != 0.0, axis=1)))
        return c if self.half else c // 2

    def memory_bytes(self) -> int:
        """Bytes held by the persistent state arrays (particles, lists, histories)."""
        total = 0
        for name, val in vars(self).items():
            if isinstance(val, np.ndarray):
                total += val.nbytes
        return total + sum(h.memory_bytes() for h in self._hooks())

    def by_id(self, name: str) -> np.ndarray:
        """Array `name` in the input order of the particles."""
        out = np.empty_like(getattr(self, name))
        out[self.ids] = getattr(self, name)
        return out

    # ------------------------------------------------------------------ state
    STATE = ("ids", "x", "v", "w", "f", "t", "r", "mat", "m", "inv_m", "inertia", "inv_i",
             "x0", "wrowptr", "wnbr", "whist", "touch", "rowptr", "nbr", "hist", "planes",
             "cylinders", "ptab", "gravity")

    def state(self) -> dict:
        """Everything needed to continue bit for bit (see `checkpoint`)."""
        st = {k: getattr(self, k) for k in self.STATE}
        st.update(step_count=self.step_count, time=self.time, dt=self.dt, skin=self.skin,
                  rolling=self.rolling, threads=self.threads, half=self._list_half,
                  rebuilds=self.rebuilds,
                  domain=np.full((2, 3), np.nan) if self.domain is None else np.array(self.domain),
                  ke_last=np.nan if self._ke_last is None
                  else self._ke_last,
                  watchdog=np.array([self.watchdog.interval, self.watchdog.factor,
                                     self.watchdog.energy_scale]))
        return st

    @classmethod
    def from_state(cls, st: dict, materials, *, threads=None, tool=None, bonds=(), sinks=()):
        """Rebuild a Simulation from `state()` with the hooks given (their own state is the
        caller's; the tool is moved to the stored time). The stored neighbour list is reused
        (so the run continues bit for bit) after checking that it still holds every touching
        pair."""
        self = cls.__new__(cls)
        for k in cls.STATE:
            setattr(self, k, np.array(st[k]))
        self.n = self.x.shape[0]
        self.materials = list(materials)
        self._set_hooks(tool, bonds, sinks)
        self.step_count = int(st["step_count"])
        self.time = float(st["time"])
        if tool is not None:
            tool.advance(self.time)
        self.dt = float(st["dt"])
        self.skin = float(st["skin"])
        self.rolling = str(st["rolling"])
        self._rolling_code = kc.ROLLING_CODES[self.rolling]
        stored_threads = int(st["threads"])
        self.threads = _jit.set_threads(stored_threads if threads is None else int(threads))
        self._list_half = bool(st["half"])
        self.half = self._list_half
        self._init_fused()
        self.rebuilds = int(st["rebuilds"])
        kl = float(st["ke_last"])
        self._ke_last = None if math.isnan(kl) else kl
        wd = np.asarray(st["watchdog"])
        self.watchdog = Watchdog(int(wd[0]), float(wd[1]), float(wd[2]))
        dom = np.asarray(st["domain"], float)
        self.domain = None if np.isnan(dom).any() else (dom[0], dom[1])
        self.overlap_tolerance = np.inf
        self._disp = np.zeros(1)
        self._plan_blocks()
        self._verify_list()
        return self

    def _verify_list(self):
        """Re-run the neighbour search and check the stored list holds every touching pair."""
        perm, rowptr, nbr = kn.sorted_list(self.x, self.r, 0.0, self.cell_size, False)
        counts = np.diff(rowptr)
        # map the reference list back to the stored order
        inv = np.empty(self.n, dtype=np.int64)
        inv[perm] = np.arange(self.n)
        ref_rowptr = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(counts[inv], out=ref_rowptr[1:])
        ref_nbr = np.empty_like(nbr)
        for i in range(self.n):
            a, b = rowptr[inv[i]], rowptr[inv[i] + 1]
            ref_nbr[ref_rowptr[i]:ref_rowptr[i + 1]] = perm[nbr[a:b]]
        miss = kn.pairs_missing(self.x, self.r, self.rowptr, self.nbr, ref_rowptr, ref_nbr,
                                self._list_half)
        if miss:
            self.rebuild()
