"""Weak forms and constitutive matrices of the axisymmetric piezoelectric model (package doc).

Axisymmetric strain S = (S_rr, S_thth, S_zz, 2 S_rz) = (du_r/dr, u_r/r, du_z/dz,
du_r/dz + du_z/dr); with r = ``w.x[0]`` the bilinear forms per radian are

    K_uu = int S(v)^T c S(u) r dA,      M = int rho v.u r dA,
    K_up = int S(v)^T e^T grad(phi) r dA,   K_pp = int grad(psi)^T eps^S grad(phi) r dA

(IEEE Std 176-1987 e-form; Allik & Hughes 1970, IJNME 2, 151). Metals are isotropic (Lame).
"""
from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def strain(u, r):
    """Axisymmetric engineering strain (S_rr, S_thth, S_zz, 2 S_rz) of a vector field."""
    return (u.grad[0][0], u[0] / r, u.grad[1][1], u.grad[0][1] + u.grad[1][0])


def stress_mech(S, w):
    """c S for the orthotropic-in-(r, theta, z) axisymmetric stiffness (rz shear decoupled)."""
    return (w.c00 * S[0] + w.c01 * S[1] + w.c02 * S[2],
            w.c01 * S[0] + w.c11 * S[1] + w.c12 * S[2],
            w.c02 * S[0] + w.c12 * S[1] + w.c22 * S[2],
            w.c33 * S[3])


def weak_forms():
    """The four bilinear forms (stiffness, mass, coupling, dielectric) of the module doc."""
    from skfem import BilinearForm

    @BilinearForm
    def stiffness(u, v, w):
        r = w.x[0]
        Su, Sv = strain(u, r), strain(v, r)
        T = stress_mech(Su, w)
        return (T[0] * Sv[0] + T[1] * Sv[1] + T[2] * Sv[2] + T[3] * Sv[3]) * r

    @BilinearForm
    def mass(u, v, w):
        return w.rho * (u[0] * v[0] + u[1] * v[1]) * w.x[0]

    @BilinearForm
    def coupling(phi, v, w):
        # S(v)^T e^T grad(phi): e^T grad phi = (e_z0 phi_z, e_z1 phi_z, e_z2 phi_z, e_r3 phi_r)
        r = w.x[0]
        Sv = strain(v, r)
        pr, pz = phi.grad[0], phi.grad[1]
        return (w.ez0 * pz * Sv[0] + w.ez1 * pz * Sv[1] + w.ez2 * pz * Sv[2]
                + w.er3 * pr * Sv[3]) * r

    @BilinearForm
    def dielectric(phi, psi, w):
        return (w.epsr * phi.grad[0] * psi.grad[0] + w.epsz * phi.grad[1] * psi.grad[1]) * w.x[0]

    return stiffness, mass, coupling, dielectric


def iso_stiffness(mat) -> np.ndarray:
    """4x4 isotropic axisymmetric stiffness from E, nu (Lame; strains rr, thth, zz, 2rz)."""
    if hasattr(mat, "c_voigt_axisym"):
        return np.asarray(mat.c_voigt_axisym(), dtype=float)
    lam = mat.E * mat.nu / ((1 + mat.nu) * (1 - 2 * mat.nu))
    mu = mat.E / (2 * (1 + mat.nu))
    c = np.full((3, 3), lam) + 2 * mu * np.eye(3)
    out = np.zeros((4, 4))
    out[:3, :3] = c
    out[3, 3] = mu
    return out


def is_piezo(mat) -> bool:
    return hasattr(mat, "epsS")

