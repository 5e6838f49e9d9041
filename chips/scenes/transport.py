"""Scene `transport`: the reference auger in its borehole, rotating and vibrating (DESIGN.md s6).

World frame: hole bottom z = 0 (plane, rock), borehole wall the cylinder rho = D_h/2 about the z
axis (rock; chips inside), gravity -g e_z. The auger (steel; `chips.tool.AugerWall`, analytic
geometry `chips.auger`) turns about +z at Omega and moves axially by z_tool(t) (the sinusoid
A sin(2 pi f t) or the impact stage's history). Its flute bottom (tool frame z_b) sits so that
at its lowest point the tool clears the hole bottom by `clearance` (default d_max, so that no
chip is ever pinched between the tool end and the bottom - a rigid chip cannot be crushed):
z_b = clearance - min_t z_tool(t) (A + clearance for the sinusoid).

Rotation sense. The configured `speed_rpm` is the DRILLING speed: positive means the sense that
lifts chips for the flight's handedness (`AugerGeometry.lifting_sense`, Omega = -h |n| for a
flight of handedness h: a right-handed flight turns clockwise seen from above). A negative
speed turns the tool backwards (the flight then pushes chips down) - tests/chips prove both.

Materials (pair table indices): 0 chip, 1 auger steel, 2 borehole rock (the chip material's
elastic constants, its own chip-rock pair: DESIGN.md s6 - the wall/flight friction contrast is
what makes a screw convey).

Charge: `chips.packing` (insertion + rain-and-settle with the tool at rest, trimmed to h_bed),
seeded by the packing seed only.

K_re(t) (DESIGN.md s6, `chips.metrics`): mass fraction of the initial charge whose centre lies
above z_d (default h_bed). A chip whose centre rises above the exit height (default: the top of
the flight at rest, z_b + L_f) has left the flute: it is recorded in the discharge ledger (time,
height) and parked - moved out of the borehole to a slot of a parking lattice, held there at
rest (its contact force replaced by -m g) and never simulated again. A chip found outside the
borehole (leak through a wall, numerical escape) is recorded as having left BELOW z_d and
parked the same way; the count of leaks is a summary key (expected 0). Nothing is ever deleted:
in-domain + left-above + left-below = the initial charge mass, checked at the end.

Load on the tool: the auger's contact forces are computed into separate buffers; by Newton's
third law the chips act on the tool with -F_i at the contacts, so the torque about +z on the
tool is M_z = -sum_i [(x_i x F_i)_z + T_i,z] (x_i the sphere centre, T_i the contact torque on
the sphere about its centre: the angular momentum the contact gives the sphere about the axis
is (x_i x F_i + T_i)_z) and the axial force F_z = -sum_i F_i,z. Reported: the load torque
tau_load = -M_z sign(Omega) (> 0 resists the rotation; what the rotary stage must supply) and
the axial force on the tool (> 0 pushes the tool up), both averaged over each sample interval.

Checkpoint/resume (`Run`, `resume`; docs/chips_checkpoint.md): every chips.checkpoint_interval
steps the whole run (engine, tool history and load accumulator, sink, bonds, ledger, series,
frame index) goes to <output_dir>/chips_checkpoint.npz; `chips.resume` continues it to t_end,
bit-identical at the same thread count. VTU frames every frame_dt for every chip shape (points
= spheres, point data chip_id, axial_velocity, velocity, radius, id).

Watchdog and pinched chips (docs/chips_checkpoint.md, "Watchdog case"): the energy scale of the
watchdog admits one largest chip at the design impact speed (`watchdog_energy_scale`); every
watchdog check also records the fastest chip and the deepest contact (summary v_max_m_s,
max_overlap_ratio, with warnings), and the opt-in crushing rule `crush_overlap` removes chips
pinched deeper than that fraction of their radius (counted as fines left in the hole).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from rpud.fields import from_dict, to_dict

from .. import auger as A
from .. import metrics as M
from .. import packing as PK
from .. import psd as P
from .._jit import njit
from ..engine import Simulation, Watchdog
from ..kernels import auger_walls as ka
from ..kernels.walls import CY_COLS, PL_COLS
from ..materials import pair_table
from ..params import Auger, Transport
from ..timestep import check_dt, rayleigh_time, time_step_limits
from ..tool import AugerWall

MAT_CHIP, MAT_STEEL, MAT_ROCK = 0, 1, 2


# ------------------------------------------------------------------------ motion
class _Motion:
    """Tool kinematics in the world: Omega about +z (the lifting sense for speed > 0). A
    sampled history z_tool(t) shorter than the run is repeated with its own period (the impact
    stage delivers a steady-state stretch; `periodic` tells whether it had to be)."""

    def __init__(self, motion, sense: int, t_end: float = 0.0):
        self.m = motion
        self.omega_rad_s = sense * motion.omega_rad_s
        self.t_s = motion.t_s
        self.z_m = motion.z_m
        self.amplitude_m = motion.amplitude_m
        self.period = None
        self.jump_m = 0.0
        if motion.t_s is not None:
            ts = np.asarray(motion.t_s, float)
            zs = np.asarray(motion.z_m, float)
            t0, t1 = float(ts[0]), float(ts[-1])
            if t1 < t_end or t0 > 0.0:
                # repeated: the drift between the stretch's ends is removed first (a
                # drifting history repeated as is would jump back by the whole drift at every
                # wrap); the repetition is then continuous in z (not in dz/dt)
                b = (zs[-1] - zs[0]) / (t1 - t0)
                zs = zs - b * (ts - ts.mean())
                self.m = type(motion)(motion.amplitude_m, motion.frequency_hz,
                                      motion.speed_rpm, t_s=ts, z_m=zs)
                self.z_m = zs
                self.period = (t0, t1 - t0)
                self.jump_m = float(abs(zs[-1] - zs[0]))

    @property
    def periodic(self) -> bool:
        return self.period is not None

    def _wrap(self, t):
        if self.period is None:
            return t
        t0, T = self.period
        return t0 + (t - t0) % T

    def phi(self, t):
        return self.omega_rad_s * t

    def z(self, t):
        return self.m.z(self._wrap(t))

    def dz_dt(self, t):
        return self.m.dz_dt(self._wrap(t))


class _Rest:
    """The tool at rest at its t = 0 pose (packing)."""

    def __init__(self, z0):
        self.omega_rad_s = 0.0
        self.t_s = None
        self.z_m = None
        self.amplitude_m = 0.0
        self.z0 = z0

    def phi(self, t):
        return 0.0

    def z(self, t):
        return self.z0

    def dz_dt(self, t):
        return 0.0


def z_tool_min(motion, t_end: float = 0.0) -> float:
    if motion.t_s is not None:
        return float(np.min(_Motion(motion, 1, t_end).z_m))
    return -abs(float(motion.amplitude_m))


# ------------------------------------------------------------------------ tool load + sink
@njit
def gather_tool_load(cand, x, fa, ta, f, t, acc):
    """Add the auger's forces fa/ta on the candidates to f/t, zero fa/ta there, and
    accumulate acc[0] += sum (x_i x F_i)_z + T_i,z and acc[1] += sum F_i,z (on the chips)."""
    mz = 0.0
    fz = 0.0
    for q in range(cand.shape[0]):
        i = cand[q]
        mz += x[i, 0] * fa[i, 1] - x[i, 1] * fa[i, 0] + ta[i, 2]
        fz += fa[i, 2]
        for c in range(3):
            f[i, c] += fa[i, c]
            t[i, c] += ta[i, c]
            fa[i, c] = 0.0
            ta[i, c] = 0.0
    acc[0] += mz
    acc[1] += fz
    acc[2] += 1.0


class MeasuredAugerWall(AugerWall):
    """AugerWall that also measures the load of the chips on the tool (module docstring)."""

    def __init__(self, geom, motion, material):
        super().__init__(geom, motion, material)
        self.acc = np.zeros(3)
        self.fa = np.zeros((0, 3))
        self.ta = np.zeros((0, 3))

    def checkpoint_arrays(self) -> dict:
        """The wall's state for a checkpoint (contact candidates and history, measured loads)."""
        return {"aug_cand": self.cand, "aug_ahist": self.ahist, "aug_acc": self.acc,
                "aug_fa": self.fa, "aug_ta": self.ta}

    @classmethod
    def from_checkpoint(cls, geom, motion, material, arr):
        """The wall as `checkpoint_arrays` saved it."""
        aug = cls(geom, motion, material)
        aug.cand = arr["aug_cand"].astype(np.int64)
        aug.ahist = np.ascontiguousarray(arr["aug_ahist"], dtype=np.float64)
        aug.scratch = np.zeros((aug.cand.size, A.MAX_AUGER_CONTACTS, A.AUGER_CONTACT_COLS))
        aug.acc = arr["aug_acc"].astype(np.float64)
        aug.fa = np.ascontiguousarray(arr["aug_fa"], dtype=np.float64)
        aug.ta = np.ascontiguousarray(arr["aug_ta"], dtype=np.float64)
        return aug

    def add_forces(self, sim):
        if self.fa.shape[0] != sim.n:
            self.fa = np.zeros((sim.n, 3))
            self.ta = np.zeros((sim.n, 3))
        if self.cand.size == 0:
            self.acc[2] += 1.0
            return
        ka.auger_forces(sim.x, sim.v, sim.w, sim.r, sim.m, sim.mat, self.cand, self.ahist,
                        self.scratch, self.g, self.phi, self.ztool, self.omega, self.zdot,
                        self.material, sim.ptab, sim._rolling_code, sim.dt, self.fa, self.ta)
        gather_tool_load(self.cand, sim.x, self.fa, self.ta, sim.f, sim.t, self.acc)

    def take_mean(self):
        """(M_z, F_z) on the TOOL averaged since the last call (module docstring)."""
        k = max(self.acc[2], 1.0)
        mz, fz = -self.acc[0] / k, -self.acc[1] / k
        self.acc[:] = 0.0
        return mz, fz


