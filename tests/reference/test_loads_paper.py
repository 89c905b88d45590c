"""Checks of the loads stage against Foster, Tinker, Nurre & Till (1995), the HST solar-array paper.

The paper's transition model had the array plane in V2-V3 with the tip forces along V1
("because of the orientation of the solar-array tip forces along V1"), so these checks put the
Sun along +V1 (``attitude.sun_angle_from_v1 = 0``): the arrays track it into the V2-V3 plane,
as the hst-1990 check ``open_loop_v1_ratio`` does. Bands are the paper's statements (or the
scenario's declared checks); where the model does not meet them today the test is a strict
expected failure with its reason. The parameters are the hst-1990 scenario's (EST: see the file).
"""

import numpy as np
import pytest

from jitterlab.config import load_scenario
from jitterlab.constants import ARCSEC
from jitterlab.loads import run_stage
from jitterlab.loads.thermoelastic import equivalent_tip_force
from jitterlab.loads.transition import quarter_sine_loads, transition_response

IN = 0.0254


@pytest.fixture(scope="module")
def paper():
    sc = load_scenario("hst-1990", overrides={"attitude.sun_angle_from_v1": "0 deg", "loads.warmup_orbits": 0})
    return sc, run_stage(sc, {})


@pytest.mark.xfail(strict=True, reason="as the hst-1990 check dominant_frequency_v2: the FE boom has the EI of "
                   "the BI-STEM sleeves, which puts the first out-of-plane modes near 0.13 Hz")
def test_dominant_frequency_near_0p1_hz_in_v2(paper):
    # paper: "the 0.1-Hz frequency" (Fig. 22) and 0.1 Hz dominant in V2 in telemetry (Fig. 10);
    # the band of the scenario's check dominant_frequency_v2 (0.08-0.12 Hz)
    _, r = paper
    f = r.summary["transition"]["dominant_frequency_hz"]["V2"]
    lo, hi = _declared("dominant_frequency_v2").band
    assert lo <= f <= hi


def test_beat_period_is_one_over_the_frequency_split(paper):
    # a 10 % split of the wings' first frequencies gives the beating (Fig. 22); the envelope period
    # of the V2 rate (measured 77.8 s) equals 1/Δf of the two modes (78.0 s) within 3 %
    _, r = paper
    bp = r.summary["transition"]["beat_period_s"]
    ms = r.summary["mode_split"]
    assert bp == pytest.approx(ms["beat_period_s"], rel=0.03)
    f1, f2 = ms["frequencies_hz"]
    assert abs(f1 - f2) / min(f1, f2) == pytest.approx(0.10, abs=0.03)


def _v1_ratio(r):
    """The check ``open_loop_v1_ratio`` of hst-1990 on this loads result (the same metric)."""
    from jitterlab.checks import METRICS

    return METRICS["open_loop_v1_ratio"]({}, [{"loads": r.summary}])


def _declared(check_id):
    refs = load_scenario("hst-1990").references
    return next(c for c in refs.checks if c.id == check_id)


def test_the_v1_check_runs_in_this_geometry():
    # the scenario's check evaluates the loads stage in this module's geometry, without the orbit
    # simulation (the next test: its value is the same)
    run = _declared("open_loop_v1_ratio").runs[0]
    assert run.overrides() == {"attitude.sun_angle_from_v1": "0 deg", "loads.simulate_orbit": False}
    assert run.until == "loads" and not run.scenario


def test_the_transition_responses_do_not_use_the_orbit_simulation(paper):
    # the check's run skips the mechanisms' orbit: the transition responses (and with them the
    # check's value), the quasi-static tip deflection and the mode split are those of the run with
    # the orbit, to the bit; the orbit's own results are absent, not zero
    sc, full = paper
    run = _declared("open_loop_v1_ratio").runs[0]
    cheap = run_stage(load_scenario("hst-1990", overrides=run.overrides()), {})
    same = ("transition", "transition_thermal", "max_tip_deflection_m", "equivalent_tip_force_N",
            "transition_gradient_K", "mode_split", "sun_entry_s")
    assert {k: cheap.summary[k] for k in same} == {k: full.summary[k] for k in same}
    assert _v1_ratio(cheap) == _v1_ratio(full)
    for k in ("slip_events", "slip_events_by_mechanism", "slips", "orbit_response", "dissipated_J"):
        assert full.summary[k] is not None and cheap.summary[k] is None
    assert any("simulate_orbit = false" in n for n in cheap.summary["notes"])
    ds, dsf = cheap.dataset, full.dataset
    assert "orbit_rate" in dsf and "mechanism_x" in dsf
    assert "orbit_rate" not in ds and "mechanism_x" not in ds and "mechanism" not in ds.coords
    np.testing.assert_array_equal(ds["time"].values, dsf["time"].values)  # the orbit's sampling
    np.testing.assert_array_equal(ds["tip_deflection"].values, dsf["tip_deflection"].values)
    np.testing.assert_array_equal(ds["transition_rate"].values, dsf["transition_rate"].values)
    # the orbit loads are the booms' thermal end moments alone: every column a moment at a boom
    # end, equal to the full run's (the mechanisms load other DOFs), which has the mechanisms' too
    names = [str(n) for n in ds["load_dof"].values]
    assert names and all(":rot_V" in n and ("-tip" in n or "-root" in n) for n in names)
    np.testing.assert_array_equal(ds["force"].values, dsf["force"].sel(load_dof=names).values)
    assert set(names) < set(str(n) for n in dsf["load_dof"].values)


