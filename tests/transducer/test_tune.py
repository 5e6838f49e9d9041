"""Design helper: tuning a named length."""
import pytest

import transducer as t
from transducer.tune import f_r_of, tune, with_value


def test_reference_design_is_on_20khz():
    assert f_r_of(t.Params()) == pytest.approx(20000.0, abs=100.0)


def test_tune_horn_length_hits_target_and_keeps_step_fraction():
    p = with_value(t.Params(), "horn.length", 0.14)
    r = tune(p, "horn.length", 20000.0, solve_result=False)
    assert r.f_r_hz == pytest.approx(20000.0, rel=1e-6)
    horn = [lay for lay in r.params.layers if lay.kind == "horn"][0]
    assert horn.length == pytest.approx(r.value)
    assert horn.step_position == 0.5
    # the tuned value is the documented default
    assert r.value == pytest.approx(t.TUNED_HORN_LENGTH, rel=2e-4)


def test_tune_other_layer_and_target():
    r = tune(t.Params(), "layers[0].length", 20500.0, solve_result=True)
    assert r.result.f_r_hz == pytest.approx(20500.0, rel=1e-6)
    assert r.params.layers[0].length < t.Params().layers[0].length


@pytest.mark.parametrize("key", ["horn.diameter", "layers[9].length", "drive.voltage"])
def test_bad_tune_key(key):
    with pytest.raises(ValueError, match="key"):
        tune(t.Params(), key, 20000.0, solve_result=False)
