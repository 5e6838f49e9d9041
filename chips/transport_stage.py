"""Stage glue of the `transport` and `repose` scenes: config -> scene run -> Result fields,
and the Result's export for them (chips/stage.py calls these)."""
from __future__ import annotations

import json
import math

import numpy as np

from .motion import ToolMotion
from .scenes import repose as RS
from .scenes import transport as T

#: the auger geometry stored in a transport Result (`geometry_json`, in this order)
GEOMETRY_KEYS = ("shaft_diameter", "outer_diameter", "flight_thickness", "lift_angle_deg",
                 "flute_length", "z_bottom", "handedness", "tip_length")


def tool_motion(params, motion):
    """The tool kinematics of a run: the coupled `motion` when the config says so and the
    pipeline gave one, else the prescribed chips.tool values."""
    tool = params.tool
    if motion is None or tool.source == "prescribed":
        return ToolMotion(tool.amplitude, tool.frequency, tool.speed_rpm), "prescribed"
    for key, val in (("amplitude_m", motion.amplitude_m), ("frequency_hz", motion.frequency_hz),
                     ("speed_rpm", motion.speed_rpm)):
        if not math.isfinite(val):
            raise ValueError(f"coupled tool motion: {key} = {val} (from the upstream stage); "
                             "allowed: finite - set chips.tool.source = \"prescribed\" to run "
                             "without it")
    if getattr(tool, "motion_shape", "sinusoid") == "sinusoid" and motion.t_s is not None:
        motion = ToolMotion(motion.amplitude_m, motion.frequency_hz, motion.speed_rpm)
    return motion, tool.source


def solve_transport(params, motion, progress=None) -> dict:
    """Run the transport scene; returns the keyword arguments of chips.Result."""
    m, source = tool_motion(params, motion)
    out = T.run(params, params.transport, params.auger, params.gravity, m, progress=progress,
                output_dir=params.output_dir or None, stage_meta={"tool_source": source})
    return _result_fields(params, m, source, out)


def resume_transport(st, meta, progress=None, threads=None, output_dir=None) -> dict:
    """Continue a transport run from its loaded checkpoint; returns chips.Result's keywords."""
    out, run = T.resume_loaded(st, meta, progress=progress, threads=threads,
                               output_dir=output_dir)
    return _result_fields(run.params, run.motion, run.stage_meta.get("tool_source", "prescribed"),
                          out)


def _result_fields(params, m, source, out) -> dict:
    s = out["summary"]
    s["tool_source"] = source
    s["tool_amplitude_m"] = float(m.amplitude_m)
    s["tool_frequency_hz"] = float(m.frequency_hz)
    s["speed_rpm"] = float(m.speed_rpm)
    s["tool_motion_shape"] = "history" if m.t_s is not None else "sinusoid"
    s["gravity_m_s2"] = float(params.gravity)
    s["simulated_time_s"] = s["t_end_s"]
    s["n_particles"] = s["n_spheres"]
    g = out["geom"]
    geom = {k: getattr(g, k) for k in GEOMETRY_KEYS}
    geom["r_hole"] = out["r_hole"]
    geom["z_d"] = s["z_d_m"]
    t = out["t"]
    return dict(scene="transport", x_m=out["x"], v_m_s=out["v"], w_rad_s=out["w"],
                radius_m=out["r"], series_t_s=t, series_ke_j=np.full(t.size, np.nan),
                series_zmax_m=np.full(t.size, np.nan), summary_json=json.dumps(s),
                warnings=tuple(out["warnings"]), k_re=out["K_re"],
                load_torque_nm=out["torque"], axial_force_n=out["axial_force"],
                traj_m=out["traj"], tracked=out["tracked"], parked=out["parked"],
                chips_in_domain=out["n_in"],
                broken_bonds=np.asarray(out.get("broken", np.zeros(t.size)), dtype=np.int64),
                chip_of_sphere=np.asarray(out.get("chip_of", np.arange(out["r"].size)),
                                          dtype=np.int64),
                geometry_json=json.dumps(geom))


def solve_repose(params, progress=None) -> dict:
    """Pour the heap. With an output folder and `checkpoint_interval` > 0 the pour checkpoints
    itself into `<output_dir>/chips_repose_checkpoint.npz`; an interrupted run continues when the
    same command is run again into the same folder (the checkpoint is keyed by every pour setting,
    `chips.scenes.repose.pour`)."""
    ck = None
    if params.output_dir and params.checkpoint_interval > 0:
        from pathlib import Path
        ck = Path(params.output_dir) / "chips_repose_checkpoint.npz"
    out = RS.pour(params, params.repose, progress=progress, checkpoint=ck,
                  checkpoint_interval=int(params.checkpoint_interval) if ck else 0)
    n = out["r"].size
    return dict(scene="repose", x_m=out["x"], v_m_s=np.zeros((n, 3)), w_rad_s=np.zeros((n, 3)),
                radius_m=out["r"], series_t_s=np.zeros(0), series_ke_j=np.zeros(0),
                series_zmax_m=np.zeros(0), summary_json=json.dumps(out["summary"]),
                warnings=tuple(out["warnings"]))


def export_transport(res, folder) -> list:
    from .auger import AugerGeometry
    geom = json.loads(res.geometry_json)
    ag = AugerGeometry(**{k: geom[k] for k in GEOMETRY_KEYS})
    return T.export(folder, t=res.series_t_s, k_re=res.k_re, torque=res.load_torque_nm,
                    axial_force=res.axial_force_n, traj=res.traj_m, tracked=res.tracked,
                    x=res.x_m, v=res.v_m_s, r=res.radius_m, parked=res.parked, geom=ag,
                    r_hole=geom["r_hole"], z_d=geom["z_d"], n_in=res.chips_in_domain,
                    broken=res.broken_bonds,
                    chip_of=res.chip_of_sphere if res.chip_of_sphere.size else None)
