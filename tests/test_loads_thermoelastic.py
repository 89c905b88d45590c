"""Thermoelastic section integration, tip deflection and the two structural load forms."""

import numpy as np
import pytest

from jitterlab.errors import InputError
from jitterlab.loads.thermoelastic import (
    cosine_section,
    element_thermal_loads,
    equivalent_tip_force,
    section_properties,
    thermal_bending,
    tip_deflection,
    tip_slope,
)

E, ALPHA, R, H, L = 193e9, 17e-6, 0.011, 1.5e-4, 5.9


def _cantilever_fe(n_el, EI, L, f_nodal):
    """Independent Euler-Bernoulli cantilever (Hermite elements), clamped at node 0.

    f_nodal: (2(n+1),) loads on (w_i, θ_i). Returns the displacement vector."""
    le = L / n_el
    k = EI / le**3 * np.array([[12, 6 * le, -12, 6 * le], [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                               [-12, -6 * le, 12, -6 * le], [6 * le, 2 * le**2, -6 * le, 4 * le**2]])
    n = 2 * (n_el + 1)
    K = np.zeros((n, n))
    for e in range(n_el):
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += k
    u = np.zeros(n)
    u[2:] = np.linalg.solve(K[2:, 2:], f_nodal[2:])
    return u


@pytest.mark.parametrize("n_nodes", [12, 36, 360])
def test_cosine_distribution_curvature(n_nodes):
    # κ = α T₁/R for T = T₀ + T₁ cos φ (verification.md). With the temperature uniform over each of
    # n arcs of width w the exact section integral is α T₁/R · sin(w/2)/(w/2): checked to round-off,
    # and that factor -> 1 as the mesh is refined.
    T1 = 23.2
    phi, arc, r, h, T = cosine_section(n_nodes, R, H, 400.0, T1)
    tb = thermal_bending(T, phi, arc, r, h, E, ALPHA)
    w = 2 * np.pi / n_nodes
    exact = ALPHA * T1 / R
    assert tb.curvature[0] == pytest.approx(exact * np.sin(w / 2) / (w / 2), rel=1e-12)
    assert abs(tb.curvature[1]) < 1e-12 * exact
    # and the thermal moment M_T = E α π R² h T₁ (dimensionally correct form of verification.md's)
    assert tb.moment[0] == pytest.approx(E * ALPHA * np.pi * R**2 * H * T1 * np.sin(w / 2) / (w / 2), rel=1e-12)


def test_curvature_independent_of_wall_and_of_mean_temperature():
    phi, arc, r, h, T = cosine_section(24, R, H, 300.0, 10.0)
    k1 = thermal_bending(T, phi, arc, r, h, E, ALPHA).curvature
    k2 = thermal_bending(T + 50.0, phi, arc, r, 3 * h, E, ALPHA).curvature
    np.testing.assert_allclose(k1, k2, rtol=1e-12, atol=1e-15)  # κ_p is round-off (≈1e-17 /m)


def test_rotated_field_rotates_curvature():
    # a gradient toward φ = 90° bends in the p plane by the same amount
    phi, arc, r, h, _ = cosine_section(36, R, H, 0.0, 0.0)
    T = 5.0 * np.cos(phi - np.pi / 2)
    k = thermal_bending(T, phi, arc, r, h, E, ALPHA).curvature
    k0 = thermal_bending(5.0 * np.cos(phi), phi, arc, r, h, E, ALPHA).curvature
    assert k[1] == pytest.approx(k0[0], rel=1e-12)
    assert abs(k[0]) < 1e-12 * abs(k0[0])


def test_seamed_section_uniform_temperature_bends_nothing():
    # BI-STEM-like: two sleeves, each missing a 30° seam node, seams diametrically opposed. The
    # centroid moves off the axis; a uniform temperature must still give zero curvature (the moment
    # is taken about the modulus-weighted centroid), and only axial strain α ΔT.
    w = np.radians(30.0)
    outer = np.radians(np.arange(12) * 30.0)
    keep_o = np.arange(12) != 6          # outer seam at φ = 180° (seams away)
    keep_i = np.arange(12) != 0          # inner seam at φ = 0
    phi = np.concatenate([outer[keep_o], outer[keep_i]])
    radius = np.concatenate([np.full(11, R + H / 2), np.full(11, R - H / 2)])
    arc = np.full(22, w)
    sp = section_properties(phi, arc, radius, H, E)
    # the outer sleeve (larger radius) lost its shadow-side node: the centroid moves toward the Sun
    # by h·2 sin(w/2)(r_o² − r_i²)/A, and stays on the s axis (the section is symmetric about it)
    A = np.sum(radius * arc * H)
    assert sp.centroid[0] == pytest.approx(H * 2 * np.sin(w / 2) * ((R + H / 2) ** 2 - (R - H / 2) ** 2) / A, rel=1e-9)
    assert abs(sp.centroid[1]) < 1e-12 * R
    tb = thermal_bending(np.full(22, 350.0), phi, arc, radius, H, E, ALPHA, reference_temperature=300.0)
    assert np.max(np.abs(tb.curvature)) < 1e-13
    assert tb.axial_strain == pytest.approx(ALPHA * 50.0, rel=1e-12)
    # EI is symmetric positive definite and close to the two closed tubes less two 30° arcs
    assert sp.EI[0, 1] == pytest.approx(sp.EI[1, 0])
    assert np.all(np.linalg.eigvalsh(sp.EI) > 0)


def test_seams_break_the_first_harmonic_picture():
    # With a seam the first-harmonic shortcut κ = α T₁/R is not the answer: integrating over the real
    # nodes gives a different curvature for the same node temperatures (the brief: "not only the
    # first harmonic"). Compare with the closed tube carrying the same node temperatures.
    phi_all = np.radians(np.arange(12) * 30.0)
    keep = np.arange(12) != 6
    T_all = 20.0 * np.cos(phi_all)
    closed = thermal_bending(T_all, phi_all, np.radians(30.0), R, H, E, ALPHA).curvature[0]
    seamed = thermal_bending(T_all[keep], phi_all[keep], np.radians(30.0), R, H, E, ALPHA).curvature[0]
    assert seamed != pytest.approx(closed, rel=1e-3)


def test_tip_deflection_is_kappa_L2_over_2_through_beam_elements():
    # thermal curvature on beam elements (consistent nodal moments) solved by an independent FE
    # cantilever reproduces δ = -κL²/2 and slope -κL exactly (Hermite elements are exact here)
    kappa, EI = 0.0215, 121.0
    n = 8
    m = element_thermal_loads(EI, np.full(n, kappa))
    f = np.zeros(2 * (n + 1))
    f[1::2] = m
    u = _cantilever_fe(n, EI, L, f)
    assert u[-2] == pytest.approx(float(tip_deflection(kappa, L)), rel=1e-12)
    assert u[-1] == pytest.approx(float(tip_slope(kappa, L)), rel=1e-12)
    assert u[-2] == pytest.approx(-kappa * L**2 / 2, rel=1e-12)


def test_varying_curvature_elements_match_double_integration():
    # κ(x) piecewise constant: w(L) = -Σ κ_e ∫_e (L - x) dx
    EI, n = 80.0, 6
    kap = np.linspace(0.001, 0.03, n)
    f = np.zeros(2 * (n + 1))
    f[1::2] = element_thermal_loads(EI, kap)
    u = _cantilever_fe(n, EI, L, f)
    le = L / n
    x0 = np.arange(n) * le
    expected = -np.sum(kap * ((L - x0) ** 2 - (L - x0 - le) ** 2) / 2)
    assert u[-2] == pytest.approx(expected, rel=1e-12)


def test_equivalent_tip_force_gives_same_tip_deflection():
    # the paper's approach: a tip force 3EIδ/L³ on the cantilever gives the thermal tip deflection
    kappa, EI, n = 0.0215, 121.0, 4
    d = float(tip_deflection(kappa, L))
    F = float(equivalent_tip_force(EI, d, L))
    f = np.zeros(2 * (n + 1))
    f[-2] = F
    u = _cantilever_fe(n, EI, L, f)
    assert u[-2] == pytest.approx(d, rel=1e-12)
    # matrix form agrees with the scalar form for a symmetric section
    Fm = equivalent_tip_force(np.diag([EI, EI]), np.array([d, 0.5 * d]), L)
    np.testing.assert_allclose(Fm, [F, 0.5 * F], rtol=1e-12)


def test_closed_tube_EI():
    phi, arc, r, h, _ = cosine_section(60, R, H, 0.0, 0.0)
    sp = section_properties(phi, arc, r, h, E)
    assert sp.EI[0, 0] == pytest.approx(E * np.pi * R**3 * H, rel=1e-12)
    assert sp.EI[1, 1] == pytest.approx(E * np.pi * R**3 * H, rel=1e-12)
    np.testing.assert_allclose(sp.centroid, 0.0, atol=1e-15)


def test_time_axes_are_kept():
    phi, arc, r, h, _ = cosine_section(12, R, H, 0.0, 0.0)
    T = np.cos(phi)[None, None, :] * np.arange(6.0).reshape(2, 3, 1)
    tb = thermal_bending(T, phi, arc, r, h, E, ALPHA)
    assert tb.curvature.shape == (2, 3, 2)
    np.testing.assert_allclose(tb.curvature[..., 0], tb.curvature[0, 1, 0] * np.arange(6.0).reshape(2, 3), rtol=1e-12)


@pytest.mark.parametrize("kw, match", [
    ({"arc": -0.1}, "arc"),
    ({"radius": 0.0}, "radius"),
])
def test_bad_section_input(kw, match):
    phi, arc, r, h, T = cosine_section(12, R, H, 300.0, 1.0)
    args = {"phi": phi, "arc": arc, "radius": r, "thickness": h}
    args.update(kw)
    with pytest.raises(InputError, match=match):
        thermal_bending(T, args["phi"], args["arc"], args["radius"], args["thickness"], E, ALPHA)


def test_bad_temperature_shape():
    phi, arc, r, h, T = cosine_section(12, R, H, 300.0, 1.0)
    with pytest.raises(InputError, match="12 nodes"):
        thermal_bending(T[:5], phi, arc, r, h, E, ALPHA)
