"""``fe3d`` fidelity: 3D linear elasticity of the V-block (scikit-fem), modal + harmonic.

Mesh (``v_block_mesh``): the plane V is cut into three quadrilateral blocks - the rhombus where
the two leg strips overlap at the tip, and the two leg trapezoids down to the root faces - each
meshed by a structured bilinear (transfinite) grid with matching node rows on the shared edges,
split into triangles, extruded through the leg thickness and every prism cut into three
tetrahedra. The cut of each quad side face runs from its lower-numbered bottom vertex to the
higher-numbered top vertex, so neighbouring prisms agree on the diagonal and the mesh is
conforming (Dompierre et al., "How to subdivide pyramids, prisms and hexahedra into tetrahedra",
8th Int. Meshing Roundtable, 1999).

Physics: div sigma + w^2 rho u = 0, sigma = lambda tr(eps) I + 2 mu eps, Lagrange P1/P2
tetrahedra (``ElementVector(ElementTetP2())``). Modal: roots clamped, K phi = w^2 M phi
(shift-invert Lanczos, scipy ``eigsh``). Harmonic base excitation: the root faces move rigidly
with the base, u = (0, 1, 0) per unit base amplitude; structural damping K (1 + j eta);
(K* - w^2 M) u = 0 with the prescribed root DOFs; solved by mode acceleration on the clamped
modes (one real LU of K_ff shared with the eigensolver). The drive tip (contact) is the
outer tip corner of the V at mid-thickness.

Coordinates: x = t (tangential), y = n (axis, toward the rotor), z = thickness (geometry.py).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse.linalg as spla

from .geometry import VGeometry


def _block_grid(c00, c10, c11, c01, na, nb):
    """Bilinear grid of (na+1) x (nb+1) points; c00->c10 is direction a, c00->c01 direction b."""
    a = np.linspace(0.0, 1.0, na + 1)[:, None, None]
    b = np.linspace(0.0, 1.0, nb + 1)[None, :, None]
    c00, c10, c11, c01 = (np.asarray(c, float) for c in (c00, c10, c11, c01))
    return ((1 - a) * (1 - b) * c00 + a * (1 - b) * c10 + a * b * c11 + (1 - a) * b * c01)


def planar_mesh(blocks, tol):
    """Triangles of structured quad blocks [(c00, c10, c11, c01, na, nb), ...]; shared points
    merged within ``tol``. Returns (points (N, 2), triangles (M, 3))."""
    pts, tris = [], []
    off = 0
    for c00, c10, c11, c01, na, nb in blocks:
        g = _block_grid(c00, c10, c11, c01, na, nb)
        idx = off + np.arange((na + 1) * (nb + 1)).reshape(na + 1, nb + 1)
        pts.append(g.reshape(-1, 2))
        for i in range(na):
            for j in range(nb):
                p, q, r, s = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
                tris.append((p, q, r))
                tris.append((p, r, s))
        off += (na + 1) * (nb + 1)
    pts = np.vstack(pts)
    key = np.round(pts / tol).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)                  # keep first-seen ordering
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    newpts = pts[first[order]]
    tris = rank[inv.ravel()][np.array(tris)]
    return newpts, tris


def extrude_to_tets(pts2, tris, z):
    """Extrude triangles through the levels ``z`` and cut each prism into 3 tetrahedra.

    Returns (points (N, 3), tets (M, 4)) with positive orientation."""
    n2 = pts2.shape[0]
    nz = len(z)
    pts = np.column_stack([np.tile(pts2, (nz, 1)), np.repeat(z, n2)])
    tris = np.sort(tris, axis=1)               # a < b < c -> consistent face diagonals
    tets = []
    for k in range(nz - 1):
        a, b, c = (tris[:, i] + k * n2 for i in range(3))
        a2, b2, c2 = a + n2, b + n2, c + n2
        tets += [np.column_stack([a, b, c, c2]), np.column_stack([a, b, b2, c2]),
                 np.column_stack([a, a2, b2, c2])]
    tets = np.vstack(tets)
    p = pts[tets]
    vol = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])
    neg = vol < 0
    tets[neg, 0], tets[neg, 1] = tets[neg, 1].copy(), tets[neg, 0].copy()
    if np.any(np.abs(vol) < 1e-12 * np.max(np.abs(vol))):
        raise ValueError("degenerate tetrahedron in the extruded mesh (geometry too thin for the "
                         "mesh size)")
    return pts, tets


def _levels(t, h):
    nz = max(2, 2 * int(math.ceil(t / h / 2.0)))          # even: a node layer at mid-thickness
    return np.linspace(-t / 2.0, t / 2.0, nz + 1)


def v_block_mesh(geom: VGeometry, h):
    """Tetra mesh of the V-block (points (N, 3), tets (M, 4)) and its tip point (3,).

    Blocks (module docstring): rhombus P_o, Q_1, P_c, Q_2 and leg trapezoids to the roots."""
    a, w = geom.half_angle_rad, geom.width
    e1, e2 = geom.unit(1), geom.unit(2)
    m1 = np.array([math.cos(a), -math.sin(a)])          # leg 1 normal toward the crotch
    m2 = np.array([-math.cos(a), -math.sin(a)])
    Po = np.array([0.0, w / (2 * math.sin(a))])
    Pc = np.array([0.0, -w / (2 * math.sin(a))])
    Q1 = np.array([-w / (2 * math.cos(a)), 0.0])
    Q2 = np.array([w / (2 * math.cos(a)), 0.0])
    inner_min = w / (2 * math.tan(a))
    for leg, L in ((1, geom.leg_length_1), (2, geom.leg_length_2)):
        if L <= inner_min + 0.5 * w:
            raise ValueError(f"oscillator.leg_length (leg {leg}) = {L} m: too short for the "
                             f"width and angle (the legs' overlap reaches {inner_min:.4g} m down "
                             f"the leg); allowed: > {inner_min + 0.5 * w:.4g} m")
    nw = max(1, int(math.ceil(w / h)))
    blocks = [(Po, Q1, Pc, Q2, nw, nw)]
    for L, e, m, Q in ((geom.leg_length_1, e1, m1, Q1), (geom.leg_length_2, e2, m2, Q2)):
        Ro = -L * e - 0.5 * w * m
        Ri = -L * e + 0.5 * w * m
        nl = max(1, int(math.ceil((L - inner_min) / h)))
        blocks.append((Q, Ro, Ri, Pc, nl, nw))
    p2, t2 = planar_mesh(blocks, tol=1e-9 * max(geom.leg_length_1, w))
    pts, tets = extrude_to_tets(p2, t2, _levels(geom.thickness, h))
    return pts, tets, np.array([Po[0], Po[1], 0.0])


def bar_mesh(length, width, thickness, h):
    """Tetra mesh of a straight prismatic bar along x (0..length), y in [-w/2, w/2]."""
    nl = max(1, int(math.ceil(length / h)))
    nw = max(1, int(math.ceil(width / h)))
    blocks = [((0.0, -width / 2), (length, -width / 2), (length, width / 2), (0.0, width / 2),
               nl, nw)]
    p2, t2 = planar_mesh(blocks, tol=1e-9 * length)
    return extrude_to_tets(p2, t2, _levels(thickness, h))


def _skfem_matrices(pts, tets, E, nu, rho, order):
    import skfem
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    mesh = skfem.MeshTet(np.ascontiguousarray(pts.T), np.ascontiguousarray(tets.T))
    elem = skfem.ElementTetP2() if order == 2 else skfem.ElementTetP1()
    basis = skfem.Basis(mesh, skfem.ElementVector(elem))
    lam, mu = lame_parameters(E, nu)
    K = linear_elasticity(lam, mu).assemble(basis)

    @skfem.BilinearForm
    def mass(u, v, w):
        return rho * skfem.helpers.dot(u, v)

    M = mass.assemble(basis)
    return mesh, basis, K.tocsr(), M.tocsr()


def modal(K, M, free, n_modes, sigma, lu=None):
    """Lowest ``n_modes`` eigenpairs of (K_ff, M_ff) by shift-invert Lanczos about ``sigma``.

    ``lu``: a factorisation of K_ff (sigma = 0) to reuse, e.g. for the static solve."""
    Kf = K[free][:, free]
    Mf = M[free][:, free]
    k = min(n_modes, Kf.shape[0] - 2)
    if lu is not None:
        op = spla.LinearOperator(Kf.shape, matvec=lu.solve, dtype=float)
        lam, vec = spla.eigsh(Kf, k=k, M=Mf, sigma=0.0, which="LM", OPinv=op)
    else:
        lam, vec = spla.eigsh(Kf, k=k, M=Mf, sigma=sigma, which="LM")
    order = np.argsort(lam)
    return np.clip(lam[order], 0.0, None), vec[:, order]


def bar_modes(length, width, thickness, E, nu, rho, *, h, order=2, n_modes=6):
    """Cantilever bar (x = 0 clamped): frequencies (Hz) and axial share of each mode's |u|^2."""
    pts, tets = bar_mesh(length, width, thickness, h)
    mesh, basis, K, M = _skfem_matrices(pts, tets, E, nu, rho, order)
    D = basis.get_dofs(lambda x: np.isclose(x[0], 0.0, atol=1e-9 * length)).all()
    free = np.setdiff1d(np.arange(K.shape[0]), D)
    sig = (2 * math.pi * 10.0) ** 2
    lam, vec = modal(K, M, free, n_modes, sig)
    u = np.zeros((K.shape[0], vec.shape[1]))
    u[free] = vec
    ux = u[basis.nodal_dofs[0]]
    tot = sum(u[basis.nodal_dofs[i]] ** 2 for i in range(3)).sum(axis=0)
    share = (ux ** 2).sum(axis=0) / tot
    return np.sqrt(lam) / (2 * math.pi), share, K.shape[0]


