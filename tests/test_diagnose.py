"""Diagnosis engine on synthetic telemetry whose truth is known (numpy simulations below)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from jitterlab.diagnose import (
    diagnose,
    evidence_from_analysis,
    evidence_from_series,
    load_catalog,
    render_html,
    series_from_arrays,
)
from jitterlab.diagnose.evidence import (
    controller_phase,
    decay_of,
    find_terminators,
    line_fraction,
    significant_excess,
    welch_spectrum,
)

HST = load_catalog("hst")
J_V2 = 86868.0  # HST inertia about V2 [kg m^2] (hst-parameters.md §1, SEC)
ARCSEC = np.pi / 180 / 3600


# --------------------------------------------------------------------------------------------
# synthetic telemetry
# --------------------------------------------------------------------------------------------
def _ring(t, t0, f, zeta):
    """Unit free decay of a mode (f [Hz], zeta) started at t0 (zero before)."""
    w = 2 * np.pi * f
    tau = np.clip(t - t0, 0.0, None)
    return np.where(t >= t0, np.exp(-zeta * w * tau) * np.sin(w * np.sqrt(1 - zeta**2) * tau), 0.0)


def array_wheel_record(fs=5.0, duration=3600.0, seed=0, t_sunrise=600.0, t_sunset=2700.0,
                       wheel_amp=2e-8, noise=2e-9):
    """Array transients at both terminators + a continuous 0.35 Hz wheel line + gyro noise.

    Arrays: the paper's two out-of-plane modes 0.100/0.110 Hz (10 % stiffness difference, so a
    100 s beat) about V1/V2 and the 0.6 Hz in-plane mode about V3, zeta 0.5-1 %, amplitude
    3e-7 rad/s (0.1 arcsec of attitude at 0.1 Hz, as in the paper's Fig. 7).
    """
    t = np.arange(0.0, duration, 1.0 / fs)
    rng = np.random.default_rng(seed)
    amp = 2 * np.pi * 0.1 * 0.1 * ARCSEC  # 0.1 arcsec at 0.1 Hz -> 3.0e-7 rad/s
    ring = sum(_ring(t, t0, 0.100, 0.01) + 0.8 * _ring(t, t0 + 3.0, 0.110, 0.01) for t0 in (t_sunrise, t_sunset))
    inplane = sum(_ring(t, t0, 0.6, 0.005) for t0 in (t_sunrise, t_sunset))
    rate = noise * rng.standard_normal((3, t.size))
    rate[0] += 0.6 * amp * ring
    rate[1] += amp * ring
    rate[2] += 0.5 * amp * inplane + 0.1 * amp * ring
    rate += wheel_amp * np.sin(2 * np.pi * 0.35 * t + np.array([[0.0], [1.0], [2.0]]))
    sun = ((t >= t_sunrise) & (t < t_sunset)).astype(float)
    return t, rate, sun


def pd_loop(fs=20.0, duration=1500.0, delay_samples=11, delay_frac=0.24, disturbance=None, seed=0, J=J_V2):
    """Single-axis rigid body under a PD pointing law with a computational delay (numpy loop).

    ``tau_c = -J (Kp theta(t - d) + Kd w(t - d))``, omega_n = 2 pi 0.2 rad/s, zeta 0.7 (the
    parameter sheet's EST baseline). The fractional delay d = (11 + 0.24)/20 s puts the
    discrete loop just past its delay margin: a slowly growing oscillation near 0.31 Hz. With
    ``delay_samples=0`` the loop is stable and only reacts to `disturbance` [N m].
    """
    wn = 2 * np.pi * 0.2
    kp, kd = wn**2, 2 * 0.7 * wn
    dt = 1.0 / fs
    n = int(duration * fs)
    rng = np.random.default_rng(seed)
    td = 2e-8 * J * rng.standard_normal(n) if disturbance is None else disturbance
    th, w, tau = np.zeros(n), np.zeros(n), np.zeros(n)
    for k in range(n - 1):
        j0, j1 = max(k - delay_samples, 0), max(k - delay_samples - 1, 0)
        a = delay_frac if delay_samples else 0.0
        tau[k] = -J * (kp * ((1 - a) * th[j0] + a * th[j1]) + kd * ((1 - a) * w[j0] + a * w[j1]))
        w[k + 1] = w[k] + dt * (tau[k] + td[k]) / J
        th[k + 1] = th[k] + dt * w[k + 1]
    tau[-1] = tau[-2]
    return np.arange(n) * dt, w, tau


def controller_record(unstable=True, with_torque=True, seed=1):
    """Telemetry (10 Hz) of the V2 loop: unstable by itself, or stable against an array ring."""
    if unstable:
        t, w, tau = pd_loop()
    else:
        t20 = np.arange(0.0, 1500.0, 0.05)
        dist = 0.02 * (_ring(t20, 300.0, 0.1, 0.01) + _ring(t20, 900.0, 0.1, 0.01))  # N m, array-like
        t, w, tau = pd_loop(delay_samples=0, disturbance=dist)
    t, w, tau = t[::2], w[::2], tau[::2]
    rng = np.random.default_rng(seed)
    rate = 1e-9 * rng.standard_normal((3, t.size))
    rate[1] += w
    torque = 1e-4 * rng.standard_normal((3, t.size))
    torque[1] += tau
    return series_from_arrays(t, rate, torque_B=torque if with_torque else None)


@pytest.fixture(scope="module")
def array_wheel_diagnosis():
    t, rate, sun = array_wheel_record()
    return diagnose(evidence_from_series(series_from_arrays(t, rate, sun=sun)), HST)


@pytest.fixture(scope="module")
def unstable_series():
    return controller_record(unstable=True)


# --------------------------------------------------------------------------------------------
# the tests
# --------------------------------------------------------------------------------------------
def test_arrays_rank_first_wheels_present_but_not_dominant(array_wheel_diagnosis):
    d = array_wheel_diagnosis
    first = d.ranking[0]
    assert first.source == "solar_arrays" and first.verdict == "consistent" and first.dominant
    # the arrays' bands hold nearly all of the disturbance: the wheel line is 2e-8 against
    # ring-downs of 3e-7 rad/s, i.e. a few per cent of the variance
    assert first.explained_fraction > 0.85
    wheels = d.verdict("reaction_wheels")
    assert wheels.verdict == "consistent" and not wheels.dominant
    # analytic share of the wheel line: 3 axes x A^2/2 against the ring-downs' variance,
    # sum over rings of a^2 / (4 zeta omega) / T (cross terms of the beating pair < 5 %)
    amp, T = 2 * np.pi * 0.1 * 0.1 * ARCSEC, 3600.0
    s1, s2, s3 = 0.01 * 2 * np.pi * 0.1, 0.01 * 2 * np.pi * 0.11, 0.005 * 2 * np.pi * 0.6
    arrays_var = 2 / T * ((0.36 + 1 + 0.01) * amp**2 * (1 / (4 * s1) + 0.64 / (4 * s2)) + 0.25 * amp**2 / (4 * s3))
    wheel_var = 3 * (2e-8) ** 2 / 2
    # 25 %: the Welch estimate of a transient and the significance clipping of its skirts
    assert wheels.explained_fraction == pytest.approx(wheel_var / (arrays_var + wheel_var), rel=0.25)
    assert wheels.score < 0.2 * first.score
    assert [v.source for v in d.ranking].index("reaction_wheels") > 0
    # the paper's other mechanisms are eliminated by frequency, timing or spectral character
    for src in ("data_recorders", "magnetic_torquers", "ssm_thermal_creak", "aperture_door"):
        assert d.verdict(src).verdict == "eliminated", src
    # the FGS band (1-20 Hz) reaches above the 2.5 Hz Nyquist frequency: unless the telemetry was
    # anti-alias filtered, its upper part could fold onto anything -> undetermined, not a pass
    assert d.verdict("fine_guidance_sensors").verdict == "undetermined"
    # the dominant line: 0.1 Hz about V2 (within one 1/512 Hz Welch bin)
    assert d.dominant_frequencies_hz["V2"] == pytest.approx(0.1, abs=1.0 / 512)


@pytest.mark.parametrize("seed, wheel_amp", [(1, 2e-8), (2, 1e-8), (3, 4e-8)])
def test_ranking_is_not_a_lucky_seed(seed, wheel_amp):
    t, rate, sun = array_wheel_record(seed=seed, wheel_amp=wheel_amp)
    d = diagnose(evidence_from_series(series_from_arrays(t, rate, sun=sun)), HST)
    assert d.ranking[0].source == "solar_arrays" and d.ranking[0].verdict == "consistent"
    wheels = d.verdict("reaction_wheels")
    assert wheels.verdict == "consistent" and not wheels.dominant
    assert wheels.score < d.ranking[0].score


def test_antialiased_telemetry_eliminates_sources_above_nyquist():
    import dataclasses

    t, rate, sun = array_wheel_record()
    ev = evidence_from_series(series_from_arrays(t, rate, sun=sun))
    d = diagnose(dataclasses.replace(ev, antialiased=True), HST)
    fgs = d.verdict("fine_guidance_sensors")
    assert fgs.verdict == "eliminated"  # paper: "no output below 1 Hz"
    assert "anti-alias" in fgs.checks[0].text
    assert d.ranking[0].source == "solar_arrays"


def test_alias_of_a_mode_above_nyquist_is_reported_not_passed():
    # 1 s gyro samples, as in the paper: the 0.6 Hz in-plane mode appears at 0.4 Hz
    t = np.arange(0.0, 4000.0, 1.0)
    rate = 1e-9 * np.random.default_rng(7).standard_normal((3, t.size))
    rate[2] += 2e-7 * (_ring(t, 500.0, 0.6, 0.003) + _ring(t, 2500.0, 0.6, 0.003))
    d = diagnose(evidence_from_series(series_from_arrays(t, rate)), HST)
    assert d.dominant_frequencies_hz["V3"] == pytest.approx(0.4, abs=0.005)
    arrays = d.verdict("solar_arrays")
    freq = arrays.checks[0]
    assert freq.status == "undetermined" and "alias to 0.25-0.5 Hz" in freq.text
    assert freq.values["alias_fraction"] > 0.9
    assert arrays.verdict == "undetermined"


def test_array_evidence_in_words_and_numbers(array_wheel_diagnosis):
    arrays = {c.test: c for c in array_wheel_diagnosis.verdict("solar_arrays").checks}
    assert arrays["temporal"].status == "pass" and "terminator-locked" in arrays["temporal"].text
    # two terminators x 300 s windows cover ~19 % of the hour but hold nearly all the energy
    assert arrays["temporal"].values["terminator_energy_share"] > 0.8
    assert arrays["beats"].status == "pass"
    # 0.100 / 0.110 Hz -> 100 s beat; peak frequencies are good to ~1/4 bin (1/512 Hz)
    assert arrays["beats"].values["beat_period_s"] == pytest.approx(100.0, rel=0.15)
    assert arrays["decay"].status == "pass"
    # simulated zeta: 0.01 for the 0.100/0.110 Hz pair (its beating envelope is traced crest to
    # crest, 25 %), 0.005 for the 0.6 Hz mode (single mode, 10 %)
    assert arrays["decay"].values["damping_ratio_0.1hz"] == pytest.approx(0.01, rel=0.25)
    assert arrays["decay"].values["damping_ratio_0.6hz"] == pytest.approx(0.005, rel=0.1)
    assert arrays["axes"].status == "pass"
    assert arrays["orientation"].status == "undetermined"  # no array_angle channel
    creak = {c.test: c for c in array_wheel_diagnosis.verdict("ssm_thermal_creak").checks}
    assert creak["frequency"].status == "undetermined"  # 50-100 Hz is above the 2.5 Hz Nyquist
    assert creak["character"].status == "fail" and creak["character"].values["line_fraction"] > 0.7


def test_unstable_loop_is_attributed_to_the_controller(unstable_series):
    d = diagnose(evidence_from_series(unstable_series), HST)
    ctrl = d.verdict("pointing_control_system")
    assert d.ranking[0].source == "pointing_control_system" and ctrl.verdict == "consistent"
    check = next(c for c in ctrl.checks if c.test == "controller")
    assert check.status == "pass"
    # the torque leads the rate (rigid body: J dw/dt = tau, +90 deg) and accounts for the motion
    assert 45.0 < check.values["V2_phase_deg"] < 135.0
    assert check.values.get("V2_external_torque_ratio", 0.0) < 0.3
    # the oscillation (~0.31 Hz) lies outside the arrays' bands: arrays eliminated
    assert d.verdict("solar_arrays").verdict == "eliminated"


def test_without_torque_columns_the_controller_is_undetermined():
    d = diagnose(evidence_from_series(controller_record(unstable=True, with_torque=False)), HST)
    ctrl = d.verdict("pointing_control_system")
    assert ctrl.verdict == "undetermined"
    assert "no torque_v1..3 columns" in ctrl.evidence[0]
    t, rate, sun = array_wheel_record(duration=1800.0)
    d2 = diagnose(evidence_from_series(series_from_arrays(t, rate, sun=sun)), HST)
    assert d2.verdict("pointing_control_system").verdict == "undetermined"


def test_controller_reacting_to_an_external_disturbance_is_eliminated():
    # Paper Fig. 13: torques oppose and lag the rates. For tau = -J(Kp theta + Kd w) at the
    # disturbance frequency W the torque lags -w by atan(Kp / (W Kd)) = 55.0 deg at 0.1 Hz.
    d = diagnose(evidence_from_series(controller_record(unstable=False)), HST)
    ctrl = d.verdict("pointing_control_system")
    assert ctrl.verdict == "eliminated"
    check = next(c for c in ctrl.checks if c.test == "controller")
    wn = 2 * np.pi * 0.2
    f = check.values["V2_frequency_hz"]
    expected_lag = np.degrees(np.arctan(wn**2 / (2 * np.pi * f * 2 * 0.7 * wn)))
    # 3 deg: the semi-implicit Euler step of the simulation shifts the torque by half a
    # 20 Hz sample (0.9 deg at 0.1 Hz), plus the estimate's error
    assert check.values["V2_lag_deg"] == pytest.approx(expected_lag, abs=3.0)
    assert check.values["V2_power"] == pytest.approx(np.cos(np.radians(180 - expected_lag)), abs=0.05)
    assert "opposes the rate and lags it" in check.text


def test_pid_cancelling_a_slow_external_torque_is_not_blamed():
    # Below the integrator corner a PID torque is in phase with the rate (it puts power in)
    # while it only cancels an external torque: the torque balance must catch that.
    J, fs = J_V2, 20.0
    wn = 2 * np.pi * 0.2
    kp, kd, ki = wn**2, 2 * 0.7 * wn, wn**3 / 10  # the parameter sheet's EST PID
    t = np.arange(0.0, 4000.0, 1.0 / fs)
    td = 0.05 * np.sin(2 * np.pi * 0.005 * t)  # N m, slow external torque
    th, w, tau = np.zeros(t.size), np.zeros(t.size), np.zeros(t.size)
    integ = 0.0
    for k in range(t.size - 1):
        integ += th[k] / fs
        tau[k] = -J * (kp * th[k] + kd * w[k] + ki * integ)
        w[k + 1] = w[k] + (tau[k] + td[k]) / (J * fs)
        th[k + 1] = th[k] + w[k + 1] / fs
    tau[-1] = tau[-2]
    rate = np.zeros((3, t.size // 2))
    rate[1] = w[::2] + 1e-12 * np.random.default_rng(9).standard_normal(t.size // 2)
    torque = np.zeros_like(rate)
    torque[1] = tau[::2]
    d = diagnose(evidence_from_series(series_from_arrays(t[::2], rate, torque_B=torque)), HST)
    check = next(c for c in d.verdict("pointing_control_system").checks if c.test == "controller")
    assert check.values["V2_power"] > 0.5  # in phase: power flows from the controller
    assert check.values["V2_external_torque_ratio"] > 100.0
    assert check.status == "fail" and "cancelling an external disturbance" in check.text


# --------------------------------------------------------------------------------------------
# context channels: conditions and orientation
# --------------------------------------------------------------------------------------------
def _hga_record(sun_v1_value, gimbal_moving):
    t = np.arange(0.0, 2400.0, 0.2)
    rng = np.random.default_rng(3)
    rate = 2e-9 * rng.standard_normal((3, t.size))
    rate[2] += 2e-7 * (_ring(t, 400.0, 0.7, 0.005) + _ring(t, 1400.0, 0.7, 0.005))  # a 0.7 Hz boom mode
    gimbal = 1e-3 * t if gimbal_moving else np.zeros_like(t)  # 0.057 deg/s slew, or parked
    ctx = {"sun_v1": np.full(t.size, sun_v1_value), "hga_gimbal": gimbal}
    return series_from_arrays(t, rate, context=ctx)


def test_antenna_conditions_from_context_channels():
    hga = "high_gain_antennas"
    # -V1 not toward the Sun and the gimbal parked: the HGA could not act -> eliminated
    v = diagnose(evidence_from_series(_hga_record(0.0, False)), HST).verdict(hga)
    cond = next(c for c in v.checks if c.test == "condition")
    assert v.verdict == "eliminated" and cond.status == "fail"
    assert cond.values["energy_outside_conditions"] > 0.99
    # both conditions hold throughout -> the condition test passes
    v = diagnose(evidence_from_series(_hga_record(-0.9, True)), HST).verdict(hga)
    assert next(c for c in v.checks if c.test == "condition").status == "pass"
    # no context channels: undetermined, never a pass
    s = _hga_record(-0.9, True)
    bare = series_from_arrays(s.t, s.rate_B)
    v = diagnose(evidence_from_series(bare), HST).verdict(hga)
    assert next(c for c in v.checks if c.test == "condition").status == "undetermined"
    assert v.verdict == "undetermined"


def test_fgs_eliminated_when_the_disturbance_comes_with_the_fgs_off():
    # paper: "the vehicle disturbances were observed whether or not the FGS were in operation"
    t, rate, sun = array_wheel_record()
    fgs = "fine_guidance_sensors"
    # FGS off after 1500 s: the sunset transient (2700 s, about half of the disturbance energy)
    # came while the FGS could not act -> eliminated, although its band is not visible at 5 Hz
    s = series_from_arrays(t, rate, sun=sun, context={"fgs_active": np.where(t < 1500.0, 1.0, 0.0)})
    v = diagnose(evidence_from_series(s), HST).verdict(fgs)
    cond = next(c for c in v.checks if c.test == "condition")
    assert v.verdict == "eliminated" and cond.status == "fail"
    assert 0.3 < cond.values["energy_outside_conditions"] < 0.7
    # FGS on throughout: the condition holds, but the frequency test stays undetermined
    s = series_from_arrays(t, rate, sun=sun, context={"fgs_active": np.ones_like(t)})
    v = diagnose(evidence_from_series(s), HST).verdict(fgs)
    assert next(c for c in v.checks if c.test == "condition").status == "pass"
    assert v.verdict == "undetermined"


def test_orientation_dependence_of_the_array_response():
    t, rate, sun = array_wheel_record(duration=3600.0)
    # array angle steps by 30 deg at mid-record and the second transient moves from V2 to V1
    angle = np.where(t < 1800.0, 0.0, np.radians(30.0))
    second = t >= 1800.0
    rate[0, second], rate[1, second] = rate[1, second], 0.3 * rate[0, second]
    s = series_from_arrays(t, rate, sun=sun, context={"array_angle": angle})
    arrays = diagnose(evidence_from_series(s), HST).verdict("solar_arrays")
    orient = next(c for c in arrays.checks if c.test == "orientation")
    assert orient.status == "pass" and orient.values["axis_share_change"] > 0.2


# --------------------------------------------------------------------------------------------
# evidence functions against analytic results
# --------------------------------------------------------------------------------------------
def test_decay_recovers_damping_ratio():
    t = np.arange(0.0, 3000.0, 0.2)
    rate = 1e-9 * np.random.default_rng(4).standard_normal((3, t.size))
    rate[1] += 3e-7 * _ring(t, 500.0, 0.1, 0.01)
    s = series_from_arrays(t, rate)
    d = decay_of(s, 0.08, 0.12, 0.1, noise_psd=welch_spectrum(s).floor)
    # power envelope e^(-2 zeta w t); the moving average and band-pass bias it by < 15 %
    assert d.kind == "decaying" and d.damping_ratio == pytest.approx(0.01, rel=0.15)


def test_line_fraction_separates_lines_from_broadband():
    from scipy import signal

    t = np.arange(0.0, 4000.0, 0.2)
    rng = np.random.default_rng(5)
    line = np.vstack([3e-7 * np.sin(2 * np.pi * 0.1 * t), 0 * t, 0 * t]) + 1e-9 * rng.standard_normal((3, t.size))
    sos = signal.butter(2, [0.03, 1.5], btype="bandpass", fs=5.0, output="sos")
    broad = 1e-9 * rng.standard_normal((3, t.size))
    broad[0] += 1e-7 * signal.sosfilt(sos, rng.standard_normal(t.size))
    fracs = []
    for rate in (line, broad):
        sp = welch_spectrum(series_from_arrays(t, rate))
        fracs.append(line_fraction(sp, significant_excess(sp)))
    assert fracs[0] > 0.9 and fracs[1] < 0.3


def test_terminators_and_controller_phase_of_a_pd_law():
    t = np.arange(0.0, 100.0, 0.5)
    assert [(round(x.t_s, 2), x.kind) for x in find_terminators(t, (t > 30.2).astype(float) * (t < 70.0))] == [
        (30.25, "sunrise"), (69.75, "sunset")]
    # tau = -(Kp theta + Kd w) on a pure 0.2 Hz motion: phase 180 - atan(Kp/(W Kd)) exactly
    t = np.arange(0.0, 1000.0, 0.05)
    W = 2 * np.pi * 0.2
    w = np.sin(W * t)
    theta = -np.cos(W * t) / W
    kp, kd = 1.0, 2.0
    s = series_from_arrays(t, np.vstack([w, 0 * w, 0 * w]), torque_B=np.vstack([-(kp * theta + kd * w), 0 * w, 0 * w]))
    cp = controller_phase(s, 0, 0.2)
    assert cp.lag_deg == pytest.approx(np.degrees(np.arctan(kp / (W * kd))), abs=0.2)
    assert cp.coherence == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("kp, kd, f_hz", [(1.58, 1.76, 0.1), (1.58, 1.76, 0.6), (0.2, 3.0, 0.05), (4.0, 0.5, 0.3)])
def test_controller_phase_matches_an_independent_cross_spectrum(kp, kd, f_hz):
    # Independent implementation: the phase of scipy.signal.csd(w, tau) at the line, and the
    # analytic lag atan(Kp / (W Kd)) of a PD law, for damped sinusoidal rates plus noise.
    from scipy import signal

    fs = 10.0
    t = np.arange(0.0, 3000.0, 1.0 / fs)
    W = 2 * np.pi * f_hz
    env = np.exp(-2e-4 * t)
    w = env * np.sin(W * t)
    theta = -env * np.cos(W * t) / W  # integral of w up to O(decay / W)
    rng = np.random.default_rng(8)
    tau = -(kp * theta + kd * w) + 1e-3 * rng.standard_normal(t.size)
    s = series_from_arrays(t, np.vstack([w, 0 * w, 0 * w]), torque_B=np.vstack([tau, 0 * w, 0 * w]))
    cp = controller_phase(s, 0, f_hz)
    f, pxy = signal.csd(w, tau, fs=fs, nperseg=4096)
    k = int(np.argmin(np.abs(f - f_hz)))
    phase_csd = np.degrees(np.angle(pxy[k]))  # scipy: conj(X) Y -> phase of tau relative to w
    assert abs((cp.phase_deg - phase_csd + 180) % 360 - 180) < 1.0
    assert cp.lag_deg == pytest.approx(np.degrees(np.arctan(kp / (W * kd))), abs=1.0)
    assert cp.power < 0  # a PD law always removes energy


def test_run_stage_diagnoses_upstream_telemetry():
    import types

    import xarray as xr

    from jitterlab.diagnose import run_stage

    t, rate, sun = array_wheel_record(duration=2400.0, t_sunset=1800.0)
    ds = xr.Dataset({"v1": ("t", rate[0]), "v2": ("t", rate[1]), "v3": ("t", rate[2]), "sun": ("t", sun)},
                    coords={"t": t})
    res = run_stage(None, {"telemetry": types.SimpleNamespace(dataset=ds)})
    assert res.summary["ranking"][0]["source"] == "solar_arrays"
    assert res.html.startswith("<section") and res.dataset is None
    from jitterlab.errors import InputError

    with pytest.raises(InputError, match="no upstream stage produced telemetry"):
        run_stage(None, {})


# --------------------------------------------------------------------------------------------
# missing data, the analyze document, bad input
# --------------------------------------------------------------------------------------------
def test_analyze_document_alone_leaves_time_tests_undetermined():
    doc = {"sample_rate_hz": 5.0, "duration_s": 3600.0,
           "axes": {"V1": {"rms_rate_rad_s": 1e-7, "peaks": [{"frequency_hz": 0.1, "amplitude": 2e-7}]},
                    "V2": {"rms_rate_rad_s": 2e-7, "peaks": [{"frequency_hz": 0.1, "amplitude": 3e-7},
                                                             {"frequency_hz": 0.35, "amplitude": 2e-8}]},
                    "V3": {"rms_rate_rad_s": 5e-8, "peaks": [{"frequency_hz": 0.6, "amplitude": 1e-7}]}},
           "modes": [{"axis": "V2", "frequency_hz": 0.1, "damping_ratio": 0.01}],
           "beats": [{"axis": "V2", "frequencies_hz": [0.1, 0.11], "beat_period_s": 100.0}],
           "events": [], "jitter": {}, "warnings": []}
    d = diagnose(evidence_from_analysis(doc), HST)
    arrays = d.verdict("solar_arrays")
    assert arrays.verdict == "undetermined"  # character cannot be judged without the record
    status = {c.test: c.status for c in arrays.checks}
    assert status["frequency"] == "pass" and status["character"] == "undetermined"
    assert status["temporal"] == "undetermined"  # no events in the document
    assert d.verdict("data_recorders").verdict == "eliminated"  # nothing at 1.4 Hz
    assert all(v.verdict != "consistent" for v in d.ranking if v.source != "reaction_wheels")
    # with the document's events: two transients right after the two terminators
    doc["events"] = [{"t_start_s": 600.0, "t_end_s": 608.0, "kind": "sunrise"},
                     {"t_start_s": 601.0, "t_end_s": 780.0, "kind": "transient"},
                     {"t_start_s": 2700.0, "t_end_s": 2708.0, "kind": "sunset"},
                     {"t_start_s": 2702.0, "t_end_s": 2880.0, "kind": "transient"}]
    d = diagnose(evidence_from_analysis(doc), HST)
    temporal = next(c for c in d.verdict("solar_arrays").checks if c.test == "temporal")
    assert temporal.status == "pass" and temporal.values["locked_event_share"] == 1.0
    assert d.verdict("magnetic_torquers").verdict == "eliminated"  # continuous only


def test_no_disturbance_means_everything_undetermined():
    t = np.arange(0.0, 1200.0, 0.2)
    s = series_from_arrays(t, 1e-9 * np.random.default_rng(6).standard_normal((3, t.size)))
    d = diagnose(evidence_from_series(s), HST)
    assert {v.verdict for v in d.ranking} == {"undetermined"}


def test_series_validation_names_the_problem():
    from jitterlab.errors import InputError

    t = np.arange(100.0)
    with pytest.raises(InputError, match="row 50"):
        r = np.zeros((3, 100))
        r[1, 50] = np.nan
        series_from_arrays(t, r)
    with pytest.raises(InputError, match="uniform sampling"):
        series_from_arrays(np.r_[t[:50], t[50:] + 5.0], np.zeros((3, 100)))


# --------------------------------------------------------------------------------------------
# CLI and report
# --------------------------------------------------------------------------------------------
def _write_csv(path, t, rate, **cols):
    df = pd.DataFrame({"t": t, "v1": rate[0], "v2": rate[1], "v3": rate[2], **cols})
    df.to_csv(path, index=False)


def test_cli_json_ranking(tmp_path, capsys):
    from jitterlab.cli import main

    t, rate, sun = array_wheel_record(duration=2400.0, t_sunset=1800.0)
    p = tmp_path / "tlm.csv"
    _write_csv(p, t, rate, sun=sun, array_angle=np.zeros_like(t))
    rc = main(["diagnose", str(p), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    doc = json.loads(out)
    assert doc["ranking"][0]["source"] == "solar_arrays"
    for entry in doc["ranking"]:
        assert set(entry) >= {"source", "score", "verdict", "evidence"}
        assert entry["verdict"] in ("consistent", "eliminated", "undetermined")
        assert all(isinstance(e, str) for e in entry["evidence"]) and entry["evidence"]
    # the file path runs the forensics stage's analysis: the decay test uses its ERA modes
    arrays = doc["ranking"][0]
    decay = next(x for x in arrays["tests"] if x["test"] == "decay")
    assert decay["status"] == "pass" and "identified modes" in decay["text"]
    # simulated zeta 0.01 (0.100 Hz) recovered by ERA on the free decays within 10 %
    assert decay["values"]["damping_ratio_0.1hz"] == pytest.approx(0.01, rel=0.1)
    # human output, and the report's HTML section
    frag = tmp_path / "diag.html"
    assert main(["diagnose", str(p), "--no-modes", "--html", str(frag)]) == 0
    assert "Solar arrays" in capsys.readouterr().out
    assert frag.read_text().startswith('<section class="jitterlab-diagnose">')


@pytest.mark.parametrize("content, needle", [
    ("t,v1,v2\n0,0,0\n1,0,0\n", "v3"),
    ("t,v1,v2,v3\n0,0,0,abc\n1,0,0,0\n", "v3"),
])
def test_cli_bad_telemetry_exits_2(tmp_path, capsys, content, needle):
    from jitterlab.cli import main

    p = tmp_path / "bad.csv"
    p.write_text(content)
    rc = main(["diagnose", str(p), "--json"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and "Traceback" not in err and needle in err
    assert main(["diagnose", str(tmp_path / "missing.csv")]) == 2


def test_cli_analyze_document(tmp_path, capsys):
    from jitterlab.cli import main

    doc = {"sample_rate_hz": 5.0, "duration_s": 3600.0,
           "axes": {ax: {"rms_rate_rad_s": 1e-7, "peaks": [{"frequency_hz": 1.4, "amplitude": 1e-8}]}
                    for ax in ("V1", "V2", "V3")},
           "modes": [], "beats": [], "events": [], "warnings": []}
    p = tmp_path / "analysis.json"
    p.write_text(json.dumps(doc))
    assert main(["diagnose", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {e["source"]: e["verdict"] for e in out["ranking"]}["solar_arrays"] == "eliminated"
    # the document plus the record it came from: the time-domain tests run too
    t, rate, sun = array_wheel_record(duration=2400.0, t_sunset=1800.0)
    tlm = tmp_path / "tlm.csv"
    _write_csv(tlm, t, rate, sun=sun)
    assert main(["diagnose", str(p), "--telemetry", str(tlm), "--antialiased", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    fgs = {e["source"]: e for e in out["ranking"]}["fine_guidance_sensors"]
    assert any(x["test"] == "frequency" and "anti-alias" in x["text"] for x in fgs["tests"])
    assert main(["diagnose", str(tlm), "--telemetry", str(tlm)]) == 2  # --telemetry needs a .json FILE
    p.write_text("{not json")
    assert main(["diagnose", str(p), "--json"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_html_fragment(array_wheel_diagnosis):
    html = render_html(array_wheel_diagnosis)
    assert html.startswith('<section class="jitterlab-diagnose">') and html.endswith("</section>")
    for v in array_wheel_diagnosis.ranking:
        assert v.name in html
    assert html.count("<tr>") == 1 + len(array_wheel_diagnosis.ranking)


def test_read_series_reads_the_file_once_with_its_context_channels(tmp_path, monkeypatch):
    """`read_series` (the telemetry beside an analyze document) takes the context channels from
    the one read that validates the record: the same channels, the file read once."""
    from jitterlab.diagnose import read_series

    t = np.arange(2000) * 0.5
    p = tmp_path / "ctx.csv"
    pd.DataFrame({"t": t, "v1": 1e-7 * np.sin(0.3 * t), "v2": 0 * t, "v3": 0 * t,
                  "array_angle": 0.25 * np.arange(2000)}).to_csv(p, index=False)  # exact in decimal
    calls = []
    real = pd.read_csv
    monkeypatch.setattr(pd, "read_csv", lambda *a, **k: calls.append(a) or real(*a, **k))
    series, _ = read_series(p)
    assert len(calls) == 1
    np.testing.assert_array_equal(series.context["array_angle"], 0.25 * np.arange(2000))
