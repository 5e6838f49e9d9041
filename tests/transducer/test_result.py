"""Stage result: summary keys, npz round trip, export."""
import json

import numpy as np
import pytest

import transducer as t

KEYS = {"f_r_hz", "f_a_hz", "k_eff2", "tip_amplitude_m", "rear_amplitude_m", "tip_phase_rad",
        "current_a", "power_w", "bvd", "fidelity", "circuit_backend", "warnings"}


@pytest.fixture(scope="module")
def res():
    return t.solve(t.Params())


def test_summary_keys_and_json(res):
    s = res.summary()
    assert KEYS <= set(s)
    assert set(s["bvd"]) >= {"C0_f", "R1_ohm", "L1_h", "C1_f"}
    json.dumps(s)


def test_npz_round_trip(res, tmp_path):
    p = tmp_path / "transducer.npz"
    res.to_npz(p)
    back = t.Result.from_npz(p)
    assert back.summary() == res.summary()
    assert np.array_equal(back.admittance_s, res.admittance_s)
    assert back.mode_kinds == res.mode_kinds
    assert list(tmp_path.iterdir()) == [p]   # no temp files left


def _assert_same_result(back, res):
    """Every field equal (arrays: dtype, shape, NaN-aware values; str and tuples: also type)."""
    from dataclasses import fields
    for f in fields(res):
        a, b = getattr(res, f.name), getattr(back, f.name)
        if isinstance(a, dict):
            assert set(b) == set(a), f.name
            for k in a:
                assert np.array_equal(np.asarray(b[k]), np.asarray(a[k])), f"{f.name}/{k}"
        elif isinstance(a, np.ndarray):
            assert isinstance(b, np.ndarray) and b.dtype == a.dtype and b.shape == a.shape, f.name
            assert np.array_equal(b, a, equal_nan=a.dtype.kind in "fc"), f.name
        elif isinstance(a, (str, tuple)):
            assert type(b) is type(a) and b == a, f.name
        else:                       # float/complex (Python or numpy scalars): bit for bit
            assert np.array_equal(b, a, equal_nan=True) and np.ndim(b) == 0, f.name


def test_npz_round_trip_equals_the_original(res, tmp_path):
    p = tmp_path / "sub" / "transducer.npz"
    res.to_npz(p)
    _assert_same_result(t.Result.from_npz(p), res)


def test_npz_round_trip_fe2d_fields(tmp_path):
    """fe2d: the VTU point data (a dict field) comes back as "fe_point_data/<name>" entries."""
    from dataclasses import replace
    p = t.Params()
    res = t.solve(replace(p, fidelity="fe2d", fe=replace(p.fe, mesh_size=5e-3),
                          sweep=replace(p.sweep, points=51)), circuit_backend="analytic")
    assert {"mode_shape", "displacement", "potential", "von_mises"} <= set(res.fe_point_data)
    res.to_npz(tmp_path / "fe.npz")
    with np.load(tmp_path / "fe.npz") as z:
        assert "fe_point_data/mode_shape" in z.files
    _assert_same_result(t.Result.from_npz(tmp_path / "fe.npz"), res)


def test_export_files(res, tmp_path):
    files = res.export(tmp_path)
    names = {f.name for f in files}
    assert {"transducer_admittance.csv", "transducer_admittance.png"} <= names
    data = np.loadtxt(tmp_path / "transducer_admittance.csv", delimiter=",", skiprows=1)
    assert data.shape == (res.freq_hz.size, 5)


def test_amplitudes_scale_with_voltage():
    from dataclasses import replace
    p = t.Params()
    a = t.solve(p, circuit_backend="analytic")
    b = t.solve(replace(p, drive=replace(p.drive, voltage_amplitude=100.0)),
                circuit_backend="analytic")
    assert b.tip_amplitude_m == pytest.approx(0.5 * a.tip_amplitude_m, rel=1e-12)
    assert b.power_w == pytest.approx(0.25 * a.power_w, rel=1e-12)
