"""``beam`` fidelity: the V as a plane frame of two beams, modal and harmonic base excitation.

Each leg is split into ``n_el`` two-node plane-frame elements (axial u, transverse w, rotation
theta per node). Bending uses the shear-deformable (Timoshenko) two-node element with
interdependent interpolation, which is exact for a statically loaded uniform Timoshenko beam
(Przemieniecki, "Theory of Matrix Structural Analysis", 1968, s5.6):

    K_b = EI / ((1 + Phi) l^3) [[12, 6l, -12, 6l], [6l, (4+Phi) l^2, -6l, (2-Phi) l^2],
                                [-12, -6l, 12, -6l], [6l, (2-Phi) l^2, -6l, (4+Phi) l^2]]
    Phi = 12 E I / (kappa G A l^2)

with Cowper's shear coefficient of a rectangle kappa = 10 (1 + nu) / (12 + 11 nu)
(Cowper, J. Appl. Mech. 33, 335, 1966). ``theory="euler-bernoulli"`` sets Phi = 0 and drops the
rotary inertia. Mass: consistent cubic translational mass rho A l / 420 [...] plus (Timoshenko)
the rotary inertia rho I / (30 l) [...] (Przemieniecki s11.3); axial: linear bar, EA/l and
rho A l / 6 [[2, 1], [1, 2]]. The legs share the tip node rigidly (same rotation); an optional
lumped tip mass sits there.

Base excitation: both root nodes move with the base, u = (0, U_b) in (t, n), no rotation (the
roots are clamped into the base block, which translates with the transducer's rear face).
Structural damping K (1 + j eta). With free DOFs f and prescribed p:

    (K*_ff - w^2 M_ff) u_f = -(K*_fp - w^2 M_fp) u_p

The rotor contact does not load the tip in this linear analysis (the contact force is small
next to the frame's dynamic stiffness; stated in docs/rotary.md).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from .geometry import VGeometry


def cowper_kappa_rectangle(nu: float) -> float:
    """Cowper (1966) shear coefficient of a rectangular section: 10 (1 + nu) / (12 + 11 nu)."""
    return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)


def frame_element(E, G, rho, A, I, kappa, l, *, timoshenko=True):
    """Local 6x6 stiffness and mass of a plane-frame element, DOFs (u1, w1, th1, u2, w2, th2)."""
    phi = 12.0 * E * I / (kappa * G * A * l * l) if timoshenko else 0.0
    k = np.zeros((6, 6))
    m = np.zeros((6, 6))
    ax = [0, 3]
    k[np.ix_(ax, ax)] = E * A / l * np.array([[1.0, -1.0], [-1.0, 1.0]])
    m[np.ix_(ax, ax)] = rho * A * l / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    b = [1, 2, 4, 5]
    kb = np.array([[12.0, 6 * l, -12.0, 6 * l],
                   [6 * l, (4 + phi) * l * l, -6 * l, (2 - phi) * l * l],
                   [-12.0, -6 * l, 12.0, -6 * l],
                   [6 * l, (2 - phi) * l * l, -6 * l, (4 + phi) * l * l]])
    k[np.ix_(b, b)] = E * I / ((1.0 + phi) * l ** 3) * kb
    mb = rho * A * l / 420.0 * np.array([[156.0, 22 * l, 54.0, -13 * l],
                                          [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                                          [54.0, 13 * l, 156.0, -22 * l],
                                          [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])
    if timoshenko:
        mb = mb + rho * I / (30.0 * l) * np.array([[36.0, 3 * l, -36.0, 3 * l],
                                                   [3 * l, 4 * l * l, -3 * l, -l * l],
                                                   [-36.0, -3 * l, 36.0, -3 * l],
                                                   [3 * l, -l * l, -3 * l, 4 * l * l]])
    m[np.ix_(b, b)] = mb
    return k, m


def _rotation(e):
    """6x6 global->local transform for an element along unit vector e = (e_t, e_n)."""
    c, s = e
    r = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    T = np.zeros((6, 6))
    T[:3, :3] = r
    T[3:, 3:] = r
    return T


def assemble_frame(geom: VGeometry, E, nu, rho, *, n_el=24, theory="timoshenko", tip_mass=0.0):
    """Global K, M of the V frame. Node 0 = tip, then leg 1 (tip->root), then leg 2.

    Returns (K, M, root_nodes, points) with DOFs 3*node + (0: u_t, 1: u_n, 2: theta).
    """
    G = E / (2.0 * (1.0 + nu))
    A, I = geom.area, geom.second_moment_in_plane
    kappa = cowper_kappa_rectangle(nu)
    timo = theory == "timoshenko"
    pts = [np.zeros(2)]
    elems = []
    for leg in (1, 2):
        L = geom.leg_length_1 if leg == 1 else geom.leg_length_2
        e = geom.unit(leg)
        prev = 0
        for j in range(1, n_el + 1):
            pts.append(-L * j / n_el * e)
            cur = len(pts) - 1
            elems.append((cur, prev, e, L / n_el))   # element from root side to tip side
            prev = cur
    roots = [n_el, 2 * n_el]
    ndof = 3 * len(pts)
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    for a, b, e, l in elems:
        kl, ml = frame_element(E, G, rho, A, I, kappa, l, timoshenko=timo)
        T = _rotation(e)
        dofs = [3 * a, 3 * a + 1, 3 * a + 2, 3 * b, 3 * b + 1, 3 * b + 2]
        K[np.ix_(dofs, dofs)] += T.T @ kl @ T
        M[np.ix_(dofs, dofs)] += T.T @ ml @ T
    M[0, 0] += tip_mass
    M[1, 1] += tip_mass
    return K, M, roots, np.array(pts)


def frame_response(geom: VGeometry, E, nu, rho, frequency_hz, *, loss_factor=5e-3, n_el=24,
                   theory="timoshenko", tip_mass=0.0, n_modes=8):
    """Modes (roots clamped) and the tip response to a unit base motion along +n.

    Returns dict: ``modes_hz`` (n_modes,), ``mode_tip`` (n_modes, 2) contact-point (t, n)
    displacement of each mass-normalised mode, ``tip_per_base`` complex (2,) = (u_t, u_n) of the
    contact point (outer tip corner, rigidly attached to the joint) per unit base displacement.
    """
    K, M, roots, pts = assemble_frame(geom, E, nu, rho, n_el=n_el, theory=theory,
                                      tip_mass=tip_mass)
    ndof = K.shape[0]
    p = np.array([3 * r + k for r in roots for k in range(3)])
    f = np.setdiff1d(np.arange(ndof), p)
    up = np.zeros(p.size)
    up[1::3] = 1.0                      # u_n = 1 at each root, u_t = theta = 0
    Kff, Mff = K[np.ix_(f, f)], M[np.ix_(f, f)]
    lam, vec = scipy.linalg.eigh(Kff, Mff)
    lam = np.clip(lam, 0.0, None)
    nm = min(n_modes, lam.size)
    modes_hz = np.sqrt(lam[:nm]) / (2 * np.pi)
    # tip is node 0 -> DOFs 0, 1 are the first two free DOFs
    tip_idx = [int(np.searchsorted(f, 0)), int(np.searchsorted(f, 1))]
    mode_tip = vec[tip_idx, :nm].T
    w = 2 * np.pi * frequency_hz
    Ks = (1.0 + 1j * loss_factor) * K
    A = Ks[np.ix_(f, f)] - w * w * Mff
    rhs = -(Ks[np.ix_(f, p)] - w * w * M[np.ix_(f, p)]) @ up
    uf = np.linalg.solve(A, rhs)
    # contact point = outer tip corner, rigidly offset by d along +n from the joint node:
    # u(contact) = u(joint) + theta x (0, d) = (u_t - theta d, u_n)
    d = geom.contact_offset
    th_idx = int(np.searchsorted(f, 2))
    tip = np.array([uf[tip_idx[0]] - uf[th_idx] * d, uf[tip_idx[1]]])
    mode_tip = np.column_stack([mode_tip[:, 0] - vec[th_idx, :nm] * d, mode_tip[:, 1]])
    return {"modes_hz": modes_hz, "mode_tip": mode_tip, "tip_per_base": tip, "points": pts}
