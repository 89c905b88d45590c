"""Telemetry readers: CSV, Parquet, HDF5 and NetCDF in the DESIGN.md schema, validated on read.

Source column names are mapped to the canonical names through one table, `COLUMN_MAP`
(pvlib ``iotools`` style); validation happens in one place, `validate_frame`. Nothing is ever
interpolated: gaps, NaNs and implausible samples are *reported* (``Telemetry.warnings``) and
marked invalid (``Telemetry.valid``), so downstream code works on contiguous valid segments
(`Telemetry.segments`). Unusable files raise `InputError` naming the row or column.

Schema (canonical names)
------------------------
t            time [s] (or ``time``: ISO-8601 UTC, converted to seconds from the first sample)
v1, v2, v3   body rates about V1..V3, in ``rate_unit`` (default rad/s)
g1 ... gN    gyro channels (rate along each gyro's input axis), with a gyro-axes file
sun          illumination 0..1 (or a 0/1 day flag), optional
torque_v1..3 control torque [N m], optional

Offers
------
COLUMN_MAP        source name (case-insensitive) -> canonical name
Telemetry         frozen result: arrays in SI + metadata + warnings
read_telemetry    path -> Telemetry (format by suffix)
read_frame        path -> raw pandas DataFrame with canonical column names (no validation)
validate_frame    DataFrame -> Telemetry (the one place where validation happens)
rate_unit_factor  "deg/s" -> multiplier to rad/s (pint, at this boundary only)
iter_batches      bounded-memory batches of a Parquet or CSV file (canonical names)
file_columns      canonical column names of a Parquet/CSV file, from its header only
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from jitterlab.errors import InputError

__all__ = [
    "COLUMN_MAP",
    "Telemetry",
    "read_telemetry",
    "read_frame",
    "validate_frame",
    "rate_unit_factor",
    "iter_batches",
    "MAX_PLAUSIBLE_RATE",
    "FORMATS",
]

#: One table mapping source column names (lower-cased, stripped) to canonical names. Gyro
#: channels ``g<N>`` / ``gyro<N>`` / ``rg<N>`` are mapped by pattern in `canonical_name`.
COLUMN_MAP: Mapping[str, str] = {
    "t": "t", "t_s": "t", "time_s": "t", "seconds": "t", "elapsed_s": "t",
    "time": "time", "utc": "time", "timestamp": "time", "time_utc": "time",
    "v1": "v1", "v2": "v2", "v3": "v3",
    "rate_v1": "v1", "rate_v2": "v2", "rate_v3": "v3",
    "omega_v1": "v1", "omega_v2": "v2", "omega_v3": "v3",
    "wv1": "v1", "wv2": "v2", "wv3": "v3",
    "sun": "sun", "illumination": "sun", "day": "sun", "sunlit": "sun",
    "torque_v1": "torque_v1", "torque_v2": "torque_v2", "torque_v3": "torque_v3",
    "tq_v1": "torque_v1", "tq_v2": "torque_v2", "tq_v3": "torque_v3",
}
_GYRO_RE = re.compile(r"^(?:g|gyro|rg|rgyro)_?(\d+)$")

#: |rate| above this [rad/s] is implausible for a pointed observatory (HST slews at ~0.1 deg/s =
#: 1.7e-3 rad/s; 0.05 rad/s ≈ 2.9 deg/s is beyond any reaction-wheel slew) -> flagged, not used.
MAX_PLAUSIBLE_RATE = 0.05

FORMATS = {".csv": "csv", ".txt": "csv", ".parquet": "parquet", ".pq": "parquet",
           ".h5": "hdf5", ".hdf5": "hdf5", ".hdf": "hdf5", ".nc": "netcdf", ".nc4": "netcdf",
           ".cdf": "netcdf"}


def canonical_name(name: str) -> str | None:
    """Canonical name of a source column, or None if it is not part of the schema.

    Examples
    --------
    >>> canonical_name(" Rate_V2 "), canonical_name("Gyro5"), canonical_name("temperature")
    ('v2', 'g5', None)
    """
    key = str(name).strip().lower()
    if key in COLUMN_MAP:
        return COLUMN_MAP[key]
    m = _GYRO_RE.match(key)
    if m:
        return f"g{int(m.group(1))}"
    return None


def rate_unit_factor(unit: str) -> float:
    """Multiplier from `unit` (an angular rate, e.g. ``"deg/s"``, ``"arcsec/s"``) to rad/s.

    Raises `InputError` naming ``--rate-unit`` for unknown or non-rate units.

    Examples
    --------
    >>> round(rate_unit_factor("deg/s"), 9)
    0.017453293
    """
    from jitterlab.units import to_si

    if not isinstance(unit, str) or not unit.strip():
        raise InputError(f"--rate-unit: expected an angular-rate unit such as rad/s or deg/s, got {unit!r}")
    try:
        return to_si(f"1 {unit}", "rad/s", "--rate-unit")
    except InputError:
        raise InputError(
            f"--rate-unit: unknown or non-rate unit {unit!r}; expected an angular rate such as rad/s, "
            "deg/s, arcsec/s, mrad/s"
        ) from None


@dataclasses.dataclass(frozen=True)
class Telemetry:
    """Validated telemetry, SI, with what was found wrong with it.

    Attributes
    ----------
    t : ndarray (n,) [s]
        Time from the first sample (strictly increasing).
    rates : ndarray (3, n) [rad/s]
        Body rates about V1, V2, V3; NaN where unavailable or implausible.
    valid : ndarray of bool (n,)
        Samples usable for analysis (all three rates finite and plausible).
    sun : ndarray (n,) or None
        Illumination 0..1.
    torque : ndarray (3, n) [N m] or None
        Control torque about V1..V3.
    gyros : ndarray (N, n) [rad/s] or None
        Gyro channels as read (after the rate unit), when the file had them.
    gyro_names : tuple of str
        Canonical names of the gyro channels (``g1``...).
    gyros_used : tuple of str
        Gyro channels that entered the body-rate least squares in at least one sample.
    epoch : str or None
        ISO-8601 UTC time of t = 0 when the file had a ``time`` column.
    source : str
        The file it came from.
    columns : Mapping
        Canonical name -> source column name.
    warnings : tuple of str
        Everything found and reported (gaps, NaNs, implausible values, ...).
    nominal_dt : float [s]
        Median sample spacing.
    """

    t: np.ndarray
    rates: np.ndarray
    valid: np.ndarray
    sun: np.ndarray | None = None
    torque: np.ndarray | None = None
    gyros: np.ndarray | None = None
    gyro_names: tuple = ()
    gyros_used: tuple = ()
    epoch: str | None = None
    source: str = ""
    columns: Mapping = dataclasses.field(default_factory=dict)
    warnings: tuple = ()
    nominal_dt: float = 1.0

    @property
    def sample_rate_hz(self) -> float:
        """1 / median sample spacing [Hz]."""
        return 1.0 / self.nominal_dt

    @property
    def duration_s(self) -> float:
        """Time from first to last sample plus one sample spacing [s]."""
        return float(self.t[-1] - self.t[0] + self.nominal_dt)

    def segments(self, min_samples: int = 2, mask: np.ndarray | None = None) -> list[tuple[int, int]]:
        """Contiguous runs [i0, i1) of valid samples with no time gap (dt ≤ 1.5 × nominal).

        `mask` (bool, n) further excludes samples (e.g. manoeuvres).
        """
        ok = self.valid if mask is None else (self.valid & mask)
        return contiguous_segments(self.t, ok, self.nominal_dt, min_samples)


def contiguous_segments(t, ok, nominal_dt, min_samples=2, gap_factor=1.5) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) where `ok` is True and consecutive spacing ≤ gap_factor·nominal_dt.

    Examples
    --------
    >>> t = np.array([0., 1, 2, 3, 10, 11, 12])
    >>> contiguous_segments(t, np.array([1, 1, 0, 1, 1, 1, 1], bool), 1.0, min_samples=1)
    [(0, 2), (3, 4), (4, 7)]
    """
    t = np.asarray(t, float)
    ok = np.asarray(ok, bool)
    if t.size == 0:
        return []
    gap_before = np.concatenate(([True], np.diff(t) > gap_factor * nominal_dt))
    prev_ok = np.concatenate(([False], ok[:-1]))
    starts = np.flatnonzero(ok & (~prev_ok | gap_before))
    gap_after = np.concatenate((gap_before[1:], [True]))
    next_ok = np.concatenate((ok[1:], [False]))
    ends = np.flatnonzero(ok & (~next_ok | gap_after)) + 1
    return [(int(a), int(b)) for a, b in zip(starts, ends) if b - a >= min_samples]


