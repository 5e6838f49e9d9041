"""``impact.solve``: build the model from Params (+ coupled drive) and dispatch to the method
(``impact.event``, ``impact.penalty``, ``impact.ivp``); ``impact.post`` turns its Raw into the
Result."""
from __future__ import annotations

import math

from .event import run_event
from .model import Model
from .params import Params
from .post import finish
from .result import HornDrive, Result


def _check_drive(drive: HornDrive) -> None:
    for name in ("frequency_hz", "amplitude_m", "phase_rad"):
        v = getattr(drive, name)
        if not math.isfinite(v):
            raise ValueError(f"drive.{name} = {v}: not a finite number; allowed: finite")
    if drive.frequency_hz < 0:
        raise ValueError(f"drive.frequency_hz = {drive.frequency_hz} Hz: out of range; "
                         "allowed: >= 0 Hz")
    if drive.amplitude_m < 0:
        raise ValueError(f"drive.amplitude_m = {drive.amplitude_m} m: out of range; "
                         "allowed: >= 0 m")
    if drive.frequency_hz == 0 and drive.amplitude_m != 0:
        raise ValueError(f"drive.frequency_hz = 0 Hz with amplitude {drive.amplitude_m} m: a "
                         "vibrating horn needs a frequency; allowed: frequency > 0 Hz, or "
                         "amplitude = 0 m")


def resolve_drive(params: Params, drive: HornDrive | None) -> HornDrive:
    if drive is None or params.drive.source == "prescribed":
        d = params.drive
        return HornDrive(d.frequency, d.amplitude, d.phase)
    _check_drive(drive)
    return drive


def build_model(params: Params, drive: HornDrive | None = None) -> Model:
    """Plain-number model of the impact unit (initial geometry: see docs/impact.md)."""
    dr = resolve_drive(params, drive)
    _check_drive(dr)
    h = params.horn
    m_h, k_h = h.modal_mass, h.modal_stiffness
    if math.isfinite(dr.modal_mass_kg) and dr.modal_mass_kg > 0:
        m_h = dr.modal_mass_kg
    if math.isfinite(dr.modal_stiffness_n_per_m) and dr.modal_stiffness_n_per_m > 0:
        k_h = dr.modal_stiffness_n_per_m
    d = params.free_mass.free_travel
    tl = params.tool
    b = params.body
    return Model(
        M_T=b.mass, m_f=params.free_mass.mass, m_b=tl.mass, m_h=m_h, k_h=k_h,
        c_h=2.0 * h.damping_ratio * math.sqrt(m_h * k_h), compliant=h.model == "compliant",
        U=dr.amplitude_m, omega=2 * math.pi * dr.frequency_hz, phase=dr.phase_rad,
        F_p=b.preload, k_p=b.preload_spring if b.preload_model == "spring" else 0.0,
        g=params.gravity, k_s=tl.spring, r0=d, r_min=d - tl.stroke_rear,
        r_max=d + tl.stroke_front, z_R=d, k_r=params.rock.stiffness, c_r=params.rock.damping,
        e_h=params.restitution.horn_free_mass, e_t=params.restitution.free_mass_tool,
        e_s=tl.stop_restitution, d=d)


def solve(params: Params, *, progress=None, drive: HornDrive | None = None) -> Result:
    """Run the impact stage with ``params.method`` (``event`` | ``penalty`` | ``ivp``)."""
    mdl = build_model(params, drive)
    if params.method == "event":
        raw = run_event(params, mdl, progress)
    elif params.method == "penalty":
        from .penalty import run_penalty   # scipy (contact-law fit) loads only when needed
        raw = run_penalty(params, mdl, progress)
    else:
        from .ivp import run_ivp
        raw = run_ivp(params, mdl, progress)
    return finish(params, mdl, raw, params.method)
