"""Fuzzing every file input of every command, and the numeric options: 0 tracebacks, 0 hangs.

Property under test: whatever the input, a reader returns data or raises `InputError` (which the
CLI turns into one line and exit code 2), and a command returns 0 or 2 with at most one line on
stderr. Any other exception is a defect. Inputs mix valid structure with hostile values (huge
sizes, NaN/inf, wrong types, deep nesting, binary noise), so that both the validation and the
work behind it are reached.

The examples are derandomized (the same ones every run, so CI is reproducible) and their counts
add up to more than 5 000 (`N` below); the whole module runs in about a minute on two cores. A
few cases go through a real ``jitterlab`` subprocess to show that no traceback reaches stderr.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import string
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jitterlab.cli import main
from jitterlab.errors import InputError

#: Examples per input kind (sum >= 5000); JITTERLAB_FUZZ_SCALE scales them (calibration runs).
_SCALE = float(os.environ.get("JITTERLAB_FUZZ_SCALE", "1"))
N = {"csv": 850, "records": 150, "parquet": 350, "hdf5": 300, "netcdf": 120, "scenario": 380, "catalog": 260,
     "spec": 350, "matrix": 500, "boundary": 500, "gyro_axes": 400, "analysis": 130, "options": 1000}


def _settings(n):
    return settings(max_examples=max(1, int(n * _SCALE)), derandomize=True, deadline=None, database=None, print_blob=False,
                    suppress_health_check=list(HealthCheck))


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def _cli(args):
    """Run the CLI in-process: exit code, stdout, stderr. Exceptions propagate (= a defect)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(args))
    e = err.getvalue()
    assert rc in (0, 2), (rc, e)
    assert "Traceback" not in e
    if rc == 2:
        lines = [ln for ln in e.splitlines() if ln.startswith("jitterlab: error: ")]
        assert len(lines) == 1, e
        assert len(lines[0]) < 2000, lines[0][:300]  # the message echoes a bounded part of the input
    return rc, out.getvalue(), e


def _reads(fn, *args, **kw):
    """A reader either returns or raises InputError with a bounded message."""
    try:
        return fn(*args, **kw)
    except InputError as exc:
        assert len(str(exc)) < 2000, str(exc)[:300]
        return None


# ------------------------------------------------------------------------------- values
_FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 1e308, -1e308, 5e-8, 1e-7, 0.5, 1.0, 2.0, 600.0]))
_TOKENS = st.one_of(
    _FLOATS.map(repr), st.integers(-10**25, 10**25).map(str),
    st.sampled_from(["", "nan", "NaN", "inf", "-inf", "NA", "null", "-", "1e999", "0x10", "1,5", "--", "∞",
                     "2026-01-01T00:00:00Z", "1500-01-01T00:00:00Z", "9999-12-31T23:59:59Z", "2026-13-45T99:00:00",
                     "1e-7", "true", "\"q\"", "'", "#c", "=1+1", "\x00", "é"]),
    st.text(alphabet=string.printable, max_size=6))
_HEADERS = st.sampled_from(["t", "time", "v1", "v2", "v3", "sun", "g1", "g2", "g3", "torque_v1", "Rate_V2", "T",
                            "timestamp", "gyro7", "x", "", "v1 ", "t_s", "rg_2"])


@st.composite
def csv_text(draw):
    cols = draw(st.lists(_HEADERS, min_size=0, max_size=6))
    sep = draw(st.sampled_from([",", ",", ",", ";", "\t", " "]))
    cells = draw(st.lists(_TOKENS, max_size=60))
    width = max(len(cols) + draw(st.sampled_from([0, 0, 0, 1, -1])), 1)
    rows = [sep.join(cells[k:k + width]) for k in range(0, len(cells), width)]
    if cells and draw(st.booleans()):  # also long, valid-looking numeric bodies
        rows += [sep.join(repr(float(x)) for x in np.arange(width) + k) for k in range(draw(st.integers(0, 40)))]
    text = "\n".join([sep.join(cols)] + rows)
    if draw(st.booleans()) and draw(st.booleans()):
        text = draw(st.text(max_size=200)) + text
    return text