class Sink:
    """Holds parked chips at rest (engine hook with the moving-wall interface)."""

    def __init__(self, n):
        self.parked = np.zeros(n, dtype=bool)   # by input id
        self.idx = np.zeros(0, dtype=np.int64)  # by current (sorted) index

    def advance(self, t):
        pass

    def rebuild(self, sim, perm):
        self.idx = np.flatnonzero(self.parked[sim.ids]).astype(np.int64)

    def add_forces(self, sim):
        if self.idx.size:
            sim.f[self.idx] = -sim.m[self.idx, None] * sim.gravity[None, :]
            sim.t[self.idx] = 0.0

    def memory_bytes(self):
        return self.parked.nbytes + self.idx.nbytes


# ------------------------------------------------------------------------ world
@dataclass
class World:
    geom: A.AugerGeometry
    materials: list
    ptab: np.ndarray
    planes: np.ndarray
    cylinders: np.ndarray
    r_hole: float
    z_exit: float
    z_top: float


def build_world(params, sec: Transport, auger: Auger, motion) -> World:
    chip = params.chip
    mats = [chip, params.steel, chip]
    ptab = pair_table(mats, {(0, 0): params.chip_chip, (0, 1): params.chip_steel,
                             (0, 2): params.chip_rock})
    zb = (sec.clearance if sec.clearance > 0 else sec.d_max) - z_tool_min(motion, sec.t_end)
    geom = A.AugerGeometry.of(auger, zb)
    r_hole = 0.5 * sec.borehole_diameter
    if not r_hole > geom.outer_radius:
        raise ValueError(f"borehole_diameter = {sec.borehole_diameter} m: allowed: > auger "
                         f"outer_diameter = {geom.outer_diameter} m")
    if sec.d_max > 2 * geom.max_sphere_radius:
        raise ValueError(f"d_max = {sec.d_max} m: larger than the auger resolves with one "
                         f"flight contact; allowed: <= {2 * geom.max_sphere_radius:.4g} m")
    if sec.d_max >= 2 * (r_hole - geom.shaft_radius):
        raise ValueError(f"d_max = {sec.d_max} m: does not fit between shaft and borehole; "
                         f"allowed: < {2 * (r_hole - geom.shaft_radius):.4g} m")
    z_exit = sec.exit_height if sec.exit_height > 0 else zb + geom.flute_length
    h_fill = sec.fill_factor * sec.h_bed
    if not z_exit > max(h_fill, sec.h_bed):
        raise ValueError(f"exit_height = {z_exit} m: allowed: above the insertion column "
                         f"fill_factor h_bed = {h_fill} m")
    z_top = z_exit + 2 * sec.d_max
    planes = np.zeros((1, PL_COLS))
    planes[0, 5] = 1.0
    planes[0, 9] = MAT_ROCK
    cyl = np.zeros((1, CY_COLS))
    cyl[0] = [0.0, 0.0, r_hole, 1.0, -sec.d_max, z_top, 0.0, MAT_ROCK]
    return World(geom, mats, ptab, planes, cyl, r_hole, z_exit, z_top)


def time_step(params, world: World, r, mass):
    """dt = dt_fraction x Rayleigh time of the smallest chip, checked against the Rayleigh and
    Hertz limits of every pair that can meet (chips.timestep)."""
    lim = time_step_limits(r, mass, np.zeros(r.size, int), world.materials, world.ptab,
                           [MAT_STEEL, MAT_ROCK], params.impact_velocity,
                           params.hertz_steps_per_contact)
    c = world.materials[MAT_CHIP]
    dt = params.dt_fraction * rayleigh_time(float(r.min()), c.density, c.shear_modulus,
                                            c.poisson_ratio)
    warnings = check_dt(dt, lim, params.unsafe_dt)
    return dt, lim, warnings


def _sim(params, world, x, r, motion, gravity, dt, energy_scale, measured=True, hooks=()):
    mat = np.zeros(r.size, dtype=np.int32)
    cls = MeasuredAugerWall if measured else AugerWall
    aug = cls(world.geom, motion, MAT_STEEL)
    sink = Sink(r.size)
    wd = Watchdog(params.watchdog_interval, params.watchdog_factor, energy_scale=energy_scale)
    sim = Simulation(x, r, mat, world.materials, world.ptab, planes=world.planes,
                     cylinders=world.cylinders, gravity=(0.0, 0.0, -gravity), dt=dt,
                     skin=params.skin, rolling=params.contact.rolling, threads=params.threads,
                     overlap_tolerance=params.overlap_tolerance, watchdog=wd,
                     augers=[aug, *hooks, sink])
    return sim, aug, sink


