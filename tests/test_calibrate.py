"""Calibration: recovery of known parameters, honest uncertainties, identifiability, bad input.

Models: the orbit stage (milliseconds per evaluation; the period depends on the altitude only,
the eclipse on altitude and beta, so the truth and the identifiability are known analytically),
an analytic exponential decay for the seeded-noise statistics, and the structure stage for the
telemetry case.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from jitterlab.calibration import (ChainModel, calibrate, load_observations, load_parameters, parse_summary_path,
                                   resolve_summary)
from jitterlab.calibration.spec import Observation, Parameter, parse_scenario_key
from jitterlab.cli import main
from jitterlab.config import load_scenario
from jitterlab.errors import InputError

#: The structure keys of the telemetry case (one table, renamed with the scenario schema).
#: -V2 wing boom EI factor, +V2 factor, modal damping.
STRUCTURE_KEYS = {"ei_minus_v2": "spacecraft.appendages.-V2.stiffness_factor",
                  "ei_plus_v2": "spacecraft.appendages.+V2.stiffness_factor",
                  "damping": "spacecraft.appendages.-V2.damping_ratio",
                  "damping_plus_v2": "spacecraft.appendages.+V2.damping_ratio"}

ORBIT_PARAMS = {"parameter": [
    {"key": "orbit.altitude", "bounds": ["550 km", "650 km"]},
    {"key": "orbit.beta", "bounds": ["0 deg", "40 deg"], "start": "10 deg"},
]}
TRUTH = {"orbit.altitude": 600e3, "orbit.beta": math.radians(20.0)}
OBS_KEYS = ("orbit.period_s", "orbit.eclipse_s", "orbit.penumbra_s")


def _truth_obs(sigma=(1.0, 1.0, 0.05)):
    m = ChainModel("hst-1990", tuple(TRUTH), OBS_KEYS)
    y = m(list(TRUTH.values()))
    return [Observation(parse_summary_path(k), float(v), s) for k, v, s in zip(OBS_KEYS, y, sigma)]


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_noise_free_recovery_to_1e6():
    sc = load_scenario("hst-1990")
    params = load_parameters(ORBIT_PARAMS, sc)
    obs = _truth_obs()
    model = ChainModel("hst-1990", tuple(p.name for p in params), OBS_KEYS)
    cal = calibrate(params, obs, model)
    for p, est in zip(params, cal.estimate):
        assert est == pytest.approx(TRUTH[p.name], rel=1e-6)
    assert cal.chi2_after < 1e-8 and cal.chi2_before > 100
    assert cal.identifiable.all() and np.all(np.isfinite(cal.uncertainty))
    # uncertainty of the altitude from the period alone: sigma_P / (dP/da) with P ∝ a^1.5
    a = 6378137.0 + 600e3
    dpda = 1.5 * obs[0].value / a
    assert cal.uncertainty[0] <= 1.0 / dpda * 1.0001


class ExpDecay:
    """y(t) = A exp(-t / tau): the classic non-linear least-squares case (picklable)."""

    t = np.linspace(0.0, 10.0, 25)

    def __call__(self, theta):
        a, tau = theta
        return a * np.exp(-self.t / tau)


def test_noisy_recovery_within_reported_uncertainty():
    """Seeded noise of stated sigma: the truth lies within 2 reported standard deviations in
    >= 90 % of trials (95 % expected for a correct uncertainty) and within 1 in 55-85 % (68 %
    expected: the uncertainty is neither inflated nor too small)."""
    model = ExpDecay()
    truth = np.array([2.0, 3.0])
    sigma = 0.05
    params = [Parameter(parse_scenario_key("a.amplitude"), 0.5, 5.0, 1.0, "1", 1.0),
              Parameter(parse_scenario_key("a.tau"), 0.5, 10.0, 6.0, "s", 6.0)]
    within1 = within2 = 0
    trials = 60
    for seed in range(trials):
        rng = np.random.default_rng(seed)
        y = model(truth) + sigma * rng.standard_normal(model.t.size)
        obs = [Observation(parse_summary_path(f"orbit.y{i}"), float(v), sigma) for i, v in enumerate(y)]
        cal = calibrate(params, obs, model)
        z = np.abs(cal.estimate - truth) / cal.uncertainty
        within1 += int(np.sum(z <= 1.0))
        within2 += int(np.sum(z <= 2.0))
    n = trials * len(params)   # each parameter's interval counted separately
    assert within2 >= 0.9 * n
    assert 0.55 * n <= within1 <= 0.85 * n


def test_unidentifiable_parameter_reported_not_given_a_small_error():
    sc = load_scenario("hst-1990")
    spec = {"parameter": ORBIT_PARAMS["parameter"] + [{"key": "orbit.albedo", "bounds": [0.2, 0.4]}]}
    params = load_parameters(spec, sc)
    model = ChainModel("hst-1990", tuple(p.name for p in params), OBS_KEYS)
    cal = calibrate(params, _truth_obs(), model)
    doc = cal.document()
    alb = doc["parameters"][2]
    assert alb["identifiable"] is False and alb["uncertainty"] is None
    assert any("orbit.albedo" in w and "not constrained" in w for w in doc["warnings"])
    assert doc["parameters"][0]["identifiable"] and doc["parameters"][0]["uncertainty"] > 0


class SumModel:
    """Observations that see only a + b (and, weakly, b alone): a trade-off."""

    def __init__(self, eps, n=3):
        self.eps, self.n = eps, n

    def __call__(self, theta):
        a, b = theta
        return np.array([a + b, 2 * (a + b), a + b + self.eps * b])[:self.n]


def test_trade_off_and_combination_warnings():
    params = [Parameter(parse_scenario_key("x.a"), 0.0, 10.0, 2.0, "1", 2.0),
              Parameter(parse_scenario_key("x.b"), 0.0, 10.0, 2.0, "1", 2.0)]
    y = SumModel(0.3)([3.0, 4.0])
    obs = [Observation(parse_summary_path(f"orbit.y{i}"), float(v), 0.01) for i, v in enumerate(y)]
    cal = calibrate(params, obs, SumModel(0.3))
    assert cal.identifiable.all()
    assert abs(cal.correlation[0, 1]) > 0.95
    assert any("trade off" in w for w in cal.warnings)
    # exactly degenerate: only the sum is constrained -> both flagged, no uncertainties
    cal0 = calibrate(params, obs[:2], SumModel(0.0, n=2))
    assert not cal0.identifiable.any() and np.all(np.isnan(cal0.uncertainty))
    assert any("only a combination" in w for w in cal0.warnings)


def test_summary_paths_by_label_and_index():
    summ = {"modes": [{"label": "a", "frequency_hz": 1.0}, {"label": "b", "frequency_hz": 2.0}],
            "thermal": {"cases": {"seams_away": {"max_gradient_K": 30.0}}}}
    assert resolve_summary(summ, parse_summary_path('modes["b"].frequency_hz')) == 2.0
    assert resolve_summary(summ, parse_summary_path("modes[0].frequency_hz")) == 1.0
    assert resolve_summary(summ, parse_summary_path("thermal.cases.seams_away.max_gradient_K")) == 30.0
    ratio = parse_summary_path('modes["a"].frequency_hz / modes["b"].frequency_hz')
    assert resolve_summary(summ, ratio) == 0.5 and ratio.stages == ("structure", "structure")
    with pytest.raises(InputError, match="labelled 'c'"):
        resolve_summary(summ, parse_summary_path('modes["c"].frequency_hz'))
    with pytest.raises(InputError, match="not something the chain reports"):
        parse_summary_path("nonsense.value")


def test_cli_json_contract_and_calibrated_scenario(tmp_path, capsys):
    obs = "\n".join(f'[[observation]]\nkey = "{o.key}"\nvalue = {o.value!r}\nsigma = {o.sigma}\nsource = "synthetic"\n'
                    for o in _truth_obs())
    o = _write(tmp_path / "obs.toml", obs)
    p = _write(tmp_path / "fit.toml", '[[parameter]]\nkey = "orbit.altitude"\nbounds = ["550 km", "650 km"]\n'
               '[[parameter]]\nkey = "orbit.beta"\nbounds = ["0 deg", "40 deg"]\nstart = "10 deg"\n')
    out = tmp_path / "cal"
    rc = main(["calibrate", "hst-1990", "--observe", str(o), "--fit", str(p), "--out", str(out), "--json"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"parameters", "observations", "residuals_before", "residuals_after", "warnings"} <= set(doc)
    assert set(doc["parameters"][0]) >= {"key", "value", "uncertainty", "unit"}
    assert doc["parameters"][0]["unit"] == "m" and doc["parameters"][1]["unit"] == "rad"
    assert max(map(abs, doc["residuals_after"])) < 1e-3 < max(map(abs, doc["residuals_before"]))
    assert sorted(q.name for q in out.iterdir()) == ["calibrated.toml", "calibration.html", "calibration.json"]
    text = (out / "calibrated.toml").read_text()
    assert 'extends = "hst-1990"' in text and "CALIBRATED" in text and "set by orbit.period_s" in text
    sc = load_scenario(out / "calibrated.toml")
    assert sc.orbit.altitude == pytest.approx(600e3, rel=1e-6)
    assert sc.orbit.beta == pytest.approx(math.radians(20), rel=1e-6)
    assert sc.orbit.inclination == load_scenario("hst-1990").orbit.inclination   # the rest inherited


def test_dask_jacobian_matches_serial():
    """The Jacobian's columns as Dask tasks (an in-process cluster of two single-threaded
    workers: a process cluster costs ~10 s to start; the model is plain data, checked to
    survive serialisation for process workers) give the serial result exactly."""
    import pickle

    from distributed import Client

    from jitterlab.sweep import SCHEDULER_KWARGS

    sc = load_scenario("hst-1990")
    params = load_parameters(ORBIT_PARAMS, sc)
    model = ChainModel("hst-1990", tuple(p.name for p in params), OBS_KEYS)
    assert pickle.loads(pickle.dumps(model)) == model
    serial = calibrate(params, _truth_obs(), model)
    with Client(processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None,
                scheduler_kwargs=dict(SCHEDULER_KWARGS)) as client:
        par = calibrate(params, _truth_obs(), model, client=client)
    np.testing.assert_allclose(par.estimate, serial.estimate, rtol=1e-12)
    assert par.n_evaluations == serial.n_evaluations


def test_mcmc_posterior_agrees_with_least_squares():
    pytest.importorskip("emcee")
    model = ExpDecay()
    rng = np.random.default_rng(3)
    y = model([2.0, 3.0]) + 0.05 * rng.standard_normal(model.t.size)
    obs = [Observation(parse_summary_path(f"orbit.y{i}"), float(v), 0.05) for i, v in enumerate(y)]
    params = [Parameter(parse_scenario_key("a.amplitude"), 0.5, 5.0, 1.0, "1", 1.0),
              Parameter(parse_scenario_key("a.tau"), 0.5, 10.0, 6.0, "s", 6.0)]
    cal = calibrate(params, obs, model, mcmc_steps=600, seed=1)
    post = cal.posterior
    # a near-linear problem: posterior mean and std match the Jacobian estimate within the
    # sampling error of ~600 x 8 / (autocorrelation ~30) effective draws (~10 % in std)
    for j in range(2):
        assert abs(post["median"][j] - cal.estimate[j]) < 0.3 * cal.uncertainty[j]
        assert post["std"][j] == pytest.approx(cal.uncertainty[j], rel=0.25)


@pytest.mark.parametrize("case, message", [
    ("unknown_key", "orbit.altitudee"),
    ("bounds_exclude_start", "exclude start"),
    ("unreported", "orbit.no_such_number"),
    ("telemetry_channels", "torque_v3"),
])
def test_bad_input_exit_2_naming_it(tmp_path, capsys, case, message):
    fit = '[[parameter]]\nkey = "orbit.altitude"\nbounds = ["550 km", "650 km"]\n'
    obs = '[[observation]]\nkey = "orbit.period_s"\nvalue = 5800.0\nsigma = 1.0\n'
    if case == "unknown_key":
        fit = fit.replace("orbit.altitude", "orbit.altitudee")
    elif case == "bounds_exclude_start":
        fit += 'start = "700 km"\n'
    elif case == "unreported":
        obs += '[[observation]]\nkey = "orbit.no_such_number"\nvalue = 1.0\nsigma = 1.0\n'
    o = _write(tmp_path / "obs.toml", obs)
    p = _write(tmp_path / "fit.toml", fit)
    if case == "telemetry_channels":
        import pandas as pd

        t = np.arange(0, 100, 0.1)
        pd.DataFrame({"t": t, "v1": 0 * t, "v2": 0 * t, "v3": 0 * t, "torque_v1": 0 * t,
                      "torque_v2": 0 * t}).to_csv(tmp_path / "tel.csv", index=False)
        args = ["calibrate", "hst-1990", "--observe", str(tmp_path / "tel.csv")]
    else:
        args = ["calibrate", "hst-1990", "--observe", str(o), "--fit", str(p), "--out", str(tmp_path / "out")]
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_telemetry_recovers_perturbed_wing(tmp_path):
    """A pulse-test record of the structure with the -V2 boom EI 15 % low and both wings' damping
    0.6 % instead of 1 %, calibrated from the unperturbed scenario: the perturbation is recovered
    within 3 reported standard deviations and within 2 % (EI factor) / 10 % (damping)."""
    import pandas as pd

    from jitterlab.calibration import pulse_test_record, run_calibration

    base = load_scenario("hst-1990")
    ei0 = base.spacecraft.appendages["-V2"].stiffness_factor
    truth = {STRUCTURE_KEYS["ei_minus_v2"]: 0.85 * ei0, STRUCTURE_KEYS["damping"]: 0.006,
             STRUCTURE_KEYS["damping_plus_v2"]: 0.006}
    from jitterlab.calibration.spec import overrides_for

    keys = [parse_scenario_key(k) for k in truth]
    pert = load_scenario("hst-1990", overrides=overrides_for(base, keys, list(truth.values())))
    rec = pulse_test_record(pert, seed=4)
    pd.DataFrame(rec).to_parquet(tmp_path / "pulse.parquet")
    cal, _, extras = run_calibration("hst-1990", tmp_path / "pulse.parquet")
    est = dict(zip((p.name for p in cal.parameters), cal.estimate))
    unc = dict(zip((p.name for p in cal.parameters), cal.uncertainty))
    for k, v in truth.items():
        assert abs(est[k] - v) <= 3 * unc[k], (k, est[k], v, unc[k])
    assert est[STRUCTURE_KEYS["ei_minus_v2"]] == pytest.approx(truth[STRUCTURE_KEYS["ei_minus_v2"]], rel=0.02)
    assert est[STRUCTURE_KEYS["damping"]] == pytest.approx(0.006, rel=0.10)
    assert est[STRUCTURE_KEYS["damping_plus_v2"]] == pytest.approx(0.006, rel=0.10)
    assert est[STRUCTURE_KEYS["ei_plus_v2"]] == pytest.approx(base.spacecraft.appendages["+V2"].stiffness_factor,
                                                              rel=0.02)


EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "calibration"


def test_hst_worked_case_files_validate():
    """The worked-case files name existing keys, cite the paper's words, and do not start at
    the hand-tuned values (the fit has to find them)."""
    sc = load_scenario("hst-1990")
    for case in ("structure", "thermal"):
        params = load_parameters(EXAMPLES / f"hst-1990-{case}-params.toml", sc)
        obs = load_observations(EXAMPLES / f"hst-1990-{case}-observations.toml")
        assert obs.observations and all(o.source.startswith(("paper: '", "R10")) for o in obs.observations)
        assert all(p.start != p.nominal for p in params)


@pytest.mark.slow
def test_hst_structure_worked_case():
    """Fitted from the paper's 10 % frequency split and the 0.6 / 0.66 Hz in-plane frequencies,
    the two hand-tuned structure values lie within two standard deviations of the fit, and the
    fitted model meets every observation within two of its standard deviations (with the boom
    of the thermal model the -V2 in-plane mode is 1.2 sigma off: three observations, two values)."""
    from jitterlab.calibration import run_calibration

    cal, sc, _ = run_calibration("hst-1990", EXAMPLES / "hst-1990-structure-observations.toml",
                                 EXAMPLES / "hst-1990-structure-params.toml")
    assert cal.identifiable.all() and cal.converged
    for p, est, unc in zip(cal.parameters, cal.estimate, cal.uncertainty):
        assert abs(est - p.nominal) <= 2 * unc, (p.name, est, unc, p.nominal)
    assert np.all(np.abs(cal.residuals_after) < 2.0)


def test_structure_evaluations_are_deterministic():
    """Finite-difference Jacobians need a model that returns the same numbers for the same
    parameters: the structure stage's Lanczos start vector is seeded (it was random, which made
    repeated evaluations differ by ~1e-12 and fits stop on that noise)."""
    m = ChainModel("hst-1990", (STRUCTURE_KEYS["ei_minus_v2"],),
                   ('modes["-V2 wing out-of-plane 1"].frequency_hz', 'modes["+V2 wing in-plane 1"].frequency_hz'))
    a, b = m([0.6]), m([0.6])
    assert np.array_equal(a, b)


# ------------------------------------------------------------------ closed-loop poles
@pytest.mark.slow
def test_closed_loop_matching_removes_the_controller_bias(tmp_path):
    """A pulse test flown with the 0.2 Hz baseline controller active, of the structure with the
    -V2 boom EI 15 % low and both wings' damping 0.6 %: matched to the closed loop's poles the
    fit recovers the perturbation (within 3 reported standard deviations, 1 % in EI, 10 % in
    damping); matched to the structure's open-loop modes it is biased by the controller (the
    loop adds damping and moves the low modes): at least one parameter more than 5 standard
    deviations off and the damping more than 10 % high."""
    import pandas as pd

    from jitterlab.calibration import closed_loop_poles, pulse_test_record, run_calibration
    from jitterlab.calibration.spec import overrides_for

    base = load_scenario("hst-1990")
    ei0 = base.spacecraft.appendages["-V2"].stiffness_factor
    truth = {STRUCTURE_KEYS["ei_minus_v2"]: 0.85 * ei0, STRUCTURE_KEYS["damping"]: 0.006,
             STRUCTURE_KEYS["damping_plus_v2"]: 0.006}
    pert = load_scenario("hst-1990", overrides=overrides_for(base, [parse_scenario_key(k) for k in truth],
                                                              list(truth.values())))
    # the controller moves the first mode measurably: its closed-loop pole against the open-loop one
    first = {m["label"]: m for m in closed_loop_poles(pert)}["-V2 wing out-of-plane 1"]
    assert first["damping_ratio"] / first["open_loop_damping_ratio"] - 1 > 0.05        # > the 5 % sigma floor
    assert abs(first["frequency_hz"] / first["open_loop_frequency_hz"] - 1) > 5 * 5e-4  # > 5 frequency floors
    rec = pulse_test_record(pert, loop="closed", seed=4)
    pd.DataFrame(rec).to_parquet(tmp_path / "pulse.parquet")
    cal, _, extras = run_calibration("hst-1990", tmp_path / "pulse.parquet")      # loop = auto
    assert extras["loop"] == "closed"
    assert all(o.key.startswith("closed_loop_modes[") for o in cal.observations)
    est = dict(zip((p.name for p in cal.parameters), cal.estimate))
    unc = dict(zip((p.name for p in cal.parameters), cal.uncertainty))
    for k, v in truth.items():
        assert abs(est[k] - v) <= 3 * unc[k], (k, est[k], v, unc[k])
    assert est[STRUCTURE_KEYS["ei_minus_v2"]] == pytest.approx(truth[STRUCTURE_KEYS["ei_minus_v2"]], rel=0.01)
    assert est[STRUCTURE_KEYS["damping"]] == pytest.approx(0.006, rel=0.10)
    assert est[STRUCTURE_KEYS["damping_plus_v2"]] == pytest.approx(0.006, rel=0.10)

    biased, _, ex_open = run_calibration("hst-1990", tmp_path / "pulse.parquet", loop="open")
    assert ex_open["loop"] == "open" and all(o.key.startswith("modes[") for o in biased.observations)
    est_o = dict(zip((p.name for p in biased.parameters), biased.estimate))
    unc_o = dict(zip((p.name for p in biased.parameters), biased.uncertainty))
    truth_all = {p.name: truth.get(p.name, p.nominal) for p in biased.parameters}
    z_open = max(abs(est_o[k] - v) / unc_o[k] for k, v in truth_all.items())
    assert z_open > 5.0
    assert est_o[STRUCTURE_KEYS["damping"]] > 1.10 * 0.006
    assert biased.chi2_after > 5 * cal.chi2_after


def test_loop_state_tells_free_drift_from_closed_loop():
    """The rigid drift a pulse leaves: I/J in free drift (ratio ~1), returned to zero by the
    controller's integral action (ratio ~0)."""
    from jitterlab.calibration import loop_state, pulse_test_record
    from jitterlab.control.plant import effective_inertia
    from jitterlab.structure import coupled_modal_model

    sc = load_scenario("hst-1990")
    J = effective_inertia(coupled_modal_model(sc))
    for loop, lo, hi in (("open", 0.9, 1.1), ("closed", 0.0, 0.05)):
        rec = pulse_test_record(sc, loop=loop, axes=("V2",), decay_s=400.0)
        r = np.vstack([rec[f"v{i}"] for i in (1, 2, 3)])
        tq = np.vstack([rec[f"torque_v{i}"] for i in (1, 2, 3)])
        state, ratio = loop_state(rec["t"], r, tq, J, axes=("V2",))
        assert state == loop and lo <= ratio <= hi, (loop, ratio)


