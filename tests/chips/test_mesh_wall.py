"""The triangle-mesh wall (chips.kernels.mesh_walls, chips.mesh_wall) against closed forms:

- a sphere pressed by delta onto a flat triangulated plate feels the Hertz force of a sphere on
  a wall, F = 4/3 E* sqrt(r) delta^1.5 (R* = r; Hertz 1882, Johnson 1985 eq. 4.23), wherever it
  touches it - inside a face, on an edge, on a vertex shared by six triangles: ONE contact;
- a sphere on the apex of a convex pyramid whose faces belong to three components feels one
  Hertz contact along the line apex -> centre (the apex deduplicated across components);
- a sphere dropped on the plate follows the engine's plane wall step for step;
- a sphere sliding across ~200 triangles decelerates at exactly mu g while it slips (Coulomb
  sliding, F_t = mu m g; the slip lasts 2/7 v0 / (mu g), then it rolls): a history lost at
  the triangle edges would cost ~2 steps of friction per crossing (~10 % here);
- the closest point on a triangle against brute-force sampling of the triangle;
- on the radial line through a shaft vertex column of the auger mesh the turning, moving tool
  gives the analytic wall's force and torque (frames, normal, wall velocity).
"""
import math

import numpy as np
import pytest

from chips.auger import AugerGeometry
from chips.kernels import mesh_walls as km
from chips.kernels.auger_walls import N_COMP
from chips.kernels.contact import N_HIST, ROLLING_CODES
from chips.materials import Interaction, Material, pair_table
from chips.mesh_wall import AugerMesh, MeshAugerWall
from chips.motion import RestMotion

from chips_helpers import MAT, R, make_sim, plane
from chips.tool import new_skip

CHIP = Material(density=2900.0, youngs_modulus=2.6e7, poisson_ratio=0.3)
STEEL = Material(density=7800.0, youngs_modulus=2.0e11, poisson_ratio=0.29)
TAB = pair_table([CHIP, STEEL], {(0, 0): Interaction(), (0, 1): Interaction(0.5, 0.3, 0.0),
                                 (1, 1): Interaction()})
E_STAR = 1.0 / ((1 - CHIP.poisson_ratio ** 2) / CHIP.youngs_modulus
                + (1 - STEEL.poisson_ratio ** 2) / STEEL.youngs_modulus)   # Johnson eq. 4.22


def plate(x0, x1, y0, y1, h, z=0.0, comp=0):
    """Flat plate z = const cut into squares of side h, two triangles each (one diagonal
    direction: six triangles meet at every inner vertex)."""
    nx, ny = int(round((x1 - x0) / h)), int(round((y1 - y0) / h))
    X, Y = np.meshgrid(np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1), indexing="ij")
    p = np.stack([X.ravel(), Y.ravel(), np.full(X.size, z)], 1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    v00 = (i * (ny + 1) + j).ravel()
    v10, v01 = v00 + ny + 1, v00 + 1
    v11 = v10 + 1
    t = np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])
    return p, t, np.full(len(t), comp)


def grid_of(tri, reach):
    return km.bin_triangles(tri, reach, reach)


def push(points, triangles, comp, centre, radius):
    """Force, torque and contact count of the mesh (at rest, tool frame = world) on one sphere
    at rest."""
    tri = km.pack_triangles(points, triangles)
    lo, inv_h, dims, cs, ct = grid_of(tri, radius)
    x = np.array([centre], float)
    m = np.array([CHIP.density * 4 / 3 * math.pi * radius ** 3])
    f, t = np.zeros((1, 3)), np.zeros((1, 3))
    hist = np.zeros((N_COMP, N_HIST))
    km.mesh_forces(x, np.zeros((1, 3)), np.zeros((1, 3)), np.array([radius]), m,
                   np.zeros(1, np.int32), np.zeros(1, np.int64), hist,
                   np.zeros((1, N_COMP, km.SCRATCH_COLS)), tri, np.asarray(comp, np.int64),
                   lo, inv_h, dims, cs, ct, 0.0, 0.0, 0.0, 0.0, 0.0, 1, TAB,
                   ROLLING_CODES["off"], 1e-7, -2.0, f, t)
    best = np.zeros((N_COMP, km.SCRATCH_COLS))
    n = km.nearest_per_component(*centre, radius, tri, np.asarray(comp, np.int64), lo, inv_h,
                                 dims, cs, ct, best)
    return f[0], t[0], n


def hertz(delta, r):
    return 4.0 / 3.0 * E_STAR * math.sqrt(r) * delta ** 1.5


H = 0.1e-3
RS = 0.2e-3
DELTA = 2e-6


