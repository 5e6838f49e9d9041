"""The shared parameter-field leaf and the npz convention (rpud.fields, rpud.npz)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rpud import fields as F
from rpud import npz


@dataclasses.dataclass(frozen=True)
class _Inner:
    length: float = F.param(0.01, "m", "a length", gt=0.0, le=1.0)
    kind: str = F.param("a", "", "a kind", choices=("a", "b"))

    def __post_init__(self):
        F.check(self, "inner.")


@dataclasses.dataclass(frozen=True)
class _Outer:
    inner: _Inner = dataclasses.field(default_factory=_Inner)
    count: int = F.param(3, "", "a count", ge=1)

    def __post_init__(self):
        F.check(self)


@pytest.mark.parametrize("kw, words", [
    ({"length": -0.01}, ["inner.length = -0.01 m", "allowed: > 0.0 and <= 1.0 m"]),
    ({"length": 2.0}, ["inner.length = 2.0 m", "<= 1.0"]),
    ({"length": float("nan")}, ["inner.length = nan m", "finite"]),
    ({"kind": "c"}, ["inner.kind = 'c'", "allowed: a, b"]),
])
def test_check_names_key_value_and_range(kw, words):
    with pytest.raises(ValueError) as e:
        _Inner(**kw)
    for w in words:
        assert w in str(e.value)


def test_bounds_are_inclusive_or_strict_as_declared():
    _Inner(length=1.0)                       # le: the bound itself is allowed
    with pytest.raises(ValueError):
        _Inner(length=0.0)                   # gt: the bound itself is refused
    with pytest.raises(ValueError, match="count = 0"):
        _Outer(count=0)


def test_unknown_bound_keyword_is_refused():
    with pytest.raises(TypeError, match="unknown bound"):
        F.param(1.0, "m", "x", gte=0.0)


def test_dict_round_trip_nested():
    p = _Outer(inner=_Inner(length=0.5, kind="b"), count=7)
    d = F.to_dict(p)
    assert d == {"inner": {"length": 0.5, "kind": "b"}, "count": 7}
    assert F.from_dict(_Outer, d) == p
    assert F.from_dict(_Outer, {"count": 2}) == _Outer(count=2)


@dataclasses.dataclass(frozen=True)
class _Res:
    x: np.ndarray
    f: float
    n: int
    c: complex
    name: str
    warnings: tuple = ()
    extra: dict = dataclasses.field(default_factory=dict)
    late: float = 1.5


def test_npz_round_trip(tmp_path):
    r = _Res(x=np.arange(4.0), f=2.5, n=3, c=1 + 2j, name="ok", warnings=("w1", "w2"),
             extra={"u": np.ones(3)})
    path = npz.save(r, tmp_path / "r.npz")
    back = npz.load(_Res, path)
    np.testing.assert_array_equal(back.x, r.x)
    assert (back.f, back.n, back.c, back.name, back.warnings) == (2.5, 3, 1 + 2j, "ok",
                                                                   ("w1", "w2"))
    assert type(back.f) is float and type(back.n) is int
    np.testing.assert_array_equal(back.extra["u"], np.ones(3))
    with np.load(path) as z:                 # plain numpy opens it: one entry per field
        assert "extra/u" in z.files and "x" in z.files
    assert not list(tmp_path.glob("*.tmp"))  # no temp file left beside it
    empty = npz.load(_Res, npz.save(_Res(np.zeros(0), 0.0, 0, 0j, ""), tmp_path / "e.npz"))
    assert empty.warnings == () and empty.extra == {}
