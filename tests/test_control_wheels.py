"""Reaction-wheel assembly in the nonlinear closed loop: geometry, minimum-norm split, saturation
that keeps the body-torque direction, per-wheel limits, speed and friction, the "auto" path."""

from __future__ import annotations

import numpy as np
import pytest

from jitterlab.cli import main
from jitterlab.config import parse_section
from jitterlab.control import (ActuatorConfig, ControlConfig, ControllerConfig, build_plant, design_controller,
                               design_controllers, discretize_plant, reference_modal_model, simulate_closed_loop)
from jitterlab.control.config import ReferenceModeConfig, ReferencePlantConfig, hst_wheel_axes
from jitterlab.control.simulate import (FRIC_EPS, LINEAR_TORQUE_MARGIN, linear_response, nonlinear_response,
                                        peak_wheel_torque_fraction, wheel_torques)
from jitterlab.errors import InputError

DT = 0.025
J_HST = (36046.0, -706.0, 1491.0, -706.0, 86868.0, 449.0, 1491.0, 449.0, 93848.0)
MODES = (ReferenceModeConfig(frequency_hz=0.11, axis="V2", inertia_fraction=0.003, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=0.66, axis="V3", inertia_fraction=0.002, damping_ratio=0.005))
PHASE3 = {"filters": [{"frequency_hz": 0.11, "gain_db": 20.0, "damping_ratio": 0.2},
                      {"frequency_hz": 0.62, "gain_db": 16.0, "damping_ratio": 0.06}]}
HST4 = ActuatorConfig(wheel_set="hst-skewed")


@pytest.fixture(scope="module")
def setup():
    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=J_HST, modes=MODES)))
    dp = discretize_plant(p, DT)
    cfg = parse_section(ControlConfig, {"controllers": {"phase3": PHASE3}, "active": "phase3"}, "[control]")
    k = design_controllers(cfg, p.inertia)["phase3"]
    return p, dp, k


def _pulse(n, axis_torque):
    t = np.arange(n) * DT
    d = np.zeros((n, 3))
    m = (t > 5) & (t < 15)
    d[m] = axis_torque
    return t, d


# --- geometry and the minimum-norm split --------------------------------------------------------

def test_hst_pyramid_is_four_unit_axes_at_the_skew_angle_and_spans_the_body():
    A = np.array(hst_wheel_axes(20.0))
    np.testing.assert_allclose(np.linalg.norm(A, axis=1), 1.0, rtol=1e-15)
    np.testing.assert_allclose(np.degrees(np.arcsin(A[:, 0])), 20.0, rtol=1e-12)   # out of the V2-V3 plane
    assert np.linalg.matrix_rank(A) == 3
    # any three wheels still span the body (one may fail)
    for drop in range(4):
        assert np.linalg.matrix_rank(np.delete(A, drop, axis=0)) == 3


def test_minimum_norm_split_gives_the_torque_and_is_orthogonal_to_the_null_space():
    tau = np.array([[0.0, 0.0, 1.0], [0.3, -0.2, 0.5]])
    w = wheel_torques(HST4, tau)
    A = HST4.spin_axes().T
    np.testing.assert_allclose(w @ A.T, tau, atol=1e-15)            # A w = τ
    null = np.linalg.svd(A)[2][-1]                                     # the pyramid's one null direction
    np.testing.assert_allclose(w @ null, 0.0, atol=1e-15)             # minimum norm: no null-space part
    # analytic: a V3 torque T needs |w_i| = T / (2√2 cos β) on every wheel
    b = np.radians(20.0)
    np.testing.assert_allclose(np.abs(w[0]), 1.0 / (2 * np.sqrt(2) * np.cos(b)), rtol=1e-14)
    # a V1 torque: T / (4 sin β) on every wheel
    np.testing.assert_allclose(np.abs(wheel_torques(HST4, [[1.0, 0, 0]])[0]), 1 / (4 * np.sin(b)), rtol=1e-14)
    # per-axis wheels: the split is the identity
    np.testing.assert_allclose(wheel_torques(ActuatorConfig(), tau), tau, atol=0)


# --- the nonlinear path against the linear one and an independent implementation ------------------

