"""verification.md, "Telemetry and identification" and "Pointing": analytic cases.

- Two modes f1, f2 beat with period 1/|f1 - f2| (0.10 and 0.12 Hz -> 50 s); resolving them needs
  a record much longer than that.
- A mode above Nyquist aliases (a 0.6 Hz mode sampled at 1 Hz appears at 0.4 Hz) -- say so.
- Free-decay ERA recovers damping far better than ambient SSI for 0.1 Hz modes.
- Requirement 0.007 arcsec rms = 3.4e-8 rad.
"""

import numpy as np
import pytest

from jitterlab.constants import ARCSEC
from jitterlab.pointing import PointingConfig
from jitterlab.telemetry import modal_id as mi
from jitterlab.telemetry import spectra as sp
from jitterlab.telemetry.synthetic import modal_ambient, modal_free_decay


def test_beat_period_is_inverse_frequency_difference():
    fs = 2.0
    t = np.arange(0, 3000, 1 / fs)
    x = np.cos(2 * np.pi * 0.10 * t) + np.cos(2 * np.pi * 0.12 * t)
    # |x| envelope = 2 |cos(pi (f2 - f1) t)|: zeros every 1/(f2 - f1) = 50 s
    assert sp.envelope_beat_period(x, fs, 0.10, 0.12) == pytest.approx(50.0, rel=0.02)
    nper = sp.default_nperseg(t.size, fs)
    f, p = sp.welch_psd(x, fs, nper)
    (b,) = sp.detect_beats(sp.find_spectral_peaks(f, p, fs, nper), t[-1])
    assert b.beat_period_s == pytest.approx(50.0, rel=0.01)


def test_record_shorter_than_the_beat_cannot_resolve_the_pair():
    fs = 2.0
    t = np.arange(0, 40, 1 / fs)  # 40 s < 50 s beat period
    x = np.cos(2 * np.pi * 0.10 * t) + np.cos(2 * np.pi * 0.12 * t)
    nper = t.size
    f, p = sp.welch_psd(x, fs, nper)
    ps = sp.find_spectral_peaks(f, p, fs, nper)
    assert ps.resolution_hz > 0.02  # 2 bins of 1/40 Hz
    assert sp.detect_beats(ps, t[-1]) == []


def test_0p6_hz_at_1_hz_sampling_appears_at_0p4_hz_and_is_flagged():
    t = np.arange(0, 2000, 1.0)
    x = np.sin(2 * np.pi * 0.6 * t)
    f, p = sp.welch_psd(x, 1.0, 512)
    ps = sp.find_spectral_peaks(f, p, 1.0, 512)
    assert ps.peaks[0].frequency_hz == pytest.approx(0.4, abs=1 / 512)
    msgs = sp.aliasing_warnings(f, p, 1.0, ps, expected_hz=[0.6])
    assert any("appears at 0.4 Hz" in m for m in msgs)


def test_free_decay_era_beats_short_ambient_ssi_on_damping():
    # the same 4000 s at 2.5 Hz: a free decay vs white-noise-driven response
    fs = 2.5
    t = np.arange(0, 4000, 1 / fs)
    rng = np.random.default_rng(7)
    yd = modal_free_decay(t, amplitudes=[1, 0.7, 0.5]) + 0.02 * rng.standard_normal((3, t.size))
    ya = modal_ambient(t.size, fs, seed=7) + 0.05 * rng.standard_normal((3, t.size))
    era = mi.identify(yd, fs, "era", orders=range(6, 31, 2), fmin_hz=0.05, fmax_hz=1.0, decimate=False).modes
    ssi = mi.identify(ya, fs, "ssi", orders=range(6, 41, 2), fmin_hz=0.05, fmax_hz=1.0, decimate=False).modes

    def zerr(modes):
        m = min(modes, key=lambda md: abs(md.frequency_hz - 0.1))
        return abs(m.damping_ratio / 0.01 - 1)

    assert zerr(era) < 0.05  # a few % from a free decay
    assert zerr(ssi) > zerr(era)


def test_requirement_value():
    assert PointingConfig().requirement == pytest.approx(0.007 * ARCSEC, rel=0.01)
    assert 0.007 * ARCSEC == pytest.approx(3.4e-8, rel=0.01)
