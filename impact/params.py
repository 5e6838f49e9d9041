"""Parameters of the ``impact`` stage - the ``[impact]`` config section.

The dataclass fields are the config schema (docs/architecture.md): defaults, units, bounds and
docs live in the field metadata. Defaults are the reference impact unit of DESIGN.md s4; values
the design does not fix are marked ``source = "assumption"`` and explained in docs/impact.md.

Axis convention: +z points toward the rock. Gravity is the component of g along +z (positive:
drilling downward, 1.63 m/s^2 on the Moon; negative: the horn is below the free mass).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from rpud.fields import check


@dataclass(frozen=True)
class Drive:
    """Horn-tip vibration u(t) = U sin(w t + phase) relative to the transducer body."""

    source: str = field(default="coupled", metadata={
        "choices": ("coupled", "prescribed"),
        "doc": "coupled: frequency/amplitude/phase (and horn modal data) from the transducer "
               "result; prescribed: the values below"})
    frequency: float = field(default=20000.0, metadata={
        "unit": "Hz", "ge": 0.0, "le": 1e6, "source": "DESIGN.md s1",
        "doc": "prescribed drive frequency (0 only together with amplitude 0)"})
    amplitude: float = field(default=5.0e-6, metadata={
        "unit": "m", "ge": 0.0, "le": 1e-3, "source": "assumption",
        "doc": "prescribed horn-tip displacement amplitude (peak); 'a few micrometres'"})
    phase: float = field(default=0.0, metadata={
        "unit": "rad", "ge": -2 * math.pi, "le": 2 * math.pi,
        "doc": "prescribed horn-tip displacement phase at t = 0"})

    def __post_init__(self):
        check(self)
        if self.frequency == 0.0 and self.amplitude != 0.0:
            raise ValueError(f"frequency = 0.0 Hz with amplitude = {self.amplitude} m: a "
                             "vibrating horn needs a frequency; allowed: frequency > 0 Hz, or "
                             "amplitude = 0 m")


@dataclass(frozen=True)
class Horn:
    """Horn model: rigid (prescribed tip motion) or a one-mode compliant oscillator."""

    model: str = field(default="rigid", metadata={
        "choices": ("rigid", "compliant"),
        "doc": "rigid: tip = body + u(t), impacts act on the body mass; compliant: tip = body "
               "+ u(t) + p(t), p a damped one-mode oscillator (modal mass/stiffness at the tip) "
               "loaded by the impacts"})
    modal_mass: float = field(default=0.1, metadata={
        "unit": "kg", "gt": 0.0, "le": 100.0, "source": "assumption",
        "doc": "tip-normalised modal mass (prescribed, or when the transducer gives none)"})
    modal_stiffness: float = field(default=1.5791367e9, metadata={
        "unit": "N/m", "gt": 0.0, "le": 1e14, "source": "assumption",
        "doc": "tip-normalised modal stiffness (default: modal_mass * (2 pi 20 kHz)^2)"})
    damping_ratio: float = field(default=0.002, metadata={
        "ge": 0.0, "lt": 1.0, "source": "assumption",
        "doc": "modal damping ratio of the compliant horn (Q = 1 / (2 zeta) = 250)"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Body:
    """Transducer body: free along the axis, pressed toward the rock by the preload."""

    mass: float = field(default=0.6, metadata={
        "unit": "kg", "gt": 0.0, "le": 1e3, "source": "DESIGN.md s4 (assumption)",
        "doc": "transducer body mass M_T"})
    preload: float = field(default=10.0, metadata={
        "unit": "N", "ge": 0.0, "le": 1e5, "source": "DESIGN.md s4 (assumption)",
        "doc": "preload F_p pressing the body toward the rock (at the initial position)"})
    preload_model: str = field(default="force", metadata={
        "choices": ("force", "spring"),
        "doc": "force: constant F_p; spring: F_p - k_p (X - X_0), a soft preload spring"})
    preload_spring: float = field(default=500.0, metadata={
        "unit": "N/m", "ge": 0.0, "le": 1e7, "source": "assumption",
        "doc": "preload spring stiffness k_p (preload_model = 'spring')"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class FreeMass:
    mass: float = field(default=0.004, metadata={
        "unit": "kg", "gt": 0.0, "le": 10.0, "source": "DESIGN.md s4 (assumption)",
        "doc": "free mass m_f"})
    free_travel: float = field(default=1.0e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.1, "source": "DESIGN.md s4 (assumption)",
        "doc": "initial gap horn tip -> tool head minus the free-mass length"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Tool:
    mass: float = field(default=0.015, metadata={
        "unit": "kg", "gt": 0.0, "le": 100.0, "source": "DESIGN.md s4 (assumption)",
        "doc": "tool mass m_b"})
    spring: float = field(default=200.0, metadata={
        "unit": "N/m", "ge": 0.0, "le": 1e7, "source": "DESIGN.md s4 (assumption)",
        "doc": "return spring k_s between tool and body (relaxed at the initial position)"})
    stroke_rear: float = field(default=0.5e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.1, "source": "assumption",
        "doc": "travel limit: tool may move this far toward the horn (relative to the body) "
               "before it hits the housing stop; must be < free_travel so the free mass is "
               "never clamped"})
    stroke_front: float = field(default=2.0e-3, metadata={
        "unit": "m", "gt": 0.0, "le": 0.1, "source": "assumption",
        "doc": "travel limit: tool may move this far toward the rock relative to the body"})
    stop_restitution: float = field(default=0.5, metadata={
        "ge": 0.0, "le": 1.0, "source": "assumption",
        "doc": "coefficient of restitution at the travel-limit stops"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Rock:
    stiffness: float = field(default=5.0e6, metadata={
        "unit": "N/m", "gt": 0.0, "le": 1e12, "source": "DESIGN.md s4 (assumption)",
        "doc": "rock contact stiffness k_r (unilateral)"})
    damping: float = field(default=20.0, metadata={
        "unit": "N s/m", "ge": 0.0, "le": 1e6, "source": "DESIGN.md s4 (assumption)",
        "doc": "rock contact damping c_r (unilateral: the contact opens when k_r d + c_r d' = 0)"})
    max_penetration: float = field(default=1.0e-4, metadata={
        "unit": "m", "gt": 0.0, "le": 0.01, "source": "assumption",
        "doc": "largest static penetration the linear rock spring is trusted for: a preload "
               "that pushes the tool deeper is refused"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Restitution:
    horn_free_mass: float = field(default=0.8, metadata={
        "ge": 0.0, "le": 1.0, "source": "DESIGN.md s4 (assumption)",
        "doc": "Newton coefficient of restitution horn tip / free mass"})
    free_mass_tool: float = field(default=0.7, metadata={
        "ge": 0.0, "le": 1.0, "source": "DESIGN.md s4 (assumption)",
        "doc": "Newton coefficient of restitution free mass / tool head"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class EventOptions:
    steps_per_period: int = field(default=4, metadata={
        "ge": 2, "le": 1000,
        "doc": "largest flight step = drive period / this (also capped by the rock and horn-mode "
               "periods / 8); gaps are checked against a curvature bound on every step"})
    stick_velocity: float = field(default=1.0e-3, metadata={
        "unit": "m/s", "ge": 0.0, "le": 1.0, "source": "assumption",
        "doc": "chatter rule: an impact whose rebound speed is below this, with the bodies "
               "pressed together, ends in sticking (no Zeno cascade)"})
    max_events: int = field(default=20_000_000, metadata={
        "ge": 10, "le": 10**9, "doc": "refuse to go on after this many events"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class PenaltyOptions:
    contact_law: str = field(default="hunt-crossley", metadata={
        "choices": ("hunt-crossley", "hertz"),
        "doc": "hunt-crossley: F = k d^1.5 (1 + chi d'); hertz: F = k d^1.5 + beta sqrt(m* k) "
               "d^0.25 d' (Tsuji / LIGGGHTS 'hertz'); the damping factor is fitted so that the "
               "contact's restitution equals the restitution coefficients above"})
    stiffness: float = field(default=1.0e13, metadata={
        "unit": "N/m^1.5", "gt": 0.0, "le": 1e18, "source": "assumption",
        "doc": "Hertz stiffness of the horn/free-mass, free-mass/tool and stop contacts. "
               "Default: the stiff limit, i.e. the rigid-impact model of `event` (agrees with "
               "it within ~3 %, tests/impact/test_agreement.py). Steel on steel with R = 5 mm "
               "((4/3) E* sqrt(R)) is 1e10: contacts then last 30-40 us, close to the 50 us "
               "drive period, and take far less drive energy (docs/impact.md, Open)"})
    dt: float = field(default=2.5e-8, metadata={
        "unit": "s", "gt": 0.0, "le": 1e-3,
        "doc": "fixed time step; refused above contact duration / steps_per_contact"})
    steps_per_contact: int = field(default=20, metadata={
        "ge": 4, "le": 10000,
        "doc": "minimum number of steps per contact duration (the refusal limit)"})
    max_impact_speed: float = field(default=10.0, metadata={
        "unit": "m/s", "gt": 0.0, "le": 1000.0, "source": "assumption",
        "doc": "impact speed the contact duration is computed for (checked during the run)"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class IvpOptions:
    integrator: str = field(default="DOP853", metadata={
        "choices": ("DOP853", "RK45", "Radau", "LSODA"), "doc": "scipy solve_ivp method"})
    rtol: float = field(default=1e-10, metadata={"gt": 0.0, "le": 1e-2, "doc": "relative tolerance"})
    atol: float = field(default=1e-14, metadata={"gt": 0.0, "le": 1e-3, "doc": "absolute tolerance"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Output:
    interval: float = field(default=1.0e-5, metadata={
        "unit": "s", "gt": 0.0, "le": 0.1,
        "doc": "trajectory sampling interval (decimation of the stored history)"})
    histogram_bins: int = field(default=40, metadata={
        "ge": 2, "le": 10000, "doc": "bins of the impact-interval histogram"})

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class Params:
    """The ``[impact]`` section: the reference impact unit of DESIGN.md s4."""

    method: str = field(default="event", metadata={
        "choices": ("event", "penalty", "ivp"),
        "doc": "event: analytic flights + Newton restitution; penalty: compliant contacts, "
               "explicit fixed step (numba); ivp: scipy solve_ivp with events (slow reference)"})
    t_end: float = field(default=1.0, metadata={
        "unit": "s", "gt": 0.0, "le": 1e3, "doc": "simulated time"})
    settle: float = field(default=0.2, metadata={
        "unit": "s", "ge": 0.0, "le": 1e3,
        "doc": "statistics (rates, energies, power, tool sinusoid) use t >= settle"})
    gravity: float = field(default=1.63, metadata={
        "unit": "m/s^2", "ge": -30.0, "le": 30.0, "source": "DESIGN.md s4 (Moon)",
        "doc": "gravity component along +z (toward the rock)"})
    drive: Drive = field(default_factory=Drive)
    horn: Horn = field(default_factory=Horn)
    body: Body = field(default_factory=Body)
    free_mass: FreeMass = field(default_factory=FreeMass)
    tool: Tool = field(default_factory=Tool)
    rock: Rock = field(default_factory=Rock)
    restitution: Restitution = field(default_factory=Restitution)
    event: EventOptions = field(default_factory=EventOptions)
    penalty: PenaltyOptions = field(default_factory=PenaltyOptions)
    ivp: IvpOptions = field(default_factory=IvpOptions)
    output: Output = field(default_factory=Output)

    def __post_init__(self):
        check(self)
        if self.settle >= self.t_end:
            raise ValueError(f"settle = {self.settle} s: the statistics window would be empty; "
                             f"allowed: settle < t_end = {self.t_end} s")
        if self.tool.stroke_rear >= self.free_mass.free_travel:
            raise ValueError(f"tool.stroke_rear = {self.tool.stroke_rear} m: the free mass "
                             f"would be clamped between horn and tool; allowed: < "
                             f"free_mass.free_travel = {self.free_mass.free_travel} m")
        weight = (self.body.mass + self.free_mass.mass + self.tool.mass) * self.gravity
        depth = (self.body.preload + weight) / self.rock.stiffness
        if depth > self.rock.max_penetration:
            lim = self.rock.stiffness * self.rock.max_penetration - weight
            raise ValueError(
                f"body.preload = {self.body.preload} N: pushes the tool {depth:.3g} m into the "
                f"rock (k_r = {self.rock.stiffness:g} N/m), beyond rock.max_penetration = "
                f"{self.rock.max_penetration} m; allowed: body.preload <= {lim:.4g} N")


PRESETS = {
    "fast": {"t_end": 0.3, "settle": 0.05},
    "paper": {"t_end": 2.0, "settle": 0.3},
}
