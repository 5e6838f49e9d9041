"""Transport metrics: the removal fraction K_re(t), time-series decimation, velocity fields.

K_re (DESIGN.md s6): mass fraction of the INITIAL chip charge whose centre lies above the
discharge height z_d (world frame, default z_d = h_bed):

    K_re(t) = sum_i m_i [ z_i(t) > z_d ] / sum_i m_i

over every chip of the initial charge. A chip that has left the simulated domain keeps its
place in the sum: it counts as removed if it left ABOVE z_d (through the top of the borehole -
the discharge) and as not removed if it left below (e.g. through a leak or the hole bottom),
so the denominator never changes and mass is never lost from the balance. `DischargeLedger`
keeps, per chip, whether and where it left; a chip that left can never come back.

Decimation for summaries: `decimate(t, y, n_max)` keeps at most n_max samples at (nearly)
uniform spacing in t, always the first and the last (the final value K_re_final must be exact).

Velocity colouring: the axial velocity v_z (world frame) of each chip, the cylindrical
components (v_r, v_theta, v_z) about the tool axis (x = y = 0), a chip -> sphere broadcast
for the VTU frames, and a mass-weighted axial-velocity profile in z bins.
"""
from __future__ import annotations

import numpy as np


class DischargeLedger:
    """Per-chip record of leaving the domain (time and centre height at the moment it left).

    `mass` is the mass of every chip of the initial charge (fixed for the whole run)."""

    def __init__(self, mass, z_d: float):
        m = np.asarray(mass, dtype=float)
        if m.ndim != 1 or m.size == 0 or not np.all(np.isfinite(m) & (m > 0)):
            raise ValueError("mass: need a non-empty 1-D array of finite masses > 0")
        if not np.isfinite(z_d):
            raise ValueError(f"z_d = {z_d} m: must be finite")
        self.mass = m
        self.z_d = float(z_d)
        self.left = np.zeros(m.size, dtype=bool)
        self.t_left = np.full(m.size, np.nan)
        self.z_left = np.full(m.size, np.nan)

    @property
    def n_chips(self) -> int:
        return self.mass.size

    def record_exit(self, t: float, index, z_exit) -> None:
        """Chips `index` left the domain at time t with centre heights z_exit. Leaving twice is
        an error (a chip that left is gone for good)."""
        idx = np.atleast_1d(np.asarray(index, dtype=np.int64))
        z = np.broadcast_to(np.asarray(z_exit, dtype=float), idx.shape)
        if idx.size == 0:
            return
        if idx.min() < 0 or idx.max() >= self.n_chips:
            raise ValueError(f"index: chip index out of range [0, {self.n_chips - 1}]")
        if np.unique(idx).size != idx.size or np.any(self.left[idx]):
            raise ValueError("index: a chip cannot leave the domain twice")
        if not np.all(np.isfinite(z)):
            raise ValueError("z_exit: exit heights must be finite")
        self.left[idx] = True
        self.t_left[idx] = t
        self.z_left[idx] = z

    def k_re(self, z) -> float:
        """K_re from the current centre heights z (n_chips,) of the chips still in the domain
        (entries of chips that left are ignored and may be NaN)."""
        return k_re(z, self.mass, self.z_d, self.left, self.z_left)

    def mass_balance(self, in_domain) -> dict:
        """Mass in the domain, left above z_d, left below z_d; raises if a chip is both in
        the domain and recorded as left, or neither (mass would be double-counted or lost)."""
        inside = np.asarray(in_domain, dtype=bool)
        if inside.shape != self.left.shape:
            raise ValueError(f"in_domain: need shape {self.left.shape}, got {inside.shape}")
        if np.any(inside == self.left):
            bad = np.flatnonzero(inside == self.left)
            raise ValueError(f"mass balance: chips {bad[:10].tolist()} are both in the domain"
                             " and left, or neither")
        up = self.left & (self.z_left > self.z_d)
        return {"in_domain_kg": float(self.mass[inside].sum()),
                "left_above_kg": float(self.mass[up].sum()),
                "left_below_kg": float(self.mass[self.left & ~up].sum()),
                "total_kg": float(self.mass.sum())}


