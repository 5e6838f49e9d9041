"""Mesh of the half-section: conforming, exact volume, tags; Richardson helper; tradeoff."""
import math

import numpy as np
import pytest

from transducer.fe_params import FEOptions
from transducer.tradeoff import richardson, tradeoff
from transducer.geometry import expand_layers
from transducer.mesh import build_mesh
from transducer.params import Layer, Params, reference_layers


def _volume(mesh):
    p, t = mesh.p, mesh.t
    a = p[:, t[1]] - p[:, t[0]]
    b = p[:, t[2]] - p[:, t[0]]
    area = 0.5 * (a[0] * b[1] - a[1] * b[0])
    rc = p[0, t].mean(axis=0)
    return area, float(np.sum(2 * math.pi * rc * area))     # Pappus: exact for triangles


def _edges(mesh):
    t = mesh.t
    e = np.sort(np.hstack([t[[0, 1]], t[[1, 2]], t[[0, 2]]]), axis=0)
    _, counts = np.unique(e, axis=1, return_counts=True)
    return counts


@pytest.mark.parametrize("profile", ["step", "cone"])
@pytest.mark.parametrize("grading", [1.0, 0.25])
def test_mesh_conforming_and_volume(profile, grading):
    lay = list(reference_layers())
    lay[3] = Layer(kind="horn", material="Ti-6Al-4V", length=0.1268, outer_diameter=0.025,
                   profile=profile, inlet_diameter=0.025, outlet_diameter=0.010)
    segs = expand_layers(Params(layers=tuple(lay)))
    m = build_mesh(segs, 5e-3, grading=grading)
    area, vol = _volume(m)
    assert np.all(area > 0)                                  # counter-clockwise, no slivers
    exact = 0.0
    for s in segs:
        if s.profile == "cone":   # frustum minus bore
            exact += math.pi * s.length / 3 * (s.r_outer0 ** 2 + s.r_outer0 * s.r_outer1
                                               + s.r_outer1 ** 2) - math.pi * s.r_inner ** 2 * s.length
        else:
            exact += math.pi * (s.r_outer0 ** 2 - s.r_inner ** 2) * s.length
    assert abs(vol / exact - 1) < 1e-12
    assert np.all(_edges(m) <= 2)                            # no overlapping triangles
    pts = np.round(m.p.T, 10)
    assert np.unique(pts, axis=0).shape[0] == pts.shape[0]  # nodes shared, not duplicated
    # piezo elements exactly fill the rings
    pe = m.piezo_elements
    assert abs(area[pe].sum() - 4 * 0.005 * 0.0075) < 1e-12
    assert [f.role for f in m.electrodes] == ["ground", "hot", "ground", "hot", "ground"]


def test_grading_refines_interfaces():
    segs = expand_layers(Params())
    m = build_mesh(segs, 5e-3, grading=0.2)
    dz = np.diff(m.z_levels)
    i = np.searchsorted(m.z_levels, 0.03)                   # rear cover / first ring
    assert dz[i - 1] < 0.25 * 5e-3 * 1.01 and dz.max() <= 5e-3 * 1.001


def test_richardson_closed_form():
    h = np.array([0.4, 0.2, 0.1])
    f_star, p = richardson(h, 3.0 + 0.7 * h ** 2.5)
    assert abs(f_star - 3.0) < 1e-10 and abs(p - 2.5) < 1e-8
    with pytest.raises(ValueError, match="asymptotic"):
        richardson(h, np.array([1.0, 2.0, 1.5]))


def test_tradeoff_rows():
    D = 0.004
    lay = (Layer(kind="metal", material="steel", length=0.03, outer_diameter=D),
           Layer(kind="piezo", material="PZT-8", length=0.005, outer_diameter=D, rings=4,
                 poling=1),
           Layer(kind="metal", material="Ti-6Al-4V", length=0.05, outer_diameter=D))
    p = Params(layers=lay, fe=FEOptions(grading=1.0))
    rows, ref = tradeoff(p, sizes=(8e-3, 4e-3), orders=(1, 2),
                         reference_sizes=(2e-3, 1e-3, 0.5e-3))
    labels = [r["label"] for r in rows]
    assert labels[-1] == "tm1d" and len(rows) == 5
    fe = {(r["order"], r["mesh_size_m"]): r for r in rows if r["fidelity"] == "fe2d"}
    for o in (1, 2):
        assert fe[(o, 4e-3)]["f_r_err"] < fe[(o, 8e-3)]["f_r_err"]
    assert fe[(2, 4e-3)]["f_r_err"] < fe[(1, 4e-3)]["f_r_err"]
    assert ref["rate"] > 1.0
    assert all(r["wall_s"] > 0 for r in rows)


def test_tradeoff_sweep_and_stability_rows(monkeypatch):
    """``rpud tradeoff transducer`` rows from the tradeoff rows (its FE runs faked here; the
    real runs are ``test_tradeoff_rows``): an f_r and a tip row per run, only the default
    fidelity's f_r row marked default, stability names the meshes on each side of 0.1 %."""
    import transducer.tradeoff as tt
    fake = [dict(label="fe2d P2 h=5 mm", fidelity="fe2d", wall_s=0.5, f_r_err=2e-3, tip_err=1e-3),
            dict(label="fe2d P2 h=2.5 mm", fidelity="fe2d", wall_s=1.0, f_r_err=6e-4, tip_err=7e-4),
            dict(label="tm1d", fidelity="tm1d", wall_s=0.01, f_r_err=3.7e-2, tip_err=2e-2)]
    calls = []
    monkeypatch.setattr(tt, "tradeoff", lambda p, sizes, orders: (calls.append(sizes), (fake, {}))[1])
    rows = tt.sweep(quick=True)
    assert calls == [(10e-3, 5e-3, 2.5e-3)]
    assert [(r["label"], r["metric"], r["error"]) for r in rows[:2]] == [
        ("fe2d P2 h=5 mm", "f_r", 2e-3), ("fe2d P2 h=5 mm", "tip amplitude", 1e-3)]
    assert [r["label"] for r in rows if r["default"]] == ["tm1d"]    # Params().fidelity
    assert all(r["metric"] == "f_r" for r in rows if r["default"])
    st = tt.stability(quick=True)[0]
    assert st["limit"] == "f_r error <= 0.1 % needs fe2d P2 h=2.5 mm"
    assert st["behaviour"].startswith("coarser: fe2d P2 h=5 mm 0.20%")


def test_single_thread_blas_restores():
    from threadpoolctl import threadpool_info

    from transducer.fe2d import single_thread_blas

    def blas_threads():
        return [d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas"]
    before = blas_threads()
    with single_thread_blas():
        inside = blas_threads()
    assert blas_threads() == before
    assert inside and all(n == 1 for n in inside)
