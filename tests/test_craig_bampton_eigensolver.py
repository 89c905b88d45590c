"""Craig–Bampton's sparse eigensolvers: the block shift-invert Lanczos against ARPACK and LAPACK.

Tolerances: both sparse solvers stop at an operator residual near 1e-12 of the eigenvalue
(ARPACK at machine precision), so their frequencies agree to ~1e-12 relative; 1e-9 leaves room
for the conditioning of a stiff FE model (cond K ~ 1e10). Mode shapes are compared as subspaces
(principal angles in the M inner product) over groups of modes separated by a frequency gap, because
(near-)degenerate pairs — the two symmetric booms of a wing — may come out as any rotation of each
other.
"""

import dataclasses

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from jitterlab.errors import InputError
from jitterlab.structure.craig_bampton import block_lanczos_modes, craig_bampton


def wing_matrices(boom_elements, n_strips):
    from jitterlab.config import load_scenario
    from jitterlab.spacecraft import appendage_frame
    from jitterlab.structure.config import StructureConfig
    from jitterlab.structure.fe import COMPONENTS
    from jitterlab.structure.wing import build_wing

    sc = load_scenario("hst-1990", {"spacecraft.appendages.+V2.blanket.n_strips": n_strips})
    wing = sc.spacecraft.appendages["+V2"]
    cfg = dataclasses.replace(StructureConfig(), boom_elements=boom_elements)
    w = build_wing(wing, appendage_frame("+V2", wing, (0.0, 0.0, 1.0)), cfg)
    return w.fe.K, w.fe.M, [w.fe.dof_index(w.attach_node, c) for c in COMPONENTS]


def _cos_largest_angle(A, B, M):
    """Cosine of the largest principal angle between span(A) and span(B), both M-orthonormal."""
    return float(np.linalg.svd(A.T @ (M @ B), compute_uv=False).min())


def _gap_groups(f, rel_gap=1e-3):
    """End indices j (exclusive) where f[j] is more than `rel_gap` above f[j-1]."""
    return [j for j in range(1, len(f)) if f[j] > (1 + rel_gap) * f[j - 1]]


@pytest.fixture(scope="module")
def wing():
    return wing_matrices(60, 12)


def test_block_lanczos_equals_arpack_on_a_wing_model(wing):
    K, M, b = wing
    blk = craig_bampton(K, M, b, 40, check=False, eigensolver="block")
    arp = craig_bampton(K, M, b, 40, check=False, eigensolver="arpack")
    fb, fa = blk.fixed_interface_frequencies_hz, arp.fixed_interface_frequencies_hz
    assert np.max(np.abs(fb - fa) / fa) < 1e-9
    Mii = sp.csc_matrix(M)[blk.interior][:, blk.interior]
    for j in _gap_groups(fa)[-3:]:  # the spans of the lowest j modes, at three gaps near the top
        assert _cos_largest_angle(blk.phi[:, :j], arp.phi[:, :j], Mii) > 1 - 1e-8
    # the reduced models are the same model: equal free-interface frequencies
    ff_b, ff_a = blk.free_frequencies_hz()[6:], arp.free_frequencies_hz()[6:]
    assert np.max(np.abs(ff_b - ff_a) / ff_a) < 1e-9
    assert blk.orthogonality_error < 1e-12


def test_block_lanczos_equals_dense_eigh_on_a_random_pencil():
    """An independent solution: LAPACK's dense generalized eigh on the same interior pencil."""
    rng = np.random.default_rng(3)
    n = 900
    A = sp.random(n, n, density=4.0 / n, random_state=rng)
    K = (A @ A.T + sp.diags(rng.uniform(0.01, 1.0, n))).tocsc()
    M = (sp.diags(rng.uniform(0.5, 1.5, n)) + 0.05 * sp.diags([np.ones(n - 1)] * 2, [-1, 1])).tocsc()
    lu = spla.splu(K)
    lam, phi = block_lanczos_modes(M, lu.solve, 20, block=6)
    ref = scipy.linalg.eigh(K.toarray(), M.toarray(), eigvals_only=True, subset_by_index=[0, 19])
    assert np.max(np.abs(lam - ref) / ref) < 1e-10
    r = K @ phi - (M @ phi) * lam  # eigenpair residual, relative to the operator's scale
    assert np.max(np.linalg.norm(r, axis=0) / (np.linalg.norm(K @ phi, axis=0))) < 1e-8
    assert np.abs(phi.T @ (M @ phi) - np.eye(20)).max() < 1e-12


def test_block_lanczos_is_deterministic_and_reports_a_basis_bound(wing):
    K, M, b = wing
    one = craig_bampton(K, M, b, 20, check=False, eigensolver="block")
    two = craig_bampton(K, M, b, 20, check=False, eigensolver="block")
    assert np.array_equal(one.fixed_interface_frequencies_hz, two.fixed_interface_frequencies_hz)
    assert np.array_equal(one.phi, two.phi)
    Kc, Mc = sp.csc_matrix(K), sp.csc_matrix(M)
    Kii, Mii = Kc[one.interior][:, one.interior], Mc[one.interior][:, one.interior]
    lu = spla.splu(Kii.tocsc())
    # a basis too small to converge 20 modes: None, and craig_bampton then uses ARPACK
    assert block_lanczos_modes(Mii, lu.solve, 20, block=4, max_dim=24) is None


