"""Structure stage: FE core, Craig-Bampton invariants, coupling, the HST model, modal transient."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
import scipy.sparse as sp

from jitterlab.errors import InputError
from jitterlab.modal import ModalModel
from jitterlab.structure import (StructureConfig, build_coupled_system, coupled_modal_model,
                                 modal_response, run_stage)
from jitterlab.structure.craig_bampton import craig_bampton, free_frequencies_hz, validate_matrices
from jitterlab.structure.coupling import rigid_body_mass_matrix
from jitterlab.structure.fe import COMPONENTS, BeamSection, FEAssembler
from jitterlab.structure.transient import foh_coefficients, modal_foh_response
from jitterlab.structure.wing import build_wing
from jitterlab.config import load_scenario


# ------------------------------------------------------------------ fixtures
def free_beam(ne=12, L=3.0):
    """A free-free 3-D beam with an offset point mass and a rigid-linked node (all FE features)."""
    fe = FEAssembler()
    nodes = fe.add_nodes([f"n{i}" for i in range(ne + 1)], [(L * i / ne, 0.1 * i / ne, 0) for i in range(ne + 1)])
    sec = BeamSection.thin_tube(70e9, 27e9, 2700.0, 0.05, 2e-3)
    fe.add_beams(nodes[:-1], nodes[1:], sec, orientation=(0, 0, 1), axial_force=50.0)
    off = fe.add_node("offset", (L / 2, 0.3, 0.2))
    fe.add_rigid_link(nodes[ne // 2], off)
    fe.add_point_mass(off, 2.0, inertia=np.diag([0.1, 0.2, 0.3]))
    return fe.build(corotational_node="n0")


def random_spd(n, seed, free=False):
    """Random sparse stiffness (weighted graph Laplacian of a ring + chords) and mass."""
    rng = np.random.default_rng(seed)
    i = np.arange(n)
    edges = [(i, (i + 1) % n), (i, (i + 7) % n), (rng.integers(0, n, n), rng.integers(0, n, n))]
    rows, cols = np.concatenate([e[0] for e in edges]), np.concatenate([e[1] for e in edges])
    keep = rows != cols
    w = rng.uniform(0.5, 2.0, keep.sum())
    A = sp.coo_matrix((w, (rows[keep], cols[keep])), shape=(n, n)).tocsr()
    A = A + A.T
    K = sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A
    if not free:
        K = K + sp.diags(rng.uniform(0.0, 0.1, n))
    M = sp.diags(rng.uniform(0.5, 1.5, n)) + 0.05 * sp.diags([np.ones(n - 1), np.ones(n - 1)], [-1, 1])
    return K.tocsc(), M.tocsc()


# ------------------------------------------------------------------ FE core
def test_fe_matrices_symmetric_and_rigid_body_exact():
    m = free_beam()
    for A in (m.K, m.M):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
    R = m.rigid_body_modes()
    # rigid motion is strain-free (also with the pre-stress, referred to the co-rotating root)
    assert np.abs(m.K @ R).max() < 1e-9 * abs(m.K).max()
    # and carries the total mass: beam + 2 kg point mass
    sec = BeamSection.thin_tube(70e9, 27e9, 2700.0, 0.05, 2e-3)
    L = np.hypot(3.0, 0.1)
    np.testing.assert_allclose((R.T @ (m.M @ R))[0, 0], sec.mass_per_length * L + 2.0, rtol=1e-12)


def test_rigid_link_transfers_offset_mass_inertia():
    fe = FEAssembler()
    a = fe.add_node("a", (0, 0, 0))
    b = fe.add_node("b", (0, 2.0, 0))
    fe.add_spring(a, "ux", 1.0)
    fe.add_rigid_link(a, b)
    fe.add_point_mass(b, 3.0)
    m = fe.build()
    # 3 kg at 2 m along y: I_xx = I_zz = 3·4 about a, coupling ux-rz = -m·y (u_x = -θ_z y)
    M = m.M.toarray()
    ix = {COMPONENTS[c]: k for k, c in enumerate(m.dof_comp)}
    assert M[ix["rx"], ix["rx"]] == pytest.approx(12.0) and M[ix["rz"], ix["rz"]] == pytest.approx(12.0)
    assert M[ix["ux"], ix["rz"]] == pytest.approx(-6.0)


# ------------------------------------------------------------------ Craig-Bampton
@pytest.fixture(scope="module")
def beam_cb():
    m = free_beam()
    b = np.array([m.dof_index("n0", c) for c in COMPONENTS])
    return m, b


def test_cb_fixed_interface_equals_clamped_full_model(beam_cb):
    m, b = beam_cb
    cb = craig_bampton(m.K, m.M, b, 12)
    i = cb.interior
    lam = scipy.linalg.eigh(m.K.toarray()[np.ix_(i, i)], m.M.toarray()[np.ix_(i, i)], eigvals_only=True)[:12]
    np.testing.assert_allclose(cb.fixed_interface_frequencies_hz, np.sqrt(lam) / (2 * np.pi), rtol=1e-8)
    assert cb.orthogonality_error < 1e-10


def test_cb_free_interface_converges_from_above(beam_cb):
    m, b = beam_cb
    full = free_frequencies_hz(m.K.toarray(), m.M.toarray())[6:14]
    prev = None
    for N in (8, 12, 24):
        red = craig_bampton(m.K, m.M, b, N).free_frequencies_hz()[6:14]
        k = min(len(red), len(full))
        assert np.all(red[:k] >= full[:k] * (1 - 1e-9))      # Rayleigh-Ritz: upper bounds
        if prev is not None:
            assert np.all(red[:3] <= prev[:3] * (1 + 1e-9))     # adding modes can only lower them
        prev = red
    np.testing.assert_allclose(red[:4], full[:4], rtol=1e-4)   # 24 of 72 interior modes: lowest 4 to 2e-5


def test_cb_zero_modes_is_guyan_and_keeps_rigid_body_mass(beam_cb):
    m, b = beam_cb
    cb = craig_bampton(m.K, m.M, b, 0)
    K, M = m.K.toarray(), m.M.toarray()
    i = cb.interior
    T = np.zeros((m.n_dof, 6))
    T[b] = np.eye(6)
    T[i] = -np.linalg.solve(K[np.ix_(i, i)], K[np.ix_(i, b)])
    np.testing.assert_allclose(cb.K, T.T @ K @ T, rtol=0, atol=1e-12 * np.abs(K).max())
    np.testing.assert_allclose(cb.M, T.T @ M @ T, rtol=0, atol=1e-11 * np.abs(cb.M).max())
    R = m.rigid_body_modes()
    for N in (0, 10):
        Mr = craig_bampton(m.K, m.M, b, N).M[:6, :6]
        Rb = R[b]
        np.testing.assert_allclose(Rb.T @ Mr @ Rb, R.T @ (m.M @ R), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("seed", [1])
def test_cb_random_sparse_spd(seed):
    n = 700  # above the dense limit: exercises the shift-invert Lanczos path
    K, M = random_spd(n, seed)
    b = np.arange(0, n, 60)
    cb = craig_bampton(K, M, b, 10)
    i = cb.interior
    lam = scipy.linalg.eigh(K.toarray()[np.ix_(i, i)], M.toarray()[np.ix_(i, i)], eigvals_only=True)[:10]
    np.testing.assert_allclose(cb.fixed_interface_frequencies_hz, np.sqrt(lam) / (2 * np.pi), rtol=1e-8)
    full = free_frequencies_hz(K.toarray(), M.toarray())[:5]
    red10 = cb.free_frequencies_hz()[:5]
    red30 = craig_bampton(K, M, b, 30).free_frequencies_hz()[:5]
    assert np.all(red10 >= full * (1 - 1e-9)) and np.all(red30 <= red10 * (1 + 1e-9))
    assert cb.orthogonality_error < 1e-9


def test_cb_random_free_model_keeps_rigid_mass():
    K, M = random_spd(300, 3, free=True)   # Laplacian: one rigid mode (uniform motion)
    b = np.array([0, 100, 200])
    one = np.ones(300)
    for N in (0, 8):
        cb = craig_bampton(K, M, b, N)
        assert one[:3] @ cb.M[:3, :3] @ one[:3] == pytest.approx(one @ (M @ one), rel=1e-12)
        assert cb.free_frequencies_hz()[0] < 1e-6


# ------------------------------------------------------------------ bad input
def test_bad_inputs_named():
    K, M = random_spd(50, 4)
    Kd, Md = K.toarray(), M.toarray()
    bad_m = Md.copy()
    bad_m[0, 1] += 1.0
    with pytest.raises(InputError, match="mass.*not symmetric"):
        validate_matrices(Kd, bad_m, [0])
    indef = Md.copy()
    indef[3, 4] = indef[4, 3] = 5.0   # positive diagonal but indefinite
    with pytest.raises(InputError, match="mass.*indefinite"):
        validate_matrices(Kd, indef, [0])
    with pytest.raises(InputError, match="stiffness.*same size"):
        validate_matrices(Kd[:40, :40], Md, [0])
    with pytest.raises(InputError, match="boundary.*out of range"):
        validate_matrices(Kd, Md, [0, 50])
    with pytest.raises(InputError, match="boundary.*repeated"):
        validate_matrices(Kd, Md, [3, 3])
    with pytest.raises(InputError, match="modes: expected at most"):
        craig_bampton(Kd, Md, [0], 60)
    # larger models skip the dense check; the reduction itself reports the indefinite mass
    K5, M5 = random_spd(500, 6)
    M5 = M5.tolil()
    M5[10, 11] = M5[11, 10] = 5.0
    with pytest.raises(InputError, match="mass matrix is indefinite"):
        craig_bampton(K5, M5.tocsc(), [0, 250], 5)
    # a mechanism: a free chain held at one end only by ... nothing (boundary on a detached piece)
    Kf, Mf = random_spd(40, 5, free=True)
    Kmech = sp.block_diag([Kf, Kf]).tocsc()
    Mmech = sp.block_diag([Mf, Mf]).tocsc()
    with pytest.raises(InputError, match="singular.*mechanism"):
        craig_bampton(Kmech, Mmech, [0], 3)


# ------------------------------------------------------------------ HST coupled model
@pytest.fixture(scope="module")
def hst():
    return build_coupled_system(load_scenario("hst-1990"))


def test_coupled_rigid_mass_equals_vehicle_and_modes_orthonormal(hst):
    bus = load_scenario("hst-1990").spacecraft.bus
    E = hst.Phi[:, :6]
    M6 = rigid_body_mass_matrix(bus.mass, bus.inertia_matrix)
    Mrr = np.zeros((hst.system.M.shape[0], 6))
    Mrr[:6] = np.eye(6)
    # the vehicle's published mass properties are kept exactly (arrays subtracted, then re-added)
    np.testing.assert_allclose(Mrr.T @ hst.system.M @ Mrr, M6, rtol=0, atol=1e-9 * bus.mass)
    P = hst.Phi
    np.testing.assert_allclose(P.T @ hst.system.M @ P, np.eye(len(P)), atol=1e-9)
    w2 = (2 * np.pi * hst.frequencies_hz) ** 2
    np.testing.assert_allclose(P.T @ hst.system.K @ P, np.diag(w2), atol=1e-7 * w2.max())
    assert np.abs(hst.system.K @ E).max() < 1e-8 * np.abs(hst.system.K).max()
    assert np.all(hst.frequencies_hz[:6] == 0.0) and np.all(hst.frequencies_hz[6:] > 1e-3)


def test_coupled_modes_converge_with_fixed_interface_modes(hst):
    # Rayleigh-Ritz: 40 fixed-interface modes per wing bound the 150-mode model's lowest flexible
    # modes from above (to the 1e-7 round-off of near-degenerate string modes) and match them
    ref = build_coupled_system(load_scenario("hst-1990"), dataclasses.replace(hst.config, fixed_interface_modes=150))
    f40, fex = hst.frequencies_hz[6:16], ref.frequencies_hz[6:16]
    assert np.all(f40 >= fex * (1 - 1e-7))
    np.testing.assert_allclose(f40, fex, rtol=1e-4)


def test_follower_tension_vs_no_tension():
    # the blanket tension is a follower load: with it, the first out-of-plane mode goes UP (string
    # stiffness of the blanket exceeds the booms' compressive softening), where a dead compression
    # of T/2 per boom would lower it (and buckle the boom pair at the Euler load)
    # (zero tension would leave the strings as mechanisms, so compare 10 N with 2 N)
    base = {"spacecraft.appendages.-V2.stiffness_factor": 1.0}
    f_t = coupled_modal_model(load_scenario("hst-1990", base)).frequencies_hz[6]
    f_0 = coupled_modal_model(load_scenario("hst-1990", {**base, "spacecraft.templates.hst-array.blanket.tension": 2.0})
                              ).frequencies_hz[6]
    assert f_t > 1.05 * f_0


def test_run_stage_summary_and_dataset(hst):
    sc = load_scenario("hst-1990", {"structure.max_flexible_modes": 10})
    res = run_stage(sc, {})
    assert len(res.summary["modes"]) == 16 and set(res.summary["modes"][0]) == {"frequency_hz", "damping_ratio", "label"}
    assert res.dataset["frequency"].attrs["units"] == "Hz" and isinstance(res.model, ModalModel)
    assert res.summary["array_mass_kg"] == pytest.approx(2 * (159.0 + 8.0))


def test_wing_builder_mass_and_bad_input():
    from jitterlab.spacecraft import appendage_frame

    sc = load_scenario("hst-1990")
    wing = sc.spacecraft.appendages["-V2"]
    w = build_wing(wing, appendage_frame("-V2", wing, (0.0, 0.0, 1.0)))
    assert w.attach_point[1] == -2.1 and w.mass == pytest.approx(167.0)
    with pytest.raises(InputError, match=r"appendages\.\+V2\] mass"):
        build_coupled_system(load_scenario("hst-1990", {"spacecraft.appendages.+V2.mass": "20 kg"}))


# ------------------------------------------------------------------ modal transient
def test_foh_exact_for_ramps_and_vs_lsim():
    rng = np.random.default_rng(0)
    w = np.array([0.0, 0.7, 3.0, 12.0])
    z = np.array([0.0, 0.02, 0.5, 1.5])     # rigid, light, heavy, over-damped
    h = 0.05
    t = np.arange(400) * h
    f = rng.normal(size=(len(t), 4))
    q0, v0 = rng.normal(size=4), rng.normal(size=4)
    q, qd = modal_foh_response(w, z, h, f, q0, v0)
    for j in range(4):
        A = np.array([[0, 1], [-w[j] ** 2, -2 * z[j] * w[j]]])
        sys = scipy.signal.StateSpace(A, [[0], [1]], np.eye(2), [[0], [0]])
        _, y, _ = scipy.signal.lsim(sys, f[:, j], t, X0=[q0[j], v0[j]], interp=True)
        # both are exact for linear-between-samples input: agreement to round-off
        np.testing.assert_allclose(q[:, j], y[:, 0], rtol=0, atol=1e-9 * np.abs(y[:, 0]).max())
        np.testing.assert_allclose(qd[:, j], y[:, 1], rtol=0, atol=1e-9 * np.abs(y[:, 1]).max())


def test_undamped_energy_conserved():
    w = 2 * np.pi * np.array([0.1, 0.6, 3.3])
    q, qd = modal_foh_response(w, np.zeros(3), 0.025, np.zeros((40000, 3)), q0=[1.0, 0.5, 0.1], qd0=[0.0, 1.0, 0.0])
    E = 0.5 * (qd**2 + (w * q) ** 2)
    # 40 000 steps of an orthogonal (rotation) update: energy drifts only by round-off
    np.testing.assert_allclose(E, np.broadcast_to(E[0], E.shape), rtol=1e-11)


def test_modal_response_input_checks(hst):
    m = hst.model
    t = np.arange(10) * 0.1
    with pytest.raises(InputError, match="F: expected shape"):
        modal_response(m, t, np.zeros((10, 3)))
    with pytest.raises(InputError, match="uniformly"):
        modal_response(m, np.array([0, 0.1, 0.3]), np.zeros((3, len(m.load_dofs))))
    q, qd = modal_response(m, t, np.zeros((10, m.n_modes)), generalized=True)
    assert q.shape == (10, m.n_modes)


def _cantilever_with_tension(P_beam, P_cable, ne=20, L=5.9, EI=80.7, tip=8.0):
    """Cantilever boom with tip mass; optional tension cable from the tip back to the root point."""
    fe = FEAssembler()
    nodes = fe.add_nodes([f"n{i}" for i in range(ne + 1)], [(L * i / ne, 0, 0) for i in range(ne + 1)])
    sec = BeamSection(E=EI, G=EI, A=1e4, Iy=1.0, Iz=1.0, J=1.0, mass_per_length=0.05, polar_inertia_per_length=1e-4)
    fe.add_beams(nodes[:-1], nodes[1:], sec, orientation=(0, 1, 0), axial_force=-P_beam)
    fe.add_point_mass(nodes[-1], tip)
    if P_cable:
        anchor = fe.add_node("anchor", (0, 0, 0.0))
        fe.add_trusses([anchor], [nodes[-1]], 1e6, axial_force=P_cable)
        fe.fix("anchor")
    fe.fix("n0")
    m = fe.build()
    lam = scipy.linalg.eigh(m.K.toarray(), m.M.toarray(), eigvals_only=True)
    return lam[0]  # ω² of the first bending mode


def test_tension_reacted_by_a_cable_is_a_follower_load():
    # hst-parameters.md §5.2 note: a compression reacted by a tension cable from tip to root
    # (the blanket) does not soften the boom the way a dead load does. For a tip-mass cantilever
    # the dead load removes ≈1.2 P/L of tip stiffness, the cable gives back P/L, so the follower
    # case keeps ~5/6 of what the dead load takes away (cubic shape: (1.2 - 1)/1.2 = 1/6 loss)
    P = 4.0   # N, 70 % of the Euler load π²EI/(4L²) = 5.7 N
    w0, wd, wf = (_cantilever_with_tension(P_b, P_c) for P_b, P_c in ((0, 0), (P, 0), (P, P)))
    assert wd < wf <= w0
    # ω² loss ratio follower/dead: 1/6 for a cubic tip-mass shape; distributed boom mass and the
    # true deflected shape shift it slightly (0.174 measured), so ±0.03
    assert (w0 - wf) / (w0 - wd) == pytest.approx(1.0 / 6.0, abs=0.03)


@pytest.mark.parametrize("kind", ["general", "symmetric", "array", "array-symmetric", "pattern"])
def test_matrix_market_reader_matches_scipy_writer(tmp_path, kind):
    """jitterlab reads MatrixMarket itself (a malformed body must be an error, not a crash of a
    compiled reader); on files scipy writes it gives scipy's matrix exactly."""
    import scipy.io
    import scipy.sparse as sp

    from jitterlab.structure.matrices_io import read_matrix

    A = sp.random(7, 7, density=0.4, random_state=4, format="csr")
    if "symmetric" in kind:
        A = A + A.T
    p = tmp_path / "m.mtx"
    if kind.startswith("array"):
        scipy.io.mmwrite(p, A.toarray(), symmetry="symmetric" if "symmetric" in kind else "general")
    elif kind == "pattern":
        scipy.io.mmwrite(p, (A != 0).astype(float), field="pattern")
        A = (A != 0).astype(float)
    else:
        scipy.io.mmwrite(p, A, symmetry=kind)
    np.testing.assert_array_equal(read_matrix(p).toarray(), A.toarray())
