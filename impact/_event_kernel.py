"""numba kernel of the ``event`` method: exact flights, bracketed event search, Newton impacts.

Flights: x(t + h_k) = Phi_m(h_k) x(t) with the precomputed exact propagators of the current
mode m at the step ladder h_k = h0 / 2^k (``impact.model.propagators``).

Event search (no root skipped): a step [t, t + h] is accepted only if every event function
f = r . x stays positive on it.  With the curvature bound a >= max |f''| on the step,
f(s) >= max( min(f_a, f_a + f'_a h - a h^2 / 2),  min(f_a, f_b) - a h^2 / 8 )
(Taylor from the left end; chord minus the interpolation error).  a is taken as
1.5 (max(|f''_a|, |f''_b|) + h max(|f'''_a|, |f'''_b|)); for one harmonic component of
frequency w with w h <= pi / 2 (h <= T / 4) this is >= its amplitude of f'' (|sin| + w h |cos|
>= min(1, w h) ... and the Taylor remainder is <= (w h)^2 / 2 of it, covered by the 1.5),
and the slow components (body, tool on its spring, rock contact: periods >= 8 h) are covered
by the same margin.  A step that fails is halved; a sign change (f_b <= 0) halves down to
h0 / 2^30 (~5e-15 s) which is then the event time (bisection on the exact flow).

Chatter / sticking rule: an impact whose rebound speed e |v-| is below ``v_stick`` and whose
bodies would stay pressed together (constraint force lambda > 0 of the stuck mode) ends
plastically; the pair then moves as one (a constraint of the mode) until lambda reaches
zero - e.g. a free mass riding the horn leaves it when the horn's deceleration exceeds
what the free mass can follow.  A geometric bounce sequence with ratio e therefore stops after
log(v_stick / v0) / log(e) bounces instead of accumulating infinitely many (Zeno).

Impacts: Newton restitution with the generalised-mass KKT system (the other stuck contacts
and the rigid horn stay enforced):  [M -G^T; G 0][y; mu] = [J^T; 0],  dq' = P y,
P = -(1 + e) v- / (J y), energy lost (1 - e^2) v-^2 / (2 J y), drive work -P d_J - P mu.d_G
(d = the u' term in the gap rate): the energy ledger closes to round-off.
"""
from ._jit import njit
import numpy as np

from .model import (IX, IZF, IZB, IP, IVB, IC, IS, NX, K_GAP, K_STICK, K_ROCK_ON, K_ROCK_OFF,
                    K_NONE, NSLOT, NQF)

ST_DONE, ST_MAXEV, ST_CHUNK, ST_FULL, ST_STALL = 0, 2, 3, 4, 5
F_SNAP_M = 1e-15     # m: gap / rock functions this close to their threshold are at the event
F_SNAP_N = 1e-12     # N: the same for the contact force of a stuck pair
E_BOUNCE, E_STICK, E_RELEASE, E_ROCK_CLOSE, E_ROCK_OPEN = 0, 1, 2, 3, 4


@njit(cache=True)
def mode_of(hs, ts, stop, rock):
    return hs + 2 * ts + 4 * stop + 12 * rock


@njit(cache=True)
def jtol(jsk, js_tol):
    """Penetration tolerance of a just-separated pair; grows x10 per grazing no-op (max 4)."""
    if jsk <= 0:
        return 0.0
    return js_tol * 10.0 ** (jsk - 1)


@njit(cache=True)
def dot(r, x):
    s = 0.0
    for i in range(NX):
        s += r[i] * x[i]
    return s


@njit(cache=True)
def solve_active(D, b, act, na, P):
    """P = the impulses with the contacts act[:na] active (D_AA P_A = -b_A) and the rest 0."""
    for a in range(3):
        P[a] = 0.0
    if na > 0:
        DA = np.zeros((na, na))
        bA = np.zeros(na)
        for i in range(na):
            bA[i] = -b[act[i]]
            for j in range(na):
                DA[i, j] = D[act[i], act[j]]
        PA = np.linalg.solve(DA, bA)
        for i in range(na):
            P[act[i]] = PA[i]


