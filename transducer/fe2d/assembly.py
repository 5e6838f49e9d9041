"""Assembly of the coupled fe2d system of one stack: mesh, bases, operators, functionals.

Reduced unknowns x = [u_free, phi_interior, V]: u_r = 0 on the axis; all potential DOFs on
the hot electrode faces are tied into one unknown V, ground faces are eliminated (phi = 0).
Operators A = A0 + j A_L (losses: c^E (1 + j/Qm), eps^S (1 - j tan d), metal c (1 + j eta);
DESIGN.md s3) and B = diag(M, 0) (see the package doc).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..fe_params import FEOptions
from ..mesh import StackMesh, build_mesh
from .forms import is_piezo, iso_stiffness, weak_forms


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
        if is_piezo(mat):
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
            c = iso_stiffness(mat)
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
    stiffness, mass, coupling, dielectric = weak_forms()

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



def materials_of(segments, inline=None) -> dict:
    """name -> material for every segment (``transducer.materials.get_material``)."""
    from ..materials import get_material
    return {s.material: get_material(s.material, inline) for s in segments}
