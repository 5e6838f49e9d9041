"""``time`` friction drive: time-resolved stick-slip of the rotor from rest to steady speed.

Orchestration above the numba kernel rotary/_kernels.py (which states the step). The rotor's
axial position is held at the preload-balance offset h of the averaged model (rotor axial
inertia large against the 20 kHz period), so the two methods differ only by the time
resolution of the friction: averaged = constant rotor speed within a cycle, time = speed
ripple, discrete stick/slip switching and the start-up transient.

Time-step limit: at least ``min_steps_per_contact`` steps inside one contact period
2 theta_a / w, else the contact is aliased (refused with the limit printed).
"""
from __future__ import annotations

import math

import numpy as np

from ._kernels import stick_slip_run
from .friction_averaged import contact_half_angle


def steps_per_cycle_limit(theta_a, min_steps_per_contact):
    """Smallest steps_per_cycle with >= min_steps_per_contact steps in one contact period."""
    return int(math.ceil(min_steps_per_contact * math.pi / theta_a - 1e-9))


def run_time(*, frequency_hz, An, At, phase_rad, preload, contact_stiffness, mu, radius,
             inertia, bearing_damping, load_torque, steps_per_cycle, t_end, average_cycles=100,
             explicit=False, min_steps_per_contact=4.0, check=True, progress=None,
             omega0=0.0, chunks=10):
    """Simulate from ``omega0`` to ``t_end``. Returns a dict of histories and figures.

    Keys: t_s (cycle ends), omega_rad_s (cycle-mean speed), steady_omega_rad_s, startup_time_s
    (first time the cycle-mean speed reaches 90 % of the steady speed; nan when stalled),
    flips_per_cycle (mean over the averaging window), stick_fraction (share of in-contact steps
    that stick), drift (relative change of the mean speed between the last two windows),
    dt_s, theta_a.
    """
    w = 2.0 * math.pi * frequency_hz
    theta_a, h = contact_half_angle(preload, contact_stiffness, An)
    if check:
        n_min = steps_per_cycle_limit(theta_a, min_steps_per_contact)
        if steps_per_cycle < n_min:
            raise ValueError(
                f"time.steps_per_cycle = {steps_per_cycle}: time step "
                f"{1.0 / (frequency_hz * steps_per_cycle):.3g} s leaves fewer than "
                f"{min_steps_per_contact:g} steps in one contact period "
                f"{2 * theta_a / w:.3g} s (contact half-angle {math.degrees(theta_a):.1f} deg); "
                f"allowed: >= {n_min} (dt <= {1.0 / (frequency_hz * n_min):.3g} s)")
    n_cycles = max(int(round(t_end * frequency_hz)), 1)
    phi_n = 0.0
    phi_t = phase_rad
    out = []
    flips = []
    stick = []
    om, sign = float(omega0), 0.0
    k0 = 0
    bounds = np.linspace(0, n_cycles, min(chunks, n_cycles) + 1).astype(int)
    for i in range(len(bounds) - 1):
        nc = int(bounds[i + 1] - bounds[i])
        if nc == 0:
            continue
        cm, fl, st, om, sign = stick_slip_run(
            nc, int(steps_per_cycle), w, An, phi_n, At, phi_t, h, contact_stiffness, mu, radius,
            inertia, bearing_damping, load_torque, om, bool(explicit), k0, sign)
        k0 += nc * int(steps_per_cycle)
        out.append(cm)
        flips.append(fl)
        stick.append(st)
        if progress is not None:
            progress(bounds[i + 1] / n_cycles, f"rotary time: {bounds[i + 1]}/{n_cycles} cycles")
    omega = np.concatenate(out)
    flips = np.concatenate(flips)
    stick = np.concatenate(stick)
    t = np.arange(1, n_cycles + 1) / frequency_hz
    na = min(average_cycles, n_cycles)
    steady = float(np.mean(omega[-na:]))
    prev = omega[-2 * na:-na] if n_cycles >= 2 * na else omega[: max(n_cycles - na, 1)]
    drift = (abs(steady - float(np.mean(prev))) / abs(steady)) if steady != 0 else 0.0
    if steady > 0.0:
        idx = np.nonzero(omega >= 0.9 * steady)[0]
        startup = float(t[idx[0]]) if idx.size else math.nan
    else:
        startup = math.nan
    contact_steps = steps_per_cycle * min(theta_a / math.pi, 1.0)
    return {"t_s": t, "omega_rad_s": omega, "steady_omega_rad_s": steady,
            "startup_time_s": startup, "flips_per_cycle": float(np.mean(flips[-na:])),
            "stick_fraction": float(np.mean(stick[-na:]) / max(contact_steps, 1e-300)),
            "drift": drift, "dt_s": 1.0 / (frequency_hz * steps_per_cycle), "theta_a": theta_a}
