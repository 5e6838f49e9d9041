"""The parking sink: an engine hook (moving-wall interface) that holds parked spheres at rest
(its force replaced by -m g, no torque) - chips that left the flute in the transport scene, the
glued base of the repose scene."""
from __future__ import annotations

import numpy as np

from .kernels.integrate import hold_at_rest


class Sink:
    """Holds parked spheres at rest (`parked` by input id)."""

    def __init__(self, n):
        self.parked = np.zeros(n, dtype=bool)   # by input id
        self.idx = np.zeros(0, dtype=np.int64)  # by current (sorted) index

    def advance(self, t):
        pass

    def rebuild(self, sim, perm):
        self.idx = np.flatnonzero(self.parked[sim.ids]).astype(np.int64)

    def add_forces(self, sim):
        if self.idx.size:
            hold_at_rest(self.idx, sim.m, sim.gravity, sim.f, sim.t)

    def memory_bytes(self):
        return self.parked.nbytes + self.idx.nbytes

    def checkpoint_arrays(self) -> dict:
        return {"sink_parked": self.parked, "sink_idx": self.idx}

    @classmethod
    def from_checkpoint(cls, arr) -> "Sink":
        sink = cls(arr["sink_parked"].size)
        sink.parked = arr["sink_parked"].astype(bool)
        sink.idx = arr["sink_idx"].astype(np.int64)
        return sink
