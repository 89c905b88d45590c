"""Spectra: raw periodogram, Welch (memory/stream/Dask agree with scipy), peaks with resolution,
beats, aliasing warnings."""

import numpy as np
import pytest
from scipy import signal

from jitterlab.telemetry import spectra as sp


def _pair(fs=4.0, duration=4000.0, seed=0, noise=0.01):
    t = np.arange(0, duration, 1 / fs)
    x = np.sin(2 * np.pi * 0.1 * t) + 0.6 * np.sin(2 * np.pi * 0.12 * t + 1.0)
    return t, x + noise * np.random.default_rng(seed).standard_normal(t.size)


def test_raw_periodogram_keeps_bias_and_no_window():
    fs = 1.0
    t = np.arange(0, 200, 1 / fs)
    x = 0.5 + 2.0 * np.cos(2 * np.pi * 0.05 * t)  # 0.05 Hz is on a bin of a 200-s record
    f, a = sp.raw_periodogram(x, fs)
    assert a[0] == pytest.approx(0.5)  # no bias removal: DC bin = the mean
    assert a[np.argmin(abs(f - 0.05))] == pytest.approx(2.0)  # rectangular window: exact amplitude
    assert np.sort(a)[-3] < 1e-12  # no leakage from a bin-centred tone


@pytest.mark.parametrize("detrend", ["constant", "linear"])
def test_welch_memory_stream_dask_equal_scipy(detrend):
    import dask.array as da

    x = np.random.default_rng(2).standard_normal(50_001) + np.linspace(0, 3, 50_001)
    f0, p0 = signal.welch(x, 10.0, nperseg=1024, noverlap=512, detrend=detrend)
    f1, p1 = sp.welch_psd(x, 10.0, 1024, detrend=detrend)
    _, p2, n2, _ = sp.welch_stream(np.array_split(x, 13), 10.0, 1024, detrend=detrend)
    _, p3, n3 = sp.welch_dask(da.from_array(x, chunks=7777), 10.0, 1024, detrend=detrend, scheduler="sync")
    for p in (p1, p2, p3):
        np.testing.assert_allclose(p, p0, rtol=1e-10)  # the same arithmetic up to summation order
    assert n2 == n3 == (50_001 - 1024) // 512 + 1


def test_welch_segments_skip_short_and_average_long():
    x = np.random.default_rng(0).standard_normal(5000)
    f, p, n = sp.welch_segments(x, [(0, 2000), (2000, 2100), (2100, 5000)], 1.0, 256)
    _, pa, na, _ = sp.welch_stream([x[:2000]], 1.0, 256)
    _, pb, nb, _ = sp.welch_stream([x[2100:]], 1.0, 256)
    assert n == na + nb
    np.testing.assert_allclose(p, (pa * na + pb * nb) / n, rtol=1e-12)


def test_pair_resolved_with_long_segments_and_resolution_stated():
    fs = 4.0
    t, x = _pair(fs)
    nper = sp.default_nperseg(t.size, fs)  # 512 s
    f, p = sp.welch_psd(x, fs, nper)
    ps = sp.find_spectral_peaks(f, p, fs, nper)
    assert ps.bin_hz == pytest.approx(fs / nper) and ps.resolution_hz == pytest.approx(2 * fs / nper)
    got = sorted(pk.frequency_hz for pk in ps.peaks[:2])
    # interpolated peak frequency within a quarter bin of the truth
    np.testing.assert_allclose(got, [0.10, 0.12], atol=0.25 * ps.bin_hz)
    amps = {round(pk.frequency_hz, 2): pk.amplitude for pk in ps.peaks[:2]}
    # equivalent-sinusoid amplitude; Hann scalloping up to 1.42 dB (-15 %) between bins
    assert amps[0.1] == pytest.approx(1.0, rel=0.16) and amps[0.12] == pytest.approx(0.6, rel=0.16)


def test_pair_not_resolved_with_short_segments():
    # 64-s segments: bins 0.0156 Hz, resolution 0.031 Hz > 0.02 Hz separation -> one peak
    fs = 4.0
    t, x = _pair(fs)
    f, p = sp.welch_psd(x, fs, 256)
    ps = sp.find_spectral_peaks(f, p, fs, 256)
    assert ps.resolution_hz > 0.02
    assert sum(0.08 < pk.frequency_hz < 0.14 for pk in ps.peaks) == 1
    assert sp.detect_beats(ps, t[-1]) == []


def test_beat_of_0p10_0p12_is_50_s():
    fs = 4.0
    t, x = _pair(fs)
    nper = sp.default_nperseg(t.size, fs)
    f, p = sp.welch_psd(x, fs, nper)
    beats = sp.detect_beats(sp.find_spectral_peaks(f, p, fs, nper), t[-1])
    assert len(beats) == 1
    # 1/(0.12-0.10) = 50 s; the peak frequencies are good to ~1e-4 Hz -> period to ~0.5 %
    assert beats[0].beat_period_s == pytest.approx(50.0, rel=0.01)
    # independent: the envelope of the band-passed signal oscillates at the beat frequency
    assert sp.envelope_beat_period(x, fs, 0.10, 0.12) == pytest.approx(50.0, rel=0.03)


def test_aliasing_warning_for_0p6_hz_mode_at_1_hz():
    fs = 1.0
    t = np.arange(0, 3000, 1 / fs)
    x = np.sin(2 * np.pi * 0.6 * t) + 0.5 * np.sin(2 * np.pi * 0.1 * t)  # 0.6 Hz shows at 0.4 Hz
    x += 0.01 * np.random.default_rng(0).standard_normal(t.size)
    f, p = sp.welch_psd(x, fs, 512)
    ps = sp.find_spectral_peaks(f, p, fs, 512)
    assert ps.peaks[0].frequency_hz == pytest.approx(0.4, abs=ps.bin_hz)
    w = sp.aliasing_warnings(f, p, fs, ps, expected_hz=[0.6], axis="V3")
    assert any("above 0.75 x Nyquist" in s for s in w)
    assert any("peak at 0.4" in s and "alias of a mode at 0.6" in s for s in w)
    assert any("a mode at 0.6 Hz" in s and "appears at 0.4 Hz" in s for s in w)


def test_no_aliasing_warning_for_well_sampled_record():
    t, x = _pair(4.0)
    f, p = sp.welch_psd(x, 4.0, 2048)
    assert sp.aliasing_warnings(f, p, 4.0, sp.find_spectral_peaks(f, p, 4.0, 2048)) == []


def test_spectrogram_shows_the_tone_switch():
    fs = 2.0
    t = np.arange(0, 2000, 1 / fs)
    x = np.where(t < 1000, np.sin(2 * np.pi * 0.1 * t), np.sin(2 * np.pi * 0.3 * t))
    f, tt, s = sp.spectrogram(x, fs, 256)
    assert f[np.argmax(s[:, tt < 900].mean(axis=1))] == pytest.approx(0.1, abs=fs / 256)
    assert f[np.argmax(s[:, tt > 1100].mean(axis=1))] == pytest.approx(0.3, abs=fs / 256)


def test_weak_close_peaks_are_not_a_beat():
    ps = sp.PeakSet((sp.Peak(0.1, 1.0, 1.0), sp.Peak(0.45, 0.05, 0.01), sp.Peak(0.5, 0.04, 0.01)), 0.002, 0.004)
    assert sp.detect_beats(ps, 4000.0) == []  # 0.45/0.50 are 5 % of the main line
