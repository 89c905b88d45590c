"""Scenario configuration: TOML -> frozen, validated dataclasses in SI.

A scenario is a TOML file with a few top-level keys (``name``, ``description``, optionally
``extends`` naming another scenario to start from) and one table per stage of the chain
(``[orbit]``, ``[thermal]``, ``[structure]``, ``[loads]``, ``[control]``, ``[pointing]``,
``[telemetry]``). Each stage declares its table as a frozen dataclass in its own module, with
fields made by `param`, which records the SI unit, the allowed range and the documentation.
`parse_section` validates a table against such a dataclass generically:

- unknown keys are errors that list the allowed ones;
- any quantity may be a plain number (SI) or a string with units, converted by pint here only;
- wrong dimensions and out-of-range values are errors naming the file, table and key.

Offers
------
param(default, unit=..., gt/ge/lt/le=..., choices=..., doc=..., source=...)  a validated field
parse_section(cls, table, where)        validate one table into a dataclass instance
Scenario                                the whole scenario: one field per stage
load_scenario(name_or_path, overrides)  built-in name or a user's TOML path -> Scenario
read_named_toml(...)                    read a built-in-or-path TOML document (scenarios, catalogs)
builtin_scenarios()                     names and one-line descriptions of the built-ins
SECTIONS                                table name -> "module:Class" of its dataclass

Scenario inheritance
--------------------
``extends = "hst-1990"`` deep-merges this file's tables over the named scenario's (tables merge
key by key; arrays and values replace). Parameter sweeps use the same mechanism through
``overrides={"orbit.beta": "10 deg"}``.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib
import importlib.resources
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from jitterlab.errors import InputError
from jitterlab.units import to_si, to_si_array

__all__ = [
    "param",
    "parse_section",
    "Scenario",
    "load_scenario",
    "builtin_scenarios",
    "SECTIONS",
    "apply_overrides",
    "read_named_toml",
    "MOVED_KEYS",
    "scenario_from_raw",
    "resolved_document",
]

#: Table name -> "module:Class" of the dataclass that validates it. A stage adds its entry here
#: when it lands; a table whose module is not importable is reported as unsupported.
SECTIONS: dict[str, str] = {
    "spacecraft": "jitterlab.spacecraft:SpacecraftConfig",
    "orbit": "jitterlab.orbit:OrbitConfig",
    "attitude": "jitterlab.orbit:AttitudeConfig",
    "thermal": "jitterlab.thermal.config:ThermalSettings",
    "structure": "jitterlab.structure.config:StructureConfig",
    "loads": "jitterlab.loads.config:LoadsSettings",
    "control": "jitterlab.control.config:ControlConfig",
    "pointing": "jitterlab.pointing:PointingConfig",
    "telemetry": "jitterlab.telemetry.config:TelemetryConfig",
    "references": "jitterlab.checks:ReferencesConfig",
    "diagnosis": "jitterlab.diagnose.catalog:DiagnosisConfig",
}

#: Keys of the stage tables that describe the spacecraft itself: each is entered once, in
#: ``[spacecraft]`` (or ``[attitude]``), and a scenario that also enters it here is refused with
#: both names.
MOVED_KEYS: dict[str, str] = {
    **{f"structure.{k}": v for k, v in {
        "telescope_mass": "spacecraft.bus.mass", "telescope_inertia": "spacecraft.bus.inertia",
        "mass_properties_include_arrays": "spacecraft.bus.include_appendages",
        "array_rotation": "attitude.sun_angle_from_v1 (the arrays track the Sun) or "
                          "spacecraft.appendages.NAME.fixed_normal",
        "attach_radius": "spacecraft.appendages.NAME.mount", "attach_v1": "spacecraft.appendages.NAME.mount",
        "mast_length": "spacecraft.appendages.NAME.mast_length",
        "mast_bending_stiffness": "spacecraft.appendages.NAME.mast_bending_stiffness",
        "mast_mass": "spacecraft.appendages.NAME.mast_mass", "wing_mass": "spacecraft.appendages.NAME.mass",
        "drum_length": "spacecraft.appendages.NAME.drum.length",
        "drum_bending_stiffness": "spacecraft.appendages.NAME.drum.bending_stiffness",
        "actuator_mass": "spacecraft.appendages.NAME.drum.actuator_mass",
        "boom_offset": "spacecraft.appendages.NAME.boom_offset",
        "blanket_length": "spacecraft.appendages.NAME.boom.length",
        "blanket_areal_mass": "spacecraft.appendages.NAME.blanket.areal_mass",
        "blanket_tension": "spacecraft.appendages.NAME.blanket.tension",
        "blanket_axial_stiffness": "spacecraft.appendages.NAME.blanket.axial_stiffness",
        "blanket_shear_stiffness": "spacecraft.appendages.NAME.blanket.shear_stiffness",
        "n_strips": "spacecraft.appendages.NAME.blanket.n_strips",
        "boom_diameter": "spacecraft.appendages.NAME.boom.diameter",
        "boom_wall": "spacecraft.appendages.NAME.boom.outer.thickness / boom.inner.thickness",
        "boom_modulus": "spacecraft.materials.NAME.youngs_modulus",
        "boom_shear_modulus": "spacecraft.materials.NAME.shear_modulus",
        "boom_density": "spacecraft.materials.NAME.density",
        "boom_torsion_factor": "spacecraft.appendages.NAME.boom.torsion_factor",
        "spreader_bar_mass": "spacecraft.appendages.NAME.spreader_bar_mass",
        "spreader_bar_bending_stiffness": "spacecraft.appendages.NAME.spreader_bar_bending_stiffness",
        "wing_stiffness_scale": "spacecraft.appendages.NAME.stiffness_factor",
        "damping_ratio": "spacecraft.appendages.NAME.damping_ratio"}.items()},
    **{f"thermal.{k}": v for k, v in {
        "diameter": "spacecraft.appendages.NAME.boom.diameter", "outer": "spacecraft.appendages.NAME.boom.outer",
        "inner": "spacecraft.appendages.NAME.boom.inner", "contact": "spacecraft.appendages.NAME.boom.contact",
        "shield": "spacecraft.appendages.NAME.boom.shield", "surfaces": "spacecraft.surfaces",
        "density": "spacecraft.materials.NAME.density",
        "boom_axis": "spacecraft.appendages.NAME (the boom axis follows from the wing's frame)"}.items()},
    **{f"loads.{k}": v for k, v in {
        "boom_modulus": "spacecraft.materials.NAME.youngs_modulus",
        "boom_expansion": "spacecraft.materials.NAME.expansion",
        "boom_length": "spacecraft.appendages.NAME.boom.length",
        "section_radius": "spacecraft.appendages.NAME.boom.diameter",
        "section_wall": "spacecraft.appendages.NAME.boom.outer.thickness",
        "seams_away_blanket": "spacecraft.appendages.NAME.seams_away_blanket",
        "bowed_boom": "spacecraft.appendages.NAME.bowed_boom",
        "bow_tip_deflection": "spacecraft.appendages.NAME.bow_tip_deflection",
        "tension_offset": "spacecraft.appendages.NAME.boom_offset",
        "blanket_length": "spacecraft.appendages.NAME.boom.length",
        "blanket_expansion": "spacecraft.appendages.NAME.blanket.expansion",
        "blanket_absorptance": "spacecraft.appendages.NAME.blanket.absorptance",
        "blanket_emittance": "spacecraft.appendages.NAME.blanket.emittance",
        "blanket_heat_capacity": "spacecraft.appendages.NAME.blanket.specific_heat",
        "boom_absorptance": "spacecraft.surfaces (the boom's outer.outside finish)",
        "boom_emittance": "spacecraft.surfaces (the boom's outer.outside finish)",
        "boom_heat_capacity": "spacecraft.materials.NAME.specific_heat",
        "drum": "spacecraft.appendages.NAME.drum", "compensator": "spacecraft.appendages.NAME.compensator"}.items()},
    "orbit.sun_angle_from_v3": "attitude.sun_angle_from_v1",
    "orbit.roll_about_sun": "attitude.roll_about_sun",
}

_TOP_LEVEL_KEYS = {"name", "description", "extends"}


def param(
    default: Any = dataclasses.MISSING,
    *,
    unit: str | None = None,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple | None = None,
    doc: str = "",
    source: str = "",
    estimate: bool = False,
):
    """A dataclass field with the metadata `parse_section` validates against.

    Parameters
    ----------
    default : object
        Default value, in SI (tuples for sequences). Omit for a required key.
    unit : str, optional
        SI unit of a float or tuple-of-float field ("m", "rad", "W/(m**2*K)"). Users may write
        any compatible unit as a string; a plain number means this unit. ``None`` means a
        dimensionless number (or a non-numeric field).
    gt, ge, lt, le : float, optional
        Allowed range, in SI, checked after conversion (for tuples, on every element).
    choices : tuple, optional
        Allowed values of a string field.
    doc : str
        What the parameter is.
    source : str
        Where the default comes from (a reference, or the reasoning of an estimate).
    estimate : bool
        True when the default is an engineering estimate (EST in hst-parameters.md).
    """
    meta = {
        "unit": unit,
        "gt": gt,
        "ge": ge,
        "lt": lt,
        "le": le,
        "choices": choices,
        "doc": doc,
        "source": source,
        "estimate": estimate,
    }
    if isinstance(default, (list, dict)):
        raise TypeError("use a tuple or default_factory-free immutable default")
    return dataclasses.field(default=default, metadata=meta)


def _origin_args(tp):
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        non_none = [a for a in args if a is not type(None)]
        if len(non_none) == 1:
            return _origin_args(non_none[0])
    return origin, args, tp


def _check_range(val, meta, what):
    unit = meta.get("unit") or ""
    u = f" {unit}" if unit else ""
    arr = np.atleast_1d(np.asarray(val, dtype=float))
    for bound, op, word in (
        ("gt", np.greater, ">"),
        ("ge", np.greater_equal, ">="),
        ("lt", np.less, "<"),
        ("le", np.less_equal, "<="),
    ):
        b = meta.get(bound)
        if b is not None and not np.all(op(arr, b)):
            bad = arr[~op(arr, b)][0]
            raise InputError(f"{what}: expected a value {word} {b:g}{u}, got {bad:g}{u}")


def _convert(value, tp, meta, what):
    origin, args, tp = _origin_args(tp)
    unit = meta.get("unit")
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise InputError(f"{what}: expected a table, got {value!r}")
        return parse_section(tp, value, what)
    if origin is dict:
        if not isinstance(value, Mapping):
            raise InputError(f"{what}: expected a table of named entries, got {value!r}")
        vtp = args[1] if len(args) == 2 else Any
        return types.MappingProxyType(
            {str(k): _convert(v, vtp, meta, f"{what}.{k}") for k, v in value.items()}
        )
    if origin is tuple:
        item_tp = args[0] if args else Any
        if not isinstance(value, (list, tuple)):
            raise InputError(f"{what}: expected a list, got {value!r}")
        if dataclasses.is_dataclass(item_tp):
            return tuple(_convert(v, item_tp, meta, f"{what}[{i}]") for i, v in enumerate(value))
        if item_tp is str:
            out = []
            for i, v in enumerate(value):
                if not isinstance(v, str):
                    raise InputError(f"{what}[{i}]: expected a string, got {v!r}")
                out.append(v)
            return tuple(out)
        if item_tp is int:
            return tuple(_convert(v, int, meta, f"{what}[{i}]") for i, v in enumerate(value))
        arr = to_si_array(list(value), unit or "", what)
        _check_range(arr, meta, what)
        return tuple(float(x) for x in arr)
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(f"{what}: expected true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{what}: expected an integer, got {value!r}")
        _check_range(value, meta, what)
        return value
    if tp is float:
        out = to_si(value, unit or "", what)
        _check_range(out, meta, what)
        return out
    if tp is str:
        if not isinstance(value, str):
            raise InputError(f"{what}: expected a string, got {value!r}")
        choices = meta.get("choices")
        if choices and value not in choices:
            raise InputError(f"{what}: expected one of {', '.join(map(repr, choices))}, got {value!r}")
        return value
    return value


def parse_section(cls, table: Mapping, where: str):
    """Validate one TOML table into an instance of the frozen dataclass `cls`.

    Parameters
    ----------
    cls : type
        A dataclass whose fields were made with `param`.
    table : Mapping
        The TOML table.
    where : str
        Location prefix for messages, e.g. ``"my.toml: [orbit]"``.

    Raises
    ------
    InputError
        Unknown key, missing required key, wrong type or dimension, value out of range, or a
        cross-field check of the dataclass (its ``__post_init__`` raising `InputError`).
    """
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: expected a table, got {table!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in table if k not in fields]
    if unknown:
        raise InputError(
            f"{where}: unknown key {unknown[0]!r}; allowed keys: {', '.join(sorted(fields))}"
        )
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, f in fields.items():
        what = f"{where} {name}"
        if name in table:
            kwargs[name] = _convert(table[name], hints[name], f.metadata, what)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise InputError(f"{what}: required key is missing")
    try:
        return cls(**kwargs)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


#: Bounds on a TOML document a user gives (scenario, catalog, sweep spec): its size in bytes,
#: how deeply its tables and arrays nest, and how many files an ``extends`` chain may read.
#: A scenario nests 4 levels (spacecraft.appendages.NAME.boom); 32 leaves room for any real
#: document and keeps every recursive walk of it far from Python's recursion limit.
MAX_TOML_BYTES = 4 << 20
MAX_TOML_DEPTH = 32
MAX_EXTENDS = 16


def toml_depth(obj, _level: int = 0) -> int:
    """Nesting depth of a parsed TOML value (a scalar is 0), walking no deeper than needed.

    Examples
    --------
    >>> toml_depth({"a": {"b": [1, [2]]}})
    4
    """
    if _level > MAX_TOML_DEPTH:
        return _level
    if isinstance(obj, Mapping):
        return 1 + max((toml_depth(v, _level + 1) for v in obj.values()), default=0)
    if isinstance(obj, list):
        return 1 + max((toml_depth(v, _level + 1) for v in obj), default=0)
    return 0


def loads_toml(text: str, source: str) -> dict:
    """Parse a user's TOML text, refusing documents too large or too deeply nested.

    Raises
    ------
    InputError
        Naming `source`: invalid TOML, more than `MAX_TOML_BYTES`, nesting deeper than
        `MAX_TOML_DEPTH`.
    """
    if len(text) > MAX_TOML_BYTES:
        raise InputError(f"{source}: {len(text):,} characters; a TOML document may have at most {MAX_TOML_BYTES:,}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: not valid TOML ({str(exc)[:200]})") from None
    except RecursionError:  # tomllib recurses once per nested array/inline table
        raise InputError(f"{source}: tables or arrays nested too deeply (at most {MAX_TOML_DEPTH} levels)") from None
    if toml_depth(data) > MAX_TOML_DEPTH:
        raise InputError(f"{source}: tables or arrays nested too deeply (at most {MAX_TOML_DEPTH} levels)")
    return data


def _deep_merge(base: dict, over: Mapping, _level: int = 0) -> dict:
    if _level > MAX_TOML_DEPTH:
        raise InputError(f"tables nested too deeply to merge (at most {MAX_TOML_DEPTH} levels)")
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = _deep_merge(dict(out[k]), v, _level + 1)
        else:
            out[k] = copy.deepcopy(v)
    return out


def apply_overrides(raw: Mapping, overrides: Mapping[str, Any], where: str = "overrides") -> dict:
    """Return a copy of a raw scenario dict with dotted-key overrides applied.

    ``{"orbit.beta": "10 deg"}`` sets ``raw["orbit"]["beta"]``. Unknown keys are caught later by
    `parse_section`, so a typo still fails loudly.

    Examples
    --------
    >>> apply_overrides({"orbit": {"altitude": 1.0}}, {"orbit.beta": 0.1})
    {'orbit': {'altitude': 1.0, 'beta': 0.1}}
    """
    out = copy.deepcopy(dict(raw))
    for key, value in overrides.items():
        if not isinstance(key, str) or not key or len(key) > 200:
            raise InputError(f"{where}: expected a dotted key such as 'orbit.beta', got {str(key)[:200]!r}")
        parts = key.split(".")
        if len(parts) > MAX_TOML_DEPTH or not all(parts):
            raise InputError(f"{where}: {key!r}: expected dotted names such as 'orbit.beta' (at most "
                             f"{MAX_TOML_DEPTH} parts, none empty)")
        if toml_depth(value) + len(parts) > MAX_TOML_DEPTH:
            raise InputError(f"{where}: {key!r}: value nested too deeply (at most {MAX_TOML_DEPTH} levels)")
        node = out
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):
                raise InputError(f"{where}: {key!r}: {p!r} is a value, not a table")
            node = nxt
        node[parts[-1]] = value
    return out


def _builtin_dir():
    return importlib.resources.files("jitterlab") / "scenarios"


def builtin_scenarios() -> dict[str, str]:
    """Names of the built-in scenarios with their one-line descriptions, sorted by name."""
    out = {}
    entries = [e for e in _builtin_dir().iterdir() if e.name.endswith(".toml")]
    for entry in sorted(entries, key=lambda e: e.name[: -len(".toml")]):
        data = tomllib.loads(entry.read_text(encoding="utf-8"))
        desc = str(data.get("description", "")).strip()
        out[entry.name[: -len(".toml")]] = desc.splitlines()[0] if desc else ""
    return out


def read_named_toml(name_or_path: str | Path, builtin_dir, kind: str, builtin_names,
                    option: str = "") -> tuple[dict, str, Path | None]:
    """Read a TOML document given as a built-in name or a file path (scenarios, catalogs).

    Parameters
    ----------
    name_or_path : str or Path
        A name of ``builtin_dir/NAME.toml`` or the path of a TOML file.
    builtin_dir : importlib.resources.abc.Traversable
        Folder of the built-in documents.
    kind : str
        What the document is, for messages ("scenario", "catalog").
    builtin_names : iterable of str
        The built-in names, listed when `name_or_path` is neither.
    option : str
        CLI option to name in messages (``"--catalog"``), or empty.

    Returns
    -------
    data : dict
    source : str
        ``"builtin:NAME"`` or the path.
    base_dir : Path or None
        The file's folder (None for a built-in), for relative references inside it.

    Raises
    ------
    InputError
        Unknown name, unreadable file or invalid TOML, naming the source.
    """
    text_name = str(name_or_path)
    prefix = f"{option}: " if option else ""
    names = list(builtin_names)
    if text_name in names:  # a built-in is looked up by its exact name, never as a path
        builtin = builtin_dir / f"{text_name}.toml"
        source, text, base_dir = f"builtin:{text_name}", builtin.read_text(encoding="utf-8"), None
    else:
        path = Path(text_name)
        if not path.is_file():
            raise InputError(
                f"{prefix}unknown {kind} {text_name[:200]!r}: expected a built-in name ({', '.join(names)}) or the "
                "path of a TOML file"
            )
        source, base_dir = str(path), path.parent
        try:
            if path.stat().st_size > MAX_TOML_BYTES:
                raise InputError(f"{source}: {path.stat().st_size:,} bytes; a TOML document may have at most "
                                 f"{MAX_TOML_BYTES:,}")
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"{source}: cannot read the file ({exc})") from None
    return loads_toml(text, source), source, base_dir


def _read_raw(name_or_path: str | Path, _seen: tuple = ()) -> tuple[dict, str]:
    builtins = builtin_scenarios()
    data, source, base_dir = read_named_toml(name_or_path, _builtin_dir(), "scenario", builtins)
    if source in _seen:
        raise InputError(f"{source}: 'extends' forms a cycle ({' -> '.join(_seen + (source,))})")
    if len(_seen) >= MAX_EXTENDS:
        raise InputError(f"{source}: 'extends' chain longer than {MAX_EXTENDS} files")
    parent = data.get("extends")
    if parent is not None:
        if not isinstance(parent, str):
            raise InputError(f"{source}: extends: expected a scenario name or path, got {str(parent)[:200]!r}")
        if parent not in builtins and not parent.endswith(".toml"):
            raise InputError(f"{source}: extends: unknown scenario {parent[:200]!r}: expected a built-in name "
                             f"({', '.join(builtins)}) or the path of a .toml file")
        parent_ref = parent
        if base_dir is not None and parent.endswith(".toml") and not Path(parent).is_absolute():
            parent_ref = str(base_dir / parent)
        try:
            base, _ = _read_raw(parent_ref, _seen + (source,))
        except InputError as exc:
            if "cycle" in str(exc):
                raise
            raise InputError(f"{source}: extends: {exc}") from None
        base.pop("name", None)
        base.pop("description", None)
        data = _deep_merge(base, {k: v for k, v in data.items() if k != "extends"})
    return data, source


def _section_class(name: str):
    target = SECTIONS[name]
    mod_name, cls_name = target.split(":")
    try:
        mod = importlib.import_module(mod_name)
    except ModuleNotFoundError as exc:
        if exc.name and mod_name.startswith(exc.name):
            return None
        raise
    return getattr(mod, cls_name, None)


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A validated scenario: one field per stage of the chain, all values in SI.

    Attributes
    ----------
    name : str
        Scenario name (the file's ``name`` key, else the built-in name or file stem).
    description : str
        Free text, first line used in listings.
    source : str
        ``"builtin:NAME"`` or the path it was read from.
    raw : Mapping
        The merged TOML document (after ``extends`` and overrides), for sweeps and provenance.
    spacecraft : jitterlab.spacecraft.SpacecraftConfig or None
        The bus and its appendages, read by every stage.
    attitude : jitterlab.orbit.AttitudeConfig
        The Sun direction in the body frame (default: along +V3).
    orbit, thermal, structure, loads, control, pointing, telemetry : dataclass or None
        Each stage's validated table, ``None`` when the scenario has no such table.
    references : jitterlab.checks.ReferencesConfig or None
        The reference observations the scenario declares (checks with bands).
    diagnosis : jitterlab.diagnose.catalog.DiagnosisConfig or None
        Which candidate-source catalog diagnoses the scenario's telemetry.
    """

    name: str
    description: str
    source: str
    raw: Mapping = dataclasses.field(repr=False)
    spacecraft: Any = None
    attitude: Any = None
    references: Any = None
    diagnosis: Any = None
    orbit: Any = None
    thermal: Any = None
    structure: Any = None
    loads: Any = None
    control: Any = None
    pointing: Any = None
    telemetry: Any = None

    def require(self, section: str):
        """The validated table `section`, or an `InputError` naming the scenario if absent."""
        value = getattr(self, section)
        if value is None:
            raise InputError(f"{self.source}: scenario {self.name!r} has no [{section}] table")
        return value


