"""Notebook-friendly results: short text and HTML representations, one-call pandas/xarray views.

Every stage result (``OrbitStage``, ``ThermalResult``, ``LoadsResult``, ``StructureResult``,
``ControlResult``, ``PointingStage``) inherits `StageResult`: ``repr`` is one line of a few
headline numbers and the dataset's shape (not the 90 KB dataclass dump), ``_repr_html_`` is a
small table for Jupyter, ``to_xarray()`` returns the stage's `xarray.Dataset` and
``to_pandas(dim="time")`` a `pandas.DataFrame` of the variables along one dimension (a
per-axis variable becomes one column per axis).

Offers
------
StageResult           the mixin (needs ``summary`` and ``dataset`` attributes)
stage_repr            the one-line text of a stage result
stage_html            its HTML table
dataset_frame         Dataset -> DataFrame along one dimension (used by ``to_pandas``)
flat_summary          nested summary -> {dotted key: scalar}
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping

__all__ = ["StageResult", "stage_repr", "stage_html", "dataset_frame", "flat_summary"]

_MAX_ITEMS = 4


def flat_summary(summary: Mapping, prefix: str = "") -> dict:
    """Nested summary -> {dotted key: number, text or bool}; lists of tables are left out.

    Examples
    --------
    >>> flat_summary({"a": 1.5, "b": {"V1": 2}, "modes": [{"f": 1}]})
    {'a': 1.5, 'b.V1': 2}
    """
    out = {}
    for k, v in (summary or {}).items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flat_summary(v, key + "."))
        elif isinstance(v, (int, float, str, bool)) or v is None:
            out[key] = v
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    return repr(v) if isinstance(v, str) else str(v)


def _dataset_text(ds) -> str:
    try:
        dims = ", ".join(f"{d}={n}" for d, n in ds.sizes.items())
        return f"dataset: {len(ds.data_vars)} variables on {dims or 'no dimension'}"
    except AttributeError:
        return "no dataset"


def stage_repr(obj) -> str:
    """``Name(k=v, ... ; dataset: N variables on dim=n, ...)``: one line, a few headline numbers.

    Examples
    --------
    >>> import xarray as xr, dataclasses
    >>> @dataclasses.dataclass(frozen=True, repr=False)
    ... class Demo(StageResult):
    ...     summary: dict
    ...     dataset: object
    >>> Demo({"period_s": 5815.15, "eclipse_s": 2136.4}, xr.Dataset({"f": ("time", [0.0, 1.0])}))
    Demo(period_s=5815, eclipse_s=2136; dataset: 1 variables on time=2)
    """
    flat = [(k, v) for k, v in flat_summary(getattr(obj, "summary", {}) or {}).items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)]
    items = ", ".join(f"{k}={_fmt(v)}" for k, v in flat[:_MAX_ITEMS])
    more = f", … {len(flat) - _MAX_ITEMS} more" if len(flat) > _MAX_ITEMS else ""
    return f"{type(obj).__name__}({items}{more}; {_dataset_text(getattr(obj, 'dataset', None))})"


def stage_html(obj, max_rows: int = 16) -> str:
    """A small HTML table: headline summary values and the dataset's variables."""
    flat = list(flat_summary(getattr(obj, "summary", {}) or {}).items())
    rows = "".join(f"<tr><td>{html.escape(k)}</td><td style='text-align:right'>{html.escape(_fmt(v))}</td></tr>"
                   for k, v in flat[:max_rows])
    if len(flat) > max_rows:
        rows += f"<tr><td colspan='2'>… {len(flat) - max_rows} more in <code>.summary</code></td></tr>"
    ds = getattr(obj, "dataset", None)
    vars_ = ""
    if ds is not None and hasattr(ds, "data_vars"):
        names = [f"{v} ({', '.join(map(str, ds[v].dims))})" for v in list(ds.data_vars)[:max_rows]]
        vars_ = ("<p><b>dataset</b> (<code>.to_xarray()</code>, <code>.to_pandas()</code>): "
                 + html.escape("; ".join(names)) + ("; …" if len(ds.data_vars) > max_rows else "") + "</p>")
    return (f"<div><b>{html.escape(type(obj).__name__)}</b><table>{rows}</table>{vars_}</div>")


def dataset_frame(ds, dim: str = "time"):
    """The variables of `ds` along `dim` as a DataFrame indexed by that coordinate.

    A variable on (`dim`,) is one column; one on (`dim`, other) gives one column per label of
    ``other`` (``attitude_V1`` ...); variables without `dim` or with more dimensions are left
    out (select them first: ``ds.sel(controller="baseline")``).

    Raises
    ------
    jitterlab.errors.InputError
        If `ds` has no dimension `dim`.
    """
    import pandas as pd

    from jitterlab.errors import InputError

    if dim not in ds.dims:
        raise InputError(f"dim: expected one of the dataset's dimensions ({', '.join(map(str, ds.dims))}), "
                         f"got {dim!r}")
    cols = {}
    for v in ds.data_vars:
        da = ds[v]
        if da.dims == (dim,):
            cols[str(v)] = da.values
        elif len(da.dims) == 2 and dim in da.dims:
            other = [d for d in da.dims if d != dim][0]
            labels = ds[other].values if other in ds.coords else range(ds.sizes[other])
            vals = da.transpose(dim, other).values
            for j, lab in enumerate(labels):
                cols[f"{v}_{lab}"] = vals[:, j]
    index = pd.Index(ds[dim].values if dim in ds.coords else range(ds.sizes[dim]), name=dim)
    return pd.DataFrame(cols, index=index)


class StageResult:
    """Mixin of the stage results: short repr, HTML repr, ``to_xarray``, ``to_pandas``.

    A dataclass using it must pass ``repr=False`` so that this ``__repr__`` is kept.
    """

    __slots__ = ()

    def __repr__(self) -> str:
        return stage_repr(self)

    def _repr_html_(self) -> str:
        return stage_html(self)

    def to_xarray(self):
        """The stage's `xarray.Dataset` (its time histories and responses, with units)."""
        return self.dataset

    def to_pandas(self, dim: str = "time"):
        """The stage's variables along `dim` as a `pandas.DataFrame` (see `dataset_frame`)."""
        return dataset_frame(self.dataset, dim)
