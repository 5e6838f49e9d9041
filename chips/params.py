"""`chips.Params` - the config schema of the chips stage: EVERY chips config section (field
metadata = schema, `rpud.fields`; docs/architecture.md). One section per scene (`box_settle`,
`transport`, `repose`) next to the shared engine settings, materials, pair interactions, the tool
and the auger. The chip shape and size distribution are one field set (`ChipSizes`) that the
transport and repose sections both carry under their own keys.

Imports only the field leaf (`rpud.fields`) and `chips.materials`: the scenes import their
sections from here, never the other way round."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from rpud.fields import check, param

from .materials import Interaction, Material

SCENES = ("box_settle", "transport", "repose")
ROLLING = ("epsd2", "cdt", "off")
#: chip particles of the transport scene (chips/scenes/transport/fidelity.py)
FIDELITIES = ("spheres", "clumps", "bonded")
#: the auger surface of the transport scene (chips/mesh_wall.py)
AUGER_SURFACES = ("analytic", "mesh")
WALL_ROLLING = ("relative", "absolute")
#: chip particles of the repose scene
SHAPES = ("spheres", "clumps")
#: the three spheres of a clump or bonded chip: on an equilateral triangle or a line
CLUMP_SHAPES = ("triangle", "line")
#: size distributions (chips.psd.from_section)
PSD_KINDS = ("loguniform_mass", "lognormal_mass", "mono")
#: repose symmetry domains: the wedge angle simulated (rad) and how many mirror copies make
#: the heap
DOMAINS = {"full": (2.0 * math.pi, 1), "half": (math.pi, 2), "quarter": (0.5 * math.pi, 4)}


def _sec(factory, doc):
    return field(default_factory=factory, metadata={"doc": doc})


@dataclass(frozen=True)
class Contact:
    """Contact law pieces (LIGGGHTS names); the same law on particles and walls."""

    normal: str = field(default="hertz", metadata={
        "choices": ["hertz"], "doc": "normal model (Hertz with Tsuji damping from restitution)",
        "source": "DESIGN.md s6"})
    tangential: str = field(default="history", metadata={
        "choices": ["history"], "doc": "tangential model (Mindlin spring with history, "
                                       "Coulomb cap mu F_n)", "source": "DESIGN.md s6"})
    rolling: str = field(default="epsd2", metadata={
        "choices": ROLLING, "doc": "rolling friction: epsd2 (elastic-plastic spring), cdt "
                                   "(constant directional torque) or off",
        "source": "DESIGN.md s6"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class BoxSettle:
    """Scene `box_settle`: the LIGGGHTS speed peer (../shared/bench/liggghts/in.box_settle).
    Monodisperse spheres on a simple-cubic lattice (+- jitter) settle in a closed box of
    frictional planes; box = (nx a, ny a, (nz + 2) a)."""

    nx: int = param(50, "1", "lattice sites along x (N = nx ny nz)", "LIGGGHTS deck", ge=1, le=2000)
    ny: int = param(40, "1", "lattice sites along y", "LIGGGHTS deck", ge=1, le=2000)
    nz: int = param(10, "1", "lattice sites along z", "LIGGGHTS deck", ge=1, le=2000)
    radius: float = param(0.25e-3, "m", "sphere radius", "LIGGGHTS deck", gt=0.0, le=0.1)
    spacing: float = param(0.6e-3, "m", "lattice spacing a", "LIGGGHTS deck", gt=0.0, le=0.5)
    jitter: float = param(0.04e-3, "m", "max uniform random displacement per axis",
                          "LIGGGHTS deck", ge=0.0, le=0.1)
    gravity: float = param(1.63, "m/s^2", "gravity (along -z)", "LIGGGHTS deck", ge=0.0, le=100.0)
    n_settle: int = param(30000, "1", "steps of phase 1 (fall and compaction)", "LIGGGHTS deck",
                          ge=0, le=10 ** 9)
    n_dense: int = param(20000, "1", "steps of phase 2 (dense bed; the speed figure)",
                         "LIGGGHTS deck", ge=0, le=10 ** 9)
    material: Material = _sec(lambda: Material(density=2700.0, youngs_modulus=5.0e7,
                                               poisson_ratio=0.3),
                              "particle and wall material (LIGGGHTS deck: rho 2700, E 5e7, nu 0.3)")
    interaction: Interaction = _sec(lambda: Interaction(restitution=0.5, friction=0.5,
                                                        rolling_friction=0.1),
                                    "particle-particle and particle-wall pair (LIGGGHTS deck)")

    def __post_init__(self):
        check(self)
        if self.spacing < 2.0 * (self.radius + self.jitter):
            raise ValueError(f"spacing = {self.spacing} m: lattice neighbours would overlap; "
                             f"allowed: >= 2 (radius + jitter) = "
                             f"{2 * (self.radius + self.jitter)} m")


@dataclass(frozen=True)
class Tool:
    """Tool kinematics for the auger scenes when not coupled (see `chips.ToolMotion`)."""

    source: str = field(default="coupled", metadata={
        "choices": ["prescribed", "coupled", "coupled_axial"],
        "doc": "coupled: the pipeline passes the impact stage's tool motion and the rotary "
               "stage's speed (`motion`; stand-alone runs fall back to the values below); "
               "coupled_axial: the impact stage's axial motion only, the speed is speed_rpm "
               "below (rpud study motions --tool-motion history: impact only = speed 0); "
               "prescribed: use the values below"})
    motion_shape: str = field(default="sinusoid", metadata={
        "choices": ["sinusoid", "history"],
        "doc": "coupled axial motion: the equivalent sinusoid (amplitude, frequency) of the "
               "impact stage, or its sampled z_tool(t) history (repeated periodically when "
               "shorter than t_end)"})
    amplitude: float = param(0.3e-3, "m", "axial vibration amplitude", "DESIGN.md s6",
                             ge=0.0, le=0.01)
    frequency: float = param(50.0, "Hz", "axial vibration frequency", "DESIGN.md s6",
                             ge=0.0, le=1e5)
    speed_rpm: float = param(120.0, "r/min", "rotation speed in the drilling sense (> 0 lifts "
                             "chips for the flight's handedness; < 0 turns backwards)",
                             "DESIGN.md s6", ge=-1e5, le=1e5)

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Auger:
    """Config section `chips.auger`: the reference auger (DESIGN.md s6). The flute bottom's
    height is set by the scene (tool clears the hole bottom by `transport.clearance`);
    `chips.auger.AugerGeometry` is this section plus that height."""

    shaft_diameter: float = param(1.0e-3, "m", "shaft (core) diameter", "DESIGN.md s6",
                                  gt=0.0, le=0.5)
    outer_diameter: float = param(3.0e-3, "m", "outer diameter of the flight", "DESIGN.md s6",
                                  gt=0.0, le=0.5)
    flight_thickness: float = param(0.25e-3, "m", "flight thickness along the axis",
                                    "DESIGN.md s6", gt=0.0, le=0.5)
    lift_angle_deg: float = param(20.0, "deg", "lift angle at the outer radius (pitch = pi D "
                                  "tan alpha)", "DESIGN.md s6", gt=0.0, lt=90.0)
    flute_length: float = param(12.0e-3, "m", "axial length of the flight", "DESIGN.md s6",
                                gt=0.0, le=10.0)
    handedness: int = param(1, "1", "+1 right-handed flight, -1 left-handed", ge=-1, le=1)
    tip_length: float = param(0.0, "m", "conical tip below the flute (0 = flat end)", ge=0.0,
                              le=0.5)

    def __post_init__(self):
        check(self)
        if self.handedness not in (-1, 1):
            raise ValueError(f"handedness = {self.handedness}: must be +1 (right-handed) or -1 "
                             "(left-handed); allowed: {-1, +1}")
        if not self.outer_diameter > self.shaft_diameter:
            raise ValueError(f"outer_diameter = {self.outer_diameter} m: the flight must stand "
                             f"out of the shaft; allowed: > shaft_diameter = "
                             f"{self.shaft_diameter} m")
        if not self.flight_thickness < self.pitch:
            raise ValueError(f"flight_thickness = {self.flight_thickness} m: thicker than the "
                             f"pitch p = pi D tan(alpha) = {self.pitch:.6g} m (the turns would "
                             f"merge); allowed: (0, {self.pitch:.6g}) m")
        if not self.flute_length > self.flight_thickness:
            raise ValueError(f"flute_length = {self.flute_length} m: shorter than the flight "
                             f"thickness; allowed: > flight_thickness = {self.flight_thickness} m")

    @property
    def pitch(self) -> float:
        """Axial advance of the helix per turn, p = pi D tan(alpha) (m; DESIGN.md s6)."""
        return math.pi * self.outer_diameter * math.tan(math.radians(self.lift_angle_deg))


# ---------------------------------------------------------------- chip shape and sizes
# One field set, carried by the transport and the repose sections under their own keys
# (chips.transport.d_min, chips.repose.d_min, ...): each field is declared here once, the
# sections choose where it stands and its size defaults. `chips.psd.from_section` turns it into
# the size distribution, `chips.psd.chip_diameters` samples it.
def particles_field(choices, more: str):
    return field(default="spheres", metadata={
        "choices": choices, "doc": "chip particles: spheres with rolling friction, or rigid "
        f"three-sphere clumps (chips.clumps, chips.clump_engine), {more}"})


def clump_shape_field():
    return field(default="triangle", metadata={
        "choices": CLUMP_SHAPES, "doc": "clumps and bonded chips: three spheres on an "
        "equilateral triangle or a line"})


def clump_spacing_field():
    return param(1.0, "1", "clumps: centre distance / sphere radius (2 = touching; bonded "
                 "chips always touch)", gt=0.0, le=2.0)


def psd_field():
    return field(default="loguniform_mass", metadata={
        "choices": PSD_KINDS, "doc": "size distribution: log-uniform by mass over [d_min, "
        "d_max] (chips.psd.default_psd), log-normal by mass (median, sigma_ln), or mono "
        "(every chip d_max)", "source": "docs/chips_particles.md"})


def d_min_field(default: float, doc: str = "PSD truncation: smallest chip",
                source: str = "assumption"):
    return param(default, "m", doc, source, gt=0.0, le=0.1)


def d_max_field(default: float, source: str = "assumption"):
    return param(default, "m", "PSD truncation: largest chip", source, gt=0.0, le=0.1)


def median_field():
    return param(0.4e-3, "m", "log-normal PSD: mass median d50", gt=0.0, le=0.1)


def sigma_ln_field():
    return param(0.6, "1", "log-normal PSD: standard deviation of ln d", gt=0.0, le=5.0)


class ChipSizes:
    """The checks of the shared chip shape/size fields (a mixin of `Transport` and `Repose`)."""

    def check_sizes(self):
        if not self.d_max >= self.d_min:
            raise ValueError(f"d_max = {self.d_max} m: allowed: >= d_min = {self.d_min} m")


#: the parallel-bond properties (Potyondy & Cundall 2004), declared once for
#: `chips.bonds.BondParams` and the transport section's `bond_*` keys: name -> (default, unit,
#: doc, bounds)
BOND_FIELDS = {
    "normal_stiffness": (1e9, "N/m^3", "normal stiffness per area kn_bar", {"gt": 0.0, "le": 1e18}),
    "shear_stiffness": (1e9, "N/m^3", "shear stiffness per area ks_bar", {"gt": 0.0, "le": 1e18}),
    "normal_strength": (1e5, "Pa", "critical normal (tensile) stress sigma_c",
                        {"gt": 0.0, "le": 1e10}),
    "shear_strength": (1e5, "Pa", "critical shear stress tau_c", {"gt": 0.0, "le": 1e10}),
    "scale": (0.8, "1", "bonded-disk radius / smaller sphere radius (lambda)",
              {"gt": 0.0, "le": 1.0}),
}


def bond_field(name: str, doc_prefix: str = ""):
    """The config field of one parallel-bond property (`BOND_FIELDS`)."""
    default, unit, doc, bounds = BOND_FIELDS[name]
    return param(default, unit, doc_prefix + doc, "DESIGN.md s6", **bounds)


@dataclass(frozen=True)
class Transport(ChipSizes):
    """Config section `chips.transport` (scene `transport`)."""

    borehole_diameter: float = param(3.3e-3, "m", "borehole diameter", "DESIGN.md s6",
                                     gt=0.0, le=1.0)
    h_bed: float = param(4.0e-3, "m", "bed height of the initial charge", "DESIGN.md s6",
                         gt=0.0, le=1.0)
    z_d: float = param(0.0, "m", "discharge height of K_re (0 = h_bed)", "DESIGN.md s6",
                       ge=0.0, le=10.0)
    t_end: float = param(3.0, "s", "simulated time", "DESIGN.md s6", gt=0.0, le=1e3)
    fidelity: str = particles_field(FIDELITIES, "or bonded three-sphere agglomerates "
                                    "(chips.bonds) - chips/scenes/transport/fidelity.py")
    clump_shape: str = clump_shape_field()
    clump_spacing: float = clump_spacing_field()
    bond_normal_stiffness: float = bond_field("normal_stiffness", "bonded chips: ")
    bond_shear_stiffness: float = bond_field("shear_stiffness", "bonded chips: ")
    bond_normal_strength: float = bond_field("normal_strength", "bonded chips: ")
    bond_shear_strength: float = bond_field("shear_strength", "bonded chips: ")
    bond_scale: float = bond_field("scale", "bonded chips: ")
    psd: str = psd_field()
    d_min: float = d_min_field(0.3e-3, "PSD truncation: smallest chip (the measured range "
                               "starts at 0.1 mm; d_min sets dt and the chip count - a charted "
                               "choice, docs/chips_transport.md)", "DESIGN.md s6")
    d_max: float = d_max_field(1.0e-3, "DESIGN.md s6")
    median: float = median_field()
    sigma_ln: float = sigma_ln_field()
    clearance: float = param(0.0, "m", "gap between the tool end and the hole bottom at the "
                             "tool's lowest point (0 = d_max: no single chip is caught under the "
                             "tool end; stacks are, and the crushing rule chips.crushing breaks "
                             "them; without the rule, 0.05 mm blew the paper clump run up at "
                             "0.03 s)", ge=0.0, le=0.1)
    exit_height: float = param(0.0, "m", "chips whose centre rises above this height have left "
                               "the flute (0 = top of the flight at rest)", ge=0.0, le=10.0)
    fill_factor: float = param(2.0, "1", "insertion column height / h_bed (packing)", ge=1.0,
                               le=20.0)
    insert_tries: int = param(300, "1", "random tries per chip of the insertion", ge=1,
                              le=100000)
    settle_gravity: float = param(25.0, "m/s^2", "gravity of the rain-and-settle packing (tool "
                                  "at rest)", gt=0.0, le=1000.0)
    settle_v_stop: float = param(5e-3, "m/s", "settling ends when the fastest chip is slower",
                                 gt=0.0, le=10.0)
    settle_time_max: float = param(0.3, "s", "longest settling time", gt=0.0, le=100.0)
    settle_ramp: float = param(0.01, "s", "packing: time of the quasi-static gravity ramp from "
                               "settle_gravity to the run's gravity, and of the rest after it",
                               gt=0.0, le=10.0)
    sample_dt: float = param(2e-3, "s", "interval of the K_re / torque / trajectory samples "
                             "(also of the discharge check)", gt=0.0, le=10.0)
    n_tracked: int = param(8, "1", "chips whose trajectories are recorded", ge=0, le=10000)
    frame_dt: float = param(0.05, "s", "interval of the VTU frames coloured by axial velocity "
                            "(written to <output_dir>/frames with transport.pvd; the pipeline sets "
                            "output_dir to the run folder; 0 = none; spheres and bonded chips)",
                            ge=0.0, le=100.0)
    crush_overlap: float = param(0.0, "1", "crushing rule: a chip sphere whose deepest contact "
                                 "(with a chip, the hole bottom or the wall) exceeds this fraction "
                                 "of its radius is crushed - removed from the flow and counted as "
                                 "fines left in the hole (not removed; summary crushed / "
                                 "crushed_mass_kg); 0 = off (the summary still reports the deepest "
                                 "contact and warns above 0.25; docs/chips_checkpoint.md, Watchdog "
                                 "case)", ge=0.0, le=2.0)
    rest_tolerance: float = param(1e-3, "1", "rest exit: with a static tool (0 r/min, no axial "
                                  "motion) the run stops integrating once every chip has stayed "
                                  "slower than rest_tolerance x (d_min / 2) / t_end (|v| + |w| r) "
                                  "for rest_hold, and holds that state to t_end (at that speed no "
                                  "chip would move by this fraction of the smallest radius by "
                                  "t_end; docs/chips_transport.md, Rest exit); 0 = integrate to "
                                  "t_end", ge=0.0, le=1.0)
    rest_hold: float = param(0.05, "s", "rest exit: how long every chip must stay below the rest "
                             "speed before the run stops integrating", gt=0.0, le=100.0)
    n_summary: int = param(200, "1", "largest number of K_re(t) samples in the summary "
                           "(decimated; the CSV keeps all)", ge=2, le=100000)
    auger_surface: str = field(default="analytic", metadata={
        "choices": AUGER_SURFACES,
        "doc": "the auger's contact surface: the analytic helicoid, shaft and tip, or the "
               "triangle mesh the LIGGGHTS export writes as its STL (chips/mesh_wall.py; the "
               "packing always uses the analytic surface, so both start from the same chips; "
               "docs/chips_transport.md, Mesh auger)", "source": "issue 15"})
    mesh_fraction: float = param(0.05, "1", "mesh auger: the mesh is refined until its largest "
                                 "distance from the analytic surface is within this fraction of "
                                 "the smallest chip radius d_min/2 (the peer export's rule, "
                                 "chips/peer/mesh.py)", "issue 15", gt=0.0, le=1.0)
    mesh_history_reset_deg: float = param(0.0, "deg", "mesh auger, a diagnostic of "
                                          "LIGGGHTS-PUBLIC 3.8's mesh contact history: a chip's "
                                          "tangential and rolling history is reset when its "
                                          "nearest triangle changes to one whose normal turns by "
                                          "more than this angle (LIGGGHTS' curvature, default "
                                          "0.256 deg); 0 = never (the history survives "
                                          "triangle-to-triangle sliding, docs/chips_peer.md)",
                                          "issue 15", ge=0.0, le=90.0)
    wall_rolling: str = field(default="relative", metadata={
        "choices": WALL_ROLLING,
        "doc": "the rolling model on the auger sees the chip's spin relative to the turning "
               "tool's (relative: frame-invariant, the default) or the chip's absolute spin "
               "(absolute: what LIGGGHTS-PUBLIC 3.8 does on a moving mesh; a diagnostic to "
               "reproduce it, docs/chips_peer.md Causes)", "source": "issue 15"})
    mesh_file: str = field(default="", metadata={
        "doc": "mesh auger: an ASCII STL of the auger in the tool frame (the auger.stl of "
               "`rpud export liggghts`) instead of the mesh built by mesh_fraction (empty = "
               "build it)", "source": "issue 15"})

    def __post_init__(self):
        check(self)
        self.check_sizes()
        if self.mesh_file and self.auger_surface != "mesh":
            raise ValueError(f"mesh_file = {self.mesh_file!r} with auger_surface = "
                             f"{self.auger_surface!r}: allowed: auger_surface = \"mesh\" (or "
                             "mesh_file = \"\")")
        if self.mesh_history_reset_deg > 0 and self.auger_surface != "mesh":
            raise ValueError(f"mesh_history_reset_deg = {self.mesh_history_reset_deg} with "
                             f"auger_surface = {self.auger_surface!r}: allowed: auger_surface "
                             "= \"mesh\" (or mesh_history_reset_deg = 0)")


@dataclass(frozen=True)
class Repose(ChipSizes):
    """Config section `chips.repose` (scene `repose`)."""

    shape: str = particles_field(SHAPES, "as chips.transport.fidelity")
    clump_shape: str = clump_shape_field()
    clump_spacing: float = clump_spacing_field()
    n_chips: int = param(800, "1", "chips drawn for the pour (those that fit in the column; "
                         "in a half or quarter domain the chips of that part of the heap)",
                         ge=10, le=10 ** 7)
    domain: str = field(default="full", metadata={
        "choices": tuple(DOMAINS), "doc": "part of the heap simulated: the full heap, or a half "
        "(the wedge y >= 0) or a quarter (x, y >= 0) between frictionless mirror planes "
        "through the axis - the heap of 2 or 4 times n_chips at the cost of n_chips "
        "(docs/chips_transport.md s5.3)"})
    psd: str = psd_field()
    d_min: float = d_min_field(0.4e-3)
    d_max: float = d_max_field(0.6e-3)
    median: float = median_field()
    sigma_ln: float = sigma_ln_field()
    tube_radius: float = param(2.0e-3, "m", "radius of the tube the chips settle in", gt=0.0,
                               le=1.0)
    lift_speed: float = param(0.02, "m/s", "speed at which the tube is lifted (its lower edge "
                              "rises; 0 = removed at once: the column collapses and spreads, "
                              "angles 13-17 deg instead of 24 deg at 0.03 m/s)", ge=0.0, le=100.0)
    pour_height: float = param(0.0, "m", "height above the plate where the insertion column "
                               "starts", ge=0.0, le=1.0)
    column_solid_fraction: float = param(0.25, "1", "solid fraction the column is drawn at "
                                         "(sets its height)", gt=0.0, le=0.4)
    plate_friction: float = param(0.8, "1", "chip-plate sliding friction (chip_rock's 0.8: a "
                                  "rock plate)", "DESIGN.md s6", ge=0.0, le=10.0)
    plate_rolling_friction: float = param(1.0, "1", "chip-plate rolling friction: high, a rough "
                                          "plate that stops the base chips (with chip_rock's 0.1 "
                                          "the base chips roll away on the plate and the heap "
                                          "spreads flat: measured < 2 deg)", ge=0.0, le=10.0)
    base_cover: float = param(0.0, "1", "rough base: fraction of the plate area (disk of "
                              "base_radius) covered by one layer of glued chips (fixed spheres of "
                              "the PSD, random non-overlapping, resting on the plate; 0 = the "
                              "smooth plate)", ge=0.0, le=0.5)
    base_radius: float = param(0.0, "m", "radius of the glued layer (0 = 3 tube radii)", ge=0.0,
                               le=1.0)
    dt_fraction: float = param(0.1, "1", "time step of the pour as a fraction of the Rayleigh "
                               "time (at the stage's 0.2 a collapsing column spreads about twice "
                               "as far: docs/chips_transport.md)", gt=0.0, le=1.0)
    gravity: float = param(9.81, "m/s^2", "gravity of the test (cohesionless heaps: the angle "
                           "does not depend on g)", gt=0.0, le=1000.0)
    v_stop: float = param(5e-3, "m/s", "the heap has settled when the fastest chip is slower",
                          gt=0.0, le=10.0)
    t_max: float = param(1.0, "s", "longest pour", gt=0.0, le=100.0)

    def __post_init__(self):
        check(self)
        self.check_sizes()
        if self.domain != "full" and self.base_cover > 0:
            raise ValueError(f"base_cover = {self.base_cover} with domain = {self.domain!r}: "
                             "allowed: base_cover = 0 (the glued layer is not built for a "
                             "symmetry domain) or domain = \"full\"")
        if not self.tube_radius > self.d_max:
            raise ValueError(f"tube_radius = {self.tube_radius} m: allowed: > d_max = "
                             f"{self.d_max} m")


#: crushing rules of the chips (chips/crushing.py)
CRUSH_RULES = ("off", "strength")


@dataclass(frozen=True)
class Crushing:
    """Config section `chips.crushing`: the crushing rule of the chips (chips/crushing.py: which
    contact state is judged by overlap, impact energy or force, the formulas and their sources).
    A crushed chip becomes fines: removed from the flow, its mass kept in the ledger."""

    rule: str = param("strength", "", "crushing rule: \"strength\" = a chip breaks where a chip of "
                      "the real stiffness would (pinch by overlap, collision by impact energy, "
                      "load by force; chips/crushing.py); \"off\" = chips never break",
                      choices=CRUSH_RULES)
    strength: float = param(10e6, "Pa", "characteristic particle tensile strength sigma_0 = "
                            "F_c / d^2 at the reference size d_ref (basalt, Brazilian tensile "
                            "strength of intact rock)", "Lama & Vutukuri 1978 (basalt 6-29 MPa); "
                            "chips/crushing.py", gt=0.0, le=1e10)
    d_ref: float = param(50e-3, "m", "reference size of `strength` (the rock specimen)",
                         "Lama & Vutukuri 1978; chips/crushing.py", gt=0.0, le=10.0)
    weibull_modulus: float = param(5.0, "1", "Weibull modulus m of the particle strength: "
                                   "sigma_0(d) = strength (d / d_ref)^(-3/m)",
                                   "McDowell & Amon 2000 (m 3-10 for natural grains)",
                                   gt=0.5, le=100.0)
    youngs_modulus: float = param(2 * 3e10 * 1.3, "Pa", "Young's modulus of the real chip "
                                  "(G 3e10 Pa, the chip's Poisson ratio): the stiffness a chip of "
                                  "real rock has (the simulated chip's is reduced, chips.chip)",
                                  "DESIGN.md s6; issue 16", gt=0.0, le=1e13)
    interval: int = param(10, "1", "steps between two pinch/load checks (collisions are "
                          "checked every step)", ge=1, le=10 ** 6)

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Params:
    """Config section `chips`."""

    scene: str = field(default="transport", metadata={"choices": SCENES, "doc": "scene to run"})
    contact: Contact = _sec(Contact, "contact law")
    dt_fraction: float = param(0.2, "1", "time step as a fraction of the Rayleigh time of the "
                               "smallest particle", "DESIGN.md s6", gt=0.0, le=100.0)
    unsafe_dt: bool = field(default=False, metadata={
        "doc": "run a time step above the stability limit (under the energy watchdog)"})
    hertz_steps_per_contact: float = param(10.0, "1", "the Hertz limit resolves the shortest "
                                           "contact by this many steps: dt_H = t_c / n",
                                           gt=1.0, le=1e4)
    impact_velocity: float = param(1.0, "m/s", "relative impact speed for the Hertz contact "
                                   "duration of the time-step limit", gt=0.0, le=1e3)
    skin: float = param(0.1e-3, "m", "neighbour-list skin (rebuild when a particle moved skin/2)",
                        "LIGGGHTS deck", gt=0.0, le=0.1)
    overlap_tolerance: float = param(0.01, "1", "largest initial overlap accepted, as a "
                                     "fraction of the smaller radius", ge=0.0, le=0.5)
    watchdog_interval: int = param(100, "1", "steps between kinetic-energy checks", ge=1, le=10**7)
    watchdog_factor: float = param(10.0, "1", "stop when the kinetic energy grows by more than "
                                   "this factor (plus the scene's energy scale) between checks",
                                   gt=1.0, le=1e12)
    checkpoint_interval: int = param(0, "1", "steps between checkpoints (0 = none)", ge=0,
                                     le=10 ** 9)
    frame_interval: int = param(0, "1", "steps between VTU frames (0 = none)", ge=0, le=10 ** 9)
    series_interval: int = param(500, "1", "steps between time-series samples", ge=1, le=10 ** 9)
    output_dir: str = field(default="", metadata={
        "doc": "folder for frames, checkpoints and time series during the run (empty = none; "
               "the pipeline sets the run folder)"})
    seed: int = param(15485863, "1", "random seed (packing jitter)", ge=0, le=2 ** 63 - 1)
    threads: int = param(1, "1", "numba threads (0 = all cores)", ge=0, le=1024)
    chip: Material = _sec(Material, "chip material (DESIGN.md s6 reference chip)")
    steel: Material = _sec(lambda: Material(density=7850.0, youngs_modulus=2 * 7.9e10 * 1.3,
                                            poisson_ratio=0.3),
                           "auger steel (G = 7.9e10 Pa, nu 0.3; DESIGN.md s6)")
    chip_chip: Interaction = _sec(lambda: Interaction(0.5, 0.6, 0.1),
                                  "chip-chip pair (DESIGN.md s6)")
    chip_steel: Interaction = _sec(lambda: Interaction(0.5, 0.3, 0.05),
                                   "chip-auger pair (DESIGN.md s6)")
    chip_rock: Interaction = _sec(lambda: Interaction(0.5, 0.8, 0.1),
                                  "chip-borehole (rock = chip material) pair (DESIGN.md s6)")
    tool: Tool = _sec(Tool, "tool kinematics (prescribed values)")
    box_settle: BoxSettle = _sec(BoxSettle, "scene box_settle (LIGGGHTS peer)")
    gravity: float = param(1.63, "m/s^2", "gravity along -z (transport scene; lunar)",
                           "DESIGN.md s6", ge=0.0, le=100.0)
    auger: Auger = _sec(Auger, "the reference auger (transport scene)")
    transport: Transport = _sec(Transport, "scene transport (auger in its borehole, K_re)")
    repose: Repose = _sec(Repose, "scene repose (heap, angle of repose, calibration)")
    crushing: Crushing = _sec(Crushing, "crushing rule of the chips (chips/crushing.py)")

    def __post_init__(self):
        check(self)


PRESETS = {
    "fast": {"box_settle.nx": 20, "box_settle.ny": 16, "box_settle.nz": 8,
             "box_settle.n_settle": 10000, "box_settle.n_dense": 5000,
             # transport: spheres 0.4-0.8 mm (~100 chips, dt 2.3 us), 0.5 s simulated
             "transport.d_min": 0.4e-3, "transport.d_max": 0.8e-3, "transport.t_end": 0.5,
             "transport.sample_dt": 5e-3,
             # a checkpoint every 20,000 steps (~0.05 s simulated, ~10 ms and ~110 kB each;
             # docs/chips_checkpoint.md): `rpud chips --resume <run>/chips/chips_checkpoint.npz`
             "checkpoint_interval": 20000,
             "repose.n_chips": 400, "repose.tube_radius": 1.5e-3},
    # transport: rigid three-sphere clumps, d 0.25-1 mm (the full 4 mm bed), 3 s simulated
    # (docs/chips_transport.md, Performance: wall time on one core)
    "paper": {"transport.fidelity": "clumps", "transport.d_min": 0.25e-3,
              "transport.d_max": 1.0e-3, "transport.t_end": 3.0, "transport.sample_dt": 2e-3,
              "checkpoint_interval": 20000,
              # repose / calibration with the paper run's chips: a heap of 4000 clumps as a
              # quarter of 1000, lifted at 5 mm/s (~10 min per pour on one core;
              # docs/chips_transport.md s5.3)
              "repose.shape": "clumps", "repose.domain": "quarter", "repose.n_chips": 1000,
              "repose.tube_radius": 4.41e-3, "repose.lift_speed": 0.005, "repose.t_max": 5.0},
}
