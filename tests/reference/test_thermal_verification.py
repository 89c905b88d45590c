"""Thermal cases of docs/reference/verification.md: the thin closed tube in sunlight and the
crossed-strings view factors inside a tube.

The worked case quotes R = 17 mm, h = 0.1 mm, α = 0.4, ε = 0.3 but not k, ρ, c. Its analytic
T₁ = 35.27 K implies k = 16.076 W/(m K) (solved from T₁ = (αS/2)/(k h/R² + 4εσT̄³) with
S = 1367 W/m²), and its τ₁ ≈ 51 s, τ₀ ≈ 181 s imply ρc = 7900 × 500 J/(m³ K); those are used.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from jitterlab.constants import STEFAN_BOLTZMANN as SIGMA
from jitterlab.thermal.bistem import thin_tube
from jitterlab.thermal.network import ConstantLoads, integrate, steady_state
from jitterlab.thermal.viewfactors import arc_view_factors, tube_arc_view_factor

R, H, ALPHA, EPS, S = 17e-3, 0.1e-3, 0.4, 0.3, 1367.0
RHO, CP = 7900.0, 500.0
T_MEAN = (ALPHA * S / (math.pi * EPS * SIGMA)) ** 0.25
H_RAD = 4.0 * EPS * SIGMA * T_MEAN**3
K = brentq(lambda k: ALPHA * S / 2 / (k * H / R**2 + H_RAD) - 35.27, 5.0, 30.0)
T1_STAR = ALPHA * S / 2 / (K * H / R**2 + H_RAD)
TAU1 = RHO * CP * H / (K * H / R**2 + H_RAD)


def _tube(n):
    return thin_tube(n, radius=R, thickness=H, conductivity=K, specific_heat=CP, density=RHO,
                     absorptance=ALPHA, emittance=EPS, solar_flux=S)


def _first_harmonic(T, phi):
    n = phi.size
    return 2.0 / n * np.sum(T[..., :n] * np.cos(phi), axis=-1)


def test_implied_constants_match_the_quoted_time_constants():
    # the sheet quotes τ₁ ≈ 51 s and τ₀ ≈ 181 s (two significant figures and three)
    assert TAU1 == pytest.approx(51.0, abs=0.5)
    assert RHO * CP * H / H_RAD == pytest.approx(181.0, abs=1.0)


def test_steady_first_harmonic_fine_mesh_within_1_percent_of_analytic():
    net, q, phi = _tube(360)
    T = steady_state(net, q, np.full(net.n, T_MEAN))
    T1 = _first_harmonic(T, phi)
    # linearisation error of the analytic value is a few 0.1 %; the sheet's own 360-node
    # nonlinear model gave 35.25 K
    assert T1 == pytest.approx(35.27, rel=0.01)
    assert T1 == pytest.approx(35.25, abs=0.02)


def test_steady_first_harmonic_12_nodes_matches_quoted_finite_difference():
    net, q, phi = _tube(12)
    T = steady_state(net, q, np.full(net.n, T_MEAN))
    # verification.md: 35.42 K with 12 nodes of 30 deg (quoted to 4 digits)
    assert _first_harmonic(T, phi) == pytest.approx(35.42, rel=0.005)


def test_steady_mean_temperature_is_radiative_equilibrium():
    net, q, phi = _tube(72)
    T = steady_state(net, q, np.full(net.n, 300.0))
    Tn = T[:72]
    # (<T^4>)^(1/4) is exact for the nonlinear steady state: emitted = absorbed
    assert np.mean(Tn**4) ** 0.25 == pytest.approx(T_MEAN, rel=1e-9)


def test_first_harmonic_time_constant_within_5_percent():
    net, q, phi = _tube(36)
    # start isothermal at the mean, switch the Sun on: T1(t) = T1*(1 - exp(-t/τ1))
    res = integrate(net, np.full(net.n, T_MEAN), 0.0, 4 * TAU1, ConstantLoads(q), atol=1e-4, dt_max=2.0)
    T1 = _first_harmonic(res.T, phi)
    T1_inf = _first_harmonic(steady_state(net, q, res.T[-1]), phi)
    t63 = np.interp(1.0 - math.exp(-1.0), T1 / T1_inf, res.t)
    assert t63 == pytest.approx(TAU1, rel=0.05)
    assert t63 == pytest.approx(51.0, rel=0.05)


def test_penumbra_ramp_solution():
    # linear ramp of the solar flux over t_p: T1 = T1*[t/t_p - (τ1/t_p)(1 - e^(-t/τ1))], t < t_p
    net, q, phi = _tube(36)
    t_p = 8.6

    class Ramp:
        def __call__(self, t):
            return q * min(max(t / t_p, 0.0), 1.0)

    res = integrate(net, np.full(net.n, T_MEAN), 0.0, t_p, Ramp(), atol=1e-5, dt_max=0.2)
    T1 = _first_harmonic(res.T, phi)
    T1_inf = _first_harmonic(steady_state(net, q, np.full(net.n, T_MEAN)), phi)
    t = res.t
    expected = T1_inf * (t / t_p - (TAU1 / t_p) * (1.0 - np.exp(-t / TAU1)))
    # linear theory (mean held at T̄, k constant): agreement to 1 % of the value at t_p; the
    # value at t_p is only ~8 % of T1*, which makes the check sensitive to the ramp's shape
    assert np.max(np.abs(T1 - expected)) < 0.01 * expected[-1]
    # a step instead of a ramp would give 1 - exp(-t_p/τ1) ≈ 0.155 T1*, twice as much
    assert expected[-1] < 0.6 * T1_inf * (1 - math.exp(-t_p / TAU1))


def test_tube_view_factor_closed_form_against_crossed_strings():
    w = math.radians(30.0)
    arcs = [(1.0, k * w, (k + 1) * w) for k in range(12)]
    F = arc_view_factors(arcs)
    closed = tube_arc_view_factor(w * np.arange(12), w)
    assert np.allclose(F[0], closed, atol=1e-14)
    assert F[0, 0] == pytest.approx(0.011384, abs=5e-7)   # verification.md, 6 decimals
    assert np.allclose(F.sum(axis=1), 1.0, atol=1e-13)