@pytest.mark.parametrize("where", ["face", "edge", "diagonal", "vertex"])
def test_sphere_on_a_flat_plate_is_one_hertz_contact_anywhere(where):
    p, t, c = plate(-1e-3, 1e-3, -1e-3, 1e-3, H)
    xy = {"face": (0.3 * H, 0.6 * H), "edge": (0.5 * H, 0.0), "diagonal": (0.4 * H, 0.4 * H),
          "vertex": (0.0, 0.0)}[where]
    f, t_, n = push(p, t, c, (xy[0], xy[1], RS - DELTA), RS)
    assert n == 1
    np.testing.assert_allclose(f, [0.0, 0.0, hertz(DELTA, RS)], rtol=1e-9, atol=1e-12 *
                               hertz(DELTA, RS))
    np.testing.assert_allclose(t_, 0.0, atol=1e-20)


def test_vertex_shared_by_six_triangles_is_one_contact():
    # a hexagonal fan: six triangles around the origin, all of one component
    ang = np.arange(6) * math.pi / 3
    p = np.vstack([[0.0, 0.0, 0.0], np.stack([H * np.cos(ang), H * np.sin(ang),
                                              np.zeros(6)], 1)])
    t = np.array([[0, 1 + k, 1 + (k + 1) % 6] for k in range(6)])
    f, _, n = push(p, t, np.zeros(6, int), (0.0, 0.0, RS - DELTA), RS)
    assert n == 1
    np.testing.assert_allclose(f, [0, 0, hertz(DELTA, RS)], rtol=1e-9, atol=1e-20)


def test_convex_apex_of_three_components_is_one_contact_along_apex_to_centre():
    # a pyramid apex at the origin, its three faces labelled shaft, flight, tip
    base = np.array([[1.0, 0.0, -1.0], [-0.5, math.sqrt(0.75), -1.0],
                     [-0.5, -math.sqrt(0.75), -1.0]]) * H
    p = np.vstack([[0.0, 0.0, 0.0], base])
    t = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1]])
    e = np.array([0.2, -0.1, 1.0])
    e /= np.linalg.norm(e)                  # the apex is the closest point of every face
    f, _, n = push(p, t, [0, 1, 2], tuple((RS - DELTA) * e), RS)
    assert n == 1
    np.testing.assert_allclose(f, hertz(DELTA, RS) * e, rtol=1e-9, atol=1e-20)


def test_closest_point_on_a_triangle_matches_sampling():
    rng = np.random.default_rng(3)
    for _ in range(40):
        v = rng.normal(size=(3, 3))
        tri = km.pack_triangles(v, np.array([[0, 1, 2]]))
        p = rng.normal(size=3) * 1.5
        q = np.array(km.closest_on_triangle(*p, tri, 0))
        w = rng.dirichlet(np.ones(3), 20000)
        s = w @ v
        d_brute = np.linalg.norm(s - p, axis=1).min()
        d = np.linalg.norm(q - p)
        assert d <= d_brute + 1e-12
        assert d >= d_brute - 0.05 * np.linalg.norm(v[1] - v[0])


def _mesh_wall(points, triangles, comp):
    mesh = AugerMesh(points, triangles, np.asarray(comp), 0.0, 0.0, "test plate")
    return MeshAugerWall(AugerGeometry(), RestMotion(0.0), 0, mesh=mesh)


