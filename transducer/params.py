"""Parameters of the ``transducer`` stage - the ``[transducer]`` config section.

The dataclass fields are the config schema (docs/architecture.md): defaults, units, bounds and
docs live in the field metadata. The defaults are the reference design of DESIGN.md s3:

rear cover steel D25 x 30 mm | 4 x PZT-8 ring OD25/ID10 x 5 mm, alternately poled |
front cover Ti-6Al-4V D25 x 50 mm | stepped Ti-6Al-4V horn 25 -> 10 mm, two equal sections,
total length :data:`TUNED_HORN_LENGTH` (tuned with tm1d so that f_r = 20.0 kHz; DESIGN.md
quotes 63.4 + 63.4 mm; tm1d gives 2 x 63.38 mm, f_r = 20000.0 Hz).

Cross-field checks are in ``__post_init__`` and raise ``ValueError`` naming the key relative
to the dataclass (``layers[3].outlet_diameter = ...``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from rpud.fields import check

from .fe_params import FEOptions
from .materials import BUILTIN_NAMES, InlineMaterial

TUNED_HORN_LENGTH = 0.126755
"""Total stepped-horn length (m) that puts the tm1d f_r of the reference design at 20.0 kHz
(``transducer.tune(Params(), "horn.length", 20000.0)`` gives 0.1267547 m; DESIGN.md s3:
63.4 + 63.4 mm)."""


@dataclass(frozen=True)
class Layer:
    """One layer of the stack, rear (z = 0) to front. SI units (m)."""

    kind: str = field(default="metal", metadata={
        "choices": ("metal", "piezo", "horn"), "doc": "layer kind"})
    material: str = field(default="steel", metadata={
        "doc": "material name: built-in (" + ", ".join(BUILTIN_NAMES) + ") or a key of "
               "transducer.materials"})
    length: float = field(default=0.03, metadata={
        "unit": "m", "gt": 0.0, "le": 2.0,
        "doc": "axial length; for a piezo layer the thickness of ONE ring (the layer spans "
               "rings * length)"})
    outer_diameter: float = field(default=0.025, metadata={
        "unit": "m", "gt": 0.0, "le": 0.5,
        "doc": "outer diameter (for a horn: its inlet diameter unless inlet_diameter is set)"})
    inner_diameter: float = field(default=0.0, metadata={
        "unit": "m", "ge": 0.0, "le": 0.5, "doc": "bore diameter (0 = solid)"})
    rings: int = field(default=1, metadata={
        "ge": 1, "le": 64, "doc": "piezo: number of rings, alternately poled starting with `poling`"})
    poling: int = field(default=1, metadata={
        "ge": -1, "le": 1,
        "doc": "piezo: poling sign of the first ring (+1 = +z, toward the front; -1; 0 is refused)"})
    profile: str = field(default="step", metadata={
        "choices": ("step", "cone", "exponential"), "doc": "horn: profile of the outer radius"})
    inlet_diameter: float | None = field(default=None, metadata={
        "unit": "m", "gt": 0.0, "le": 0.5, "doc": "horn: inlet (rear) diameter; None = outer_diameter"})
    outlet_diameter: float | None = field(default=None, metadata={
        "unit": "m", "gt": 0.0, "le": 0.5, "doc": "horn: outlet (tip) diameter; required for horns"})
    step_position: float = field(default=0.5, metadata={
        "gt": 0.0, "lt": 1.0, "doc": "step horn: step position as a fraction of the horn length"})

    def __post_init__(self):
        check(self)
        if self.poling == 0:
            raise ValueError("poling = 0: a ring must be poled; allowed: +1 or -1")
        if self.inner_diameter >= self.outer_diameter:
            raise ValueError(f"inner_diameter = {self.inner_diameter} m: bore not smaller than the "
                             f"outer diameter; allowed: 0 <= inner_diameter < {self.outer_diameter} m")
        if self.kind == "horn":
            if self.outlet_diameter is None:
                raise ValueError("outlet_diameter = None: a horn needs an outlet diameter; "
                                 f"allowed: {self.inner_diameter} m < outlet_diameter <= "
                                 f"{self.inlet} m")
            if self.inlet <= self.inner_diameter:
                raise ValueError(f"inlet_diameter = {self.inlet} m: not larger than the bore; "
                                 f"allowed: > {self.inner_diameter} m")
            if not self.inner_diameter < self.outlet_diameter <= self.inlet:
                raise ValueError(
                    f"outlet_diameter = {self.outlet_diameter} m: a horn must not widen toward "
                    f"the tip and must stay wider than the bore; allowed: {self.inner_diameter} m "
                    f"< outlet_diameter <= {self.inlet} m (the inlet diameter)")
        elif self.inlet_diameter is not None or self.outlet_diameter is not None:
            raise ValueError(f"inlet_diameter/outlet_diameter = {self.inlet_diameter}/"
                             f"{self.outlet_diameter}: only horn layers have them; allowed: None "
                             f"for kind = {self.kind!r}")
        if self.kind != "piezo" and self.rings != 1:
            raise ValueError(f"rings = {self.rings}: only piezo layers have rings; allowed: 1 "
                             f"for kind = {self.kind!r}")

    @property
    def inlet(self) -> float:
        """Horn inlet diameter (m)."""
        return self.outer_diameter if self.inlet_diameter is None else self.inlet_diameter

    @property
    def total_length(self) -> float:
        """Axial extent of the layer (m): rings * length for piezo layers."""
        return self.length * (self.rings if self.kind == "piezo" else 1)


def reference_layers(horn_length: float = TUNED_HORN_LENGTH) -> tuple[Layer, ...]:
    """The reference stack of DESIGN.md s3 (rear to front)."""
    return (
        Layer(kind="metal", material="steel", length=0.030, outer_diameter=0.025),
        Layer(kind="piezo", material="PZT-8", length=0.005, outer_diameter=0.025,
              inner_diameter=0.010, rings=4, poling=1),
        Layer(kind="metal", material="Ti-6Al-4V", length=0.050, outer_diameter=0.025),
        Layer(kind="horn", material="Ti-6Al-4V", length=horn_length, outer_diameter=0.025,
              profile="step", inlet_diameter=0.025, outlet_diameter=0.010, step_position=0.5),
    )


@dataclass(frozen=True)
class Drive:
    """Electrical drive of the stack."""

    voltage_amplitude: float = field(default=200.0, metadata={
        "unit": "V", "gt": 0.0, "le": 5000.0,
        "doc": "drive voltage amplitude (peak, not peak-to-peak)", "source": "DESIGN.md s3"})
    source_resistance: float = field(default=10.0, metadata={
        "unit": "ohm", "ge": 0.0, "le": 1e6, "doc": "output resistance of the amplifier",
        "source": "DESIGN.md s3"})
    frequency: float | None = field(default=None, metadata={
        "unit": "Hz", "gt": 0.0, "le": 1e6, "doc": "drive frequency; None = at f_r"})
    matching: str = field(default="none", metadata={
        "choices": ("none", "series", "parallel"), "doc": "matching inductor topology"})
    matching_inductance: float | None = field(default=None, metadata={
        "unit": "H", "gt": 0.0, "le": 10.0,
        "doc": "matching inductance; None = parallel: 1 / (w^2 C0), series: cancels the "
               "transducer reactance, at the drive frequency"})
    transient_cycles: int = field(default=100, metadata={
        "ge": 1, "le": 100000, "doc": "length of the ngspice transient at resonance, in drive cycles"})
    transient_points_per_cycle: int = field(default=1000, metadata={
        "ge": 8, "le": 100000,
        "doc": "transient time step = period / this (trapezoidal frequency warping "
               "(2 pi / n)^2 / 12 must be << 1 / (2 Q))"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Sweep:
    """Admittance sweep Y(f) and the mode search band."""

    points: int = field(default=801, metadata={
        "ge": 11, "le": 200001, "doc": "number of frequencies of the Y(f) sweep"})
    half_width: float = field(default=0.08, metadata={
        "gt": 0.0, "lt": 1.0,
        "doc": "sweep from f_r (1 - half_width) to f_r (1 + half_width) (relative)"})
    search_low: float = field(default=0.5, metadata={
        "gt": 0.0, "lt": 1.0, "doc": "mode search band lower edge, relative to target_frequency"})
    search_high: float = field(default=1.5, metadata={
        "gt": 1.0, "le": 10.0, "doc": "mode search band upper edge, relative to target_frequency"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class TM1DOptions:
    """Knobs of the 1D transfer-matrix fidelity (ignored by fe2d)."""

    horn_slices: int = field(default=32, metadata={
        "ge": 1, "le": 10000,
        "doc": "uniform slices per cone/exponential horn section (error ~ 1/n^2)"})
    lateral_inertia: str = field(default="none", metadata={
        "choices": ("none", "rayleigh_love"),
        "doc": "none = classical 1D bar; rayleigh_love = modulus M - rho nu^2 r_g^2 w^2 "
               "(Rayleigh-Love lateral inertia, Graff 1975 s8.2)"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Params:
    """The ``[transducer]`` section."""

    fidelity: str = field(default="tm1d", metadata={
        "choices": ("tm1d", "fe2d"), "doc": "model: 1D transfer matrix or axisymmetric FE"})
    layers: tuple[Layer, ...] = field(default_factory=reference_layers, metadata={
        "doc": "layers from the rear face (z = 0) to the horn tip", "source": "DESIGN.md s3"})
    drive: Drive = field(default_factory=Drive, metadata={"doc": "electrical drive"})
    sweep: Sweep = field(default_factory=Sweep, metadata={"doc": "admittance sweep"})
    materials: dict[str, InlineMaterial] = field(default_factory=dict, metadata={
        "doc": "inline materials by name (override built-ins of the same name)"})
    tm1d: TM1DOptions = field(default_factory=TM1DOptions, metadata={"doc": "tm1d options"})
    fe: FEOptions = field(default_factory=FEOptions, metadata={"doc": "fe2d options"})
    target_frequency: float = field(default=20000.0, metadata={
        "unit": "Hz", "gt": 0.0, "le": 1e6,
        "doc": "design frequency: the working mode is the resonance nearest to it",
        "source": "DESIGN.md s3"})
    assembly_loss_factor: float | None = field(default=0.01, metadata={
        "ge": 0.0, "lt": 1.0,
        "doc": "structural loss factor eta of every metal part, standing for the losses of the "
               "bolted, loaded assembly (joints, mounting, load): mechanical Q of the assembly "
               "~ 1/eta. Unset = each metal's own (material-only) loss factor, which gives Q ~ 5000 "
               "and tip amplitudes of ~0.7 mm at 200 V - no real stack survives that",
        "source": "assumption: assembly Q ~ 100 (loaded Langevin transducers: Q 50-500, "
                  "e.g. Sherrit et al. 1999 USDC model; DESIGN.md s3 'Qm of the assembly')"})

    def material(self, name: str):
        """The material of a layer as the models must use it (inline entries win over built-ins;
        metals carry ``assembly_loss_factor`` when it is set)."""
        from dataclasses import replace

        from .materials import IsotropicMaterial, get_material
        mat = get_material(name, self.materials)
        if isinstance(mat, IsotropicMaterial) and self.assembly_loss_factor is not None:
            mat = replace(mat, loss_factor=self.assembly_loss_factor)
        return mat

    def __post_init__(self):
        from .materials import PiezoMaterial, get_material
        check(self)
        if not isinstance(self.layers, tuple):
            object.__setattr__(self, "layers", tuple(self.layers))
        for name in self.materials:
            try:
                get_material(name, self.materials)
            except (ValueError, TypeError) as exc:
                raise ValueError(f"materials.{name}: {exc}") from None
        if len(self.layers) == 0:
            raise ValueError("layers = []: empty stack; allowed: at least one piezo layer")
        for i, lay in enumerate(self.layers):
            try:
                mat = get_material(lay.material, self.materials)
            except ValueError as exc:
                raise ValueError(f"layers[{i}].{exc}") from None
            is_pz = isinstance(mat, PiezoMaterial)
            if (lay.kind == "piezo") != is_pz:
                raise ValueError(
                    f"layers[{i}].material = {lay.material!r}: a {lay.kind} layer needs "
                    f"{'a piezo' if lay.kind == 'piezo' else 'an isotropic'} material; allowed: "
                    f"{'PZT-8 or an inline piezo material' if lay.kind == 'piezo' else 'steel, Ti-6Al-4V, Al-7075, copper or an inline isotropic material'}")
        if not any(lay.kind == "piezo" for lay in self.layers):
            raise ValueError("layers: no piezo layer; allowed: a stack with at least one piezo layer")
        s = self.sweep
        if s.search_low >= s.search_high:
            raise ValueError(f"sweep.search_low = {s.search_low}: not below sweep.search_high; "
                             f"allowed: < {s.search_high}")


PRESETS: dict[str, dict] = {
    "fast": {"sweep.points": 201, "tm1d.horn_slices": 16, "drive.transient_cycles": 20},
    "paper": {"sweep.points": 4001, "tm1d.horn_slices": 128, "drive.transient_cycles": 500},
}
"""Overrides relative to the ``transducer`` section (docs/architecture.md)."""