def ramp_gravity(sim, sec, dt, gravity) -> int:
    """Ramp -z gravity from `sec.settle_gravity` to `gravity` over `sec.settle_ramp` in 20
    linear steps (packing, spheres and clumps); returns the steps run."""
    n_ramp = max(1, int(round(sec.settle_ramp / dt)))
    sub = max(1, n_ramp // 20)
    done = 0
    while done < n_ramp:
        k = min(sub, n_ramp - done)
        done += k
        sim.gravity[2] = -(sec.settle_gravity + (gravity - sec.settle_gravity) * done / n_ramp)
        sim.run(k)
    return n_ramp


def _settle(sim, sec, dt, gravity, progress=None) -> int:
    """Rain and settle, gravity ramp, rest (module `chips.packing` step 2); returns the steps."""
    chunk = max(1, int(round(2e-3 / dt)))
    n_max = int(math.ceil(sec.settle_time_max / dt))
    steps = 0

    def vmax():
        return float(np.sqrt((sim.v ** 2).sum(axis=1).max()))

    # phase 1: rain and settle under settle_gravity
    while steps < n_max:
        k = min(chunk, n_max - steps)
        sim.run(k)
        steps += k
        v = vmax()
        if progress is not None:
            progress(min(1.0, steps / n_max), f"packing: t = {sim.time:.3g} s, "
                     f"v_max = {v:.3g} m/s")
        if v < sec.settle_v_stop and steps * dt > 0.02:
            break
    # phase 2: ramp gravity quasi-statically to the run's gravity (releases the extra elastic
    # overlap through the contact damping, so the charge starts near equilibrium)
    n_ramp = ramp_gravity(sim, sec, dt, gravity)
    steps += n_ramp
    # phase 3: rest at the run's gravity
    n_hold = max(1, int(round(sec.settle_ramp / dt)))
    sim.run(n_hold)
    steps += n_hold
    return steps


def pack(params, sec: Transport, world: World, z0: float, gravity: float,
         progress=None) -> PK.Bed:
    """The initial charge (chips.packing): insertion, rain-and-settle with the tool at rest at
    z_tool = z0 (under settle_gravity, then a quasi-static ramp to the run's `gravity` and a
    rest), trim to h_bed."""
    rng = PK.rng_for(params.seed)
    h_fill = sec.fill_factor * sec.h_bed
    vmean = P.chip_mean_volume(sec)
    n = max(1, int(math.ceil(PK.annulus_volume(world.geom.shaft_radius, world.r_hole, h_fill)
                             * 0.36 / vmean)))
    d = P.chip_diameters(sec, n, rng)
    g = A.pack_auger(world.geom)
    placed, x = PK.insert_spheres(d, g, world.r_hole, h_fill, rng, ztool=z0,
                                  max_tries=sec.insert_tries)
    x, r = x[placed], 0.5 * d[placed]
    if r.size == 0:
        raise ValueError("transport packing: no chip fits between the shaft and the borehole")
    mass = world.materials[MAT_CHIP].density * 4.0 / 3.0 * np.pi * r ** 3
    dt, _, _ = time_step(params, world, r, mass)
    scale = float(mass.sum() * sec.settle_gravity * h_fill)
    sim, _, _ = _sim(params, world, x, r, _Rest(z0), sec.settle_gravity, dt, scale,
                     measured=False)
    steps = _settle(sim, sec, dt, gravity, progress)
    xs, rs = sim.by_id("x"), sim.by_id("r")
    keep = PK.trim_to_height(xs, rs, sec.h_bed)
    return PK.Bed(x=xs[keep].copy(), r=rs[keep].copy(), n_inserted=int(r.size),
                  settle_time_s=sim.time, settle_steps=steps, z_bottom=world.geom.z_bottom,
                  seed=int(params.seed))


# ------------------------------------------------------------------------ run
def _module():
    import sys
    return sys.modules[__name__]


class _Sampler:
    """Observer: discharge/leak check, K_re, tool load, tracked trajectories."""

    #: the per-sample series (lists; checkpointed as arrays)
    SERIES = ("t", "kre", "mz", "fz", "traj", "n_in", "broken")

    def __init__(self, interval, world, ledger, sink, aug, tracked, d_max, bonds=None):
        self.bonds = bonds
        self.interval = interval
        self.world = world
        self.ledger = ledger
        self.sink = sink
        self.aug = aug
        self.tracked = tracked
        for k in self.SERIES:
            setattr(self, k, [])
        self.leaks = 0
        self.crushed = 0
        self.crushed_kg = 0.0
        self.slot = 0
        self.pitch = 1.2 * d_max
        self.park_z = world.z_top + 4 * d_max

    def _park(self, sim, ids):
        k = np.empty(ids.size, dtype=np.int64)
        pos = np.empty((ids.size, 3))
        for j in range(ids.size):
            s = self.slot
            self.slot += 1
            row, col = divmod(s, 32)
            pos[j] = [self.world.r_hole + 3 * self.pitch + col * self.pitch,
                      row * self.pitch, self.park_z]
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

    def check_exits(self, sim):
        x = sim.by_id("x")
        r = sim.by_id("r")
        live = ~self.sink.parked
        rho = np.hypot(x[:, 0], x[:, 1])
        up = live & (x[:, 2] > self.world.z_exit)
        leak = live & ~up & ((rho > self.world.r_hole + 0.5 * r) | (x[:, 2] < -0.5 * r))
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
            self._park(sim, both)
        return x

    def __call__(self, sim):
        x = self.check_exits(sim)
        z = np.where(self.sink.parked, np.nan, x[:, 2])
        self.t.append(sim.time)
        self.kre.append(self.ledger.k_re(z))
        mz, fz = self.aug.take_mean()
        self.mz.append(mz)
        self.fz.append(fz)
        self.traj.append(np.where(self.sink.parked[self.tracked, None], np.nan,
                                  x[self.tracked]))
        self.n_in.append(int((~self.sink.parked).sum()))
        self.broken.append(self.bonds.n_broken if self.bonds is not None else 0)

    # -- checkpoint
    def state(self) -> tuple[dict, dict]:
        arrays = {f"samp_{k}": np.asarray(getattr(self, k), dtype=float) for k in self.SERIES}
        arrays["samp_traj"] = np.asarray(self.traj, float).reshape(len(self.traj),
                                                                   self.tracked.size, 3)
        arrays.update(ledger_left=self.ledger.left, ledger_t_left=self.ledger.t_left,
                      ledger_z_left=self.ledger.z_left)
        return arrays, {"leaks": self.leaks, "slot": self.slot, "crushed": self.crushed,
                        "crushed_kg": self.crushed_kg}

    def restore(self, arrays, meta):
        for k in self.SERIES:
            a = arrays[f"samp_{k}"]
            setattr(self, k, list(a) if k == "traj" else a.tolist())
        self.n_in = [int(v) for v in self.n_in]
        self.broken = [int(v) for v in self.broken]
        self.ledger.left[:] = arrays["ledger_left"]
        self.ledger.t_left[:] = arrays["ledger_t_left"]
        self.ledger.z_left[:] = arrays["ledger_z_left"]
        self.leaks, self.slot = int(meta["leaks"]), int(meta["slot"])
        self.crushed = int(meta.get("crushed", 0))
        self.crushed_kg = float(meta.get("crushed_kg", 0.0))


def fastest(v, live) -> tuple[float, int]:
    """(speed, index) of the fastest live sphere (0, -1 if none is live)."""
    if not np.any(live):
        return 0.0, -1
    s = np.where(live, np.sqrt(np.sum(np.asarray(v) ** 2, axis=1)), -1.0)
    k = int(np.argmax(s))
    return float(s[k]), k


class _SpeedMonitor:
    """Observer at every watchdog check: the run's fastest chip sphere (speed, time, sphere id,
    distance from the axis, height) and its deepest contact (overlap / the sphere's own radius
    with another chip, the hole bottom or the borehole wall; the auger's contacts are not
    scanned) - the summary's v_max_m_s / max_overlap_ratio and the warnings of
    `Run.speed_summary`."""

    def __init__(self, interval, live, r_hole, rec=None, crush=None, crush_overlap=0.0):
        self.interval = interval
        self.live = live
        self.r_hole = r_hole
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
        q, what = overlap_ratios(sim.x, sim.r, sim.rowptr, sim.nbr, live, self.r_hole)
        k = int(np.argmax(q)) if q.size else -1
        if k >= 0 and q[k] > self.rec["ov"]:
            x = sim.x[k]
            self.rec.update(ov=float(q[k]), ov_t=sim.time, ov_id=int(sim.ids[k]),
                            ov_with=("chip", "bottom", "wall")[int(what[k])],
                            ov_rho=float(math.hypot(x[0], x[1])), ov_z=float(x[2]))
        if self.crush_overlap > 0 and k >= 0 and q[k] > self.crush_overlap:
            self.crush(sim, np.flatnonzero(q > self.crush_overlap))


def overlap_ratios(x, r, rowptr, nbr, live, r_hole) -> tuple[np.ndarray, np.ndarray]:
    """Per sphere (current order): the deepest overlap / its own radius of its contacts with
    the other spheres of the neighbour list, the hole bottom z = 0 and the borehole wall
    rho = r_hole, and with what (0 chip, 1 bottom, 2 wall); 0 for spheres not `live`."""
    n = r.size
    q = np.zeros(n)
    what = np.zeros(n, dtype=np.int8)
    rows = np.repeat(np.arange(n), np.diff(rowptr))
    if rows.size:
        cols = np.asarray(nbr, dtype=np.int64)
        d = np.sqrt(np.sum((x[rows] - x[cols]) ** 2, axis=1))
        delta = np.where(live[rows] & live[cols], r[rows] + r[cols] - d, 0.0)
        np.maximum.at(q, rows, delta / r[rows])
        np.maximum.at(q, cols, delta / r[cols])
    for code, qc in ((1, (r - x[:, 2]) / r),
                     (2, (np.hypot(x[:, 0], x[:, 1]) + r - r_hole) / r)):
        deeper = qc > q
        q[deeper] = qc[deeper]
        what[deeper] = code
    q[~live] = 0.0
    return q, what


def deepest_overlap(x, r, rowptr, nbr, live, r_hole) -> tuple[float, int, str]:
    """(overlap / own radius, sphere index, "chip"|"bottom"|"wall") of the deepest contact of a
    live sphere (`overlap_ratios`); (0, -1, "") when nothing overlaps."""
    q, what = overlap_ratios(x, r, rowptr, nbr, live, r_hole)
    k = int(np.argmax(q)) if q.size else -1
    if k < 0 or q[k] <= 0.0:
        return 0.0, -1, ""
    return float(q[k]), k, ("chip", "bottom", "wall")[int(what[k])]


class _Frames:
    """Observer: every `interval` steps one VTU frame of the chips in the domain (points = the
    spheres; point data chip_id, axial_velocity, velocity, radius, id) and the .pvd index.
    `live(sim)` masks the spheres to write (current order), `chip_of` maps a sphere (input id)
    to its chip."""

    def __init__(self, folder, interval, live, chip_of, frames=()):
        from pathlib import Path
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.interval = interval
        self.live = live
        self.chip_of = np.asarray(chip_of, dtype=np.int64)
        self.frames = [(float(t), str(n)) for t, n in frames]

    def __call__(self, sim):
        from ..output import write_pvd
        name = f"transport_{sim.step_count:09d}.vtu"
        live = self.live(sim)
        ids = sim.ids[live]
        write_chips_vtu(self.folder / name, sim.x[live], sim.r[live], sim.v[live], ids,
                        self.chip_of[ids])
        self.frames.append((sim.time, name))
        write_pvd(self.folder / "transport.pvd", self.frames)


def write_chips_vtu(path, x, r, v, ids, chip_id=None):
    """VTU point cloud of chip spheres with radius, velocity, the axial velocity v_z (colour),
    the sphere id and the id of the chip it belongs to (= the sphere id for plain spheres)."""
    import os
    import meshio
    n = x.shape[0]
    ids = np.asarray(ids, np.int64)
    mesh = meshio.Mesh(np.asarray(x, float).reshape(n, 3),
                       [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data={"radius": np.asarray(r, float),
                                   "velocity": np.asarray(v, float).reshape(n, 3),
                                   "axial_velocity":
                                   np.asarray(v, float).reshape(n, 3)[:, 2].copy(),
                                   "id": ids,
                                   "chip_id": ids if chip_id is None
                                   else np.asarray(chip_id, np.int64)})
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    meshio.write(tmp, mesh, file_format="vtu")
    os.replace(tmp, path)
    return path


def prepare(params, sec: Transport, auger: Auger, motion, gravity: float,
            progress=None) -> PK.Bed:
    """The packed charge `run` would start from (for reuse across runs of one pose and
    gravity)."""
    world = build_world(params, sec, auger, motion)
    z0 = _Motion(motion, 1, sec.t_end).z(0.0)
    return pack(params, sec, world, float(z0), gravity, progress)


def tool_speed(motion) -> float:
    """Peak axial tool speed: A 2 pi f for the sinusoid, max |dz/dt| of a sampled history."""
    if motion.t_s is None:
        return abs(motion.amplitude_m) * 2 * np.pi * motion.frequency_hz
    return float(np.max(np.abs(np.diff(motion.z_m) / np.diff(motion.t_s))))


def scene_speed(world, wmotion, motion, gravity) -> float:
    """The scene's own speed: the largest of the flight rim speed |Omega| R_o, the peak tool
    speed and the free-fall speed sqrt(2 g z_top) over the domain."""
    return max(abs(wmotion.omega_rad_s) * world.geom.outer_radius, tool_speed(motion),
               math.sqrt(2.0 * gravity * world.z_top))


def watchdog_energy_scale(params, world, wmotion, motion, gravity, mass_total,
                          mass_chip_max) -> float:
    """Energy scale E_s of the transport watchdog (chips.engine.Watchdog stops a run when its
    kinetic energy grows past watchdog_factor x (previous value + E_s) within one check):

        E_s = M (max(g, 1e-3) z_top + (Omega R_o)^2 + v_tool^2) + 1/2 m_max v_imp^2

    M the charge mass, m_max the largest chip, v_imp = chips.impact_velocity (the impact speed
    the time step's Hertz limit is sized for). The first term is the energy of the scene's own
    motions; the second admits one chip at the design impact speed, as when the tool releases
    chips it had wedged against the borehole wall (docs/chips_checkpoint.md, "Watchdog case":
    without it a run at g = 0 and f = 0 was stopped by a physical event). A chip faster than
    sqrt(factor) v_imp within one check is beyond what the time step resolves: stopped."""
    return float(mass_total * (max(gravity, 1e-3) * world.z_top
                               + (abs(wmotion.omega_rad_s) * world.geom.outer_radius) ** 2
                               + tool_speed(motion) ** 2)
                 + 0.5 * mass_chip_max * params.impact_velocity ** 2)


def blow_up_context(exc, sim, world, wmotion, live):
    """The watchdog's BlowUpError with where the fastest chip is (radius from the axis, height,
    distance to the borehole wall and to the tool) - what a user needs to see what happened."""
    from ..engine import BlowUpError
    s, k = fastest(sim.v, live)
    if k < 0:
        return exc
    x = sim.x[k]
    rho = math.hypot(x[0], x[1])
    aug = sim.augers[0]
    xt = A.world_to_tool(x[0], x[1], x[2], aug.phi, aug.ztool)
    d_tool = A.auger_distance(xt[0], xt[1], xt[2], aug.g)[0] - sim.r[k]
    msg = (f"{exc.reason}; fastest chip sphere {int(sim.ids[k])} (radius {sim.r[k]:.3g} m) at "
           f"{s:.3g} m/s, {rho:.3g} m from the axis, z = {x[2]:.3g} m, gap to the borehole "
           f"wall {world.r_hole - rho - sim.r[k]:.3g} m, to the tool {d_tool:.3g} m (negative: "
           f"overlap); the time step is sized for impacts up to chips.impact_velocity - see "
           "docs/chips_checkpoint.md, Watchdog case")
    return BlowUpError(exc.step, msg)


# ------------------------------------------------------------------------ run + checkpoint
class _Checkpointer:
    """Observer: the run's checkpoint every `interval` steps (chips.checkpoint_interval)."""

    def __init__(self, run, interval):
        self.run = run
        self.interval = interval

    def __call__(self, sim):
        self.run.write_checkpoint()


CHECKPOINT_NAME = "chips_checkpoint.npz"


class Run:
    """One transport run after packing - the engine, the tool, the samplers, the frame writer -
    advanced to t_end by `advance`, turned into the output dict by `finish`. `write_checkpoint`
    stores everything `from_checkpoint` needs to continue it so that, at the same thread count,
    the continuation equals the uninterrupted run bit for bit (the engine state with contact,
    wall and neighbour lists; the auger's contact history and load accumulator; parked chips;
    bond state; the discharge ledger and every sampled series; the frame index)."""

    fidelity = "spheres"

    def __init__(self, **kw):
        self.__dict__.update(kw)
        self.session_t0 = None
        self.resumed_at = list(getattr(self, "resumed_at", []))
        self.speed = _SpeedMonitor(self.params.watchdog_interval, self.live_spheres,
                                   self.world.r_hole, getattr(self, "speed_rec", None),
                                   self.crush, self.sec.crush_overlap)

    # -- running
    def observers(self):
        obs = [self.sampler, self.speed]
        if self.frames is not None:
            obs.append(self.frames)
        if self.output_dir and self.params.checkpoint_interval > 0:
            obs.append(_Checkpointer(self, self.params.checkpoint_interval))
        return obs

    def live_spheres(self, sim):
        return ~self.sink.parked[sim.ids]

    def crush(self, sim, idx):
        """The crushing rule (Transport.crush_overlap): the spheres `idx` (current order) are
        crushed - recorded as having left below z_d (fines stay in the hole), parked."""
        ids = np.unique(sim.ids[idx])
        smp = self.sampler
        smp.ledger.record_exit(sim.time, ids, np.full(ids.size, smp.ledger.z_d - 1.0))
        smp.crushed += int(ids.size)
        smp.crushed_kg += float(smp.ledger.mass[ids].sum())
        smp._park(sim, ids)

    def advance(self, progress=None, label="transport"):
        sim = self.sim
        done = sim.step_count
        todo = max(0, self.nsteps - done)

        def prog(frac, msg):
            if progress is not None:
                progress(0.1 + 0.9 * (done + frac * todo) / max(self.nsteps, 1),
                         f"{label}: {msg}")

        from ..engine import BlowUpError
        self.session_t0 = time.perf_counter()
        try:
            wall = sim.run(todo, observers=self.observers(),
                           progress=prog if progress else None, label="transport")
        except BlowUpError as exc:
            raise blow_up_context(exc, sim, self.world, self.wmotion,
                                  self.live_spheres(sim)) from exc
        self.run_wall += wall
        self.session_t0 = None

    # -- checkpoint
    def checkpoint_path(self):
        from pathlib import Path
        return Path(self.output_dir) / CHECKPOINT_NAME

    def _common_meta(self) -> tuple[dict, dict]:
        m = self.motion
        run_wall = self.run_wall
        if self.session_t0 is not None:
            run_wall += time.perf_counter() - self.session_t0
        meta = {"scene": "transport", "fidelity": self.fidelity,
                "params": to_dict(self.params), "sec": to_dict(self.sec),
                "auger": to_dict(self.auger), "gravity": self.gravity,
                "motion": {"amplitude_m": m.amplitude_m, "frequency_hz": m.frequency_hz,
                           "speed_rpm": m.speed_rpm, "history": m.t_s is not None},
                "dt": self.dt, "lim": self.lim, "warnings": list(self.warnings),
                "bed": self.bed, "n_chips": self.n_chips, "nsteps": self.nsteps,
                "interval": self.interval, "step": int(self.sim.step_count),
                "frames": self.frames.frames if self.frames is not None else [],
                "frame_interval": self.frames.interval if self.frames is not None else 0,
                "frames_dir": str(self.frames.folder) if self.frames is not None else "",
                "run_wall_s": run_wall, "setup_wall_s": self.setup_wall,
                "resumed_at": self.resumed_at, "stage": self.stage_meta}
        arrays = {"tracked": self.tracked, "x0": self.x0, "mass": self.mass}
        if m.t_s is not None:
            arrays.update(motion_t_s=np.asarray(m.t_s, float), motion_z_m=np.asarray(m.z_m, float))
        a, s = self.sampler.state()
        arrays.update(a)
        meta["sampler"] = s
        meta["speed"] = self.speed.rec
        return meta, arrays

    def _engine(self) -> tuple[dict, dict]:
        aug, sink = self.aug, self.sink
        arrays = dict(aug.checkpoint_arrays(), sink_parked=sink.parked, sink_idx=sink.idx,
                      chip_of=self.chip_of)
        if self.bonds is not None:
            b = self.bonds
            arrays.update(bond_bi_id=b.bi_id, bond_bj_id=b.bj_id, bond_tab=b.tab,
                          bond_state=b.state, bond_broken=b.broken, bond_bi=b.bi,
                          bond_bj=b.bj)
        return self.sim.state(), arrays

    def write_checkpoint(self):
        from .. import checkpoint
        meta, arrays = self._common_meta()
        st, a = self._engine()
        arrays.update(a)
        meta["arrays"] = arrays
        path = self.checkpoint_path()
        path.parent.mkdir(parents=True, exist_ok=True)
        return checkpoint.save(path, st, meta)

    @classmethod
    def from_checkpoint(cls, st, meta, *, threads=None, output_dir=None) -> "Run":
        """The run stored in a checkpoint (chips.checkpoint.load), ready to `advance`."""
        ctx = _restore_context(meta, output_dir)
        arr = meta["arrays"]
        world, wmotion, params = ctx["world"], ctx["wmotion"], ctx["params"]
        aug = MeasuredAugerWall.from_checkpoint(world.geom, wmotion, MAT_STEEL, arr)
        sink = Sink(arr["sink_parked"].size)
        sink.parked = arr["sink_parked"].astype(bool)
        sink.idx = arr["sink_idx"].astype(np.int64)
        bonds = None
        hooks = []
        if "bond_bi_id" in arr:
            from .transport_bonded import BondHook
            bonds = BondHook(arr["bond_bi_id"], arr["bond_bj_id"], arr["bond_tab"])
            bonds.state = np.ascontiguousarray(arr["bond_state"], dtype=np.float64)
            bonds.broken = np.ascontiguousarray(arr["bond_broken"], dtype=np.uint8)
            bonds.bi = arr["bond_bi"].astype(np.int64)
            bonds.bj = arr["bond_bj"].astype(np.int64)
            hooks = [bonds]
        sim = Simulation.from_state(st, world.materials, threads=threads,
                                    augers=[aug, *hooks, sink])
        for a in sim.augers:
            a.advance(sim.time)
        run = cls(**ctx["common"], world=world, wmotion=wmotion, sim=sim, aug=aug, sink=sink,
                  bonds=bonds, chip_of=arr["chip_of"].astype(np.int64))
        run.ledger = M.DischargeLedger(run.mass, run.z_d)
        run.sampler = _Sampler(run.interval, world, run.ledger, sink, aug, run.tracked,
                               run.sec.d_max, bonds)
        run.sampler.restore(arr, meta["sampler"])
        run.frames = _restore_frames(run, meta, run.live_spheres)
        _check_list(run, sim, None)
        return run

    # -- result
    def finish(self) -> dict:
        sim, sampler, ledger, sink = self.sim, self.sampler, self.ledger, self.sink
        params, sec, world, bed = self.params, self.sec, self.world, self.bed
        nsteps, interval, n = self.nsteps, self.interval, self.mass.size
        if nsteps % interval:
            sampler(sim)
        xf = sim.by_id("x")
        r_id = sim.by_id("r")
        live = ~sink.parked
        bal = ledger.mass_balance(live)
        total = bal["in_domain_kg"] + bal["left_above_kg"] + bal["left_below_kg"]
        if not math.isclose(total, bal["total_kg"], rel_tol=1e-12):
            raise RuntimeError(f"mass balance violated: {bal}")
        t = np.array(sampler.t)
        kre = np.array(sampler.kre)
        td, kd = M.decimate(t, kre, sec.n_summary)
        mz = np.array(sampler.mz)
        fz = np.array(sampler.fz)
        om = self.wmotion.omega_rad_s
        load = -mz * (np.sign(om) if om != 0 else 1.0)
        lim, dt, bonds = self.lim, self.dt, self.bonds
        run_wall = self.run_wall
        summary = {
            "scene": "transport", "method": f"DEM hertz/history/{params.contact.rolling}, "
            "analytic auger", "fidelity": sec.fidelity,
            "K_re_final": float(kre[-1]), "K_re_t": {"t_s": td.tolist(), "value": kd.tolist()},
            "z_d_m": self.z_d, "h_bed_m": sec.h_bed, "bed_top_m": bed["top"],
            "t_end_s": float(sim.time), "n_chips": int(self.n_chips),
            "n_spheres": int(n), "n_bonds": int(bonds.bi_id.size) if bonds is not None else 0,
            "n_inserted": bed["n_inserted"], "charge_mass_kg": float(self.mass.sum()),
            "discharged": int(ledger.left.sum() - sampler.leaks - sampler.crushed),
            "leaked": int(sampler.leaks), "crushed": int(sampler.crushed),
            "crushed_mass_kg": self.crushed_mass(), "mass_balance": bal,
            "dt_s": dt, "rayleigh_dt_s": lim["rayleigh_dt_s"], "hertz_dt_s": lim["hertz_dt_s"],
            "limit_dt_s": lim["limit_dt_s"], "steps": int(nsteps),
            "packing_steps": bed["settle_steps"], "packing_time_s": bed["settle_time_s"],
            "particle_steps_per_s": float(n * nsteps / run_wall) if run_wall > 0 else 0.0,
            "mean_torque_nm": float(np.mean(load[1:])) if load.size > 1 else 0.0,
            "mean_axial_force_n": float(np.mean(-fz[1:])) if fz.size > 1 else 0.0,
            "omega_rad_s": om, "lifting_sense": int(world.geom.lifting_sense),
            "z_flute_bottom_m": world.geom.z_bottom, "exit_height_m": world.z_exit,
            "d_min_m": float(r_id.min() * 2), "d_max_m": float(r_id.max() * 2),
            "broken_bonds": int(sampler.broken[-1]), "threads": sim.threads,
            "neighbour_rebuilds": sim.rebuilds,
            "run_wall_s": run_wall, "wall_s": self.setup_wall + run_wall,
        }
        warnings = list(self.warnings) + self.speed_summary(summary, t)
        if self.resumed_at:
            summary["resumed_at_steps"] = list(self.resumed_at)
        if bonds is not None:
            # bonds broken by the flow (parking breaks the bonds of discharged spheres too)
            summary["K_re_basis"] = "sphere mass (bonded chips are followed fragment by fragment)"
        return {"summary": summary, "warnings": warnings, "broken": np.array(sampler.broken),
                "x": xf, "v": sim.by_id("v"),
                "w": sim.by_id("w"), "r": r_id, "x0": self.x0, "mass": self.mass,
                "parked": sink.parked.copy(), "t": t, "K_re": kre, "torque": load,
                "axial_force": -fz, "n_in": np.array(sampler.n_in), "tracked": self.tracked,
                "traj": np.array(sampler.traj).reshape(len(sampler.t), self.tracked.size, 3),
                "t_left": ledger.t_left.copy(), "z_left": ledger.z_left.copy(),
                "frames": self.frames.frames if self.frames else [], "geom": world.geom,
                "r_hole": world.r_hole, "chip_of": self.chip_of}

    def crushed_mass(self) -> float:
        return float(self.sampler.crushed_kg)

    def tool_end_min(self) -> float:
        """Lowest height the tool end reaches (= the clearance)."""
        g = self.world.geom
        return g.z_bottom - g.tip_length + z_tool_min(self.motion, self.sec.t_end)

    def speed_summary(self, summary, t) -> list:
        """Summary keys of the fastest chip and the deepest contact of the run (checked every
        watchdog_interval steps); warnings when a chip was ten times faster than the scene's
        own motions (chips wedged by the tool, released) or a contact deeper than
        OVERLAP_WARN of the sphere's radius (chips pinched: the Hertz contact has left its
        range) - docs/chips_checkpoint.md, Watchdog case."""
        rec = self.speed.rec
        own = scene_speed(self.world, self.wmotion, self.motion, self.gravity)
        summary["v_max_m_s"] = rec["v"]
        summary["v_max_t_s"] = rec["t"]
        summary["scene_speed_m_s"] = own
        summary["max_overlap_ratio"] = rec["ov"]
        summary["max_overlap_t_s"] = rec["ov_t"]
        out = []
        if rec["v"] > 10.0 * own:
            out.append(f"chip sphere {rec['id']} reached {rec['v']:.3g} m/s at t = "
                       f"{rec['t']:.4g} s ({rec['rho'] * 1e3:.3g} mm from the axis, z = "
                       f"{rec['z'] * 1e3:.3g} mm), {rec['v'] / max(own, 1e-300):.3g} x the "
                       f"scene's own speed {own:.3g} m/s: chips the tool had wedged or "
                       "pinched, released or rattling (rigid tool motion, chips that do not "
                       "crush; docs/chips_checkpoint.md, Watchdog case)")
        crush = self.sec.crush_overlap
        if self.sampler.crushed:
            out.append(f"{self.sampler.crushed} chips ({self.crushed_mass() / self.mass.sum():.3g}"
                       f" of the charge mass) crushed: a contact deeper than transport."
                       f"crush_overlap = {crush:g} of the radius (counted as fines left in the "
                       "hole; docs/chips_checkpoint.md, Watchdog case)")
        if rec["ov"] > max(OVERLAP_WARN, 1.5 * crush):
            out.append(f"chip sphere {rec['ov_id']} overlapped the {rec['ov_with']} by "
                       f"{rec['ov']:.2f} of its radius at t = {rec['ov_t']:.4g} s "
                       f"({rec['ov_rho'] * 1e3:.3g} mm from the axis, z = "
                       f"{rec['ov_z'] * 1e3:.3g} mm; tool end at z >= "
                       f"{self.tool_end_min() * 1e3:.3g} mm) (> "
                       f"{OVERLAP_WARN}): chips pinched by the tool (rigid chips do not crush) - "
                       "the Hertz contact is outside its range there (docs/chips_checkpoint.md, "
                       "Watchdog case)")
        return out


#: overlap / radius beyond which the summary warns that chips were pinched (a 1 m/s impact of
#: the reference chips overlaps by ~0.05 of the radius; Hertz theory assumes delta << R)
OVERLAP_WARN = 0.25


def _restore_context(meta, output_dir):
    """Params, sections, motion, world and the run's scalars/arrays from a checkpoint."""
    from .. import stage as S
    from ..params import Params
    pd = dict(meta["params"])
    if output_dir is not None:
        pd["output_dir"] = str(output_dir)
    params = from_dict(Params, pd)
    sec = from_dict(Transport, meta["sec"])
    auger = from_dict(Auger, meta["auger"])
    gravity = float(meta["gravity"])
    arr = meta["arrays"]
    mo = meta["motion"]
    motion = S.ToolMotion(float(mo["amplitude_m"]), float(mo["frequency_hz"]),
                          float(mo["speed_rpm"]),
                          t_s=arr["motion_t_s"] if mo["history"] else None,
                          z_m=arr["motion_z_m"] if mo["history"] else None)
    world = build_world(params, sec, auger, motion)
    wmotion = _Motion(motion, world.geom.lifting_sense, sec.t_end)
    out_dir = str(output_dir) if output_dir is not None else (params.output_dir or None)
    mass = arr["mass"].astype(np.float64)
    common = dict(params=params, sec=sec, auger=auger, gravity=gravity, motion=motion,
                  dt=float(meta["dt"]), lim=meta["lim"], warnings=list(meta["warnings"]),
                  bed=meta["bed"], n_chips=int(meta["n_chips"]), nsteps=int(meta["nsteps"]),
                  interval=int(meta["interval"]), tracked=arr["tracked"].astype(np.int64),
                  x0=arr["x0"], mass=mass, z_d=sec.z_d if sec.z_d > 0 else sec.h_bed,
                  output_dir=out_dir, run_wall=float(meta["run_wall_s"]),
                  setup_wall=float(meta["setup_wall_s"]), stage_meta=meta.get("stage", {}),
                  resumed_at=list(meta.get("resumed_at", [])) + [int(meta["step"])],
                  speed_rec=meta["speed"])
    return {"params": params, "world": world, "wmotion": wmotion, "common": common}


def _restore_frames(run, meta, live):
    """The frame writer of a resumed run; frames written before the checkpoint into another
    folder are copied into this run's frames folder, so its .pvd index is complete."""
    import shutil
    from pathlib import Path
    if not run.output_dir or not meta["frame_interval"]:
        return None
    folder = Path(run.output_dir) / "frames"
    folder.mkdir(parents=True, exist_ok=True)
    old = Path(meta["frames_dir"]) if meta["frames_dir"] else None
    step = int(meta["step"])
    kept = []
    for t, name in meta["frames"]:
        if int(name.rsplit("_", 1)[1].split(".")[0]) > step:
            continue                    # written after the checkpoint: the resumed run rewrites it
        if old is not None and old.resolve() != folder.resolve() and (old / name).is_file():
            shutil.copy2(old / name, folder / name)
        kept.append((t, name))
    from ..output import write_pvd
    write_pvd(folder / "transport.pvd", kept)
    return _Frames(folder, int(meta["frame_interval"]), live, run.chip_of, kept)


def _check_list(run, sim, owner):
    """Independent check that the restored neighbour list holds every touching pair (STYLE.md:
    re-run the neighbour search on resume); a list that does not is rebuilt (correct, no longer
    bit-identical: said in the warnings)."""
    from .. import checkpoint
    own = None if owner is None else owner[sim.ids]
    miss = checkpoint.missing_touching_pairs(sim.x, sim.r, sim.rowptr, sim.nbr, sim._list_half,
                                             own)
    if miss:
        sim.rebuild()
        run.warnings.append(f"resume: the stored neighbour list missed {miss} touching pairs; "
                            "rebuilt (the continuation is correct but not bit-identical)")


def run(params, sec: Transport, auger: Auger, gravity: float, motion, *, progress=None,
        output_dir=None, bed: PK.Bed | None = None, stage_meta=None) -> dict:
    """Pack (unless `bed`, a charge packed by `pack` for the same auger pose, is given), then
    run the transport scene for t_end. Returns a dict of arrays and the summary (the stage
    wraps it in its Result). Fidelity "clumps" runs chips/scenes/transport_clumps.py. With
    `output_dir` and chips.checkpoint_interval > 0 the run checkpoints itself (`resume`)."""
    if sec.fidelity == "clumps":
        if bed is not None:
            raise ValueError("bed: a sphere charge cannot start a clump run (fidelity = clumps)")
        from . import transport_clumps
        return transport_clumps.run(params, sec, auger, gravity, motion, progress=progress,
                                    output_dir=output_dir, stage_meta=stage_meta)
    wall0 = time.perf_counter()
    if not (math.isfinite(gravity) and gravity >= 0):
        raise ValueError(f"gravity = {gravity} m/s^2: allowed: >= 0 and finite")
    world = build_world(params, sec, auger, motion)
    sense = world.geom.lifting_sense
    wmotion = _Motion(motion, sense, sec.t_end)
    z0 = float(wmotion.z(0.0))

    def prog_pack(frac, msg):
        if progress is not None:
            progress(0.1 * frac, msg)

    bonds = None
    n_chips = None
    chip_of = None
    if sec.fidelity == "bonded":
        if bed is not None:
            raise ValueError("bed: a sphere charge cannot start a bonded run")
        from . import transport_bonded
        bed, bonds, n_chips, chip_of = transport_bonded.pack(
            params, sec, world, z0, gravity, _module(), prog_pack if progress else None)
    elif bed is None:
        bed = pack(params, sec, world, z0, gravity, prog_pack if progress else None)
    elif not math.isclose(bed.z_bottom, world.geom.z_bottom, rel_tol=0, abs_tol=1e-12):
        raise ValueError(f"bed: packed around a flute bottom at {bed.z_bottom} m; this run's "
                         f"is at {world.geom.z_bottom} m (other amplitude/clearance); allowed: "
                         "a bed packed for the same tool pose")
    x, r = bed.x, bed.r
    n = r.size
    if chip_of is None:
        chip_of = np.arange(n, dtype=np.int64)
    mass = world.materials[MAT_CHIP].density * 4.0 / 3.0 * np.pi * r ** 3
    dt, lim, warnings = time_step(params, world, r, mass)
    if wmotion.periodic:
        warnings = list(warnings) + [
            f"tool history covers {wmotion.period[1]:.4g} s from t = {wmotion.period[0]:.4g} s; "
            f"the drift between its ends removed and repeated periodically over t_end = "
            f"{sec.t_end:.4g} s (step at each wrap {wmotion.jump_m:.3g} m)"]
    m_chip = np.zeros(int(chip_of.max()) + 1)
    np.add.at(m_chip, chip_of, mass)
    scale = watchdog_energy_scale(params, world, wmotion, motion, gravity, float(mass.sum()),
                                  float(m_chip.max()))
    sim, aug, sink = _sim(params, world, x, r, wmotion, gravity, dt, scale,
                          hooks=[bonds] if bonds is not None else [])
    if bonds is not None:
        from ..bonds import bond_critical_dt
        m_s, i_s = sim.by_id("m"), sim.by_id("inertia")
        dt_b = bond_critical_dt(m_s, i_s, bonds.bi_id, bonds.bj_id, bonds.tab)
        if dt > dt_b and not params.unsafe_dt:
            raise ValueError(f"dt = {dt:.4g} s exceeds the parallel-bond limit {dt_b:.4g} s "
                             "(chips.bonds.bond_critical_dt); allowed: dt <= that limit")
    z_d = sec.z_d if sec.z_d > 0 else sec.h_bed
    ledger = M.DischargeLedger(mass, z_d)
    ntr = min(sec.n_tracked, n)
    tracked = np.unique(np.linspace(0, n - 1, ntr).round().astype(np.int64)) if ntr else \
        np.zeros(0, np.int64)
    interval = max(1, int(round(sec.sample_dt / dt)))
    sampler = _Sampler(interval, world, ledger, sink, aug, tracked, sec.d_max, bonds)
    sampler(sim)                       # t = 0 sample
    bed_meta = {"top": float(bed.top), "n_inserted": int(bed.n_inserted),
                "settle_steps": int(bed.settle_steps), "settle_time_s": float(bed.settle_time_s)}
    R = Run(params=params, sec=sec, auger=auger, gravity=float(gravity), motion=motion,
            world=world, wmotion=wmotion, sim=sim, aug=aug, sink=sink, bonds=bonds,
            ledger=ledger, sampler=sampler, frames=None, tracked=tracked, interval=interval,
            nsteps=int(math.ceil(sec.t_end / dt)), dt=dt, lim=lim, warnings=list(warnings),
            bed=bed_meta, x0=x, mass=mass, z_d=z_d,
            n_chips=int(n if n_chips is None else n_chips), chip_of=chip_of,
            output_dir=output_dir or None, run_wall=0.0, setup_wall=0.0,
            stage_meta=dict(stage_meta or {}))
    if output_dir and sec.frame_dt > 0:
        R.frames = _Frames(output_dir + "/frames", max(1, int(round(sec.frame_dt / dt))),
                           R.live_spheres, chip_of)
        R.frames(sim)
    R.setup_wall = time.perf_counter() - wall0
    R.advance(progress)
    return R.finish()


def resume(checkpoint_path, *, progress=None, threads=None, output_dir=None) -> tuple:
    """Continue a transport run from its checkpoint to t_end: (output dict as `run` returns
    it, the resumed Run: its params, motion and stage_meta). Same thread count ->
    bit-identical to the uninterrupted run."""
    from .. import checkpoint
    st, meta = checkpoint.load(checkpoint_path)
    return resume_loaded(st, meta, progress=progress, threads=threads, output_dir=output_dir)


def resume_loaded(st, meta, *, progress=None, threads=None, output_dir=None) -> tuple:
    if meta.get("scene") != "transport":
        raise ValueError(f"checkpoint scene = {meta.get('scene')!r}: allowed: 'transport'")
    if meta["fidelity"] == "clumps":
        from . import transport_clumps
        R = transport_clumps.ClumpRun.from_checkpoint(st, meta, threads=threads,
                                                      output_dir=output_dir)
    else:
        R = Run.from_checkpoint(st, meta, threads=threads, output_dir=output_dir)
    R.advance(progress)
    return R.finish(), R


# ------------------------------------------------------------------------ export
def export(folder, *, t, k_re, torque, axial_force, traj, tracked, x, v, r, parked, geom,
           r_hole, z_d, n_in=None, broken=None, chip_of=None) -> list:
    """K_re(t) CSV + PNG, tool load CSV, trajectories PNG (x, y, z vs t and 3-D), the final
    chips as VTU coloured by axial velocity, the auger surface VTU (world frame at t = 0)."""
    from pathlib import Path

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..output import write_series_csv
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    cols = {"t_s": t, "K_re": k_re, "load_torque_nm": torque, "axial_force_n": axial_force}
    if n_in is not None and len(n_in) == len(t):
        cols["chips_in_domain"] = n_in
    if broken is not None and len(broken) == len(t):
        cols["broken_bonds"] = broken
    out.append(write_series_csv(folder / "chips_K_re.csv", cols))
    fig, ax = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    ax[0].plot(t, k_re, "C0-")
    ax[0].set_ylabel("K_re (mass fraction above z_d)")
    ax[0].set_title(f"chip removal, z_d = {z_d * 1e3:g} mm")
    ax[0].set_ylim(-0.02, 1.02)
    ax[0].grid(alpha=0.3)
    ax[1].plot(t[1:], np.asarray(torque)[1:] * 1e6, "C1-", lw=0.8)
    ax[1].set_ylabel("load torque (uN m)")
    ax[1].set_xlabel("t (s)")
    ax[1].grid(alpha=0.3)
    fig.tight_layout()
    p = folder / "chips_K_re.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    out.append(p)
    traj = np.asarray(traj)
    if traj.size:
        fig = plt.figure(figsize=(10, 4.8))
        axs = [fig.add_subplot(1, 2, 1)]
        a3 = fig.add_subplot(1, 2, 2, projection="3d")
        for j in range(traj.shape[1]):
            c = f"C{j % 10}"
            axs[0].plot(t, traj[:, j, 2] * 1e3, c + "-", lw=1.0, label=f"chip {tracked[j]}")
            axs[0].plot(t, traj[:, j, 0] * 1e3, c + ":", lw=0.6)
            axs[0].plot(t, traj[:, j, 1] * 1e3, c + "--", lw=0.6)
            a3.plot(traj[:, j, 0] * 1e3, traj[:, j, 1] * 1e3, traj[:, j, 2] * 1e3, c, lw=0.8)
        axs[0].set_xlabel("t (s)")
        axs[0].set_ylabel("z (solid), x (dotted), y (dashed)  (mm)")
        axs[0].grid(alpha=0.3)
        axs[0].legend(fontsize=7, loc="upper left")
        a3.set_xlabel("x (mm)")
        a3.set_ylabel("y (mm)")
        a3.set_zlabel("z (mm)")
        fig.tight_layout()
        p = folder / "chips_trajectories.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        out.append(p)
    live = ~np.asarray(parked, bool)
    ids = np.flatnonzero(live)
    out.append(write_chips_vtu(folder / "chips_final.vtu", np.asarray(x)[live],
                               np.asarray(r)[live], np.asarray(v)[live], ids,
                               None if chip_of is None else np.asarray(chip_of)[live]))
    p = folder / "auger_surface.vtu"
    A.write_auger_vtu(geom, p)
    out.append(p)
    return out
