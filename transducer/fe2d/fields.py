"""Field output of the fe2d model: full DOF vectors, von Mises stress, VTU arrays, axis probes."""
from __future__ import annotations

import math

import numpy as np

from .assembly import FEModel
from .forms import strain, stress_mech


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
        S = strain(uf, r)

        class _W:  # coefficient holder with the names the stress helper expects
            pass
        wco = _W()
        for k in ("c00", "c01", "c02", "c11", "c12", "c22", "c33"):
            setattr(wco, k, co[k])
        Tm = stress_mech(S, wco)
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



def mode_axis_profile(points, cells, cell_type: str, mode_shape):
    """:func:`axis_mode_profile` of a VTU ``mode_shape`` field ((N, 2) u_r, u_z on the nodes
    ``points``/``cells`` of :func:`vtu_data`): the basis rebuilt by
    :func:`scalar_basis_from_nodes`. Returns (z, u per unit tip, nodal planes z)."""
    basis, perm = scalar_basis_from_nodes(points, cells, cell_type)
    return axis_mode_profile(basis, np.asarray(mode_shape)[:, 1][perm])
