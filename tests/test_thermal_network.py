"""Thermal network solver: analytic transients, energy balance, CN vs solve_ivp, bad input."""


import numpy as np
import pytest

from jitterlab.constants import STEFAN_BOLTZMANN as SIGMA
from jitterlab.errors import ConvergenceError, InputError
from jitterlab.thermal.materials import ss304, ss304_conductivity, ss304_specific_heat, tabulate
from jitterlab.thermal.network import (ConstantLoads, TabulatedLoads, build_network, integrate,
                                       integrate_ivp, net_heat, periodic_state, steady_state)
from jitterlab.thermal.viewfactors import arc_view_factors, gray_exchange


def two_node(C1=10.0, C2=30.0, G=2.0):
    return build_network(["a", "b"], capacitance=[C1, C2], conductors=[("a", "b", G)])


def test_two_node_analytic_transient_crank_nicolson():
    C1, C2, G = 10.0, 30.0, 2.0
    net = two_node(C1, C2, G)
    tau = C1 * C2 / (G * (C1 + C2))
    res = integrate(net, [350.0, 250.0], 0.0, 5 * tau, ConstantLoads(np.zeros(2)), atol=1e-6)
    d_exact = 100.0 * np.exp(-res.t / tau)
    # CN global error ~ (number of steps) x atol
    assert np.max(np.abs((res.T[:, 0] - res.T[:, 1]) - d_exact)) < 1e-3
    # the capacity-weighted mean never moves (no path to anything outside)
    mean = (C1 * res.T[:, 0] + C2 * res.T[:, 1]) / (C1 + C2)
    assert np.max(np.abs(mean - 275.0)) < 1e-9


def test_two_node_heated_with_loss_analytic_steady_and_transient():
    # node a (C) heated by P, conductor G to a boundary node at Tb: T = Tb + P/G (1 - e^{-tG/C})
    C, G, P, Tb = 50.0, 0.5, 10.0, 200.0
    net = build_network(["a", "sink"], capacitance=[C, 0.0], boundary={"sink": Tb}, conductors=[("a", "sink", G)])
    res = integrate(net, [Tb, Tb], 0.0, 300.0, ConstantLoads(np.array([P, 0.0])), atol=1e-5)
    exact = Tb + P / G * (1.0 - np.exp(-res.t * G / C))
    assert np.max(np.abs(res.T[:, 0] - exact)) < 2e-3
    assert steady_state(net, [P, 0.0])[0] == pytest.approx(Tb + P / G, rel=1e-12)
    # emitted heat into the sink over the run equals ∫ G (T - Tb) dt, and the ledger closes
    assert res.energy_error < 1e-12
    assert np.sum(res.stored) + np.sum(res.emitted) == pytest.approx(np.sum(res.absorbed), rel=1e-12)


def _radiating_network():
    mat = tabulate("ss", ss304_conductivity, ss304_specific_heat, 7900.0)
    names = ["p0", "p1", "p2", "space"]
    conductors = [("p0", "p1", 1e-3, 0), ("p1", "p2", 1e-3, 0, 2e-3)]
    radiators = [("p0", "space", 0.01), ("p2", "space", 0.02), ("p0", "p2", 0.005)]
    return build_network(names, mass=[0.01, 0.02, 0.015, 0.0], material=[0, 0, 0, 0], materials=[mat],
                         boundary={"space": 3.0}, conductors=conductors, radiators=radiators)


def _square_wave_loads():
    # sun on for half of a 600 s "orbit", linear ramps of 5 s
    t = np.array([0.0, 100.0, 105.0, 400.0, 405.0, 600.0])
    q = np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0])[:, None] * np.array([20.0, 0.0, 5.0, 0.0])[None, :]
    return TabulatedLoads(t, q, period=600.0, breakpoints=(100.0, 105.0, 400.0, 405.0))


def test_energy_ledger_closes_every_step_with_T_dependent_properties():
    net = _radiating_network()
    L = _square_wave_loads()
    res = integrate(net, [250.0, 250.0, 250.0, 3.0], 0.0, 600.0, L, breakpoints=L.breakpoints, atol=1e-3)
    # per step: stored + emitted - absorbed is the Newton residual (tolerance 1e-9 K × C)
    scale = np.max(np.abs(res.absorbed))
    assert np.max(np.abs(res.residual)) < 1e-10 * scale
    # the ledger is not trivially zero: heat was absorbed, stored and emitted
    assert np.sum(res.absorbed) > 1000.0 and np.sum(res.emitted) > 100.0
    # independent check: stored energy from the enthalpy of the end states
    dH = np.sum(net.enthalpy(res.T[-1])) - np.sum(net.enthalpy(res.T[0]))
    assert dH == pytest.approx(np.sum(res.stored), rel=1e-12)


