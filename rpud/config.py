"""Configuration: TOML in SI units, validated against the stages' own dataclasses.

The schema is not written twice: every stage's ``Params`` frozen dataclass *is* its
schema (defaults in the field defaults; unit, doc, source and bounds in the field
``metadata``; see ``docs/architecture.md``). This module turns nested dicts (from
TOML, presets and ``--set key=value``) into those dataclasses and back, and refuses
anything it cannot place: unknown keys, wrong types, NaN/inf, out-of-range values.

Resolution order (later wins): built-in defaults -> preset -> config file -> ``--set``.
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import re
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

PRESET_NAMES = ("fast", "paper")


class ConfigError(ValueError):
    """A config value that cannot be used; the message names key, value and allowed range."""


# --------------------------------------------------------------------------- top-level sections
@dataclass(frozen=True)
class Design:
    """What is being designed (the ``design`` section)."""

    name: str = field(default="reference RPUD (DESIGN.md)", metadata={
        "doc": "design name shown on the report cover"})
    seed: int = field(default=1, metadata={
        "ge": 0, "doc": "recorded in the summary for provenance; each stochastic stage has its own "
                        "seed key (e.g. chips.seed) so studies can vary one without the others"})


@dataclass(frozen=True)
class Targets:
    """Design requirements checked in the report (the ``targets`` section). 0 disables a target."""

    f_r_hz: float = field(default=20000.0, metadata={
        "unit": "Hz", "ge": 0.0, "doc": "target working resonance f_r", "source": "DESIGN.md s9"})
    f_r_tolerance_hz: float = field(default=500.0, metadata={
        "unit": "Hz", "ge": 0.0, "doc": "allowed |f_r - target|", "source": "DESIGN.md s9"})
    energy_per_hit_min_j: float = field(default=0.0, metadata={
        "unit": "J", "ge": 0.0, "doc": "minimum energy per tool hit"})
    speed_min_rpm: float = field(default=0.0, metadata={
        "unit": "r/min", "ge": 0.0, "doc": "minimum rotor speed at the load torque"})
    k_re_min: float = field(default=0.0, metadata={
        "ge": 0.0, "le": 1.0, "doc": "minimum chip removal fraction K_re at t_end"})


@dataclass(frozen=True)
class Run:
    """How ``rpud run`` chooses the stages' settings (the ``run`` section)."""

    accuracy: float = field(default=0.0, metadata={
        "ge": 0.0, "le": 1.0,
        "doc": "0 = run the settings as configured; > 0 = before the run each stage picks the "
               "cheapest fidelity/knob setting whose estimated relative error on its key figures "
               "is within this (rpud/accuracy.py; the same as --accuracy)"})


TOP_SECTIONS: dict[str, type] = {"design": Design, "targets": Targets, "run": Run}


# --------------------------------------------------------------------------- dataclass <-> dict
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _field_default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        return f.default_factory()  # type: ignore[misc]
    return dataclasses.MISSING


