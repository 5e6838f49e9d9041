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
