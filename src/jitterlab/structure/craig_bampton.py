"""Craig–Bampton reduction (paper Eq. 1) with sparse block shift-invert Lanczos; Guyan as N = 0.

The component's DOFs split into boundary b and interior i. The reduction basis is

    x = [x_b; x_i] = T [x_b; q],    T = [[I, 0], [Ψ, Φ]],    Ψ = −K_ii⁻¹ K_ib,

with Ψ the static constraint modes and Φ the N lowest fixed-interface normal modes
(K_ii Φ = M_ii Φ Ω², ΦᵀM_iiΦ = I). K_ii is factorised once (sparse LU); the same factor gives Ψ
and drives a block shift-invert Lanczos at σ = 0 (`block_lanczos_modes`: blocked solves and
matrix–matrix re-orthogonalisation; ARPACK's ``eigsh`` as the fallback and on request), so
models of 10⁵–10⁶ DOFs reduce in seconds to a minute. For the block method the factor's L and U
are applied by a compiled kernel, one pass over them a block, and the mass matrix by another
(`jitterlab.structure._blockops`); its large arrays live in reused, column-major buffers. The reduced stiffness is block-diagonal, ``K_r = diag(K_bb + K_bi Ψ, Ω²)``.

Offers
------
CraigBamptonModel     reduced K, M, the basis blocks (`basis`, `reduce` for other matrices such
                      as damping), fixed-interface frequencies, checks
craig_bampton         reduce sparse or dense K, M for a boundary set and N modes
block_lanczos_modes   the k lowest modes of K x = λ M x from a factor of K (block shift-invert Lanczos)
validate_matrices     the input checks (size, symmetry, definiteness, boundary indices)
free_frequencies_hz   eigen-frequencies of a (small, dense) K, M pair, ascending, ≥ 0

References
----------
- R. R. Craig, M. C. C. Bampton, "Coupling of substructures for dynamic analyses", AIAA J.
  6(7) 1968 1313–1319 (the paper's Ref. 12).
- R. J. Guyan, "Reduction of stiffness and mass matrices", AIAA J. 3(2) 1965 380.
- R. B. Lehoucq, D. C. Sorensen, C. Yang, *ARPACK Users' Guide*, SIAM 1998, §3.2 (shift-invert).
- R. G. Grimes, J. G. Lewis, H. D. Simon, SIAM J. Matrix Anal. Appl. 15(1) 1994 228–272
  (shifted block Lanczos for structural eigenproblems).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import threading

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg.blas import dgemm as _dgemm, dtrsm as _dtrsm

from jitterlab.errors import InputError

__all__ = ["CraigBamptonModel", "craig_bampton", "validate_matrices", "free_frequencies_hz",
           "block_lanczos_modes"]

_DENSE_LIMIT = 600  # interior size below which dense LAPACK eigh is used (exact, robust)
#: Interior size from which ``eigensolver="auto"`` uses the block Lanczos instead of ARPACK.
BLOCK_LANCZOS_ABOVE = 50_000


@dataclasses.dataclass(frozen=True)
class CraigBamptonModel:
    """A Craig–Bampton-reduced component.

    Attributes
    ----------
    boundary : ndarray (nb,) int
        Boundary DOF indices in the original model, in the order of the reduced coordinates.
    interior : ndarray (ni,) int
        Interior DOF indices, in the row order of `psi` and `phi`.
    K, M : ndarray (nb+N, nb+N)
        Reduced stiffness and mass, coordinates ``[x_b; q]``.
    psi : ndarray (ni, nb)
        Constraint modes (interior response to unit boundary displacements).
    phi : ndarray (ni, N)
        Mass-normalised fixed-interface modes.
    fixed_interface_frequencies_hz : ndarray (N,)
    orthogonality_error : float
        max |ΦᵀM_iiΦ − I|, the M-orthonormality check of the normal modes.
    n_dof : int
        Size of the original model.
    """

    boundary: np.ndarray
    interior: np.ndarray
    K: np.ndarray
    M: np.ndarray
    psi: np.ndarray
    phi: np.ndarray
    fixed_interface_frequencies_hz: np.ndarray
    orthogonality_error: float
    n_dof: int

    @property
    def n_boundary(self) -> int:
        return len(self.boundary)

    @property
    def n_modes(self) -> int:
        return self.phi.shape[1]

    def recovery(self, dofs) -> np.ndarray:
        """Rows of the basis T for original DOF indices `dofs`: x[dofs] = T[dofs] @ [x_b; q]."""
        dofs = np.atleast_1d(np.asarray(dofs, dtype=int))
        pos_b = {int(d): k for k, d in enumerate(self.boundary)}
        pos_i = np.full(self.n_dof, -1)
        pos_i[self.interior] = np.arange(len(self.interior))
        out = np.zeros((len(dofs), self.n_boundary + self.n_modes))
        for r, d in enumerate(dofs):
            if int(d) in pos_b:
                out[r, pos_b[int(d)]] = 1.0
            else:
                k = pos_i[d]
                out[r, :self.n_boundary] = self.psi[k]
                out[r, self.n_boundary:] = self.phi[k]
        return out

    def basis(self) -> np.ndarray:
        """The reduction basis T (n_dof, nb + N) in the original DOF order: ``x = T [x_b; q]``."""
        T = np.zeros((self.n_dof, self.n_boundary + self.n_modes))
        T[self.boundary, np.arange(self.n_boundary)] = 1.0
        T[self.interior, :self.n_boundary] = self.psi
        T[self.interior, self.n_boundary:] = self.phi
        return T

    def reduce(self, A) -> np.ndarray:
        """Project a matrix of the original model onto the basis: ``Tᵀ A T`` (e.g. damping C).

        Examples
        --------
        >>> K = np.array([[1., -1, 0], [-1, 2, -1], [0, -1, 1]])
        >>> cb = craig_bampton(K, np.eye(3), [0], 2)
        >>> bool(np.allclose(cb.reduce(K), cb.K) and np.allclose(cb.reduce(np.eye(3)), cb.M))
        True
        """
        T = self.basis()
        out = T.T @ (A @ T)
        out = np.asarray(out)
        return 0.5 * (out + out.T)

    def free_frequencies_hz(self) -> np.ndarray:
        """Frequencies of the reduced model with the boundary free (rigid-body modes ≈ 0), ascending."""
        return free_frequencies_hz(self.K, self.M)


def free_frequencies_hz(K, M) -> np.ndarray:
    """Natural frequencies [Hz] of a dense symmetric pair (K, M), ascending; tiny negatives -> 0.

    Examples
    --------
    >>> free_frequencies_hz(np.diag([0.0, (2 * np.pi) ** 2]), np.eye(2)).round(12)
    array([0., 1.])
    """
    lam = scipy.linalg.eigh(np.asarray(K, dtype=float), np.asarray(M, dtype=float), eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)


def _as_sparse(A, name):
    if sp.issparse(A):
        A = A.tocsc().astype(float)
    else:
        A = np.asarray(A, dtype=float)
        if A.ndim != 2:
            raise InputError(f"{name}: expected a 2-D matrix, got shape {A.shape}")
        A = sp.csc_matrix(A)
    if A.shape[0] != A.shape[1]:
        raise InputError(f"{name}: expected a square matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A.data)):
        raise InputError(f"{name}: contains NaN or infinite entries")
    return A


def validate_matrices(K, M, boundary, names=("stiffness", "mass", "boundary")):
    """Check K and M (square, same size, symmetric, non-negative diagonals; for n ≤ 400 also
    no negative eigenvalue) and the boundary indices (integers, in range, unique). For larger
    models `craig_bampton` catches indefiniteness through negative fixed-interface eigenvalues,
    non-positive modal masses and a reduced mass matrix that is not positive definite.

    Returns
    -------
    K, M : scipy.sparse.csc_matrix
    boundary : ndarray int

    Raises
    ------
    InputError
        Naming the matrix or the index and what was expected.
    """
    kn, mn, bn = names
    K = _as_sparse(K, kn)
    M = _as_sparse(M, mn)
    if K.shape != M.shape:
        raise InputError(f"{kn}: expected the same size as {mn} {M.shape}, got {K.shape}")
    n = K.shape[0]
    for A, nm in ((K, kn), (M, mn)):
        scale = abs(A).max() if A.nnz else 0.0
        if scale == 0.0:
            raise InputError(f"{nm}: matrix is all zero")
        asym = abs(A - A.T).max() if A.nnz else 0.0
        if asym > 1e-9 * scale:
            raise InputError(f"{nm}: not symmetric (max |A - Aᵀ| = {asym:.3g}, {asym / scale:.1e} of max |A|)")
    dK, dM = K.diagonal(), M.diagonal()
    if np.any(dM < 0):
        raise InputError(f"{mn}: indefinite (negative diagonal entry at DOF {int(np.argmin(dM))})")
    if np.any(dK < 0):
        raise InputError(f"{kn}: indefinite (negative diagonal entry at DOF {int(np.argmin(dK))})")
    if n <= 400:  # dense check for small models; larger ones are caught by the reduction's own checks
        for A, nm in ((K, kn), (M, mn)):
            lo = np.linalg.eigvalsh(A.toarray())[0]
            hi = abs(A).max() * n
            if lo < -1e-9 * hi:
                raise InputError(f"{nm}: indefinite (smallest eigenvalue {lo:.3g} < 0); expected a "
                                 "positive (semi-)definite matrix")
    b = np.asarray(boundary)
    integral = b.size == 0 or np.issubdtype(b.dtype, np.integer) or (
        np.issubdtype(b.dtype, np.floating) and np.all(np.mod(b, 1) == 0))
    if b.ndim != 1 or not integral:
        raise InputError(f"{bn}: expected a list of zero-based integer DOF indices")
    b = b.astype(int)
    if b.size == 0:
        raise InputError(f"{bn}: expected at least one boundary DOF index")
    bad = b[(b < 0) | (b >= n)]
    if bad.size:
        raise InputError(f"{bn}: index {int(bad[0])} out of range 0..{n - 1}")
    u, c = np.unique(b, return_counts=True)
    if np.any(c > 1):
        raise InputError(f"{bn}: index {int(u[c > 1][0])} repeated")
    if len(b) >= n:
        raise InputError(f"{bn}: every DOF is a boundary DOF; nothing left to reduce")
    return K, M, b


def _factor(Kii):
    try:
        # K_ii is symmetric positive definite for a component without mechanisms: symmetric
        # ordering (minimum degree on A + Aᵀ) and diagonal pivots cut the fill by about a third
        lu = spla.splu(Kii.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
    except RuntimeError:
        raise InputError("interior stiffness K_ii is singular: the boundary DOFs do not restrain a "
                         "mechanism or rigid-body motion of the interior") from None
    d = np.abs(lu.U.diagonal())
    if d.min() <= 1e-12 * d.max():
        raise InputError("interior stiffness K_ii is numerically singular (pivot ratio "
                         f"{d.min() / d.max():.1e}): the structure has a mechanism not restrained by the boundary")
    return lu


def _arpack_modes(Kii, Mii, lu, k):
    """The k lowest modes by ARPACK's shift-invert Lanczos at σ = 0 (mode 3), ascending."""
    op = spla.LinearOperator(Kii.shape, matvec=lu.solve, dtype=float)
    # a fixed start vector: ARPACK's default is random, which makes two identical runs
    # differ in the last digits (and near-degenerate modes swap places)
    v0 = np.random.default_rng(0).standard_normal(Kii.shape[0])
    lam, phi = spla.eigsh(Kii, k=k, M=Mii, sigma=0.0, which="LM", OPinv=op, v0=v0)
    order = np.argsort(lam)
    return lam[order], phi[:, order]


