"""Compiled kernels for the block eigensolver of `jitterlab.structure.craig_bampton`.

Offers
------
csr_times_block   ``Y = A X`` for a CSR matrix A and a column-major dense block X, into Y

scipy's sparse-times-dense product for a block of p vectors allocates its result, copies a
column-major block to row-major first, and on a 2·10⁵-DOF mass matrix with 1.5 entries a row
took 5× the time of p single-vector products; the block Lanczos applies the mass matrix four
times a block, so this kernel writes into a buffer that is reused and runs column by column.
"""

from __future__ import annotations

import numba

__all__ = ["csr_times_block"]


@numba.njit(cache=True, nogil=True)
def csr_times_block(indptr, indices, data, X, Y):
    """Overwrite Y (n, p) with A @ X for the CSR matrix (indptr, indices, data); X (m, p).

    Each entry is the sum over the row's stored entries in storage order, as scipy's
    ``A @ x`` sums it, one column of X at a time (column-major X and Y read and write
    contiguously).
    """
    n, p = Y.shape
    for j in range(p):
        for i in range(n):
            acc = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                acc += data[k] * X[indices[k], j]
            Y[i, j] = acc
    return Y
