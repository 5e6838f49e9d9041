"""Modal analysis of the fe2d model: short/open-circuit eigenmodes, classification, working mode.

Short circuit (V = 0): eigenproblem (A_ss, B_ss), frequencies f_r; open circuit (V free,
Q = 0): eigenproblem (A, B) with the tied V as an unknown, f_a; both by shift-invert Lanczos
(``scipy.sparse.linalg.eigsh``, sigma = (2 pi f)^2) with the singular B = diag(M, 0)
(massless potential DOFs, allowed in shift-invert mode). k_eff^2 = (f_a^2 - f_r^2) / f_a^2
(IEEE 176 effective coupling).

Mode classification: axial share of kinetic energy s_z = u_z^T M u_z / u^T M u; s_z < 0.5 is
"radial"; otherwise the "piston" share P (fraction of the axial kinetic energy carried by the
cross-section mean of u_z, level by level) separates "longitudinal" (P >= 0.6) from
"flexural" (u_z changes sign across the section: plate bending of discs and flanges).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .assembly import FEModel
from .blas import single_thread_blas
from .forms import TWO_PI


@dataclass(frozen=True)
class Modes:
    freq_hz: np.ndarray        # (m,) sorted
    vectors: np.ndarray        # (N or N-1, m), B-normalised (per radian)
    axial_share: np.ndarray
    piston_share: np.ndarray
    kinds: tuple[str, ...]


def _factor(A: sp.spmatrix):
    lu = spla.splu(sp.csc_matrix(A), permc_spec="COLAMD")
    return lu


def eigenmodes(model: FEModel, f_center: float, n_modes: int, *,
               open_circuit: bool = False) -> Modes:
    """Eigenpairs nearest ``f_center`` (Hz): short circuit (V = 0) or open circuit (Q = 0)."""
    n = model.N if open_circuit else model.N - 1
    sc = model.scale(n)
    S = sp.diags(sc)
    A = (S @ model.A0[:n, :n] @ S).tocsr()      # balanced (FEModel.scale); x = S y
    B = (S @ model.B[:n, :n] @ S).tocsr()
    sigma = (TWO_PI * f_center) ** 2
    try:
        lu = _factor(A - sigma * B)
    except RuntimeError:        # shift exactly on an eigenvalue: move it off slightly
        sigma *= 1.0 + 1e-6
        lu = _factor(A - sigma * B)
    k = int(min(n_modes, model.n_u - 2))
    if n <= 120:
        # small problem: dense shift-invert, theta = 1 / (lambda - sigma) of (A - sigma B)^-1 B
        C = lu.solve(B.toarray())
        theta, V = np.linalg.eig(C)
        sel = np.argsort(-np.abs(theta))[:k]
        vals = sigma + 1.0 / theta[sel].real
        vecs = V[:, sel].real
    else:
        op = spla.LinearOperator((n, n), matvec=lu.solve, dtype=float)
        v0 = lu.solve(B @ np.ones(n))
        with single_thread_blas():
            vals, vecs = spla.eigsh(A, k=k, M=B, sigma=sigma, which="LM", OPinv=op, v0=v0,
                                    ncv=min(n, max(2 * k + 1, 24)), tol=1e-12)
    vals = np.maximum(vals, 0.0)
    order = np.argsort(vals)
    vals, vecs = vals[order], sc[:, None] * vecs[:, order]
    B = model.B[:n, :n]
    # B-normalise (ARPACK already does; enforce)
    nrm = np.sqrt(np.einsum("ij,ij->j", vecs, B @ vecs))
    vecs = vecs / nrm
    ax, pis, kinds = classify(model, vecs)
    return Modes(np.sqrt(vals) / TWO_PI, vecs, ax, pis, kinds)


def classify(model: FEModel, vecs: np.ndarray):
    """Axial kinetic-energy share, piston share and kind of each column of ``vecs``."""
    nu = model.n_u
    U = vecs[:nu]
    w = model.mass_diag
    z = model.kin_z[:nu]
    ke = np.einsum("ij,ij->j", U, model.B[:nu, :nu] @ U)
    Uz = np.where(z[:, None], U, 0.0)
    kez = np.einsum("ij,ij->j", Uz, model.B[:nu, :nu] @ Uz)
    ax = kez / ke
    lev = model.level_of_dof[z]
    wz = w[z]
    nl = int(lev.max()) + 1
    W = np.bincount(lev, weights=wz, minlength=nl)
    pis = np.empty(U.shape[1])
    for j in range(U.shape[1]):
        uz = U[z, j]
        s = np.bincount(lev, weights=wz * uz, minlength=nl)
        good = W > 0
        pis[j] = np.sum(s[good] ** 2 / W[good]) / max(np.sum(wz * uz ** 2), 1e-300)
    kinds = tuple("radial" if a < 0.5 else ("longitudinal" if p >= 0.6 else "flexural")
                  for a, p in zip(ax, pis))
    return ax, pis, kinds


def section_mean_uz(model: FEModel, vec: np.ndarray):
    """(z, mean u_z) per level: the mass-weighted cross-section mean of u_z."""
    nu = model.n_u
    z = model.kin_z[:nu]
    lev = model.level_of_dof[z]
    wz = model.mass_diag[z]
    nl = int(lev.max()) + 1
    W = np.bincount(lev, weights=wz, minlength=nl)
    s = np.bincount(lev, weights=wz * vec[:nu][z], minlength=nl)
    zl = np.bincount(lev, weights=wz * _dof_z(model)[z], minlength=nl)
    good = W > 0
    return zl[good] / W[good], s[good] / W[good]


def _dof_z(model: FEModel) -> np.ndarray:
    bu = model.basis_u
    r_idx, z_idx = bu.split_indices()
    zdof = np.empty(bu.N)
    zdof[r_idx] = model.basis_s.doflocs[1]
    zdof[z_idx] = model.basis_s.doflocs[1]
    return zdof[model.u_free]


def nodal_planes(model: FEModel, vec: np.ndarray) -> np.ndarray:
    """Axial positions where the section-mean u_z of a mode changes sign (m)."""
    z, m = section_mean_uz(model, vec)
    out = []
    for k in range(z.size - 1):
        if m[k] == 0.0:
            out.append(z[k])
        elif m[k] * m[k + 1] < 0:
            out.append(z[k] - m[k] * (z[k + 1] - z[k]) / (m[k + 1] - m[k]))
    return np.array(out)


@dataclass(frozen=True)
class WorkingMode:
    f_r_hz: float
    f_a_hz: float
    k_eff2: float
    sc: Modes
    index: int                 # working mode in sc
    oc_vector: np.ndarray
    mac: float                 # mass-weighted match of the OC and SC shapes


def working_mode(model: FEModel, target_hz: float, n_modes: int, *,
                 band: tuple[float, float] = (0.5, 1.5), kind: str = "longitudinal"
                 ) -> WorkingMode:
    """The ``kind`` mode nearest ``target_hz`` in the short circuit, and its open-circuit twin.

    Refuses (ValueError) when no mode of that kind lies in band * target_hz.
    """
    sc = eigenmodes(model, target_hz, n_modes)
    cand = [i for i, k in enumerate(sc.kinds) if k == kind
            and band[0] * target_hz <= sc.freq_hz[i] <= band[1] * target_hz]
    if not cand:
        listing = ", ".join(f"{f:.0f} Hz {k}" for f, k in zip(sc.freq_hz, sc.kinds))
        raise ValueError(
            f"target_frequency = {target_hz:g} Hz: no {kind} mode in the search band "
            f"[{band[0] * target_hz:.0f}, {band[1] * target_hz:.0f}] Hz (modes found near it: "
            f"{listing}); allowed: a target within the band of a {kind} mode (or raise "
            f"fe.n_modes to search more modes around the target)")
    i = min(cand, key=lambda j: abs(sc.freq_hz[j] - target_hz))
    f_r = float(sc.freq_hz[i])
    oc = eigenmodes(model, f_r, min(6, n_modes + 2), open_circuit=True)
    nu = model.n_u
    Mu = model.B[:nu, :nu]
    x = sc.vectors[:nu, i]
    macs = np.abs(oc.vectors[:nu].T @ (Mu @ x))
    ok = oc.freq_hz >= f_r * (1 - 1e-9)
    j = int(np.argmax(np.where(ok, macs, -1.0)))
    f_a = float(oc.freq_hz[j])
    k2 = (f_a ** 2 - f_r ** 2) / f_a ** 2
    return WorkingMode(f_r, f_a, k2, sc, i, oc.vectors[:, j], float(macs[j]))

