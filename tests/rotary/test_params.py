"""Bad input is refused with the key, the value and the allowed range."""
import pytest

import rotary


@pytest.mark.parametrize("build,key", [
    (lambda: rotary.FrictionDrive(mu=-0.1), "mu"),
    (lambda: rotary.FrictionDrive(spring_compression=0.0), "spring_compression"),
    (lambda: rotary.FrictionDrive(spring_stiffness=-1.0), "spring_stiffness"),
    (lambda: rotary.Oscillator(half_angle_deg=0.0), "half_angle_deg"),
    (lambda: rotary.Oscillator(half_angle_deg=90.0), "half_angle_deg"),
    (lambda: rotary.Oscillator(half_angle_deg=-10.0), "half_angle_deg"),
    (lambda: rotary.Params(method="rk4"), "method"),
    (lambda: rotary.Params(fidelity="fe2d"), "fidelity"),
    (lambda: rotary.BaseMotion(amplitude=float("nan")), "amplitude"),
    (lambda: rotary.Oscillator(leg_length=0.01, leg_length_delta=-0.02), "leg_length_delta"),
])
def test_bad_input_names_key(build, key):
    with pytest.raises(ValueError) as e:
        build()
    assert e.value.args[0].startswith(key + " = ")
    assert "allowed" in e.value.args[0]


def test_preload_from_spring():
    d = rotary.FrictionDrive()
    assert d.preload == pytest.approx(20.0)


def test_fields_carry_schema_metadata():
    from dataclasses import fields
    for cls in (rotary.Params, rotary.BaseMotion, rotary.Oscillator, rotary.TipEllipse,
                rotary.FrictionDrive, rotary.TimeOptions, rotary.FEOptions):
        for f in fields(cls):
            if f.type in ("float", "int", "str", "bool", "float | None"):
                assert "doc" in f.metadata, (cls.__name__, f.name)


def test_time_step_beyond_contact_limit_refused():
    p = rotary.Params(method="time", base=rotary.BaseMotion(source="prescribed"),
                      time=rotary.TimeOptions(steps_per_cycle=6))
    with pytest.raises(ValueError, match=r"time.steps_per_cycle = 6: .*allowed: >= \d+"):
        rotary.solve(p)
