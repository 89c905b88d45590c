"""Unit conversion at the edges of jitterlab (config files, CLI options, telemetry readers).

Numerical code never sees pint: it receives plain floats/arrays in SI. This module turns a user's
value -- a number (already SI) or a string with units such as ``"330 nmi"``, ``"0.074 psi"``,
``"2.5 Btu/(h*ft**2*degF)"`` or ``"0.007 arcsec"`` -- into an SI float, and refuses values whose
dimension does not match.

Offers
------
to_si(value, unit, what)       one scalar (number or string) -> float in the SI unit `unit`
to_si_array(values, unit, what) a sequence of such values -> ndarray
dimension_name(unit)           human name of a unit's dimension ("length", "time", ...)
MAX_TEXT                       longest "number unit" string accepted (characters)

Temperature differences
-----------------------
In a compound unit (one with ``/`` or ``*``), ``degF``/``degC`` mean temperature *differences*
(a heat-transfer coefficient in Btu/(h·ft²·°F) is per degree of difference), so they are read as
``delta_degF``/``delta_degC``. A bare ``"20 degC"`` is an absolute temperature (293.15 K).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Sequence

import numpy as np

from jitterlab import simple_units
from jitterlab.errors import InputError

__all__ = ["to_si", "to_si_array", "dimension_name", "MAX_TEXT"]

#: Longest value string accepted: the longest unit a scenario needs ("2.5 Btu/(h*ft**2*degF)")
#: is about 25 characters. Checked before any parsing, so the work per value is bounded.
MAX_TEXT = 200

_OFFSET_IN_COMPOUND = re.compile(r"(?<![A-Za-z_])deg(F|C)(?![A-Za-z_])")

# Human names for the dimensions a scenario uses, keyed by pint's dimensionality string.
_DIMENSION_NAMES = {
    "[length]": "length",
    "[time]": "time",
    "[mass]": "mass",
    "[temperature]": "temperature",
    "": "dimensionless number",
    "1 / [time]": "frequency",
    "[length] / [time]": "speed",
    "[mass] / [length] ** 3": "density",
    "[mass] / [time] ** 2 / [length]": "pressure",
    "[mass] / [length] / [time] ** 2": "pressure",
    "[mass] / [time] ** 3 / [temperature]": "heat-transfer coefficient (W/(m^2 K))",
    "[length] * [mass] / [time] ** 3 / [temperature]": "thermal conductivity (W/(m K))",
    "[length] ** 2 / [temperature] / [time] ** 2": "specific heat (J/(kg K))",
    "[mass] / [time] ** 3": "heat flux (W/m^2)",
    "[length] * [mass] / [time] ** 2": "force",
    "[length] ** 2 * [mass] / [time] ** 2": "torque or energy",
    "[length] ** 2 * [mass]": "moment of inertia",
    "1 / [temperature]": "expansion coefficient (1/K)",
}


@functools.cache
def _registry():
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=False)
    return ureg


# Applied to stripped text: no pattern part can backtrack over a run of spaces (linear time).
_NUMBER_THEN_UNIT = re.compile(r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)[ \t]*(.*)", re.DOTALL)


def _short(value) -> str:
    """repr of a user's value, at most about `MAX_TEXT` characters (messages never echo a whole input)."""
    r = repr(value)
    return r if len(r) <= MAX_TEXT else r[: MAX_TEXT - 5] + "...'"


def _parse(text: str, what: str):
    ureg = _registry()
    if len(text) > MAX_TEXT:
        raise InputError(f"{what}: a value string of {len(text):,} characters ({_short(text[:40])}...); expected "
                         f"a number and a unit in at most {MAX_TEXT} characters")
    m = _NUMBER_THEN_UNIT.fullmatch(text.strip())
    if m is None:
        raise InputError(f"{what}: cannot read {_short(text)} as a number followed by a unit (e.g. '611 km')")
    # pint's tokenizer is quadratic in runs of spaces: collapse them first (linear)
    number, unit = float(m.group(1)), " ".join(m.group(2).split()) or "dimensionless"
    if ("/" in unit or "*" in unit) and _OFFSET_IN_COMPOUND.search(unit):
        unit = _OFFSET_IN_COMPOUND.sub(lambda mm: "delta_deg" + mm.group(1), unit)
    try:
        # Quantity(number, unit) rather than parsing "20 degC" as a product, which pint refuses
        # for offset units
        return ureg.Quantity(number, unit)
    except Exception as exc:  # pint raises several unrelated types for bad text
        raise InputError(f"{what}: cannot read {_short(text)} as a number with units ({str(exc)[:MAX_TEXT]})") from None