# ----------------------------------------------------------------------------------------------
# raw reading, one function per format; all return a DataFrame of strings or numbers
# ----------------------------------------------------------------------------------------------

def _read_csv(path: Path) -> pd.DataFrame:
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True, comment="#")
    except pd.errors.EmptyDataError:
        raise InputError(f"{path}: the file is empty; expected a header row (t or time, v1, v2, v3 ...) "
                         "and data rows") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        msg = str(exc).strip().splitlines()[-1]
        m = re.search(r"line (\d+)", msg)
        where = f"row {m.group(1)}" if m else "the file"
        raise InputError(f"{path}: cannot parse {where} as CSV ({msg})") from None
    return df


def _read_parquet(path: Path) -> pd.DataFrame:
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path).to_pandas()
    except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, ...
        raise InputError(f"{path}: not a readable Parquet file ({exc})") from None


def _read_hdf5(path: Path) -> pd.DataFrame:
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise InputError(f"{path}: not a readable HDF5 file ({exc})") from None
    with f:
        pandas_keys = [k for k in f.keys() if isinstance(f[k], h5py.Group) and "pandas_type" in f[k].attrs]
        if not pandas_keys:
            group = f["telemetry"] if "telemetry" in f and isinstance(f["telemetry"], h5py.Group) else f
            cols = {}
            for k, ds in group.items():
                if isinstance(ds, h5py.Dataset) and ds.ndim == 1:
                    data = ds[()]
                    if data.dtype.kind in "SO":
                        data = np.array([x.decode() if isinstance(x, bytes) else str(x) for x in data], dtype=object)
                    cols[k] = data
            if not cols:
                raise InputError(f"{path}: no 1-D datasets found (expected datasets t, v1, v2, v3 at the root "
                                 "or in group 'telemetry', or a pandas HDF table)")
            lens = {len(v) for v in cols.values()}
            if len(lens) != 1:
                raise InputError(f"{path}: datasets have different lengths {sorted(lens)}")
            return pd.DataFrame(cols)
    try:
        return pd.read_hdf(path, key=pandas_keys[0])
    except Exception as exc:
        raise InputError(f"{path}: cannot read pandas HDF table {pandas_keys[0]!r} ({exc})") from None


