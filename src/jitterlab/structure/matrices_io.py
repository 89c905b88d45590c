"""Reading a user's own finite-element matrices and boundary-DOF lists.

Offers
------
read_matrix(path, what)     MatrixMarket ``.mtx``, NumPy ``.npy`` (dense), ``.npz`` (a
                            `scipy.sparse.save_npz` file, or `numpy.savez` with one array),
                            Nastran ``.op4`` (first matrix; needs the optional ``nastran`` extra,
                            pyNastran) -> scipy.sparse CSC
read_boundary(path)         text file of zero-based DOF indices (whitespace/comma separated,
                            ``#`` comments) -> int array

Every failure is an `InputError` naming the file and what was expected.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sp

from jitterlab.errors import InputError

__all__ = ["read_matrix", "read_boundary"]


def read_matrix(path, what: str = "matrix") -> sp.csc_matrix:
    """Read a square matrix file into a CSC sparse matrix (format from the extension).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "k.npy"
    >>> np.save(p, np.eye(3))
    >>> read_matrix(p).shape
    (3, 3)
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{what}: file not found: {p}")
    ext = p.suffix.lower()
    try:
        if ext == ".mtx":
            A = scipy.io.mmread(str(p))
        elif ext == ".npy":
            A = np.load(p, allow_pickle=False)
        elif ext == ".npz":
            with np.load(p, allow_pickle=False) as z:
                keys = set(z.files)
                if {"data", "indices", "indptr", "shape", "format"} <= keys or {"row", "col", "data", "shape", "format"} <= keys:
                    A = sp.load_npz(p)
                elif len(z.files) == 1:
                    A = z[z.files[0]]
                else:
                    raise InputError(f"{what}: {p}: expected a scipy.sparse.save_npz file or an .npz holding one "
                                     f"array, found arrays {sorted(z.files)}")
        elif ext == ".op4":
            A = _read_op4(p, what)
        else:
            raise InputError(f"{what}: {p}: unknown format {ext!r}; expected .mtx, .npy, .npz or .op4")
    except InputError:
        raise
    except Exception as exc:  # a corrupt file: report it as the user's
        raise InputError(f"{what}: cannot read {p}: {exc}") from None
    if not sp.issparse(A):
        A = np.asarray(A)
        if A.dtype == object or not np.issubdtype(A.dtype, np.number):
            raise InputError(f"{what}: {p}: expected a numeric matrix")
        if np.iscomplexobj(A):
            raise InputError(f"{what}: {p}: expected a real matrix")
        if A.ndim != 2:
            raise InputError(f"{what}: {p}: expected a 2-D matrix, got shape {A.shape}")
    A = sp.csc_matrix(A, dtype=float)
    if A.shape[0] != A.shape[1]:
        raise InputError(f"{what}: {p}: expected a square matrix, got shape {A.shape}")
    return A


def _read_op4(p, what):
    try:
        from pyNastran.op4.op4 import read_op4
    except ImportError:
        raise InputError(f"{what}: {p}: reading Nastran OP4 needs the optional extra: pip install 'jitterlab[nastran]'") from None
    mats = read_op4(str(p))
    if not mats:
        raise InputError(f"{what}: {p}: no matrix found in the OP4 file")
    first = next(iter(mats.values()))
    return first[1] if isinstance(first, tuple) else getattr(first, "data", first)


def read_boundary(path) -> np.ndarray:
    """Zero-based boundary DOF indices from a text file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "b.txt"
    >>> _ = p.write_text("# interface\\n0, 1\\n5\\n")
    >>> read_boundary(p).tolist()
    [0, 1, 5]
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"--boundary: file not found: {p}")
    out = []
    for lineno, line in enumerate(p.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        line = line.split("#", 1)[0].replace(",", " ")
        for tok in line.split():
            try:
                v = int(tok)
            except ValueError:
                raise InputError(f"--boundary: {p} line {lineno}: expected zero-based integer DOF indices, got {tok!r}") from None
            out.append(v)
    if not out:
        raise InputError(f"--boundary: {p}: no DOF indices found")
    return np.array(out, dtype=int)
