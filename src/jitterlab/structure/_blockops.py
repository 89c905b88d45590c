"""Compiled kernels for the block eigensolver of `jitterlab.structure.craig_bampton`.

Offers
------
csr_times_block   ``Y = A X`` for a CSR matrix A and a column-major dense block X, into Y
lu_solve_block    ``X = A⁻¹ B`` for a block B from a sparse LU factor (SuperLU's L, U, permutations)

scipy's sparse-times-dense product for a block of p vectors allocates its result, copies a
column-major block to row-major first, and on a 2·10⁵-DOF mass matrix with 1.5 entries a row
took 8× the time of p single-vector products (benchmarks/RESULTS.md, Craig–Bampton third pass);
the block Lanczos applies the mass matrix four times a block, so this kernel writes into a buffer
that is reused and runs column by column.
"""

from __future__ import annotations

import numba

__all__ = ["csr_times_block", "lu_solve_block"]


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


@numba.njit(cache=True, nogil=True)
def lu_solve_block(Lp, Li, Lx, Up, Ui, Ux, perm_r, perm_c, B, X, Y):
    """Overwrite X (n, p) with A⁻¹ B from a sparse LU factor ``Pr A Pc = L U``.

    L (lower, diagonal first in each column) and U (upper, diagonal last) are CSC arrays with
    sorted row indices, as `scipy.sparse.linalg.splu` gives them after ``sort_indices``;
    ``(Pr b)[perm_r[k]] = b[k]`` and ``x[k] = z[perm_c[k]]``. Y (n, p) is row-major work space:
    each stored entry of the factors updates one row of Y, p contiguous numbers, so a block of
    right-hand sides costs one pass over the factors (SuperLU's own solve costs about one pass a
    vector on factors whose supernodes are too narrow for its level-3 BLAS calls to pay).
    """
    n, p = Y.shape
    for k in range(n):
        r = perm_r[k]
        for c in range(p):
            Y[r, c] = B[k, c]
    for j in range(n):
        q0, q1 = Lp[j], Lp[j + 1]
        d = Lx[q0]
        if d != 1.0:
            for c in range(p):
                Y[j, c] /= d
        for q in range(q0 + 1, q1):
            i = Li[q]
            a = Lx[q]
            for c in range(p):
                Y[i, c] -= a * Y[j, c]
    for j in range(n - 1, -1, -1):
        q0, q1 = Up[j], Up[j + 1]
        d = Ux[q1 - 1]
        for c in range(p):
            Y[j, c] /= d
        for q in range(q0, q1 - 1):
            i = Ui[q]
            a = Ux[q]
            for c in range(p):
                Y[i, c] -= a * Y[j, c]
    for k in range(n):
        s = perm_c[k]
        for c in range(p):
            X[k, c] = Y[s, c]
    return X
