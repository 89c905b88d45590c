"""End-to-end `analyze` / `jitterlab analyze` on telemetry whose truth is known."""

import json

import numpy as np
import pandas as pd
import pytest

from jitterlab.cli import main
from jitterlab.constants import ARCSEC
from jitterlab.telemetry import spectra
from jitterlab.telemetry.analyze import analyze, stream_summary, welch_parquet_dask, window_jitter
from jitterlab.telemetry.attitude import integrate_rates
from jitterlab.telemetry.readers import read_telemetry
from jitterlab.telemetry.synthetic import TRUTH_HST, synthetic_telemetry

DESIGN_KEYS = {"sample_rate_hz", "duration_s", "axes", "modes", "beats", "events", "jitter", "warnings"}


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    p = tmp_path_factory.mktemp("tlm") / "syn.parquet"
    pd.DataFrame(synthetic_telemetry(duration_s=6000.0, fs=4.0, seed=5)).to_parquet(p)
    return p


@pytest.fixture(scope="module")
def result(record):
    return analyze(read_telemetry(record))


def test_summary_has_the_design_keys(result):
    s = result.summary
    assert DESIGN_KEYS <= set(s)
    assert set(s["axes"]) == {"V1", "V2", "V3"}
    for d in s["axes"].values():
        assert {"rms_rate_rad_s", "peaks"} <= set(d) and all({"frequency_hz", "amplitude"} <= set(p) for p in d["peaks"])
    assert all({"axis", "frequency_hz", "damping_ratio"} <= set(m) for m in s["modes"])
    assert all({"axis", "frequencies_hz", "beat_period_s"} <= set(b) for b in s["beats"])
    assert all(set(e) == {"t_start_s", "t_end_s", "kind"} for e in s["events"])
    assert {"window_s", "rms_arcsec", "fraction_within_requirement"} <= set(s["jitter"])
    assert s["sample_rate_hz"] == pytest.approx(4.0) and s["duration_s"] == pytest.approx(6000.0)


def test_modes_beats_events_against_truth(result):
    s = result.summary
    modes = sorted(s["modes"], key=lambda m: m["frequency_hz"])
    assert len(modes) == 3  # the 0.10/0.12 pair resolved, nothing spurious
    for m, (f, z) in zip(modes, TRUTH_HST):
        assert m["frequency_hz"] == pytest.approx(f, rel=0.005)
        assert m["damping_ratio"] == pytest.approx(z, rel=0.30)
        assert m["method"] == "era"
    assert modes[2]["axis"] == "V3"  # paper: 0.6 Hz dominant in V3
    # the isolated 0.6 Hz decay: envelope and log-decrement damping agree with the truth too
    assert modes[2]["damping_ratio_hilbert"] == pytest.approx(0.005, rel=0.3)
    assert modes[2]["damping_ratio_log_decrement"] == pytest.approx(0.005, rel=0.3)
    beat = [b for b in s["beats"] if b["axis"] == "V2"][0]
    assert beat["beat_period_s"] == pytest.approx(50.0, rel=0.02)
    assert beat["envelope_period_s"] == pytest.approx(50.0, rel=0.05)
    assert beat["beat_period_from_modes_s"] == pytest.approx(50.0, rel=0.002)  # from ERA frequencies
    kinds = [e["kind"] for e in s["events"]]
    assert kinds.count("sunset") == 1 and kinds.count("sunrise") == 1 and kinds.count("transient") == 2
    assert s["warnings"] == []


def test_jitter_matches_the_pointing_definition(result):
    # the quiet part is gyro noise only: 2e-9 rad/s white at 4 Hz integrates to far below 7 mas,
    # the transitions (0.1 arcsec oscillations) are far above: the fraction within is between.
    j = result.summary["jitter"]
    assert 0.5 < j["fraction_within_requirement"] < 0.95
    assert j["worst_window_rms_arcsec"] > 0.03
    ph = j["phases"]
    assert ph["transition"]["median_window_rms_arcsec"] > 10 * ph["quiet"]["median_window_rms_arcsec"]
    assert ph["transition"]["fraction_within_requirement"] == 0.0
    assert ph["quiet"]["fraction_within_requirement"] > 0.95  # windows whose centre is quiet may overlap a decay


