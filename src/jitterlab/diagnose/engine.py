"""The diagnosis engine: evidence weighed against each candidate source, verdicts and a ranking.

For every source of a catalog the engine runs the tests its entry calls for and records, in
words and numbers, what each found:

necessary tests (one failure eliminates the source; one undetermined leaves it undetermined)
    frequency   does the disturbance hold energy in the source's bands?
    level       could its torque, resonantly amplified, produce the observed rates?
    character   narrowband vs broadband, against the source's spectral character
    temporal    continuous / terminator-locked / event-driven, against what it can produce
    condition   were its conditions (context channels) met while the disturbance was there?
    controller  do the control torques drive the rates (cause) or oppose and lag them (react)?
supporting tests (they raise or lower the score, never eliminate)
    axes, beats, decay, orientation

Missing data (no ``sun`` column, no torque columns, no context channel, a band above Nyquist)
makes a test ``undetermined``, never a pass. A source is ``consistent`` when all its necessary
tests pass, ``eliminated`` when one fails, ``undetermined`` otherwise. The score is the share of
the disturbance variance the source's bands can account for, discounted for undetermined and
failed tests; the ranking lists consistent sources first, then undetermined, then eliminated.

Offers
------
Check, SourceVerdict, Diagnosis     result objects (``Diagnosis.to_dict()`` is the JSON document)
diagnose(evidence, catalog)         run every test of every source

References
----------
Foster, Tinker, Nurre & Till (1995), "Determination of Disturbance Source": the process of
elimination this module automates.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from jitterlab.diagnose.catalog import Catalog, Source
from jitterlab.diagnose.evidence import (
    AXES,
    Evidence,
    band_power,
    band_variance,
    condition_mask,
    controller_phase,
    decay_of,
    line_fraction,
    significant_excess,
    terminator_share,
    torque_balance,
)

__all__ = ["Check", "SourceVerdict", "Diagnosis", "diagnose", "VERDICTS"]

VERDICTS = ("consistent", "undetermined", "eliminated")
NECESSARY = ("frequency", "level", "character", "temporal", "condition", "controller")
_SUPPORT_FACTOR = {"pass": 1.0, "undetermined": 0.8, "fail": 0.5}
_UNDETERMINED_NECESSARY_FACTOR = 0.5


@dataclasses.dataclass(frozen=True)
class Check:
    """One test of one source.

    Attributes
    ----------
    test : str
        ``frequency``, ``level``, ``character``, ``temporal``, ``condition``, ``controller``,
        ``axes``, ``beats``, ``decay`` or ``orientation``.
    status : str
        ``pass``, ``fail`` or ``undetermined``.
    necessary : bool
        True for the tests that can eliminate a source.
    text : str
        What was found, in words and numbers.
    values : Mapping[str, float]
        The numbers behind the text (units in the key names).
    """

    test: str
    status: str
    necessary: bool
    text: str
    values: Mapping[str, float] = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"test": self.test, "status": self.status, "necessary": self.necessary, "text": self.text,
                "values": dict(self.values)}


@dataclasses.dataclass(frozen=True)
class SourceVerdict:
    """The verdict on one source: ``source`` (catalog key), ``name``, ``verdict``, ``score`` 0...1,
    ``explained_fraction`` (share of the disturbance variance in its bands), ``dominant`` (its
    bands hold the strongest line), the `Check` list, and its ``bands`` as text (empty: any
    frequency)."""

    source: str
    name: str
    verdict: str
    score: float
    explained_fraction: float
    dominant: bool
    checks: tuple[Check, ...]
    bands: tuple[str, ...] = ()

    @property
    def evidence(self) -> tuple[str, ...]:
        """The checks as sentences, ``"[status] test: text"``."""
        return tuple(f"[{c.status}] {c.test}: {c.text}" for c in self.checks)

    def to_dict(self) -> dict:
        return {"source": self.source, "name": self.name, "score": self.score, "verdict": self.verdict,
                "explained_fraction": self.explained_fraction, "dominant": self.dominant,
                "bands": list(self.bands),
                "evidence": list(self.evidence), "tests": [c.to_dict() for c in self.checks]}


@dataclasses.dataclass(frozen=True)
class Diagnosis:
    """A ranked diagnosis.

    Attributes
    ----------
    catalog : str
        Catalog name.
    ranking : tuple of SourceVerdict
        Consistent sources first (by score), then undetermined, then eliminated.
    dominant_frequencies_hz : Mapping[str, float or None]
        Strongest line per axis.
    disturbance_rms_rad_s : Mapping[str, float]
        RMS of the disturbance (rate variance above the noise floor) per axis.
    warnings : tuple of str
    """

    catalog: str
    ranking: tuple[SourceVerdict, ...]
    dominant_frequencies_hz: Mapping[str, float | None]
    disturbance_rms_rad_s: Mapping[str, float]
    warnings: tuple[str, ...] = ()

    def verdict(self, source: str) -> SourceVerdict:
        """The verdict on catalog key `source`."""
        for v in self.ranking:
            if v.source == source:
                return v
        raise KeyError(source)

    def to_dict(self) -> dict:
        """The ``diagnose --json`` document: ``ranking: [{source, score, verdict, evidence}]`` and more."""
        return {"catalog": self.catalog, "ranking": [v.to_dict() for v in self.ranking],
                "dominant_frequencies_hz": dict(self.dominant_frequencies_hz),
                "disturbance_rms_rad_s": dict(self.disturbance_rms_rad_s), "warnings": list(self.warnings)}


# --------------------------------------------------------------------------------------------
# shared quantities of one record
# --------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Record:
    ev: Evidence
    cat: Catalog
    excess: np.ndarray | None  # (3, m) disturbance PSD, or None without a spectrum
    axis_var: np.ndarray  # (3,) disturbance variance per axis [(rad/s)^2]
    strongest: tuple[str, float, float] | None  # axis, frequency, amplitude of the strongest line

    @property
    def total(self) -> float:
        return float(self.axis_var.sum())

    def band_var(self, lo: float, hi: float) -> np.ndarray:
        if self.excess is not None:
            return band_variance(self.ev.spectrum, self.excess, lo, hi)
        return np.array([sum(0.5 * p.amplitude**2 for p in self.ev.peaks[ax] if lo <= p.frequency_hz <= hi)
                         for ax in AXES])

    def peaks_in(self, lo: float, hi: float):
        for ax in AXES:
            for p in self.ev.peaks[ax]:
                if lo <= p.frequency_hz <= hi:
                    yield ax, p


def _record(ev: Evidence, cat: Catalog) -> _Record:
    if ev.spectrum is not None:
        exc = significant_excess(ev.spectrum, cat.analysis.significance)
        axis_var = exc.sum(axis=1) * ev.spectrum.df
    else:
        exc = None
        axis_var = np.array([sum(0.5 * p.amplitude**2 for p in ev.peaks[ax]) for ax in AXES])
    best = None
    for ax in AXES:
        for p in ev.peaks[ax][:1]:
            if best is None or p.amplitude > best[2]:
                best = (ax, p.frequency_hz, p.amplitude)
    return _Record(ev=ev, cat=cat, excess=exc, axis_var=axis_var, strongest=best)


def _any_band(rec: _Record) -> tuple[float, float, None]:
    # A source that can act at any frequency is judged on the octave-padded span of the lines
    # (the whole record band would bury a transient under broadband noise).
    nyq = rec.ev.nyquist_hz
    freqs = [p.frequency_hz for ax in AXES for p in rec.ev.peaks[ax]]
    if not freqs:
        return 0.0, nyq, None
    return 0.5 * min(freqs), min(2.0 * max(freqs), nyq), None


def _pct(x: float) -> str:
    return f"{100.0 * x:.1f} %"


# --------------------------------------------------------------------------------------------
# necessary tests
# --------------------------------------------------------------------------------------------
def _alias_image(lo: float, hi: float, fs: float) -> tuple[float, float]:
    """Hull of the frequencies [Hz] onto which ``[lo, hi]`` (above Nyquist) folds at rate `fs`."""
    if hi - lo >= 0.5 * fs:
        return 0.0, 0.5 * fs
    f = np.linspace(lo, hi, 512)
    img = np.abs(f - fs * np.round(f / fs))
    return float(img.min()), float(img.max())


def _frequency(rec: _Record, src: Source) -> tuple[Check | None, float, list]:
    """Returns the check, the explained fraction and the bands (lo, hi, band) holding energy.

    A band (or the part of it) above Nyquist cannot be seen directly; the energy found where it
    would alias is reported, but only ever makes the test undetermined (the telemetry may have
    been filtered or averaged before sampling, and an alias is not proof). With
    ``evidence.antialiased`` nothing above Nyquist reaches the record, so such parts cannot
    explain what is in it.
    """
    ev, nyq, fs = rec.ev, rec.ev.nyquist_hz, rec.ev.sample_rate_hz
    if src.any_frequency:
        return None, 1.0, [_any_band(rec)]
    parts, energetic, hidden, aliased = [], [], [], []
    explained = alias_frac = 0.0
    min_frac = rec.cat.analysis.min_fraction
    for band in src.bands:
        label = f" [{band.label}]" if band.label else ""
        if band.low_hz < nyq:
            hi = min(band.high_hz, nyq)
            frac = float(rec.band_var(band.low_hz, hi).sum() / rec.total)
            explained += frac
            clip = f" (seen up to the {nyq:g} Hz Nyquist frequency)" if hi < band.high_hz else ""
            parts.append(f"{_pct(frac)} of the disturbance variance lies in {band.describe()}{clip}{label}")
            if frac >= min_frac:
                energetic.append((band.low_hz, hi, band))
        if band.high_hz > nyq and ev.antialiased:
            parts.append(f"above {nyq:g} Hz the band is removed by the telemetry's anti-alias filter")
        elif band.high_hz > nyq:
            h_lo = max(band.low_hz, nyq)
            a_lo, a_hi = _alias_image(h_lo, band.high_hz, fs)
            afrac = float(rec.band_var(a_lo, a_hi).sum() / rec.total)
            hidden.append(band)
            what = "the band" if band.low_hz >= nyq else f"its part above {nyq:g} Hz"
            parts.append(f"{what} ({h_lo:g}-{band.high_hz:g} Hz{label if band.low_hz >= nyq else ''}) is above "
                         f"the Nyquist frequency and would alias to {a_lo:.3g}-{a_hi:.3g} Hz, which holds "
                         f"{_pct(afrac)} of the disturbance variance")
            if afrac >= min_frac:
                aliased.append(band)
                alias_frac = max(alias_frac, afrac)
    if rec.strongest is not None:
        ax, f, _ = rec.strongest
        parts.append(f"strongest line {f:.3g} Hz about {ax}")
    vals = {"explained_fraction": explained, "alias_fraction": alias_frac}
    if energetic:
        status = "pass"
    elif hidden:
        status = "undetermined"
        if not aliased:
            parts.append("no energy at the alias either, but filtering before sampling could hide it")
    else:
        status = "fail"
    return Check("frequency", status, True, "; ".join(parts), vals), explained, energetic


def _level(rec: _Record, src: Source, energetic: list) -> Check | None:
    if src.torque_nm is None or not energetic:
        return None
    J = rec.cat.spacecraft.inertia_kgm2
    if not J:
        return Check("level", "undetermined", True,
                     "the catalog gives no spacecraft inertia, so the torque an observed rate needs is unknown")
    amp = rec.cat.spacecraft.max_amplification
    avail = src.torque_nm * amp
    worst = None
    for lo, hi, _ in energetic:
        for ax, p in rec.peaks_in(lo, hi):
            need = J[AXES.index(ax)] * 2.0 * np.pi * p.frequency_hz * p.amplitude
            if worst is None or need > worst[0]:
                worst = (need, ax, p)
    if worst is None:
        return Check("level", "undetermined", True, "no resolved line in its bands to size the torque")
    need, ax, p = worst
    text = (f"a {p.amplitude:.3g} rad/s rate line at {p.frequency_hz:.3g} Hz about {ax} needs "
            f"J w A = {need:.3g} N m on a rigid body; the source gives at most {src.torque_nm:.3g} N m "
            f"x {amp:g} resonant amplification = {avail:.3g} N m")
    vals = {"required_torque_nm": need, "available_torque_nm": avail}
    return Check("level", "pass" if need <= avail else "fail", True, text, vals)


def _character(rec: _Record, src: Source, energetic: list) -> Check | None:
    a = rec.cat.analysis
    if rec.excess is None:
        return Check("character", "undetermined", True, "no spectrum (analyze document only): narrowband vs "
                     "broadband cannot be judged")
    spec = rec.ev.spectrum
    if src.character == "broadband":
        lf = line_fraction(spec, rec.excess)
        vals = {"line_fraction": lf}
        if lf >= a.line_fraction_narrow:
            return Check("character", "fail", True,
                         f"{_pct(lf)} of the disturbance variance sits in narrow lines; a broadband source strong "
                         "enough to excite them would also have excited the other low-frequency modes", vals)
        if lf <= a.line_fraction_broad:
            return Check("character", "pass", True, f"the disturbance is broadband (only {_pct(lf)} in narrow lines)",
                         vals)
        return Check("character", "undetermined", True, f"mixed spectrum: {_pct(lf)} in narrow lines", vals)
    if src.any_frequency or not energetic:
        return None
    # energy-weighted over the bands that hold energy (a weak band must not veto a strong one)
    weights = [float(rec.band_var(lo, hi).sum()) for lo, hi, _ in energetic]
    lfs = [line_fraction(spec, rec.excess, lo, hi) for lo, hi, _ in energetic]
    lf = float(sum(w * x for w, x in zip(weights, lfs) if np.isfinite(x)) / max(sum(weights), 1e-300))
    vals = {"line_fraction": lf}
    if lf >= a.line_fraction_narrow:
        return Check("character", "pass", True, f"narrow lines hold {_pct(lf)} of the variance in its bands", vals)
    if lf <= a.line_fraction_broad:
        return Check("character", "fail", True,
                     f"the energy in its bands is broadband (only {_pct(lf)} in lines); this source produces lines", vals)
    return Check("character", "undetermined", True, f"mixed spectrum in its bands: {_pct(lf)} in lines", vals)


def _observed_temporal(rec: _Record, lo: float, hi: float):
    """Classify the band's energy in time: (kind, values, text)."""
    ev, a = rec.ev, rec.cat.analysis
    s = ev.series
    p = band_power(s, lo, hi, noise_psd=ev.spectrum.floor if ev.spectrum is not None else None)
    if not p.max() > 0:
        return "mixed", {}, "no power above the noise in the band's time history", p
    med = float(np.median(p))
    ratio = float(p.max() / med) if med > 0 else math.inf
    vals = {"peak_to_median": ratio}
    rtxt = "inf" if not math.isfinite(ratio) else f"{ratio:.3g}"
    if ratio < a.steady_ratio:
        return "continuous", vals, f"steady (peak/median band power {rtxt})", p
    if ratio <= a.transient_ratio:
        return "mixed", vals, f"neither steady nor clearly transient (peak/median {rtxt})", p
    if ev.terminators is None:
        return "transient", vals, f"transient (peak/median {rtxt}); no sun channel to time it against terminators", p
    if not ev.terminators:
        return "transient", vals, f"transient (peak/median {rtxt}); no terminator in the record", p
    e_share, t_share = terminator_share(s.t, p, ev.terminators, a.terminator_window_s)
    vals.update(terminator_energy_share=e_share, terminator_time_share=t_share)
    where = (f"{_pct(e_share)} of its energy falls between 60 s before and {a.terminator_window_s:g} s after the "
             f"{len(ev.terminators)} terminator(s); these windows cover {_pct(t_share)} of the record")
    if e_share >= a.lock_fraction and e_share >= 2.0 * t_share:
        return "terminator-locked", vals, f"terminator-locked: {where}", p
    return "event-driven", vals, f"transient but not locked to terminators: {where}", p


