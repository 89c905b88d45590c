"""One number format for the report's tables, captions and figure legends.

Offers
------
format_value(value, key=None)   text of a summary value: 4 significant digits, fractions (keys
                                ending in ``fraction`` or ``fraction_within_requirement``) as a
                                percentage with one decimal, ``—`` for missing / non-finite
unit_of(key)                    the unit a summary key names by its suffix (``_hz`` -> "Hz")
"""

from __future__ import annotations

import math
from collections.abc import Mapping

__all__ = ["format_value", "format_percent", "unit_of"]

_SUFFIX_UNITS = (("_arcsec_s", "arcsec/s"), ("_rad_s", "rad/s"), ("_K_per_s", "K/s"), ("_arcsec", "arcsec"),
                 ("_hz", "Hz"), ("_db", "dB"), ("_deg", "deg"), ("_s", "s"), ("_K", "K"), ("_m", "m"),
                 ("_N", "N"), ("_kg", "kg"))


def unit_of(key: str) -> str:
    """Unit named by a summary key's suffix, "" if none.

    Examples
    --------
    >>> unit_of("gain_margin_db"), unit_of("period_s"), unit_of("label")
    ('dB', 's', '')
    """
    for suf, unit in _SUFFIX_UNITS:
        if key.endswith(suf):
            return unit
    return ""


def format_percent(x: float) -> str:
    """A fraction as a percentage with one decimal: 0.627119 -> '62.7 %'."""
    return f"{100.0 * x:.1f} %"


def format_value(value, key: str | None = None) -> str:
    """Text of one value for the report.

    Examples
    --------
    >>> format_value(0.627119, "fraction_within_requirement"), format_value(20.111471)
    ('62.7 %', '20.11')
    >>> format_value(3.4e-8), format_value(float("inf")), format_value(None), format_value([0.1, 0.12])
    ('3.4e-08', '∞', '—', '0.1, 0.12')
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        if math.isinf(value):
            return "∞" if value > 0 else "−∞"
        if key and key.endswith("fraction") or (key or "").startswith("fraction"):
            return format_percent(value)
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        if all(not isinstance(v, (Mapping, list, tuple)) for v in value):
            items = [format_value(v, key) for v in value[:8]]
            return ", ".join(items) + (f", … ({len(value)} values)" if len(value) > 8 else "")
        return f"{len(value)} entries"
    return str(value)
