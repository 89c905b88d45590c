"""OP4 files with a known layout, written independently of the reader (for its tests and the fuzz suite).

Fixed-width text records and Fortran unformatted binary records as the OUTPUT4 description
gives them: dense columns, "bigmat" strings (``L IROW`` headers) and non-bigmat strings (one
``(L + 1) * 65536 + IROW`` word).
"""

from __future__ import annotations

import struct

import numpy as np


def fmt(x):
    return f"{x:23.16E}"


def write_text(path, a, layout="dense", name="KAA", ntype=2):
    n_rows, n_cols = a.shape
    lines = [f"{n_cols:8d}{(-n_rows if layout == 'bigmat' else n_rows):8d}{6:8d}{ntype:8d}{name:<8s}1P,3E23.16"]

    def values(v):
        for k in range(0, len(v), 3):
            lines.append("".join(fmt(x) for x in v[k:k + 3]))

    wper = 1 if ntype == 1 else 2
    for c in range(n_cols):
        nz = np.flatnonzero(a[:, c])
        if nz.size == 0:
            continue
        if layout == "dense":
            r0, r1 = nz[0], nz[-1]
            lines.append(f"{c + 1:8d}{r0 + 1:8d}{r1 - r0 + 1:8d}")
            values(a[r0:r1 + 1, c])
            continue
        strings = np.split(nz, np.flatnonzero(np.diff(nz) > 1) + 1)
        if layout == "bigmat":
            nw = sum(len(s) * wper + 2 for s in strings)
        else:
            nw = sum(len(s) * wper + 1 for s in strings)
        lines.append(f"{c + 1:8d}{0:8d}{nw:8d}")
        for s in strings:
            if layout == "bigmat":
                lines.append(f"{len(s) * wper + 1:8d}{s[0] + 1:8d}")
            else:
                lines.append(f"{(len(s) * wper + 1) * 65536 + s[0] + 1:d}")
            values(a[s, c])
    lines.append(f"{n_cols + 1:8d}{1:8d}{1:8d}")
    lines.append(fmt(1.0))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_binary(path, a, layout="dense", endian="<", name="MAA"):
    n_rows, n_cols = a.shape
    out = bytearray()

    def record(payload):
        out.extend(struct.pack(endian + "i", len(payload)) + payload + struct.pack(endian + "i", len(payload)))

    record(struct.pack(endian + "4i", n_cols, -n_rows if layout == "bigmat" else n_rows, 6, 2)
           + f"{name:<8s}".encode())
    for c in range(n_cols):
        nz = np.flatnonzero(a[:, c])
        if nz.size == 0:
            continue
        if layout == "dense":
            r0, r1 = nz[0], nz[-1]
            v = a[r0:r1 + 1, c]
            record(struct.pack(endian + "3i", c + 1, r0 + 1, 2 * v.size) + v.astype(endian + "f8").tobytes())
            continue
        body = bytearray()
        for s in np.split(nz, np.flatnonzero(np.diff(nz) > 1) + 1):
            body += struct.pack(endian + "2i", 2 * len(s) + 1, s[0] + 1) + a[s, c].astype(endian + "f8").tobytes()
        record(struct.pack(endian + "3i", c + 1, 0, len(body) // 4) + bytes(body))
    record(struct.pack(endian + "3i", n_cols + 1, 1, 2) + struct.pack(endian + "d", 1.0))
    path.write_bytes(bytes(out))
    return path
