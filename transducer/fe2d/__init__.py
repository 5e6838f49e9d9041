"""Axisymmetric piezoelectric finite elements of the stack (``fe2d`` fidelity), scikit-fem.

Modules: ``forms`` (weak forms, constitutive matrices), ``assembly`` (mesh -> coupled
operators), ``modal`` (eigenmodes, working mode), ``harmonic`` (admittance sweeps),
``fields`` (full fields, stress, VTU arrays, axis probes), ``blas`` (BLAS thread control) and
``solve`` (the stage entry :func:`solve_fe2d`). The speed-vs-accuracy sweep is
``transducer.tradeoff``.

Model (DESIGN.md s3). Unknowns on the half-section (r, z): displacement u = (u_r, u_z) on the
whole stack (vector Lagrange P1/P2) and the electric potential phi on the ceramic rings only
(scalar Lagrange of the same order; its DOFs exist only in the piezo elements). Constitutive
law (IEEE Std 176-1987, e-form):

    T = c^E S - e^T E,   D = e S + eps^S E,   E = -grad phi,

with the axisymmetric strain S and the weak forms K_uu, M, K_up, K_pp of ``forms``; c^E, e,
eps^S are the axisymmetric parts of the 6 mm constants (``PiezoMaterial.c_voigt_axisym /
e_axisym / epsS_axisym``); a ring poled along -z has e -> -e; metals are isotropic (Lame).
The coupled system (nodal charges q, forces f)

    [ K_uu - w^2 M    K_up ] [u  ]   [ f ]
    [ K_up^T         -K_pp ] [phi] = [-q ]                (Allik & Hughes 1970, IJNME 2, 151)

Electrodes: all potential DOFs on one electrode face are one unknown; hot faces are tied
together (one unknown V), ground faces are eliminated (phi = 0); u_r = 0 on the axis.
The charge on the hot electrode is Q = -2 pi (row_V . x) (2 pi: full revolution), I = j w Q,
Y = I / V.

* modal (``modal``): short-circuit (V = 0) eigenmodes give f_r, open-circuit (Q = 0) ones
  f_a, k_eff^2 = (f_a^2 - f_r^2) / f_a^2 (IEEE 176 effective coupling); modes are classified
  radial / longitudinal / flexural by their kinetic-energy shares;
* losses: c^E (1 + j/Qm), eps^S (1 - j tan d), metal c (1 + j eta) (DESIGN.md s3);
* harmonic (``harmonic``): ``direct`` (one sparse LU per frequency) or ``modal`` (short-circuit
  modes plus residual vectors that make the expansion exact at the band edges - the
  mode-acceleration correction).
"""
from .assembly import FEModel, build_model, materials_of
from .blas import single_thread_blas
from .fields import (axis_mode_profile, full_fields, mode_axis_profile, node_vector,
                     scalar_basis_from_nodes, von_mises_peak, vtu_data)
from .harmonic import capacitance, clamped_capacitance, harmonic_direct, harmonic_modal
from .modal import Modes, WorkingMode, classify, eigenmodes, nodal_planes, section_mean_uz, working_mode
from .solve import analyse, mode_profile_extras, solve_fe2d, sweep_frequencies, wavelength_warnings

__all__ = ["FEModel", "build_model", "materials_of", "single_thread_blas", "axis_mode_profile",
           "full_fields", "mode_axis_profile", "node_vector", "scalar_basis_from_nodes", "von_mises_peak", "vtu_data",
           "capacitance", "clamped_capacitance", "harmonic_direct", "harmonic_modal", "Modes",
           "WorkingMode", "classify", "eigenmodes", "nodal_planes", "section_mean_uz", "working_mode",
           "analyse", "mode_profile_extras", "solve_fe2d", "sweep_frequencies", "wavelength_warnings"]