@contextlib.contextmanager
def _block_memory():
    """Memory settings for a big model's reduction: large, short-lived arrays (restored on exit).

    Used around the block eigensolver and, in `craig_bampton`, around the whole reduction that
    takes it; nested or concurrent uses share one setting (the outermost sets and restores it).
    Measured on the 2-core virtual machines this project runs on (2·10⁵ DOFs, 24 vectors;
    benchmarks/RESULTS.md, Craig–Bampton third pass):

    - glibc serves each allocation above its mmap threshold (at most 32 MiB) with fresh pages
      from the kernel and unmaps them when freed. SuperLU's solve allocates an n × p work array
      on every call (40 MB), and such faults on memory new to the guest cost ≈30 µs each:
      0.3–0.5 s a solve. Inside the context the heap is neither mapped per block
      (``M_MMAP_MAX = 0``) nor trimmed (``M_TRIM_THRESHOLD``), so the same pages serve every
      block. On exit ``malloc_trim(0)`` returns the free heap to the kernel and glibc is left
      where its own dynamic rule ends in a process that frees large arrays: 65 536 maps, mmap
      threshold 32 MiB (the rule's ceiling), trim threshold twice that (setting either fixes
      them; the rule would not adjust them any more). Not glibc: nothing changes.
    - numpy's transparent huge-page requests (`jitterlab.memory`, which the CLI turns off for the
      whole command) are off inside the context for a library caller too: writing the 800 MB
      Krylov basis took 1.2–6.6 s with them against 0.8–1.0 s in 4 KiB pages.
    """
    with _MEMORY_LOCK:
        _MEMORY_STATE["depth"] += 1
        if _MEMORY_STATE["depth"] == 1:
            _MEMORY_STATE["restore"] = _set_block_memory()
    try:
        yield
    finally:
        with _MEMORY_LOCK:
            _MEMORY_STATE["depth"] -= 1
            if _MEMORY_STATE["depth"] == 0:
                _MEMORY_STATE.pop("restore")()


