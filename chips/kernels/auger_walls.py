"""Contacts of spheres with the moving analytic auger (`chips.kernels.auger`), and the load of
the chips on the tool (`gather_tool_load`).

Each step the tool has turned by phi(t) about the world z axis and moved by z_tool(t); a world
centre p maps to the tool frame by rotating by -phi and subtracting z_tool, `auger_contacts`
returns up to three contacts (shaft, flight, tip - one per component), normals and contact
points go back to the world frame, and the tool's surface velocity at the world contact point c
is Omega e_z x c + dz_tool/dt e_z (`auger.wall_velocity`); the tool spins at Omega e_z for the
rolling model. The contact law is `contact.sphere_contact` with the wall's material row.

Candidates: the spheres within R_o + r + skin of the axis and above the lowest reach of the tip
over the whole axial motion (rotation-invariant bounds, so the list stays valid while no sphere
has moved skin/2). History: 3 slots (one per component) per candidate.

Free candidates are skipped exactly (`skip`, one row per candidate: [p0 (tool frame), gap]): a
candidate found touching nothing gets its clearance gap = d(p0) - r, d the signed distance to the
solid auger (`auger.auger_distance`, exact outside it) at its tool-frame centre p0. The solid is
rigid in the tool frame and a distance function is 1-Lipschitz, so while |p - p0| < gap the
sphere still touches nothing: no contact, no force, its history slots stay cleared - the same
forces as the full test, bit for bit, at a few ns instead of ~170 ns per candidate. gap < 0 (a
touching candidate, or a new list) means test fully; the rows are reset at every rebuild.

Tool load: the auger's forces on the candidates are first written to separate arrays, then
`gather_tool_load` adds them to the engine's forces and sums the axial moment and force of the
chips on the tool (the measured wall of the transport scene).
"""
from __future__ import annotations

import numpy as np

from .._jit import njit, pjit_twin, prange
from . import auger as A
from .contact import N_HIST, clear_history, sphere_contact

N_COMP = 3


@njit
def component_of(surface_id):
    """History slot of a surface: shaft 0, flight faces/rim/caps 1, tip 2."""
    if surface_id == A.SURF_SHAFT:
        return 0
    if surface_id == A.SURF_TIP:
        return 2
    return 1


@njit
def auger_candidates(x, r, reach, ro, zlow, flags):
    """flags[i] = 1 if sphere i can touch the tool before the next rebuild."""
    cnt = 0
    for i in range(x.shape[0]):
        rho = np.sqrt(x[i, 0] ** 2 + x[i, 1] ** 2)
        ok = rho < ro + r[i] + reach and x[i, 2] > zlow - r[i] - reach
        flags[i] = 1 if ok else 0
        cnt += flags[i]
    return cnt


#: the clearance kept below the exact gap (relative to the radius): covers the round-off of the
#: two distance evaluations (~1e-16 relative), costs nothing (a sphere moves ~1e-4 r per step)
SKIP_MARGIN = 1e-9
SKIP_COLS = 4      #: skip row: tool-frame centre p0 (3) and the clearance gap (< 0: test fully)