def _events_temporal(rec: _Record):
    """Timing from the forensics stage's events alone: (kind or None, values, text)."""
    ev, a = rec.ev, rec.cat.analysis
    transients = [e for e in ev.events if e.kind == "transient"]
    terms = [e for e in ev.events if e.kind in ("sunrise", "sunset")]
    if not transients:
        return None, {}, "the document lists no transient events"
    if not terms:
        return "transient", {}, f"{len(transients)} transient event(s); no terminator in the document"
    locked = [e for e in transients
              if any(t.t_start_s - 60.0 <= e.t_start_s <= t.t_end_s + a.terminator_window_s for t in terms)]
    share = len(locked) / len(transients)
    txt = (f"{len(locked)} of {len(transients)} transient event(s) start between 60 s before and {a.terminator_window_s:g} s "
           f"after one of {len(terms)} terminator(s)")
    return ("terminator-locked" if share >= a.lock_fraction else "event-driven"), {"locked_event_share": share}, txt


def _temporal(rec: _Record, src: Source, energetic: list) -> Check | None:
    if "any" in src.temporal or not energetic:
        return None
    if rec.ev.series is None:
        kind, v, txt = _events_temporal(rec)
        if kind is None:
            return Check("temporal", "undetermined", True, f"no time series: {txt}")
        items = [(kind, v, f"the disturbance as a whole (events of the analyze document, not per band): {txt}")]
    else:
        items = []
        for lo, hi, band in energetic:
            kind, v, txt, _ = _observed_temporal(rec, lo, hi)
            items.append((kind, v, f"{band.describe() if band is not None else 'the disturbance'}: {txt}"))
    statuses, texts, vals = [], [], {}
    for kind, v, txt in items:
        vals.update(v)
        if kind == "mixed":
            st = "undetermined"
        elif kind == "transient":
            if src.allows("event-driven"):
                st = "pass"
            elif src.allows("terminator-locked"):
                st = "undetermined"
            else:
                st = "fail"
        else:
            st = "pass" if src.allows(kind) else "fail"
        statuses.append(st)
        texts.append(txt)
    can = ", ".join(src.temporal)
    status = "fail" if "fail" in statuses else ("undetermined" if "undetermined" in statuses else "pass")
    return Check("temporal", status, True, "; ".join(texts) + f"; the source can produce: {can}", vals)


