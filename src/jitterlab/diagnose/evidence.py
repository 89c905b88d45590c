"""Evidence for the diagnosis, drawn from gyro telemetry and the forensics (analyze) results.

The engine weighs candidate sources against *evidence*: where the disturbance energy sits in
frequency and on which axis, whether it is made of narrow lines or is broadband, whether it is
steady or comes in events locked to the terminators, how it decays, whether it follows context
channels (array orientation, antenna gimbal, FGS state), and whether the control torques
oppose and lag the rates (the controller reacts) or lead them (the controller drives).

The coupling to the telemetry stage is the DESIGN contract -- a record in the telemetry schema
(`Series`: ``t, v1..v3`` and optional ``sun``, ``torque_v1..3`` and any other numeric column as
a context channel) and/or the ``analyze --json`` document (`evidence_from_analysis`) -- plus
the telemetry stage's public functions: its reader, Welch estimator, peak and beat finders and
terminator events are called, not re-implemented.

Offers
------
Series, Spectrum, Peak, Beat, Mode, Event, Terminator, ControllerPhase, Decay, Evidence
series_from_arrays(t, rate_B, ...)     validated `Series` from arrays
series_from_telemetry(tel, path, mask) `Series` from the telemetry stage's `Telemetry`
read_series(path)                      telemetry file -> `Series` (telemetry reader + context columns)
welch_spectrum(series)                 rate PSD per axis with its noise floor (telemetry.spectra)
detection_factor(spectrum, k)          threshold over the floor (false-alarm controlled)
significant_excess(spectrum, k)        PSD above that threshold (the disturbance), else 0
band_variance(spectrum, excess, lo, hi) disturbance variance per axis in a band [(rad/s)^2]
line_fraction(spectrum, excess, ...)   share of the disturbance variance in narrow lines
find_peaks_axis(spectrum, k, fs)       spectral lines of one axis, with sinusoid amplitudes
band_power(series, lo, hi, smooth_s)   smoothed band-limited rate power above noise, vs time
find_terminators(t, sun)               sunrise/sunset times from the ``sun`` column
terminator_share(t, power, terms, w)   share of band energy in the windows after terminators
condition_mask(series, condition)      when a catalog condition holds (or None: no channel)
controller_phase(series, axis, f)      phase and normalised power of torque vs rate at f
torque_balance(series, axis, f, J)     share of J dw/dt that the control torque does not explain
decay_of(series, lo, hi, f, ...)       decay (or growth) rate of a band's envelope
evidence_from_series(series)           all of the above for one record
evidence_from_analysis(doc, series)    adapter from the ``analyze --json`` document

References
----------
Foster et al. (1995), "Determination of Disturbance Source" and Fig. 13 (rates vs control
torques); Welch (1967) for the averaged periodogram; Bendat & Piersol, *Random Data* (2010),
ch. 9, for the random error of Welch estimates used to set the significance threshold.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from scipy import fft as sp_fft
from scipy import ndimage, signal

from jitterlab.errors import InputError

__all__ = [
    "AXES",
    "Series",
    "Spectrum",
    "Peak",
    "Beat",
    "Mode",
    "Event",
    "Terminator",
    "ControllerPhase",
    "Decay",
    "Evidence",
    "series_from_arrays",
        "series_from_telemetry",
    "read_series",
    "welch_spectrum",
    "detection_factor",
    "significant_excess",
    "band_variance",
    "line_fraction",
    "find_peaks_axis",
    "band_power",
    "find_terminators",
    "terminator_share",
    "condition_mask",
    "controller_phase",
    "torque_balance",
    "decay_of",
    "evidence_from_series",
    "evidence_from_analysis",
]

AXES = ("V1", "V2", "V3")


# --------------------------------------------------------------------------------------------
# data objects
# --------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Series:
    """A uniformly sampled telemetry record in SI.

    Attributes
    ----------
    t : ndarray (n,) [s]
    rate_B : ndarray (3, n) [rad/s]
        Body rates about V1, V2, V3.
    sun : ndarray (n,) or None
        Illumination 0...1 (or a day/night flag); None when the file has no ``sun`` column.
    torque_B : ndarray (3, n) or None [N m]
        Control torques; None when the file has no ``torque_v*`` columns.
    context : Mapping[str, ndarray (n,)]
        Other numeric columns (array angle, antenna gimbal, FGS state, ...), by column name.
    """

    t: np.ndarray
    rate_B: np.ndarray
    sun: np.ndarray | None = None
    torque_B: np.ndarray | None = None
    context: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)

    @property
    def sample_rate_hz(self) -> float:
        """Sample rate [Hz]."""
        return float((self.t.size - 1) / (self.t[-1] - self.t[0]))

    @property
    def duration_s(self) -> float:
        """Record length [s]."""
        return float(self.t[-1] - self.t[0])


@dataclasses.dataclass(frozen=True)
class Spectrum:
    """One-sided rate PSD per axis.

    Attributes
    ----------
    frequency_hz : ndarray (m,) [Hz]
    psd : ndarray (3, m) [(rad/s)^2/Hz]
    floor : ndarray (3,) [(rad/s)^2/Hz]
        Noise floor per axis: the mean noise PSD estimated from the quietest 10 % of the bins
        (their 10th percentile divided by that of a chi-square with `dof` degrees of freedom),
        so that lines and even broadband disturbances over most of the band leave it alone.
    nperseg : int
        Welch segment length [samples].
    dof : float
        Degrees of freedom of each PSD bin (about 1.9 per Hann segment at 50 % overlap).
    """

    frequency_hz: np.ndarray
    psd: np.ndarray
    floor: np.ndarray
    nperseg: int = 0
    dof: float = 2.0

    @property
    def df(self) -> float:
        """Frequency resolution [Hz]."""
        return float(self.frequency_hz[1] - self.frequency_hz[0])


@dataclasses.dataclass(frozen=True)
class Peak:
    """A spectral line: frequency [Hz] and sinusoid amplitude of the rate [rad/s]."""

    frequency_hz: float
    amplitude: float


@dataclasses.dataclass(frozen=True)
class Beat:
    """Two close lines on one axis and their beat period 1/|f1 - f2| [s]."""

    axis: str
    frequencies_hz: tuple[float, float]
    beat_period_s: float


@dataclasses.dataclass(frozen=True)
class Mode:
    """An identified mode (from the forensics stage): axis, frequency [Hz], damping ratio."""

    axis: str
    frequency_hz: float
    damping_ratio: float


@dataclasses.dataclass(frozen=True)
class Event:
    """A disturbance event [s] with the forensics stage's ``kind``."""

    t_start_s: float
    t_end_s: float
    kind: str


