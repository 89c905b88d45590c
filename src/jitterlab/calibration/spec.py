"""Parameter and observation declarations of a calibration (or a sensitivity study).

Parameters are dotted keys of the resolved scenario (the validated `jitterlab.config.Scenario`,
as ``scenarios --show --json`` prints it), observations are addresses of numbers the chain
reports in ``run --json``'s summary.

Scenario keys
-------------
``orbit.altitude``, ``spacecraft.appendages.+V2.damping_ratio``, ``control.controllers.baseline.bandwidth_hz``:
a stage table, then fields of nested tables or entries of named tables. One element of an array
value is addressed with an index: ``spacecraft.appendages.+V2.mount[0]``. The value is read from
the validated scenario (SI, in the field's declared unit) and set through
`jitterlab.config.load_scenario` overrides as a plain SI number (an indexed element replaces
the whole array with that element changed).

Summary paths
-------------
Segments separated by dots; a segment is a name followed by any number of selectors in
brackets: ``[6]`` (list index, from 0) or ``["label"]`` (the list item whose ``label`` is
that text, or the mapping entry of that name)::

    thermal.max_gradient_K
    thermal.cases.seams_toward.max_gradient_K
    modes[6].frequency_hz
    modes["-V2 wing out-of-plane 1"].frequency_hz
    pointing.rms_arcsec.V2

A label is the robust address of a mode: indices shift when a parameter reorders close modes.
A ratio of two reported numbers is written ``A / B`` (a '/' outside brackets), e.g. the two
wings' first out-of-plane frequencies
``modes["-V2 wing out-of-plane 1"].frequency_hz / modes["+V2 wing out-of-plane 1"].frequency_hz``.
The first segment names the stage that reports the number (``modes`` is the structure stage's,
``transition_peak_arcsec`` and ``dominant_frequencies_hz`` the control stage's); only that
stage and the stages it needs are run (`stages_for`).

Parameter file
--------------
::

    [[parameter]]
    key = "spacecraft.appendages.-V2.stiffness_factor"   # dotted path of the resolved scenario
    tied = []                                   # optional: more keys set to the same value
    bounds = [0.4, 1.2]                         # numbers in the field's SI unit, or strings with units
    start = 0.7                                 # optional; default: the scenario's value
    prior = { mean = 0.7, sigma = 0.2 }         # optional Gaussian prior (same units)
    label = "-V2 boom EI factor"                # optional

Observation file
----------------
::

    [[observation]]
    key = 'modes["-V2 wing out-of-plane 1"].frequency_hz'   # summary path (above)
    value = 0.1116                                          # in the unit the key's name states
    sigma = 0.001                                           # one-standard-deviation uncertainty, > 0
    source = "paper Fig. 22"                                # optional: where the number comes from

    [telemetry]                    # optional: observations identified from a pulse-test record
    file = "decay.parquet"         # relative to this file
    axes = ["V1", "V2", "V3"]      # rate channels the identification needs (default: all three)
    loop = "auto"                  # "open" (free drift), "closed" (controller active) or "auto"

    [phase_levels]                 # optional: per-orbit-phase disturbance levels of a flight record
    file = "flight.parquet"        # required: t, v1..v3 [rad/s], optional sun (`jitterlab.calibration.phases`)
    phases = ["sun_entry", "early_day", "late_day", "sun_exit", "night"]   # default: all five
    quantities = ["los_rms_arcsec", "rate_rms.V2"]                         # default: all
    transition_s = 300.0           # default: the scenario's control.transition_duration
    t_offset_s = 0.0               # orbit time (s after orbital noon) of record time 0
    sigma_rel_rms = 0.05           # relative uncertainties (ESTIMATES, `phases`)
    sigma_rel_peak = 0.10

Explicit ``[[observation]]`` entries may address per-phase levels too
(``phase_levels.sun_entry.los_rms_arcsec``); with a ``[phase_levels]`` file they are computed
over that record's samples and windows, without one over the model's own simulated record.
Closed-loop poles are addressed as ``closed_loop_modes["label"].frequency_hz``.

Offers
------
ScenarioKey, parse_scenario_key, scenario_value   scenario key -> current SI value and unit
Parameter, load_parameters                         the ``[[parameter]]`` file
SummaryPath, parse_summary_path, resolve_summary   address of a reported number
Observation, ObservationSet, load_observations     the ``[[observation]]`` file
stages_for                                         the chain stages a set of paths needs
overrides_for                                      parameter values -> load_scenario overrides
MAX_PARAMETERS, MAX_OBSERVATIONS                   input size bounds
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from jitterlab.errors import InputError

__all__ = ["ScenarioKey", "parse_scenario_key", "scenario_value", "Parameter", "load_parameters",
           "SummaryPath", "parse_summary_path", "resolve_summary", "Observation", "ObservationSet",
           "load_observations", "stages_for", "overrides_for", "read_toml", "MAX_PARAMETERS",
           "MAX_OBSERVATIONS", "TELEMETRY_SUFFIXES", "LOOPS"]

#: What a pulse-test record's identified modes are compared with: decided from the record, the
#: structure's modes (free drift), or the closed loop's poles.
LOOPS = ("auto", "open", "closed")

#: Bounds on user-controlled sizes, checked before any evaluation.
MAX_PARAMETERS = 32
MAX_OBSERVATIONS = 2000

#: File suffixes read as telemetry when given directly as ``--observe``.
TELEMETRY_SUFFIXES = (".csv", ".parquet", ".pq", ".h5", ".hdf5", ".nc")

#: Top-level summary keys that are not a stage name -> the stage that reports them.
SUMMARY_STAGE = {"modes": "structure", "transition_peak_arcsec": "control",
                 "dominant_frequencies_hz": "control",
                 # computed by the calibration's model from the stage results (`ChainModel`)
                 "closed_loop_modes": "structure", "phase_levels": "control"}

# a segment may start with a sign: appendage names such as "+V2" and "-V2"
_KEY_RE = re.compile(r"^[A-Za-z_+\-][A-Za-z0-9_\-+]*(\.[A-Za-z_+\-][A-Za-z0-9_\-+]*)*(\[\d+\])?$")


def read_toml(path, what: str) -> tuple[dict, Path]:
    """Read a TOML file -> (data, folder); `InputError` naming `what` and the file otherwise."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{what}: {p} not found (expected a TOML file)")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8")), p.parent
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{what}: {p}: cannot read the file ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{what}: {p}: not valid TOML ({exc})") from None


