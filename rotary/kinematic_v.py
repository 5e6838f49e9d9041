"""``kinematic`` fidelity: rigid-link V, leg extensions -> tip ellipse.

Legs 1 and 2 at +-alpha from the axis n, unit vectors root -> tip e_1 = (sin a, cos a),
e_2 = (-sin a, cos a) in (t, n) (rotary/geometry.py). With rigid links of extension u_1, u_2
and small motion, the tip displacement d satisfies d . e_i = u_i:

    d_t sin a + d_n cos a = u_1,   -d_t sin a + d_n cos a = u_2
    => d_t = (u_1 - u_2) / (2 sin a),   d_n = (u_1 + u_2) / (2 cos a)

Base motion -> leg extensions (the kinematic model's assumption; the beam and fe3d fidelities
compute it instead): the base drive U_b cos(w t + phi_b) extends leg 2 in phase and leg 1 with the
lag psi, both with the amplitude U = g U_b (g = ``leg_gain``):

    u_2 = U cos(theta),  u_1 = U cos(theta - psi),  theta = w t + phi_b.

Then u_1 + u_2 = 2 U cos(psi/2) cos(theta - psi/2) and
u_1 - u_2 = 2 U sin(psi/2) sin(theta - psi/2), so

    A_t = U |sin(psi/2)| / sin a,   A_n = U |cos(psi/2)| / cos a,
    phase(t) - phase(n) = -90 deg  (for 0 < psi < 180 deg; +90 deg for negative psi).

For psi = 90 deg: A_t = U / (sqrt 2 sin a), A_n = U / (sqrt 2 cos a), a quarter period apart,
the ideal forward drive (fastest forward tangential motion at the deepest indentation).
"""
from __future__ import annotations

import numpy as np


def kinematic_tip(U, half_angle_rad, psi_rad, base_phase_rad=0.0):
    """Complex tip amplitudes (d_t, d_n) (m) of the rigid-link V; see the module docstring."""
    u2 = U * np.exp(1j * base_phase_rad)
    u1 = U * np.exp(1j * (base_phase_rad - psi_rad))
    d_t = (u1 - u2) / (2.0 * np.sin(half_angle_rad))
    d_n = (u1 + u2) / (2.0 * np.cos(half_angle_rad))
    return complex(d_t), complex(d_n)
