"""verification.md, Structure: Euler–Bernoulli cantilever (with tip mass) and analytic SDOF responses.

Reference λ's are the roots of 1 + cos λ cosh λ + μλ(cos λ sinh λ − sin λ cosh λ) = 0 solved
here by brentq (and checked against the 4-digit table of verification.md / hst-parameters §5.2).
"""

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from jitterlab.structure.fe import BeamSection, FEAssembler
from jitterlab.structure.transient import modal_foh_response

TABLE = {0.0: (1.8751, 4.6941, 7.8548), 0.5: (1.4200,), 1.0: (1.2479,), 5.0: (0.8700,)}


def char_eq(lam, mu):
    return 1 + np.cos(lam) * np.cosh(lam) + mu * lam * (np.cos(lam) * np.sinh(lam) - np.sin(lam) * np.cosh(lam))


def exact_lambdas(mu, n=3):
    grid = np.linspace(0.3, 12.0, 4000)
    v = char_eq(grid, mu)
    roots = [scipy.optimize.brentq(char_eq, a, b, args=(mu,), xtol=1e-14)
             for a, b, va, vb in zip(grid[:-1], grid[1:], v[:-1], v[1:]) if va * vb < 0]
    return np.array(roots[:n])


def cantilever_lambdas(ne, mu=0.0, mass="consistent", timoshenko=None, L=2.0, EI=3.0, m=1.5, n=3):
    fe = FEAssembler()
    nodes = fe.add_nodes([f"n{i}" for i in range(ne + 1)], [(L * i / ne, 0, 0) for i in range(ne + 1)])
    sec = BeamSection(E=EI, G=EI, A=1e4, Iy=1.0, Iz=1.0, J=1.0, mass_per_length=m,
                      polar_inertia_per_length=1e-3,
                      shear_area_y=timoshenko, shear_area_z=timoshenko)
    fe.add_beams(nodes[:-1], nodes[1:], sec, orientation=(0, 1, 0), mass=mass)
    if mu:
        fe.add_point_mass(nodes[-1], mu * m * L)
    fe.fix("n0")
    model = fe.build()
    lam = scipy.linalg.eigh(model.K.toarray(), model.M.toarray(), eigvals_only=True)
    # bending in x-y plane and x-z plane are identical: take every other of the bending family
    w = np.sqrt(lam)
    lam_b = np.sqrt(w) * (m * L**4 / EI) ** 0.25
    # keep bending roots: the beam's y-bending DOFs give pairs (y, z) of equal values
    uniq = []
    for x in np.sort(lam_b):
        if not uniq or abs(x - uniq[-1]) > 1e-6 * x:
            uniq.append(x)
    return np.array(uniq)


@pytest.mark.parametrize("mu", sorted(TABLE))
def test_table_matches_characteristic_equation(mu):
    # the table is given to 4 decimals: agreement to 5e-5 absolute
    np.testing.assert_allclose(exact_lambdas(mu, len(TABLE[mu])), TABLE[mu], atol=5e-5)


@pytest.mark.parametrize("mu", [0.0, 0.5, 1.0, 5.0])
def test_cantilever_20_elements_within_0p1_percent(mu):
    # stated mesh: 20 consistent-mass Euler-Bernoulli elements; requirement 0.1 % on λ
    fe_l = cantilever_lambdas(20, mu)
    ex = exact_lambdas(mu, 3)
    # axial/torsion roots are far higher (EA huge); the 3 lowest distinct are the bending ones
    np.testing.assert_allclose(fe_l[:3], ex, rtol=1e-3)
    # and in fact far better than that with consistent mass (error ~ (h/L)^4)
    np.testing.assert_allclose(fe_l[0], ex[0], rtol=1e-6)


def test_cantilever_converges_from_above_with_refinement():
    ex = exact_lambdas(0.0, 3)
    errs = np.array([cantilever_lambdas(ne)[:3] - ex for ne in (2, 4, 8, 16)])
    assert np.all(errs[:, :2] > -1e-12)               # consistent mass: Rayleigh-Ritz upper bound
    assert np.all(np.diff(errs[:, 1]) < 0)           # monotone convergence of λ2
    # O(h^4) convergence of frequency ω ∝ λ²: halving h divides the λ1 error by ~16
    assert 8 < errs[1, 0] / errs[2, 0] < 40


