"""A reader for Nastran OUTPUT4 (``.op4``) matrix files: text and binary, real matrices.

Written from the format's description (MSC Nastran DMAP Programmer's Guide, OUTPUT4) so that
reading a user's mass and stiffness matrices needs no extra dependency. Every size is checked
against the bytes actually in the file before anything is allocated.

Layout
------
A file holds one or more matrices, each a header and its non-zero columns, ended by a column
number past the last column.

Header: ``NCOL NROW NFORM NTYPE NAME [FORMAT]`` -- NTYPE 1/2 is real single/double precision
(3/4, complex, is refused); NROW < 0 marks the "bigmat" sparse layout.

Columns: ``ICOL IROW NW`` then data. Dense columns (IROW > 0) hold NW values from row IROW down
(text: NW values; binary: NW words, two per double when words are 4 bytes). Sparse columns
(IROW = 0) hold strings of consecutive rows: bigmat strings start with ``L IROW`` (L - 1 data
words follow), non-bigmat strings with one word ``IS = (L + 1) * 65536 + IROW`` (L data words).

Text files write integers in 8 columns (16 with a ``|I16`` header suffix) and values in the
header's Fortran format (``1P,5E16.9``: five per line, 16 characters each). Binary files are
Fortran unformatted records (a 4-byte length before and after each record), little- or
big-endian, with 4-byte integers.

Offers
------
read_op4(path, what)   the first matrix of the file -> (name, scipy.sparse.csc_matrix)
MAX_DIMENSION          the largest row or column count accepted
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from jitterlab.errors import InputError

__all__ = ["read_op4", "MAX_DIMENSION"]

#: Rows or columns beyond this are refused before reading (ten million DOFs is beyond any model
#: this package reduces; the bound keeps a forged header from sizing work).
MAX_DIMENSION = 10_000_000

_FORMAT_RE = re.compile(r"(?:1P,)?(\d+)[ED](\d+)(?:\.\d+)?", re.IGNORECASE)


def read_op4(path, what: str = "matrix") -> tuple[str, sp.csc_matrix]:
    """Read the first matrix of a text or binary OP4 file.

    Parameters
    ----------
    path : str or Path
    what : str
        Name for messages (the CLI option, e.g. ``"--mass"``).

    Returns
    -------
    name : str
        The matrix name (upper case, stripped).
    matrix : scipy.sparse.csc_matrix
        float64, shape (NROW, NCOL).

    Raises
    ------
    InputError
        Not an OP4 file, a complex matrix, sizes beyond `MAX_DIMENSION` or beyond the file, rows
        out of range, truncated records.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "k.op4"
    >>> _ = p.write_text("       2       2       6       2KAA     1P,5E16.9\\n"
    ...                  "       1       1       2\\n 2.000000000E+00-1.000000000E+00\\n"
    ...                  "       2       1       2\\n-1.000000000E+00 2.000000000E+00\\n"
    ...                  "       3       1       1\\n 1.000000000E+00\\n")
    >>> name, k = read_op4(p)
    >>> name, k.toarray().tolist()
    ('KAA', [[2.0, -1.0], [-1.0, 2.0]])
    """
    p = Path(path)
    data = p.read_bytes()
    if len(data) < 16:
        raise InputError(f"{what}: {p}: too short for an OP4 file ({len(data)} bytes)")
    head = struct.unpack("<i", data[:4])[0], struct.unpack(">i", data[:4])[0]
    if 24 in head:
        return _Binary(data, p, what, "<" if head[0] == 24 else ">").read()
    if min(data[:4]) == 0:
        raise InputError(f"{what}: {p}: binary OP4 with a first record of {head[0]} bytes; expected 24 "
                         "(4-byte integers)")
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise InputError(f"{what}: {p}: not an OP4 file (neither text nor a binary header)") from None
    return _Text(text, p, what).read()


def _dims(ncol, nrow, ntype, p, what):
    if ntype in (3, 4):
        raise InputError(f"{what}: {p}: complex matrix (OP4 type {ntype}); expected a real matrix (type 1 or 2)")
    if ntype not in (1, 2):
        raise InputError(f"{what}: {p}: OP4 type {ntype}; expected 1 or 2 (real single or double precision)")
    rows = abs(nrow)
    for n, nm in ((ncol, "columns"), (rows, "rows")):
        if not 1 <= n <= MAX_DIMENSION:
            raise InputError(f"{what}: {p}: header declares {n} {nm}; expected 1..{MAX_DIMENSION:,}")
    return ncol, rows


class _Collect:
    """COO triplets of the non-zero strings, with every index checked."""

    def __init__(self, rows, cols, p, what):
        self.rows, self.cols, self.p, self.what = rows, cols, p, what
        self.i, self.j, self.v = [], [], []

    def put(self, col, row0, values):
        n = len(values)
        if not (0 <= col < self.cols and 0 <= row0 and row0 + n <= self.rows):
            raise InputError(f"{self.what}: {self.p}: column {col + 1}: rows {row0 + 1}..{row0 + n} outside the "
                             f"declared {self.rows} x {self.cols} matrix")
        self.i.append(np.arange(row0, row0 + n))
        self.j.append(np.full(n, col))
        self.v.append(np.asarray(values, dtype=float))

    def matrix(self):
        if not self.v:
            return sp.csc_matrix((self.rows, self.cols))
        m = sp.coo_matrix((np.concatenate(self.v), (np.concatenate(self.i), np.concatenate(self.j))),
                          shape=(self.rows, self.cols))
        m.sum_duplicates()
        return m.tocsc()


class _Text:
    def __init__(self, text, p, what):
        self.lines = text.splitlines()
        self.k = 0
        self.p, self.what = p, what

    def _err(self, msg):
        return InputError(f"{self.what}: {self.p} line {self.k}: {msg}")

    def _line(self):
        if self.k >= len(self.lines):
            raise InputError(f"{self.what}: {self.p}: ends inside a matrix (after line {self.k})")
        self.k += 1
        return self.lines[self.k - 1]

    def _ints(self, line, n):
        out = []
        for a in range(n):
            field = line[a * self.iw:(a + 1) * self.iw]
            try:
                out.append(int(field))
            except ValueError:
                raise self._err(f"expected {n} integers of {self.iw} characters, got {line[:80]!r}") from None
        return out

    def _values(self, n):
        if n < 0 or n > (len(self.lines) - self.k) * self.perline:
            raise self._err(f"{n} values announced, more than the rest of the file holds")
        out = np.empty(n)
        got = 0
        while got < n:
            line = self._line().replace("D", "E").replace("d", "e")
            take = min(self.perline, n - got)
            for a in range(take):
                field = line[a * self.width:(a + 1) * self.width]
                try:
                    out[got + a] = float(field)
                except ValueError:
                    raise self._err(f"expected a number in characters {a * self.width + 1}.."
                                    f"{(a + 1) * self.width}, got {field!r}") from None
            got += take
        return out

    def read(self):
        header = self._line().rstrip()
        self.iw = 8
        if header.endswith("|I16"):
            header, self.iw = header[:-4], 16
        ncol, nrow, _form, ntype = self._ints(header, 4)
        _, rows = _dims(ncol, nrow, ntype, self.p, self.what)
        name = header[4 * self.iw:4 * self.iw + 8].strip().upper()
        m = _FORMAT_RE.search(header[4 * self.iw + 8:].strip() or "5E16")
        if m is None:
            raise self._err(f"cannot read the number format {header[4 * self.iw + 8:][:40]!r}")
        self.perline, self.width = int(m.group(1)), int(m.group(2))
        if not (1 <= self.perline <= 100 and 2 <= self.width <= 100):
            raise self._err(f"number format {m.group(0)!r} out of range")
        wper = 1 if ntype == 1 else 2
        out = _Collect(rows, ncol, self.p, self.what)
        while True:
            icol, irow, nw = self._ints(self._line(), 3)
            if icol > ncol:
                return name, out.matrix()
            if icol < 1:
                raise self._err(f"column number {icol}; expected 1..{ncol}")
            if irow > 0:  # dense column: nw values from row irow
                out.put(icol - 1, irow - 1, self._values(nw))
                continue
            left = nw
            while left > 0:  # sparse column: strings of consecutive rows
                if nrow < 0:
                    length, r = self._ints(self._line(), 2)
                    n_words, left = length - 1, left - (length + 1)
                else:
                    line = self._line()
                    try:
                        word = int(line)  # one integer, as wide as it needs
                    except ValueError:
                        raise self._err(f"expected a string header (L + 1) * 65536 + IROW, got {line[:80]!r}") from None
                    length, r = word >> 16, word & 0xFFFF
                    n_words, left = length - 1, left - length
                if n_words < 0:
                    raise self._err(f"string of {n_words} words")
                out.put(icol - 1, r - 1, self._values(max(n_words // wper, 0)))


class _Binary:
    def __init__(self, data, p, what, endian):
        self.data, self.p, self.what, self.e = data, p, what, endian
        self.pos = 0

    def _record(self):
        d, pos = self.data, self.pos
        if pos + 4 > len(d):
            raise InputError(f"{self.what}: {self.p}: ends inside a matrix (at byte {pos})")
        n = struct.unpack(self.e + "i", d[pos:pos + 4])[0]
        end = pos + 4 + n
        if n < 0 or end + 4 > len(d) or struct.unpack(self.e + "i", d[end:end + 4])[0] != n:
            raise InputError(f"{self.what}: {self.p}: corrupt or truncated record at byte {pos} "
                             f"(length {n}, file {len(d)} bytes)")
        self.pos = end + 4
        return d[pos + 4:end]

    def read(self):
        rec = self._record()
        ncol, nrow, _form, ntype = struct.unpack(self.e + "4i", rec[:16])
        name = rec[16:24].decode("ascii", "replace").strip().upper()
        _, rows = _dims(ncol, nrow, ntype, self.p, self.what)
        fmt, size = (self.e + "f", 4) if ntype == 1 else (self.e + "d", 8)
        wper = 1 if ntype == 1 else 2
        out = _Collect(rows, ncol, self.p, self.what)
        while True:
            rec = self._record()
            if len(rec) < 12:
                raise InputError(f"{self.what}: {self.p}: column record of {len(rec)} bytes at byte {self.pos}")
            icol, irow, nw = struct.unpack(self.e + "3i", rec[:12])
            if icol > ncol:
                return name, out.matrix()
            if icol < 1 or nw < 0 or 12 + 4 * nw > len(rec):
                raise InputError(f"{self.what}: {self.p}: column {icol}: {nw} words in a record of {len(rec)} "
                                 "bytes")
            body = rec[12:12 + 4 * nw]
            if irow > 0:
                out.put(icol - 1, irow - 1, np.frombuffer(body, dtype=fmt, count=(4 * nw) // size))
                continue
            at = 0
            while at < len(body):
                if nrow < 0:
                    length, r = struct.unpack(self.e + "2i", body[at:at + 8])
                    at, n_words = at + 8, length - 1
                else:
                    word = struct.unpack(self.e + "i", body[at:at + 4])[0]
                    length, r = word >> 16, word & 0xFFFF
                    at, n_words = at + 4, length - 1
                n_vals = max(n_words // wper, 0)
                if n_words < 0 or at + n_vals * size > len(body):
                    raise InputError(f"{self.what}: {self.p}: column {icol}: a string of {n_words} words runs "
                                     "past its record")
                out.put(icol - 1, r - 1, np.frombuffer(body[at:at + n_vals * size], dtype=fmt))
                at += n_vals * size
