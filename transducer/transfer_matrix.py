"""``tm1d``: 1D transfer-matrix (Mason) model of the layered stack and horn.

Each axial segment is a 1D bar (plane cross-sections, no lateral inertia). A uniform element
of length L, area A, complex modulus M and density rho has the exact dynamic stiffness
(end forces F = K u, F_0 = -N(0), F_1 = N(L), N the axial force; k = w sqrt(rho / M))

    K_bar = (M A k / sin kL) [[cos kL, -1], [-1, cos kL]]        (Mason 1948; Graff 1975 s2.1)

A piezo ring (33 bar, electrodes on its end faces, D uniform because div D = 0) obeys
T = c^D S - h D, E = -h S + beta D with the rod constants c^D = 1/s33^D, h = g33/s33^D,
beta = 1/(eps33^T (1 - k33^2)) (IEEE Std 176-1987). Eliminating D with the ring voltage
V_r = V_rear - V_front = beta L D - h (u_1 - u_0) gives the Mason element

    F = [K_bar(c^D) - (h^2 A / (beta L)) [[1, -1], [-1, 1]]] u + p sigma (h A / (beta L)) [1, -1]^T V
    Q_hot = C0 V - b^T u,      C0 = A / (beta L) (clamped capacitance of one ring)

(p = poling sign, sigma = V_r per volt of drive, see :mod:`transducer.geometry`). Assembling all
elements on the interface nodes (free ends: no external force) gives the tridiagonal system
K(w) x = B and the input admittance of the rings in parallel

    u = -x V,   Y(w) = j w (C0_total + B^T K(w)^-1 B).

Losses (DESIGN.md s3): c^E (1 + j/Qm) and eps^S (1 - j tan d) in the ceramic (h real, so
c^D = c^E + h^2 eps^S is complex), E (1 + j eta) in the metals. Cone and exponential horn
sections are cut into ``tm1d.horn_slices`` uniform slices of the mid-slice area (error ~ 1/n^2;
the step horn is exact). The tridiagonal system is solved by a Thomas sweep vectorised over
frequency.

Optional lateral inertia (``tm1d.lateral_inertia = "rayleigh_love"``, Graff 1975 s8.2): the
axial force becomes N = A (M u' + rho nu^2 r_g^2 u''_tt'), i.e. the element modulus is
M - rho nu^2 r_g^2 w^2 in the same exact element (r_g^2 = (r_o^2 + r_i^2) / 2; for a ring
nu = -s13^E / s33^E). The modal mass keeps rho A phi^2 (lateral kinetic energy left out).

f_r / f_a are the short-circuit / open-circuit eigenfrequencies of the *lossless* model:
poles / zeros of the susceptance w C_eff(w) (Foster: dB/dw > 0, so a pole is a + -> - sign
change of C_eff and a zero a - -> + change); brentq refines them. The working mode is the
resonance nearest ``target_frequency`` inside the search band, f_a the next zero above it.

Working mode shape: the node values phi of the short-circuit mode (:func:`mode_shape`) fix the
exact field inside every element (:func:`element_field`: the element's transfer matrix acting on
the state vector (u, N)), sampled by :func:`mode_profile` into u(z), strain u'(z), axial stress
T(z) and the nodal planes (zeros of u).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .geometry import Segment, electrode_signs, expand_layers
from .materials import IsotropicMaterial, PiezoMaterial, get_material


@dataclass(frozen=True)
class Stack1D:
    """Element arrays of the 1D model (one entry per uniform element, rear to front)."""

    z: np.ndarray          # (n + 1,) node positions, m
    L: np.ndarray          # (n,) lengths, m
    A: np.ndarray          # (n,) areas, m^2
    rho: np.ndarray        # (n,) densities
    M: np.ndarray          # (n,) complex modulus (c^D for piezo), Pa
    M0: np.ndarray         # (n,) lossless modulus
    hsq: np.ndarray        # (n,) complex h^2 A / (beta L) (0 for metal), N/m
    hsq0: np.ndarray
    b: np.ndarray          # (n,) complex p sigma h A / (beta L) (0 for metal), N/V
    b0: np.ndarray
    C0: complex            # total clamped capacitance (complex: tan d), F
    C0_lossless: float
    is_piezo: np.ndarray   # (n,) bool
    stack_center_z: float  # centre of the piezo rings, m
    rl: np.ndarray | None = None  # (n,) Rayleigh-Love term rho nu^2 r_g^2 (kg/m), or None

    def k_lossless(self, w: float) -> np.ndarray:
        """Wavenumbers of the lossless elements at w (rad/s), Rayleigh-Love if enabled."""
        return w * np.sqrt(self.rho / self.modulus(w, lossless=True))

    def modulus(self, w, lossless: bool = False):
        """Element modulus; with lateral inertia M - rho nu^2 r_g^2 w^2 (shape (nf, n) for
        an array w, (n,) for a scalar)."""
        M = self.M0 if lossless else self.M
        if self.rl is None:
            return M if np.ndim(w) == 0 else np.broadcast_to(M, (np.size(w), M.size))
        w = np.asarray(w, dtype=float)
        return M - self.rl * (w[..., None] ** 2 if w.ndim else w ** 2)


def build_stack(params, segments: tuple[Segment, ...] | None = None) -> Stack1D:
    """Element arrays of ``params`` (a :class:`transducer.Params`)."""
    segs = expand_layers(params) if segments is None else segments
    nsl = params.tm1d.horn_slices
    sig = electrode_signs(segs)
    L, A, rho, M, M0, hsq, hsq0, b, b0, pz, rl = ([] for _ in range(11))
    lateral = params.tm1d.lateral_inertia == "rayleigh_love"
    z = [segs[0].z0]
    C0 = 0.0 + 0.0j
    C00 = 0.0
    jpz = 0
    zpz = []
    for s in segs:
        mat = params.material(s.material)
        if s.kind == "piezo":
            assert isinstance(mat, PiezoMaterial)
            area = float(s.area(s.z0))
            eps0 = mat.eps33_bar
            eps = eps0 * (1.0 - 1j * mat.tan_delta)
            h = mat.h33
            cE = (1.0 / mat.s33E) * (1.0 + 1j / mat.Qm)
            cD = cE + h * h * eps
            cD0 = 1.0 / mat.s33D
            sgn = s.poling * sig[jpz]
            jpz += 1
            L.append(s.length); A.append(area); rho.append(mat.rho)
            M.append(cD); M0.append(cD0)
            # 33 bar lateral contraction S1 = (s13^E / s33^E) S3 (short-circuit ratio)
            nu_p = -mat.sE[0, 2] / mat.s33E
            rl.append(mat.rho * nu_p ** 2 * 0.5 * (s.r_outer0 ** 2 + s.r_inner ** 2))
            hsq.append(h * h * area * eps / s.length); hsq0.append(h * h * area * eps0 / s.length)
            b.append(sgn * h * area * eps / s.length); b0.append(sgn * h * area * eps0 / s.length)
            C0 += area * eps / s.length
            C00 += area * eps0 / s.length
            pz.append(True)
            z.append(s.z1)
            zpz.append(0.5 * (s.z0 + s.z1))
            continue
        assert isinstance(mat, IsotropicMaterial)
        n = 1 if s.profile == "uniform" else nsl
        edges = np.linspace(s.z0, s.z1, n + 1)
        mids = 0.5 * (edges[1:] + edges[:-1])
        for k in range(n):
            L.append(edges[k + 1] - edges[k]); A.append(float(s.area(mids[k]))); rho.append(mat.rho)
            M.append(mat.E * (1.0 + 1j * mat.loss_factor)); M0.append(mat.E)
            r_o = float(s.r_outer(mids[k]))
            rl.append(mat.rho * mat.nu ** 2 * 0.5 * (r_o ** 2 + s.r_inner ** 2))
            hsq.append(0.0); hsq0.append(0.0); b.append(0.0); b0.append(0.0); pz.append(False)
            z.append(edges[k + 1])
    arr = lambda v, t=float: np.asarray(v, dtype=t)  # noqa: E731
    return Stack1D(z=arr(z), L=arr(L), A=arr(A), rho=arr(rho), M=arr(M, complex),
                   M0=arr(M0), hsq=arr(hsq, complex), hsq0=arr(hsq0), b=arr(b, complex),
                   b0=arr(b0), C0=complex(C0), C0_lossless=float(C00), is_piezo=arr(pz, bool),
                   stack_center_z=float(np.mean(zpz)), rl=arr(rl) if lateral else None)


def _element_coeffs(st: Stack1D, w: np.ndarray, lossless: bool):
    """Diagonal term a and off-diagonal term c of each element's 2x2 dynamic stiffness,
    shape (nf, n)."""
    M = st.modulus(w, lossless)            # (nf, n)
    hsq = st.hsq0 if lossless else st.hsq
    k = w[:, None] * np.sqrt(st.rho[None, :] / M)
    kL = k * st.L[None, :]
    MAk = M * st.A[None, :] * k
    a = MAk / np.tan(kL) - hsq[None, :]
    c = -MAk / np.sin(kL) + hsq[None, :]
    return a, c, k


def solve_nodes(st: Stack1D, w: np.ndarray, *, lossless: bool = False,
                rhs: np.ndarray | None = None):
    """x = K(w)^-1 B for every frequency (Thomas sweep), shape (nf, n + 1), and B.

    ``rhs`` (n + 1,) replaces the electrical load vector B (e.g. a unit force at a node)."""
    w = np.atleast_1d(np.asarray(w, dtype=float))
    a, c, _ = _element_coeffs(st, w, lossless)
    n = st.L.size
    dtype = float if lossless else complex
    diag = np.zeros((w.size, n + 1), dtype=dtype)
    diag[:, :-1] += a
    diag[:, 1:] += a
    if rhs is None:
        bb = st.b0 if lossless else st.b
        rhs = np.zeros((n + 1,), dtype=dtype)
        rhs[:-1] += bb
        rhs[1:] -= bb
    else:
        rhs = np.asarray(rhs, dtype=dtype)
    # Thomas algorithm (symmetric tridiagonal, off-diagonal c[:, i] between nodes i, i + 1)
    cp = np.empty((w.size, n), dtype=dtype)
    dp = np.empty((w.size, n + 1), dtype=dtype)
    # A pivot is exactly zero when the part rear of node i, clamped at node i, is resonant
    # (e.g. a symmetric stack at its own eigenfrequency); nudge it (the limit is finite).
    tiny = 1e-14 * np.abs(diag).max(axis=1)
    piv = diag[:, 0]
    piv = np.where(piv == 0, tiny, piv)
    cp[:, 0] = c[:, 0] / piv
    dp[:, 0] = rhs[0] / piv
    for i in range(1, n + 1):
        piv = diag[:, i] - c[:, i - 1] * cp[:, i - 1]
        piv = np.where(np.abs(piv) <= 1e-300, tiny, piv)
        if i < n:
            cp[:, i] = c[:, i] / piv
        dp[:, i] = (rhs[i] - c[:, i - 1] * dp[:, i - 1]) / piv
    x = np.empty_like(dp)
    x[:, n] = dp[:, n]
    for i in range(n - 1, -1, -1):
        x[:, i] = dp[:, i] - cp[:, i] * x[:, i + 1]
    return x, rhs


def admittance(st: Stack1D, f_hz, *, lossless: bool = False):
    """Input admittance Y(f) (S) of the parallel-connected rings and the node displacements
    per volt u/V (m/V, +z toward the rock), shapes (nf,) and (nf, n + 1)."""
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    w = 2.0 * np.pi * f
    x, rhs = solve_nodes(st, w, lossless=lossless)
    C0 = st.C0_lossless if lossless else st.C0
    Y = 1j * w * (C0 + np.einsum("fi,i->f", x, rhs))
    return Y, -x


def receptance(st: Stack1D, f_hz, node_in: int = -1, node_out: int = -1, *,
               lossless: bool = True) -> np.ndarray:
    """Displacement at ``node_out`` per unit force at ``node_in`` (m/N), short-circuited
    electrodes (V = 0); its poles are the short-circuit eigenfrequencies."""
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    F = np.zeros(st.L.size + 1)
    F[node_in] = 1.0
    x, _ = solve_nodes(st, 2.0 * np.pi * f, lossless=lossless, rhs=F)
    return x[:, node_out]


def effective_capacitance(st: Stack1D, f_hz) -> np.ndarray:
    """Lossless C_eff(f) = Im Y / w = C0 + B^T K^-1 B (F), real."""
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    x, rhs = solve_nodes(st, 2.0 * np.pi * f, lossless=True)
    return st.C0_lossless + np.einsum("fi,i->f", x, rhs)


@dataclass(frozen=True)
class Modes1D:
    f_r_hz: np.ndarray     # short-circuit resonances in the band (electrically visible)
    f_a_hz: np.ndarray     # open-circuit resonances (zeros of C_eff) in the band


def find_modes(st: Stack1D, f_lo: float, f_hi: float, n_grid: int = 400) -> Modes1D:
    """Short- and open-circuit eigenfrequencies in [f_lo, f_hi] (lossless, see module doc)."""
    f = np.linspace(f_lo, f_hi, n_grid)
    C = effective_capacitance(st, f)
    s = np.sign(C)
    fr, fa = [], []
    xtol = 1e-10 * f_hi
    for i in np.nonzero(s[:-1] != s[1:])[0]:
        lo, hi = f[i], f[i + 1]
        if s[i] > 0:   # + -> -: pole of C_eff = zero of 1 / C_eff (resonance)
            g = lambda x: 1.0 / effective_capacitance(st, x)[0]  # noqa: E731
            fr.append(brentq(g, lo, hi, xtol=xtol, rtol=1e-15))
        else:          # - -> +: zero of C_eff (antiresonance)
            g = lambda x: effective_capacitance(st, x)[0]  # noqa: E731
            fa.append(brentq(g, lo, hi, xtol=xtol, rtol=1e-15))
    return Modes1D(np.array(fr), np.array(fa))


def working_mode(st: Stack1D, target_hz: float, lo_rel: float = 0.5, hi_rel: float = 1.5,
                 n_grid: int = 400) -> tuple[float, float, Modes1D]:
    """(f_r, f_a, all modes) of the working mode: the resonance nearest ``target_hz``."""
    modes = find_modes(st, lo_rel * target_hz, hi_rel * target_hz, n_grid)
    if modes.f_r_hz.size == 0:
        raise ValueError(f"target_frequency = {target_hz} Hz: no electrically coupled "
                         f"longitudinal resonance in [{lo_rel * target_hz:.6g}, "
                         f"{hi_rel * target_hz:.6g}] Hz; allowed: a design with a mode in the "
                         "band (widen sweep.search_low/search_high or retune)")
    fr = float(modes.f_r_hz[np.argmin(np.abs(modes.f_r_hz - target_hz))])
    above = modes.f_a_hz[modes.f_a_hz > fr]
    if above.size:
        fa = float(above.min())
    else:  # look past the band edge
        hi = hi_rel * target_hz
        more = find_modes(st, hi, 2.0 * hi, n_grid).f_a_hz
        fa = float(more.min()) if more.size else float("nan")
    return fr, fa, modes


def element_field(k: float, L: float, u0: float, u1: float, s: np.ndarray):
    """Displacement and strain inside a uniform element from its end displacements.

    The element is an exact 1D bar (u'' + k^2 u = 0), so its state vector (u, N) at a section s
    is the element's transfer matrix [[cos ks, sin ks / (M A k)], [-M A k sin ks, cos ks]]
    applied to the state at its rear end (Mason 1948; Graff 1975 s2.1). Eliminating the rear
    force with the front displacement u1 gives the two-node form used here

        u(s) = (u0 sin k(L - s) + u1 sin ks) / sin kL,
        u'(s) = k (-u0 cos k(L - s) + u1 cos ks) / sin kL.
    """
    sk = np.sin(k * L)
    u = (u0 * np.sin(k * (L - s)) + u1 * np.sin(k * s)) / sk
    du = k * (-u0 * np.cos(k * (L - s)) + u1 * np.cos(k * s)) / sk
    return u, du


def _gauss_shape(st: Stack1D, u_nodes: np.ndarray, w: float, nq: int = 16):
    """Exact 1D mode shape at Gauss points of every element: (z, weight*rho*A, u) arrays."""
    xg, wg = np.polynomial.legendre.leggauss(nq)
    zs, ws, us = [], [], []
    k = st.k_lossless(w)
    for e in range(st.L.size):
        L = st.L[e]
        s = 0.5 * L * (xg + 1.0)
        u, _ = element_field(k[e], L, u_nodes[e], u_nodes[e + 1], s)
        zs.append(st.z[e] + s)
        ws.append(0.5 * L * wg * st.rho[e] * st.A[e])
        us.append(u)
    return np.concatenate(zs), np.concatenate(ws), np.concatenate(us)


def mode_shape(st: Stack1D, f_r: float) -> np.ndarray:
    """Node values of the short-circuit mode at f_r (lossless), normalised to tip = 1.

    The tip-force response x(w) = K^-1 e_tip has the resonant part phi phi_tip / (m (w_r^2 -
    w^2)), odd about w_r, and a smooth remainder; x(w_r (1 + d)) - x(w_r (1 - d)) keeps the
    resonant part (O(1/d)) and cancels the remainder to O(d). A free end is never a node."""
    F = np.zeros(st.L.size + 1)
    F[-1] = 1.0
    d = 1e-7
    w = 2 * np.pi * f_r * np.array([1.0 + d, 1.0 - d])
    x, _ = solve_nodes(st, w, lossless=True, rhs=F)
    phi = x[0] - x[1]
    return phi / phi[-1]


@dataclass(frozen=True)
class ModeProfile:
    """The working mode sampled along the stack (lossless, short-circuit, tip = 1)."""

    z_m: np.ndarray              # (N,) axial positions, rear face = 0 (element ends repeated)
    u: np.ndarray                # (N,) axial displacement per unit tip displacement
    strain_per_tip: np.ndarray   # (N,) du/dz per unit tip displacement, 1/m
    stress_per_tip: np.ndarray   # (N,) axial stress T per unit tip displacement, Pa/m
    nodes_z_m: np.ndarray        # zeros of u (nodal planes), m


def mode_profile(st: Stack1D, phi: np.ndarray, f_r: float, n_per_element: int = 41) -> ModeProfile:
    """u, strain and axial stress of the mode ``phi`` (node values) inside every element.

    Inside each element :func:`element_field`. Stress: metal T = E u'; piezo ring (33 bar,
    short-circuited, D uniform) T = c^D u' - h D with h D = h^2 eps^S (u1 - u0) / L from
    V_r = beta L D - h (u1 - u0) = 0 (the Mason element of the module doc), i.e.
    T = M u' - hsq (u1 - u0) / A in the element arrays. Nodal planes: sign changes of u on the
    samples, refined to the root of the exact element shape (brentq)."""
    w = 2 * np.pi * f_r
    k = st.k_lossless(w)
    M = st.modulus(w, lossless=True)
    zs, us, ds, ts, nodes = [], [], [], [], []
    for e in range(st.L.size):
        L, u0, u1 = st.L[e], float(phi[e]), float(phi[e + 1])
        s = np.linspace(0.0, L, n_per_element)
        u, du = element_field(k[e], L, u0, u1, s)
        zs.append(st.z[e] + s)
        us.append(u)
        ds.append(du)
        ts.append(M[e] * du - st.hsq0[e] * (u1 - u0) / st.A[e])
        for i in np.nonzero(np.sign(u[:-1]) * np.sign(u[1:]) < 0)[0]:
            g = lambda x: element_field(k[e], L, u0, u1, x)[0]  # noqa: E731
            nodes.append(st.z[e] + brentq(g, s[i], s[i + 1], xtol=1e-15 * max(L, 1e-300),
                                          rtol=1e-15))
        nodes += [st.z[e] + s[i] for i in np.nonzero(u[1:-1] == 0.0)[0] + 1]
    return ModeProfile(np.concatenate(zs), np.concatenate(us), np.concatenate(ds),
                       np.concatenate(ts), np.array(sorted(nodes)))


def modal_tip_oscillator(st: Stack1D, f_r: float) -> tuple[float, float, np.ndarray, np.ndarray]:
    """Horn-tip one-mode oscillator of the mode at f_r: m = int rho A phi^2 dz / phi_tip^2,
    k = m w_r^2; and the nodal planes (zeros of phi). Returns (m, k, nodes_z, phi_nodes)."""
    phi = mode_shape(st, f_r)
    w = 2 * np.pi * f_r
    _, wt, u = _gauss_shape(st, phi, w)
    m = float(np.sum(wt * u * u))
    return m, m * w * w, mode_profile(st, phi, f_r).nodes_z_m, phi


@dataclass(frozen=True)
class TM1DOutput:
    """Raw output of :func:`solve_tm1d` (SI)."""

    f_r_hz: float
    f_a_hz: float
    k_eff2: float
    drive_frequency_hz: float
    freq_hz: np.ndarray
    admittance_s: np.ndarray
    admittance_at_drive_s: complex
    tip_displacement_per_volt: complex
    rear_displacement_per_volt: complex
    modal_mass_kg: float
    modal_stiffness_n_per_m: float
    nodal_plane_z_m: float
    nodal_planes_z_m: np.ndarray
    peak_strain_per_tip_m: float
    peak_strain_z_m: float
    capacitance_f: float
    modes_hz: np.ndarray
    mode_kinds: tuple[str, ...]
    mode_shape_z_m: np.ndarray
    mode_shape: np.ndarray
    profile: ModeProfile
    fit_freq_hz: np.ndarray
    fit_admittance_s: np.ndarray


def solve_tm1d(params) -> TM1DOutput:
    """Run the 1D model for a :class:`transducer.Params`."""
    st = build_stack(params)
    sw = params.sweep
    fr, fa, modes = working_mode(st, params.target_frequency, sw.search_low, sw.search_high)
    keff2 = (fa * fa - fr * fr) / (fa * fa)
    fd = params.drive.frequency if params.drive.frequency is not None else fr
    f = np.linspace(fr * (1 - sw.half_width), fr * (1 + sw.half_width), sw.points)
    Y, _ = admittance(st, f)
    Yd, ud = admittance(st, [fd])
    m, k, nodes, phi = modal_tip_oscillator(st, fr)
    prof = mode_profile(st, phi, fr)
    i_eps = int(np.argmax(np.abs(prof.strain_per_tip)))
    eps_tip, z_eps = float(abs(prof.strain_per_tip[i_eps])), float(prof.z_m[i_eps])
    nodal = float(nodes[np.argmin(np.abs(nodes - st.stack_center_z))]) if nodes.size else float("nan")
    # Fit band for the BVD: dense around f_r .. f_a (resolves the Q ~ Qm peak).
    df = fa - fr if np.isfinite(fa) else 0.05 * fr
    f_fit = np.unique(np.concatenate([
        np.linspace(fr - 0.5 * df, fa + 0.5 * df, 600),
        fr * (1 + np.linspace(-6, 6, 241) / 1000.0)]))
    Y_fit, _ = admittance(st, f_fit)
    C_free = float(effective_capacitance(st, [1e-3 * fr])[0])
    allm = np.sort(np.concatenate([modes.f_r_hz]))
    return TM1DOutput(
        f_r_hz=fr, f_a_hz=fa, k_eff2=float(keff2), drive_frequency_hz=float(fd),
        freq_hz=f, admittance_s=Y, admittance_at_drive_s=complex(Yd[0]),
        tip_displacement_per_volt=complex(ud[0, -1]), rear_displacement_per_volt=complex(ud[0, 0]),
        modal_mass_kg=m, modal_stiffness_n_per_m=k, nodal_plane_z_m=nodal,
        nodal_planes_z_m=nodes, peak_strain_per_tip_m=eps_tip, peak_strain_z_m=z_eps,
        capacitance_f=C_free, modes_hz=allm,
        mode_kinds=tuple("longitudinal" for _ in allm), mode_shape_z_m=st.z.copy(),
        mode_shape=phi, profile=prof, fit_freq_hz=f_fit, fit_admittance_s=Y_fit)
