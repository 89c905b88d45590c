"""Spectra of telemetry: raw periodogram, Welch (in memory, streaming, Dask), spectrogram,
peaks with their resolution, beats, aliasing warnings.

Offers
------
raw_periodogram       the paper's spectrum: one FFT of the raw record, no window, no bias removal
welch_psd             Welch PSD of one contiguous record (same result as scipy.signal.welch)
welch_segments        Welch over several contiguous segments of a gappy record
welch_stream          Welch over an iterator of chunks, bounded memory (same numbers)
welch_dask            the same kernel over a dask array (any scheduler / cluster)
spectrogram           time-frequency PSD (scipy.signal.spectrogram)
find_spectral_peaks   peaks -> `PeakSet` stating bin spacing and resolvable separation
Peak, PeakSet
detect_beats          close peak pairs -> beat period 1/|f1 - f2|
envelope_beat_period  beat period from the Hilbert envelope of the band-passed signal
aliasing_warnings     energy near/above Nyquist, peaks near Nyquist, known modes above Nyquist

Notes
-----
Welch's frequency resolution is set by the segment length T_seg: bins are 1/T_seg apart and a
Hann window's main lobe is 4 bins wide, so two equal peaks are resolved when they are at least
about 2 bins (2/T_seg) apart. Resolving 0.10 and 0.12 Hz (the paper's beat) needs T_seg ≥ 100 s,
hence the default 512-s segments.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import numpy as np
from scipy import signal

from jitterlab.errors import InputError

__all__ = [
    "raw_periodogram",
    "welch_psd",
    "welch_segments",
    "welch_stream",
    "welch_dask",
    "welch_sums",
    "spectrogram",
    "find_spectral_peaks",
    "Peak",
    "PeakSet",
    "detect_beats",
    "Beat",
    "envelope_beat_period",
    "aliasing_warnings",
    "default_nperseg",
]


def raw_periodogram(x, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of the raw record, as the paper's Fig. 9 spectra.

    "A single average of raw telemetry data without windowing or bias removal" (Foster et al.
    1995): one FFT of the whole record, rectangular window, the mean left in (so the DC bin holds
    the bias). Amplitude scaling: a sinusoid of amplitude A on a bin shows as A.

    Parameters
    ----------
    x : ndarray (n,)
    fs : float [Hz]

    Returns
    -------
    f : ndarray [Hz]
    amplitude : ndarray (unit of x)

    Examples
    --------
    >>> fs = 10.0
    >>> t = np.arange(0, 100, 1 / fs)
    >>> f, a = raw_periodogram(3.0 * np.sin(2 * np.pi * 0.1 * t), fs)
    >>> float(f[np.argmax(a)]), round(float(a.max()), 6)
    (0.1, 3.0)
    """
    x = np.asarray(x, float)
    n = x.size
    spec = np.abs(np.fft.rfft(x)) / n
    spec[1:] *= 2.0
    if n % 2 == 0:
        spec[-1] /= 2.0
    return np.fft.rfftfreq(n, 1.0 / fs), spec


