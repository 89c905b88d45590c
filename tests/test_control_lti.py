"""The user's own controllers: any python-control LTI, per axis or MIMO, API and scenario.

References: python-control's own state-space evaluation and frequency-response margins
(``stability_margins`` on an FRD) of the same loop, the designed PID controller it must
reproduce when given as an LTI, and the linear simulation path against the nonlinear one.
"""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from jitterlab.config import load_scenario, parse_section
from jitterlab.control import (ControlConfig, ControllerConfig, DiscreteController, analyze_controller,
                               build_plant, control_summary, design_controller, discretize_plant,
                               lti_controller, loop_transfer, reference_modal_model, simulate_closed_loop)
from jitterlab.control.config import ReferenceModeConfig, ReferencePlantConfig
from jitterlab.errors import InputError

DT = 0.025
AXES = ("V1", "V2", "V3")
J_HST = (36046.0, -706.0, 1491.0, -706.0, 86868.0, 449.0, 1491.0, 449.0, 93848.0)
MODES = (ReferenceModeConfig(frequency_hz=0.11, axis="V2", inertia_fraction=0.003, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=0.66, axis="V3", inertia_fraction=0.002, damping_ratio=0.005))
WN, ZETA, RATIO, TAU = 2 * np.pi * 0.2, 0.7, 0.1, 1.0 / (2 * np.pi * 5.0)


def _pid_s(J):
    """K(s) = J (K_d s² + K_p s + K_i) / (s (τ s + 1)): a PID with a first-order roll-off [N·m/rad]."""
    kp, kd, ki = WN**2, 2 * ZETA * WN, RATIO * WN**3
    return control.tf([J * kd, J * kp, J * ki], [TAU, 1.0, 0.0])


@pytest.fixture(scope="module")
def dplant():
    return discretize_plant(build_plant(reference_modal_model(ReferencePlantConfig(inertia=J_HST, modes=MODES))), DT)


@pytest.fixture(scope="module")
def cfg():
    return parse_section(ControlConfig, {"f_min_hz": 1e-3, "n_frequencies": 4000}, "[control]")


@pytest.fixture(scope="module")
def per_axis(dplant):
    J = np.diag(dplant.plant.inertia)
    return lti_controller({a: _pid_s(J[i]) for i, a in enumerate(AXES)}, "mine", DT)


def _pc_margins(dplant, k, axis, f_hz):
    """python-control's frequency-response margins of jitterlab's loop, from python-control's own
    evaluation of the loop's state space."""
    L = loop_transfer(dplant, k, axis)
    w = 2 * np.pi * f_hz
    frd = control.frd(L.frequency_response(w).complex.reshape(-1), w)
    gm, pm, _, wpc, wgc, _ = control.stability_margins(frd)
    return 20 * np.log10(gm), pm, wpc / (2 * np.pi), wgc / (2 * np.pi)


@pytest.mark.parametrize("axis", AXES)
def test_lti_margins_equal_python_control_frequency_response_margins(dplant, cfg, per_axis, axis):
    a = analyze_controller(dplant, per_axis, cfg)
    m = a.margins[axis]
    gm_db, pm, f_pc, f_gc = _pc_margins(dplant, per_axis, axis, a.response.f_hz)
    # python-control interpolates its FRD with a cubic spline between the grid points
    # (Δf/f ≈ 0.25 %), jitterlab refines on the exact response: they agree far below 1e-6.
    assert np.isfinite(m.gain_margin_db) and np.isfinite(m.phase_margin_deg)
    assert m.gain_margin_db == pytest.approx(gm_db, abs=1e-6)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-6)
    assert m.gain_margin_frequency_hz == pytest.approx(f_pc, rel=1e-6)
    assert m.phase_margin_frequency_hz == pytest.approx(f_gc, rel=1e-6)
    assert a.summary["kind"] == "lti" and a.summary["mimo"] is False


def test_lti_sensitivity_is_one_over_one_plus_loop_from_python_control(dplant, cfg, per_axis):
    a = analyze_controller(dplant, per_axis, cfg)
    fd = np.asarray(cfg.disturbance_frequencies_hz)
    for i, ax in enumerate(AXES):
        L = loop_transfer(dplant, per_axis, ax).frequency_response(2 * np.pi * fd).complex.reshape(-1)
        np.testing.assert_allclose(a.sensitivity_db[:, i], -20 * np.log10(np.abs(1 + L)), atol=1e-9)