@pytest.mark.parametrize("wheel_set", ["per-axis", "hst-skewed"])
def test_four_wheel_nonlinear_path_far_from_the_limits_equals_the_linear_path(setup, wheel_set):
    p, dp, k = setup
    n = 6000
    t, d = _pulse(n, [0.02, -0.05, 0.08])
    loads = np.zeros((n, p.n_loads))
    lin = simulate_closed_loop(dp, k, t, torque_disturbance=d, initial="rest")
    act = ActuatorConfig(wheel_set=wheel_set, torque_limit=1e6)
    nl = simulate_closed_loop(dp, k, t, loads=loads, torque_disturbance=d, actuators=act, nonlinear=True)
    for v in ("attitude_V1", "attitude_V2", "rate_V3", "torque_V3"):
        np.testing.assert_allclose(nl[v].values, lin[v].values, rtol=0, atol=1e-12 * np.abs(lin[v]).max())
    assert nl.attrs["saturated_fraction"] == 0.0
    # the wheels' torques are the minimum-norm split of the body torque
    body = np.column_stack([nl[f"torque_{a}"].values for a in ("V1", "V2", "V3")])
    np.testing.assert_allclose(nl.wheel_torque.values, wheel_torques(act, body), atol=1e-15)


def _reference_loop(dp, k, d, act, steps):
    """The nonlinear loop written out step by step in plain numpy (no noise, no loads)."""
    Ac, Bc, Cc, integ = k.blocks()
    S = act.spin_axes()
    P = np.linalg.pinv(S.T)
    lim = act.wheel_torque_limits()
    R = dp.plant.phi_rot
    n = dp.plant.n_modes
    q, v = np.zeros(n), np.zeros(n)
    xc = np.zeros(Ac.shape[:2])
    W = np.full(S.shape[0], act.wheel_bias_speed)
    out_th, out_w = [], []
    for s in range(steps):
        th, om = R @ q, R @ v
        y = np.concatenate([th, om])
        c = np.einsum("baj,bj->a", Cc, xc)
        w = P @ c
        sc = min(1.0, float(np.min(lim / np.maximum(np.abs(w), 1e-300))))
        w = w * sc
        if act.torque_lsb > 0:
            w = np.clip(act.torque_lsb * np.round(w / act.torque_lsb), -lim, lim)
        new = np.einsum("bjl,bl->bj", Ac, xc) + np.einsum("bjc,c->bj", Bc, y)
        for b in range(Ac.shape[0]):
            i0 = integ[b]
            if i0 >= 0 and sc < 1.0 and c[b] != 0.0:
                push = (new[b, i0] - xc[b, i0]) * (-1.0 if Bc[b, i0, b] > 0 else 1.0)
                if push * np.sign(c[b]) > 0:
                    new[b, i0] = xc[b, i0]
        xc = new
        f = act.friction_torque * np.tanh(W / FRIC_EPS)
        W = W + DT * (-w - f) / act.wheel_inertia
        tb = S.T @ (w + f)
        g = R.T @ (tb + d[s])
        q, v = (dp.Ad[:, 0, 0] * q + dp.Ad[:, 0, 1] * v + dp.gamma[:, 0] * g,
                dp.Ad[:, 1, 0] * q + dp.Ad[:, 1, 1] * v + dp.gamma[:, 1] * g)
        out_th.append(th)
        out_w.append(W.copy())
    return np.array(out_th), np.array(out_w)


def test_saturated_four_wheel_loop_equals_an_independent_step_by_step_implementation(setup):
    p, dp, k = setup
    n = 1200
    _, d = _pulse(n, [0.3, 1.5, -2.0])       # beyond the 0.8 N·m wheels: saturates for seconds
    act = ActuatorConfig(wheel_set="hst-skewed", friction_torque=0.005, wheel_bias_speed=2.0, torque_lsb=1e-3)
    z = np.zeros((n, 3))
    th, _, _, ws, wh = nonlinear_response(dp, k, np.zeros((n, p.n_loads)), d, z, z, act, wheels=True)
    th_ref, ws_ref = _reference_loop(dp, k, d, act, n)
    assert wh.saturated_fraction > 0.05
    np.testing.assert_allclose(th, th_ref, rtol=0, atol=1e-9 * np.abs(th_ref).max())
    np.testing.assert_allclose(ws, ws_ref, rtol=0, atol=1e-9 * np.abs(ws_ref).max())


