"""The chips stage API: `solve`, `resume`, `Result`, `ToolMotion` (docs/architecture.md)."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rpud import npz as rpud_npz
from rpud.fields import from_dict, to_dict

from . import _jit, checkpoint
from .engine import Simulation, Watchdog
from .materials import pair_table
from .motion import ToolMotion
from .output import FrameWriter, write_series_csv, write_frame_vtu
from .params import Params
from .scenes import box_settle as scene_box
from .timestep import check_dt, time_step_limits


@dataclass(frozen=True)
class Result:
    """Final particle state (input order), time series and the summary."""

    scene: str
    x_m: np.ndarray
    v_m_s: np.ndarray
    w_rad_s: np.ndarray
    radius_m: np.ndarray
    series_t_s: np.ndarray
    series_ke_j: np.ndarray
    series_zmax_m: np.ndarray
    summary_json: str
    warnings: tuple = ()
    # transport scene (empty for the other scenes)
    k_re: np.ndarray = field(default_factory=lambda: np.zeros(0))
    load_torque_nm: np.ndarray = field(default_factory=lambda: np.zeros(0))
    axial_force_n: np.ndarray = field(default_factory=lambda: np.zeros(0))
    traj_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    tracked: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    parked: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    chips_in_domain: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    broken_bonds: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    chip_of_sphere: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    geometry_json: str = "{}"

    def summary(self) -> dict:
        s = json.loads(self.summary_json)
        s["warnings"] = list(self.warnings)
        return s

    def to_npz(self, path) -> Path:
        return rpud_npz.save(self, path)

    @classmethod
    def from_npz(cls, path) -> "Result":
        return rpud_npz.load(cls, path)

    def export(self, folder) -> list[Path]:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        if self.scene == "transport":
            from .transport_stage import export_transport
            return export_transport(self, folder)
        if self.scene == "repose":
            return [write_frame_vtu(folder / "chips_heap.vtu", self.x_m, self.radius_m,
                                    self.v_m_s, self.w_rad_s, np.zeros_like(self.x_m),
                                    np.arange(self.radius_m.size))]
        out = [write_series_csv(folder / "chips_series.csv",
                                {"t_s": self.series_t_s, "kinetic_energy_j": self.series_ke_j,
                                 "zmax_m": self.series_zmax_m})]
        out.append(write_frame_vtu(folder / "chips_final.vtu", self.x_m, self.radius_m,
                                   self.v_m_s, self.w_rad_s, np.zeros_like(self.x_m),
                                   np.arange(self.radius_m.size)))
        return out


# ---------------------------------------------------------------- runner
class _Series:
    """Observer sampling t, kinetic energy and zmax every `interval` steps."""

    def __init__(self, interval, t=(), ke=(), zmax=()):
        self.interval = interval
        self.t, self.ke, self.zmax = list(t), list(ke), list(zmax)

    def __call__(self, sim):
        et, er = sim.kinetic_energy()
        self.t.append(sim.time)
        self.ke.append(et + er)
        self.zmax.append(float(sim.x[:, 2].max()))


class _Runner:
    """Runs a scene's phases with observers; owns checkpoint/resume of the whole run."""

    def __init__(self, params: Params, sim: Simulation, phases, limits, warnings, rng_state,
                 series=None, phase=0, done_in_phase=0, phase_wall=None, frames=None):
        self.params = params
        self.sim = sim
        self.phases = phases
        self.limits = limits
        self.warnings = list(warnings)
        self.rng_state = rng_state
        self.series = series or _Series(params.series_interval)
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

    def result(self) -> Result:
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
        return Result(scene=p.scene, x_m=x, v_m_s=sim.by_id("v"), w_rad_s=sim.by_id("w"),
                      radius_m=sim.by_id("r"), series_t_s=np.array(self.series.t),
                      series_ke_j=np.array(self.series.ke),
                      series_zmax_m=np.array(self.series.zmax),
                      summary_json=json.dumps(summary), warnings=tuple(self.warnings))


