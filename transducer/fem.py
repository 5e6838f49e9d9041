"""Axisymmetric piezoelectric finite elements of the stack (``fe2d`` fidelity), scikit-fem.

Model (DESIGN.md s3). Unknowns on the half-section (r, z): displacement u = (u_r, u_z) on the
whole stack (vector Lagrange P1/P2) and the electric potential phi on the ceramic rings only
(scalar Lagrange of the same order; its DOFs exist only in the piezo elements). Constitutive
law (IEEE Std 176-1987, e-form):

    T = c^E S - e^T E,   D = e S + eps^S E,   E = -grad phi,

with the axisymmetric strain S = (S_rr, S_thth, S_zz, 2 S_rz) = (du_r/dr, u_r/r, du_z/dz,
du_r/dz + du_z/dr) and (E_r, E_z); c^E, e, eps^S are the axisymmetric parts of the 6 mm
constants (``PiezoMaterial.c_voigt_axisym / e_axisym / epsS_axisym``); a ring poled along -z
has e -> -e. Metals are isotropic (Lame). With r = ``w.x[0]`` the weak forms per radian are

    K_uu = int S(v)^T c S(u) r dA,      M = int rho v.u r dA,
    K_up = int S(v)^T e^T grad(phi) r dA,   K_pp = int grad(psi)^T eps^S grad(phi) r dA,

and the coupled system (nodal charges q, forces f)

    [ K_uu - w^2 M    K_up ] [u  ]   [ f ]
    [ K_up^T         -K_pp ] [phi] = [-q ]                (Allik & Hughes 1970, IJNME 2, 151)

Electrodes: all potential DOFs on one electrode face are one unknown; hot faces are tied
together (one unknown V), ground faces are eliminated (phi = 0); u_r = 0 on the axis.
The charge on the hot electrode is Q = -2 pi (row_V . x) (2 pi: full revolution), I = j w Q,
Y = I / V.

* short circuit (V = 0): eigenproblem (A_ss, B_ss), frequencies f_r;
* open circuit (V free, Q = 0): eigenproblem (A, B) with the tied V as an unknown, f_a;
  both solved by shift-invert Lanczos (``scipy.sparse.linalg.eigsh``, sigma = (2 pi f)^2)
  with the singular B = diag(M, 0) (massless potential DOFs, allowed in shift-invert mode);
* k_eff^2 = (f_a^2 - f_r^2) / f_a^2 (IEEE 176 effective coupling);
* losses: c^E (1 + j/Qm), eps^S (1 - j tan d), metal c (1 + j eta) (DESIGN.md s3);
* harmonic: ``direct`` (one sparse LU per frequency) or ``modal`` (short-circuit modes with
  modal-strain-energy loss factors eta_n = x_n^T A_L x_n / lambda_n plus a residual vector that
  makes the expansion exact at the band centre - the mode-acceleration correction).

Mode classification: axial share of kinetic energy s_z = u_z^T M u_z / u^T M u; s_z < 0.5 is
"radial"; otherwise the "piston" share P (fraction of the axial kinetic energy carried by the
cross-section mean of u_z, level by level) separates "longitudinal" (P >= 0.6) from
"flexural" (u_z changes sign across the section: plate bending of discs and flanges).
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .fe_params import FE2DOutput, FEOptions
from .mesh import StackMesh, build_mesh

TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------- BLAS threads
@contextlib.contextmanager
def single_thread_blas():
    """Run the enclosed code with BLAS on one thread, then restore (threadpoolctl).

    ARPACK's Lanczos steps are BLAS-1/2 operations on vectors of 1e4-1e5 entries: threading
    them buys nothing and, on a shared 2-core machine, OpenBLAS's spinning threads made one
    eigensolve 10x slower (5.5 s -> 0.58 s for 20k DOFs, measured).
    """
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1, user_api="blas"):
        yield


# --------------------------------------------------------------------------- weak forms
def _strain(u, r):
    """Axisymmetric engineering strain (S_rr, S_thth, S_zz, 2 S_rz) of a vector field."""
    return (u.grad[0][0], u[0] / r, u.grad[1][1], u.grad[0][1] + u.grad[1][0])


def _stress_mech(S, w):
    """c S for the orthotropic-in-(r, theta, z) axisymmetric stiffness (rz shear decoupled)."""
    return (w.c00 * S[0] + w.c01 * S[1] + w.c02 * S[2],
            w.c01 * S[0] + w.c11 * S[1] + w.c12 * S[2],
            w.c02 * S[0] + w.c12 * S[1] + w.c22 * S[2],
            w.c33 * S[3])


def _forms():
    from skfem import BilinearForm

    @BilinearForm
    def stiffness(u, v, w):
        r = w.x[0]
        Su, Sv = _strain(u, r), _strain(v, r)
        T = _stress_mech(Su, w)
        return (T[0] * Sv[0] + T[1] * Sv[1] + T[2] * Sv[2] + T[3] * Sv[3]) * r

    @BilinearForm
    def mass(u, v, w):
        return w.rho * (u[0] * v[0] + u[1] * v[1]) * w.x[0]

    @BilinearForm
    def coupling(phi, v, w):
        # S(v)^T e^T grad(phi): e^T grad phi = (e_z0 phi_z, e_z1 phi_z, e_z2 phi_z, e_r3 phi_r)
        r = w.x[0]
        Sv = _strain(v, r)
        pr, pz = phi.grad[0], phi.grad[1]
        return (w.ez0 * pz * Sv[0] + w.ez1 * pz * Sv[1] + w.ez2 * pz * Sv[2]
                + w.er3 * pr * Sv[3]) * r

    @BilinearForm
    def dielectric(phi, psi, w):
        return (w.epsr * phi.grad[0] * psi.grad[0] + w.epsz * phi.grad[1] * psi.grad[1]) * w.x[0]

    return stiffness, mass, coupling, dielectric


# --------------------------------------------------------------------------- materials
def _iso_c(mat) -> np.ndarray:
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


def _is_piezo(mat) -> bool:
    return hasattr(mat, "epsS")


@dataclass
class FEModel:
    """Assembled coupled system of one stack (reduced DOFs x = [u_free, phi_interior, V])."""

    mesh: StackMesh
    order: int
    skmesh: object
    basis_u: object
    basis_s: object            # scalar basis on the whole mesh (potential numbering, output)
    A0: sp.csr_matrix          # lossless coupled operator
    AL: sp.csr_matrix          # loss part: A = A0 + 1j AL
    B: sp.csr_matrix           # diag(M, 0)
    n_u: int                   # free displacement DOFs
    n_phi: int                 # interior potential DOFs (without V)
    u_free: np.ndarray         # indices into basis_u DOFs
    phi_int: np.ndarray        # indices into basis_s DOFs
    hot_dofs: np.ndarray       # basis_s DOFs tied into V
    tip: np.ndarray            # (N,) functional: area-mean u_z on the tip face
    rear: np.ndarray           # (N,) functional: area-mean u_z on the rear face
    kin_z: np.ndarray          # (N,) bool: axial displacement DOFs (for the KE share)
    level_of_dof: np.ndarray   # (n_u,) level index of each free u DOF (classification)
    mass_diag: np.ndarray      # (n_u,) diagonal of M (weights)
    materials: dict
    coef: dict = field(default_factory=dict)   # per-element coefficient arrays (stress)

    @property
    def N(self) -> int:
        return self.n_u + self.n_phi + 1

    @property
    def iV(self) -> int:
        return self.N - 1

    def scale(self, n: int) -> np.ndarray:
        """Diagonal balancing S = diag(1 (u), s_phi (phi, V)) of the first n DOFs, with
        s_phi^2 mean|K_pp| = mean|K_uu|: the coupled operator mixes N/m ~ 1e10 with
        F ~ 1e-9, and without balancing the charge (a difference of large terms near f_a)
        loses ~3 digits."""
        d = np.abs(self.A0.diagonal())
        out = np.ones(n)
        if n > self.n_u and self.n_phi + 1 > 0:
            out[self.n_u:] = math.sqrt(np.mean(d[:self.n_u]) / np.mean(d[self.n_u:]))
        return out


def _element_coefficients(mesh: StackMesh, materials, nqp: int, elements=None):
    segs = mesh.segments
    tags = mesh.segment_of_element if elements is None else mesh.segment_of_element[elements]
    n = tags.size
    names = ("c00", "c01", "c02", "c11", "c12", "c22", "c33", "rho", "eta",
             "ez0", "ez1", "ez2", "er3", "epsr", "epsz", "tand")
    vals = {k: np.zeros(len(segs)) for k in names}
    for i, s in enumerate(segs):
        mat = materials[s.material]
        if _is_piezo(mat):
            if s.kind != "piezo":
                raise ValueError(f"segments[{i}].material = {s.material!r}: a piezo material on "
                                 "a metal segment; allowed: an isotropic material")
            c = np.asarray(mat.c_voigt_axisym(), dtype=float)
            e = s.poling * np.asarray(mat.e_axisym(), dtype=float)
            eps = np.asarray(mat.epsS_axisym(), dtype=float)
            vals["eta"][i] = 1.0 / mat.Qm
            vals["ez0"][i], vals["ez1"][i], vals["ez2"][i] = e[1, 0], e[1, 1], e[1, 2]
            vals["er3"][i] = e[0, 3]
            vals["epsr"][i], vals["epsz"][i] = eps[0, 0], eps[1, 1]
            vals["tand"][i] = mat.tan_delta
        else:
            if s.kind == "piezo":
                raise ValueError(f"segments[{i}].material = {s.material!r}: a piezo ring needs "
                                 "a piezo material; allowed: PZT-8 or an inline piezo material")
            c = _iso_c(mat)
            vals["eta"][i] = getattr(mat, "loss_factor", 0.0)
        vals["c00"][i], vals["c01"][i], vals["c02"][i] = c[0, 0], c[0, 1], c[0, 2]
        vals["c11"][i], vals["c12"][i], vals["c22"][i] = c[1, 1], c[1, 2], c[2, 2]
        vals["c33"][i] = c[3, 3]
        vals["rho"][i] = mat.rho
    return {k: np.repeat(v[tags][:, None], nqp, axis=1) for k, v in vals.items()}


def build_model(segments, materials, options: FEOptions | None = None, *,
                mesh: StackMesh | None = None) -> FEModel:
    """Mesh the segments and assemble the coupled operators.

    ``materials``: mapping material name -> ``IsotropicMaterial`` / ``PiezoMaterial``
    (duck-typed: rho, E, nu, loss_factor / c_voigt_axisym, e_axisym, epsS_axisym, Qm,
    tan_delta).
    """
    from skfem import (Basis, ElementTriP1, ElementTriP2, ElementVector, FacetBasis,
                       LinearForm, asm)

    opt = options or FEOptions()
    if mesh is None:
        mesh = build_mesh(segments, opt.mesh_size, grading=_opt(opt, "grading", 0.25),
                          min_layer_elements=_opt(opt, "min_layer_elements", 1))
    order = opt.element_order
    if order not in (1, 2):
        raise ValueError(f"fe.element_order = {order}: allowed: 1 or 2")
    for s in mesh.segments:
        if s.material not in materials:
            raise ValueError(f"material = {s.material!r}: not given to the FE; allowed: "
                             f"{', '.join(sorted(materials))}")
    skm = mesh.skfem()
    esc = ElementTriP2() if order == 2 else ElementTriP1()
    intorder = 2 * order + 2
    bu = Basis(skm, ElementVector(esc), intorder=intorder)
    bs = Basis(skm, esc, intorder=intorder)
    nqp = bu.X.shape[1]
    stiffness, mass, coupling, dielectric = _forms()

    co = _element_coefficients(mesh, materials, nqp)
    mech = {k: co[k] for k in ("c00", "c01", "c02", "c11", "c12", "c22", "c33")}
    Kuu = asm(stiffness, bu, **mech)
    KuuL = asm(stiffness, bu, **{k: v * co["eta"] for k, v in mech.items()})
    M = asm(mass, bu, rho=co["rho"])

    pe = mesh.piezo_elements
    r_idx, z_idx = bu.split_indices()
    locs = bs.doflocs
    on_axis = np.abs(locs[0]) < 1e-12
    fixed_u = r_idx[on_axis]
    u_free = np.setdiff1d(np.arange(bu.N), fixed_u)
    if pe.size == 0:
        # purely elastic body (oracle tests): a decoupled dummy V keeps the block layout
        Kup = sp.csr_matrix((bu.N, bs.N))
        Kpp = sp.csr_matrix((bs.N, bs.N))
        KppL = sp.csr_matrix((bs.N, bs.N))
        piezo_dofs = hot = ground = np.zeros(0, dtype=np.int64)
    else:
        bup = Basis(skm, ElementVector(esc), intorder=intorder, elements=pe)
        bsp = Basis(skm, esc, intorder=intorder, elements=pe)
        cp = _element_coefficients(mesh, materials, nqp, elements=pe)
        Kup = asm(coupling, bsp, bup, **{k: cp[k] for k in ("ez0", "ez1", "ez2", "er3")})
        Kpp = asm(dielectric, bsp, epsr=cp["epsr"], epsz=cp["epsz"])
        KppL = asm(dielectric, bsp, epsr=cp["epsr"] * cp["tand"],
                   epsz=cp["epsz"] * cp["tand"])
        piezo_dofs = np.unique(bsp.element_dofs)
        ground, hot = [], []
        for f in mesh.electrodes:
            zl, rl = locs[1, piezo_dofs], locs[0, piezo_dofs]
            on = piezo_dofs[(np.abs(zl - f.z) < 1e-10) & (rl >= f.r_inner - 1e-10)
                            & (rl <= f.r_outer + 1e-10)]
            (hot if f.role == "hot" else ground).append(on)
        hot = np.unique(np.concatenate(hot)) if hot else np.zeros(0, dtype=int)
        ground = np.unique(np.concatenate(ground)) if ground else np.zeros(0, dtype=int)
        if hot.size == 0:
            raise ValueError("electrodes: the hot electrode has no potential DOFs; allowed: "
                             "at least one hot ring face")
        if np.intersect1d(hot, ground).size:
            raise ValueError("electrodes: hot and ground electrodes share DOFs (shorted "
                             "drive); allowed: separate hot and ground faces")
    phi_int = np.setdiff1d(piezo_dofs, np.concatenate([hot, ground]))
    n_u, n_phi = u_free.size, phi_int.size
    N = n_u + n_phi + 1
    # reduction: phi_full = P [phi_int; V]
    rows = np.concatenate([phi_int, hot])
    cols = np.concatenate([np.arange(n_phi), np.full(hot.size, n_phi)])
    P = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(bs.N, n_phi + 1))
    Su = sp.csr_matrix((np.ones(n_u), (u_free, np.arange(n_u))), shape=(bu.N, n_u))

    Kuu_r = (Su.T @ Kuu @ Su)
    KuuL_r = (Su.T @ KuuL @ Su)
    M_r = (Su.T @ M @ Su)
    Kup_r = (Su.T @ Kup @ P)
    Kpp_r = (P.T @ Kpp @ P).tolil()
    if pe.size == 0:
        Kpp_r[n_phi, n_phi] = 1.0
    Kpp_r = Kpp_r.tocsr()
    KppL_r = (P.T @ KppL @ P)
    A0 = sp.bmat([[Kuu_r, Kup_r], [Kup_r.T, -Kpp_r]], format="csr")
    AL = sp.bmat([[KuuL_r, None], [None, KppL_r]], format="csr")
    B = sp.bmat([[M_r, None], [None, sp.csr_matrix((n_phi + 1, n_phi + 1))]], format="csr")

    # ---- functionals: area-mean u_z over the tip (z_max) and rear (z_min) faces
    def face_mean(zf):
        facets = skm.facets_satisfying(lambda x: np.abs(x[1] - zf) < 1e-10)
        fb = FacetBasis(skm, ElementVector(esc), facets=facets, intorder=intorder)
        fbs = FacetBasis(skm, esc, facets=facets, intorder=intorder)
        vec = asm(LinearForm(lambda v, w: v[1] * w.x[0]), fb)
        area = asm(LinearForm(lambda v, w: v * w.x[0]), fbs).sum()
        out = np.zeros(N)
        out[:n_u] = (vec / area)[u_free]
        return out

    kin_z = np.zeros(N, dtype=bool)
    kin_z[:n_u] = np.isin(u_free, z_idx)
    # level of each u DOF: z of its node snapped to the level / mid-level grid
    lv = mesh.z_levels
    grid = np.unique(np.concatenate([lv, 0.5 * (lv[1:] + lv[:-1])]))
    zdof = np.empty(bu.N)
    zdof[r_idx] = locs[1]
    zdof[z_idx] = locs[1]
    level = np.clip(np.searchsorted(grid, zdof[u_free] - 1e-12), 0, grid.size - 1)
    mats = dict(materials)
    model = FEModel(mesh=mesh, order=order, skmesh=skm, basis_u=bu, basis_s=bs,
                    A0=A0, AL=AL, B=B, n_u=n_u, n_phi=n_phi, u_free=u_free, phi_int=phi_int,
                    hot_dofs=hot, tip=face_mean(mesh.z_max), rear=face_mean(mesh.z_min),
                    kin_z=kin_z, level_of_dof=level, mass_diag=M_r.diagonal(),
                    materials=mats, coef=co)
    return model


def _opt(opt, name, default):
    return getattr(opt, name, default)


# --------------------------------------------------------------------------- modal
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


# --------------------------------------------------------------------------- harmonic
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


# --------------------------------------------------------------------------- fields
def full_fields(model: FEModel, x: np.ndarray):
    """Displacement (basis_u DOFs) and potential (basis_s DOFs) of a reduced vector x."""
    u = np.zeros(model.basis_u.N, dtype=x.dtype)
    u[model.u_free] = x[:model.n_u]
    phi = np.zeros(model.basis_s.N, dtype=x.dtype)
    phi[model.phi_int] = x[model.n_u:model.n_u + model.n_phi]
    phi[model.hot_dofs] = x[model.iV]
    return u, phi


def von_mises_peak(model: FEModel, x: np.ndarray, n_phase: int = 16) -> np.ndarray:
    """Peak-over-the-cycle von Mises stress (Pa) at the scalar-basis nodes (L2 projection).

    T = c S + e^T grad(phi) (= c^E S - e^T E); sigma_vm^2 = ((T_rr - T_tt)^2 + (T_tt - T_zz)^2
    + (T_zz - T_rr)^2) / 2 + 3 T_rz^2 of the instantaneous stress Re(T e^{j theta}).
    """
    u, phi = full_fields(model, x)
    bu, bs = model.basis_u, model.basis_s
    co = model.coef
    r = bu.global_coordinates()[0]
    T = []
    for part in (np.real, np.imag):
        uf = bu.interpolate(part(u))
        pf = bs.interpolate(part(phi))
        S = _strain(uf, r)

        class _W:  # coefficient holder with the names the stress helper expects
            pass
        wco = _W()
        for k in ("c00", "c01", "c02", "c11", "c12", "c22", "c33"):
            setattr(wco, k, co[k])
        Tm = _stress_mech(S, wco)
        pz, pr = pf.grad[1], pf.grad[0]
        T.append((Tm[0] + co["ez0"] * pz, Tm[1] + co["ez1"] * pz, Tm[2] + co["ez2"] * pz,
                  Tm[3] + co["er3"] * pr))
    # stress components projected (L2) onto the nodes, then the von Mises peak per node:
    # non-negative by construction (projecting sigma_vm itself can undershoot below 0)
    Tn = [[bs.project(np.asarray(T[p][k])) for k in range(4)] for p in (0, 1)]
    best = np.zeros(bs.N)
    for th in np.linspace(0, np.pi, n_phase, endpoint=False):
        c, s = math.cos(th), -math.sin(th)
        a = [Tn[0][k] * c + Tn[1][k] * s for k in range(4)]
        vm = np.sqrt(0.5 * ((a[0] - a[1]) ** 2 + (a[1] - a[2]) ** 2 + (a[2] - a[0]) ** 2)
                     + 3 * a[3] ** 2)
        best = np.maximum(best, vm)
    return best


def vtu_data(model: FEModel):
    """(points (N, 2) r, z; cells; meshio cell type) on the scalar-basis nodes."""
    bs = model.basis_s
    pts = bs.doflocs.T.copy()
    cells = bs.element_dofs.T.copy()
    return pts, cells, ("triangle6" if model.order == 2 else "triangle")


def node_vector(model: FEModel, u_full: np.ndarray) -> np.ndarray:
    """(N, 3) (u_r, u_z, 0) at the scalar-basis nodes from basis_u DOFs (meshio layout)."""
    r_idx, z_idx = model.basis_u.split_indices()
    out = np.zeros((model.basis_s.N, 3), dtype=u_full.dtype)
    out[:, 0] = u_full[r_idx]
    out[:, 1] = u_full[z_idx]
    return out


# --------------------------------------------------------------------------- checks
def wavelength_warnings(model: FEModel, f_max: float, min_points: float) -> list[str]:
    """Warn when a segment has fewer than ``min_points`` nodes per bar wavelength at f_max."""
    out = []
    hz = model.mesh.element_size_z()
    for i, s in enumerate(model.mesh.segments):
        mat = model.materials[s.material]
        if _is_piezo(mat):
            c = float(mat.vE) if hasattr(mat, "vE") else math.sqrt(mat.c_voigt_axisym()[2, 2] / mat.rho)
        else:
            c = math.sqrt(mat.E / mat.rho)
        lam = c / f_max
        h_r = min(model.mesh.h, max(s.r_outer0, s.r_outer1) - s.r_inner)
        ppw = model.order * lam / max(hz[i], h_r)
        if ppw < min_points:
            out.append(f"mesh too coarse: segment {i} ({s.material}, z {s.z0 * 1e3:.1f}-"
                       f"{s.z1 * 1e3:.1f} mm) has {ppw:.1f} nodes per wavelength at "
                       f"{f_max:.0f} Hz (< {min_points:g}); reduce fe.mesh_size or raise "
                       "fe.element_order")
    return out


# --------------------------------------------------------------------------- stage entry
def materials_of(segments, inline=None) -> dict:
    """name -> material for every segment (``transducer.materials.get_material``)."""
    from .materials import get_material
    return {s.material: get_material(s.material, inline) for s in segments}


def _pick_nodal_plane(planes: np.ndarray, segments) -> float:
    """The nodal plane nearest the centre of the ceramic stack (the flange position)."""
    if planes.size == 0:
        return float("nan")
    pz = [s for s in segments if s.kind == "piezo"]
    zc = 0.5 * (pz[0].z0 + pz[-1].z1)
    return float(planes[np.argmin(np.abs(planes - zc))])


def sweep_frequencies(f_r: float, f_a: float, half_width: float, points: int) -> np.ndarray:
    """The uniform sweep f_r (1 +- half_width) (``points``) plus the dense band around f_r .. f_a
    that tm1d also samples for the BVD fit (600 points over [f_r - df/2, f_a + df/2],
    241 over f_r (1 +- 0.6 %)), sorted and unique."""
    df = f_a - f_r if f_a > f_r else 0.05 * f_r
    f = np.concatenate([np.linspace(f_r * (1 - half_width), f_r * (1 + half_width), points),
                        np.linspace(f_r - 0.5 * df, f_a + 0.5 * df, 600),
                        f_r * (1 + np.linspace(-6, 6, 241) / 1000.0)])
    return np.unique(f)


def analyse(model: FEModel, *, target_hz: float, band=(0.5, 1.5), n_modes: int = 12,
            half_width: float = 0.08, points: int = 801, drive_hz: float | None = None,
            voltage: float = 1.0, method: str = "modal", min_points_per_wavelength=10.0,
            fields: bool = True, progress=None) -> FE2DOutput:
    """Modal + harmonic analysis of an assembled model -> :class:`FE2DOutput`."""
    say = progress or (lambda frac, msg: None)
    say(0.15, "fe2d: short- and open-circuit eigenproblems")
    wm = working_mode(model, target_hz, n_modes, band=band)
    f_r, f_a = wm.f_r_hz, wm.f_a_hz
    warns = wavelength_warnings(model, f_r * (1 + half_width), min_points_per_wavelength)
    if wm.mac < 0.9:
        warns.append(f"fe2d: open-circuit mode matched with MAC {wm.mac:.3f} < 0.9; f_a and "
                     "k_eff^2 are uncertain")
    say(0.3, f"fe2d: admittance sweep ({method}, {points} points)")
    freqs = sweep_frequencies(f_r, f_a, half_width, points)
    if method == "modal":
        Y, _, _ = harmonic_modal(model, freqs, wm.sc)
    elif method == "direct":
        Y, _, _ = harmonic_direct(model, freqs)
    else:
        raise ValueError(f"fe.harmonic_method = {method!r}: allowed: modal, direct")
    f_d = f_r if drive_hz is None else float(drive_hz)
    say(0.45, "fe2d: response at the drive frequency")
    Yd, td, rd, xs = harmonic_direct(model, [f_d], return_fields=True)
    x_d = xs[0]
    vec = wm.sc.vectors[:, wm.index]
    u_tip = float(model.tip[:vec.size] @ vec)
    m_eff = TWO_PI / u_tip ** 2          # mass-normalised per radian -> full revolution
    k_eff = (TWO_PI * f_r) ** 2 * m_eff
    planes = nodal_planes(model, vec)
    C = capacitance(model, f_r / 100.0, lossy=False)
    pts, cells, ctype = vtu_data(model)
    pdata = {}
    if fields:
        say(0.5, "fe2d: fields for VTU")
        xm = np.append(vec, 0.0)
        um, _ = full_fields(model, xm)
        shape = node_vector(model, um)[:, :2]
        pdata["mode_shape"] = shape / np.max(np.abs(shape))
        ud, phid = full_fields(model, x_d * voltage)
        pdata["displacement"] = node_vector(model, ud)[:, :2]
        pdata["potential"] = phid
        pdata["von_mises"] = von_mises_peak(model, x_d * voltage)
    sc = wm.sc
    return FE2DOutput(
        f_r_hz=f_r, f_a_hz=f_a, k_eff2=wm.k_eff2, drive_frequency_hz=f_d, freq_hz=freqs,
        admittance_s=Y, admittance_at_drive_s=complex(Yd[0]),
        tip_displacement_per_volt=complex(td[0]), rear_displacement_per_volt=complex(rd[0]),
        modal_mass_kg=float(m_eff), modal_stiffness_n_per_m=float(k_eff),
        nodal_plane_z_m=_pick_nodal_plane(planes, model.mesh.segments), capacitance_f=C,
        modes_hz=sc.freq_hz[sc.freq_hz > 1e-3 * f_r], mode_kinds=tuple(
            k for k, f in zip(sc.kinds, sc.freq_hz) if f > 1e-3 * f_r),
        mode_axial_share=sc.axial_share[sc.freq_hz > 1e-3 * f_r],
        fe_points=pts, fe_cells=cells, fe_cell_type=ctype, fe_point_data=pdata,
        warnings=tuple(warns))


def solve_fe2d(params, *, progress=None) -> FE2DOutput:
    """The ``fe2d`` fidelity of the transducer stage for a :class:`transducer.Params`."""
    from .geometry import expand_layers
    say = progress or (lambda frac, msg: None)
    opt = params.fe
    segs = expand_layers(params)
    say(0.0, f"fe2d: mesh (h = {opt.mesh_size * 1e3:.2f} mm, P{opt.element_order})")
    with single_thread_blas():
        model = build_model(segs, {sg.material: params.material(sg.material) for sg in segs}, opt)
        sw = params.sweep
        return analyse(model, target_hz=params.target_frequency,
                       band=(sw.search_low, sw.search_high), n_modes=opt.n_modes,
                       half_width=sw.half_width, points=sw.points,
                       drive_hz=params.drive.frequency, voltage=params.drive.voltage_amplitude,
                       method=opt.harmonic_method,
                       min_points_per_wavelength=opt.min_points_per_wavelength, progress=say)


# --------------------------------------------------------------------------- tradeoff
def richardson(h: np.ndarray, f: np.ndarray) -> tuple[float, float]:
    """(f*, p) from three results on a sequence of sizes h1 > h2 > h3, f(h) = f* + C h^p.

    The rate p solves (f1 - f2)/(f2 - f3) = (h1^p - h2^p)/(h2^p - h3^p) (bisection on
    p in [0.3, 12]); Richardson, Phil. Trans. R. Soc. A 210 (1911) 307.
    """
    (h1, h2, h3), (f1, f2, f3) = np.asarray(h, float), np.asarray(f, float)
    ratio = (f1 - f2) / (f2 - f3)
    g = lambda p: (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p) - ratio
    lo, hi = 0.3, 12.0
    if not (g(lo) < 0 < g(hi)):
        raise ValueError(f"richardson: results {f} are not in the asymptotic range "
                         f"(ratio {ratio:.3g}); allowed: monotone convergence")
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) < 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    C = (f2 - f3) / (h2 ** p - h3 ** p)
    return float(f3 - C * h3 ** p), float(p)


def tradeoff(params, sizes=(10e-3, 5e-3, 2.5e-3, 1.25e-3), orders=(1, 2), *,
             reference_sizes=(2.5e-3, 1.25e-3, 0.625e-3), include_tm1d: bool = True,
             progress=None):
    """Speed against accuracy of fe2d over mesh size and element order (and tm1d).

    Returns ``(rows, reference)``: rows of dicts ``label, fidelity, mesh_size_m, order,
    n_dofs, wall_s, f_r_hz, f_r_err, tip_m_per_v, tip_err``. The f_r reference is the
    Richardson extrapolation of P2 on ``reference_sizes``; the tip reference is the finest
    P2 run (the tip amplitude at f_r is set by the losses and converges less regularly).
    wall_s times ``solve_fe2d`` (mesh, assembly, both eigenproblems, sweep, fields) or
    ``solve_tm1d`` - the model alone, without the circuit.
    """
    from dataclasses import replace
    say = progress or (lambda frac, msg: None)
    runs = {}
    todo = sorted({(h, o) for h in sizes for o in orders} | {(h, 2) for h in reference_sizes},
                  key=lambda t: (-t[0], t[1]))
    for k, (h, o) in enumerate(todo):
        say(k / (len(todo) + 1), f"tradeoff: P{o} h = {h * 1e3:.3g} mm")
        p = replace(params, fidelity="fe2d",
                    fe=replace(params.fe, mesh_size=h, element_order=o))
        t0 = time.perf_counter()
        out = solve_fe2d(p)
        wall = time.perf_counter() - t0
        n = _count_dofs(out)
        runs[(h, o)] = (wall, out, n)
    ref_f = [runs[(h, 2)][1].f_r_hz for h in reference_sizes]
    f_ref, rate = richardson(np.array(reference_sizes), np.array(ref_f))
    tip_ref = abs(runs[(min(reference_sizes), 2)][1].tip_displacement_per_volt)
    rows = []
    for o in orders:
        for h in sizes:
            wall, out, n = runs[(h, o)]
            tip = abs(out.tip_displacement_per_volt)
            rows.append(dict(label=f"fe2d P{o} h={h * 1e3:.3g} mm", fidelity="fe2d",
                             mesh_size_m=h, order=o, n_dofs=n, wall_s=wall,
                             f_r_hz=out.f_r_hz, f_r_err=abs(out.f_r_hz / f_ref - 1),
                             tip_m_per_v=tip, tip_err=abs(tip / tip_ref - 1)))
    if include_tm1d:
        from .transfer_matrix import solve_tm1d
        p = replace(params, fidelity="tm1d")
        t0 = time.perf_counter()
        out = solve_tm1d(p)
        wall = time.perf_counter() - t0
        tip = abs(out.tip_displacement_per_volt)
        rows.append(dict(label="tm1d", fidelity="tm1d", mesh_size_m=float("nan"), order=0,
                         n_dofs=0, wall_s=wall, f_r_hz=out.f_r_hz,
                         f_r_err=abs(out.f_r_hz / f_ref - 1), tip_m_per_v=tip,
                         tip_err=abs(tip / tip_ref - 1)))
    say(1.0, "tradeoff: done")
    return rows, dict(f_r_hz=f_ref, rate=rate, tip_m_per_v=tip_ref,
                      sizes=tuple(reference_sizes), f_r_runs=tuple(ref_f))


def _count_dofs(out: FE2DOutput) -> int:
    """Displacement DOFs (2 per node) of a run, from its output mesh."""
    return 2 * int(out.fe_points.shape[0])


def plot_tradeoff(rows, reference, path=None):
    """Error against wall time (log-log), f_r and tip amplitude; returns the Figure."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(9, 4))
    axs = fig.subplots(1, 2)
    for ax, key, title in ((axs[0], "f_r_err", "f_r error vs extrapolated P2"),
                           (axs[1], "tip_err", "tip amplitude error vs finest P2")):
        for o, mk in ((1, "s-"), (2, "o-")):
            rr = [r for r in rows if r["fidelity"] == "fe2d" and r["order"] == o]
            if rr:
                ax.loglog([r["wall_s"] for r in rr], [max(r[key], 1e-9) for r in rr], mk,
                          label=f"fe2d P{o}")
                for r in rr:
                    ax.annotate(f"{r['mesh_size_m'] * 1e3:.3g}", (r["wall_s"], max(r[key], 1e-9)),
                                fontsize=7, textcoords="offset points", xytext=(3, 3))
        for r in rows:
            if r["fidelity"] == "tm1d":
                ax.loglog([r["wall_s"]], [max(r[key], 1e-9)], "r*", ms=12, label="tm1d")
        ax.axhline(1e-3, color="0.6", ls=":", lw=0.8)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("relative error")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=8)
    fig.suptitle(f"transducer speed vs accuracy (reference f_r {reference['f_r_hz']:.1f} Hz, "
                 f"observed P2 rate {reference['rate']:.2f}; labels: h in mm)", fontsize=9)
    fig.tight_layout()
    if path is not None:
        import os
        from pathlib import Path
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.png")
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
    return fig