def test_saturation_scales_the_whole_command_so_the_body_torque_keeps_its_direction(setup):
    p, dp, k = setup
    n = 2000
    _, d = _pulse(n, [0.0, 2.0, -3.0])
    act = ActuatorConfig(wheel_set="hst-skewed", torque_limit=0.8)
    z = np.zeros((n, 3))
    *_, wh = nonlinear_response(dp, k, np.zeros((n, p.n_loads)), d, z, z, act, wheels=True)
    sat = wh.scale < 1.0
    assert sat.sum() > 40
    w = wh.torque[sat]
    # the most loaded wheel sits exactly at its limit, none beyond
    np.testing.assert_allclose(np.abs(w).max(axis=1), 0.8, rtol=1e-12)
    assert wh.peak_torque_fraction == pytest.approx(1.0, rel=1e-12)
    # the saturated wheel torques are still a minimum-norm split (a scaled one): no null-space
    # part, so their body torque is the command scaled; clipping the wheels one by one would add one
    null = np.linalg.svd(act.spin_axes().T)[2][-1]
    np.testing.assert_allclose(w @ null, 0.0, atol=1e-12)


def test_each_wheel_saturates_at_its_own_limit(setup):
    p, dp, k = setup
    n = 1600
    _, d = _pulse(n, [0.0, 0.0, -2.0])
    wheels = [{"spin_axis": list(a)} for a in hst_wheel_axes(20.0)]
    wheels[2]["torque_limit"] = 0.2                                      # a weak wheel
    act = parse_section(ActuatorConfig, {"wheel_set": "custom", "wheels": wheels}, "[control.actuators]")
    np.testing.assert_allclose(act.wheel_torque_limits(), [0.8, 0.8, 0.2, 0.8])
    z = np.zeros((n, 3))
    *_, wh = nonlinear_response(dp, k, np.zeros((n, p.n_loads)), d, z, z, act, wheels=True)
    frac = np.abs(wh.torque) / wh.torque_limits
    assert frac.max() == pytest.approx(1.0, rel=1e-12)
    # the V3 command loads all four wheels alike, so the weak wheel is the one that limits
    assert np.all(np.argmax(frac[wh.scale < 1.0], axis=1) == 2)
    # and the scaling holds the strong wheels near its level (the command is V3 plus the small
    # V1/V2 of the inertia products), far below their own 0.8 N·m
    assert 0.2 <= np.abs(wh.torque[:, [0, 1, 3]]).max() < 0.25


def test_wheel_speeds_integrate_the_motor_torque_and_friction_is_cancelled(setup):
    p, dp, k = setup
    n = 8000
    t = np.arange(n) * DT
    d = np.zeros((n, 3))
    d[t > 1, 2] = 0.05
    act = ActuatorConfig(wheel_set="hst-skewed", friction_torque=0.01, wheel_bias_speed=50.0)
    z = np.zeros((n, 3))
    th, _, tau, ws, wh = nonlinear_response(dp, k, np.zeros((n, p.n_loads)), d, z, z, act, wheels=True)
    # each wheel: I dΩ/dt = −(motor torque + friction), friction constant at sign(Ω) = +1
    dW = np.cumsum(-(wh.torque + 0.01) * DT / act.wheel_inertia, axis=0)
    np.testing.assert_allclose(ws - 50.0, dW, rtol=0, atol=1e-9 * np.abs(dW).max())
    # the integrators cancel the disturbance and the friction: body torque -> −d
    np.testing.assert_allclose(tau[-1], [0.0, 0.0, -0.05], atol=1e-4 * 0.05)
    assert abs(th[-1, 2]) < 1e-3 * np.abs(th[:, 2]).max()


