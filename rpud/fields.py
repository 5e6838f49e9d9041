"""Parameter fields: the one place where a config key's unit, bounds, source and docs are declared,
checked and turned into a dict and back (../shared/STYLE.md, "The shape of the house").

A shared leaf: it imports nothing of the project, so every stage's ``Params`` may use it without
the stages importing each other or the ``rpud`` floor above them.

- :func:`param` makes a dataclass field whose metadata is the config schema
  (``unit``, ``doc``, ``source``, ``gt``/``ge``/``lt``/``le``, ``choices``);
  the config reference and the loader read the same metadata.
- :func:`check` runs in every ``__post_init__``: finiteness, bounds and choices, with an error
  that names the key, the value and the allowed range.
- :func:`to_dict` / :func:`from_dict` are the dict round trip of (nested) params dataclasses.
"""
from __future__ import annotations

import dataclasses
import math

_BOUNDS = ("gt", "ge", "lt", "le")


def param(default=dataclasses.MISSING, unit: str = "", doc: str = "", source: str = "assumption",
          *, default_factory=dataclasses.MISSING, choices=None, **bounds):
    """A dataclass field with its schema: ``param(0.3e-3, "m", "amplitude", gt=0.0)``."""
    bad = set(bounds) - set(_BOUNDS)
    if bad:
        raise TypeError(f"param(): unknown bound(s) {sorted(bad)}; allowed: {_BOUNDS}")
    md = {"unit": unit, "doc": doc, "source": source,
          **{k: v for k, v in bounds.items() if v is not None}}
    if choices is not None:
        md["choices"] = tuple(choices)
    return dataclasses.field(default=default, default_factory=default_factory, metadata=md)


def allowed_range(md: dict) -> str:
    """'> 0 and <= 1' from gt/ge/lt/le metadata ('' when unbounded)."""
    lo = f"> {md['gt']}" if md.get("gt") is not None else (
        f">= {md['ge']}" if md.get("ge") is not None else "")
    hi = f"< {md['lt']}" if md.get("lt") is not None else (
        f"<= {md['le']}" if md.get("le") is not None else "")
    return " and ".join(s for s in (lo, hi) if s)


def check_value(key: str, value, md: dict) -> None:
    """Raise ValueError("<key> = <value> <unit>: ...; allowed: <range>") for one scalar."""
    if value is None or isinstance(value, bool):
        return
    unit = md.get("unit", "")
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{key} = {value} {unit}".rstrip()
                             + ": not a finite number; allowed: a finite number")
        ok = ((md.get("gt") is None or value > md["gt"])
              and (md.get("ge") is None or value >= md["ge"])
              and (md.get("lt") is None or value < md["lt"])
              and (md.get("le") is None or value <= md["le"]))
        if not ok:
            raise ValueError(f"{key} = {value} {unit}: out of range; allowed: "
                             f"{allowed_range(md)} {unit}".replace("  ", " ").rstrip())
    if md.get("choices") is not None and value not in md["choices"]:
        raise ValueError(f"{key} = {value!r}: unknown value; allowed: "
                         + ", ".join(map(str, md["choices"])))


def check(obj, prefix: str = "") -> None:
    """Check the bounds and choices of every scalar field of a params dataclass instance."""
    for f in dataclasses.fields(obj):
        check_value(prefix + f.name, getattr(obj, f.name), f.metadata)


def to_dict(obj) -> dict:
    """Nested dict of a params dataclass (tuples stay tuples of dicts/values)."""
    return dataclasses.asdict(obj)


def from_dict(cls, d: dict):
    """Rebuild ``cls`` from :func:`to_dict` output; missing keys take the defaults, nested
    dataclass sections are rebuilt from their own defaults' types."""
    kw = {}
    default = None
    for f in dataclasses.fields(cls):
        if f.name not in d:
            continue
        if default is None:
            default = cls()
        cur = getattr(default, f.name)
        val = d[f.name]
        if dataclasses.is_dataclass(cur) and isinstance(val, dict):
            kw[f.name] = from_dict(type(cur), val)
        else:
            kw[f.name] = val
    return cls(**kw)
