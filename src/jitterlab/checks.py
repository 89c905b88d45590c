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

Two further forms:

- ``holds = true`` (instead of a band): a metric of several parts (`Composite`), each part a
  criterion written out from the reference's words in the metric's docstring; the value is a
  compact summary of its numbers, the band column the criterion, and the check passes only when
  every part holds (``parts`` in the check's JSON says which).
- ``[[references.checks.runs]]``: the metric compares this run with other runs of the chain,
  each a built-in scenario (``scenario``, default this scenario with the run's own overrides),
  ``set`` overrides (``PATH=VALUE`` as ``--set`` reads them) and an optional last stage
  (``until``). Such a run is the chain only (no report, diagnosis, controller comparison or
  checks of its own, so never recursive); stages whose inputs equal those of a run already made
  (the main run, its controller comparisons) are reused, the others come from the stage cache
  or are computed. Without a runner (`evaluate_checks` called on a stored summary) the value of
  such a check is absent and the check fails.

Offers
------
CheckConfig, ReferencesConfig, RunConfig   the tables
METRICS                            named metrics (name -> function of the summary [, the runs])
RUN_METRICS                        metric name -> how many runs it compares with
CRITERIA                           composite metric name -> its criterion, in words
Composite                          the value of a metric of several parts
evaluate_checks(summary, refs, runner=None)
                                   -> list of {id, claim, value, band, basis, verdict, reason, metric[, parts]}
chain_runner(result, known, cache) the runner of `RunConfig` runs that `jitterlab run` uses
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from jitterlab.config import param
from jitterlab.errors import InputError

__all__ = ["CheckConfig", "ReferencesConfig", "RunConfig", "METRICS", "RUN_METRICS", "CRITERIA", "Composite",
           "evaluate_checks", "summary_value", "chain_runner", "PAPER_QUIET_BEFORE_SUNSET_S", "IN_PLANE_BAND_HZ"]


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


@dataclasses.dataclass(frozen=True)
class Composite:
    """The value of a metric of several parts.

    Attributes
    ----------
    text : str
        The numbers behind the parts, compact (the check's ``value``).
    parts : dict
        Part (its criterion in words) -> whether it holds.
    """

    text: str
    parts: Mapping[str, bool]

    @property
    def holds(self) -> bool:
        """Every part holds."""
        return bool(self.parts) and all(self.parts.values())


def _g(x) -> str:
    return f"{x:.3g}"


#: The paper's quiet period before sunset: "a quiet period was seen for 8-10 min prior to entry
#: into the Earth's shadow" (the lower end: the last 8 min of the day must be quiet).
PAPER_QUIET_BEFORE_SUNSET_S = 480.0

#: The paper's "0.6-Hz disturbance" (0.6 Hz in V3, the paper; 0.66 Hz, R10): the two
#: third-octave bands centred 0.50 and 0.63 Hz (0.447-0.708 Hz). It holds the in-plane wing
#: pair and excludes the out-of-plane modes (first pair ≈0.1-0.14 Hz, second ≈0.23 Hz).
IN_PLANE_BAND_HZ = (0.447, 0.708)


def _profile(doc):
    """(t [s], windowed LOS rms [arcsec], the profile dict) of ``jitter_profile``, or None."""
    p = summary_value(doc, "jitter_profile")
    if not isinstance(p, Mapping):
        return None
    t, v = p.get("t_s"), p.get("los_rms_arcsec")
    if not isinstance(t, (list, tuple)) or not isinstance(v, (list, tuple)) or len(t) != len(v) or not t:
        return None
    try:
        t_arr, v_arr = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        return None
    if not (np.all(np.isfinite(t_arr)) and np.all(np.isfinite(v_arr))):
        return None
    return t_arr, v_arr, p


def _segments(doc):
    """(windowed LOS rms, `jitterlab.pointing.orbit_segments` masks, requirement) or None."""
    from jitterlab.pointing import orbit_segments

    got = _profile(doc)
    if got is None:
        return None
    t, v, p = got
    vals = [_num(p.get(k)) for k in ("period_s", "sunset_s", "sunrise_s", "transition_s", "window_s",
                                     "requirement_arcsec")]
    if any(x is None for x in vals) or min(vals[0], vals[3], vals[4], vals[5]) <= 0:
        return None
    period, sunset, sunrise, transition, window, req = vals
    seg = orbit_segments(t, period=period, sunset=sunset, sunrise=sunrise, transition=transition,
                         window=window, quiet_before_sunset=PAPER_QUIET_BEFORE_SUNSET_S)
    return v, seg, req


def _day_night_pattern(doc):
    """The paper's day/night pattern of the 1990 flight data, from the run's windowed LOS rms.

    Paper (Figs. 7-8): "In general, the transition disturbances were largest, the disturbances
    subsided completely during the latter part of the day, and the night was quieter than the
    early day"; after the night-day transition the day's disturbances "had amplitudes nearly as
    large as those at the terminator", and "a quiet period was seen for 8-10 min prior to entry
    into the Earth's shadow". Read as four parts on the largest windowed LOS rms of each part of
    the orbit (`jitterlab.pointing.orbit_segments`: transitions = from half a window before a
    terminator to the control stage's ``transition_duration`` after it; early day = from the
    end of the sunrise transition to mid-day; night = between the transitions; last 8 min =
    the windows ending before sunset):

    1. transitions largest: transition ≥ early day and transition ≥ night;
    2. early day "nearly as large": early day ≥ 1/2 of the transition level;
    3. night quieter than the early day: night < early day;
    4. the last 8 min of the day quiet ("subsided completely"): no window above the pointing
       requirement (0.007 arcsec for HST).
    """
    got = _segments(doc)
    if got is None:
        return None
    v, seg, req = got
    lvl = {}
    for part in ("transition", "early_day", "night", "late_day"):
        m = seg[part]
        if not np.any(m):
            return None
        lvl[part] = float(np.max(v[m]))
    tr, early, night, late = lvl["transition"], lvl["early_day"], lvl["night"], lvl["late_day"]
    parts = {"transitions largest": tr >= early and tr >= night,
             "early day nearly as large (>= 1/2)": early >= 0.5 * tr,
             "night quieter than early day": night < early,
             "last 8 min of day quiet": late <= req}
    bad = [k for k, ok in parts.items() if not ok]
    text = (f"peak window rms: transition {_g(tr)}, early day {_g(early)}, night {_g(night)}, "
            f"last 8 min {_g(late)} arcsec; " + ("all hold" if not bad else "not: " + "; ".join(bad)))
    return Composite(text=text, parts=parts)


def _terminator_excess(doc):
    """Fraction of the windows above the pointing requirement whose centre lies in a terminator
    transition (from half a window before a terminator to the control stage's
    ``transition_duration`` after it, `jitterlab.pointing.orbit_segments`).

    Paper, the second phase-1 compensator: "excessive line-of-sight jitter occurring only during
    orbital day-night transitions (terminator crossings)". None when no window exceeds the
    requirement (then there is no excess to place, and the claim of an excess fails).
    """
    got = _segments(doc)
    if got is None:
        return None
    v, seg, req = got
    excess = v > req
    if not np.any(excess):
        return None
    return float(np.mean(seg["transition"][excess]))


def _science_fraction(doc):
    """Fraction of the orbit usable for science: the 60-s windows whose LOS rms meets the
    pointing requirement (``pointing.fraction_within_requirement``).

    Paper, the phase 3 compensator: "making science operations successful about 95 % of the
    time". The paper ties no threshold to this; the one criterion it states for an observation
    is the requirement "to hold an image stable ... to 0.007 arcsec (rms) for the duration of an
    observation", so an observation window is taken as successful when it meets it.
    """
    return _num(summary_value(doc, "pointing.fraction_within_requirement"))


def _los_band(doc, band=IN_PLANE_BAND_HZ):
    """LOS (V2 and V3 in quadrature) rms [arcsec] of the attitude in the third-octave bands whose
    centres lie inside `band` [Hz] (``attitude_band_rms_arcsec``), or None."""
    b = summary_value(doc, "attitude_band_rms_arcsec")
    if not isinstance(b, Mapping):
        return None
    fc, v2, v3 = b.get("f_centre_hz"), b.get("V2"), b.get("V3")
    if not all(isinstance(x, (list, tuple)) for x in (fc, v2, v3)) or not len(fc) == len(v2) == len(v3):
        return None
    sel = [k for k, f in enumerate(fc) if _num(f) is not None and band[0] <= f <= band[1]]
    if not sel or any(_num(v2[k]) is None or _num(v3[k]) is None for k in sel):
        return None
    return math.sqrt(sum(v2[k] ** 2 + v3[k] ** 2 for k in sel))


def _in_plane_reduction(doc, runs):
    """LOS rms in the paper's 0.6-Hz band (`IN_PLANE_BAND_HZ`) with this run's controller over
    the same with the controller of ``runs[0]``: phase 3 over phase 1 on the same SA-I arrays.

    Paper: with the second phase-1 compensator "the higher-frequency 0.6-Hz disturbance still
    presented difficulty" (Fig. 24); the phase 3 compensator succeeded "by reducing the 0.6-Hz
    disturbance as shown in Fig. 25".
    """
    a, b = _los_band(doc), _los_band(runs[0])
    if a is None or b is None or b <= 0:
        return None
    return a / b


def _unattenuated_vs_attenuated(doc, runs):
    """Worst 60-s-window LOS rms of this run's arrays flown with the baseline controller
    (``runs[0]``) over that of the original arrays with the enhanced (phase 3) controller
    (``runs[1]``).

    Paper: "The postservicing disturbances without onboard attenuation were comparable to the
    original disturbances with enhanced control-system attenuation."
    """
    a = _num(summary_value(runs[0], "pointing.worst_window_rms_arcsec"))
    b = _num(summary_value(runs[1], "pointing.worst_window_rms_arcsec"))
    if a is None or b is None or b <= 0:
        return None
    return a / b


#: HST 1993 limits (paper): "below the design requirement of 0.007 arcsec for 95% of the orbit
#: and below 0.012 arcsec for the entire orbit".
HST1993_FRACTION = 0.95
HST1993_CEILING_ARCSEC = 0.012


def _hst1993_requirement(doc, runs):
    """The paper's post-servicing pointing, three parts:

    1. the windowed LOS rms within the requirement (0.007 arcsec) for ≥ 95 % of the orbit;
    2. below 0.012 arcsec for the entire orbit (the worst window);
    3. a residual disturbance that is not sensor noise: the same run with the sensor noise off
       (``runs[0]``) keeps at least half of the worst window. The paper's residual exceeded the
       requirement 5 % of the time and reached 0.012 arcsec: a disturbance, not the sensors' floor.
    """
    frac = _num(summary_value(doc, "pointing.fraction_within_requirement"))
    worst = _num(summary_value(doc, "pointing.worst_window_rms_arcsec"))
    quiet = _num(summary_value(runs[0], "pointing.worst_window_rms_arcsec"))
    if frac is None or worst is None or quiet is None or worst <= 0:
        return None
    share = quiet / worst
    parts = {"within 0.007 arcsec for >= 95 %": frac >= HST1993_FRACTION,
             "below 0.012 arcsec always": worst <= HST1993_CEILING_ARCSEC,
             "residual not sensor noise (noise-free worst >= 1/2)": share >= 0.5}
    bad = [k for k, ok in parts.items() if not ok]
    text = (f"within requirement {_g(100 * frac)} %, worst window {_g(worst)} arcsec, noise-free worst / worst "
            f"{_g(share)}; " + ("all hold" if not bad else "not: " + "; ".join(bad)))
    return Composite(text=text, parts=parts)


def _open_loop_v1_ratio(doc, runs):
    """Peak V1 c.g. rate over max(peak V2, peak V3) of the open-loop response to the paper's
    quarter-sine tip forces (Fig. 21), in the paper's analysis geometry (``runs[0]``: the loads
    stage's ``transition`` with the arrays in the V2-V3 plane, ``sun_angle_from_v1 = 0``).

    Paper: "The response about the V1 axis was approximately two orders of magnitude smaller
    than about V2 or V3 ... because of the orientation of the solar-array tip forces along V1."
    """
    pk = summary_value(runs[0], "loads.transition.peak_rate_arcsec_s") or {}
    v1, v2, v3 = (_num(pk.get(a)) if isinstance(pk, Mapping) else None for a in ("V1", "V2", "V3"))
    if v1 is None or v2 is None or v3 is None or max(v2, v3) <= 0:
        return None
    return v1 / max(v2, v3)


#: Named metrics (the others are dotted paths into the summary). A metric of `RUN_METRICS` is a
#: function of the summary and the list of its runs' summaries.
METRICS: Mapping[str, Callable[..., Any]] = {
    "transition_peak_los_arcsec": _transition_peak_los,
    "improvement_over_baseline": _improvement,
    "modes_recovered_fraction": _modes_recovered,
    "first_flexible_mode_hz": _first_flexible_hz,
    "first_mode_split": _first_mode_split,
    "diagnosis_top_source": _diagnosis_top,
    "day_night_pattern": _day_night_pattern,
    "terminator_excess_fraction": _terminator_excess,
    "science_fraction": _science_fraction,
    "in_plane_band_reduction": _in_plane_reduction,
    "unattenuated_vs_attenuated": _unattenuated_vs_attenuated,
    "hst1993_requirement": _hst1993_requirement,
    "open_loop_v1_ratio": _open_loop_v1_ratio,
}

#: Metric -> the number of runs (``[[references.checks.runs]]``) it compares this run with.
RUN_METRICS: Mapping[str, int] = {
    "in_plane_band_reduction": 1,
    "unattenuated_vs_attenuated": 2,
    "hst1993_requirement": 1,
    "open_loop_v1_ratio": 1,
}

#: Composite metric -> its criterion in words (the band column of a ``holds = true`` check).
CRITERIA: Mapping[str, str] = {
    "day_night_pattern": "peak window rms: transition >= early day >= transition/2; night < early day; "
                         "last 8 min of day <= requirement",
    "hst1993_requirement": ">= 95 % within 0.007 arcsec; worst window <= 0.012 arcsec; noise-free worst >= "
                           "1/2 of worst",
}


@dataclasses.dataclass(frozen=True, kw_only=True)
class RunConfig:
    """One ``[[references.checks.runs]]`` entry: another run of the chain a metric compares with."""

    scenario: str = param("", doc="a built-in scenario name; empty: this scenario, with the run's own overrides")
    set: tuple[str, ...] = param((), doc="PATH=VALUE overrides, read as --set reads them")
    until: str = param("", doc="the last stage to run (empty: the whole chain)")

    def __post_init__(self):
        from jitterlab.config import builtin_scenarios
        from jitterlab.constants import STAGES

        if self.scenario and self.scenario not in builtin_scenarios():
            raise InputError(f"runs scenario: expected a built-in scenario ({', '.join(builtin_scenarios())}), "
                             f"got {self.scenario[:100]!r}")
        if self.until and self.until not in STAGES:
            raise InputError(f"runs until: expected one of {', '.join(STAGES)}, got {self.until[:100]!r}")
        if len(self.set) > 32:
            raise InputError(f"runs set: expected at most 32 overrides, got {len(self.set)}")
        self.overrides()  # PATH=VALUE form checked now

    def overrides(self) -> dict:
        """The ``set`` entries as an overrides mapping (`jitterlab.config.apply_overrides`)."""
        from jitterlab.cli._common import parse_set

        try:
            return parse_set(self.set)
        except InputError as exc:
            raise InputError(f"runs set: {str(exc).removeprefix('--set: ')}") from None

    def label(self) -> str:
        """A short description for progress messages."""
        what = self.scenario or "this scenario"
        return " ".join(x for x in (what, ", ".join(self.set), f"until {self.until}" if self.until else "") if x)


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
    holds: bool = param(False, doc="true: a metric of several parts (jitterlab.checks.CRITERIA) that must all hold, "
                                   "instead of a band")
    runs: tuple[RunConfig, ...] = param((), doc="other runs of the chain the metric compares with "
                                               "([[references.checks.runs]])")

    def __post_init__(self):
        if not self.id or not self.id.replace("_", "").replace("-", "").isalnum():
            raise InputError(f"id: expected letters, digits, '_' or '-', got {self.id!r}")
        if (bool(self.band) + bool(self.equals) + bool(self.holds)) != 1:
            raise InputError(f"{self.id}: give one of band = [low, high], equals = \"...\" or holds = true")
        if self.holds and self.metric not in CRITERIA:
            raise InputError(f"{self.id} holds: metric {self.metric!r} is not one of several parts "
                             f"(expected one of {', '.join(CRITERIA)})")
        if not self.holds and self.metric in CRITERIA:
            raise InputError(f"{self.id}: metric {self.metric!r} has several parts: give holds = true")
        want = RUN_METRICS.get(self.metric, 0)
        if len(self.runs) != want:
            raise InputError(f"{self.id} runs: metric {self.metric!r} compares with {want} other run(s), "
                             f"got {len(self.runs)}")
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


def evaluate_checks(summary: Mapping, references: ReferencesConfig | None,
                    runner: Callable[[RunConfig], Mapping] | None = None) -> list[dict]:
    """The verdicts of a run on the checks its scenario declares (none without ``[references]``).

    Parameters
    ----------
    summary : Mapping
        The run's ``summary.json`` document.
    references : ReferencesConfig or None
    runner : callable, optional
        `RunConfig` -> the summary of that run (`chain_runner`). Without it, a check that
        compares with other runs has no value (and fails).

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
        extra: dict = {}
        if c.runs:
            runs = [runner(r) for r in c.runs] if runner is not None else None
            value = fn(summary, runs) if fn is not None and runs is not None else None
        else:
            value = fn(summary) if fn is not None else summary_value(summary, c.metric)
        if c.holds:
            ok = isinstance(value, Composite) and value.holds
            band: Any = CRITERIA[c.metric]
            if isinstance(value, Composite):
                extra["parts"] = dict(value.parts)
                value = value.text
            else:
                value = None
        elif c.equals:
            ok = value is not None and str(value) == c.equals
            band = c.equals
        else:
            v = _num(value)
            value = v
            ok = v is not None and c.band[0] <= v <= c.band[1]
            band = list(c.band)
        verdict = "pass" if ok else ("expected-fail" if c.expected == "fail" else "fail")
        out.append({"id": c.id, "claim": c.claim, "value": value, "band": band, "basis": c.basis,
                    "verdict": verdict, "metric": c.metric, "reason": c.reason, **extra})
    return out


def chain_runner(result=None, *, scenario=None, known=(), cache=None, on_run: Callable[[str], None] | None = None,
                 executor=None):
    """The runner `jitterlab run` gives `evaluate_checks`: each `RunConfig` as a chain run.

    Parameters
    ----------
    result : jitterlab.chain.ChainResult, optional
        The main run: a `RunConfig` without ``scenario`` starts from its scenario (the run's own
        overrides and seed included).
    scenario : jitterlab.config.Scenario, optional
        That scenario without a main run (yet): default ``result.scenario``.
    known : iterable of ChainResult or (Scenario, Future of ChainResult)
        Runs already made or under way (the controller comparisons): a stage whose cache key
        (its inputs and its upstream stages', `jitterlab.cache.stage_keys`) equals one of theirs
        is reused (a run under way is waited for only when one of its stages matches).
    cache : jitterlab.cache.StageCache, optional
        For the stages that must be computed.
    on_run : callable, optional
        Called with the run's label when a run starts (progress).
    executor : concurrent.futures.Executor, optional
        Where ``runner.prefetch(rc)`` starts a run ahead of its use (e.g. threads beside the
        main run); without one, a run is made when first asked for.

    Returns
    -------
    callable
        `RunConfig` -> the run's summary (`jitterlab.chain.ChainResult.summary`); each distinct
        run is made once. Its ``prefetch(rc)`` starts the run without waiting for it;
        ``add_known(item)`` adds to `known` (for the runs that start after it);
        ``scenario_of(rc)`` is the scenario the run flies.
    """
    import concurrent.futures
    import threading

    memo: dict = {}
    lock = threading.RLock()
    pool = [(r.scenario, r) if not isinstance(r, tuple) else r for r in (result, *known) if r is not None]

    def future(rc: RunConfig):
        key = (rc.scenario, rc.set, rc.until)
        with lock:
            fut = memo.get(key)
            if fut is None and executor is not None:
                fut = memo[key] = executor.submit(compute, rc)
            elif fut is None:
                fut = memo[key] = concurrent.futures.Future()
                try:
                    fut.set_result(compute(rc))
                except Exception as exc:  # delivered by .result(), as a direct call would raise it
                    fut.set_exception(exc)
        return fut

    def run(rc: RunConfig) -> dict:
        return future(rc).result()

    def prefetch(rc: RunConfig) -> None:
        if executor is not None:
            future(rc)

    def scenario_of(rc: RunConfig):
        from jitterlab.config import apply_overrides, load_scenario, scenario_from_raw

        over = rc.overrides()
        if rc.scenario:
            return load_scenario(rc.scenario, over or None)
        if scenario is not None or result is not None:
            base = scenario if scenario is not None else result.scenario
            return scenario_from_raw(apply_overrides(base.raw, over, where=f"{base.source} (check run)"),
                                     base.source, base.name)
        raise InputError("a check's run of this scenario needs the main run (chain_runner(result))")

    def compute(rc: RunConfig) -> dict:
        from jitterlab.cache import stage_keys
        from jitterlab.chain import STAGES, run_chain

        sc = scenario_of(rc)
        if on_run is not None:
            on_run(rc.label())
        want = stage_keys(sc)
        reuse: dict = {}
        with lock:
            known_now = list(pool)
        for sc_r, r in known_now:
            pending = isinstance(r, concurrent.futures.Future)
            have = stage_keys(sc_r, present=None if pending else [n for n in STAGES if getattr(r, n) is not None])
            match = [n for n in STAGES if n not in reuse and want[n] is not None and want[n] == have[n]]
            if match and pending:
                r = r.result()
            for n in match:
                if getattr(r, n) is not None:
                    reuse[n] = getattr(r, n)
        res = run_chain(sc, until=rc.until or None, reuse=reuse, cache=cache)
        return res.summary()

    def add_known(item) -> None:
        with lock:
            pool.append((item.scenario, item) if not isinstance(item, tuple) else item)

    run.prefetch = prefetch
    run.add_known = add_known
    run.scenario_of = scenario_of
    return run
