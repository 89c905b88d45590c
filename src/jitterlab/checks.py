"""Reference checks: the observations a scenario declares, and the run's verdict on each.

A scenario that cites observations (the HST scenarios cite the paper) lists them in its
``[references]`` table; a scenario with none gets no verdicts. Each check names a metric of
the run's summary, the band the observation allows and whether the run *predicts* it or the
value depends on an estimate *fitted* to it::

    [references]
    source = "Foster, Tinker, Nurre & Till 1995 (NASA TP-3556)"

    [[references.checks]]
    id = "penumbra_duration"
    claim = "≈8.5 s per crossing at 330 n mi, beta = 0"
    metric = "orbit.penumbra_s"        # a dotted path into summary.json, or a name of METRICS
    band = [7.5, 9.5]                  # inclusive, plain numbers in the metric's unit (its key says which)
    basis = "predicted"                # "fitted" when a value CHOSEN TO MATCH feeds it
    expected = "pass"                  # "fail" (with a reason) for a known shortfall

The verdict is ``pass`` (value within the band), ``fail``, or ``expected-fail`` (outside the
band, declared as a known shortfall with its reason). A metric the run did not produce fails.

Offers
------
CheckConfig, ReferencesConfig     the tables
METRICS                            named composite metrics (name -> function of the summary)
evaluate_checks(summary, refs)     -> list of {id, claim, value, band, basis, verdict, reason, metric}
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

from jitterlab.config import param
from jitterlab.errors import InputError

__all__ = ["CheckConfig", "ReferencesConfig", "METRICS", "evaluate_checks", "summary_value"]


def summary_value(doc: Mapping, path: str):
    """The value at a dotted `path` of a summary document (list items by index), else None.

    Examples
    --------
    >>> summary_value({"a": {"b": [1, {"c": 2}]}}, "a.b.1.c")
    2
    """
    node: Any = doc
    for p in path.split("."):
        if isinstance(node, Mapping) and p in node:
            node = node[p]
        elif isinstance(node, (list, tuple)) and p.lstrip("-").isdigit() and -len(node) <= int(p) < len(node):
            node = node[int(p)]
        else:
            return None
    return node


def _num(x):
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def _transition_peak_los(doc):
    """Largest closed-loop excursion within the terminator transitions on the LOS axes V2/V3 [arcsec]."""
    pk = summary_value(doc, "transition_peak_arcsec") or {}
    vals = [_num(pk.get(a)) for a in ("V2", "V3")]
    vals = [v for v in vals if v is not None]
    return max(vals) if vals else None


def _improvement(doc):
    """1 when the flown controller beats the baseline flown on the same loads (both a larger
    fraction within the requirement and a smaller worst window), else 0."""
    cmp_ = summary_value(doc, "controllers_compared") or {}
    base = cmp_.get("baseline")
    flown = next((k for k, v in cmp_.items() if isinstance(v, Mapping) and v.get("flown")), None)
    if not isinstance(base, Mapping) or flown in (None, "baseline"):
        return None
    f0, f1 = _num(base.get("fraction_within_requirement")), _num(cmp_[flown].get("fraction_within_requirement"))
    w0, w1 = _num(base.get("worst_window_rms_arcsec")), _num(cmp_[flown].get("worst_window_rms_arcsec"))
    if None in (f0, f1, w0, w1):
        return None
    return 1.0 if (f1 > f0 and w1 < w0) else 0.0


def _modes_recovered(doc):
    """Fraction of the identified modes within 2 % of a model mode, 0 unless both lowest model
    modes (one per wing) are found within 1 %."""
    frac = _num(summary_value(doc, "telemetry_analysis.fraction_within_2pct"))
    low = summary_value(doc, "telemetry_analysis.lowest_modes_recovered_1pct") or {}
    if frac is None or not low:
        return None
    return frac if all(low.values()) else 0.0


def _first_flexible_hz(doc):
    """Lowest flexible coupled mode [Hz]."""
    modes = summary_value(doc, "modes") or []
    f = [m.get("frequency_hz") for m in modes if not str(m.get("label", "")).startswith("rigid")]
    f = [x for x in f if _num(x) is not None]
    return min(f) if f else None


def _first_mode_split(doc):
    """Relative split of the two lowest out-of-plane wing modes (f2 − f1)/f1 of different wings."""
    modes = summary_value(doc, "modes") or []
    first: dict = {}
    for m in modes:
        lab = str(m.get("label", ""))
        if " wing out-of-plane " in lab and not lab.startswith("both"):
            wing = lab.split(" wing ")[0]
            first.setdefault(wing, m.get("frequency_hz"))
    f = sorted(v for v in first.values() if _num(v) is not None)
    return (f[1] - f[0]) / f[0] if len(f) >= 2 else None


def _diagnosis_top(doc):
    """Identifier of the source the diagnosis of the run's own telemetry ranks first."""
    return summary_value(doc, "diagnosis.top_source")