def root_faces(geom: VGeometry):
    """Indicator x -> bool of the two root faces (leg ends on the base block)."""
    roots = []
    for leg, L in ((1, geom.leg_length_1), (2, geom.leg_length_2)):
        roots.append((geom.unit(leg), L, -1.0 if leg == 1 else 1.0))

    def on_root(x):
        hit = np.zeros(x.shape[1:], dtype=bool)
        for e, L, side in roots:
            s = -(e[0] * x[0] + e[1] * x[1])
            hit |= np.isclose(s, L, atol=1e-7 * L) & (side * x[0] > 0)
        return hit
    return on_root


def v_block_modal(geom: VGeometry, E, nu, rho, *, h, order=2, n_modes=8):
    """Mesh, assemble and solve the clamped-root eigenproblem of the V-block.

    Returns dict: pts, tets, tip, basis, K, M, D (root DOFs), free, lu (of K_ff), lam, vec."""
    pts, tets, tip = v_block_mesh(geom, h)
    mesh, basis, K, M = _skfem_matrices(pts, tets, E, nu, rho, order)
    D = basis.get_dofs(root_faces(geom)).all()
    if D.size == 0:
        raise RuntimeError("fe3d: no root-face DOFs found")
    free = np.setdiff1d(np.arange(K.shape[0]), D)
    lu = spla.splu(K[free][:, free].tocsc())
    lam, vec = modal(K, M, free, n_modes, 0.0, lu=lu)
    return {"pts": pts, "tets": tets, "tip": tip, "basis": basis, "K": K, "M": M, "D": D,
            "free": free, "lu": lu, "lam": lam, "vec": vec}


