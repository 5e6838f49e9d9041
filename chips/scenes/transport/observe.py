"""Observers of a transport run: the sampler (discharge and leak check, K_re, tool load, tracked
trajectories, chips in the domain, broken bonds) and the speed monitor (the fastest chip and the
deepest contact at every watchdog check) - one of each for every fidelity; what a fidelity
changes (which bodies K_re counts, how a body leaves, how it is parked) is its own
(`chips.scenes.transport.fidelity`)."""
from __future__ import annotations

import math

import numpy as np

from ...kernels import observe as ko


class Sampler:
    """Observer: every `interval` steps the bodies (chips: spheres, or clumps by their centre of
    mass) above the exit height are recorded in the discharge ledger and parked, those found
    outside the borehole too (recorded below z_d: a leak); then one sample of K_re, the mean
    tool load since the last sample, the tracked trajectories, the chips in the domain, their
    mean height (`zmean`, m; NaN when none is left) and the broken bonds."""

    #: the per-sample series (lists; checkpointed as arrays)
    SERIES = ("t", "kre", "mz", "fz", "traj", "n_in", "broken", "zmean")

    def __init__(self, interval, fid, ledger, aug, tracked):
        self.interval = interval
        self.fid = fid
        self.world = fid.world
        self.ledger = ledger
        self.aug = aug
        self.tracked = tracked
        for k in self.SERIES:
            setattr(self, k, [])
        self.leaks = 0
        self.crushed = 0
        self.crushed_kg = 0.0
        self.crushed_by = {}                 # cause -> [chips, kg] (chips.crushing.CAUSES)
        self.crush_log = []                  # [t, body, cause, z, rho] of every crushed body
        self.slot = 0
        self.pitch = fid.park_pitch * fid.sec.d_max
        self.park_z = self.world.z_top + 4 * fid.sec.d_max

    def slots(self, k: int) -> np.ndarray:
        """The next k parking slots (a lattice beside the borehole, above its top)."""
        pos = np.empty((k, 3))
        for j in range(k):
            row, col = divmod(self.slot, 32)
            self.slot += 1
            pos[j] = [self.world.r_hole + 3 * self.pitch + col * self.pitch,
                      row * self.pitch, self.park_z]
        return pos

    def park(self, sim, bodies):
        self.fid.park(sim, bodies, self.slots(len(bodies)))

    def check_exits(self, sim):
        fid = self.fid
        x = fid.positions(sim)
        live = ~fid.parked(sim)
        up = live & (x[:, 2] > self.world.z_exit)
        leak = live & ~up & fid.outside(sim)
        ids_up = np.flatnonzero(up)
        ids_leak = np.flatnonzero(leak)
        if ids_up.size:
            self.ledger.record_exit(sim.time, ids_up, x[ids_up, 2])
        if ids_leak.size:
            # a leak counts as not removed: recorded at a height below z_d
            self.ledger.record_exit(sim.time, ids_leak,
                                    np.minimum(x[ids_leak, 2], self.ledger.z_d - 1.0))
            self.leaks += int(ids_leak.size)
        both = np.concatenate([ids_up, ids_leak])
        if both.size:
            self.park(sim, both)
        return x

    def crush(self, sim, bodies, cause="overlap"):
        """A crushing rule (chips.crushing, or the geometric Transport.crush_overlap): the
        bodies not yet parked are crushed - fines: recorded as having left below z_d (they stay
        in the hole), counted by cause, parked."""
        bodies = bodies[~self.fid.parked(sim)[bodies]]
        if not bodies.size:
            return
        x = self.fid.positions(sim)[bodies]
        self.crush_log.extend([float(sim.time), int(b), cause, float(p[2]),
                               float(math.hypot(p[0], p[1]))] for b, p in zip(bodies, x))
        self.ledger.record_exit(sim.time, bodies, np.full(bodies.size, self.ledger.z_d - 1.0))
        kg = float(self.ledger.mass[bodies].sum())
        self.crushed += int(bodies.size)
        self.crushed_kg += kg
        c = self.crushed_by.setdefault(cause, [0, 0.0])
        c[0] += int(bodies.size)
        c[1] += kg
        self.park(sim, bodies)

    def __call__(self, sim, load=None):
        """One sample; `load` = (M_z, F_z) instead of the tool's mean since the last sample
        (the rest exit's held samples repeat the last measured load)."""
        x = self.check_exits(sim)
        parked = self.fid.parked(sim)
        z = np.where(parked, np.nan, x[:, 2])
        self.t.append(sim.time)
        self.kre.append(self.ledger.k_re(z))
        mz, fz = self.aug.take_mean() if load is None else load
        self.mz.append(mz)
        self.fz.append(fz)
        self.traj.append(np.where(parked[self.tracked, None], np.nan, x[self.tracked]))
        self.n_in.append(int((~parked).sum()))
        self.zmean.append(float(np.mean(x[~parked, 2])) if (~parked).any() else math.nan)
        self.broken.append(self.fid.n_broken())

    # -- checkpoint
    def state(self) -> tuple[dict, dict]:
        arrays = {f"samp_{k}": np.asarray(getattr(self, k), dtype=float) for k in self.SERIES}
        arrays["samp_traj"] = np.asarray(self.traj, float).reshape(len(self.traj),
                                                                   self.tracked.size, 3)
        arrays.update(ledger_left=self.ledger.left, ledger_t_left=self.ledger.t_left,
                      ledger_z_left=self.ledger.z_left)
        return arrays, {"leaks": self.leaks, "slot": self.slot, "crushed": self.crushed,
                        "crushed_kg": self.crushed_kg,
                        "crushed_by": {k: list(v) for k, v in self.crushed_by.items()},
                        "crush_log": [list(e) for e in self.crush_log]}

    def restore(self, arrays, meta):
        for k in self.SERIES:
            a = arrays.get(f"samp_{k}", np.zeros(len(arrays["samp_t"])))
            setattr(self, k, list(a) if k == "traj" else a.tolist())
        self.n_in = [int(v) for v in self.n_in]
        self.broken = [int(v) for v in self.broken]
        self.ledger.left[:] = arrays["ledger_left"]
        self.ledger.t_left[:] = arrays["ledger_t_left"]
        self.ledger.z_left[:] = arrays["ledger_z_left"]
        self.leaks, self.slot = int(meta["leaks"]), int(meta["slot"])
        self.crushed = int(meta.get("crushed", 0))
        self.crushed_kg = float(meta.get("crushed_kg", 0.0))
        self.crushed_by = {k: [int(v[0]), float(v[1])]
                           for k, v in meta.get("crushed_by", {}).items()}
        self.crush_log = [list(e) for e in meta.get("crush_log", [])]


