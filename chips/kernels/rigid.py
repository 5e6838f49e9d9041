"""Quaternion rigid-body helpers for clumps (numba kernels on plain arrays).

Convention: q = (w, x, y, z), scalar first, |q| = 1; R(q) maps BODY to WORLD components,
v_world = q (0, v_body) q*, i.e. R(q) = (w^2 - |e|^2) 1 + 2 e e^T + 2 w [e]x with e = (x, y, z).
The body frame is the principal frame of the clump (`chips.clumps`: body inertia diagonal,
I_1 <= I_2 <= I_3); a sphere of the clump sits at x_com + R(q) offset.

Rotation integrator: the symplectic splitting of the free rigid body of Dullweber, Leimkuhler &
McLachlan (1997, J. Chem. Phys. 107:5840), in the quaternion form NO_SQUISH of Miller, Eleftheriou,
Pattnaik, Ndirango, Newns & Martyna (2002, J. Chem. Phys. 116:8649) that LAMMPS/LIGGGHTS use for
rigid bodies. Euler's equations in the body frame, I w' = (I w) x w + tau_b, with L_b = I w:

  kick   L_w <- L_w + (dt/2) tau_w                      (world-frame angular momentum)
  drift  L_b = R(q)^T L_w, then the free rotor H = sum_k L_k^2 / (2 I_k) is split into its three
         exactly solvable pieces H_k, composed symmetrically
             R_1(dt/2) R_2(dt/2) R_3(dt) R_2(dt/2) R_1(dt/2),
         where R_k(h) turns the body about its own axis k by phi = h L_k / I_k:
             q <- q (cos phi/2, sin phi/2 e_k),   L_b <- R_k(phi)^T L_b
         (each piece is the exact flow of H_k; L_w = R(q) L_b is unchanged by every piece)
  kick   L_w <- L_w + (dt/2) tau_w(new positions)

Properties (Dullweber et al. 1997, s3): symplectic, time-reversible, second order; the world
angular momentum of a torque-free body is conserved to round-off, |q| = 1 is kept by
construction (re-normalised each step against round-off drift), the energy error is O(dt^2) and
bounded (no drift). tests/chips/test_rigid.py checks all of these and the analytic precession
of a symmetric top.
"""
from __future__ import annotations

import math

import numpy as np

from .._jit import njit, njit_inline


@njit
def quat_normalize(q):
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return np.array([q[0] / n, q[1] / n, q[2] / n, q[3] / n])


@njit
def quat_mul(a, b):
    """Hamilton product a b (rotation b first, then a)."""
    return np.array([
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]])


@njit
def quat_conj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


