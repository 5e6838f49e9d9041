"""``transducer.solve``: run the chosen fidelity, fit the BVD, simulate the drive circuit.

Both fidelities go through the same path after the model: BVD fit of Y(f)
(:func:`transducer.bvd.fit_bvd`), amplitudes at the drive voltage (the amplitude at the stack
electrodes), current |Y| V, power P = V^2 Re(Y) / 2, then the BVD + drive circuit in ngspice
(or analytically, with a warning).
"""
from __future__ import annotations

import numpy as np

from .bvd import bvd_impedance, fit_bvd
from .circuit import DriveCircuit, simulate
from .result import Result


STRAIN_LIMIT = 2e-3
"""Peak dynamic strain above which the summary warns (project assumption: ~230 MPa in
Ti-6Al-4V, a common ultrasonic-horn design stress well under its ~500 MPa fatigue limit)."""


def _default_matching_inductance(drive, f_d: float, bvd) -> float:
    """Matching inductance (H) when ``drive.matching_inductance`` is None.

    parallel: L = 1 / (w_d^2 C0), cancels the clamped capacitance (the usual shunt tuning);
    series: L = -Im Z_t(w_d) / w_d, cancels the transducer's capacitive reactance at the drive
    frequency so that the source sees a resistive load (0 if Z_t is not capacitive there)."""
    if drive.matching == "none":
        return 0.0
    if drive.matching_inductance is not None:
        return float(drive.matching_inductance)
    w = 2 * np.pi * f_d
    if drive.matching == "parallel":
        return 1.0 / (w * w * bvd.C0)
    X = float(np.imag(bvd_impedance(f_d, bvd.C0, bvd.R1, bvd.L1, bvd.C1)))
    return max(-X, 0.0) / w