def _disturbance_power(rec: _Record, energetic: list) -> np.ndarray:
    ev = rec.ev
    floor = ev.spectrum.floor if ev.spectrum is not None else None
    return sum(band_power(ev.series, lo, hi, noise_psd=floor) for lo, hi, _ in energetic)


def _condition(rec: _Record, src: Source, energetic: list) -> Check | None:
    if not src.conditions or not energetic:
        return None
    s = rec.ev.series
    if s is None:
        return Check("condition", "undetermined", True, "no time series: the conditions cannot be checked")
    p = _disturbance_power(rec, energetic)
    tot = float(p.sum())
    if not tot > 0:
        return Check("condition", "undetermined", True,
                     "no disturbance power above the noise in its bands' time history to compare with the conditions")
    active = np.ones(s.t.shape, bool)
    missing, texts, vals = [], [], {}
    for cond in src.conditions:
        m = condition_mask(s, cond)
        if m is None:
            missing.append(cond.channel)
            continue
        active &= m
        share_time = float(m.mean())
        share_e = float(p[m].sum() / tot) if tot > 0 else float("nan")
        vals[f"{cond.channel}_time_share"] = share_time
        vals[f"{cond.channel}_energy_share"] = share_e
        texts.append(f"'{cond.doc or cond.describe()}' ({cond.describe()}) holds {_pct(share_time)} of the time and "
                     f"during {_pct(share_e)} of the disturbance energy")
    if len(missing) == len(src.conditions):
        return Check("condition", "undetermined", True,
                     f"context channel(s) {', '.join(missing)} absent: cannot tell whether "
                     + "; ".join(c.doc or c.describe() for c in src.conditions) + " held", vals)
    outside = float(p[~active].sum() / tot) if tot > 0 else float("nan")
    vals["energy_outside_conditions"] = outside
    if outside > rec.cat.analysis.condition_outside_max:
        texts.append(f"{_pct(outside)} of the disturbance energy occurred while the source could not act")
        status = "fail"
    elif missing:
        texts.append(f"channel(s) {', '.join(missing)} absent")
        status = "undetermined"
    else:
        status = "pass"
    return Check("condition", status, True, "; ".join(texts), vals)


