"""Catalogs of candidate disturbance sources: the TOML format, its validation, the built-ins.

A catalog lists what each candidate source *could* produce, so that the engine can weigh the
telemetry evidence against it -- the process of elimination of Foster et al. (1995),
"Determination of Disturbance Source". One TOML file holds one catalog::

    name = "hst"
    description = "..."

    [spacecraft]                      # optional: enables the force/torque level test
    inertia_kgm2 = [36046, 86868, 93848]
    max_amplification = 50            # resonant amplification allowed, 1/(2 zeta)

    [analysis]                        # optional: thresholds of the evidence tests
    terminator_window_s = 300

    [sources.reaction_wheels]
    name = "Reaction-wheel assemblies"
    character = "narrowband"          # narrowband | broadband
    temporal = ["continuous"]         # continuous | terminator-locked | event-driven | any
    level = "very-low"                # very-low | low | moderate | high
    torque_nm = "0.01 lbf*inch"       # largest disturbance torque it can exert
    bands = [{ center_hz = 0.35, tolerance_hz = 0.02, label = "wheel harmonic" }]
    conditions = [{ channel = "fgs_active", active_when = "nonzero" }]

A band is either ``low_hz``/``high_hz`` or a harmonic line ``center_hz`` +- ``tolerance_hz``;
it may name the ``axes`` (``"V1"``, ``"V2"``, ``"V3"``) where its energy is expected. A source
without bands can act at any frequency. A condition names a context channel of the telemetry
(any extra numeric column) and when the source can act: ``nonzero``/``zero`` (a flag),
``below``/``above`` a ``threshold`` (e.g. the Sun's V1 component below -0.5: -V1 toward the
Sun), or ``moving`` (the channel's rate above ``threshold`` per second: a gimbal that moves).

Validation rejects unknown keys, inverted or overlapping bands, unknown axes, channels and
signatures, with a message naming the file, the entry and the key.

Offers
------
Band, Condition, Spacecraft, AnalysisSettings, Source, Catalog   the validated dataclasses
parse_catalog(table, where)       a TOML mapping -> Catalog
load_catalog(name_or_path)        built-in name ("hst") or path of a TOML file -> Catalog
builtin_catalogs()                names and one-line descriptions of the built-in catalogs

References
----------
Foster, C. L., Tinker, M. L., Nurre, G. S., Till, W. A., "Solar-Array-Induced Disturbance of the
Hubble Space Telescope Pointing System", J. Spacecraft and Rockets 32(4), 1995 (NASA TP-3556).
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import tomllib
from collections.abc import Mapping
from pathlib import Path

from jitterlab.config import param, parse_section, read_named_toml
from jitterlab.errors import InputError

__all__ = [
    "DiagnosisConfig",
    "catalog_from_scenario",
    "source_key",
    "AXES",
    "TEMPORAL_SIGNATURES",
    "Band",
    "Condition",
    "Spacecraft",
    "AnalysisSettings",
    "Source",
    "Catalog",
    "parse_catalog",
    "load_catalog",
    "builtin_catalogs",
]

AXES = ("V1", "V2", "V3")
TEMPORAL_SIGNATURES = ("continuous", "terminator-locked", "event-driven", "any")
LEVELS = ("very-low", "low", "moderate", "high")


@dataclasses.dataclass(frozen=True)
class Band:
    """A frequency band, or a harmonic line, where a source puts its energy.

    Give either ``low_hz`` and ``high_hz`` or ``center_hz`` and ``tolerance_hz``; `low_hz` and
    `high_hz` are then filled from the line.

    Examples
    --------
    >>> round(Band(center_hz=0.35, tolerance_hz=0.02).low_hz, 6)
    0.33
    """

    low_hz: float | None = param(None, unit="Hz", ge=0.0, doc="lower edge [Hz]")
    high_hz: float | None = param(None, unit="Hz", gt=0.0, doc="upper edge [Hz]")
    center_hz: float | None = param(None, unit="Hz", gt=0.0, doc="harmonic line [Hz]")
    tolerance_hz: float | None = param(None, unit="Hz", gt=0.0, doc="half-width of the line [Hz]")
    axes: tuple[str, ...] = param((), doc="axes where the energy is expected (V1, V2, V3)")
    label: str = param("", doc="what produces this band (e.g. 'out-of-plane bending')")

    def __post_init__(self):
        edges = self.low_hz is not None or self.high_hz is not None
        line = self.center_hz is not None or self.tolerance_hz is not None
        if edges and line:
            raise InputError("give either low_hz/high_hz or center_hz/tolerance_hz, not both")
        if line:
            if self.center_hz is None or self.tolerance_hz is None:
                raise InputError("a harmonic line needs both center_hz and tolerance_hz")
            if self.tolerance_hz >= self.center_hz:
                raise InputError(
                    f"tolerance_hz ({self.tolerance_hz:g} Hz) must be smaller than center_hz "
                    f"({self.center_hz:g} Hz)"
                )
            object.__setattr__(self, "low_hz", self.center_hz - self.tolerance_hz)
            object.__setattr__(self, "high_hz", self.center_hz + self.tolerance_hz)
        elif self.low_hz is None or self.high_hz is None:
            raise InputError("a band needs low_hz and high_hz (or center_hz and tolerance_hz)")
        elif not self.low_hz < self.high_hz:
            raise InputError(
                f"inverted band: low_hz ({self.low_hz:g} Hz) must be below high_hz ({self.high_hz:g} Hz)"
            )
        for ax in self.axes:
            if ax not in AXES:
                raise InputError(f"axes: unknown axis {ax!r}; expected one of {', '.join(AXES)}")

    @property
    def center(self) -> float:
        """Band centre [Hz] (the line frequency for a harmonic)."""
        return self.center_hz if self.center_hz is not None else 0.5 * (self.low_hz + self.high_hz)

    def describe(self) -> str:
        """Short text: ``'0.35 +- 0.02 Hz'`` or ``'0.08-0.14 Hz'``."""
        if self.center_hz is not None:
            return f"{self.center_hz:g} +- {self.tolerance_hz:g} Hz"
        return f"{self.low_hz:g}-{self.high_hz:g} Hz"


@dataclasses.dataclass(frozen=True)
class Condition:
    """When a source can act, read from a context channel of the telemetry.

    Examples
    --------
    >>> Condition(channel="sun_v1", active_when="below", threshold=-0.5).describe()
    'sun_v1 below -0.5'
    """

    channel: str = param(doc="context channel (a column of the telemetry file)")
    active_when: str = param(
        "nonzero", choices=("nonzero", "zero", "below", "above", "moving"),
        doc="nonzero/zero: a flag; below/above: compared with threshold; moving: |rate| > threshold",
    )
    threshold: float = param(0.0, doc="threshold, in the channel's units (per second for 'moving')")
    doc: str = param("", doc="the condition in words")

    def __post_init__(self):
        if not self.channel.strip():
            raise InputError("channel: expected the name of a telemetry column, got an empty string")
        if self.active_when == "moving" and not self.threshold > 0.0:
            raise InputError("threshold: 'moving' needs a positive rate threshold (channel units per second)")

    def describe(self) -> str:
        """The condition as text."""
        if self.active_when in ("nonzero", "zero"):
            return f"{self.channel} {self.active_when}"
        if self.active_when == "moving":
            return f"{self.channel} moving (|rate| > {self.threshold:g}/s)"
        return f"{self.channel} {self.active_when} {self.threshold:g}"


@dataclasses.dataclass(frozen=True)
class Spacecraft:
    """What the level test needs to turn an observed rate into a required torque."""

    inertia_kgm2: tuple[float, ...] = param(
        (), unit="kg*m**2", gt=0.0, doc="principal inertias about V1, V2, V3 [kg m^2]"
    )
    max_amplification: float = param(
        50.0, gt=0.0, doc="largest resonant amplification of a disturbance torque, 1/(2 zeta)",
        estimate=True, source="EST: zeta = 0.01 for lightly damped appendage modes",
    )

    def __post_init__(self):
        if self.inertia_kgm2 and len(self.inertia_kgm2) != 3:
            raise InputError(f"inertia_kgm2: expected 3 values (V1, V2, V3), got {len(self.inertia_kgm2)}")


@dataclasses.dataclass(frozen=True)
class AnalysisSettings:
    """Thresholds of the evidence tests (defaults are engineering choices, explained)."""

    significance: float = param(
        4.0, gt=1.0,
        doc="least multiple of the noise floor for a PSD bin to count as disturbance (raised for "
            "short records so that noise alone crosses it in any bin with probability < 1 %)",
    )
    min_fraction: float = param(
        0.005, gt=0.0, lt=1.0,
        doc="a band 'holds energy' when it has this fraction of the disturbance variance or more",
    )
    terminator_window_s: float = param(
        300.0, unit="s", gt=0.0,
        doc="window after a terminator for the terminator-lock test (paper: transitions last 3-5 min)",
    )
    lock_fraction: float = param(
        0.6, gt=0.0, le=1.0,
        doc="share of a band's disturbance energy inside terminator windows that counts as locked",
    )
    steady_ratio: float = param(
        3.0, gt=1.0, doc="max/median windowed band power below this: the energy is continuous",
    )
    transient_ratio: float = param(
        8.0, gt=1.0, doc="max/median windowed band power above this: the energy is transient",
    )
    line_fraction_narrow: float = param(
        0.7, gt=0.0, le=1.0, doc="share of variance in narrow lines above which a spectrum is narrowband",
    )
    line_fraction_broad: float = param(
        0.3, ge=0.0, lt=1.0, doc="share of variance in narrow lines below which a spectrum is broadband",
    )
    condition_outside_max: float = param(
        0.2, gt=0.0, lt=1.0,
        doc="share of the disturbance energy allowed while a source's condition does not hold",
    )
    power_threshold: float = param(
        0.2, gt=0.0, lt=1.0,
        doc="|normalised control power| below this (torque within ~12 deg of quadrature with the rate, "
            "the size of a one-sample skew between the channels at fs/30) is decided by the torque balance",
    )
    balance_max: float = param(
        0.3, gt=0.0, lt=1.0,
        doc="rms(J dw/dt - tau_c)/rms(J dw/dt) below this: the control torque alone makes the motion; "
            "above its inverse: an external torque dominates and the controller only cancels it",
    )

    def __post_init__(self):
        if not self.line_fraction_broad < self.line_fraction_narrow:
            raise InputError("line_fraction_broad must be below line_fraction_narrow")
        if not self.steady_ratio < self.transient_ratio:
            raise InputError("steady_ratio must be below transient_ratio")


@dataclasses.dataclass(frozen=True)
class Source:
    """One candidate disturbance source and what it could produce."""

    name: str = param(doc="display name")
    description: str = param("", doc="what the source is and why it was a candidate")
    reference: str = param("", doc="where the characteristics come from")
    bands: tuple[Band, ...] = param((), doc="bands/harmonics of its energy; empty: any frequency")
    character: str = param("narrowband", choices=("narrowband", "broadband"),
                           doc="spectral character of its energy")
    temporal: tuple[str, ...] = param(("any",), doc="temporal signatures it can produce")
    level: str = param("moderate", choices=LEVELS, doc="qualitative force/torque level")
    torque_nm: float | None = param(None, unit="N*m", gt=0.0,
                                    doc="largest disturbance torque it can exert [N m]; enables the level test")
    conditions: tuple[Condition, ...] = param((), doc="all must hold for the source to act")
    beating: bool = param(False, doc="two close modes: beats expected in its bands")
    decay: str = param("any", choices=("any", "free"), doc="'free': lightly damped ringing expected")
    orientation_channel: str = param("", doc="context channel whose changes change its axis signature")
    controller: bool = param(False, doc="the pointing control loop itself: judged by the torque phase test")

    def __post_init__(self):
        for sig in self.temporal:
            if sig not in TEMPORAL_SIGNATURES:
                raise InputError(
                    f"temporal: unknown signature {sig!r}; expected some of {', '.join(TEMPORAL_SIGNATURES)}"
                )
        if not self.temporal:
            raise InputError("temporal: expected at least one signature (or ['any'])")
        ordered = sorted(enumerate(self.bands), key=lambda ib: ib[1].low_hz)
        for (i, a), (j, b) in zip(ordered, ordered[1:]):
            if b.low_hz < a.high_hz:
                raise InputError(
                    f"bands[{i}] ({a.describe()}) and bands[{j}] ({b.describe()}) overlap; "
                    "merge them or make them disjoint"
                )

    @property
    def any_frequency(self) -> bool:
        """True when the source lists no band (it can act at any frequency)."""
        return not self.bands

    def allows(self, signature: str) -> bool:
        """Whether the source can produce the temporal `signature`."""
        return "any" in self.temporal or signature in self.temporal


@dataclasses.dataclass(frozen=True)
class Catalog:
    """A validated catalog of candidate sources (keys are the sources' identifiers)."""

    name: str = param(doc="catalog name")
    description: str = param("", doc="one line")
    reference: str = param("", doc="source of the catalog")
    spacecraft: Spacecraft = param(Spacecraft(), doc="mass properties for the level test")
    analysis: AnalysisSettings = param(AnalysisSettings(), doc="thresholds of the tests")
    sources: dict[str, Source] = param(None, doc="the candidates, by identifier")
    origin: str = dataclasses.field(default="", compare=False, init=False)

    def __post_init__(self):
        if not self.sources:
            raise InputError("sources: expected at least one [sources.NAME] table")


def parse_catalog(table: Mapping, where: str) -> Catalog:
    """Validate a TOML mapping into a `Catalog`.

    Parameters
    ----------
    table : Mapping
        The parsed TOML document.
    where : str
        File name (or ``builtin:NAME``) used as the prefix of every message.

    Raises
    ------
    InputError
        Unknown key, bad value, inverted/overlapping band; the message names file, entry, key.

    Examples
    --------
    >>> cat = parse_catalog({"name": "x", "sources": {"w": {"name": "wheel",
    ...     "bands": [{"center_hz": 0.35, "tolerance_hz": 0.02}]}}}, "x.toml")
    >>> cat.sources["w"].bands[0].describe()
    '0.35 +- 0.02 Hz'
    >>> parse_catalog({"name": "x", "sources": {"w": {"name": "wheel",
    ...     "bands": [{"low_hz": 1.0, "high_hz": 0.4}]}}}, "x.toml")
    Traceback (most recent call last):
    ...
    jitterlab.errors.InputError: x.toml sources.w bands[0]: inverted band: low_hz (1 Hz) must be below high_hz (0.4 Hz)
    """
    cat = parse_section(Catalog, table, where)
    object.__setattr__(cat, "origin", where)  # provenance, not a key of the file
    return cat


def _builtin_dir():
    return importlib.resources.files("jitterlab.diagnose") / "catalogs"


def builtin_catalogs() -> dict[str, str]:
    """Built-in catalog names with their one-line descriptions.

    Examples
    --------
    >>> "hst" in builtin_catalogs()
    True
    """
    out = {}
    for entry in sorted(_builtin_dir().iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            out[entry.name[: -len(".toml")]] = str(data.get("description", "")).splitlines()[0]
    return out


def load_catalog(name_or_path: str | Path = "hst") -> Catalog:
    """Load a built-in catalog by name or a user's catalog TOML file by path.

    Raises
    ------
    InputError
        Unknown name, unreadable file, invalid TOML, or any validation error.

    Examples
    --------
    >>> cat = load_catalog("hst")
    >>> sorted(cat.sources)[:3]
    ['aperture_door', 'data_recorders', 'fine_guidance_sensors']
    """
    data, where, _ = read_named_toml(name_or_path, _builtin_dir(), "catalog", builtin_catalogs(), option="--catalog")
    return parse_catalog(data, where)


@dataclasses.dataclass(frozen=True)
class DiagnosisConfig:
    """The ``[diagnosis]`` scenario table: which catalog diagnoses the scenario's telemetry."""

    catalog: str = param("auto", doc="'auto': the appendages' bands and axes from the scenario's own coupled "
                         "modes (`catalog_from_scenario`); else a built-in catalog name or a TOML path")


def source_key(appendage: str) -> str:
    """The catalog identifier of an appendage's source: a leading sign spelled out, other
    characters that are not letters or digits as '_'.

    Examples
    --------
    >>> source_key("+V2"), source_key("-V2"), source_key("wing-minus")
    ('plus_V2', 'minus_V2', 'wing_minus')
    """
    head = {"+": "plus_", "-": "minus_"}.get(appendage[:1], appendage[:1])
    return head + "".join(c if c.isalnum() else "_" for c in appendage[1:])


def catalog_from_scenario(scenario, structure) -> Catalog:
    """A catalog whose candidate sources are the scenario's own appendages (and its controller).

    Each appendage's bands are the coupled flexible modes in which it carries at least a quarter
    of the kinetic energy (`jitterlab.structure.CoupledArraySystem.shares`), ± 8 % (the closed
    loop and the thermal state move a mode by a few percent), with the body axes where the mode's
    c.g. rotation is at least 30 % of its largest component; overlapping bands merge. The
    pointing controller is a candidate like in the HST catalog.

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
    structure : jitterlab.structure.StructureResult or CoupledArraySystem
    """
    import numpy as np

    cs = getattr(structure, "system", structure)
    model = cs.model
    sc = scenario.require("spacecraft")
    J = sc.bus.inertia_matrix
    f = np.asarray(model.frequencies_hz, dtype=float)
    rot = np.abs(np.asarray(model.phi_cg, dtype=float)[3:6])
    names = [w.side for w in cs.wings]
    sources: dict = {}
    for name, app in sc.appendages.items():
        bands = []
        k = names.index(name)
        for j in range(len(f)):
            if model.labels[j].startswith("rigid") or cs.shares[j, k] < 0.25:
                continue
            r = rot[:, j]
            axes = tuple(a for a, x in zip(("V1", "V2", "V3"), r) if r.max() > 0 and x >= 0.3 * r.max())
            bands.append([0.92 * f[j], 1.08 * f[j], set(axes)])
        bands.sort(key=lambda b: b[0])
        merged: list = []
        for b in bands:
            if merged and b[0] <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], b[1])
                merged[-1][2] |= b[2]
            else:
                merged.append(b)
        if not merged:
            continue
        kind = getattr(app, "kind", "")
        thermal = kind == "bistem_wing"
        sources[source_key(name)] = {
            "name": f"appendage {name} ({kind})",
            "description": "derived from the scenario's coupled modes",
            "bands": [{"low_hz": float(lo), "high_hz": float(hi), "axes": sorted(ax),
                       "label": f"{name} modes {lo / 0.92:.3g}-{hi / 1.08:.3g} Hz"} for lo, hi, ax in merged[:12]],
            "character": "narrowband",
            "temporal": ["terminator-locked", "event-driven"] if thermal else ["any"],
            "level": "high" if thermal else "moderate",
            "decay": "free",
            "beating": len(bands) > 1,
        }
    sources["pointing_control_system"] = {
        "name": "Pointing control system", "description": "the loop itself (judged by the torque phase test)",
        "character": "narrowband", "temporal": ["any"], "level": "moderate", "controller": True}
    table = {"name": f"{scenario.name}-auto", "description": f"appendages of {scenario.name} from its own modes",
             "spacecraft": {"inertia_kgm2": [float(J[0, 0]), float(J[1, 1]), float(J[2, 2])],
                            "max_amplification": 50.0},
             "sources": sources}
    return parse_catalog(table, f"builtin:{scenario.name}-auto")
