"""``ivp`` method: scipy ``solve_ivp`` with terminal events - the slow reference of ``event``.

Written independently of ``impact.model.build_mode`` (no mode matrices, no propagators): the
equations of motion between events are the Newton equations of the bodies with the forces
taken directly from the :class:`impact.model.Model` fields, the stuck contacts are enforced by
Lagrange multipliers solved on every right-hand-side call, and events are located by scipy's
event root-finding (Brent on the dense output) instead of the step ladder of the event kernel.
Agreement of the two therefore tests both.

Generalised coordinates q = [X, z_f, z_b] (rigid horn) or [X, z_f, z_b, p] (compliant horn),
masses [M_T, m_f, m_b (, m_h)], +z toward the rock (DESIGN.md s4, ``impact.model`` docstring).
Applied forces (theta = w t + phase, u = U sin theta):

* body:      F_p - k_p X + M_T g + k_s (z_b - X - r_0)   (preload, weight, spring reaction)
* free mass: m_f g
* tool:      m_b g - k_s (z_b - X - r_0) - f_R,
             f_R = k_r d + c_r d' while the rock contact is closed (d = z_b - z_R), else 0
* horn mode: -k_h p - c_h p'                              (compliant horn only)

Contact gaps g_j = G_j q + b_j(t):  horn/free mass z_f - X - p - u;  free mass/tool z_b - z_f;
rear stop z_b - X - r_min;  front stop r_max - (z_b - X).  A contact force lambda_j >= 0 acts
as G_j^T lambda_j (so a horn-tip force loads the body *and* the horn mode: tip-normalised modal
decomposition of a free body, ``impact.model``).  A stuck pair keeps g_j'' = 0 (for the horn,
G_0 q'' = -U w^2 sin theta): M q'' = F + G_S^T lambda, G_S q'' + c_S = 0.

Events (all terminal; scipy finds the root on the dense output):

* free pair: g_j crosses 0 downward -> impact;
* stuck pair: lambda_j crosses 0 downward -> release (the pair separates);
* rock closed: k_r d + c_r d' crosses 0 downward -> opens (it may open while d > 0: the surface
  relaxes within c_r / k_r = 4 us); rock open: min(d, d + (c_r/k_r) d') crosses 0 upward ->
  closes (d crossing zero from below, or re-loading of a contact that opened indented).

Impact of pair k (approach rate v_k^- < 0): Newton restitution v_k^+ = -e_k v_k^- with the other
stuck pairs as perfectly plastic *unilateral* contacts - a linear complementarity problem
(impulse P_j >= 0, post-impact rate v_j^+ >= 0, P_j v_j^+ = 0), solved by enumerating the held
subsets (<= 2 stuck pairs, <= 4 subsets; Delassus matrix W = G M^-1 G^T).  An impulse is never
tensile; a stuck pair that the impact pulls apart is released.  Momentum along the axis is
conserved by construction (Delta q' = M^-1 G^T P), energy: Delta KE = sum_j P_j (v_j^- +
v_j^+)/2 + P_0 u', i.e. loss of pair j = -P_j (v_j^- + v_j^+) / 2 (zero for held pairs, whose
rates are 0 before and after) and drive work P_0 u' (impulse through the horn times the
prescribed tip velocity).  For two bodies this is (1 - e^2) mu (v^-)^2 / 2
(e.g. Brogliato, "Nonsmooth Mechanics", 3rd ed., Springer 2016, s4.2 / s6).

Chatter rule (the documented rule of ``event``, implemented here independently): if the
rebound speed e_k |v_k^-| is below ``event.stick_velocity`` the impact is made plastic (e = 0)
and the pair sticks if its contact force in the stuck mode is compressive (lambda_k > 0); it
moves as one until lambda_k returns to 0.  So a geometric bounce sequence stops after a finite
number of bounces instead of accumulating (Zeno).  The same threshold applies to the pairs that
are already stuck when another pair impacts: a stuck pair that the unilateral impulse would
pull apart slower than v_stick stays stuck provided its contact force stays compressive after
the impact (else the exact unilateral solution); its impulse may then be tensile, below
m* v_stick - a real, compliant contact pressed by a static force is not opened by such a tiny
impulse.  (Engineer I1's event kernel applies the same hold rule since 2026-12-13 22:35.)
Without this, two stuck pairs pressing on the same body (free mass on the tool, body on the
tool's rear stop) release each other in turn at a constant micro-speed - measured 2e5 impacts
per second at 3e-6 m/s with e = 0.3 (an endless ping-pong, Zeno-like).

Energy accumulators are extra ODE states (exact quadratures at the integrator's accuracy):
W_drive_cont = int lambda_0 u' dt (stuck horn contact), W_rock = int f_R z_b' dt, W_hdamp =
int c_h p'^2 dt; the impact losses and impulse drive work are summed per impact.  The ledger of
``impact.post.finish`` therefore closes to the integrator tolerance (not round-off).
"""
from __future__ import annotations