def _controller(rec: _Record, src: Source) -> tuple[Check | None, float]:
    if not src.controller:
        return None, 0.0
    ev, a = rec.ev, rec.cat.analysis
    s = ev.series
    if s is None or s.torque_B is None:
        return Check("controller", "undetermined", True,
                     "no torque_v1..3 columns: whether the control torques oppose and lag the rates (the "
                     "controller reacts) or drive them cannot be tested"), 1.0
    tot = rec.total
    J = rec.cat.spacecraft.inertia_kgm2
    texts, vals, kinds, driven = [], {}, [], 0.0
    # Test each axis at its strongest line, if that line is a main part of the disturbance (at
    # least 10 % of the variance of the strongest line of the record): the paper's Fig. 13 test
    # is about the disturbance, not about every small closed-loop response.
    a_max = rec.strongest[2] if rec.strongest is not None else 0.0
    for i, ax in enumerate(AXES):
        if not ev.peaks[ax] or ev.peaks[ax][0].amplitude < np.sqrt(0.1) * a_max:
            continue
        share = float(rec.axis_var[i] / tot) if tot > 0 else 0.0
        f = ev.peaks[ax][0].frequency_hz
        cp = controller_phase(s, i, f)
        vals.update({f"{ax}_frequency_hz": f, f"{ax}_phase_deg": cp.phase_deg, f"{ax}_lag_deg": cp.lag_deg,
                     f"{ax}_power": cp.power, f"{ax}_coherence": cp.coherence})
        head = f"{ax} at {f:.3g} Hz: torque phase {cp.phase_deg:+.0f} deg relative to the rate"
        if not cp.coherence >= 0.5:
            kinds.append("unclear")
            texts.append(f"{head}, coherence {cp.coherence:.2f} (torque not tied to the rate)")
            continue
        if cp.power < -a.power_threshold:
            kinds.append("reacts")
            lag = (f"lags it by {cp.lag_deg:.0f} deg" if cp.lag_deg >= 0 else f"leads it by {-cp.lag_deg:.0f} deg")
            texts.append(f"{head}: the torque opposes the rate and {lag}; normalised control power "
                         f"{cp.power:+.2f}: the controller removes energy (it reacts)")
            continue
        # Torque in phase or in quadrature with the rate. Power flowing in does not prove the
        # loop is the cause: below its integrator corner a PID torque is in phase with the
        # rate while it only cancels an external torque. Decide by the torque balance: does
        # the control torque alone account for J dw/dt (then nothing else drives the motion)?
        word = "leads/pushes" if cp.power > a.power_threshold else "is in quadrature with"
        txt = f"{head}: the torque {word} the rate (normalised control power {cp.power:+.2f})"
        if not J:
            if cp.power > a.power_threshold:
                kinds.append("drives")
                driven += share
                texts.append(f"{txt}: the controller feeds energy into the oscillation (no inertia in the catalog "
                             "for the torque balance)")
            else:
                kinds.append("unclear")
                texts.append(f"{txt}; no spacecraft inertia in the catalog for the torque balance")
            continue
        rho = torque_balance(s, i, f, J[i])
        vals[f"{ax}_external_torque_ratio"] = rho
        if cp.phase_deg > 0 and rho < a.balance_max:
            kinds.append("drives")
            driven += share
            texts.append(f"{txt}; J dw/dt matches the control torque within {_pct(rho)}, so no external torque "
                         "is needed: the control loop drives the oscillation itself")
        elif rho > 1.0 / a.balance_max:
            kinds.append("reacts")
            texts.append(f"{txt}; but the control torque is balanced by an external torque {rho:.3g} x J dw/dt: "
                         "the controller is cancelling an external disturbance, not causing the motion")
        else:
            kinds.append("unclear")
            texts.append(f"{txt}; but an external torque of {rho:.2f} x J dw/dt acts too: the loop may only "
                         "be following it")
    if not kinds:
        return Check("controller", "undetermined", True, "no axis with a resolved disturbance line"), 1.0
    if "drives" in kinds:
        status = "pass"
    elif all(k == "reacts" for k in kinds):
        status = "fail"
    else:
        status = "undetermined"
    return Check("controller", status, True, "; ".join(texts), vals), (driven if status == "pass" else 1.0)


