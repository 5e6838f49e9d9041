"""Harmonic response of the fe2d model: admittance Y(f) and tip/rear u_z per volt.

The charge on the hot electrode is Q = -2 pi (row_V . x) (2 pi: full revolution), I = j w Q,
Y = I / V. ``direct``: one sparse LU per frequency; ``modal``: short-circuit modes plus
residual vectors (mode-acceleration correction), exact at the band edges.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .assembly import FEModel
from .blas import single_thread_blas
from .forms import TWO_PI
from .modal import Modes


def _A(model: FEModel, lossy: bool = True):
    return model.A0 + 1j * model.AL if lossy else model.A0.astype(complex)


def harmonic_direct(model: FEModel, freqs_hz, *, lossy: bool = True, return_fields=False):
    """Y(f), tip and rear u_z per volt by one sparse LU per frequency (exact)."""
    A = _A(model, lossy).tocsc()
    n = model.N - 1
    Ass = A[:n, :n]
    rhs = -A[:n, n].toarray().ravel()
    rowV = A[n, :n]
    AVV = A[n, n]
    Bss = model.B[:n, :n].tocsc()
    freqs = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    Y = np.empty(freqs.size, complex)
    tip = np.empty(freqs.size, complex)
    rear = np.empty(freqs.size, complex)
    xs = []
    sc = model.scale(n)
    S = sp.diags(sc)
    Ass, Bss = (S @ Ass @ S).tocsc(), (S @ Bss @ S).tocsc()
    with single_thread_blas():
        for k, f in enumerate(freqs):
            w = TWO_PI * f
            x = sc * spla.splu((Ass - w * w * Bss).tocsc(), permc_spec="COLAMD").solve(sc * rhs)
            Q = -TWO_PI * (rowV @ x + AVV)
            Y[k] = 1j * w * complex(np.ravel(Q)[0])
            tip[k] = model.tip[:n] @ x
            rear[k] = model.rear[:n] @ x
            if return_fields:
                xs.append(np.append(x, 1.0))
    if return_fields:
        return Y, tip, rear, xs
    return Y, tip, rear


def harmonic_modal(model: FEModel, freqs_hz, modes: Modes, *, lossy: bool = True,
                   f_ref: tuple[float, ...] | None = None):
    """Y(f), tip and rear per volt by short-circuit modal superposition + residual vectors.

    Ritz basis W = [x_1 .. x_m, Re/Im x(w_a), Re/Im x(w_b)]: the short-circuit modes plus the
    exact (lossy) responses at the band edges w_a, w_b, which carry the static (mode-
    acceleration) part of the truncated modes and of the massless potential DOFs (residual
    flexibility; Craig & Kurdila, "Fundamentals of Structural Dynamics", 2006, s 14.5). The
    projected complex system (W^T (A0 + j A_L - w^2 B) W) c = W^T f is solved at every
    frequency, so non-proportional losses (ceramic Qm, metal eta, dielectric tan d) couple the
    modes exactly inside the basis, and the band edges are reproduced exactly.
    Cost: two sparse LU factorisations plus an (m + 4)^2 dense solve per frequency.
    """
    A = _A(model, lossy).tocsc()
    n = model.N - 1
    rhs = -A[:n, n].toarray().ravel()
    rowV = np.asarray(A[n, :n].toarray()).ravel()
    AVV = A[n, n]
    freqs = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    if f_ref is None:
        f_ref = (float(freqs.min()), float(freqs.max()))
    X = modes.vectors[:n]
    lam = (TWO_PI * modes.freq_hz) ** 2
    X = X[:, lam > 1e-6 * lam.max()]
    cols = [X]
    Bss = model.B[:n, :n]
    scale = model.scale(n)
    S = sp.diags(scale)
    As, Bs = (S @ A[:n, :n] @ S).tocsc(), (S @ Bss @ S).tocsc()
    with single_thread_blas():
        for fr in f_ref:
            w0 = TWO_PI * fr
            y0 = spla.splu((As - w0 * w0 * Bs).tocsc(), permc_spec="COLAMD").solve(scale * rhs)
            cols += [(scale * y0.real)[:, None], (scale * y0.imag)[:, None]]
    # balanced basis (see FEModel.scale): orthonormalise S^-1 W, then map back
    W = np.hstack(cols) / scale[:, None]
    nrm = np.linalg.norm(W, axis=0)
    W = W[:, nrm > 0] / nrm[nrm > 0]
    Qb, Rb = np.linalg.qr(W)
    keep = np.abs(np.diag(Rb)) > 1e-12 * np.abs(Rb).max()
    W = Qb[:, keep] * scale[:, None]
    Ar = W.T @ (A[:n, :n] @ W)
    Br = W.T @ (Bss @ W)
    fr_ = W.T @ rhs
    gq, gt, gr = rowV @ W, model.tip[:n] @ W, model.rear[:n] @ W
    Y = np.empty(freqs.size, complex)
    tip = np.empty(freqs.size, complex)
    rear = np.empty(freqs.size, complex)
    for k, f in enumerate(freqs):
        w = TWO_PI * f
        c = np.linalg.solve(Ar - w * w * Br, fr_)
        Y[k] = 1j * w * (-TWO_PI) * (gq @ c + AVV)
        tip[k] = gt @ c
        rear[k] = gr @ c
    return Y, tip, rear


def capacitance(model: FEModel, f_low: float, *, lossy: bool = False) -> float:
    """Low-frequency (free) capacitance Im Y / w at ``f_low`` (well below the first mode)."""
    Y, _, _ = harmonic_direct(model, [f_low], lossy=lossy)
    return float(Y[0].imag / (TWO_PI * f_low))


def clamped_capacitance(model: FEModel) -> float:
    """Capacitance with all displacements held at zero (u = 0): C^S = 2 pi K_pp^{-1} Schur."""
    nu, n = model.n_u, model.N
    K = -model.A0[nu:, nu:].tocsc()        # K_pp over [phi_int, V]
    m = n - nu - 1
    if m:
        x = spla.spsolve(K[:m, :m], -K[:m, m].toarray().ravel())
        q = K[m, :m] @ x + K[m, m]
    else:
        q = K[m, m]
    return float(TWO_PI * np.ravel(q)[0])

