"""One transport run for every chip fidelity (`fidelity.Spheres`, `bonded.Bonded`,
`clumps.Clumps` as its strategy): pack, build the engine, advance to t_end under the sampler,
the speed monitor, the frame writer and the checkpointer, turn it into the output dict; and its
checkpoint/resume (the scene docstring, "Checkpoint/resume")."""
from __future__ import annotations

import math
import time

import numpy as np

from rpud.fields import from_dict, to_dict

from ... import checkpoint
from ... import crushing as CR
from ... import metrics as M
from ...engine import BlowUpError
from ...kernels import auger as KA
from ...mesh_wall import mesh_summary
from ...motion import ToolMotion, WorldMotion, z_tool_min
from ...params import Auger, Params, Transport
from .bonded import Bonded
from .clumps import Clumps
from .export import Frames, restore_frames
from .fidelity import Spheres
from .observe import RestDetector, Sampler, SpeedMonitor, fastest, rest_speed
from .world import build_world, scene_speed, watchdog_energy_scale

FIDELITY = {"spheres": Spheres, "bonded": Bonded, "clumps": Clumps}

#: overlap / radius beyond which the summary warns that chips were pinched (a 1 m/s impact of
#: the reference chips overlaps by ~0.05 of the radius; Hertz theory assumes delta << R)
OVERLAP_WARN = 0.25


