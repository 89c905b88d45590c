"""Gyro least squares: any >= 3 non-coplanar gyros, failed (NaN) gyros drop out; axes files."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from jitterlab.cli import main
from jitterlab.errors import InputError
from jitterlab.telemetry.gyros import gyro_rates_to_body, hst_gyro_axes, read_gyro_axes
from jitterlab.telemetry.readers import read_telemetry

EXAMPLE = str(Path(__file__).resolve().parents[1] / "examples" / "hst_gyro_axes.csv")


def _truth(n=500, seed=0):
    rng = np.random.default_rng(seed)
    return 1e-6 * rng.standard_normal((3, n))


def test_example_file_is_the_hst_like_set():
    a = read_gyro_axes(EXAMPLE)
    np.testing.assert_allclose(a, hst_gyro_axes(), atol=1e-12)
    # every gyro 54.74 deg from V1 (cube diagonal): cos = 1/sqrt(3)
    np.testing.assert_allclose(a[:, 0], 1 / np.sqrt(3), atol=1e-12)


def test_failed_gyro_still_gives_rates_exactly():
    a = hst_gyro_axes()
    w = _truth()
    g = a @ w
    g[4] = np.nan  # gyro 5 failed for the whole record
    g[1, 100:200] = np.nan  # gyro 2 drops out for a while
    sol = gyro_rates_to_body(g, a)
    np.testing.assert_allclose(sol.rates, w, rtol=1e-10, atol=1e-18)  # noise-free: exact
    assert sol.used == ("g1", "g2", "g3", "g4", "g6")
    assert sol.patterns == {"g1+g2+g3+g4+g6": 400, "g1+g3+g4+g6": 100}
    assert sol.n_used[150] == 4


def test_least_squares_averages_noise():
    # With k gyros of independent noise sigma, the rate error covariance is sigma² (AᵀA)⁻¹; for the
    # hexad AᵀA = 2 I (6 unit vectors, isotropic), so the error is sigma/sqrt(2) per axis.
    a = hst_gyro_axes()
    np.testing.assert_allclose(a.T @ a, 2 * np.eye(3), atol=1e-12)
    rng = np.random.default_rng(3)
    w = _truth(20000)
    sigma = 1e-8
    sol = gyro_rates_to_body(a @ w + sigma * rng.standard_normal((6, w.shape[1])), a)
    err = np.std(sol.rates - w, axis=1)
    np.testing.assert_allclose(err, sigma / np.sqrt(2), rtol=0.03)  # 20000 samples: ~1 % scatter


def test_coplanar_or_too_few_gyros_give_nan_and_say_so():
    a = np.array([[1, 0, 0], [0, 1, 0], [np.sqrt(0.5), np.sqrt(0.5), 0], [0, 0, 1.0]])
    w = _truth(10)
    g = a @ w
    g[3, :5] = np.nan  # left with three coplanar gyros (all in V1-V2)
    g[1:, 5:7] = np.nan  # only one gyro
    sol = gyro_rates_to_body(g, a)
    assert np.isnan(sol.rates[:, :7]).all()
    np.testing.assert_allclose(sol.rates[:, 7:], w[:, 7:], rtol=1e-10)
    assert any("coplanar" in s for s in sol.warnings) and any("fewer than 3" in s for s in sol.warnings)


def test_gyro_file_through_reader_and_cli(tmp_path, capsys):
    a = hst_gyro_axes()
    t = np.arange(0, 2000, 0.5)
    w = np.vstack([1e-7 * np.sin(2 * np.pi * 0.1 * t), 2e-7 * np.cos(2 * np.pi * 0.1 * t), 0 * t])
    g = a @ w
    g[2] = np.nan  # gyro 3 dead
    df = pd.DataFrame({"t": t, **{f"g{k + 1}": g[k] for k in range(6)}})
    p = tmp_path / "gyro.parquet"
    df.to_parquet(p)
    tel = read_telemetry(p, gyro_axes=EXAMPLE)
    np.testing.assert_allclose(tel.rates, w, atol=1e-18, rtol=1e-9)
    assert tel.gyros_used == ("g1", "g2", "g4", "g5", "g6")
    assert any("'g3'" in s for s in tel.warnings)
    import json

    assert main(["analyze", str(p), "--json", "--gyro-axes", EXAMPLE]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["gyros_used"] == ["g1", "g2", "g4", "g5", "g6"]


@pytest.mark.parametrize("text, match", [
    ("1 0 0\n0 1 0\n", "at least 3"),
    ("1 0 0\n0 1 0\n0.8 0.8 0.1\n", "line 3: expected a unit vector"),
    ("1 0 0\n0 1 0\n1 1\n", "line 3: expected three numbers"),
    ("1 0 0\n0 1 0\n-1 0 0\n", "coplanar"),
])
def test_bad_axes_files(tmp_path, text, match):
    p = tmp_path / "axes.txt"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        read_gyro_axes(p)