import itertools
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from .model import IC, IS, I1, NX, Model
from .params import Params
from .raw import Raw

E_BOUNCE, E_STICK, E_RELEASE, E_ROCK_CLOSE, E_ROCK_OPEN = 0, 1, 2, 3, 4
PAIRS = 4
_TINY_F = 1e-12          # N: a contact force this close to zero counts as zero
_TINY_D = 1e-15          # m: rock force / k_r this close to zero does not switch the rock


class System:
    """Equations of motion, gaps and impact law of one impact unit (see the module docstring)."""

    def __init__(self, mdl: Model):
        self.mdl = mdl
        self.n = n = 4 if mdl.compliant else 3
        m = [mdl.M_T, mdl.m_f, mdl.m_b] + ([mdl.m_h] if mdl.compliant else [])
        self.mass = np.array(m, dtype=float)
        self.minv = 1.0 / self.mass
        G = np.zeros((PAIRS, n))
        G[0, :3] = (-1.0, 1.0, 0.0)
        if mdl.compliant:
            G[0, 3] = -1.0
        G[1, :3] = (0.0, -1.0, 1.0)
        G[2, :3] = (-1.0, 0.0, 1.0)
        G[3, :3] = (1.0, 0.0, -1.0)
        self.G = G
        self.b_const = np.array([0.0, 0.0, -mdl.r_min, mdl.r_max])
        self.tau = mdl.c_r / mdl.k_r
        self._modes: dict = {}
        self.last_held: list = []

    # ------------------------------------------------------------------ kinematics / forces
    def theta(self, t):
        return self.mdl.omega * t + self.mdl.phase

    def u(self, t):
        return self.mdl.U * math.sin(self.theta(t))

    def ud(self, t):
        return self.mdl.U * self.mdl.omega * math.cos(self.theta(t))

    def gap(self, j, t, q):
        g = float(self.G[j] @ q) + self.b_const[j]
        return g - self.u(t) if j == 0 else g

    def rate(self, j, t, v):
        r = float(self.G[j] @ v)
        return r - self.ud(t) if j == 0 else r

    def rock_force(self, q, v):
        mdl = self.mdl
        return mdl.k_r * (q[2] - mdl.z_R) + mdl.c_r * v[2]

    def forces(self, q, v, rock):
        mdl = self.mdl
        F = np.empty(self.n)
        fs = mdl.k_s * (q[2] - q[0] - mdl.r0)
        F[0] = mdl.F_p - mdl.k_p * q[0] + mdl.M_T * mdl.g + fs
        F[1] = mdl.m_f * mdl.g
        F[2] = mdl.m_b * mdl.g - fs - (self.rock_force(q, v) if rock else 0.0)
        if self.n == 4:
            F[3] = -mdl.k_h * q[3] - mdl.c_h * v[3]
        return F

    def _mode(self, stuck: tuple):
        """(indices S, G_S, inverse of G_S M^-1 G_S^T) of a set of stuck pairs (cached)."""
        key = tuple(stuck)
        if key not in self._modes:
            S = [j for j in range(PAIRS) if stuck[j]]
            GS = self.G[S]
            Dinv = np.linalg.inv((GS * self.minv) @ GS.T) if S else np.zeros((0, 0))
            self._modes[key] = (S, GS, Dinv)
        return self._modes[key]

    def accel(self, t, q, v, stuck, rock):
        """(q'', {pair: lambda}) - Newton equations with the stuck pairs as constraints."""
        F = self.forces(q, v, rock)
        S, GS, Dinv = self._mode(stuck)
        if not S:
            return F * self.minv, {}
        c = np.zeros(len(S))
        if S[0] == 0:
            mdl = self.mdl
            c[0] = mdl.U * mdl.omega ** 2 * math.sin(self.theta(t))
        lam = -Dinv @ (GS @ (F * self.minv) + c)
        qdd = (F + GS.T @ lam) * self.minv
        return qdd, dict(zip(S, lam))

    # ------------------------------------------------------------------ impacts
    def impact(self, t, v, k, e, stuck, v_stick: float = 0.0):
        """Newton impact of pair k with coefficient e; the stuck pairs are plastic unilateral.

        A stuck pair that the unilateral solution would pull apart slower than ``v_stick`` stays
        held (chatter rule for stuck pairs, module docstring): its impulse may then be tensile,
        bounded by its reduced mass times v_stick.  Returns (v+, impulses {pair: P},
        rates before {pair}, rates after {pair}).
        """
        held = [j for j in range(PAIRS) if stuck[j] and j != k]
        rm = {j: self.rate(j, t, v) for j in [k] + held}

        def solve(A):
            GA = self.G[A]
            W = (GA * self.minv) @ GA.T
            target = np.array([-e * rm[k]] + [0.0] * (len(A) - 1))
            cur = np.array([rm[j] for j in A])
            P = np.linalg.solve(W, target - cur)
            return P, v + self.minv * (GA.T @ P)

        best = None
        for size in range(len(held), -1, -1):
            for sub in itertools.combinations(held, size):
                A = [k] + list(sub)
                P, vp = solve(A)
                if np.any(P[1:] < -1e-15 * max(1.0, abs(P[0]))):
                    continue
                free = [j for j in held if j not in sub]
                if any(self.rate(j, t, vp) < -1e-12 for j in free):
                    continue
                best = (A, P, vp)
                break
            if best is not None:
                break
        if best is None:              # pragma: no cover - the LCP of a P-matrix always solves
            raise RuntimeError(f"ivp: no unilateral impulse solution at t = {t!r} s (pair {k})")
        A, P, vp = best
        slow = [j for j in held if j not in A and self.rate(j, t, vp) < v_stick]
        self.last_held = slow
        if slow:
            A = A + slow
            P, vp = solve(A)
        Pd = dict(zip(A, P))
        for j in held:
            Pd.setdefault(j, 0.0)
        rp = {j: self.rate(j, t, vp) for j in [k] + held}
        return vp, Pd, rm, rp

    def energy_split(self, t, Pd, rm, rp):
        """Loss per pair -P_j (v_j^- + v_j^+)/2 and drive work P_0 u' of one impact."""
        loss = np.zeros(PAIRS)
        for j, P in Pd.items():
            loss[j] = -P * 0.5 * (rm[j] + rp[j])
        wd = Pd.get(0, 0.0) * self.ud(t)
        return loss, wd