@st.composite
def numeric_record(draw):
    """A numeric record in the schema: the analysis and diagnosis behind the reader."""
    n = draw(st.integers(0, 90))
    fs = draw(st.sampled_from([1e-3, 0.1, 1.0, 10.0, 40.0, 1e3, 1e6, 1e9]))
    t = np.arange(n) / fs
    if draw(st.booleans()):
        t = t + draw(st.floats(-1e6, 1e6))
    kind = draw(st.sampled_from(["noise", "tone", "zero", "huge", "nan", "step"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    v = 1e-8 * rng.standard_normal((3, n))
    if kind == "tone":
        v[1] += 1e-7 * np.sin(2 * np.pi * min(0.3 * fs, 1.4) * t)
    elif kind == "zero":
        v[:] = 0.0
    elif kind == "huge":
        v[:, : n // 3] = 1e3
    elif kind == "nan":
        v[:, rng.random(n) < 0.4] = np.nan
    elif kind == "step":
        v[0, n // 2:] += 1e-6
    df = pd.DataFrame({"t": t, "v1": v[0], "v2": v[1], "v3": v[2]})
    if draw(st.booleans()):
        df["sun"] = (np.arange(n) > n // 2).astype(float)
    return df


# ----------------------------------------------------------------------------- telemetry
@_settings(N["csv"])
@given(text=csv_text(), unit=st.sampled_from(["rad/s", "rad/s", "deg/s", "arcsec/s"]))
def test_fuzz_csv_reader(work, text, unit):
    from jitterlab.telemetry.readers import read_telemetry

    p = work / "f.csv"
    p.write_text(text, encoding="utf-8", errors="surrogatepass")
    _reads(read_telemetry, p, rate_unit=unit)


@_settings(N["records"])
@given(df=numeric_record(), cmd=st.sampled_from(["analyze", "diagnose", "stream"]))
def test_fuzz_commands_on_numeric_records(work, df, cmd):
    p = work / "r.csv"
    df.to_csv(p, index=False, float_format="%.17g")
    if cmd == "analyze":
        _cli(["analyze", str(p), "--json"])
    elif cmd == "stream":
        _cli(["analyze", str(p), "--json", "--stream", "--chunk-rows", "1024"])
    else:
        _cli(["diagnose", str(p), "--json", "--no-modes"])


_PQ_TYPES = ["float64", "float32", "int64", "int8", "uint64", "bool", "string", "binary", "timestamp", "null",
             "list", "struct", "dictionary", "large_string", "decimal", "date"]


@st.composite
def arrow_table(draw):
    import pyarrow as pa

    n = draw(st.integers(0, 30))
    names = draw(st.lists(_HEADERS, min_size=0, max_size=6, unique=True))
    cols = []
    for _ in names:
        kind = draw(st.sampled_from(_PQ_TYPES))
        vals = draw(st.lists(_FLOATS, min_size=n, max_size=n))
        a = np.array(vals)
        if kind in ("float64", "float32"):
            cols.append(pa.array(np.clip(a, -1e38, 1e38).astype(kind)))
        elif kind in ("int64", "int8", "uint64"):
            cols.append(pa.array(np.nan_to_num(a, posinf=0, neginf=0).clip(0 if kind == "uint64" else -100, 100)
                                 .astype(kind)))
        elif kind == "bool":
            cols.append(pa.array(a > 0))
        elif kind in ("string", "large_string"):
            cols.append(pa.array([draw(_TOKENS) for _ in range(n)], type=getattr(pa, kind)()))
        elif kind == "binary":
            cols.append(pa.array([os.urandom(4) for _ in range(n)], type=pa.binary()))
        elif kind == "timestamp":
            cols.append(pa.array(np.arange(n).astype("timedelta64[s]") + np.datetime64("2026-01-01T00:00:00", "s"),
                                 type=pa.timestamp("us", tz=draw(st.sampled_from([None, "UTC"])))))
        elif kind == "null":
            cols.append(pa.nulls(n))
        elif kind == "list":
            cols.append(pa.array([[1.0, 2.0]] * n))
        elif kind == "struct":
            cols.append(pa.array([{"a": 1.0}] * n))
        elif kind == "dictionary":
            cols.append(pa.array([draw(_TOKENS) for _ in range(n)]).dictionary_encode())
        elif kind == "decimal":
            import decimal

            cols.append(pa.array([decimal.Decimal("1.5")] * n, type=pa.decimal128(5, 2)))
        else:
            cols.append(pa.array(np.zeros(n, dtype="datetime64[D]")))
    return pa.table(cols, names=names) if names else pa.table({"x": pa.array(np.zeros(n))})


@_settings(N["parquet"])
@given(table=arrow_table(), stream=st.booleans())
def test_fuzz_parquet_reader(work, table, stream):
    import pyarrow.parquet as pq

    from jitterlab.telemetry.readers import iter_batches, read_telemetry

    p = work / "f.parquet"
    pq.write_table(table, p)
    if stream:
        _reads(lambda: list(iter_batches(p, batch_rows=7)))
    else:
        _reads(read_telemetry, p)


@st.composite
def hdf5_layout(draw):
    """Operations building an HDF5 file: datasets of many types, groups, links, pandas-like attrs."""
    n = draw(st.integers(0, 25))
    ops = []
    for _ in range(draw(st.integers(0, 7))):
        ops.append((draw(st.sampled_from(["ds", "ds", "ds", "group", "soft", "external", "pandas", "attr", "ds2d",
                                          "compound", "vlen", "strings", "empty"])),
                    draw(_HEADERS), draw(st.lists(_FLOATS, min_size=n, max_size=n)),
                    draw(st.sampled_from(["", "telemetry/", "tlm/"]))))
    return ops


def _build_hdf5(path, ops, other):
    import h5py

    with h5py.File(path, "w") as f:
        for kind, name, vals, where in ops:
            name = name.strip() or "x"
            key = f"{where}{name}"
            try:
                if kind == "ds":
                    f.create_dataset(key, data=np.array(vals, float))
                elif kind == "ds2d":
                    f.create_dataset(key, data=np.array(vals, float).reshape(-1, 1))
                elif kind == "group":
                    f.require_group(key)
                elif kind == "soft":
                    f[key] = h5py.SoftLink("/nowhere")
                elif kind == "external":
                    f[key] = h5py.ExternalLink(str(other), "/v1")
                elif kind == "pandas":
                    g = f.require_group(where.rstrip("/") or "tlm")
                    g.attrs["pandas_type"] = np.bytes_(np.random.default_rng(len(vals)).choice(
                        [b"frame", b"frame_table", b"series", b"\x80\x04junk"]))
                    g.attrs["nblocks"] = len(vals)
                elif kind == "attr":
                    f.attrs[name] = np.bytes_(b"\x80\x04\x95pickle?")
                elif kind == "compound":
                    dt = np.dtype([("index", "<i8"), ("values_block_0", "<f8", (2,))])
                    d = np.zeros(len(vals), dt)
                    f.create_dataset(key, data=d)
                elif kind == "vlen":
                    ds = f.create_dataset(key, shape=(len(vals),), dtype=h5py.vlen_dtype(np.float64))
                    for i in range(len(vals)):
                        ds[i] = np.zeros(2)
                elif kind == "strings":
                    f.create_dataset(key, data=np.array([str(v).encode() for v in vals], dtype="S"))
                else:
                    f.create_dataset(key, shape=(0,), dtype=float)
            except (ValueError, TypeError, KeyError, OSError, AttributeError, RuntimeError):
                pass  # an operation that h5py refuses to build (e.g. a link over an existing name): skip it


@_settings(N["hdf5"])
@given(ops=hdf5_layout(), cmd=st.sampled_from(["read", "read", "read", "analyze"]))
def test_fuzz_hdf5_reader(work, ops, cmd):
    import h5py

    from jitterlab.telemetry.readers import read_telemetry

    other = work / "other.h5"
    if not other.exists():
        with h5py.File(other, "w") as f:
            f["v1"] = np.zeros(5)
    p = work / "f.h5"
    _build_hdf5(p, ops, other)
    if cmd == "read":
        _reads(read_telemetry, p)
    else:
        _cli(["analyze", str(p), "--json"])


@st.composite
def netcdf_dataset(draw):
    import xarray as xr

    n = draw(st.integers(0, 20))
    data = {}
    for name in draw(st.lists(_HEADERS.filter(lambda s: s.strip() and s != "t"), max_size=5, unique=True)):
        kind = draw(st.sampled_from(["f", "i", "s", "2d", "other_dim"]))
        vals = np.array(draw(st.lists(_FLOATS, min_size=n, max_size=n)))
        if kind == "f":
            data[name.strip()] = ("t", vals)
        elif kind == "i":
            data[name.strip()] = ("t", np.nan_to_num(vals, posinf=0, neginf=0).clip(-5, 5).astype(int))
        elif kind == "s":
            data[name.strip()] = ("t", np.array([draw(_TOKENS) for _ in range(n)], dtype=object))
        elif kind == "2d":
            data[name.strip()] = (("t", "k"), np.zeros((n, 2)))
        else:
            data[name.strip()] = ("u", np.zeros(3))
    t_kind = draw(st.sampled_from(["seconds", "cf", "none", "nan"]))
    coords = {}
    attrs = {}
    if t_kind == "seconds":
        coords["t"] = np.arange(n, dtype=float)
    elif t_kind == "cf":
        coords["t"] = ("t", np.arange(n, dtype=float), {"units": draw(st.sampled_from(
            ["seconds since 2026-01-01", "days since 1500-01-01", "hours since 9999-01-01", "furlongs", "s"]))})
    elif t_kind == "nan":
        coords["t"] = np.full(n, np.nan)
    attrs["note"] = draw(st.text(max_size=50))
    try:
        return xr.Dataset(data, coords=coords, attrs=attrs)
    except (ValueError, TypeError):
        return xr.Dataset({"x": ("t", np.zeros(n))})


@_settings(N["netcdf"])
@given(ds=netcdf_dataset())
def test_fuzz_netcdf_reader(work, ds):
    import warnings

    from jitterlab.telemetry.readers import read_telemetry

    p = work / "f.nc"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # xarray warns about what it cannot encode: not our reader
        try:
            ds.to_netcdf(p)
        except (ValueError, TypeError, OverflowError):
            return  # a dataset xarray will not write: nothing to read
    _reads(read_telemetry, p)


@_settings(N["gyro_axes"])
@given(rows=st.lists(st.lists(_TOKENS, min_size=0, max_size=5), max_size=8))
def test_fuzz_gyro_axes_file(work, rows):
    from jitterlab.telemetry.gyros import read_gyro_axes

    p = work / "axes.csv"
    p.write_text("\n".join(",".join(r) for r in rows))
    _reads(read_gyro_axes, p)


# ----------------------------------------------------------------------------- TOML inputs
def _toml_value(v, depth=0):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x, depth + 1) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x, depth + 1)}" for k, x in v.items()) + "}"


_UNIT_STRINGS = st.sampled_from(["611 km", "1e308 m", "-5 km", "10 deg", "100 deg", "3 s", "abc", "5 parsec",
                                 "1e12 s", "0.3", "nan m", "1 m" + " " * 300 + "s", "20 degC", "2 Btu/(h*ft**2*degF)",
                                 "1 Hz", "40 Hz", "1e9 Hz", "0 s", "", "∞ km"])
_LEAF = st.one_of(_FLOATS, st.integers(-10**20, 10**20), st.booleans(), _UNIT_STRINGS, st.text(max_size=10))
_VALUE = st.recursive(_LEAF, lambda ch: st.one_of(st.lists(ch, max_size=3),
                                                  st.dictionaries(st.text(string.ascii_lowercase + "_", min_size=1,
                                                                          max_size=8), ch, max_size=3)),
                      max_leaves=8)


def _section_keys():
    import dataclasses

    from jitterlab.config import SECTIONS, _section_class

    out = {}
    for sec in SECTIONS:
        cls = _section_class(sec)
        if cls is not None:
            out[sec] = sorted(f.name for f in dataclasses.fields(cls))
    return out


_KEYS = _section_keys()


@st.composite
def scenario_text(draw):
    lines = []
    if draw(st.booleans()):
        lines.append("extends = " + json.dumps(draw(st.sampled_from(
            ["hst-1990", "hst-1993", "nope", "../../../etc/passwd", "x.toml", "/etc/hostname.toml", "", "hst-1990 "]))))
    if draw(st.booleans()):
        lines.append("name = " + _toml_value(draw(st.one_of(st.text(max_size=20), st.integers()))))
    for sec in draw(st.lists(st.sampled_from(sorted(_KEYS) + ["bogus"]), max_size=3, unique=True)):
        lines.append(f"[{sec}]")
        keys = _KEYS.get(sec, ["x"]) + ["not_a_key"]
        for k in draw(st.lists(st.sampled_from(keys), max_size=4, unique=True)):
            lines.append(f"{k} = {_toml_value(draw(_VALUE))}")
    text = "\n".join(lines) + "\n"
    garbage = draw(st.sampled_from(["", "", "", "[[", "a = [" * 50, "x = 1\nx = 2", "\x00", "[orbit]\n[orbit]\n",
                                    "a = " + "{b = " * 40 + "1" + "}" * 40]))
    return text + garbage


@_settings(N["scenario"])
@given(text=scenario_text())
def test_fuzz_scenario_toml(work, text):
    from jitterlab.config import load_scenario

    p = work / "sc.toml"
    p.write_text(text)
    _reads(load_scenario, str(p))


@st.composite
def catalog_text(draw):
    lines = ['name = "c"']
    if draw(st.booleans()):
        lines.append("[spacecraft]\ninertia_kgm2 = " + _toml_value(draw(st.lists(_LEAF, max_size=4))))
    for i in range(draw(st.integers(0, 3))):
        lines.append(f"[sources.s{i}]")
        for k in draw(st.lists(st.sampled_from(["name", "character", "temporal", "level", "torque_nm", "bands",
                                                "conditions", "bogus", "description"]), max_size=6, unique=True)):
            if k == "bands":
                band = draw(st.dictionaries(st.sampled_from(["low_hz", "high_hz", "center_hz", "tolerance_hz", "axes",
                                                             "label", "x"]), _LEAF, max_size=4))
                lines.append(f"bands = [{_toml_value(band)}]")
            elif k == "conditions":
                cond = draw(st.dictionaries(st.sampled_from(["channel", "active_when", "threshold", "doc"]),
                                            st.one_of(_LEAF, st.sampled_from(["nonzero", "below", "moving", "sun"])),
                                            max_size=4))
                lines.append(f"conditions = [{_toml_value(cond)}]")
            else:
                lines.append(f"{k} = {_toml_value(draw(st.one_of(_LEAF, st.sampled_from(['narrowband', 'low', 'any']), st.lists(st.sampled_from(['continuous', 'terminator-locked', 'x']), max_size=2))))}")
    return "\n".join(lines) + "\n"


@_settings(N["catalog"])
@given(text=catalog_text())
def test_fuzz_catalog_toml(work, text):
    from jitterlab.diagnose import load_catalog

    p = work / "cat.toml"
    p.write_text(text)
    _reads(load_catalog, str(p))


@st.composite
def sweep_spec(draw):
    d = {}
    for k in draw(st.lists(st.sampled_from(["scenario", "seed", "compute", "outputs", "grid", "monte_carlo", "name",
                                            "bogus"]), max_size=6, unique=True)):
        if k == "grid":
            d[k] = draw(st.dictionaries(st.sampled_from(["orbit.beta", "orbit.albedo", "orbit", "x.y", "orbit.nope",
                                                         "control.simulation_duration", ""]),
                                        st.one_of(st.lists(_LEAF, max_size=4), _LEAF), max_size=3))
        elif k == "monte_carlo":
            d[k] = {"samples": draw(st.one_of(st.integers(-2, 10**13), _FLOATS)),
                    "params": draw(st.dictionaries(st.sampled_from(["orbit.albedo", "orbit.beta", "a.b"]),
                                                   st.dictionaries(st.sampled_from(["dist", "low", "high", "mean",
                                                                                    "std", "sigma", "unit", "z"]),
                                                                   st.one_of(_LEAF, st.sampled_from(
                                                                       ["uniform", "normal", "lognormal", "beta"]))),
                                                   max_size=2))}
        elif k == "compute":
            d[k] = draw(st.one_of(st.sampled_from(["orbit", "thermal", "os:system", "this:s", "", "pointing"]), _LEAF))
        elif k == "name":
            d[k] = draw(st.one_of(st.sampled_from(["ok", "../../x", "/tmp/x", "a" * 150, ".", "a.b-c_d"]), _LEAF))
        elif k == "scenario":
            d[k] = draw(st.one_of(st.sampled_from(["hst-1990", "nope", "../x.toml", "x.toml"]), _LEAF))
        else:
            d[k] = draw(_VALUE)
    return d


@_settings(N["spec"])
@given(spec=sweep_spec(), check=st.integers(0, 9))
def test_fuzz_sweep_spec(work, spec, check):
    from jitterlab.sweep import check_cases, load_spec

    p = work / "spec.toml"
    p.write_text("\n".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in spec.items()) + "\n")
    s = _reads(load_spec, p)
    if s is not None and check == 0:  # one in ten also goes through the up-front case check
        _reads(check_cases, s)


# ------------------------------------------------------------------------------ matrices
@st.composite
def matrix_file(draw):
    kind = draw(st.sampled_from(["mtx", "npy", "npz", "op4", "op4b", "noise"]))
    n = draw(st.integers(0, 6))
    vals = np.array(draw(st.lists(_FLOATS, min_size=n * n, max_size=n * n))).reshape(n, n) if n else np.zeros((0, 0))
    mutate = draw(st.sampled_from(["none", "none", "truncate", "flip", "header"]))
    return kind, vals, mutate, draw(st.integers(0, 2**31 - 1)), draw(st.sampled_from(
        ["%%MatrixMarket matrix coordinate real general\n2000000000 2000000000 5\n",
         "%%MatrixMarket matrix array real general\n99999 99999\n", "%%MatrixMarket matrix coordinate complex general\n",
         "       3       3       6       2KAA     1P,3E23.16\n       1       1 9999999\n",
         "%%MatrixMarket matrix coordinate real general\n-1 2 3\n"]))


def _op4_writers():
    import importlib.util

    spec = importlib.util.spec_from_file_location("op4_files", Path(__file__).with_name("op4_files.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


_OP4 = _op4_writers()


def _write_matrix(path, kind, vals, mutate, seed, header):
    import scipy.io
    import scipy.sparse as sp

    rng = np.random.default_rng(seed)
    if kind == "mtx":
        path = path.with_suffix(".mtx")
        try:
            scipy.io.mmwrite(str(path), sp.coo_matrix(np.nan_to_num(vals)))
        except (ValueError, OverflowError):
            path.write_text(header)
    elif kind == "npy":
        path = path.with_suffix(".npy")
        np.save(path, vals)
    elif kind == "npz":
        path = path.with_suffix(".npz")
        if seed % 2:
            sp.save_npz(path, sp.csc_matrix(np.nan_to_num(vals)))
        else:
            np.savez(path, a=vals, b=vals[:1])
    elif kind in ("op4", "op4b"):
        path = path.with_suffix(".op4")
        a = np.nan_to_num(vals, nan=0.0, posinf=1e300, neginf=-1e300) if vals.size else np.zeros((1, 1))
        if kind == "op4":
            _OP4.write_text(path, a, layout=rng.choice(["dense", "bigmat", "nonbigmat"]))
        else:
            _OP4.write_binary(path, a, layout=rng.choice(["dense", "bigmat"]), endian=rng.choice(["<", ">"]))
    else:
        path = path.with_suffix(str(rng.choice([".mtx", ".npy", ".npz", ".op4"])))
        path.write_bytes(rng.bytes(int(rng.integers(0, 300))))
        return path
    if mutate == "truncate":
        raw = path.read_bytes()
        path.write_bytes(raw[: int(rng.integers(0, max(len(raw), 1)))])
    elif mutate == "flip":
        raw = bytearray(path.read_bytes())
        for _ in range(4):
            if raw:
                raw[int(rng.integers(0, len(raw)))] = int(rng.integers(0, 256))
        path.write_bytes(bytes(raw))
    elif mutate == "header":
        path.write_text(header)
    return path


@_settings(N["matrix"])
@given(spec=matrix_file(), via_cli=st.integers(0, 9))
def test_fuzz_matrix_files(work, spec, via_cli):
    from jitterlab.structure.matrices_io import read_matrix

    path = _write_matrix(work / "m", *spec)
    if via_cli == 0:  # one in ten through `reduce`, with a valid stiffness beside it
        k = work / "k_ok.npy"
        if not k.exists():
            np.save(k, 2 * np.eye(6) - np.eye(6, k=1) - np.eye(6, k=-1))
            (work / "b_ok.txt").write_text("0\n")
        _cli(["reduce", "--mass", str(path), "--stiffness", str(k), "--boundary", str(work / "b_ok.txt"),
              "--modes", "1", "--json"])
    else:
        _reads(read_matrix, path, "--mass")


@_settings(N["boundary"])
@given(tokens=st.lists(st.one_of(st.integers(-10**30, 10**30).map(str), _TOKENS), max_size=12),
       seps=st.sampled_from([" ", ",", "\n", " # c\n"]))
def test_fuzz_boundary_file(work, tokens, seps):
    from jitterlab.structure.matrices_io import read_boundary

    p = work / "b.txt"
    p.write_text(seps.join(tokens), encoding="utf-8", errors="surrogatepass")
    _reads(read_boundary, p)


# ----------------------------------------------------------------------- analysis documents
_JSON_LEAF = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20), _FLOATS.filter(math.isfinite),
                       st.text(max_size=8))
_JSON = st.recursive(_JSON_LEAF, lambda ch: st.one_of(st.lists(ch, max_size=3),
                                                      st.dictionaries(st.text(max_size=6), ch, max_size=3)),
                     max_leaves=10)


@st.composite
def analysis_document(draw):
    axes = {}
    for ax in draw(st.lists(st.sampled_from(["V1", "V2", "V3", "V4"]), max_size=4, unique=True)) + \
            (["V1", "V2", "V3"] if draw(st.booleans()) else []):
        axes[ax] = draw(st.one_of(_JSON, st.fixed_dictionaries(
            {"peaks": st.lists(st.fixed_dictionaries({"frequency_hz": st.one_of(_JSON_LEAF, st.floats(0, 5)),
                                                      "amplitude": st.one_of(_JSON_LEAF, st.floats(0, 1e-6))}),
                               max_size=3),
             "rms_rate_rad_s": st.one_of(_JSON_LEAF, st.floats(0, 1e-6))})))
    doc = {"axes": axes, "sample_rate_hz": draw(st.one_of(_JSON_LEAF, st.sampled_from([10.0, 1e9, 1e-9]))),
           "duration_s": draw(st.one_of(_JSON_LEAF, st.sampled_from([600.0, 1e12])))}
    for k in draw(st.lists(st.sampled_from(["beats", "modes", "events", "warnings"]), max_size=4, unique=True)):
        doc[k] = draw(_JSON)
    return doc


@_settings(N["analysis"])
@given(doc=analysis_document(), broken=st.integers(0, 19))
def test_fuzz_analysis_document_to_diagnose(work, doc, broken):
    p = work / "a.json"
    text = json.dumps(doc)
    if broken == 0:
        text = text[: len(text) // 2]
    p.write_text(text)
    _cli(["diagnose", str(p), "--json"])


# ------------------------------------------------------------------------ numeric options
_NUM = st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "0", "-0", "1e-320", "abc", "", "1e999",
                                  "0x10", "5", "600", "90", "-90", "91", "1e6"]),
                 st.floats(allow_nan=False, allow_infinity=False, width=32).map(repr))