def test_aliasing_warned_for_0p6_hz_at_1_hz_sampling(tmp_path):
    p = tmp_path / "slow.csv"
    pd.DataFrame(synthetic_telemetry(duration_s=6000.0, fs=1.0, seed=1)).to_csv(p, index=False)
    an = analyze(read_telemetry(p), expected_hz=(0.6,))
    w = " | ".join(an.summary["warnings"])
    assert "a mode at 0.6 Hz is above the 0.5 Hz Nyquist frequency (1 Hz sampling) and appears at 0.4 Hz" in w
    assert "peak at 0.4" in w  # found from the data alone as well


def test_cli_json_and_figures(record, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["analyze", str(record), "--json", "--out", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert DESIGN_KEYS <= set(doc)
    assert json.loads((out / "analysis.json").read_text())["modes"] == doc["modes"]
    names = sorted(p.name for p in (out / "figures").iterdir())
    assert names == ["spectra.png", "spectrogram.png", "stabilisation.png", "time_history.png"]
    assert all((out / "figures" / n).stat().st_size > 10_000 for n in names)


def test_cli_bad_option_no_partial_output(record, tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["analyze", str(record), "--out", str(out), "--window-s", "-5"]) == 2
    assert "--window-s" in capsys.readouterr().err
    assert not out.exists()


def test_attitude_removes_bias_and_drift():
    t = np.arange(0.0, 3000.0, 0.5)
    w = 2 * np.pi * 0.1
    truth = 0.1 * ARCSEC * np.sin(w * t)
    rate = 0.1 * ARCSEC * w * np.cos(w * t) + 2e-7 + 1e-10 * t  # bias + linear bias drift
    att = integrate_rates(t, rate)
    # quadratic detrend removes bias and drift; the trapezoid rule loses (w dt)^2/12 = 0.8 % of
    # the amplitude at 0.1 Hz sampled at 2 Hz, and the fit distorts the sine by ~0.3 % at the ends
    assert np.max(np.abs(att - truth)) < 0.015 * 0.1 * ARCSEC
    segs = [(0, 3000), (3100, 6000)]
    att2 = integrate_rates(t, rate, segments=segs)
    assert np.isnan(att2[3000:3100]).all() and np.isfinite(att2[3100:]).all()


def test_stream_summary_equals_in_memory_welch(tmp_path):
    d = synthetic_telemetry(duration_s=4000.0, fs=4.0, seed=2)
    p = tmp_path / "s.parquet"
    pd.DataFrame(d).to_parquet(p, row_group_size=3000)
    s = stream_summary(p, batch_rows=2500, seg_s=256.0)
    nper = int(256 * 4)
    f, ref = spectra.welch_psd(d["v2"], 4.0, nper)
    ps = spectra.find_spectral_peaks(f, ref, 4.0, nper, fmin_hz=2 * 4.0 / nper)
    got = [q["frequency_hz"] for q in s["axes"]["V2"]["peaks"]]
    np.testing.assert_allclose(got, [q.frequency_hz for q in ps.peaks], rtol=1e-12)
    assert s["axes"]["V2"]["rms_rate_rad_s"] == pytest.approx(np.std(d["v2"]), rel=1e-9)
    jw = window_jitter(d["t"], d["v2"], d["v3"], 60.0)
    assert s["jitter"]["n_windows"] == jw.size
    assert s["jitter"]["fraction_within_requirement"] == pytest.approx(np.mean(jw <= 3.4e-8))
    assert any(b["beat_period_s"] == pytest.approx(50, rel=0.03) for b in s["beats"])
    # terminators from the sun column, across batch boundaries: the 8.5-s linear penumbrae end at
    # 1500 s (sunset) and 3600 s (sunrise); illumination crosses 0.5 at 1495.75 / 3595.75 s, so the
    # first 4-Hz sample on the new side is 1496.0 s (0.47 < 0.5) and 3595.75 s (exactly 0.5)
    assert [(e["kind"], e["t_end_s"]) for e in s["events"]] == [("sunset", 1496.0), ("sunrise", 3595.75)]


def test_stream_summary_restarts_at_gaps(tmp_path):
    d = pd.DataFrame(synthetic_telemetry(duration_s=3000.0, fs=2.0, seed=3))
    d = d.drop(index=range(3000, 3100))
    p = tmp_path / "gap.csv"
    d.to_csv(p, index=False)
    s = stream_summary(p, batch_rows=1500, seg_s=128.0)
    assert any("1 gaps" in w for w in s["warnings"])
    # segments: 3000 and 2900 samples of 256, step 128 -> 22 + 21 averages
    assert s["axes"]["V1"]["welch_averages"] == (3000 - 256) // 128 + 1 + (2900 - 256) // 128 + 1


def test_welch_on_dask_from_parquet(tmp_path):
    d = synthetic_telemetry(duration_s=3000.0, fs=4.0, seed=4)
    p = tmp_path / "d.parquet"
    pd.DataFrame(d).to_parquet(p, row_group_size=2000)
    f, psd, n = welch_parquet_dask(p, "v3", seg_s=128.0, scheduler="sync", blocksize_rows=1700)
    f0, p0 = spectra.welch_psd(d["v3"], 4.0, 512)
    np.testing.assert_allclose(psd, p0, rtol=1e-10)


def test_cli_stream_mode(tmp_path, capsys):
    p = tmp_path / "big.parquet"
    pd.DataFrame(synthetic_telemetry(duration_s=3000.0, fs=2.0, seed=6)).to_parquet(p, row_group_size=1000)
    assert main(["analyze", str(p), "--json", "--stream", "--chunk-rows", "1500"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert DESIGN_KEYS <= set(doc)
    assert doc["modes"] == [] and any("streaming mode" in w for w in doc["warnings"])
    f = sorted(q["frequency_hz"] for q in doc["axes"]["V3"]["peaks"][:3])
    np.testing.assert_allclose(f, [0.1, 0.12, 0.6], atol=2 * doc["axes"]["V3"]["bin_hz"])


def test_cli_terminators_from_orbit(tmp_path, capsys):
    from jitterlab.orbit import OrbitConfig, orbit_geometry

    d = synthetic_telemetry(duration_s=6000.0, fs=2.0, seed=7)
    del d["sun"]
    p = tmp_path / "nosun.csv"
    pd.DataFrame(d).to_csv(p, index=False)
    ecl = orbit_geometry(OrbitConfig(altitude=611.16e3, beta=0.0)).eclipse
    noon = 1500.0 - ecl.umbra_start  # put the umbra entry at record time 1500 s
    assert main(["analyze", str(p), "--json", "--altitude-km", "611.16", "--beta-deg", "0",
                 "--noon-s", str(noon)]) == 0
    doc = json.loads(capsys.readouterr().out)
    sunset = [e for e in doc["events"] if e["kind"] == "sunset"]
    assert len(sunset) == 1 and sunset[0]["t_end_s"] == pytest.approx(1500.0, abs=1.0)
    assert main(["analyze", str(p), "--altitude-km", "611.16"]) == 2
    assert "--noon-s" in capsys.readouterr().err


def test_transfer_key_with_injected_torque(tmp_path):
    # a test torque on V2 into a rigid body + 0.1 Hz mode, no other excitation
    from scipy import signal

    fs, n = 2.0, 24000
    rng = np.random.default_rng(8)
    u = 0.5 * rng.standard_normal(n)
    w = 2 * np.pi * 0.1
    num = np.polyadd(np.polymul([1 / 8e4], [1, 2 * 0.01 * w, w * w]), np.polymul([3e-5, 0], [1, 0]))
    den = np.polymul([1, 0], [1, 2 * 0.01 * w, w * w])
    bd, ad, _ = signal.cont2discrete((num, den), 1 / fs, method="zoh")
    y = signal.lfilter(np.ravel(bd), ad, u)
    t = np.arange(n) / fs
    df = pd.DataFrame({"t": t, "v1": 1e-9 * rng.standard_normal(n), "v2": y, "v3": 1e-9 * rng.standard_normal(n),
                       "torque_v2": u})
    p = tmp_path / "tf.parquet"
    df.to_parquet(p)
    s = analyze(read_telemetry(p), identify_modes=False, manoeuvre_threshold=1.0).summary
    modes = s["transfer"]["V2"]["modes"]
    assert len(modes) == 1
    assert modes[0]["frequency_hz"] == pytest.approx(0.1, rel=0.005)
    assert modes[0]["damping_ratio"] == pytest.approx(0.01, rel=0.3)
    assert "V1" not in s["transfer"]  # no torque column for V1


def test_degenerate_records(tmp_path, capsys):
    """All-zero rates, a record shorter than a window, gaps everywhere: results or exit 2, no warnings
    (the suite turns warnings into errors) and no traceback."""
    rng = np.random.default_rng(0)
    cases = {
        "zeros": pd.DataFrame({"t": np.arange(500.0), "v1": 0.0, "v2": 0.0, "v3": 0.0}),
        "short": pd.DataFrame({"t": np.arange(20.0), "v1": rng.random(20) * 1e-7, "v2": 1e-7, "v3": 0.0}),
        "gappy": pd.DataFrame({"t": np.r_[np.arange(0, 100.0), np.arange(200, 230.0), np.arange(400, 1000.0)],
                               **{f"v{k}": 1e-8 * rng.standard_normal(730) for k in (1, 2, 3)}}),
    }
    for name, df in cases.items():
        p = tmp_path / f"{name}.csv"
        df.to_csv(p, index=False)
        assert main(["analyze", str(p), "--json", "--out", str(tmp_path / name)]) == 0, name
        doc = json.loads(capsys.readouterr().out)
        assert DESIGN_KEYS <= set(doc)
    p = tmp_path / "tiny.csv"
    pd.DataFrame({"t": [0.0, 1.0, 2.0], "v1": [0, 1e-7, 0], "v2": 0.0, "v3": 0.0}).to_csv(p, index=False)
    assert main(["analyze", str(p), "--json"]) == 2
    assert "at least 16 usable samples" in capsys.readouterr().err


def test_ambient_segment_ssi(tmp_path):
    # no transients at all: 8000 s of white-noise-driven response -> SSI on the ambient record
    from jitterlab.telemetry.synthetic import modal_ambient

    fs = 2.5
    n = int(8000 * fs)
    y = 3e-8 * modal_ambient(n, fs, seed=3) + 1e-9 * np.random.default_rng(4).standard_normal((3, n))
    p = tmp_path / "amb.parquet"
    pd.DataFrame({"t": np.arange(n) / fs, "v1": y[0], "v2": y[1], "v3": y[2]}).to_parquet(p)
    s = analyze(read_telemetry(p)).summary
    assert s["modes"] and all(m["method"] == "ssi" for m in s["modes"])
    assert s["modes_ambient_ssi"]
    f = sorted(m["frequency_hz"] for m in s["modes"])
    for f0, _ in TRUTH_HST:  # frequencies within 0.5 % (damping needs hours of ambient data)
        assert min(abs(np.array(f) / f0 - 1)) < 0.005


def test_cli_out_naming_a_file_exits_2_and_leaves_it(record, tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("keep")
    rc = main(["analyze", str(record), "--out", str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and "--out" in err and "Traceback" not in err and f.read_text() == "keep"
