"""Control stage: plant, controllers, loop analysis (issue 6).

References are analytic transfer functions, independent implementations (scipy's ZOH, the
python-control state-space algebra and margins) and the issue's design targets.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

import control
from jitterlab.config import parse_section
from jitterlab.control import (ControlConfig, ControllerConfig, analyze_controller, build_plant, closed_loop,
                               design_controller, design_controllers, discretize_plant, effective_inertia,
                               loop_response, loop_transfer, margins, pid_gains, reference_modal_model,
                               resonant_filter, dipole_filter, analysis_grid_hz)
from jitterlab.control.config import ReferenceModeConfig, ReferencePlantConfig
from jitterlab.errors import InputError
from jitterlab.modal import ModalModel

DT = 0.025
J_HST = (36046.0, -706.0, 1491.0, -706.0, 86868.0, 449.0, 1491.0, 449.0, 93848.0)
MODES = (ReferenceModeConfig(frequency_hz=0.11, axis="V2", inertia_fraction=0.003, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=0.12, axis="V1", inertia_fraction=0.005, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=0.66, axis="V3", inertia_fraction=0.002, damping_ratio=0.005))
PHASE3 = {"filters": [{"frequency_hz": 0.11, "gain_db": 20.0, "damping_ratio": 0.2},
                      {"frequency_hz": 0.62, "gain_db": 16.0, "damping_ratio": 0.12}]}


@pytest.fixture(scope="module")
def ref_plant():
    return build_plant(reference_modal_model(ReferencePlantConfig(inertia=J_HST, modes=MODES)))


@pytest.fixture(scope="module")
def ref_dplant(ref_plant):
    return discretize_plant(ref_plant, DT)


def _cfg(controllers, **kw):
    return parse_section(ControlConfig, {"controllers": controllers, "active": next(iter(controllers)), **kw}, "[control]")


# --- configuration -------------------------------------------------------------------------

def test_scenario_table_parses_with_named_controllers():
    from jitterlab.config import load_scenario

    c = load_scenario("hst-1990").control
    assert set(c.controllers) == {"baseline", "phase1-initial", "phase1", "phase3"} and c.active == "baseline"
    assert c.sample_rate_hz == 40.0 and c.delay_samples == 1
    assert load_scenario("hst-1993").control.active == "phase3"


@pytest.mark.parametrize("table, words", [
    ({"active": "nope"}, ["active", "baseline"]),
    ({"controllers": {"x": {"filters": [{"frequency_hz": 25.0}]}}, "active": "x"}, ["frequency_hz", "Nyquist"]),
    ({"controllers": {"x": {"bandwidth_hz": "3 s"}}, "active": "x"}, ["bandwidth_hz"]),
    ({"sensors": {"gyros": [{"direction": [0, 0, 0]}]}}, ["direction"]),
])
def test_bad_control_tables_are_refused_by_name(table, words):
    with pytest.raises(InputError) as exc:
        parse_section(ControlConfig, table, "[control]")
    for w in words:
        assert w in str(exc.value)


# --- plant ---------------------------------------------------------------------------------

def test_rigid_plant_is_inverse_inertia_over_s_squared():
    J = np.array(J_HST).reshape(3, 3)
    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=J_HST)))
    for w in (0.1, 1.0, 7.0):
        H = p.sys(1j * w)
        # attitude / torque = J⁻¹/s², rate / torque = J⁻¹/s (products of inertia included)
        np.testing.assert_allclose(H[:3, :3], np.linalg.inv(J) / (1j * w) ** 2, rtol=1e-12)
        np.testing.assert_allclose(H[3:6, :3], np.linalg.inv(J) / (1j * w), rtol=1e-12)
    np.testing.assert_allclose(effective_inertia(p.model), J, rtol=1e-12)


def test_flexible_mode_adds_its_modal_residue():
    # torque-to-attitude about V2: 1/(J s²) + σ/J /(s² + 2ζωs + ω²)  (free-free modal expansion)
    J2, sig, f, z = 86868.0, 0.003, 0.11, 0.005
    p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=(1e4, 0, 0, 0, J2, 0, 0, 0, 2e4),
                                                               modes=(ReferenceModeConfig(
                                                                   frequency_hz=f, axis="V2", inertia_fraction=sig,
                                                                   damping_ratio=z),))))
    w0 = 2 * np.pi * f
    for w in (0.3, w0, 2.0):
        s = 1j * w
        expect = 1 / (J2 * s * s) + (sig / J2) / (s * s + 2 * z * w0 * s + w0 * w0)
        assert p.sys(s)[1, 1] == pytest.approx(expect, rel=1e-12)
        # the modal generalised force input drives the V2 attitude through √(σ/J2)
        assert p.sys(s)[1, 3] == pytest.approx(np.sqrt(sig / J2) / (s * s + 2 * z * w0 * s + w0 * w0), rel=1e-12)


def test_zoh_discretisation_matches_scipy(ref_plant):
    dp = discretize_plant(ref_plant, DT)
    s = ref_plant.sys
    Ad, Bd, *_ = scipy.signal.cont2discrete((s.A, s.B, s.C, s.D), DT, method="zoh")
    np.testing.assert_allclose(dp.sys.A, Ad, atol=1e-13)
    np.testing.assert_allclose(dp.sys.B, Bd, atol=1e-13 * np.abs(Bd).max())


def test_translations_are_dropped_and_gyros_project_rates():
    # a 6-rigid-mode free body (unit mass, inertia diag(2,3,4)) + one flexible mode seen in V3
    phi = np.zeros((6, 7))
    phi[:3, :3] = np.eye(3)
    phi[3:, 3:6] = np.diag(1 / np.sqrt([2.0, 3.0, 4.0]))
    phi[5, 6] = 0.1
    m = ModalModel(frequencies_hz=np.array([0, 0, 0, 0, 0, 0, 1.0]), damping_ratio=np.zeros(7),
                   labels=tuple("abcdefg"), phi_cg=phi, load_dofs=("tip:V1",), phi_loads=np.ones((1, 7)))
    p = build_plant(m, gyro_axes=[[0, 0, 2.0], [1, 1, 0]])
    assert p.n_modes == 4 and p.n_flexible == 1          # three translations unobservable in rotation
    np.testing.assert_allclose(effective_inertia(m), np.diag([2.0, 3.0, 4.0]))
    H = p.sys(0.7j)
    np.testing.assert_allclose(H[6], H[5], rtol=1e-12)                        # gyro along V3
    np.testing.assert_allclose(H[7], (H[3] + H[4]) / np.sqrt(2), rtol=1e-12)  # gyro at 45° in V1-V2


def test_internal_loads_do_not_drive_the_rigid_body():
    """Self-equilibrated array loads (the loads stage's) have no rigid-body generalised force."""
    phi = np.zeros((6, 4))
    phi[3:, :3] = np.eye(3) / 100.0
    phi[4, 3] = 0.01
    m = ModalModel(frequencies_hz=np.array([0, 0, 0, 0.1]), damping_ratio=np.zeros(4), labels=tuple("abcd"),
                   phi_cg=phi, load_dofs=("tip:V3",), phi_loads=np.array([[0.5, 0.2, 0.1, 1.0]]))
    internal = build_plant(m)
    external = build_plant(m, internal_loads=False)
    s = 0.05j
    # internal: only the flexible mode responds, so the DC attitude stays finite (no 1/s² drift)
    assert abs(internal.sys(1e-6j)[1, 3]) == pytest.approx(0.01 * 1.0 / (2 * np.pi * 0.1) ** 2, rel=1e-6)
    assert abs(external.sys(s)[1, 3]) > 10 * abs(internal.sys(s)[1, 3])


def test_plant_without_rigid_rotations_is_refused():
    m = ModalModel(frequencies_hz=np.array([1.0]), damping_ratio=np.zeros(1), labels=("a",),
                   phi_cg=np.array([[0], [0], [0], [0.1], [0], [0]]), load_dofs=(), phi_loads=np.zeros((0, 1)))
    with pytest.raises(InputError, match="rigid-body modes"):
        build_plant(m)


# --- controllers ---------------------------------------------------------------------------

def test_pid_gains_follow_the_design_formulas():
    kp, kd, ki = pid_gains(ControllerConfig(bandwidth_hz=0.2, damping_ratio=0.7, integral_ratio=0.1))
    wn = 2 * np.pi * 0.2
    assert (kp, kd, ki) == pytest.approx((wn**2, 1.4 * wn, 0.1 * wn**3), rel=1e-15)


@pytest.mark.parametrize("phase", [0.0, 1.0, 2.2])
def test_resonant_filter_peak_and_unit_far_gain(phase):
    w, z, k = 3.0, 0.04, 8.0
    num, den = resonant_filter(w, z, k, phase)
    F = lambda s: np.polyval(num, s) / np.polyval(den, s)  # noqa: E731
    assert F(1j * w) == pytest.approx(1 + (k - 1) * np.exp(1j * phase), rel=1e-12)
    assert F(0.0) == pytest.approx(1.0, abs=1e-15)            # low-frequency loop gain untouched
    nd, dd = dipole_filter(w, z, k)
    assert abs(np.polyval(nd, 1j * w) / np.polyval(dd, 1j * w)) == pytest.approx(k, rel=1e-12)


def test_controller_state_space_equals_its_transfer_function():
    J = np.diag([3.0e4, 8.0e4, 9.0e4])
    cfg = ControllerConfig(filters=tuple(parse_section(ControllerConfig, PHASE3, "x").filters))
    k = design_controller(cfg, "p3", J, DT, delay_samples=1, wheel_bandwidth_hz=8.0)
    kp, kd, ki = pid_gains(cfg)
    for f in (0.03, 0.11, 0.62, 4.0):
        z = np.exp(2j * np.pi * f * DT)
        K = k.sys(z)
        for i in range(3):
            sh = k.shaping_response(i, np.array([z]))[0]
            pid_th = kp + ki * DT / 2 * (z + 1) / (z - 1)
            assert K[i, i] == pytest.approx(-J[i, i] * sh * pid_th, rel=1e-9)
            assert K[i, 3 + i] == pytest.approx(-J[i, i] * sh * kd, rel=1e-9)
            assert abs(K[i, (i + 1) % 3]) == 0.0                  # per-axis controller


def test_auto_phase_puts_the_augmentation_in_phase_with_one_plus_L0():
    """At the centre ω the augmented rigid loop gives |1 + L| = |1 + L0| + (k − 1)|L0|."""
    from jitterlab.control.controllers import rigid_axis_loop

    base = ControllerConfig()
    filt = parse_section(ControllerConfig, {"filters": [{"frequency_hz": 0.62, "gain_db": 16.0,
                                                         "damping_ratio": 0.12}]}, "x")
    kb = design_controller(base, "b", np.eye(3), DT)
    kf = design_controller(filt, "f", np.eye(3), DT)
    kp, kd, ki = pid_gains(base)
    z = np.exp(2j * np.pi * 0.62 * DT)
    L0 = rigid_axis_loop(kp, kd, ki, DT, lambda q: kb.shaping_response(1, q), z)
    L = rigid_axis_loop(kp, kd, ki, DT, lambda q: kf.shaping_response(1, q), z)
    k = 10 ** (16 / 20)
    # Tustin prewarped at the centre: exact there
    assert abs(1 + L) == pytest.approx(abs(1 + L0) + (k - 1) * abs(L0), rel=1e-9)


# --- analysis ------------------------------------------------------------------------------

def test_fast_loop_response_equals_state_space_loop(ref_dplant):
    k = design_controllers(_cfg({"p3": PHASE3}), ref_dplant.plant.inertia)["p3"]
    f = np.array([0.01, 0.1, 0.11, 0.3, 0.66, 3.0, 15.0])
    fast = loop_response(ref_dplant, k, f).loop
    z = np.exp(2j * np.pi * f * DT)
    for i, ax in enumerate(("V1", "V2", "V3")):
        L = loop_transfer(ref_dplant, k, ax)
        ref = np.array([L(zz) for zz in z]).reshape(-1)
        np.testing.assert_allclose(fast[:, i], ref, rtol=1e-8)  # two independent evaluations, rounding only


def test_disturbance_responses_equal_the_state_space_closed_loop(ref_dplant):
    """load -> LOS and torque -> LOS of `loop_response` (modal form, one product over all
    frequencies) against python-control's evaluation of the plant and controller state spaces,
    closed by hand: y = P_τ τ + P_d d, τ = K y, so θ = [(I − P_τ K)⁻¹ P]_θ. Rounding only."""
    k = design_controllers(_cfg({"p3": PHASE3}), ref_dplant.plant.inertia)["p3"]
    f = np.array([0.01, 0.1, 0.11, 0.3, 0.66, 3.0, 15.0])
    r = loop_response(ref_dplant, k, f)
    nl = ref_dplant.plant.phi_loads.shape[0]
    assert nl > 0 and r.load_to_los.shape == (f.size, 3, nl)
    for i, z in enumerate(np.exp(2j * np.pi * f * DT)):
        P = np.asarray(ref_dplant.sys(z))[:6]          # [θ; ω] from [τ; loads]
        K = np.asarray(k.sys(z))                       # τ from [θ; ω]
        T = np.linalg.solve(np.eye(6) - P[:, :3] @ K, P)[:3]
        np.testing.assert_allclose(r.torque_to_los[i], T[:, :3], rtol=1e-8, atol=1e-10 * np.abs(T[:, :3]).max())
        np.testing.assert_allclose(r.load_to_los[i], T[:, 3:], rtol=1e-8, atol=1e-10 * np.abs(T[:, 3:]).max())


def test_margins_agree_with_python_control(ref_dplant):
    k = design_controllers(_cfg({"baseline": {}}), ref_dplant.plant.inertia)["baseline"]
    L = loop_transfer(ref_dplant, k, "V2")
    f = np.geomspace(1e-3, 19.9, 5000)
    ours = margins(lambda x: np.asarray(L(np.exp(2j * np.pi * np.atleast_1d(x) * DT))).reshape(-1), f)
    # python-control on the same loop's frequency response (its polynomial path, through a
    # transfer function of this 20-state loop, is numerically useless); it interpolates between
    # grid points and returns the crossing with the smallest |log GM| and |PM|, like ours.
    w = 2 * np.pi * f
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(control.frd(L, w), returnall=True)
    assert ours.phase_crossovers_hz == pytest.approx(wpc / (2 * np.pi), rel=1e-6)
    np.testing.assert_allclose(sorted([ours.lower_gain_margin_db, ours.upper_gain_margin_db]),
                               sorted(20 * np.log10(gm)), rtol=1e-5)
    assert ours.phase_margin_deg == pytest.approx(pm[0], rel=1e-6)
    assert ours.phase_margin_frequency_hz == pytest.approx(wgc[0] / (2 * np.pi), rel=1e-6)
    j = np.argmin(np.abs(np.log(gm)))
    assert ours.gain_margin_db == pytest.approx(20 * np.log10(gm[j]), rel=1e-5)
    dm, dgm, dpm = control.disk_margins(L, w)
    assert ours.disk_margin == pytest.approx(dm, rel=1e-9)          # same grid, same definition
    assert ours.disk_gain_margin_db == pytest.approx(dgm, rel=1e-9)
    assert ours.disk_phase_margin_deg == pytest.approx(dpm, rel=1e-9)


def test_margins_of_an_analytic_loop():
    # L(s) = K/(s(s+1)(s+2)), K = 3: phase crossover ω = √2 with |L| = K/6 -> GM = 20 log10 2
    L = lambda f: 3.0 / ((s := 2j * np.pi * np.asarray(f)) * (s + 1) * (s + 2))  # noqa: E731
    m = margins(L, np.geomspace(1e-3, 10, 3000))
    assert m.gain_margin_db == pytest.approx(20 * np.log10(2.0), rel=1e-9)
    assert m.gain_margin_frequency_hz * 2 * np.pi == pytest.approx(np.sqrt(2.0), rel=1e-9)


def test_unstable_design_is_refused_with_a_clear_message(ref_dplant):
    k = design_controller(ControllerConfig(bandwidth_hz=3.0), "greedy", ref_dplant.plant.inertia, DT)
    with pytest.raises(InputError) as exc:
        closed_loop(ref_dplant, k)
    msg = str(exc.value)
    assert "'greedy'" in msg and "does not stabilise" in msg and "|z|" in msg and "bandwidth_hz" in msg


def test_compensators_meet_the_issue_targets_on_the_reference_plant(ref_dplant):
    """phase1: |S| ≥ 10 dB lower at 0.1 Hz; phase3: also at 0.6 Hz; both GM ≥ 6 dB, PM ≥ 30°."""
    from jitterlab.config import load_scenario

    cfg = load_scenario("hst-1990").control
    ks = design_controllers(cfg, ref_dplant.plant.inertia)
    res = {n: analyze_controller(ref_dplant, k, cfg).summary for n, k in ks.items()}
    fd = list(cfg.disturbance_frequencies_hz)
    i01, i06 = fd.index(0.1), fd.index(0.6)
    base = res["baseline"]["sensitivity_db"]
    assert res["phase1"]["sensitivity_db"][i01] <= base[i01] - 10.0
    assert res["phase3"]["sensitivity_db"][i01] <= base[i01] - 10.0
    assert res["phase3"]["sensitivity_db"][i06] <= base[i06] - 10.0
    for n in ("baseline", "phase1", "phase3"):
        assert abs(res[n]["gain_margin_db"]) >= 6.0 and res[n]["phase_margin_deg"] >= 30.0, n
        assert res[n]["meets_margin_requirements"]


@pytest.mark.slow
def test_compensators_meet_the_issue_targets_on_the_coupled_structure():
    """The same targets on the structure stage's coupled HST model (75 flexible modes)."""
    from jitterlab.config import load_scenario
    from jitterlab.control import control_summary

    res = control_summary(load_scenario("hst-1990"))
    assert res.summary["plant_source"] == "structure"
    c = res.summary["controllers"]
    fd = res.summary["disturbance_frequencies_hz"]
    i01, i06 = fd.index(0.1), fd.index(0.6)
    assert c["phase1"]["sensitivity_db"][i01] <= c["baseline"]["sensitivity_db"][i01] - 10.0
    assert c["phase3"]["sensitivity_db"][i01] <= c["baseline"]["sensitivity_db"][i01] - 10.0
    assert c["phase3"]["sensitivity_db"][i06] <= c["baseline"]["sensitivity_db"][i06] - 10.0
    for n in ("baseline", "phase1", "phase3"):
        assert abs(c[n]["gain_margin_db"]) >= 6.0 and c[n]["phase_margin_deg"] >= 30.0, n


@pytest.mark.slow
def test_phase3_is_phase1_plus_the_in_plane_filter_with_the_margins_its_comment_states():
    """phase3's out-of-plane filter is phase1's (ζ 0.2, not widened toward a paper number); the
    margins and |S| reductions the scenario comment states are those of the coupled structure."""
    from jitterlab.config import load_scenario
    from jitterlab.control import control_summary

    sc = load_scenario("hst-1990")
    ctl = sc.control.controllers
    assert ctl["phase3"].filters[0] == ctl["phase1"].filters[0]
    res = control_summary(sc)
    c = res.summary["controllers"]
    fd = res.summary["disturbance_frequencies_hz"]
    i01, i06 = fd.index(0.1), fd.index(0.6)
    # the comment's numbers, to their last stated digit
    assert c["phase3"]["gain_margin_db"] == pytest.approx(11.3, abs=0.05)
    assert c["phase3"]["phase_margin_deg"] == pytest.approx(31.9, abs=0.05)
    assert c["baseline"]["sensitivity_db"][i01] - c["phase3"]["sensitivity_db"][i01] == pytest.approx(20.8, abs=0.05)
    assert c["baseline"]["sensitivity_db"][i06] - c["phase3"]["sensitivity_db"][i06] == pytest.approx(14.0, abs=0.05)


def test_margins_from_a_precomputed_loop_equal_those_that_evaluate_it(ref_dplant):
    """Passing the loop gain already evaluated on the grid (as `analyze_controller` does with
    its `loop_response`) gives exactly the margins of evaluating it again: same numbers, same
    operations."""
    k = design_controllers(_cfg({"p3": PHASE3}), ref_dplant.plant.inertia)["p3"]
    f = analysis_grid_hz(1e-3, 19.9, 3000, modes_hz=[0.11, 0.12, 0.66], zetas=[0.005] * 3)
    resp = loop_response(ref_dplant, k, f)
    for i in range(3):
        fn = lambda x, i=i: loop_response(ref_dplant, k, np.atleast_1d(x), disturbances=False).loop[:, i]  # noqa: E731
        assert margins(fn, f, loop=resp.loop[:, i]) == margins(fn, f)
    with pytest.raises(ValueError, match="one value per frequency"):
        margins(fn, f, loop=resp.loop[:-1, 0])


def test_flying_another_controller_reuses_the_analysis_and_changes_only_the_simulation():
    """The analysis of every controller does not depend on which one is flown: a second
    control stage on the same structure with another ``active`` reuses it (same objects) and
    gives the same controller summaries as an analysis from scratch."""
    from jitterlab.control import stage

    base = _cfg({"baseline": {}, "p3": PHASE3}, simulate=False)
    model = reference_modal_model(ReferencePlantConfig(inertia=J_HST, modes=MODES))
    first = stage._analyse(base, model, "reference")
    flown = parse_section(ControlConfig, {"controllers": {"baseline": {}, "p3": PHASE3}, "active": "p3",
                                          "simulate": False}, "[control]")
    again = stage._analyse(flown, model, "reference")
    assert again[3] is first[3]  # the analyses themselves, not recomputed
    assert again[4]["active"] == "p3" and first[4]["active"] == "baseline"
    fresh = stage._analyse_uncached(flown, model, "reference")
    assert again[4] == fresh[4]
    other = _cfg({"baseline": {"bandwidth_hz": 0.05}, "p3": PHASE3}, simulate=False)
    assert stage._analyse(other, model, "reference")[3] is not first[3]  # another design: recomputed


def test_the_margins_one_frequency_loop_gain_equals_the_full_loop_response_exactly(ref_dplant):
    from jitterlab.control.analysis import _loop_gain

    ctrls = design_controllers(_cfg({"baseline": {}, "p3": PHASE3}, active="p3"), ref_dplant.plant.inertia)
    f = analysis_grid_hz(1e-3, 19.9, 500, modes_hz=[0.11, 0.12, 0.66], zetas=[0.005] * 3)
    for k in ctrls.values():
        ref = loop_response(ref_dplant, k, f, disturbances=False).loop
        assert np.array_equal(_loop_gain(ref_dplant, k, f), ref)
        for x in (1e-3, 0.1101, 0.66, 3.0):   # one frequency at a time, as the refinement calls it
            one = loop_response(ref_dplant, k, np.atleast_1d(x), disturbances=False).loop
            assert np.array_equal(_loop_gain(ref_dplant, k, np.atleast_1d(x)), one)
        assert np.all(np.isfinite(ref)) and np.ptp(np.abs(ref)) > 1.0  # a real loop gain, not zeros


def test_the_summary_alone_is_the_full_analysis_summary():
    # `jitterlab control --json` computes the summary alone: no dataset and no load-to-LOS
    # responses (which no summary key reads), the same document to the bit; a full request after
    # it in the same process is not served the summary-only memo
    from jitterlab.config import load_scenario
    from jitterlab.control import control_summary
    from jitterlab.control.stage import _LAST_ANALYSIS

    sc = load_scenario("smallsat-550")
    _LAST_ANALYSIS.clear()
    alone = control_summary(sc, dataset=False)
    assert alone.dataset is None
    assert all(a.response.load_to_los.shape[2] == 0 for a in alone.analyses.values())
    full = control_summary(sc)
    assert full.dataset is not None and "load_to_los" in full.dataset
    assert all(a.response.load_to_los.shape[2] > 0 for a in full.analyses.values())
    assert alone.summary == full.summary
    assert control_summary(sc, dataset=False).dataset is None  # the full memo serves the summary alone