def test_mimo_block_diagonal_equals_per_axis(dplant, cfg, per_axis):
    J = np.diag(dplant.plant.inertia)
    mimo = lti_controller(control.append(*[_pid_s(J[i]) for i in range(3)]), "mimo", DT)
    assert mimo.is_mimo and not per_axis.is_mimo
    a, b = analyze_controller(dplant, per_axis, cfg), analyze_controller(dplant, mimo, cfg)
    # the two are discretised through different realisations (transfer function vs state
    # space), which round differently at the 1e-10 level of the loop gain
    for ax in AXES:
        assert b.margins[ax].gain_margin_db == pytest.approx(a.margins[ax].gain_margin_db, abs=1e-7)
        assert b.margins[ax].phase_margin_deg == pytest.approx(a.margins[ax].phase_margin_deg, abs=1e-7)
    t = np.arange(2000) * DT
    d = np.zeros((t.size, 3))
    d[:, 1] = 1e-3 * np.sin(2 * np.pi * 0.11 * t)
    sa = simulate_closed_loop(dplant, per_axis, t, torque_disturbance=d)
    sb = simulate_closed_loop(dplant, mimo, t, torque_disturbance=d)
    scale = float(np.max(np.abs(sa.attitude_V2)))
    for ax in AXES:
        np.testing.assert_allclose(sb[f"attitude_{ax}"], sa[f"attitude_{ax}"], atol=1e-7 * scale)


def test_mimo_controller_linear_and_nonlinear_paths_agree(dplant):
    """A coupling controller (cross-axis terms) through both compiled kernels, nonlinear elements off."""
    J = np.diag(dplant.plant.inertia)
    K = control.append(*[control.ss(_pid_s(J[i])) for i in range(3)])
    c = control.ss(control.tf([0.02 * J[0] * WN**2], [TAU, 1.0]))   # θ_V2 -> τ_V1, a lag
    cross = control.ss(c.A, np.hstack([np.zeros((1, 1)), c.B, np.zeros((1, 1))]),
                       np.vstack([c.C, np.zeros((2, 1))]), np.zeros((3, 3)))
    k = lti_controller(K + cross, "coupled", DT)
    t = np.arange(1500) * DT
    d = np.zeros((t.size, 3))
    d[:, 1] = 1e-3
    lin = simulate_closed_loop(dplant, k, t, torque_disturbance=d)
    nl = simulate_closed_loop(dplant, k, t, torque_disturbance=d, nonlinear=True)
    scale = float(np.max(np.abs(lin.attitude_V2)))
    assert float(np.max(np.abs(lin.attitude_V1))) > 1e-6 * scale   # the V2->V1 term acts
    for ax in AXES:
        np.testing.assert_allclose(nl[f"attitude_{ax}"], lin[f"attitude_{ax}"], atol=1e-9 * scale)


def test_designed_controller_as_an_lti_reproduces_its_margins(dplant, cfg):
    """The built-in PID handed back as a plain discrete LTI (sign and delay included) analyses alike."""
    k = design_controller(ControllerConfig(), "baseline", dplant.plant.inertia, DT)
    again = lti_controller(-1.0 * k.sys, "again", DT, delay_samples=0)
    hand = DiscreteController(name="hand", config=ControllerConfig(), dt=DT, sys=k.sys,
                              gains=np.zeros((3, 3)), filter_phases_deg=(), axis_shaping=())
    a = analyze_controller(dplant, k, cfg)
    for other in (again, hand):
        b = analyze_controller(dplant, other, cfg)
        for ax in AXES:
            assert np.isfinite(b.margins[ax].gain_margin_db)
            assert b.margins[ax].gain_margin_db == pytest.approx(a.margins[ax].gain_margin_db, abs=1e-8)
            assert b.margins[ax].phase_margin_deg == pytest.approx(a.margins[ax].phase_margin_deg, abs=1e-8)


def test_continuous_discretisation_method_is_applied(dplant):
    K = _pid_s(1.0)
    for method in ("tustin", "zoh"):
        k = lti_controller(K, "m", DT, method=method, delay_samples=0)
        ref = control.sample_system(K, DT, method=method)
        z = np.exp(2j * np.pi * np.array([0.05, 0.5, 3.0]) * DT)
        np.testing.assert_allclose(k.frequency_response(z)[:, 1, 1], -ref(z), rtol=1e-9)


def test_discrete_lti_at_the_loop_rate_is_flown_as_given(dplant):
    Kz = control.sample_system(_pid_s(86868.0), DT, method="tustin")
    k = lti_controller(Kz, "z", DT, delay_samples=1)
    z = np.exp(2j * np.pi * np.array([0.1, 1.0]) * DT)
    np.testing.assert_allclose(k.frequency_response(z)[:, 0, 0], -Kz(z) / z, rtol=1e-9)  # one-sample delay


@pytest.mark.parametrize("make, words", [
    (lambda: control.nlsys(lambda t, x, u, p: -x, lambda t, x, u, p: x, states=1, inputs=1, outputs=1),
     ["StateSpace or TransferFunction", "NonlinearIOSystem"]),
    (lambda: control.frd([1.0, 2.0], [1.0, 2.0]), ["FrequencyResponseData"]),
    (lambda: control.tf([1.0, 2.0, 3.0], [1.0]), ["improper", "roll-off"]),
    (lambda: control.tf([1.0], [1.0, 0.5], 0.1), ["sample time 0.1", "0.025"]),
    (lambda: control.tf([1.0], [1.0, 0.5], True), ["without a sample time"]),
    (lambda: control.ss(-np.eye(1), np.ones((1, 1)), np.ones((2, 1)), np.zeros((2, 1))), ["1 output"]),
    (lambda: control.ss(-np.eye(1), np.ones((1, 4)), np.ones((3, 1)), np.zeros((3, 4))), ["3 inputs", "got 4"]),
])
def test_what_cannot_be_flown_is_refused(make, words):
    with pytest.raises(InputError) as exc:
        lti_controller(make(), "bad", DT)
    for w in words:
        assert w in str(exc.value)


