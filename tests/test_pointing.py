"""Tests of jitterlab.pointing: hand-computed windowed rms of sinusoids and steps."""

import numpy as np
import pytest

from jitterlab.config import load_scenario, parse_section
from jitterlab.constants import ARCSEC
from jitterlab.errors import InputError
from jitterlab.pointing import PointingConfig, jitter_metrics, los_window_rms, sliding_rms


def _brute(t, x, window, remove_mean=True):
    out = np.empty_like(x)
    for i, ti in enumerate(t):
        w = x[np.abs(t - ti) <= window / 2 + 1e-9]
        out[i] = np.std(w) if remove_mean else np.sqrt(np.mean(w ** 2))
    return out


def test_sinusoid_whole_periods():
    # 0.1 Hz, window 60 s = 6 periods; the centred window holds 601 samples at 10 Hz, i.e. 6
    # periods plus one sample, so the rms is A/sqrt(2) to O(1/600).
    t = np.arange(0.0, 300.0, 0.1)
    a = 2.0
    r = sliding_rms(t, a * np.sin(2 * np.pi * 0.1 * t + 0.3), 60.0)
    mid = (t > 30) & (t < 270)
    np.testing.assert_allclose(r[mid], a / np.sqrt(2), rtol=3e-3)


def test_step_hand_computed():
    # Step of height A at t = 50 s, 1 s samples, 20 s window: the window centred on 50 s holds
    # 40..60, i.e. 10 zeros and 11 A's, std = A sqrt(p(1-p)) with p = 11/21 (exact).
    t = np.arange(0.0, 100.0, 1.0)
    amp = 3.0
    x = np.where(t >= 50, amp, 0.0)
    r = sliding_rms(t, x, 20.0)
    p = 11 / 21
    assert r[50] == pytest.approx(amp * np.sqrt(p * (1 - p)), rel=1e-12)
    assert r[20] == pytest.approx(0.0, abs=1e-12)
    assert r[80] == pytest.approx(0.0, abs=1e-9)
    # plain rms of a constant A is A; about the mean it is 0
    assert sliding_rms(t, np.full_like(t, amp), 20.0, remove_mean=False)[30] == pytest.approx(amp)
    assert sliding_rms(t, np.full_like(t, amp), 20.0)[30] == pytest.approx(0.0, abs=1e-12)


def test_step_fraction_within_requirement():
    # Full-window centres: 10..89 s (80 samples). Windows that see the step: centres 40..59 (20);
    # the smallest of their std is A sqrt(20)/21 = 0.213 A > requirement, so 60/80 are within.
    t = np.arange(0.0, 100.0, 1.0)
    amp = 0.1 * ARCSEC
    x = np.where(t >= 50, amp, 0.0)
    m = jitter_metrics(t, {"V1": 0 * t, "V2": x, "V3": 0 * t}, requirement=0.01 * ARCSEC, window=20.0)
    assert m.fraction_within_requirement == pytest.approx(60 / 80)
    p = 11 / 21
    assert m.summary["worst_window_rms_arcsec"] == pytest.approx(0.1 * np.sqrt(p * (1 - p)), rel=1e-9)
    assert m.summary["peak_arcsec"]["V2"] == pytest.approx(0.05)  # about the record mean A/2
    assert m.summary["rms_arcsec"]["V2"] == pytest.approx(0.05)   # std of a 50/50 step = A/2


def test_non_uniform_sampling_matches_brute_force():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.05, 0.3, 800))
    x = 1e-3 + 1e-8 * rng.standard_normal(t.size)  # offset much larger than the jitter
    for rm in (True, False):
        np.testing.assert_allclose(sliding_rms(t, x, 7.0, remove_mean=rm), _brute(t, x, 7.0, rm), rtol=1e-6)


def test_los_is_v2_v3_only_and_summary_keys():
    t = np.arange(0.0, 600.0, 0.1)
    big_roll = 1.0 * ARCSEC * np.sin(2 * np.pi * 0.6 * t)
    v3 = 0.004 * ARCSEC * np.sin(2 * np.pi * 0.1 * t)  # LOS rms 0.00283 arcsec < 0.007
    m = jitter_metrics(t, {"V1": big_roll, "V2": 0 * t, "V3": v3}, window=60.0)
    s = m.summary
    assert set(s) >= {"requirement_arcsec", "window_s", "rms_arcsec", "peak_arcsec",
                      "fraction_within_requirement", "worst_window_rms_arcsec"}
    assert s["requirement_arcsec"] == pytest.approx(3.4e-8 / ARCSEC)
    assert s["fraction_within_requirement"] == 1.0  # roll does not count
    assert s["rms_arcsec"]["V1"] == pytest.approx(1 / np.sqrt(2), rel=1e-3)
    assert s["peak_arcsec"]["V3"] == pytest.approx(0.004, rel=1e-3)
    np.testing.assert_allclose(los_window_rms(t, 0 * t, v3, 60.0)[m.full_window], 0.004 / np.sqrt(2) * ARCSEC,
                               rtol=3e-3)