_INT = st.one_of(st.sampled_from(["-1", "0", "1", "99999999999999999999999", "1.5", "x", "1e3", "1024"]),
                 st.integers(-10**12, 10**12).map(str))


@st.composite
def option_case(draw):
    cmd = draw(st.sampled_from(["orbit", "orbit", "analyze", "reduce", "simulate", "sweep", "diagnose"]))
    if cmd == "orbit":
        args = ["orbit", "--altitude-km", draw(_NUM), "--beta-deg", draw(_NUM)]
        if draw(st.booleans()):
            args += ["--atmosphere-km", draw(_NUM)]
        return args + ["--json"]
    if cmd == "analyze":  # the file does not exist: valid options end in that one clear error
        args = ["analyze", "no-such-file.csv"]
        for opt in draw(st.lists(st.sampled_from(["--window-s", "--requirement-arcsec", "--altitude-km", "--beta-deg",
                                                  "--noon-s", "--expected-hz", "--chunk-rows", "--rate-unit"]),
                                 max_size=4)):
            args += [opt, draw(_INT if opt == "--chunk-rows" else st.sampled_from(
                ["deg/s", "m", "", "1 m" + " " * 300, "rad/s", "arcsec/s"]) if opt == "--rate-unit" else _NUM)]
        return args
    if cmd == "reduce":
        return ["reduce", "--mass", "M.npy", "--stiffness", "M.npy", "--boundary", "B.txt", "--modes", draw(_INT)]
    if cmd == "simulate":  # unknown scenario: valid options end there, before any simulation
        return ["simulate-telemetry", "no-such-scenario", "--out", draw(st.sampled_from(["t.csv", "t.xyz"])),
                "--rate-hz", draw(_NUM), "--duration-s", draw(_NUM), "--seed", draw(_INT)]
    if cmd == "sweep":
        return ["sweep", "no-such-spec.toml", "--workers", draw(_INT), "--batch", draw(_INT)]
    return ["diagnose", "no-such.csv", "--catalog", draw(st.sampled_from(["hst", "nope", "../catalogs/hst", ""])),
            "--rate-unit", draw(st.sampled_from(["deg/s", "m", "", "furlong/fortnight"]))]