@pytest.mark.parametrize("method", ["BDF", "Radau"])
def test_crank_nicolson_agrees_with_solve_ivp(method):
    net = _radiating_network()
    L = _square_wave_loads()
    T0 = [250.0, 250.0, 250.0, 3.0]
    cn = integrate(net, T0, 0.0, 600.0, L, breakpoints=L.breakpoints, atol=1e-4)
    ref = integrate_ivp(net, T0, 0.0, 600.0, L, method=method, breakpoints=L.breakpoints,
                        rtol=1e-9, atol=1e-8, t_eval=np.linspace(0, 600, 121))
    got = cn.sample(ref.t)
    # CN local tolerance 1e-4 K per step over a few hundred steps
    assert np.max(np.abs(got - ref.T)) < 5e-3


def test_solve_ivp_sparse_and_dense_jacobian_agree():
    net = _radiating_network()
    L = _square_wave_loads()
    T0 = [250.0, 250.0, 250.0, 3.0]
    te = np.linspace(0, 600, 31)
    a = integrate_ivp(net, T0, 0.0, 600.0, L, breakpoints=L.breakpoints, t_eval=te, rtol=1e-9, atol=1e-9)
    b = integrate_ivp(net, T0, 0.0, 600.0, L, breakpoints=L.breakpoints, t_eval=te, rtol=1e-9, atol=1e-9,
                      sparse_jacobian=False)
    # rtol 1e-9 of ~300 K per step; the two LU paths take slightly different steps
    assert np.max(np.abs(a.T - b.T)) < 1e-4


def test_jacobian_matches_finite_differences():
    net = _radiating_network()
    T = np.array([260.0, 300.0, 330.0, 3.0])
    Q = np.array([1.0, 2.0, 3.0, 0.0])
    from jitterlab.thermal.network import _jacobian_matrix

    F, ent, _ = net_heat(net, T, Q)
    J = -_jacobian_matrix(net, ent, np.zeros(3), 1.0)
    Jfd = np.zeros((3, 3))
    for k in range(3):
        dT = np.zeros(4)
        dT[k] = 1e-4
        Jfd[:, k] = (net_heat(net, T + dT, Q, False)[0][:3] - net_heat(net, T - dT, Q, False)[0][:3]) / 2e-4
    # central differences are O(h^2) except across a 1 K table knot (k(T) piecewise linear)
    assert np.allclose(J, Jfd, rtol=1e-5, atol=1e-9)


def test_backward_euler_and_cn_converge_to_the_same_solution():
    net = _radiating_network()
    L = _square_wave_loads()
    T0 = [250.0, 250.0, 250.0, 3.0]
    cn = integrate(net, T0, 0.0, 600.0, L, breakpoints=L.breakpoints, atol=1e-4)
    be = integrate(net, T0, 0.0, 600.0, L, breakpoints=L.breakpoints, atol=1e-3, theta=1.0)
    # backward Euler is first order: its global error here is ~0.1 K (0.03 K at atol 1e-4)
    assert np.max(np.abs(cn.T[-1] - be.T[-1])) < 0.2
    assert be.energy_error < 1e-10


def test_steady_state_radiation_balance():
    # a plate absorbing P radiating to space from both faces: P = 2 ε A σ T^4
    net = build_network(["plate", "space"], capacitance=[1.0, 0.0], boundary={"space": 0.0},
                        radiators=[("plate", "space", 2 * 0.8 * 0.5)])
    T = steady_state(net, [500.0, 0.0])
    assert T[0] == pytest.approx((500.0 / (0.8 * SIGMA)) ** 0.25, rel=1e-12)


def test_periodic_state_is_periodic():
    net = _radiating_network()
    L = _square_wave_loads()
    res, k = periodic_state(net, L, 600.0, [250.0, 250.0, 250.0, 3.0], tol=1e-3,
                            breakpoints=L.breakpoints, atol=1e-3)
    assert np.max(np.abs(res.T[-1] - res.T[0])) < 1e-3
    assert k >= 2


def test_gray_exchange_two_concentric_cylinders():
    # long concentric cylinders: q = σ A1 (T1^4 - T2^4) / (1/ε1 + (A1/A2)(1/ε2 - 1))
    r1, r2, e1, e2 = 1.0, 2.0, 0.3, 0.6
    n = 24
    w = 2 * np.pi / n
    arcs = [(r2, k * w, (k + 1) * w) for k in range(n)] + [(r1, k * w, (k + 1) * w) for k in range(n)]
    F = arc_view_factors(arcs, r_inner=r1)
    area = np.array([r * (b - a) for r, a, b in arcs])
    eps = np.array([e2] * n + [e1] * n)
    GR = gray_exchange(F, area, eps)
    A1 = 2 * np.pi * r1
    expected = A1 / (1 / e1 + (r1 / r2) * (1 / e2 - 1))
    assert GR[n:, :n].sum() == pytest.approx(expected, rel=1e-10)
    assert np.allclose(GR, GR.T)


