"""Line-of-sight jitter metrics against the pointing requirement (the ``pointing`` stage).

Shared by the chain (simulated attitude) and by telemetry forensics (attitude integrated from
gyro rates), so that "jitter" means the same thing everywhere.

Definitions
-----------
- Attitude error about V1, V2, V3 [rad]. The line of sight (LOS) is V1; its motion is the
  rotation about V2 and V3. Roll about V1 is reported but is not part of the LOS requirement.
- Windowed rms (`sliding_rms`): for each sample the rms *about the window mean* of the samples
  whose time lies in the **centred** window ``[t_i - w/2, t_i + w/2]``. Removing the window mean
  makes it a pointing *stability* (jitter) over an observation of length w, as the 0.007 arcsec
  rms requirement is meant (paper, "0.007 arcsec (rms) for the duration of an observation").
- Windowed LOS rms: ``sqrt(rms_V2(w)**2 + rms_V3(w)**2)``, the rms of the radial LOS excursion.
- "Within requirement": a sample whose (full) centred window has LOS rms ≤ the requirement.
  `fraction_within_requirement` is the fraction of such window centres among all centres whose
  window lies entirely inside the record (if the record is shorter than one window, the whole
  record is one window).
- Whole-record ``rms_arcsec`` and ``peak_arcsec`` are about the record mean (the attitude offset
  is not jitter): rms = std, peak = max |x - mean|.

Offers
------
PointingConfig     the ``[pointing]`` scenario table (requirement, window)
sliding_rms        centred windowed rms about the window mean (or plain rms)
los_window_rms     windowed LOS rms from the V2 and V3 attitude
jitter_metrics     all metrics -> `JitterMetrics` (``.summary`` has the ``run --json`` keys)
JitterMetrics      frozen result
run_stage          the chain's pointing stage
window_profile     the windowed LOS rms at window centres a stride apart (a compact history)
band_rms           rms of a uniformly sampled signal in fractional-octave frequency bands
orbit_segments     which windows of an orbit are transition, early day, late day, night

References
----------
Foster, Tinker, Nurre & Till, "The Solar Array-Induced Disturbance of the Hubble Space
Telescope Pointing System", NASA TP-3556 (1995): requirement 0.007 arcsec rms; after the fixes
below 0.007 arcsec for 95 % of the orbit.
Bradley & Ryan (1991): jitter requirement 3.4e-8 rad.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from jitterlab.config import param
from jitterlab.constants import ARCSEC
from jitterlab.display import StageResult
from jitterlab.errors import InputError

__all__ = [
    "PointingConfig",
    "sliding_rms",
    "los_window_rms",
    "jitter_metrics",
    "JitterMetrics",
    "PointingStage",
    "run_stage",
    "AXES",
    "PHASES",
    "window_profile",
    "band_rms",
    "orbit_segments",
]

AXES = ("V1", "V2", "V3")
#: Phase labels a per-sample ``phase`` array may use (telemetry events and simulated orbits).
PHASES = ("transition", "day", "night", "quiet")


@dataclasses.dataclass(frozen=True)
class PointingConfig:
    """The ``[pointing]`` table: the jitter requirement and the window it applies over.

    Attributes
    ----------
    requirement : float [rad]
        LOS jitter requirement (rms over `window`). Default 3.4e-8 rad = 0.007 arcsec (PUB).
    window : float [s]
        Length of the observation window over which the rms is taken. Default 60 s (EST).
    """

    requirement: float = param(
        3.4e-8, unit="rad", gt=0.0,
        doc="line-of-sight jitter requirement, rms over `window`",
        source="PUB: 0.007 arcsec rms (paper; Bradley & Ryan 1991: 3.4e-8 rad)",
    )
    window: float = param(
        60.0, unit="s", gt=0.0,
        doc="window over which the jitter rms is evaluated",
        source="EST: observations last 'a few seconds to a few hours' (paper); 60 s is a typical "
        "short exposure and resolves the 3-5 min terminator transients",
        estimate=True,
    )


def _check_time(t, what="t") -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise InputError(f"{what}: expected a non-empty 1-D array of times [s]")
    if not np.all(np.isfinite(t)):
        raise InputError(f"{what}: expected finite times, found NaN/inf at index {int(np.argmax(~np.isfinite(t)))}")
    d = np.diff(t)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0)) + 1
        raise InputError(f"{what}: expected strictly increasing times, index {i} ({t[i]:g} s) is not after {t[i - 1]:g} s")
    return t


def _window_bounds(t: np.ndarray, window: float) -> tuple[np.ndarray, np.ndarray]:
    """Index ranges [lo, hi) of the centred windows |t_j - t_i| <= window/2."""
    half = 0.5 * window
    # A tiny tolerance so that samples exactly on the window edge are included despite rounding.
    tol = 1e-9 * max(window, 1.0)
    lo = np.searchsorted(t, t - half - tol, side="left")
    hi = np.searchsorted(t, t + half + tol, side="right")
    return lo, hi


def sliding_rms(t, x, window: float, remove_mean: bool = True) -> np.ndarray:
    """Centred sliding-window rms of `x`, by default about the window mean.

    For sample i the window holds the samples with ``|t_j - t_i| <= window/2`` (so it is
    truncated at the ends of the record). Uses running sums, O(n) for any sample spacing.

    Parameters
    ----------
    t : ndarray (n,) [s]
        Strictly increasing times (non-uniform spacing allowed).
    x : ndarray (n,)
        Signal (any unit; the result has the same unit).
    window : float [s]
        Full window length, > 0.
    remove_mean : bool
        True (default): rms about each window's mean (the standard deviation over the window,
        i.e. the jitter). False: plain root-mean-square.

    Returns
    -------
    ndarray (n,)
        Windowed rms at each sample.

    Examples
    --------
    A unit sinusoid has rms 1/sqrt(2) over whole periods:

    >>> t = np.arange(0.0, 100.0, 0.01)
    >>> r = sliding_rms(t, np.sin(2 * np.pi * t), window=10.0)
    >>> bool(abs(r[5000] - 2 ** -0.5) < 1e-3)
    True
    """
    t = _check_time(t)
    x = np.asarray(x, dtype=float)
    if x.shape != t.shape:
        raise InputError(f"x: expected the shape of t {t.shape}, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(f"x: expected finite values, found NaN/inf at index {int(np.argmax(~np.isfinite(x)))}")
    if not (np.isfinite(window) and window > 0):
        raise InputError(f"window: expected a positive window length in s, got {window!r}")
    lo, hi = _window_bounds(t, window)
    # Reference subtraction keeps the running sums well-conditioned for signals with an offset.
    xr = x - np.mean(x)
    c1 = np.concatenate(([0.0], np.cumsum(xr)))
    c2 = np.concatenate(([0.0], np.cumsum(xr * xr)))
    n = (hi - lo).astype(float)
    s1 = c1[hi] - c1[lo]
    s2 = c2[hi] - c2[lo]
    if remove_mean:
        var = s2 / n - (s1 / n) ** 2
    else:
        # plain rms of x (not of xr): sum (xr + m)^2 = s2 + 2 m s1 + n m^2
        m = float(np.mean(x))
        var = (s2 + 2.0 * m * s1 + n * m * m) / n
    return np.sqrt(np.clip(var, 0.0, None))


def _full_window_mask(t: np.ndarray, window: float) -> np.ndarray:
    half = 0.5 * window
    tol = 1e-9 * max(window, 1.0)
    mask = (t - half >= t[0] - tol) & (t + half <= t[-1] + tol)
    return mask


def los_window_rms(t, v2, v3, window: float) -> np.ndarray:
    """Windowed line-of-sight rms ``sqrt(rms_V2**2 + rms_V3**2)`` (centred, about window means).

    Examples
    --------
    >>> t = np.arange(0.0, 60.0, 0.1)
    >>> r = los_window_rms(t, np.sin(t), np.cos(t), 20.0)
    >>> bool(abs(r[300] - 1.0) < 0.02)   # each axis 1/sqrt(2) over ~3 periods
    True
    """
    return np.hypot(sliding_rms(t, v2, window), sliding_rms(t, v3, window))


@dataclasses.dataclass(frozen=True)
class JitterMetrics:
    """Jitter of an attitude history against a requirement (see the module definitions).

    Attributes
    ----------
    requirement : float [rad]
    window : float [s]
    rms : dict V1/V2/V3 -> float [rad]       whole-record rms about the mean
    peak : dict V1/V2/V3 -> float [rad]      max |x - mean|
    los_window_rms : ndarray (n,) [rad]      windowed LOS rms at every sample
    full_window : ndarray of bool (n,)       samples whose centred window lies inside the record
    fraction_within_requirement : float      among full-window samples
    worst_window_rms : float [rad]           max windowed LOS rms over full windows
    phases : dict label -> dict              per-phase statistics (empty without `phase`)
    """

    requirement: float
    window: float
    rms: Mapping[str, float]
    peak: Mapping[str, float]
    los_window_rms: np.ndarray = dataclasses.field(repr=False)
    full_window: np.ndarray = dataclasses.field(repr=False)
    fraction_within_requirement: float
    worst_window_rms: float
    phases: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)

    @property
    def summary(self) -> dict:
        """The ``pointing`` part of ``summary.json`` (DESIGN ``run --json`` keys, arcsec)."""
        return {
            "requirement_arcsec": self.requirement / ARCSEC,
            "window_s": self.window,
            "rms_arcsec": {a: self.rms[a] / ARCSEC for a in AXES},
            "peak_arcsec": {a: self.peak[a] / ARCSEC for a in AXES},
            "fraction_within_requirement": self.fraction_within_requirement,
            "worst_window_rms_arcsec": self.worst_window_rms / ARCSEC,
            "phases": {k: dict(v) for k, v in self.phases.items()},
        }


def jitter_metrics(t, attitude: Mapping[str, np.ndarray], requirement: float = 3.4e-8,
                   window: float = 60.0, phase=None) -> JitterMetrics:
    """Jitter metrics of an attitude history (V2, V3 = line of sight; V1 roll reported only).

    Parameters
    ----------
    t : ndarray (n,) [s]
        Strictly increasing sample times.
    attitude : Mapping
        ``{"V1", "V2", "V3"}`` -> ndarray (n,) [rad], attitude error about each body axis.
    requirement : float [rad]
        LOS rms requirement over `window` (default 0.007 arcsec).
    window : float [s]
        Centred window length.
    phase : array of str (n,), optional
        Label per sample, each one of `PHASES`; adds per-phase statistics: ``fraction_of_time``,
        ``rms_arcsec{V1,V2,V3}`` (about the phase's mean, so slow drift counts),
        ``fraction_within_requirement``, ``median_window_rms_arcsec`` and
        ``worst_window_rms_arcsec`` of the windowed LOS rms over the phase's full-window samples
        (None where it has none).

    Returns
    -------
    JitterMetrics

    References
    ----------
    Foster et al. (1995), NASA TP-3556: the 0.007 arcsec rms requirement, LOS = V2/V3.

    Examples
    --------
    A 0.01 arcsec amplitude sinusoid on V2 only: LOS rms = 0.01/sqrt(2) = 0.00707 arcsec, just
    above the requirement everywhere:

    >>> from jitterlab.constants import ARCSEC
    >>> t = np.arange(0.0, 600.0, 0.1)
    >>> att = {"V1": 0 * t, "V2": 0.01 * ARCSEC * np.sin(2 * np.pi * 0.1 * t), "V3": 0 * t}
    >>> m = jitter_metrics(t, att, requirement=0.007 * ARCSEC, window=60.0)
    >>> round(m.summary["worst_window_rms_arcsec"], 4), m.summary["fraction_within_requirement"]
    (0.0071, 0.0)
    """
    t = _check_time(t)
    if not isinstance(attitude, Mapping):
        raise InputError("attitude: expected a mapping with keys 'V1', 'V2', 'V3'")
    missing = [a for a in AXES if a not in attitude]
    if missing:
        raise InputError(f"attitude: missing axis {missing[0]!r}; expected keys V1, V2, V3")
    att = {}
    for a in AXES:
        x = np.asarray(attitude[a], dtype=float)
        if x.shape != t.shape:
            raise InputError(f"attitude[{a!r}]: expected shape {t.shape}, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise InputError(f"attitude[{a!r}]: NaN/inf at index {int(np.argmax(~np.isfinite(x)))}")
        att[a] = x
    if not (np.isfinite(requirement) and requirement > 0):
        raise InputError(f"requirement: expected a positive angle in rad, got {requirement!r}")
    if not (np.isfinite(window) and window > 0):
        raise InputError(f"window: expected a positive window length in s, got {window!r}")

    rms = {a: float(np.std(att[a])) for a in AXES}
    peak = {a: float(np.max(np.abs(att[a] - np.mean(att[a])))) for a in AXES}
    full = _full_window_mask(t, window)
    if np.any(full):
        los = los_window_rms(t, att["V2"], att["V3"], window)
    else:  # record shorter than one window: the whole record is the one window
        full = np.ones_like(t, dtype=bool)
        los = np.full_like(t, float(np.hypot(np.std(att["V2"]), np.std(att["V3"]))))
    within = los <= requirement
    frac = float(np.mean(within[full]))
    worst = float(np.max(los[full]))

    phases: dict[str, dict] = {}
    if phase is not None:
        ph = np.asarray(phase).astype(str)
        if ph.shape != t.shape:
            raise InputError(f"phase: expected one label per sample ({t.size}), got shape {ph.shape}")
        bad = sorted(set(np.unique(ph)) - set(PHASES))
        if bad:
            raise InputError(f"phase: unknown label {str(bad[0])!r}; expected one of {', '.join(PHASES)}")
        for label in PHASES:
            sel = ph == label
            if not np.any(sel):
                continue
            selw = sel & full
            phases[label] = {
                "fraction_of_time": float(np.mean(sel)),
                "rms_arcsec": {a: float(np.std(att[a][sel])) / ARCSEC for a in AXES},
                "fraction_within_requirement": float(np.mean(within[selw])) if np.any(selw) else None,
                "median_window_rms_arcsec": float(np.median(los[selw])) / ARCSEC if np.any(selw) else None,
                "worst_window_rms_arcsec": float(np.max(los[selw])) / ARCSEC if np.any(selw) else None,
            }
    return JitterMetrics(requirement=float(requirement), window=float(window), rms=rms, peak=peak,
                         los_window_rms=los, full_window=full, fraction_within_requirement=frac,
                         worst_window_rms=worst, phases=phases)


@dataclasses.dataclass(frozen=True, repr=False)
class PointingStage(StageResult):
    """Result of the chain's pointing stage.

    Attributes
    ----------
    metrics : JitterMetrics
    summary : dict         the ``pointing`` part of summary.json
    dataset : xarray.Dataset
        ``los_window_rms`` [rad] on the upstream time axis.
    """

    metrics: JitterMetrics
    summary: dict
    dataset: Any


def run_stage(scenario, upstream: dict) -> PointingStage:
    """Chain stage: jitter of the closed-loop attitude from the control stage.

    Expects ``upstream["control"].dataset`` (an `xarray.Dataset`) with a time coordinate
    ``time`` [s] and variables ``attitude_V1``, ``attitude_V2``, ``attitude_V3`` [rad], and an
    optional per-sample ``phase`` variable of `PHASES` labels. Uses the scenario's
    ``[pointing]`` table, or the defaults when it has none.
    """
    import xarray as xr

    cfg = scenario.pointing if scenario.pointing is not None else PointingConfig()
    ctrl = upstream.get("control")
    ds = getattr(ctrl, "dataset", None)
    names = [f"attitude_{a}" for a in AXES]
    if not isinstance(ds, xr.Dataset) or any(n not in ds for n in names):
        raise InputError("pointing stage: the control stage produced no attitude_V1..V3 time history")
    t = np.asarray(ds["time"].values, dtype=float)
    phase = ds["phase"].values if "phase" in ds else None
    m = jitter_metrics(t, {a: ds[f"attitude_{a}"].values for a in AXES}, cfg.requirement, cfg.window, phase)
    out = xr.Dataset({"los_window_rms": ("time", m.los_window_rms, {"units": "rad",
                                                                    "long_name": "centred windowed LOS rms"})},
                     coords={"time": ("time", t, {"units": "s"})})
    return PointingStage(metrics=m, summary=m.summary, dataset=out)


def window_profile(t, los_window_rms, window: float, stride: float | None = None,
                   max_points: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """The windowed LOS rms at full-window centres `stride` apart: a compact jitter history.

    Parameters
    ----------
    t : ndarray (n,) [s]
        Strictly increasing sample times.
    los_window_rms : ndarray (n,)
        Centred windowed LOS rms at every sample (`los_window_rms`), any unit.
    window : float [s]
        The window it was computed over; only centres whose window lies inside the record count.
    stride : float [s], optional
        Spacing of the kept centres; default half a window (consecutive windows overlap by half,
        so every instant lies in two kept windows). Raised when needed to keep at most
        `max_points` centres.
    max_points : int
        Bound on the length of the profile.

    Returns
    -------
    t_c, value : ndarray
        Kept centre times [s] and the windowed rms there (the sample nearest each centre).

    Examples
    --------
    >>> t = np.arange(0.0, 600.0, 0.5)
    >>> tc, v = window_profile(t, np.ones_like(t), 60.0)
    >>> float(tc[0]), float(tc[1] - tc[0]), len(tc)
    (30.0, 30.0, 18)
    """
    t = _check_time(t)
    v = np.asarray(los_window_rms, dtype=float)
    if v.shape != t.shape:
        raise InputError(f"los_window_rms: expected the shape of t {t.shape}, got {v.shape}")
    if not (np.isfinite(window) and window > 0):
        raise InputError(f"window: expected a positive window length in s, got {window!r}")
    if not (isinstance(max_points, int) and max_points >= 1):
        raise InputError(f"max_points: expected a positive integer, got {max_points!r}")
    full = _full_window_mask(t, window)
    if not np.any(full):
        return np.array([0.5 * (t[0] + t[-1])]), np.array([float(np.max(v))])
    a, b = float(t[full][0]), float(t[full][-1])
    step = 0.5 * window if stride is None else float(stride)
    if not (np.isfinite(step) and step > 0):
        raise InputError(f"stride: expected a positive time step in s, got {stride!r}")
    step = max(step, (b - a) / max(max_points - 1, 1))
    centres = a + step * np.arange(int(np.floor((b - a) / step + 1e-9)) + 1)
    idx = np.clip(np.searchsorted(t, centres), 0, t.size - 1)
    prev = np.clip(idx - 1, 0, t.size - 1)
    idx = np.where(np.abs(t[prev] - centres) < np.abs(t[idx] - centres), prev, idx)
    return t[idx], v[idx]


def band_rms(t, x, fraction: int = 3, f_min: float = 0.02, f_max: float | None = None) -> dict:
    """Rms of a uniformly sampled signal in the base-10 fractional-octave bands (Parseval).

    The record's mean is removed and its discrete Fourier transform split into the bands
    ``[10**((k - 1/2)/(10 c)), 10**((k + 1/2)/(10 c))]`` Hz with ``c = fraction / 3`` (one third
    of an octave for ``fraction = 3``: the bands of IEC 61260 with centres 10**(k/10) Hz); the
    squares of the band rms sum to the variance of the record (up to the part outside the bands).

    Parameters
    ----------
    t : ndarray (n,) [s]
        Uniformly spaced times (relative spread of the spacing below 1e-6).
    x : ndarray (n,)
        Signal (any unit; the result has the same unit).
    fraction : int
        Bands per octave: 1, 3 (default) or 6.
    f_min, f_max : float [Hz]
        The bands whose centres lie in ``[f_min, f_max]`` (default up to the Nyquist frequency).

    Returns
    -------
    dict
        ``f_lo_hz``, ``f_hi_hz``, ``f_centre_hz`` (lists) and ``rms`` (list, unit of `x`).

    Examples
    --------
    A sinusoid of amplitude 1 at 0.6 Hz puts its rms 1/sqrt(2) into the band centred 0.631 Hz:

    >>> t = np.arange(0.0, 1000.0, 0.05)
    >>> b = band_rms(t, np.sin(2 * np.pi * 0.6 * t))
    >>> k = int(np.argmax(b["rms"])); round(b["f_centre_hz"][k], 3), round(b["rms"][k], 4)
    (0.631, 0.7071)
    """
    t = _check_time(t)
    x = np.asarray(x, dtype=float)
    if x.shape != t.shape:
        raise InputError(f"x: expected the shape of t {t.shape}, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(f"x: expected finite values, found NaN/inf at index {int(np.argmax(~np.isfinite(x)))}")
    if fraction not in (1, 3, 6):
        raise InputError(f"fraction: expected 1, 3 or 6 bands per octave, got {fraction!r}")
    if t.size < 4:
        raise InputError("t: expected at least 4 samples for a spectrum")
    dt = np.diff(t)
    if np.ptp(dt) > 1e-6 * np.median(dt):
        raise InputError("t: expected uniformly spaced samples for the band rms")
    fs = 1.0 / float(np.median(dt))
    f_top = 0.5 * fs if f_max is None else min(float(f_max), 0.5 * fs)
    if not (np.isfinite(f_min) and 0 < f_min < f_top):
        raise InputError(f"f_min: expected a frequency in (0, {f_top:g}) Hz, got {f_min!r}")
    n = t.size
    X = np.fft.rfft(x - np.mean(x))
    # one-sided power: |X_k|^2 / n^2, doubled except at DC and (even n) at Nyquist
    p = (np.abs(X) ** 2) / n**2
    p[1:] *= 2.0
    if n % 2 == 0:
        p[-1] *= 0.5
    f = np.fft.rfftfreq(n, 1.0 / fs)
    c = fraction / 3.0
    k0, k1 = int(np.ceil(10 * c * np.log10(f_min) - 1e-9)), int(np.floor(10 * c * np.log10(f_top) + 1e-9))
    lo, hi, mid, rms = [], [], [], []
    for k in range(k0, k1 + 1):
        a, b = 10 ** ((k - 0.5) / (10 * c)), 10 ** ((k + 0.5) / (10 * c))
        m = (f >= a) & (f < b)
        lo.append(float(a))
        hi.append(float(b))
        mid.append(float(10 ** (k / (10 * c))))
        rms.append(float(np.sqrt(np.sum(p[m]))))
    return {"f_lo_hz": lo, "f_hi_hz": hi, "f_centre_hz": mid, "rms": rms}


def orbit_segments(t, *, period: float, sunset: float, sunrise: float, transition: float,
                   window: float, quiet_before_sunset: float = 480.0) -> dict[str, np.ndarray]:
    """Which window centres of an orbit lie in each part of the paper's day/night pattern.

    Times are taken modulo the orbit `period`, so the record may start anywhere. A centred
    window of length `window` at t sees ``[t - window/2, t + window/2]``; the parts are:

    - ``transition``: centres from half a window before a terminator (sunset or sunrise) to
      `transition` after it (the window overlaps the transition event);
    - ``early_day``: after the sunrise transition (the window clear of it) up to mid-day;
    - ``late_day``: the last `quiet_before_sunset` before sunset, the window ending before it;
    - ``night``: after the sunset transition (clear of it) until the window reaches sunrise.

    Parameters
    ----------
    t : ndarray (n,) [s]
    period, sunset, sunrise, transition, window, quiet_before_sunset : float [s]
        `sunset` and `sunrise` are the terminator times (any orbit, taken modulo `period`).

    Returns
    -------
    dict
        Part name -> boolean mask (n,); ``day`` and ``night_all`` give the plain day and night.

    Examples
    --------
    >>> t = np.arange(0.0, 5800.0, 30.0)
    >>> s = orbit_segments(t, period=5800.0, sunset=3000.0, sunrise=5100.0, transition=300.0, window=60.0)
    >>> float(t[s["transition"]][0]), float(t[s["late_day"]][0]), float(t[s["night"]][0])
    (2970.0, 2520.0, 3360.0)
    """
    t = np.asarray(t, dtype=float)
    for name, v in (("period", period), ("transition", transition), ("window", window),
                    ("quiet_before_sunset", quiet_before_sunset)):
        if not (np.isfinite(v) and v > 0):
            raise InputError(f"{name}: expected a positive duration in s, got {v!r}")
    P = float(period)
    night_len = float(np.mod(sunrise - sunset, P))
    day_len = P - night_len
    h = 0.5 * window
    since_set = np.mod(t - sunset, P)      # 0 at sunset, night while < night_len
    since_rise = np.mod(t - sunrise, P)    # 0 at sunrise, day while < day_len
    to_set = np.mod(sunset - t, P)
    to_rise = np.mod(sunrise - t, P)
    transition_mask = (since_set <= transition) | (to_set <= h) | (since_rise <= transition) | (to_rise <= h)
    night_all = since_set < night_len
    day = ~night_all
    early = day & (since_rise > transition + h) & (since_rise <= 0.5 * day_len) & ~transition_mask
    late = day & (to_set >= h) & (to_set <= quiet_before_sunset) & ~transition_mask
    night = night_all & (since_set > transition + h) & (to_rise >= h) & ~transition_mask
    return {"transition": transition_mask, "early_day": early, "late_day": late, "night": night,
            "day": day, "night_all": night_all}