@dataclasses.dataclass(frozen=True)
class Terminator:
    """A terminator crossing: time [s] and ``"sunrise"`` or ``"sunset"``."""

    t_s: float
    kind: str


@dataclasses.dataclass(frozen=True)
class ControllerPhase:
    """Control torque against body rate at one frequency on one axis.

    Attributes
    ----------
    axis : str
    frequency_hz : float
    phase_deg : float
        Phase of the torque relative to the rate, (-180, 180]: 180 = pure opposition (damping),
        between 90 and 180 = opposes and lags (PD reacting), between -90 and 90 = the torque is
        within a quarter period of the rate and pushes it.
    lag_deg : float
        Lag of the torque behind the *opposite* of the rate, (-180, 180]: 0...90 means "opposes
        and lags" (Foster et al. Fig. 13).
    power : float
        Normalised mean control power <tau w> / (rms tau rms w) in the band, -1...1 (= cos of
        the phase for a single line): < 0 the controller removes energy, > 0 it injects it.
    coherence : float
        |<tau w*>| / (rms tau rms w) of the analytic signals, 0...1: how tied the torque is to
        the rate at that frequency.
    """

    axis: str
    frequency_hz: float
    phase_deg: float
    lag_deg: float
    power: float
    coherence: float


@dataclasses.dataclass(frozen=True)
class Decay:
    """Envelope decay of a band: ``kind`` "decaying", "growing" or "none"; rate [1/s]; zeta."""

    kind: str
    rate_per_s: float
    damping_ratio: float
    frequency_hz: float


@dataclasses.dataclass(frozen=True)
class Evidence:
    """Everything the engine weighs, for one telemetry record.

    Attributes
    ----------
    sample_rate_hz, duration_s : float
    rms_rate_rad_s : Mapping[str, float]
        RMS body rate per axis (mean removed).
    peaks : Mapping[str, tuple of Peak]
        Spectral lines per axis, strongest first.
    beats : tuple of Beat
    modes : tuple of Mode
        Identified modes (only from an ``analyze`` document).
    events : tuple of Event
    terminators : tuple of Terminator or None
        None: no ``sun`` channel, so timing relative to terminators cannot be tested.
    spectrum : Spectrum or None
        None when only an ``analyze`` document was given (band energies then come from peaks).
    series : Series or None
        The record itself, for the time-domain tests; None for an ``analyze`` document alone.
    warnings : tuple of str
    antialiased : bool
        True when the telemetry was low-pass filtered before sampling, so that nothing above
        the Nyquist frequency folds into the record (default False: aliasing possible).
    """

    sample_rate_hz: float
    duration_s: float
    rms_rate_rad_s: Mapping[str, float]
    peaks: Mapping[str, tuple[Peak, ...]]
    beats: tuple[Beat, ...] = ()
    modes: tuple[Mode, ...] = ()
    events: tuple[Event, ...] = ()
    terminators: tuple[Terminator, ...] | None = None
    spectrum: Spectrum | None = None
    series: Series | None = None
    warnings: tuple[str, ...] = ()
    antialiased: bool = False

    @property
    def nyquist_hz(self) -> float:
        """Half the sample rate [Hz]."""
        return 0.5 * self.sample_rate_hz


