"""Inputs are data, never code: files crafted to run code when loaded are refused (exit 2).

Each payload, if it ran, would create a marker file (through ``os.system`` or an import side
effect). The tests assert both halves of the promise: the marker does not exist afterwards and
the command ended with the one-line error of exit code 2.
"""

from __future__ import annotations

import os
import pickle

import numpy as np
import pandas as pd
import pytest

from jitterlab.cli import main


class _Payload:
    """Unpickling this runs a shell command that creates `marker`."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _assert_refused(capsys, rc, marker):
    err = capsys.readouterr().err
    assert not marker.exists(), "the payload ran"
    assert rc == 2, err
    assert "Traceback" not in err and err.startswith("jitterlab: error: ") and err.count("\n") == 1


def _pickle_bytes(marker) -> bytes:
    return pickle.dumps(_Payload(marker))


def test_pickled_object_column_in_pandas_hdf5_is_not_unpickled(tmp_path, capsys):
    marker = tmp_path / "ran-hdf5"
    n = 40
    df = pd.DataFrame({"t": np.arange(n, dtype=float), "v1": np.zeros(n), "v2": np.zeros(n),
                       "v3": [_Payload(marker)] * n})
    path = tmp_path / "evil.h5"
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pandas warns that the object column will be pickled
        df.to_hdf(path, key="tlm")
    assert not marker.exists()
    for cmd in (["analyze", str(path), "--json"], ["diagnose", str(path), "--json"]):
        _assert_refused(capsys, main(cmd), marker)


def test_pickle_in_hdf5_table_names_is_refused(tmp_path, capsys):
    """A pandas table whose column names are stored as a pickle that is not a list of names."""
    import h5py

    marker = tmp_path / "ran-names"
    path = tmp_path / "names.hdf5"
    pd.DataFrame({"t": np.arange(10.0), "v1": 0.0, "v2": 0.0, "v3": 0.0}).to_hdf(path, key="tlm", format="table")
    with h5py.File(path, "r+") as f:
        f["tlm/table"].attrs["values_block_0_kind"] = np.bytes_(_pickle_bytes(marker))
    _assert_refused(capsys, main(["analyze", str(path)]), marker)


@pytest.mark.parametrize("suffix", [".npy", ".npz"])
def test_pickled_matrix_file_is_refused(tmp_path, capsys, suffix):
    marker = tmp_path / f"ran{suffix}"
    arr = np.array([[_Payload(marker), 1], [1, 2]], dtype=object)
    evil = tmp_path / f"m{suffix}"
    if suffix == ".npy":
        np.save(evil, arr, allow_pickle=True)
    else:
        np.savez(evil, m=arr)
    good = tmp_path / "k.npy"
    np.save(good, np.eye(2))
    (tmp_path / "b.txt").write_text("0\n")
    rc = main(["reduce", "--mass", str(evil), "--stiffness", str(good), "--boundary", str(tmp_path / "b.txt"),
               "--modes", "1"])
    _assert_refused(capsys, rc, marker)


def test_parquet_pandas_metadata_and_pickled_cells_are_refused(tmp_path, capsys):
    """Pickled bytes as cells, pandas metadata claiming Python objects, and an extension-type
    marker: the reader uses none of it to rebuild objects."""
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    marker = tmp_path / "ran-parquet"
    blob = _pickle_bytes(marker)
    n = 40
    pandas_meta = {"index_columns": [], "column_indexes": [], "pandas_version": "2.2.0",
                   "columns": [{"name": c, "field_name": c, "pandas_type": "object", "numpy_type": "object",
                                "metadata": {"pickle": blob.hex()}} for c in ("t", "v1", "v2", "v3")]}
    fields = [pa.field("t", pa.float64()), pa.field("v1", pa.float64()), pa.field("v2", pa.float64()),
              pa.field("v3", pa.binary(), metadata={b"ARROW:extension:name": b"arrow.py_extension_type",
                                                    b"ARROW:extension:metadata": blob})]
    table = pa.table([pa.array(np.arange(n, dtype=float)), pa.array(np.zeros(n)), pa.array(np.zeros(n)),
                      pa.array([blob] * n, type=pa.binary())],
                     schema=pa.schema(fields, metadata={b"pandas": json.dumps(pandas_meta).encode()}))
    path = tmp_path / "evil.parquet"
    pq.write_table(table, path)
    for cmd in (["analyze", str(path)], ["diagnose", str(path)], ["analyze", str(path), "--stream"]):
        _assert_refused(capsys, main(cmd), marker)


def test_netcdf_pickled_attributes_and_bytes_are_refused(tmp_path, capsys):
    import xarray as xr

    marker = tmp_path / "ran-netcdf"
    blob = _pickle_bytes(marker)
    n = 40
    ds = xr.Dataset({"v1": ("t", np.zeros(n)), "v2": ("t", np.zeros(n)),
                     "v3": ("t", np.array([blob.hex()] * n))},
                    coords={"t": np.arange(n, dtype=float)},
                    attrs={"pickle": blob.hex(), "python_object": np.frombuffer(blob, dtype=np.uint8)})
    ds["v3"].attrs["pickle"] = blob.hex()
    path = tmp_path / "evil.nc"
    ds.to_netcdf(path)
    for cmd in (["analyze", str(path)], ["diagnose", str(path)]):
        _assert_refused(capsys, main(cmd), marker)


@pytest.mark.parametrize("compute", ["os:system", "evil_module:run", "this:s", "builtins:exec"])
def test_sweep_computation_naming_code_is_refused(tmp_path, capsys, monkeypatch, compute):
    marker = tmp_path / "ran-sweep"
    (tmp_path / "evil_module.py").write_text(f"import pathlib\npathlib.Path({str(marker)!r}).touch()\n"
                                             "def run(scenario, seed):\n    return {}\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))  # even importable, a spec cannot make it run
    spec = tmp_path / "spec.toml"
    spec.write_text(f'compute = "{compute}"\n[grid]\n"orbit.beta" = ["0 deg"]\n')
    rc = main(["sweep", str(spec), "--workers", "1", "--json"])
    out = capsys.readouterr()
    assert out.out == ""  # nothing (e.g. `this` printing) reached stdout
    assert not marker.exists() and rc == 2 and "compute" in out.err and "Traceback" not in out.err
    assert not list(tmp_path.glob("*.sweep"))
