"""fe3d: prismatic bar against beam theory, mesh convergence, mesh conformity, stage result
(VTU, npz round trip)."""
import dataclasses
import math

import numpy as np
import pytest

import rotary
from rotary.fe3d import bar_modes, v_block_mesh
from rotary.geometry import VGeometry

E, NU, RHO = 210e9, 0.29, 7850.0
L, H = 0.12, 6e-3


@pytest.fixture(scope="module")
def bar_runs():
    return {h: bar_modes(L, H, H, E, NU, RHO, h=h, n_modes=8) for h in (6e-3, 4e-3, 3e-3)}


def test_bar_first_bending_and_longitudinal_vs_beam_theory(bar_runs):
    f, share, _ = bar_runs[3e-3]
    fb = 1.875104 ** 2 / (2 * math.pi * L ** 2) * math.sqrt(E * H ** 2 / 12 / RHO)
    fl = math.sqrt(E / RHO) / (4 * L)
    assert f[0] == pytest.approx(fb, rel=0.01)
    assert f[1] == pytest.approx(fb, rel=0.01)           # square section: degenerate pair
    il = int(np.argmax(share))
    assert share[il] > 0.9
    assert f[il] == pytest.approx(fl, rel=0.01)


def test_bar_mesh_convergence(bar_runs):
    fs = [bar_runs[h][0] for h in (6e-3, 4e-3, 3e-3)]
    il = [int(np.argmax(bar_runs[h][1])) for h in (6e-3, 4e-3, 3e-3)]
    for k in (0, None):
        vals = [f[0] if k == 0 else f[i] for f, i in zip(fs, il)]
        d1, d2 = abs(vals[0] - vals[1]), abs(vals[1] - vals[2])
        assert vals[0] >= vals[1] >= vals[2]             # conforming FE: from above
        assert d2 < d1


def test_v_block_mesh_conforming_and_volume():
    g = VGeometry(0.028, 0.029, math.radians(30), 6e-3, 6e-3)
    pts, tets, tip = v_block_mesh(g, 2e-3)
    p = pts[tets]
    vol = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]),
                    p[:, 3] - p[:, 0]) / 6
    assert (vol > 0).all()
    # exact planar area: two leg trapezoids + the tip rhombus
    a, w = g.half_angle_rad, g.width
    rhombus = w * w / math.sin(2 * a)
    # each leg trapezoid (Q_i, root corners, P_c): outer edge from s = (w/2) tan a, inner edge
    # from s = w / (2 tan a) down to the root face at s = L (s along the leg from the joint)
    legs = sum(w * (Lk - w / 4 * (math.tan(a) + 1 / math.tan(a)))
               for Lk in (g.leg_length_1, g.leg_length_2))
    assert vol.sum() == pytest.approx((rhombus + legs) * g.thickness, rel=1e-9)
    # conforming: every triangular face is shared by at most 2 tets, interior faces by 2
    faces = np.sort(np.vstack([tets[:, [0, 1, 2]], tets[:, [0, 1, 3]], tets[:, [0, 2, 3]],
                               tets[:, [1, 2, 3]]]), axis=1)
    _, counts = np.unique(faces, axis=0, return_counts=True)
    assert counts.max() == 2
    assert tip[1] == pytest.approx(w / (2 * math.sin(a)))


def test_fe3d_stage_symmetric_v_and_vtu(tmp_path):
    osc = rotary.Oscillator(leg_length_delta=0.0, tune=False)
    p = rotary.Params(fidelity="fe3d", oscillator=osc, fe=rotary.FEOptions(mesh_size=3e-3),
                      base=rotary.BaseMotion(source="prescribed"))
    r = rotary.solve(p)
    assert r.tip_At_m < 1e-6 * r.tip_An_m
    # npz round trip (rpud.npz: fe_point_data as "fe_point_data/<key>"): every field equal
    r2 = rotary.Result.from_npz(r.to_npz(tmp_path / "rotary.npz"))
    assert r.fe_point_data and r2.fe_point_data.keys() == r.fe_point_data.keys()
    for f in dataclasses.fields(r):
        a, b = getattr(r, f.name), getattr(r2, f.name)
        assert type(a) is type(b), f.name
        for k in (a if isinstance(a, dict) else [None]):
            u, v = (a[k], b[k]) if k is not None else (a, b)
            assert np.asarray(u).dtype == np.asarray(v).dtype, f.name
            np.testing.assert_array_equal(u, v, err_msg=f"{f.name} {k}")
    files = r.export(tmp_path)
    vtu = [f for f in files if f.suffix == ".vtu"]
    assert vtu
    import meshio
    m = meshio.read(vtu[0])
    assert m.points.shape[0] == r.fe_points.shape[0]
    assert any(k.startswith("mode1_") for k in m.point_data)


def test_mode_acceleration_matches_direct_harmonic_solve():
    from rotary.fe3d import v_block_response
    g = VGeometry(0.0292, 0.0302, math.radians(30), 6e-3, 6e-3)
    a = v_block_response(g, E, NU, RHO, 20000.0, h=3e-3, n_modes=8)["tip_per_base"]
    b = v_block_response(g, E, NU, RHO, 20000.0, h=3e-3, direct=True)["tip_per_base"]
    assert abs(a[1] - b[1]) < 1e-3 * abs(b[1])
    assert abs(a[0] - b[0]) < 1e-2 * abs(b[0])
