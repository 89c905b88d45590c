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
import math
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


#: Factors to rad/s of the usual rate units (equal to pint's conversions to the bit, test
#: ``test_rate_unit_fast_path_equals_pint``); any other text goes through `jitterlab.units`.
_RATE_UNITS = {
    "rad/s": 1.0,
    "mrad/s": 1e-3,
    "urad/s": 1e-6,
    "µrad/s": 1e-6,
    "deg/s": math.pi / 180.0,
    "arcmin/s": 0.00029088820866572163,  # pint's float (π/10800 rounds 1 ulp lower)
    "arcsec/s": math.pi / (180.0 * 3600.0),
}


def rate_unit_factor(unit: str) -> float:
    """Multiplier from `unit` (an angular rate, e.g. ``"deg/s"``, ``"arcsec/s"``) to rad/s.

    Raises `InputError` naming ``--rate-unit`` for unknown or non-rate units.

    Examples
    --------
    >>> round(rate_unit_factor("deg/s"), 9)
    0.017453293
    """
    if not isinstance(unit, str) or not unit.strip():
        raise InputError(f"--rate-unit: expected an angular-rate unit such as rad/s or deg/s, got {unit!r}")
    key = "".join(unit.split())
    if key in _RATE_UNITS:  # the common spellings without pint's registry (~1 s to build)
        return _RATE_UNITS[key]
    from jitterlab.units import to_si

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