@pjit_twin
def auger_forces(x, v, w, r, m, mat, cand, ahist, scratch, skip, g, phi, ztool, omega,
                 omega_roll, zdot, wmat, ptab, rolling, dt, f, t):
    """Add the auger's contact forces on the candidate spheres to f, t. The rolling model
    sees the chip's spin relative to the wall's, w - omega_roll e_z (omega_roll = omega, the
    frame-invariant rule; 0 = the chip's absolute spin, LIGGGHTS-PUBLIC 3.8's wall rule:
    `chips.tool.AugerWall.roll_wall_spin`). skip: the free candidates' rows (module
    docstring), read and updated here."""
    for q in prange(cand.shape[0]):
        i = cand[q]
        xt, yt, zt = A.world_to_tool(x[i, 0], x[i, 1], x[i, 2], phi, ztool)
        gap = skip[q, 3]
        if gap > 0.0:
            dx = xt - skip[q, 0]
            dy = yt - skip[q, 1]
            dz = zt - skip[q, 2]
            if dx * dx + dy * dy + dz * dz < gap * gap:
                continue
        out = scratch[q]
        nc = A.auger_contacts(xt, yt, zt, r[i], g, out)
        if nc == 0:
            d = A.auger_distance(xt, yt, zt, g)[0]
            skip[q, 0] = xt
            skip[q, 1] = yt
            skip[q, 2] = zt
            skip[q, 3] = d - r[i] * (1.0 + SKIP_MARGIN)
        else:
            skip[q, 3] = -1.0
        used = 0
        ri = r[i]
        a = mat[i]
        for c in range(nc):
            comp = component_of(int(out[c, 7]))
            used |= 1 << comp
            k = q * N_COMP + comp
            enx, eny, enz = A.tool_to_world_vec(out[c, 1], out[c, 2], out[c, 3], phi)
            cx, cy, cz = A.tool_to_world(out[c, 4], out[c, 5], out[c, 6], phi, ztool)
            vwx, vwy, vwz = A.wall_velocity(cx, cy, cz, omega, zdot)
            F0, F1, F2, c0, c1, c2, M0, M1, M2 = sphere_contact(
                ahist, k, enx, eny, enz, out[c, 0],
                v[i, 0] - vwx, v[i, 1] - vwy, v[i, 2] - vwz,
                ri * w[i, 0], ri * w[i, 1], ri * w[i, 2],
                w[i, 0], w[i, 1], w[i, 2] - omega_roll,
                ri, m[i], ptab[a, wmat, 0], ptab[a, wmat, 1], ptab[a, wmat, 2],
                ptab[a, wmat, 3], ptab[a, wmat, 4], rolling, dt)
            f[i, 0] += F0
            f[i, 1] += F1
            f[i, 2] += F2
            t[i, 0] -= ri * c0 + M0
            t[i, 1] -= ri * c1 + M1
            t[i, 2] -= ri * c2 + M2
        for comp in range(N_COMP):
            if not (used >> comp) & 1:
                clear_history(ahist, q * N_COMP + comp)


@njit
def remap_auger_history(cand, ahist, old_slot_of, perm, old_ahist):
    """Carry history: old_slot_of[old particle index] = its old candidate row (-1 if none)."""
    for q in range(cand.shape[0]):
        o = old_slot_of[perm[cand[q]]]
        for comp in range(N_COMP):
            for c in range(ahist.shape[1]):
                ahist[q * N_COMP + comp, c] = old_ahist[o * N_COMP + comp, c] if o >= 0 else 0.0


@njit
def gather_tool_load(cand, skip, x, fa, ta, f, t, acc):
    """Add the auger's forces fa/ta on the candidates to f/t, zero fa/ta there, and
    accumulate acc[0] += sum (x_i x F_i)_z + T_i,z and acc[1] += sum F_i,z (on the chips).
    Candidates with skip[q, 3] > 0 touched nothing in the pass just run (skipped as free, or
    tested and found free: `auger_forces` sets gap < 0 on every touching one), so their fa/ta
    rows are zero and are passed over - the same sums (a few ns instead of ~3 per candidate;
    a wall that keeps no skip rows leaves them all at -1: every candidate is gathered)."""
    mz = 0.0
    fz = 0.0
    for q in range(cand.shape[0]):
        if skip[q, 3] > 0.0:
            continue
        i = cand[q]
        mz += x[i, 0] * fa[i, 1] - x[i, 1] * fa[i, 0] + ta[i, 2]
        fz += fa[i, 2]
        for c in range(3):
            f[i, c] += fa[i, c]
            t[i, c] += ta[i, c]
            fa[i, c] = 0.0
            ta[i, c] = 0.0
    acc[0] += mz
    acc[1] += fz
    acc[2] += 1.0
