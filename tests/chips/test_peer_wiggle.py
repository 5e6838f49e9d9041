"""The moving wall's velocity in the tangential spring, both engines on one closed form
(docs/chips_peer.md, Causes): a sphere resting on a triangulated plate inclined by THETA, the
plate wiggled along z by A sin(w t) (rpud's tool motion; LIGGGHTS' `move/mesh wiggle`), the
sphere starting with the plate's velocity. A sphere held on an incline needs the friction
F = m (g + a) sin THETA and, against rolling, the torque F r: with tan THETA below both mu and
mu_r (`epsd2`: |M| <= mu_r F_n r) neither cap is reached whatever the plate's acceleration a,
and with A w^2 < g the normal force never vanishes: the sphere moves with the plate. Its offset
from the plate along the incline is the elastic deflection of the two springs alone, below
(mu + mu_r) m (g + A w^2) cos THETA / k_t(delta_min) (the shear spring at its cap, plus the
rolling spring's angle M / k_r times r, k_r = k_t r^2) at any time, and it must not drift. A
wall velocity missing from the slip velocity would wind the spring by the plate's own
tangential travel, A sin THETA (more than 10 times that bound), and the sphere would slip.
"""
import math
import shutil
import subprocess

import numpy as np
import pytest

from chips import ToolMotion
from chips.auger import AugerGeometry
from chips.engine import Watchdog
from chips.materials import effective_shear_modulus, effective_youngs_modulus
from chips.mesh_wall import AugerMesh, MeshAugerWall
from chips.motion import WorldMotion

from chips_helpers import MAT, R, make_sim

HAVE_LIGGGHTS = shutil.which("liggghts") is not None
G, MU, MU_R, THETA, F_HZ, DT = 9.81, 0.5, 0.3, math.radians(10.0), 50.0, 2e-6
W = 2 * math.pi * F_HZ
A = 0.5 * G / W ** 2                       # A w^2 = g / 2
N_PERIODS = 6
L = 3e-3

DECK = """atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region box block -0.004 0.004 -0.004 0.004 -0.004 0.004 units box
create_box 2 box
neighbor 1e-4 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype {E} {E}
fix m2 all property/global poissonsRatio peratomtype {nu} {nu}
fix m3 all property/global coefficientRestitution peratomtypepair 2 0.5 0.5 0.5 0.5
fix m4 all property/global coefficientFriction peratomtypepair 2 {mu} {mu} {mu} {mu}
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 {mur} {mur} {mur} {mur}
pair_style gran model hertz tangential history rolling_friction epsd2
pair_coeff * *
timestep {dt}
fix plate all mesh/surface file plate.stl type 2
fix wplate all wall/gran model hertz tangential history rolling_friction epsd2 mesh n_meshes 1 &
  meshes plate
fix vib all move/mesh mesh plate wiggle amplitude 0. 0. {A} period {T}
create_atoms 1 single {x} {y} {z} units box
set atom 1 diameter {d} density {rho} vz {vz}
fix integr all nve/sphere
fix grav all gravity {g} vector 0.0 0.0 -1.0
variable t equal step*dt
variable px equal x[1]
variable pz equal z[1]
fix out all print {every} "${{t}} ${{px}} ${{pz}}" file x.txt screen no
run {n}
"""


def _plate():
    """Two triangles of a square plate through the origin, inclined by THETA about y."""
    c, s = math.cos(THETA), math.sin(THETA)
    sq = np.array([[-L, -L], [L, -L], [L, L], [-L, L]])
    pts = np.stack([sq[:, 0] * c, sq[:, 1], sq[:, 0] * s], 1)
    return pts, np.array([[0, 1, 2], [0, 2, 3]]), np.array([-s, 0.0, c])


def _start():
    """The resting sphere: over the plate's first triangle, overlap of the load m g cos THETA."""
    m = MAT.density * 4 / 3 * math.pi * R ** 3
    e_star = effective_youngs_modulus(MAT, MAT)
    delta = (m * G * math.cos(THETA) / (4 / 3 * e_star * math.sqrt(R))) ** (2 / 3)
    pts, _, n = _plate()
    foot = pts[0] + 0.6 * (pts[1] - pts[0]) + 0.2 * (pts[2] - pts[1])
    return foot + (R - delta) * n, m, delta


