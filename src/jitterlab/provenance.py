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

__all__ = ["ParameterRow", "resolved_parameters", "scenario_hash", "provenance_tag", "jitterlab_version"]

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
    return out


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
