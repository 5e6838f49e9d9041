"""Scene `box_settle` - the LIGGGHTS speed peer (../shared/bench/liggghts/in.box_settle).

N = nx ny nz spheres of radius R start at rest on a simple-cubic lattice of spacing a (sites at
(i + 1/2) a) with a uniform random jitter in [-j, j] per axis, in the closed box
[0, nx a] x [0, ny a] x [0, (nz + 2) a] of six frictional planes (same material and contact model
as the particles), gravity -g e_z, dt = dt_fraction * T_R, skin 0.1 mm. Phase 1 (n_settle steps):
fall, impact, compaction; phase 2 (n_dense steps): the dense bed - the speed figure.
The jitter comes from numpy's PCG64 with the config seed (LIGGGHTS' own generator differs, so
beds agree statistically, not particle by particle).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rpud.fields import from_dict, to_dict

from .. import _jit, checkpoint
from ..engine import Simulation, Watchdog
from ..kernels.walls import PL_COLS
from ..materials import pair_table
from ..output import FrameWriter
from ..params import Params
from ..timestep import check_dt, rayleigh_time, time_step_limits


def lattice(p, seed: int) -> np.ndarray:
    """Jittered simple-cubic lattice positions (N, 3), z-fastest last (x fastest)."""
    a = p.spacing
    k, j, i = np.meshgrid(np.arange(p.nz), np.arange(p.ny), np.arange(p.nx), indexing="ij")
    x = np.stack([(i.ravel() + 0.5) * a, (j.ravel() + 0.5) * a, (k.ravel() + 0.5) * a], axis=1)
    rng = np.random.Generator(np.random.PCG64(seed))
    x += rng.uniform(-p.jitter, p.jitter, size=x.shape)
    return x, rng


def box(p) -> tuple[np.ndarray, np.ndarray]:
    """Box extent (3,) and its six planes (normals inward), wall material index 0."""
    L = np.array([p.nx * p.spacing, p.ny * p.spacing, (p.nz + 2) * p.spacing])
    rows = []
    for ax in range(3):
        for side, pos in ((1.0, 0.0), (-1.0, L[ax])):
            row = np.zeros(PL_COLS)
            row[ax] = pos
            row[3 + ax] = side
            row[9] = 0.0
            rows.append(row)
    return L, np.array(rows)


class Series:
    """Observer sampling t, kinetic energy and zmax every `interval` steps."""

    def __init__(self, interval, t=(), ke=(), zmax=()):
        self.interval = interval
        self.t, self.ke, self.zmax = list(t), list(ke), list(zmax)

    def __call__(self, sim):
        et, er = sim.kinetic_energy()
        self.t.append(sim.time)
        self.ke.append(et + er)
        self.zmax.append(float(sim.x[:, 2].max()))


class Runner:
    """Runs the scene's phases with observers; its checkpoint (chips.checkpoint) holds the
    whole run: engine, phase, series, frames, RNG state. `run` returns the chips.Result
    fields."""

    def __init__(self, params, sim, phases, limits, warnings, rng_state,
                 series=None, phase=0, done_in_phase=0, phase_wall=None, frames=None):
        self.params = params
        self.sim = sim
        self.phases = phases
        self.limits = limits
        self.warnings = list(warnings)
        self.rng_state = rng_state
        self.series = series or Series(params.series_interval)
        self.phase = phase
        self.done_in_phase = done_in_phase
        self.phase_wall = dict(phase_wall or {})
        self.out = Path(params.output_dir) if params.output_dir else None
        self.frames = None
        if self.out is not None and params.frame_interval > 0:
            self.frames = FrameWriter(self.out / "frames", params.frame_interval)
            if frames:
                self.frames.frames = [tuple(fr) for fr in frames]

    def checkpoint_path(self) -> Path:
        return self.out / checkpoint.CHECKPOINT_NAME

    def write_checkpoint(self):
        if self.out is None:
            return None
        meta = {"params": to_dict(self.params), "phase": self.phase,
                "done_in_phase": self.done_in_phase + self._chunk_done(),
                "phase_wall": self.phase_wall, "limits": self.limits,
                "warnings": self.warnings, "rng_state": self.rng_state,
                "frames": self.frames.frames if self.frames else [],
                "arrays": {"series_t": np.array(self.series.t),
                           "series_ke": np.array(self.series.ke),
                           "series_zmax": np.array(self.series.zmax)}}
        return checkpoint.save(self.checkpoint_path(), self.sim.state(), meta)

    def _chunk_done(self):
        return self.sim.step_count - self._chunk_start

    _chunk_start = 0

    def run(self, progress=None):
        sim = self.sim
        total = sum(n for _, n in self.phases)
        obs = [self.series]
        if self.frames is not None:
            obs.append(self.frames)
        if self.out is not None and self.params.checkpoint_interval > 0:
            obs.append(checkpoint.Checkpointer(self.write_checkpoint,
                                               self.params.checkpoint_interval))
        while self.phase < len(self.phases):
            name, n = self.phases[self.phase]
            todo = n - self.done_in_phase
            before = sum(m for _, m in self.phases[:self.phase]) + self.done_in_phase

            def prog(frac, msg, _b=before, _t=todo):
                if progress is not None:
                    progress((_b + frac * _t) / max(total, 1), f"{name}: {msg}")

            self._chunk_start = sim.step_count
            wall = sim.run(todo, observers=obs, progress=prog if progress else None, label=name)
            w0, s0, c0 = self.phase_wall.get(name, (0.0, 0, 0.0))
            self.phase_wall[name] = (w0 + wall, s0 + todo, c0 + sim.last_run_cpu_s)
            self.phase += 1
            self.done_in_phase = 0
            self._chunk_start = sim.step_count
        return self.result()

    def result(self) -> dict:
        sim = self.sim
        p = self.params
        et, er = sim.kinetic_energy()
        x = sim.by_id("x")
        rates = {}
        for name, (wall, steps, cpu) in self.phase_wall.items():
            rates[f"particle_steps_per_s_{name}"] = sim.n * steps / wall if wall > 0 else 0.0
            rates[f"particle_steps_per_cpu_s_{name}"] = sim.n * steps / cpu if cpu > 0 else 0.0
        steps = sum(s for _, s, _ in self.phase_wall.values())
        summary = {
            "scene": p.scene, "method": f"DEM hertz/history/{p.contact.rolling}",
            "fidelity": "spheres", "n_particles": sim.n, "steps": int(sim.step_count),
            "dt_s": sim.dt, "rayleigh_dt_s": self.limits["rayleigh_dt_s"],
            "hertz_dt_s": self.limits["hertz_dt_s"], "limit_dt_s": self.limits["limit_dt_s"],
            "simulated_time_s": sim.time,
            "particle_steps_per_s": rates.get("particle_steps_per_s_dense",
                                              next(iter(rates.values()), 0.0)),
            **rates,
            "bed_height_m": float(x[:, 2].max()),
            "mean_height_m": float(x[:, 2].mean()),
            "height_p95_m": float(np.percentile(x[:, 2], 95)),
            "kinetic_energy_j": et + er, "kinetic_energy_rot_j": er,
            "contacts": sim.contacts(), "neighbour_rebuilds": sim.rebuilds,
            "memory_bytes_per_particle": sim.memory_bytes() / sim.n,
            "threads": sim.threads, "threading_layer": _jit.threading_layer(),
            "wall_s": float(sum(w for w, _, _ in self.phase_wall.values())),
        }
        if steps == 0:
            summary["wall_s"] = 0.0
        return dict(scene=p.scene, x_m=x, v_m_s=sim.by_id("v"), w_rad_s=sim.by_id("w"),
                      radius_m=sim.by_id("r"), series_t_s=np.array(self.series.t),
                      series_ke_j=np.array(self.series.ke),
                      series_zmax_m=np.array(self.series.zmax),
                      summary_json=json.dumps(summary), warnings=tuple(self.warnings))


def phases(b) -> list:
    """The scene's phases: (name, steps)."""
    return [("settle", b.n_settle), ("dense", b.n_dense)]


