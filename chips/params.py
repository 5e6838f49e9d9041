"""`chips.Params` - the config schema of the chips stage (field metadata = schema, see
docs/architecture.md). One section per scene (`box_settle` now; `transport` next) next to the
shared engine settings, materials and pair interactions."""
from __future__ import annotations

from dataclasses import dataclass, field


from .materials import Interaction, Material
from .schema import _check_bounds, _f
from .scenes.repose import Repose
from .scenes.transport import Auger, Transport

SCENES = ["box_settle", "transport", "repose"]
ROLLING = ["epsd2", "cdt", "off"]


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
        _check_bounds(self)


@dataclass(frozen=True)
class BoxSettle:
    """Scene `box_settle`: the LIGGGHTS speed peer (../shared/bench/liggghts/in.box_settle).
    Monodisperse spheres on a simple-cubic lattice (+- jitter) settle in a closed box of
    frictional planes; box = (nx a, ny a, (nz + 2) a)."""

    nx: int = _f(50, "1", "lattice sites along x (N = nx ny nz)", "LIGGGHTS deck", ge=1, le=2000)
    ny: int = _f(40, "1", "lattice sites along y", "LIGGGHTS deck", ge=1, le=2000)
    nz: int = _f(10, "1", "lattice sites along z", "LIGGGHTS deck", ge=1, le=2000)
    radius: float = _f(0.25e-3, "m", "sphere radius", "LIGGGHTS deck", gt=0.0, le=0.1)
    spacing: float = _f(0.6e-3, "m", "lattice spacing a", "LIGGGHTS deck", gt=0.0, le=0.5)
    jitter: float = _f(0.04e-3, "m", "max uniform random displacement per axis",
                       "LIGGGHTS deck", ge=0.0, le=0.1)
    gravity: float = _f(1.63, "m/s^2", "gravity (along -z)", "LIGGGHTS deck", ge=0.0, le=100.0)
    n_settle: int = _f(30000, "1", "steps of phase 1 (fall and compaction)", "LIGGGHTS deck",
                       ge=0, le=10 ** 9)
    n_dense: int = _f(20000, "1", "steps of phase 2 (dense bed; the speed figure)",
                      "LIGGGHTS deck", ge=0, le=10 ** 9)
    material: Material = _sec(lambda: Material(density=2700.0, youngs_modulus=5.0e7,
                                               poisson_ratio=0.3),
                              "particle and wall material (LIGGGHTS deck: rho 2700, E 5e7, nu 0.3)")
    interaction: Interaction = _sec(lambda: Interaction(restitution=0.5, friction=0.5,
                                                        rolling_friction=0.1),
                                    "particle-particle and particle-wall pair (LIGGGHTS deck)")

    def __post_init__(self):
        _check_bounds(self)
        if self.spacing < 2.0 * (self.radius + self.jitter):
            raise ValueError(f"spacing = {self.spacing} m: lattice neighbours would overlap; "
                             f"allowed: >= 2 (radius + jitter) = "
                             f"{2 * (self.radius + self.jitter)} m")


@dataclass(frozen=True)
class Tool:
    """Tool kinematics for the auger scenes when not coupled (see `chips.ToolMotion`)."""

    source: str = field(default="coupled", metadata={
        "choices": ["prescribed", "coupled"],
        "doc": "coupled: the pipeline passes the impact stage's tool motion and the rotary "
               "stage's speed (`motion`; stand-alone runs fall back to the values below); "
               "prescribed: use the values below"})
    motion_shape: str = field(default="sinusoid", metadata={
        "choices": ["sinusoid", "history"],
        "doc": "coupled axial motion: the equivalent sinusoid (amplitude, frequency) of the "
               "impact stage, or its sampled z_tool(t) history (repeated periodically when "
               "shorter than t_end)"})
    amplitude: float = _f(0.3e-3, "m", "axial vibration amplitude", "DESIGN.md s6",
                          ge=0.0, le=0.01)
    frequency: float = _f(50.0, "Hz", "axial vibration frequency", "DESIGN.md s6",
                          ge=0.0, le=1e5)
    speed_rpm: float = _f(120.0, "r/min", "rotation speed in the drilling sense (> 0 lifts "
                          "chips for the flight's handedness; < 0 turns backwards)",
                          "DESIGN.md s6", ge=-1e5, le=1e5)

    def __post_init__(self):
        _check_bounds(self)


@dataclass(frozen=True)
class Params:
    """Config section `chips`."""

    scene: str = field(default="transport", metadata={"choices": SCENES, "doc": "scene to run"})
    contact: Contact = _sec(Contact, "contact law")
    dt_fraction: float = _f(0.2, "1", "time step as a fraction of the Rayleigh time of the "
                                      "smallest particle", "DESIGN.md s6", gt=0.0, le=100.0)
    unsafe_dt: bool = field(default=False, metadata={
        "doc": "run a time step above the stability limit (under the energy watchdog)"})
    hertz_steps_per_contact: float = _f(10.0, "1", "the Hertz limit resolves the shortest "
                                        "contact by this many steps: dt_H = t_c / n",
                                        gt=1.0, le=1e4)
    impact_velocity: float = _f(1.0, "m/s", "relative impact speed for the Hertz contact "
                                "duration of the time-step limit", gt=0.0, le=1e3)
    skin: float = _f(0.1e-3, "m", "neighbour-list skin (rebuild when a particle moved skin/2)",
                     "LIGGGHTS deck", gt=0.0, le=0.1)
    overlap_tolerance: float = _f(0.01, "1", "largest initial overlap accepted, as a fraction of "
                                  "the smaller radius", ge=0.0, le=0.5)
    watchdog_interval: int = _f(100, "1", "steps between kinetic-energy checks", ge=1, le=10**7)
    watchdog_factor: float = _f(10.0, "1", "stop when the kinetic energy grows by more than "
                                "this factor (plus the scene's energy scale) between checks",
                                gt=1.0, le=1e12)
    checkpoint_interval: int = _f(0, "1", "steps between checkpoints (0 = none)", ge=0,
                                  le=10 ** 9)
    frame_interval: int = _f(0, "1", "steps between VTU frames (0 = none)", ge=0, le=10 ** 9)
    series_interval: int = _f(500, "1", "steps between time-series samples", ge=1, le=10 ** 9)
    output_dir: str = field(default="", metadata={
        "doc": "folder for frames, checkpoints and time series during the run (empty = none; "
               "the pipeline sets the run folder)"})
    seed: int = _f(15485863, "1", "random seed (packing jitter)", ge=0, le=2 ** 63 - 1)
    threads: int = _f(1, "1", "numba threads (0 = all cores)", ge=0, le=1024)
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
    gravity: float = _f(1.63, "m/s^2", "gravity along -z (transport scene; lunar)",
                        "DESIGN.md s6", ge=0.0, le=100.0)
    auger: Auger = _sec(Auger, "the reference auger (transport scene)")
    transport: Transport = _sec(Transport, "scene transport (auger in its borehole, K_re)")
    repose: Repose = _sec(Repose, "scene repose (heap, angle of repose, calibration)")

    def __post_init__(self):
        _check_bounds(self)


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
