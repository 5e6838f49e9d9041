"""Schema helpers shared by the chips parameter dataclasses (field metadata = config schema,
docs/architecture.md): a field maker and the bounds/choices check run in ``__post_init__`` so
the Python API refuses bad values as the config loader does."""
from __future__ import annotations

import math
from dataclasses import field


def _f(default, unit, doc, source="assumption", **bounds):
    return field(default=default, metadata={"unit": unit, "doc": doc, "source": source, **bounds})


def _check_bounds(obj):
    """Check the numeric bounds / choices of every field of a params dataclass."""
    for name, f in obj.__dataclass_fields__.items():
        md = f.metadata
        val = getattr(obj, name)
        if "choices" in md and val not in md["choices"]:
            raise ValueError(f"{name} = {val!r}: allowed: {md['choices']}")
        if isinstance(val, bool) or not isinstance(val, (int, float)):
            continue
        unit = md.get("unit", "")
        if not math.isfinite(val):
            raise ValueError(f"{name} = {val} {unit}: must be finite")
        for key, ok, word in (("gt", lambda a, b: a > b, ">"), ("ge", lambda a, b: a >= b, ">="),
                              ("lt", lambda a, b: a < b, "<"), ("le", lambda a, b: a <= b, "<=")):
            if key in md and not ok(val, md[key]):
                raise ValueError(f"{name} = {val} {unit}: allowed: {word} {md[key]}")