def _refuse_moved_keys(data: Mapping, source: str) -> None:
    for table, body in data.items():
        if not isinstance(body, Mapping):
            continue
        for key in body:
            target = MOVED_KEYS.get(f"{table}.{key}")
            if target is not None:
                raise InputError(f"{source}: [{table}] {key}: this value is part of the spacecraft, entered once "
                                 f"as {target}; remove {table}.{key}")


def scenario_from_raw(data: Mapping, source: str, default_name: str = "scenario") -> Scenario:
    """Validate a raw (already merged) scenario mapping into a `Scenario`.

    Appendage templates are resolved first (`jitterlab.spacecraft.expand_templates`); a stage
    table that enters a value of the spacecraft again (`MOVED_KEYS`) is refused.
    """
    from jitterlab.spacecraft import expand_templates

    data = expand_templates(data, source)
    _refuse_moved_keys(data, source)
    for key in data:
        if key not in _TOP_LEVEL_KEYS and key not in SECTIONS:
            allowed = ", ".join(sorted(_TOP_LEVEL_KEYS | set(SECTIONS)))
            raise InputError(f"{source}: unknown key or table {key!r}; allowed: {allowed}")
    kwargs = {}
    for sec in SECTIONS:
        if sec in data:
            cls = _section_class(sec)
            if cls is None:
                raise InputError(f"{source}: table [{sec}] is not supported by this version of jitterlab")
            kwargs[sec] = parse_section(cls, data[sec], f"{source}: [{sec}]")
    name = data.get("name", default_name)
    desc = data.get("description", "")
    if not isinstance(name, str) or not isinstance(desc, str):
        raise InputError(f"{source}: name and description must be strings")
    if "attitude" not in kwargs:
        from jitterlab.orbit import AttitudeConfig

        kwargs["attitude"] = AttitudeConfig()
    return Scenario(name=name, description=desc, source=source, raw=types.MappingProxyType(dict(data)), **kwargs)


