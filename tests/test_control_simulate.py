"""Closed-loop simulation: fast linear path, step-by-step nonlinear path, limit cycles (issue 6)."""

from __future__ import annotations

import numpy as np
import pytest

import control
from jitterlab.config import parse_section
from jitterlab.control import (ActuatorConfig, ControlConfig, ControllerConfig, SensorConfig, build_plant,
                               closed_loop, design_controller, design_controllers, detect_limit_cycle,
                               discretize_plant, pid_gains, reference_modal_model, simulate_closed_loop)
from jitterlab.control.config import ReferenceModeConfig, ReferencePlantConfig
from jitterlab.errors import InputError

DT = 0.025
J_HST = (36046.0, -706.0, 1491.0, -706.0, 86868.0, 449.0, 1491.0, 449.0, 93848.0)
MODES = (ReferenceModeConfig(frequency_hz=0.11, axis="V2", inertia_fraction=0.003, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=0.12, axis="V1", inertia_fraction=0.005, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=0.66, axis="V3", inertia_fraction=0.002, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=3.1, axis="V2", inertia_fraction=0.001, damping_ratio=0.01))
PHASE3 = {"filters": [{"frequency_hz": 0.11, "gain_db": 20.0, "damping_ratio": 0.2},
                      {"frequency_hz": 0.62, "gain_db": 16.0, "damping_ratio": 0.12}]}


@pytest.fixture(scope="module")
def setup():
    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=J_HST, modes=MODES)),
                    gyro_axes=[[1, 1, 1]])
    dp = discretize_plant(p, DT)
    cfg = parse_section(ControlConfig, {"controllers": {"phase3": PHASE3}, "active": "phase3"}, "[control]")
    k = design_controllers(cfg, p.inertia)["phase3"]
    return p, dp, k


def _inputs(n, k_loads, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    loads = np.zeros((n, k_loads))
    m = (t > 20) & (t < 80)
    loads[m, 0] = 0.02 * np.sin(0.5 * np.pi * (t[m] - 20) / 60)   # quarter-sine build-up (paper Fig. 21)
    loads[t >= 80, 0] = 0.02
    loads[:, 2] = 1e-3 * rng.standard_normal(n)
    dtau = np.zeros((n, 3))
    dtau[t > 150, 1] = 1e-3
    return t, loads, dtau


def test_linear_path_matches_forced_response_to_1e9(setup):
    p, dp, k = setup
    n = 12000
    t, loads, dtau = _inputs(n, p.n_loads)
    sens = SensorConfig(gyro_arw=1e-9, fgs_noise=1e-8, seed=3)
    ds = simulate_closed_loop(dp, k, t, loads=loads, torque_disturbance=dtau, sensors=sens)
    cl = closed_loop(dp, k)
    from jitterlab.control.sensors import sensor_noise

    nt, no = sensor_noise(sens, n, DT)
    u = np.hstack([loads, dtau, nt, no]).T
    ref = control.forced_response(cl.sys, T=t, U=u)
    y = np.asarray(ref.outputs)
    ours = np.vstack([ds[f"{v}_{a}"].values for v in ("attitude", "rate", "torque") for a in ("V1", "V2", "V3")])
    for j in range(9):   # per output, relative to that output's peak: rounding only
        assert np.max(np.abs(ours[j] - y[j])) <= 1e-9 * np.max(np.abs(y[j])), j
    g = ds["gyro_1"].values
    np.testing.assert_allclose(g, (ds.rate_V1 + ds.rate_V2 + ds.rate_V3).values / np.sqrt(3), rtol=1e-12)
    assert ds.attitude_V2.attrs["units"] == "rad" and ds.torque_V1.attrs["units"] == "N m"


def test_nonlinear_path_with_elements_off_equals_linear_path(setup):
    p, dp, k = setup
    t, loads, dtau = _inputs(8000, p.n_loads)
    lin = simulate_closed_loop(dp, k, t, loads=loads, torque_disturbance=dtau)
    nl = simulate_closed_loop(dp, k, t, loads=loads, torque_disturbance=dtau, nonlinear=True,
                              actuators=ActuatorConfig(torque_limit=1e9))
    for v in ("attitude_V2", "rate_V3", "torque_V1"):
        np.testing.assert_allclose(nl[v].values, lin[v].values, rtol=0, atol=1e-12 * np.abs(lin[v]).max())


def test_step_torque_steady_state_is_the_proportional_dc_gain():
    # without integral action a body-torque step d gives θ_ss = d / (J K_p) exactly (DC gain)
    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=(1e4, 0, 0, 0, 2e4, 0, 0, 0, 3e4))))
    cfg = ControllerConfig(integral_ratio=0.0)
    k = design_controller(cfg, "pd", p.inertia, DT)
    t = np.arange(6000) * DT
    d = np.zeros((t.size, 3))
    d[:, 1] = 2e-3
    ds = simulate_closed_loop(p, k, t, torque_disturbance=d)
    kp = pid_gains(cfg)[0]
    assert ds.attitude_V2.values[-1] == pytest.approx(2e-3 / (2e4 * kp), rel=1e-9)
    assert ds.torque_V2.values[-1] == pytest.approx(-2e-3, rel=1e-9)          # the wheel cancels d
    # with the integral the offset goes away
    k2 = design_controller(ControllerConfig(), "pid", p.inertia, DT)
    ds2 = simulate_closed_loop(p, k2, t, torque_disturbance=d)
    assert abs(ds2.attitude_V2.values[-1]) < 1e-3 * np.abs(ds2.attitude_V2.values).max()