_MEMORY_LOCK = threading.Lock()
_MEMORY_STATE = {"depth": 0}  # nested or concurrent uses: the outermost sets and restores


def _set_block_memory():
    """Apply `_block_memory`'s settings; return the function that restores them."""
    from jitterlab.memory import numpy_huge_pages

    huge = numpy_huge_pages(False)
    try:
        libc = ctypes.CDLL(None)
        mallopt, malloc_trim = libc.mallopt, libc.malloc_trim
    except (OSError, AttributeError):  # not glibc
        mallopt = malloc_trim = None
    m_trim_threshold, m_mmap_threshold, m_mmap_max = -1, -3, -4
    if mallopt is not None:
        mallopt(m_mmap_max, 0)
        mallopt(m_trim_threshold, 1 << 30)

    def restore():
        if mallopt is not None:
            malloc_trim(0)
            mallopt(m_mmap_max, 65536)
            mallopt(m_mmap_threshold, 32 << 20)
            mallopt(m_trim_threshold, 64 << 20)
        if huge is not None:
            numpy_huge_pages(huge)

    return restore


class _MassProduct:
    """``M @ X`` for a column-major block X, into a given column-major buffer (no allocation)."""

    def __init__(self, M):
        from jitterlab.structure._blockops import csr_times_block

        M = sp.csr_matrix(M)
        M.sort_indices()
        self._args = (M.indptr, M.indices, np.ascontiguousarray(M.data, dtype=float))
        self._kernel = csr_times_block

    def __call__(self, X, out):
        return self._kernel(*self._args, X, out)