def k_re(z, mass, z_d: float, left=None, z_left=None) -> float:
    """K_re (module docstring). z: centre heights of all chips of the initial charge (entries
    of chips with left[i] are ignored); left/z_left: whether/where a chip left the domain."""
    z = np.asarray(z, dtype=float)
    m = np.asarray(mass, dtype=float)
    if z.shape != m.shape:
        raise ValueError(f"z: need shape {m.shape}, got {z.shape}")
    if left is None:
        left = np.zeros(m.shape, dtype=bool)
        z_left = np.full(m.shape, np.nan)
    left = np.asarray(left, dtype=bool)
    z_eff = np.where(left, np.asarray(z_left, dtype=float), z)
    if not np.all(np.isfinite(z_eff)):
        raise ValueError("z: heights of chips in the domain must be finite")
    return float(m[z_eff > z_d].sum() / m.sum())


def decimate(t, y, n_max: int):
    """(t, y) reduced to at most n_max samples nearest to a uniform grid in t; keeps the first
    and last samples. y may be (n,) or (n, k). Requires t non-decreasing."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y)
    if n_max < 2:
        raise ValueError(f"n_max = {n_max}: allowed: >= 2")
    if t.ndim != 1 or y.shape[0] != t.shape[0]:
        raise ValueError(f"t, y: need equal first dimensions, got {t.shape}, {y.shape}")
    if t.size and np.any(np.diff(t) < 0):
        raise ValueError("t: must be non-decreasing")
    if t.size <= n_max:
        return t.copy(), y.copy()
    grid = np.linspace(t[0], t[-1], n_max)
    idx = np.clip(np.searchsorted(t, grid), 1, t.size - 1)
    left_closer = (grid - t[idx - 1]) <= (t[idx] - grid)
    idx = np.where(left_closer, idx - 1, idx)
    idx[0], idx[-1] = 0, t.size - 1
    idx = np.unique(idx)
    return t[idx], y[idx]


def cylindrical_velocity(x, v):
    """(v_r, v_theta, v_z) of points x (n, 3) with velocities v (n, 3) about the z axis
    (v_theta positive counter-clockwise seen from +z; 0 on the axis itself)."""
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    r = np.hypot(x[:, 0], x[:, 1])
    safe = np.where(r > 0, r, 1.0)
    cx = np.where(r > 0, x[:, 0] / safe, 0.0)
    sy = np.where(r > 0, x[:, 1] / safe, 0.0)
    vr = v[:, 0] * cx + v[:, 1] * sy
    vt = -v[:, 0] * sy + v[:, 1] * cx
    return vr, vt, v[:, 2].copy()


def per_sphere(chip_values, owner):
    """Broadcast one value per chip to its spheres (owner[s] = chip of sphere s) for VTU."""
    return np.asarray(chip_values)[np.asarray(owner, dtype=np.int64)]


def axial_velocity_profile(z, vz, mass, edges):
    """Mass-weighted mean v_z in the z bins `edges` (NaN in empty bins) and the bin mass."""
    z = np.asarray(z, float)
    w = np.asarray(mass, float)
    m, _ = np.histogram(z, bins=edges, weights=w)
    mv, _ = np.histogram(z, bins=edges, weights=w * np.asarray(vz, float))
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(m > 0, mv / np.where(m > 0, m, 1.0), np.nan)
    return mean, m


def velocity_colours(values, vmin: float, vmax: float, cmap: str = "coolwarm"):
    """RGBA (n, 4) colours of `values` on [vmin, vmax] (matplotlib colormap; clipped only for
    display - the data written to files stay unclipped)."""
    if not (np.isfinite(vmin) and np.isfinite(vmax) and vmax > vmin):
        raise ValueError(f"vmin, vmax = {vmin}, {vmax}: need finite vmin < vmax")
    import matplotlib
    cm = matplotlib.colormaps[cmap]
    return cm(np.clip((np.asarray(values, float) - vmin) / (vmax - vmin), 0.0, 1.0))