def test_saturation_bounds_the_torque_and_friction_is_cancelled(setup):
    p, dp, k = setup
    t = np.arange(12000) * DT
    d = np.zeros((t.size, 3))
    d[t > 1, 0] = 0.5
    act = ActuatorConfig(torque_limit=0.2, friction_torque=0.01, wheel_bias_speed=50.0)
    ds = simulate_closed_loop(dp, k, t, torque_disturbance=d * 0.1, actuators=act, nonlinear=True)
    # bias wheel speed keeps sign(Ω) = +1: bearing friction is a constant +f on the body, which the
    # integrator cancels: commanded torque -> -(f + d), body torque incl. friction -> -d
    assert np.all(np.abs(ds.torque_V1.values - 0.01) <= 0.2 + 1e-15)
    assert ds.torque_V1.values[-1] == pytest.approx(-0.05, rel=1e-4)
    big = simulate_closed_loop(dp, k, t, torque_disturbance=d * 2.0, actuators=act, nonlinear=True)
    assert np.max(np.abs(big.torque_V1.values - 0.01)) == pytest.approx(0.2, rel=1e-12)  # saturated
    assert abs(big.attitude_V1.values[-1]) > 1e-3  # 1 N·m against a 0.2 N·m wheel: runaway


def test_torque_quantisation_makes_a_limit_cycle():
    """An integrating loop behind a coarse torque quantiser hunts between levels (FPW §13)."""
    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=(1e4, 0, 0, 0, 1e4, 0, 0, 0, 1e4))))
    k = design_controller(ControllerConfig(), "pid", p.inertia, DT)
    t = np.arange(int(1200 / DT)) * DT
    d = np.zeros((t.size, 3))
    d[:, 1] = 1e-3     # a constant torque between two quantiser levels that the integrator must hold
    quiet = SensorConfig(gyro_arw=0, fgs_noise=0)
    ds = simulate_closed_loop(p, k, t, torque_disturbance=d, sensors=quiet, nonlinear=True,
                              actuators=ActuatorConfig(torque_lsb=1e-2))
    lc = detect_limit_cycle(t, ds.attitude_V2.values)
    assert lc.detected and 1.0 < lc.period_s < 100.0 and 0.9 < lc.growth_ratio < 1.1
    # the torque alternates between the two levels around the 1 mN·m it has to cancel
    tail = ds.torque_V2.values[-8000:]
    assert set(np.round(tail / 1e-2).astype(int)) <= {-1, 0}
    assert np.mean(tail) == pytest.approx(-1e-3, rel=0.05)
    # the same loop without the quantiser settles: no limit cycle
    ds0 = simulate_closed_loop(p, k, t, torque_disturbance=d, sensors=quiet, nonlinear=True)
    assert not detect_limit_cycle(t, ds0.attitude_V2.values, min_amplitude=1e-3 * lc.amplitude).detected


def test_limit_cycle_detector_on_known_signals():
    t = np.arange(0, 400, DT)
    x = 3e-9 * np.sin(2 * np.pi * t / 11.0) + 1e-6
    lc = detect_limit_cycle(t, x)
    assert lc.detected and lc.period_s == pytest.approx(11.0, rel=1e-3) and lc.amplitude == pytest.approx(3e-9, rel=1e-3)
    decay = np.exp(-t / 30) * np.sin(2 * np.pi * t / 11.0)
    assert not detect_limit_cycle(t, decay).detected
    noise = np.random.default_rng(0).standard_normal(t.size)
    assert not detect_limit_cycle(t, noise).detected