def test_destabilising_lti_is_refused_not_given_infinite_margins(dplant, cfg):
    k = lti_controller(control.tf([-1e4], [1.0]) * _pid_s(1.0) * control.tf([1.0], [1.0]), "wrong-sign", DT)
    with pytest.raises(InputError, match="does not stabilise"):
        analyze_controller(dplant, k, cfg)
    with pytest.raises(InputError, match="DiscreteController"):
        analyze_controller(dplant, _pid_s(1.0), cfg)


def _write_scenario(tmp_path, controller_table: str) -> str:
    modes = "\n".join(
        f"[[control.reference_plant.modes]]\nfrequency_hz = {m.frequency_hz}\naxis = '{m.axis}'\n"
        f"inertia_fraction = {m.inertia_fraction}\ndamping_ratio = {m.damping_ratio}\n" for m in MODES)
    text = (f"name = 'lti-test'\n[control]\nactive = 'mine'\nsimulate = false\n"
            f"[control.reference_plant]\ninertia = {list(J_HST)}\n{modes}\n{controller_table}")
    p = tmp_path / "lti.toml"
    p.write_text(text)
    return str(p)


def test_scenario_lti_transfer_functions_and_matrices_files(tmp_path, dplant, per_axis):
    J = np.diag(dplant.plant.inertia)
    tfs = "\n".join(f"[control.controllers.mine.transfer_functions.{a}]\n"
                    f"num = {[float(x) for x in _pid_s(J[i]).num[0][0]]}\n"
                    f"den = {[float(x) for x in _pid_s(J[i]).den[0][0]]}" for i, a in enumerate(AXES))
    sc = load_scenario(_write_scenario(tmp_path, f"[control.controllers.mine]\nkind = 'lti'\n{tfs}\n"))
    got = control_summary(sc).summary["controllers"]["mine"]
    ref = analyze_controller(dplant, per_axis, sc.control).summary
    assert got["gain_margin_db"] == pytest.approx(ref["gain_margin_db"], abs=1e-9)
    assert got["phase_margin_deg"] == pytest.approx(ref["phase_margin_deg"], abs=1e-9)
    # the same compensator as a MIMO state space in a matrices file (relative to the scenario)
    K = control.append(*[control.ss(_pid_s(J[i])) for i in range(3)])
    mats = {k: np.asarray(getattr(K, k)) for k in "ABCD"}
    np.savez(tmp_path / "k.npz", **mats)
    (tmp_path / "k.json").write_text(json.dumps({k: v.tolist() for k, v in mats.items()}))
    for name in ("k.npz", "k.json"):
        sc = load_scenario(_write_scenario(tmp_path, f"[control.controllers.mine]\nkind = 'lti'\n"
                                                     f"matrices = '{name}'\n"))
        got = control_summary(sc).summary["controllers"]["mine"]
        assert got["mimo"] is True
        assert got["gain_margin_db"] == pytest.approx(ref["gain_margin_db"], abs=1e-8)
        assert got["phase_margin_deg"] == pytest.approx(ref["phase_margin_deg"], abs=1e-8)


@pytest.mark.parametrize("table, words", [
    ("kind = 'lti'\n", ["exactly one of transfer_functions or matrices"]),
    ("kind = 'lti'\nmatrices = 'k.npz'\nfilters = [{frequency_hz = 0.1}]\n", ["filters apply to the PID"]),
    ("matrices = 'k.npz'\n", ["only with kind = 'lti'"]),
    ("kind = 'lti'\n[control.controllers.mine.transfer_functions.V4]\nnum = [1.0]\nden = [1.0, 1.0]\n",
     ["V1, V2, V3", "V4"]),
])
def test_scenario_lti_table_errors(tmp_path, table, words):
    with pytest.raises(InputError) as exc:
        load_scenario(_write_scenario(tmp_path, f"[control.controllers.mine]\n{table}"))
    for w in words:
        assert w in str(exc.value)


def test_matrices_file_errors(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, A=np.eye(2), B=np.ones((2, 3)), C=np.ones((3, 3)), D=np.zeros((3, 3)))
    obj = tmp_path / "obj.npz"
    np.savez(obj, A=np.array([{"x": 1}], dtype=object), B=np.ones((1, 3)), C=np.ones((3, 1)), D=np.zeros((3, 3)))
    for f, words in ((bad, ["inconsistent shapes"]), (obj, ["cannot read"]),
                     (tmp_path / "none.npz", ["cannot read"])):
        sc = load_scenario(_write_scenario(tmp_path, f"[control.controllers.mine]\nkind = 'lti'\n"
                                                     f"matrices = '{f.name}'\n"))
        with pytest.raises(InputError) as exc:
            control_summary(sc)
        for w in words:
            assert w in str(exc.value)
