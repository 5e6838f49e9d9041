"""The tuner honours the fidelity: with fe2d it tunes the FE's own f_r (not the tm1d one)."""
import dataclasses

import transducer


def test_fe2d_tuning_hits_the_target_on_the_fe_model():
    p = dataclasses.replace(transducer.Params(), fidelity="fe2d")
    t = transducer.tune(p, "horn.length", 20000.0)
    assert abs(t.result.f_r_hz - 20000.0) <= 0.2 and t.result.fidelity == "fe2d"
    tm = transducer.tune(transducer.Params(), "horn.length", 20000.0, solve_result=False)
    assert t.value < tm.value          # the FE stack is softer (radial inertia): a shorter horn