@pytest.mark.parametrize("kw, word", [
    ({"loads": np.zeros((10, 1))}, "loads"),
    ({"torque_disturbance": np.zeros((10, 2))}, "torque_disturbance"),
])
def test_bad_simulation_inputs_name_the_argument(setup, kw, word):
    p, dp, k = setup
    with pytest.raises(InputError, match=word):
        simulate_closed_loop(dp, k, np.arange(10) * DT, **kw)


def test_time_grid_must_be_at_the_control_rate(setup):
    p, dp, k = setup
    with pytest.raises(InputError, match="control period"):
        simulate_closed_loop(dp, k, np.arange(10) * 0.1)


def test_anti_windup_limits_the_overshoot_after_saturation():
    """A 5 s torque pulse beyond the wheel limit: without anti-windup the wound-up integrator drives
    the saturated loop into a growing oscillation; with it the loop recovers (conditional
    integration, Åström & Hägglund §3.5)."""
    from jitterlab.control.simulate import nonlinear_response

    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=(1e4, 0, 0, 0, 1e4, 0, 0, 0, 1e4))))
    k = design_controller(ControllerConfig(), "pid", p.inertia, DT)
    dp = discretize_plant(p, DT)
    n = int(200 / DT)
    t = np.arange(n) * DT
    d = np.zeros((n, 3))
    d[(t > 10) & (t < 15), 0] = 1.0      # 1 N·m against a 0.5 N·m wheel
    act = ActuatorConfig(torque_limit=0.5)
    z = np.zeros((n, 3))
    th_aw, _, tau_aw, _ = nonlinear_response(dp, k, np.zeros((n, 0)), d, z, z, act, anti_windup=True)
    th_wu, _, tau_wu, _ = nonlinear_response(dp, k, np.zeros((n, 0)), d, z, z, act, anti_windup=False)
    assert np.max(np.abs(tau_aw[:, 0])) == pytest.approx(0.5) and np.max(np.abs(tau_wu[:, 0])) == pytest.approx(0.5)
    during = t <= 15.0
    np.testing.assert_allclose(th_aw[during, 0], th_wu[during, 0], rtol=1e-9, atol=0)  # saturated alike
    # rigid-body bound on the excursion: 0.5 N·m net for 5 s, then braking at 0.5 N·m
    a = 0.5 / 1e4
    assert th_aw[:, 0].max() == pytest.approx(0.5 * a * 25 + (a * 5) ** 2 / (2 * a), rel=0.15)
    assert abs(th_aw[-1, 0]) < 1e-3 * th_aw[:, 0].max()                 # recovers and settles
    late = t > 100
    assert np.abs(th_wu[late, 0]).max() > 10 * th_aw[:, 0].max()        # wound up: growing oscillation


def test_first_phase1_design_limit_cycles_under_saturation_and_the_second_does_not():
    """Paper: the initial phase-1 compensator 'showed undesirable limit-cycle behavior under some
    conditions'; the second phase-1 design did not. Here the §2.3 dipole (phase1-initial) makes
    the loop conditionally stable with a lower gain margin of ~9 dB near 0.18 Hz; a torque pulse
    that saturates the 0.8 N·m wheels lowers the describing-function gain below it and the loop
    locks into a ~9 s (≈0.11 Hz) limit cycle, while the phase-rotated resonant phase1 recovers."""
    from jitterlab.config import load_scenario
    from jitterlab.control import analyze_controller
    from jitterlab.control.simulate import nonlinear_response

    cfg = load_scenario("hst-1990").control
    p = build_plant(reference_modal_model(cfg.reference_plant))
    dp = discretize_plant(p, DT)
    ks = design_controllers(cfg, p.inertia)
    n = int(1500 / DT)
    t = np.arange(n) * DT
    d = np.zeros((n, 3))
    d[(t > 10) & (t < 20), 1] = 5.0
    z = np.zeros((n, 3))
    act = ActuatorConfig(torque_limit=0.8)
    res = {}
    for name in ("phase1-initial", "phase1"):
        th, _, _, _ = nonlinear_response(dp, ks[name], np.zeros((n, p.n_loads)), d, z, z, act)
        res[name] = detect_limit_cycle(t, th[:, 1])
    lower = analyze_controller(dp, ks["phase1-initial"], cfg).summary["lower_gain_margin_db"]
    assert -12.0 < lower < -6.0
    lc = res["phase1-initial"]
    assert lc.detected and 7.0 < lc.period_s < 11.0 and lc.amplitude > 1e-6   # sustained, ≈0.1 Hz
    assert not res["phase1"].detected


