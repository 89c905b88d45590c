"""Results of a run against the paper's numbers: the table of the report and of the README.

Each check reads the run's ``summary.json`` document and compares one number with what
Foster, Tinker, Nurre & Till (1995) report for the corresponding configuration. A check whose
number is absent from the summary (a stage that did not run) is "n/a", never a pass.

Offers
------
PaperCheck      one row: quantity, paper value, ours, verdict
paper_checks    summary dict -> list of PaperCheck for that scenario

References
----------
Foster, Tinker, Nurre & Till, "Solar-Array-Induced Disturbance of the Hubble Space Telescope
Pointing System", J. Spacecraft and Rockets 32(4), 1995; verification.md (telemetry, pointing).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

__all__ = ["PaperCheck", "paper_checks", "CHECKS"]


@dataclasses.dataclass(frozen=True)
class PaperCheck:
    """One row of the results-against-the-paper table.

    Attributes
    ----------
    quantity : str
    paper : str
        What the paper reports.
    ours : str
        What this run gives (formatted), or "n/a".
    status : str
        "pass", "fail" or "n/a".
    """

    quantity: str
    paper: str
    ours: str
    status: str


def _get(doc: Mapping, path: str):
    node = doc
    for p in path.split("."):
        if not isinstance(node, Mapping) or p not in node:
            return None
        node = node[p]
    return node


def _num(x):
    return x if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def _range_check(quantity, paper, path, lo, hi, fmt="{:.3g}"):
    def check(doc):
        v = _num(_get(doc, path))
        if v is None:
            return PaperCheck(quantity, paper, "n/a", "n/a")
        return PaperCheck(quantity, paper, fmt.format(v), "pass" if lo <= v <= hi else "fail")

    return check


def _peak_transition(doc):
    """Largest excursion in the terminator transitions, LOS axes V2/V3 (paper: 0.1-0.2 arcsec);
    the whole-orbit peak when the run has no transition labels."""
    pk = _get(doc, "transition_peak_arcsec") or _get(doc, "pointing.peak_arcsec") or {}
    vals = [_num(pk.get(a)) for a in ("V2", "V3")]
    vals = [v for v in vals if v is not None]
    paper = "0.1-0.2 arcsec transition disturbances"
    if not vals:
        return PaperCheck("transition disturbance, peak V2/V3", paper, "n/a", "n/a")
    v = max(vals)
    # The paper's "0.1-0.2" is read off flight plots: accept 0.05-0.4 arcsec (a factor 2).
    return PaperCheck("transition disturbance, peak V2/V3", paper, f"{v:.3g} arcsec",
                      "pass" if 0.05 <= v <= 0.4 else "fail")


def _dominant(axis, f_paper, tol):
    def check(doc):
        v = _num(_get(doc, f"dominant_frequencies_hz.{axis}"))
        paper = f"{f_paper:g} Hz dominant in {axis}"
        if v is None:
            return PaperCheck(f"dominant frequency {axis}", paper, "n/a", "n/a")
        return PaperCheck(f"dominant frequency {axis}", paper, f"{v:.3g} Hz",
                          "pass" if abs(v - f_paper) <= tol else "fail")

    return check


def _beating(doc):
    v = _num(_get(doc, "loads.transition.beat_period_s"))
    paper = "beating of the two wings' ~0.1 Hz modes (10 % apart: ~50-100 s)"
    if v is None:
        return PaperCheck("beat period", paper, "n/a", "n/a")
    return PaperCheck("beat period", paper, f"{v:.3g} s", "pass" if 20.0 <= v <= 200.0 else "fail")


def _within(frac_min, label):
    def check(doc):
        v = _num(_get(doc, "pointing.fraction_within_requirement"))
        paper = f"within 0.007 arcsec {label}"
        if v is None:
            return PaperCheck("fraction of orbit within 0.007 arcsec", paper, "n/a", "n/a")
        return PaperCheck("fraction of orbit within 0.007 arcsec", paper, f"{100 * v:.1f} %",
                          "pass" if v >= frac_min else "fail")

    return check


def _worst_below(limit):
    def check(doc):
        v = _num(_get(doc, "pointing.worst_window_rms_arcsec"))
        paper = f"below {limit:g} arcsec for the whole orbit"
        if v is None:
            return PaperCheck("worst windowed LOS rms", paper, "n/a", "n/a")
        return PaperCheck("worst windowed LOS rms", paper, f"{v:.3g} arcsec", "pass" if v < limit else "fail")

    return check


def _blames_arrays(doc):
    top = _get(doc, "diagnosis.top_source")
    paper = "source: the solar arrays (thermally driven, with friction in the mechanisms)"
    if top is None:
        return PaperCheck("diagnosis of the simulated telemetry", paper, "n/a", "n/a")
    return PaperCheck("diagnosis of the simulated telemetry", paper, f"{top} ({_get(doc, 'diagnosis.top_verdict')})",
                      "pass" if top == "solar_arrays" else "fail")


def _modes_recovered(doc):
    paper = "flight-data spectra show the arrays' modes (0.1 Hz V1/V2, 0.6 Hz V3)"
    modes = _get(doc, "telemetry_analysis.modes")
    if not modes:
        return PaperCheck("analyze recovers the model's modes", paper, "n/a", "n/a")
    frac = _num(_get(doc, "telemetry_analysis.fraction_within_2pct"))
    low = _get(doc, "telemetry_analysis.lowest_modes_recovered_1pct") or {}
    txt = (f"{len(modes)} identified, {100 * (frac or 0):.0f} % within 2 % of a model mode; lowest modes "
           + ", ".join(f"{k} Hz {'found' if v else 'missed'}" for k, v in low.items()))
    # Closed-loop modes near the control bandwidth shift from the open-loop model's, so not every
    # identified mode matches: ask for 3 of 4 within 2 % and both lowest wing modes within 1 %.
    ok = frac is not None and frac >= 0.75 and bool(low) and all(low.values())
    return PaperCheck("analyze recovers the model's modes", paper, txt, "pass" if ok else "fail")


def _improves_on_baseline(doc):
    """The flown controller against the baseline flown on the same loads (controllers_compared)."""
    paper = "the control-system changes attenuated the disturbance (before/after)"
    cmp_ = _get(doc, "controllers_compared") or {}
    base = cmp_.get("baseline")
    flown = next((k for k, v in cmp_.items() if isinstance(v, Mapping) and v.get("flown")), None)
    if not isinstance(base, Mapping) or flown is None or flown == "baseline":
        return PaperCheck("improvement over the baseline controller", paper, "n/a", "n/a")
    f0, f1 = _num(base.get("fraction_within_requirement")), _num(cmp_[flown].get("fraction_within_requirement"))
    w0, w1 = _num(base.get("worst_window_rms_arcsec")), _num(cmp_[flown].get("worst_window_rms_arcsec"))
    if None in (f0, f1, w0, w1):
        return PaperCheck("improvement over the baseline controller", paper, "n/a", "n/a")
    txt = (f"{flown}: worst window {w1:.3g} vs {w0:.3g} arcsec, within {100 * f1:.1f} % vs {100 * f0:.1f} % "
           "(baseline on the same loads)")
    return PaperCheck("improvement over the baseline controller", paper, txt,
                      "pass" if f1 > f0 and w1 < w0 else "fail")


_ORBIT = [
    _range_check("orbital period", "~96.9 min at 330 n mi", "orbit.period_s", 96.5 * 60, 97.3 * 60,
                 fmt="{:.1f} s"),
    _range_check("penumbra, one crossing", "~8.5 s (17 s entering and leaving)", "orbit.penumbra_s", 7.5, 9.5,
                 fmt="{:.2f} s"),
]
_THERMAL = [
    _range_check("largest boom gradient", "near 30 °C right after sun entry", "thermal.max_gradient_K", 20.0, 40.0,
                 fmt="{:.1f} K"),
]

#: Scenario name -> the checks that apply to it (other scenarios get the orbit checks only).
CHECKS: dict[str, list[Callable[[Mapping], PaperCheck]]] = {
    "hst-1990": _ORBIT + _THERMAL + [_peak_transition, _dominant("V1", 0.1, 0.03), _dominant("V2", 0.1, 0.03),
                                     _dominant("V3", 0.6, 0.1), _beating, _modes_recovered,
                                     _blames_arrays],
    "hst-1990-phase1": _ORBIT + [_improves_on_baseline],
    # "~95 %" read as at least 90 %.
    "hst-1990-phase3": _ORBIT + [_within(0.90, "for ~95 % of the orbit"), _improves_on_baseline],
    "hst-1993": [_within(0.95, "for >= 95 % of the orbit"), _worst_below(0.012)],
}


def paper_checks(summary: Mapping) -> list[PaperCheck]:
    """The checks against the paper that apply to this run's scenario.

    Examples
    --------
    >>> rows = paper_checks({"scenario": "hst-1993", "pointing": {"fraction_within_requirement": 0.97,
    ...                                                           "worst_window_rms_arcsec": 0.02}})
    >>> [(r.quantity, r.status) for r in rows]
    [('fraction of orbit within 0.007 arcsec', 'pass'), ('worst windowed LOS rms', 'fail')]
    """
    checks = CHECKS.get(str(summary.get("scenario")), _ORBIT)
    return [c(summary) for c in checks]