# --------------------------------------------------------------------------------------------
# supporting tests
# --------------------------------------------------------------------------------------------
def _axes(rec: _Record, energetic: list) -> list[Check]:
    out = []
    for lo, hi, band in energetic:
        if band is None or not band.axes:
            continue
        v = rec.band_var(lo, hi)
        share = float(v[[AXES.index(a) for a in band.axes]].sum() / v.sum())
        dist = ", ".join(f"{ax} {_pct(x / v.sum())}" for ax, x in zip(AXES, v))
        status = "pass" if share >= 0.5 else ("fail" if share < 0.2 else "undetermined")
        out.append(Check("axes", status, False,
                         f"{band.describe()} expected on {'/'.join(band.axes)}: {_pct(share)} there ({dist})",
                         {"expected_axes_share": share}))
    return out


def _beats(rec: _Record, src: Source, energetic: list) -> Check | None:
    if not src.beating or not energetic:
        return None
    found = [b for b in rec.ev.beats for lo, hi, _ in energetic
             if lo <= b.frequencies_hz[0] <= hi and lo <= b.frequencies_hz[1] <= hi]
    if found:
        b = max(found, key=lambda b: b.beat_period_s)
        return Check("beats", "pass", False,
                     f"beating about {b.axis}: lines {b.frequencies_hz[0]:.3g} and {b.frequencies_hz[1]:.3g} Hz, "
                     f"beat period {b.beat_period_s:.0f} s (close modes, e.g. two arrays of slightly different stiffness)",
                     {"beat_period_s": b.beat_period_s})
    return Check("beats", "undetermined", False, "no resolved pair of close lines in its bands")