def dimension_name(unit: str) -> str:
    """Human-readable name of the dimension of `unit` (e.g. ``"m"`` -> ``"length"``).

    Examples
    --------
    >>> dimension_name("W/(m**2*K)")
    'heat-transfer coefficient (W/(m^2 K))'
    """
    dim = str(_registry().Quantity(1.0, unit).dimensionality)
    return _DIMENSION_NAMES.get(dim, dim)


#: (text, SI unit) -> the converted value, for texts that converted: a process that reads many
#: scenarios (a sweep worker, the controller comparison of a run) parses each text with pint
#: once. Only successful conversions are kept (a bad value is reported every time, with its
#: `what`); bounded.
_CONVERTED: dict[tuple[str, str], float] = {}
_CONVERTED_MAX = 100_000


def to_si(value, unit: str, what: str) -> float:
    """Convert one user value to a float in the SI unit `unit`.

    Parameters
    ----------
    value : float, int or str
        A plain number (taken as already in `unit`, i.e. SI) or a string "number unit".
    unit : str
        The SI unit the caller works in, as pint understands it ("m", "rad", "W/(m**2*K)").
    what : str
        Where the value came from, for error messages (``"scenario.toml: [orbit] altitude"``).

    Returns
    -------
    float
        The value in `unit`.

    Raises
    ------
    InputError
        If the value is not a number, the string cannot be parsed, or its dimension differs.

    Examples
    --------
    >>> round(to_si("330 nmi", "m", "altitude"), 1)
    611160.0
    >>> round(to_si("2.5 Btu/(h*ft**2*degF)", "W/(m**2*K)", "h"), 3)
    14.196
    >>> to_si(3.0, "m", "altitude")
    3.0
    """
    if isinstance(value, bool):
        raise InputError(f"{what}: expected a {dimension_name(unit)} in {unit}, got a boolean {value!r}")
    if isinstance(value, (int, float, np.integer, np.floating)):
        out = float(value)
    elif isinstance(value, str) and (value, unit) in _CONVERTED:
        out = _CONVERTED[(value, unit)]
    elif isinstance(value, str) and len(value) <= MAX_TEXT and (fast := simple_units.convert(value, unit)) is not None:
        out = fast  # a product of plain units: pint's factors without building its registry
    elif isinstance(value, str):
        q = _parse(value, what)
        ureg = _registry()
        target = ureg.Unit(unit)
        if q.dimensionality != target.dimensionality:
            got = str(q.dimensionality)
            raise InputError(
                f"{what}: expected a {dimension_name(unit)} (e.g. in {unit}), got {_short(value)} "
                f"which is a {_DIMENSION_NAMES.get(got, got)}"
            )
        out = float(q.to(target).magnitude)
        if len(_CONVERTED) < _CONVERTED_MAX:
            _CONVERTED[(value, unit)] = out
    else:
        raise InputError(
            f"{what}: expected a number or a string with units ({unit}), got {type(value).__name__} {_short(value)}"
        )
    if not np.isfinite(out):
        raise InputError(f"{what}: expected a finite value, got {_short(value)}")
    return out


def to_si_array(values, unit: str, what: str) -> np.ndarray:
    """Convert a sequence of user values (numbers or strings with units) to an SI ndarray.

    A single string "1 2 3 m" is not accepted; write ``["1 m", "2 m"]`` or plain numbers.

    Examples
    --------
    >>> to_si_array(["1 km", 2.0], "m", "x")
    array([1000.,    2.])
    """
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence | np.ndarray):
        raise InputError(f"{what}: expected a list of values in {unit}, got {_short(values)}")
    return np.array([to_si(v, unit, f"{what}[{i}]") for i, v in enumerate(values)], dtype=float)
