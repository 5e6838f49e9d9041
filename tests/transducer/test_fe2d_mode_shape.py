"""fe2d working-mode profile on the axis (transducer.fe2d.axis_mode_profile) and its export.

Oracle: the first free-free longitudinal mode of a uniform slender bar, u(z) = cos(pi z / L)
(per unit tip displacement: -cos(pi z / L)), nodal plane at L / 2.

Tolerance of the profile: the P2 interpolation bound of a smooth function,
max |u - I_h u| <= h^3 max|u'''| / (9 sqrt 3) = (k h)^3 / (9 sqrt 3) (k = pi / L; the FE eigenvector
error is of the same order), plus - only when the tip is the face mean - the radial variation of
u_z over the section, of order (nu k a)^2 (Rayleigh-Love lateral motion u_r = -nu r du/dz).
"""
import dataclasses
import math

import numpy as np
import pytest

from transducer.fe_params import FEOptions
from transducer.fe2d import (axis_mode_profile, build_model, full_fields, node_vector,
                             scalar_basis_from_nodes, vtu_data, working_mode)
from transducer.geometry import Segment
from transducer.materials import get_material
from transducer.mesh import build_mesh

STEEL = get_material("steel")
L, A = 0.1, 0.0025
K = math.pi / L


def _bar_mode(h):
    segs = [Segment("metal", STEEL.name, 0.0, L, 0.0, A, A, poling=0)]
    mesh = build_mesh(segs, h, grading=1.0, min_layer_elements=1, electrodes=False)
    m = build_model(segs, {STEEL.name: STEEL}, FEOptions(mesh_size=h), mesh=mesh)
    wm = working_mode(m, math.sqrt(STEEL.E / STEEL.rho) / (2 * L), 4)
    u, _ = full_fields(m, np.append(wm.sc.vectors[:, wm.index], 0.0))
    return m, node_vector(m, u)[:, 1]


@pytest.mark.parametrize("h", [10e-3, 5e-3])
def test_bar_axis_profile_is_cosine(h):
    m, uz = _bar_mode(h)
    z, u, nodes = axis_mode_profile(m.basis_s, uz)
    assert z[0] == pytest.approx(0.0, abs=1e-9 * L) and z[-1] == pytest.approx(L, abs=1e-9 * L)
    interp = (K * h) ** 3 / (9 * math.sqrt(3))
    poisson = (STEEL.nu * K * A) ** 2
    # per unit (face-mean) tip displacement, like the tm1d profile
    assert np.max(np.abs(u - (-np.cos(K * z)))) < interp + poisson
    # shape alone (normalised by its own axis end value): mesh error only
    assert np.max(np.abs(u / u[-1] - (-np.cos(K * z)))) < interp
    # one nodal plane, within one element of L / 2
    assert nodes.size == 1 and abs(nodes[0] - L / 2) < h


def test_profile_from_vtu_nodes_equals_model_basis():
    """The export path rebuilds the basis from the VTU points/cells: same field, same profile."""
    m, uz = _bar_mode(10e-3)
    pts, cells, ctype = vtu_data(m)
    rng = np.random.default_rng(1)
    shuffle = rng.permutation(cells.shape[0])          # element order must not matter
    basis, perm = scalar_basis_from_nodes(pts, cells[shuffle], ctype)
    z0, u0, n0 = axis_mode_profile(m.basis_s, uz)
    z1, u1, n1 = axis_mode_profile(basis, uz[perm])
    assert np.allclose(z0, z1, rtol=0, atol=1e-15)
    assert np.allclose(u0, u1, rtol=0, atol=1e-12)
    assert np.allclose(n0, n1, rtol=0, atol=1e-12)


def test_bad_cell_type_refused():
    m, _ = _bar_mode(10e-3)
    pts, cells, _ = vtu_data(m)
    with pytest.raises(ValueError, match="fe_cell_type = 'quad'"):
        scalar_basis_from_nodes(pts, cells, "quad")


def test_stage_fe2d_exports_mode_shape(tmp_path):
    """transducer.solve (fe2d) -> Result.export writes transducer_mode_shape.png/.csv; with the
    extras (tm1d reference, sections) the figure carries the dashed tm1d curve."""
    import transducer
    from transducer.fe2d import mode_profile_extras
    from transducer.params import Params
    p = Params(fidelity="fe2d", fe=FEOptions(mesh_size=5e-3))
    res = transducer.solve(p, circuit_backend="analytic")
    files = {f.name for f in res.export(tmp_path / "a")}
    assert {"transducer_mode_shape.png", "transducer_mode_shape.csv"} <= files
    d = np.loadtxt(tmp_path / "a" / "transducer_mode_shape.csv", delimiter=",", skiprows=1)
    assert np.all(np.diff(d[:, 0]) > 0)
    assert np.allclose(d[:, 2], d[:, 1] * res.tip_amplitude_m, rtol=1e-12)
    # the axis value at the tip is the face mean up to the radial variation over the 10 mm tip
    assert d[-1, 1] == pytest.approx(1.0, abs=0.05)
    full = dataclasses.replace(res, **mode_profile_extras(p, res))
    assert full.mode_profile_ref_z_m.size and len(full.section_labels) >= 3
    # the axis node nearest the flange is the section-mean nodal plane within one element
    zn = full.nodal_planes_z_m
    assert np.min(np.abs(zn - res.nodal_plane_z_m)) < 5e-3
    fig = full.plot_mode_shape_fe2d()
    assert any(ln.get_linestyle() == "--" for ln in fig.axes[0].lines)
    files = {f.name for f in full.export(tmp_path / "b")}
    assert "transducer_mode_shape.png" in files
    back = type(full).from_npz(_roundtrip(full, tmp_path))
    assert np.array_equal(back.mode_profile_ref_u, full.mode_profile_ref_u)


def _roundtrip(res, tmp_path):
    p = tmp_path / "r.npz"
    res.to_npz(p)
    return p