#: Named composite metrics (the others are dotted paths into the summary).
METRICS: Mapping[str, Callable[[Mapping], Any]] = {
    "transition_peak_los_arcsec": _transition_peak_los,
    "improvement_over_baseline": _improvement,
    "modes_recovered_fraction": _modes_recovered,
    "first_flexible_mode_hz": _first_flexible_hz,
    "first_mode_split": _first_mode_split,
    "diagnosis_top_source": _diagnosis_top,
}


@dataclasses.dataclass(frozen=True, kw_only=True)
class CheckConfig:
    """One ``[[references.checks]]`` entry."""

    id: str = param(doc="identifier (stable, for scripts)")
    claim: str = param(doc="what the reference says, in its words where possible")
    metric: str = param(doc="dotted path into summary.json, or a name of jitterlab.checks.METRICS")
    band: tuple[float, ...] = param((), doc="[low, high] the observation allows (inclusive), plain numbers in the metric's unit")
    equals: str = param("", doc="for a text metric: the value the observation names (instead of a band)")
    basis: str = param("predicted", choices=("predicted", "fitted"),
                       doc="'fitted': a value chosen or fitted to match this observation feeds it")
    expected: str = param("pass", choices=("pass", "fail"), doc="'fail': a known shortfall (give the reason)")
    reason: str = param("", doc="why the check is expected to fail, or how its band was read")

    def __post_init__(self):
        if not self.id or not self.id.replace("_", "").replace("-", "").isalnum():
            raise InputError(f"id: expected letters, digits, '_' or '-', got {self.id!r}")
        if bool(self.band) == bool(self.equals):
            raise InputError(f"{self.id}: give either band = [low, high] or equals = \"...\"")
        if self.band and (len(self.band) != 2 or not self.band[0] <= self.band[1]):
            raise InputError(f"{self.id} band: expected [low, high] with low <= high, got {list(self.band)}")
        if self.expected == "fail" and not self.reason:
            raise InputError(f"{self.id} reason: an expected failure needs its reason")


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReferencesConfig:
    """The ``[references]`` table: the observations the scenario cites."""

    source: str = param("", doc="the publication or data set the checks cite")
    checks: tuple[CheckConfig, ...] = param((), doc="the checks ([[references.checks]])")

    def __post_init__(self):
        ids = [c.id for c in self.checks]
        dup = {i for i in ids if ids.count(i) > 1}
        if dup:
            raise InputError(f"checks: duplicate id {sorted(dup)[0]!r}")


def evaluate_checks(summary: Mapping, references: ReferencesConfig | None) -> list[dict]:
    """The verdicts of a run on the checks its scenario declares (none without ``[references]``).

    Examples
    --------
    >>> refs = ReferencesConfig(checks=(CheckConfig(id="p", claim="8.5 s", metric="orbit.penumbra_s",
    ...                                             band=(7.5, 9.5)),))
    >>> [(c["id"], c["verdict"]) for c in evaluate_checks({"orbit": {"penumbra_s": 8.61}}, refs)]
    [('p', 'pass')]
    >>> evaluate_checks({}, None)
    []
    """
    if references is None:
        return []
    out = []
    for c in references.checks:
        fn = METRICS.get(c.metric)
        value = fn(summary) if fn is not None else summary_value(summary, c.metric)
        if c.equals:
            ok = value is not None and str(value) == c.equals
            band: Any = c.equals
        else:
            v = _num(value)
            value = v
            ok = v is not None and c.band[0] <= v <= c.band[1]
            band = list(c.band)
        verdict = "pass" if ok else ("expected-fail" if c.expected == "fail" else "fail")
        out.append({"id": c.id, "claim": c.claim, "value": value, "band": band, "basis": c.basis,
                    "verdict": verdict, "metric": c.metric, "reason": c.reason})
    return out
