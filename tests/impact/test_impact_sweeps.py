"""Report sweeps of the impact stage on tiny grids: shapes, wiring, files, physics limits."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from impact import sweeps
from impact.params import Drive, Params


@pytest.fixture(scope="module")
def base():
    return Params(drive=Drive(source="prescribed"), t_end=0.06, settle=0.03)


def test_preload_sweep_shape_and_files(base, tmp_path):
    seen = []
    sw = sweeps.preload_sweep([5.0, 20.0], base, progress=lambda f, m: seen.append(f))
    assert sw["values"].tolist() == [5.0, 20.0]
    for k in ("impact_rate_hz", "energy_per_hit_j", "horn_impact_rate_hz", "power_w", "wall_s"):
        assert sw[k].shape == (2,) and np.all(np.isfinite(sw[k]))
    assert np.all(sw["wall_s"] > 0) and seen[-1] == 1.0
    files = sweeps.save(sw, tmp_path)
    assert [f.name for f in files] == ["impact_sweep_preload.png", "impact_sweep_preload.csv"]
    rows = files[1].read_text().splitlines()
    assert rows[0].startswith("preload_N,") and len(rows) == 3
    assert files[0].stat().st_size > 5000


def test_voltage_sweep_linear_amplitude_and_zero_voltage_does_no_work(base):
    """U = U_ref V / V_ref reaches the solver; at V = 0 the horn does no work at all (the
    impacts that remain are the body/tool cluster hopping on the lightly damped rock after the
    preload landing - zeta = c_r / (2 sqrt(k_r (M_T + m_b))) = 0.006 - fed by the preload)."""
    sw = sweeps.voltage_sweep([0.0, 100.0, 200.0], base, v_ref=200.0)
    np.testing.assert_allclose(sw["drive_amplitude_m"],
                               base.drive.amplitude * np.array([0.0, 0.5, 1.0]), rtol=1e-15)
    assert sw["energy_drive_j"][0] == 0.0
    assert np.all(sw["energy_drive_j"][1:] > 0.0)


def test_voltage_sweep_from_a_transducer_result(base):
    tr = SimpleNamespace(tip_amplitude_m=4e-6, voltage_amplitude_v=100.0,
                         drive_frequency_hz=19500.0, tip_phase_rad=0.3)
    sw = sweeps.voltage_sweep([50.0, 150.0], base, transducer=tr)
    np.testing.assert_allclose(sw["drive_amplitude_m"], [2e-6, 6e-6], rtol=1e-15)
    np.testing.assert_allclose(sw["drive_frequency_hz"], 19500.0)
    assert sw["u_ref_source"] == "transducer result"


def test_free_mass_and_restitution_sweeps_run(base):
    a = sweeps.free_mass_sweep([0.002, 0.008], base)
    b = sweeps.restitution_sweep([0.4, 0.9], base, which="free_mass_tool")
    assert a["values"].size == 2 and b["values"].size == 2 and b["which"] == "free_mass_tool"
    assert np.all(np.isfinite(a["impact_rate_hz"])) and np.all(np.isfinite(b["impact_rate_hz"]))


def test_bad_sweep_input():
    with pytest.raises(ValueError, match="which = 'tool'"):
        sweeps.restitution_sweep([0.5], which="tool")
    with pytest.raises(ValueError, match="empty"):
        sweeps.preload_sweep([])
    with pytest.raises(ValueError, match="v_ref = 0"):
        sweeps.voltage_amplitude(1.0, 1e-6, 0.0)
    with pytest.raises(ValueError, match="restitution|free_mass_tool|le|allowed"):
        sweeps.restitution_sweep([1.5])
    assert math.isclose(sweeps.voltage_amplitude(300.0, 5e-6, 200.0), 7.5e-6)