def _read_netcdf(path: Path) -> pd.DataFrame:
    import xarray as xr

    try:
        ds = xr.open_dataset(path)  # CF "seconds since ..." times decode to datetime64
    except Exception as exc:
        raise InputError(f"{path}: not a readable NetCDF file ({exc})") from None
    with ds:
        dims = [d for d in ds.dims]
        if len(dims) != 1:
            one_d = {k: v for k, v in ds.variables.items() if v.ndim == 1}
            dims = sorted({v.dims[0] for v in one_d.values()})
            if len(dims) != 1:
                raise InputError(f"{path}: expected variables along one time dimension, found dims {dims}")
        dim = dims[0]
        cols = {k: np.asarray(v.values) for k, v in ds.variables.items() if v.dims == (dim,)}
        units = {k: str(v.attrs.get("units", "")) for k, v in ds.variables.items() if v.dims == (dim,)}
    df = pd.DataFrame(cols)
    df.attrs["units"] = units
    return df


def read_frame(path) -> pd.DataFrame:
    """Read a telemetry file into a DataFrame with canonical column names (no validation).

    Unknown columns are dropped; duplicate mappings (two source columns for one canonical
    name) are an error.
    """
    return _rename(read_raw_frame(path), str(Path(path)))


def read_raw_frame(path) -> pd.DataFrame:
    """Read a telemetry file into a DataFrame with all its columns as the file names them
    (CSV values as text; no renaming, no validation). `read_frame` is this, renamed."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise InputError(f"{path}: unknown file type {path.suffix!r}; expected one of "
                         f"{', '.join(sorted(FORMATS))}")
    if path.stat().st_size == 0:
        raise InputError(f"{path}: the file is empty")
    reader = {"csv": _read_csv, "parquet": _read_parquet, "hdf5": _read_hdf5, "netcdf": _read_netcdf}[fmt]
    return reader(path)


def _rename(df: pd.DataFrame, source: str) -> pd.DataFrame:
    mapping = {}
    seen: dict[str, str] = {}
    for col in df.columns:
        canon = canonical_name(col)
        if canon is None:
            continue
        if canon in seen:
            raise InputError(f"{source}: columns {seen[canon]!r} and {col!r} both map to {canon!r}")
        seen[canon] = str(col)
        mapping[col] = canon
    out = df[list(mapping)].rename(columns=mapping)
    out.attrs["source_columns"] = {v: str(k) for k, v in mapping.items()}
    out.attrs["all_columns"] = [str(c) for c in df.columns]
    out.attrs["units"] = df.attrs.get("units", {})
    return out


# ----------------------------------------------------------------------------------------------
# validation: the one place
# ----------------------------------------------------------------------------------------------

_NA_TEXT = {"", "nan", "na", "n/a", "null", "none", "-"}


def _numeric(series: pd.Series, name: str, source: str, row_offset: int) -> np.ndarray:
    """Column -> float array; text that is not a number is an error naming row and column."""
    if series.dtype.kind in "fiu":
        return series.to_numpy(dtype=float)
    if series.dtype.kind == "b":
        return series.to_numpy(dtype=float)
    s = series.astype(str).str.strip()
    num = pd.to_numeric(s, errors="coerce").to_numpy(dtype=float)
    bad = np.isnan(num) & ~s.str.lower().isin(_NA_TEXT).to_numpy()
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(f"{source}: row {i + row_offset}, column {name!r}: expected a number, got {s.iloc[i]!r}")
    return num


def _times(df: pd.DataFrame, source: str, row_offset: int) -> tuple[np.ndarray, str | None]:
    cols = df.attrs.get("source_columns", {})
    if "t" in df.columns:
        t = _numeric(df["t"], cols.get("t", "t"), source, row_offset)
        epoch = None
        name = cols.get("t", "t")
    elif "time" in df.columns:
        name = cols.get("time", "time")
        col = df["time"]
        if col.dtype.kind == "M":
            ts = pd.to_datetime(col, utc=True)
        elif col.dtype.kind in "fiu":
            raise InputError(f"{source}: column {name!r}: expected ISO-8601 UTC text (or use a column 't' in "
                             "seconds), got numbers")
        else:
            s = col.astype(str).str.strip()
            ts = pd.to_datetime(s, utc=True, errors="coerce", format="ISO8601")
            bad = ts.isna().to_numpy() & ~s.str.lower().isin(_NA_TEXT).to_numpy()
            if np.any(bad):
                i = int(np.argmax(bad))
                raise InputError(f"{source}: row {i + row_offset}, column {name!r}: expected an ISO-8601 UTC "
                                 f"time, got {s.iloc[i]!r}")
        ns = ts.to_numpy(dtype="datetime64[ns]")
        nat = np.isnat(ns)
        if np.any(nat):
            i = int(np.argmax(nat))
            raise InputError(f"{source}: row {i + row_offset}, column {name!r}: missing time")
        t = (ns - ns[0]).astype("timedelta64[ns]").astype(np.int64) * 1e-9
        epoch = str(pd.Timestamp(ns[0], tz="UTC").isoformat())
    else:
        found = ", ".join(df.attrs.get("all_columns", list(df.columns))) or "none"
        raise InputError(f"{source}: missing time column: expected 't' (seconds) or 'time' (ISO-8601 UTC); "
                         f"found columns: {found}")
    if not np.all(np.isfinite(t)):
        i = int(np.argmax(~np.isfinite(t)))
        raise InputError(f"{source}: row {i + row_offset}, column {name!r}: time is missing or not finite")
    d = np.diff(t)
    if np.any(d == 0):
        i = int(np.argmax(d == 0)) + 1
        raise InputError(f"{source}: row {i + row_offset}, column {name!r}: repeated time {t[i]:.9g} "
                         f"(same as row {i - 1 + row_offset}); expected strictly increasing times")
    if np.any(d < 0):
        i = int(np.argmax(d < 0)) + 1
        raise InputError(f"{source}: row {i + row_offset}, column {name!r}: time {t[i]:.9g} is before the "
                         f"previous row's {t[i - 1]:.9g}; expected times sorted in increasing order")
    return t, epoch


def _runs(mask: np.ndarray) -> int:
    if mask.size == 0:
        return 0
    return int(np.sum(mask[1:] & ~mask[:-1]) + int(mask[0]))


def validate_frame(df: pd.DataFrame, source: str = "telemetry", rate_unit: str = "rad/s",
                   gyro_axes: np.ndarray | None = None, max_rate: float = MAX_PLAUSIBLE_RATE,
                   row_offset: int = 2) -> Telemetry:
    """Validate a canonical-name DataFrame into `Telemetry` (errors raised, problems reported).

    Parameters
    ----------
    df : DataFrame
        Columns with canonical names (`read_frame`).
    source : str
        File name for messages.
    rate_unit : str
        Unit of v1..v3 and g1..gN (pint syntax), converted to rad/s here.
    gyro_axes : ndarray (N, 3), optional
        Unit input axes of gyros g1..gN in V1-V2-V3 (`jitterlab.telemetry.gyros.read_gyro_axes`);
        required when the file has gyro channels and no v1..v3.
    max_rate : float [rad/s]
        Magnitudes above it are implausible: reported and excluded. If most samples exceed it the
        rate unit is almost certainly wrong and an error says so.
    row_offset : int
        Added to zero-based data indices to name rows in messages (2 for a CSV with a header:
        the first data row is file line 2).

    Raises
    ------
    InputError
        No data rows, missing time or rate columns, text in numeric columns, repeated or
        unsorted times, gyros without axes, too few usable samples.
    """
    from jitterlab.telemetry.gyros import gyro_rates_to_body

    if len(df) == 0:
        raise InputError(f"{source}: no data rows (header only?); expected at least 2 samples")
    factor = rate_unit_factor(rate_unit)
    cols = df.attrs.get("source_columns", {c: c for c in df.columns})
    t, epoch = _times(df, source, row_offset)
    n = t.size
    if n < 2:
        raise InputError(f"{source}: only {n} data row; expected at least 2 samples")
    warnings: list[str] = []

    has_rates = all(c in df.columns for c in ("v1", "v2", "v3"))
    gyro_names = sorted((c for c in df.columns if re.fullmatch(r"g\d+", c)), key=lambda c: int(c[1:]))
    if not has_rates and not gyro_names:
        partial = [c for c in ("v1", "v2", "v3") if c in df.columns]
        found = ", ".join(df.attrs.get("all_columns", list(df.columns)))
        what = f" (only {', '.join(partial)})" if partial else ""
        raise InputError(f"{source}: missing rate columns{what}: expected v1, v2, v3 (body rates) or gyro "
                         f"channels g1..gN with --gyro-axes; found columns: {found}")

    gyros = None
    gyros_used: tuple = ()
    if has_rates:
        rates = np.vstack([_numeric(df[c], cols.get(c, c), source, row_offset) for c in ("v1", "v2", "v3")]) * factor
    if gyro_names:
        gyros = np.vstack([_numeric(df[c], cols.get(c, c), source, row_offset) for c in gyro_names]) * factor
    if not has_rates:
        if gyro_axes is None:
            raise InputError(f"{source}: gyro channels {', '.join(gyro_names)} but no v1..v3: pass --gyro-axes FILE "
                             "(one unit input axis per gyro, V1 V2 V3 components)")
        idx = [int(c[1:]) - 1 for c in gyro_names]
        if max(idx) >= len(gyro_axes):
            raise InputError(f"{source}: column {cols.get(gyro_names[-1], gyro_names[-1])!r} has no axis in the "
                             f"gyro-axes file ({len(gyro_axes)} axes)")
        g = gyros.copy()
        implaus_g = np.abs(g) > max_rate
        if np.any(implaus_g):
            for k in np.flatnonzero(implaus_g.any(axis=1)):
                warnings.append(f"column {cols.get(gyro_names[k], gyro_names[k])!r}: {int(implaus_g[k].sum())} "
                                f"implausible values (|rate| > {max_rate:g} rad/s), not used")
            g[implaus_g] = np.nan
        for k in np.flatnonzero(np.isnan(gyros).any(axis=1)):
            nn = int(np.isnan(gyros[k]).sum())
            first = int(np.argmax(np.isnan(gyros[k])))
            warnings.append(f"column {cols.get(gyro_names[k], gyro_names[k])!r}: {nn} missing/NaN values "
                            f"(first at row {first + row_offset}); body rates from the other gyros there")
        sol = gyro_rates_to_body(g, np.asarray(gyro_axes)[idx], names=tuple(gyro_names))
        rates = sol.rates
        gyros_used = sol.used
        warnings.extend(sol.warnings)

    # NaN and implausible body rates: reported, never filled in
    nan_mask = ~np.isfinite(rates)
    if has_rates:
        for k, c in enumerate(("v1", "v2", "v3")):
            if np.any(nan_mask[k]):
                first = int(np.argmax(nan_mask[k]))
                warnings.append(f"column {cols.get(c, c)!r}: {int(nan_mask[k].sum())} missing/NaN values in "
                                f"{_runs(nan_mask[k])} runs (first at row {first + row_offset}); excluded, not "
                                "interpolated")
    with np.errstate(invalid="ignore"):
        implaus = np.abs(rates) > max_rate
    finite_count = max(int(np.sum(~nan_mask)), 1)
    if implaus.sum() > 0.5 * finite_count:
        k = int(np.argmax(implaus.sum(axis=1)))
        raise InputError(f"{source}: column {('v1', 'v2', 'v3')[k] if has_rates else 'g*'}: most rates exceed "
                         f"{max_rate:g} rad/s (median |rate| {np.nanmedian(np.abs(rates)):.3g} rad/s after "
                         f"--rate-unit {rate_unit}); the rate unit is probably wrong")
    if np.any(implaus):
        for k, c in enumerate(("v1", "v2", "v3")):
            if np.any(implaus[k]):
                first = int(np.argmax(implaus[k]))
                warnings.append(f"column {cols.get(c, c)!r}: {int(implaus[k].sum())} implausible values "
                                f"(|rate| > {max_rate:g} rad/s, first at row {first + row_offset}); excluded")
        rates = np.where(implaus, np.nan, rates)
    valid = np.all(np.isfinite(rates), axis=0)
    if valid.sum() < 2:
        raise InputError(f"{source}: fewer than 2 samples with finite, plausible body rates")

    d = np.diff(t)
    nominal_dt = float(np.median(d))
    gaps = d > 1.5 * nominal_dt
    if np.any(gaps):
        i = int(np.argmax(d))
        warnings.append(f"time: {int(gaps.sum())} gaps longer than 1.5 x the {nominal_dt:.6g} s sample spacing "
                        f"(largest {d[i]:.6g} s after row {i + row_offset}); analysed as separate segments, "
                        "not interpolated")
    irregular = (~gaps) & (np.abs(d - nominal_dt) > 0.01 * nominal_dt)
    if np.any(irregular):
        warnings.append(f"time: {int(irregular.sum())} sample spacings differ from the nominal {nominal_dt:.6g} s "
                        "by more than 1 %; spectra assume uniform sampling")

    sun = None
    if "sun" in df.columns:
        sun = _numeric(df["sun"], cols.get("sun", "sun"), source, row_offset)
        fin = np.isfinite(sun)
        if np.any(fin & ((sun < -1e-6) | (sun > 1 + 1e-6))):
            i = int(np.argmax(fin & ((sun < -1e-6) | (sun > 1 + 1e-6))))
            raise InputError(f"{source}: row {i + row_offset}, column {cols.get('sun', 'sun')!r}: expected an "
                             f"illumination between 0 and 1, got {sun[i]:g}")
        if not np.all(fin):
            warnings.append(f"column {cols.get('sun', 'sun')!r}: {int((~fin).sum())} missing values")
    torque = None
    tq = [c for c in ("torque_v1", "torque_v2", "torque_v3") if c in df.columns]
    if tq:
        torque = np.full((3, n), np.nan)
        for c in tq:
            torque[int(c[-1]) - 1] = _numeric(df[c], cols.get(c, c), source, row_offset)
    return Telemetry(t=t - t[0], rates=rates, valid=valid, sun=sun, torque=torque, gyros=gyros,
                     gyro_names=tuple(gyro_names), gyros_used=tuple(gyros_used), epoch=epoch, source=source,
                     columns=dict(cols), warnings=tuple(warnings), nominal_dt=nominal_dt)


def read_telemetry(path, rate_unit: str = "rad/s", gyro_axes=None, max_rate: float = MAX_PLAUSIBLE_RATE) -> Telemetry:
    """Read and validate a telemetry file (CSV, Parquet, HDF5 or NetCDF, by suffix).

    Parameters
    ----------
    path : str or Path
    rate_unit : str
        Unit of the rate columns (``--rate-unit``), default rad/s.
    gyro_axes : str, Path or ndarray (N, 3), optional
        Gyro input axes (file path or array), needed for g1..gN files.
    max_rate : float [rad/s]
        Implausibility threshold (see `validate_frame`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "tlm.csv"
    >>> _ = p.write_text("t,v1,v2,v3\\n0,0,1e-7,0\\n1,0,2e-7,0\\n2,0,nan,0\\n3,0,1e-7,0\\n")
    >>> tel = read_telemetry(p)
    >>> tel.sample_rate_hz, tel.valid.tolist()
    (1.0, [True, True, False, True])
    >>> tel.warnings[0]
    "column 'v2': 1 missing/NaN values in 1 runs (first at row 4); excluded, not interpolated"
    """
    return read_telemetry_and_frame(path, rate_unit, gyro_axes, max_rate)[0]


def read_telemetry_and_frame(path, rate_unit: str = "rad/s", gyro_axes=None,
                             max_rate: float = MAX_PLAUSIBLE_RATE) -> tuple[Telemetry, pd.DataFrame]:
    """`read_telemetry` and the file's raw frame (`read_raw_frame`: every column, e.g. the
    context channels the schema does not name), from one read of the file."""
    from jitterlab.telemetry.gyros import read_gyro_axes

    axes = None
    if gyro_axes is not None:
        axes = read_gyro_axes(gyro_axes) if isinstance(gyro_axes, (str, Path)) else np.asarray(gyro_axes, float)
    raw = read_raw_frame(path)
    df = _rename(raw, str(Path(path)))
    return validate_frame(df, source=str(path), rate_unit=rate_unit, gyro_axes=axes, max_rate=max_rate), raw


def file_columns(path) -> list[str]:
    """Canonical names of the schema columns of a Parquet or CSV file (header/schema only)."""
    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt == "parquet":
        import pyarrow.parquet as pq

        names = pq.ParquetFile(path).schema_arrow.names
    elif fmt == "csv":
        names = list(pd.read_csv(path, nrows=0, comment="#", skipinitialspace=True).columns)
    else:
        raise InputError(f"{path}: chunked reading supports Parquet and CSV, got {path.suffix!r}")
    return [c for c in (canonical_name(n) for n in names) if c is not None]


def iter_batches(path, columns=("t", "v1", "v2", "v3"), batch_rows: int = 1 << 18) -> Iterator[dict]:
    """Bounded-memory batches of a Parquet (pyarrow) or CSV (pandas chunks) telemetry file.

    Yields dicts canonical name -> float ndarray, at most `batch_rows` rows each, so memory is
    O(batch_rows · len(columns)) whatever the file size. Times must increase across batches
    (checked); text in numbers is an error naming the row.
    """
    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    last_t = -np.inf
    row0 = 0
    if fmt == "parquet":
        import pyarrow.parquet as pq

        pf = pq.ParquetFile(path)
        names = {canonical_name(n): n for n in pf.schema_arrow.names}
        missing = [c for c in columns if c not in names]
        if missing:
            raise InputError(f"{path}: missing column {missing[0]!r}; found {', '.join(pf.schema_arrow.names)}")
        src = [names[c] for c in columns]
        batches = (b.to_pandas() for b in pf.iter_batches(batch_size=batch_rows, columns=src))
    elif fmt == "csv":
        reader = pd.read_csv(path, dtype=str, keep_default_na=False, chunksize=batch_rows, comment="#",
                             skipinitialspace=True)
        batches = reader
    else:
        raise InputError(f"{path}: chunked reading supports Parquet and CSV, got {path.suffix!r}")
    for raw in batches:
        df = _rename(raw, str(path))
        missing = [c for c in columns if c not in df.columns]
        if missing:
            raise InputError(f"{path}: missing column {missing[0]!r}")
        out = {c: _numeric(df[c], c, str(path), row0 + 2) for c in columns}
        if "t" in out and out["t"].size:
            tt = out["t"]
            d = np.diff(np.concatenate(([last_t], tt)))
            if np.any(d <= 0):
                i = int(np.argmax(d <= 0))
                raise InputError(f"{path}: row {row0 + i + 2}, column 't': time not after the previous row's")
            last_t = tt[-1]
        row0 += len(df)
        yield out