@njit
def quat_to_matrix(q):
    """R(q): body -> world (module docstring)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    m = np.empty((3, 3))
    m[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    m[0, 1] = 2.0 * (x * y - w * z)
    m[0, 2] = 2.0 * (x * z + w * y)
    m[1, 0] = 2.0 * (x * y + w * z)
    m[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    m[1, 2] = 2.0 * (y * z - w * x)
    m[2, 0] = 2.0 * (x * z - w * y)
    m[2, 1] = 2.0 * (y * z + w * x)
    m[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return m


@njit
def rotate_scalar(w, ex, ey, ez, vx, vy, vz):
    """R(q) v on scalars (allocation-free, for kernels): v + 2 w (e x v) + 2 e x (e x v)."""
    tx = 2.0 * (ey * vz - ez * vy)
    ty = 2.0 * (ez * vx - ex * vz)
    tz = 2.0 * (ex * vy - ey * vx)
    return (vx + w * tx + (ey * tz - ez * ty),
            vy + w * ty + (ez * tx - ex * tz),
            vz + w * tz + (ex * ty - ey * tx))


@njit
def quat_rotate(q, v):
    """Body -> world: R(q) v."""
    a, b, c = rotate_scalar(q[0], q[1], q[2], q[3], v[0], v[1], v[2])
    return np.array([a, b, c])


@njit
def quat_rotate_inv(q, v):
    """World -> body: R(q)^T v."""
    a, b, c = rotate_scalar(q[0], -q[1], -q[2], -q[3], v[0], v[1], v[2])
    return np.array([a, b, c])


@njit
def quat_from_axis_angle(axis, angle):
    n = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    s = math.sin(0.5 * angle) / n
    return np.array([math.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s])


def quat_from_matrix(m) -> np.ndarray:
    """Unit quaternion of a proper rotation matrix (Shepperd 1978, J. Guid. Control 1:223)."""
    m = np.asarray(m, dtype=float)
    if abs(np.linalg.det(m) - 1.0) > 1e-9 or not np.allclose(m @ m.T, np.eye(3), atol=1e-9):
        raise ValueError("m: not a proper rotation matrix (det 1, orthonormal)")
    tr = np.trace(m)
    cand = np.array([tr, m[0, 0], m[1, 1], m[2, 2]])
    k = int(np.argmax(cand))
    if k == 0:
        w = 0.5 * math.sqrt(1.0 + tr)
        q = [w, (m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w),
             (m[1, 0] - m[0, 1]) / (4 * w)]
    elif k == 1:
        x = 0.5 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / (4 * x), x, (m[0, 1] + m[1, 0]) / (4 * x),
             (m[0, 2] + m[2, 0]) / (4 * x)]
    elif k == 2:
        y = 0.5 * math.sqrt(1.0 - m[0, 0] + m[1, 1] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / (4 * y), (m[0, 1] + m[1, 0]) / (4 * y), y,
             (m[1, 2] + m[2, 1]) / (4 * y)]
    else:
        z = 0.5 * math.sqrt(1.0 - m[0, 0] - m[1, 1] + m[2, 2])
        q = [(m[1, 0] - m[0, 1]) / (4 * z), (m[0, 2] + m[2, 0]) / (4 * z),
             (m[1, 2] + m[2, 1]) / (4 * z), z]
    q = np.array(q)
    return q if q[0] >= 0 else -q


#: half-angles |a| <= this take the Taylor polynomials of `cos_sin_half` (its docstring)
SMALL_HALF_ANGLE = 2.0 ** -7


@njit
def cos_sin_half(a):
    """(cos a, sin a). For |a| <= SMALL_HALF_ANGLE (a body step turns by ~1e-4 rad, so almost
    always) the Taylor polynomials to a^8 and a^7: the first omitted terms, a^10/10! and a^9/9!,
    are below 3e-23 relative there, far under half an ulp (1.1e-16), so the result is the
    rounded polynomial, within ~1 ulp of libm's; beyond it libm's cos and sin (a sincos call of
    ~12 ns, which was half of a body's rotation; docs/performance.md)."""
    if abs(a) <= SMALL_HALF_ANGLE:
        a2 = a * a
        c = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0 - a2 * (1.0 / 720.0 - a2 * (1.0 / 40320.0))))
        s = a * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0 - a2 * (1.0 / 5040.0))))
        return c, s
    return math.cos(a), math.sin(a)


@njit_inline
def _about_body_axis(w, x, y, z, l0, l1, l2, k, phi):
    """Piece R_k(phi) of the splitting on scalars: q <- q (cos phi/2, sin phi/2 e_k),
    L_b <- R_k^T L_b; returns the new (w, x, y, z, L_0, L_1, L_2)."""
    ch, sh = cos_sin_half(0.5 * phi)
    c = ch * ch - sh * sh   # cos phi
    s = 2.0 * sh * ch       # sin phi
    if k == 0:
        return (w * ch - x * sh, x * ch + w * sh, y * ch + z * sh, z * ch - y * sh,
                l0, c * l1 + s * l2, -s * l1 + c * l2)
    if k == 1:
        return (w * ch - y * sh, x * ch - z * sh, y * ch + w * sh, z * ch + x * sh,
                c * l0 - s * l2, l1, s * l0 + c * l2)
    return (w * ch - z * sh, x * ch + y * sh, y * ch - x * sh, z * ch + w * sh,
            c * l0 + s * l1, -s * l0 + c * l1, l2)


#: the sub-rotations of the splitting (module docstring): body axis k, and the step as a
#: multiple of dt/2
_PIECES = ((0, 1.0), (1, 1.0), (2, 2.0), (1, 1.0), (0, 1.0))


