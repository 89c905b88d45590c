"""Hinged rigid panels on a free hub against Basilisk (a peer: tests only, never imported by the package).

The case: a rigid hub (750 kg, diag(900, 800, 600) kg·m² about its c.g.) with two rigid panels,
one per side, each on one hinge with a torsional spring and damper; Basilisk models that with
one `hingedRigidBodyStateEffector` per panel (Allard, Schaub & Piggott 2018), jitterlab with
`build_hinged_panels(n_panels=1)` per side, Craig–Bampton at the mount, `couple` and
`free_free_modes`. A third, independent reference is the linearised Lagrange model of the same
multibody system written out here (hub 6 DOF + one hinge angle per panel).

Basilisk's hinge frame: the panel's c.g. sits at ``r_H − d ĥ₁`` and turns about ĥ₂ by θ, so
``ĥ₁ = −deploy_axis``, ``ĥ₂ = hinge_axis``, ``ĥ₃ = ĥ₁ × ĥ₂``, and its θ is the hinge angle of
`AppendageModel.hinge_angle_rows` (right-handed about the hinge axis, outboard body relative to
the hub).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.linalg

from jitterlab.structure.appendages import appendage_component, build_hinged_panels, plate_inertia
from jitterlab.structure.coupling import (couple, couple_matrix, free_free_modes, modal_damping_ratios,
                                          rigid_body_mass_matrix, skew)

HUB_MASS = 750.0                                  # [kg]
HUB_INERTIA = np.diag([900.0, 800.0, 600.0])      # [kg·m²] about the hub c.g.
PANEL = dict(n_panels=1, panel_length=2.0, panel_width=1.0, panel_mass=100.0, hinge_stiffness=100.0,
             yoke_length=0.5)     # d = 0.5 + 2/2 = 1.5 m from hinge to panel c.g.
DAMPING = (2.0, 2.0)              # [N·m·s/rad] hinge dampers, +X and -X (ζ ≈ 0.7 %, 0.9 %)
UNEQUAL = (2.0, 6.0)              # non-proportional: the modes exchange energy through the dampers
SIDES = (dict(name="+X", mount_point=(0.5, 0.0, 1.0), hinge_axis=(0.0, 1.0, 0.0), deploy_axis=(1.0, 0.0, 0.0)),
         dict(name="-X", mount_point=(-0.5, 0.0, 1.0), hinge_axis=(0.0, 1.0, 0.0), deploy_axis=(-1.0, 0.0, 0.0)))
THETA0 = np.radians([0.1, 0.0])   # initial hinge angles [rad]; hub at rest
DURATION = 600.0                  # [s]
DT_OUT = 0.1                      # [s] output sampling
DT_BSK = 0.05                     # [s] Basilisk RK4 step: 0.1 s differs from 0.01 s by 1.4e-5 of the
                                  # peak (measured), RK4's h⁴ makes that ~1e-6 here


def d_hinge_to_cg():
    return PANEL["yoke_length"] + PANEL["panel_length"] / 2.0


def jitterlab_system(damping=DAMPING):
    """(appendages, CB components, coupled system, freqs_hz, Phi, C_sys)."""
    apps, comps, damp = [], [], []
    for side, c in zip(SIDES, damping):
        a = build_hinged_panels(**side, **PANEL, hinge_damping=c)
        comp, C = appendage_component(a, a.fe.n_dof - 6, check=True)   # every fixed-interface mode
        apps.append(a)
        comps.append(comp)
        damp.append(C)
    system = couple(rigid_body_mass_matrix(HUB_MASS, HUB_INERTIA), comps)
    freqs, Phi = free_free_modes(system)
    return apps, comps, system, freqs, Phi, couple_matrix(system, damp)


def initial_state(apps, comps, system, theta0):
    """System coordinates with the hub at rest and hinge k turned by theta0[k], lock modes still.

    Each panel starts in its (lowest) fixed-interface mode, the hinge mode, scaled to the hinge
    angle. Coupled to the free hub, that state still holds a trace of the stiff lock-spring
    modes (200-270 Hz; 6e-9 rad/s of hub rate, 2e-5 of its peak, measured) that a model with
    ideal hinges has not got; it is projected out (modes above 10 Hz), which moves the hinge
    angles by ~1e-9 of θ₀.
    """
    x = np.zeros(system.M.shape[0])
    for k, (a, c) in enumerate(zip(apps, comps)):
        angle_per_q = a.hinge_angle_rows() @ c.cb.basis()[:, 6]
        x[system.offsets[k]] = theta0[k] / angle_per_q[0]
    freqs, Phi = free_free_modes(system)
    low = Phi[:, freqs < 10.0]
    return low @ (low.T @ system.M @ x)


def output_rows(apps, comps, system):
    """(5, n): hub rates come from ẋ rows 3..5; hinge angles of both panels from x."""
    rows = []
    for k, (a, c) in enumerate(zip(apps, comps)):
        rows.append(a.hinge_angle_rows() @ c.cb.basis() @ system.T2(k))
    return np.vstack(rows)


def state_space_free_response(M, K, C, x0, t):
    """x(t), ẋ(t) of M ẍ + C ẋ + K x = 0 from rest at x0 on a uniform grid t.

    Exact up to round-off: z_{k+1} = e^{A h} z_k with one matrix exponential of the
    first-order form (its eigenvectors would not do: the rigid-body modes make A defective).
    """
    n = len(x0)
    h = t[1] - t[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    E = scipy.linalg.expm(A * h)
    Z = np.empty((len(t), 2 * n))
    Z[0] = np.concatenate([x0, np.zeros(n)])
    for k in range(1, len(t)):
        Z[k] = E @ Z[k - 1]
    return Z[:, :n], Z[:, n:]


def jitterlab_free_response(t, damping="fe", dampers=DAMPING):
    """Hub body rate (nt, 3) [rad/s] and hinge angles (nt, 2) [rad] of the linear model.

    damping "fe": the hinge dampers' C (CB-reduced, coupled) in a first-order state-space
    solution; "modal": ζ_j = φ_jᵀCφ_j / 2ω_j on uncoupled modes (diagonal of ΦᵀCΦ).
    """
    apps, comps, system, freqs, Phi, C = jitterlab_system(dampers)
    x0 = initial_state(apps, comps, system, THETA0)
    H = output_rows(apps, comps, system)
    if damping == "fe":
        X, Xd = state_space_free_response(system.M, system.K, C, x0, t)
    else:
        zeta, _ = modal_damping_ratios(Phi, C, freqs)
        w = 2 * np.pi * freqs
        eta0 = Phi.T @ system.M @ x0
        wd = w * np.sqrt(1 - zeta**2)
        flex = w > 0
        e = np.exp(-np.outer(t, zeta * w))
        c_, s_ = np.cos(np.outer(t, wd)), np.sin(np.outer(t, wd))
        eta = np.where(flex, e * (c_ + np.divide(zeta * w, wd, where=flex, out=np.zeros_like(w)) * s_), 1.0) * eta0
        w_over = np.divide(w, np.sqrt(1 - zeta**2), where=flex, out=np.zeros_like(w))
        etad = np.where(flex, -e * w_over * s_, 0.0) * eta0
        X, Xd = eta @ Phi.T, etad @ Phi.T
    return Xd[:, 3:6], X @ H.T


def lagrange_matrices(damping=False, dampers=DAMPING):
    """Linearised Lagrange model, coordinates [hub translation (3), hub rotation (3), θ₁, θ₂].

    Each panel's c.g. velocity and angular velocity are ``v_S = v − r_S × ω + θ̇ (a × d ℓ)`` and
    ``ω_S = ω + θ̇ a`` (r_S = mount + d ℓ from the hub c.g.), so its kinetic energy gives
    ``Jᵀ diag(m, I_S) J``; the hinge spring (damper) acts on θ alone.
    """
    n = 6 + len(SIDES)
    M, K, C = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    M[:6, :6] = rigid_body_mass_matrix(HUB_MASS, HUB_INERTIA)
    d = d_hinge_to_cg()
    for i, side in enumerate(SIDES):
        ell, a = np.array(side["deploy_axis"]), np.array(side["hinge_axis"])
        axes = np.array([ell, a, np.cross(ell, a)])
        Ic = axes.T @ np.diag(plate_inertia(PANEL["panel_mass"], PANEL["panel_length"], PANEL["panel_width"])) @ axes
        r = np.array(side["mount_point"]) + d * ell
        J = np.zeros((6, n))
        J[:3, :3] = np.eye(3)
        J[:3, 3:6] = -skew(r)
        J[3:, 3:6] = np.eye(3)
        J[:3, 6 + i] = np.cross(a, d * ell)
        J[3:, 6 + i] = a
        M += J.T @ rigid_body_mass_matrix(PANEL["panel_mass"], Ic) @ J
        K[6 + i, 6 + i] = PANEL["hinge_stiffness"]
        C[6 + i, 6 + i] = dampers[i]
    return (M, K, C) if damping else (M, K)


def basilisk_free_response(duration=DURATION, dampers=DAMPING):
    """(t, hub omega_BN_B (nt, 3), θ (nt, 2), wall time of ExecuteSimulation [s])."""
    from Basilisk.simulation import hingedRigidBodyStateEffector, spacecraft
    from Basilisk.utilities import SimulationBaseClass, macros

    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("dynamics")
    proc.addTask(sim.CreateNewTask("dyn", macros.sec2nano(DT_BSK)))
    sc = spacecraft.Spacecraft()
    sc.ModelTag = "hub"
    sc.hub.mHub = HUB_MASS
    sc.hub.r_BcB_B = [[0.0], [0.0], [0.0]]      # body frame B at the hub c.g.
    sc.hub.IHubPntBc_B = HUB_INERTIA.tolist()
    sc.hub.r_CN_NInit = [[0.0], [0.0], [0.0]]
    sc.hub.v_CN_NInit = [[0.0], [0.0], [0.0]]
    sc.hub.sigma_BNInit = [[0.0], [0.0], [0.0]]
    sc.hub.omega_BN_BInit = [[0.0], [0.0], [0.0]]
    Ip = plate_inertia(PANEL["panel_mass"], PANEL["panel_length"], PANEL["panel_width"])
    panels = []
    for side, th0, c in zip(SIDES, THETA0, dampers):
        h1 = -np.array(side["deploy_axis"])
        h2 = np.array(side["hinge_axis"])
        p = hingedRigidBodyStateEffector.HingedRigidBodyStateEffector()
        p.ModelTag = f"panel{side['name']}"
        p.mass = PANEL["panel_mass"]
        p.IPntS_S = np.diag(Ip).tolist()          # S axes: ŝ₁ ∥ ℓ, ŝ₂ = hinge, ŝ₃ ∥ n: principal
        p.d = d_hinge_to_cg()
        p.k = PANEL["hinge_stiffness"]
        p.c = c
        p.r_HB_B = [[x] for x in side["mount_point"]]
        p.dcm_HB = np.array([h1, h2, np.cross(h1, h2)]).tolist()
        p.thetaInit = float(th0)
        p.thetaDotInit = 0.0
        sc.addStateEffector(p)
        sim.AddModelToTask("dyn", p)
        panels.append(p)
    sim.AddModelToTask("dyn", sc)
    rec = sc.scStateOutMsg.recorder(macros.sec2nano(DT_OUT))
    sim.AddModelToTask("dyn", rec)
    prec = [p.hingedRigidBodyOutMsg.recorder(macros.sec2nano(DT_OUT)) for p in panels]
    for r in prec:
        sim.AddModelToTask("dyn", r)
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(duration))
    t0 = time.perf_counter()
    sim.ExecuteSimulation()
    wall = time.perf_counter() - t0
    t = rec.times() * macros.NANO2SEC
    return t, np.asarray(rec.omega_BN_B), np.column_stack([np.asarray(r.theta) for r in prec]), wall


def test_coupled_frequencies_match_the_lagrange_model():
    # the third reference needs no peer: FE (penalty hinge, CB, couple) vs the analytic multibody
    _, _, _, freqs, _, _ = jitterlab_system()
    M, K = lagrange_matrices()
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    ref = np.sqrt(np.clip(lam, 0, None))[6:] / (2 * np.pi)
    assert np.all(freqs[:6] == 0.0)
    # lock springs and round-off leave ~5e-8 relative (appendages module docstring); 1e-6 is 20× that
    np.testing.assert_allclose(freqs[6:8], ref, rtol=1e-6)
    assert freqs[8] > 100 * freqs[7]      # the next modes are the lock springs', far above


def test_damped_free_response_matches_the_lagrange_model():
    # both linear: the FE damping (hinge dampers -> CB basis -> coupled) against the analytic
    # model's own damper terms; what is left is the lock springs' ~5e-8 in frequency, at most
    # 2e-5 rad of phase after 600 s (measured: 2.0e-6 of the peak), so 3e-5 of the peak
    t = np.arange(0.0, DURATION + DT_OUT / 2, DT_OUT)
    w_fe, th_fe = jitterlab_free_response(t, damping="fe")
    M, K, C = lagrange_matrices(damping=True)
    X, Xd = state_space_free_response(M, K, C, np.concatenate([np.zeros(6), THETA0]), t)
    np.testing.assert_allclose(th_fe, X[:, 6:], atol=3e-5 * np.abs(THETA0).max())
    np.testing.assert_allclose(w_fe, Xd[:, 3:6], atol=3e-5 * np.abs(Xd[:, 3:6]).max())
    # modal damping from the diagonal of ΦᵀCΦ: exact here, the two modes are symmetric and
    # antisymmetric about the hub's V2-V3 plane and the dampers equal, so ΦᵀCΦ is diagonal
    _, _, _, freqs, Phi, Cs = jitterlab_system()
    zeta, coupling = modal_damping_ratios(Phi, Cs, freqs)
    assert coupling[6:8].max() < 1e-6
    w_md, th_md = jitterlab_free_response(t, damping="modal")
    np.testing.assert_allclose(th_md, th_fe, atol=1e-6 * np.abs(THETA0).max())


@pytest.fixture(scope="module")
def basilisk_run():
    pytest.importorskip("Basilisk")
    return basilisk_free_response()


def _dominant_frequencies(t, y, n=2):
    """Frequencies [Hz] of the n largest spectral peaks (zero-padded FFT + parabolic refinement)."""
    y = (y - y.mean()) * np.hanning(len(y))
    nfft = 16 * len(y)
    Y = np.abs(np.fft.rfft(y, nfft))
    f = np.fft.rfftfreq(nfft, t[1] - t[0])
    peaks = [i for i in range(1, len(Y) - 1) if Y[i] > Y[i - 1] and Y[i] >= Y[i + 1]]
    peaks = sorted(peaks, key=lambda i: -Y[i])[:n]
    out = []
    for i in peaks:
        a, b, c = np.log(Y[i - 1:i + 2])
        out.append(f[i] + 0.5 * (a - c) / (a - 2 * b + c) * (f[1] - f[0]))
    return np.sort(out)


def test_frequencies_match_basilisk_free_response(basilisk_run):
    t, w_bsk, th_bsk, _ = basilisk_run
    _, _, _, freqs, _, _ = jitterlab_system()
    # Both modes show in the hinge angle of the deflected panel. The spectral peak of a 600-s
    # record (bins of 1.7e-3 Hz), Hann window, 16× zero padding, refined by a parabola on the
    # log spectrum, finds a line to a few per cent of a bin; the decay (ζ ≈ 0.7-0.9 %) and the
    # other line 0.027 Hz (16 bins) away bias it less than that. Measured: 2.1e-6 and 6.0e-6 Hz
    # from the coupled free-free frequencies. Tolerance 5e-5 Hz (3 % of a bin, 0.05 % of f).
    fb = _dominant_frequencies(t, th_bsk[:, 0])
    np.testing.assert_allclose(fb, freqs[6:8], atol=5e-5)


def test_free_response_matches_basilisk(basilisk_run):
    t, w_bsk, th_bsk, _ = basilisk_run
    w_fe, th_fe = jitterlab_free_response(t, damping="fe")
    w_md, th_md = jitterlab_free_response(t, damping="modal")
    # Error budget against Basilisk's nonlinear model at θ₀ = 0.1° (1.7e-3 rad): the quadratic
    # terms (centripetal θ̇² d, gyroscopic ω θ̇) it keeps and the linear model drops are O(θ₀)
    # relative to the response, up to ~2e-3 of its peak; the frequency shift they cause is
    # O(θ₀²), ~ω t θ₀² ≈ 2e-3 rad of phase over 600 s at most; the lock springs add 5e-8
    # relative in frequency (2e-5 rad of phase), Basilisk's RK4 at 0.05 s ~1e-6.
    # Measured: 2.0e-4 (angles) and 5.6e-4 (hub rate) of the peak, growing in proportion to θ₀
    # (1.0e-4 / 2.0e-4 / 4.0e-4 / 2.0e-3 for the angles at θ₀ = 0.05° / 0.1° / 0.2° / 1°), so
    # it is the nonlinearity, not the discretisation. Tolerances: the 2e-3 budget for the
    # angles (3e-3 for the hub rate, a smaller signal driven through the same terms), over
    # the whole 600 s.
    for w_j, th_j in ((w_fe, th_fe), (w_md, th_md)):
        assert np.abs(th_j - th_bsk).max() < 2e-3 * np.abs(th_bsk).max()
        scale = np.abs(w_bsk).max()
        assert np.abs(w_j - w_bsk).max() < 3e-3 * scale
    # the response is not trivial: the hub rocks about V2, the undeflected panel is driven
    assert np.abs(w_bsk[:, 1]).max() > 1e-5 and np.abs(th_bsk[:, 1]).max() > 0.2 * THETA0[0]
    # and the damper shows: the last 100 s are well below the first 100 s
    assert np.abs(th_bsk[t > 500, 0]).max() < 0.5 * np.abs(th_bsk[t < 100, 0]).max()


def test_unequal_dampers_fe_damping_holds_modal_damping_does_not():
    # Non-proportional damping (2 and 6 N·m·s/rad): the FE path carries C itself and still
    # matches the analytic model (same 3e-5 budget as above); the diagonal of ΦᵀCΦ does not,
    # and modal_damping_ratios says so: its coupling figure (~0.04) is of the order of the
    # response error the diagonal model makes over the 600-s decay (measured 0.060 of the
    # peak angle, 1.5× the figure)
    t = np.arange(0.0, DURATION + DT_OUT / 2, DT_OUT)
    w_fe, th_fe = jitterlab_free_response(t, damping="fe", dampers=UNEQUAL)
    M, K, C = lagrange_matrices(damping=True, dampers=UNEQUAL)
    X, Xd = state_space_free_response(M, K, C, np.concatenate([np.zeros(6), THETA0]), t)
    np.testing.assert_allclose(th_fe, X[:, 6:], atol=3e-5 * np.abs(THETA0).max())
    np.testing.assert_allclose(w_fe, Xd[:, 3:6], atol=3e-5 * np.abs(Xd[:, 3:6]).max())
    _, _, _, freqs, Phi, Cs = jitterlab_system(UNEQUAL)
    _, coupling = modal_damping_ratios(Phi, Cs, freqs)
    w_md, th_md = jitterlab_free_response(t, damping="modal", dampers=UNEQUAL)
    err = np.abs(th_md - th_fe).max() / np.abs(th_fe).max()
    assert 0.02 < coupling[6:8].max() < 0.06
    assert 0.5 * coupling[6:8].max() < err < 3 * coupling[6:8].max()


def test_free_response_with_unequal_dampers_matches_basilisk():
    pytest.importorskip("Basilisk")
    t, w_bsk, th_bsk, _ = basilisk_free_response(dampers=UNEQUAL)
    w_fe, th_fe = jitterlab_free_response(t, damping="fe", dampers=UNEQUAL)
    # the same budget as test_free_response_matches_basilisk (the nonlinear terms, O(θ₀))
    assert np.abs(th_fe - th_bsk).max() < 2e-3 * np.abs(th_bsk).max()
    assert np.abs(w_fe - w_bsk).max() < 3e-3 * np.abs(w_bsk).max()