def _build_box_settle(params: Params):
    b = params.box_settle
    x, rng = scene_box.lattice(b, params.seed)
    L, planes = scene_box.box(b)
    n = x.shape[0]
    r = np.full(n, b.radius)
    mats = [b.material]
    tab = pair_table(mats, {(0, 0): b.interaction})
    mass = mats[0].density * 4.0 / 3.0 * np.pi * r ** 3
    limits = time_step_limits(r, mass, np.zeros(n, int), mats, tab, [0],
                              params.impact_velocity, params.hertz_steps_per_contact)
    from .timestep import rayleigh_time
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
    phases = [("settle", b.n_settle), ("dense", b.n_dense)]
    return sim, phases, limits, warnings, rng.bit_generator.state


def solve(params: Params, *, progress=None, motion: ToolMotion | None = None) -> Result:
    """Run the configured scene. `motion` (tool kinematics) is used by the auger scenes."""
    if not isinstance(params, Params):
        raise TypeError("params must be chips.Params")
    if params.scene == "transport":
        from .transport_stage import solve_transport
        return Result(**solve_transport(params, motion, progress))
    if params.scene == "repose":
        from .transport_stage import solve_repose
        return Result(**solve_repose(params, progress))
    if params.scene == "box_settle":
        sim, phases, limits, warnings, rng_state = _build_box_settle(params)
    else:  # pragma: no cover - guarded by Params choices
        raise ValueError(f"scene = {params.scene!r}: not implemented")
    runner = _Runner(params, sim, phases, limits, warnings, rng_state)
    return runner.run(progress)


def resume(checkpoint_path, *, progress=None, threads: int | None = None,
           output_dir: str | None = None) -> Result:
    """Continue a run from its checkpoint (`<output_dir>/chips_checkpoint.npz`, written every
    `checkpoint_interval` steps) to its end: the box_settle scene to the end of its last phase,
    the transport scene (spheres, clumps, bonded) to t_end. With the same thread count the
    continuation is bit-identical to the uninterrupted run. `output_dir` (default: the run's
    own) receives the new checkpoints and frames."""
    st, meta = checkpoint.load(checkpoint_path)
    if meta.get("scene") == "transport":
        from .transport_stage import resume_transport
        return Result(**resume_transport(st, meta, progress, threads, output_dir))
    pd = meta["params"]
    if output_dir is not None:
        pd["output_dir"] = output_dir
    if threads is not None:
        pd["threads"] = threads
    params = from_dict(Params, pd)
    if params.scene == "box_settle":
        mats = [params.box_settle.material]
    else:  # pragma: no cover
        raise ValueError(f"scene = {params.scene!r}: not implemented")
    warnings = list(meta["warnings"])
    sim = checkpoint.restore_simulation(Simulation, st, mats, threads=threads, warnings=warnings)
    if params.scene == "box_settle":
        phases = [("settle", params.box_settle.n_settle), ("dense", params.box_settle.n_dense)]
    arr = meta["arrays"]
    series = _Series(params.series_interval, arr["series_t"].tolist(), arr["series_ke"].tolist(),
                     arr["series_zmax"].tolist())
    runner = _Runner(params, sim, phases, meta["limits"], warnings, meta["rng_state"],
                     series=series, phase=int(meta["phase"]),
                     done_in_phase=int(meta["done_in_phase"]),
                     phase_wall={k: (float(v[0]), int(v[1]), float(v[2]))
                                 for k, v in meta["phase_wall"].items()},
                     frames=meta["frames"])
    # a checkpoint taken exactly at a phase end continues with the next phase
    while runner.phase < len(phases) and runner.done_in_phase >= phases[runner.phase][1]:
        runner.done_in_phase -= phases[runner.phase][1]
        runner.phase += 1
    return runner.run(progress)
