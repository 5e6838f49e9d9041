"""docs/config_reference.md is generated from the schema (the stages' Params dataclasses) and
must not drift: regenerate it in memory and compare with the committed file.

If this fails after a schema change, regenerate the file:  rpud config reference > docs/config_reference.md
"""
from __future__ import annotations

import difflib
from pathlib import Path

import rpud.cli
import rpud.stages

REFERENCE = Path(__file__).resolve().parents[2] / "docs" / "config_reference.md"


def _generated() -> str:
    # `rpud config reference` prints the markdown with print(): one trailing newline
    return rpud.cli.reference_markdown(rpud.stages.available()) + "\n"


def test_config_reference_is_generated_from_the_current_schema():
    committed = REFERENCE.read_text()
    fresh = _generated()
    if committed != fresh:
        diff = "".join(list(difflib.unified_diff(committed.splitlines(True), fresh.splitlines(True),
                                                 "committed", "generated", n=1))[:40])
        raise AssertionError("docs/config_reference.md is out of date; regenerate it with "
                             "`rpud config reference > docs/config_reference.md`\n" + diff)


def test_generator_is_deterministic():
    assert _generated() == _generated()


def test_reference_lists_every_built_stage_section():
    text = REFERENCE.read_text()
    for name in ("design", "targets", *rpud.stages.available()):
        assert f"## `{name}`" in text