def _s_max(m, delta0):
    g_star = effective_shear_modulus(MAT, MAT)
    delta_min = delta0 * 0.5 ** (2 / 3)           # the load at a = -g/2
    k_t = 8 * g_star * math.sqrt(R * delta_min)
    return (MU + MU_R) * m * (G + A * W ** 2) * math.cos(THETA) / k_t


def _offsets(t, x, z, x0):
    """Displacement of the sphere from its start, relative to the plate, along the incline."""
    d = np.stack([x - x0[0], z - x0[2] - A * np.sin(W * t)], 1)
    return d @ np.array([math.cos(THETA), math.sin(THETA)])


def test_sphere_on_a_wiggled_incline_moves_with_it_rpud():
    x0, m, delta0 = _start()
    pts, tris, _ = _plate()
    mesh = AugerMesh(pts, tris, np.zeros(2, int), 0.0, 0.0, "inclined plate")
    tool = MeshAugerWall(AugerGeometry(), WorldMotion(ToolMotion(A, F_HZ, 0.0), 1), 0,
                         mesh=mesh)
    # the kinetic energy passes through ~0 twice a period: the watchdog's scale is the plate's
    wd = Watchdog(energy_scale=0.5 * m * (A * W) ** 2)
    sim = make_sim([x0], mu=MU, mur=MU_R, rolling="epsd2", dt=DT, v=[[0.0, 0.0, A * W]],
                   gravity=(0, 0, -G), tool=tool, watchdog=wd)
    every = 100
    rows = []
    for _ in range(int(N_PERIODS / F_HZ / DT) // every):
        sim.run(every)
        rows.append((sim.time, sim.x[0, 0], sim.x[0, 2]))
    t, x, z = np.array(rows).T
    off = _offsets(t, x, z, x0)
    s_max = _s_max(m, delta0)
    assert A * math.sin(THETA) > 10 * s_max           # a lost wall velocity would show
    assert math.tan(THETA) < min(MU, MU_R)
    assert np.abs(off).max() < s_max
    last = t > t[-1] - 1 / F_HZ
    first = (t > 1 / F_HZ) & (t < 2 / F_HZ)
    assert abs(off[last].mean() - off[first].mean()) < 0.05 * s_max   # no drift


@pytest.mark.skipif(not HAVE_LIGGGHTS, reason="LIGGGHTS (Debian package liggghts) not installed")
def test_sphere_on_a_wiggled_incline_moves_with_it_liggghts(tmp_path):
    x0, m, delta0 = _start()
    pts, tris, n = _plate()
    facets = "".join(
        "facet normal %r %r %r\n outer loop\n" % tuple(map(float, n))
        + "".join("  vertex %r %r %r\n" % tuple(map(float, p)) for p in pts[tri])
        + " endloop\nendfacet\n" for tri in tris)
    (tmp_path / "plate.stl").write_text(f"solid plate\n{facets}endsolid plate\n")
    every = 100
    nsteps = int(N_PERIODS / F_HZ / DT)
    (tmp_path / "in.wiggle").write_text(DECK.format(
        E=MAT.youngs_modulus, nu=MAT.poisson_ratio, mu=MU, mur=MU_R, dt=DT, A=repr(A), T=repr(1 / F_HZ),
        x=repr(float(x0[0])), y=repr(float(x0[1])), z=repr(float(x0[2])), d=2 * R, rho=MAT.density,
        vz=repr(A * W), g=G, every=every, n=nsteps))
    subprocess.run(["liggghts", "-in", "in.wiggle", "-log", "log.wiggle"], cwd=tmp_path,
                   check=True, capture_output=True)
    t, x, z = np.loadtxt(tmp_path / "x.txt", comments="#").T
    off = _offsets(t, x, z, x0)
    s_max = _s_max(m, delta0)
    assert np.abs(off).max() < s_max
    last = t > t[-1] - 1 / F_HZ
    first = (t > 1 / F_HZ) & (t < 2 / F_HZ)
    assert abs(off[last].mean() - off[first].mean()) < 0.05 * s_max