# --------------------------------------------------------------------------------------------
# construction and reading
# --------------------------------------------------------------------------------------------
def series_from_arrays(t, rate_B, *, sun=None, torque_B=None, context=None, where: str = "telemetry") -> Series:
    """Validate arrays into a `Series` (uniform, finite, consistent lengths).

    Parameters
    ----------
    t : array (n,) [s]
    rate_B : array (3, n) [rad/s]
    sun : array (n,), optional
    torque_B : array (3, n), optional [N m]
    context : Mapping[str, array (n,)], optional
    where : str
        Prefix of error messages (the file name).

    Examples
    --------
    >>> t = np.arange(100) * 0.1
    >>> s = series_from_arrays(t, np.zeros((3, 100)))
    >>> round(s.sample_rate_hz, 6), s.torque_B is None
    (10.0, True)
    """
    t = np.asarray(t, dtype=float)
    rate_B = np.asarray(rate_B, dtype=float)
    if t.ndim != 1 or t.size < 16:
        raise InputError(f"{where}: t: expected at least 16 samples, got {t.size}")
    if rate_B.shape != (3, t.size):
        raise InputError(f"{where}: v1, v2, v3: expected 3 rate columns of {t.size} samples, got shape {rate_B.shape}")
    dt = np.diff(t)
    if not np.all(np.isfinite(t)) or np.any(dt <= 0):
        bad = int(np.argmax(~(dt > 0))) + 1 if np.any(~(dt > 0)) else int(np.argmax(~np.isfinite(t)))
        raise InputError(f"{where}: t: expected finite, strictly increasing times; row {bad} breaks that")
    med = float(np.median(dt))
    if np.max(np.abs(dt - med)) > 0.01 * med:
        row = int(np.argmax(np.abs(dt - med))) + 1
        raise InputError(
            f"{where}: t: the diagnosis needs uniform sampling (dt = {med:g} s); row {row} has a gap or "
            f"jitter of {dt[row - 1]:g} s -- split the record at gaps"
        )

    def _check(name, arr):
        if not np.all(np.isfinite(arr)):
            row = int(np.argmax(~np.isfinite(arr).reshape(-1, t.size).all(axis=0)))
            raise InputError(f"{where}: {name}: NaN or infinite value at row {row}; the diagnosis does not interpolate")
        return arr

    _check("v1..v3", rate_B)
    if sun is not None:
        sun = _check("sun", np.asarray(sun, dtype=float))
        if sun.shape != t.shape:
            raise InputError(f"{where}: sun: expected {t.size} samples, got {sun.size}")
    if torque_B is not None:
        torque_B = _check("torque_v1..3", np.asarray(torque_B, dtype=float))
        if torque_B.shape != rate_B.shape:
            raise InputError(f"{where}: torque_v1..3: expected 3 columns of {t.size} samples")
    ctx = {}
    for name, arr in (context or {}).items():
        arr = _check(name, np.asarray(arr, dtype=float))
        if arr.shape != t.shape:
            raise InputError(f"{where}: {name}: expected {t.size} samples, got {arr.size}")
        ctx[str(name)] = arr
    return Series(t=t, rate_B=rate_B, sun=sun, torque_B=torque_B, context=ctx)


def _context_columns(path: Path, n: int, frame=None) -> dict[str, np.ndarray]:
    # The telemetry reader keeps only the schema's columns; context channels (array angle,
    # antenna gimbal, FGS state, ...) are the file's other numeric columns, row-aligned with it.
    # `frame`: the file's raw frame when the caller has read it already (not read again).
    import pandas as pd

    from jitterlab.telemetry.readers import canonical_name

    suffix = path.suffix.lower()
    try:
        if frame is not None:
            df = frame
        elif suffix in (".csv", ".txt"):
            df = pd.read_csv(path, comment="#")
        elif suffix in (".parquet", ".pq"):
            df = pd.read_parquet(path)
        elif suffix in (".h5", ".hdf5", ".hdf"):
            df = pd.read_hdf(path)
        else:
            import xarray as xr

            with xr.open_dataset(path) as ds:
                df = ds.to_dataframe().reset_index()
    except Exception:  # the telemetry reader has already accepted the file; context is optional
        return {}
    if len(df) != n:
        return {}
    out = {}
    for col in df.columns:
        if canonical_name(col) is not None or str(col).strip().lower() in ("t", "time"):
            continue
        vals = pd.to_numeric(df[col], errors="coerce")
        if vals.notna().all():
            out[str(col).strip().lower()] = vals.to_numpy(dtype=float)
    return out


def series_from_telemetry(tel, path=None, mask: np.ndarray | None = None,
                          frame=None) -> tuple[Series, tuple[str, ...]]:
    """`Series` from the telemetry stage's validated `jitterlab.telemetry.Telemetry`.

    The diagnosis needs one uniformly sampled record, so it keeps the longest contiguous run of
    valid samples (and, with `mask`, of samples the forensics stage found usable, e.g. outside
    manoeuvres) and says so in the returned warnings. With `path`, the file's extra numeric
    columns become context channels (taken from `frame`, the file's raw frame
    `jitterlab.telemetry.readers.read_raw_frame`, when given, else read from `path`).

    Returns
    -------
    series : Series
    warnings : tuple of str
        The reader's findings and what the diagnosis left out.
    """
    warnings = list(tel.warnings)
    segs = tel.segments(min_samples=16, mask=mask)
    if not segs:
        raise InputError(f"{tel.source}: no contiguous run of at least 16 usable samples to diagnose")
    i0, i1 = max(segs, key=lambda ab: ab[1] - ab[0])
    if i1 - i0 < tel.t.size:
        warnings.append(f"diagnosis uses the longest contiguous usable run, rows {i0 + 2}-{i1 + 1} "
                        f"({tel.t[i1 - 1] - tel.t[i0]:.0f} s of {tel.duration_s:.0f} s)")
    ctx = ({k: v[i0:i1] for k, v in _context_columns(Path(path), tel.t.size, frame).items()}
           if path is not None else {})
    torque = tel.torque[:, i0:i1] if tel.torque is not None else None
    if torque is not None and not np.all(np.isfinite(torque)):
        warnings.append("torque_v1..3 have missing values in the diagnosed run: the controller test is not made")
        torque = None
    series = series_from_arrays(tel.t[i0:i1], tel.rates[:, i0:i1],
                                sun=tel.sun[i0:i1] if tel.sun is not None else None,
                                torque_B=torque, context=ctx, where=str(path if path is not None else tel.source))
    return series, tuple(warnings)


def read_series(path, rate_unit: str = "rad/s", gyro_axes=None) -> tuple[Series, tuple[str, ...]]:
    """Read a telemetry file with the telemetry stage's reader, plus its context channels.

    The file is validated by `jitterlab.telemetry.read_telemetry` (schema, units, gaps, NaNs,
    implausible values); see `series_from_telemetry` for what is kept.
    """
    from jitterlab.telemetry.readers import read_telemetry_and_frame

    tel, raw = read_telemetry_and_frame(path, rate_unit=rate_unit, gyro_axes=gyro_axes)  # one read
    return series_from_telemetry(tel, path, frame=raw)


