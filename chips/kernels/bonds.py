"""Parallel bonds of Potyondy & Cundall (2004, Int. J. Rock Mech. Min. Sci. 41:1329, s2.2.2
and eqs. 8-12, in their 3-D form) between spheres of a bonded agglomerate.

A bond between spheres i and j is an elastic disk of radius R_bar = lambda min(R_i, R_j)
(`scale` lambda, DESIGN.md: 0.8), area A = pi R_bar^2, moment of inertia I = pi R_bar^4 / 4
and polar moment J = pi R_bar^4 / 2, centred at the bond point
c = x_i + n (R_i + (|x_j - x_i| - R_i - R_j) / 2) on the line of centres, n = (x_j - x_i)/|.|.
It carries a normal force F_n (here TENSION-positive scalar), a shear force F_s (vector in the
disk plane), a twisting moment M_t (scalar about n) and a bending moment M_b (vector in the
disk plane), all as acting ON SPHERE i, updated incrementally from the relative motion of the
two sides at c over the step dt (normal/shear stiffness per area kn_bar, ks_bar, N/m^3):

    v_rel = (v_j + w_j x (c - x_j)) - (v_i + w_i x (c - x_i)),   w_rel = w_j - w_i
    F_n  += kn_bar A (v_rel . n) dt            F_s += ks_bar A (v_rel)_t dt
    M_t  += ks_bar J (w_rel . n) dt            M_b += kn_bar I (w_rel)_t dt

(( )_t: the part in the disk plane). Before the increment the stored F_s and M_b are turned
into the current disk plane (projected and rescaled to their length), so a rigid rotation of
the pair neither creates nor destroys bond load to first order (the spin about n is not
followed - the shear load of a bond spinning about its own axis is a second-order effect and
is neglected, as in PFC3D 3.x). Sphere i receives F = F_n n + F_s and the torque
(c - x_i) x F + M_t n + M_b, sphere j the opposite force and -(c - x_j) x F... - M_t n - M_b,
so the bond conserves linear and angular momentum exactly.

Strength (Potyondy & Cundall 2004, eq. 12; their sigma_max = -F_n/A + |M_b| R_bar / I with
compression-positive F_n is our F_n/A + ... with tension-positive F_n):

    sigma_max = F_n / A + |M_b| R_bar / I  >= sigma_c   -> break (tension/bending)
    tau_max   = |F_s| / A + |M_t| R_bar / J >= tau_c    -> break (shear/twist)

A broken bond is flagged, its load is zeroed and it never carries load again: the kernel only
ever SETS the flag (nothing clears it; checkpoints carry it).

Consequences used in tests/chips/test_bonds.py: a pair pulled apart breaks at
F_n = sigma_c pi R_bar^2; a chain of spheres of spacing L bonded end to end is a beam with
E = kn_bar L (axial: EA/L = kn_bar A; bending: EI/L = kn_bar I), whose tip deflection under a
tip load P tends to Euler-Bernoulli P l^3 / (3 E I) as the number of bonds n grows; the lumped
chain deflects exactly P L^2 (n^3/3 - n/12) / (kn_bar I) + n P / (ks_bar A).

State columns (float64, per bond): see the S_* constants.
"""
from __future__ import annotations

import math

from .._jit import njit

S_FN = 0     #: normal force on i, tension positive (N)
S_FS = 1     #: shear force on i, 3 components S_FS..S_FS+2 (N)
S_MT = 4     #: twisting moment on i about n (N m)
S_MB = 5     #: bending moment on i, 3 components S_MB..S_MB+2 (N m)
N_STATE = 8

# per-bond parameter columns
B_KN = 0     #: kn_bar (N/m^3)
B_KS = 1     #: ks_bar (N/m^3)
B_SIGC = 2   #: sigma_c (Pa)
B_TAUC = 3   #: tau_c (Pa)
B_RBAR = 4   #: bonded-disk radius R_bar (m)
N_BPAR = 5


@njit
def bond_stresses(fn, fs, mt, mb, rbar):
    """(sigma_max, tau_max) of a bond (module docstring; Potyondy & Cundall 2004 eq. 12)."""
    area = math.pi * rbar * rbar
    inertia = 0.25 * math.pi * rbar ** 4
    polar = 2.0 * inertia
    return fn / area + mb * rbar / inertia, fs / area + abs(mt) * rbar / polar