def default_nperseg(n: int, fs: float, seg_s: float = 512.0) -> int:
    """Welch segment length: `seg_s` seconds (512 s resolves 0.10/0.12 Hz), at most n // 2 samples
    (so at least 3 half-overlapping averages), at least 16."""
    return int(max(16, min(int(round(seg_s * fs)), max(n // 2, 16), n)))


def _window(nperseg: int, window="hann") -> np.ndarray:
    return signal.get_window(window, nperseg)


def welch_sums(x: np.ndarray, nperseg: int, step: int, win: np.ndarray, detrend="constant") -> tuple[np.ndarray, int]:
    """Sum of |FFT|² over the full segments starting at 0, step, 2·step, ... of `x`.

    The kernel shared by `welch_psd`, `welch_stream` and `welch_dask`: sums are additive, so any
    partition of the record gives the same total. Processes segments in blocks to bound memory.
    """
    x = np.asarray(x, float)
    nseg = 0 if x.size < nperseg else (x.size - nperseg) // step + 1
    total = np.zeros(nperseg // 2 + 1)
    block = max(1, (1 << 22) // nperseg)  # ~32 MB of segment data at a time
    for s0 in range(0, nseg, block):
        k = np.arange(s0, min(nseg, s0 + block))
        segs = np.lib.stride_tricks.sliding_window_view(x, nperseg)[k * step]
        if detrend == "constant":
            segs = segs - segs.mean(axis=1, keepdims=True)
        elif detrend == "linear":
            segs = signal.detrend(segs, axis=1, type="linear")
        elif detrend not in (False, None, "none"):
            raise InputError(f"detrend: expected 'constant', 'linear' or False, got {detrend!r}")
        total += np.sum(np.abs(np.fft.rfft(segs * win, axis=1)) ** 2, axis=0)
    return total, nseg


def _finish(total: np.ndarray, nseg: int, fs: float, win: np.ndarray, nperseg: int):
    if nseg == 0:
        raise InputError(f"Welch: record shorter than one segment ({nperseg} samples)")
    psd = total / nseg / (fs * np.sum(win ** 2))
    psd[1:] *= 2.0
    if nperseg % 2 == 0:
        psd[-1] /= 2.0
    return np.fft.rfftfreq(nperseg, 1.0 / fs), psd


def _check_welch(fs, nperseg, overlap):
    if not (np.isfinite(fs) and fs > 0):
        raise InputError(f"fs: expected a positive sample rate in Hz, got {fs!r}")
    if int(nperseg) < 4:
        raise InputError(f"nperseg: expected at least 4 samples, got {nperseg!r}")
    if not (0.0 <= overlap < 1.0):
        raise InputError(f"overlap: expected a fraction in [0, 1), got {overlap!r}")
    nperseg = int(nperseg)
    step = nperseg - int(np.floor(overlap * nperseg))
    return nperseg, max(step, 1)


def welch_psd(x, fs: float, nperseg: int, window="hann", overlap: float = 0.5, detrend="constant"):
    """One-sided Welch PSD [unit²/Hz] of a contiguous record.

    Identical to ``scipy.signal.welch(x, fs, window, nperseg, noverlap=floor(overlap*nperseg),
    detrend=detrend)``; implemented with `welch_sums` so that the streaming and Dask versions are
    the same computation.

    Examples
    --------
    >>> x = np.random.default_rng(0).standard_normal(4096)
    >>> f, p = welch_psd(x, 2.0, 256)
    >>> f2, p2 = signal.welch(x, 2.0, nperseg=256)
    >>> bool(np.allclose(p, p2))
    True
    """
    nperseg, step = _check_welch(fs, nperseg, overlap)
    win = _window(nperseg, window)
    total, nseg = welch_sums(np.asarray(x, float), nperseg, step, win, detrend)
    return _finish(total, nseg, fs, win, nperseg)


def welch_segments(x, segments, fs: float, nperseg: int, window="hann", overlap: float = 0.5,
                   detrend="constant"):
    """Welch PSD averaged over the full segments of several contiguous index ranges of `x`.

    Returns ``(f, psd, n_averages)``. Ranges shorter than `nperseg` contribute nothing.
    """
    nperseg, step = _check_welch(fs, nperseg, overlap)
    win = _window(nperseg, window)
    total = np.zeros(nperseg // 2 + 1)
    count = 0
    x = np.asarray(x, float)
    for i0, i1 in segments:
        tot, n = welch_sums(x[i0:i1], nperseg, step, win, detrend)
        total += tot
        count += n
    f, p = _finish(total, count, fs, win, nperseg)
    return f, p, count


def welch_stream(chunks: Iterable[np.ndarray], fs: float, nperseg: int, window="hann", overlap: float = 0.5,
                 detrend="constant"):
    """Welch PSD over a stream of consecutive chunks with memory O(chunk + nperseg).

    Gives the same result as `welch_psd` on the concatenated record (the same segments).
    Returns ``(f, psd, n_averages, n_samples)``.

    Examples
    --------
    >>> x = np.random.default_rng(1).standard_normal(10000)
    >>> f, p, n, m = welch_stream(np.array_split(x, 7), 1.0, 512)
    >>> bool(np.allclose(p, welch_psd(x, 1.0, 512)[1])), m
    (True, 10000)
    """
    nperseg, step = _check_welch(fs, nperseg, overlap)
    win = _window(nperseg, window)
    total = np.zeros(nperseg // 2 + 1)
    count = 0
    buf = np.empty(0)
    n_samples = 0
    for chunk in chunks:
        c = np.asarray(chunk, float).ravel()
        n_samples += c.size
        buf = np.concatenate((buf, c)) if buf.size else c
        tot, n = welch_sums(buf, nperseg, step, win, detrend)
        total += tot
        count += n
        buf = buf[n * step:].copy() if n else buf  # keep from the next segment start on
    f, p = _finish(total, count, fs, win, nperseg)
    return f, p, count, n_samples


def _dask_block(block, head, nperseg, step, win, detrend):
    x = np.concatenate((block, head)) if head is not None and head.size else block
    # only segments *starting* in this block (start < len(block))
    n_start = 0 if block.size == 0 else (block.size - 1) // step + 1
    usable = min(x.size, (n_start - 1) * step + nperseg) if n_start else 0
    return welch_sums(x[:usable], nperseg, step, win, detrend)


def welch_dask(x, fs: float, nperseg: int, window="hann", overlap: float = 0.5, detrend="constant",
               scheduler=None):
    """Welch PSD of a 1-D dask array, one task per chunk, reduced by summation.

    The chunks are first made multiples of the step; each task sums the segments that start in
    its chunk, borrowing the first ``nperseg - step`` samples of the next chunk. Runs on whatever
    scheduler is active (a ``distributed.Client`` cluster included) or `scheduler`.
    Returns ``(f, psd, n_averages)``.
    """
    import dask
    import dask.array as da

    nperseg, step = _check_welch(fs, nperseg, overlap)
    win = _window(nperseg, window)
    x = da.asarray(x).astype(float)
    chunk = max(step * max(1, int(np.ceil(max(x.chunks[0]) / step))), step * int(np.ceil(nperseg / step)))
    x = x.rechunk(chunk)
    blocks = x.to_delayed().ravel()
    ov = nperseg - step
    parts = []
    for i, b in enumerate(blocks):
        head = dask.delayed(lambda nb: nb[:ov])(blocks[i + 1]) if i + 1 < len(blocks) else None
        parts.append(dask.delayed(_dask_block)(b, head, nperseg, step, win, detrend))
    results = dask.compute(*parts, scheduler=scheduler)
    total = np.sum([r[0] for r in results], axis=0)
    count = int(sum(r[1] for r in results))
    f, p = _finish(total, count, fs, win, nperseg)
    return f, p, count


def spectrogram(x, fs: float, nperseg: int, overlap: float = 0.5, window="hann"):
    """Spectrogram (PSD density [unit²/Hz]) -> ``(f [Hz], t [s], Sxx (nf, nt))``."""
    nperseg, step = _check_welch(fs, nperseg, overlap)
    return signal.spectrogram(np.asarray(x, float), fs=fs, window=window, nperseg=nperseg,
                              noverlap=nperseg - step, detrend="constant", scaling="density")


@dataclasses.dataclass(frozen=True)
class Peak:
    """A spectral peak: frequency [Hz], equivalent-sinusoid amplitude (unit of the signal), PSD."""

    frequency_hz: float
    amplitude: float
    psd: float


@dataclasses.dataclass(frozen=True)
class PeakSet:
    """Peaks of one spectrum and the resolution they were found at.

    Attributes
    ----------
    peaks : tuple of Peak        strongest first
    bin_hz : float               spacing of the frequency bins (1 / T_seg)
    resolution_hz : float        smallest separation at which two equal peaks are resolved
                                 (2 bins for a Hann window)
    """

    peaks: tuple
    bin_hz: float
    resolution_hz: float


def find_spectral_peaks(f, psd, fs: float, nperseg: int, n_max: int = 8, min_prominence_db: float = 6.0,
                        min_height_ratio: float = 10.0, window="hann", fmin_hz: float = 0.0) -> PeakSet:
    """Peaks of a Welch PSD, with parabolic (log) interpolation of the frequency.

    A peak must stand `min_prominence_db` above its surroundings and `min_height_ratio` times above
    the median PSD. Amplitudes are those of the sinusoid that would give the same peak:
    A = sqrt(2 · PSD · ENBW), ENBW = fs Σw²/(Σw)² (for a decaying transient this is an rms-like
    size, not the initial amplitude).

    Examples
    --------
    >>> fs = 4.0
    >>> t = np.arange(0, 4000, 1 / fs)
    >>> x = np.sin(2 * np.pi * 0.1 * t) + 0.5 * np.sin(2 * np.pi * 0.12 * t)
    >>> x = x + 0.01 * np.random.default_rng(0).standard_normal(t.size)
    >>> f, p = welch_psd(x, fs, 2048)
    >>> ps = find_spectral_peaks(f, p, fs, 2048)
    >>> [round(pk.frequency_hz, 3) for pk in ps.peaks[:2]], round(ps.resolution_hz, 5)
    ([0.1, 0.12], 0.00391)
    """
    f = np.asarray(f, float)
    p = np.asarray(psd, float)
    lp = 10 * np.log10(np.maximum(p, np.max(p) * 1e-30 + 1e-300))
    idx, props = signal.find_peaks(lp, prominence=min_prominence_db)
    win = _window(nperseg, window)
    enbw = fs * np.sum(win ** 2) / np.sum(win) ** 2
    floor = np.median(p[1:]) if p.size > 1 else 0.0
    out = []
    for i in idx:
        if i == 0 or i == p.size - 1 or f[i] < fmin_hz or p[i] < min_height_ratio * floor:
            continue
        a, b, c = lp[i - 1], lp[i], lp[i + 1]
        den = a - 2 * b + c
        d = 0.5 * (a - c) / den if den != 0 else 0.0
        d = float(np.clip(d, -0.5, 0.5))
        fi = f[i] + d * (f[1] - f[0])
        pk = 10 ** ((b - 0.25 * (a - c) * d) / 10)
        out.append(Peak(frequency_hz=float(fi), amplitude=float(np.sqrt(2 * pk * enbw)), psd=float(pk)))
    out.sort(key=lambda q: -q.psd)
    bin_hz = fs / nperseg
    return PeakSet(peaks=tuple(out[:n_max]), bin_hz=bin_hz, resolution_hz=2.0 * bin_hz)


@dataclasses.dataclass(frozen=True)
class Beat:
    """Two close peaks and their beat period 1/|f1 - f2| [s]."""

    frequencies_hz: tuple
    beat_period_s: float
    envelope_period_s: float | None = None


def detect_beats(peaks: PeakSet, duration_s: float, max_relative_separation: float = 0.35,
                 min_amplitude_ratio: float = 0.1, min_fraction_of_max: float = 0.1) -> list[Beat]:
    """Pairs of resolved peaks close enough to beat: |f1-f2| < max_relative_separation·f_low.

    The weaker peak must be at least `min_amplitude_ratio` of the stronger, both at least
    `min_fraction_of_max` of the strongest peak of the spectrum (a beat must be visible in the
    time history), the separation at least the stated resolution, and the beat period shorter
    than the record.

    References
    ----------
    Foster et al. (1995), Fig. 9: rate gyro 5 beats between ≈0.1 and ≈0.12 Hz (period ≈ 50 s).

    Examples
    --------
    >>> ps = PeakSet((Peak(0.1, 1.0, 1.0), Peak(0.12, 0.5, 0.25), Peak(0.6, 0.3, 0.1)), 0.002, 0.004)
    >>> [(b.frequencies_hz, round(b.beat_period_s, 6)) for b in detect_beats(ps, 4000.0)]
    [((0.1, 0.12), 50.0)]
    """
    top = max((q.amplitude for q in peaks.peaks), default=0.0)
    pk = sorted((q for q in peaks.peaks if q.amplitude >= min_fraction_of_max * top), key=lambda q: q.frequency_hz)
    out = []
    used = set()
    for i in range(len(pk)):
        for j in range(i + 1, len(pk)):
            a, b = pk[i], pk[j]
            df = b.frequency_hz - a.frequency_hz
            if df < peaks.resolution_hz or df > max_relative_separation * a.frequency_hz:
                continue
            if min(a.amplitude, b.amplitude) < min_amplitude_ratio * max(a.amplitude, b.amplitude):
                continue
            if 1.0 / df > duration_s or i in used or j in used:
                continue
            used.update((i, j))
            out.append(Beat(frequencies_hz=(a.frequency_hz, b.frequency_hz), beat_period_s=1.0 / df))
    return out


def envelope_beat_period(x, fs: float, f1_hz: float, f2_hz: float) -> float | None:
    """Beat period [s] measured from the envelope of `x` band-passed around f1..f2.

    The Hilbert envelope of two sinusoids f1, f2 oscillates at |f1 - f2|; its spectral peak near
    that frequency gives an independent beat period (None if the envelope shows no such peak).

    Examples
    --------
    >>> fs = 4.0
    >>> t = np.arange(0, 2000, 1 / fs)
    >>> x = np.sin(2 * np.pi * 0.1 * t) + 0.8 * np.sin(2 * np.pi * 0.12 * t)
    >>> round(envelope_beat_period(x, fs, 0.1, 0.12))
    50
    """
    x = np.asarray(x, float)
    lo, hi = sorted((f1_hz, f2_hz))
    dfb = hi - lo
    nyq = fs / 2
    band = (max(lo - dfb, 0.2 * lo), min(hi + dfb, 0.95 * nyq))
    if band[1] <= band[0] or x.size < 8 * fs / dfb:
        return None
    sos = signal.butter(4, band, btype="bandpass", fs=fs, output="sos")
    y = signal.sosfiltfilt(sos, x - np.mean(x))
    env = np.abs(signal.hilbert(y))
    cut = int(min(env.size // 10, 2 * fs / dfb))
    env = env[cut: env.size - cut]
    env = env - np.mean(env)
    n = env.size
    nfft = 1 << int(np.ceil(np.log2(8 * n)))
    spec = np.abs(np.fft.rfft(env * signal.get_window("hann", n), nfft))
    fr = np.fft.rfftfreq(nfft, 1 / fs)
    sel = (fr > 0.5 * dfb) & (fr < 1.5 * dfb)
    if not np.any(sel) or spec[sel].max() < 3 * np.median(spec[1:]):
        return None
    fb = fr[sel][np.argmax(spec[sel])]
    return float(1.0 / fb)


def aliasing_warnings(f, psd, fs: float, peaks: PeakSet | None = None, expected_hz=(), axis: str = "",
                      near_fraction: float = 0.75, energy_fraction: float = 0.02) -> list[str]:
    """Warnings when energy sits near or above Nyquist (fs/2).

    - more than `energy_fraction` of the variance above ``near_fraction`` × Nyquist;
    - a peak above ``near_fraction`` × Nyquist (it may be the alias |f - k fs| of a higher mode);
    - an `expected_hz` frequency (e.g. a model mode) above Nyquist, with where it aliases to.

    Examples
    --------
    >>> ps = PeakSet((Peak(0.4, 1.0, 1.0),), 0.001, 0.002)
    >>> aliasing_warnings([0, 0.4], [0, 1], 1.0, ps, expected_hz=[0.6], axis="V3")[-1]
    'V3: a mode at 0.6 Hz is above the 0.5 Hz Nyquist frequency (1 Hz sampling) and appears at 0.4 Hz'
    """
    f = np.asarray(f, float)
    p = np.asarray(psd, float)
    nyq = fs / 2
    pre = f"{axis}: " if axis else ""
    out = []
    tot = np.sum(p[1:])
    hi = f >= near_fraction * nyq
    if tot > 0 and np.sum(p[hi & (f > 0)]) > energy_fraction * tot:
        out.append(f"{pre}{100 * np.sum(p[hi & (f > 0)]) / tot:.0f} % of the variance lies above "
                   f"{near_fraction:.2f} x Nyquist ({near_fraction * nyq:.3g} Hz of {nyq:.3g} Hz): energy near or "
                   "above Nyquist may be aliased (a mode at f > fs/2 appears at |f - k fs|)")
    if peaks is not None:
        for pk in peaks.peaks:
            if pk.frequency_hz >= near_fraction * nyq:
                cands = ", ".join(f"{c:.3g}" for c in (fs - pk.frequency_hz, fs + pk.frequency_hz))
                out.append(f"{pre}peak at {pk.frequency_hz:.4g} Hz is near the {nyq:.3g} Hz Nyquist frequency: it "
                           f"may be an alias of a mode at {cands} Hz")
    for fe in expected_hz:
        if fe > nyq:
            k = np.round(fe / fs)
            fa = abs(fe - k * fs)
            out.append(f"{pre}a mode at {fe:g} Hz is above the {nyq:g} Hz Nyquist frequency ({fs:g} Hz sampling) "
                       f"and appears at {fa:.3g} Hz")
    return out
