"""``impact.solve``: build the model from Params (+ coupled drive), run a method, post-process."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import model as mdlmod
from .model import (IX, IZF, IZB, IP, IVB, IS, NX, NSLOT, S_RECLOSE, Model, gap_rows, step_h0,
                    tables)
from .params import Params
from .result import HornDrive, Result, equivalent_sinusoid


def _check_drive(drive: HornDrive) -> None:
    for name in ("frequency_hz", "amplitude_m", "phase_rad"):
        v = getattr(drive, name)
        if not math.isfinite(v):
            raise ValueError(f"drive.{name} = {v}: not a finite number; allowed: finite")
    if drive.frequency_hz < 0:
        raise ValueError(f"drive.frequency_hz = {drive.frequency_hz} Hz: out of range; "
                         "allowed: >= 0 Hz")
    if drive.amplitude_m < 0:
        raise ValueError(f"drive.amplitude_m = {drive.amplitude_m} m: out of range; "
                         "allowed: >= 0 m")
    if drive.frequency_hz == 0 and drive.amplitude_m != 0:
        raise ValueError(f"drive.frequency_hz = 0 Hz with amplitude {drive.amplitude_m} m: a "
                         "vibrating horn needs a frequency; allowed: frequency > 0 Hz, or "
                         "amplitude = 0 m")


def resolve_drive(params: Params, drive: HornDrive | None) -> HornDrive:
    if drive is None or params.drive.source == "prescribed":
        d = params.drive
        return HornDrive(d.frequency, d.amplitude, d.phase)
    _check_drive(drive)
    return drive


def build_model(params: Params, drive: HornDrive | None = None) -> Model:
    """Plain-number model of the impact unit (initial geometry: see docs/impact.md)."""
    dr = resolve_drive(params, drive)
    _check_drive(dr)
    h = params.horn
    m_h, k_h = h.modal_mass, h.modal_stiffness
    if math.isfinite(dr.modal_mass_kg) and dr.modal_mass_kg > 0:
        m_h = dr.modal_mass_kg
    if math.isfinite(dr.modal_stiffness_n_per_m) and dr.modal_stiffness_n_per_m > 0:
        k_h = dr.modal_stiffness_n_per_m
    d = params.free_mass.free_travel
    tl = params.tool
    b = params.body
    return Model(
        M_T=b.mass, m_f=params.free_mass.mass, m_b=tl.mass, m_h=m_h, k_h=k_h,
        c_h=2.0 * h.damping_ratio * math.sqrt(m_h * k_h), compliant=h.model == "compliant",
        U=dr.amplitude_m, omega=2 * math.pi * dr.frequency_hz, phase=dr.phase_rad,
        F_p=b.preload, k_p=b.preload_spring if b.preload_model == "spring" else 0.0,
        g=params.gravity, k_s=tl.spring, r0=d, r_min=d - tl.stroke_rear,
        r_max=d + tl.stroke_front, z_R=d, k_r=params.rock.stiffness, c_r=params.rock.damping,
        e_h=params.restitution.horn_free_mass, e_t=params.restitution.free_mass_tool,
        e_s=tl.stop_restitution, d=d)


@dataclass
class Raw:
    """What every method hands to the post-processing (SI)."""

    t: np.ndarray
    X: np.ndarray          # (n, 11) states at t
    ev_t: np.ndarray
    ev_pair: np.ndarray
    ev_kind: np.ndarray
    ev_v: np.ndarray
    ev_P: np.ndarray
    ev_loss: np.ndarray
    ev_dke: np.ndarray
    ev_vb: np.ndarray      # tool velocity just after each event
    x0: np.ndarray
    x_end: np.ndarray
    acc: np.ndarray        # [W_drive_cont, W_rock, W_hdamp, loss x4, W_drive_imp]
    acc_settle: np.ndarray
    x_settle: np.ndarray
    n_steps: int
    extra_energy_j: float = 0.0     # energy stored in compliant contacts at the end (penalty)
    warnings: list = field(default_factory=list)


# ----------------------------------------------------------------------------- event method
def run_event(params: Params, mdl: Model, progress=None, initial=None) -> Raw:
    """``initial`` = (x, hs, ts, stop, rock) overrides the model's initial state (tests)."""
    from . import _event_kernel as ek
    h0 = step_h0(mdl, params.event.steps_per_period, params.output.interval)
    T = tables(mdl, h0)
    x, mode = mdl.initial_state()
    ist = np.zeros(11, dtype=np.int64)
    ist[3] = mode // 12
    if initial is not None:
        x = np.array(initial[0], dtype=float)
        ist[0:4] = initial[1:5]
    x0 = x.copy()
    fst = np.zeros(12)
    armed = np.ones(NSLOT, dtype=np.int64)
    armed[S_RECLOSE] = 0
    js = np.zeros(NSLOT, dtype=np.int64)
    goff = np.zeros(NSLOT)
    acc = np.zeros(8)
    dt_out = params.output.interval
    nout = int(round(params.t_end / dt_out)) + 1
    traj = np.zeros((nout, NX))
    tout = np.zeros(nout)
    cap = 4096
    evs = [np.zeros(cap), np.zeros(cap, np.int64), np.zeros(cap, np.int64),
           np.zeros(cap), np.zeros(cap), np.zeros(cap), np.zeros(cap), np.zeros(cap)]
    GR = gap_rows(mdl)
    M = mdl.masses
    er = mdl.restitutions
    js_tol = 1e-12
    acc_settle, x_settle = None, None
    stops = [params.settle] + [params.t_end * k / 10 for k in range(1, 11)]
    stops = sorted(set(s for s in stops if s > 0)) + [math.inf]
    si = 0
    warnings = []
    while True:
        st = ek.run_event(T.Phi, T.W, T.R, T.R1, T.R2, T.R3, T.kinds, T.hasq, T.h, M, er, GR,
                          mdl.omega, mdl.compliant, params.event.stick_velocity, js_tol,
                          mdl.m_b, x, fst, ist, armed, js, goff, acc, 0.0, dt_out, nout, traj, tout,
                          evs[0], evs[1], evs[2], evs[3], evs[4], evs[5], evs[6], evs[7],
                          stops[si], params.event.max_events)
        if acc_settle is None and fst[0] >= params.settle:
            acc_settle, x_settle = acc.copy(), x.copy()
        if st == ek.ST_DONE:
            break
        if st == ek.ST_CHUNK:
            if progress is not None:
                progress(min(fst[0] / params.t_end, 1.0), f"impact event t = {fst[0]:.3g} s")
            si += 1
            continue
        if st == ek.ST_FULL:
            cap *= 2
            evs = [np.concatenate([a, np.zeros_like(a)]) for a in evs]
            continue
        if st == ek.ST_STALL:
            m = ek.mode_of(*ist[:4])
            raise RuntimeError(f"event kernel stalled at t = {fst[0]!r} s (mode {m}, flags "
                               f"{ist[:4]}, armed {armed}, js {js}, values {T.R[m] @ x}, "
                               f"rates {T.R1[m] @ x}, level {ist[4]})")
        if st == ek.ST_MAXEV:
            raise RuntimeError(f"event.max_events = {params.event.max_events} reached at t = "
                               f"{fst[0]:.6g} s (chatter without sticking?); raise it or "
                               "increase event.stick_velocity")
    if acc_settle is None:
        acc_settle, x_settle = acc.copy(), x.copy()
    nev = int(ist[7])
    if ist[10] > 0:
        warnings.append(f"{int(ist[10])} zero-force contacts decided by the crawl guard (last at "
                        f"t = {fst[5]:.9g} s, slot {int(fst[6])}, mode {int(fst[7])}, value "
                        f"{fst[8]:.3g}, rate {fst[9]:.3g}, curvature {fst[11]:.3g}, level "
                        f"{int(fst[10])})")
    if ist[8] > 0:
        warnings.append(f"{int(ist[8])} contacts found already overlapping (missed roots; "
                        f"last at t = {fst[1]:.9g} s, slot {int(fst[2])}, gap {fst[3]:.3g}, "
                        f"rate {fst[4]:.3g})")
    return Raw(t=tout, X=traj, ev_t=evs[0][:nev].copy(), ev_pair=evs[1][:nev].copy(),
               ev_kind=evs[2][:nev].copy(), ev_v=evs[3][:nev].copy(), ev_P=evs[4][:nev].copy(),
               ev_loss=evs[5][:nev].copy(), ev_dke=evs[6][:nev].copy(), ev_vb=evs[7][:nev].copy(), x0=x0, x_end=x.copy(),
               acc=acc.copy(), acc_settle=acc_settle, x_settle=x_settle,
               n_steps=int(ist[9]), warnings=warnings)