@njit(cache=True)
def impact_lcp(x, hs, ts, stop, compliant, pair, e, M, GR, omega, Pc, Lc, v_hold=0.0):
    """Newton impact of contact ``pair`` (0 horn, 1 tool, 2 rear stop, 3 front stop) on state x
    (velocities updated in place) with the stuck contacts as *unilateral* plastic contacts.

    Contacts C = {pair} + the stuck pairs (hs, ts, stop), gap rates w = G v + d (d = the drive
    term -U w C of the horn gap).  Generalised Newton law of Pfeiffer & Glocker ("Multibody
    Dynamics with Unilateral Contacts", Wiley 1996, ch. 7; Glocker, "Set-Valued Force Laws",
    Springer 2001): with the Delassus matrix D = G M^-1 G^T and y = w+ + e w-,
        y = D P + (1 + e) w-,   P >= 0,   y >= 0,   P^T y = 0          (LCP)
    (e = e_pair for the impacting pair, e = 0 for stuck pairs whose w- = 0).  D is symmetric
    positive definite (independent gap rows), hence a P-matrix: the LCP has exactly one
    solution (Cottle, Pang & Stone, "The Linear Complementarity Problem", 1992, thm 3.3.7),
    found here by enumerating the <= 2^3 active sets.  A stuck pair with P = 0, y > 0 is
    released by the impact (a contact cannot pull).  The rigid horn (p = 0) is the infinite
    modal mass (M^-1 = 0 on p).  Energy: Delta KE = sum_i P_i (w-_i + w+_i) / 2 - P^T d, so
    the loss of contact i is Lc[i] = -P_i (w-_i + w+_i) / 2 >= 0 and the drive work -P^T d.

    Chatter rule for stuck pairs (``v_hold`` = event.stick_velocity, 0 = the exact LCP): a stuck
    pair the LCP would release with a separation rate w+ < v_hold is held (kept in the active
    set, its impulse may then be slightly tensile, |P| <= m* v_hold).  Its micro-flight would end
    in a plastic re-impact below the stick velocity anyway (e.g. 1.7e-6 m/s, 5e-14 m, 0.2 us for
    the tool on its stop when a 4 g free mass hits a 1000 kg body) - the same regularisation as
    the chatter rule for impacts, and it stops the otherwise endless cascade of micro releases
    and re-impacts in a resting stack (free mass on the horn, tool on its stop).  The kernel
    drops the hold (v_hold = 0) if a held pair would not stay pressed (contact force <= 0).

    Pc[i], Lc[i] (4,) receive the impulse and loss of each pair.  Returns (P_pair, w-_pair,
    total loss, drive work, bitmask of the stuck pairs released, bitmask of those held).
    """
    ids = np.zeros(3, dtype=np.int64)
    nc = 0
    ids[nc] = pair
    nc += 1
    if hs == 1 and pair != 0:
        ids[nc] = 0
        nc += 1
    if ts == 1 and pair != 1:
        ids[nc] = 1
        nc += 1
    if stop == 1 and pair != 2:
        ids[nc] = 2
        nc += 1
    if stop == 2 and pair != 3:
        ids[nc] = 3
        nc += 1
    minv = np.zeros(4)
    for i in range(4):
        minv[i] = 1.0 / M[i]
    if not compliant:
        minv[3] = 0.0
    C = omega * x[IC]
    wm = np.zeros(3)
    b = np.zeros(3)
    D = np.zeros((3, 3))
    for a in range(nc):
        ra = ids[a]
        w = GR[ra, IS] * C
        for i in range(4):
            w += GR[ra, i] * x[4 + i]
        wm[a] = w
        b[a] = (1.0 + e) * w if a == 0 else w
        for c in range(nc):
            s = 0.0
            for i in range(4):
                s += GR[ra, i] * minv[i] * GR[ids[c], i]
            D[a, c] = s
    # active-set enumeration: y = D P + b, P_A solves D_AA P_A = -b_A, y_A = 0, P_rest = 0
    P = np.zeros(3)
    best = np.zeros(3)
    best_viol = 1e300
    scale = 0.0
    for a in range(nc):
        scale = max(scale, abs(b[a]) / D[a, a])
    for mask in range(1 << nc):
        na = 0
        act = np.zeros(3, dtype=np.int64)
        for a in range(nc):
            if (mask >> a) & 1:
                act[na] = a
                na += 1
        solve_active(D, b, act, na, P)
        viol = 0.0
        for a in range(nc):
            if (mask >> a) & 1:
                viol = max(viol, -P[a] / max(scale, 1e-300))
            else:
                y = b[a]
                for c in range(nc):
                    y += D[a, c] * P[c]
                viol = max(viol, -y / max(scale * D[a, a], 1e-300))
        if viol < best_viol:
            best_viol = viol
            for a in range(3):
                best[a] = max(P[a], 0.0)
            if viol <= 1e-12:
                break
    # hold slow releases (chatter rule): re-solve with them as equalities
    held = 0
    if v_hold > 0.0:
        nh = 0
        for a in range(1, nc):
            if best[a] == 0.0:
                y = b[a]
                for c in range(nc):
                    y += D[a, c] * best[c]
                if y < v_hold:
                    held |= 1 << a
                    nh += 1
        if nh > 0:
            na = 0
            act = np.zeros(3, dtype=np.int64)
            for a in range(nc):
                if best[a] > 0.0 or (held >> a) & 1:
                    act[na] = a
                    na += 1
            solve_active(D, b, act, na, best)
    for i in range(4):
        Pc[i] = 0.0
        Lc[i] = 0.0
    wd = 0.0
    loss = 0.0
    rel = 0
    for a in range(nc):
        ra = ids[a]
        Pc[ra] = best[a]
        for i in range(4):
            x[4 + i] += minv[i] * GR[ra, i] * best[a]
    for a in range(nc):
        ra = ids[a]
        w = GR[ra, IS] * C
        for i in range(4):
            w += GR[ra, i] * x[4 + i]
        # active contact: w+ = -e w- exactly (LCP), so the loss is P (1 - e) |w-| / 2 (0 for
        # e = 1 without round-off); inactive ones carry no impulse
        ea = e if a == 0 else 0.0
        la = -0.5 * best[a] * (1.0 - ea) * wm[a]
        Lc[ra] = la
        loss += la
        wd -= best[a] * GR[ra, IS] * C
        if a > 0 and best[a] == 0.0 and w > 0.0:
            rel |= 1 << ra
    hp = 0
    for a in range(1, nc):
        if (held >> a) & 1:
            hp |= 1 << ids[a]
    return best[0], wm[0], loss, wd, rel, hp


