"""``event`` method driver: exact flights between events, Newton impacts (numba kernel in
``impact._event_kernel``, the impact solve in ``impact.lcp``); chunked run with progress and a
growing event buffer."""
from __future__ import annotations

import math

import numpy as np

from .model import NSLOT, NX, S_RECLOSE, Model, gap_rows, mode_index, step_h0, tables
from .params import Params
from .raw import Raw


def run_event(params: Params, mdl: Model, progress=None, initial=None) -> Raw:
    """``initial`` = (x, hs, ts, stop, rock) overrides the model's initial state (tests)."""
    from . import _event_kernel as ek      # numba loads with the first event run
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
            m = mode_index(*(int(f) for f in ist[:4]))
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
               ev_loss=evs[5][:nev].copy(), ev_dke=evs[6][:nev].copy(), ev_vb=evs[7][:nev].copy(),
               x0=x0, x_end=x.copy(),
               acc=acc.copy(), acc_settle=acc_settle, x_settle=x_settle,
               n_steps=int(ist[9]), warnings=warnings)
