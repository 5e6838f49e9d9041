"""``averaged`` friction drive: cycle-averaged torque T(Omega) of a tip ellipse on a rotor.

Model (the contact model of standing/travelling-wave ultrasonic motors: Wallaschek, "Piezoelectric
ultrasonic motors", J. Intell. Mater. Syst. Struct. 6, 71, 1995; Hagood & McFarland, "Modeling of a
piezoelectric rotary ultrasonic motor", IEEE TUFFC 42, 210, 1995; Zhu, "Contact analysis and
mathematical modeling of traveling wave ultrasonic motors", IEEE TUFFC 51, 668, 2004), reduced to a
single drive tip:

* tip motion, theta = w t + phi_n (phi_n: phase of the normal motion):
  u_n = A_n cos(theta),  u_t = A_t cos(theta + phi),  phi = phi_t - phi_n (``tip_phase_rad``).
  Tangential velocity v_t = A_t w cos(theta - delta) with delta = -phi - pi/2; the ideal drive
  phi = -90 deg puts the fastest forward tangential motion at the deepest indentation (delta = 0).
* the rotor surface stays at the axial offset h (rotor axial inertia >> 1/w^2 k_c: it does not
  follow the 20 kHz motion), so the friction layer (stiffness k_c) carries
  N(theta) = k_c (A_n cos(theta) - h)_+ ; contact for |theta| < theta_a, h = A_n cos(theta_a).
* preload balance (cycle mean of N equals the spring preload N_p):
  (k_c A_n / pi) (sin theta_a - theta_a cos theta_a) = N_p ;
  if N_p >= k_c A_n the tip never lifts off: theta_a = pi, h = -N_p / k_c.
* Coulomb friction, tangential force on the rotor mu N sign(v_t - Omega R); it drives where the
  tip outruns the rotor surface, |theta - delta| < theta_b, cos(theta_b) = Omega R / (A_t w).
* cycle average with F(a, b) = int_a^b N dtheta = k_c [A_n (sin b - sin a) - h (b - a)]:

      T(Omega) = (mu R / 2 pi) [ 2 F(C cap D) - F(C) ] = mu R [ F(C cap D) / pi - N_p ],

  C = [-theta_a, theta_a] (contact), D = (delta - theta_b, delta + theta_b) (drive arc, mod 2 pi).

Consequences (delta = 0, theta_a <= 90 deg):
* stall torque T(0) = mu N_p R (the whole contact drives);
* plateau T = mu N_p R for Omega R <= A_t w cos(theta_a) (theta_b >= theta_a);
* no-load speed Omega_0 = (A_t w / R) cos(theta_0) with the stick angle theta_0 balancing drive and
  brake, 2 F(0, theta_0) = F(0, theta_a) (without bearing damping). Note: the issue text writes
  Omega_0 = (A_t w / R) cos(theta_a); in this Coulomb model that speed is the END OF THE PLATEAU,
  and the torque only falls to zero at theta_b = theta_0 < theta_a (see docs/rotary.md).
* for theta_a > 90 deg part of the contact runs backward already at Omega = 0: T(0) < mu N_p R.

The contact power (friction force times tip velocity, cycle mean) uses
int N cos(theta - delta) dtheta = k_c [A_n/2 (sin(2 theta - delta)/2 + theta cos delta)
- h sin(theta - delta)] over the same arcs.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


def contact_half_angle(preload, contact_stiffness, normal_amplitude):
    """Contact half-angle theta_a (rad) and rotor offset h (m) from the preload balance."""
    kA = contact_stiffness * normal_amplitude
    if normal_amplitude <= 0.0 or preload >= kA:
        return math.pi, -preload / contact_stiffness
    target = math.pi * preload / kA
    g = lambda th: math.sin(th) - th * math.cos(th) - target   # noqa: E731  g' = th sin th > 0
    th = brentq(g, 1e-12, math.pi, xtol=1e-15, rtol=1e-15)
    return th, normal_amplitude * math.cos(th)


def _arc_integrals(lo, hi, An, h, kc, delta):
    """(int N, int N cos(theta - delta)) over [lo, hi] (arrays; zero where hi <= lo)."""
    ok = hi > lo
    lo = np.where(ok, lo, 0.0)
    hi = np.where(ok, hi, 0.0)
    f = kc * (An * (np.sin(hi) - np.sin(lo)) - h * (hi - lo))
    prim = lambda th: (An / 2.0 * (np.sin(2 * th - delta) / 2.0 + th * math.cos(delta))  # noqa
                       - h * np.sin(th - delta))
    g = kc * (prim(hi) - prim(lo))
    return f, g


def drive_state(omega, *, frequency_hz, An, At, phase_rad, preload, contact_stiffness, mu,
                radius):
    """Cycle-averaged friction torque T (N m) and contact power P (W) at rotor speeds ``omega``.

    ``omega`` rad/s (array or float). Closed form of the module docstring.
    """
    om = np.atleast_1d(np.asarray(omega, dtype=float))
    w = 2.0 * math.pi * frequency_hz
    th_a, h = contact_half_angle(preload, contact_stiffness, An)
    delta = -phase_rad - math.pi / 2.0
    delta = (delta + math.pi) % (2 * math.pi) - math.pi
    c = om * radius / (At * w) if At > 0 else np.sign(om) * np.inf
    th_b = np.arccos(np.clip(c, -1.0, 1.0))
    fd = np.zeros_like(om)
    gd = np.zeros_like(om)
    for k in (-1, 0, 1):
        lo = np.maximum(-th_a, delta - th_b + 2 * math.pi * k)
        hi = np.minimum(th_a, delta + th_b + 2 * math.pi * k)
        f, g = _arc_integrals(lo, hi, An, h, contact_stiffness, delta)
        fd += f
        gd += g
    fc, gc = _arc_integrals(np.array([-th_a]), np.array([th_a]), An, h, contact_stiffness, delta)
    torque = mu * radius * (2.0 * fd - fc) / (2.0 * math.pi)
    power = mu * At * w * (2.0 * gd - gc) / (2.0 * math.pi)
    return torque, power


def instantaneous_friction_torque(t, omega, *, frequency_hz, An, At, phi_n, phi_t, h,
                                  contact_stiffness, mu, radius):
    """Friction torque on the rotor at time ``t`` (s) for a rotor at constant speed ``omega``.

    N = k_c (A_n cos(w t + phi_n) - h)_+, v_t = -A_t w sin(w t + phi_t),
    torque = mu N R sign(v_t - omega R). Used by the tests to check the closed form.
    """
    w = 2.0 * math.pi * frequency_hz
    N = contact_stiffness * np.maximum(An * np.cos(w * t + phi_n) - h, 0.0)
    vt = -At * w * np.sin(w * t + phi_t)
    return mu * radius * N * np.sign(vt - omega * radius)


def speed_at_torque(torque_fn, load_torque, omega_max):
    """Rotor speed >= 0 where torque_fn(Omega) = load_torque (torque_fn non-increasing).

    Returns (omega, stalled). A passive load (it resists motion, it never drives the rotor
    backward) above torque_fn(0) stalls the rotor: omega = 0, stalled = True.
    """
    t0 = float(torque_fn(0.0)) - load_torque
    if t0 <= 0.0:
        return 0.0, True
    g = lambda om: float(torque_fn(om)) - load_torque   # noqa: E731
    if g(omega_max) > 0.0:
        return omega_max, False
    return brentq(g, 0.0, omega_max, xtol=1e-12, rtol=1e-13), False