@njit(cache=True)
def impact_map(x, hs, ts, stop, compliant, pair, e, M, GR, omega):
    """Newton impact of contact ``pair`` on state x (velocities updated in place), the stuck
    contacts unilateral (``impact_lcp``).  Returns (impulse, v-, energy lost, drive work)."""
    Pc = np.zeros(4)
    Lc = np.zeros(4)
    P, vm, loss, wd, rel, held = impact_lcp(x, hs, ts, stop, compliant, pair, e, M, GR, omega,
                                            Pc, Lc)
    return P, vm, loss, wd


@njit(cache=True)
def resolve_impact(x, xo, hs, ts, stop, rock, compliant, pair, e, stick, v_hold, M, GR, omega,
                   R, Pc, Lc):
    """Impact of ``pair`` on a copy xo of x (``impact_lcp`` with the hold rule), and the contact
    flags after it (``stick``: the pair itself sticks).  A held pair must stay pressed in the
    new mode (contact force > 0), else the impact is redone with the exact LCP (no hold).
    Returns (P, v-, loss, drive work, released bitmask, hs, ts, stop, mode exists, mode)."""
    for i in range(NX):
        xo[i] = x[i]
    P, vm, loss, wd, rel, held = impact_lcp(xo, hs, ts, stop, compliant, pair, e, M, GR, omega,
                                            Pc, Lc, v_hold)
    nhs, nts, nstop, ok = after_flags(hs, ts, stop, rel, pair, stick)
    mc = mode_of(nhs, nts, nstop, rock)
    if held != 0 and ok:
        good = True
        for j in range(4):
            if (held >> j) & 1 and dot(R[mc, j], xo) <= 0.0:
                good = False
        if not good:
            for i in range(NX):
                xo[i] = x[i]
            P, vm, loss, wd, rel, held = impact_lcp(xo, hs, ts, stop, compliant, pair, e, M, GR,
                                                    omega, Pc, Lc, 0.0)
            nhs, nts, nstop, ok = after_flags(hs, ts, stop, rel, pair, stick)
            mc = mode_of(nhs, nts, nstop, rock)
    return P, vm, loss, wd, rel, nhs, nts, nstop, ok, mc


