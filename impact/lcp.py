"""numba kernel of the Newton impacts of the ``event`` method (the flights and the event search
are ``impact._event_kernel``).

Impacts: Newton restitution with the generalised-mass KKT system (the other stuck contacts
and the rigid horn stay enforced):  [M -G^T; G 0][y; mu] = [J^T; 0],  dq' = P y,
P = -(1 + e) v- / (J y), energy lost (1 - e^2) v-^2 / (2 J y), drive work -P d_J - P mu.d_G
(d = the u' term in the gap rate): the energy ledger closes to round-off.
"""
from ._jit import njit
import numpy as np

from .model import IC, IS, NX, mode_index

mode_of = njit(cache=True)(mode_index)     # the mode numbering of impact.model, compiled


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
    ids[0] = pair
    nc = 1
    for c in range(4):          # the stuck pairs: horn, tool, rear stop (stop 1), front (stop 2)
        stuck = hs == 1 if c == 0 else (ts == 1 if c == 1 else stop == c - 1)
        if stuck and pair != c:
            ids[nc] = c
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
