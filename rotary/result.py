"""Result of the ``rotary`` stage: frozen dataclass of arrays/floats/strings + I/O and figures."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rpud import npz

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


@dataclass(frozen=True)
class BaseDrive:
    """Coupled input from the transducer: rear-face motion at the drive (SI)."""

    frequency_hz: float
    amplitude_m: float
    phase_rad: float
    electrical_power_w: float = math.nan


@dataclass(frozen=True)
class Result:
    """Output of ``rotary.solve`` (SI; speeds in rad/s unless the name says rpm)."""

    method: str
    fidelity: str
    frequency_hz: float
    base_amplitude_m: float
    base_phase_rad: float
    tip_An_m: float
    tip_At_m: float
    tip_phase_rad: float            # phase(tangential) - phase(normal)
    rotation_sense: int             # +1: rotor turns toward +t; -1: toward -t
    preload_n: float
    mu: float
    contact_radius_m: float
    contact_stiffness_n_per_m: float
    bearing_damping_nms: float
    inertia_kgm2: float
    contact_half_angle_rad: float
    omega_curve_rad_s: np.ndarray   # torque-speed curve (averaged closed form)
    torque_curve_nm: np.ndarray     # shaft torque T(Omega) - c_b Omega
    contact_power_curve_w: np.ndarray
    no_load_speed_rad_s: float
    stall_torque_nm: float
    plateau_end_rad_s: float        # Omega R = A_t w cos(theta_a) (delta = 0 model)
    load_torque_nm: float
    speed_rad_s: float              # operating speed at the load torque (method's answer)
    averaged_speed_rad_s: float     # closed-form operating speed (both methods)
    stalled: bool
    power_out_w: float
    contact_power_w: float
    electrical_power_w: float
    efficiency: float               # power_out / electrical power (nan if unknown)
    friction_efficiency: float      # power_out / contact power
    startup_time_s: float
    t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))          # time method
    omega_t_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    dt_s: float = math.nan
    flips_per_cycle: float = math.nan
    modes_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))     # beam / fe3d
    leg_length_m: float = math.nan
    fe_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    fe_cells: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), dtype=np.int64))
    fe_cell_type: str = ""
    fe_point_data: dict = field(default_factory=dict)
    warnings: tuple = ()

    # ------------------------------------------------------------------ figures of merit
    @property
    def speed_rpm(self) -> float:
        return self.speed_rad_s * RPM_PER_RAD_S

    def summary(self) -> dict:
        """JSON-ready key figures (SI, unit in the key)."""
        f = lambda x: None if (isinstance(x, float) and not math.isfinite(x)) else float(x)  # noqa
        return {
            "method": self.method, "fidelity": self.fidelity,
            "frequency_hz": f(self.frequency_hz), "base_amplitude_m": f(self.base_amplitude_m),
            "tip_An_m": f(self.tip_An_m), "tip_At_m": f(self.tip_At_m),
            "tip_phase_deg": f(math.degrees(self.tip_phase_rad)),
            "rotation_sense": int(self.rotation_sense),
            "preload_n": f(self.preload_n),
            "contact_half_angle_deg": f(math.degrees(self.contact_half_angle_rad)),
            "no_load_speed_rpm": f(self.no_load_speed_rad_s * RPM_PER_RAD_S),
            "stall_torque_nm": f(self.stall_torque_nm),
            "load_torque_nm": f(self.load_torque_nm),
            "speed_rpm": f(self.speed_rpm),
            "averaged_speed_rpm": f(self.averaged_speed_rad_s * RPM_PER_RAD_S),
            "stalled": bool(self.stalled),
            "power_out_w": f(self.power_out_w), "contact_power_w": f(self.contact_power_w),
            "electrical_power_w": f(self.electrical_power_w),
            "efficiency": f(self.efficiency), "friction_efficiency": f(self.friction_efficiency),
            "startup_time_s": f(self.startup_time_s),
            "dt_s": f(self.dt_s),
            "leg_length_m": f(self.leg_length_m),
            "modes_hz": [float(x) for x in self.modes_hz],
            "warnings": list(self.warnings),
        }

    # ------------------------------------------------------------------ npz I/O
    def to_npz(self, path) -> Path:
        """Write atomically in the one npz convention of every stage result (``rpud.npz``:
        ``fe_point_data`` as ``fe_point_data/<key>`` entries)."""
        return npz.save(self, path)

    @classmethod
    def from_npz(cls, path) -> "Result":
        return npz.load(cls, path)

    # ------------------------------------------------------------------ export
    def torque_speed_figure(self):
        """Matplotlib figure of the torque-speed curve with the operating point."""
        from matplotlib.figure import Figure
        fig = Figure(figsize=(6.0, 4.0))
        ax = fig.add_subplot(1, 1, 1)
        ax.plot(self.omega_curve_rad_s * RPM_PER_RAD_S, self.torque_curve_nm * 1e3,
                label="averaged T(Omega) - c_b Omega")
        ax.axhline(self.load_torque_nm * 1e3, color="0.5", ls="--", lw=0.8, label="load torque")
        ax.plot([self.speed_rpm], [self.load_torque_nm * 1e3], "o", color="C3",
                label=f"operating point ({self.method}): {self.speed_rpm:.1f} r/min"
                      + (" STALLED" if self.stalled else ""))
        ax.set_xlabel("rotor speed (r/min)")
        ax.set_ylabel("torque (mN m)")
        ax.set_title(f"rotary torque-speed ({self.fidelity} tip ellipse)")
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        return fig

    def tip_ellipse_figure(self):
        from matplotlib.figure import Figure
        th = np.linspace(0, 2 * np.pi, 361)
        fig = Figure(figsize=(4.5, 4.0))
        ax = fig.add_subplot(1, 1, 1)
        ax.plot(self.tip_At_m * np.cos(th + self.tip_phase_rad) * 1e6,
                self.tip_An_m * np.cos(th) * 1e6)
        ax.set_xlabel("tangential u_t (um)")
        ax.set_ylabel("normal u_n (um)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title("tip ellipse")
        ax.grid(True, lw=0.3)
        fig.tight_layout()
        return fig

    def export(self, folder) -> list[Path]:
        """Torque-speed CSV + PNG, tip ellipse CSV + PNG, start-up CSV + PNG (time), VTU (fe3d)."""
        import matplotlib
        matplotlib.use("Agg", force=False)
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        out = []
        p = folder / "rotary_torque_speed.csv"
        np.savetxt(p, np.column_stack([self.omega_curve_rad_s,
                                       self.omega_curve_rad_s * RPM_PER_RAD_S,
                                       self.torque_curve_nm, self.contact_power_curve_w]),
                   delimiter=",", header="omega_rad_s,speed_rpm,torque_nm,contact_power_w",
                   comments="")
        out.append(p)
        p = folder / "rotary_torque_speed.png"
        self.torque_speed_figure().savefig(p, dpi=120)
        out.append(p)
        th = np.linspace(0, 2 * np.pi, 73)
        p = folder / "rotary_tip_ellipse.csv"
        np.savetxt(p, np.column_stack([th, self.tip_At_m * np.cos(th + self.tip_phase_rad),
                                       self.tip_An_m * np.cos(th)]),
                   delimiter=",", header="theta_rad,u_t_m,u_n_m", comments="")
        out.append(p)
        p = folder / "rotary_tip_ellipse.png"
        self.tip_ellipse_figure().savefig(p, dpi=120)
        out.append(p)
        if self.t_s.size:
            p = folder / "rotary_startup.csv"
            np.savetxt(p, np.column_stack([self.t_s, self.omega_t_rad_s,
                                           self.omega_t_rad_s * RPM_PER_RAD_S]),
                       delimiter=",", header="t_s,omega_rad_s,speed_rpm", comments="")
            out.append(p)
            from matplotlib.figure import Figure
            fig = Figure(figsize=(6.0, 3.5))
            ax = fig.add_subplot(1, 1, 1)
            ax.plot(self.t_s * 1e3, self.omega_t_rad_s * RPM_PER_RAD_S)
            ax.set_xlabel("time (ms)")
            ax.set_ylabel("cycle-mean speed (r/min)")
            ax.set_title("rotor start-up (time method)")
            ax.grid(True, lw=0.3)
            fig.tight_layout()
            p = folder / "rotary_startup.png"
            fig.savefig(p, dpi=120)
            out.append(p)
        if self.fe_points.shape[0]:
            import meshio
            p = folder / "rotary_v_modes.vtu"
            meshio.write(str(p), meshio.Mesh(self.fe_points, [(self.fe_cell_type, self.fe_cells)],
                                             point_data=dict(self.fe_point_data)))
            out.append(p)
        return out
