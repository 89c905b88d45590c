"""Events in telemetry: terminator crossings, transient onsets, manoeuvres, phase segments.

Terminators come from a ``sun`` column (illumination crossing 0.5), or from a given circular
orbit (altitude, β and the record time of orbital noon, via `jitterlab.orbit`). Transients are
onsets of large oscillation: the centred 20-s windowed rms of the body rates rising above
`on_factor` times the record's quiet level (its 10th percentile). Manoeuvres are sustained
rates (the 10-s moving mean, not the oscillation) above a threshold; they are masked with a
settling margin. Each sample then gets one phase label of `jitterlab.pointing.PHASES`:
``transition`` (from a terminator for `transition_s`, the paper's 3–5 min, or inside a detected
transient when there is no illumination information), else ``quiet`` when the windowed rms is
below `quiet_factor` × the quiet level, else ``day`` / ``night`` (``quiet`` when day/night is
unknown).

Offers
------
Event                  one event (t_start_s, t_end_s, kind)
terminators_from_sun   sun column -> sunrise/sunset events
sun_from_orbit         illumination from a circular orbit (OrbitConfig) and the time of noon
detect_transients      onset/end of large oscillations
detect_manoeuvres      sustained slews -> events + boolean mask (True = usable)
label_phases           per-sample phase labels
find_events            all of the above -> `EventSet`
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jitterlab.errors import InputError
from jitterlab.pointing import sliding_rms

__all__ = ["Event", "EventSet", "terminators_from_sun", "sun_from_orbit", "detect_transients",
           "detect_manoeuvres", "label_phases", "find_events", "runs"]


@dataclasses.dataclass(frozen=True)
class Event:
    """An event: start and end time [s] (equal for an instant) and its kind."""

    t_start_s: float
    t_end_s: float
    kind: str

    def as_dict(self) -> dict:
        return {"t_start_s": self.t_start_s, "t_end_s": self.t_end_s, "kind": self.kind}


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) of consecutive True values.

    Examples
    --------
    >>> runs(np.array([0, 1, 1, 0, 1], bool))
    [(1, 3), (4, 5)]
    """
    m = np.asarray(mask, bool)
    d = np.diff(np.concatenate(([0], m.astype(np.int8), [0])))
    return [(int(a), int(b)) for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1))]


def terminators_from_sun(t, sun, threshold: float = 0.5) -> list[Event]:
    """Terminator crossings where the illumination crosses `threshold`.

    ``sunrise`` = night→day, ``sunset`` = day→night. The event spans the penumbra: from the last
    sample still fully on the old side (illumination ≥ 0.99 for a sunset, ≤ 0.01 for a sunrise)
    to the first sample fully on the new side; for a 0/1 flag, the two samples around the switch.

    Examples
    --------
    >>> t = np.arange(10.0)
    >>> sun = np.array([1, 1, 1, 0.6, 0.2, 0, 0, 0, 1, 1])
    >>> [(e.kind, e.t_start_s, e.t_end_s) for e in terminators_from_sun(t, sun)]
    [('sunset', 2.0, 5.0), ('sunrise', 7.0, 8.0)]
    """
    t = np.asarray(t, float)
    s = np.asarray(sun, float)
    ok = np.isfinite(s)
    tt, ss = t[ok], s[ok]
    out = []
    above = ss >= threshold
    for i in np.flatnonzero(above[1:] != above[:-1]):
        sunset = bool(above[i])
        old_full = (ss >= 0.99) if sunset else (ss <= 0.01)
        new_full = (ss <= 0.01) if sunset else (ss >= 0.99)
        before = np.flatnonzero(old_full[: i + 1])
        after = np.flatnonzero(new_full[i + 1:])
        i0 = int(before[-1]) if before.size else i
        i1 = i + 1 + int(after[0]) if after.size else i + 1
        out.append(Event(float(tt[i0]), float(tt[i1]), "sunset" if sunset else "sunrise"))
    return out


def sun_from_orbit(t, orbit_cfg, t_noon_s: float) -> np.ndarray:
    """Illumination (visible solar-disk fraction, 0..1) for record times `t` [s] from a circular
    orbit (`jitterlab.orbit.OrbitConfig`) whose orbital noon is at record time `t_noon_s`."""
    from jitterlab.orbit import orbit_geometry

    geom = orbit_geometry(orbit_cfg)
    return np.asarray(geom.visible_fraction(np.asarray(t, float) - t_noon_s), float)


def _activity(t, rates, valid, window):
    """Centred windowed rms of the body-rate vector about the window mean, NaN where invalid."""
    out = np.full(t.size, np.nan)
    for i0, i1 in runs(valid):
        if i1 - i0 < 3:
            continue
        tt = t[i0:i1]
        r2 = sum(sliding_rms(tt, rates[k, i0:i1], window) ** 2 for k in range(rates.shape[0]))
        out[i0:i1] = np.sqrt(r2)
    return out


