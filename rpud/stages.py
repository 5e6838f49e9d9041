"""The stage registry: which stages exist, their order, and how data flows between them.

This is the one place that knows every stage. A stage package counts as built (and is
registered) when it exports ``Params``, ``solve`` and ``Result``; a stage that is not built
yet is simply absent - ``rpud run`` says which stages exist. Coupling is data: each
``adapter`` maps upstream results onto the downstream stage's own input dataclass, and only
when the downstream section asks for ``source = "coupled"``.
"""
from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Callable

import numpy as np

ORDER = ("transducer", "impact", "rotary", "chips")


@dataclass(frozen=True)
class Stage:
    name: str
    module: ModuleType
    upstream: tuple[str, ...]
    adapter: Callable[[Any, dict[str, Any]], dict[str, Any]]

    @property
    def params_cls(self) -> type:
        return self.module.Params

    @property
    def result_cls(self) -> type:
        return self.module.Result

    @property
    def presets(self) -> dict:
        return getattr(self.module, "PRESETS", {}) or {}

    def needs(self, params: Any) -> tuple[str, ...]:
        """The upstream stages this configuration actually couples to."""
        return tuple(u for u in self.upstream if _coupled(self.name, u, params))


def _source(section: Any) -> str:
    return getattr(section, "source", "prescribed") if section is not None else "prescribed"


def _coupled(stage: str, upstream: str, params: Any) -> bool:
    """Does ``stage`` take ``upstream``'s result? Only when the section holding its prescribed
    inputs says ``source = "coupled"`` (chips: only the transport scene has a tool)."""
    if stage == "impact":
        return _source(params.drive) == "coupled"
    if stage == "rotary":
        return _source(params.base) == "coupled"
    if stage == "chips":     # coupled_axial: the impact stage's axial motion, speed prescribed
        wanted = ("coupled", "coupled_axial") if upstream == "impact" else ("coupled",)
        return params.scene == "transport" and _source(params.tool) in wanted
    return False


def _f(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _impact_inputs(mod: ModuleType, params: Any, up: dict[str, Any]) -> dict[str, Any]:
    tr = up.get("transducer")
    if tr is None:
        return {}
    return {"drive": mod.HornDrive(
        frequency_hz=_f(tr.drive_frequency_hz), amplitude_m=_f(tr.tip_amplitude_m),
        phase_rad=_f(tr.tip_phase_rad), modal_mass_kg=_f(getattr(tr, "modal_mass_kg", math.nan)),
        modal_stiffness_n_per_m=_f(getattr(tr, "modal_stiffness_n_per_m", math.nan)))}


def _rotary_inputs(mod: ModuleType, params: Any, up: dict[str, Any]) -> dict[str, Any]:
    tr = up.get("transducer")
    if tr is None:
        return {}
    return {"base": mod.BaseDrive(
        frequency_hz=_f(tr.drive_frequency_hz), amplitude_m=_f(tr.rear_amplitude_m),
        phase_rad=_f(tr.rear_phase_rad), electrical_power_w=_f(getattr(tr, "power_w", math.nan)))}


def impact_to_chips_z(z_impact):
    """The impact stage's axial tool position in the chips frame: z_chips = -z_impact.

    The impact stage's axis points toward the rock (DESIGN.md s4: "+z toward the rock"), the
    chips scene's up the hole, away from the hole bottom (DESIGN.md s6: gravity along -z, the
    chips lifted up the flute). So the tool seated on the rock - the impact history's largest
    z - is the chips tool's lowest point, and a tool thrown back off the rock rises in the
    hole. The offset is free: the chips scene places the flute so that the tool's lowest
    point clears the hole bottom by ``chips.transport.clearance``."""
    return -np.asarray(z_impact, dtype=float)


def _chips_inputs(mod: ModuleType, params: Any, up: dict[str, Any]) -> dict[str, Any]:
    imp, rot = up.get("impact"), up.get("rotary")
    if imp is None and rot is None:
        return {}
    tool = params.tool
    kw: dict[str, Any] = dict(
        amplitude_m=_f(getattr(tool, "amplitude", math.nan)),
        frequency_hz=_f(getattr(tool, "frequency", math.nan)),
        speed_rpm=_f(getattr(tool, "speed_rpm", math.nan)))
    if imp is not None:
        kw.update(amplitude_m=_f(imp.tool_amplitude_m), frequency_hz=_f(imp.tool_frequency_hz))
        if getattr(tool, "motion_shape", "sinusoid") == "history":
            kw.update(t_s=imp.t_s, z_m=impact_to_chips_z(imp.z_tool_m))
    if rot is not None:
        kw.update(speed_rpm=_f(rot.speed_rpm))
    return {"motion": mod.ToolMotion(**kw)}


_WIRING: dict[str, tuple[tuple[str, ...], Callable]] = {
    "transducer": ((), lambda mod, p, up: {}),
    "impact": (("transducer",), _impact_inputs),
    "rotary": (("transducer",), _rotary_inputs),
    "chips": (("impact", "rotary"), _chips_inputs),
}


def _is_built(mod: ModuleType) -> bool:
    return all(hasattr(mod, n) for n in ("Params", "solve", "Result"))


def available() -> dict[str, Stage]:
    """The registered (built) stages, in pipeline order."""
    out: dict[str, Stage] = {}
    for name in ORDER:
        try:
            mod = importlib.import_module(name)
        except ImportError:
            continue
        if not _is_built(mod):
            continue
        upstream, fn = _WIRING[name]
        out[name] = Stage(name, mod, upstream,
                          (lambda m, f: (lambda params, up: f(m, params, up)))(mod, fn))
    return out


def params_classes(stages: dict[str, Stage]) -> dict[str, type]:
    return {name: st.params_cls for name, st in stages.items()}


def presets(stages: dict[str, Stage]) -> dict[str, dict]:
    return {name: st.presets for name, st in stages.items()}


def in_default_run(stage: Stage, params: Any) -> bool:
    """A stage runs in ``rpud run`` unless its section picks a stand-alone scene (chips benchmarks)."""
    if stage.name == "chips":
        return getattr(params, "scene", "transport") == "transport"
    return True
