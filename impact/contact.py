"""Compliant normal contact laws of the ``penalty`` method: damping fit and contact duration.

In units m* = k = v_in = 1 (length (m* v^2 / k)^0.4, time (m*/k)^0.4 v^-0.2) one contact is
x'' = -x^1.5 (1 + c x')            (Hunt & Crossley 1975, chi = c / v_in)
x'' = -x^1.5 - beta x^0.25 x'      (Tsuji et al. 1992, LIGGGHTS 'hertz')
with the force clamped at >= 0.  Its restitution e = -x'(exit) depends on c (beta) only, so
one root-find per e gives the exact damping factor (closed-form approximations such as
Lankarani-Nikravesh 1990 are accurate only near e = 1).  The elastic duration is
t_c = 3.2145 (m*/k)^0.4 v^-0.2 (Johnson, Contact Mechanics, 1985, s11.4 with
delta_max = (5 m* v^2 / (4 k))^0.4 and t_c = 2.94 delta_max / v).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

LAWS = ("hunt-crossley", "hertz")


def _single(c: float, law: str) -> tuple[float, float]:
    """(restitution, dimensionless duration) of one contact with damping factor c."""
    def rhs(t, y):
        x, v = y
        if x <= 0:
            return [v, 0.0]
        el = x ** 1.5
        dp = el * c * v if law == "hunt-crossley" else c * x ** 0.25 * v
        f = max(el + dp, 0.0)
        return [v, -f]

    def out(t, y):
        return y[0]
    out.terminal = True
    out.direction = -1
    sol = solve_ivp(rhs, (0.0, 100.0), [1e-12, 1.0], events=out, rtol=1e-11, atol=1e-14,
                    method="DOP853", max_step=0.05)
    if not sol.t_events[0].size:
        return 0.0, np.inf
    return float(-sol.y_events[0][0][1]), float(sol.t_events[0][0])


@lru_cache(maxsize=64)
def fit_damping(e: float, law: str) -> tuple[float, float]:
    """(damping factor, dimensionless contact duration) giving restitution e."""
    if law not in LAWS:
        raise ValueError(f"penalty.contact_law = {law!r}: unknown; allowed: {', '.join(LAWS)}")
    if not 0.0 <= e <= 1.0:
        raise ValueError(f"restitution = {e}: out of range; allowed: 0 <= e <= 1")
    if e >= 1.0:
        return 0.0, _single(0.0, law)[1]
    e = max(e, 1e-3)
    hi = 1.0
    while _single(hi, law)[0] > e:
        hi *= 4.0
        if hi > 1e8:
            break
    c = brentq(lambda c: _single(c, law)[0] - e, 0.0, hi, xtol=1e-13, rtol=1e-12)
    return float(c), _single(c, law)[1]


def contact_duration(m_star: float, k: float, v: float, tau: float = 3.2145) -> float:
    """Hertz contact duration tau (m*/k)^0.4 v^-0.2 (tau = 3.2145 elastic, else from the fit)."""
    return tau * (m_star / k) ** 0.4 * v ** -0.2