def solve(params, *, progress=None, circuit_backend: str = "auto") -> Result:
    """Solve the transducer stage for a :class:`transducer.Params`."""
    warnings: list[str] = []
    say = progress or (lambda frac, msg: None)
    if params.fidelity == "tm1d":
        from .transfer_matrix import solve_tm1d
        say(0.0, "tm1d: transfer-matrix model")
        out = solve_tm1d(params)
        f_fit, Y_fit = out.fit_freq_hz, out.fit_admittance_s
        from .geometry import figure_sections
        prof = out.profile
        extra = dict(nodal_planes_z_m=out.nodal_planes_z_m, mode_shape_z_m=out.mode_shape_z_m,
                     mode_shape=out.mode_shape, mode_profile_z_m=prof.z_m, mode_profile_u=prof.u,
                     mode_profile_strain_per_m=prof.strain_per_tip,
                     mode_profile_stress_pa_per_m=prof.stress_per_tip,
                     peak_stress_pa=float(np.max(np.abs(prof.stress_per_tip))
                                          * abs(out.tip_displacement_per_volt)
                                          * params.drive.voltage_amplitude),
                     **figure_sections(params))
        strain = out.peak_strain_per_tip_m * abs(out.tip_displacement_per_volt) \
            * params.drive.voltage_amplitude
        extra["peak_strain"] = float(strain)
        if strain > STRAIN_LIMIT:
            warnings.append(
                f"tm1d: peak dynamic strain {strain:.3g} at z = {out.peak_strain_z_m * 1e3:.1f} mm "
                f"exceeds {STRAIN_LIMIT:g} (assumed design limit, ~230 MPa in Ti-6Al-4V): the "
                "unloaded model has material losses only, so amplitudes at this voltage are an "
                "upper bound; lower the voltage or add the load")
    elif params.fidelity == "fe2d":
        from .fe2d import solve_fe2d
        out = solve_fe2d(params, progress=progress)
        f_fit, Y_fit = out.freq_hz, out.admittance_s
        warnings.extend(out.warnings)
        extra = dict(fe_points=np.asarray(out.fe_points), fe_cells=np.asarray(out.fe_cells),
                     fe_cell_type=out.fe_cell_type, fe_point_data=dict(out.fe_point_data))
        from .fe2d import mode_profile_extras
        extra.update(mode_profile_extras(params, out))
    else:
        raise ValueError(f"fidelity = {params.fidelity!r}: unknown; allowed: tm1d, fe2d")
    say(0.6, "BVD fit")
    bvd = fit_bvd(f_fit, Y_fit)
    df = np.min(np.diff(np.asarray(f_fit)))
    if df > 0.5 * bvd.f_s / bvd.Q:
        warnings.append(f"bvd: sweep spacing {df:.3g} Hz is coarser than half the resonance "
                        f"bandwidth {bvd.f_s / bvd.Q:.3g} Hz; the fitted R1/Q are unreliable")
    if abs(bvd.f_s - out.f_r_hz) > 0.01 * out.f_r_hz:
        warnings.append(f"bvd: fitted f_s {bvd.f_s:.1f} Hz differs from f_r {out.f_r_hz:.1f} Hz "
                        "by more than 1 %")
    V = params.drive.voltage_amplitude
    Yd = complex(out.admittance_at_drive_s)
    tip = complex(out.tip_displacement_per_volt)
    rear = complex(out.rear_displacement_per_volt)
    Lm = _default_matching_inductance(params.drive, out.drive_frequency_hz, bvd)
    say(0.7, "drive circuit")
    dc = DriveCircuit(bvd=bvd, voltage_amplitude=V,
                      source_resistance=params.drive.source_resistance,
                      frequency=out.drive_frequency_hz, matching=params.drive.matching,
                      matching_inductance=Lm)
    f_ac = np.asarray(out.freq_hz)
    circ = simulate(dc, np.linspace(f_ac[0], f_ac[-1], f_ac.size),
                    tran_cycles=params.drive.transient_cycles,
                    points_per_cycle=params.drive.transient_points_per_cycle,
                    backend=circuit_backend)
    warnings.extend(circ.warnings)
    # the network at the drive frequency (closed form; equals the ngspice AC result to 1e-12)
    _, Is, Vt = dc.analytic(np.array([out.drive_frequency_hz]))
    i_src, v_term = abs(Is[0]) * V, abs(Vt[0]) * V
    p_src = 0.5 * V * V * (Is[0] * np.conj(Vt[0])).real  # power into the transducer
    if abs(v_term - V) > 0.1 * V:
        warnings.append(
            f"circuit: with Rs = {params.drive.source_resistance:g} ohm and matching "
            f"'{params.drive.matching}', an EMF of {V:g} V puts only {v_term:.4g} V on the stack at "
            f"{out.drive_frequency_hz:.1f} Hz; the mechanical outputs assume {V:g} V at the electrodes")
    i_tran = float("nan")
    if circ.tran_t_s.size:
        last = circ.tran_t_s > circ.tran_t_s[-1] - 2.0 / out.drive_frequency_hz
        i_tran = 0.5 * float(np.ptp(circ.tran_i_a[last]))
    say(1.0, "done")
    return Result(
        fidelity=params.fidelity, f_r_hz=float(out.f_r_hz), f_a_hz=float(out.f_a_hz),
        k_eff2=float(out.k_eff2), drive_frequency_hz=float(out.drive_frequency_hz),
        voltage_amplitude_v=float(V), freq_hz=np.asarray(out.freq_hz),
        admittance_s=np.asarray(out.admittance_s), admittance_at_drive_s=Yd,
        tip_amplitude_m=abs(tip) * V, tip_phase_rad=float(np.angle(tip)),
        rear_amplitude_m=abs(rear) * V, rear_phase_rad=float(np.angle(rear)),
        tip_m_per_v=abs(tip), rear_m_per_v=abs(rear), current_a=abs(Yd) * V,
        power_w=0.5 * V * V * Yd.real, modal_mass_kg=float(out.modal_mass_kg),
        modal_stiffness_n_per_m=float(out.modal_stiffness_n_per_m),
        nodal_plane_z_m=float(out.nodal_plane_z_m), capacitance_f=float(out.capacitance_f),
        bvd_C0_f=bvd.C0, bvd_R1_ohm=bvd.R1, bvd_L1_h=bvd.L1, bvd_C1_f=bvd.C1, bvd_Q=bvd.Q,
        circuit_backend=circ.backend, circuit_netlist=circ.netlist,
        circuit_matching_inductance_h=Lm, circuit_freq_hz=circ.ac_freq_hz,
        circuit_terminal_voltage_at_drive_v=float(v_term),
        circuit_source_current_at_drive_a=float(i_src), circuit_power_at_drive_w=float(p_src),
        circuit_tran_final_current_a=i_tran,
        circuit_impedance_ohm=circ.ac_impedance_ohm,
        circuit_source_current_a=circ.ac_source_current_a,
        circuit_terminal_voltage_v=circ.ac_terminal_voltage_v, circuit_t_s=circ.tran_t_s,
        circuit_v_term_v=circ.tran_v_term_v, circuit_i_a=circ.tran_i_a,
        modes_hz=np.asarray(out.modes_hz), mode_kinds=tuple(out.mode_kinds),
        warnings=tuple(warnings), **extra)