@njit
def bond_forces(x, v, omega, radius, bi, bj, tab, state, broken, dt, force, torque):
    """Advance every intact bond by dt and ADD its forces/torques to force/torque (n, 3).

    x, v, omega (n, 3) sphere centres, velocities, angular velocities (world frame);
    radius (n,); bi, bj (nb,) int64; tab (nb, N_BPAR); state (nb, N_STATE) and broken (nb,)
    uint8 updated in place. Returns the number of bonds that broke in this call."""
    n_new = 0
    for k in range(bi.shape[0]):
        if broken[k]:
            continue
        i = bi[k]
        j = bj[k]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dz = x[j, 2] - x[i, 2]
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        nx, ny, nz = dx / dist, dy / dist, dz / dist
        kn = tab[k, B_KN]
        ks = tab[k, B_KS]
        rb = tab[k, B_RBAR]
        area = math.pi * rb * rb
        ib = 0.25 * math.pi * rb ** 4
        jb = 2.0 * ib
        # turn stored shear force / bending moment into the current disk plane
        for off in (S_FS, S_MB):
            ax, ay, az = state[k, off], state[k, off + 1], state[k, off + 2]
            mag0 = math.sqrt(ax * ax + ay * ay + az * az)
            if mag0 > 0.0:
                an = ax * nx + ay * ny + az * nz
                ax -= an * nx
                ay -= an * ny
                az -= an * nz
                mag1 = math.sqrt(ax * ax + ay * ay + az * az)
                f = mag0 / mag1 if mag1 > 0.0 else 0.0
                state[k, off] = ax * f
                state[k, off + 1] = ay * f
                state[k, off + 2] = az * f
        # bond point and lever arms
        li = radius[i] + 0.5 * (dist - radius[i] - radius[j])
        rix, riy, riz = li * nx, li * ny, li * nz              # c - x_i
        rjx, rjy, rjz = rix - dx, riy - dy, riz - dz           # c - x_j
        vix = v[i, 0] + omega[i, 1] * riz - omega[i, 2] * riy
        viy = v[i, 1] + omega[i, 2] * rix - omega[i, 0] * riz
        viz = v[i, 2] + omega[i, 0] * riy - omega[i, 1] * rix
        vjx = v[j, 0] + omega[j, 1] * rjz - omega[j, 2] * rjy
        vjy = v[j, 1] + omega[j, 2] * rjx - omega[j, 0] * rjz
        vjz = v[j, 2] + omega[j, 0] * rjy - omega[j, 1] * rjx
        vrx, vry, vrz = vjx - vix, vjy - viy, vjz - viz
        vn = vrx * nx + vry * ny + vrz * nz
        state[k, S_FN] += kn * area * vn * dt
        cs = ks * area * dt
        state[k, S_FS] += cs * (vrx - vn * nx)
        state[k, S_FS + 1] += cs * (vry - vn * ny)
        state[k, S_FS + 2] += cs * (vrz - vn * nz)
        wrx = omega[j, 0] - omega[i, 0]
        wry = omega[j, 1] - omega[i, 1]
        wrz = omega[j, 2] - omega[i, 2]
        wn = wrx * nx + wry * ny + wrz * nz
        state[k, S_MT] += ks * jb * wn * dt
        cb = kn * ib * dt
        state[k, S_MB] += cb * (wrx - wn * nx)
        state[k, S_MB + 1] += cb * (wry - wn * ny)
        state[k, S_MB + 2] += cb * (wrz - wn * nz)
        fn = state[k, S_FN]
        fsx, fsy, fsz = state[k, S_FS], state[k, S_FS + 1], state[k, S_FS + 2]
        mt = state[k, S_MT]
        mbx, mby, mbz = state[k, S_MB], state[k, S_MB + 1], state[k, S_MB + 2]
        sig, tau = bond_stresses(fn, math.sqrt(fsx * fsx + fsy * fsy + fsz * fsz), mt,
                                 math.sqrt(mbx * mbx + mby * mby + mbz * mbz), rb)
        if sig >= tab[k, B_SIGC] or tau >= tab[k, B_TAUC]:
            broken[k] = 1
            n_new += 1
            for c in range(N_STATE):
                state[k, c] = 0.0
            continue
        fx = fn * nx + fsx
        fy = fn * ny + fsy
        fz = fn * nz + fsz
        force[i, 0] += fx
        force[i, 1] += fy
        force[i, 2] += fz
        force[j, 0] -= fx
        force[j, 1] -= fy
        force[j, 2] -= fz
        mx = mt * nx + mbx
        my = mt * ny + mby
        mz = mt * nz + mbz
        torque[i, 0] += riy * fz - riz * fy + mx
        torque[i, 1] += riz * fx - rix * fz + my
        torque[i, 2] += rix * fy - riy * fx + mz
        torque[j, 0] -= rjy * fz - rjz * fy + mx
        torque[j, 1] -= rjz * fx - rjx * fz + my
        torque[j, 2] -= rjx * fy - rjy * fx + mz
    return n_new