@njit(cache=True)
def after_flags(hs, ts, stop, rel, pair, stick):
    """Contact flags after an impact: the pairs in bitmask ``rel`` released, ``pair`` stuck if
    ``stick``.  ok = False if that mode does not exist (free mass clamped, both stops)."""
    if rel & 1:
        hs = 0
    if rel & 2:
        ts = 0
    if (rel & 4) and stop == 1:
        stop = 0
    if (rel & 8) and stop == 2:
        stop = 0
    ok = True
    if stick:
        if pair == 0:
            hs = 1
        elif pair == 1:
            ts = 1
        elif pair == 2:
            ok = stop != 2
            stop = 1
        else:
            ok = stop != 1
            stop = 2
        if hs == 1 and ts == 1:
            ok = False
    return hs, ts, stop, ok


@njit(cache=True)
def release_tol(gv, js_tol):
    """js level of a released pair sitting at gap gv: tolerance >= 10 x its overlap, else a gap
    resting exactly on the threshold cannot be resolved (x + v h rounds to x: crawl)."""
    jn = 1
    while jn < 4 and jtol(jn, js_tol) < -10.0 * gv:
        jn += 1
    return jn


@njit(cache=True)
def log_ev(nev, t, pair, kind, v, P, loss, dke, vb, ev_t, ev_pair, ev_kind, ev_v, ev_P,
           ev_loss, ev_dke, ev_vb):
    ev_t[nev] = t
    ev_pair[nev] = pair
    ev_kind[nev] = kind
    ev_v[nev] = v
    ev_P[nev] = P
    ev_loss[nev] = loss
    ev_dke[nev] = dke
    ev_vb[nev] = vb
    return nev + 1


@njit(cache=True)
def log_releases(rel, t, x, GR, omega, js, goff, armed, js_tol, nev, ev_t, ev_pair, ev_kind, ev_v, ev_P,
                 ev_loss, ev_dke, ev_vb):
    """Log the stuck pairs released by an impact (bitmask rel) as E_RELEASE events; their
    slots become gaps again, watched with a tolerance fitting their overlap."""
    for j in range(4):
        if (rel >> j) & 1:
            gv = dot(GR[j], x)
            js[j] = 1
            goff[j] = min(gv, 0.0)
            armed[j] = 1
            v = GR[j, IS] * omega * x[IC]
            for i in range(4):
                v += GR[j, i] * x[4 + i]
            nev = log_ev(nev, t, j, E_RELEASE, v, 0.0, gv, float(js[j]), x[IVB], ev_t, ev_pair,
                         ev_kind, ev_v, ev_P, ev_loss, ev_dke, ev_vb)
    return nev


