"""Reading a user's own finite-element matrices and boundary-DOF lists.

Offers
------
read_matrix(path, what)     MatrixMarket ``.mtx``, NumPy ``.npy`` (dense), ``.npz`` (a
                            `scipy.sparse.save_npz` file, or `numpy.savez` with one array),
                            Nastran ``.op4`` (first matrix, text or binary, real;
                            `jitterlab.structure.op4`) -> scipy.sparse CSC
read_boundary(path)         text file of zero-based DOF indices (whitespace/comma separated,
                            ``#`` comments) -> int array
MAX_DOF, MAX_NONZEROS       bounds checked on the declared sizes, before anything is read

Every failure is an `InputError` naming the file and what was expected. Pickled arrays are never
loaded (``allow_pickle=False``), and the sizes a file declares (MatrixMarket and ``.npy``
headers, ``.npz`` members) are checked against the bounds and against the bytes actually present
before any array is allocated.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse as sp

from jitterlab.errors import InputError

__all__ = ["read_matrix", "read_boundary", "MAX_DOF", "MAX_NONZEROS"]

#: Largest model (rows = columns) accepted: a million DOFs is far beyond what a Craig-Bampton
#: reduction here is for, and it bounds a forged header before any work.
MAX_DOF = 1_000_000
#: Most stored entries (non-zeros of a sparse file, or rows x columns of a dense one): 5e7
#: float64 values are 400 MB.
MAX_NONZEROS = 50_000_000
#: Largest boundary-DOF file read [bytes].
MAX_BOUNDARY_BYTES = 16 << 20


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
            _check_mtx_header(p, what)
            A = _read_mtx(p, what)
        elif ext == ".npy":
            with open(p, "rb") as fh:
                _check_npy_header(fh, p.stat().st_size, p, what)
            A = np.load(p, allow_pickle=False)
        elif ext == ".npz":
            _check_npz_members(p, what)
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
        raise InputError(f"{what}: cannot read {p}: {str(exc)[:200]}") from None
    if not sp.issparse(A):
        A = np.asarray(A)
        if A.dtype == object or not np.issubdtype(A.dtype, np.number):
            raise InputError(f"{what}: {p}: expected a numeric matrix")
        if np.iscomplexobj(A):
            raise InputError(f"{what}: {p}: expected a real matrix")
        if A.ndim != 2:
            raise InputError(f"{what}: {p}: expected a 2-D matrix, got shape {A.shape}")
    if A.shape[0] != A.shape[1]:
        raise InputError(f"{what}: {p}: expected a square matrix, got shape {A.shape}")
    _check_dims(A.shape[0], A.shape[1], A.nnz if sp.issparse(A) else A.size, p, what)
    A = sp.csc_matrix(A, dtype=float)
    if A.nnz and not np.all(np.isfinite(A.data)):
        raise InputError(f"{what}: {p}: the matrix holds NaN or infinite entries")
    return A


def _read_mtx(p, what) -> sp.csc_matrix:
    """A MatrixMarket file read by jitterlab itself (coordinate or array; real, integer or
    pattern; general, symmetric or skew-symmetric), every index and count checked, so that a
    malformed body is an error naming the file, never a crash of a compiled reader."""
    text = p.read_text(encoding="ascii", errors="replace")
    lines = text.splitlines()
    banner = lines[0].split()
    layout, field, symmetry = banner[2].lower(), banner[3].lower(), banner[4].lower()
    if symmetry not in ("general", "symmetric", "skew-symmetric"):
        raise InputError(f"{what}: {p}: MatrixMarket symmetry {symmetry!r}; expected general, symmetric or "
                         "skew-symmetric")
    k = 1
    while k < len(lines) and (not lines[k].strip() or lines[k].lstrip().startswith("%")):
        k += 1
    if k >= len(lines):
        raise InputError(f"{what}: {p}: no MatrixMarket size line")
    try:
        size = [int(x) for x in lines[k].split()]
        body = np.array(" ".join(lines[k + 1:]).split(), dtype=float)
    except ValueError:
        raise InputError(f"{what}: {p}: expected numbers in the size line and the entries") from None
    if layout == "coordinate":
        if len(size) != 3:
            raise InputError(f"{what}: {p}: expected 'rows cols entries' on the size line")
        n, m, nnz = size
        per = 2 if field == "pattern" else 3
        if body.size != per * nnz:
            raise InputError(f"{what}: {p}: declares {nnz} entries but holds {body.size / per:g}")
        e = body.reshape(nnz, per)
        ij = e[:, :2]
        if not np.all(ij == np.round(ij)) or (nnz and (ij[:, 0].min() < 1 or ij[:, 0].max() > n
                                                        or ij[:, 1].min() < 1 or ij[:, 1].max() > m)):
            raise InputError(f"{what}: {p}: entry indices must be integers in 1..{n} (rows) and 1..{m} (columns)")
        i, j = ij[:, 0].astype(np.int64) - 1, ij[:, 1].astype(np.int64) - 1
        v = np.ones(nnz) if field == "pattern" else e[:, 2]
    elif layout == "array":
        if len(size) != 2:
            raise InputError(f"{what}: {p}: expected 'rows cols' on the size line of an array file")
        n, m = size
        if symmetry == "general":
            if body.size != n * m:
                raise InputError(f"{what}: {p}: declares {n} x {m} values but holds {body.size}")
            return sp.csc_matrix(body.reshape(m, n).T)
        if n != m:
            raise InputError(f"{what}: {p}: a symmetric array file must be square")
        rows, cols = np.tril_indices(n, 0 if symmetry == "symmetric" else -1)
        order = np.lexsort((rows, cols))  # column-major lower triangle
        if body.size != order.size:
            raise InputError(f"{what}: {p}: declares a {n} x {n} lower triangle but holds {body.size} values")
        i, j, v = rows[order], cols[order], body
    else:
        raise InputError(f"{what}: {p}: MatrixMarket layout {layout!r}; expected coordinate or array")
    if symmetry != "general":
        off = i != j
        sign = 1.0 if symmetry == "symmetric" else -1.0
        i, j, v = np.concatenate([i, j[off]]), np.concatenate([j, i[off]]), np.concatenate([v, sign * v[off]])
    return sp.coo_matrix((v, (i, j)), shape=(n, m)).tocsc()


def _check_dims(rows, cols, entries, p, what):
    if not (0 <= rows <= MAX_DOF and 0 <= cols <= MAX_DOF):
        raise InputError(f"{what}: {p}: declares a {rows} x {cols} matrix; at most {MAX_DOF:,} DOFs")
    if entries > MAX_NONZEROS:
        raise InputError(f"{what}: {p}: declares {entries:,} stored entries; at most {MAX_NONZEROS:,}")


def _check_mtx_header(p, what):
    """MatrixMarket banner and size line, checked before scipy allocates anything."""
    size = p.stat().st_size
    with open(p, "rb") as fh:
        banner = fh.readline(1024).decode("ascii", "replace").split()
        if len(banner) != 5 or banner[0].lower() != "%%matrixmarket" or banner[1].lower() != "matrix":
            raise InputError(f"{what}: {p}: expected a MatrixMarket banner '%%MatrixMarket matrix coordinate "
                             "real symmetric' (or general, or array)")
        layout, field = banner[2].lower(), banner[3].lower()
        if field not in ("real", "integer", "double", "pattern"):
            raise InputError(f"{what}: {p}: MatrixMarket field {field!r}; expected real or integer")
        for _ in range(100_000):
            line = fh.readline(1024)
            if not line:
                raise InputError(f"{what}: {p}: no size line after the comments")
            if not line.lstrip().startswith(b"%") and line.strip():
                break
        else:
            raise InputError(f"{what}: {p}: more than 100,000 comment lines")
        try:
            nums = [int(x) for x in line.split()]
        except ValueError:
            raise InputError(f"{what}: {p}: size line {line[:80]!r}: expected integers") from None
    want = 3 if layout == "coordinate" else 2
    if len(nums) != want or min(nums) < 0:
        raise InputError(f"{what}: {p}: size line {line[:80]!r}: expected {want} non-negative integers")
    rows, cols = nums[0], nums[1]
    entries = nums[2] if layout == "coordinate" else rows * cols
    _check_dims(rows, cols, entries, p, what)
    if entries * 2 > size:  # every entry takes at least two bytes of text ("1\n")
        raise InputError(f"{what}: {p}: the header declares {entries:,} entries but the file has only "
                         f"{size:,} bytes")


def _check_npy_header(fh, nbytes, p, what):
    fmt = np.lib.format
    try:
        version = fmt.read_magic(fh)
        shape, _fortran, dtype = (fmt.read_array_header_1_0(fh) if version == (1, 0)
                                  else fmt.read_array_header_2_0(fh))
    except ValueError as exc:
        raise InputError(f"{what}: {p}: not a NumPy array file ({str(exc)[:200]})") from None
    if dtype.hasobject:
        raise InputError(f"{what}: {p}: holds Python objects (a pickle); refused, expected a numeric matrix")
    if len(shape) != 2:
        raise InputError(f"{what}: {p}: expected a 2-D matrix, got shape {shape}")
    entries = int(np.prod(shape, dtype=object))
    _check_dims(shape[0], shape[1], entries, p, what)
    if entries * dtype.itemsize > nbytes:
        raise InputError(f"{what}: {p}: the header declares {shape} but the data is missing (file too short)")


def _check_npz_members(p, what):
    import zipfile

    try:
        with zipfile.ZipFile(p) as zf:
            infos = zf.infolist()
            if len(infos) > 16:
                raise InputError(f"{what}: {p}: {len(infos)} arrays; expected a sparse matrix or one array")
            for info in infos:
                if not info.filename.endswith(".npy"):
                    continue
                with zf.open(info) as fh:
                    if info.filename[:-4] in ("shape", "format", "indices", "indptr", "row", "col", "data"):
                        continue  # the parts of a save_npz file: checked once assembled
                    _check_npy_header(fh, info.file_size, p, what)
            total = sum(i.file_size for i in infos)
            if total > 8 * MAX_NONZEROS * 3:
                raise InputError(f"{what}: {p}: {total:,} bytes uncompressed; at most {24 * MAX_NONZEROS:,}")
    except zipfile.BadZipFile as exc:
        raise InputError(f"{what}: {p}: not an .npz archive ({exc})") from None


def _read_op4(p, what):
    from jitterlab.structure.op4 import read_op4

    return read_op4(p, what)[1]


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
    if p.stat().st_size > MAX_BOUNDARY_BYTES:
        raise InputError(f"--boundary: {p}: {p.stat().st_size:,} bytes; at most {MAX_BOUNDARY_BYTES:,}")
    out = []
    for lineno, line in enumerate(p.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        line = line.split("#", 1)[0].replace(",", " ")
        for tok in line.split():
            try:
                v = int(tok) if len(tok) <= 20 else None
            except ValueError:
                v = None
            if v is None or not 0 <= v < MAX_DOF:
                raise InputError(f"--boundary: {p} line {lineno}: expected zero-based integer DOF indices "
                                 f"0..{MAX_DOF - 1}, got {tok[:40]!r}")
            out.append(v)
    if not out:
        raise InputError(f"--boundary: {p}: no DOF indices found")
    return np.array(out, dtype=int)