def simulation(params):
    """(engine, phases, time-step limits, warnings, RNG state) of the scene (the one place it
    builds its simulation)."""
    b = params.box_settle
    x, rng = lattice(b, params.seed)
    L, planes = box(b)
    n = x.shape[0]
    r = np.full(n, b.radius)
    mats = [b.material]
    tab = pair_table(mats, {(0, 0): b.interaction})
    mass = mats[0].density * 4.0 / 3.0 * np.pi * r ** 3
    limits = time_step_limits(r, mass, np.zeros(n, int), mats, tab, [0],
                              params.impact_velocity, params.hertz_steps_per_contact)
    dt = params.dt_fraction * rayleigh_time(b.radius, mats[0].density, mats[0].shear_modulus,
                                            mats[0].poisson_ratio)
    warnings = check_dt(dt, limits, params.unsafe_dt)
    wd = Watchdog(params.watchdog_interval, params.watchdog_factor,
                  energy_scale=float(mass.sum() * max(b.gravity, 1e-3) * L[2]))
    sim = Simulation(x, r, np.zeros(n, int), mats, tab, planes=planes,
                     gravity=(0.0, 0.0, -b.gravity), dt=dt, skin=params.skin,
                     rolling=params.contact.rolling, threads=params.threads,
                     domain=(np.zeros(3), L), overlap_tolerance=params.overlap_tolerance,
                     watchdog=wd)
    return sim, phases(b), limits, warnings, rng.bit_generator.state


def resume(st, meta, *, threads=None, output_dir=None) -> Runner:
    """The run of a box_settle checkpoint (chips.checkpoint.load), ready to `run`; the engine
    comes back through chips.checkpoint.restore_simulation."""
    pd = meta["params"]
    if output_dir is not None:
        pd["output_dir"] = output_dir
    if threads is not None:
        pd["threads"] = threads
    params = from_dict(Params, pd)
    if params.scene != "box_settle":  # pragma: no cover
        raise ValueError(f"scene = {params.scene!r}: allowed: 'box_settle' (transport "
                         "checkpoints carry their scene)")
    mats = [params.box_settle.material]
    warnings = list(meta["warnings"])
    sim = checkpoint.restore_simulation(Simulation, st, mats, threads=threads, warnings=warnings)
    ph = phases(params.box_settle)
    arr = meta["arrays"]
    series = Series(params.series_interval, arr["series_t"].tolist(), arr["series_ke"].tolist(),
                     arr["series_zmax"].tolist())
    runner = Runner(params, sim, ph, meta["limits"], warnings, meta["rng_state"],
                     series=series, phase=int(meta["phase"]),
                     done_in_phase=int(meta["done_in_phase"]),
                     phase_wall={k: (float(v[0]), int(v[1]), float(v[2]))
                                 for k, v in meta["phase_wall"].items()},
                     frames=meta["frames"])
    # a checkpoint taken exactly at a phase end continues with the next phase
    while runner.phase < len(ph) and runner.done_in_phase >= ph[runner.phase][1]:
        runner.done_in_phase -= ph[runner.phase][1]
        runner.phase += 1
    return runner