@njit_inline
def free_rotor(w, x, y, z, l0, l1, l2, i0, i1, i2, dt):
    """Free rotation over dt by the symmetric splitting (module docstring) on scalars: the
    quaternion (w, x, y, z) and the body angular momentum L_b; returns both, |q| renormalised.
    (One body; `rotate_live` runs the same pieces over many bodies.)"""
    h = 0.5 * dt
    for p in range(5):
        k, mult = _PIECES[p]
        lk = l0 if k == 0 else (l1 if k == 1 else l2)
        ik = i0 if k == 0 else (i1 if k == 1 else i2)
        w, x, y, z, l0, l1, l2 = _about_body_axis(w, x, y, z, l0, l1, l2, k, mult * h * lk / ik)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return w / n, x / n, y / n, z / n, l0, l1, l2


@njit
def free_rotor_step(q, lb, inertia, dt):
    """`free_rotor` on arrays: q (4,) and the body angular momentum lb (3,) updated in place;
    inertia (3,) principal moments."""
    q[0], q[1], q[2], q[3], lb[0], lb[1], lb[2] = free_rotor(
        q[0], q[1], q[2], q[3], lb[0], lb[1], lb[2], inertia[0], inertia[1], inertia[2], dt)


@njit
def kick_bodies(vel, lw, force, torque, inv_mass, g0, g1, g2, h, frozen):
    """Kick of the unfrozen bodies over h: v += h (F / M + g), L_w += h T (world frame)."""
    for b in range(vel.shape[0]):
        if frozen[b]:
            continue
        vel[b, 0] += h * (force[b, 0] * inv_mass[b] + g0)
        vel[b, 1] += h * (force[b, 1] * inv_mass[b] + g1)
        vel[b, 2] += h * (force[b, 2] * inv_mass[b] + g2)
        lw[b, 0] += h * torque[b, 0]
        lw[b, 1] += h * torque[b, 1]
        lw[b, 2] += h * torque[b, 2]


@njit
def drift_bodies(com, vel, dt, frozen):
    """Drift of the centres of the unfrozen bodies over dt: x += dt v."""
    for b in range(com.shape[0]):
        if frozen[b]:
            continue
        com[b, 0] += dt * vel[b, 0]
        com[b, 1] += dt * vel[b, 1]
        com[b, 2] += dt * vel[b, 2]


@njit
def rotate_live(quat, lw, inertia, dt, frozen):
    """Drift of the rotation of every unfrozen body (`free_rotor`'s splitting: L_b = R(q)^T L_w,
    the five pieces, |q| renormalised, L_w = R(q) L_b), piece by piece over all bodies rather
    than body by body: one body's five pieces are a chain of dependent divisions and
    polynomials (~90 ns a body), while the same piece of different bodies is independent work
    the core overlaps (~57 ns a body; docs/performance.md, session 13). Frozen bodies are
    carried through the pieces in the scratch and not written back."""
    n = quat.shape[0]
    h = 0.5 * dt
    s = np.empty((7, n))
    for i in range(n):
        w, x, y, z = quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3]
        l0, l1, l2 = rotate_scalar(w, -x, -y, -z, lw[i, 0], lw[i, 1], lw[i, 2])
        s[0, i], s[1, i], s[2, i], s[3, i] = w, x, y, z
        s[4, i], s[5, i], s[6, i] = l0, l1, l2
    for p in range(5):
        k, mult = _PIECES[p]
        for i in range(n):
            lk = s[4 + k, i]
            w, x, y, z, l0, l1, l2 = _about_body_axis(s[0, i], s[1, i], s[2, i], s[3, i],
                                                      s[4, i], s[5, i], s[6, i], k,
                                                      mult * h * lk / inertia[i, k])
            s[0, i], s[1, i], s[2, i], s[3, i] = w, x, y, z
            s[4, i], s[5, i], s[6, i] = l0, l1, l2
    for i in range(n):
        if frozen[i]:
            continue
        w, x, y, z = s[0, i], s[1, i], s[2, i], s[3, i]
        nq = math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / nq, x / nq, y / nq, z / nq
        quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3] = w, x, y, z
        lw[i, 0], lw[i, 1], lw[i, 2] = rotate_scalar(w, x, y, z, s[4, i], s[5, i], s[6, i])


