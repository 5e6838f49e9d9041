"""numba kernel of the ``penalty`` method: compliant contacts, explicit fixed step.

Normal contact laws (named as in LIGGGHTS), overlap d > 0, overlap rate d', force >= 0:

* ``hunt-crossley``: F = k d^1.5 (1 + chi d'), chi = c_hc / v_in (K. H. Hunt, F. R. E.
  Crossley, J. Appl. Mech. 42 (1975) 440); v_in = approach speed at first touch;
* ``hertz``: F = k d^1.5 + beta sqrt(m* k) d^0.25 d' (Tsuji, Tanaka, Ishida, Powder Technol. 71
  (1992) 239; the LIGGGHTS 'hertz' normal model).

The dimensionless damping (c_hc, beta) is fitted per restitution coefficient so that the
contact's coefficient of restitution equals e exactly (``impact.contact.fit_damping``).
The rock is the same unilateral Kelvin-Voigt contact as in the event method.

Integration: semi-implicit (symplectic) Euler, v += a(x, v) dt, x += v dt, forces first
(contacts -> rock -> springs -> gravity/preload), then integrate, then output.  The energy
ledger is accumulated with the step's force times the step's displacement; its residual is the
discretisation error and is reported (an energy gain is never silent).
"""
from ._jit import njit
import math
import numpy as np

from .model import NX, IX, IZF, IZB, IP, IV, IVF, IVB, IPD, IS, IC, I1


@njit(cache=True)
def _law(d, dd, vin, k, damp, mstar, law):
    """(total force, damping part) of the normal contact law, clamped at >= 0."""
    if d <= 0.0:
        return 0.0, 0.0
    el = k * d ** 1.5
    if law == 0:
        dp = el * damp / vin * dd if vin > 0 else 0.0
    else:
        dp = damp * math.sqrt(mstar * k) * d ** 0.25 * dd
    f = el + dp
    if f < 0.0:
        return 0.0, -el
    return f, dp