class _BlockLUSolve:
    """``solve(B) -> K⁻¹ B`` for a column-major block B, from SuperLU's factor of K (compiled).

    The factor's L and U are taken out of `scipy.sparse.linalg.SuperLU` once (CSC, sorted) and
    applied by `jitterlab.structure._blockops.lu_solve_block`, which passes over the factors once
    a block: on the 2·10⁵-DOF wing 2.5–4× faster than SuperLU's own multi-right-hand-side solve
    (whose supernodes are too narrow there for its BLAS calls to pay), equal to it to ~1e-14
    (benchmarks/RESULTS.md, Craig–Bampton third pass).
    The returned block is a buffer that the next call overwrites.
    """

    def __init__(self, lu, n):
        from jitterlab.structure._blockops import lu_solve_block

        L, U = lu.L.tocsc(), lu.U.tocsc()
        L.sort_indices()
        U.sort_indices()
        idx = np.arange(n)
        if not (np.array_equal(L.indices[L.indptr[:-1]], idx) and np.array_equal(U.indices[U.indptr[1:] - 1], idx)):
            raise ValueError("factor without a stored diagonal")  # not from splu: use lu.solve
        self._args = (L.indptr, L.indices, L.data, U.indptr, U.indices, U.data,
                      np.asarray(lu.perm_r), np.asarray(lu.perm_c))
        self._kernel = lu_solve_block
        self._n = n
        self._p = -1

    def __call__(self, B):
        p = B.shape[1]
        if p != self._p:
            self._p, self._X, self._Y = p, np.empty((p, self._n)).T, np.empty((self._n, p))
        return self._kernel(*self._args, np.asfortranarray(B, dtype=float), self._X, self._Y)