# --------------------------------------------------------------------------- axis profile
def scalar_basis_from_nodes(points: np.ndarray, cells: np.ndarray, cell_type: str):
    """Rebuild the scalar Lagrange basis of a VTU-style mesh (``vtu_data`` layout) and the map
    node -> basis DOF: returns (basis, perm) with values_on_dofs = values_on_nodes[perm].

    ``points`` (N, 2) (r, z); ``cells`` (M, 3) "triangle" (P1) or (M, 6) "triangle6" (P2,
    vertices first). Nodes are matched to the basis DOF locations by coordinates."""
    from scipy.spatial import cKDTree
    from skfem import Basis, ElementTriP1, ElementTriP2, MeshTri
    if cell_type not in ("triangle", "triangle6"):
        raise ValueError(f"fe_cell_type = {cell_type!r}: allowed: triangle, triangle6")
    pts = np.asarray(points, dtype=float)
    cells = np.asarray(cells, dtype=np.int64)
    vert = np.unique(cells[:, :3])
    inv = np.full(pts.shape[0], -1, dtype=np.int64)
    inv[vert] = np.arange(vert.size)
    mesh = MeshTri(pts[vert].T.copy(), inv[cells[:, :3]].T.copy())
    basis = Basis(mesh, ElementTriP2() if cell_type == "triangle6" else ElementTriP1())
    dist, perm = cKDTree(pts).query(basis.doflocs.T)
    scale = max(float(np.ptp(pts[:, 1])), float(np.ptp(pts[:, 0])), 1e-300)
    if basis.N != pts.shape[0] or np.max(dist) > 1e-9 * scale:
        raise ValueError("fe_points/fe_cells: the nodes do not match a Lagrange "
                         f"{cell_type} basis of the mesh (max distance {np.max(dist):.3g} m)")
    return basis, perm