def test_anti_windup_works_through_the_four_wheel_scaling():
    """As the per-axis test: a torque pulse beyond the wheels, with and without conditional
    integration; through the scaled four-wheel command the wound-up loop diverges, the other
    recovers."""
    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=(1e4, 0, 0, 0, 1e4, 0, 0, 0, 1e4))))
    k = design_controller(ControllerConfig(), "pid", p.inertia, DT)
    dp = discretize_plant(p, DT)
    n = int(200 / DT)
    t = np.arange(n) * DT
    d = np.zeros((n, 3))
    d[(t > 10) & (t < 15), 2] = 1.0
    act = ActuatorConfig(wheel_set="hst-skewed", torque_limit=0.2)   # V3 capacity 2√2·0.2·cos20° = 0.53 N·m
    z = np.zeros((n, 3))
    th_aw, *_ = nonlinear_response(dp, k, np.zeros((n, 0)), d, z, z, act, anti_windup=True)
    th_wu, *_ = nonlinear_response(dp, k, np.zeros((n, 0)), d, z, z, act, anti_windup=False)
    assert abs(th_aw[-1, 2]) < 1e-3 * np.abs(th_aw[:, 2]).max()
    assert np.abs(th_wu[t > 100, 2]).max() > 10 * np.abs(th_aw[:, 2]).max()


def test_sub_stepping_the_plant_equals_one_step_per_period(setup):
    p, dp, k = setup
    n = 3000
    _, d = _pulse(n, [0.1, 1.2, -1.5])
    z = np.zeros((n, 3))
    a = nonlinear_response(dp, k, np.zeros((n, p.n_loads)), d, z, z, HST4)
    b = nonlinear_response(dp, k, np.zeros((n, p.n_loads)), d, z, z, HST4, n_sub=25)
    for x, y in zip(a, b):
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-9 * np.abs(x).max())


# --- the "auto" path ------------------------------------------------------------------------------

def test_auto_path_keeps_the_linear_run_within_the_limits_and_flies_the_limits_beyond(setup):
    p, dp, k = setup
    n = 3000
    t, small = _pulse(n, [0.0, 0.1, -0.2])
    ds = simulate_closed_loop(dp, k, t, torque_disturbance=small, actuators=HST4, nonlinear="auto")
    lin = simulate_closed_loop(dp, k, t, torque_disturbance=small)
    assert ds.attrs["closed_loop_path"] == "linear"
    assert ds.attrs["peak_wheel_torque_fraction"] <= LINEAR_TORQUE_MARGIN
    np.testing.assert_array_equal(ds.attitude_V3.values, lin.attitude_V3.values)
    _, big = _pulse(n, [0.0, 1.5, -2.0])
    ds = simulate_closed_loop(dp, k, t, torque_disturbance=big, actuators=HST4, nonlinear="auto")
    assert ds.attrs["closed_loop_path"] == "nonlinear" and "0.95" in ds.attrs["closed_loop_path_reason"]
    assert ds.attrs["linear_peak_wheel_torque_fraction"] > 1.0
    assert ds.attrs["peak_wheel_torque_fraction"] == pytest.approx(1.0, rel=1e-12)
    assert np.abs(ds.wheel_torque.values).max() <= 0.8 * (1 + 1e-12)
    # a nonlinear element switched on sends the run to the nonlinear path whatever the torque
    fr = ActuatorConfig(wheel_set="hst-skewed", friction_torque=1e-3)
    ds = simulate_closed_loop(dp, k, t, torque_disturbance=small, actuators=fr, nonlinear="auto")
    assert ds.attrs["closed_loop_path"] == "nonlinear" and "friction_torque" in ds.attrs["closed_loop_path_reason"]


def test_peak_wheel_torque_fraction_of_a_linear_history():
    tau = np.array([[0.0, 0.0, 1.0]])
    b = np.radians(20.0)
    assert peak_wheel_torque_fraction(HST4, tau) == pytest.approx(1 / (2 * np.sqrt(2) * np.cos(b)) / 0.8, rel=1e-14)
    assert peak_wheel_torque_fraction(ActuatorConfig(), tau) == pytest.approx(1 / 0.8, rel=1e-15)


# --- input checks ---------------------------------------------------------------------------------

