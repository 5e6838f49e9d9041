"""Butterworth-Van Dyke (BVD) equivalent circuit: closed forms and a fit to Y(f).

    Y(w) = j w C0 + 1 / (R1 + j w L1 + 1 / (j w C1))

Closed forms (IEEE Std 177-1966; IEEE Std 176-1987 s6):

    f_s = 1 / (2 pi sqrt(L1 C1))        series (motional) resonance
    f_p = f_s sqrt(1 + C1 / C0)         parallel resonance (lossless antiresonance)
    Q   = 2 pi f_s L1 / R1 = 1 / (2 pi f_s C1 R1)

The fit (:func:`fit_bvd`) works on any sweep (tm1d or fe2d): initial values from the peak of
the conductance G (f_s, R1 = 1/G_max), its half-power bandwidth (Q) and the susceptance at f_s
(C0 = B(f_s) / w_s), then a least-squares refinement of the complex admittance over the
points within ``band`` half-power bandwidths of f_s and f_p (residual
|Y_fit - Y| / (|Y| + 0.01 max |Y|), so the antiresonance does not dominate).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares


@dataclass(frozen=True)
class BVD:
    """BVD parameters (SI: F, ohm, H, F)."""

    C0: float
    R1: float
    L1: float
    C1: float

    @property
    def f_s(self) -> float:
        return series_resonance(self.L1, self.C1)

    @property
    def f_p(self) -> float:
        return parallel_resonance(self.L1, self.C1, self.C0)

    @property
    def Q(self) -> float:
        return quality_factor(self.R1, self.L1, self.C1)

    @property
    def k_eff2(self) -> float:
        """(f_p^2 - f_s^2) / f_p^2 = C1 / (C0 + C1)."""
        return self.C1 / (self.C0 + self.C1)

    def admittance(self, f_hz) -> np.ndarray:
        return bvd_admittance(f_hz, self.C0, self.R1, self.L1, self.C1)


def series_resonance(L1: float, C1: float) -> float:
    """f_s = 1 / (2 pi sqrt(L1 C1))."""
    return 1.0 / (2.0 * np.pi * np.sqrt(L1 * C1))


def parallel_resonance(L1: float, C1: float, C0: float) -> float:
    """f_p = f_s sqrt(1 + C1 / C0)."""
    return series_resonance(L1, C1) * np.sqrt(1.0 + C1 / C0)


def quality_factor(R1: float, L1: float, C1: float) -> float:
    """Q = sqrt(L1 / C1) / R1 = 2 pi f_s L1 / R1."""
    return np.sqrt(L1 / C1) / R1


def bvd_admittance(f_hz, C0: float, R1: float, L1: float, C1: float) -> np.ndarray:
    """Y(f) = j w C0 + 1 / (R1 + j w L1 + 1 / (j w C1)) in S."""
    w = 2.0 * np.pi * np.asarray(f_hz, dtype=float)
    return 1j * w * C0 + 1.0 / (R1 + 1j * w * L1 + 1.0 / (1j * w * C1))


def bvd_impedance(f_hz, C0: float, R1: float, L1: float, C1: float) -> np.ndarray:
    return 1.0 / bvd_admittance(f_hz, C0, R1, L1, C1)


def _peak(f, y):
    """Parabolic refinement of the maximum of y(f) on a grid."""
    i = int(np.argmax(y))
    if 0 < i < y.size - 1:
        y0, y1, y2 = y[i - 1], y[i], y[i + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            d = 0.5 * (y0 - y2) / den
            h = 0.5 * (f[i + 1] - f[i - 1])
            return f[i] + d * h, y1 - 0.25 * (y0 - y2) * d
    return f[i], y[i]


def initial_bvd(f_hz, Y) -> BVD:
    """Closed-form estimates from the conductance peak (see module docstring)."""
    f = np.asarray(f_hz, dtype=float)
    Y = np.asarray(Y, dtype=complex)
    G = Y.real
    fs, Gmax = _peak(f, G)
    if not Gmax > 0:
        raise ValueError("admittance: no conductance peak in the sweep; allowed: a sweep "
                         "that contains the series resonance")
    R1 = 1.0 / Gmax
    i = int(np.argmax(G))
    half = 0.5 * Gmax
    lo = np.nonzero(G[:i] < half)[0]
    hi = np.nonzero(G[i:] < half)[0]
    if lo.size and hi.size:
        j0, j1 = lo[-1], i + hi[0]
        f1 = np.interp(half, [G[j0], G[j0 + 1]], [f[j0], f[j0 + 1]])
        f2 = np.interp(half, [G[j1], G[j1 - 1]], [f[j1], f[j1 - 1]])
        Q = fs / max(f2 - f1, 1e-12 * fs)
    else:
        Q = 100.0
    ws = 2 * np.pi * fs
    L1 = Q * R1 / ws
    C1 = 1.0 / (ws * ws * L1)
    # C0 from the parallel resonance (minimum of |Y| above f_s): f_p^2 / f_s^2 = 1 + C1 / C0
    above = f > fs
    fp = f[above][np.argmin(np.abs(Y[above]))] if above.any() else np.nan
    if np.isfinite(fp) and fp > fs * (1 + 1e-9):
        C0 = C1 / ((fp / fs) ** 2 - 1.0)
    else:  # no f_p in the sweep: the susceptance at f_s (B_motional = 0 there)
        C0 = max(float(np.interp(fs, f, Y.imag)) / ws, 1e-3 * C1)
    return BVD(C0=float(C0), R1=float(R1), L1=float(L1), C1=float(C1))


def fit_bvd(f_hz, Y, *, band: float = 20.0) -> BVD:
    """Least-squares BVD fit of a sweep Y(f) (S) around its conductance peak.

    Uses the points within ``band`` half-power bandwidths of f_s plus the points up to the
    minimum of |Y| (parallel resonance), so that C0/C1 are seen."""
    f = np.asarray(f_hz, dtype=float)
    Y = np.asarray(Y, dtype=complex)
    if f.size < 8 or not np.all(np.isfinite(Y)):
        raise ValueError(f"admittance sweep: {f.size} points / non-finite values; allowed: "
                         ">= 8 finite points")
    p0 = initial_bvd(f, Y)
    bw = p0.f_s / p0.Q
    fmin_y = f[np.argmin(np.abs(Y))]
    lo = p0.f_s - band * bw
    hi = max(p0.f_s + band * bw, fmin_y + band * bw)
    sel = (f >= lo) & (f <= hi)
    if sel.sum() < 8:
        sel = np.ones_like(f, dtype=bool)
    fs_, Ys = f[sel], Y[sel]
    scale = np.array([p0.C0, p0.R1, p0.L1, p0.C1])
    wscale = np.abs(Ys) + 0.01 * np.abs(Ys).max()

    def resid(q):
        c0, r1, l1, c1 = scale * np.exp(q)
        r = (bvd_admittance(fs_, c0, r1, l1, c1) - Ys) / wscale
        return np.concatenate([r.real, r.imag])

    sol = least_squares(resid, np.zeros(4), method="lm", xtol=1e-14, ftol=1e-14, gtol=1e-14)
    c0, r1, l1, c1 = scale * np.exp(sol.x)
    return BVD(C0=float(c0), R1=float(r1), L1=float(l1), C1=float(c1))
