"""The closed pointing loop with the array mechanisms inside it (jitterlab.control.mechanism_loop)."""

from __future__ import annotations

import types

import numpy as np
import pytest

from jitterlab.config import load_scenario
from jitterlab.control import ActuatorConfig, build_plant, design_controllers, discretize_plant
from jitterlab.control.mechanism_loop import closed_loop_mechanisms, loop_system, mechanism_step
from jitterlab.control.simulate import nonlinear_response
from jitterlab.loads.coupled import advance, build_coupled

N_STEPS = 800          # 20 s of control periods
FAR = ActuatorConfig(wheel_set="hst-skewed", torque_limit=1e6)


@pytest.fixture(scope="module")
def hst():
    from jitterlab.structure import coupled_modal_model

    sc = load_scenario("hst-1990-phase3")
    model = coupled_modal_model(sc)
    plant = build_plant(model)
    k = design_controllers(sc.control, plant.inertia)["phase3"]
    a, s, lay, n_sub, h, _ = loop_system(sc, model, k.dt)
    assert n_sub * h == pytest.approx(k.dt, rel=1e-15) and h <= 2e-3
    return sc, model, plant, k, n_sub, h, (a, s, lay)


def _fresh(built):
    a, s, lay = built
    return a, type(s)(*[np.array(x, copy=True) for x in s]), lay


def _start_moving(a, s, model):
    from jitterlab.loads.mechanisms import _static_start

    _static_start(a, s, model)


def _zero_gain(k):
    A, B, C, integ = k.blocks()
    return types.SimpleNamespace(dt=k.dt, blocks=lambda: (A, B, 0.0 * C, integ))


def test_with_the_controller_gains_at_zero_the_loop_is_the_open_loop_coupled_run(hst):
    sc, model, plant, k, n_sub, h, built = hst
    a, s1, lay = _fresh(built)
    _start_moving(a, s1, model)
    s2 = type(s1)(*[np.array(x, copy=True) for x in s1])
    phi_rot = np.asarray(model.phi_cg)[3:6]
    th, _, tau, _, loads = closed_loop_mechanisms(a, s1, lay, phi_rot, _zero_gain(k), N_STEPS, FAR)
    np.testing.assert_array_equal(tau, 0.0)
    z = np.zeros(len(lay.load_dofs)), np.zeros(len(lay.mechanisms))
    advance(a, s2, N_STEPS * n_sub, np.zeros(len(a.omega)), z[0], z[1], z[1].copy())
    # the same compiled steps with a zero held force: identical states
    np.testing.assert_array_equal(s1.q, s2.q)
    np.testing.assert_array_equal(s1.x, s2.x)
    assert int(s1.n_events[0]) == int(s2.n_events[0])
    assert np.abs(th).max() > 0 and np.abs(loads).max() > 0      # the mechanisms did move the structure


def test_without_mechanisms_the_loop_equals_the_nonlinear_path_sub_stepped(hst):
    """No mechanisms, a body-torque pulse: the coupled kernel's modes (full model, exact hold at
    the mechanism step) against `nonlinear_response` on the control plant with the same
    sub-steps. They differ only by the plant's dropped pure translations and its rigid modes set
    to exactly ω = 0 (the model's are below 1e-3 Hz), far below the tolerance."""
    sc, model, plant, k, n_sub, h, built = hst
    td = np.array([0.0, 1e4])
    a, s, lay = build_coupled([], [], model, h, td, {})
    n = 2000
    t = np.arange(n) * k.dt
    d = np.zeros((n, 3))
    d[(t > 1) & (t < 6)] = [0.2, 0.6, -0.9]           # saturates the four 0.8 N·m wheels
    act = ActuatorConfig(wheel_set="hst-skewed")
    phi_rot = np.asarray(model.phi_cg)[3:6]
    th, om, tau, wh, _ = closed_loop_mechanisms(a, s, lay, phi_rot, k, n, act, torque_disturbance=d)
    dp = discretize_plant(plant, k.dt)
    z = np.zeros((n, 3))
    th2, om2, tau2, _, wh2 = nonlinear_response(dp, k, np.zeros((n, plant.n_loads)), d, z, z, act,
                                                n_sub=n_sub, wheels=True)
    assert wh.saturated_fraction > 0.01
    np.testing.assert_allclose(th, th2, rtol=0, atol=1e-6 * np.abs(th2).max())
    np.testing.assert_allclose(tau, tau2, rtol=0, atol=1e-6 * np.abs(tau2).max())


@pytest.mark.parametrize("frictionless", [True, False])
def test_with_friction_off_the_mechanism_loop_is_linear(hst, frictionless):
    """Frictionless mechanisms are masses on springs: the closed loop is then linear in its
    drives (twice the thermal drives and tip forces, twice the response). With the drums' and
    rails' dry friction it is not (the test can fail: it does for friction on)."""
    sc, model, plant, k, n_sub, h, built = hst
    a, s1, lay = _fresh(built)
    if frictionless:
        a = a._replace(law=np.full_like(a.law, 2), count=np.zeros_like(a.count))
    a2 = a._replace(U=2.0 * a.U, G=2.0 * a.G)
    s2 = type(s1)(*[np.array(x, copy=True) for x in s1])
    s2.x[:] *= 2.0                                      # relaxed on the doubled drives
    s1.t[0] = s2.t[0] = 2000.0                           # where the drives change (orbit day)
    phi_rot = np.asarray(model.phi_cg)[3:6]
    th1, *_ = closed_loop_mechanisms(a, s1, lay, phi_rot, k, N_STEPS, FAR)
    th2, *_ = closed_loop_mechanisms(a2, s2, lay, phi_rot, k, N_STEPS, FAR)
    err = np.abs(th2 - 2.0 * th1).max() / np.abs(th2).max()
    if frictionless:
        assert err < 1e-9
    else:
        assert err > 1e-3


def test_mechanism_step_divides_the_control_period():
    for dt, hmax in ((0.025, 2e-3), (0.025, 1e-3), (0.01, 3e-3), (0.025, 0.05)):
        n, h = mechanism_step(dt, hmax)
        assert h <= hmax * (1 + 1e-12) and n * h == pytest.approx(dt, rel=1e-15)
        assert n == 1 or dt / (n - 1) > hmax


@pytest.mark.slow
def test_the_chain_flies_the_mechanisms_in_the_loop_and_says_so():
    from jitterlab.chain import run_chain

    sc = load_scenario("hst-1990-phase3", {"control.simulation_duration": 120.0})
    assert sc.control.mechanisms_in_loop
    r = run_chain(sc, until="control")
    sim = r.control.summary["simulation"]
    assert sim["closed_loop_path"] == "nonlinear+mechanisms" and "mechanisms" in sim["closed_loop_path_reason"]
    assert 0.0 < sim["peak_wheel_torque_fraction"] <= 1.0 + 1e-12
    assert sim["mechanisms"]["sub_steps"] * sim["mechanisms"]["step_s"] == pytest.approx(0.025, rel=1e-12)
    assert sim["mechanisms"]["pre_roll_s"] > 0
    ds = r.control.dataset
    assert ds.sizes["time"] == sim["steps"] and ds.sizes["wheel"] == 4
    body = np.column_stack([ds[f"torque_{a}"].values for a in ("V1", "V2", "V3")])
    from jitterlab.control.simulate import wheel_torques

    np.testing.assert_allclose(ds.wheel_torque.values, wheel_torques(sc.control.actuators, body), atol=1e-12)