def detect_transients(t, rates, valid, window: float = 20.0, on_factor: float = 8.0, off_factor: float = 3.0,
                      min_gap_s: float = 60.0) -> tuple[list[Event], float, np.ndarray]:
    """Transient oscillations: windowed rms above `on_factor` × the quiet level.

    Returns ``(events, quiet_level [rad/s], activity (n,) [rad/s])``. An event starts at the first
    sample from half a window before the crossing to a window after it whose rate deviation exceeds 3 × the quiet
    level, and ends when the activity falls below `off_factor` × quiet; events closer than
    `min_gap_s` merge.
    """
    t = np.asarray(t, float)
    rates = np.atleast_2d(np.asarray(rates, float))
    act = _activity(t, rates, valid, window)
    fin = np.isfinite(act)
    if not np.any(fin):
        return [], float("nan"), act
    quiet = float(np.percentile(act[fin], 10))
    if quiet <= 0:
        quiet = float(np.max(act[fin])) * 1e-6 + 1e-300
    on = fin & (act > on_factor * quiet)
    events = []
    for i0, i1 in runs(fin & (act > off_factor * quiet)):
        if not np.any(on[i0:i1]):
            continue
        ion = i0 + int(np.argmax(on[i0:i1]))
        # refine the onset: first sample near the crossing with a large instantaneous deviation
        lo = max(i0, int(np.searchsorted(t, t[ion] - window / 2)))
        hi = min(i1, int(np.searchsorted(t, t[ion] + window, side="right")))
        dev = np.sqrt(np.nansum((rates[:, lo:hi] - np.nanmedian(rates[:, i0:i1], axis=1, keepdims=True)) ** 2,
                                axis=0))
        big = np.flatnonzero(dev > on_factor * quiet)
        start = lo + int(big[0]) if big.size else ion
        events.append([float(t[start]), float(t[i1 - 1])])
    merged: list[list[float]] = []
    for e in events:
        if merged and e[0] - merged[-1][1] < min_gap_s:
            merged[-1][1] = max(merged[-1][1], e[1])
        else:
            merged.append(e)
    return [Event(a, b, "transient") for a, b in merged], quiet, act


def detect_manoeuvres(t, rates, valid, threshold: float = 1e-5, window: float = 10.0,
                      margin_s: float = 60.0) -> tuple[list[Event], np.ndarray]:
    """Manoeuvres (slews): the moving mean of a body rate over `window` exceeds `threshold`.

    The 0.1 Hz jitter averages out over 10 s; a slew does not. Default threshold 1e-5 rad/s
    (2 arcsec/s): far above the paper's jitter rates (0.1-0.2 arcsec at 0.1 Hz, ~0.1 arcsec/s)
    and far below HST slews (~0.1 deg/s = 1.7e-3 rad/s). Crossings closer than `margin_s` are
    one manoeuvre. Returns ``(events, usable_mask)``, the mask False within `margin_s` of a
    manoeuvre (settling).
    """
    t = np.asarray(t, float)
    rates = np.atleast_2d(np.asarray(rates, float))
    usable = np.ones(t.size, bool)
    events = []
    if t.size < 3:
        return events, usable
    hw = 0.5 * window
    lo = np.searchsorted(t, t - hw)
    hi = np.searchsorted(t, t + hw, side="right")
    moving = np.zeros(t.size, bool)
    for k in range(rates.shape[0]):
        x = np.where(valid, rates[k], 0.0)
        c = np.concatenate(([0.0], np.cumsum(x)))
        cnt = np.concatenate(([0], np.cumsum(valid.astype(int))))
        n = np.maximum(cnt[hi] - cnt[lo], 1)
        moving |= np.abs((c[hi] - c[lo]) / n) > threshold
    spans: list[list[float]] = []
    for i0, i1 in runs(moving):
        t0, t1 = float(t[i0]), float(t[i1 - 1])
        if spans and t0 - spans[-1][1] <= margin_s:  # within the settling margin: one manoeuvre
            spans[-1][1] = t1
        else:
            spans.append([t0, t1])
    for t0, t1 in spans:
        events.append(Event(t0, t1, "manoeuvre"))
        usable &= ~((t >= t0 - margin_s) & (t <= t1 + margin_s))
    return events, usable


