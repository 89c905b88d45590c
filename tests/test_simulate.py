"""Simulated telemetry: sampling, gyro projection, noise level, file formats, CLI errors.

A synthetic chain result (orbit stage of hst-1990 + a stand-in control stage whose history is
a known two-mode oscillation) lets these tests check the writer against exact truth without
depending on the control stage's physics.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from jitterlab.chain import run_chain
from jitterlab.cli import main
from jitterlab.config import load_scenario
from jitterlab.errors import InputError
from jitterlab.simulate import (TelemetryNoise, gyro_channels, sample_history, telemetry_frame,
                                telemetry_from_chain, write_telemetry)

F1, F2, F3 = 0.10, 0.12, 0.60   # Hz: the paper's V2 pair and V3 mode
A = 4.6e-7                      # rad/s: ~0.15 arcsec at 0.1 Hz, the paper's transition amplitude


@dataclasses.dataclass(frozen=True)
class _FakeControl:
    dataset: xr.Dataset
    summary: dict = dataclasses.field(default_factory=dict)


def _truth(t):
    return np.column_stack([0.01 * A * np.sin(2 * np.pi * F1 * t),
                            A * (np.sin(2 * np.pi * F1 * t) + 0.5 * np.sin(2 * np.pi * F2 * t)),
                            A * np.sin(2 * np.pi * F3 * t + 0.3)])


@pytest.fixture(scope="module")
def chain_result():
    sc = load_scenario("hst-1990")
    res = run_chain(sc, until="orbit")
    e = res.orbit.geometry.eclipse
    t = np.arange(e.umbra_end - 200.0, e.umbra_end + 400.0, 1 / 40)  # 40 Hz around sunrise
    w = _truth(t)
    ds = xr.Dataset({f"rate_V{k + 1}": ("time", w[:, k], {"units": "rad/s"}) for k in range(3)}
                    | {f"torque_V{k + 1}": ("time", -0.1 * w[:, k], {"units": "N m"}) for k in range(3)},
                    coords={"time": ("time", t, {"units": "s"})})
    return dataclasses.replace(res, control=_FakeControl(ds))


def test_sampling_is_exact_at_source_samples_and_linear_between():
    t = np.arange(0, 10, 0.1)
    x = np.sin(t)
    assert np.array_equal(sample_history(t, x, t[::5]), x[::5])
    mid = sample_history(t, x, t[:-1] + 0.05)
    assert np.allclose(mid, 0.5 * (x[:-1] + x[1:]), rtol=0, atol=1e-15)
    with pytest.raises(InputError, match="outside the simulated span"):
        sample_history(t, x, [11.0])


def test_gyro_channels_invert_to_body_rates():
    from jitterlab.telemetry.gyros import hst_gyro_axes

    axes = hst_gyro_axes()
    w = _truth(np.linspace(0, 30, 301))
    g = gyro_channels(w, axes)
    # Independent least squares with any 3 non-coplanar gyros (here 1, 2, 4) recovers ω exactly.
    sub = axes[[0, 1, 3]]
    back = np.linalg.solve(sub, g[:, [0, 1, 3]].T).T
    assert np.allclose(back, w, rtol=0, atol=1e-12 * A)


def test_noise_level_matches_the_angle_random_walk():
    n, fs = 200_000, 40.0
    df = telemetry_frame(np.arange(n) / fs, np.zeros((n, 3)), noise=TelemetryNoise(1e-5), rate_hz=fs, seed=3)
    sigma = 1e-5 * math.radians(1) / 60 * math.sqrt(fs)   # ARW [rad/√s] × √fs
    # Sample std of 2e5 normals is within 1/sqrt(2n) = 0.16 % of the truth: 5-sigma band of 0.8 %.
    assert df["v2"].std() == pytest.approx(sigma, rel=0.008)
    # Integrated over T the angle walks like N √T: the defining property of an ARW.
    angle = np.cumsum(df["v1"].to_numpy()) / fs
    T = n / fs
    assert abs(angle[-1]) < 5 * sigma / math.sqrt(fs) * math.sqrt(n)  # 5 sigma of N √T
    again = telemetry_frame(np.arange(n) / fs, np.zeros((n, 3)), noise=TelemetryNoise(1e-5), rate_hz=fs, seed=3)
    assert df.equals(again) and T > 0


def test_telemetry_from_chain_samples_the_closed_loop_history(chain_result):
    df, axes = telemetry_from_chain(chain_result, rate_hz=10.0, noise=None, duration_s=300.0)
    t0 = df.attrs["t0_from_noon_s"]
    assert axes is None and list(df.columns) == ["t", "v1", "v2", "v3", "sun", "torque_v1", "torque_v2", "torque_v3"]
    assert len(df) == 3001 and df["t"].iloc[-1] == pytest.approx(300.0)
    w = _truth(t0 + df["t"].to_numpy())
    # Linear interpolation of a 0.6 Hz sine sampled at 40 Hz: error <= (ωΔt)²/8 of the amplitude
    # (= 0.0044 A); 10 Hz output times are source samples here, so the error is rounding only.
    assert np.allclose(df[["v1", "v2", "v3"]].to_numpy(), w, rtol=0, atol=1e-9 * A)
    # The record starts 200 s before umbra exit: dark, then the sunrise ramp, then full Sun.
    sun = df["sun"].to_numpy()
    assert sun[0] == 0.0 and sun[-1] == 1.0 and np.all(np.diff(sun) >= -1e-12)
    ramp = df["t"][(sun > 0) & (sun < 1)]
    e = chain_result.orbit.geometry.eclipse
    assert ramp.max() - ramp.min() == pytest.approx(e.penumbra, abs=0.2)  # one 10 Hz step


def test_gyro_telemetry_round_trips_through_the_reader(chain_result, tmp_path):
    readers = pytest.importorskip("jitterlab.telemetry.readers")
    df, axes = telemetry_from_chain(chain_result, rate_hz=5.0, noise=None, duration_s=100.0, gyros=True)
    assert [c for c in df.columns if c.startswith("g")] == [f"g{k}" for k in range(1, 7)]
    assert "v1" not in df.columns
    paths = write_telemetry(df, tmp_path / "tlm.parquet", axes=axes)
    assert [p.name for p in paths] == ["tlm.parquet", "tlm.parquet.axes.csv"]
    from jitterlab.telemetry.gyros import read_gyro_axes

    assert np.allclose(read_gyro_axes(paths[1]), axes, atol=1e-12)
    tlm = readers.read_telemetry(paths[0], gyro_axes=paths[1])
    w = _truth(df.attrs["t0_from_noon_s"] + df["t"].to_numpy())
    # Noise-free gyros: the reader's least squares over six gyros returns the true rates to
    # rounding (axes written with 12 decimals).
    assert np.allclose(tlm.rates.T, w, rtol=0, atol=1e-9 * A)
    assert tlm.sun is not None and tlm.torque is not None


@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".nc", ".h5"])
def test_every_format_holds_the_same_numbers(chain_result, tmp_path, suffix):
    readers = pytest.importorskip("jitterlab.telemetry.readers")
    df, _ = telemetry_from_chain(chain_result, rate_hz=2.0, noise=TelemetryNoise(), seed=1, duration_s=60.0)
    (p,) = write_telemetry(df, tmp_path / f"tlm{suffix}")
    back = readers.read_frame(p)
    # CSV keeps 10 significant digits (relative 1e-10); binary formats are exact.
    for c in df.columns:
        assert np.allclose(back[c].to_numpy(dtype=float), df[c].to_numpy(), rtol=1e-9, atol=0), c
    assert not list(tmp_path.glob(".*"))


def test_duration_and_rate_limits(chain_result):
    with pytest.raises(InputError, match="--duration-s"):
        telemetry_from_chain(chain_result, duration_s=1e5)
    with pytest.raises(InputError, match="--rate-hz"):
        telemetry_from_chain(chain_result, rate_hz=100.0)
    no_ctrl = dataclasses.replace(chain_result, control=None)
    with pytest.raises(InputError, match="no closed-loop history"):
        telemetry_from_chain(no_ctrl)
    with pytest.raises(InputError, match="unknown telemetry file type"):
        write_telemetry(pd.DataFrame({"t": [0.0]}), "x.xlsx")


@pytest.mark.parametrize("args, word", [
    (["--out", "x.xlsx"], "--out"),
    (["--out", "x.csv", "--rate-hz", "0"], "--rate-hz"),
    (["--out", "x.csv", "--duration-s", "-1"], "--duration-s"),
    (["nonexistent-scenario", "--out", "x.csv"], "unknown scenario"),
])
def test_cli_bad_input_exits_2(tmp_path, capsys, monkeypatch, args, word):
    monkeypatch.chdir(tmp_path)
    rc = main(["simulate-telemetry", *args])
    err = capsys.readouterr().err
    assert rc == 2 and word in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())  # nothing written


def test_cli_writes_telemetry_that_the_reader_accepts(tmp_path, capsys, monkeypatch, chain_result):
    """The command end to end, with the chain's control stage replaced by the stand-in (so
    the test does not depend on the control stage's cost); the gyro file and its axes file
    are what ``analyze --gyro-axes`` reads."""
    import json

    from jitterlab import chain

    readers = pytest.importorskip("jitterlab.telemetry.readers")
    fake = chain_result.control
    monkeypatch.setattr(chain, "RUNNERS", {"orbit": chain.RUNNERS["orbit"],
                                           "structure": lambda sc, up: _FakeControl(xr.Dataset()),
                                           "control": lambda sc, up: fake})
    monkeypatch.setattr(chain, "_NEEDS_TABLES", {"orbit": ("orbit",)})
    out = tmp_path / "tlm.nc"
    rc = main(["simulate-telemetry", "hst-1990", "--out", str(out), "--rate-hz", "4", "--duration-s", "250",
               "--gyros", "--seed", "3", "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    doc = json.loads(cap.out)
    assert doc["n_samples"] == 1001 and doc["files"] == [str(out), str(out) + ".axes.csv"]
    tlm = readers.read_telemetry(out, gyro_axes=out.with_name(out.name + ".axes.csv"))
    w = _truth(doc["t0_from_noon_s"] + tlm.t)
    # ARW 1e-5 deg/√h at 4 Hz: 5.8e-9 rad/s per gyro, ~0.6 of that per axis from six gyros;
    # 6 sigma of it bounds the difference from the truth.
    sigma = 1e-5 * math.radians(1) / 60 * math.sqrt(4.0)
    assert np.max(np.abs(tlm.rates.T - w)) < 6 * sigma


def test_whole_orbit_history_repeats_for_longer_records(chain_result):
    """A control history covering one whole orbit from noon is extended periodically."""
    e = chain_result.orbit.geometry.eclipse
    t = np.arange(0.0, e.period, 0.5)
    w = _truth(t)
    ds = xr.Dataset({f"rate_V{k + 1}": ("time", w[:, k]) for k in range(3)}, coords={"time": t})
    res = dataclasses.replace(chain_result, control=_FakeControl(ds))
    df, _ = telemetry_from_chain(res, duration_s=2.5 * e.period, rate_hz=0.5, noise=None)
    assert df["t"].iloc[-1] == pytest.approx(2.5 * e.period, abs=2.0)
    v = df["v2"].to_numpy()
    n_orbit = np.searchsorted(df["t"].to_numpy(), e.period)
    # A sample in the second orbit is the first orbit's history at the same orbit time (exact
    # up to rounding of t mod T), and the illumination repeats with it.
    tt = df["t"].to_numpy()
    j = np.searchsorted(tt, tt[:100] + e.period)
    assert np.allclose(v[j], np.interp(np.mod(tt[j], e.period), t, w[:, 1]), atol=1e-12)
    assert n_orbit > 0 and np.all(df["sun"].to_numpy()[j] == pytest.approx(df["sun"].to_numpy()[:100], abs=1e-9))
    # A partial history cannot be extended.
    with pytest.raises(InputError, match="--duration-s"):
        telemetry_from_chain(chain_result, duration_s=2 * e.period)