def _m_orthonormalize(W, MW, mdot, V, m, local, spare):
    """M-orthonormalise the block W against the M-orthonormal columns V[:, :m] and in itself.

    First against the last `local` columns (in exact arithmetic the operator couples a block
    only to its two neighbours, so this removes almost all of W there), then one classical
    Gram–Schmidt pass against all of V for what rounding left (full re-orthogonalisation),
    repeated where a column lost more than half of its M-norm in that pass (the
    Daniel–Gragg–Kaufman–Stewart criterion: "twice is enough"); then the block's own Gram
    matrix is diagonalised (columns of M-norm below 1e-10 of the largest are dropped as
    already spanned) and one Cholesky pass restores orthonormality to round-off.

    Everything n-sized is column-major and preallocated: W (the block) and MW (``M @ W``, made
    by ``mdot(X, out)``) are overwritten, `spare` (same shape) receives the result, and each
    product with V is one level-3 BLAS call (``dgemm``, ``dtrsm``) that updates its output in
    place. On 2·10⁵ DOFs, fresh n × p temporaries (page faults) and element-wise arithmetic
    between row- and column-major blocks had taken longer than the products themselves.

    Returns ``(Wn, H, R)`` with ``W = V[:, :m] H + Wn R``, ``Wnᵀ M Wn = I``, ``V[:, :m]ᵀ M Wn ≈ 0``;
    ``Wn`` is a view of the first columns of `spare`.
    """
    H = np.zeros((m, W.shape[1]))
    if m:
        lo = max(0, m - local)
        VL = V[:, lo:m]
        h = _dgemm(1.0, VL, MW, trans_a=1)
        W = _dgemm(-1.0, VL, h, 1.0, W, overwrite_c=1)
        H[lo:m] += h
        MW = mdot(W, MW)
        before = np.einsum("ij,ij->j", W, MW)
        Vm = V[:, :m]
        for _ in range(2):
            h = _dgemm(1.0, Vm, MW, trans_a=1)
            W = _dgemm(-1.0, Vm, h, 1.0, W, overwrite_c=1)
            H += h
            MW = mdot(W, MW)
            after = np.einsum("ij,ij->j", W, MW)
            if np.all(after > 0.25 * before):  # squared norms: kept more than half the M-norm
                break
            before = after
    G = _dgemm(1.0, W, MW, trans_a=1)
    g, U = np.linalg.eigh(0.5 * (G + G.T))
    keep = g > 1e-20 * max(g[-1], 0.0)
    g, U = g[keep], U[:, keep]
    s = np.sqrt(g)
    r = len(s)
    Us = np.asfortranarray(U / s)
    Wn = _dgemm(1.0, W, Us, 0.0, spare[:, :r], overwrite_c=1)
    MWn = _dgemm(1.0, MW, Us, 0.0, W[:, :r], overwrite_c=1)   # W is no longer needed
    R = s[:, None] * U.T
    G = _dgemm(1.0, Wn, MWn, trans_a=1)
    C = np.linalg.cholesky(0.5 * (G + G.T))
    Wn = _dtrsm(1.0, C, Wn, side=1, lower=1, trans_a=1, overwrite_b=1)  # Wn C⁻ᵀ
    return Wn, H, C.T @ R