def _read_csv_numbers(path: Path) -> pd.DataFrame | None:
    """The common case read directly as numbers (about 5x faster than as text): every field a
    number, none missing. Anything else (text, an ISO time column, an empty or NA field, a
    parse error) returns None and is read as text, which validates it field by field.
    pandas' default ("high") float converter: the same one `pd.to_numeric` of the text path
    uses, so the numbers are equal to the bit (neither is correctly rounded in the 17th digit:
    ``round_trip`` would differ from them by one ulp in about 40 % of 17-digit values)."""
    try:
        df = pd.read_csv(path, dtype=float, keep_default_na=False, skipinitialspace=True, comment="#")
    except (ValueError, TypeError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
        return None
    if df.shape[1] == 0 or df.shape[0] == 0 or df.isna().to_numpy().any():
        return None
    return df


def _check_csv_size(path: Path) -> None:
    """Bound a CSV file's values before pandas reads it: every value takes at least one character
    and one separator, so a file of at most 2 `MAX_IN_MEMORY_VALUES` bytes passes unread; a larger
    one is counted (its lines times the header's fields, comment lines included: an upper bound)
    in one pass over the bytes, without parsing."""
    if path.stat().st_size <= 2 * MAX_IN_MEMORY_VALUES:
        return
    try:
        with open(path, "rb") as f:
            header = f.readline()
            while header.lstrip().startswith(b"#"):
                header = f.readline()
            lines = 0
            while chunk := f.read(1 << 24):
                lines += chunk.count(b"\n")
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({_short(exc)})") from None
    _check_size(path, lines * (header.count(b",") + 1), "the CSV file", "holds up to")


def _read_csv(path: Path) -> pd.DataFrame:
    _check_csv_size(path)
    df = _read_csv_numbers(path)
    if df is not None:
        return df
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


#: Most values (rows x columns) a telemetry file may hold to be read into memory: 2**28 float64
#: values are 2 GiB. Larger Parquet/CSV files go through ``analyze --stream``; the bound is checked
#: before anything is parsed (on the declared sizes; a large CSV file's lines are counted).
MAX_IN_MEMORY_VALUES = 1 << 28


def _check_size(path: Path, n_values: int, what: str, verb: str = "declares") -> None:
    if n_values > MAX_IN_MEMORY_VALUES:
        raise InputError(f"{path}: {what} {verb} {n_values:,} values, more than the {MAX_IN_MEMORY_VALUES:,} "
                         "that are read into memory; use analyze --stream on a CSV/Parquet file")


def _read_parquet(path: Path) -> pd.DataFrame:
    """Parquet columns as data only: the file's pandas metadata is ignored (never used to rebuild
    objects), extension types, binary and nested columns are refused."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        pf = pq.ParquetFile(path)
        schema = pf.schema_arrow
        _check_size(path, int(pf.metadata.num_rows) * max(len(schema), 1), "the Parquet file")
    except InputError:
        raise
    except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, ...
        raise InputError(f"{path}: not a readable Parquet file ({_short(exc)})") from None
    wanted = _check_parquet_schema(path, schema)
    try:
        return _arrow_frame(pf.read(columns=wanted))
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"{path}: not a readable Parquet file ({_short(exc)})") from None


def _check_parquet_schema(path: Path, schema) -> list[str]:
    """Refuse extension-typed fields and non-data schema columns; return the schema columns."""
    import pyarrow as pa

    for field in schema:
        meta = field.metadata or {}
        if isinstance(field.type, pa.ExtensionType) or any(k.startswith(b"ARROW:extension") for k in meta):
            raise InputError(f"{path}: column {_short(field.name)!r}: extension-typed columns are refused "
                             "(telemetry columns are numbers, booleans, timestamps or text)")
        ok = (pa.types.is_integer(field.type) or pa.types.is_floating(field.type) or pa.types.is_boolean(field.type)
              or pa.types.is_timestamp(field.type) or pa.types.is_string(field.type)
              or pa.types.is_large_string(field.type) or pa.types.is_null(field.type)
              or (pa.types.is_dictionary(field.type) and pa.types.is_string(field.type.value_type)))
        if not ok and canonical_name(field.name) is not None:
            raise InputError(f"{path}: column {_short(field.name)!r}: type {field.type} is not telemetry data; "
                             "expected numbers, booleans, timestamps or text")
    return [f.name for f in schema if canonical_name(f.name) is not None]


def _arrow_frame(table) -> pd.DataFrame:
    """Arrow table/batch -> DataFrame column by column; schema metadata (pandas') is not used."""
    import pyarrow as pa

    cols = {}
    for name, col in zip(table.column_names, table.columns):
        if pa.types.is_dictionary(col.type):
            col = col.cast(pa.string())
        if pa.types.is_timestamp(col.type):
            cols[name] = pd.to_datetime(col.to_numpy(zero_copy_only=False), utc=col.type.tz is not None)
        else:
            cols[name] = col.to_numpy(zero_copy_only=False)
    return pd.DataFrame(cols)


#: PyTables stores a pandas table's column names as a protocol-0 pickle of a list of strings.
#: They are read with this grammar, never unpickled: anything else is refused.
_PICKLED_NAMES = re.compile(rb"\(lp0\n((?:V[^\n]*\np\d+\na)*)\.")
_PICKLED_NAME = re.compile(rb"V([^\n]*)\np\d+\na")


def _names_from_protocol0(raw, where: str) -> list[str]:
    raw = bytes(raw) if not isinstance(raw, bytes) else raw
    m = _PICKLED_NAMES.fullmatch(raw)
    if m is None:
        raise InputError(f"{where}: column names are stored as a Python pickle other than a plain list of "
                         "names; refused (pickles are never loaded)")
    return [v.decode("raw_unicode_escape") for v in _PICKLED_NAME.findall(m.group(1))]


def _attr_text(obj, key) -> str:
    v = obj.attrs.get(key)
    if v is None:
        return ""
    if isinstance(v, bytes | np.bytes_):
        return bytes(v).decode("utf-8", "replace")
    return str(v)


def _hard_items(group, path: Path):
    """(name, object) of a group's members; soft and external links are refused, never followed."""
    import h5py

    out = []
    for name in group:
        link = group.get(name, getlink=True)
        if not isinstance(link, h5py.HardLink):
            kind = "external link" if isinstance(link, h5py.ExternalLink) else "soft link"
            raise InputError(f"{path}: {group.name.rstrip('/')}/{name} is an HDF5 {kind}; links are not followed "
                             "(store the datasets in the file itself)")
        out.append((name, group[name]))
    return out


def _h5_values(ds, path: Path, where: str) -> np.ndarray:
    import h5py

    if ds.dtype.kind == "O" or h5py.check_vlen_dtype(ds.dtype) is not None or ds.dtype.kind == "V" and \
            ds.dtype.names is None:
        if _attr_text(ds, "PSEUDOATOM") == "object" or _attr_text(ds, "CLASS") == "VLARRAY":
            raise InputError(f"{path}: {where}: an object column stored as a Python pickle; refused (pickles are "
                             "never loaded; store numbers, or times as seconds in 't')")
        if h5py.check_string_dtype(ds.dtype) is None:
            raise InputError(f"{path}: {where}: variable-length or opaque data is not telemetry; expected numbers "
                             "or text")
    _check_size(path, int(ds.size), where)
    data = ds[()]
    if data.dtype.kind in "SO":
        data = np.array([x.decode("utf-8", "replace") if isinstance(x, bytes) else str(x) for x in np.ravel(data)],
                        dtype=object).reshape(np.shape(data))
    vt = _attr_text(ds, "value_type")
    if vt.startswith("datetime64") and data.dtype.kind in "iu":
        data = pd.to_datetime(data.astype(np.int64).view(vt.split(",")[0]), utc=True)
    return data


def _pandas_fixed(group, path: Path) -> pd.DataFrame:
    items = dict(_hard_items(group, path))
    nblocks = int(np.asarray(group.attrs.get("nblocks", 0)))
    cols: dict = {}
    for b in range(min(nblocks, 10_000)):
        names_ds, values_ds = items.get(f"block{b}_items"), items.get(f"block{b}_values")
        if names_ds is None or values_ds is None:
            raise InputError(f"{path}: pandas table {group.name!r}: block {b} is incomplete")
        names = _h5_values(names_ds, path, f"{group.name}/block{b}_items")
        vals = _h5_values(values_ds, path, f"{group.name}/block{b}_values")
        if np.ndim(vals) != 2:
            raise InputError(f"{path}: {group.name}/block{b}_values: expected a 2-D block, got shape {np.shape(vals)}")
        vals = np.asarray(vals)
        if not int(np.asarray(values_ds.attrs.get("transposed", 0))):
            vals = vals.T
        if vals.shape[1] != len(names):
            raise InputError(f"{path}: {group.name}/block{b}: {len(names)} names for {vals.shape[1]} columns")
        for j, nm in enumerate(names):
            cols[str(nm)] = vals[:, j]
    return _frame_of(cols, path)


def _pandas_table(group, path: Path) -> pd.DataFrame:
    items = dict(_hard_items(group, path))
    ds = items.get("table")
    if ds is None or ds.dtype.names is None:
        raise InputError(f"{path}: pandas table {group.name!r} has no 'table' dataset")
    _check_size(path, int(ds.size) * len(ds.dtype.names), f"{group.name}/table")
    data = ds[()]
    cols: dict = {}
    for field in ds.dtype.names:
        if field == "index":
            continue
        vals = np.asarray(data[field])
        kind_attr = f"{field}_kind"
        if field.startswith("values_block_") and kind_attr in ds.attrs:
            names = _names_from_protocol0(ds.attrs[kind_attr], f"{path}: {group.name}/table {field}")
            vals = vals.reshape(len(vals), -1)
            if vals.shape[1] != len(names):
                raise InputError(f"{path}: {group.name}/table {field}: {len(names)} names for {vals.shape[1]} columns")
            pairs = [(nm, vals[:, j]) for j, nm in enumerate(names)]
        else:
            pairs = [(field, vals.reshape(len(vals)) if vals.ndim > 1 and vals.shape[1:] == (1,) else vals)]
        dtype_text = _attr_text(ds, f"{field}_dtype")
        for nm, v in pairs:
            if v.ndim != 1:
                continue
            if v.dtype.kind in "SO":
                v = np.array([x.decode("utf-8", "replace") if isinstance(x, bytes) else str(x) for x in v], dtype=object)
            elif dtype_text.startswith("datetime64") and v.dtype.kind in "iu":
                v = pd.to_datetime(v.astype(np.int64).view(dtype_text.split(",")[0]), utc=True)
            cols[str(nm)] = v
    return _frame_of(cols, path)


def _frame_of(cols: dict, path: Path) -> pd.DataFrame:
    lens = {len(v) for v in cols.values()}
    if len(lens) > 1:
        raise InputError(f"{path}: columns have different lengths {sorted(lens)}")
    return pd.DataFrame(cols)


def _read_hdf5(path: Path) -> pd.DataFrame:
    """HDF5 through h5py only: plain 1-D datasets, or a pandas (PyTables) table read as arrays.

    Nothing is unpickled: object columns (pickled by pandas) are refused, column names stored as
    pickles are read with a fixed grammar, and links (soft, external) are refused, not followed.
    """
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise InputError(f"{path}: not a readable HDF5 file ({_short(exc)})") from None
    try:
        with f:
            root = _hard_items(f, path)
            pandas_groups = [(k, g) for k, g in root if isinstance(g, h5py.Group) and "pandas_type" in g.attrs]
            if pandas_groups:
                key, g = pandas_groups[0]
                kind = _attr_text(g, "pandas_type")
                if kind == "frame":
                    return _pandas_fixed(g, path)
                if kind == "frame_table":
                    return _pandas_table(g, path)
                raise InputError(f"{path}: pandas object {key!r} of type {kind!r}; expected a DataFrame")
            group = f
            members = dict(root)
            if isinstance(members.get("telemetry"), h5py.Group):
                group = members["telemetry"]
                members = dict(_hard_items(group, path))
            cols = {k: _h5_values(ds, path, f"{group.name.rstrip('/')}/{k}") for k, ds in members.items()
                    if isinstance(ds, h5py.Dataset) and ds.ndim == 1}
            if not cols:
                raise InputError(f"{path}: no 1-D datasets found (expected datasets t, v1, v2, v3 at the root "
                                 "or in group 'telemetry', or a pandas HDF table)")
            return _frame_of(cols, path)
    except InputError:
        raise
    except Exception as exc:  # corrupt structure (h5py raises OSError, KeyError, ValueError, ...)
        raise InputError(f"{path}: not a readable HDF5 file ({_short(exc)})") from None


def _read_netcdf(path: Path) -> pd.DataFrame:
    import xarray as xr

    try:
        ds = xr.open_dataset(path)  # CF "seconds since ..." times decode to datetime64
    except Exception as exc:
        raise InputError(f"{path}: not a readable NetCDF file ({_short(exc)})") from None
    try:
        with ds:
            one_d = {k: v for k, v in ds.variables.items() if v.ndim == 1}
            dims = sorted({v.dims[0] for v in one_d.values()})
            if len(dims) != 1:
                raise InputError(f"{path}: expected variables along one time dimension, found dims {dims}")
            dim = dims[0]
            _check_size(path, int(ds.sizes[dim]) * len(one_d), "the NetCDF file")
            cols, units = {}, {}
            for k, v in one_d.items():
                vals = np.asarray(v.values)
                if vals.dtype.kind in "OSUV" and not all(isinstance(x, str | bytes) for x in vals.ravel()[:1000]):
                    raise InputError(f"{path}: variable {_short(k)!r}: holds objects, not numbers or text")
                if vals.dtype.kind == "S":
                    vals = np.array([x.decode("utf-8", "replace") for x in vals], dtype=object)
                cols[k] = vals
                units[k] = str(v.attrs.get("units", ""))[:100]
    except InputError:
        raise
    except Exception as exc:  # undecodable times, corrupt variables
        raise InputError(f"{path}: not a readable NetCDF file ({_short(exc)})") from None
    df = pd.DataFrame(cols)
    df.attrs["units"] = units
    return df


def _short(x, n: int = 200) -> str:
    """`x` as text, at most `n` characters (error messages never echo a whole input)."""
    s = str(x)
    return s if len(s) <= n else s[: n - 3] + "..."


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

        def label(i):
            return f"{t[i]:.9g}"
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
        # microseconds: +-290 000 years without overflow (nanoseconds wrap outside 1678..2262)
        us = np.asarray(ts.dt.tz_convert(None) if getattr(ts.dt, "tz", None) is not None else ts,
                        dtype="datetime64[us]")
        nat = np.isnat(us)
        if np.any(nat):
            i = int(np.argmax(nat))
            raise InputError(f"{source}: row {i + row_offset}, column {name!r}: missing time")
        t = (us - us[0]).astype(np.int64) * 1e-6
        epoch = np.datetime_as_string(us[0], unit="us") + "+00:00"

        def label(i):
            return np.datetime_as_string(us[i], unit="auto") + "Z"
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
        raise InputError(f"{source}: row {i + row_offset}, column {name!r}: repeated time {label(i)} "
                         f"(same as row {i - 1 + row_offset}); expected strictly increasing times")
    if np.any(d < 0):
        i = int(np.argmax(d < 0)) + 1
        raise InputError(f"{source}: row {i + row_offset}, column {name!r}: time {label(i)} is before the "
                         f"previous row's {label(i - 1)}; expected times sorted in increasing order")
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
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    if fmt == "parquet":
        import pyarrow.parquet as pq

        try:
            names = pq.ParquetFile(path).schema_arrow.names
        except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, ...
            raise InputError(f"{path}: not a readable Parquet file ({_short(exc)})") from None
    elif fmt == "csv":
        try:
            names = list(pd.read_csv(path, nrows=0, comment="#", skipinitialspace=True).columns)
        except pd.errors.EmptyDataError:
            raise InputError(f"{path}: the file is empty; expected a header row (t, v1, v2, v3 ...)") from None
        except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as exc:
            raise InputError(f"{path}: cannot parse the header as CSV ({_short(exc)})") from None
    else:
        raise InputError(f"{path}: chunked reading supports Parquet and CSV, got {path.suffix!r}")
    return [c for c in (canonical_name(n) for n in names) if c is not None]


def _guarded(batches, path: Path):
    """Iterate `batches`, turning a parser's failure in the middle of a file into an InputError."""
    it = iter(batches)
    try:
        yield from _guarded_items(it, path)
    finally:
        close = getattr(batches, "close", None)
        if close is not None:  # the CSV chunk reader holds the file open
            close()


def _guarded_items(it, path: Path):
    while True:
        try:
            raw = next(it)
        except StopIteration:
            return
        except pd.errors.EmptyDataError:
            raise InputError(f"{path}: the file is empty; expected a header row (t, v1, v2, v3 ...)") from None
        except (pd.errors.ParserError, UnicodeDecodeError, ValueError, OSError) as exc:
            msg = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
            raise InputError(f"{path}: cannot read the file ({_short(msg)})") from None
        except Exception as exc:  # pyarrow's ArrowInvalid/ArrowException for a corrupt Parquet page
            if type(exc).__module__.startswith("pyarrow"):
                raise InputError(f"{path}: cannot read the file ({_short(exc)})") from None
            raise
        yield raw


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

        try:
            pf = pq.ParquetFile(path)
            schema = pf.schema_arrow
        except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, ...
            raise InputError(f"{path}: not a readable Parquet file ({_short(exc)})") from None
        _check_parquet_schema(path, schema)
        names = {canonical_name(n): n for n in schema.names}
        missing = [c for c in columns if c not in names]
        if missing:
            raise InputError(f"{path}: missing column {missing[0]!r}; found {_short(', '.join(schema.names))}")
        src = [names[c] for c in columns]
        batches = (_arrow_frame(b) for b in pf.iter_batches(batch_size=batch_rows, columns=src))
    elif fmt == "csv":
        try:
            batches = pd.read_csv(path, dtype=str, keep_default_na=False, chunksize=batch_rows, comment="#",
                                  skipinitialspace=True)
        except pd.errors.EmptyDataError:
            raise InputError(f"{path}: the file is empty; expected a header row (t, v1, v2, v3 ...)") from None
        except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as exc:
            raise InputError(f"{path}: cannot parse the file as CSV ({_short(exc)})") from None
    else:
        raise InputError(f"{path}: chunked reading supports Parquet and CSV, got {path.suffix!r}")
    for raw in _guarded(batches, path):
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
