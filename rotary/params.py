"""Parameters of the ``rotary`` stage - the ``[rotary]`` config section.

The dataclass fields are the config schema (docs/architecture.md): defaults, units, bounds and
docs are the field metadata. Defaults are the reference rotary unit of DESIGN.md s5; values the
design does not fix are marked ``source = "assumption"`` and explained in docs/rotary.md.

Cross-field checks live in ``__post_init__`` and raise ``ValueError`` naming the key relative
to the dataclass (``rpud.config`` prefixes the section path).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from rpud.fields import check

REFERENCE_LEG_LENGTH = 0.028114
"""Leg 1 length (m) that puts the first (tangential) V-frame mode at 20.0 kHz with the beam
(Timoshenko) fidelity, steel legs 6 x 6 mm, alpha 30 deg, leg 2 longer by 1 mm (``tune``)."""


@dataclass(frozen=True)
class BaseMotion:
    """Base excitation of the V-oscillator: the transducer's rear-face motion along its axis."""

    source: str = field(default="coupled", metadata={
        "choices": ("coupled", "prescribed"),
        "doc": "coupled: rear-face amplitude/phase from the transducer result; prescribed: the "
               "values below"})
    frequency: float = field(default=20000.0, metadata={
        "unit": "Hz", "gt": 0.0, "le": 1e6, "source": "DESIGN.md s1",
        "doc": "prescribed drive frequency"})
    amplitude: float = field(default=2.0e-6, metadata={
        "unit": "m", "gt": 0.0, "le": 1e-3, "source": "assumption",
        "doc": "prescribed rear-face displacement amplitude (peak)"})
    phase: float = field(default=0.0, metadata={
        "unit": "rad", "ge": -2 * math.pi, "le": 2 * math.pi,
        "doc": "prescribed rear-face displacement phase"})
    electrical_power: float | None = field(default=None, metadata={
        "unit": "W", "gt": 0.0, "doc": "prescribed electrical drive power for the efficiency "
                                       "(None: unknown, efficiency = nan)"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Oscillator:
    """V-coupled oscillator: two steel legs at +-alpha from the axis, joined at the drive tip."""

    material: str = field(default="steel", metadata={
        "doc": "leg material, a name of transducer.materials", "source": "DESIGN.md s5"})
    leg_width: float = field(default=6e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.1, "source": "DESIGN.md s5",
        "doc": "in-plane leg width (bending depth in the plane of the V)"})
    leg_thickness: float = field(default=6e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.1, "source": "DESIGN.md s5",
        "doc": "out-of-plane leg thickness"})
    leg_length: float = field(default=REFERENCE_LEG_LENGTH, metadata={
        "unit": "m", "gt": 0.0, "le": 0.5, "source": "assumption",
        "doc": "leg 1 centre-line length, root to tip; with tune = true the start of the tuning "
               "(28.1 mm puts the beam model's tangential mode at 20.0 kHz)"})
    leg_length_delta: float = field(default=1.0e-3, metadata={
        "unit": "m", "ge": -0.1, "le": 0.1, "source": "assumption",
        "doc": "leg 2 is longer than leg 1 by this; the asymmetry couples the axial base motion "
               "into the tangential mode (0: symmetric V, no tangential tip motion in beam/fe3d)"})
    half_angle_deg: float = field(default=30.0, metadata={
        "unit": "deg", "gt": 0.0, "lt": 90.0, "source": "DESIGN.md s5",
        "doc": "half-angle alpha of each leg from the transducer axis"})
    leg_phase_deg: float = field(default=90.0, metadata={
        "unit": "deg", "ge": -180.0, "le": 180.0, "source": "DESIGN.md s5",
        "doc": "kinematic: phase psi by which leg 1 extension lags leg 2"})
    leg_gain: float = field(default=1.0, metadata={
        "gt": 0.0, "le": 1e3, "source": "assumption",
        "doc": "kinematic: leg extension amplitude per unit base amplitude"})
    tip_mass: float = field(default=0.0, metadata={
        "unit": "kg", "ge": 0.0, "le": 1.0, "doc": "lumped mass at the drive tip (beam)"})
    loss_factor: float = field(default=5e-3, metadata={
        "ge": 0.0, "lt": 1.0, "source": "assumption",
        "doc": "structural loss factor of the V (joint and contact losses; Q = 200)"})
    beam_theory: str = field(default="timoshenko", metadata={
        "choices": ("timoshenko", "euler-bernoulli"), "doc": "beam fidelity: leg theory"})
    beam_elements: int = field(default=24, metadata={
        "ge": 1, "le": 2000, "doc": "beam fidelity: elements per leg"})
    tune: bool = field(default=True, metadata={
        "doc": "beam/fe3d: retune leg_length (delta kept) so the first mode sits at the drive "
               "frequency (the V must be resonant at the transducer's frequency)"})

    def __post_init__(self):
        check(self)
        if self.leg_length + self.leg_length_delta <= 0.0:
            raise ValueError(f"leg_length_delta = {self.leg_length_delta} m: leg 2 length "
                             f"{self.leg_length + self.leg_length_delta} m is not positive; "
                             f"allowed: > {-self.leg_length} m")