def test_dropped_sphere_follows_the_plane_wall():
    p, t, c = plate(-1e-3, 1e-3, -1e-3, 1e-3, H)
    x0 = [[0.013e-3, 0.021e-3, R + 0.02e-3]]
    v0 = [[0.05, -0.03, -0.2]]
    ref = make_sim(x0, v=v0, planes=[plane((0, 0, 0), (0, 0, 1))], gravity=(0, 0, -9.81),
                   dt=2e-7, mu=0.5)
    sim = make_sim(x0, v=v0, gravity=(0, 0, -9.81), dt=2e-7, mu=0.5, tool=_mesh_wall(p, t, c))
    z_low = np.inf
    for _ in range(200):
        ref.run(10)
        sim.run(10)
        z_low = min(z_low, ref.x[0, 2])
        np.testing.assert_allclose(sim.x, ref.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(sim.v, ref.v, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sim.w, ref.w, rtol=0, atol=1e-6)
    assert z_low < R                       # it did land


def test_sliding_across_many_triangles_decelerates_at_mu_g():
    # a history lost at every edge would cost (or, with the spring's damping, add) about
    # s_max / 2h of the friction, s_max = mu F_n / k_t the spring at the Coulomb cap: here
    # s_max ~ 0.2 um against triangles of h = 1 um (plane wall with its history zeroed at each
    # crossing, measured: 1.097 mu g), so the triangles are small and the load high
    g, mu, v0, h, dt = 1000.0, 0.5, 0.5, 1e-6, 5e-8
    p, t, c = plate(-5e-6, 0.14e-3, -10e-6, 15e-6, h)
    m = MAT.density * 4 / 3 * math.pi * R ** 3
    e_star = MAT.youngs_modulus / (2 * (1 - MAT.poisson_ratio ** 2))
    delta0 = (m * g / (4 / 3 * e_star * math.sqrt(R))) ** (2 / 3)      # rest overlap
    sim = make_sim([[0.0, 3.3e-6, R - delta0]], v=[[v0, 0, 0]], gravity=(0, 0, -g), dt=dt,
                   mu=mu, e=0.5, tool=_mesh_wall(p, t, c))
    t_slip = 2.0 / 7.0 * v0 / (mu * g)
    n1, n2 = int(0.1 * t_slip / dt), int(0.9 * t_slip / dt)
    sim.run(n1)
    va, ta, xa = sim.v[0, 0], sim.time, sim.x[0, 0]
    sim.run(n2 - n1)
    vb, tb = sim.v[0, 0], sim.time
    assert (sim.x[0, 0] - xa) / h > 80       # ~2 triangles per cell crossed
    np.testing.assert_allclose((va - vb) / (tb - ta), mu * g, rtol=1e-3)


@pytest.mark.parametrize("handedness", [1, -1])
def test_shaft_edge_contact_of_the_turning_tool_equals_the_analytic_wall(handedness):
    """On the radial line through a shaft vertex column the faceted shaft's closest point is
    that column's edge - the analytic shaft's point: the turned, shifted, spinning and moving
    tool gives the same force and torque (frames, normal, wall velocity) on both walls."""
    from chips.auger import pack_auger
    from chips.kernels import auger as KA
    from chips.kernels import auger_walls as kaw
    from chips.mesh_wall import peer_auger_mesh
    geom = AugerGeometry(handedness=handedness, z_bottom=0.4e-3)
    mesh = peer_auger_mesh(geom, 0.2e-3, 1e-3)
    p, tri_idx, comp = mesh.points, mesh.triangles, mesh.component
    shaft = np.unique(tri_idx[comp == 0])
    z_mid = geom.z_bottom + 0.5 * geom.flute_length
    k = shaft[np.argmin(np.abs(p[shaft, 2] - z_mid))]
    th = math.atan2(p[k, 1], p[k, 0])
    # between two turns of the flight at that angle, off the vertex row
    b = geom.lead_per_radian
    base = geom.z_bottom + b * (handedness * th % (2 * math.pi))
    z = base + 2 * geom.pitch + geom.flight_thickness + 0.5 * (geom.pitch - geom.flight_thickness)
    rs = geom.shaft_radius + RS - DELTA
    pt = (rs * math.cos(th), rs * math.sin(th), z)
    phi, ztool, omega, zdot = 0.7, 0.2e-3, -12.0, 0.05
    x = np.array([KA.tool_to_world(*pt, phi, ztool)])
    m = np.array([CHIP.density * 4 / 3 * math.pi * RS ** 3])
    args = (x, np.zeros((1, 3)), np.zeros((1, 3)), np.array([RS]), m, np.zeros(1, np.int32),
            np.zeros(1, np.int64), np.zeros((N_COMP, N_HIST)))
    fa, ta = np.zeros((1, 3)), np.zeros((1, 3))
    kaw.auger_forces(*args, np.zeros((1, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS)), new_skip(1),
                     pack_auger(geom), phi, ztool, omega, omega, zdot, 1, TAB, ROLLING_CODES["off"],
                     1e-7, fa, ta)
    args = args[:7] + (np.zeros((N_COMP, N_HIST)),)
    tri = km.pack_triangles(p, tri_idx)
    lo, inv_h, dims, cs, ct = km.bin_triangles(tri, RS, 0.5 * RS)
    fm, tm = np.zeros((1, 3)), np.zeros((1, 3))
    km.mesh_forces(*args, np.zeros((1, N_COMP, km.SCRATCH_COLS)), tri,
                   np.asarray(comp, np.int64), lo, inv_h, dims, cs, ct, phi, ztool, omega, omega,
                   zdot, 1, TAB, ROLLING_CODES["off"], 1e-7, -2.0, fm, tm)
    scale = hertz(DELTA, RS)
    # the one contact is the shaft's: its normal (radial, turned by phi) force is Hertz (the
    # wall moves tangentially there: v_n = 0, no normal damping)
    e_rho = np.array([math.cos(th + phi), math.sin(th + phi), 0.0])
    assert fa[0] @ e_rho == pytest.approx(scale, rel=1e-9)
    np.testing.assert_allclose(fm, fa, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(tm, ta, rtol=0, atol=1e-9 * scale * RS)