# --------------------------------------------------------------------------------------------
# spectral evidence
# --------------------------------------------------------------------------------------------
def welch_spectrum(series: Series) -> Spectrum:
    """Rate PSD per axis and its noise floor, with the telemetry stage's Welch estimator.

    `jitterlab.telemetry.spectra.welch_psd` with its default segment (512 s: resolves the
    0.10/0.12 Hz pair, bins 1/512 Hz apart), Hann window, 50 % overlap, mean removed.

    Examples
    --------
    >>> t = np.arange(20000) * 0.1
    >>> rate = np.vstack([1e-6 * np.sin(2 * np.pi * 0.1 * t), 0 * t, 0 * t])
    >>> rate = rate + 1e-9 * np.random.default_rng(0).standard_normal(rate.shape)
    >>> sp = welch_spectrum(series_from_arrays(t, rate))
    >>> round(float(sp.frequency_hz[np.argmax(sp.psd[0])]), 2)
    0.1
    """
    from scipy import stats

    from jitterlab.telemetry.spectra import default_nperseg, welch_psd

    fs = series.sample_rate_hz
    n = series.t.size
    nper = default_nperseg(n, fs)
    f, p0 = welch_psd(series.rate_B[0], fs, nper)
    p = np.vstack([p0] + [welch_psd(series.rate_B[i], fs, nper)[1] for i in (1, 2)])
    n_seg = (n - nper) // (nper - nper // 2) + 1
    # Welch (1967): Hann segments at 50 % overlap give ~ 2K/1.06 degrees of freedom
    dof = max(2.0, 1.9 * n_seg)
    floor = np.percentile(p[:, 1:], 10.0, axis=1) / (stats.chi2.ppf(0.1, dof) / dof)
    return Spectrum(frequency_hz=f, psd=p, floor=np.maximum(floor, np.finfo(float).tiny), nperseg=nper, dof=dof)


def detection_factor(spectrum: Spectrum, significance: float = 4.0, false_alarm: float = 0.01) -> float:
    """Multiple of the floor a bin must exceed to count as disturbance.

    The larger of `significance` and the level that pure noise (chi-square with the bins'
    degrees of freedom) exceeds in any of the spectrum's bins with probability `false_alarm`.

    Examples
    --------
    >>> sp = Spectrum(np.linspace(0, 1, 1001), np.ones((3, 1001)), np.ones(3), 100, dof=6.0)
    >>> round(detection_factor(sp), 2)  # chi2.isf(1e-5, 6) / 6 = 33.11 / 6
    5.52
    """
    from scipy import stats

    m = spectrum.frequency_hz.size
    return float(max(significance, stats.chi2.isf(false_alarm / m, spectrum.dof) / spectrum.dof))


def significant_excess(spectrum: Spectrum, significance: float = 4.0) -> np.ndarray:
    """PSD above the noise floor where it exceeds `detection_factor` x floor, else 0 [(rad/s)^2/Hz].

    The DC bin is excluded (the mean rate is not a disturbance).
    """
    p = spectrum.psd
    fl = spectrum.floor[:, None]
    out = np.where(p > detection_factor(spectrum, significance) * fl, p - fl, 0.0)
    out[:, 0] = 0.0
    return out


def band_variance(spectrum: Spectrum, excess: np.ndarray, low_hz: float, high_hz: float) -> np.ndarray:
    """Disturbance variance per axis in ``[low_hz, high_hz]`` [(rad/s)^2]."""
    f = spectrum.frequency_hz
    sel = (f >= low_hz) & (f <= high_hz)
    return excess[:, sel].sum(axis=1) * spectrum.df


def _line_mask(spectrum: Spectrum, excess: np.ndarray, prominence: float = 3.0, rel_width: float = 0.2) -> np.ndarray:
    # A line is a spectral peak standing `prominence` times above its bases whose half-power
    # width is at most `rel_width` of its frequency (a resonance with zeta <= 0.1) or 4 bins
    # (a Hann main lobe); its region spans twice that width. Broadband energy has no such
    # peaks: Welch fluctuations with >= 10 degrees of freedom rarely reach 3x.
    df = spectrum.df
    f = spectrum.frequency_hz
    mask = np.zeros(excess.shape, bool)
    logp = np.log(np.maximum(spectrum.psd, np.finfo(float).tiny))
    for a in range(excess.shape[0]):
        idx, _ = signal.find_peaks(logp[a], prominence=np.log(prominence))
        idx = idx[excess[a, idx] > 0]
        if idx.size == 0:
            continue
        widths, _, left, right = signal.peak_widths(spectrum.psd[a], idx, rel_height=0.5)
        for i, w, lo, hi in zip(idx, widths, left, right):
            if w * df <= max(4.0 * df, rel_width * f[i]):
                half = 0.5 * (hi - lo) + 2.0
                mask[a, max(int(np.floor(lo - half)), 0): int(np.ceil(hi + half)) + 1] = True
    return mask & (excess > 0)


def line_fraction(spectrum: Spectrum, excess: np.ndarray, low_hz: float = 0.0, high_hz: float = np.inf) -> float:
    """Share of the disturbance variance in ``[low_hz, high_hz]`` held by narrow lines, 0...1.

    NaN when the band holds no disturbance variance.
    """
    f = spectrum.frequency_hz
    sel = (f >= low_hz) & (f <= high_hz)
    mask = _line_mask(spectrum, excess)
    tot = excess[:, sel].sum()
    if tot <= 0:
        return float("nan")
    return float(excess[:, sel][mask[:, sel]].sum() / tot)


