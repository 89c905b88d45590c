"""Events: terminators from a sun column or an orbit, transient onsets, manoeuvres, phases."""

import numpy as np
import pytest

from jitterlab.orbit import OrbitConfig, orbit_geometry
from jitterlab.telemetry import events as ev
from jitterlab.telemetry.synthetic import synthetic_telemetry


def test_terminators_from_sun_column_span_the_penumbra():
    d = synthetic_telemetry(duration_s=5000.0, fs=2.0)
    terms = ev.terminators_from_sun(d["t"], d["sun"])
    assert [e.kind for e in terms] == ["sunset", "sunrise"]
    # 8.5-s linear penumbra ending at 1500 s (sunset) and at 3600 s (sunrise), 0.5-s samples
    assert terms[0].t_start_s == pytest.approx(1491.5, abs=0.5) and terms[0].t_end_s == pytest.approx(1500.0)
    assert terms[1].t_start_s == pytest.approx(3591.5, abs=0.5) and terms[1].t_end_s == pytest.approx(3600.0)


def test_terminators_from_orbit_match_eclipse_times():
    cfg = OrbitConfig(altitude=611.16e3, beta=0.0)
    ecl = orbit_geometry(cfg).eclipse
    t = np.arange(0.0, ecl.period, 0.5)
    noon = 1000.0
    sun = ev.sun_from_orbit(t + noon, cfg, t_noon_s=noon)
    terms = ev.terminators_from_sun(t, sun)
    assert [e.kind for e in terms] == ["sunset", "sunrise"]
    # the event spans the penumbra: from penumbra start to umbra start (sunset), 0.5-s sampling
    assert terms[0].t_start_s == pytest.approx(ecl.penumbra_start, abs=0.6)
    assert terms[0].t_end_s == pytest.approx(ecl.umbra_start, abs=0.6)
    assert terms[1].t_end_s == pytest.approx(ecl.penumbra_end, abs=0.6)
    # verification.md: ~8.6 s penumbra at 611 km, beta 0
    assert terms[0].t_end_s - terms[0].t_start_s == pytest.approx(8.6, abs=1.0)


def test_transient_onset_and_phases_with_sun():
    d = synthetic_telemetry(duration_s=6000.0, fs=2.0)
    r = np.vstack([d["v1"], d["v2"], d["v3"]])
    es = ev.find_events(d["t"], r, np.ones(d["t"].size, bool), sun=d["sun"])
    onsets = [e.t_start_s for e in es.of_kind("transient")]
    assert onsets == pytest.approx([1500.0, 3600.0], abs=1.0)  # decays start at the terminators
    ph = es.phase
    t = d["t"]
    assert set(ph[(t > 1500) & (t < 1790)]) == {"transition"}  # 300 s after the terminator
    assert ph[np.searchsorted(t, 1000.0)] == "quiet"  # before the first transient: noise only
    # late in the night the 0.1 Hz decay (tau = 160 s) has died out -> quiet
    assert ph[np.searchsorted(t, 3500.0)] == "quiet"
    kinds = {e.kind for e in es.events}
    assert kinds >= {"sunset", "sunrise", "transient", "transition", "quiet"}


def test_manoeuvre_masked():
    t = np.arange(0.0, 3000.0, 1.0)
    r = 1e-9 * np.random.default_rng(0).standard_normal((3, t.size))
    r[2, 1000:1300] += 1.7e-3  # a 0.1 deg/s slew for 300 s
    es = ev.find_events(t, r, np.ones(t.size, bool))
    man = es.of_kind("manoeuvre")
    assert len(man) == 1
    # the 10-s moving mean crosses the threshold 5 s before/after the slew edges
    assert man[0].t_start_s == pytest.approx(995.0, abs=1.5) and man[0].t_end_s == pytest.approx(1304.0, abs=1.5)
    assert not es.usable[(t > 940) & (t < 1360)].any()  # 60-s settling margin
    assert es.usable[(t < 930) | (t > 1370)].all()
    assert not es.of_kind("transient")  # the slew is masked, not taken for a transient


def test_phase_without_sun_is_transition_or_quiet():
    t = np.arange(0.0, 2000.0, 1.0)
    r = 1e-9 * np.random.default_rng(1).standard_normal((3, t.size))
    r[0, 800:] += 3e-7 * np.exp(-(t[800:] - 800) / 100) * np.sin(2 * np.pi * 0.1 * (t[800:] - 800))
    es = ev.find_events(t, r, np.ones(t.size, bool))
    assert set(np.unique(es.phase)) == {"transition", "quiet"}
    assert es.phase[850] == "transition" and es.phase[100] == "quiet"


def test_close_manoeuvre_crossings_merge():
    t = np.arange(0.0, 1000.0, 1.0)
    r = np.zeros((3, t.size))
    for t0 in (100, 130, 160):  # three bursts 30 s apart (< 60 s margin): one manoeuvre
        r[0, t0:t0 + 15] = 1e-4
    man, usable = ev.detect_manoeuvres(t, r, np.ones(t.size, bool))
    assert len(man) == 1 and man[0].t_start_s < 100 and man[0].t_end_s > 170