@njit
def rotate_bodies(quat, lw, inertia, dt):
    """Drift of every body: quat (n, 4), world angular momentum lw (n, 3) and principal
    moments inertia (n, 3); in place. Kicks (lw += dt/2 torque) are done by the caller."""
    rotate_live(quat, lw, inertia, dt, np.zeros(quat.shape[0], dtype=np.bool_))


@njit_inline
def body_omega(quat, lw, inertia, b):
    """World angular velocity of body b: w = R I^-1 R^T L_w."""
    w, x, y, z = quat[b, 0], quat[b, 1], quat[b, 2], quat[b, 3]
    a, c, d = rotate_scalar(w, -x, -y, -z, lw[b, 0], lw[b, 1], lw[b, 2])
    return rotate_scalar(w, x, y, z, a / inertia[b, 0], c / inertia[b, 1], d / inertia[b, 2])


@njit_inline
def point_velocity(vel, omega, b, r0, r1, r2):
    """Velocity of the point at R(q) offset = r from the centre of body b: v_com + w x r."""
    return (vel[b, 0] + omega[b, 1] * r2 - omega[b, 2] * r1,
            vel[b, 1] + omega[b, 2] * r0 - omega[b, 0] * r2,
            vel[b, 2] + omega[b, 0] * r1 - omega[b, 1] * r0)


