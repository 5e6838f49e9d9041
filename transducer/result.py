"""The transducer stage result: key figures, curves, circuit output; npz round trip; export."""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

_EMPTY = lambda: np.zeros(0)  # noqa: E731


@dataclass(frozen=True)
class Result:
    """Stage 1 result (SI; displacements +z toward the rock; phases relative to the terminal
    voltage V(t) = V cos(w t), i.e. u(t) = |u| cos(w t + phase))."""

    fidelity: str
    f_r_hz: float
    f_a_hz: float
    k_eff2: float
    drive_frequency_hz: float
    voltage_amplitude_v: float
    freq_hz: np.ndarray
    admittance_s: np.ndarray
    admittance_at_drive_s: complex
    tip_amplitude_m: float
    tip_phase_rad: float
    rear_amplitude_m: float
    rear_phase_rad: float
    tip_m_per_v: float
    rear_m_per_v: float
    current_a: float
    power_w: float
    modal_mass_kg: float
    modal_stiffness_n_per_m: float
    nodal_plane_z_m: float
    capacitance_f: float
    bvd_C0_f: float
    bvd_R1_ohm: float
    bvd_L1_h: float
    bvd_C1_f: float
    bvd_Q: float
    circuit_backend: str
    circuit_netlist: str = ""
    circuit_matching_inductance_h: float = 0.0
    circuit_terminal_voltage_at_drive_v: float = float("nan")
    circuit_source_current_at_drive_a: float = float("nan")
    circuit_power_at_drive_w: float = float("nan")
    circuit_tran_final_current_a: float = float("nan")
    circuit_freq_hz: np.ndarray = field(default_factory=_EMPTY)
    circuit_impedance_ohm: np.ndarray = field(default_factory=_EMPTY)
    circuit_source_current_a: np.ndarray = field(default_factory=_EMPTY)
    circuit_terminal_voltage_v: np.ndarray = field(default_factory=_EMPTY)
    circuit_t_s: np.ndarray = field(default_factory=_EMPTY)
    circuit_v_term_v: np.ndarray = field(default_factory=_EMPTY)
    circuit_i_a: np.ndarray = field(default_factory=_EMPTY)
    modes_hz: np.ndarray = field(default_factory=_EMPTY)
    mode_kinds: tuple[str, ...] = ()
    nodal_planes_z_m: np.ndarray = field(default_factory=_EMPTY)
    peak_strain: float = float("nan")
    mode_shape_z_m: np.ndarray = field(default_factory=_EMPTY)
    mode_shape: np.ndarray = field(default_factory=_EMPTY)
    warnings: tuple[str, ...] = ()
    fe_points: np.ndarray = field(default_factory=_EMPTY)
    fe_cells: np.ndarray = field(default_factory=_EMPTY)
    fe_cell_type: str = ""
    fe_point_data: dict = field(default_factory=dict)

    # ------------------------------------------------------------------------------------
    def summary(self) -> dict:
        """JSON-ready key figures (unit in the key name; None where not computed)."""
        return {
            "fidelity": self.fidelity,
            "f_r_hz": _num(self.f_r_hz),
            "f_a_hz": _num(self.f_a_hz),
            "k_eff2": _num(self.k_eff2),
            "drive_frequency_hz": _num(self.drive_frequency_hz),
            "voltage_amplitude_v": _num(self.voltage_amplitude_v),
            "tip_amplitude_m": _num(self.tip_amplitude_m),
            "tip_phase_rad": _num(self.tip_phase_rad),
            "rear_amplitude_m": _num(self.rear_amplitude_m),
            "rear_phase_rad": _num(self.rear_phase_rad),
            "tip_m_per_v": _num(self.tip_m_per_v),
            "rear_m_per_v": _num(self.rear_m_per_v),
            "current_a": _num(self.current_a),
            "power_w": _num(self.power_w),
            "modal_mass_kg": _num(self.modal_mass_kg),
            "modal_stiffness_n_per_m": _num(self.modal_stiffness_n_per_m),
            "nodal_plane_z_m": _num(self.nodal_plane_z_m),
            "capacitance_f": _num(self.capacitance_f),
            "peak_strain": _num(self.peak_strain),
            "bvd": {"C0_f": _num(self.bvd_C0_f), "R1_ohm": _num(self.bvd_R1_ohm),
                    "L1_h": _num(self.bvd_L1_h), "C1_f": _num(self.bvd_C1_f),
                    "Q": _num(self.bvd_Q)},
            "circuit_backend": self.circuit_backend,
            "circuit": {"matching_inductance_h": _num(self.circuit_matching_inductance_h),
                        "terminal_voltage_v": _num(self.circuit_terminal_voltage_at_drive_v),
                        "source_current_a": _num(self.circuit_source_current_at_drive_a),
                        "power_w": _num(self.circuit_power_at_drive_w),
                        "transient_final_current_a": _num(self.circuit_tran_final_current_a)},
            "warnings": list(self.warnings),
        }

    # ------------------------------------------------------------------------------------
    def to_npz(self, path) -> None:
        """Write all fields to ``path`` atomically (temp file + os.replace)."""
        path = Path(path)
        data = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "fe_point_data":
                for k, a in v.items():
                    data[f"fe_point_data/{k}"] = np.asarray(a)
            elif isinstance(v, tuple):
                data[f.name] = np.array(list(v), dtype=str)
            else:
                data[f.name] = np.asarray(v)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp.npz")
        os.close(fd)
        try:
            np.savez(tmp, **data)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)

    @classmethod
    def from_npz(cls, path) -> "Result":
        with np.load(path, allow_pickle=False) as z:
            kw, pdata = {}, {}
            for name in z.files:
                if name.startswith("fe_point_data/"):
                    pdata[name.split("/", 1)[1]] = z[name]
            for f in fields(cls):
                if f.name == "fe_point_data":
                    kw[f.name] = pdata
                    continue
                if f.name not in z.files:
                    continue
                a = z[f.name]
                t = str(f.type)
                if t == "float":
                    kw[f.name] = float(a)
                elif t == "complex":
                    kw[f.name] = complex(a)
                elif t == "str":
                    kw[f.name] = str(a)
                elif t.startswith("tuple"):
                    kw[f.name] = tuple(str(s) for s in a)
                else:
                    kw[f.name] = a
        return cls(**kw)

    # ------------------------------------------------------------------------------------
    def plot_admittance(self):
        """Figure of |Y| and phase(Y) with f_r and f_a marked (matplotlib, Agg-safe)."""
        from matplotlib.figure import Figure
        fig = Figure(figsize=(7, 5))
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        f = self.freq_hz / 1e3
        ax1.semilogy(f, np.abs(self.admittance_s))
        ax1.set_ylabel("|Y| (S)")
        ax2.plot(f, np.degrees(np.angle(self.admittance_s)))
        ax2.set_ylabel("phase (deg)")
        ax2.set_xlabel("frequency (kHz)")
        for ax in (ax1, ax2):
            for fx, lab, c in ((self.f_r_hz, "f_r", "C1"), (self.f_a_hz, "f_a", "C2")):
                if np.isfinite(fx):
                    ax.axvline(fx / 1e3, color=c, ls="--", lw=0.8, label=f"{lab} {fx:.1f} Hz")
        ax1.legend(loc="best", fontsize=8)
        ax1.set_title(f"transducer admittance ({self.fidelity})")
        fig.tight_layout()
        return fig

    def export(self, folder) -> list[Path]:
        """admittance.csv + admittance.png; circuit_ac.csv/circuit_tran.csv (decimated) when present;
        for fe2d the FE fields as VTU (points (r, z, 0): x = r, y = z)."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        out: list[Path] = []
        Y = self.admittance_s
        p = folder / "transducer_admittance.csv"
        _atomic_savetxt(p, np.column_stack([self.freq_hz, Y.real, Y.imag, np.abs(Y),
                                            np.angle(Y)]),
                        "freq_hz,G_s,B_s,abs_Y_s,phase_rad")
        out.append(p)
        p = folder / "transducer_admittance.png"
        fig = self.plot_admittance()
        tmp = p.with_suffix(".tmp.png")
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, p)
        out.append(p)
        if self.circuit_freq_hz.size:
            p = folder / "transducer_circuit_ac.csv"
            Z = self.circuit_impedance_ohm
            I = self.circuit_source_current_a
            _atomic_savetxt(p, np.column_stack([self.circuit_freq_hz, Z.real, Z.imag,
                                                np.abs(I), np.angle(I)]),
                            "freq_hz,Z_re_ohm,Z_im_ohm,source_current_a,source_current_phase_rad")
            out.append(p)
        if self.circuit_t_s.size:
            # decimated to <= 20000 rows (>= 200 points/cycle by default); full in the npz
            p = folder / "transducer_circuit_tran.csv"
            k = max(1, -(-self.circuit_t_s.size // 20000))
            _atomic_savetxt(p, np.column_stack([self.circuit_t_s, self.circuit_v_term_v,
                                                self.circuit_i_a])[::k], "t_s,v_term_v,i_a")
            out.append(p)
        if self.fe_points.size:
            out.append(self._write_vtu(folder / "transducer_fe2d.vtu"))
        return out

    def _write_vtu(self, path: Path) -> Path:
        import meshio
        pts = np.asarray(self.fe_points, dtype=float)
        pts3 = np.column_stack([pts[:, 0], pts[:, 1], np.zeros(len(pts))])  # x = r, y = z
        pdata = {}
        for k, a in self.fe_point_data.items():
            a = np.asarray(a)
            if np.iscomplexobj(a):
                pdata[k + "_re"], pdata[k + "_im"] = _pad3(a.real), _pad3(a.imag)
            else:
                pdata[k] = _pad3(a)
        mesh = meshio.Mesh(pts3, [(self.fe_cell_type, np.asarray(self.fe_cells))],
                           point_data=pdata)
        tmp = path.with_suffix(".tmp.vtu")
        mesh.write(tmp, file_format="vtu")
        os.replace(tmp, path)
        return path


def _num(x) -> float | None:
    """JSON-safe float: NaN/inf (a figure the fidelity does not give) becomes None."""
    x = float(x)
    return x if np.isfinite(x) else None


def _pad3(a: np.ndarray) -> np.ndarray:
    """(N, 2) vectors (r, z) -> (N, 3) (x = r, y = z, 0); scalars unchanged."""
    if a.ndim == 2 and a.shape[1] == 2:
        return np.column_stack([a, np.zeros(len(a))])
    return a


def _atomic_savetxt(path: Path, arr: np.ndarray, header: str) -> None:
    tmp = path.with_suffix(".tmp.csv")
    np.savetxt(tmp, arr, delimiter=",", header=header, comments="")
    os.replace(tmp, path)
