"""Tip ellipse of the V-oscillator for each fidelity (kinematic | beam | fe3d | prescribed).

All fidelities return complex tip amplitudes (d_t, d_n) of the contact point for the base motion
U_b e^{j phi_b}; the ellipse is A_t = |d_t|, A_n = |d_n|, phase = arg d_t - arg d_n.

``tune`` (beam, fe3d): the leg lengths are scaled together (the difference leg_length_delta is
kept) until the V's drive mode - the lowest mode whose contact-point motion is mainly tangential
- sits at the drive frequency. Log-log secant iteration on f(L) (f ~ L^-p).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import VGeometry
from .kinematic_v import kinematic_tip


@dataclass(frozen=True)
class TipMotion:
    d_t: complex
    d_n: complex
    modes_hz: np.ndarray
    drive_mode_hz: float
    leg_length: float
    fe: dict | None = None
    warnings: tuple = ()

    @property
    def A_t(self):
        return abs(self.d_t)

    @property
    def A_n(self):
        return abs(self.d_n)

    @property
    def phase(self):
        p = math.atan2(self.d_t.imag, self.d_t.real) - math.atan2(self.d_n.imag, self.d_n.real)
        return (p + math.pi) % (2 * math.pi) - math.pi


def _material(name):
    from transducer.materials import get_material
    m = get_material(name)
    if not hasattr(m, "E"):
        raise ValueError(f"oscillator.material = {name!r}: not an isotropic elastic solid; "
                         "allowed: an isotropic material of transducer.materials (e.g. steel)")
    return m


def drive_mode_index(mode_tips):
    """Index of the lowest mode whose contact-point motion is mainly tangential (|u_t| > 0.7|u|)."""
    mt = np.abs(np.asarray(mode_tips))
    ratio = mt[:, 0] / np.maximum(np.linalg.norm(mt, axis=1), 1e-300)
    idx = np.nonzero(ratio > 0.7)[0]
    return int(idx[0]) if idx.size else int(np.argmax(ratio))


def _geometry(osc, L1):
    return VGeometry(L1, L1 + osc.leg_length_delta, math.radians(osc.half_angle_deg),
                     osc.leg_width, osc.leg_thickness)


def tune_length(f_of_L, target, L0, *, rtol=1e-5, max_iter=8):
    """Leg length L with f_of_L(L) = target by a secant iteration in (log L, log f)."""
    La, fa = L0, f_of_L(L0)
    Lb = L0 * (fa / target) ** (1 / 1.6)
    fb = f_of_L(Lb)
    for _ in range(max_iter):
        if abs(fb / target - 1.0) < rtol:
            break
        p = (math.log(fb) - math.log(fa)) / (math.log(Lb) - math.log(La)) if Lb != La else -1.6
        if not (p < -0.1):
            p = -1.6
        La, fa = Lb, fb
        Lb = Lb * (target / fb) ** (1.0 / p)
        fb = f_of_L(Lb)
    return Lb, fb


def tip_motion(params, frequency_hz, base_amplitude, base_phase, progress=None) -> TipMotion:
    """Tip ellipse of ``params.fidelity`` (see the module docstring)."""
    osc = params.oscillator
    fid = params.fidelity
    base = base_amplitude * complex(math.cos(base_phase), math.sin(base_phase))
    if fid == "prescribed":
        tp = params.tip
        ph = math.radians(tp.phase_deg)
        return TipMotion(tp.tangential_amplitude * complex(math.cos(ph), math.sin(ph)),
                         complex(tp.normal_amplitude, 0.0), np.zeros(0), math.nan, math.nan)
    if fid == "kinematic":
        d_t, d_n = kinematic_tip(osc.leg_gain * base_amplitude, math.radians(osc.half_angle_deg),
                                 math.radians(osc.leg_phase_deg), base_phase)
        return TipMotion(d_t, d_n, np.zeros(0), math.nan, math.nan)
    mat = _material(osc.material)
    warn = []
    if fid == "beam":
        from .beam_frame import frame_response

        def run(L1):
            return frame_response(_geometry(osc, L1), mat.E, mat.nu, mat.rho, frequency_hz,
                                  loss_factor=osc.loss_factor, n_el=osc.beam_elements,
                                  theory=osc.beam_theory, tip_mass=osc.tip_mass)
    else:
        from .fe3d import v_block_response
        fe = params.fe

        def run(L1):
            return v_block_response(_geometry(osc, L1), mat.E, mat.nu, mat.rho, frequency_hz,
                                    h=fe.mesh_size, order=fe.element_order,
                                    n_modes=fe.n_modes, loss_factor=osc.loss_factor)
    L1 = osc.leg_length
    cache = {}

    def f_drive(L):
        r = run(L)
        cache[L] = r
        if progress is not None:
            progress(0.1, f"rotary {fid}: leg length {L * 1e3:.3f} mm")
        return float(r["modes_hz"][drive_mode_index(r["mode_tip"])])

    if osc.tune:
        L1, _ = tune_length(f_drive, frequency_hz, L1, rtol=1e-6 if fid == "beam" else 1e-4)
    r = cache.get(L1) or run(L1)
    i = drive_mode_index(r["mode_tip"])
    fm = float(r["modes_hz"][i])
    if abs(fm / frequency_hz - 1.0) > 2.0 * max(osc.loss_factor, 1e-4):
        warn.append(f"V drive mode at {fm:.0f} Hz is off the drive frequency {frequency_hz:.0f} Hz "
                    f"by more than two half-power bandwidths: weak tangential tip motion "
                    f"(set oscillator.tune = true)")
    d_t, d_n = (complex(x) * base for x in r["tip_per_base"])
    fe_out = None
    if fid == "fe3d":
        fe_out = {"points": r["points"], "tets": r["tets"], "point_data": r["point_data"]}
    return TipMotion(d_t, d_n, np.asarray(r["modes_hz"]), fm, L1, fe_out, tuple(warn))