class Run:
    """One transport run after packing - the engine, the tool, the samplers, the frame writer -
    advanced to t_end by `advance`, turned into the output dict by `finish`. `write_checkpoint`
    stores everything `from_checkpoint` needs to continue it so that, at the same thread count,
    the continuation equals the uninterrupted run bit for bit (the engine state with contact,
    wall and neighbour lists; the auger's contact history and load accumulator; the
    fidelity's own state: parked chips, bonds, rigid bodies; the discharge ledger and every
    sampled series; the frame index)."""

    def __init__(self, *, params, sec, auger, gravity, motion, world, wmotion, fid, sim, aug,
                 dt, lim, warnings, bed, x0, mass, n_chips, chip_of, nsteps, interval, tracked,
                 output_dir=None, stage_meta=None, run_wall=0.0, setup_wall=0.0,
                 resumed_at=(), speed_rec=None, rest_state=None):
        self.params, self.sec, self.auger, self.gravity = params, sec, auger, float(gravity)
        self.motion, self.world, self.wmotion, self.fid = motion, world, wmotion, fid
        self.sim, self.aug, self.dt, self.lim = sim, aug, dt, lim
        self.warnings, self.bed, self.x0, self.mass = list(warnings), bed, x0, mass
        self.n_chips, self.chip_of = int(n_chips), np.asarray(chip_of, dtype=np.int64)
        self.nsteps, self.interval, self.tracked = int(nsteps), int(interval), tracked
        self.output_dir = output_dir or None
        self.stage_meta = dict(stage_meta or {})
        self.run_wall, self.setup_wall = float(run_wall), float(setup_wall)
        self.resumed_at = list(resumed_at)
        self.session_t0 = None
        self.z_d = sec.z_d if sec.z_d > 0 else sec.h_bed
        self.ledger = M.DischargeLedger(mass, self.z_d)
        self.sampler = Sampler(self.interval, fid, self.ledger, aug, tracked)
        self.frames = None
        self.speed = SpeedMonitor(params.watchdog_interval, fid.live_spheres, world.r_hole,
                                  speed_rec, self.crush, sec.crush_overlap,
                                  z_wall=(float(world.cylinders[0, 4]),
                                          float(world.cylinders[0, 5])))
        self.rest = None
        if motion.is_static and sec.rest_tolerance > 0:
            self.rest = RestDetector(params.watchdog_interval, fid.live_spheres,
                                     rest_speed(sec.rest_tolerance, sec.d_min, sec.t_end),
                                     sec.rest_hold, rest_state)
        self.rule = None
        if params.crushing.rule == "strength":
            self.rule = CR.CrushRule(
                params.crushing, sim.by_id("r"),
                CR.real_materials(world.materials, params.chip, params.crushing.youngs_modulus),
                self.crush, tool=aug, live=fid.live_spheres,
                body_of=self.chip_of if fid.name == "clumps" else None)
            sim.sinks.insert(0, self.rule)   # the step's collision scan, before the sink

    # -- running
    def observers(self):
        obs = [self.sampler, self.speed]
        if self.rest is not None:
            obs.append(self.rest)
        if self.rule is not None:
            obs.insert(0, self.rule)
        if self.frames is not None:
            obs.append(self.frames)
        if self.output_dir and self.params.checkpoint_interval > 0:
            obs.append(checkpoint.Checkpointer(self.write_checkpoint,
                                               self.params.checkpoint_interval))
        return obs

    def start_frames(self):
        if self.output_dir and self.sec.frame_dt > 0:
            self.frames = Frames(self.output_dir + "/frames",
                                 max(1, int(round(self.sec.frame_dt / self.dt))),
                                 self.fid.live_spheres, self.chip_of)
            self.frames(self.sim)

    def crush(self, sim, idx, cause="overlap"):
        """A crushing rule: the chips of the spheres `idx` (current order) are crushed (fines,
        by cause: chips.crushing.CAUSES, or "overlap" for transport.crush_overlap)."""
        self.sampler.crush(sim, self.fid.crush_bodies(sim, idx), cause)

    def advance(self, progress=None):
        sim = self.sim
        done = sim.step_count
        todo = max(0, self.nsteps - done)
        label = self.fid.label

        def prog(frac, msg):
            if progress is not None:
                progress(0.1 + 0.9 * (done + frac * todo) / max(self.nsteps, 1),
                         f"{label}: {msg}")

        self.session_t0 = time.perf_counter()
        if not self.held:        # (a checkpoint written at the rest exit's own step is held)
            try:
                wall = sim.run(todo, observers=self.observers(),
                               progress=prog if progress else None, label="transport")
            except BlowUpError as exc:
                raise blow_up_context(exc, sim, self.world, self.aug,
                                      self.fid.live_spheres(sim)) from exc
            self.run_wall += wall
        self.session_t0 = None
        if self.held and sim.step_count < self.nsteps:
            self.hold_to_end()
            if progress is not None:
                progress(1.0, f"{label}: at rest from t = {self.rest.exit_t:.4g} s, held to "
                         f"t_end = {sim.time:.4g} s")

    @property
    def held(self) -> bool:
        """The rest exit fired: the run stopped integrating before t_end."""
        return self.rest is not None and self.rest.exit_step is not None

    @property
    def steps_integrated(self) -> int:
        return int(self.rest.exit_step) if self.held else self.nsteps

    def hold_to_end(self):
        """The rest exit (`RestDetector`): the resting state held from its step to nsteps -
        the clock advanced step by step as the engine does (same float sum, so the sample times
        equal an integrated run's), one sample at every sample step and at the last (K_re,
        trajectories, chips in the domain from the unchanged state; the tool load of the first
        held sample is the mean of the steps since the last sample, later ones repeat it), a
        frame at every frame step."""
        sim, smp, fr = self.sim, self.sampler, self.frames
        k0, t, dt = int(sim.step_count), float(sim.time), sim.dt
        acc = getattr(self.aug, "acc", None)
        load = None if acc is not None and acc[2] > 0 else (smp.mz[-1], smp.fz[-1])
        for k in range(k0 + 1, self.nsteps + 1):
            t += dt
            on_sample = k % self.interval == 0 or k == self.nsteps
            on_frame = fr is not None and k % fr.interval == 0
            if not (on_sample or on_frame):
                continue
            sim.time, sim.step_count = t, k
            if on_sample:
                smp(sim, load=load)
                load = (smp.mz[-1], smp.fz[-1])
            if on_frame:
                fr(sim)
        sim.time, sim.step_count = t, self.nsteps

    # -- checkpoint
    def checkpoint_path(self):
        from pathlib import Path
        return Path(self.output_dir) / checkpoint.CHECKPOINT_NAME

    def write_checkpoint(self):
        m = self.motion
        run_wall = self.run_wall
        if self.session_t0 is not None:
            run_wall += time.perf_counter() - self.session_t0
        fr = self.frames
        meta = {"scene": "transport", "fidelity": self.fid.name,
                "params": to_dict(self.params), "sec": to_dict(self.sec),
                "auger": to_dict(self.auger), "gravity": self.gravity,
                "motion": {"amplitude_m": m.amplitude_m, "frequency_hz": m.frequency_hz,
                           "speed_rpm": m.speed_rpm, "history": m.t_s is not None},
                "dt": self.dt, "lim": self.lim, "warnings": list(self.warnings),
                "bed": self.bed, "n_chips": self.n_chips, "nsteps": self.nsteps,
                "interval": self.interval, "step": int(self.sim.step_count),
                "frames": fr.frames if fr is not None else [],
                "frame_interval": fr.interval if fr is not None else 0,
                "frames_dir": str(fr.folder) if fr is not None else "",
                "run_wall_s": run_wall, "setup_wall_s": self.setup_wall,
                "resumed_at": self.resumed_at, "stage": self.stage_meta,
                "rest": self.rest.state() if self.rest is not None else None}
        arrays = {"tracked": self.tracked, "x0": self.x0, "mass": self.mass}
        if m.t_s is not None:
            arrays.update(motion_t_s=np.asarray(m.t_s, float), motion_z_m=np.asarray(m.z_m, float))
        a, s = self.sampler.state()
        arrays.update(a)
        meta["sampler"] = s
        meta["speed"] = self.speed.rec
        arrays.update(self.aug.checkpoint_arrays(), chip_of=self.chip_of,
                      **self.fid.checkpoint_arrays(self.sim))
        if self.rule is not None:
            arrays.update(self.rule.checkpoint_arrays())
        meta["arrays"] = arrays
        return checkpoint.save(self.checkpoint_path(), self.sim.state(), meta)

    @classmethod
    def from_checkpoint(cls, st, meta, *, threads=None, output_dir=None) -> "Run":
        """The run stored in a checkpoint (chips.checkpoint.load), ready to `advance`."""
        pd = dict(meta["params"])
        if output_dir is not None:
            pd["output_dir"] = str(output_dir)
        params = from_dict(Params, pd)
        sec = from_dict(Transport, meta["sec"])
        auger = from_dict(Auger, meta["auger"])
        arr = meta["arrays"]
        mo = meta["motion"]
        motion = ToolMotion(float(mo["amplitude_m"]), float(mo["frequency_hz"]),
                            float(mo["speed_rpm"]),
                            t_s=arr["motion_t_s"] if mo["history"] else None,
                            z_m=arr["motion_z_m"] if mo["history"] else None)
        world = build_world(params, sec, auger, motion)
        wmotion = WorldMotion(motion, world.geom.lifting_sense, sec.t_end)
        fid = FIDELITY[meta["fidelity"]](params, sec, world)
        warnings = list(meta["warnings"])
        sim, aug = fid.restore(st, arr, wmotion, threads, warnings)
        out_dir = str(output_dir) if output_dir is not None else (params.output_dir or None)
        run = cls(params=params, sec=sec, auger=auger, gravity=float(meta["gravity"]),
                  motion=motion, world=world, wmotion=wmotion, fid=fid, sim=sim, aug=aug,
                  dt=float(meta["dt"]), lim=meta["lim"], warnings=warnings, bed=meta["bed"],
                  x0=arr["x0"], mass=arr["mass"].astype(np.float64),
                  n_chips=int(meta["n_chips"]),
                  chip_of=arr["chip_of"] if "chip_of" in arr else sim.owner_id.copy(),
                  nsteps=int(meta["nsteps"]), interval=int(meta["interval"]),
                  tracked=arr["tracked"].astype(np.int64), output_dir=out_dir,
                  stage_meta=meta.get("stage", {}), run_wall=float(meta["run_wall_s"]),
                  setup_wall=float(meta["setup_wall_s"]),
                  resumed_at=list(meta.get("resumed_at", [])) + [int(meta["step"])],
                  speed_rec=meta["speed"], rest_state=meta.get("rest"))
        run.sampler.restore(arr, meta["sampler"])
        if run.rule is not None:
            run.rule.restore(arr)
        run.frames = restore_frames(run, meta, fid.live_spheres)
        return run

    # -- result
    def finish(self) -> dict:
        sim, sampler, ledger, fid = self.sim, self.sampler, self.ledger, self.fid
        params, sec, world, bed = self.params, self.sec, self.world, self.bed
        nsteps, n = self.nsteps, sim.n
        if nsteps % self.interval and not self.held:
            sampler(sim)
        parked = fid.parked(sim)
        bal = ledger.mass_balance(~parked)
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
        lim, dt, bonds, run_wall = self.lim, self.dt, fid.bonds, self.run_wall
        r_id = sim.by_id("r")
        method = fid.method if world.mesh is None else fid.method.replace("analytic", "mesh")
        summary = {
            "scene": "transport", "method": f"DEM hertz/history/{params.contact.rolling}, "
            f"{method}", "fidelity": sec.fidelity, "auger_surface": sec.auger_surface,
            "K_re_final": float(kre[-1]), "K_re_t": {"t_s": td.tolist(), "value": kd.tolist()},
            "z_d_m": self.z_d, "h_bed_m": sec.h_bed, "bed_top_m": bed["top"],
            "t_end_s": float(sim.time), "n_chips": int(self.n_chips),
            "n_spheres": int(n), "n_bonds": int(bonds.bi_id.size) if bonds is not None else 0,
            "n_inserted": bed["n_inserted"], "charge_mass_kg": float(self.mass.sum()),
            "discharged": int(ledger.left.sum() - sampler.leaks - sampler.crushed),
            "leaked": int(sampler.leaks), "crushed": int(sampler.crushed),
            "crushed_mass_kg": self.crushed_mass(), "mass_balance": bal,
            **self.crush_summary(float(kre[-1])),
            "dt_s": dt, "rayleigh_dt_s": lim["rayleigh_dt_s"], "hertz_dt_s": lim["hertz_dt_s"],
            "limit_dt_s": lim["limit_dt_s"], "steps": int(nsteps),
            "steps_integrated": self.steps_integrated,
            "rest_exit_t_s": self.rest.exit_t if self.held else None,
            "packing_steps": bed["settle_steps"], "packing_time_s": bed["settle_time_s"],
            "particle_steps_per_s": float(n * self.steps_integrated / run_wall)
            if run_wall > 0 else 0.0,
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
        if world.mesh is not None:
            summary.update(mesh_summary(world.mesh, 0.5 * sec.d_min))
        summary = fid.summary(self, summary)
        return {"summary": summary, "warnings": warnings, "broken": np.array(sampler.broken),
                "x": sim.by_id("x"), "v": sim.by_id("v"), "w": sim.by_id("w"), "r": r_id,
                "x0": self.x0, "mass": self.mass, "parked": fid.sphere_parked(sim),
                "parked_chips": parked.copy(), "com": np.array(fid.positions(sim)),
                "t": t, "K_re": kre, "torque": load,
                "axial_force": -fz, "n_in": np.array(sampler.n_in),
                "mean_z": np.array(sampler.zmean, float), "tracked": self.tracked,
                "traj": np.array(sampler.traj).reshape(len(sampler.t), self.tracked.size, 3),
                "t_left": ledger.t_left.copy(), "z_left": ledger.z_left.copy(),
                "frames": self.frames.frames if self.frames else [], "geom": world.geom,
                "r_hole": world.r_hole, "chip_of": self.chip_of}

    def crushed_mass(self) -> float:
        return float(self.sampler.crushed_kg)

    def crush_summary(self, k_re: float) -> dict:
        """The crushing keys of the summary: the rule, crushed chips and mass (the fines left
        in the hole) by cause, the rule's largest ratios (1 = crushing; how close the intact
        chips came), K_re of the initial charge (= K_re_final: fines count as not removed) and
        of the intact chips (removed intact mass / intact mass = K_re M / (M - M_fines));
        crush_events: [t_s, cause, z_m, rho_m] of each crushed chip (centre before parking)."""
        total = float(self.mass.sum())
        fines = self.crushed_mass()
        causes = list(CR.CAUSES) + (["overlap"] if self.sec.crush_overlap > 0 else [])
        by = {c: {"chips": int(self.sampler.crushed_by.get(c, [0, 0.0])[0]),
                  "mass_kg": float(self.sampler.crushed_by.get(c, [0, 0.0])[1])} for c in causes}
        out = {"crushing_rule": self.params.crushing.rule, "crushed_by_cause": by,
               "crush_events": [[e[0], e[2], e[3], e[4]] for e in self.sampler.crush_log],
               "fines_kg": fines, "fines_fraction": fines / total if total > 0 else 0.0,
               "K_re_charge_final": k_re,
               "K_re_intact_final": k_re * total / (total - fines) if total > fines else 0.0}
        if self.rule is not None:
            out["crush_peak_ratio"] = dict(self.rule.peak)
        return out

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
                       "pinched, released or rattling (rigid tool motion; chips.crushing.rule = "
                       f"\"{self.params.crushing.rule}\"; docs/chips_checkpoint.md, Watchdog "
                       "case)")
        crush = self.sec.crush_overlap
        if self.sampler.crushed:
            by = ", ".join(f"{c} {v[0]} ({v[1] / self.mass.sum():.3g})"
                           for c, v in sorted(self.sampler.crushed_by.items()))
            out.append(f"{self.sampler.crushed} chips ({self.crushed_mass() / self.mass.sum():.3g}"
                       f" of the charge mass) crushed - by cause, chips (mass fraction): {by}; "
                       "counted as fines left in the hole (chips.crushing rule "
                       f"\"{self.params.crushing.rule}\", transport.crush_overlap = {crush:g}; "
                       "docs/chips_crushing.md)")
        if rec["ov"] > max(OVERLAP_WARN, 1.5 * crush):
            out.append(f"chip sphere {rec['ov_id']} overlapped the {rec['ov_with']} by "
                       f"{rec['ov']:.2f} of its radius at t = {rec['ov_t']:.4g} s "
                       f"({rec['ov_rho'] * 1e3:.3g} mm from the axis, z = "
                       f"{rec['ov_z'] * 1e3:.3g} mm; tool end at z >= "
                       f"{self.tool_end_min() * 1e3:.3g} mm) (> "
                       f"{OVERLAP_WARN}): chips pinched by the tool (chips.crushing.rule = "
                       f"\"{self.params.crushing.rule}\") - "
                       "the Hertz contact is outside its range there (docs/chips_checkpoint.md, "
                       "Watchdog case)")
        return out