def _decay(rec: _Record, src: Source, energetic: list) -> Check | None:
    if src.decay != "free" or not energetic:
        return None
    texts, statuses, vals = [], [], {}
    for lo, hi, band in energetic:
        modes = [m for m in rec.ev.modes if lo <= m.frequency_hz <= hi]
        if modes:  # identified by the forensics stage (ERA on free decays, or SSI)
            for m in modes:
                vals[f"damping_ratio_{m.frequency_hz:.3g}hz"] = m.damping_ratio
            ok = all(0.0 < m.damping_ratio < 0.1 for m in modes)
            statuses.append("pass" if ok else "fail")
            desc = ", ".join(f"{m.frequency_hz:.4g} Hz zeta {m.damping_ratio:.3g} ({m.axis})" for m in modes)
            texts.append(f"identified modes {desc}: " + ("lightly damped, as free ringing of appendage modes"
                                                         if ok else "not lightly damped free ringing"))
            continue
        if rec.ev.series is None:
            statuses.append("undetermined")
            texts.append(f"{band.describe() if band else 'band'}: no identified mode and no time series")
            continue
        pk = max((p for _, p in rec.peaks_in(lo, hi)), key=lambda p: p.amplitude, default=None)
        f = pk.frequency_hz if pk is not None else 0.5 * (lo + hi)
        beat = max((b.beat_period_s for b in rec.ev.beats
                    if lo <= b.frequencies_hz[0] <= hi and lo <= b.frequencies_hz[1] <= hi), default=None)
        d = decay_of(rec.ev.series, lo, hi, f, noise_psd=rec.ev.spectrum.floor if rec.ev.spectrum is not None else None,
                     beat_period_s=beat)
        vals[f"damping_ratio_{f:.3g}hz"] = d.damping_ratio
        if d.kind == "decaying" and 0.0 < d.damping_ratio < 0.1:
            statuses.append("pass")
            texts.append(f"{f:.3g} Hz rings down freely, zeta = {d.damping_ratio:.3g}")
        elif d.kind == "growing":
            statuses.append("fail")
            texts.append(f"{f:.3g} Hz grows (rate {d.rate_per_s:.3g} 1/s): not the free ringing of a lightly damped mode")
        else:
            statuses.append("undetermined")
            texts.append(f"{f:.3g} Hz: no clear free decay")
    status = "pass" if "pass" in statuses else ("fail" if "fail" in statuses else "undetermined")
    return Check("decay", status, False, "; ".join(texts), vals)