def v_block_response(geom: VGeometry, E, nu, rho, frequency_hz, *, h, order=2, n_modes=8,
                     loss_factor=5e-3, direct=False):
    """Modes (roots clamped) and harmonic response of the V-block to a unit base motion (+n).

    ``direct``: solve the damped harmonic system by complex sparse LU instead of the mode
    acceleration (reference for the tests; much slower).
    Returns dict: modes_hz, mode_tip (n, 3) tip (t, n, z) of each mode, tip_per_base complex
    (2,) (u_t, u_n) at the tip corner, points,
    tets, point_data (mode shapes and the harmonic response, for VTU), n_dofs.
    """
    mo = v_block_modal(geom, E, nu, rho, h=h, order=order, n_modes=n_modes)
    pts, tets, tip, basis, K, M = (mo[k] for k in ("pts", "tets", "tip", "basis", "K", "M"))
    D, free, lu, lam, vec = (mo[k] for k in ("D", "free", "lu", "lam", "vec"))
    nd = K.shape[0]
    w = 2 * math.pi * frequency_hz
    # base motion: u = u_rig + v, u_rig = (0, 1, 0) everywhere (K u_rig = 0); then
    # (K* - w^2 M)_ff v = w^2 (M u_rig)_f, solved by mode acceleration (retained modes exact,
    # the others quasi-static): v = K^-1 f / (1 + j eta)
    #   + sum_k phi_k (phi_k . f) [1 / (w_k^2 (1 + j eta) - w^2) - 1 / (w_k^2 (1 + j eta))]
    rig = np.zeros(nd)
    rig[basis.nodal_dofs[1]] = 1.0
    if order == 2:
        rig[basis.edge_dofs[1]] = 1.0
    x = rig.astype(complex)
    if direct:
        A = ((1.0 + 1j * loss_factor) * K - w * w * M).tocsr()
        rhs = -(A[free][:, D] @ x[D])
        x[free] = spla.spsolve(A[free][:, free].tocsc(), rhs)
    else:
        f = w * w * (M @ rig)[free]
        ceta = 1.0 + 1j * loss_factor
        v = lu.solve(f) / ceta
        pf = vec.T @ f
        lam_s = np.maximum(lam, 1e-30)
        v = v + vec @ (pf * (1.0 / (lam_s * ceta - w * w) - 1.0 / (lam_s * ceta)))
        x[free] += v
    vi = int(np.argmin(np.sum((pts - tip) ** 2, axis=1)))
    tip_u = np.array([x[basis.nodal_dofs[0][vi]], x[basis.nodal_dofs[1][vi]]])
    mode_tip = np.zeros((vec.shape[1], 3))
    for c in range(3):
        full = np.zeros(nd)
        for i in range(vec.shape[1]):
            full[free] = vec[:, i]
            mode_tip[i, c] = full[basis.nodal_dofs[c][vi]]
    nv = pts.shape[0]
    pdata = {}
    u = np.zeros((nd, vec.shape[1]))
    u[free] = vec
    for i in range(min(vec.shape[1], 6)):
        m = np.column_stack([u[basis.nodal_dofs[c]][:, i] for c in range(3)])
        pdata[f"mode{i + 1}_{math.sqrt(lam[i]) / (2 * math.pi):.0f}Hz"] = m / np.max(np.abs(m))
    pdata["harmonic_real"] = np.column_stack([x[basis.nodal_dofs[c]].real for c in range(3)])
    pdata["harmonic_imag"] = np.column_stack([x[basis.nodal_dofs[c]].imag for c in range(3)])
    return {"modes_hz": np.sqrt(lam) / (2 * math.pi), "tip_per_base": tip_u, "points": pts[:nv],
            "tets": tets, "point_data": pdata, "n_dofs": nd, "mode_tip": mode_tip}
