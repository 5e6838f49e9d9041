"""``rotary.solve``: V-oscillator tip ellipse -> friction drive -> rotor operating point."""
from __future__ import annotations

import math

import numpy as np

from .friction_averaged import contact_half_angle, drive_state, speed_at_torque
from .oscillator import tip_motion
from .params import Params
from .result import RPM_PER_RAD_S, BaseDrive, Result


def _torque_fn(An, At, phase, frequency_hz, drive):
    kw = dict(frequency_hz=frequency_hz, An=An, At=At, phase_rad=phase, preload=drive.preload,
              contact_stiffness=drive.contact_stiffness, mu=drive.mu,
              radius=drive.contact_radius)

    def shaft(om):
        t, _ = drive_state(om, **kw)
        return t - drive.bearing_damping * np.asarray(om, dtype=float)

    def power(om):
        return drive_state(om, **kw)[1]
    return shaft, power


def startup_time_averaged(shaft, J, TL, omega_target, omega_kink, n=48):
    """Start-up time from rest to ``omega_target`` on the averaged torque curve:

        t = int_0^Omega J dOmega / (T(Omega) - c_b Omega - T_L)

    (J dOmega/dt = shaft torque - load). Gauss-Legendre, split at the plateau end (the torque is
    only C^1 there); one vectorised torque evaluation per panel."""
    xg, wg = np.polynomial.legendre.leggauss(n)
    edges = [0.0, omega_target]
    if 0.0 < omega_kink < omega_target:
        edges = [0.0, omega_kink, omega_target]
    t = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        om = 0.5 * (b - a) * xg + 0.5 * (a + b)
        t += 0.5 * (b - a) * float(np.sum(wg * J / (shaft(om) - TL)))
    return t


def _drive_from(obj):
    """(An, At, phase_eff, frequency, FrictionDrive-like) from a Result or Params."""
    if isinstance(obj, Result):
        from .params import FrictionDrive
        d = FrictionDrive(mu=obj.mu, contact_radius=obj.contact_radius_m,
                          contact_stiffness=obj.contact_stiffness_n_per_m,
                          bearing_damping=obj.bearing_damping_nms, inertia=obj.inertia_kgm2,
                          spring_stiffness=obj.preload_n / 1e-3, spring_compression=1e-3)
        ph = obj.tip_phase_rad + (math.pi if obj.rotation_sense < 0 else 0.0)
        return obj.tip_An_m, obj.tip_At_m, ph, obj.frequency_hz, d
    raise TypeError(f"expected rotary.Result or rotary.Params, got {type(obj).__name__}")


def solve_speed_at_torque(result_or_params, torque) -> float:
    """Rotor speed in r/min at the passive load ``torque`` (N m), averaged closed form.

    Feeds a load torque (e.g. the chips' torque on the auger) back into the drive: takes a
    ``Result`` (its tip ellipse and drive) or ``Params`` (solved first). 0 when stalled.
    """
    if not (isinstance(torque, (int, float)) and math.isfinite(torque) and torque >= 0.0):
        raise ValueError(f"torque = {torque} N m: allowed: a finite number >= 0 N m")
    res = solve(result_or_params) if isinstance(result_or_params, Params) else result_or_params
    An, At, ph, f, d = _drive_from(res)
    shaft, _ = _torque_fn(An, At, ph, f, d)
    om_max = At * 2 * math.pi * f / d.contact_radius
    om, _stalled = speed_at_torque(lambda o: shaft(o)[0], torque, om_max)
    return om * RPM_PER_RAD_S