def _orientation(rec: _Record, src: Source, energetic: list) -> Check | None:
    if not src.orientation_channel or not energetic:
        return None
    s = rec.ev.series
    ch = src.orientation_channel
    x = s.context.get(ch.lower()) if s is not None else None
    if x is None:
        return Check("orientation", "undetermined", False, f"no '{ch}' channel: the correlation with orientation cannot be tested")
    if np.ptp(x) < np.radians(2.0):
        return Check("orientation", "undetermined", False,
                     f"'{ch}' changed by only {np.degrees(np.ptp(x)):.2g} deg during the record")
    floor = rec.ev.spectrum.floor
    split = x > np.median(x)
    dists = []
    for half in (split, ~split):
        per_axis = np.zeros(3)
        for lo, hi, _ in energetic:
            for i in range(3):
                one = dataclasses.replace(s, rate_B=np.where(np.arange(3)[:, None] == i, s.rate_B, 0.0))
                per_axis[i] += band_power(one, lo, hi, noise_psd=floor)[half].sum()
        if per_axis.sum() <= 0:
            return Check("orientation", "undetermined", False, f"no disturbance in one half of the '{ch}' range")
        dists.append(per_axis / per_axis.sum())
    d = float(0.5 * np.abs(dists[0] - dists[1]).sum())
    txt = (f"axis shares change by {_pct(d)} between the low and high halves of '{ch}' "
           f"({', '.join(f'{ax} {_pct(a)}->{_pct(b)}' for ax, a, b in zip(AXES, dists[1], dists[0]))})")
    status = "pass" if d >= 0.2 else ("fail" if d < 0.05 else "undetermined")
    return Check("orientation", status, False, txt, {"axis_share_change": d})


# --------------------------------------------------------------------------------------------
# the engine
# --------------------------------------------------------------------------------------------
def _judge(rec: _Record, key: str, src: Source) -> SourceVerdict:
    checks: list[Check] = []
    freq, explained, energetic = _frequency(rec, src)
    if freq is not None:
        checks.append(freq)
    for fn in (_level, _character, _temporal):
        c = fn(rec, src, energetic)
        if c is not None:
            checks.append(c)
    # When the frequency test cannot see the bands (above Nyquist, possibly aliased), the
    # conditions are still judged on the whole disturbance: a source that cannot act while the
    # disturbance is there is out, whatever the aliasing (paper: the disturbances were seen
    # "whether or not the fine guidance sensors were in operation").
    cond_bands = energetic if energetic or freq is None or freq.status != "undetermined" else [_any_band(rec)]
    c = _condition(rec, src, cond_bands)
    if c is not None:
        checks.append(c)
    ctrl, ctrl_share = _controller(rec, src)
    if ctrl is not None:
        checks.append(ctrl)
        explained = ctrl_share if ctrl.status == "pass" else explained
    checks.extend(_axes(rec, energetic))
    for fn in (_beats, _decay, _orientation):
        c = fn(rec, src, energetic)
        if c is not None:
            checks.append(c)
    nec = [c.status for c in checks if c.necessary]
    if "fail" in nec:
        verdict = "eliminated"
    elif "undetermined" in nec or not nec:
        verdict = "undetermined"
    else:
        verdict = "consistent"
    score = 0.0
    if verdict != "eliminated":
        score = min(explained, 1.0)
        for c in checks:
            if c.necessary and c.status == "undetermined":
                score *= _UNDETERMINED_NECESSARY_FACTOR
            elif not c.necessary:
                score *= _SUPPORT_FACTOR[c.status]
    dominant = False
    if rec.strongest is not None:
        _, f, _ = rec.strongest
        dominant = src.any_frequency or any(b.low_hz <= f <= b.high_hz for b in src.bands)
        dominant = dominant and verdict != "eliminated"
    return SourceVerdict(source=key, name=src.name, verdict=verdict, score=round(float(score), 4),
                         explained_fraction=round(float(min(explained, 1.0)), 4), dominant=bool(dominant),
                         checks=tuple(checks), bands=tuple(b.describe() for b in src.bands))


