"""The one-region step of the sphere engine (`chips.engine.Simulation`, module docstring):
phases 1, 3 and 4 of a step whose first half is fused with the pending second half, run as one
parallel region on two or more threads (`kernels.forces.step_forces`: kick-drift, a barrier
inside the region, the force pass) or as one serial call on one block
(`kernels.forces.kick_and_forces`). A mixin of the engine: it reads the engine's arrays."""
from __future__ import annotations

import os
import warnings

import numpy as np

from . import _jit
from .kernels import forces as kf
from .kernels import sync as ksync


class OneRegionStep:
    """The engine's one-region step (module docstring)."""

    #: the one-region step (`kernels.forces.step_forces`) is used by this engine class; a
    #: fidelity that integrates other bodies (`chips.clump_engine`) sets it False
    _fuse_step = True
    #: the in-region barrier's spin before it sleeps, and its sleep (s, ns) x max waits
    FUSED_SPIN = 1000
    FUSED_WAIT = (0, 100_000_000)
    FUSED_MAX_WAITS = 50

    def _init_fused(self):
        """State of the one-region step (after threads and the list kind are known)."""
        #: phases 1, 3 and 4 as one call: the half list, the sphere integrator, and not
        #: switched off with the environment variable RPUD_FUSED_STEP=0 (a diagnostic: the
        #: two-kernel step, docs/performance.md); on one block it is one serial call
        self._fused_one = (self.half and self._fuse_step
                           and os.environ.get("RPUD_FUSED_STEP", "1") != "0")
        self._fused = self._fused_step_allowed()
        self._sync = np.zeros(2, dtype=np.int32)
        self._fused_ts = np.array(self.FUSED_WAIT, dtype=np.int64)
        self._fused_out = np.zeros(2)

    def _fused_step_allowed(self) -> bool:
        """Whether steps with a pending second half run as one parallel region: `_fused_one`'s
        conditions, threads >= 2, a platform with the futex barrier (`kernels.sync`), and
        compiled kernels (the barrier's atomics do not run as plain Python)."""
        return (self._fused_one and self.threads >= 2 and ksync.AVAILABLE
                and not _jit.JIT_DISABLED)

    def _first_half_and_forces_one(self) -> bool:
        """`_first_half_and_forces` on one block (one thread): one serial call
        (`kernels.forces.kick_and_forces`, or `kick_and_forces_scan` with a collision hook).
        Returns False if a rebuild is due (the drift is done, the forces are still to be
        computed)."""
        g = self.gravity
        h = self.collision_hook
        kern, scan = (kf.kick_and_forces, ()) if h is None else \
            (kf.kick_and_forces_scan, (*h.collision_arrays(self), self.gh))
        lim2 = 0.25 * self.skin * self.skin
        best = kern(self.x, self.v, self.w, self.r, self.m, self.mat, self.rowptr, self.nbr,
                    self.hist, self.touch, self.planes, self.cylinders, self.wrowptr, self.wnbr,
                    self.whist, self.ptab, self._rolling_code, self.dt, self.bounds, self.goff,
                    self.gf, self.gt, self.f, self.t, *scan, self.inv_m, self.inv_i, g[0], g[1],
                    g[2], self.x0, lim2)
        self._disp[0] = best
        return best <= lim2

    def _first_half_and_forces(self) -> bool:
        """Phases 1 (fused with the pending second half) and 3 + 4 in one parallel region
        (`kernels.forces.step_forces`, or `step_forces_scan` with a collision hook). Returns
        False if the forces are still to be computed: a rebuild is due (the drift is done
        either way), or fewer threads run than there are blocks (nothing was done: the ordinary
        phases follow), or the barrier failed (then the one-region step is switched off for
        this simulation, with a warning)."""
        if _jit.num_threads() < self.bounds.size - 1:
            self._integrate_first(True)
            return False
        g = self.gravity
        out = self._fused_out
        h = self.collision_hook
        kern, scan = (kf.step_forces, ()) if h is None else \
            (kf.step_forces_scan, (*h.collision_arrays(self), self.gh))
        kern(self.x, self.v, self.w, self.r, self.m, self.mat, self.rowptr, self.nbr,
             self.hist, self.touch, self.planes, self.cylinders, self.wrowptr, self.wnbr,
             self.whist, self.ptab, self._rolling_code, self.dt, self.bounds, self.goff,
             self.gf, self.gt, self.f, self.t, *scan, self.inv_m, self.inv_i, g[0], g[1], g[2],
             self.x0, 0.25 * self.skin * self.skin, self._sync, self._part, self._fused_ts,
             self.FUSED_SPIN, self.FUSED_MAX_WAITS, out)
        self._disp[0] = out[0]
        if ksync.failed(self._sync):
            self._fused = False
            warnings.warn("chips engine: the in-region barrier of the one-region step timed "
                          f"out at step {self.step_count} (threads {self.threads}, "
                          f"{self.bounds.size - 1} blocks); the run goes on with two parallel "
                          "regions per step (results unchanged in kind; docs/performance.md)",
                          RuntimeWarning, stacklevel=3)
        return out[1] == 1.0