def test_closed_loop_poles_without_a_controller_is_an_input_error():
    from jitterlab.calibration import closed_loop_poles
    from jitterlab.calibration.closed_loop import closed_loop_system

    sc = load_scenario("hst-1990")
    lp = closed_loop_poles(sc)
    assert all(0 < m["frequency_hz"] <= 2.0 and 0 < m["damping_ratio"] < 1 for m in lp)
    assert len({m["label"] for m in lp}) == len(lp)
    # each pole, mapped back to the discrete loop (z = exp(s T), s = -zeta w + j w sqrt(1 - zeta^2)),
    # is an eigenvalue of the loop the chain closes (to rounding)
    cl, dp = closed_loop_system(sc)
    for m in lp:
        w = 2 * np.pi * m["frequency_hz"]
        z = np.exp((-m["damping_ratio"] * w + 1j * w * np.sqrt(1 - m["damping_ratio"] ** 2)) * dp.dt)
        assert np.min(np.abs(cl.eigenvalues - z)) < 1e-9, m
    import dataclasses

    with pytest.raises(InputError, match="no \\[control\\] table"):
        closed_loop_system(dataclasses.replace(sc, control=None))


# ------------------------------------------------------------------ per-phase levels
def test_phase_windows_cover_the_orbit_once():
    """Five phases per orbit, contiguous, no overlap, covering the record; the transitions are
    the penumbra plus the transition length."""
    from jitterlab.calibration.phases import PHASES, windows_from_orbit
    from jitterlab.orbit import scenario_orbit_geometry

    sc = load_scenario("hst-1990")
    g = scenario_orbit_geometry(sc)
    t = np.arange(-100.0, 2 * g.period, 1.0)
    w = windows_from_orbit(t, g, 300.0)
    assert w[0][1] == t[0] and w[-1][2] == t[-1]
    for (_, _, b), (_, a, _) in zip(w[:-1], w[1:]):
        assert a == pytest.approx(b, abs=1e-9)
    full = [x for x in w if x[1] > t[0] and x[2] < t[-1]]
    names = [x[0] for x in full]
    for p in PHASES:
        assert p in names
    e = g.eclipse
    exits = [b - a for p, a, b in full if p == "sun_exit"]
    assert exits[0] == pytest.approx(e.umbra_start - e.penumbra_start + 300.0, abs=1e-9)  # penumbra + T_tr