@dataclass(frozen=True)
class TipEllipse:
    """Prescribed tip ellipse (fidelity = "prescribed")."""

    normal_amplitude: float = field(default=2.0e-6, metadata={
        "unit": "m", "ge": 0.0, "le": 1e-3, "source": "assumption",
        "doc": "A_n, normal (axial) tip amplitude"})
    tangential_amplitude: float = field(default=3.0e-6, metadata={
        "unit": "m", "ge": 0.0, "le": 1e-3, "source": "assumption",
        "doc": "A_t, tangential tip amplitude"})
    phase_deg: float = field(default=-90.0, metadata={
        "unit": "deg", "ge": -360.0, "le": 360.0,
        "doc": "phase of the tangential motion minus that of the normal motion (-90: ideal "
               "forward drive)"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class FrictionDrive:
    """Rotor pressed on the tip by a preload spring; Coulomb friction in the friction layer."""

    spring_stiffness: float = field(default=2.0e4, metadata={
        "unit": "N/m", "gt": 0.0, "le": 1e9, "source": "assumption",
        "doc": "preload spring stiffness"})
    spring_compression: float = field(default=1.0e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.1, "source": "assumption",
        "doc": "preload spring compression (preload = stiffness * compression = 20 N)"})
    contact_stiffness: float = field(default=5e7, metadata={
        "unit": "N/m", "gt": 0.0, "le": 1e12, "source": "DESIGN.md s5",
        "doc": "normal stiffness k_c of the friction layer"})
    mu: float = field(default=0.3, metadata={
        "ge": 0.0, "le": 2.0, "source": "DESIGN.md s5", "doc": "Coulomb friction coefficient"})
    contact_radius: float = field(default=0.02, metadata={
        "unit": "m", "gt": 0.0, "le": 1.0, "source": "DESIGN.md s5",
        "doc": "rotor contact radius R"})
    inertia: float = field(default=2e-5, metadata={
        "unit": "kg m^2", "gt": 0.0, "le": 10.0, "source": "DESIGN.md s5",
        "doc": "rotor + tool inertia J about the axis"})
    bearing_damping: float = field(default=1e-6, metadata={
        "unit": "N m s", "ge": 0.0, "le": 10.0, "source": "assumption",
        "doc": "viscous bearing damping c_b (torque c_b Omega)"})
    load_torque: float = field(default=2e-3, metadata={
        "unit": "N m", "ge": 0.0, "le": 100.0, "source": "DESIGN.md s5",
        "doc": "passive load torque T_L (resists rotation; never drives the rotor backward)"})

    def __post_init__(self):
        check(self)

    @property
    def preload(self) -> float:
        """Spring preload N = k_s * compression (N)."""
        return self.spring_stiffness * self.spring_compression


@dataclass(frozen=True)
class TimeOptions:
    """Time-resolved stick-slip integration (method = "time")."""

    steps_per_cycle: int = field(default=400, metadata={
        "ge": 1, "le": 100000, "doc": "time steps per drive period (dt = 1 / (f n))"})
    t_end: float = field(default=0.05, metadata={
        "unit": "s", "gt": 0.0, "le": 100.0, "doc": "simulated time from rest"})
    average_cycles: int = field(default=100, metadata={
        "ge": 1, "le": 10**7, "doc": "steady speed = mean over the last this many cycles"})
    friction_update: str = field(default="implicit", metadata={
        "choices": ("implicit", "explicit"),
        "doc": "implicit: stick/slip decided per step (Moreau-type, no chattering); explicit: "
               "sign(v_rel) friction force (chatters where the rotor could stick)"})
    min_steps_per_contact: float = field(default=8.0, metadata={
        "gt": 0.0, "le": 1e4,
        "doc": "refuse a time step with fewer steps than this inside one contact period"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class FEOptions:
    """3D FE of the V-block (fidelity = "fe3d")."""

    mesh_size: float = field(default=1.5e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.05, "doc": "target element size"})
    element_order: int = field(default=2, metadata={
        "ge": 1, "le": 2, "doc": "tetrahedral Lagrange element order"})
    n_modes: int = field(default=8, metadata={
        "ge": 1, "le": 100, "doc": "eigenpairs computed (lowest first, roots clamped)"})
    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Params:
    """The ``[rotary]`` section: V-oscillator + friction drive + rotor."""

    fidelity: str = field(default="kinematic", metadata={
        "choices": ("kinematic", "beam", "fe3d", "prescribed"),
        "doc": "tip ellipse from rigid-link kinematics, a beam frame, 3D FE, or prescribed"})
    method: str = field(default="averaged", metadata={
        "choices": ("averaged", "time"),
        "doc": "friction drive: cycle-averaged closed form or time-resolved stick-slip"})
    base: BaseMotion = field(default_factory=BaseMotion)
    oscillator: Oscillator = field(default_factory=Oscillator)
    tip: TipEllipse = field(default_factory=TipEllipse)
    drive: FrictionDrive = field(default_factory=FrictionDrive)
    time: TimeOptions = field(default_factory=TimeOptions)
    fe: FEOptions = field(default_factory=FEOptions)
    curve_points: int = field(default=100, metadata={
        "ge": 2, "le": 100000, "doc": "points of the torque-speed curve"})

    def __post_init__(self):
        check(self)


PRESETS = {
    "fast": {"fe.mesh_size": 2.5e-3, "fe.n_modes": 4, "time.steps_per_cycle": 200,
             "time.t_end": 0.03, "curve_points": 50},
    "paper": {"fe.mesh_size": 1.0e-3, "fe.n_modes": 12, "time.steps_per_cycle": 1000,
              "time.t_end": 0.2, "curve_points": 200},
}
