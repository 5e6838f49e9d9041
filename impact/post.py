"""Post-processing of the impact stage: a method's :class:`impact.raw.Raw` -> :class:`Result`
(energy ledger, statistics window, impact rate, intervals, energy per hit, power)."""
from __future__ import annotations

import math

import numpy as np

from .model import IX, IZB, IP, IVB, IZF, IS, Model
from .params import Params
from .raw import Raw
from .result import Result, equivalent_sinusoid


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