def test_phase_levels_of_a_known_signal():
    """rms and peak of the rates per phase; the LOS of a 0.1 arcsec circular motion (radius 0.1
    arcsec at every instant: rms = peak = 0.1 arcsec, through the rate integration)."""
    from jitterlab.calibration.phases import phase_levels
    from jitterlab.constants import ARCSEC

    t = np.arange(0.0, 1000.0, 0.1)
    w = 2 * np.pi * 0.1
    r = np.zeros((3, t.size))
    a = 0.1 * ARCSEC
    r[1] = a * w * np.cos(w * t)           # θ2 = a sin wt
    r[2] = -a * w * np.sin(w * t)          # θ3 = a cos wt (− a: a constant, removed)
    r[0] = 1e-7 * (t >= 500)               # a constant V1 rate in the second window only: not jitter
    lv = phase_levels(t, r, [("night", 0.0, 500.0), ("sun_entry", 500.0, 1000.0)])
    assert lv["sun_entry"]["rate_rms"]["V1"] == pytest.approx(0.0, abs=1e-20)
    assert lv["sun_entry"]["rate_rms"]["V2"] == pytest.approx(a * w / np.sqrt(2), rel=1e-3)
    assert lv["night"]["rate_peak"]["V3"] == pytest.approx(a * w, rel=1e-3)
    for ph in ("night", "sun_entry"):
        assert lv[ph]["los_rms_arcsec"] == pytest.approx(0.1, rel=1e-3)
        # the peak sees the trapezoidal integration's phase error ((ωΔt)²/12 ~ 3e-4) at one sample
        assert lv[ph]["los_peak_arcsec"] == pytest.approx(0.1, rel=5e-3)


