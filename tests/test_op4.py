"""The OP4 reader against files written here with a known layout, and against pyyeti's writer.

The writer below follows the OUTPUT4 description independently of the reader (fixed-width text
records, Fortran unformatted binary records): a matrix written and read back must come back
exactly (binary: bit for bit; text: to the 16 significant digits written).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from jitterlab.cli import main
from jitterlab.errors import InputError
from jitterlab.structure.op4 import read_op4


def _helper():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("op4_files", Path(__file__).with_name("op4_files.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


_op4 = _helper()
_fmt, _write_text, _write_binary = _op4.fmt, _op4.write_text, _op4.write_binary


def _matrix(n=7, seed=0):
    """A sparse symmetric banded matrix with a zero column (skipped in the file)."""
    rng = np.random.default_rng(seed)
    a = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - 2), i + 1):
            a[i, j] = a[j, i] = rng.standard_normal()
    a[:, 3] = a[3, :] = 0.0
    a[0, 5] = a[5, 0] = 0.0  # a hole inside a column: two strings in the sparse layouts
    return a


@pytest.mark.parametrize("layout", ["dense", "bigmat", "nonbigmat"])
def test_text_op4_round_trip(tmp_path, layout):
    a = _matrix()
    name, m = read_op4(_write_text(tmp_path / "k.op4", a, layout))
    assert name == "KAA" and sp.issparse(m) and m.shape == a.shape
    # 17 significant digits written (1 + 16 after the point): float64 round trip is exact
    np.testing.assert_array_equal(m.toarray(), a)


@pytest.mark.parametrize("layout", ["dense", "bigmat"])
@pytest.mark.parametrize("endian", ["<", ">"])
def test_binary_op4_round_trip(tmp_path, layout, endian):
    a = _matrix(9, seed=1)
    name, m = read_op4(_write_binary(tmp_path / "m.op4", a, layout, endian))
    assert name == "MAA"
    np.testing.assert_array_equal(m.toarray(), a)  # the same bytes: bit for bit


def test_single_precision_text(tmp_path):
    a = _matrix().astype(np.float32).astype(float)
    _, m = read_op4(_write_text(tmp_path / "s.op4", a, "bigmat", ntype=1))
    np.testing.assert_array_equal(m.toarray(), a)


@pytest.mark.parametrize("binary", [False, True])
@pytest.mark.parametrize("sparse_file", [False, True])
def test_matches_pyyeti_writer(tmp_path, binary, sparse_file):
    """An independent writer (pyyeti, a peer): dense and bigmat, text and binary."""
    op4 = pytest.importorskip("pyyeti.nastran.op4")
    a = _matrix(11, seed=2)
    p = tmp_path / "y.op4"
    op4.write(str(p), {"kaa": sp.csc_matrix(a) if sparse_file else a}, binary=binary)
    name, m = read_op4(p)
    assert name == "KAA"
    np.testing.assert_allclose(m.toarray(), a, rtol=1e-15 if binary else 1e-15, atol=0)


def test_reduce_reads_op4(tmp_path, capsys):
    """`reduce` with OP4 mass and stiffness gives the same frequencies as with .npy files."""
    import json

    n = 6
    k = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    m = np.eye(n)
    _write_text(tmp_path / "k.op4", k)
    _write_binary(tmp_path / "m.op4", m)
    np.save(tmp_path / "k.npy", k)
    np.save(tmp_path / "m.npy", m)
    (tmp_path / "b.txt").write_text("0\n")
    docs = []
    for kf, mf in (("k.op4", "m.op4"), ("k.npy", "m.npy")):
        assert main(["reduce", "--mass", str(tmp_path / mf), "--stiffness", str(tmp_path / kf), "--boundary",
                     str(tmp_path / "b.txt"), "--modes", "2", "--json"]) == 0
        docs.append(json.loads(capsys.readouterr().out))
    assert docs[0]["frequencies_hz"] == docs[1]["frequencies_hz"]


@pytest.mark.parametrize("text, word", [
    ("       2       2       6       4KAA     1P,3E23.16\n", "complex"),
    ("     abc       2       6       2KAA     1P,3E23.16\n", "integers"),
    ("       299999999       6       2KAA     1P,3E23.16\n", "rows"),
    ("       2       2       6       2KAA     1P,3E23.16\n       1       1 9999999\n 1.0\n", "more than the rest"),
    ("       2       2       6       2KAA     1P,3E23.16\n       1       2       2\n"
     + _fmt(1.0) + _fmt(1.0) + "\n", "outside the declared"),
    ("       2       2       6       2KAA     1P,3E23.16\n       1       1       1\n" + _fmt(1.0) + "\n",
     "ends inside"),
    ("       2       2       6       2KAA     1P,3E23.16\n       1       1       1\n      abc\n", "number"),
])
def test_bad_op4_is_one_clear_error(tmp_path, text, word):
    p = tmp_path / "bad.op4"
    p.write_text(text)
    with pytest.raises(InputError, match=word):
        read_op4(p, "--stiffness")


def test_truncated_binary_op4(tmp_path):
    p = _write_binary(tmp_path / "t.op4", _matrix())
    p.write_bytes(p.read_bytes()[:-30])
    with pytest.raises(InputError, match="truncated"):
        read_op4(p)