# ------------------------------------------------------------------------------ scenario keys
@dataclasses.dataclass(frozen=True)
class ScenarioKey:
    """A dotted scenario key, optionally with one array index.

    Attributes
    ----------
    text : str          as written (``"spacecraft.appendages.+V2.mount[0]"``)
    path : str          the dotted key without the index (the override key)
    index : int or None
    also : tuple of str
        Further dotted keys (no index) tied to the same value: one physical quantity that the
        scenario holds in several places (e.g. the same blanket on two wings).
    """

    text: str
    path: str
    index: int | None = None
    also: tuple = ()


def parse_scenario_key(text: str, what: str = "key") -> ScenarioKey:
    """Parse ``a.b.c`` or ``a.b.c[i]``.

    Examples
    --------
    >>> parse_scenario_key("spacecraft.appendages.+V2.mount[0]")
    ScenarioKey(text='spacecraft.appendages.+V2.mount[0]', path='spacecraft.appendages.+V2.mount', index=0, also=())
    """
    if not isinstance(text, str) or not _KEY_RE.match(text.strip()):
        raise InputError(f"{what}: expected a dotted scenario key such as 'orbit.altitude' or "
                         f"'spacecraft.appendages.+V2.mount[0]', got {text!r}")
    text = text.strip()
    if text.endswith("]"):
        path, idx = text[:-1].split("[")
        return ScenarioKey(text, path, int(idx))
    return ScenarioKey(text, text, None)


