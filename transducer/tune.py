"""Design helper: tune one named length so that f_r hits a target.

``tune(params, key="horn.length", target_hz=20000.0)`` finds the value of the length ``key``
for which the tm1d short-circuit resonance of the working mode equals ``target_hz`` (brentq
on f_r(value) - target, bracketed by a geometric scan around the current value). Keys:

* ``horn.length`` - the total length of the (first) horn layer; its step position stays the
  same *fraction* of the length;
* ``layers[i].length`` (or any float field of a layer, e.g. ``layers[2].outer_diameter``).

The working mode is searched near ``target_hz`` (``params.target_frequency`` is set to it).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from .params import Params


@dataclass(frozen=True)
class TuneResult:
    value: float          # tuned value of the key (SI)
    params: Params        # params with the tuned value
    result: object        # transducer.Result of the tuned design
    key: str = ""
    f_r_hz: float = float("nan")


def _locate(params: Params, key: str) -> tuple[int, str]:
    if key == "horn.length":
        for i, lay in enumerate(params.layers):
            if lay.kind == "horn":
                return i, "length"
        raise ValueError("key = 'horn.length': the design has no horn layer; allowed: "
                         "layers[i].length")
    m = re.fullmatch(r"layers\[(\d+)\]\.(\w+)", key)
    if not m:
        raise ValueError(f"key = {key!r}: not a tunable length; allowed: horn.length, "
                         "layers[i].length (or another float field of layer i)")
    i, name = int(m.group(1)), m.group(2)
    if i >= len(params.layers):
        raise ValueError(f"key = {key!r}: layer index {i} out of range; allowed: 0..{len(params.layers) - 1}")
    if not isinstance(getattr(params.layers[i], name, None), float):
        raise ValueError(f"key = {key!r}: layer field {name!r} is not a float; allowed: length, "
                         "outer_diameter, inner_diameter, inlet_diameter, outlet_diameter")
    return i, name


def with_value(params: Params, key: str, value: float) -> Params:
    """``params`` with the length ``key`` set to ``value``."""
    i, name = _locate(params, key)
    layers = list(params.layers)
    layers[i] = replace(layers[i], **{name: float(value)})
    return replace(params, layers=tuple(layers))


def f_r_of(params: Params) -> float:
    from .transfer_matrix import build_stack, working_mode
    st = build_stack(params)
    s = params.sweep
    return working_mode(st, params.target_frequency, s.search_low, s.search_high)[0]


def tune(params: Params | None = None, key: str = "horn.length", target_hz: float = 20000.0,
         *, xtol: float = 1e-7, solve_result: bool = True) -> TuneResult:
    """Tune ``key`` so that the tm1d f_r equals ``target_hz`` (see module docstring)."""
    if not (np.isfinite(target_hz) and target_hz > 0):
        raise ValueError(f"target = {target_hz} Hz: allowed: > 0")
    params = Params() if params is None else params
    params = replace(params, target_frequency=float(target_hz))
    i, name = _locate(params, key)
    x0 = getattr(params.layers[i], name)
    tm = replace(params, fidelity="tm1d")

    def g(x):
        return f_r_of(with_value(tm, key, x)) - target_hz

    g0 = g(x0)
    if g0 == 0.0:
        a = b = x0
    else:
        # f_r falls as a length grows: step in the direction that moves f_r toward target
        step = 1.05 if g0 > 0 else 1 / 1.05
        a, ga = x0, g0
        for _ in range(60):
            b = a * step
            try:
                gb = g(b)
            except ValueError:
                break
            if np.sign(gb) != np.sign(ga):
                break
            a, ga = b, gb
        else:
            raise ValueError(f"{key}: no value between {x0:.6g} and {b:.6g} puts f_r at "
                             f"{target_hz} Hz")
        if np.sign(gb) == np.sign(ga):
            raise ValueError(f"{key}: f_r cannot reach {target_hz} Hz by changing it (stopped "
                             f"at {b:.6g} m)")
    x = x0 if a == b else brentq(g, min(a, b), max(a, b), xtol=xtol * x0, rtol=1e-12)
    if params.fidelity == "fe2d":
        x = _refine_fe2d(params, key, x, target_hz)
    p = with_value(params, key, x)
    res = None
    if solve_result:
        from .stage import solve
        res = solve(p)
    f_final = res.f_r_hz if res is not None else (
        _f_r_fe2d(p) if params.fidelity == "fe2d" else f_r_of(p))
    return TuneResult(value=float(x), params=p, result=res, key=key, f_r_hz=f_final)


def _f_r_fe2d(params: Params) -> float:
    from .fe2d import solve_fe2d
    return solve_fe2d(params).f_r_hz


def _refine_fe2d(params: Params, key: str, x_tm: float, target_hz: float,
                 rtol: float = 1e-5, max_iter: int = 10) -> float:
    """Secant iteration on the fe2d f_r, started from the tm1d-tuned value.

    The FE f_r of the reference lies ~3.5 % below tm1d (radial inertia, horn step, bore), so
    the tm1d value is a close first guess; f_r is smooth and monotone in a length, and the
    secant converges in 3-5 FE solves.
    """
    def g(x):
        return _f_r_fe2d(with_value(params, key, x)) - target_hz

    x1, g1 = x_tm, g(x_tm)
    x2 = x_tm * (1.0 + g1 / target_hz)          # f ~ 1/L: first step from the relative error
    for _ in range(max_iter):
        g2 = g(x2)
        if abs(g2) <= rtol * target_hz:
            return x2
        if g2 == g1:
            break
        x1, g1, x2 = x2, g2, x2 - g2 * (x2 - x1) / (g2 - g1)
    raise ValueError(f"{key}: fe2d tuning did not reach {target_hz} Hz within {max_iter} FE solves "
                     f"(last f_r error {g2:.3g} Hz at {x2:.6g} m)")
