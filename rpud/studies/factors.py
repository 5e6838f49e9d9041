"""The ONE table that maps study factors to config keys and levels (DESIGN.md s7).

Every study (motions, sweep, taguchi) takes its config keys and levels from here, so when
the chips transport scene (issue 7) settles its key names only this file changes.

The key names below are **provisional** until the transport scene lands:

==========  ===========================  =====================  ==================  =========
factor      config key                   Taguchi levels (3)     sweep levels        reference
==========  ===========================  =====================  ==================  =========
amplitude   chips.tool.amplitude         0, 0.3e-3, 0.6e-3 m    0, 0.3e-3, 0.6e-3   0.3e-3 m
frequency   chips.tool.frequency         0, 50, 100 Hz          0, 50, 100          50 Hz
speed       chips.tool.speed_rpm         0, 120, 240 r/min      0, 80, 160, 240     120 r/min
gravity     chips.gravity                0, 1.63, 3.26 m/s^2    0, 1.63, 3.26       1.63 m/s^2
lift_angle  chips.auger.lift_angle_deg   15, 20, 25 deg         15, 20, 25          20 deg
==========  ===========================  =====================  ==================  =========

Studies run ``chips.scene = "transport"`` with one numba thread per case
(``chips.threads = 1``) and prescribe the tool motion (``chips.tool.source = "prescribed"``):
the factor values are the tool's motion, not whatever the upstream stages would deliver. The reference point
(DESIGN.md s6 "Reference auger") is applied explicitly under every case (above the chips
defaults and the preset, below the config file and ``--set``), so a study does not depend on
the chips defaults, and ``--set chips.gravity=3.26`` moves the reference of a sweep.
"""
from __future__ import annotations

from dataclasses import dataclass

#: overrides every study case carries: the transport scene, the motion prescribed (not
#: coupled), one numba thread per case (parallelism is over cases; the executors also cap
#: NUMBA_NUM_THREADS=1 per worker, so a case asking for more threads would fail there)
PRESCRIBED: dict[str, object] = {"chips.scene": "transport", "chips.tool.source": "prescribed",
                                 "chips.threads": 1}

#: config key of the packing seed (provisional, like the factor keys)
SEED_KEY = "chips.seed"

#: the chips summary keys the production runner reads (chips Result.summary())
K_RE_FINAL_KEY = "K_re_final"
K_RE_CURVE_KEY = "K_re_t"          # {"t_s": [...], "value": [...]}


@dataclass(frozen=True)
class Factor:
    name: str
    key: str
    unit: str
    taguchi: tuple[float, float, float]
    sweep: tuple[float, ...]
    reference: float
    label: str

    def fmt(self, value: float) -> str:
        """Human-readable level (mm for amplitude, SI otherwise)."""
        if self.name == "amplitude":
            return f"{value * 1e3:g} mm"
        return f"{value:g} {self.unit}"


FACTORS: dict[str, Factor] = {f.name: f for f in (
    Factor("amplitude", "chips.tool.amplitude", "m", (0.0, 0.3e-3, 0.6e-3),
           (0.0, 0.3e-3, 0.6e-3), 0.3e-3, "impact amplitude"),
    Factor("frequency", "chips.tool.frequency", "Hz", (0.0, 50.0, 100.0),
           (0.0, 50.0, 100.0), 50.0, "impact frequency"),
    Factor("speed", "chips.tool.speed_rpm", "r/min", (0.0, 120.0, 240.0),
           (0.0, 80.0, 160.0, 240.0), 120.0, "rotary speed"),
    Factor("gravity", "chips.gravity", "m/s^2", (0.0, 1.63, 3.26),
           (0.0, 1.63, 3.26), 1.63, "gravity"),
    Factor("lift_angle", "chips.auger.lift_angle_deg", "deg", (15.0, 20.0, 25.0),
           (15.0, 20.0, 25.0), 20.0, "flight lift angle"),
)}

#: Taguchi order: factor letter A..E -> factor name (see design.COLUMNS for the columns)
TAGUCHI_ORDER = ("amplitude", "frequency", "speed", "gravity", "lift_angle")

#: the motions study: which factors are zeroed for each motion
MOTIONS: dict[str, dict[str, float]] = {
    "rotary+impact": {},
    "impact only": {"speed": 0.0},
    "rotary only": {"amplitude": 0.0},
}


def reference_overrides() -> dict[str, object]:
    """Dotted keys of the study reference point (DESIGN.md s6), one per factor.

    The runner applies these *below* the user's config file and ``--set`` (so ``--set`` moves
    the reference point of a sweep or of the motions study) and below each case's own factor
    values.
    """
    return {f.key: f.reference for f in FACTORS.values()}


def factor_overrides(values: dict[str, float]) -> dict[str, object]:
    """A case's own overrides: :data:`PRESCRIBED` plus {factor name or dotted key: value}."""
    out: dict[str, object] = dict(PRESCRIBED)
    for name, v in values.items():
        out[key_of(name)] = v
    return out


def key_of(name: str) -> str:
    """A factor name from :data:`FACTORS`, or any dotted config key (``chips.x.y``)."""
    if name in FACTORS:
        return FACTORS[name].key
    if "." in name:
        return name
    raise ValueError(f"--factor {name!r}: not a known factor ({', '.join(FACTORS)}) "
                     "and not a dotted config key such as chips.tool.amplitude")


def parse_factor_arg(text: str) -> tuple[str, tuple[float, ...]]:
    """``speed=0,80,160,240`` -> ("speed", (0.0, 80.0, 160.0, 240.0)); ValueError naming the flag."""
    if "=" not in text:
        raise ValueError(f"--factor {text!r}: expected name=level,level,... e.g. speed=0,80,160,240")
    name, levels = text.split("=", 1)
    name = name.strip()
    key_of(name)
    try:
        vals = tuple(float(x) for x in levels.replace(" ", "").strip("[]").split(",") if x != "")
    except ValueError:
        raise ValueError(f"--factor {text!r}: levels must be numbers separated by commas "
                         "(SI units, e.g. amplitude=0,0.3e-3,0.6e-3)") from None
    if not vals:
        raise ValueError(f"--factor {text!r}: give at least one level")
    return name, vals