def test_phase_levels_missing_channel_exit_2(tmp_path, capsys):
    import pandas as pd

    t = np.arange(0.0, 6000.0, 1.0)
    pd.DataFrame({"t": t, "v1": 0 * t, "v2": 0 * t}).to_csv(tmp_path / "flight.csv", index=False)
    _write(tmp_path / "obs.toml", '[phase_levels]\nfile = "flight.csv"\nquantities = ["rate_rms.V2", "los_rms_arcsec"]\n')
    _write(tmp_path / "fit.toml", '[[parameter]]\nkey = "spacecraft.appendages.+V2.drum.kinetic_torque"\n'
           'bounds = ["0.12 N*m", "0.185 N*m"]\n')
    rc = main(["calibrate", "hst-1990", "--observe", str(tmp_path / "obs.toml"), "--fit", str(tmp_path / "fit.toml"),
               "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and "'v3'" in err and "los_rms_arcsec" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


@pytest.mark.slow
def test_phase_levels_recover_the_controller_bandwidth(tmp_path):
    """A flight record (10 Hz gyro rates with the scenario's gyro noise, and the sun channel)
    simulated by the chain with the baseline controller's bandwidth at 0.25 Hz instead of the
    scenario's 0.2 Hz (an estimate, §2.2): its per-phase levels, calibrated from 0.2 Hz, give back
    0.25 Hz within 2 reported standard deviations and 2 %. (A cheap parameter: only the control
    stage reruns per evaluation.) The closed loop flies the loads stage's mechanism loads
    (``mechanisms_in_loop = false``): with the mechanisms inside the loop the slip sequence, and
    with it each phase's level, is a chaotic function of the controller at the scale of a
    finite-difference step, so a least-squares Jacobian of it means nothing."""
    import pandas as pd

    from jitterlab.calibration import chain_record, run_calibration
    from jitterlab.chain import RUNNERS, run_chain

    k = "control.controllers.baseline.bandwidth_hz"
    truth = 0.25
    scenario = _write(tmp_path / "loads-history.toml",
                      'name = "hst-1990-loads-history"\nextends = "hst-1990"\n[control]\nmechanisms_in_loop = false\n')
    sc = load_scenario(scenario, overrides={k: truth})
    res = run_chain(sc, runners={s: RUNNERS[s] for s in ("orbit", "thermal", "loads", "structure", "control")})
    pd.DataFrame(chain_record(res, sc, rate_hz=10.0, seed=3)).to_parquet(tmp_path / "flight.parquet")
    obs = _write(tmp_path / "obs.toml", '[phase_levels]\nfile = "flight.parquet"\n')
    fit = _write(tmp_path / "fit.toml", f'[[parameter]]\nkey = "{k}"\nbounds = [0.15, 0.3]\n')
    cal, _, extras = run_calibration(scenario, obs, fit)
    assert extras["phase_levels"]["phase_basis"] == "sun channel"
    json.dumps(extras["phase_levels"])        # part of the --json document
    assert {o.key.split(".")[1] for o in cal.observations} == {"sun_entry", "early_day", "late_day", "sun_exit",
                                                               "night"}
    est, unc = float(cal.estimate[0]), float(cal.uncertainty[0])
    assert np.isfinite(unc) and unc > 0
    assert abs(est - truth) <= 2 * unc, (est, unc)
    assert est == pytest.approx(truth, rel=0.02)
    assert cal.chi2_before > 10 * max(cal.chi2_after, 1.0)


def test_reused_stages_give_the_numbers_of_a_fresh_evaluation():
    """Upstream results are reused only for equal inputs: after evaluating at another value
    the model gives exactly what a fresh process (nothing to reuse) gives."""
    from jitterlab.calibration import model as model_mod

    m = ChainModel("hst-1990", ("spacecraft.surfaces.hst_bistem.absorptance",), ("thermal.max_gradient_K",))
    model_mod._REUSED.clear()            # nothing from an earlier test's evaluations
    a = m([0.38])
    b = m([0.45])            # the thermal stage reruns; the orbit is reused
    assert model_mod._REUSED["orbit"] and b[0] != a[0]
    assert np.array_equal(m([0.38]), a)
    model_mod._REUSED.clear()
    assert np.array_equal(m([0.45]), b)


def test_loop_option_bad_value_exit_2(tmp_path, capsys):
    rc = main(["calibrate", "hst-1990", "--observe", str(tmp_path / "none.parquet"), "--loop", "sideways"])
    err = capsys.readouterr().err
    assert rc == 2 and "--loop" in err and "sideways" in err and len(err.strip().splitlines()) == 1


def test_loop_option_without_a_telemetry_record_exit_2(tmp_path, capsys):
    _write(tmp_path / "obs.toml", '[[observation]]\nkey = "thermal.max_gradient_K"\nvalue = 30.0\nsigma = 1.0\n')
    _write(tmp_path / "fit.toml", '[[parameter]]\nkey = "spacecraft.surfaces.hst_bistem.absorptance"\n'
           'bounds = [0.3, 0.5]\n')
    rc = main(["calibrate", "hst-1990", "--observe", str(tmp_path / "obs.toml"), "--fit", str(tmp_path / "fit.toml"),
               "--loop", "open"])
    err = capsys.readouterr().err
    assert rc == 2 and "--loop" in err and "telemetry" in err and len(err.strip().splitlines()) == 1


def test_phase_levels_table_bad_quantity_exit_2(tmp_path, capsys):
    _write(tmp_path / "flight.csv", "t,v1,v2,v3\n0,0,0,0\n1,0,0,0\n")
    _write(tmp_path / "obs.toml", '[phase_levels]\nfile = "flight.csv"\nquantities = ["rate_rms.V4"]\n')
    rc = main(["calibrate", "hst-1990", "--observe", str(tmp_path / "obs.toml"), "--fit", str(tmp_path / "f.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and "quantities" in err and "rate_rms.V4" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_phase_levels_table_without_its_record_exit_2(tmp_path, capsys):
    """Every key of [phase_levels] describes a flight record: without 'file' the table would
    silently do nothing, so it is refused, naming what is missing and the alternative."""
    _write(tmp_path / "obs.toml", '[phase_levels]\nquantities = ["rate_rms.V2"]\n\n[[observation]]\n'
                                  'key = "modes[0].frequency_hz"\nvalue = 0.1\nsigma = 0.01\n')
    rc = main(["calibrate", "hst-1990", "--observe", str(tmp_path / "obs.toml"), "--fit", str(tmp_path / "f.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and "[phase_levels]" in err and "no 'file'" in err and "[[observation]]" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