@njit
def angular_velocity(quat, lw, inertia, out):
    """World angular velocity w = R I^-1 R^T L_w of every body into out (n, 3)."""
    for i in range(quat.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = body_omega(quat, lw, inertia, i)


@njit
def sphere_positions(com, quat, owner, offsets, out):
    """World centres of clump spheres: out[s] = com[owner[s]] + R(q_owner) offsets[s]."""
    for s in range(owner.shape[0]):
        b = owner[s]
        r = rotate_scalar(quat[b, 0], quat[b, 1], quat[b, 2], quat[b, 3],
                          offsets[s, 0], offsets[s, 1], offsets[s, 2])
        out[s, 0] = com[b, 0] + r[0]
        out[s, 1] = com[b, 1] + r[1]
        out[s, 2] = com[b, 2] + r[2]


@njit
def sphere_velocities(com, vel, omega, quat, owner, offsets, out):
    """World velocities of clump spheres: v_com + w x R(q) offset."""
    for s in range(owner.shape[0]):
        b = owner[s]
        r = rotate_scalar(quat[b, 0], quat[b, 1], quat[b, 2], quat[b, 3],
                          offsets[s, 0], offsets[s, 1], offsets[s, 2])
        out[s, 0], out[s, 1], out[s, 2] = point_velocity(vel, omega, b, r[0], r[1], r[2])


@njit
def gather_wrench(com, quat, owner, offsets, f_sphere, t_sphere, force, torque):
    """Sum sphere forces/torques onto their clumps: F = sum f, T = sum (t + R(q) off x f);
    force/torque (n, 3) are overwritten."""
    force[:] = 0.0
    torque[:] = 0.0
    for s in range(owner.shape[0]):
        b = owner[s]
        r = rotate_scalar(quat[b, 0], quat[b, 1], quat[b, 2], quat[b, 3],
                          offsets[s, 0], offsets[s, 1], offsets[s, 2])
        fx, fy, fz = f_sphere[s, 0], f_sphere[s, 1], f_sphere[s, 2]
        force[b, 0] += fx
        force[b, 1] += fy
        force[b, 2] += fz
        torque[b, 0] += t_sphere[s, 0] + r[1] * fz - r[2] * fy
        torque[b, 1] += t_sphere[s, 1] + r[2] * fx - r[0] * fz
        torque[b, 2] += t_sphere[s, 2] + r[0] * fy - r[1] * fx


@njit
def rotational_energy(quat, lw, inertia) -> np.ndarray:
    """Kinetic energy of rotation sum_k L_b,k^2 / (2 I_k) of every body (compiled: the
    watchdog calls it on every body at each check; as a Python loop it was ~10 % of a paper
    transport step, docs/performance.md)."""
    out = np.empty(quat.shape[0])
    for i in range(quat.shape[0]):
        b = quat_rotate_inv(quat[i], lw[i])
        out[i] = 0.5 * np.sum(b * b / inertia[i])
    return out


# ------------------------------------------------------------------ the integrate phases, fused
# `chips.clump_engine.ClumpSimulation` runs each phase as ONE kernel call: the same kernels as
# above, in the same order, on the same arrays (bit-identical to calling them one by one from
# Python, which cost ~1.5 us of dispatch per call, ~10 calls per step).
@njit
def spins_of_spheres(omega, owner, w):
    """w_s = w_b of the sphere's body."""
    for s in range(owner.shape[0]):
        b = owner[s]
        w[s, 0] = omega[b, 0]
        w[s, 1] = omega[b, 1]
        w[s, 2] = omega[b, 2]


@njit
def sync_spheres(com, vel, quat, lw, inertia, owner, offsets, omega, x, v, w):
    """The spheres follow the bodies (module docstring of chips.clump_engine, 3)."""
    angular_velocity(quat, lw, inertia, omega)
    sphere_positions(com, quat, owner, offsets, x)
    sphere_velocities(com, vel, omega, quat, owner, offsets, v)
    spins_of_spheres(omega, owner, w)


@njit
def integrate_second(com, vel, quat, lw, inv_mass, inertia, frozen, owner, offsets, f, t,
                     bforce, btorque, omega, v, w, g0, g1, g2, dt):
    """Phase 8 for the bodies: gather the sphere forces, kick over dt/2, sphere velocities."""
    gather_wrench(com, quat, owner, offsets, f, t, bforce, btorque)
    kick_bodies(vel, lw, bforce, btorque, inv_mass, g0, g1, g2, 0.5 * dt, frozen)
    angular_velocity(quat, lw, inertia, omega)
    sphere_velocities(com, vel, omega, quat, owner, offsets, v)
    spins_of_spheres(omega, owner, w)


@njit
def follow_live(com, vel, quat, lw, inertia, frozen, owner, offsets, omega, x, v, w):
    """`sync_spheres` for the unfrozen bodies only, one rotation R(q) offset per sphere for its
    position and its velocity: a frozen (parked) body does not move, so its spheres keep what
    the full `sync_spheres` gave them when it was parked."""
    for b in range(quat.shape[0]):
        if frozen[b]:
            continue
        omega[b, 0], omega[b, 1], omega[b, 2] = body_omega(quat, lw, inertia, b)
    for s in range(owner.shape[0]):
        b = owner[s]
        if frozen[b]:
            continue
        r0, r1, r2 = rotate_scalar(quat[b, 0], quat[b, 1], quat[b, 2], quat[b, 3],
                                   offsets[s, 0], offsets[s, 1], offsets[s, 2])
        x[s, 0] = com[b, 0] + r0
        x[s, 1] = com[b, 1] + r1
        x[s, 2] = com[b, 2] + r2
        v[s, 0], v[s, 1], v[s, 2] = point_velocity(vel, omega, b, r0, r1, r2)
        w[s, 0] = omega[b, 0]
        w[s, 1] = omega[b, 1]
        w[s, 2] = omega[b, 2]


@njit
def integrate_first(com, vel, quat, lw, inv_mass, inertia, frozen, owner, offsets, f, t,
                    bforce, btorque, omega, x, v, w, g0, g1, g2, dt, pending):
    """Phase 1 for the bodies (the pending second half of the last step first): kick over
    dt/2, drift, rotation, then the spheres follow; frozen bodies are not integrated (they
    were parked at rest: zero velocity and angular momentum) and their spheres not touched."""
    if pending:     # the bodies' half of phase 8; its sphere velocities and spins would be
        #             overwritten below before anything reads them, so they are not computed
        gather_wrench(com, quat, owner, offsets, f, t, bforce, btorque)
        kick_bodies(vel, lw, bforce, btorque, inv_mass, g0, g1, g2, 0.5 * dt, frozen)
    kick_bodies(vel, lw, bforce, btorque, inv_mass, g0, g1, g2, 0.5 * dt, frozen)
    drift_bodies(com, vel, dt, frozen)
    rotate_live(quat, lw, inertia, dt, frozen)
    follow_live(com, vel, quat, lw, inertia, frozen, owner, offsets, omega, x, v, w)
