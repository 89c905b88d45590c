"""The scenario reference, generated from the schema itself.

Every scenario table is a frozen dataclass whose fields carry their unit, range, default,
meaning and (for an estimate) the reasoning behind it (`jitterlab.config.param`). This module
walks those dataclasses — the tables of `jitterlab.config.SECTIONS` and the appendage kinds of
`jitterlab.spacecraft.APPENDAGE_KINDS` — and writes the reference as Markdown, so that the
reference and the schema cannot disagree (``docs/scenario-reference.md`` is this output; a test
regenerates and compares it).

Offers
------
table_rows(cls)           (key, type, unit, default, meaning, estimate source) of one dataclass
reference_markdown()      the whole reference
main()                    ``python -m jitterlab.schema_doc [PATH]``: write it (stdout by default)
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import sys
import types
import typing

__all__ = ["table_rows", "reference_markdown", "main"]


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        non_none = [a for a in args if a is not type(None)]
        return _type_name(non_none[0]) + " (optional)" if len(non_none) == 1 else "value"
    if origin is tuple:
        return f"list of {_type_name(args[0]) if args else 'values'}"
    if origin is dict:
        return f"table of named {_type_name(args[1])}"
    if dataclasses.is_dataclass(tp):
        return "table"
    return {float: "number", int: "integer", str: "text", bool: "true/false"}.get(tp, "value")


def _default(f) -> str:
    if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
        return "required"
    v = f.default if f.default is not dataclasses.MISSING else None
    if dataclasses.is_dataclass(v) or isinstance(v, types.MappingProxyType) or v is None and \
            f.default_factory is not dataclasses.MISSING:
        return "(table)"
    if v is None:
        return "unset"
    if isinstance(v, float):
        return f"{v:.6g}" if math.isfinite(v) else str(v)
    if isinstance(v, tuple):
        if len(v) > 6:
            return f"{len(v)} values"
        return "[" + ", ".join(f"{x:.6g}" if isinstance(x, float) else repr(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return str(v)


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _sub_dataclass(tp):
    """(kind, dataclass) of a field that holds tables: 'table', 'named' (dict) or 'array'."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        non_none = [a for a in args if a is not type(None)]
        return _sub_dataclass(non_none[0]) if len(non_none) == 1 else (None, None)
    if dataclasses.is_dataclass(tp):
        return "table", tp
    if origin is dict and len(args) == 2 and dataclasses.is_dataclass(args[1]):
        return "named", args[1]
    if origin is tuple and args and dataclasses.is_dataclass(args[0]):
        return "array", args[0]
    return None, None


def table_rows(cls) -> list[tuple[str, str, str, str, str, str]]:
    """The rows of one table: key, type, SI unit, default, meaning, estimate source.

    Examples
    --------
    >>> from jitterlab.orbit import AttitudeConfig
    >>> table_rows(AttitudeConfig)[0][:4]
    ('sun_angle_from_v1', 'number', 'rad', '1.5708')
    """
    hints = typing.get_type_hints(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        meta = f.metadata
        est = meta.get("source", "") if meta.get("estimate") else ""
        meaning = meta.get("doc", "")
        if meta.get("choices"):
            meaning += " (one of " + ", ".join(f'"{c}"' for c in meta["choices"] if c) + ")"
        bounds = [f"{w} {meta[k]:g}" for k, w in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤"))
                  if meta.get(k) is not None]
        if bounds:
            meaning += "; " + ", ".join(bounds)
        rows.append((f.name, _type_name(hints[f.name]), meta.get("unit") or "", _default(f), meaning,
                     ("EST: " if est and not est.startswith("EST") else "") + est))
    return rows


def _tables(cls, path: str, out: list, seen: tuple = ()):
    if cls in seen:
        return
    out.append((path, cls))
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        kind, sub = _sub_dataclass(hints[f.name])
        if kind == "table":
            _tables(sub, f"{path}.{f.name}", out, seen + (cls,))
        elif kind == "named":
            _tables(sub, f"{path}.{f.name}.NAME", out, seen + (cls,))
        elif kind == "array":
            _tables(sub, f"[{path}.{f.name}]", out, seen + (cls,))


def _section_classes():
    from jitterlab.config import SECTIONS

    for name, target in SECTIONS.items():
        mod, cls = target.split(":")
        yield name, getattr(importlib.import_module(mod), cls)


def reference_markdown() -> str:
    """The scenario reference (Markdown): every table and key with type, unit, default,
    meaning and, for an estimate, where its value comes from."""
    from jitterlab.spacecraft import APPENDAGE_KINDS

    tables: list = []
    for name, cls in _section_classes():
        _tables(cls, name, tables)
        if name == "spacecraft":
            for kind, kcls in APPENDAGE_KINDS.items():
                _tables(kcls, f"spacecraft.appendages.NAME ({kind})", tables)
    lines = [
        "# Scenario reference",
        "",
        "Generated from the schema by `python -m jitterlab.schema_doc docs/scenario-reference.md`;",
        "`tests/test_schema_doc.py` fails when this file and the schema disagree. Units are SI;",
        "in a scenario file any quantity may be given with units (`\"22 mm\"`, `\"0.074 psi\"`).",
        "*Estimate* gives, for a default that is an engineering estimate, where it comes from and",
        "what would replace it. `[[table]]` is an array of tables; `NAME` is a name of your choice.",
        "A template (`[spacecraft.templates.NAME]`) takes any keys of an appendage kind, and an",
        "appendage with `template = \"NAME\"` starts from it.",
        "",
        "Contents: " + ", ".join(f"[`[{p}]`](#{_anchor(p)})" for p, _ in tables),
        "",
    ]
    for path, cls in tables:
        lines += [f"## `[{path}]`", "", _cell((cls.__doc__ or "").strip().splitlines()[0]), "",
                  "| key | type | unit | default | meaning | estimate |", "|---|---|---|---|---|---|"]
        lines += ["| " + " | ".join(_cell(c) for c in (f"`{r[0]}`",) + r[1:]) + " |" for r in table_rows(cls)]
        lines.append("")
    return "\n".join(lines)


def _anchor(path: str) -> str:
    keep = "".join(c for c in f"[{path}]".lower() if c.isalnum() or c in " -_")
    return keep.replace(" ", "-")


def main(argv=None) -> int:
    """Write the reference to the path given (or stdout)."""
    argv = sys.argv[1:] if argv is None else argv
    text = reference_markdown()
    if argv:
        with open(argv[0], "w", encoding="utf-8") as fh:
            fh.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