def to_dict(obj: Any) -> Any:
    """Dataclass instance -> plain nested dict/list (None values dropped: TOML has no null)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            if not f.init:
                continue
            v = to_dict(getattr(obj, f.name))
            if v is not None:
                out[f.name] = v
        return out
    if isinstance(obj, dict):
        return {str(k): to_dict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalar
        return obj.item()
    return obj


def defaults(cls: type) -> dict:
    """The built-in default of a params dataclass as a nested dict."""
    return to_dict(cls())


def _fmt(value: Any) -> str:
    return repr(value) if isinstance(value, str) else str(value)


def _bounds_text(meta: dict) -> str:
    parts = []
    lo = ("> ", meta["gt"]) if "gt" in meta else ((">= ", meta["ge"]) if "ge" in meta else None)
    hi = ("< ", meta["lt"]) if "lt" in meta else (("<= ", meta["le"]) if "le" in meta else None)
    if lo:
        parts.append(f"{lo[0]}{lo[1]}")
    if hi:
        parts.append(f"{hi[0]}{hi[1]}")
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    return " and ".join(parts) + unit if parts else "any finite value"


def _check_scalar(path: str, tp: Any, value: Any, meta: dict) -> Any:
    """Coerce/validate one scalar; raise ConfigError naming key, value and allowed range."""
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path} = {_fmt(value)}: expected true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ConfigError(f"{path} = {_fmt(value)}: expected an integer; allowed: {_bounds_text(meta)}")
    elif tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path} = {_fmt(value)}: expected a number in SI units; allowed: {_bounds_text(meta)}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{path} = {value}: must be finite; allowed: {_bounds_text(meta)}")
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path} = {_fmt(value)}: expected a string")
        choices = meta.get("choices")
        if choices and value not in choices:
            raise ConfigError(f"{path} = {value!r}: not one of {', '.join(map(repr, choices))}")
        return value
    else:
        raise ConfigError(f"{path}: unsupported field type {tp!r} in the schema")
    for key, ok, word in (("gt", lambda a, b: a > b, ">"), ("ge", lambda a, b: a >= b, ">="),
                          ("lt", lambda a, b: a < b, "<"), ("le", lambda a, b: a <= b, "<=")):
        if key in meta and not ok(value, meta[key]):
            unit = f" {meta['unit']}" if meta.get("unit") else ""
            raise ConfigError(f"{path} = {value}{unit}: must be {word} {meta[key]}{unit}; "
                              f"allowed: {_bounds_text(meta)}")
    return value


def _convert(path: str, tp: Any, value: Any, meta: dict) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        non_none = [a for a in args if a is not type(None)]
        if value is None or (type(None) in args and str not in non_none
                             and isinstance(value, str) and value.lower() == "none"):
            return None  # TOML has no null: "none" unsets an optional key
        if len(non_none) == 1:
            return _convert(path, non_none[0], value, meta)
        for a in non_none:  # e.g. str | float: first that fits
            try:
                return _convert(path, a, value, meta)
            except ConfigError:
                continue
        raise ConfigError(f"{path} = {_fmt(value)}: expected one of {non_none}")
    if _is_dataclass_type(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{path} = {_fmt(value)}: expected a table of keys {list(_names(tp))}")
        return build(tp, value, path)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path} = {_fmt(value)}: expected an array")
        item_tp = args[0]
        return tuple(_convert(f"{path}[{i}]", item_tp, v, meta) for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path} = {_fmt(value)}: expected a table")
        item_tp = args[1]
        return {str(k): _convert(f"{path}.{k}", item_tp, v, meta) for k, v in value.items()}
    if tp is Any:
        return value
    return _check_scalar(path, tp, value, meta)


def _names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls) if f.init]


_KEY_IN_MSG = re.compile(r"^([A-Za-z_][\w\[\]\.]*)")


def build(cls: type, data: dict, path: str = "") -> Any:
    """Build a params dataclass from a (partial) nested dict, validating every key.

    Missing keys take the field default; unknown keys are errors listing the allowed ones;
    ``ValueError`` raised by the dataclass's own ``__post_init__`` (cross-field checks) is
    re-raised as :class:`ConfigError` with the section path prefixed to the key it names.
    """
    hints = _hints(cls)
    known = _names(cls)
    unknown = [k for k in data if k not in known]
    if unknown:
        where = path or "top level"
        raise ConfigError(f"unknown key {'.'.join(filter(None, [path, unknown[0]]))!r} in {where}; "
                          f"allowed keys: {', '.join(known)}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        sub = f"{path}.{f.name}" if path else f.name
        if f.name in data:
            kwargs[f.name] = _convert(sub, hints[f.name], data[f.name], dict(f.metadata))
        else:
            d = _field_default(f)
            if d is dataclasses.MISSING:
                raise ConfigError(f"{sub}: required key missing")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (ValueError, TypeError) as exc:
        raise ConfigError(in_section(path, str(exc))) from exc


def in_section(path: str, msg: str) -> str:
    """A stage's message about one of its keys ("d_max = ...") with the section path prefixed
    ("chips.transport.d_max = ..."); a message that names no key gets "path: " in front."""
    if not path or msg.startswith(path):
        return msg
    return f"{path}.{msg}" if _KEY_IN_MSG.match(msg) else f"{path}: {msg}"


# --------------------------------------------------------------------------- dotted keys
_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def split_key(key: str) -> list[str | int]:
    """``transducer.layers[3].length`` -> ['transducer', 'layers', 3, 'length']."""
    parts: list[str | int] = []
    pos = 0
    key = key.strip()
    for m in _TOKEN.finditer(key):
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if not parts or pos != len(key) or ".." in key:
        raise ConfigError(f"malformed key {key!r}: use dotted names, e.g. transducer.drive.voltage_amplitude")
    return parts


def parse_value(text: str) -> Any:
    """A ``--set`` value: TOML syntax (numbers, true/false, "strings", [arrays]); bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def set_key(tree: dict, key: str, value: Any) -> None:
    """Set a dotted key in a nested dict (list items by ``[i]``). The schema check comes later."""
    parts = split_key(key)
    node: Any = tree
    for i, p in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(p, int):
            if not isinstance(node, list) or p >= len(node):
                raise ConfigError(f"{key}: index [{p}] out of range "
                                  f"(the list has {len(node) if isinstance(node, list) else 0} items)")
            node = node[p]
        else:
            if not isinstance(node, dict):
                raise ConfigError(f"{key}: {p!r} is not inside a table")
            if p not in node or node[p] is None:
                node[p] = [] if isinstance(nxt, int) else {}
            node = node[p]
    last = parts[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise ConfigError(f"{key}: index [{last}] out of range")
        node[last] = value
    else:
        if not isinstance(node, dict):
            raise ConfigError(f"{key}: parent is not a table")
        node[last] = value


def get_key(tree: dict, key: str) -> Any:
    node: Any = tree
    for p in split_key(key):
        node = node[p]
    return node


def deep_merge(base: dict, over: dict) -> dict:
    """Merge ``over`` into a copy of ``base``; tables merge, everything else (arrays too) replaces."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


# --------------------------------------------------------------------------- the resolved config
@dataclass(frozen=True)
class Config:
    """A resolved, validated configuration: one params object per section."""

    sections: dict[str, Any]

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__["sections"][name]
        except KeyError:
            raise AttributeError(name) from None

    def to_dict(self) -> dict:
        return {name: to_dict(obj) for name, obj in self.sections.items()}

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    def section_hash(self, name: str) -> str:
        return digest(to_dict(self.sections[name]))

    def hash(self) -> str:
        return digest(self.to_dict())


def digest(obj: Any) -> str:
    """SHA-256 of the canonical JSON form of a nested dict."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, separators=(",", ":"),
                                     default=str).encode()).hexdigest()