def load_scenario(name_or_path: str | Path = "hst-1990", overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Load a built-in scenario by name, or a user's TOML file by path, and validate it.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name (see `builtin_scenarios`) or a path to a ``.toml`` file.
    overrides : Mapping, optional
        Dotted keys to set before validation (``{"orbit.beta": "10 deg"}``).

    Raises
    ------
    InputError
        Unknown scenario, unreadable file, invalid TOML, or any validation error; the message
        names the file, the table and the key.

    Examples
    --------
    >>> sc = load_scenario("hst-1990")
    >>> round(sc.orbit.altitude / 1852.0)   # n mi
    330
    """
    data, source = _read_raw(name_or_path)
    if overrides:
        data = apply_overrides(data, overrides, where=f"{source} (overrides)")
    default_name = str(name_or_path) if source.startswith("builtin:") else Path(str(name_or_path)).stem
    return scenario_from_raw(data, source, default_name)


def _resolve_value(value, meta, path, units):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _resolve_dataclass(value, path, units)
    if isinstance(value, Mapping):
        return {str(k): _resolve_value(v, meta, f"{path}.{k}", units) for k, v in value.items()}
    if isinstance(value, tuple):
        if value and dataclasses.is_dataclass(value[0]):
            return [_resolve_dataclass(v, f"{path}.{i}", units) for i, v in enumerate(value)]
        if meta.get("unit") and any(isinstance(v, float) for v in value):
            units[path] = meta["unit"]
        return list(value)
    if isinstance(value, float) and meta.get("unit"):
        units[path] = meta["unit"]
    return value


def _resolve_dataclass(obj, path, units) -> dict:
    out = {}
    for f in dataclasses.fields(obj):
        if not f.init:
            continue
        v = getattr(obj, f.name)
        if v is None:
            continue
        out[f.name] = _resolve_value(v, f.metadata, f"{path}.{f.name}" if path else f.name, units)
    return out


def resolved_document(scenario: Scenario) -> dict:
    """The resolved scenario as a document: every table after ``extends``, templates and
    overrides, every value in SI, with ``units`` mapping each dotted key of a dimensional value
    to its SI unit. Its dotted keys are the keys of ``--set`` and of overrides.

    Examples
    --------
    >>> doc = resolved_document(load_scenario("hst-1990"))
    >>> doc["spacecraft"]["appendages"]["+V2"]["boom"]["diameter"], doc["units"]["orbit.altitude"]
    (0.022, 'm')
    """
    units: dict = {}
    doc: dict = {"name": scenario.name, "description": scenario.description, "source": scenario.source}
    for sec in SECTIONS:
        value = getattr(scenario, sec, None)
        if value is not None:
            doc[sec] = _resolve_dataclass(value, sec, units)
    doc["units"] = dict(sorted(units.items()))
    return doc
