"""Readers: four formats, one column map, validation on read; bad files -> exit 2 naming row/column."""

import string

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jitterlab.cli import main
from jitterlab.errors import InputError
from jitterlab.telemetry.readers import contiguous_segments, read_telemetry, rate_unit_factor


def _frame(n=200, fs=2.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    return pd.DataFrame({"t": t, "v1": 1e-7 * rng.standard_normal(n), "v2": 2e-7 * np.sin(0.6 * t),
                         "v3": 1e-8 * rng.standard_normal(n), "sun": (t < 50).astype(float)})


def _write(df, path):
    suf = path.suffix
    if suf == ".csv":
        df.to_csv(path, index=False, float_format="%.17g")  # explicit: immune to global print options
    elif suf == ".parquet":
        df.to_parquet(path)
    elif suf == ".nc":
        df.set_index("t").to_xarray().reset_coords().to_netcdf(path)
    elif suf == ".h5":
        import h5py

        with h5py.File(path, "w") as f:
            g = f.create_group("telemetry")
            for c in df.columns:
                g.create_dataset(c, data=df[c].to_numpy())
    elif suf == ".hdf5":
        df.to_hdf(path, key="tlm", format="table")
    return path


@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".nc", ".h5", ".hdf5"])
def test_round_trip_every_format(tmp_path, suffix):
    df = _frame()
    tel = read_telemetry(_write(df, tmp_path / f"x{suffix}"))
    np.testing.assert_allclose(tel.t, df["t"].to_numpy())
    # CSV text round trip of float64 is exact with 17 significant digits
    np.testing.assert_allclose(tel.rates, df[["v1", "v2", "v3"]].to_numpy().T, rtol=1e-15)
    np.testing.assert_array_equal(tel.sun, df["sun"].to_numpy())
    assert tel.sample_rate_hz == pytest.approx(2.0)
    assert tel.warnings == ()


def test_column_map_and_iso_time_and_rate_unit(tmp_path):
    p = tmp_path / "iso.csv"
    p.write_text("Time_UTC,Rate_V1,Rate_V2,Rate_V3,Illumination,extra\n"
                 "2026-01-01T00:00:00Z,1,2,3,1,a\n2026-01-01T00:00:00.5Z,1,2,3,1,b\n"
                 "2026-01-01T00:00:01Z,1,2,3,0.5,c\n")
    tel = read_telemetry(p, rate_unit="arcsec/s")
    assert tel.t.tolist() == [0.0, 0.5, 1.0]
    assert tel.epoch.startswith("2026-01-01T00:00:00")
    np.testing.assert_allclose(tel.rates[:, 0], np.array([1, 2, 3]) * np.pi / 180 / 3600, rtol=1e-12)
    assert tel.columns["v2"] == "Rate_V2"


def test_rate_unit_factor():
    assert rate_unit_factor("deg/s") == pytest.approx(np.pi / 180)
    assert rate_unit_factor("mrad/s") == pytest.approx(1e-3)
    for bad in ("furlong", "m/s", ""):
        with pytest.raises(InputError, match="--rate-unit"):
            rate_unit_factor(bad)


def test_nan_gap_and_implausible_are_reported_not_interpolated(tmp_path):
    df = _frame(n=400)
    df.loc[10:12, "v2"] = np.nan
    df = df.drop(index=range(200, 220))  # a 10-s gap
    df.loc[300, "v3"] = 1.0  # 1 rad/s: implausible
    tel = read_telemetry(_write(df, tmp_path / "g.csv"))
    w = " | ".join(tel.warnings)
    assert "column 'v2': 3 missing/NaN values in 1 runs (first at row 12)" in w  # row 12 = index 10 + header
    assert "gaps" in w and "largest 10.5 s" in w
    assert "column 'v3': 1 implausible values" in w
    assert not tel.valid[10:13].any() and np.isnan(tel.rates[1, 10:13]).all()
    i300 = int(np.flatnonzero(np.isclose(tel.t, 150.0))[0])
    assert np.isnan(tel.rates[2, i300]) and not tel.valid[i300]
    segs = tel.segments(min_samples=1)
    # breaks at the NaN run, at the gap and at the implausible sample
    assert segs == [(0, 10), (13, 200), (200, i300), (i300 + 1, 380)]


def test_contiguous_segments_gap_at_valid_samples():
    t = np.array([0.0, 1, 2, 5, 6, 7])
    assert contiguous_segments(t, np.ones(6, bool), 1.0) == [(0, 3), (3, 6)]