def label_phases(t, sun, terminators: list[Event], transients: list[Event], activity: np.ndarray,
                 quiet_level: float, transition_s: float = 300.0, quiet_factor: float = 3.0,
                 min_segment_s: float = 60.0) -> np.ndarray:
    """One label per sample: transition / quiet / day / night (see the module docstring).

    Quiet stretches shorter than `min_segment_s`, and interruptions of quiet shorter than it,
    are absorbed (hysteresis), so that segments are not split by noise at the threshold.
    """
    t = np.asarray(t, float)
    lab = np.full(t.size, "quiet", dtype="<U10")
    if sun is not None:
        s = np.asarray(sun, float)
        lab = np.where(np.isfinite(s) & (s >= 0.5), "day", "night").astype("<U10")
        with np.errstate(invalid="ignore"):
            quiet = np.isfinite(activity) & (activity <= quiet_factor * quiet_level)
        lab[_debounce(t, quiet, min_segment_s)] = "quiet"
    trans = np.zeros(t.size, bool)
    if terminators:
        for e in terminators:
            trans |= (t >= e.t_start_s) & (t <= e.t_end_s + transition_s)
    else:
        for e in transients:
            trans |= (t >= e.t_start_s) & (t <= e.t_end_s)
    lab[trans] = "transition"
    return lab


def _debounce(t, mask, min_s):
    """Fill False gaps shorter than `min_s` inside True runs, then drop True runs shorter than it."""
    m = np.asarray(mask, bool).copy()
    for i0, i1 in runs(~m):
        if i0 > 0 and i1 < m.size and t[i1 - 1] - t[i0] < min_s:
            m[i0:i1] = True
    for i0, i1 in runs(m):
        if t[i1 - 1] - t[i0] < min_s:
            m[i0:i1] = False
    return m


@dataclasses.dataclass(frozen=True)
class EventSet:
    """All events of a record and the per-sample phase labels.

    Attributes
    ----------
    events : tuple of Event     time-ordered (terminators, transients, manoeuvres, segments)
    phase : ndarray of str (n,)
    usable : ndarray of bool (n,)   False within a manoeuvre (and its settling margin)
    quiet_level : float [rad/s]
    activity : ndarray (n,) [rad/s]
    """

    events: tuple
    phase: np.ndarray
    usable: np.ndarray
    quiet_level: float
    activity: np.ndarray

    def of_kind(self, kind: str) -> list[Event]:
        return [e for e in self.events if e.kind == kind]


def find_events(t, rates, valid, sun=None, orbit=None, t_noon_s: float | None = None,
                transition_s: float = 300.0, manoeuvre_threshold: float = 1e-5) -> EventSet:
    """Terminators, transients, manoeuvres and phase segments of a record.

    Parameters
    ----------
    t : ndarray (n,) [s]
    rates : ndarray (3, n) [rad/s]
    valid : ndarray of bool (n,)
    sun : ndarray (n,), optional
        Illumination column; takes precedence over `orbit`.
    orbit : jitterlab.orbit.OrbitConfig, optional
        With `t_noon_s` (record time of orbital noon), gives the illumination when there is no
        sun column.
    transition_s : float [s]
        Length of the ``transition`` phase after a terminator (paper: events last 3-5 min).
    manoeuvre_threshold : float [rad/s]

    Examples
    --------
    >>> t = np.arange(0.0, 2000.0, 1.0)
    >>> rng = np.random.default_rng(0)
    >>> r = 1e-9 * rng.standard_normal((3, t.size))
    >>> r[1, 1000:] += 1e-6 * np.exp(-(t[1000:] - 1000) / 150) * np.sin(2 * np.pi * 0.1 * (t[1000:] - 1000))
    >>> ev = find_events(t, r, np.ones(t.size, bool))
    >>> [(e.kind, e.t_start_s) for e in ev.of_kind("transient")]
    [('transient', 1001.0)]
    """
    t = np.asarray(t, float)
    rates = np.asarray(rates, float)
    valid = np.asarray(valid, bool)
    if sun is None and orbit is not None:
        if t_noon_s is None:
            raise InputError("orbit events: the record time of orbital noon (t_noon_s) is required")
        sun = sun_from_orbit(t, orbit, t_noon_s)
    man, usable = detect_manoeuvres(t, rates, valid, threshold=manoeuvre_threshold)
    ok = valid & usable
    trans, quiet, act = detect_transients(t, rates, ok)
    terms = terminators_from_sun(t, sun) if sun is not None else []
    phase = label_phases(t, sun, terms, trans, act, quiet, transition_s=transition_s)
    segs = []
    for label in ("transition", "day", "night", "quiet"):
        for i0, i1 in runs(phase == label):
            segs.append(Event(float(t[i0]), float(t[i1 - 1]), label))
    events = sorted(terms + trans + man + segs, key=lambda e: (e.t_start_s, e.kind))
    return EventSet(events=tuple(events), phase=phase, usable=usable, quiet_level=quiet, activity=act)
