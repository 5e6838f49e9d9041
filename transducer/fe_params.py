"""Options and raw output of the axisymmetric FE fidelity (``fe2d``).

Owned by the FE work (``transducer/fe2d/``); ``transducer/params.py`` embeds
:class:`FEOptions` in the stage parameters and ``transducer.solve`` turns an
:class:`FE2DOutput` into the stage ``Result`` (same BVD-fit code path as tm1d).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rpud.fields import check


@dataclass(frozen=True)
class FEOptions:
    """Mesh and solver knobs of ``fe2d`` (ignored by ``tm1d``)."""

    element_order: int = field(default=2, metadata={
        "ge": 1, "le": 2, "doc": "Lagrange element order (1 or 2)"})
    mesh_size: float = field(default=2.5e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.05, "doc": "target element size"})
    n_modes: int = field(default=12, metadata={
        "ge": 1, "le": 100, "doc": "eigenpairs computed around the target frequency"})
    grading: float = field(default=0.25, metadata={
        "gt": 0.0, "le": 1.0,
        "doc": "element size at material interfaces and radial breakpoints relative to "
               "mesh_size (geometric growth 1.5; 1 = uniform mesh)"})
    min_layer_elements: int = field(default=1, metadata={
        "ge": 1, "le": 100, "doc": "element rows per segment at least (thin layers)"})
    harmonic_method: str = field(default="modal", metadata={
        "choices": ("modal", "direct"),
        "doc": "Y(f) sweep: modal superposition + residual vectors, or one LU per frequency"})
    min_points_per_wavelength: float = field(default=10.0, metadata={
        "gt": 0.0, "le": 1000.0,
        "doc": "warn when a segment has fewer nodes per bar wavelength (order * lambda / h) "
               "at the top of the sweep"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class FE2DOutput:
    """What ``transducer.fe2d.solve_fe2d`` returns (SI units)."""

    f_r_hz: float
    f_a_hz: float
    k_eff2: float
    drive_frequency_hz: float
    freq_hz: np.ndarray                 # (n,) admittance sweep
    admittance_s: np.ndarray            # (n,) complex
    admittance_at_drive_s: complex
    tip_displacement_per_volt: complex  # m/V at the drive frequency (horn tip, +z toward rock)
    rear_displacement_per_volt: complex  # m/V at the drive frequency (rear face)
    modal_mass_kg: float                # one-mode oscillator seen at the horn tip
    modal_stiffness_n_per_m: float
    nodal_plane_z_m: float
    capacitance_f: float                # low-frequency (free) capacitance
    modes_hz: np.ndarray                # (m,) short-circuit eigenfrequencies
    mode_kinds: tuple[str, ...]         # "longitudinal" | "radial" | "flexural"
    mode_axial_share: np.ndarray        # (m,) axial share of kinetic energy
    fe_points: np.ndarray               # (N, 2) mesh points (r, z)
    fe_cells: np.ndarray                # (M, k) connectivity
    fe_cell_type: str                   # meshio cell type, e.g. "triangle6"
    fe_point_data: dict = field(default_factory=dict)  # name -> (N,) or (N, 3) arrays
    warnings: tuple[str, ...] = ()
