"""Bonded agglomerates (Potyondy & Cundall 2004 parallel bonds): the bond properties
(`BondParams`), the per-bond table, the three-sphere agglomerate and the time-step limit.
The bond model and its kernel (`bond_forces`, state and table columns) are in
`chips.kernels.bonds`.

Time step: each bond is a set of springs k_n = kn_bar A, k_s = ks_bar A (translation) and
kn_bar I, ks_bar J (rotation); `bond_critical_dt` returns 2/omega_max of the stiffest one on
the pair's reduced mass/inertia (central-difference stability limit of one bond), to be
combined (min) with the contact limits.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rpud.fields import check, param

from .kernels.bonds import B_KN, B_KS, B_RBAR, B_SIGC, B_TAUC, N_BPAR, N_STATE


@dataclass(frozen=True)
class BondParams:
    """Parallel-bond properties (DESIGN.md s6); bounds checked by `rpud.fields.check`."""

    normal_stiffness: float = param(1e9, "N/m^3", "normal stiffness per area kn_bar",
                                    "DESIGN.md s6", gt=0.0, le=1e18)
    shear_stiffness: float = param(1e9, "N/m^3", "shear stiffness per area ks_bar",
                                   "DESIGN.md s6", gt=0.0, le=1e18)
    normal_strength: float = param(1e5, "Pa", "critical normal (tensile) stress sigma_c",
                                   "DESIGN.md s6", gt=0.0, le=1e10)
    shear_strength: float = param(1e5, "Pa", "critical shear stress tau_c", "DESIGN.md s6",
                                  gt=0.0, le=1e10)
    scale: float = param(0.8, "1", "bonded-disk radius / smaller sphere radius (lambda)",
                         "DESIGN.md s6", gt=0.0, le=1.0)

    def __post_init__(self):
        check(self)


def bond_table(bi, bj, radius, params: BondParams) -> np.ndarray:
    """Per-bond parameter array (n_bonds, N_BPAR) for the pairs (bi[k], bj[k])."""
    bi = np.asarray(bi, dtype=np.int64)
    bj = np.asarray(bj, dtype=np.int64)
    radius = np.asarray(radius, dtype=float)
    if bi.shape != bj.shape or bi.ndim != 1:
        raise ValueError(f"bonds: bi, bj must be 1-D of equal length, got {bi.shape}, {bj.shape}")
    if np.any(bi == bj):
        raise ValueError("bonds: a sphere cannot be bonded to itself")
    n = radius.shape[0]
    if bi.size and (bi.min() < 0 or bj.min() < 0 or bi.max() >= n or bj.max() >= n):
        raise ValueError(f"bonds: sphere index out of range [0, {n - 1}]")
    tab = np.empty((bi.size, N_BPAR))
    tab[:, B_KN] = params.normal_stiffness
    tab[:, B_KS] = params.shear_stiffness
    tab[:, B_SIGC] = params.normal_strength
    tab[:, B_TAUC] = params.shear_strength
    tab[:, B_RBAR] = params.scale * np.minimum(radius[bi], radius[bj])
    return tab


def new_state(n_bonds: int):
    """Zero load and intact flags for n_bonds bonds formed in the current configuration."""
    return np.zeros((n_bonds, N_STATE)), np.zeros(n_bonds, dtype=np.uint8)


@dataclass(frozen=True)
class Agglomerate:
    """A bonded three-sphere chip: touching equal spheres, each its own body."""

    offsets: np.ndarray   # (3, 3) sphere centres relative to the centre of mass (m)
    radii: np.ndarray     # (3,)
    masses: np.ndarray    # (3,)
    inertia: np.ndarray   # (3,) scalar moment of inertia of each sphere, 2/5 m R^2
    bi: np.ndarray        # (nb,) int64, local sphere indices
    bj: np.ndarray
    table: np.ndarray     # (nb, N_BPAR)


def bonded_agglomerate(d_eq: float, shape: str, params: BondParams,
                       density: float = 2900.0) -> Agglomerate:
    """Three TOUCHING equal spheres (spacing 2R, so the Hertz contact of a bonded pair starts
    unloaded and the total volume is exactly pi d_eq^3 / 6: R = d_eq / (2 3^(1/3))), bonded
    (0,1), (1,2) for "line" and additionally (0,2) for "triangle"."""
    from .clumps import shape_centres

    if not (np.isfinite(d_eq) and d_eq > 0.0):
        raise ValueError(f"d_eq = {d_eq} m: must be finite and > 0")
    if not (np.isfinite(density) and density > 0.0):
        raise ValueError(f"density = {density} kg/m^3: must be finite and > 0")
    r = 0.5 * d_eq / 3.0 ** (1.0 / 3.0)
    c = shape_centres(shape, r, 2.0)
    c = c - c.mean(0)
    bi = np.array([0, 1] + ([0] if shape == "triangle" else []), dtype=np.int64)
    bj = np.array([1, 2] + ([2] if shape == "triangle" else []), dtype=np.int64)
    radii = np.full(3, r)
    m = density * 4.0 / 3.0 * math.pi * r ** 3
    return Agglomerate(c, radii, np.full(3, m), np.full(3, 0.4 * m * r * r), bi, bj,
                       bond_table(bi, bj, radii, params))


def broken_count(broken) -> int:
    """Number of broken bonds (the output 'broken bonds over time' samples this)."""
    return int(np.count_nonzero(broken))


def bond_critical_dt(mass, inertia, bi, bj, tab) -> float:
    """Smallest 2/omega over every bond and its four springs (module docstring): omega^2 =
    k / m_red with m_red = m_i m_j/(m_i + m_j) (translation) or I_red (rotation), inertia the
    scalar moment of inertia of each sphere. inf without bonds."""
    if len(bi) == 0:
        return math.inf
    m = np.asarray(mass, float)
    ii = np.asarray(inertia, float)
    bi = np.asarray(bi)
    bj = np.asarray(bj)
    mred = m[bi] * m[bj] / (m[bi] + m[bj])
    ired = ii[bi] * ii[bj] / (ii[bi] + ii[bj])
    rb = tab[:, B_RBAR]
    area = np.pi * rb ** 2
    ib = 0.25 * np.pi * rb ** 4
    k_t = np.maximum(tab[:, B_KN], tab[:, B_KS]) * area
    k_r = np.maximum(tab[:, B_KN] * ib, tab[:, B_KS] * 2.0 * ib)
    w2 = np.maximum(k_t / mred, k_r / ired)
    return float(2.0 / np.sqrt(w2.max()))