def axis_mode_profile(basis, uz_dofs: np.ndarray, samples_per_element: int = 8):
    """Axial displacement of a mode on the axis r = 0, per unit tip displacement.

    The FE field u_z (scalar Lagrange DOFs ``uz_dofs`` of ``basis``) is evaluated with
    ``basis.probes`` (exact P1/P2 interpolation inside the containing element;
    ``samples_per_element`` points per axial mesh level interval) on the axis, or - where the
    section is hollow (ring bore) - on the innermost meshed radius r_i at that z. Normalised like the tm1d profile:
    divided by the tip displacement, here the area mean int u_z r dr / int r dr over the tip
    face z = z_max (the same functional as ``FEModel.tip``), so that u(z_max) ~ 1 and the
    profile times the stage's tip amplitude is the driven displacement.
    Returns (z (n,), u (n,), nodes_z (k,)): nodes are the sign changes of u along the samples,
    refined by linear interpolation between neighbouring samples."""
    from skfem import FacetBasis, LinearForm, asm
    mesh = basis.mesh
    p = mesh.p
    zmin, zmax = float(p[1].min()), float(p[1].max())
    lev = np.unique(p[1])
    # samples strictly inside every axial level interval (skfem's element finder refuses
    # points on the boundary), the interval ends nudged in by 1e-9 of the interval
    n = samples_per_element
    s = np.concatenate([[1e-9], (np.arange(n) + 0.5) / n, [1 - 1e-9]])
    z = (lev[:-1, None] + s[None, :] * np.diff(lev)[:, None]).ravel()
    # innermost meshed radius at each z: 0 on the solid axis, r_i inside a ring bore
    tz = p[1, mesh.t]
    tr = p[0, mesh.t].min(axis=0)
    lo, hi = tz.min(axis=0), tz.max(axis=0)
    order = np.argsort(tr)
    r_in = np.empty_like(z)
    for i, zi in enumerate(z):
        hit = order[(lo[order] < zi) & (hi[order] > zi)]
        r_in[i] = tr[hit[0]]
    P = basis.probes(np.vstack([r_in + 1e-9 * float(p[0].max()), z]))
    u = np.asarray(P @ np.asarray(uz_dofs, dtype=float)).ravel()
    tol = 1e-10 * (zmax - zmin)
    facets = mesh.facets_satisfying(lambda x: np.abs(x[1] - zmax) < tol)
    fb = FacetBasis(mesh, basis.elem, facets=facets)
    num = float(asm(LinearForm(lambda v, w: v * w.x[0]), fb) @ uz_dofs)
    den = float(asm(LinearForm(lambda v, w: v * w.x[0]), fb).sum())
    u_tip = num / den
    if not np.isfinite(u_tip) or abs(u_tip) < 1e-12 * max(float(np.max(np.abs(u))), 1e-300):
        raise ValueError("mode: the tip face does not move (u_tip = 0); no tip-normalised "
                         "profile")
    u = u / u_tip
    nodes = []
    for k in np.nonzero(np.sign(u[:-1]) * np.sign(u[1:]) < 0)[0]:
        nodes.append(z[k] - u[k] * (z[k + 1] - z[k]) / (u[k + 1] - u[k]))
    nodes += [z[k] for k in np.nonzero(u[1:-1] == 0.0)[0] + 1]
    return z, u, np.array(sorted(nodes))