def schema_classes(stage_params: dict[str, type]) -> dict[str, type]:
    return {**TOP_SECTIONS, **stage_params}


def load_toml(path: str | Path) -> dict:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config file {str(p)!r} does not exist")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML: {exc}") from exc


def preset_overrides(name: str | None, stage_presets: dict[str, dict]) -> dict:
    """Nested overrides of one preset, gathered from every stage's ``PRESETS``."""
    if name is None:
        return {}
    if name not in PRESET_NAMES:
        raise ConfigError(f"--preset {name!r}: not one of {', '.join(PRESET_NAMES)}")
    tree: dict = {}
    for stage, presets in stage_presets.items():
        for key, value in (presets or {}).get(name, {}).items():
            set_key(tree, f"{stage}.{key}", value)
    return tree


def resolve(stage_params: dict[str, type], *, file: str | Path | None = None,
            preset: str | None = None, sets: list[str] | tuple[str, ...] = (),
            stage_presets: dict[str, dict] | None = None, data: dict | None = None) -> Config:
    """Defaults -> preset -> file (or ``data``) -> ``--set``; validate; return a :class:`Config`."""
    classes = schema_classes(stage_params)
    tree = {name: defaults(cls) for name, cls in classes.items()}
    user: dict = {}
    if file is not None:
        user = load_toml(file)
    if data is not None:
        user = deep_merge(user, data)
    unknown = [k for k in user if k not in classes]
    if unknown:
        raise ConfigError(f"unknown section {unknown[0]!r}; allowed sections: {', '.join(classes)}"
                          " (a stage that is not built yet has no section)")
    tree = deep_merge(tree, preset_overrides(preset, stage_presets or {}))
    tree = deep_merge(tree, user)
    for item in sets:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected key=value, e.g. transducer.drive.voltage_amplitude=150")
        key, text = item.split("=", 1)
        parts = split_key(key)
        if parts[0] not in classes:
            raise ConfigError(f"--set {key}: unknown section {parts[0]!r}; allowed: {', '.join(classes)}")
        set_key(tree, key, parse_value(text.strip()))
    sections = {name: build(cls, tree.get(name, {}), name) for name, cls in classes.items()}
    return Config(sections=sections)