def block_lanczos_modes(Mii, solve, k, *, block: int = 24, tol: float = 1e-12, max_dim: int | None = None,
                        seed: int = 0):
    """The k lowest eigenpairs of K x = λ M x by block shift-invert Lanczos at σ = 0.

    The Krylov space of the operator K⁻¹M is built a block of `block` vectors at a time (one
    multi-right-hand-side solve with the factor of K), kept M-orthonormal by full
    re-orthogonalisation, and never restarted; the Ritz values θ of the projected operator
    T = Vᵀ M K⁻¹ M V give λ = 1/θ. A Ritz pair (θ, y = V s) has the operator residual
    ``‖K⁻¹M y − θ y‖_M = ‖R s_last‖`` (R: the last block's coupling to the next one), so
    convergence is known without extra solves; it stops when every one of the k wanted pairs
    has a residual below ``tol·θ``. Compared with ARPACK (one vector per solve, implicit
    restarts, level-2 BLAS on the basis), the basis work is matrix–matrix products and the
    solves are blocked, which is what dominates for 10⁵–10⁶ DOFs.

    Parameters
    ----------
    Mii : sparse (n, n)
        Mass matrix (positive definite on the range of K⁻¹M).
    solve : callable
        ``solve(B) -> K⁻¹ B`` for a dense (n, p) block (column-major); the result may be a
        buffer that the next call overwrites (each block is used up before the next solve).
    k : int
        Number of lowest modes.
    block : int
        Block size (vectors per step).
    tol : float
        Relative residual bound on the shift-inverted problem.
    max_dim : int, optional
        Basis size bound (default ``min(n, max(12 k, 10 block))``); the memory is n·max_dim·8 bytes.
    seed : int
        Seed of the start block (fixed: two runs give the same modes to the last digit).

    Returns
    -------
    (lam, phi) : ndarray (k,), ndarray (n, k), ascending; or None if the basis bound was reached
    (or the Krylov space became invariant) before convergence.

    References
    ----------
    R. G. Grimes, J. G. Lewis, H. D. Simon, "A shifted block Lanczos algorithm for solving
    sparse symmetric generalized eigenproblems", SIAM J. Matrix Anal. Appl. 15(1) 1994 228–272.
    """
    with _block_memory():
        return _block_lanczos(Mii, solve, k, block, tol, max_dim, seed)


