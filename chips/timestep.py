"""Stable time step: the Rayleigh and Hertz limits, the smaller of the two wins.

Rayleigh limit (time for a Rayleigh wave to cross a particle; Li, Xu & Thornton 2005, Powder
Technol. 160:219, eq. 1; the formula of the LIGGGHTS deck):

    T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766)

taken for the SMALLEST particle of each material (T_R grows with R) - the minimum over materials.

Hertz limit (contact duration of an elastic Hertz impact at relative speed v; Johnson 1985,
Contact Mechanics, eq. 11.24):

    t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5)

taken for the STIFFEST pair (the shortest t_c over every particle-particle and particle-wall
pair that can occur, each built from the smallest particles), and resolved by
`hertz_steps_per_contact` steps: dt_H = t_c / n. The limit is min(T_R, dt_H) - never the max
(a known LIGGGHTS/EDEM user pitfall). `check_dt` refuses a larger dt unless `unsafe` is set.
"""
from __future__ import annotations

import numpy as np
from scipy.special import beta as beta_fn

from .materials import P_ESTAR

# t_c = 2 (delta*/v) int_0^1 (1 - x^2.5)^-1/2 dx with delta* = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5);
# the integral is B(2/5, 1/2) / 2.5 = 1.4716 (Johnson 1985 eq. 11.24)
HERTZ_TC_PREFACTOR = 2.0 * (beta_fn(0.4, 0.5) / 2.5) * (15.0 / 16.0) ** 0.4


def rayleigh_time(radius: float, density: float, shear_modulus: float, poisson: float) -> float:
    """T_R (module docstring)."""
    return np.pi * radius * np.sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766)


def hertz_contact_time(m_eff: float, r_eff: float, e_star: float, v: float) -> float:
    """Elastic Hertz contact duration t_c (module docstring)."""
    return HERTZ_TC_PREFACTOR * (m_eff ** 2 / (r_eff * e_star ** 2 * v)) ** 0.2


def time_step_limits(radius: np.ndarray, mass: np.ndarray, material: np.ndarray,
                     materials: list, pair_tab: np.ndarray, wall_materials: list[int],
                     impact_velocity: float, hertz_steps_per_contact: float) -> dict:
    """Rayleigh and Hertz limits of a particle set and its walls.

    Returns {"rayleigh_dt_s", "hertz_dt_s", "limit_dt_s", "hertz_contact_s"}."""
    t_r = np.inf
    t_c = np.inf
    smallest = {}
    for mi in np.unique(material):
        sel = material == mi
        k = np.argmin(np.where(sel, radius, np.inf))
        smallest[int(mi)] = (float(radius[k]), float(mass[k]))
        mat = materials[int(mi)]
        t_r = min(t_r, rayleigh_time(radius[k], mat.density, mat.shear_modulus, mat.poisson_ratio))
    keys = sorted(smallest)
    for a in keys:
        ra, ma = smallest[a]
        for b in keys:
            rb, mb = smallest[b]
            es = pair_tab[a, b, P_ESTAR]
            t_c = min(t_c, hertz_contact_time(ma * mb / (ma + mb), ra * rb / (ra + rb), es,
                                              impact_velocity))
        for w in set(wall_materials):
            es = pair_tab[a, w, P_ESTAR]
            t_c = min(t_c, hertz_contact_time(ma, ra, es, impact_velocity))
    dt_h = t_c / hertz_steps_per_contact
    return {"rayleigh_dt_s": float(t_r), "hertz_dt_s": float(dt_h),
            "hertz_contact_s": float(t_c), "limit_dt_s": float(min(t_r, dt_h))}


def check_dt(dt: float, limits: dict, unsafe: bool) -> list[str]:
    """Refuse dt above the stability limit (ValueError printing the limits) unless `unsafe`;
    with `unsafe`, return a warning instead."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt} s: must be finite and > 0")
    lim = limits["limit_dt_s"]
    if dt <= lim * (1.0 + 1e-12):
        return []
    msg = (f"dt = {dt:.4g} s exceeds the stable limit {lim:.4g} s = min(Rayleigh "
           f"{limits['rayleigh_dt_s']:.4g} s, Hertz t_c/n {limits['hertz_dt_s']:.4g} s)")
    if not unsafe:
        raise ValueError(msg + "; allowed: dt <= limit (set unsafe_dt = true / --unsafe-dt to "
                         "run anyway under the energy watchdog)")
    return [msg + " (unsafe_dt: running under the watchdog)"]