def find_peaks_axis(spectrum: Spectrum, axis: int, sample_rate_hz: float, max_peaks: int = 10) -> tuple[Peak, ...]:
    """Spectral lines of one axis, strongest first (`jitterlab.telemetry.spectra.find_spectral_peaks`).

    The amplitude is that of the equivalent sinusoid [rad/s] (for a decaying transient, an
    rms-like size rather than the initial amplitude).
    """
    from jitterlab.telemetry.spectra import find_spectral_peaks

    ps = find_spectral_peaks(spectrum.frequency_hz, spectrum.psd[axis], sample_rate_hz, spectrum.nperseg,
                             n_max=max_peaks)
    return tuple(Peak(frequency_hz=p.frequency_hz, amplitude=p.amplitude) for p in ps.peaks)


def _beats(spectrum: Spectrum, peaks: Mapping[str, Sequence[Peak]], fs: float, duration_s: float) -> tuple[Beat, ...]:
    from jitterlab.telemetry.spectra import Peak as TPeak
    from jitterlab.telemetry.spectra import PeakSet, detect_beats

    out = []
    bin_hz = fs / spectrum.nperseg
    for ax, pk in peaks.items():
        ps = PeakSet(tuple(TPeak(p.frequency_hz, p.amplitude, p.amplitude**2) for p in pk), bin_hz, 2.0 * bin_hz)
        for b in detect_beats(ps, duration_s):
            out.append(Beat(axis=ax, frequencies_hz=tuple(b.frequencies_hz), beat_period_s=b.beat_period_s))
    return tuple(out)


# --------------------------------------------------------------------------------------------
# time-domain evidence
# --------------------------------------------------------------------------------------------
def _bandpass(x: np.ndarray, fs: float, low_hz: float, high_hz: float, duration_s: float) -> np.ndarray:
    nyq = 0.5 * fs
    lo = max(low_hz, 2.0 / duration_s)
    hi = min(high_hz, 0.95 * nyq)
    if not lo < hi:
        return np.zeros_like(x)
    sos = signal.butter(4, [lo, hi], btype="bandpass", fs=fs, output="sos")
    # scipy's default edge padding is 3 x (2 x sections + 1) = 27 samples; a short record gets
    # what it has (zero-phase filtering of a record shorter than that is still defined)
    padlen = min(3 * (2 * len(sos) + 1), x.shape[-1] - 1)
    return signal.sosfiltfilt(sos, x, axis=-1, padlen=max(padlen, 0))


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    # a window longer than the record averages the whole record: cap it there (memory bound)
    n = int(max(1, min(float(n), x.shape[-1])))
    return ndimage.uniform_filter1d(x, size=n, axis=-1, mode="nearest")


def band_power(series: Series, low_hz: float, high_hz: float, smooth_s: float | None = None,
               noise_psd: np.ndarray | None = None) -> np.ndarray:
    """Band-limited rate power summed over the axes, smoothed, above the noise [(rad/s)^2].

    Parameters
    ----------
    series : Series
    low_hz, high_hz : float
        Band [Hz] (clipped to the record: >= 2/duration, <= 0.95 Nyquist).
    smooth_s : float, optional
        Moving-average length [s]; default three periods of the band's lower edge, 20...120 s.
    noise_psd : ndarray (3,), optional
        Noise floor per axis [(rad/s)^2/Hz]; its band power is subtracted (result >= 0).

    Returns
    -------
    ndarray (n,) [(rad/s)^2]
    """
    fs = series.sample_rate_hz
    y = _bandpass(series.rate_B, fs, low_hz, high_hz, series.duration_s)
    if smooth_s is None:
        smooth_s = min(max(20.0, 3.0 / max(low_hz, 2.0 / series.duration_s)), 120.0)
    p = _smooth((y**2).sum(axis=0), smooth_s * fs)
    if noise_psd is not None:
        bw = max(min(high_hz, 0.95 * 0.5 * fs) - max(low_hz, 2.0 / series.duration_s), 0.0)
        p = np.maximum(p - float(np.sum(noise_psd)) * bw, 0.0)
    return p


def find_terminators(t: np.ndarray, sun: np.ndarray) -> tuple[Terminator, ...]:
    """Sunrise/sunset crossings of the ``sun`` channel through 0.5, at the middle of the penumbra.

    Uses `jitterlab.telemetry.events.terminators_from_sun` (the event spans the penumbra; for a
    0/1 flag, the two samples around the switch).

    Examples
    --------
    >>> t = np.arange(10.0)
    >>> find_terminators(t, np.array([0, 0, 0, 1, 1, 1, 1, 0, 0, 0.0]))
    (Terminator(t_s=2.5, kind='sunrise'), Terminator(t_s=6.5, kind='sunset'))
    """
    from jitterlab.telemetry.events import terminators_from_sun

    return tuple(Terminator(t_s=0.5 * (e.t_start_s + e.t_end_s), kind=e.kind) for e in terminators_from_sun(t, sun))


def terminator_share(t: np.ndarray, power: np.ndarray, terminators: Sequence[Terminator],
                     window_s: float, lead_s: float = 60.0) -> tuple[float, float]:
    """Share of band energy, and of time, inside ``[t_k - lead_s, t_k + window_s]`` windows.

    `lead_s` admits onsets in the penumbra before a flag-type ``sun`` channel switches.

    Returns
    -------
    energy_share, time_share : float
    """
    inside = np.zeros(t.shape, bool)
    for term in terminators:
        inside |= (t >= term.t_s - lead_s) & (t <= term.t_s + window_s)
    tot = power.sum()
    e = float(power[inside].sum() / tot) if tot > 0 else float("nan")
    return e, float(inside.mean())


