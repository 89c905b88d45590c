"""Provenance of a run: the jitterlab version, the resolved scenario and its hash.

The resolved scenario is every parameter of the validated scenario (after ``extends`` and
overrides, in SI), one row per leaf of the stage dataclasses, with the unit, documentation and
provenance recorded by `jitterlab.config.param`. Its hash identifies the physical inputs of a
run: two files that spell the same values differently (``"330 nmi"`` and ``"611.16 km"``) hash
alike, any changed value changes it.

Offers
------
ParameterRow          one parameter: dotted key, SI value, unit, tag, doc, source, set by the scenario?
resolved_parameters   Scenario -> list of ParameterRow (stable order: field order of the dataclasses)
scenario_hash         Scenario -> "sha256:<hex>" of the resolved parameters
provenance_tag        param metadata -> "PUB", "EST", "FIT" or "" (no recorded provenance)
jitterlab_version     the installed version string

Tags: ``FIT`` when the source says the value was chosen to match an observation (``CHOSEN TO
MATCH`` or ``FIT:``), ``EST`` for an engineering estimate (``estimate=True`` or ``EST:``),
``PUB`` for a published value or one derived from published values (``PUB``, ``SEC``, ``DER``,
``paper``). A tag describes the parameter's documented default; a value the scenario file sets
carries its own reasoning in that file's comments (``set_by_scenario``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["ParameterRow", "resolved_parameters", "scenario_hash", "provenance_tag", "jitterlab_version",
           "comment_tags", "scenario_comment_tags"]

_NOT_PARAMETERS = {"name", "description", "source", "raw"}


def jitterlab_version() -> str:
    """The version of the jitterlab package that is running."""
    from jitterlab._version import __version__

    return __version__


def provenance_tag(meta: Mapping) -> str:
    """PUB / EST / FIT from a field's `param` metadata, "" when it records none.

    Examples
    --------
    >>> provenance_tag({"source": "EST, CHOSEN TO MATCH: the paper's 0.6 Hz", "estimate": True})
    'FIT'
    >>> provenance_tag({"source": "PUB: hst-parameters.md §2.1"}), provenance_tag({"estimate": True})
    ('PUB', 'EST')
    """
    src = str(meta.get("source") or "").strip()
    up = src.upper()
    if "CHOSEN TO MATCH" in up or up.startswith("FIT"):
        return "FIT"
    if meta.get("estimate") or up.startswith("EST"):
        return "EST"
    head = up.replace("(", " ").replace(":", " ").split()[0] if up else ""
    if head in ("PUB", "SEC", "DER", "PAPER"):
        return "PUB"
    return ""


@dataclasses.dataclass(frozen=True)
class ParameterRow:
    """One resolved scenario parameter.

    Attributes
    ----------
    key : str
        Dotted key as in the scenario file (``control.controllers.baseline.bandwidth_hz``;
        list items as ``filters[0]``).
    value : object
        The validated value in SI (float, int, bool, str, tuple or None).
    unit : str
        SI unit ("" for a dimensionless number or a non-numeric value).
    tag : str
        `provenance_tag` of the field.
    doc : str
    source : str
    set_by_scenario : bool
        True when the scenario file (or an override) gives the value, False for the default.
    """

    key: str
    value: Any
    unit: str
    tag: str
    doc: str
    source: str
    set_by_scenario: bool


def _raw_get(raw, parts):
    node = raw
    for p in parts:
        if isinstance(p, int):
            if not isinstance(node, (list, tuple)) or p >= len(node):
                return False
            node = node[p]
        else:
            if not isinstance(node, Mapping) or p not in node:
                return False
            node = node[p]
    return True


def _walk(obj, prefix: tuple, raw, out: list):
    for f in dataclasses.fields(obj):
        if not f.init:
            continue
        val = getattr(obj, f.name)
        path = prefix + (f.name,)
        if dataclasses.is_dataclass(val) and not isinstance(val, type):
            _walk(val, path, raw, out)
        elif isinstance(val, Mapping) and val and all(dataclasses.is_dataclass(v) for v in val.values()):
            for k, v in val.items():
                _walk(v, path + (str(k),), raw, out)
        elif isinstance(val, tuple) and val and all(dataclasses.is_dataclass(v) for v in val):
            for i, v in enumerate(val):
                _walk(v, path + (i,), raw, out)
        else:
            meta = f.metadata or {}
            key = ""
            for p in path:
                key += f"[{p}]" if isinstance(p, int) else (f".{p}" if key else p)
            if isinstance(val, Mapping):
                val = dict(val)
            out.append(ParameterRow(key=key, value=val, unit=str(meta.get("unit") or ""),
                                    tag=provenance_tag(meta), doc=str(meta.get("doc") or ""),
                                    source=str(meta.get("source") or ""),
                                    set_by_scenario=_raw_get(raw, path)))


def _comment_tag(comment: str) -> str:
    import re

    up = comment.strip().upper()
    if "CHOSEN TO MATCH" in up or up.startswith("FIT"):
        return "FIT"
    m = re.search(r"\b(EST|PUB|SEC|DER)\b", up)  # the first tag word ("kg m^2, SEC (§1)")
    if m is None:
        return ""
    return "EST" if m.group(1) == "EST" else "PUB"


def _split_key(text: str) -> list[str]:
    """Dotted TOML key -> parts (quoted parts kept whole: ``a."+V2".b``)."""
    parts, cur, quote = [], "", None
    for ch in text.strip():
        if quote:
            if ch == quote:
                quote = None
            else:
                cur += ch
        elif ch in "\"'":
            quote = ch
        elif ch == ".":
            parts.append(cur.strip())
            cur = ""
        else:
            cur += ch
    parts.append(cur.strip())
    return parts


def comment_tags(text: str) -> dict[str, tuple[str, str]]:
    """``{dotted key: (tag, comment)}`` of a scenario file's ``key = value  # TAG: reasoning``
    lines: the provenance the built-in scenarios (and a careful user's) write beside each value.

    Tags as `provenance_tag`: FIT (``CHOSEN TO MATCH``), EST, PUB (``PUB``, ``SEC``, ``DER``).
    Arrays of tables (``[[...]]``) and values without a tagged comment are left out; the file is
    read as text, never executed.

    Examples
    --------
    >>> comment_tags('[orbit]\\naltitude = "330 nmi"   # PUB: the paper\\nalbedo = 0.3  # EST: typical')
    {'orbit.altitude': ('PUB', 'PUB: the paper'), 'orbit.albedo': ('EST', 'EST: typical')}
    """
    out: dict[str, tuple[str, str]] = {}
    table: list[str] | None = []
    for line in text.splitlines()[:100_000]:
        st = line.strip()
        if not st or st.startswith("#"):
            continue
        if st.startswith("[["):
            table = None
            continue
        if st.startswith("["):
            table = _split_key(st.strip("[] ").split("]")[0])
            continue
        if table is None or "=" not in st:
            continue
        key, rest = st.split("=", 1)
        # the comment starts at the first '#' outside a string
        quote, cut = None, None
        for i, ch in enumerate(rest):
            if quote:
                if ch == quote:
                    quote = None
            elif ch in "\"'":
                quote = ch
            elif ch == "#":
                cut = i
                break
        if cut is None:
            continue
        comment = rest[cut + 1:].strip()
        tag = _comment_tag(comment)
        if tag:
            out[".".join(table + _split_key(key))] = (tag, comment[:500])
    return out


def _scenario_texts(source: str, depth: int = 0) -> list[str]:
    """The texts of a scenario file and of those it extends, base first."""
    import importlib.resources
    import tomllib
    from pathlib import Path

    if depth > 16:
        return []
    try:
        if source.startswith("builtin:"):
            text = (importlib.resources.files("jitterlab") / "scenarios" / f"{source[8:]}.toml").read_text("utf-8")
            base = None
        else:
            text = Path(source).read_text("utf-8")
            base = Path(source).parent
        parent = tomllib.loads(text).get("extends")
    except (OSError, ValueError):
        return []
    if not isinstance(parent, str):
        return [text]
    if parent.endswith(".toml"):
        ref = str(base / parent) if base is not None and not Path(parent).is_absolute() else parent
    else:
        ref = f"builtin:{parent}"
    return _scenario_texts(ref, depth + 1) + [text]


def scenario_comment_tags(scenario) -> dict[str, tuple[str, str]]:
    """`comment_tags` of a scenario and the files it extends, keyed as the resolved scenario:
    a template's comments apply to every appendage made from it (an appendage's own win)."""
    from jitterlab.config import _read_raw

    tags: dict[str, tuple[str, str]] = {}
    for text in _scenario_texts(str(getattr(scenario, "source", ""))):
        tags.update(comment_tags(text))
    try:
        raw, _ = _read_raw(scenario.source[8:] if scenario.source.startswith("builtin:") else scenario.source)
    except Exception:  # a scenario built in memory: no files to read
        return tags
    apps = (raw.get("spacecraft") or {}).get("appendages") or {}
    out = dict(tags)
    for name, table in apps.items():
        t = table.get("template") if isinstance(table, Mapping) else None
        if not isinstance(t, str):
            continue
        pre = f"spacecraft.templates.{t}."
        for k, v in tags.items():
            if k.startswith(pre):
                out.setdefault(f"spacecraft.appendages.{name}.{k[len(pre):]}", v)
    return out


def resolved_parameters(scenario) -> list[ParameterRow]:
    """Every parameter of the validated scenario, in the order of its dataclass fields.

    Examples
    --------
    >>> from jitterlab.config import load_scenario
    >>> rows = {r.key: r for r in resolved_parameters(load_scenario("hst-1990"))}
    >>> r = rows["control.sample_rate_hz"]
    >>> r.value, r.unit, r.tag
    (40.0, 'Hz', 'PUB')
    """
    raw = getattr(scenario, "raw", {}) or {}
    out: list[ParameterRow] = []
    for f in dataclasses.fields(scenario):
        if f.name in _NOT_PARAMETERS:
            continue
        val = getattr(scenario, f.name)
        if dataclasses.is_dataclass(val) and not isinstance(val, type):
            _walk(val, (f.name,), raw, out)
    # a value the scenario file sets carries its provenance in that file's comment
    tags = scenario_comment_tags(scenario) if out else {}
    return [dataclasses.replace(r, tag=tags[r.key][0], source=tags[r.key][1])
            if r.set_by_scenario and r.key in tags else r for r in out]


def _canonical(v):
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return [_canonical(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _canonical(x) for k, x in sorted(v.items(), key=lambda kv: str(kv[0]))}
    return v


def scenario_hash(scenario) -> str:
    """``"sha256:<hex>"`` of the resolved parameters (keys and SI values; not name or text).

    Examples
    --------
    >>> from jitterlab.config import load_scenario
    >>> a = scenario_hash(load_scenario("hst-1990"))
    >>> a == scenario_hash(load_scenario("hst-1990", {"orbit.altitude": "330 nmi"}))
    True
    >>> a == scenario_hash(load_scenario("hst-1990", {"orbit.beta": "10 deg"}))
    False
    """
    doc = [[r.key, _canonical(r.value)] for r in resolved_parameters(scenario)]
    text = json.dumps(doc, separators=(",", ":"), ensure_ascii=True)
    return "sha256:" + hashlib.sha256(text.encode("ascii")).hexdigest()
