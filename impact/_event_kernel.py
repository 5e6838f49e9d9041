"""numba kernel of the ``event`` method: exact flights, bracketed event search, event handling
(the Newton impact solve is ``impact.lcp``).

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
"""
from ._jit import njit
import numpy as np

from .lcp import dot, mode_of, resolve_impact
from .model import IVB, IC, IS, NX, K_GAP, K_STICK, K_ROCK_ON, K_ROCK_OFF, K_NONE, NSLOT, NQF

ST_DONE, ST_MAXEV, ST_CHUNK, ST_FULL, ST_STALL = 0, 2, 3, 4, 5
F_SNAP_M = 1e-15     # m: gap / rock functions this close to their threshold are at the event
F_SNAP_N = 1e-12     # N: the same for the contact force of a stuck pair
E_BOUNCE, E_STICK, E_RELEASE, E_ROCK_CLOSE, E_ROCK_OPEN = 0, 1, 2, 3, 4


@njit(cache=True)
def jtol(jsk, js_tol):
    """Penetration tolerance of a just-separated pair; grows x10 per grazing no-op (max 4)."""
    if jsk <= 0:
        return 0.0
    return js_tol * 10.0 ** (jsk - 1)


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
