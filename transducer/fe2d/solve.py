"""The fe2d fidelity entry point: modal + harmonic analysis of a stack -> ``FE2DOutput``."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..fe_params import FE2DOutput
from ..geometry import expand_layers, figure_sections
from ..transfer_matrix import solve_tm1d
from .assembly import FEModel, build_model
from .blas import single_thread_blas
from .fields import full_fields, mode_axis_profile, node_vector, von_mises_peak, vtu_data
from .forms import TWO_PI, is_piezo
from .harmonic import capacitance, harmonic_direct, harmonic_modal
from .modal import nodal_planes, working_mode


def wavelength_warnings(model: FEModel, f_max: float, min_points: float) -> list[str]:
    """Warn when a segment has fewer than ``min_points`` nodes per bar wavelength at f_max."""
    out = []
    hz = model.mesh.element_size_z()
    for i, s in enumerate(model.mesh.segments):
        mat = model.materials[s.material]
        if is_piezo(mat):
            c = float(mat.vE) if hasattr(mat, "vE") else math.sqrt(mat.c_voigt_axisym()[2, 2] / mat.rho)
        else:
            c = math.sqrt(mat.E / mat.rho)
        lam = c / f_max
        h_r = min(model.mesh.h, max(s.r_outer0, s.r_outer1) - s.r_inner)
        ppw = model.order * lam / max(hz[i], h_r)
        if ppw < min_points:
            out.append(f"mesh too coarse: segment {i} ({s.material}, z {s.z0 * 1e3:.1f}-"
                       f"{s.z1 * 1e3:.1f} mm) has {ppw:.1f} nodes per wavelength at "
                       f"{f_max:.0f} Hz (< {min_points:g}); reduce fe.mesh_size or raise "
                       "fe.element_order")
    return out


def _pick_nodal_plane(planes: np.ndarray, segments) -> float:
    """The nodal plane nearest the centre of the ceramic stack (the flange position)."""
    if planes.size == 0:
        return float("nan")
    pz = [s for s in segments if s.kind == "piezo"]
    zc = 0.5 * (pz[0].z0 + pz[-1].z1)
    return float(planes[np.argmin(np.abs(planes - zc))])


def sweep_frequencies(f_r: float, f_a: float, half_width: float, points: int) -> np.ndarray:
    """The uniform sweep f_r (1 +- half_width) (``points``) plus the dense band around f_r .. f_a
    that tm1d also samples for the BVD fit (600 points over [f_r - df/2, f_a + df/2],
    241 over f_r (1 +- 0.6 %)), sorted and unique."""
    df = f_a - f_r if f_a > f_r else 0.05 * f_r
    f = np.concatenate([np.linspace(f_r * (1 - half_width), f_r * (1 + half_width), points),
                        np.linspace(f_r - 0.5 * df, f_a + 0.5 * df, 600),
                        f_r * (1 + np.linspace(-6, 6, 241) / 1000.0)])
    return np.unique(f)


def analyse(model: FEModel, *, target_hz: float, band=(0.5, 1.5), n_modes: int = 12,
            half_width: float = 0.08, points: int = 801, drive_hz: float | None = None,
            voltage: float = 1.0, method: str = "modal", min_points_per_wavelength=10.0,
            fields: bool = True, progress=None) -> FE2DOutput:
    """Modal + harmonic analysis of an assembled model -> :class:`FE2DOutput`."""
    say = progress or (lambda frac, msg: None)
    say(0.15, "fe2d: short- and open-circuit eigenproblems")
    wm = working_mode(model, target_hz, n_modes, band=band)
    f_r, f_a = wm.f_r_hz, wm.f_a_hz
    warns = wavelength_warnings(model, f_r * (1 + half_width), min_points_per_wavelength)
    if wm.mac < 0.9:
        warns.append(f"fe2d: open-circuit mode matched with MAC {wm.mac:.3f} < 0.9; f_a and "
                     "k_eff^2 are uncertain")
    say(0.3, f"fe2d: admittance sweep ({method}, {points} points)")
    freqs = sweep_frequencies(f_r, f_a, half_width, points)
    if method == "modal":
        Y, _, _ = harmonic_modal(model, freqs, wm.sc)
    elif method == "direct":
        Y, _, _ = harmonic_direct(model, freqs)
    else:
        raise ValueError(f"fe.harmonic_method = {method!r}: allowed: modal, direct")
    f_d = f_r if drive_hz is None else float(drive_hz)
    say(0.45, "fe2d: response at the drive frequency")
    Yd, td, rd, xs = harmonic_direct(model, [f_d], return_fields=True)
    x_d = xs[0]
    vec = wm.sc.vectors[:, wm.index]
    u_tip = float(model.tip[:vec.size] @ vec)
    m_eff = TWO_PI / u_tip ** 2          # mass-normalised per radian -> full revolution
    k_eff = (TWO_PI * f_r) ** 2 * m_eff
    planes = nodal_planes(model, vec)
    C = capacitance(model, f_r / 100.0, lossy=False)
    pts, cells, ctype = vtu_data(model)
    pdata = {}
    if fields:
        say(0.5, "fe2d: fields for VTU")
        xm = np.append(vec, 0.0)
        um, _ = full_fields(model, xm)
        shape = node_vector(model, um)[:, :2]
        pdata["mode_shape"] = shape / np.max(np.abs(shape))
        ud, phid = full_fields(model, x_d * voltage)
        pdata["displacement"] = node_vector(model, ud)[:, :2]
        pdata["potential"] = phid
        pdata["von_mises"] = von_mises_peak(model, x_d * voltage)
    sc = wm.sc
    return FE2DOutput(
        f_r_hz=f_r, f_a_hz=f_a, k_eff2=wm.k_eff2, drive_frequency_hz=f_d, freq_hz=freqs,
        admittance_s=Y, admittance_at_drive_s=complex(Yd[0]),
        tip_displacement_per_volt=complex(td[0]), rear_displacement_per_volt=complex(rd[0]),
        modal_mass_kg=float(m_eff), modal_stiffness_n_per_m=float(k_eff),
        nodal_plane_z_m=_pick_nodal_plane(planes, model.mesh.segments), capacitance_f=C,
        modes_hz=sc.freq_hz[sc.freq_hz > 1e-3 * f_r], mode_kinds=tuple(
            k for k, f in zip(sc.kinds, sc.freq_hz) if f > 1e-3 * f_r),
        mode_axial_share=sc.axial_share[sc.freq_hz > 1e-3 * f_r],
        fe_points=pts, fe_cells=cells, fe_cell_type=ctype, fe_point_data=pdata,
        warnings=tuple(warns))


def solve_fe2d(params, *, progress=None) -> FE2DOutput:
    """The ``fe2d`` fidelity of the transducer stage for a :class:`transducer.Params`."""
    say = progress or (lambda frac, msg: None)
    opt = params.fe
    segs = expand_layers(params)
    say(0.0, f"fe2d: mesh (h = {opt.mesh_size * 1e3:.2f} mm, P{opt.element_order})")
    with single_thread_blas():
        model = build_model(segs, {sg.material: params.material(sg.material) for sg in segs}, opt)
        sw = params.sweep
        return analyse(model, target_hz=params.target_frequency,
                       band=(sw.search_low, sw.search_high), n_modes=opt.n_modes,
                       half_width=sw.half_width, points=sw.points,
                       drive_hz=params.drive.frequency, voltage=params.drive.voltage_amplitude,
                       method=opt.harmonic_method,
                       min_points_per_wavelength=opt.min_points_per_wavelength, progress=say)


def mode_profile_extras(params, out: FE2DOutput) -> dict:
    """Result keyword arguments for the fe2d working-mode figure (``transducer.Result``):
    the FE axis profile (:func:`axis_mode_profile` of the SC working mode from the VTU
    ``mode_shape`` field), its nodal planes, the tm1d profile of the same design as reference
    (``mode_profile_ref_*``), the config sections and electrode faces for shading.

    ``transducer.solve`` merges this into the fe2d Result (``extra.update(...)``)."""
    d = {}
    if "mode_shape" in out.fe_point_data:
        z, u, nodes = mode_axis_profile(out.fe_points, out.fe_cells, out.fe_cell_type,
                                        out.fe_point_data["mode_shape"])
        d.update(mode_profile_z_m=z, mode_profile_u=u, nodal_planes_z_m=nodes)
    try:
        ref = solve_tm1d(dataclasses.replace(params, fidelity="tm1d")).profile
        d.update(mode_profile_ref_z_m=np.asarray(ref.z_m), mode_profile_ref_u=np.asarray(ref.u))
    except ValueError:
        pass  # tm1d finds no working mode for this design: no reference curve
    d.update(figure_sections(params))
    return d