@njit(cache=True)
def run_penalty(par, x, t0, dt, nsteps, out_every, traj, tout, cst, ev_t, ev_pair, ev_v,
                ev_P, ev_loss, ev_dke, ev_vb, ist, acc):
    """Advance nsteps steps.  cst[p] = [active, v_in, J, loss, ke0, t0, nsteps] per pair
    (0 horn, 1 tool, 2 rear stop, 3 front stop); ist = [iout, nev, rock, n_fast, n_short];
    acc = [W_drive, W_rock, W_hdamp, loss x4, 0, W_pre, W_grav]."""
    M_T, m_f, m_b, m_h, k_h, c_h = par[0], par[1], par[2], par[3], par[4], par[5]
    compliant = par[6] > 0.5
    U, om, ph, F_p, k_p, g = par[7], par[8], par[9], par[10], par[11], par[12]
    k_s, r0, r_min, r_max, z_R, k_r, c_r = par[13], par[14], par[15], par[16], par[17], \
        par[18], par[19]
    k_c, law = par[20], int(par[21])
    v_max, n_min = par[30], par[31]
    iout, nev, rock = ist[0], ist[1], ist[2]
    cap = ev_t.shape[0]
    t = t0
    fc = np.zeros(4)
    fdp = np.zeros(4)
    dlt = np.zeros(4)
    ddl = np.zeros(4)
    for n in range(nsteps):
        S = math.sin(om * t + ph)
        C = math.cos(om * t + ph)
        X, zf, zb, p = x[IX], x[IZF], x[IZB], x[IP]
        V, vf, vb, pd = x[IV], x[IVF], x[IVB], x[IPD]
        ud = U * om * C
        # overlaps and rates: horn, tool, rear stop, front stop
        dlt[0] = X + p + U * S - zf
        ddl[0] = V + pd + ud - vf
        dlt[1] = zf - zb
        ddl[1] = vf - vb
        dlt[2] = X + r_min - zb
        ddl[2] = V - vb
        dlt[3] = zb - X - r_max
        ddl[3] = vb - V
        for q in range(4):
            if dlt[q] > 0.0:
                if cst[q, 0] == 0.0:
                    cst[q, 0] = 1.0
                    cst[q, 1] = max(ddl[q], 1e-12)
                    cst[q, 2] = 0.0
                    cst[q, 3] = 0.0
                    cst[q, 4] = 0.5 * m_b * vb * vb
                    cst[q, 5] = t
                    cst[q, 6] = 0.0
                    if ddl[q] > v_max:
                        ist[3] += 1
                f, d_ = _law(dlt[q], ddl[q], cst[q, 1], k_c, par[22 + q], par[26 + q], law)
                fc[q] = f
                fdp[q] = d_
                cst[q, 6] += 1.0
            else:
                fc[q] = 0.0
                fdp[q] = 0.0
                if cst[q, 0] == 1.0:
                    cst[q, 0] = 0.0
                    if cst[q, 6] < n_min:
                        ist[4] += 1
                    if nev < cap:
                        ev_t[nev] = cst[q, 5]
                        ev_pair[nev] = q
                        ev_v[nev] = -cst[q, 1]
                        ev_P[nev] = cst[q, 2]
                        ev_loss[nev] = cst[q, 3]
                        ev_dke[nev] = 0.5 * m_b * vb * vb - cst[q, 4]
                        ev_vb[nev] = vb
                    nev += 1
        # rock (unilateral Kelvin-Voigt, opens at zero force, closes at d = 0)
        dr = zb - z_R
        fr = 0.0
        if rock == 1:
            fr = k_r * dr + c_r * vb
            if fr <= 0.0:
                rock = 0
                fr = 0.0
        elif dr > 0.0 and vb > 0.0:
            rock = 1
            fr = k_r * dr + c_r * vb
            if fr < 0.0:
                fr = 0.0
        fs = -k_s * (zb - X - r0)
        # generalised forces
        FX = F_p - k_p * X + M_T * g - fs - fc[0] - fc[2] + fc[3]
        Ff = m_f * g + fc[0] - fc[1]
        Fb = m_b * g + fs + fc[1] + fc[2] - fc[3] - fr
        # integrate (semi-implicit Euler)
        V1 = V + FX / M_T * dt
        vf1 = vf + Ff / m_f * dt
        vb1 = vb + Fb / m_b * dt
        if compliant:
            Fp = -k_h * p - c_h * pd - fc[0]
            pd1 = pd + Fp / m_h * dt
        else:
            pd1 = 0.0
        x[IV], x[IVF], x[IVB], x[IPD] = V1, vf1, vb1, pd1
        x[IX] = X + V1 * dt
        x[IZF] = zf + vf1 * dt
        x[IZB] = zb + vb1 * dt
        x[IP] = p + pd1 * dt
        # ledger (force of the step x displacement of the step)
        ddx = np.empty(4)
        ddx[0] = (V1 + pd1 - vf1) * dt + U * (math.sin(om * (t + dt) + ph) - S)
        ddx[1] = (vf1 - vb1) * dt
        ddx[2] = (V1 - vb1) * dt
        ddx[3] = (vb1 - V1) * dt
        acc[0] += fc[0] * U * (math.sin(om * (t + dt) + ph) - S)
        for q in range(4):
            if fc[q] > 0.0 or fdp[q] != 0.0:
                acc[3 + q] += fdp[q] * ddx[q]
                cst[q, 3] += fdp[q] * ddx[q]
                cst[q, 2] += fc[q] * dt
                # elastic part stored in the contact
        acc[1] += fr * vb1 * dt
        if compliant:
            acc[2] += c_h * pd * pd1 * dt
        acc[8] += (F_p - 0.0) * V1 * dt
        acc[9] += g * (M_T * V1 + m_f * vf1 + m_b * vb1) * dt
        t = t0 + (n + 1) * dt
        if (n + 1) % out_every == 0 and iout < traj.shape[0]:
            for i in range(NX):
                traj[iout, i] = x[i]
            traj[iout, IS] = math.sin(om * t + ph)
            traj[iout, IC] = math.cos(om * t + ph)
            traj[iout, I1] = 1.0
            tout[iout] = t
            iout += 1
    ist[0], ist[1], ist[2] = iout, nev, rock
    return t