def fastest(v, live) -> tuple[float, int]:
    """(speed, index) of the fastest live sphere (0, -1 if none is live; `kernels.observe`)."""
    s, k = ko.fastest(np.ascontiguousarray(v), np.ascontiguousarray(live, dtype=np.bool_))
    return float(s), int(k)


class SpeedMonitor:
    """Observer at every watchdog check: the run's fastest chip sphere (speed, time, sphere id,
    distance from the axis, height) and its deepest contact (overlap / the sphere's own radius
    with another chip, the hole bottom or the borehole wall; the auger's contacts are not
    scanned) - the summary's v_max_m_s / max_overlap_ratio and the warnings of
    `Run.speed_summary`; with crush_overlap > 0 it applies the crushing rule."""

    def __init__(self, interval, live, r_hole, rec=None, crush=None, crush_overlap=0.0,
                 z_wall=(-math.inf, math.inf)):
        self.interval = interval
        self.live = live
        self.r_hole = r_hole
        self.z_wall = z_wall
        self.crush = crush
        self.crush_overlap = crush_overlap
        self.rec = {"v": 0.0, "t": 0.0, "id": -1, "rho": 0.0, "z": 0.0, "ov": 0.0,
                    "ov_t": 0.0, "ov_id": -1, "ov_with": "", "ov_rho": 0.0, "ov_z": 0.0}
        self.rec.update(rec or {})

    def __call__(self, sim):
        live = self.live(sim)
        s, k = fastest(sim.v, live)
        if s > self.rec["v"]:
            x = sim.x[k]
            self.rec.update(v=s, t=sim.time, id=int(sim.ids[k]),
                            rho=float(math.hypot(x[0], x[1])), z=float(x[2]))
        q, what = overlap_ratios(sim.x, sim.r, sim.rowptr, sim.nbr, live, self.r_hole,
                                 self.z_wall)
        k = int(np.argmax(q)) if q.size else -1
        if k >= 0 and q[k] > self.rec["ov"]:
            x = sim.x[k]
            self.rec.update(ov=float(q[k]), ov_t=sim.time, ov_id=int(sim.ids[k]),
                            ov_with=("chip", "bottom", "wall")[int(what[k])],
                            ov_rho=float(math.hypot(x[0], x[1])), ov_z=float(x[2]))
        if self.crush_overlap > 0 and k >= 0 and q[k] > self.crush_overlap:
            self.crush(sim, np.flatnonzero(q > self.crush_overlap))