def _block_lanczos(Mii, solve, k, block, tol, max_dim, seed):
    n = Mii.shape[0]
    M = Mii.tocsr()
    mdot = _MassProduct(M)
    block = int(min(block, max(1, n // 4)))
    max_dim = int(min(n, max_dim if max_dim is not None else max(12 * k, 10 * block)))
    rng = np.random.default_rng(seed)
    # three column-major n × block work arrays, reused for every block: the operator's input
    # M V_j, M W in the orthogonalisation, and the new block
    A, B, C = (np.empty((block, n)).T for _ in range(3))
    X = np.asfortranarray(solve(np.asfortranarray(M @ rng.standard_normal((n, block)))))  # in range(K⁻¹M)
    V = np.empty((max_dim, n)).T                     # column-major: V[:, :m] is contiguous
    T = np.zeros((max_dim + block, max_dim))
    W, _, _ = _m_orthonormalize(X, mdot(X, B), mdot, V, 0, 0, C)
    m = W.shape[1]
    V[:, :m] = W
    start = 0
    while True:
        MV = mdot(V[:, start:m], A[:, :m - start])
        Wraw = np.asfortranarray(solve(MV))
        W, H, R = _m_orthonormalize(Wraw, mdot(Wraw, B[:, :m - start]), mdot, V, m, 2 * block,
                                    C[:, :m - start])
        r = W.shape[1]
        T[:m, start:m] = H
        T[m:m + r, start:m] = R
        Ts = T[:m, :m]
        theta, S = np.linalg.eigh(0.5 * (Ts + Ts.T))
        theta, S = theta[::-1], S[:, ::-1]
        if m >= k and theta[k - 1] > 0:
            res = np.linalg.norm(R @ S[start:m, :k], axis=0)
            if np.all(res <= tol * theta[:k]):
                lam = 1.0 / theta[:k]
                return lam, V[:, :m] @ S[:, :k]
        if r == 0 or m + r > max_dim:
            return None
        V[:, m:m + r] = W
        start, m = m, m + r


def _sparse_eigensolver(n: int, eigensolver: str) -> str:
    """The sparse eigensolver `craig_bampton` uses for `n` interior DOFs: ``"auto"`` resolved."""
    if eigensolver == "auto":
        return "block" if n >= BLOCK_LANCZOS_ABOVE else "arpack"
    return eigensolver


def _lowest_modes(Kii, Mii, lu, k, eigensolver):
    if _sparse_eigensolver(Kii.shape[0], eigensolver) == "block":
        try:
            solve = _BlockLUSolve(lu, Kii.shape[0])
        except ValueError:
            solve = lu.solve
        out = block_lanczos_modes(Mii, solve, k)
        if out is not None:
            return out
    return _arpack_modes(Kii, Mii, lu, k)


def craig_bampton(K, M, boundary, n_modes: int, *, check: bool = True,
                  massless_boundary: bool = False, eigensolver: str = "auto") -> CraigBamptonModel:
    """Craig–Bampton reduction of (K, M) keeping `boundary` and `n_modes` fixed-interface modes.

    Parameters
    ----------
    K, M : array_like or scipy.sparse (n, n)
        Stiffness and mass, symmetric; M positive definite on the interior.
    boundary : array_like int (nb,)
        Zero-based boundary DOF indices (kept physical, in this order).
    n_modes : int
        Number N of fixed-interface normal modes; 0 gives the Guyan reduction.
    check : bool
        Run `validate_matrices` (skip only for matrices already checked).
    massless_boundary : bool
        The boundary node carries no mass of its own and meets the interior only through
        springs (a hinge or bushing at the interface): the reduced mass is then positive
        *semi*-definite (boundary motion against a still interior has no kinetic energy), so
        only that is required here; the mass of whatever the boundary is attached to makes the
        coupled system's mass definite.
    eigensolver : {"auto", "block", "arpack"}
        Sparse eigensolver for models above the dense limit: ``"block"`` is the block
        shift-invert Lanczos of `block_lanczos_modes` (falls back to ARPACK if it does not
        converge within its basis bound), ``"arpack"`` is ARPACK's shift-invert Lanczos
        (``scipy.sparse.linalg.eigsh``); both use the same factor of K_ii and agree to ~1e-12.
        ``"auto"`` (default) takes the block method from `BLOCK_LANCZOS_ABOVE` interior DOFs,
        where it is faster (≈3x at 2·10⁵ DOFs; no faster at 2·10⁴, see benchmarks/RESULTS.md),
        and ARPACK below, so that the small models of the built-in scenarios keep their modes
        to the last digit.

    Returns
    -------
    CraigBamptonModel

    Raises
    ------
    InputError
        Bad matrices or indices (see `validate_matrices`), a mechanism (singular K_ii), or more
        modes than interior DOFs.

    References
    ----------
    Craig & Bampton (1968); paper Eq. (1).

    Examples
    --------
    A free-free 3-spring chain of unit masses; boundary = DOF 0. The reduced model keeps the
    rigid-body mode (0 Hz) and, with all interior modes, the full model's frequencies:

    >>> K = np.array([[1., -1, 0, 0], [-1, 2, -1, 0], [0, -1, 2, -1], [0, 0, -1, 1]])
    >>> cb = craig_bampton(K, np.eye(4), [0], 3)
    >>> np.allclose(cb.free_frequencies_hz(), free_frequencies_hz(K, np.eye(4)))
    True
    >>> bool(cb.free_frequencies_hz()[0] < 1e-6)     # rigid-body mode, √(round-off) Hz
    True
    """
    if isinstance(n_modes, bool) or int(n_modes) != n_modes or n_modes < 0:
        raise InputError(f"modes: expected an integer >= 0, got {n_modes!r}")
    n_modes = int(n_modes)
    if eigensolver not in ("auto", "block", "arpack"):
        raise InputError(f"eigensolver: expected 'auto', 'block' or 'arpack', got {eigensolver!r}")
    if check:
        K, M, b = validate_matrices(K, M, boundary)
    else:
        K, M, b = sp.csc_matrix(K), sp.csc_matrix(M), np.asarray(boundary, dtype=int)
    n = K.shape[0]
    mask = np.ones(n, bool)
    mask[b] = False
    i = np.flatnonzero(mask)
    ni = len(i)
    if n_modes > ni:
        raise InputError(f"modes: expected at most {ni} (the number of interior DOFs), got {n_modes}")
    Kc, Mc = K.tocsc(), M.tocsc()
    Kii = Kc[i][:, i]
    Kib = Kc[i][:, b]
    Mii = Mc[i][:, i]
    Mib = Mc[i][:, b]
    Kbb = Kc[b][:, b].toarray()
    Mbb = Mc[b][:, b].toarray()
    # the large, short-lived arrays of a big model's reduction: see `_block_memory`
    sparse_block = 0 < n_modes < ni - 1 and ni > _DENSE_LIMIT and _sparse_eigensolver(ni, eigensolver) == "block"
    with _block_memory() if sparse_block else contextlib.nullcontext():
        lu = _factor(Kii)
        psi = -lu.solve(np.asarray(Kib.toarray()))
        if n_modes == 0:
            phi = np.zeros((ni, 0))
            lam = np.zeros(0)
        elif ni <= _DENSE_LIMIT or n_modes >= ni - 1:
            try:
                lam, phi = scipy.linalg.eigh(Kii.toarray(), Mii.toarray(), subset_by_index=[0, n_modes - 1])
            except np.linalg.LinAlgError:
                raise InputError("mass matrix is indefinite (or singular) on the interior DOFs; expected a "
                                 "positive definite interior mass matrix") from None
        else:
            lam, phi = _lowest_modes(Kii, Mii, lu, n_modes, eigensolver)
        if np.any(lam < 0):
            raise InputError(f"fixed-interface eigenvalue {lam.min():.3g} < 0: stiffness or mass matrix is indefinite")
        if n_modes:
            MPhi = Mii @ phi
            norms = np.einsum("ij,ij->j", phi, MPhi)
            if np.any(norms <= 0):
                raise InputError("mass matrix is indefinite on the interior (a mode has zero or negative modal mass)")
            phi = phi / np.sqrt(norms)
            MPhi = MPhi / np.sqrt(norms)
            ortho = float(np.abs(phi.T @ MPhi - np.eye(n_modes)).max())
        else:
            MPhi = np.zeros((ni, 0))
            ortho = 0.0
        Mii_psi = Mii @ psi
        Kr_bb = Kbb + Kib.T @ psi
        Mr_bb = Mbb + Mib.T @ psi + psi.T @ Mib.toarray() + psi.T @ Mii_psi
        Mr_bq = (Mib.T @ phi) + psi.T @ MPhi
    nb = len(b)
    Kr = np.zeros((nb + n_modes, nb + n_modes))
    Mr = np.zeros_like(Kr)
    Kr[:nb, :nb] = Kr_bb
    Kr[nb:, nb:] = np.diag(lam)
    Mr[:nb, :nb] = Mr_bb
    Mr[:nb, nb:] = Mr_bq
    Mr[nb:, :nb] = Mr_bq.T
    Mr[nb:, nb:] = np.eye(n_modes)
    Kr = 0.5 * (Kr + Kr.T)
    Mr = 0.5 * (Mr + Mr.T)
    if massless_boundary:
        ev = np.linalg.eigvalsh(Mr)
        if ev[0] < -1e-12 * max(ev[-1], 0.0):
            raise InputError("mass matrix is indefinite: the reduced mass matrix has a negative eigenvalue")
    else:
        try:
            np.linalg.cholesky(Mr)
        except np.linalg.LinAlgError:
            raise InputError("mass matrix is indefinite: the reduced mass matrix is not positive definite") from None
    return CraigBamptonModel(boundary=b, interior=i, K=Kr, M=Mr, psi=np.asarray(psi), phi=np.asarray(phi),
                             fixed_interface_frequencies_hz=np.sqrt(lam) / (2.0 * np.pi),
                             orthogonality_error=ortho, n_dof=n)