def mode_profile_extras(params, out: FE2DOutput) -> dict:
    """Result keyword arguments for the fe2d working-mode figure (``transducer.Result``):
    the FE axis profile (:func:`axis_mode_profile` of the SC working mode from the VTU
    ``mode_shape`` field), its nodal planes, the tm1d profile of the same design as reference
    (``mode_profile_ref_*``), the config sections and electrode faces for shading.

    ``transducer.solve`` merges this into the fe2d Result (``extra.update(...)``)."""
    from .geometry import electrode_planes, expand_layers, layer_sections
    from .transfer_matrix import solve_tm1d
    d = {}
    if "mode_shape" in out.fe_point_data:
        basis, perm = scalar_basis_from_nodes(out.fe_points, out.fe_cells, out.fe_cell_type)
        uz = np.asarray(out.fe_point_data["mode_shape"])[:, 1][perm]
        z, u, nodes = axis_mode_profile(basis, uz)
        d.update(mode_profile_z_m=z, mode_profile_u=u, nodal_planes_z_m=nodes)
    try:
        ref = solve_tm1d(dataclasses.replace(params, fidelity="tm1d")).profile
        d.update(mode_profile_ref_z_m=np.asarray(ref.z_m), mode_profile_ref_u=np.asarray(ref.u))
    except ValueError:
        pass  # tm1d finds no working mode for this design: no reference curve
    sec = layer_sections(params)
    d.update(section_labels=tuple(s[0] for s in sec),
             section_z_m=np.array([[s[1], s[2]] for s in sec]),
             electrode_z_m=electrode_planes(expand_layers(params)))
    return d