def _field_meta(obj, name):
    for f in dataclasses.fields(obj):
        if f.name == name:
            return f.metadata
    return {}


def scenario_value(scenario, key: ScenarioKey, what: str = "key") -> tuple[float, str]:
    """Current value of `key` in the validated `scenario` -> ``(value in SI, SI unit or "1")``.

    Raises
    ------
    InputError
        The key does not exist (the message lists the keys allowed at the level that failed),
        is not a number, or its index is out of range.
    """
    parts = key.path.split(".")
    node: Any = scenario
    meta: Mapping = {}
    walked = []
    for p in parts:
        if dataclasses.is_dataclass(node):
            names = [f.name for f in dataclasses.fields(node) if f.name not in ("raw",)]
            if p not in names or (node is scenario and getattr(node, p) is None):
                have = [n for n in names if getattr(node, n) is not None] if node is scenario else names
                at = ".".join(walked) or "the scenario"
                raise InputError(f"{what}: unknown scenario key {key.text!r}: {p!r} is not a key of {at}; "
                                 f"allowed: {', '.join(sorted(have))}")
            meta = _field_meta(node, p)
            node = getattr(node, p)
        elif isinstance(node, Mapping):
            if p not in node:
                raise InputError(f"{what}: unknown scenario key {key.text!r}: {p!r} is not an entry of "
                                 f"{'.'.join(walked)}; entries: {', '.join(sorted(map(str, node)))}")
            node = node[p]
        else:
            raise InputError(f"{what}: unknown scenario key {key.text!r}: {'.'.join(walked)} is a value, not a table")
        walked.append(p)
    if key.index is not None:
        if not isinstance(node, (tuple, list)):
            raise InputError(f"{what}: {key.path!r} is not an array; drop the index [{key.index}]")
        if not 0 <= key.index < len(node):
            raise InputError(f"{what}: {key.text!r}: index {key.index} out of range 0..{len(node) - 1}")
        node = node[key.index]
    if isinstance(node, bool) or not isinstance(node, (int, float, np.integer, np.floating)):
        kind = "an array (give an index, e.g. [0])" if isinstance(node, (tuple, list)) else type(node).__name__
        raise InputError(f"{what}: {key.text!r} is {kind}, not a number that can be fitted")
    unit = meta.get("unit") or "1"
    return float(node), unit


def overrides_for(scenario, keys: Sequence[ScenarioKey], values: Sequence[float]) -> dict[str, Any]:
    """`load_scenario` overrides setting each key to its SI value (indexed keys sharing an array
    are combined into one array override).

    Examples
    --------
    >>> from jitterlab.config import load_scenario
    >>> sc = load_scenario("hst-1990")
    >>> overrides_for(sc, [parse_scenario_key("orbit.beta")], [0.1])
    {'orbit.beta': 0.1}
    """
    out: dict[str, Any] = {}
    for k, v in zip(keys, values):
        if k.index is None:
            v = _as_field(_walk(scenario, k.path), v)
            out[k.path] = v
            for a in k.also:
                out[a] = v
            continue
        if k.path not in out:
            base = _walk(scenario, k.path)
            out[k.path] = [x if _is_integer(x) else float(x) for x in base]
        out[k.path][k.index] = _as_field(out[k.path][k.index], v)
    return out


def _is_integer(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool)


def _as_field(current, v):
    """`v` as the scenario field whose value is `current` takes it: an integer field (a seed)
    gets ⌊v⌋, every other field the float."""
    return int(math.floor(v)) if _is_integer(current) else float(v)


def _walk(scenario, path: str):
    node: Any = scenario
    for p in path.split("."):
        node = node[p] if isinstance(node, Mapping) else getattr(node, p)
    return node


