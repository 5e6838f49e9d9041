"""numba kernel of the time-resolved friction drive (plain arrays and floats in, arrays out).

One step of length dt at t_{k+1} (tip kinematics of rotary/friction_averaged.py):

    N     = k_c max(A_n cos(w t + phi_n) - h, 0)
    v_tip = -A_t w sin(w t + phi_t)
    Omega* = Omega (1 - dt c_b / J)                        (bearing damping)
    implicit (Moreau-type): the tangential force needed to make the rotor surface move with the
        tip, F_req = J (v_tip / R - Omega*) / (R dt); if |F_req| <= mu N the rotor sticks
        (Omega = v_tip / R), else it slips with F = mu N sign(F_req);
    explicit: F = mu N sign(v_tip - Omega R)   (chatters where the rotor could stick);
    Omega += F R dt / J;
    passive load: Omega = sign(Omega) max(|Omega| - T_L dt / J, 0)   (dry-friction-like load:
        resists motion, holds a stalled rotor at rest, never drives it backward).

Outputs per drive cycle: mean speed, and the count of sign changes of the slip velocity
v_tip - Omega R between consecutive in-contact steps (2 per cycle in regular slip; more is
chattering).
"""
from __future__ import annotations

import math

import numpy as np

from ._jit import njit


@njit(cache=True)
def stick_slip_run(n_cycles, steps_per_cycle, w, An, phi_n, At, phi_t, h, kc, mu, R, J, cb,
                   TL, omega0, explicit, k0, sign0):
    """Integrate the rotor from omega0 (step index k0) over n_cycles.

    Returns (cycle_mean_omega, flips, stick_steps, omega_end, last_slip_sign) per cycle.
    """
    dt = 2.0 * math.pi / w / steps_per_cycle
    cyc_mean = np.zeros(n_cycles)
    flips = np.zeros(n_cycles)
    stick = np.zeros(n_cycles)
    om = omega0
    last_sign = sign0
    k = k0
    damp = 1.0 - dt * cb / J
    dload = TL * dt / J
    for c in range(n_cycles):
        acc = 0.0
        nfl = 0.0
        nst = 0.0
        for s in range(steps_per_cycle):
            k += 1
            t = (k - 0.5) * dt
            N = kc * (An * math.cos(w * t + phi_n) - h)
            v_tip = -At * w * math.sin(w * t + phi_t)
            om = om * damp
            if N > 0.0:
                if explicit:
                    rel = v_tip - om * R
                    sgn = 1.0 if rel > 0.0 else (-1.0 if rel < 0.0 else 0.0)
                    om += sgn * mu * N * R * dt / J
                else:
                    freq = J * (v_tip / R - om) / (R * dt)
                    if abs(freq) <= mu * N:
                        om = v_tip / R
                        nst += 1.0
                        sgn = 0.0
                    else:
                        sgn = 1.0 if freq > 0.0 else -1.0
                        om += sgn * mu * N * R * dt / J
                if sgn != 0.0:
                    if last_sign != 0.0 and sgn != last_sign:
                        nfl += 1.0
                    last_sign = sgn
            if om > dload:
                om -= dload
            elif om < -dload:
                om += dload
            else:
                om = 0.0
            acc += om
        cyc_mean[c] = acc / steps_per_cycle
        flips[c] = nfl
        stick[c] = nst
    return cyc_mean, flips, stick, om, last_sign