# ----------------------------------------------------------------------------- post-processing
def hit_energies(m_b: float, v_after: np.ndarray, dke: np.ndarray) -> tuple[float, float]:
    """Energy per tool hit (free-mass/tool impacts) -> (blow energy, signed impulse work).

    * ``energy_per_hit_j`` = mean of E_blow = 0.5 m_b max(v+, 0)^2, the kinetic energy with which
      the tool leaves the hit toward the rock (+z), v+ its velocity right after the hit.  This is
      the "blow" or "impact energy" of percussive drilling, the kinetic energy of the striking
      body when it is launched at the rock (e.g. Lundberg & Okrouhlik, "Efficiency of a
      percussive rock drilling process with consideration of bit-penetration
      characteristics", Int. J. Impact Eng. 32 (2006) 1573, where the energy per blow is the
      striker's kinetic energy 0.5 m v^2).  It is >= 0 by construction.
    * ``tool_work_per_hit_j`` = mean of 0.5 m_b (v+^2 - v-^2) = P (v- + v+) / 2, the work of the
      hit's impulse P on the tool.  It is NEGATIVE whenever the tool is still recoiling from the
      (elastic, Kelvin-Voigt) rock toward the free mass when the free mass catches it
      (v- < -P / (2 m_b)): the hit then first brakes the tool.  That quantity was previously
      reported as ``energy_per_hit_j`` and gave -3.3e-6 J on the coupled reference case - a
      definition error, not a physics one (the impulse work may be negative; a blow energy
      may not).
    Returns (nan, nan) without hits.
    """
    if v_after.size == 0:
        return math.nan, math.nan
    vp = np.maximum(v_after, 0.0)
    return float(np.mean(0.5 * m_b * vp * vp)), float(np.mean(dke))