def overlap_ratios(x, r, rowptr, nbr, live, r_hole, z_wall=(-math.inf, math.inf)
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Per sphere (current order): the deepest overlap / its own radius of its contacts with
    the other spheres of the neighbour list, the hole bottom z = 0 and the borehole wall
    rho = r_hole where it stands (z_wall = its z range: a chip flung above it, on its way to the
    exit's parking, touches no wall), and with what (0 chip, 1 bottom, 2 wall); 0 for spheres
    not `live`."""
    n = r.size
    q = np.empty(n)
    what = np.empty(n, dtype=np.int8)
    ko.overlap_ratios(np.ascontiguousarray(x), np.ascontiguousarray(r), rowptr, nbr,
                      np.ascontiguousarray(live, dtype=np.bool_), float(r_hole),
                      float(z_wall[0]), float(z_wall[1]), q, what)
    return q, what


def deepest_overlap(x, r, rowptr, nbr, live, r_hole) -> tuple[float, int, str]:
    """(overlap / own radius, sphere index, "chip"|"bottom"|"wall") of the deepest contact of a
    live sphere (`overlap_ratios`); (0, -1, "") when nothing overlaps."""
    q, what = overlap_ratios(x, r, rowptr, nbr, live, r_hole)
    k = int(np.argmax(q)) if q.size else -1
    if k < 0 or q[k] <= 0.0:
        return 0.0, -1, ""
    return float(q[k]), k, ("chip", "bottom", "wall")[int(what[k])]


def rest_speed(tolerance: float, d_min: float, t_end: float) -> float:
    """The rest exit's speed (m/s): a chip this slow moves `tolerance` of the smallest chip
    radius d_min / 2 in the whole run t_end (docs/chips_transport.md, Rest exit)."""
    return tolerance * 0.5 * d_min / t_end


class RestDetector:
    """Observer of a run whose tool is static (`ToolMotion.is_static`: every wall at rest): at
    every watchdog check the fastest live chip sphere's |v| + |w| r is compared with `v_rest`
    (`rest_speed`); once it has stayed below at every check for `hold` s of simulated time, the
    engine is asked to stop (`stop_requested`) and `exit_step` is set - the run then holds that
    state to t_end (`Run.hold_to_end`). The premise: a dissipative bed whose every chip is this
    slow, with no wall moving, is at rest in static equilibrium and stays there; a bed creeping
    towards a collapse would cross v_rest within the hold (docs/chips_transport.md, Rest exit).
    `since` (the simulated time of the first check of the current run below v_rest, None while
    above), `exit_step` and `exit_t` are its checkpointed state."""

    def __init__(self, interval, live, v_rest, hold, state=None):
        self.interval = interval
        self.live = live
        self.v_rest = float(v_rest)
        self.hold = float(hold)
        st = state or {}
        self.since = st.get("since")
        self.exit_step = st.get("exit_step")
        self.exit_t = st.get("exit_t")

    def __call__(self, sim):
        live = self.live(sim)
        s = 0.0
        if np.any(live):
            s = float(np.max(np.where(live, np.sqrt(np.sum(sim.v ** 2, axis=1))
                                      + np.sqrt(np.sum(sim.w ** 2, axis=1)) * sim.r, 0.0)))
        if s >= self.v_rest:
            self.since = None
            return
        if self.since is None:
            self.since = float(sim.time)
        elif sim.time - self.since >= self.hold:
            self.exit_step, self.exit_t = int(sim.step_count), float(sim.time)
            sim.stop_requested = True

    def state(self) -> dict:
        return {"since": self.since, "exit_step": self.exit_step, "exit_t": self.exit_t}