class _Log:
    def __init__(self):
        self.rows = []

    def add(self, t, pair, kind, v, P, loss, dke, vb):
        self.rows.append((t, pair, kind, v, P, loss, dke, vb))

    def arrays(self):
        if not self.rows:
            z = np.zeros(0)
            return z, np.zeros(0, np.int64), np.zeros(0, np.int64), z, z, z, z, z
        a = list(zip(*self.rows))
        return (np.array(a[0]), np.array(a[1], np.int64), np.array(a[2], np.int64),
                *(np.array(c, dtype=float) for c in a[3:]))


def _state11(sys_: System, t, y):
    """Full state row [X, z_f, z_b, p, X', z_f', z_b', p', S, C, 1] of ODE state y."""
    n = sys_.n
    x = np.zeros(NX)
    x[0:3] = y[0:3]
    x[4:7] = y[n:n + 3]
    if n == 4:
        x[3] = y[3]
        x[7] = y[7]
    th = sys_.theta(t)
    x[IS], x[IC], x[I1] = math.sin(th), math.cos(th), 1.0
    return x


def run_ivp(params: Params, mdl: Model, progress=None, initial=None):
    """Run the reference integration; returns :class:`impact.raw.Raw`.

    ``initial`` = (x (11,), hs, ts, stop, rock) overrides the initial state (as ``run_event``).
    """
    sy = System(mdl)
    n = sy.n
    opt = params.ivp
    v_stick = params.event.stick_velocity
    erest = (mdl.e_h, mdl.e_t, mdl.e_s, mdl.e_s)
    if initial is None:
        x0, mode = mdl.initial_state()
        stuck = [False] * PAIRS
        rock = mode // 12
    else:
        x0 = np.array(initial[0], dtype=float)
        hs, ts, stop, rock = (int(a) for a in initial[1:5])
        stuck = [bool(hs), bool(ts), stop == 1, stop == 2]
    q = np.array([x0[0], x0[1], x0[2]] + ([x0[3]] if n == 4 else []))
    v = np.array([x0[4], x0[5], x0[6]] + ([x0[7]] if n == 4 else []))
    y = np.concatenate([q, v, np.zeros(3)])
    x0 = _state11(sy, 0.0, y)
    acc = np.zeros(8)          # [W_drive_cont, W_rock, W_hdamp, loss x4, W_drive_imp]
    log = _Log()
    dt_out = params.output.interval
    nout = int(round(params.t_end / dt_out)) + 1
    t_grid = dt_out * np.arange(nout)
    traj = np.zeros((nout, NX))
    traj[0] = x0
    iout = 1
    t = 0.0
    t_end = params.t_end
    # scipy sees an event only as a sign change between two steps: cap the step at 1/16 of
    # the drive period (the horn gap holds u(t), which the rigid-horn ODE solution does not
    # resolve by itself); the other motions are in the ODE solution, so the error control
    # resolves them.  A contact dipping in and out within one step would still be missed.
    max_step = t_end / 4
    if mdl.omega > 0:
        max_step = min(max_step, 2 * math.pi / mdl.omega / 16.0)
    n_steps = 0
    stops = sorted({s for s in (params.settle, t_end) if s > 0})
    acc_settle = x_settle = None
    if params.settle <= 0:
        acc_settle, x_settle = acc.copy(), x0.copy()
    warnings: list[str] = []
    wall0 = time.perf_counter()
    last_prog = wall0
    same_t, t_prev_ev = 0, -1.0
    max_events = params.event.max_events

    def qv(yy):
        return yy[:n], yy[n:2 * n]

    def snapshot():
        a = acc.copy()
        a[0:3] = y[2 * n:2 * n + 3]
        return a

    def make_rhs(stk, rk):
        stk = tuple(stk)

        def rhs(tt, yy):
            qq, vv = yy[:n], yy[n:2 * n]
            qdd, lam = sy.accel(tt, qq, vv, stk, rk)
            out = np.empty(2 * n + 3)
            out[:n] = vv
            out[n:2 * n] = qdd
            out[2 * n] = lam.get(0, 0.0) * sy.ud(tt)
            out[2 * n + 1] = sy.rock_force(qq, vv) * vv[2] if rk else 0.0
            out[2 * n + 2] = mdl.c_h * vv[3] * vv[3] if n == 4 else 0.0
            return out
        return rhs

    def make_events(stk, rk, tt0, yy0):
        """Terminal event functions of the mode, each shifted by a tiny offset so that it
        starts strictly on its inactive side (a root found a hair past the contact, or a
        function resting at 0 after a switch, would otherwise hide the next crossing - e.g.
        a rebound shorter than one integrator step)."""
        stk = tuple(stk)
        evs, tags = [], []
        for j in range(PAIRS):
            if stk[j]:
                def f(tt, yy, j=j):
                    return sy.accel(tt, yy[:n], yy[n:2 * n], stk, rk)[1][j]
                tags.append(("release", j))
                tiny = _TINY_F
            else:
                def f(tt, yy, j=j):
                    return sy.gap(j, tt, yy[:n])
                tags.append(("gap", j))
                tiny = _TINY_D
            evs.append((f, -1, tiny))
        if rk:
            def fr(tt, yy):
                return sy.rock_force(yy[:n], yy[n:2 * n])
            tags.append(("rock_open", 4))
            evs.append((fr, -1, _TINY_F))
        else:
            def fr(tt, yy):
                d = yy[2] - mdl.z_R
                return min(d, d + sy.tau * yy[n + 2])
            tags.append(("rock_close", 4))
            evs.append((fr, 1, _TINY_D))
        out = []
        for f, direction, tiny in evs:
            f0 = f(tt0, yy0)
            off = max(0.0, -f0) + tiny if direction < 0 else min(0.0, -f0) - tiny

            def h(tt, yy, f=f, off=off):
                return f(tt, yy) + off
            h.terminal, h.direction = True, direction
            out.append(h)
        return out, tags

    def stick_ok(tt, yy, j, stk):
        """Is pair j pressed together (lambda_j > 0) in the mode with j stuck?"""
        s2 = list(stk)
        s2[j] = True
        if j in (2, 3):
            s2[5 - j] = False
        lam = sy.accel(tt, yy[:n], yy[n:2 * n], tuple(s2), rock)[1]
        return lam[j] > _TINY_F, s2

    def do_impact(tt, k, e_k):
        """Impact of pair k at state y (closure state: y, stuck, acc, log)."""
        nonlocal y, stuck
        qq, vv = qv(y)
        vb0 = vv[2]
        kind = E_BOUNCE

        def imp(e):
            # hold rule: slow-separating stuck pairs stay stuck only if their contact force
            # stays compressive after the impact; otherwise the exact unilateral solution
            res = sy.impact(tt, vv, k, e, stuck, v_stick)
            held = sy.last_held
            if held:
                y3 = y.copy()
                y3[n:2 * n] = res[0]
                s3 = [s and not (j != k and res[3].get(j, 0.0) > 1e-12)
                      for j, s in enumerate(stuck)]
                lam = sy.accel(tt, y3[:n], y3[n:2 * n], tuple(s3), rock)[1]
                if any(lam[j] <= 0.0 for j in held):
                    res = sy.impact(tt, vv, k, e, stuck, 0.0)
            return res
        vp, Pd, rm, rp = imp(e_k)
        if e_k * abs(rm[k]) < v_stick:
            # chatter rule: plastic, and stuck if pressed together afterwards
            vp2, Pd2, rm2, rp2 = imp(0.0)
            y2 = y.copy()
            y2[n:2 * n] = vp2
            after = [s and not (j != k and rp2.get(j, 0.0) > 1e-12) for j, s in enumerate(stuck)]
            ok, _ = stick_ok(tt, y2, k, after)
            if ok:
                vp, Pd, rm, rp, kind = vp2, Pd2, rm2, rp2, E_STICK
        loss, wd = sy.energy_split(tt, Pd, rm, rp)
        y[n:2 * n] = vp
        acc[3:7] += loss
        acc[7] += wd
        log.add(tt, k, kind, rm[k], Pd[k], float(loss.sum()),
                0.5 * mdl.m_b * (vp[2] ** 2 - vb0 ** 2), vp[2])
        # held pairs the impulse pulled apart are released
        for j in range(PAIRS):
            if j != k and stuck[j] and rp.get(j, 0.0) > 1e-12:
                stuck[j] = False
                log.add(tt, j, E_RELEASE, 0.0, 0.0, 0.0, 0.0, vp[2])
        if kind == E_STICK:
            stuck[k] = True

    def graze(tt, j):
        """Pair j touches with zero approach rate: stick (no impulse) if pressed together."""
        ok, s2 = stick_ok(tt, y, j, stuck)
        if ok:
            stuck[:] = s2
            vv = y[n:2 * n]
            log.add(tt, j, E_STICK, sy.rate(j, tt, vv), 0.0, 0.0, 0.0, vv[2])
        return ok

    def consistent(tt):
        """Resolve everything that is already active at tt (cascade after a mode change)."""
        nonlocal rock, stuck
        for _ in range(20):
            qq, vv = qv(y)
            # gaps closed and closing: impact now
            hit = None
            for j in range(PAIRS):
                if not stuck[j] and sy.gap(j, tt, qq) <= 0.0 and sy.rate(j, tt, vv) < -1e-12:
                    hit = j
                    break
            if hit is not None:
                do_impact(tt, hit, erest[hit])
                continue
            if any(not stuck[j] and sy.gap(j, tt, qq) <= 0.0 and abs(sy.rate(j, tt, vv)) <= 1e-12
                   and graze(tt, j) for j in range(PAIRS)):
                continue
            # stuck pairs in tension: release the most tensile
            if any(stuck):
                lam = sy.accel(tt, qq, vv, tuple(stuck), rock)[1]
                j, lmin = min(lam.items(), key=lambda kv: kv[1])
                if lmin < -_TINY_F:
                    stuck[j] = False
                    log.add(tt, j, E_RELEASE, 0.0, 0.0, 0.0, 0.0, vv[2])
                    continue
            d = qq[2] - mdl.z_R
            if rock and sy.rock_force(qq, vv) < -_TINY_D * mdl.k_r:
                rock = 0
                log.add(tt, 4, E_ROCK_OPEN, vv[2], 0.0, 0.0, 0.0, vv[2])
                continue
            if not rock and d > 0.0 and d + sy.tau * vv[2] > _TINY_D:
                rock = 1
                log.add(tt, 4, E_ROCK_CLOSE, vv[2], 0.0, 0.0, 0.0, vv[2])
                continue
            return
        raise RuntimeError(f"ivp: no consistent contact mode at t = {tt!r} s")

    consistent(0.0)
    si = 0
    while t < t_end:
        t_stop = stops[si]
        rhs = make_rhs(stuck, rock)
        evs, tags = make_events(stuck, rock, t, y)
        sol = solve_ivp(rhs, (t, t_stop), y, method=opt.integrator, rtol=opt.rtol,
                        atol=opt.atol, events=evs, dense_output=True, max_step=max_step)
        if sol.status < 0:
            raise RuntimeError(f"ivp: solve_ivp failed at t = {sol.t[-1]!r} s: {sol.message}")
        n_steps += len(sol.t) - 1
        t_new = float(sol.t[-1])
        y_new = sol.y[:, -1].copy()
        j_out = int(np.searchsorted(t_grid, t_new, side="right"))
        if j_out > iout:
            Y = sol.sol(t_grid[iout:j_out])
            for c, tc in enumerate(t_grid[iout:j_out]):
                traj[iout + c] = _state11(sy, tc, Y[:, c])
            iout = j_out
        t, y = t_new, y_new
        acc[0:3] = y[2 * n:2 * n + 3]
        if sol.status == 1:
            which = [i for i, te in enumerate(sol.t_events) if te.size]
            i_ev = min(which, key=lambda i: sol.t_events[i][0])
            y = sol.y_events[i_ev][0].copy()
            kind, j = tags[i_ev]
            if t == t_prev_ev:
                same_t += 1
                if same_t > 200:
                    raise RuntimeError(f"ivp: event cascade without time advance at t = {t!r} s "
                                       f"(slot {tags[i_ev]})")
            else:
                same_t, t_prev_ev = 0, t
            qq, vv = qv(y)
            if kind == "gap":
                vm = sy.rate(j, t, vv)
                if vm < 0.0:
                    do_impact(t, j, erest[j])
                else:
                    graze(t, j)
            elif kind == "release":
                stuck[j] = False
                log.add(t, j, E_RELEASE, 0.0, 0.0, 0.0, 0.0, vv[2])
            elif kind == "rock_open":
                rock = 0
                log.add(t, 4, E_ROCK_OPEN, vv[2], 0.0, 0.0, 0.0, vv[2])
            else:
                rock = 1
                log.add(t, 4, E_ROCK_CLOSE, vv[2], 0.0, 0.0, 0.0, vv[2])
            consistent(t)
            if len(log.rows) >= max_events:
                raise RuntimeError(f"event.max_events = {max_events} reached at t = {t:.6g} s")
        elif t >= t_stop:
            if acc_settle is None and t >= params.settle:
                acc_settle, x_settle = snapshot(), _state11(sy, t, y)
            si += 1
        if progress is not None and time.perf_counter() - last_prog > 0.5:
            last_prog = time.perf_counter()
            progress(min(t / t_end, 1.0), f"impact ivp t = {t:.3g} s")
    acc = snapshot()
    if acc_settle is None:
        acc_settle, x_settle = acc.copy(), _state11(sy, t, y)
    x_end = _state11(sy, t, y)
    if iout < nout:                         # last grid point == t_end
        traj[iout:] = x_end
    if progress is not None:
        progress(1.0, "impact ivp done")
    ev = log.arrays()
    return Raw(t=t_grid, X=traj, ev_t=ev[0], ev_pair=ev[1], ev_kind=ev[2], ev_v=ev[3],
               ev_P=ev[4], ev_loss=ev[5], ev_dke=ev[6], ev_vb=ev[7], x0=x0, x_end=x_end,
               acc=acc, acc_settle=acc_settle, x_settle=x_settle, n_steps=n_steps,
               warnings=warnings)