#: A spectrum with fewer one-sided bins cannot separate a disturbance from the noise: the floor
#: is the quietest 10 % of the bins (`welch_spectrum`), so 32 bins give it 3 bins to stand on.
MIN_SPECTRAL_BINS = 32


def _all_undetermined(catalog: Catalog, why: str, dom, rms, warnings) -> Diagnosis:
    """Every source undetermined for one reason, listed in catalog order (nothing ranked first)."""
    verdicts = tuple(
        SourceVerdict(k, s.name, "undetermined", 0.0, 0.0, False, (Check("frequency", "undetermined", True, why),),
                      tuple(b.describe() for b in s.bands))
        for k, s in catalog.sources.items())
    return Diagnosis(catalog.name, verdicts, dom, rms, tuple(warnings))


def diagnose(evidence: Evidence, catalog: Catalog) -> Diagnosis:
    """Judge every source of `catalog` against `evidence` and rank them.

    Parameters
    ----------
    evidence : Evidence
        From `jitterlab.diagnose.evidence.evidence_from_series` or `evidence_from_analysis`.
    catalog : Catalog
        From `jitterlab.diagnose.catalog.load_catalog`.

    Returns
    -------
    Diagnosis

    Examples
    --------
    A 0.1 Hz ring-down after a sunrise, with a weak continuous 0.35 Hz wheel line:

    >>> import numpy as np
    >>> from jitterlab.diagnose.catalog import load_catalog
    >>> from jitterlab.diagnose.evidence import evidence_from_series, series_from_arrays
    >>> t = np.arange(0.0, 3000.0, 0.2)
    >>> rng = np.random.default_rng(0)
    >>> ring = np.where(t > 1000, np.exp(-0.006 * (t - 1000)) * np.sin(2 * np.pi * 0.1 * (t - 1000)), 0.0)
    >>> rate = 1e-9 * rng.standard_normal((3, t.size))
    >>> rate[1] += 3e-7 * ring + 1e-8 * np.sin(2 * np.pi * 0.35 * t)
    >>> ev = evidence_from_series(series_from_arrays(t, rate, sun=(t > 1000).astype(float)))
    >>> d = diagnose(ev, load_catalog("hst"))
    >>> d.ranking[0].source, d.verdict("reaction_wheels").verdict
    ('solar_arrays', 'consistent')
    """
    warnings = list(evidence.warnings)
    sp = evidence.spectrum
    if sp is not None and sp.frequency_hz.size <= MIN_SPECTRAL_BINS:
        n_have = 2 * (sp.frequency_hz.size - 1)
        why = (f"record too short to tell: a {n_have}-sample spectrum; at least {2 * MIN_SPECTRAL_BINS} samples "
               f"are needed (the noise floor comes from the quietest 10 % of at least {MIN_SPECTRAL_BINS} "
               "spectral bins)")
        warnings.append(f"{why}: every source is undetermined")
        return _all_undetermined(catalog, why, {ax: None for ax in AXES}, {ax: float("nan") for ax in AXES},
                                 warnings)
    rec = _record(evidence, catalog)
    dom = {ax: (evidence.peaks[ax][0].frequency_hz if evidence.peaks[ax] else None) for ax in AXES}
    rms = {ax: float(np.sqrt(v)) for ax, v in zip(AXES, rec.axis_var)}
    if rec.total <= 0:
        if sp is not None:
            fl = ", ".join(f"{ax} {np.sqrt(f * sp.frequency_hz[-1]):.3g}" for ax, f in zip(AXES, sp.floor))
            why = (f"nothing rises above the noise floor (white-noise rms at that floor: {fl} rad/s); no source "
                   "is ranked")
        else:
            why = "nothing rises above the noise floor (no line in the analysis); no source is ranked"
        warnings.append(f"{why}: every source is undetermined")
        return _all_undetermined(catalog, why, {ax: None for ax in AXES}, rms, warnings)
    verdicts = [_judge(rec, k, s) for k, s in catalog.sources.items()]
    order = {v: i for i, v in enumerate(VERDICTS)}
    verdicts.sort(key=lambda v: (order[v.verdict], -v.score, v.source))
    return Diagnosis(catalog=catalog.name, ranking=tuple(verdicts), dominant_frequencies_hz=dom,
                     disturbance_rms_rad_s=rms, warnings=tuple(warnings))
