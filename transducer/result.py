"""The transducer stage result: key figures, curves, circuit output; npz round trip; export."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rpud import npz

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
    # working mode sampled along the stack (tm1d; short-circuit mode, per unit tip displacement)
    mode_profile_z_m: np.ndarray = field(default_factory=_EMPTY)
    mode_profile_u: np.ndarray = field(default_factory=_EMPTY)
    mode_profile_strain_per_m: np.ndarray = field(default_factory=_EMPTY)
    mode_profile_stress_pa_per_m: np.ndarray = field(default_factory=_EMPTY)
    peak_stress_pa: float = float("nan")
    # fe2d: the tm1d profile of the same design, drawn dashed for comparison (per unit tip)
    mode_profile_ref_z_m: np.ndarray = field(default_factory=_EMPTY)
    mode_profile_ref_u: np.ndarray = field(default_factory=_EMPTY)
    section_labels: tuple[str, ...] = ()
    section_z_m: np.ndarray = field(default_factory=_EMPTY)     # (n_sections, 2): z0, z1
    electrode_z_m: np.ndarray = field(default_factory=_EMPTY)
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
            "peak_stress_pa": _num(self.peak_stress_pa),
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
        """Write all fields to ``path`` atomically (the one npz convention, :func:`rpud.npz.save`:
        ``fe_point_data`` as "fe_point_data/<name>" entries)."""
        npz.save(self, path)

    @classmethod
    def from_npz(cls, path) -> "Result":
        """The Result that :meth:`to_npz` wrote (:func:`rpud.npz.load`)."""
        return npz.load(cls, path)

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
        transducer_mode_shape.csv/.png (tm1d: u and stress along the stack; fe2d: u_z on the axis);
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
        if self.fidelity == "fe2d" and (self.mode_profile_z_m.size
                                        or "mode_shape" in self.fe_point_data):
            out += self._export_mode_shape_fe2d(folder)
        elif self.mode_profile_z_m.size:
            out += self._export_mode_shape(folder)
        if self.fe_points.size:
            out.append(self._write_vtu(folder / "transducer_fe2d.vtu"))
        return out

    def plot_mode_shape(self):
        """Working mode along the stack at the drive voltage: axial displacement u(z) and axial
        stress T(z), sections shaded, electrode faces and nodal planes marked, tip and rear
        amplitudes annotated. The shape is the short-circuit mode scaled to the driven tip
        amplitude (one-mode approximation near f_r); the annotated amplitudes are the driven ones."""
        from matplotlib.figure import Figure
        z = self.mode_profile_z_m * 1e3
        u = self.mode_profile_u * self.tip_amplitude_m * 1e6
        T = self.mode_profile_stress_pa_per_m * self.tip_amplitude_m / 1e6
        fig = Figure(figsize=(8, 5.5))
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        colors = {"back mass": "#c8d3e0", "horn": "#d9ead3", "front mass": "#e6dcc8"}
        for ax in (ax1, ax2):
            for lab, (z0, z1) in zip(self.section_labels, np.reshape(self.section_z_m, (-1, 2))):
                c = "#f6d6a8" if lab.startswith("ceramics") else colors.get(lab, "#eeeeee")
                ax.axvspan(z0 * 1e3, z1 * 1e3, color=c, alpha=0.6, lw=0)
                if ax is ax1:
                    ax.text(0.5 * (z0 + z1) * 1e3, 1.0, lab.replace(" (", "\n("),
                            transform=ax.get_xaxis_transform(),
                            ha="center", va="bottom", fontsize=7, rotation=0 if z1 - z0 > 0.02 else 90)
            for ze in self.electrode_z_m:
                ax.axvline(ze * 1e3, color="#b8860b", lw=0.6)
            ax.axhline(0.0, color="0.5", lw=0.6)
        ax1.plot(z, u, color="C0")
        ax1.set_ylabel("axial displacement u (\u00b5m)")
        ax2.plot(z, T, color="C3")
        ax2.set_ylabel("axial stress T (MPa)")
        i_pk = int(np.argmax(np.abs(T)))
        ax2.annotate(f"peak |T| {abs(T[i_pk]):.3g} MPa at z = {z[i_pk]:.1f} mm", (z[i_pk], T[i_pk]),
                     xytext=(6, -4 if T[i_pk] > 0 else 4), textcoords="offset points", fontsize=7,
                     va="top" if T[i_pk] > 0 else "bottom", color="C3")
        ax2.set_xlabel("z from the rear face (mm)")
        for zn in self.nodal_planes_z_m:
            main = np.isfinite(self.nodal_plane_z_m) and abs(zn - self.nodal_plane_z_m) < 1e-12
            for ax in (ax1, ax2):
                ax.axvline(zn * 1e3, color="k", ls="-" if main else ":", lw=1.2 if main else 0.8)
            ax1.annotate(f"nodal plane {zn * 1e3:.1f} mm" if main else f"node {zn * 1e3:.1f} mm",
                         (zn * 1e3, 0.0), xytext=(4, 8), textcoords="offset points", fontsize=7)
        ax1.annotate(f"tip {self.tip_amplitude_m * 1e6:.3g} \u00b5m", (z[-1], u[-1]), xytext=(-70, 0),
                     textcoords="offset points", fontsize=8, color="C0")
        ax1.annotate(f"rear {self.rear_amplitude_m * 1e6:.3g} \u00b5m", (z[0], u[0]), xytext=(4, 0),
                     textcoords="offset points", fontsize=8, color="C0")
        ax1.set_title(f"working mode at f_r = {self.f_r_hz:.1f} Hz, {self.voltage_amplitude_v:g} V "
                      f"drive ({self.fidelity})", pad=24)
        ax1.set_xlim(z[0], z[-1])
        from matplotlib.lines import Line2D
        ax2.legend(handles=[Line2D([], [], color="k", lw=1.2, label="working nodal plane"),
                            Line2D([], [], color="k", ls=":", lw=0.8, label="other node"),
                            Line2D([], [], color="#b8860b", lw=0.6, label="electrode faces")],
                   fontsize=7, loc="upper left")
        fig.tight_layout()
        return fig

    def _export_mode_shape(self, folder: Path) -> list[Path]:
        p_csv = folder / "transducer_mode_shape.csv"
        a = self.tip_amplitude_m
        _atomic_savetxt(p_csv, np.column_stack([
            self.mode_profile_z_m, self.mode_profile_u, self.mode_profile_u * a,
            self.mode_profile_strain_per_m * a, self.mode_profile_stress_pa_per_m * a]),
            "z_m,u_per_tip,u_m,strain,stress_pa")
        p = folder / "transducer_mode_shape.png"
        tmp = p.with_suffix(".tmp.png")
        self.plot_mode_shape().savefig(tmp, dpi=120)
        os.replace(tmp, p)
        return [p_csv, p]

    def fe2d_axis_profile(self):
        """(z, u per unit tip, nodes) of the fe2d working mode on the axis r = 0: the stored
        profile, or - when the stage passed only the VTU fields - computed from the
        ``mode_shape`` point data (:func:`transducer.fe2d.axis_mode_profile`)."""
        if self.mode_profile_z_m.size:
            return self.mode_profile_z_m, self.mode_profile_u, np.asarray(self.nodal_planes_z_m)
        from .fe2d import mode_axis_profile
        return mode_axis_profile(self.fe_points, self.fe_cells, self.fe_cell_type,
                                 self.fe_point_data["mode_shape"])

    def plot_mode_shape_fe2d(self):
        """fe2d working mode: axial displacement u_z on the axis (r = 0) at the drive voltage
        (the short-circuit mode scaled to the driven tip amplitude, as the tm1d figure), the
        tm1d profile of the same design dashed for comparison, sections shaded and electrode
        faces drawn when the stage passed the geometry, nodal planes on the axis marked (the
        working one - nearest the reported section-mean nodal plane - solid)."""
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
        zf, uf, nodes = self.fe2d_axis_profile()
        a = self.tip_amplitude_m * 1e6
        z, u = zf * 1e3, uf * a
        fig = Figure(figsize=(8, 4.2))
        ax = fig.subplots()
        colors = {"back mass": "#c8d3e0", "horn": "#d9ead3", "front mass": "#e6dcc8"}
        for lab, (z0, z1) in zip(self.section_labels, np.reshape(self.section_z_m, (-1, 2))):
            c = "#f6d6a8" if lab.startswith("ceramics") else colors.get(lab, "#eeeeee")
            ax.axvspan(z0 * 1e3, z1 * 1e3, color=c, alpha=0.6, lw=0)
            ax.text(0.5 * (z0 + z1) * 1e3, 1.0, lab.replace(" (", "\n("),
                    transform=ax.get_xaxis_transform(), ha="center", va="bottom", fontsize=7,
                    rotation=0 if z1 - z0 > 0.02 else 90)
        for ze in self.electrode_z_m:
            ax.axvline(ze * 1e3, color="#b8860b", lw=0.6)
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.plot(z, u, color="C0")
        handles = [Line2D([], [], color="C0", label=f"fe2d u_z on the axis (bore surface in "
                          f"hollow sections), f_r {self.f_r_hz:.1f} Hz")]
        if self.mode_profile_ref_z_m.size:
            ax.plot(self.mode_profile_ref_z_m * 1e3, self.mode_profile_ref_u * a, color="C1",
                    ls="--", lw=1.0)
            handles.append(Line2D([], [], color="C1", ls="--", lw=1.0,
                                  label="tm1d (same design, same tip amplitude)"))
        main = None
        if nodes.size and np.isfinite(self.nodal_plane_z_m):
            main = int(np.argmin(np.abs(nodes - self.nodal_plane_z_m)))
        for i, zn in enumerate(nodes):
            m = i == main
            ax.axvline(zn * 1e3, color="k", ls="-" if m else ":", lw=1.2 if m else 0.8)
            ax.annotate(f"nodal plane {zn * 1e3:.1f} mm" if m else f"node {zn * 1e3:.1f} mm",
                        (zn * 1e3, 0.0), xytext=(4, 8), textcoords="offset points", fontsize=7)
        handles += [Line2D([], [], color="k", lw=1.2, label="working nodal plane (axis)"),
                    Line2D([], [], color="k", ls=":", lw=0.8, label="other node")]
        if self.electrode_z_m.size:
            handles.append(Line2D([], [], color="#b8860b", lw=0.6, label="electrode faces"))
        ax.annotate(f"tip {a:.3g} \u00b5m (face mean)", (z[-1], u[-1]), xytext=(-95, 0),
                    textcoords="offset points", fontsize=8, color="C0")
        ax.set_xlabel("z from the rear face (mm)")
        ax.set_ylabel("axial displacement u_z (\u00b5m)")
        ax.set_xlim(z[0], z[-1])
        ax.legend(handles=handles, fontsize=7, loc="best")
        ax.set_title(f"working mode at f_r = {self.f_r_hz:.1f} Hz, {self.voltage_amplitude_v:g} V "
                     "drive (fe2d, axis r = 0)", pad=24 if self.section_labels else 6)
        fig.tight_layout()
        return fig

    def _export_mode_shape_fe2d(self, folder: Path) -> list[Path]:
        z, u, _ = self.fe2d_axis_profile()
        p_csv = folder / "transducer_mode_shape.csv"
        _atomic_savetxt(p_csv, np.column_stack([z, u, u * self.tip_amplitude_m]),
                        "z_m,u_per_tip,u_m")
        p = folder / "transducer_mode_shape.png"
        tmp = p.with_suffix(".tmp.png")
        self.plot_mode_shape_fe2d().savefig(tmp, dpi=120)
        os.replace(tmp, p)
        return [p_csv, p]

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
