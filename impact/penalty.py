"""``penalty`` method driver: contact-law fit, time-step check, chunked numba run."""
from __future__ import annotations

import math

import numpy as np

from .contact import contact_duration, fit_damping
from .model import NX, Model
from .params import Params
from .raw import Raw


def pair_masses(mdl: Model) -> np.ndarray:
    """Reduced masses m* of horn/free mass, free mass/tool, and the two stops."""
    M_tip = 1.0 / (1.0 / mdl.M_T + 1.0 / mdl.m_h) if mdl.compliant else mdl.M_T
    red = lambda a, b: a * b / (a + b)  # noqa: E731
    return np.array([red(mdl.m_f, M_tip), red(mdl.m_f, mdl.m_b), red(mdl.m_b, mdl.M_T),
                     red(mdl.m_b, mdl.M_T)])


def dt_limit(params: Params, mdl: Model) -> tuple[float, str]:
    """Largest admissible step and what sets it (contact duration / steps_per_contact)."""
    pen = params.penalty
    n = pen.steps_per_contact
    ms = pair_masses(mdl)
    es = mdl.restitutions
    cands = []
    for q, name in enumerate(("horn/free-mass", "free-mass/tool", "stop", "stop")):
        _, tau = fit_damping(float(es[q]), pen.contact_law)
        tc = contact_duration(ms[q], pen.stiffness, pen.max_impact_speed, tau)
        cands.append((tc / n, f"{name} contact duration {tc:.3g} s (m* = {ms[q]:.3g} kg, "
                               f"v = {pen.max_impact_speed} m/s) / {n}"))
    t_rock = math.pi * math.sqrt(mdl.m_b / mdl.k_r)
    cands.append((t_rock / n, f"rock contact duration {t_rock:.3g} s / {n}"))
    if mdl.omega > 0:
        cands.append((2 * math.pi / mdl.omega / n, f"drive period / {n}"))
    if mdl.compliant:
        cands.append((2 * math.pi * math.sqrt(mdl.m_h / mdl.k_h) / n, f"horn-mode period / {n}"))
    return min(cands)


def run_penalty(params: Params, mdl: Model, progress=None):
    from . import _penalty_kernel as pk
    pen = params.penalty
    lim, why = dt_limit(params, mdl)
    if pen.dt > lim:
        raise ValueError(f"penalty.dt = {pen.dt:g} s: above the stability/accuracy limit "
                         f"{lim:.4g} s ({why}); allowed: penalty.dt <= {lim:.4g} s")
    law = 0 if pen.contact_law == "hunt-crossley" else 1
    ms = pair_masses(mdl)
    par = np.zeros(32)
    par[:20] = [mdl.M_T, mdl.m_f, mdl.m_b, mdl.m_h, mdl.k_h, mdl.c_h, float(mdl.compliant),
                mdl.U, mdl.omega, mdl.phase, mdl.F_p, mdl.k_p, mdl.g, mdl.k_s, mdl.r0,
                mdl.r_min, mdl.r_max, mdl.z_R, mdl.k_r, mdl.c_r]
    par[20], par[21] = pen.stiffness, law
    for q, e in enumerate(mdl.restitutions):
        par[22 + q] = fit_damping(float(e), pen.contact_law)[0]
    par[26:30] = ms
    par[30], par[31] = pen.max_impact_speed, pen.steps_per_contact
    dt = pen.dt
    out_every = max(1, int(round(params.output.interval / dt)))
    n_total = int(math.ceil(params.t_end / dt))
    nout = n_total // out_every + 1
    x, mode = mdl.initial_state()
    x0 = x.copy()
    traj = np.zeros((nout, NX))
    tout = np.zeros(nout)
    traj[0] = x
    ist = np.zeros(5, dtype=np.int64)
    ist[0] = 1
    ist[2] = mode // 12
    cst = np.zeros((4, 7))
    acc = np.zeros(10)
    cap = 4096
    ev = [np.zeros(cap), np.zeros(cap, np.int64), np.zeros(cap), np.zeros(cap), np.zeros(cap),
          np.zeros(cap), np.zeros(cap)]
    n_settle = int(round(params.settle / dt))
    chunks = sorted(set([n_settle] + [n_total * k // 10 for k in range(1, 11)]))
    done = 0
    t = 0.0
    acc_settle, x_settle = None, None
    for c in chunks:
        while done < c:
            n = c - done
            nev0 = int(ist[1])
            t = pk.run_penalty(par, x, done * dt, dt, n, out_every, traj, tout, cst, *ev, ist,
                               acc)
            done = c
            if ist[1] > ev[0].size:          # buffer overflow: events were counted, not stored
                raise RuntimeError("penalty event buffer overflow")  # pragma: no cover
            if ist[1] > 0.5 * ev[0].size:
                ev = [np.concatenate([a, np.zeros_like(a)]) for a in ev]
            del nev0
        if acc_settle is None and done >= n_settle:
            acc_settle, x_settle = acc.copy(), x.copy()
        if progress is not None:
            progress(done / n_total, f"impact penalty t = {t:.3g} s")
    nev = int(ist[1])
    warnings = []
    if ist[3] > 0:
        warnings.append(f"{int(ist[3])} contacts faster than penalty.max_impact_speed = "
                        f"{pen.max_impact_speed} m/s: the dt limit was computed for slower ones")
    if ist[4] > 0:
        warnings.append(f"{int(ist[4])} contacts resolved with fewer than "
                        f"{pen.steps_per_contact} steps")
    # energy stored in contacts still closed at the end (elastic part)
    extra = 0.0
    X, zf, zb, p = x[0], x[1], x[2], x[3]
    S = math.sin(mdl.omega * t + mdl.phase)
    for dl in (X + p + mdl.U * S - zf, zf - zb, X + mdl.r_min - zb, zb - X - mdl.r_max):
        if dl > 0:
            extra += 0.4 * pen.stiffness * dl ** 2.5
    accr = np.zeros(8)
    accr[:7] = acc[:7]
    accs = np.zeros(8)
    accs[:7] = acc_settle[:7]
    x[8] = S
    x[9] = math.cos(mdl.omega * t + mdl.phase)
    kind = np.zeros(nev, dtype=np.int64)
    return Raw(t=tout[:min(int(ist[0]), nout)], X=traj[:min(int(ist[0]), nout)],
               ev_t=ev[0][:nev].copy(), ev_pair=ev[1][:nev].copy(), ev_kind=kind,
               ev_v=ev[2][:nev].copy(), ev_P=ev[3][:nev].copy(), ev_loss=ev[4][:nev].copy(),
               ev_dke=ev[5][:nev].copy(), ev_vb=ev[6][:nev].copy(), x0=x0, x_end=x.copy(), acc=accr, acc_settle=accs,
               x_settle=x_settle, n_steps=n_total, extra_energy_j=extra, warnings=warnings)