def condition_mask(series: Series, condition) -> np.ndarray | None:
    """Boolean (n,): when `condition` (a `catalog.Condition`) holds; None if its channel is absent."""
    x = series.context.get(condition.channel.lower())
    if x is None:
        return None
    kind = condition.active_when
    if kind == "nonzero":
        return x != 0.0
    if kind == "zero":
        return x == 0.0
    if kind == "below":
        return x < condition.threshold
    if kind == "above":
        return x > condition.threshold
    rate = np.abs(np.gradient(x, series.t))
    # a gimbal that moves keeps the source able to act for a few seconds after it stops
    moving = rate > condition.threshold
    return ndimage.binary_dilation(moving, iterations=max(1, int(5.0 * series.sample_rate_hz)))


def controller_phase(series: Series, axis: int, frequency_hz: float, half_width: float = 0.25) -> ControllerPhase:
    """Phase and normalised mean power of the control torque against the rate at a frequency.

    Both signals are band-passed (zero phase, ``(1 +- half_width) f``) and turned into analytic
    signals ``T, W``; ``z = sum(T conj(W))``. The phase of ``z`` is that of the torque relative
    to the rate; ``Re z / sqrt(sum|T|^2 sum|W|^2)`` is the normalised mean power the controller
    puts into the motion: a controller that reacts to a disturbance removes energy (torque
    opposing and lagging the rate, power < 0); a loop that drives an oscillation puts energy in
    (power > 0).

    References
    ----------
    Foster et al. (1995), Fig. 13: "the control torques always oppose and lag behind the
    vehicle rates. Therefore, the control system could not have induced the disturbances."

    Examples
    --------
    A damper (torque = -c w) opposes the rate exactly:

    >>> t = np.arange(8000) * 0.05
    >>> w = 1e-6 * np.sin(2 * np.pi * 0.1 * t)
    >>> s = series_from_arrays(t, np.vstack([w, 0 * w, 0 * w]), torque_B=np.vstack([-5.0 * w, 0 * w, 0 * w]))
    >>> cp = controller_phase(s, 0, 0.1)
    >>> round(abs(cp.phase_deg)), round(cp.power, 3)
    (180, -1.0)
    """
    if series.torque_B is None:
        raise InputError("controller_phase: the telemetry has no torque_v1..3 columns")
    fs = series.sample_rate_hz
    lo, hi = (1.0 - half_width) * frequency_hz, (1.0 + half_width) * frequency_hz
    w = _bandpass(series.rate_B[axis], fs, lo, hi, series.duration_s)
    tq = _bandpass(series.torque_B[axis], fs, lo, hi, series.duration_s)
    # drop the filter's edge transients (two periods of the lower edge at each end)
    edge = min(int(2.0 / lo * fs), w.size // 4)
    nfft = sp_fft.next_fast_len(w.size)  # a prime record length would make the FFT slow
    W = signal.hilbert(w, N=nfft)[edge: w.size - edge]
    T = signal.hilbert(tq, N=nfft)[edge: w.size - edge]
    z = np.sum(T * np.conj(W))
    norm = np.sqrt(np.sum(np.abs(T) ** 2) * np.sum(np.abs(W) ** 2))
    if norm <= 0:
        return ControllerPhase(AXES[axis], float(frequency_hz), float("nan"), float("nan"), float("nan"), 0.0)
    phase = float(np.degrees(np.angle(z)))
    lag = float((180.0 - phase + 180.0) % 360.0 - 180.0)
    return ControllerPhase(axis=AXES[axis], frequency_hz=float(frequency_hz), phase_deg=phase, lag_deg=lag,
                           power=float(z.real / norm), coherence=float(abs(z) / norm))


def torque_balance(series: Series, axis: int, frequency_hz: float, inertia_kgm2: float,
                   half_width: float = 0.25) -> float:
    """How much of the body's angular acceleration the control torque alone accounts for.

    In the band ``(1 +- half_width) f``, the torque an external disturbance must have supplied is
    ``tau_d = J dw/dt - tau_c`` (rigid body, Euler's equation about one principal axis). Returns
    ``rms(tau_d) / rms(J dw/dt)``: near 0 the control torque alone drives the motion (no
    external source is needed: the loop oscillates by itself); near or above 1 an external
    torque makes the motion and the controller only responds.

    Examples
    --------
    A body driven only by its (here sinusoidal) control torque:

    >>> t = np.arange(8000) * 0.05
    >>> w = 1e-6 * np.sin(2 * np.pi * 0.3 * t)
    >>> tau = 1000.0 * np.gradient(w, t)
    >>> s = series_from_arrays(t, np.vstack([w, 0 * w, 0 * w]), torque_B=np.vstack([tau, 0 * w, 0 * w]))
    >>> torque_balance(s, 0, 0.3, 1000.0) < 0.01  # finite-difference error of dw/dt
    True
    """
    if series.torque_B is None:
        raise InputError("torque_balance: the telemetry has no torque_v1..3 columns")
    fs = series.sample_rate_hz
    lo, hi = (1.0 - half_width) * frequency_hz, (1.0 + half_width) * frequency_hz
    w = _bandpass(series.rate_B[axis], fs, lo, hi, series.duration_s)
    tq = _bandpass(series.torque_B[axis], fs, lo, hi, series.duration_s)
    acc = inertia_kgm2 * np.gradient(w, series.t)
    edge = min(int(2.0 / lo * fs), w.size // 4)
    acc, tq = acc[edge: w.size - edge], tq[edge: w.size - edge]
    den = np.sqrt(np.mean(acc**2))
    return float(np.sqrt(np.mean((acc - tq) ** 2)) / den) if den > 0 else float("nan")


def decay_of(series: Series, low_hz: float, high_hz: float, frequency_hz: float,
             noise_psd: np.ndarray | None = None, beat_period_s: float | None = None) -> Decay:
    """Exponential decay (or growth) of a band's envelope after (before) its maximum.

    The log of the smoothed band power (sum of the axes) is fitted by a straight line from its
    maximum until it falls to 5 % of it (above the noise); power decays at 2 zeta omega, so
    ``zeta = rate / (2 pi f)`` with ``rate`` the amplitude decay rate. A maximum in the last
    10 % of the record with the power rising into it is growth (an unstable loop, say).
    With two beating modes, pass `beat_period_s`: a running maximum over one beat period traces
    the crests of the beats, whose nodes would otherwise end the fit early.

    Examples
    --------
    >>> t = np.arange(0.0, 2000.0, 0.2)
    >>> w = np.where(t > 200, np.exp(-0.01 * 2 * np.pi * 0.1 * (t - 200)) * np.sin(2 * np.pi * 0.1 * (t - 200)), 0)
    >>> d = decay_of(series_from_arrays(t, np.vstack([w, 0 * w, 0 * w])), 0.08, 0.12, 0.1)
    >>> d.kind, round(d.damping_ratio, 3)
    ('decaying', 0.01)
    """
    fs = series.sample_rate_hz
    p = band_power(series, low_hz, high_hz, smooth_s=max(2.0 / frequency_hz, 5.0), noise_psd=noise_psd)
    if beat_period_s:
        p = ndimage.maximum_filter1d(p, size=max(1, int(beat_period_s * fs)), mode="nearest")
    n = p.size
    edge = min(int(2.0 / max(low_hz, 1e-3) * fs), n // 10)
    core = p[edge: n - edge] if n - 2 * edge > 16 else p
    t = series.t[edge: n - edge] if n - 2 * edge > 16 else series.t
    if core.max() <= 0:
        return Decay("none", 0.0, float("nan"), float(frequency_hz))
    k = int(np.argmax(core))
    omega = 2.0 * np.pi * frequency_hz
    if k >= 0.9 * core.size:
        seg = slice(max(0, int(0.5 * core.size)), k + 1)
        y = core[seg]
        ok = y > 0.05 * core[k]
        if ok.sum() > 8:
            slope = np.polyfit(t[seg][ok], np.log(y[ok]), 1)[0]
            if slope > 0:
                return Decay("growing", float(0.5 * slope), float(-0.5 * slope / omega), float(frequency_hz))
    after = core[k:]
    below = np.nonzero(after < 0.05 * core[k])[0]
    stop = k + (below[0] if below.size else after.size)
    y = core[k:stop]
    if y.size < 8 or y.min() > 0.5 * core[k]:
        return Decay("none", 0.0, float("nan"), float(frequency_hz))
    slope = np.polyfit(t[k:stop], np.log(y), 1)[0]
    rate = -0.5 * slope  # amplitude decay rate
    return Decay("decaying" if rate > 0 else "none", float(rate), float(rate / omega), float(frequency_hz))


# --------------------------------------------------------------------------------------------
# assembling the evidence
# --------------------------------------------------------------------------------------------
def evidence_from_series(series: Series, warnings: Sequence[str] = ()) -> Evidence:
    """All the record-level evidence of one telemetry `Series`.

    Examples
    --------
    >>> t = np.arange(20000) * 0.1
    >>> rng = np.random.default_rng(1)
    >>> rate = 1e-9 * rng.standard_normal((3, t.size))
    >>> rate[1] += 3e-7 * np.sin(2 * np.pi * 0.1 * t)
    >>> ev = evidence_from_series(series_from_arrays(t, rate))
    >>> round(ev.peaks["V2"][0].frequency_hz, 2), ev.terminators is None
    (0.1, True)
    """
    spec = welch_spectrum(series)
    fs = series.sample_rate_hz
    peaks = {ax: find_peaks_axis(spec, i, fs) for i, ax in enumerate(AXES)}
    rms = {ax: float(np.std(series.rate_B[i])) for i, ax in enumerate(AXES)}
    beats = _beats(spec, peaks, fs, series.duration_s)
    terms = find_terminators(series.t, series.sun) if series.sun is not None else None
    warnings = list(warnings)
    if series.duration_s < 2.0 / 0.02:
        warnings.append(f"record of {series.duration_s:.0f} s is shorter than two 50 s beat periods "
                        "(0.10/0.12 Hz): close lines cannot be resolved")
    return Evidence(sample_rate_hz=series.sample_rate_hz, duration_s=series.duration_s, rms_rate_rad_s=rms,
                    peaks=peaks, beats=beats, terminators=terms, spectrum=spec, series=series,
                    warnings=tuple(warnings))


def _get(doc: Mapping, key: str, where: str):
    if key not in doc:
        raise InputError(f"{where}: missing key {key!r} of the analyze document")
    return doc[key]


def _list(v, what: str) -> list:
    if not isinstance(v, list):
        raise InputError(f"{what}: expected a list, got {type(v).__name__}")
    if len(v) > 100_000:
        raise InputError(f"{what}: {len(v):,} entries; at most 100,000")
    return v


def _number(v, what: str, lo: float | None = None, strict: bool = False) -> float:
    """A finite JSON number (not a string, not a boolean), optionally > or >= `lo`."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InputError(f"{what}: expected a number, got {str(v)[:100]!r}")
    x = float(v)
    if not np.isfinite(x) or (lo is not None and (x <= lo if strict else x < lo)):
        bound = "" if lo is None else f" {'>' if strict else '>='} {lo:g}"
        raise InputError(f"{what}: expected a finite number{bound}, got {x!r}")
    return x


def _axis(v, what: str) -> str:
    if v not in AXES:
        raise InputError(f"{what}: expected one of {', '.join(AXES)}, got {str(v)[:100]!r}")
    return v


def evidence_from_analysis(doc: Mapping, series: Series | None = None, where: str = "analyze document") -> Evidence:
    """Adapter from the ``jitterlab analyze --json`` document (DESIGN.md) to `Evidence`.

    The document's peaks, beats, modes and events are used as given (peak ``amplitude`` read as
    the rate sinusoid amplitude [rad/s]). With a `series` as well, the spectrum and the
    time-domain tests come from the record; without it those tests are undetermined.

    Examples
    --------
    >>> doc = {"sample_rate_hz": 1.0, "duration_s": 3600.0,
    ...        "axes": {"V1": {"rms_rate_rad_s": 1e-7, "peaks": [{"frequency_hz": 0.1, "amplitude": 1e-7}]},
    ...                 "V2": {"rms_rate_rad_s": 1e-7, "peaks": []}, "V3": {"rms_rate_rad_s": 1e-8, "peaks": []}},
    ...        "modes": [], "beats": [], "events": [], "warnings": []}
    >>> ev = evidence_from_analysis(doc)
    >>> ev.peaks["V1"][0].frequency_hz, ev.spectrum is None
    (0.1, True)
    """
    if not isinstance(doc, Mapping):
        raise InputError(f"{where}: expected a JSON object")
    axes = _get(doc, "axes", where)
    peaks, rms = {}, {}
    for ax in AXES:
        entry = axes.get(ax) if isinstance(axes, Mapping) else None
        if not isinstance(entry, Mapping):
            raise InputError(f"{where}: axes.{ax}: missing")
        raw = _list(entry.get("peaks", []), f"{where}: axes.{ax}.peaks")
        pk = []
        for i, p in enumerate(raw):
            w = f"{where}: axes.{ax}.peaks[{i}]"
            if not isinstance(p, Mapping):
                raise InputError(f"{w}: expected {{frequency_hz, amplitude}}")
            pk.append(Peak(_number(p.get("frequency_hz"), f"{w}.frequency_hz", lo=0.0),
                           _number(p.get("amplitude"), f"{w}.amplitude", lo=0.0)))
        r = entry.get("rms_rate_rad_s")
        rms[ax] = float("nan") if r is None else _number(r, f"{where}: axes.{ax}.rms_rate_rad_s", lo=0.0)
        peaks[ax] = tuple(sorted(pk, key=lambda p: -p.amplitude))
    beats, modes, events = [], [], []
    for i, b in enumerate(_list(doc.get("beats", []), f"{where}: beats")):
        w = f"{where}: beats[{i}]"
        fr = b.get("frequencies_hz") if isinstance(b, Mapping) else None
        if not isinstance(fr, list) or len(fr) != 2:
            raise InputError(f"{w}: expected {{axis, frequencies_hz: [f1, f2], beat_period_s}}")
        beats.append(Beat(_axis(b.get("axis"), f"{w}.axis"),
                          (_number(fr[0], f"{w}.frequencies_hz[0]", lo=0.0), _number(fr[1], f"{w}.frequencies_hz[1]", lo=0.0)),
                          _number(b.get("beat_period_s"), f"{w}.beat_period_s", lo=0.0)))
    for i, m in enumerate(_list(doc.get("modes", []), f"{where}: modes")):
        w = f"{where}: modes[{i}]"
        if not isinstance(m, Mapping):
            raise InputError(f"{w}: expected {{axis, frequency_hz, damping_ratio}}")
        modes.append(Mode(_axis(m.get("axis"), f"{w}.axis"), _number(m.get("frequency_hz"), f"{w}.frequency_hz", lo=0.0),
                          _number(m.get("damping_ratio"), f"{w}.damping_ratio")))
    for i, e in enumerate(_list(doc.get("events", []), f"{where}: events")):
        w = f"{where}: events[{i}]"
        if not isinstance(e, Mapping):
            raise InputError(f"{w}: expected {{t_start_s, t_end_s, kind}}")
        events.append(Event(_number(e.get("t_start_s"), f"{w}.t_start_s"), _number(e.get("t_end_s"), f"{w}.t_end_s"),
                            str(e.get("kind", ""))[:100]))
    beats, modes, events = tuple(beats), tuple(modes), tuple(events)
    warnings = tuple(str(w)[:1000] for w in _list(doc.get("warnings", []), f"{where}: warnings"))
    fs = _number(_get(doc, "sample_rate_hz", where), f"{where}: sample_rate_hz", lo=0.0, strict=True)
    dur = _number(_get(doc, "duration_s", where), f"{where}: duration_s", lo=0.0, strict=True)
    if series is None:
        return Evidence(sample_rate_hz=fs, duration_s=dur, rms_rate_rad_s=rms, peaks=peaks, beats=beats,
                        modes=modes, events=events, warnings=warnings)
    base = evidence_from_series(series)
    return dataclasses.replace(base, peaks=peaks, beats=beats or base.beats, modes=modes, events=events,
                               warnings=base.warnings + warnings)
