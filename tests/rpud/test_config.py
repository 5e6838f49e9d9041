"""The config machinery on toy schemas: every error names the key, the value and the range."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest

from rpud.config import ConfigError, build, defaults, describe, parse_value, resolve, set_key, split_key


@dataclass(frozen=True)
class Leaf:
    length: float = field(default=0.03, metadata={"unit": "m", "gt": 0.0, "doc": "length"})
    kind: str = field(default="metal", metadata={"choices": ["metal", "piezo"]})


@dataclass(frozen=True)
class Toy:
    """A toy stage."""
    voltage: float = field(default=200.0, metadata={"unit": "V", "gt": 0.0, "le": 5000.0,
                                                     "source": "assumption"})
    count: int = field(default=4, metadata={"ge": 1})
    flag: bool = False
    leaves: tuple[Leaf, ...] = (Leaf(), Leaf(0.05))
    leaf: Leaf = Leaf()
    optional: float | None = None

    def __post_init__(self):
        if self.count > 10 and self.voltage > 1000:
            raise ValueError(f"count = {self.count}: too many rings at {self.voltage} V; allowed: <= 10")


def test_defaults_roundtrip():
    d = defaults(Toy)
    assert d["leaves"][1]["length"] == 0.05 and "optional" not in d
    assert build(Toy, d) == Toy()


@pytest.mark.parametrize("data, words", [
    ({"voltag": 1.0}, ["voltag", "allowed keys", "voltage"]),
    ({"voltage": 0.0}, ["toy.voltage = 0.0 V", "> 0.0"]),
    ({"voltage": math.nan}, ["toy.voltage = nan", "finite"]),
    ({"voltage": "high"}, ["toy.voltage", "'high'", "number"]),
    ({"count": 2.5}, ["toy.count = 2.5", "integer"]),
    ({"flag": 1}, ["toy.flag = 1", "true or false"]),
    ({"leaves": [{"length": -1.0}]}, ["toy.leaves[0].length = -1.0 m", "> 0.0 m"]),
    ({"leaf": {"kind": "wood"}}, ["toy.leaf.kind = 'wood'", "'metal'"]),
    ({"count": 11, "voltage": 2000.0}, ["toy.count = 11", "allowed"]),
])
def test_errors_name_key_value_range(data, words):
    with pytest.raises(ConfigError) as err:
        build(Toy, data, "toy")
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_set_and_parse():
    tree = {"toy": defaults(Toy)}
    set_key(tree, "toy.leaves[1].length", parse_value("0.07"))
    set_key(tree, "toy.leaf.kind", parse_value("piezo"))   # bare word -> string
    set_key(tree, "toy.flag", parse_value("true"))
    t = build(Toy, tree["toy"], "toy")
    assert t.leaves[1].length == 0.07 and t.leaf.kind == "piezo" and t.flag is True
    assert split_key("a.b[3].c") == ["a", "b", 3, "c"]
    with pytest.raises(ConfigError, match="out of range"):
        set_key(tree, "toy.leaves[5].length", 1.0)
    with pytest.raises(ConfigError, match="malformed"):
        split_key("a..b")


def test_resolve_order_and_unknown_section(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[toy]\nvoltage = 100.0\n")
    presets = {"toy": {"fast": {"voltage": 50.0, "count": 2}}}
    cfg = resolve({"toy": Toy}, file=f, preset="fast", sets=["toy.count=3"], stage_presets=presets)
    assert cfg.toy.voltage == 100.0 and cfg.toy.count == 3  # file beats preset, --set beats file
    f.write_text("[toyy]\nvoltage = 1.0\n")
    with pytest.raises(ConfigError, match="unknown section 'toyy'"):
        resolve({"toy": Toy}, file=f)
    with pytest.raises(ConfigError, match="--set"):
        resolve({"toy": Toy}, sets=["toy.count"])
    assert cfg.hash() != resolve({"toy": Toy}).hash()
    assert resolve({"toy": Toy}).hash() == resolve({"toy": Toy}).hash()


def test_describe_lists_every_leaf_key():
    keys = {r["key"] for r in describe(Toy, "toy")}
    assert {"toy.voltage", "toy.leaves[i].length", "toy.leaf.kind", "toy.optional"} <= keys


def test_none_unsets_an_optional_key():
    t = build(Toy, {"optional": "none"}, "toy")
    assert t.optional is None
    assert build(Toy, {"optional": 2.0}, "toy").optional == 2.0


def test_result_files_are_readable_by_others(tmp_path):
    import os
    import stat

    from rpud.io import atomic_write_text
    old = os.umask(0o022)
    try:
        p = atomic_write_text(tmp_path / "x.txt", "hi")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o644