# --------------------------------------------------------------------------- reference docs
def describe(cls: type, path: str = "", defaults: Any = None) -> list[dict]:
    """Flatten a params dataclass into rows (key, type, default, unit, allowed, doc, source).
    ``defaults``: the section's default instance when it is nested in another section (the
    parent's default factory may set other values than the class's own, e.g. chips.steel)."""
    rows = []
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        key = f"{path}.{f.name}" if path else f.name
        tp = hints[f.name]
        meta = dict(f.metadata)
        default = _field_default(f) if defaults is None else getattr(defaults, f.name)
        if _is_dataclass_type(tp):
            rows.extend(describe(tp, key, default if dataclasses.is_dataclass(default) else None))
            continue
        origin = typing.get_origin(tp)
        args = typing.get_args(tp)
        if origin is tuple and args and _is_dataclass_type(args[0]):
            rows.append({"key": key, "type": f"array of tables ({args[0].__name__})",
                         "default": f"{len(default)} items", "unit": "", "allowed": "",
                         "doc": meta.get("doc", ""), "source": meta.get("source", "")})
            rows.extend(describe(args[0], f"{key}[i]"))
            continue
        if origin is dict and len(args) == 2 and _is_dataclass_type(args[1]):
            rows.append({"key": key, "type": f"table of {args[1].__name__}", "default": "",
                         "unit": "", "allowed": "", "doc": meta.get("doc", ""), "source": meta.get("source", "")})
            rows.extend(describe(args[1], f"{key}.NAME"))
            continue
        allowed = (", ".join(map(repr, meta["choices"])) if meta.get("choices")
                   else (_bounds_text(meta) if any(k in meta for k in ("gt", "ge", "lt", "le")) else ""))
        rows.append({"key": key, "type": getattr(tp, "__name__", str(tp)).replace("typing.", ""),
                     "default": to_dict(default) if default is not dataclasses.MISSING else "(required)",
                     "unit": meta.get("unit", ""), "allowed": allowed,
                     "doc": meta.get("doc", ""), "source": meta.get("source", "")})
    return rows


def assumptions(config: Config) -> list[dict]:
    """Every key whose schema says ``source = "assumption"`` with its resolved value."""
    out = []
    resolved = config.to_dict()
    for name, obj in config.sections.items():
        for row in describe(type(obj), name):
            if str(row["source"]).lower().startswith("assumption") and "[i]" not in row["key"] \
                    and ".NAME" not in row["key"]:
                try:
                    value = get_key(resolved, row["key"])
                except (KeyError, IndexError, TypeError):
                    continue
                out.append({**row, "value": value})
    return out
