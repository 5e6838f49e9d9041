"""The chips config schema (chips/params.py): one module for every section, one chip size field
set for transport and repose, and a config reference that shows the defaults a run uses."""
import ast
import dataclasses
from pathlib import Path

import chips
from chips import params as CP
from rpud.config import describe


def test_params_imports_only_the_field_leaf_and_materials():
    tree = ast.parse(Path(CP.__file__).read_text())
    got = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            got.add(("." * node.level) + (node.module or ""))
        elif isinstance(node, ast.Import):
            got.update(a.name for a in node.names)
    assert got - {"__future__", "math", "dataclasses"} == {"rpud.fields", ".materials"}


def test_transport_and_repose_carry_one_chip_size_field_set():
    t = {f.name: f for f in dataclasses.fields(CP.Transport)}
    r = {f.name: f for f in dataclasses.fields(CP.Repose)}
    for key in ("clump_shape", "clump_spacing", "psd", "median", "sigma_ln"):
        assert dict(t[key].metadata) == dict(r[key].metadata), key
    for key in ("d_min", "d_max"):   # the same field; the sections choose the default
        md_t, md_r = dict(t[key].metadata), dict(r[key].metadata)
        assert {k: md_t[k] for k in ("unit", "gt", "le")} == {k: md_r[k] for k in ("unit", "gt",
                                                                                  "le")}


def test_config_reference_shows_the_defaults_a_run_uses():
    # a nested section's default comes from its parent (chips.steel is a Material built with
    # steel's constants), not from the nested class's own defaults (the chip's)
    rows = {r["key"]: r["default"] for r in describe(chips.Params, "chips")}
    p = chips.Params()
    for sec in ("chip", "steel", "chip_chip", "chip_steel", "chip_rock"):
        for f in dataclasses.fields(getattr(p, sec)):
            assert rows[f"chips.{sec}.{f.name}"] == getattr(getattr(p, sec), f.name)
    assert rows["chips.steel.density"] == 7850.0 and rows["chips.chip_steel.friction"] == 0.3