def finish(params: Params, mdl: Model, raw: Raw, method: str) -> Result:
    acc = raw.acc
    w_pre, w_g = mdl.position_work(raw.x0, raw.x_end)
    e_drive = float(acc[0] + acc[7])
    losses = float(acc[3:7].sum())
    dE = float(mdl.mech_energy(raw.x_end)[0] - mdl.mech_energy(raw.x0)[0]) + raw.extra_energy_j
    resid = dE - (e_drive + w_pre + w_g - acc[1] - acc[2] - losses)
    warnings = list(raw.warnings)
    scale = max(abs(e_drive), abs(w_pre), abs(w_g), 1e-30)
    tol = 1e-9 if method == "event" else 1e-2
    if abs(resid) > tol * scale:
        warnings.append(f"energy ledger residual {resid:.3g} J = {resid / scale:.2g} of the "
                        f"largest input ({method})")
    # statistics window
    t0, t1 = params.settle, params.t_end
    span = t1 - t0
    imp = raw.ev_kind <= 1
    win = raw.ev_t >= t0
    tool = imp & win & (raw.ev_pair == 1)
    horn = imp & win & (raw.ev_pair == 0)
    n_tool = int(tool.sum())
    rate = n_tool / span
    iv = np.diff(raw.ev_t[tool])
    if iv.size:
        # intervals span decades (chatter at microseconds, flights at milliseconds): log bins
        pos = iv[iv > 0]
        if pos.size and pos.max() > 10 * pos.min():
            edges = np.geomspace(pos.min(), pos.max(), params.output.histogram_bins + 1)
            counts, edges = np.histogram(pos, bins=edges)
        else:
            counts, edges = np.histogram(iv, bins=params.output.histogram_bins)
        iv_mean = float(iv.mean())
        cv = float(iv.std() / iv.mean()) if iv.mean() > 0 else math.nan
    else:
        counts, edges, iv_mean, cv = np.zeros(0, np.int64), np.zeros(0), math.nan, math.nan
    e_hit, w_hit = hit_energies(mdl.m_b, raw.ev_vb[tool], raw.ev_dke[tool])
    p_hit = float(raw.ev_P[tool].mean()) if n_tool else math.nan
    power = float(acc[1] - raw.acc_settle[1]) / span
    sel = raw.t >= t0
    ts, X = raw.t, raw.X
    amp, freq = equivalent_sinusoid(ts[sel], X[sel, IZB])
    vbody = float((raw.x_end[IX] - raw.x_settle[IX]) / span)
    tip = X[:, IX] + mdl.U * X[:, IS] + X[:, IP]
    if n_tool == 0:
        warnings.append("no free-mass/tool impacts in the statistics window")
    return Result(
        method=method, horn_model="compliant" if mdl.compliant else "rigid",
        drive_frequency_hz=mdl.omega / (2 * math.pi), drive_amplitude_m=mdl.U,
        t_end_s=params.t_end, settle_s=params.settle,
        t_s=ts, z_tool_m=X[:, IZB].copy(), z_free_mass_m=X[:, IZF].copy(),
        z_body_m=X[:, IX].copy(), z_horn_tip_m=tip, v_tool_m_per_s=X[:, IVB].copy(),
        event_t_s=raw.ev_t, event_pair=raw.ev_pair, event_kind=raw.ev_kind,
        event_v_rel_m_per_s=raw.ev_v, event_impulse_n_s=raw.ev_P,
        event_energy_lost_j=raw.ev_loss, event_tool_dke_j=raw.ev_dke,
        event_tool_v_after_m_per_s=raw.ev_vb,
        energy_drive_j=e_drive, work_preload_j=w_pre, work_gravity_j=w_g,
        loss_horn_j=float(acc[3]), loss_tool_j=float(acc[4]),
        loss_stops_j=float(acc[5] + acc[6]), work_rock_j=float(acc[1]),
        loss_horn_damping_j=float(acc[2]), delta_mech_energy_j=dE,
        ledger_residual_j=float(resid),
        impact_rate_hz=rate, horn_impact_rate_hz=int(horn.sum()) / span,
        interval_mean_s=iv_mean, interval_cv=cv, interval_hist_edges_s=edges,
        interval_hist_counts=counts, energy_per_hit_j=e_hit, tool_work_per_hit_j=w_hit,
        impulse_per_hit_n_s=p_hit,
        power_w=power, tool_amplitude_m=amp, tool_frequency_hz=freq,
        body_mean_velocity_m_per_s=vbody, n_steps=raw.n_steps, warnings=tuple(warnings))


def solve(params: Params, *, progress=None, drive: HornDrive | None = None) -> Result:
    """Run the impact stage with ``params.method`` (``event`` | ``penalty`` | ``ivp``)."""
    mdl = build_model(params, drive)
    if params.method == "event":
        raw = run_event(params, mdl, progress)
    elif params.method == "penalty":
        from .penalty import run_penalty
        raw = run_penalty(params, mdl, progress)
    else:
        from .ivp import run_ivp
        raw = run_ivp(params, mdl, progress)
    return finish(params, mdl, raw, params.method)