def test_per_phase_statistics():
    t = np.arange(0.0, 1200.0, 0.5)
    quiet = t < 600
    v2 = np.where(quiet, 0.001, 0.05) * ARCSEC * np.sin(2 * np.pi * 0.1 * t)
    phase = np.where(quiet, "quiet", "transition")
    m = jitter_metrics(t, {"V1": 0 * t, "V2": v2, "V3": 0 * t}, window=60.0, phase=phase)
    ph = m.summary["phases"]
    assert set(ph) == {"quiet", "transition"}
    assert ph["quiet"]["fraction_of_time"] == pytest.approx(0.5)
    assert ph["quiet"]["rms_arcsec"]["V2"] == pytest.approx(0.001 / np.sqrt(2), rel=1e-2)
    assert ph["transition"]["rms_arcsec"]["V2"] == pytest.approx(0.05 / np.sqrt(2), rel=1e-2)
    assert ph["transition"]["fraction_within_requirement"] == 0.0
    # windows entirely inside the transition half: LOS rms = 0.05/sqrt(2) arcsec
    assert ph["transition"]["median_window_rms_arcsec"] == pytest.approx(0.05 / np.sqrt(2), rel=1e-2)
    # A quiet centre whose window reaches d seconds past 600 s sees rms ~ (0.05/sqrt 2) sqrt(d/60);
    # that exceeds 0.007 once d > 60 (0.007 / 0.03536)^2 = 2.35 s, so quiet centres 30..572.35 s
    # are within: 542.35/570 (tolerance: one 0.5-s sample either way, the quiet part's own rms).
    d_star = 60 * (0.007 / (0.05 / np.sqrt(2))) ** 2
    assert ph["quiet"]["fraction_within_requirement"] == pytest.approx((540 + d_star) / 570, abs=1.5 / 1140)


def test_short_record_is_one_window():
    t = np.arange(0.0, 10.0, 0.1)
    v2 = 0.02 * ARCSEC * np.sin(2 * np.pi * 1.0 * t)
    m = jitter_metrics(t, {"V1": 0 * t, "V2": v2, "V3": 0 * t}, window=60.0)
    assert m.summary["worst_window_rms_arcsec"] == pytest.approx(0.02 / np.sqrt(2), rel=1e-2)
    assert m.fraction_within_requirement == 0.0


@pytest.mark.parametrize("kwargs, match", [
    ({"t": [0.0, 1.0, 1.0]}, "strictly increasing"),
    ({"attitude": {"V1": [0, 0, 0], "V2": [0, 0, 0]}}, "missing axis 'V3'"),
    ({"attitude": {"V1": [0, 0, 0], "V2": [0, np.nan, 0], "V3": [0, 0, 0]}}, r"attitude\['V2'\]"),
    ({"window": 0.0}, "window"),
    ({"requirement": -1.0}, "requirement"),
    ({"phase": ["day", "dusk", "day"]}, "unknown label 'dusk'"),
])
def test_bad_input(kwargs, match):
    args = {"t": [0.0, 1.0, 2.0], "attitude": {a: [0.0, 0.0, 0.0] for a in ("V1", "V2", "V3")},
            "requirement": 1e-8, "window": 1.0}
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        jitter_metrics(**args)


def test_config_table():
    cfg = parse_section(PointingConfig, {"requirement": "0.007 arcsec", "window": "2 min"}, "[pointing]")
    assert cfg.requirement == pytest.approx(0.007 * ARCSEC)
    assert cfg.window == 120.0
    with pytest.raises(InputError, match="window"):
        parse_section(PointingConfig, {"window": "-1 s"}, "[pointing]")
    sc = load_scenario("hst-1990")
    if sc.pointing is not None:
        assert sc.pointing.requirement == pytest.approx(3.4e-8, rel=0.01)