@njit(cache=True)
def run_event(Phi, W, R, R1, R2, R3, kinds, hasq, h, M, erest, GR, omega, compliant,
              v_stick, js_tol, m_b, x, fst, ist, armed, js, goff, acc, t_out0, dt_out, nout,
              traj, tout, ev_t, ev_pair, ev_kind, ev_v, ev_P, ev_loss, ev_dke, ev_vb, t_stop,
              max_events):
    """Advance the state until the last output (t_end), ``t_stop`` or a full event buffer.

    fst = [t]; ist = [hs, ts, stop, rock, level, bracketed, iout, nev, missed, nsteps];
    acc = [W_drive(stuck), W_rock, W_hdamp, loss x4 (pairs), W_drive(impulses)].
    """
    L = h.shape[0] - 1
    t = fst[0]
    hs, ts, stop, rock = ist[0], ist[1], ist[2], ist[3]
    level, bracketed, iout, nev, missed, nsteps = ist[4], ist[5], ist[6], ist[7], ist[8], ist[9]
    cap = ev_t.shape[0]
    xb = np.zeros(NX)
    x2 = np.zeros(NX)
    Pc = np.zeros(4)
    Lc = np.zeros(4)
    Pc2 = np.zeros(4)
    Lc2 = np.zeros(4)
    status = ST_DONE
    bslot = 0
    bad = 0
    crawl = 0
    forced = 0
    escapes = ist[10]
    t_last = t
    stall = 0
    while True:
        if t != t_last:
            t_last = t
            stall = 0
        else:
            stall += 1
            if stall > 100000:
                status = ST_STALL
                break
        # ---- output samples (steps land on them within h_L / 2)
        t_next = t_out0 + iout * dt_out
        if t_next - t <= 0.5 * h[L]:
            t = t_next       # snap (|error| <= h_L / 2 ~ 2e-15 s) so the grid stays aligned
            for i in range(NX):
                traj[iout, i] = x[i]
            tout[iout] = t
            iout += 1
            if iout >= nout:
                status = ST_DONE
                break
            continue
        if t >= t_stop:
            status = ST_CHUNK
            break
        if nev >= max_events:
            status = ST_MAXEV
            break
        if nev >= cap - 4:
            status = ST_FULL
            break
        m = mode_of(hs, ts, stop, rock)
        # ---- functions already at/below zero: event now
        ev = -1
        for k in range(NSLOT):
            kd = kinds[m, k]
            if kd == K_NONE or armed[k] == 0:
                continue
            thr = goff[k] - jtol(js[k], js_tol) if kd == K_GAP else 0.0
            fk = dot(R[m, k], x)
            if fk <= thr:
                ev = k
                break
            # round-off snap: a function approaching its threshold closer than F_SNAP is at
            # the event (at the finest steps x + v h rounds to x: the bisection would crawl)
            # (gaps and stuck-contact forces only: a rock function snapped early would close
            # the Kelvin-Voigt contact at a tensile force, which reopens it at once)
            if kd == K_GAP or kd == K_STICK:
                snap = F_SNAP_N if kd == K_STICK else F_SNAP_M
                if fk <= thr + snap and dot(R1[m, k], x) < 0.0:
                    ev = k
                    break
        if ev < 0:
            # ---- trial step
            lev = level
            rem = t_next - t
            while lev < L and h[lev] > rem + 0.5 * h[L]:
                lev += 1
            hh = h[lev]
            P = Phi[m, lev]
            for i in range(NX):
                s = 0.0
                for j in range(NX):
                    s += P[i, j] * x[j]
                xb[i] = s
            nsteps += 1
            safe = True
            cross = -1
            bad = -1
            gmin = 1e300
            for k in range(NSLOT):
                kd = kinds[m, k]
                if kd == K_NONE or armed[k] == 0:
                    continue
                off = goff[k] if kd == K_GAP else 0.0
                thr = off - jtol(js[k], js_tol) if kd == K_GAP else 0.0
                gb = dot(R[m, k], xb)
                if gb <= thr:
                    safe = False
                    if gb < gmin:
                        gmin = gb
                        cross = k
                    continue
                ga = dot(R[m, k], x)
                if js[k] >= 1 and ga < off:
                    ga = off
                da = dot(R1[m, k], x)
                a2 = max(abs(dot(R2[m, k], x)), abs(dot(R2[m, k], xb)))
                a3 = max(abs(dot(R3[m, k], x)), abs(dot(R3[m, k], xb)))
                ab = 1.5 * (a2 + hh * a3)
                lb1 = min(ga, ga + da * hh - 0.5 * ab * hh * hh)
                lb2 = min(ga, gb) - ab * hh * hh * 0.125
                if max(lb1, lb2) <= thr:
                    safe = False
                    bad = k
            landing = lev > level
            if not (safe or lev == L):
                level = lev + 1
                if cross >= 0:
                    bracketed = 1
                    bslot = cross
                continue
            # ---- accept the step
            for q in range(NQF):
                if hasq[m, q]:
                    Wq = W[m, lev, q]
                    s = 0.0
                    for i in range(NX):
                        r = 0.0
                        for j in range(NX):
                            r += Wq[i, j] * x[j]
                        s += x[i] * r
                    acc[q] += s
            for i in range(NX):
                x[i] = xb[i]
            t += hh
            for k in range(NSLOT):
                if kinds[m, k] == K_NONE:
                    continue
                v = dot(R[m, k], x)
                if k == 5:
                    # re-close watch only while the tool is indented (d = -R[m, 4] . x > 0)
                    if dot(R[m, 4], x) < 0.0 and v > 0.0:
                        armed[5] = 1
                    else:
                        armed[5] = 0
                    continue
                off = goff[k] if kinds[m, k] == K_GAP else 0.0
                if armed[k] == 0 and v > off:
                    armed[k] = 1
                if js[k] >= 1 and v - off > 10.0 * jtol(js[k], js_tol):
                    js[k] = 0
                    if kinds[m, k] == K_GAP:
                        goff[k] = 0.0
            if cross < 0 and lev >= 8 and not landing:
                crawl += 1
            elif cross < 0:
                crawl = 0
            if cross < 0 and crawl > 200 and bad >= 0:
                # crawl guard: a contact hovering at zero force / zero speed (tangential root)
                # cannot be certified with steps > h0 / 2^16: decide it now (see docs)
                ev = bad
                crawl = 0
                escapes += 1
                forced = 1
                if fst.shape[0] >= 9:
                    fst[5] = t
                    fst[6] = bad
                    fst[7] = m
                    fst[8] = dot(R[m, bad], x)
                    if fst.shape[0] >= 12:
                        fst[9] = dot(R1[m, bad], x)
                        fst[10] = lev
                        fst[11] = dot(R2[m, bad], x)
            elif cross < 0:
                if landing:
                    pass          # the output grid forced a short step: keep the level
                elif bracketed == 1:
                    # bisection: the crossing lies in the next step of this length
                    bracketed = 2
                    level = lev
                elif bracketed == 2:
                    # two safe halves in a row: the bracketed root is gone (a grazing dip
                    # seen by the coarse step only, or the slot was disarmed) - stop the
                    # bisection instead of crawling at the fine level until the next event
                    bracketed = 0
                    if lev > 0:
                        level = lev - 1
                elif lev > 0:
                    level = lev - 1
                continue
            else:
                ev = cross
        # ---- handle the event of slot ev at time t
        kd = kinds[m, ev]
        fz = forced
        forced = 0
        bracketed = 0
        level = 0
        if kd == K_GAP:
            vm = dot(R1[m, ev], x)
            if vm >= 0.0 or fz == 1:
                if fz == 1:
                    # crawl guard: stick if the pair stays pressed, else let it go untracked
                    # until the gap opens by 1e-9 m
                    if abs(vm) < v_stick:
                        P2, vm2, loss2, wd2, rel2, nhs, nts, nstop, ok, mc = resolve_impact(
                            x, x2, hs, ts, stop, rock, compliant, ev, 0.0, True, v_stick, M, GR,
                            omega, R, Pc2, Lc2)
                        if ok and dot(R[mc, ev], x2) > 0.0:
                            vb0 = x[IVB]
                            for i in range(NX):
                                x[i] = x2[i]
                            for q in range(4):
                                acc[3 + q] += Lc2[q]
                            acc[7] += wd2
                            nev = log_ev(nev, t, ev, E_STICK, vm2, P2, loss2,
                                         0.5 * m_b * (x[IVB] * x[IVB] - vb0 * vb0), x[IVB],
                                         ev_t, ev_pair, ev_kind, ev_v, ev_P, ev_loss, ev_dke,
                                         ev_vb)
                            nev = log_releases(rel2, t, x, GR, omega, js, goff, armed, js_tol, nev, ev_t,
                                               ev_pair, ev_kind, ev_v, ev_P, ev_loss, ev_dke,
                                               ev_vb)
                            hs, ts, stop = nhs, nts, nstop
                            js[ev] = 1
                            continue
                    js[ev] = 4
                    continue
                # grazing (zero-speed) touch: no impulse; widen this pair's tolerance so a
                # contact hovering at zero force does not make the search crawl at h_L
                gv = dot(R[m, ev], x) - goff[ev]
                js[ev] = min(js[ev] + 1, 4)
                if gv < -1e3 * js_tol:
                    armed[ev] = 0
                    missed += 1
                    fst[1] = t
                    fst[2] = ev
                    fst[3] = dot(R[m, ev], x)
                    fst[4] = vm
                continue
            vb0 = x[IVB]
            Pimp, vm, loss, wd, rel, nhs, nts, nstop, ok, mc = resolve_impact(
                x, xb, hs, ts, stop, rock, compliant, ev, erest[ev], False, v_stick, M, GR, omega,
                R, Pc, Lc)
            kind = E_BOUNCE
            # chatter rule (plastic impact, then stuck while the contact force is > 0)
            if erest[ev] * abs(vm) < v_stick:
                P2, vm2, loss2, wd2, rel2, shs, sts, sstop, ok2, mc = resolve_impact(
                    x, x2, hs, ts, stop, rock, compliant, ev, 0.0, True, v_stick, M, GR, omega,
                    R, Pc2, Lc2)
                if ok2 and dot(R[mc, ev], x2) > 0.0:
                    for i in range(NX):
                        xb[i] = x2[i]
                    for q in range(4):
                        Lc[q] = Lc2[q]
                    Pimp, vm, loss, wd, rel = P2, vm2, loss2, wd2, rel2
                    nhs, nts, nstop = shs, sts, sstop
                    kind = E_STICK
            for i in range(NX):
                x[i] = xb[i]
            for q in range(4):
                acc[3 + q] += Lc[q]
            acc[7] += wd
            js[ev] = 1
            goff[ev] = min(dot(GR[ev], x), 0.0)
            nev = log_ev(nev, t, ev, kind, vm, Pimp, loss,
                         0.5 * m_b * (x[IVB] * x[IVB] - vb0 * vb0), x[IVB],
                         ev_t, ev_pair, ev_kind, ev_v, ev_P, ev_loss, ev_dke, ev_vb)
            nev = log_releases(rel, t, x, GR, omega, js, goff, armed, js_tol, nev, ev_t, ev_pair, ev_kind,
                               ev_v, ev_P, ev_loss, ev_dke, ev_vb)
            hs, ts, stop = nhs, nts, nstop
        elif kd == K_STICK:
            if ev == 0:
                hs = 0
            elif ev == 1:
                ts = 0
            else:
                stop = 0
            # the released pair may sit slightly inside the tolerance it was stuck with: give
            # it a tolerance >= 10 x its overlap, else a gap resting exactly on the threshold
            # cannot be resolved (x + v h rounds to x at the finest steps: crawl)
            js[ev] = 1
            goff[ev] = min(dot(GR[ev], x), 0.0)
            nev = log_ev(nev, t, ev, E_RELEASE, 0.0, 0.0, 0.0, 0.0, x[IVB],
                         ev_t, ev_pair, ev_kind, ev_v, ev_P, ev_loss, ev_dke, ev_vb)
        elif kd == K_ROCK_ON:
            rock = 1
            armed[5] = 0
            if ev == 5:
                # closed at zero force inside the rock: the opening function starts at 0
                armed[4] = 0
            nev = log_ev(nev, t, 4, E_ROCK_CLOSE, x[IVB], 0.0, 0.0, 0.0, x[IVB],
                         ev_t, ev_pair, ev_kind, ev_v, ev_P, ev_loss, ev_dke, ev_vb)
        elif kd == K_ROCK_OFF:
            rock = 0
            mn = mode_of(hs, ts, stop, rock)
            if dot(R[mn, ev], x) <= 0.0:
                armed[ev] = 0          # opened while indented: slot 5 watches re-closing
            armed[5] = 0               # armed after the first step, once -(d + tau d') > 0
            nev = log_ev(nev, t, 4, E_ROCK_OPEN, x[IVB], 0.0, 0.0, 0.0, x[IVB],
                         ev_t, ev_pair, ev_kind, ev_v, ev_P, ev_loss, ev_dke, ev_vb)
    fst[0] = t
    ist[0], ist[1], ist[2], ist[3] = hs, ts, stop, rock
    ist[4], ist[5], ist[6], ist[7], ist[8], ist[9] = level, bracketed, iout, nev, missed, nsteps
    ist[10] = escapes
    return status