def test_material_tables_follow_the_nist_fits():
    m = ss304()
    T = np.array([60.0, 123.4, 250.5, 299.0])
    # 1 K linear interpolation of smooth curves: < 1e-4 relative above 50 K
    assert np.allclose(m.specific_heat(T), ss304_specific_heat(T), rtol=1e-4)
    assert np.allclose(m.conductivity(T), ss304_conductivity(T), rtol=1e-4)
    # enthalpy is the integral of c_p
    from scipy.integrate import trapezoid

    grid = np.arange(150.0, 350.5, 1.0)   # the table's knots: trapezoid is exact for linear c_p
    dh = trapezoid(m.specific_heat(grid), grid)
    assert float(m.enthalpy(350.0) - m.enthalpy(150.0)) == pytest.approx(dh, rel=1e-8)


# ------------------------------------------------------------------------------ bad input
def test_negative_capacitance_is_an_input_error():
    with pytest.raises(InputError, match=r"node 'b'.*capacitance must be positive"):
        build_network(["a", "b"], capacitance=[1.0, -2.0], conductors=[("a", "b", 1.0)])


def test_isolated_node_is_an_input_error():
    with pytest.raises(InputError, match=r"node 'c' has no conductor.*no path to anything"):
        build_network(["a", "b", "c"], capacitance=[1.0, 1.0, 1.0], conductors=[("a", "b", 1.0)])


def test_unknown_node_in_conductor_is_an_input_error():
    with pytest.raises(InputError, match=r"unknown node 'x'"):
        build_network(["a", "b"], capacitance=[1.0, 1.0], conductors=[("a", "x", 1.0)])


def test_floating_cluster_has_no_steady_state():
    net = build_network(["a", "b", "space"], capacitance=[1.0, 1.0, 0.0], boundary={"space": 0.0},
                        conductors=[("a", "b", 1.0)], radiators=[("a", "space", 0.0)])
    with pytest.raises(InputError, match=r"no path to a boundary node"):
        steady_state(net, [1.0, 0.0, 0.0])


def test_step_that_cannot_converge_raises_with_step_and_time():
    # a hot node against a huge radiator, fixed 1000 s steps, two Newton iterations allowed
    net = build_network(["a", "space"], capacitance=[1e-3, 0.0], boundary={"space": 0.0},
                        radiators=[("a", "space", 10.0)])
    with pytest.raises(ConvergenceError, match=r"step 1, t = 1000 s"):
        integrate(net, [3000.0, 0.0], 0.0, 5000.0, ConstantLoads(np.zeros(2)), dt_max=1000.0,
                  dt_min=1000.0, adaptive=False, newton_max_iter=2)


def test_bad_solver_options_are_input_errors():
    net = two_node()
    with pytest.raises(InputError, match="theta"):
        integrate(net, [300.0, 300.0], 0.0, 1.0, ConstantLoads(np.zeros(2)), theta=0.2)
    with pytest.raises(InputError, match="dt_min"):
        integrate(net, [300.0, 300.0], 0.0, 1.0, ConstantLoads(np.zeros(2)), dt_min=2.0, dt_max=1.0)
    with pytest.raises(InputError, match="initial temperatures"):
        integrate(net, [300.0, -1.0], 0.0, 1.0, ConstantLoads(np.zeros(2)))


def test_compiled_kernel_matches_numpy_reference():
    from jitterlab.thermal import _kernels
    from jitterlab.thermal.network import _jacobian_matrix, _kernel_args, _table_args

    net = _radiating_network()
    T = np.array([260.0, 300.0, 330.0, 3.0])
    Q = np.array([1.0, 2.0, 3.0, 0.0])
    F_ref, ent, out_ref = net_heat(net, T, Q)
    J_ref = -_jacobian_matrix(net, ent, np.zeros(3), 1.0)
    J, F, H, C = np.zeros((3, 3)), np.zeros(4), np.zeros(4), np.zeros(4)
    out = _kernels.evaluate(T, Q, True, J, F, H, C, *_kernel_args(net), *_table_args(net))
    assert np.allclose(F, F_ref, rtol=1e-13, atol=1e-13) and out == pytest.approx(out_ref, rel=1e-13)
    assert np.allclose(J, J_ref, rtol=1e-13, atol=1e-15)
    assert np.allclose(H, net.enthalpy(T), rtol=1e-13) and np.allclose(C, net.capacitance(T), rtol=1e-13)


def test_sparse_and_dense_newton_paths_agree(monkeypatch):
    from jitterlab.thermal import network

    net = _radiating_network()
    L = _square_wave_loads()
    T0 = [250.0, 250.0, 250.0, 3.0]
    dense = integrate(net, T0, 0.0, 600.0, L, breakpoints=L.breakpoints, atol=1e-3)
    monkeypatch.setattr(network, "DENSE_LIMIT", 0)
    sparse = integrate(net, T0, 0.0, 600.0, L, breakpoints=L.breakpoints, atol=1e-3)
    # same steps (same error estimates); the Newton solutions agree to the Newton tolerance
    assert sparse.n_steps == dense.n_steps
    assert np.max(np.abs(sparse.T - dense.T)) < 1e-7
    assert sparse.energy_error < 1e-10
