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
def impact_map(x, hs, ts, stop, compliant, pair, e, M, GR, omega):
    """Newton impact of contact ``pair`` (0 horn, 1 tool, 2 rear stop, 3 front stop) on state x
    (velocities updated in place).  Returns (impulse, v-, energy lost, drive work)."""
    rows = np.zeros((4, NX))
    nc = 0
    if not compliant:
        rows[nc, IP] = 1.0
        nc += 1
    if hs == 1 and pair != 0:
        rows[nc, :] = GR[0]
        nc += 1
    if ts == 1 and pair != 1:
        rows[nc, :] = GR[1]
        nc += 1
    if stop == 1 and pair != 2:
        rows[nc, :] = GR[2]
        nc += 1
    if stop == 2 and pair != 3:
        rows[nc, :] = GR[3]
        nc += 1
    n = 4 + nc
    K = np.zeros((n, n))
    b = np.zeros(n)
    for i in range(4):
        K[i, i] = M[i]
        b[i] = GR[pair, i]
    for j in range(nc):
        for i in range(4):
            K[4 + j, i] = rows[j, i]
            K[i, 4 + j] = -rows[j, i]
    y = np.linalg.solve(K, b)
    vm = GR[pair, IS] * omega * x[IC]
    jy = 0.0
    for i in range(4):
        vm += GR[pair, i] * x[4 + i]
        jy += GR[pair, i] * y[i]
    P = -(1.0 + e) * vm / jy
    for i in range(4):
        x[4 + i] += P * y[i]
    wd = -P * GR[pair, IS] * omega * x[IC]
    for j in range(nc):
        wd -= P * y[4 + j] * rows[j, IS] * omega * x[IC]
    loss = 0.5 * (1.0 - e * e) * vm * vm / jy
    return P, vm, loss, wd


