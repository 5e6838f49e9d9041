"""The one npz convention of every stage ``Result`` (``numpy.load`` opens each file as is).

- one array per dataclass field, named after the field;
- a ``dict`` field of arrays is stored as ``<field>/<key>`` entries;
- a ``tuple`` field (warnings, labels) as an array of str;
- scalars (float, int, complex, str, bool) as 0-d arrays, read back as Python scalars unless the
  field is annotated as an array;
- written atomically (temp file in the same folder, fsync, rename): a half-written file never
  stands under the final name (rpud.io).

A shared leaf: it imports nothing of the stages.
"""
from __future__ import annotations

import dataclasses
import io
from pathlib import Path

import numpy as np

from .io import atomic_write_bytes


def _kind(f: dataclasses.Field) -> str:
    t = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    t = t.replace("typing.", "")
    for k in ("dict", "tuple", "ndarray"):
        if t.startswith(k) or t.startswith(f"np.{k}") or t.startswith(f"numpy.{k}"):
            return k
    return "scalar"


def save(obj, path) -> Path:
    """Write the fields of a result dataclass to ``path`` (atomic)."""
    path = Path(path)
    data = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, dict):
            for k, a in v.items():
                data[f"{f.name}/{k}"] = np.asarray(a)
        elif isinstance(v, (tuple, list)) and all(isinstance(s, str) for s in v):
            data[f.name] = np.array(list(v), dtype=str)
        else:
            data[f.name] = np.asarray(v)
    buf = io.BytesIO()
    np.savez(buf, **data)
    return atomic_write_bytes(path, buf.getvalue())


def load(cls, path):
    """Rebuild a result dataclass from :func:`save` output; fields absent in the file keep
    their defaults (files written before a field was added)."""
    kw = {}
    with np.load(Path(path), allow_pickle=False) as z:
        names = set(z.files)
        for f in dataclasses.fields(cls):
            kind = _kind(f)
            if kind == "dict":
                pre = f.name + "/"
                kw[f.name] = {n[len(pre):]: z[n] for n in z.files if n.startswith(pre)}
                continue
            if f.name not in names:
                continue
            a = z[f.name]
            if kind == "tuple":
                a = np.atleast_1d(a)
                kw[f.name] = (tuple(str(s) for s in a) if a.dtype.kind in "US"
                              else tuple(a.tolist()))
            elif kind == "ndarray" or a.ndim > 0:
                kw[f.name] = a
            else:
                kw[f.name] = a.item()
    return cls(**kw)