@_settings(N["options"])
@given(args=option_case())
def test_fuzz_numeric_options(work, args, monkeypatch_module):
    rc, out, err = _cli(args)
    if args[0] == "orbit" and rc == 0:  # accepted options gave a finite, physical answer
        doc = json.loads(out)
        assert 0 < doc["period_s"] < 1e7 and 0 <= doc["sunlit_fraction"] <= 1


@pytest.fixture(scope="module")
def monkeypatch_module(work):
    mp = pytest.MonkeyPatch()
    mp.chdir(work)
    k = 2 * np.eye(6) - np.eye(6, k=1) - np.eye(6, k=-1)
    np.save(work / "M.npy", k)
    (work / "B.txt").write_text("0\n")
    yield mp
    mp.undo()


def test_example_counts():
    """The suite's size is part of its contract: at least 5000 generated inputs."""
    assert sum(N.values()) >= 5000


# ------------------------------------------------------------------------------ subprocess
@pytest.mark.parametrize("name, content", [
    ("garbage.csv", b"t,v1,v2,v3\n\x00\xff,\x81\n1,2\n\"open"),
    ("deep.toml", b"a = " + b"[" * 3000 + b"]" * 3000 + b"\n"),
])
def test_real_process_prints_no_traceback(tmp_path, name, content):
    p = tmp_path / name
    p.write_bytes(content)
    cmd = ["modes", str(p)] if name.endswith(".toml") else ["diagnose", str(p)]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[1] / "src"),
                                                       os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-m", "jitterlab", *cmd], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1 and r.stderr.startswith("jitterlab: error: ")