def test_v1_at_least_a_decade_below_v2_and_v3_for_tip_forces_along_v1(paper):
    # physics: a tip force along V1 has no moment about V1, so V1 is driven only through the
    # couplings (inertia products, the mounts' V1 offset, the wings' asymmetry): at least a
    # decade below max(V2, V3), where the scenario's orbital attitude (tip forces along V3) is
    # V1-dominated
    _, r = paper
    assert _v1_ratio(r) < 0.1


@pytest.mark.xfail(strict=True, reason="the paper's 'approximately two orders of magnitude' (10^-2.5..10^-1.5): "
                   "the model's V1 is only 1-1.5 orders below (open_loop_v1_ratio in docs/paper-checks.md)")
def test_v1_two_orders_below_v2_and_v3_as_the_paper(paper):
    # paper: the V1 response "approximately two orders of magnitude smaller than about V2 or V3"
    _, r = paper
    lo, hi = _declared("open_loop_v1_ratio").band
    assert lo <= _v1_ratio(r) <= hi


@pytest.mark.xfail(strict=True, reason="open loop with the EST array parameters, the 10-in. tip forces give "
                   "several times the telemetry rates (more than the half decade of 'consistent')")
def test_ten_inch_tip_deflection_gives_rates_of_the_telemetry_order(paper):
    # paper: "torques consistent with telemetry data could be induced on the vehicle by
    # application of a 10-in. tip deflection"; the dynamic analysis (Fig. 22, open loop) was
    # "compared with telemetry data", which showed 0.1-0.2 arcsec at ≈0.1 Hz, i.e. rates of
    # 0.06-0.13 arcsec/s. Scale the quarter-sine tip forces so that the seams-away booms deflect
    # 10 in. (0.49 N per boom). "Consistent" read as the same order of magnitude: within half a
    # decade (10^0.5) of the telemetry range, 0.019-0.41 arcsec/s.
    sc, r = paper
    from jitterlab.loads.transition import merge_columns
    from jitterlab.structure import coupled_modal_model

    cfg = r.config
    model = coupled_modal_model(sc)
    t = np.arange(0.0, 300.0, 0.05)
    names, F = merge_columns([quarter_sine_loads(t, c) for c in r.configs.values()])
    F10 = float(equivalent_tip_force(float(np.reshape(cfg.section_EI, (2, 2))[0, 0]), 10 * IN, cfg.boom_length))
    F = F * (F10 / np.max(np.abs(F)))
    tr = transition_response(model, t, names, F)
    peak = max(tr.peak_rate_arcsec_s["V2"], tr.peak_rate_arcsec_s["V3"])
    assert 0.06 / 10**0.5 < peak < 0.13 * 10**0.5


def test_thermal_tip_deflection_is_of_the_order_of_ten_inches(paper):
    # the paper's static analysis: a 10-in. tip deflection "could be caused by the thermal gradients";
    # the thermal stage's gradients (seams away, peak ≈34 K) give 0.33 m = 13 in. here
    _, r = paper
    d = r.summary["max_tip_deflection_m"]
    assert 4 * IN < d < 25 * IN


@pytest.mark.xfail(strict=True, reason="with the drum on the FE blanket (E·t·W/L, 26× the former 2000 N/m path) "
                   "the drums slip every second or so through the orbital day (≈6800 slips per orbit): no slip's "
                   "ring decays in isolation, so the paper's decaying day bursts are not reproduced")
def test_orbital_day_slips_give_decaying_bursts(paper):
    # Fig. 12: quiescent orbital-day oscillations "exhibited damping and a well-defined decay
    # pattern". Take the largest orbital-day slip 10-40 min after sunrise: the rate envelope on the
    # axis it excites most decays (measured 0.87 -> 0.04 arcsec/s over 2 min: the 0.58 Hz in-plane
    # mode with ζ = 0.01 decays by e^(-2π·0.58·0.01·90 s) = 0.04).
    _, r = paper
    ds = r.dataset
    t = ds["time"].values
    rate = ds["orbit_rate"].values
    e_start = r.summary["sun_entry_s"]
    P = t[-1] + (t[1] - t[0])
    day = [ev for ev in r.mechanisms.slip_events
           if 600.0 < np.mod(ev["t_s"] - e_start, P) < 2400.0]
    assert day, "expected stick-slip events during the orbital day"
    ev = max(day, key=lambda e: abs(e["load_step"]))
    i0 = np.searchsorted(t, ev["t_s"])
    w = rate[i0:i0 + int(120 / (t[1] - t[0]))]
    axis = int(np.argmax(np.max(np.abs(w), axis=0)))
    env = np.abs(w[:, axis])
    first = env[: len(env) // 4].max()
    last = env[-len(env) // 4:].max()
    assert first > 0 and last < 0.2 * first
    assert np.max(np.abs(w[:, axis])) / ARCSEC > 1e-3
