"""The run's reference checks as table rows (the report's table and the README's).

The checks themselves are data: each scenario declares the observations it cites in its
``[references]`` table (`jitterlab.checks`), and ``run`` writes their verdicts to
``summary.json`` under ``checks``. A scenario without references has no rows.

Offers
------
PaperCheck      one row: quantity, the reference's claim with its band, ours, verdict, basis
paper_checks    summary dict -> list of PaperCheck
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

__all__ = ["PaperCheck", "paper_checks", "format_band", "format_value"]


@dataclasses.dataclass(frozen=True)
class PaperCheck:
    """One row of the reference-checks table.

    Attributes
    ----------
    quantity : str
        The check's id.
    paper : str
        What the reference says, with the band that is checked.
    ours : str
        What this run gives (formatted), or "n/a".
    status : str
        "pass", "fail" or "expected-fail".
    basis : str
        "predicted" or "fitted".
    reason : str
        Why a check is expected to fail, or how its band was read.
    """

    quantity: str
    paper: str
    ours: str
    status: str
    basis: str = "predicted"
    reason: str = ""


def format_value(v) -> str:
    """A check's value for a table: 4 significant digits, "n/a" when absent."""
    if v is None:
        return "n/a"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def format_band(band) -> str:
    """A check's band: ``[low, high]`` as "low … high", a text value as itself."""
    if isinstance(band, (list, tuple)) and len(band) == 2:
        return f"{band[0]:.4g} … {band[1]:.4g}"
    return str(band)


def paper_checks(summary: Mapping) -> list[PaperCheck]:
    """Rows for the ``checks`` of a run's summary (none when the scenario declares none).

    Examples
    --------
    >>> rows = paper_checks({"checks": [{"id": "p", "claim": "8.5 s", "value": 8.61, "band": [7.5, 9.5],
    ...                                  "basis": "predicted", "verdict": "pass"}]})
    >>> [(r.quantity, r.paper, r.ours, r.status) for r in rows]
    [('p', '8.5 s (band 7.5 … 9.5)', '8.61', 'pass')]
    """
    out = []
    for c in summary.get("checks") or ():
        out.append(PaperCheck(quantity=str(c.get("id")), paper=f"{c.get('claim')} (band {format_band(c.get('band'))})",
                              ours=format_value(c.get("value")), status=str(c.get("verdict")),
                              basis=str(c.get("basis", "predicted")), reason=str(c.get("reason", ""))))
    return out