@pytest.mark.parametrize("table, words", [
    ({"wheel_set": "custom"}, "wheels: wheel_set 'custom' needs"),
    ({"wheel_set": "custom", "wheels": [{"spin_axis": [1, 0, 0]}, {"spin_axis": [0, 1, 0]},
                                        {"spin_axis": [0.6, 0.8, 0]}]}, "rank 3"),
    ({"wheel_set": "custom", "wheels": [{"spin_axis": [1, 0, 0]}, {"spin_axis": [0, 2, 0]},
                                        {"spin_axis": [0, 0, 1]}]}, "wheels[1]: spin_axis: expected a unit vector"),
    ({"wheel_set": "custom", "wheels": [{"spin_axis": [1, 0]}] * 3}, "spin_axis: expected three"),
    ({"wheel_set": "custom", "wheels": [{"spin_axis": [1, 0, 0]}] * 17}, "at most 16 wheels"),
    ({"wheel_set": "custom", "wheels": [{"spin_axis": [1, 0, 0], "torque_limit": -1}] * 3}, "torque_limit"),
    ({"wheels": [{"spin_axis": [1, 0, 0]}]}, "only with wheel_set = 'custom'"),
    ({"wheel_set": "hst-skewed", "skew_angle_deg": 95.0}, "skew_angle_deg"),
    ({"wheel_set": "tetrahedron"}, "wheel_set"),
])
def test_bad_wheel_sets_are_refused_by_name(table, words):
    with pytest.raises(InputError) as e:
        parse_section(ActuatorConfig, table, "[control.actuators]")
    assert words in str(e.value) and "[control.actuators]" in str(e.value)


def test_a_bad_wheel_set_on_the_command_line_exits_2(capsys):
    rc = main(["control", "hst-1990", "--json", "--set", "control.actuators.wheel_set=custom"])
    out, err = capsys.readouterr()
    assert rc == 2 and "wheels" in err and "Traceback" not in err and out == ""


def _as_mimo(k):
    """The per-axis controller `k` as one MIMO block (no PID integrator index)."""
    import control as ct
    import scipy.linalg

    from jitterlab.control.controllers import DiscreteController

    A, B, C, _ = k.blocks()
    sys = ct.ss(scipy.linalg.block_diag(*A), np.vstack(list(B)), np.hstack(list(C)), np.zeros((3, 6)), k.dt)
    return DiscreteController(name="mimo", config=None, dt=k.dt, sys=sys, gains=np.full((3, 3), np.nan),
                              filter_phases_deg=(), axis_shaping=(), integrator_states=(-1,))


def test_a_mimo_controller_gets_anti_windup_on_its_integrating_modes():
    """The PID as one MIMO block (no integrator index): its three integrators are found as the
    eigenvalue-1 modes and held like the PID's, so it recovers from the same saturating pulse as
    the per-axis PID with conditional integration, and winds up without."""
    from jitterlab.control.simulate import integrator_modes

    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=(1e4, 0, 0, 0, 1e4, 0, 0, 0, 1e4))))
    k = design_controller(ControllerConfig(), "pid", p.inertia, DT)
    km = _as_mimo(k)
    Ac, Bc, Cc, integ = km.blocks()
    assert integ.tolist() == [-1] and integrator_modes(Ac, Cc, integ)[3].tolist() == [3]
    assert integrator_modes(*k.blocks()[0::2], k.blocks()[3])[3].tolist() == [0, 0, 0]   # PID: its own rule
    dp = discretize_plant(p, DT)
    n = int(200 / DT)
    t = np.arange(n) * DT
    d = np.zeros((n, 3))
    d[(t > 10) & (t < 15), 0] = 1.0
    act = ActuatorConfig(torque_limit=0.5)
    z = np.zeros((n, 3))
    th_pid, *_ = nonlinear_response(dp, k, np.zeros((n, 0)), d, z, z, act)
    th_aw, *_ = nonlinear_response(dp, km, np.zeros((n, 0)), d, z, z, act)
    th_wu, *_ = nonlinear_response(dp, km, np.zeros((n, 0)), d, z, z, act, anti_windup=False)
    assert abs(th_aw[-1, 0]) < 1e-3 * np.abs(th_aw[:, 0]).max()
    np.testing.assert_allclose(th_aw[:, 0].max(), th_pid[:, 0].max(), rtol=0.05)
    assert np.abs(th_wu[t > 100, 0]).max() > 10 * np.abs(th_aw[:, 0]).max()