# --- initial state: the closed loop's equilibrium under the first sample's loads -------------

def _const_loads(p, n):
    loads = np.zeros((n, p.n_loads))
    loads[:, 0] = 0.02      # a static modal load (e.g. thermal bending) present from t = 0
    loads[:, 2] = -0.01
    dtau = np.zeros((n, 3))
    dtau[:, 1] = 1e-3       # and a constant body torque (gravity gradient, say)
    return loads, dtau


@pytest.mark.parametrize("nonlinear", [False, True])
def test_equilibrium_start_gives_a_flat_response_to_a_constant_load(setup, nonlinear):
    p, dp, k = setup
    n = 4000
    t = np.arange(n) * DT
    loads, dtau = _const_loads(p, n)
    eq = simulate_closed_loop(dp, k, t, loads=loads, torque_disturbance=dtau, initial="equilibrium",
                              nonlinear=nonlinear)
    rest = simulate_closed_loop(dp, k, t, loads=loads, torque_disturbance=dtau, nonlinear=nonlinear)
    for a in ("V1", "V2", "V3"):
        th_eq = eq[f"attitude_{a}"].values
        th_rest = rest[f"attitude_{a}"].values
        # from rest the step rings (a physical start-up transient, ≫ 1e-9 rad) ...
        swing_rest = np.ptp(th_rest)
        # ... from the fixed point nothing moves: only rounding of (I − A)⁻¹ B u0 (1e-12 relative)
        assert np.ptp(th_eq) < 1e-9 * swing_rest, a
        assert np.ptp(eq[f"torque_{a}"].values) < 1e-9 * max(np.ptp(rest[f"torque_{a}"].values), 1e-30), a
    assert swing_rest > 0
    # the integrator holds the attitude at zero and the torque balances the body torque
    assert np.max(np.abs(eq.attitude_V2.values)) < 1e-12
    assert eq.torque_V2.values[0] == pytest.approx(-1e-3, rel=1e-9)
    # from rest the lightly damped modes (ζ = 0.005) still ring after 100 s: torque swings ≫ 1 mN·m
    assert np.ptp(rest.torque_V2.values[n // 2:]) > 10 * 1e-3
    assert eq.attrs["initial_state"] == "equilibrium" and rest.attrs["initial_state"] == "rest"


def test_equilibrium_start_makes_a_slow_periodic_load_periodic_from_the_first_cycle(setup):
    p, dp, k = setup
    P = 200.0                       # [s] load period, ≫ the loop's ~30 s slowest time constant
    n = int(round(2 * P / DT))
    t = np.arange(n) * DT
    loads = np.zeros((n, p.n_loads))
    # a large static part plus a slow periodic part (like thermal bending around the orbit)
    loads[:, 0] = 0.02 + 0.005 * np.cos(2 * np.pi * t / P)
    eq = simulate_closed_loop(dp, k, t, loads=loads, initial="equilibrium")
    rest = simulate_closed_loop(dp, k, t, loads=loads)
    m = n // 2
    for key in ("attitude_V2", "torque_V2"):
        x, r = eq[key].values, rest[key].values
        # cycle 1 vs cycle 2: from rest the step of the static load rings the 0.11 Hz mode
        # (ζ = 0.005, ~300 s decay) into the second cycle; from the fixed point only the
        # quasi-static lag of the slow part is missing, three orders of magnitude less
        # (measured ratio ~1e-3 for the attitude, 3e-4 for the torque)
        d_eq = np.max(np.abs(x[:m] - x[m:2 * m]))
        d_rest = np.max(np.abs(r[:m] - r[m:2 * m]))
        assert d_eq < 1e-2 * d_rest, key
        # and cycle 2 of the equilibrium start stays within its own swing of cycle 1
        assert d_eq <= np.ptp(x[m:]) * 1.0 + 1e-12, key


def test_initial_state_option_is_checked(setup):
    p, dp, k = setup
    t = np.arange(10) * DT
    with pytest.raises(InputError, match="initial"):
        simulate_closed_loop(dp, k, t, initial="periodic-ish")
