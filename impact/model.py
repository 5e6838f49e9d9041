"""The impact unit as a piecewise-linear mechanical system (shared by all three methods).

Bodies on one axis, +z toward the rock (DESIGN.md s4):

* transducer body, rigid-body coordinate X, mass M_T, pressed by the preload
  F = F_p - k_p X (k_p = 0 for a constant force), free to fly off;
* horn tip at X + u(t) + p, u = U sin(w t + phase) the prescribed vibration, p the one-mode
  compliant horn (tip-normalised modal mass m_h, stiffness k_h, damping ratio zeta; p = 0 for
  the rigid horn).  A tip impulse J changes X' by -J/M_T and p' by -J/m_h (modal
  decomposition of a free body: rigid mode + one elastic mode);
* free mass z_f (point mass m_f), gravity only between contacts;
* tool head z_b (m_b), return spring -k_s (z_b - X - r_0) to the body, travel-limit stops
  r_min <= z_b - X <= r_max (Newton restitution e_s), rock at z_R: unilateral Kelvin-Voigt
  force k_r d + c_r d' (d = z_b - z_R) while in contact; the contact opens when that force
  reaches zero and closes again when d crosses zero (the rock surface relaxes within
  c_r / k_r = 4 us, much faster than the tool flights).

The state x = [X, z_f, z_b, p, X', z_f', z_b', p', S, C, 1] (S, C = sin, cos(w t + phase),
carried as a linear oscillator so the drive is part of the state) obeys x' = A_m x in each
*mode* m (which contacts are closed / stuck, whether the rock touches).  Stuck contacts and
the rigid horn are holonomic constraints G q + a S + b = 0 enforced with Lagrange multipliers
(KKT system of the accelerations), so A_m and the constraint forces lambda are linear in x.
Every event function (gaps, stuck-contact forces, rock opening/closing) is a row r with
value r . x.  Energy flows (drive work of a stuck contact lambda u', rock work, horn damping)
are quadratic forms x^T Q x whose time integrals over a step h are x^T W(h) x with the
Van Loan (1978) block exponential  exp([[-A^T, Q], [0, A]] h) = [[., F12], [0, Phi]],
W = Phi^T F12  (C. F. Van Loan, "Computing integrals involving the matrix exponential",
IEEE TAC 23 (1978) 395-404).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# state layout
IX, IZF, IZB, IP, IV, IVF, IVB, IPD, IS, IC, I1 = range(11)
NX = 11
NQ = 4
# event-function slots
S_HORN, S_TOOL, S_SMIN, S_SMAX, S_ROCK, S_RECLOSE = range(6)
NSLOT = 6
PAIR_NAMES = ("horn/free_mass", "free_mass/tool", "tool/rear_stop", "tool/front_stop")
# kinds of event functions
K_GAP, K_STICK, K_ROCK_ON, K_ROCK_OFF, K_NONE = range(5)
# quadratic energy-flow forms
Q_DRIVE, Q_ROCK, Q_HDAMP = range(3)
NQF = 3
N_MODES = 24
LEVELS = 30          # finest step = h0 / 2**30


def mode_index(hs: int, ts: int, stop: int, rock: int) -> int:
    """hs, ts: free mass stuck on horn / tool; stop: 0 none, 1 rear, 2 front; rock 0/1."""
    return hs + 2 * ts + 4 * stop + 12 * rock


@dataclass(frozen=True)
class Model:
    """Plain numbers of one impact unit (SI). Built by ``impact.solve`` from Params + drive."""

    M_T: float
    m_f: float
    m_b: float
    m_h: float
    k_h: float
    c_h: float
    compliant: bool
    U: float
    omega: float
    phase: float
    F_p: float
    k_p: float
    g: float
    k_s: float
    r0: float            # spring-relaxed relative position z_b - X
    r_min: float
    r_max: float
    z_R: float
    k_r: float
    c_r: float
    e_h: float
    e_t: float
    e_s: float
    d: float             # free travel

    @property
    def masses(self) -> np.ndarray:
        return np.array([self.M_T, self.m_f, self.m_b, self.m_h if self.compliant else 1.0])

    @property
    def restitutions(self) -> np.ndarray:
        return np.array([self.e_h, self.e_t, self.e_s, self.e_s])

    def initial_state(self) -> tuple[np.ndarray, int]:
        """Bodies at rest; tool seated on the rock (static sag if gravity pushes it in)."""
        x = np.zeros(NX)
        d0 = max(self.m_b * self.g, 0.0) / (self.k_r + self.k_s)
        x[IX] = 0.0
        x[IZF] = 0.5 * self.d
        x[IZB] = self.z_R + d0
        x[IS] = math.sin(self.phase)
        x[IC] = math.cos(self.phase)
        x[I1] = 1.0
        return x, mode_index(0, 0, 0, 1 if d0 > 0 else 0)

    # ----------------------------------------------------------------- energy bookkeeping
    def mech_energy(self, x: np.ndarray) -> np.ndarray:
        """Kinetic + spring energy (return spring, horn mode, preload spring), per row of x."""
        x = np.atleast_2d(x)
        ke = 0.5 * (self.M_T * x[:, IV] ** 2 + self.m_f * x[:, IVF] ** 2
                    + self.m_b * x[:, IVB] ** 2)
        pe = 0.5 * self.k_s * (x[:, IZB] - x[:, IX] - self.r0) ** 2 + 0.5 * self.k_p * x[:, IX] ** 2
        if self.compliant:
            ke = ke + 0.5 * self.m_h * x[:, IPD] ** 2
            pe = pe + 0.5 * self.k_h * x[:, IP] ** 2
        return ke + pe

    def position_work(self, x0: np.ndarray, x1: np.ndarray) -> tuple[float, float]:
        """Work of the constant preload and of gravity between two states (exact)."""
        w_pre = self.F_p * (x1[IX] - x0[IX])
        w_g = self.g * (self.M_T * (x1[IX] - x0[IX]) + self.m_f * (x1[IZF] - x0[IZF])
                        + self.m_b * (x1[IZB] - x0[IZB]))
        return float(w_pre), float(w_g)


def gap_rows(mdl: Model) -> np.ndarray:
    """Rows G (over q) and drive coefficient a, constant b of the four contact gaps."""
    rows = np.zeros((4, NX))
    rows[0, [IX, IZF, IP, IS]] = (-1.0, 1.0, -1.0, -mdl.U)      # z_f - (X + p + U S)
    rows[1, [IZF, IZB]] = (-1.0, 1.0)                            # z_b - z_f
    rows[2, [IX, IZB, I1]] = (-1.0, 1.0, -mdl.r_min)             # z_b - X - r_min
    rows[3, [IX, IZB, I1]] = (1.0, -1.0, mdl.r_max)              # r_max - (z_b - X)
    return rows


def build_mode(mdl: Model, hs: int, ts: int, stop: int, rock: int):
    """A (11x11), event rows R (5x11), kinds (5,), energy forms Q (3x11x11) of one mode."""
    M = mdl.masses
    g = mdl.g
    F = np.zeros((NQ, NX))
    # body: preload F_p - k_p X, gravity, return-spring reaction +k_s (z_b - X - r0)
    F[0, I1] = mdl.F_p + mdl.M_T * g - mdl.k_s * mdl.r0
    F[0, IX] = -mdl.k_p - mdl.k_s
    F[0, IZB] = mdl.k_s
    # free mass: gravity
    F[1, I1] = mdl.m_f * g
    # tool: gravity, return spring -k_s (z_b - X - r0)
    F[2, I1] = mdl.m_b * g + mdl.k_s * mdl.r0
    F[2, IZB] = -mdl.k_s
    F[2, IX] = mdl.k_s
    if rock:
        F[2, IZB] += -mdl.k_r
        F[2, I1] += mdl.k_r * mdl.z_R
        F[2, IVB] += -mdl.c_r
    if mdl.compliant:
        F[3, IP] = -mdl.k_h
        F[3, IPD] = -mdl.c_h
    gr = gap_rows(mdl)
    cons = []                       # (slot or -1, row over x)
    if not mdl.compliant:
        r = np.zeros(NX)
        r[IP] = 1.0
        cons.append((-1, r))
    if hs:
        cons.append((S_HORN, gr[0]))
    if ts:
        cons.append((S_TOOL, gr[1]))
    if stop == 1:
        cons.append((S_SMIN, gr[2]))
    elif stop == 2:
        cons.append((S_SMAX, gr[3]))
    nc = len(cons)
    K = np.zeros((NQ + nc, NQ + nc))
    K[:NQ, :NQ] = np.diag(M)
    rhs = np.zeros((NQ + nc, NX))
    rhs[:NQ] = F
    w2 = mdl.omega ** 2
    for j, (_, r) in enumerate(cons):
        K[NQ + j, :NQ] = r[:NQ]
        K[:NQ, NQ + j] = -r[:NQ]
        rhs[NQ + j, IS] = r[IS] * w2          # G q'' = a w^2 S
    sol = np.linalg.solve(K, rhs)
    A = np.zeros((NX, NX))
    A[0:4, 4:8] = np.eye(4)
    A[4:8, :] = sol[:NQ]
    A[IS, IC] = mdl.omega
    A[IC, IS] = -mdl.omega
    lam = {slot: sol[NQ + j] for j, (slot, _) in enumerate(cons)}

    R = np.zeros((NSLOT, NX))
    kinds = np.full(NSLOT, K_NONE, dtype=np.int64)

    def none(k):
        R[k] = 0.0
        R[k, I1] = 1.0
        kinds[k] = K_NONE

    for k, flag in ((S_HORN, hs), (S_TOOL, ts)):
        if flag:
            R[k], kinds[k] = lam[k], K_STICK
        else:
            R[k], kinds[k] = gr[k], K_GAP
    if stop == 0:
        R[S_SMIN], kinds[S_SMIN] = gr[2], K_GAP
        R[S_SMAX], kinds[S_SMAX] = gr[3], K_GAP
    elif stop == 1:
        R[S_SMIN], kinds[S_SMIN] = lam[S_SMIN], K_STICK
        none(S_SMAX)
    else:
        none(S_SMIN)
        R[S_SMAX], kinds[S_SMAX] = lam[S_SMAX], K_STICK
    tau = mdl.c_r / mdl.k_r
    if rock:
        R[S_ROCK, IZB], R[S_ROCK, IVB], R[S_ROCK, I1] = 1.0, tau, -mdl.z_R
        kinds[S_ROCK] = K_ROCK_OFF
    else:
        R[S_ROCK, IZB], R[S_ROCK, I1] = -1.0, mdl.z_R
        kinds[S_ROCK] = K_ROCK_ON
    # re-closing of a rock contact that opened (zero force) while still indented, d > 0: the
    # unilateral Kelvin-Voigt force max(0, k_r d + c_r d') acts again as soon as
    # d + tau d' > 0 with d > 0 (e.g. an impulse on the body throws the tool back in within
    # tau).  Event function -(d + tau d'), armed by the kernel only while d > 0.
    if rock:
        none(S_RECLOSE)
    else:
        R[S_RECLOSE, IZB], R[S_RECLOSE, IVB], R[S_RECLOSE, I1] = -1.0, -tau, mdl.z_R
        kinds[S_RECLOSE] = K_ROCK_ON

    Q = np.zeros((NQF, NX, NX))
    if hs:
        # drive power of the stuck contact: lambda * u' = lambda * U w C
        e = np.zeros(NX)
        e[IC] = mdl.U * mdl.omega
        Q[Q_DRIVE] = 0.5 * (np.outer(lam[S_HORN], e) + np.outer(e, lam[S_HORN]))
    if rock:
        f = np.zeros(NX)
        f[IZB], f[I1], f[IVB] = mdl.k_r, -mdl.k_r * mdl.z_R, mdl.c_r
        ev = np.zeros(NX)
        ev[IVB] = 1.0
        Q[Q_ROCK] = 0.5 * (np.outer(f, ev) + np.outer(ev, f))
    if mdl.compliant:
        Q[Q_HDAMP, IPD, IPD] = mdl.c_h
    return A, R, kinds, Q


def propagators(A: np.ndarray, Q: np.ndarray, h0: float, levels: int = LEVELS):
    """Phi(h_k) = exp(A h_k) and W_j(h_k) = int_0^h_k Phi^T Q_j Phi ds, h_k = h0 / 2^k.

    Computed as E = exp(H h) - I at the finest level by a Taylor series (|H h| ~ 1e-6) and
    doubled up with E(2h) = 2E + E^2, which keeps the *relative* accuracy of exp - I (plain
    squaring of exp(H h) would lose 2^levels * eps).  H is the Van Loan block matrix.
    """
    n = A.shape[0]
    nq = Q.shape[0]
    H = np.zeros((nq, 2 * n, 2 * n))
    H[:, :n, :n] = -A.T
    H[:, :n, n:] = Q
    H[:, n:, n:] = A
    hL = h0 / 2.0 ** levels
    Hh = H * hL
    E = Hh.copy()
    term = Hh.copy()
    for j in range(2, 12):
        term = term @ Hh / j
        E = E + term
    Phi = np.zeros((levels + 1, n, n))
    W = np.zeros((levels + 1, nq, n, n))
    for k in range(levels, -1, -1):
        P = np.eye(n) + E[0, n:, n:]
        Phi[k] = P
        W[k] = np.einsum("ji,qjk->qik", P, E[:, :n, n:])
        if k > 0:
            E = 2.0 * E + E @ E
    W = 0.5 * (W + np.swapaxes(W, -1, -2))
    return Phi, W


def step_h0(mdl: Model, steps_per_period: int, out_interval: float) -> float:
    """Largest flight step: drive period / n, rock and horn-mode periods / 8, and an integer
    fraction of the output interval (so outputs fall on the step grid)."""
    cands = [2 * math.pi * math.sqrt(mdl.m_b / mdl.k_r) / 8.0, out_interval]
    if mdl.omega > 0:
        cands.append(2 * math.pi / mdl.omega / steps_per_period)
    if mdl.compliant:
        cands.append(2 * math.pi * math.sqrt(mdl.m_h / mdl.k_h) / 8.0)
    hmax = min(cands)
    n = math.ceil(out_interval / hmax * (1 - 1e-12))
    return out_interval / n


@dataclass(frozen=True)
class Tables:
    Phi: np.ndarray      # (modes, L+1, 11, 11)
    W: np.ndarray        # (modes, L+1, 3, 11, 11)
    R: np.ndarray        # (modes, 5, 11)   event rows
    R1: np.ndarray       # R A
    R2: np.ndarray       # R A^2
    R3: np.ndarray       # R A^3
    kinds: np.ndarray    # (modes, 5)
    hasq: np.ndarray     # (modes, 3) bool
    valid: np.ndarray    # (modes,) bool
    h: np.ndarray        # (L+1,) step of each level
    A: np.ndarray        # (modes, 11, 11)


def _model_key(mdl: Model):
    return tuple(float(getattr(mdl, f)) for f in mdl.__dataclass_fields__)


_CACHE: dict = {}


def tables(mdl: Model, h0: float) -> Tables:
    """Mode matrices and propagator tables for all valid modes (cached per model and h0)."""
    key = (_model_key(mdl), float(h0))
    if key in _CACHE:
        return _CACHE[key]
    Phi = np.zeros((N_MODES, LEVELS + 1, NX, NX))
    W = np.zeros((N_MODES, LEVELS + 1, NQF, NX, NX))
    R = np.zeros((N_MODES, NSLOT, NX))
    R1, R2, R3 = np.zeros_like(R), np.zeros_like(R), np.zeros_like(R)
    kinds = np.full((N_MODES, NSLOT), K_NONE, dtype=np.int64)
    hasq = np.zeros((N_MODES, NQF), dtype=np.bool_)
    valid = np.zeros(N_MODES, dtype=np.bool_)
    AA = np.zeros((N_MODES, NX, NX))
    for rock in (0, 1):
        for stop in (0, 1, 2):
            for ts in (0, 1):
                for hs in (0, 1):
                    if hs and ts:
                        continue       # clamped free mass: excluded by r_min > 0
                    m = mode_index(hs, ts, stop, rock)
                    A, Rm, km, Q = build_mode(mdl, hs, ts, stop, rock)
                    AA[m] = A
                    Phi[m], W[m] = propagators(A, Q, h0)
                    R[m], kinds[m] = Rm, km
                    R1[m] = Rm @ A
                    R2[m] = R1[m] @ A
                    R3[m] = R2[m] @ A
                    hasq[m] = np.abs(Q).reshape(NQF, -1).max(axis=1) > 0
                    valid[m] = True
    h = h0 / 2.0 ** np.arange(LEVELS + 1)
    t = Tables(Phi, W, R, R1, R2, R3, kinds, hasq, valid, h, AA)
    if len(_CACHE) > 16:
        _CACHE.clear()
    _CACHE[key] = t
    return t
