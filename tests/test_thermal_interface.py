"""Inter-sleeve interface conductance: contact and linearised radiation in parallel."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from jitterlab.constants import STEFAN_BOLTZMANN as SIGMA
from jitterlab.orbit import OrbitConfig, orbit_geometry
from jitterlab.thermal.bistem import build_boom
from jitterlab.thermal.config import ContactConfig, ThermalConfig
from jitterlab.thermal.network import build_network, net_heat, steady_state

GEOM = orbit_geometry(OrbitConfig(beta=0.0))


def _two_node(h_A, eps_A, mode):
    """Node a (loaded) joined to a 250 K boundary node b by contact h·A and radiation ε*·A."""
    cond = {"parallel": [("a", "b", h_A), ("a", "b", 0.0, -1, eps_A)],
            "floor": [("a", "b", h_A, -1, eps_A)]}[mode]
    return build_network(["a", "b"], capacitance=[1.0, 0.0], boundary={"b": 250.0}, conductors=cond)


@pytest.mark.parametrize("mode", ["parallel", "floor"])
def test_two_node_interface_against_the_hand_solution(mode):
    # hand derivation: Q = G(T̄) (T_a − T_b), T̄ = (T_a + T_b)/2, with
    # G = h A + 4σε*A T̄³ (parallel) or max(h A, 4σε*A T̄³) (floor); solved for T_a by bisection
    Tb, Q = 250.0, 5.0
    eps_star = 1.0 / (1.0 / 0.15 + 1.0 / 0.15 - 1.0)
    A = 0.011 * math.radians(30.0)              # one 30-deg node pair per metre of boom [m²]
    h = 2.5 * 1055.05585262 / 3600.0 / 0.09290304 * 1.8 * 0.2   # 20 % of the mean contact
    G_rad = lambda Tm: 4.0 * SIGMA * eps_star * A * Tm**3      # noqa: E731
    G = {"parallel": lambda Tm: h * A + G_rad(Tm), "floor": lambda Tm: max(h * A, G_rad(Tm))}[mode]
    Ta = brentq(lambda x: G(0.5 * (x + Tb)) * (x - Tb) - Q, Tb, Tb + 1e4, xtol=1e-12)
    net = _two_node(h * A, eps_star * A, mode)
    T = steady_state(net, np.array([Q, 0.0]), np.array([300.0, Tb]))
    assert T[0] == pytest.approx(Ta, abs=1e-8)
    # at this pressure the two paths are comparable: parallel is well below the floor's drop
    assert G_rad(0.5 * (Ta + Tb)) / (h * A) == pytest.approx(1.0, abs=0.9)


def test_parallel_drop_is_below_either_path_alone():
    Tb, Q, hA, eA = 250.0, 5.0, 0.05, 0.02
    drops = {}
    for mode in ("parallel", "floor"):
        T = steady_state(_two_node(hA, eA, mode), np.array([Q, 0.0]), np.array([300.0, Tb]))
        drops[mode] = T[0] - Tb
    contact_only = Q / hA
    assert drops["parallel"] < drops["floor"] <= contact_only + 1e-9


def test_linearised_radiation_matches_exact_exchange_for_small_differences():
    # 4σT̄³ΔT vs σ(T_a⁴ − T_b⁴) = σ(T_a² + T_b²)(T_a + T_b)ΔT: relative difference (ΔT/2T̄)²
    eA = 0.01
    net = _two_node(0.0, eA, "parallel")
    Ta, Tb = 260.0, 250.0
    F, _, _ = net_heat(net, np.array([Ta, Tb]), np.zeros(2), jacobian=False)
    exact = SIGMA * eA * (Ta**4 - Tb**4)
    Tm = 0.5 * (Ta + Tb)
    assert -F[0] == pytest.approx(exact, rel=1.05 * ((Ta - Tb) / (2 * Tm)) ** 2)


def _pair_conductance(net, i, j, T):
    """Sum of the linear conductors' G between nodes i and j at temperatures T (net_heat on a
    unit difference: every conductor of the pair at its mean temperature)."""
    Tm = 0.5 * (T[i] + T[j])
    sel = ((net.g_i == i) & (net.g_j == j)) | ((net.g_i == j) & (net.g_j == i))
    G = net.g0[sel] * np.where(net.g_mat[sel] >= 0, np.nan, 1.0)
    return float(np.sum(np.maximum(G, 4.0 * SIGMA * net.g_floor[sel] * Tm**3)))


def test_boom_interface_conductors_are_contact_plus_radiation():
    cfg = ThermalConfig()
    parallel = build_boom(cfg, GEOM)
    floor = build_boom(ThermalConfig(contact=ContactConfig(radiation="floor")), GEOM)
    none = build_boom(ThermalConfig(contact=ContactConfig(radiation="none")), GEOM)
    net = parallel.network
    T = np.full(net.n, 300.0)
    outer = np.flatnonzero(parallel.sleeve == "outer")
    inner = np.flatnonzero(parallel.sleeve == "inner")
    surf = cfg.surfaces
    e_star = 1.0 / (1.0 / surf[cfg.outer.inside].emittance + 1.0 / surf[cfg.inner.outside].emittance - 1.0)
    h_rad = 4.0 * SIGMA * e_star * 300.0**3
    r_c = 0.5 * cfg.diameter - cfg.outer.thickness
    total = 0.0
    for i in outer:
        for j in inner:
            Gc = _pair_conductance(none.network, i, j, T)
            if Gc == 0.0:
                continue
            Gp = _pair_conductance(net, i, j, T)
            Gf = _pair_conductance(floor.network, i, j, T)
            # the radiation part of the pair is Gp − Gc = h_rad L (L its overlap length), and
            # the floor form of the same pair is max(Gc, h_rad L)
            L = (Gp - Gc) / h_rad
            assert 0 < L <= r_c * math.radians(30.0) * (1 + 1e-12)
            assert Gf == pytest.approx(max(Gc, h_rad * L), rel=1e-12)
            total += L
    # the sleeves overlap everywhere but at the two (diametrically opposed) 30-deg seams
    assert total == pytest.approx(r_c * math.radians(360.0 - 30.0 - 30.0), rel=1e-12)
