"""The scenario reference is generated from the schema and must not drift from it; every key of
every table (the appendage kinds included) says what it is, and every estimate says why."""

import dataclasses
from pathlib import Path

import pytest

from jitterlab.schema_doc import reference_markdown, table_rows
from jitterlab.spacecraft import APPENDAGE_KINDS

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenario-reference.md"


def test_reference_matches_the_schema():
    assert DOC.read_text(encoding="utf-8") == reference_markdown(), (
        "docs/scenario-reference.md is stale: run python -m jitterlab.schema_doc docs/scenario-reference.md")


@pytest.mark.parametrize("kind", sorted(APPENDAGE_KINDS))
def test_appendage_kinds_are_documented_and_estimates_sourced(kind):
    import typing

    def walk(cls, seen=()):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if f.init:
                yield cls, f
            if dataclasses.is_dataclass(hints[f.name]) and hints[f.name] not in seen:
                yield from walk(hints[f.name], seen + (cls,))

    for owner, f in walk(APPENDAGE_KINDS[kind]):
        assert f.metadata.get("doc"), f"{kind}: {owner.__name__}.{f.name} has no doc"
        if f.metadata.get("estimate"):
            assert f.metadata.get("source"), f"{kind}: {owner.__name__}.{f.name} is an estimate without source"
    keys = {r[0] for r in table_rows(APPENDAGE_KINDS[kind])}
    assert "kind" in keys and "mount" in keys
    assert f"[spacecraft.appendages.NAME ({kind})]" in reference_markdown()


def test_every_boom_table_has_its_diameter_in_metres():
    from jitterlab.spacecraft import BoomConfig

    rows = {r[0]: r for r in table_rows(BoomConfig)}
    assert rows["diameter"][2] == "m" and rows["length"][2] == "m"
