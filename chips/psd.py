"""Chip size distribution (PSD): truncated log-normal or tabulated sieve curve, sampled by number.

Size is the volume-equivalent diameter d (diameter of the sphere of the chip's volume); a clump
built for a sampled d has exactly that volume (`chips.clumps`). Sieve data (mass passing a mesh
of size d) are taken as given in d - the sieve-size/volume-size shape factor is an assumption
(1 for spheres) and is NOT corrected here.

Bases. A PSD is stated by mass (Q3: cumulative mass fraction passing, what sieving measures) or
by number (Q0: cumulative number fraction). For chips of one density and shape the densities in
ln d are related by (Allen 1997, Particle Size Measurement, 5th ed., ch. 4)

    q3(ln d) = d^3 q0(ln d) / int d^3 q0(ln d) dln d

so a log-normal by number with median d0 and log-width s is log-normal by mass with the same s
and median d3 = d0 exp(3 s^2) (Hatch & Choate 1929, J. Franklin Inst. 207:369).

Sampling. A DEM charge is a list of particles, so sizes are ALWAYS drawn by number (from Q0),
whatever basis the PSD was given in; a sample of N chips has the mass distribution Q3 in the
limit N -> inf. Inverse-CDF sampling from a `numpy.random.Generator`: reproducible for a seed.

Truncation. Only d in [d_min, d_max] is sampled (default: the measured 0.1-1 mm range). The
truncated CDF is (Q(d) - Q(d_min)) / (Q(d_max) - Q(d_min)). `truncation_loss()` reports the
mass and number fractions of the untruncated PSD that fall outside [d_min, d_max]: mass lost
above d_max (few big chips, a lot of mass) and number lost below d_min (many fines, little
mass) are the two sides of the speed/accuracy trade (fines set the time step and the count).

Tabulated curves: the cumulative fraction is interpolated linearly in ln d between sieve sizes
(the usual semi-log sieve plot), so the density in ln d is piecewise constant in the table's
basis; the other basis follows exactly from the d^3 weighting inside each interval
(piecewise exponential in ln d), so the number CDF of a mass table is exact, not a grid sum.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import ndtr, ndtri

BASES = ("mass", "number")


def _check_basis(basis: str, key: str = "basis") -> None:
    if basis not in BASES:
        raise ValueError(f"{key} = {basis!r}: unknown basis; allowed: {BASES}")


def _check_range(d_min: float, d_max: float) -> None:
    if not (np.isfinite(d_min) and d_min > 0.0):
        raise ValueError(f"d_min = {d_min} m: must be finite and > 0; allowed: (0, d_max)")
    if not (np.isfinite(d_max) and d_max > d_min):
        raise ValueError(f"d_max = {d_max} m: must be finite and > d_min = {d_min} m;"
                         " allowed: (d_min, inf)")


def sphere_volume(d):
    """Volume of a sphere of diameter d: pi d^3 / 6."""
    return np.pi * np.asarray(d, dtype=float) ** 3 / 6.0


@dataclass(frozen=True)
class LogNormalPSD:
    """Log-normal PSD (median and log-width in its basis), truncated to [d_min, d_max]."""

    median: float = field(default=0.4e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.1, "doc": "median diameter of the untruncated PSD in"
        " its basis (d50 by mass for basis 'mass')", "source": "assumption"})
    sigma_ln: float = field(default=0.6, metadata={
        "unit": "1", "gt": 0.0, "le": 5.0, "doc": "standard deviation of ln d", "source":
        "assumption"})
    basis: str = field(default="mass", metadata={
        "choices": BASES, "doc": "basis the median refers to", "source": "assumption"})
    d_min: float = field(default=0.1e-3, metadata={
        "unit": "m", "gt": 0.0, "doc": "truncation: smallest chip", "source": "DESIGN.md s6"})
    d_max: float = field(default=1.0e-3, metadata={
        "unit": "m", "gt": 0.0, "doc": "truncation: largest chip", "source": "DESIGN.md s6"})

    def __post_init__(self):
        if not (np.isfinite(self.median) and self.median > 0.0):
            raise ValueError(f"median = {self.median} m: must be finite and > 0;"
                             " allowed: (0, inf)")
        if not (np.isfinite(self.sigma_ln) and 0.0 < self.sigma_ln <= 5.0):
            raise ValueError(f"sigma_ln = {self.sigma_ln}: allowed: (0, 5]")
        _check_basis(self.basis)
        _check_range(self.d_min, self.d_max)

    def log_median(self, basis: str) -> float:
        """ln of the median in `basis` (Hatch-Choate: mu3 = mu0 + 3 s^2)."""
        _check_basis(basis)
        mu = math.log(self.median)
        shift = 3.0 * self.sigma_ln ** 2
        if basis == self.basis:
            return mu
        return mu + shift if basis == "mass" else mu - shift

    def untruncated_cdf(self, d, basis: str = "number"):
        """Q(d) of the untruncated PSD in `basis`."""
        d = np.asarray(d, dtype=float)
        return ndtr((np.log(d) - self.log_median(basis)) / self.sigma_ln)

    def _inv_untruncated(self, p, basis: str):
        return np.exp(self.log_median(basis) + self.sigma_ln * ndtri(p))


@dataclass(frozen=True)
class TabulatedPSD:
    """Cumulative fraction passing `passing[k]` at sieve size `sizes[k]` (increasing, from 0 at
    sizes[0] to 1 at sizes[-1]), interpolated linearly in ln d; truncated to [d_min, d_max]."""

    sizes: tuple[float, ...] = field(default=(0.1e-3, 1.0e-3), metadata={
        "unit": "m", "doc": "sieve sizes, strictly increasing", "source": "assumption"})
    passing: tuple[float, ...] = field(default=(0.0, 1.0), metadata={
        "unit": "1", "doc": "cumulative fraction passing each size (0 ... 1, non-decreasing)",
        "source": "assumption"})
    basis: str = field(default="mass", metadata={
        "choices": BASES, "doc": "basis of `passing` (sieving gives mass)",
        "source": "assumption"})
    d_min: float = field(default=0.1e-3, metadata={
        "unit": "m", "gt": 0.0, "doc": "truncation: smallest chip", "source": "DESIGN.md s6"})
    d_max: float = field(default=1.0e-3, metadata={
        "unit": "m", "gt": 0.0, "doc": "truncation: largest chip", "source": "DESIGN.md s6"})

    def __post_init__(self):
        s = np.asarray(self.sizes, dtype=float)
        p = np.asarray(self.passing, dtype=float)
        if s.ndim != 1 or s.size < 2 or s.size != p.size:
            raise ValueError(f"sizes/passing: need two 1-D sequences of equal length >= 2, got"
                             f" {s.size} and {p.size}")
        if not (np.all(np.isfinite(s)) and s[0] > 0.0 and np.all(np.diff(s) > 0.0)):
            raise ValueError(f"sizes = {self.sizes} m: must be finite, > 0 and strictly"
                             " increasing")
        if not (np.all(np.isfinite(p)) and np.all(np.diff(p) >= 0.0)):
            raise ValueError(f"passing = {self.passing}: must be finite and non-decreasing")
        if abs(p[0]) > 1e-12 or abs(p[-1] - 1.0) > 1e-12:
            raise ValueError(f"passing = {self.passing}: must run from 0 (at sizes[0]) to 1"
                             " (at sizes[-1]); allowed: [0, 1]")
        _check_basis(self.basis)
        _check_range(self.d_min, self.d_max)
        if self.d_min < s[0] or self.d_max > s[-1]:
            raise ValueError(f"d_min, d_max = {self.d_min}, {self.d_max} m: outside the table"
                             f" [{s[0]}, {s[-1]}] m; allowed: within the table")

    # piecewise description in u = ln d: on interval k the density in the table basis is a_k,
    # in the other basis proportional to a_k exp(+-3u)
    def _pieces(self, basis: str):
        u = np.log(np.asarray(self.sizes, dtype=float))
        p = np.asarray(self.passing, dtype=float)
        du = np.diff(u)
        a = np.diff(p) / du
        if basis == self.basis:
            w = a * du
            return u, a, 0.0, w / w.sum()
        k = 3.0 if basis == "mass" else -3.0
        # int_{u0}^{u1} a e^{k u} du = a (e^{k u1} - e^{k u0}) / k, shifted by u[0] for range
        w = a * (np.exp(k * (u[1:] - u[0])) - np.exp(k * (u[:-1] - u[0]))) / k
        return u, a, k, w / w.sum()

    def untruncated_cdf(self, d, basis: str = "number"):
        """Q(d) of the whole table in `basis` (0 below sizes[0], 1 above sizes[-1])."""
        _check_basis(basis)
        u, a, k, w = self._pieces(basis)
        x = np.clip(np.log(np.asarray(d, dtype=float)), u[0], u[-1])
        i = np.clip(np.searchsorted(u, x, side="right") - 1, 0, len(w) - 1)
        cum = np.concatenate(([0.0], np.cumsum(w)))
        if k == 0.0:
            frac = (x - u[i]) / (u[i + 1] - u[i])
        else:
            e0 = np.exp(k * (u[i] - u[0]))
            e1 = np.exp(k * (u[i + 1] - u[0]))
            frac = (np.exp(k * (x - u[0])) - e0) / (e1 - e0)
        return np.clip(cum[i] + w[i] * frac, 0.0, 1.0)

    def _inv_untruncated(self, p, basis: str):
        u, a, k, w = self._pieces(basis)
        cum = np.concatenate(([0.0], np.cumsum(w)))
        p = np.asarray(p, dtype=float)
        i = np.clip(np.searchsorted(cum, p, side="right") - 1, 0, len(w) - 1)
        # zero-width pieces (w = 0) are never selected by searchsorted with side='right'
        frac = np.where(w[i] > 0, (p - cum[i]) / np.where(w[i] > 0, w[i], 1.0), 0.0)
        if k == 0.0:
            x = u[i] + frac * (u[i + 1] - u[i])
        else:
            e0 = np.exp(k * (u[i] - u[0]))
            e1 = np.exp(k * (u[i + 1] - u[0]))
            x = u[0] + np.log(e0 + frac * (e1 - e0)) / k
        return np.exp(x)


PSD = LogNormalPSD | TabulatedPSD


def cdf(psd: PSD, d, basis: str = "number"):
    """Truncated CDF on [d_min, d_max] in `basis` (0 below d_min, 1 above d_max)."""
    _check_basis(basis)
    lo, hi = psd.untruncated_cdf(np.array([psd.d_min, psd.d_max]), basis)
    if hi - lo <= 0.0:
        raise ValueError(f"d_min, d_max = {psd.d_min}, {psd.d_max} m: the PSD has no {basis}"
                         " in this range")
    d = np.clip(np.asarray(d, dtype=float), psd.d_min, psd.d_max)
    return (psd.untruncated_cdf(d, basis) - lo) / (hi - lo)


def truncation_loss(psd: PSD) -> dict:
    """Fractions of the untruncated PSD outside [d_min, d_max], by mass and by number.

    Keys: mass_below, mass_above, mass_dropped, number_below, number_above, number_dropped."""
    out = {}
    for basis in BASES:
        lo, hi = psd.untruncated_cdf(np.array([psd.d_min, psd.d_max]), basis)
        out[f"{basis}_below"] = float(lo)
        out[f"{basis}_above"] = float(1.0 - hi)
        out[f"{basis}_dropped"] = float(lo + 1.0 - hi)
    return out


def sample_diameters(psd: PSD, n: int, rng: np.random.Generator) -> np.ndarray:
    """n volume-equivalent diameters drawn BY NUMBER from the truncated PSD (inverse CDF)."""
    if not (isinstance(n, (int, np.integer)) and n >= 0):
        raise ValueError(f"n = {n}: must be an integer >= 0")
    lo, hi = psd.untruncated_cdf(np.array([psd.d_min, psd.d_max]), "number")
    p = lo + (hi - lo) * rng.random(n)
    return np.clip(psd._inv_untruncated(p, "number"), psd.d_min, psd.d_max)


def sample_to_mass(psd: PSD, total_mass: float, density: float,
                   rng: np.random.Generator, max_count: int = 10_000_000) -> np.ndarray:
    """Diameters drawn by number until their total mass (spheres of `density`) first reaches
    `total_mass`; the last chip is kept (the charge overshoots by less than one chip)."""
    if not (np.isfinite(total_mass) and total_mass > 0.0):
        raise ValueError(f"total_mass = {total_mass} kg: must be finite and > 0")
    if not (np.isfinite(density) and density > 0.0):
        raise ValueError(f"density = {density} kg/m^3: must be finite and > 0")
    m_mean = density * mean_volume(psd)
    out = []
    acc = 0.0
    count = 0
    while acc < total_mass:
        batch = int(max(16, 1.2 * (total_mass - acc) / m_mean))
        d = sample_diameters(psd, batch, rng)
        m = density * sphere_volume(d)
        c = acc + np.cumsum(m)
        stop = np.searchsorted(c, total_mass)
        if stop < batch:
            out.append(d[:stop + 1])
            acc = c[stop]
            count += stop + 1
            break
        out.append(d)
        acc = c[-1]
        count += batch
        if count > max_count:
            raise ValueError(f"total_mass = {total_mass} kg needs more than max_count ="
                             f" {max_count} chips")
    return np.concatenate(out)


def mean_volume(psd: PSD, n_grid: int = 4001) -> float:
    """Number-mean chip volume of the truncated PSD, E[pi d^3/6] = int V dQ0 (trapezoid on a
    log grid; relative error < 1e-6 for n_grid = 4001)."""
    d = np.geomspace(psd.d_min, psd.d_max, n_grid)
    q = cdf(psd, d, "number")
    v = sphere_volume(d)
    # int V dQ = V Q | - int Q dV (by parts, trapezoid)
    return float(v[-1] - np.sum(0.5 * (q[1:] + q[:-1]) * np.diff(v)))


def default_psd() -> TabulatedPSD:
    """Log-uniform by mass over the measured 0.1-1 mm (the least-informed curve that uses only
    the measured range; a project assumption until a sieve curve is supplied)."""
    return TabulatedPSD()


# ---------------------------------------------------------------- from a config section
def from_section(sec):
    """The size distribution of a config section carrying the chip size fields
    (`chips.params.ChipSizes`: psd, d_min, d_max, median, sigma_ln): log-uniform by mass over
    [d_min, d_max], the truncated log-normal by mass (median, sigma_ln), or None for "mono"
    (every chip d_max)."""
    if sec.psd == "loguniform_mass":
        return TabulatedPSD(sizes=(sec.d_min, sec.d_max), passing=(0.0, 1.0), basis="mass",
                            d_min=sec.d_min, d_max=sec.d_max)
    if sec.psd == "lognormal_mass":
        return LogNormalPSD(median=sec.median, sigma_ln=sec.sigma_ln, basis="mass",
                            d_min=sec.d_min, d_max=sec.d_max)
    return None


def chip_diameters(sec, n: int, rng: np.random.Generator) -> np.ndarray:
    """n chip diameters of the section's size distribution (`from_section`), by number."""
    psd = from_section(sec)
    if psd is None:
        return np.full(n, sec.d_max)
    return sample_diameters(psd, n, rng)


def chip_mean_volume(sec) -> float:
    """Number-mean chip volume of the section's size distribution (`from_section`)."""
    psd = from_section(sec)
    return sphere_volume(sec.d_max) if psd is None else mean_volume(psd)