def _quantity(value, unit: str, what: str) -> float:
    from jitterlab.units import to_si

    u = "" if unit == "1" else unit
    if isinstance(value, str) and u == "":
        try:
            return float(value)
        except ValueError:
            raise InputError(f"{what}: expected a dimensionless number, got {value!r}") from None
    return to_si(value, u, what)


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One parameter to fit (or to vary, in a sensitivity study), in SI.

    Attributes
    ----------
    key : ScenarioKey
    lower, upper : float     bounds [unit]
    start : float            start value [unit] (the scenario's value unless given)
    unit : str               SI unit of the scenario field ("1": dimensionless)
    nominal : float          the scenario's own value [unit]
    prior_mean, prior_sigma : float or None   Gaussian prior [unit]
    label : str
    """

    key: ScenarioKey
    lower: float
    upper: float
    start: float
    unit: str
    nominal: float
    prior_mean: float | None = None
    prior_sigma: float | None = None
    label: str = ""

    @property
    def name(self) -> str:
        """The key as written."""
        return self.key.text

    @property
    def span(self) -> float:
        return self.upper - self.lower

    def to_scaled(self, x: float) -> float:
        """SI value -> position in the bounds, 0 .. 1."""
        return (x - self.lower) / self.span

    def from_scaled(self, u: float) -> float:
        """Position in the bounds -> SI value."""
        return self.lower + u * self.span


_PARAM_KEYS = {"key", "tied", "bounds", "start", "prior", "label"}


def load_parameters(source, scenario, what: str = "--fit", require_start_inside: bool = True,
                    integers: bool = False) -> list[Parameter]:
    """Read and validate a ``[[parameter]]`` file (path or parsed mapping) against `scenario`.

    An integer field (e.g. ``control.sensors.seed``) is accepted only with `integers` (a
    sensitivity study, which samples it uniformly in [lower, upper) and gives the chain ⌊value⌋);
    a fit cannot vary it.

    Raises
    ------
    InputError
        Unknown key, a key given twice, bounds not ``[lower, upper]`` with lower < upper,
        a start (given or the scenario's) outside the bounds, a bad prior; naming the entry.
    """
    if isinstance(source, Mapping):
        data, where = dict(source), what
    else:
        data, _ = read_toml(source, what)
        where = f"{what}: {source}"
    extra = [k for k in data if k != "parameter"]
    if extra:
        raise InputError(f"{where}: unknown table or key {extra[0]!r}; expected [[parameter]] entries")
    entries = data.get("parameter")
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{where}: expected at least one [[parameter]] entry")
    if len(entries) > MAX_PARAMETERS:
        raise InputError(f"{where}: {len(entries)} parameters; at most {MAX_PARAMETERS} are supported")
    out: list[Parameter] = []
    seen = set()
    for i, e in enumerate(entries):
        w = f"{where}: parameter[{i}]"
        if not isinstance(e, Mapping):
            raise InputError(f"{w}: expected a table")
        bad = [k for k in e if k not in _PARAM_KEYS]
        if bad:
            raise InputError(f"{w}: unknown key {bad[0]!r}; allowed: {', '.join(sorted(_PARAM_KEYS))}")
        if "key" not in e:
            raise InputError(f"{w}: required key 'key' is missing")
        also = e.get("tied", [])
        if not isinstance(also, list) or not all(isinstance(a, str) for a in also):
            raise InputError(f"{w} tied: expected a list of dotted scenario keys")
        key = parse_scenario_key(e["key"], f"{w} key")
        tied = []
        for a in also:
            ka = parse_scenario_key(a, f"{w} tied")
            if ka.index is not None or key.index is not None:
                raise InputError(f"{w} tied: {a!r}: tied keys take whole values (no [index])")
            _, unit_a = scenario_value(scenario, ka, f"{w} tied")
            tied.append((ka.path, unit_a))
        key = dataclasses.replace(key, also=tuple(p for p, _ in tied))
        _, unit_k = scenario_value(scenario, dataclasses.replace(key, also=()), w)
        for pa, ua in tied:
            if ua != unit_k:
                raise InputError(f"{w} tied: {pa!r} is in {ua}, the key in {unit_k}: tied keys must be one quantity")
        w = f"{where}: parameter {key.text!r}"
        if key.text in seen:
            raise InputError(f"{w}: given twice")
        seen.add(key.text)
        nominal, unit = scenario_value(scenario, key, w)
        current = _walk(scenario, key.path)
        if _is_integer(current if key.index is None else current[key.index]) and not integers:
            raise InputError(f"{w} is an integer field (such as a seed), which a least-squares fit cannot vary; "
                             "a sensitivity study can (the chain gets the sampled value rounded down)")
        b = e.get("bounds")
        if not isinstance(b, list) or len(b) != 2:
            raise InputError(f"{w}: bounds: expected [lower, upper], got {b!r}")
        lo, hi = (_quantity(v, unit, f"{w} bounds[{j}]") for j, v in enumerate(b))
        if not lo < hi:
            raise InputError(f"{w}: bounds: expected lower < upper, got {b!r}")
        start = _quantity(e["start"], unit, f"{w} start") if "start" in e else nominal
        if require_start_inside and not lo <= start <= hi:
            which = "start" if "start" in e else "the scenario's value (the default start)"
            raise InputError(f"{w}: bounds {b!r} exclude {which} {start:g} {unit}")
        pm = ps = None
        if "prior" in e:
            pr = e["prior"]
            if not isinstance(pr, Mapping) or set(pr) != {"mean", "sigma"}:
                raise InputError(f"{w}: prior: expected {{ mean = ..., sigma = ... }}, got {pr!r}")
            pm = _quantity(pr["mean"], unit, f"{w} prior.mean")
            ps = _quantity(pr["sigma"], unit, f"{w} prior.sigma")
            if not ps > 0:
                raise InputError(f"{w}: prior.sigma: expected a value > 0, got {pr['sigma']!r}")
        label = e.get("label", "")
        if not isinstance(label, str):
            raise InputError(f"{w}: label: expected a string")
        out.append(Parameter(key=key, lower=lo, upper=hi, start=start, unit=unit, nominal=nominal,
                             prior_mean=pm, prior_sigma=ps, label=label))
    return out


# ------------------------------------------------------------------------------ summary paths
@dataclasses.dataclass(frozen=True)
class SummaryPath:
    """A parsed summary address: ``steps`` are names (str), indices (int) or labels (`_Label`);
    with a `denominator`, the address of a ratio ``A / B`` of two reported numbers."""

    text: str
    steps: tuple
    denominator: "SummaryPath | None" = None

    @property
    def stage(self) -> str:
        """The stage that reports the number (the numerator's, for a ratio)."""
        head = self.steps[0]
        return SUMMARY_STAGE.get(head, head)

    @property
    def stages(self) -> tuple[str, ...]:
        """The stages that report the number (two for a ratio of numbers of two stages)."""
        return (self.stage,) + (self.denominator.stages if self.denominator is not None else ())


@dataclasses.dataclass(frozen=True)
class _Label:
    text: str


_SEG_RE = re.compile(r'\s*(?:\.\s*)?([A-Za-z_+\-][A-Za-z0-9_\-+]*)|\[\s*(\d+)\s*\]|\[\s*"((?:[^"\\]|\\.)*)"\s*\]|'
                     r"\[\s*'([^']*)'\s*\]")


def parse_summary_path(text: str, what: str = "key") -> SummaryPath:
    """Parse a summary path (module docstring).

    Examples
    --------
    >>> parse_summary_path('modes["+V2 wing in-plane 1"].frequency_hz').stage
    'structure'
    >>> parse_summary_path("thermal.max_gradient_K").steps
    ('thermal', 'max_gradient_K')
    >>> parse_summary_path("orbit.eclipse_s / orbit.period_s").denominator.text
    'orbit.period_s'
    """
    from jitterlab.chain import STAGES

    if not isinstance(text, str) or not text.strip():
        raise InputError(f"{what}: expected a summary path such as 'thermal.max_gradient_K', got {text!r}")
    cut = _top_level_slash(text)
    if cut is not None:
        num = parse_summary_path(text[:cut], what)
        den = parse_summary_path(text[cut + 1:], what)
        if num.denominator is not None or den.denominator is not None:
            raise InputError(f"{what}: {text!r}: at most one '/' (a ratio of two reported numbers)")
        return SummaryPath(text=f"{num.text} / {den.text}", steps=num.steps, denominator=den)
    pos, steps = 0, []
    s = text.strip()
    while pos < len(s):
        m = _SEG_RE.match(s, pos)
        if m is None or m.end() == pos:
            raise InputError(f"{what}: cannot parse {text!r} at character {pos + 1}; expected name.name, [index] "
                             'or ["label"]')
        if m.group(1) is not None:
            if steps and s[pos:m.end()].lstrip()[:1] != ".":
                raise InputError(f"{what}: cannot parse {text!r} at character {pos + 1}: names are separated by dots")
            steps.append(m.group(1))
        elif m.group(2) is not None:
            steps.append(int(m.group(2)))
        else:
            steps.append(_Label(m.group(3) if m.group(3) is not None else m.group(4)))
        pos = m.end()
    if not isinstance(steps[0], str):
        raise InputError(f"{what}: {text!r} must start with a stage name")
    p = SummaryPath(text=s, steps=tuple(steps))
    if p.stage not in STAGES:
        allowed = ", ".join(list(STAGES) + sorted(SUMMARY_STAGE))
        raise InputError(f"{what}: {text!r}: {steps[0]!r} is not something the chain reports; the path starts "
                         f"with one of {allowed}")
    return p


def _top_level_slash(text: str) -> int | None:
    """Index of a '/' outside brackets and quotes (a ratio), or None."""
    depth, quote = 0, None
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "/" and depth == 0:
            return i
    return None


def resolve_summary(summary: Mapping, path: SummaryPath, what: str = "observation") -> float:
    """The number at `path` in a ``run --json`` summary.

    Raises
    ------
    InputError
        The chain does not report it (naming the step that failed and what is there instead),
        or it is not a number.
    """
    node: Any = summary
    done = []
    for st in path.steps:
        where = "".join(done) or "the summary"
        if isinstance(st, int):
            if not isinstance(node, (list, tuple)) or not -len(node) <= st < len(node):
                n = len(node) if isinstance(node, (list, tuple)) else 0
                raise InputError(f"{what}: {path.text!r}: the chain does not report it: {where} has no item [{st}] "
                                 f"({n} items)")
            node = node[st]
            done.append(f"[{st}]")
        elif isinstance(st, _Label):
            if isinstance(node, Mapping) and st.text in node:
                node = node[st.text]
            elif isinstance(node, (list, tuple)):
                hits = [x for x in node if isinstance(x, Mapping) and x.get("label") == st.text]
                if not hits:
                    labels = [x.get("label") for x in node if isinstance(x, Mapping) and x.get("label")]
                    raise InputError(f"{what}: {path.text!r}: the chain does not report it: no item of {where} is "
                                     f"labelled {st.text!r}; labels: {', '.join(labels[:12])}"
                                     f"{' ...' if len(labels) > 12 else ''}")
                node = hits[0]
            else:
                raise InputError(f"{what}: {path.text!r}: the chain does not report it: {where} has no entry {st.text!r}")
            done.append(f'["{st.text}"]')
        else:
            if not isinstance(node, Mapping) or st not in node:
                keys = sorted(map(str, node)) if isinstance(node, Mapping) else []
                why = (f"stage {st!r} did not run or is not available" if not done
                       else f"{where} has no key {st!r}" + (f"; keys: {', '.join(keys[:20])}" if keys else ""))
                raise InputError(f"{what}: {path.text!r}: the chain does not report it: {why}")
            node = node[st]
            done.append(("." if done else "") + st)
    if isinstance(node, bool) or not isinstance(node, (int, float, np.integer, np.floating)):
        raise InputError(f"{what}: {path.text!r}: the chain reports {type(node).__name__} there, not a number")
    if path.denominator is not None:
        den = resolve_summary(summary, path.denominator, what)
        if den == 0:
            raise InputError(f"{what}: {path.text!r}: the denominator is 0")
        return float(node) / den
    return float(node)


def stages_for(paths: Sequence[SummaryPath]) -> tuple[str, ...]:
    """The chain stages needed to report every path (each path's stage and what it requires),
    in chain order.

    Examples
    --------
    >>> stages_for([parse_summary_path("thermal.max_gradient_K")])
    ('orbit', 'thermal')
    >>> stages_for([parse_summary_path("modes[6].frequency_hz")])
    ('structure',)
    >>> stages_for([parse_summary_path("pointing.worst_window_rms_arcsec")])
    ('orbit', 'thermal', 'loads', 'structure', 'control', 'pointing')
    """
    from jitterlab.chain import REQUIRES, STAGES

    # besides what a stage cannot run without (REQUIRES), what it reads when present: the closed
    # loop flies the loads' disturbance, and the loads read the thermal gradients and the
    # coupled structure; a pointing number without them would be the undisturbed loop's
    feeds = {"control": ("loads",), "loads": ("thermal", "structure")}
    need: set[str] = set()
    todo = [st for p in paths for st in p.stages]
    while todo:
        s = todo.pop()
        if s not in need:
            need.add(s)
            todo.extend(REQUIRES.get(s, ()) + feeds.get(s, ()))
    return tuple(s for s in STAGES if s in need)


# ------------------------------------------------------------------------------ observations
@dataclasses.dataclass(frozen=True)
class Observation:
    """One observed number.

    Attributes
    ----------
    path : SummaryPath
    value : float      in the unit the path's last name states (``_hz``, ``_K``, ...; SI otherwise)
    sigma : float      one-standard-deviation uncertainty, same unit
    source : str       where it comes from (a paper's words, a telemetry identification)
    """

    path: SummaryPath
    value: float
    sigma: float
    source: str = ""

    @property
    def key(self) -> str:
        return self.path.text


@dataclasses.dataclass(frozen=True)
class ObservationSet:
    """Observations, and the telemetry record that supplies more of them (if any).

    Attributes
    ----------
    observations : tuple of Observation
    telemetry : Path or None
    axes : tuple of str      rate channels the telemetry identification needs
    source : str
    loop : str               "auto", "open" or "closed": what the pulse-test record is compared with
    phase_levels : dict or None
        The ``[phase_levels]`` table (``file`` resolved to a Path), validated.
    """

    observations: tuple
    telemetry: Path | None = None
    axes: tuple = ("V1", "V2", "V3")
    source: str = ""
    loop: str = "auto"
    phase_levels: dict | None = None


_OBS_KEYS = {"key", "value", "sigma", "source"}


def _number(v, what):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(f"{what}: expected a finite number, got {v!r}")
    return float(v)


def load_observations(source, what: str = "--observe") -> ObservationSet:
    """Read ``--observe``: an observation TOML (module docstring) or a telemetry file.

    A telemetry file (suffix in `TELEMETRY_SUFFIXES`) is taken as ``[telemetry] file = ...``
    with no explicit observations.

    Raises
    ------
    InputError
        Unreadable file, unknown key, a path the chain cannot report, a missing or non-positive
        sigma, more than `MAX_OBSERVATIONS` entries; naming the entry.
    """
    if isinstance(source, Mapping):
        data, base, where = dict(source), Path("."), what
    else:
        p = Path(source)
        if p.suffix.lower() in TELEMETRY_SUFFIXES:
            if not p.is_file():
                raise InputError(f"{what}: telemetry file {p} not found")
            return ObservationSet(observations=(), telemetry=p, source=str(p))
        data, base = read_toml(p, what)
        where = f"{what}: {p}"
    extra = [k for k in data if k not in ("observation", "telemetry", "phase_levels")]
    if extra:
        raise InputError(f"{where}: unknown table or key {extra[0]!r}; expected [[observation]] entries and "
                         "optional [telemetry] and [phase_levels] tables")
    entries = data.get("observation", [])
    if not isinstance(entries, list):
        raise InputError(f"{where}: observation: expected [[observation]] entries")
    if len(entries) > MAX_OBSERVATIONS:
        raise InputError(f"{where}: {len(entries)} observations; at most {MAX_OBSERVATIONS} are supported")
    obs = []
    for i, e in enumerate(entries):
        w = f"{where}: observation[{i}]"
        if not isinstance(e, Mapping):
            raise InputError(f"{w}: expected a table")
        bad = [k for k in e if k not in _OBS_KEYS]
        if bad:
            raise InputError(f"{w}: unknown key {bad[0]!r}; allowed: {', '.join(sorted(_OBS_KEYS))}")
        for k in ("key", "value", "sigma"):
            if k not in e:
                raise InputError(f"{w}: required key {k!r} is missing")
        path = parse_summary_path(e["key"], f"{w} key")
        w = f"{where}: observation {path.text!r}"
        sigma = _number(e["sigma"], f"{w} sigma")
        if not sigma > 0:
            raise InputError(f"{w} sigma: expected a value > 0, got {e['sigma']!r}")
        src = e.get("source", "")
        if not isinstance(src, str):
            raise InputError(f"{w} source: expected a string")
        obs.append(Observation(path=path, value=_number(e["value"], f"{w} value"), sigma=sigma, source=src))
    tel, axes, loop = None, ("V1", "V2", "V3"), "auto"
    if "telemetry" in data:
        t = data["telemetry"]
        if not isinstance(t, Mapping) or "file" not in t:
            raise InputError(f"{where}: [telemetry]: expected a table with 'file'")
        bad = [k for k in t if k not in ("file", "axes", "loop")]
        if bad:
            raise InputError(f"{where}: [telemetry]: unknown key {bad[0]!r}; allowed: axes, file, loop")
        loop = t.get("loop", "auto")
        if loop not in LOOPS:
            raise InputError(f"{where}: [telemetry] loop: expected one of {', '.join(LOOPS)}, got {loop!r}")
        if not isinstance(t["file"], str):
            raise InputError(f"{where}: [telemetry] file: expected a path")
        tel = Path(t["file"])
        if not tel.is_absolute():
            tel = base / tel
        if not tel.is_file():
            raise InputError(f"{where}: [telemetry] file: {tel} not found")
        ax = t.get("axes", list(axes))
        if not isinstance(ax, list) or not ax or any(a not in ("V1", "V2", "V3") for a in ax):
            raise InputError(f"{where}: [telemetry] axes: expected a list of 'V1', 'V2', 'V3', got {ax!r}")
        axes = tuple(ax)
    levels = None
    if "phase_levels" in data:
        from jitterlab.calibration.phases import validate_table

        levels = validate_table(data["phase_levels"], base, f"{where}: [phase_levels]")
    if not obs and tel is None and levels is None:
        raise InputError(f"{where}: no [[observation]] entries, no [telemetry] file and no [phase_levels] file: "
                         "nothing to fit to")
    return ObservationSet(observations=tuple(obs), telemetry=tel, axes=axes, source=str(source), loop=loop,
                          phase_levels=levels)