def solve(params: Params, *, progress=None, base: BaseDrive | None = None) -> Result:
    """Run the rotary stage (docs/rotary.md). ``base`` None -> the prescribed base motion."""
    if not isinstance(params, Params):
        raise TypeError(f"params must be rotary.Params, got {type(params).__name__}")
    warnings = []
    bp = params.base
    if base is None:
        if bp.source == "coupled":
            warnings.append("base.source = coupled but no transducer result given: using the "
                            "prescribed base motion")
        freq, amp, ph_b = bp.frequency, bp.amplitude, bp.phase
        p_el = bp.electrical_power if bp.electrical_power is not None else math.nan
    else:
        freq, amp, ph_b = float(base.frequency_hz), float(base.amplitude_m), float(base.phase_rad)
        p_el = float(base.electrical_power_w)
        for key, v in (("base.frequency_hz", freq), ("base.amplitude_m", amp)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{key} = {v}: allowed: a finite number > 0")
    if progress is not None:
        progress(0.0, f"rotary: tip ellipse ({params.fidelity})")
    tm = tip_motion(params, freq, amp, ph_b, progress=progress)
    warnings += list(tm.warnings)
    An, At, phase = tm.A_n, tm.A_t, tm.phase
    drive = params.drive
    N, mu, R, J = drive.preload, drive.mu, drive.contact_radius, drive.inertia
    w = 2 * math.pi * freq
    theta_a, _h = contact_half_angle(N, drive.contact_stiffness, An)
    if theta_a >= math.pi:
        warnings.append(f"the tip never lifts off the rotor (preload {N:.3g} N >= k_c A_n = "
                        f"{drive.contact_stiffness * An:.3g} N): drive and brake share every cycle")
    elif theta_a > math.pi / 2:
        warnings.append(f"contact half-angle {math.degrees(theta_a):.1f} deg > 90 deg: part of the "
                        f"contact brakes even at stall (stall torque < mu N R)")
    # sense of rotation: the one the tip drives
    s_fwd, _ = _torque_fn(An, At, phase, freq, drive)
    s_rev, _ = _torque_fn(An, At, phase + math.pi, freq, drive)
    sense = 1 if s_fwd(0.0)[0] >= s_rev(0.0)[0] else -1
    ph_eff = phase if sense > 0 else phase + math.pi
    shaft, power = _torque_fn(An, At, ph_eff, freq, drive)
    om_max = At * w / R if At > 0 else 0.0
    stall = float(shaft(0.0)[0])
    if stall <= 0.0 or om_max <= 0.0:
        warnings.append("the tip ellipse does not drive the rotor (no tangential motion in phase "
                        "with the contact)")
        om0 = 0.0
        stall = max(stall, 0.0)
    else:
        om0, _ = speed_at_torque(lambda o: shaft(o)[0], 0.0, om_max)
    om_curve = np.linspace(0.0, om0 if om0 > 0 else 1.0, params.curve_points)
    tq_curve = shaft(om_curve)
    pw_curve = power(om_curve)
    TL = drive.load_torque
    om_avg, stalled = speed_at_torque(lambda o: shaft(o)[0], TL, max(om_max, 1e-300))
    c_plateau = math.cos(min(theta_a, math.pi))
    plateau_end = max(At * w * c_plateau / R, 0.0)
    t_hist = om_hist = np.zeros(0)
    dt = flips = math.nan
    if params.method == "averaged":
        speed = om_avg
        if stalled:
            startup = math.nan
        else:
            startup = startup_time_averaged(shaft, J, TL, 0.9 * om_avg, plateau_end)
    else:
        from .friction_time import run_time
        to = params.time
        if progress is not None:
            progress(0.2, "rotary: time-resolved stick-slip")
        sub = None
        if progress is not None:
            sub = lambda fr, msg: progress(0.2 + 0.8 * fr, msg)   # noqa: E731
        r = run_time(frequency_hz=freq, An=An, At=At, phase_rad=ph_eff, preload=N,
                     contact_stiffness=drive.contact_stiffness, mu=mu, radius=R, inertia=J,
                     bearing_damping=drive.bearing_damping, load_torque=TL,
                     steps_per_cycle=to.steps_per_cycle, t_end=to.t_end,
                     average_cycles=to.average_cycles,
                     explicit=to.friction_update == "explicit",
                     min_steps_per_contact=to.min_steps_per_contact, progress=sub)
        speed = max(r["steady_omega_rad_s"], 0.0)
        if stalled and speed > 0.0:
            # cycle-mean drive below the load, but the friction peaks exceed the dry load in
            # part of each cycle: a slow ratcheting creep. Stall is defined on the mean torque.
            warnings.append(f"time: ratcheting creep of {speed * RPM_PER_RAD_S:.3g} r/min "
                            f"against the load (friction torque peaks exceed it); reported as "
                            f"stalled")
        stalled = stalled or speed <= 1e-9 * max(om0, 1.0)
        startup = r["startup_time_s"]
        t_hist, om_hist = r["t_s"], r["omega_rad_s"]
        dt, flips = r["dt_s"], r["flips_per_cycle"]
        if r["drift"] > 0.01:
            warnings.append(f"time: the speed still drifts by {100 * r['drift']:.1f} % between the "
                            f"last two averaging windows: not steady (raise time.t_end)")
        if flips > 4.0:
            warnings.append(f"time: stick-slip chattering ({flips:.1f} slip reversals per cycle): "
                            f"use time.friction_update = implicit or a smaller dt")
    if stalled:
        speed = 0.0
        warnings.append(f"load torque {TL:.4g} N m >= stall torque {stall:.4g} N m: the rotor is "
                        f"stalled (speed 0)")
    p_out = TL * speed
    p_contact = float(power(speed)[0])
    eff = p_out / p_el if (math.isfinite(p_el) and p_el > 0) else math.nan
    feff = p_out / p_contact if p_contact > 0 else math.nan
    fe = tm.fe or {}
    if progress is not None:
        progress(1.0, "rotary: done")
    return Result(
        method=params.method, fidelity=params.fidelity, frequency_hz=freq,
        base_amplitude_m=amp, base_phase_rad=ph_b, tip_An_m=An, tip_At_m=At,
        tip_phase_rad=phase, rotation_sense=sense, preload_n=N, mu=mu, contact_radius_m=R,
        contact_stiffness_n_per_m=drive.contact_stiffness,
        bearing_damping_nms=drive.bearing_damping, inertia_kgm2=J,
        contact_half_angle_rad=theta_a, omega_curve_rad_s=om_curve, torque_curve_nm=tq_curve,
        contact_power_curve_w=pw_curve, no_load_speed_rad_s=om0, stall_torque_nm=stall,
        plateau_end_rad_s=plateau_end, load_torque_nm=TL, speed_rad_s=speed,
        averaged_speed_rad_s=om_avg, stalled=bool(stalled), power_out_w=p_out,
        contact_power_w=p_contact, electrical_power_w=p_el, efficiency=eff,
        friction_efficiency=feff, startup_time_s=startup, t_s=t_hist, omega_t_rad_s=om_hist,
        dt_s=dt, flips_per_cycle=flips, modes_hz=tm.modes_hz, leg_length_m=tm.leg_length,
        fe_points=fe.get("points", np.zeros((0, 3))),
        fe_cells=fe.get("tets", np.zeros((0, 4), dtype=np.int64)),
        fe_cell_type="tetra" if fe else "", fe_point_data=fe.get("point_data", {}),
        warnings=tuple(warnings))