@njit(cache=True)
def run_event(Phi, W, R, R1, R2, R3, kinds, hasq, h, M, erest, GR, omega, compliant,
              v_stick, js_tol, m_b, x, fst, ist, armed, js, acc, t_out0, dt_out, nout,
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
        if nev >= cap - 2:
            status = ST_FULL
            break
        m = mode_of(hs, ts, stop, rock)
        # ---- functions already at/below zero: event now
        ev = -1
        for k in range(NSLOT):
            kd = kinds[m, k]
            if kd == K_NONE or armed[k] == 0:
                continue
            thr = -jtol(js[k], js_tol) if kd == K_GAP else 0.0
            if dot(R[m, k], x) <= thr:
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
                thr = -jtol(js[k], js_tol) if kd == K_GAP else 0.0
                gb = dot(R[m, k], xb)
                if gb <= thr:
                    safe = False
                    if gb < gmin:
                        gmin = gb
                        cross = k
                    continue
                ga = dot(R[m, k], x)
                if js[k] >= 1 and ga < 0.0:
                    ga = 0.0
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
                if armed[k] == 0 and v > 0.0:
                    armed[k] = 1
                if js[k] >= 1 and v > 10.0 * jtol(js[k], js_tol):
                    js[k] = 0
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
                    # stick if the pair stays pressed, else let it go untracked until the gap
                    # opens by 1e-9 m
                    nhs, nts, nstop = hs, ts, stop
                    ok = True
                    if ev == 0:
                        ok = ts == 0
                        nhs = 1
                    elif ev == 1:
                        ok = hs == 0
                        nts = 1
                    elif ev == 2:
                        nstop = 1
                    else:
                        nstop = 2
                    mc = mode_of(nhs, nts, nstop, rock)
                    if ok and abs(vm) < v_stick:
                        for i in range(NX):
                            x2[i] = x[i]
                        P2, vm2, loss2, wd2 = impact_map(x2, hs, ts, stop, compliant, ev, 0.0,
                                                         M, GR, omega)
                        if dot(R[mc, ev], x2) > 0.0:
                            vb0 = x[IVB]
                            for i in range(NX):
                                x[i] = x2[i]
                            acc[3 + ev] += loss2
                            acc[7] += wd2
                            hs, ts, stop = nhs, nts, nstop
                            ev_t[nev] = t
                            ev_pair[nev] = ev
                            ev_kind[nev] = E_STICK
                            ev_v[nev] = vm2
                            ev_P[nev] = P2
                            ev_loss[nev] = loss2
                            ev_dke[nev] = 0.5 * m_b * (x[IVB] * x[IVB] - vb0 * vb0)
                            ev_vb[nev] = x[IVB]
                            nev += 1
                            js[ev] = 1
                            continue
                    js[ev] = 4
                    continue
                # grazing (zero-speed) touch: no impulse; widen this pair's tolerance so a
                # contact hovering at zero force does not make the search crawl at h_L
                gv = dot(R[m, ev], x)
                js[ev] = min(js[ev] + 1, 4)
                if gv < -1e3 * js_tol:
                    armed[ev] = 0
                    missed += 1
                    fst[1] = t
                    fst[2] = ev
                    fst[3] = dot(R[m, ev], x)
                    fst[4] = vm
                continue
            for i in range(NX):
                xb[i] = x[i]
            vb0 = x[IVB]
            Pimp, vm, loss, wd = impact_map(xb, hs, ts, stop, compliant, ev, erest[ev], M,
                                            GR, omega)
            kind = E_BOUNCE
            # chatter rule
            if erest[ev] * abs(vm) < v_stick:
                nhs, nts, nstop = hs, ts, stop
                ok = True
                if ev == 0:
                    ok = ts == 0
                    nhs = 1
                elif ev == 1:
                    ok = hs == 0
                    nts = 1
                elif ev == 2:
                    nstop = 1
                else:
                    nstop = 2
                if ok:
                    for i in range(NX):
                        x2[i] = x[i]
                    P2, vm2, loss2, wd2 = impact_map(x2, hs, ts, stop, compliant, ev, 0.0, M,
                                                     GR, omega)
                    mc = mode_of(nhs, nts, nstop, rock)
                    if dot(R[mc, ev], x2) > 0.0:
                        for i in range(NX):
                            xb[i] = x2[i]
                        Pimp, vm, loss, wd = P2, vm2, loss2, wd2
                        hs, ts, stop = nhs, nts, nstop
                        kind = E_STICK
            for i in range(NX):
                x[i] = xb[i]
            acc[3 + ev] += loss
            acc[7] += wd
            js[ev] = 1
            ev_t[nev] = t
            ev_pair[nev] = ev
            ev_kind[nev] = kind
            ev_v[nev] = vm
            ev_P[nev] = Pimp
            ev_loss[nev] = loss
            ev_dke[nev] = 0.5 * m_b * (x[IVB] * x[IVB] - vb0 * vb0)
            ev_vb[nev] = x[IVB]
            nev += 1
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
            gv = dot(GR[ev], x)
            jn = 1
            while jn < 4 and jtol(jn, js_tol) < -10.0 * gv:
                jn += 1
            js[ev] = jn
            ev_t[nev] = t
            ev_pair[nev] = ev
            ev_kind[nev] = E_RELEASE
            ev_v[nev] = 0.0
            ev_P[nev] = 0.0
            ev_loss[nev] = 0.0
            ev_dke[nev] = 0.0
            ev_vb[nev] = x[IVB]
            nev += 1
        elif kd == K_ROCK_ON:
            rock = 1
            armed[5] = 0
            if ev == 5:
                # closed at zero force inside the rock: the opening function starts at 0
                armed[4] = 0
            ev_t[nev] = t
            ev_pair[nev] = 4
            ev_kind[nev] = E_ROCK_CLOSE
            ev_v[nev] = x[IVB]
            ev_P[nev] = 0.0
            ev_loss[nev] = 0.0
            ev_dke[nev] = 0.0
            ev_vb[nev] = x[IVB]
            nev += 1
        elif kd == K_ROCK_OFF:
            rock = 0
            mn = mode_of(hs, ts, stop, rock)
            if dot(R[mn, ev], x) <= 0.0:
                armed[ev] = 0          # opened while indented: slot 5 watches re-closing
            armed[5] = 0               # armed after the first step, once -(d + tau d') > 0
            ev_t[nev] = t
            ev_pair[nev] = 4
            ev_kind[nev] = E_ROCK_OPEN
            ev_v[nev] = x[IVB]
            ev_P[nev] = 0.0
            ev_loss[nev] = 0.0
            ev_dke[nev] = 0.0
            ev_vb[nev] = x[IVB]
            nev += 1
    fst[0] = t
    ist[0], ist[1], ist[2], ist[3] = hs, ts, stop, rock
    ist[4], ist[5], ist[6], ist[7], ist[8], ist[9] = level, bracketed, iout, nev, missed, nsteps
    ist[10] = escapes
    return status