def test_lumped_mass_and_timoshenko_limits():
    ex = exact_lambdas(0.0, 2)
    # HRZ-lumped mass: lower-order accuracy, 0.1 % at 40 elements
    np.testing.assert_allclose(cantilever_lambdas(40, mass="lumped")[:2], ex, rtol=1e-3)
    # Timoshenko with a huge shear area reduces to Euler-Bernoulli ...
    eb = cantilever_lambdas(20)[:3]
    np.testing.assert_allclose(cantilever_lambdas(20, timoshenko=1e12)[:3], eb, rtol=1e-8)
    # ... and shear flexibility lowers every bending frequency, the higher modes most
    tim = cantilever_lambdas(20, timoshenko=1e3)[:3]
    assert np.all(tim < eb) and (eb[2] - tim[2]) / eb[2] > (eb[0] - tim[0]) / eb[0]


# ------------------------------------------------------------------ analytic SDOF responses
def sdof_free(q0, v0, w, z, t):
    """Free response of q'' + 2 z w q' + w² q = 0 (underdamped or undamped)."""
    wd = w * np.sqrt(1 - z**2)
    e = np.exp(-z * w * t)
    return e * (q0 * np.cos(wd * t) + (v0 + z * w * q0) / wd * np.sin(wd * t))


def sdof_free_rate(q0, v0, w, z, t):
    dt = 1e-6
    return (sdof_free(q0, v0, w, z, t + dt) - sdof_free(q0, v0, w, z, t - dt)) / (2 * dt)


@pytest.mark.parametrize("z", [0.0, 0.01, 0.3])
def test_step_response_analytic(z):
    w, F = 2 * np.pi * 0.12, 2.5
    t = np.arange(0, 200.0, 0.025)
    q, qd = modal_foh_response([w], [z], 0.025, np.full((len(t), 1), F))
    exact = F / w**2 + sdof_free(-F / w**2, 0.0, w, z, t)
    # exact discretisation: only round-off remains (1e-9 of the static deflection)
    np.testing.assert_allclose(q[:, 0], exact, rtol=0, atol=1e-9 * F / w**2)


def quarter_sine_exact(w, z, F, Tr, t):
    """q'' + 2zw q' + w² q = F sin(π t / 2Tr) for t < Tr, F after (quarter sine then hold)."""
    a = np.pi / (2 * Tr)
    D = (w**2 - a**2) ** 2 + (2 * z * w * a) ** 2
    A = F * (w**2 - a**2) / D
    B = -F * 2 * z * w * a / D
    qp = lambda s: A * np.sin(a * s) + B * np.cos(a * s)
    vp = lambda s: a * (A * np.cos(a * s) - B * np.sin(a * s))
    out = np.empty_like(t)
    m1 = t < Tr
    out[m1] = qp(t[m1]) + sdof_free(-B, -a * A, w, z, t[m1])
    q_T = qp(Tr) + sdof_free(-B, -a * A, w, z, Tr)
    v_T = vp(Tr) + sdof_free_rate(-B, -a * A, w, z, Tr)
    out[~m1] = F / w**2 + sdof_free(q_T - F / w**2, v_T, w, z, t[~m1] - Tr)
    return out


def test_quarter_sine_response_analytic():
    # the paper's tip-force shape (Fig. 21): quarter sine over 60 s, then held
    w, z, F, Tr = 2 * np.pi * 0.11, 0.01, 1.0, 60.0
    h = 0.002  # FOH interpolation error of a sine ~ h² a² /8 relative: 1e-11 here
    t = np.arange(0, 120.0 + h / 2, h)
    f = np.where(t < Tr, F * np.sin(np.pi * t / (2 * Tr)), F)
    q, _ = modal_foh_response([w], [z], h, f[:, None])
    exact = quarter_sine_exact(w, z, F, Tr, t)
    scale = np.abs(exact).max()
    # 1e-9 of the peak; the residual is the finite-difference rate used at t = Tr (~1e-12)
    np.testing.assert_allclose(q[:, 0], exact, rtol=0, atol=1e-9 * scale)