BAD = {
    "empty.csv": ("", "empty"),
    "header.csv": ("t,v1,v2,v3\n", "no data rows"),
    "text.csv": ("t,v1,v2,v3\n0,0,0,0\n1,0,abc,0\n", "row 3, column 'v2': expected a number, got 'abc'"),
    "unsorted.csv": ("t,v1,v2,v3\n0,0,0,0\n2,0,0,0\n1,0,0,0\n", "row 4, column 't'.*sorted"),
    "repeated.csv": ("t,v1,v2,v3\n0,0,0,0\n1,0,0,0\n1,0,0,0\n", "row 4, column 't': repeated time"),
    "notime.csv": ("v1,v2,v3\n0,0,0\n0,0,0\n", "missing time column"),
    "norates.csv": ("t,v1,v2\n0,0,0\n1,0,0\n", r"missing rate columns \(only v1, v2\)"),
    "badiso.csv": ("time,v1,v2,v3\n2026-01-01T00:00:00Z,0,0,0\nyesterday,0,0,0\n", "row 3, column 'time'"),
    "gyros.csv": ("t,g1,g2,g3\n0,0,0,0\n1,0,0,0\n", "--gyro-axes"),
    "wrongunit.csv": ("t,v1,v2,v3\n0,5,5,5\n1,5,5,5\n2,5,5,5\n", "rate unit is probably wrong"),
    "x.xlsx": ("t,v1\n", "unknown file type"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_files_exit_2_naming_row_or_column(tmp_path, capsys, name):
    text, match = BAD[name]
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        read_telemetry(p)
    assert main(["analyze", str(p), "--json"]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert "Traceback" not in cap.err and cap.err.count("\n") == 1
    import re
    assert re.search(match, cap.err)


def test_cli_unknown_rate_unit_and_missing_file(tmp_path, capsys):
    p = _write(_frame(), tmp_path / "ok.csv")
    assert main(["analyze", str(p), "--json", "--rate-unit", "parsec"]) == 2
    assert "--rate-unit" in capsys.readouterr().err
    assert main(["analyze", str(tmp_path / "nope.csv")]) == 2
    assert "no such file" in capsys.readouterr().err


_cell = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.text(alphabet=string.ascii_letters + string.digits + " .-+eE:\"'", max_size=8),
    st.just(""),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(header=st.lists(st.sampled_from(["t", "time", "v1", "v2", "v3", "sun", "g1", "x", "T", "V2"]),
                       min_size=0, max_size=6),
       rows=st.lists(st.lists(_cell, min_size=0, max_size=7), max_size=8),
       sep=st.sampled_from([",", ", "]))
def test_csv_reader_fuzz_never_crashes(tmp_path, header, rows, sep):
    """Any CSV content gives either validated Telemetry or an InputError, never another exception."""
    p = tmp_path / "fuzz.csv"
    p.write_text("\n".join([sep.join(header)] + [sep.join(r) for r in rows]) + "\n")
    try:
        tel = read_telemetry(p)
    except InputError as exc:
        assert str(exc)
        return
    assert np.all(np.diff(tel.t) > 0)
    assert tel.rates.shape == (3, tel.t.size)
    assert np.all(np.isfinite(tel.rates[:, tel.valid]))


def test_netcdf_with_cf_time(tmp_path):
    import xarray as xr

    n = 50
    times = pd.date_range("2026-01-01T00:00:00", periods=n, freq="500ms")
    ds = xr.Dataset({"v1": ("time", np.zeros(n)), "v2": ("time", np.full(n, 1e-7)), "v3": ("time", np.zeros(n))},
                    coords={"time": times})
    p = tmp_path / "cf.nc"
    ds.to_netcdf(p)
    tel = read_telemetry(p)
    assert tel.t[-1] == pytest.approx(24.5) and tel.epoch.startswith("2026-01-01T00:00:00")


def test_a_csv_record_larger_than_memory_is_refused_before_it_is_parsed(tmp_path, monkeypatch, capsys):
    """The in-memory bound of a CSV record is checked on its size and line count before pandas
    parses a field (the parser is not called); a file within the bound reads as before."""
    import jitterlab.telemetry.readers as rd
    from jitterlab.cli import main

    p = tmp_path / "big.csv"
    p.write_text("# a comment line\nt,v1,v2,v3\n" + "".join(f"{0.1 * i},0,0,0\n" for i in range(40)))
    monkeypatch.setattr(rd, "MAX_IN_MEMORY_VALUES", 100)   # 40 lines x 4 fields = 160 > 100; 1.3 kB > 200 B
    parsed = []
    monkeypatch.setattr(rd.pd, "read_csv", lambda *a, **k: parsed.append(1))
    rc = main(["analyze", str(p), "--json"])
    err = capsys.readouterr().err
    assert rc == 2 and "holds up to 160 values" in err and "--stream" in err and "Traceback" not in err
    assert not parsed
    monkeypatch.undo()
    monkeypatch.setattr(rd, "MAX_IN_MEMORY_VALUES", 160)   # 160 <= 160: read
    assert rd.read_frame(p).shape == (40, 4)
