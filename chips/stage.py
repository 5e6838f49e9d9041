"""The chips stage API: `solve`, `resume`, `Result` (docs/architecture.md): each scene runs in
its own module (chips/scenes/), this module dispatches and wraps the result."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rpud import npz as rpud_npz

from . import checkpoint
from .motion import ToolMotion
from .output import write_frame_vtu, write_series_csv
from .params import Params
from .scenes import box_settle as scene_box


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
    if params.scene != "box_settle":  # pragma: no cover - guarded by Params choices
        raise ValueError(f"scene = {params.scene!r}: not implemented")
    sim, phases, limits, warnings, rng_state = scene_box.simulation(params)
    return Result(**scene_box.Runner(params, sim, phases, limits, warnings, rng_state)
                  .run(progress))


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
    runner = scene_box.resume(st, meta, threads=threads, output_dir=output_dir)
    return Result(**runner.run(progress))