def test_unknown_eigensolver_is_named(wing):
    K, M, b = wing
    with pytest.raises(InputError, match="eigensolver"):
        craig_bampton(K, M, b, 5, check=False, eigensolver="lobpcg")


def test_auto_keeps_arpack_for_small_models(wing):
    """Below `BLOCK_LANCZOS_ABOVE` interior DOFs the default is ARPACK: the same modes as before."""
    from jitterlab.structure import craig_bampton as cbm

    K, M, b = wing
    assert K.shape[0] < cbm.BLOCK_LANCZOS_ABOVE
    auto = craig_bampton(K, M, b, 20, check=False)
    arp = craig_bampton(K, M, b, 20, check=False, eigensolver="arpack")
    assert np.array_equal(auto.fixed_interface_frequencies_hz, arp.fixed_interface_frequencies_hz)


def _spd_pencil(n, seed):
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=5.0 / n, random_state=rng)
    K = (A @ A.T + sp.diags(rng.uniform(0.01, 1.0, n))).tocsc()
    M = (sp.diags(rng.uniform(0.5, 1.5, n)) + 0.05 * sp.diags([np.ones(n - 1)] * 2, [-1, 1])).tocsc()
    return K, M, rng


def test_compiled_block_products_equal_scipy():
    """The compiled mass product and LU solve against scipy's own on the same matrices."""
    from jitterlab.structure.craig_bampton import _BlockLUSolve, _MassProduct

    K, M, rng = _spd_pencil(700, 5)
    M = M.tocsr()
    M.indices, M.data = M.indices.copy(), M.data.copy()
    for i in range(M.shape[0]):  # scramble each row's storage order: the kernel must not assume it
        a, b = M.indptr[i], M.indptr[i + 1]
        p = rng.permutation(b - a)
        M.indices[a:b], M.data[a:b] = M.indices[a:b][p], M.data[a:b][p]
    M.has_sorted_indices = False
    X = np.asfortranarray(rng.standard_normal((700, 7)))
    out = np.empty((7, 700)).T
    np.testing.assert_allclose(_MassProduct(M)(X, out), M @ X, rtol=0, atol=1e-13 * np.abs(M @ X).max())
    lu = spla.splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    solve = _BlockLUSolve(lu, 700)
    for p in (7, 3):  # a narrower block (columns dropped) re-sizes the buffers
        B = np.asfortranarray(rng.standard_normal((700, p)))
        ref = lu.solve(B)
        got = solve(B)
        assert got.shape == (700, p)
        assert np.abs(got - ref).max() < 1e-12 * np.abs(ref).max()
        assert np.linalg.norm(K @ got - B) < 1e-10 * np.linalg.norm(B)


def test_m_orthonormalize_drops_spanned_columns_and_keeps_the_decomposition():
    """W = V H + Wn R with Wn M-orthonormal and M-orthogonal to V; a column already in span(V)
    is dropped (what is left of it after the Gram–Schmidt passes is round-off, ~1e-16 of its
    norm, below the 1e-10 bound)."""
    from jitterlab.structure.craig_bampton import _m_orthonormalize, _MassProduct

    n, m, p = 400, 30, 6
    _, M, rng = _spd_pencil(n, 7)
    mdot = _MassProduct(M)
    X = rng.standard_normal((n, m))
    C = np.linalg.cholesky(X.T @ (M @ X))
    V = np.empty((m + p, n)).T
    V[:, :m] = scipy.linalg.solve_triangular(C, X.T, lower=True).T  # M-orthonormal
    W0 = rng.standard_normal((n, p))
    W0[:, 2] = V[:, :m] @ rng.standard_normal(m)
    W = np.asfortranarray(W0.copy())
    Wn, H, R = _m_orthonormalize(W, mdot(W, np.empty((p, n)).T), mdot, V, m, 2 * p, np.empty((p, n)).T)
    assert Wn.shape == (n, 5) and R.shape == (5, p)
    assert np.abs(Wn.T @ (M @ Wn) - np.eye(5)).max() < 1e-13
    assert np.abs(V[:, :m].T @ (M @ Wn)).max() < 1e-13
    assert np.abs(V[:, :m] @ H + Wn @ R - W0).max() < 1e-12 * np.abs(W0).max()


def test_block_memory_settings_are_restored():
    from jitterlab.memory import numpy_huge_pages as _set_madvise_hugepage
    from jitterlab.structure.craig_bampton import _block_memory

    before = _set_madvise_hugepage(True)
    try:
        with pytest.raises(RuntimeError):
            with _block_memory():
                assert _set_madvise_hugepage(False) is False  # off inside
                raise RuntimeError
        assert _set_madvise_hugepage(True) is True  # back on after an exception too
    finally:
        _set_madvise_hugepage(before)
