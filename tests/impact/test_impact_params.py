"""Bad input -> ValueError naming the key, the value and the allowed range."""
import math

import pytest

import impact
from impact.params import Body, Drive, FreeMass, Params, Restitution, Rock, Tool


@pytest.mark.parametrize("make, words", [
    (lambda: FreeMass(mass=-0.004), ["mass", "-0.004", "> 0"]),
    (lambda: Tool(mass=0.0), ["mass", "0.0", "> 0"]),
    (lambda: Restitution(horn_free_mass=1.2), ["horn_free_mass", "1.2", "<= 1"]),
    (lambda: Restitution(free_mass_tool=-0.1), ["free_mass_tool", "-0.1", ">= 0"]),
    (lambda: Drive(frequency=0.0, amplitude=2e-6), ["frequency", "amplitude", "frequency > 0"]),
    (lambda: Params(body=Body(preload=1000.0), rock=Rock(stiffness=1e6)),
     ["preload", "1000.0", "max_penetration", "allowed: body.preload <="]),
    (lambda: Params(tool=Tool(stroke_rear=2e-3)), ["stroke_rear", "free_travel"]),
    (lambda: Params(method="rk4"), ["method", "'rk4'", "event"]),
    (lambda: Params(t_end=1.0, settle=1.0), ["settle", "t_end"]),
    (lambda: Body(mass=math.nan), ["mass", "finite"]),
])
def test_bad_input_names_key_value_range(make, words):
    with pytest.raises(ValueError) as ei:
        make()
    msg = str(ei.value)
    for w in words:
        assert w in msg, (w, msg)


def test_coupled_drive_zero_frequency_with_amplitude_refused():
    p = Params()          # source = coupled
    with pytest.raises(ValueError, match=r"drive.frequency_hz = 0 Hz with amplitude"):
        impact.solve(p, drive=impact.HornDrive(0.0, 3e-6, 0.0))
    with pytest.raises(ValueError, match=r"drive.amplitude_m = -1e-06 m: out of range"):
        impact.solve(p, drive=impact.HornDrive(2e4, -1e-6, 0.0))


def test_defaults_are_reference_unit():
    p = Params()
    assert (p.body.mass, p.body.preload, p.free_mass.mass, p.free_mass.free_travel) == \
        (0.6, 10.0, 0.004, 1e-3)
    assert (p.tool.mass, p.tool.spring, p.rock.stiffness, p.rock.damping) == \
        (0.015, 200.0, 5e6, 20.0)
    assert (p.restitution.horn_free_mass, p.restitution.free_mass_tool, p.gravity) == \
        (0.8, 0.7, 1.63)
    assert Params.__dataclass_fields__["gravity"].metadata["unit"] == "m/s^2"