def blow_up_context(exc, sim, world, aug, live):
    """The watchdog's BlowUpError with where the fastest chip is (radius from the axis, height,
    distance to the borehole wall and to the tool) - what a user needs to see what happened."""
    s, k = fastest(sim.v, live)
    if k < 0:
        return exc
    x = sim.x[k]
    rho = math.hypot(x[0], x[1])
    xt = KA.world_to_tool(x[0], x[1], x[2], aug.phi, aug.ztool)
    d_tool = KA.auger_distance(xt[0], xt[1], xt[2], aug.g)[0] - sim.r[k]
    msg = (f"{exc.reason}; fastest chip sphere {int(sim.ids[k])} (radius {sim.r[k]:.3g} m) at "
           f"{s:.3g} m/s, {rho:.3g} m from the axis, z = {x[2]:.3g} m, gap to the borehole "
           f"wall {world.r_hole - rho - sim.r[k]:.3g} m, to the tool {d_tool:.3g} m (negative: "
           f"overlap); the time step is sized for impacts up to chips.impact_velocity - see "
           "docs/chips_checkpoint.md, Watchdog case")
    return BlowUpError(exc.step, msg)


def run(params, sec: Transport, auger: Auger, gravity: float, motion, *, progress=None,
        output_dir=None, bed=None, stage_meta=None) -> dict:
    """Pack (unless `bed`, a sphere charge packed by `prepare` for the same auger pose, is
    given), then run the transport scene for t_end with the configured fidelity. Returns a dict
    of arrays and the summary (the stage wraps it in its Result). With `output_dir` and
    chips.checkpoint_interval > 0 the run checkpoints itself (`resume`)."""
    wall0 = time.perf_counter()
    if not (math.isfinite(gravity) and gravity >= 0):
        raise ValueError(f"gravity = {gravity} m/s^2: allowed: >= 0 and finite")
    world = build_world(params, sec, auger, motion)
    wmotion = WorldMotion(motion, world.geom.lifting_sense, sec.t_end)
    z0 = float(wmotion.z(0.0))
    fid = FIDELITY[sec.fidelity](params, sec, world)

    def prog_pack(frac, msg):
        if progress is not None:
            progress(0.1 * frac, msg)

    if bed is None:
        ch = fid.pack(z0, gravity, prog_pack if progress else None)
    elif sec.fidelity != "spheres":
        raise ValueError(f"bed: a sphere charge cannot start a {sec.fidelity} run; allowed: "
                         "fidelity = \"spheres\"")
    elif not math.isclose(bed.z_bottom, world.geom.z_bottom, rel_tol=0, abs_tol=1e-12):
        raise ValueError(f"bed: packed around a flute bottom at {bed.z_bottom} m; this run's "
                         f"is at {world.geom.z_bottom} m (other amplitude/clearance); allowed: "
                         "a bed packed for the same tool pose")
    else:
        ch = fid.charge_of(bed)
    dt, lim, warnings = fid.time_step(ch)
    if wmotion.periodic:
        warnings = list(warnings) + [
            f"tool history covers {wmotion.period[1]:.4g} s from t = {wmotion.period[0]:.4g} s; "
            f"the drift between its ends removed and repeated periodically over t_end = "
            f"{sec.t_end:.4g} s (step at each wrap {wmotion.jump_m:.3g} m)"]
    mass, m_chip_max = fid.masses(ch)
    scale = watchdog_energy_scale(params, world, wmotion, motion, gravity, float(mass.sum()),
                                  m_chip_max)
    sim, aug = fid.start(ch, wmotion, gravity, dt, scale)
    x0 = fid.initial_positions(ch, sim)
    n = mass.size
    ntr = min(sec.n_tracked, n)
    tracked = np.unique(np.linspace(0, n - 1, ntr).round().astype(np.int64)) if ntr else \
        np.zeros(0, np.int64)
    R = Run(params=params, sec=sec, auger=auger, gravity=gravity, motion=motion, world=world,
            wmotion=wmotion, fid=fid, sim=sim, aug=aug, dt=dt, lim=lim, warnings=warnings,
            bed=ch.bed, x0=x0, mass=mass, n_chips=ch.n_chips, chip_of=ch.chip_of,
            nsteps=int(math.ceil(sec.t_end / dt)),
            interval=max(1, int(round(sec.sample_dt / dt))), tracked=tracked,
            output_dir=output_dir, stage_meta=stage_meta)
    R.sampler(sim)                       # t = 0 sample
    R.start_frames()
    R.setup_wall = time.perf_counter() - wall0
    R.advance(progress)
    return R.finish()


def resume(checkpoint_path, *, progress=None, threads=None, output_dir=None) -> tuple:
    """Continue a transport run from its checkpoint to t_end: (output dict as `run` returns
    it, the resumed Run: its params, motion and stage_meta). Same thread count ->
    bit-identical to the uninterrupted run."""
    st, meta = checkpoint.load(checkpoint_path)
    return resume_loaded(st, meta, progress=progress, threads=threads, output_dir=output_dir)


def resume_loaded(st, meta, *, progress=None, threads=None, output_dir=None) -> tuple:
    if meta.get("scene") != "transport":
        raise ValueError(f"checkpoint scene = {meta.get('scene')!r}: allowed: 'transport'")
    R = Run.from_checkpoint(st, meta, threads=threads, output_dir=output_dir)
    R.advance(progress)
    return R.finish(), R


def prepare(params, sec: Transport, auger: Auger, motion, gravity: float,
            progress=None):
    """The packed sphere charge (a `chips.packing.Bed`) `run` would start from (for reuse
    across runs of one pose and gravity)."""
    world = build_world(params, sec, auger, motion)
    z0 = WorldMotion(motion, 1, sec.t_end).z(0.0)
    return Spheres(params, sec, world).pack_bed(float(z0), gravity, progress)
