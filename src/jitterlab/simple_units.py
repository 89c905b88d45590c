"""Conversion of simple unit texts without pint's registry (which takes about a second to build).

`jitterlab.units.to_si` tries this first. A text qualifies when its unit is a product or
quotient of the units in `UNITS`, each with an optional numeric power (``"kg*m**2"``,
``"N*m*s/rad"``, ``"rad/s**0.5"``), with at most one ``/`` and parentheses only around the
whole denominator; the imperial units (inch, ft, lbf, psi, Btu) and nmi only alone, or in the
whole compounds of `COMPOUNDS` (``"2.5 Btu/(h*ft**2*degF)"``, ``"0.01 lbf*inch"``). Anything else
(``"20 degC"``, ``"1 lbf*ft"``, a misspelt unit, a dimension mismatch) returns None and goes through pint,
which also words the error messages. Every conversion
equals pint's to the bit (test ``tests/test_simple_units.py``), so a chain run is unchanged;
the dimensions are those of pint with the radian dimensionless.

Offers
------
convert(text, unit)    "number unit" -> float in `unit`, or None when not a simple text
UNITS                  name -> (factor to SI, dimension exponents over m, kg, s, K)
COMPOUNDS              whole imperial compound units -> (pint's factor to SI, dimensions)
"""

from __future__ import annotations

import math
import re

__all__ = ["convert", "UNITS", "COMPOUNDS"]

_INCH = 0.0254

#: name -> (factor to SI, exponents of (m, kg, s, K)); the radian and its multiples are
#: dimensionless, as in pint.
UNITS: dict[str, tuple[float, tuple[float, float, float, float]]] = {
    "m": (1.0, (1, 0, 0, 0)), "mm": (1e-3, (1, 0, 0, 0)), "cm": (1e-2, (1, 0, 0, 0)),
    "km": (1e3, (1, 0, 0, 0)), "um": (1e-6, (1, 0, 0, 0)), "nmi": (1852.0, (1, 0, 0, 0)),
    "inch": (_INCH, (1, 0, 0, 0)), "ft": (0.30479999999999996, (1, 0, 0, 0)),  # pint: 12 × 0.0254
    "kg": (1.0, (0, 1, 0, 0)), "g": (1e-3, (0, 1, 0, 0)),
    "s": (1.0, (0, 0, 1, 0)), "ms": (1e-3, (0, 0, 1, 0)), "min": (60.0, (0, 0, 1, 0)),
    "h": (3600.0, (0, 0, 1, 0)),
    "Hz": (1.0, (0, 0, -1, 0)),
    "N": (1.0, (1, 1, -2, 0)), "lbf": (4.4482216152605005, (1, 1, -2, 0)),  # pint's float
    "J": (1.0, (2, 1, -2, 0)), "W": (1.0, (2, 1, -3, 0)),
    "Pa": (1.0, (-1, 1, -2, 0)),
    # pint's float for lbf/inch² (computed in its own order; lbf / inch**2 here is 1 ulp off)
    "psi": (6894.7572931683635, (-1, 1, -2, 0)),
    "K": (1.0, (0, 0, 0, 1)), "Btu": (1055.056, (2, 1, -2, 0)),
    "rad": (1.0, (0, 0, 0, 0)), "mrad": (1e-3, (0, 0, 0, 0)), "urad": (1e-6, (0, 0, 0, 0)),
    "deg": (math.pi / 180.0, (0, 0, 0, 0)), "arcmin": (0.00029088820866572163, (0, 0, 0, 0)),  # pint's float
    "arcsec": (math.pi / 648000.0, (0, 0, 0, 0)),
}

#: Compound units of the imperial tables as one factor each (normalised text: no spaces, ``^``
#: for ``**``): pint's own conversion of one unit, to which pint's conversion of any value is
#: the value times that factor (checked to the bit on random values against pint,
#: tests/test_simple_units.py). degF is a temperature difference here, as `jitterlab.units`
#: reads it in a heat-transfer coefficient.
COMPOUNDS: dict[str, tuple[float, tuple[float, float, float, float]]] = {
    "Btu/(h*ft^2*degF)": (5.678264134306047, (0, 1, -3, -1)),   # -> W/(m²·K)
    "lbf*inch": (0.11298482902761671, (2, 1, -2, 0)),           # -> N·m (the diagnosis catalogs' torques)
}

_NUMBER = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)[ \t]*([A-Za-z][A-Za-z0-9_*/. ()]*)?\s*")
#: Units whose factor is not a short decimal: pint multiplies a compound's factors in an order of
#: its own, so a product of them can differ from pint's by an ulp, which a stick-slip friction
#: model downstream amplifies to visible differences. Alone they convert exactly as pint does;
#: inside a compound unit they are left to pint.
_ALONE_ONLY = {"inch", "ft", "lbf", "psi", "Btu", "nmi"}
_FACTOR = re.compile(r"([A-Za-z]+)(?:\^([-+]?\d+(?:\.\d+)?))?")


def _unit(text: str):
    """(factor, dims) of a simple unit expression, or None."""
    text = text.replace(" ", "").replace("**", "^")
    if text in COMPOUNDS:
        return COMPOUNDS[text]
    if not text or text.count("/") > 1:
        return None
    num, slash, den = text.partition("/")
    if den.startswith("(") and den.endswith(")"):
        den = den[1:-1]
    if "(" in num + den or ")" in num + den:
        return None
    compound = bool(slash) or "*" in text or "^" in text
    factor = 1.0
    dims = [0.0, 0.0, 0.0, 0.0]
    for part, sign in ((num, 1.0), (den, -1.0)):
        if sign < 0 and not slash:
            break
        if not part:
            return None
        for tok in part.split("*"):
            m = _FACTOR.fullmatch(tok)
            if m is None or m.group(1) not in UNITS or (compound and m.group(1) in _ALONE_ONLY):
                return None
            f, d = UNITS[m.group(1)]
            p = sign * (float(m.group(2)) if m.group(2) else 1.0)
            factor *= f ** p
            for i in range(4):
                dims[i] += p * d[i]
    return factor, tuple(dims)


def convert(text: str, unit: str):
    """``"number unit"`` -> the number in `unit`, or None when either is not a simple unit text.

    Examples
    --------
    >>> convert("330 nmi", "m")
    611160.0
    >>> convert("2.5 Btu/(h*ft**2*degF)", "W/(m**2*K)")
    14.195660335765117
    >>> convert("2.5 Btu*ft", "J*m") is None
    True
    >>> convert("20 degC", "K") is None
    True
    """
    m = _NUMBER.fullmatch(text)
    if m is None or m.group(2) is None:
        return None
    src, dst = _unit(m.group(2)), _unit(unit)
    if src is None or dst is None or any(abs(a - b) > 1e-12 for a, b in zip(src[1], dst[1])):
        return None
    if src[0] == dst[0]:
        return float(m.group(1))  # same scale: the number as written, no rounding
    return float(m.group(1)) * (src[0] / dst[0])
