"""The paper's checks as metrics: each on constructed histories that hold the paper's statement
(pass) and that violate it (fail), the check tables' validation, and the runs a check compares
with (`jitterlab.checks.chain_runner`)."""

from __future__ import annotations

import numpy as np
import pytest

from jitterlab.checks import (
    CRITERIA,
    IN_PLANE_BAND_HZ,
    METRICS,
    CheckConfig,
    RunConfig,
    chain_runner,
    evaluate_checks,
)
from jitterlab.config import load_scenario
from jitterlab.errors import InputError
from jitterlab.pointing import band_rms, orbit_segments

# A constructed orbit: 5800 s, sunset at 3000 s, sunrise at 5100 s (35 min night), 5-min
# transitions, 60-s windows every 30 s, requirement 0.007 arcsec.
P, SUNSET, SUNRISE, TR, W, REQ = 5800.0, 3000.0, 5100.0, 300.0, 60.0, 0.007
T = np.arange(30.0, P - 30.0 + 1e-9, 30.0)


def _profile(level):
    """A jitter_profile whose windowed LOS rms is `level(part)` in each part of the orbit."""
    seg = orbit_segments(T, period=P, sunset=SUNSET, sunrise=SUNRISE, transition=TR, window=W)
    v = np.full(T.size, level("other"))
    for part in ("night", "early_day", "late_day", "transition"):  # transition last: it wins
        v[seg[part]] = level(part)
    return {"jitter_profile": {"window_s": W, "requirement_arcsec": REQ, "t_s": list(T), "los_rms_arcsec": list(v),
                               "period_s": P, "sunset_s": SUNSET, "sunrise_s": SUNRISE, "transition_s": TR}}


def _levels(**kw):
    base = {"transition": 0.2, "early_day": 0.15, "night": 0.05, "late_day": 0.003, "other": 0.05}
    base.update(kw)
    return lambda part: base[part]


def test_orbit_segments_follow_the_terminators():
    seg = orbit_segments(T, period=P, sunset=SUNSET, sunrise=SUNRISE, transition=TR, window=W)
    # no window is in two of the pattern's parts
    parts = np.vstack([seg[k] for k in ("transition", "early_day", "late_day", "night")]).astype(int)
    assert parts.sum(axis=0).max() == 1
    tr = T[seg["transition"]]
    # half a window before each terminator to 5 min after it; the times wrap around the orbit
    assert set(tr) == set(T[((T >= SUNSET - 30) & (T <= SUNSET + TR)) | ((T >= SUNRISE - 30) & (T <= SUNRISE + TR))])
    assert T[seg["late_day"]].min() == SUNSET - 480 and T[seg["late_day"]].max() == SUNSET - 60
    assert T[seg["night"]].min() > SUNSET + TR + 30 - 1e-9 and T[seg["night"]].max() < SUNRISE - 30
    day_len = P - (SUNRISE - SUNSET)
    early = np.mod(T[seg["early_day"]] - SUNRISE, P)
    assert early.min() > TR + 30 and early.max() <= day_len / 2
    # shifting the record by whole orbits changes nothing
    seg2 = orbit_segments(T + 3 * P, period=P, sunset=SUNSET, sunrise=SUNRISE, transition=TR, window=W)
    assert all(np.array_equal(seg[k], seg2[k]) for k in seg)


def test_day_night_pattern_passes_the_papers_pattern():
    c = METRICS["day_night_pattern"](_profile(_levels()))
    assert c.holds and "all hold" in c.text
    # the early day at 0.19 of a 0.2 transition is still "nearly as large" and below it
    assert METRICS["day_night_pattern"](_profile(_levels(early_day=0.19))).holds


@pytest.mark.parametrize("change, broken", [
    ({"late_day": 0.02}, "last 8 min of day quiet"),                  # not quiet before sunset
    ({"night": 0.3}, "transitions largest"),                           # a night louder than the transitions
    ({"night": 0.16}, "night quieter than early day"),                 # night louder than the early day
    ({"early_day": 0.25}, "transitions largest"),                      # the early day above the transitions
    ({"early_day": 0.06}, "early day nearly as large (>= 1/2)"),       # a quiet early day
])
def test_day_night_pattern_fails_each_violation(change, broken):
    c = METRICS["day_night_pattern"](_profile(_levels(**change)))
    assert not c.holds and not c.parts[broken] and broken in c.text


def test_day_night_pattern_needs_the_terminators():
    doc = _profile(_levels())
    doc["jitter_profile"]["sunset_s"] = None           # an orbit without eclipse has no pattern
    assert METRICS["day_night_pattern"](doc) is None
    assert METRICS["day_night_pattern"]({}) is None


def test_terminator_excess_fraction():
    f = METRICS["terminator_excess_fraction"]
    # excess only at the terminators (the rest below the requirement): all of it there
    only = _profile(_levels(early_day=0.005, night=0.004, late_day=0.003, other=0.006))
    assert f(only) == 1.0
    # excess through the day as well: most of the excess windows are not at a terminator
    assert f(_profile(_levels())) < 0.3
    # no excess at all: nothing to place, the claim of an excess fails
    assert f(_profile(_levels(transition=0.006, early_day=0.005, night=0.004, other=0.006))) is None
    sc = load_scenario("hst-1990-phase1")
    rows = {c["id"]: c for c in evaluate_checks(only, sc.references)}
    assert rows["phase1_terminator_excess"]["verdict"] == "pass"
    worse = {c["id"]: c for c in evaluate_checks(_profile(_levels()), sc.references)}
    assert worse["phase1_terminator_excess"]["verdict"] in ("fail", "expected-fail")


def _bands(a06, a012=0.0, a_noise=0.0, seed=0):
    """attitude_band_rms_arcsec of a 20-Hz record: a06 arcsec at 0.6 Hz in V3, a012 at 0.12 Hz in V2."""
    t = np.arange(0.0, 2000.0, 0.05)
    rng = np.random.default_rng(seed)
    out = {}
    for ax, x in (("V1", 0 * t), ("V2", a012 * np.sin(2 * np.pi * 0.12 * t)),
                  ("V3", a06 * np.sin(2 * np.pi * 0.6 * t + 0.3) + a_noise * rng.standard_normal(t.size))):
        b = band_rms(t, x, f_max=5.0)
        out.update({k: b[k] for k in ("f_lo_hz", "f_hi_hz", "f_centre_hz")})
        out[ax] = b["rms"]
    return {"attitude_band_rms_arcsec": out}


def test_band_rms_is_parseval():
    t = np.arange(0.0, 1000.0, 0.05)
    x = 2.0 * np.sin(2 * np.pi * 0.1 * t) + 0.5 * np.sin(2 * np.pi * 0.63 * t)
    b = band_rms(t, x)
    rms = np.asarray(b["rms"])
    # each line lands in its own band with amplitude/sqrt(2); the bands together hold the variance
    k1, k2 = np.argsort(rms)[-2:][::-1]
    assert b["f_centre_hz"][k1] == pytest.approx(0.1, rel=1e-9) and rms[k1] == pytest.approx(2 / np.sqrt(2), rel=1e-6)
    assert b["f_centre_hz"][k2] == pytest.approx(0.631, rel=1e-3) and rms[k2] == pytest.approx(0.5 / np.sqrt(2), rel=1e-6)
    assert np.sum(rms**2) == pytest.approx(np.var(x), rel=1e-9)
    with pytest.raises(InputError, match="uniformly"):
        band_rms(np.r_[t[:10], t[10:] + 0.01], np.r_[x[:10], x[10:]])


def test_in_plane_band_reduction():
    f = METRICS["in_plane_band_reduction"]
    phase1 = _bands(0.02, a012=0.001)
    # phase 3 cuts the 0.6 Hz line 4x; a larger 0.12 Hz line outside the band does not count
    assert f(_bands(0.005, a012=0.05), [phase1]) == pytest.approx(0.25, rel=1e-6)
    assert f(_bands(0.02), [phase1]) == pytest.approx(1.0, rel=1e-6)
    assert IN_PLANE_BAND_HZ[0] < 0.6 < 0.66 < IN_PLANE_BAND_HZ[1] and IN_PLANE_BAND_HZ[0] > 0.25
    refs = load_scenario("hst-1990-phase3").references
    rows = {c["id"]: c for c in evaluate_checks(_bands(0.005), refs, runner=lambda rc: phase1)}
    assert rows["phase3_0p6hz_reduction"]["verdict"] == "pass"
    assert rows["phase3_0p6hz_reduction"]["value"] == pytest.approx(0.25, rel=1e-6)
    rows = {c["id"]: c for c in evaluate_checks(_bands(0.015), refs, runner=lambda rc: phase1)}
    assert rows["phase3_0p6hz_reduction"]["verdict"] in ("fail", "expected-fail")
    # without a runner the comparison has no value and fails
    rows = {c["id"]: c for c in evaluate_checks(_bands(0.005), refs)}
    assert rows["phase3_0p6hz_reduction"]["value"] is None
    assert rows["phase3_0p6hz_reduction"]["verdict"] in ("fail", "expected-fail")


def test_science_fraction_band():
    refs = load_scenario("hst-1990-phase3").references
    verdict = lambda f: {c["id"]: c for c in evaluate_checks(  # noqa: E731
        {"pointing": {"fraction_within_requirement": f}}, refs)}["phase3_science_fraction"]["verdict"]
    assert verdict(0.95) == "pass" and verdict(0.91) == "pass"
    # far below "about 95 %", and "all of the time" (nothing lost) are not the paper's
    assert verdict(0.7) != "pass" and verdict(1.0) != "pass"


def _pointing(frac, worst):
    return {"pointing": {"fraction_within_requirement": frac, "worst_window_rms_arcsec": worst}}


def test_hst1993_requirement_has_three_parts():
    refs = load_scenario("hst-1993").references

    def row(frac, worst, quiet_worst):
        rows = {c["id"]: c for c in evaluate_checks(_pointing(frac, worst), refs,
                                                    runner=lambda rc: _pointing(1.0, quiet_worst))}
        return rows["hst1993_requirement"]

    ok = row(0.96, 0.011, 0.009)
    assert ok["verdict"] == "pass" and all(ok["parts"].values()) and ok["band"] == CRITERIA["hst1993_requirement"]
    assert row(0.94, 0.011, 0.009)["verdict"] != "pass"      # 94 % within 0.007 arcsec
    assert row(0.96, 0.0121, 0.009)["verdict"] != "pass"     # one window above 0.012 arcsec
    noise = row(1.0, 0.0006, 0.00001)                        # quiet, but only the sensors' noise
    assert noise["verdict"] != "pass" and not noise["parts"]["residual not sensor noise (noise-free worst >= 1/2)"]


def test_hst1993_unattenuated_vs_1990_attenuated():
    refs = load_scenario("hst-1993").references
    cfg = next(c for c in refs.checks if c.id == "hst1993_unattenuated_vs_1990_attenuated")
    assert cfg.runs[0].overrides() == {"control.active": "baseline"} and cfg.runs[1].scenario == "hst-1990-phase3"

    def row(sa2_baseline, sa1_phase3):
        runner = lambda rc: _pointing(0.5, sa1_phase3 if rc.scenario == "hst-1990-phase3" else sa2_baseline)  # noqa: E731
        rows = {c["id"]: c for c in evaluate_checks(_pointing(0.99, 0.005), refs, runner=runner)}
        return rows["hst1993_unattenuated_vs_1990_attenuated"]

    r = row(0.04, 0.03)
    assert r["verdict"] == "pass" and r["value"] == pytest.approx(4 / 3)
    assert row(0.001, 0.03)["verdict"] != "pass"    # 30x quieter is not "comparable"
    assert row(0.3, 0.03)["verdict"] != "pass"      # nor 10x louder


def test_open_loop_v1_ratio():
    refs = load_scenario("hst-1990").references
    cfg = next(c for c in refs.checks if c.id == "open_loop_v1_ratio")
    # the paper's analysis geometry, whatever the scenario's orbital attitude
    assert cfg.runs[0].overrides()["attitude.sun_angle_from_v1"] == "0 deg" and cfg.runs[0].until == "loads"

    def row(v1, v2, v3):
        run = {"loads": {"transition": {"peak_rate_arcsec_s": {"V1": v1, "V2": v2, "V3": v3}}}}
        return {c["id"]: c for c in evaluate_checks({}, refs, runner=lambda rc: run)}["open_loop_v1_ratio"]

    assert row(0.01, 1.0, 0.5)["verdict"] == "pass" and row(0.01, 1.0, 0.5)["value"] == pytest.approx(0.01)
    assert row(0.07, 1.0, 0.5)["verdict"] != "pass"      # 1.2 orders below: not "two orders"
    assert row(5.0, 0.5, 0.08)["verdict"] != "pass"      # V1-dominated


def test_check_tables_are_validated():
    with pytest.raises(InputError, match="compares with 1 other run"):
        CheckConfig(id="x", claim="c", metric="open_loop_v1_ratio", band=(0.0, 1.0))
    with pytest.raises(InputError, match="several parts"):
        CheckConfig(id="x", claim="c", metric="day_night_pattern", band=(0.0, 1.0))
    with pytest.raises(InputError, match="not one of several parts"):
        CheckConfig(id="x", claim="c", metric="orbit.period_s", holds=True)
    with pytest.raises(InputError, match="one of band"):
        CheckConfig(id="x", claim="c", metric="orbit.period_s", band=(0.0, 1.0), equals="a")
    with pytest.raises(InputError, match="built-in scenario"):
        RunConfig(scenario="../etc/passwd")
    with pytest.raises(InputError, match="until"):
        RunConfig(until="everything")
    with pytest.raises(InputError, match="PATH=VALUE"):
        RunConfig(set=("no equals sign",))
    with pytest.raises(InputError, match="at most 32"):
        RunConfig(set=tuple(f"orbit.beta={i} deg" for i in range(33)))


def test_chain_runner_reuses_the_stages_whose_inputs_did_not_change(monkeypatch):
    from jitterlab import chain

    calls = []

    def orbit(sc, up):
        calls.append(sc.orbit.beta)
        return chain._run_orbit(sc, up)

    monkeypatch.setattr(chain, "RUNNERS", {"orbit": orbit})
    main = chain.run_chain(load_scenario("hst-1990"))
    assert len(calls) == 1
    run = chain_runner(main)
    # the pointing window does not enter the orbit stage: it is reused, not recomputed
    doc = run(RunConfig(set=("pointing.window=30 s",), until="orbit"))
    assert len(calls) == 1 and doc["orbit"]["period_s"] == main.summary()["orbit"]["period_s"]
    # another beta is another orbit; asked again, the same run is not made twice
    doc = run(RunConfig(set=("orbit.beta=30 deg",), until="orbit"))
    run(RunConfig(set=("orbit.beta=30 deg",), until="orbit"))
    assert len(calls) == 2 and round(doc["orbit"]["beta_deg"]) == 30
    # another built-in scenario, with its own orbit (hst-1993: 593 km)
    doc = run(RunConfig(scenario="hst-1993", until="orbit"))
    assert len(calls) == 3 and doc["scenario"] == "hst-1993"
    with pytest.raises(InputError, match="overrides|beta"):
        run(RunConfig(set=("orbit.beta=1 m",), until="orbit"))


def test_chain_runner_on_threads_waits_for_a_matching_run_under_way_and_runs_each_once(monkeypatch):
    import concurrent.futures
    import threading

    from jitterlab import chain
    from jitterlab.chain import with_overrides
    from jitterlab.cli.run import SideThreads

    calls = []

    def orbit(sc, up):
        calls.append(round(sc.orbit.beta, 6))
        return chain._run_orbit(sc, up)

    monkeypatch.setattr(chain, "RUNNERS", {"orbit": orbit})
    sc = load_scenario("hst-1990")
    serial = chain_runner(scenario=sc)
    beta30 = RunConfig(set=("orbit.beta=30 deg",), until="orbit")
    want = serial(beta30)
    assert len(calls) == 1
    # a run of beta = 30 deg under way: the check run waits for it and reuses its orbit stage
    pending = concurrent.futures.Future()
    with SideThreads(2) as ex:
        run = chain_runner(scenario=sc, executor=ex)
        run.add_known((with_overrides(sc, {"orbit.beta": "30 deg"}), pending))
        run.prefetch(beta30)
        run.prefetch(beta30)       # asked twice: one run
        threading.Event().wait(0.2)
        assert len(calls) == 1     # waiting for the run under way, not computing its own
        pending.set_result(chain.run_chain(with_overrides(sc, {"orbit.beta": "30 deg"})))
        assert len(calls) == 2     # (that run itself)
        got = run(beta30)
        other = run(RunConfig(set=("orbit.beta=10 deg",), until="orbit"))
    assert len(calls) == 3 and got == want and round(other["orbit"]["beta_deg"]) == 10


def test_run_json_lists_every_declared_check_with_band_basis_and_verdict(tmp_path, capsys, monkeypatch):
    import json

    from jitterlab import chain
    from jitterlab.cli import main

    # the orbit stage only: the checks that need later stages have no value and fail (none drops out)
    monkeypatch.setattr(chain, "RUNNERS", {"orbit": chain.RUNNERS["orbit"]})
    rc = main(["run", "hst-1990", "--out", str(tmp_path / "o"), "--json", "--no-report"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    doc = json.loads(cap.out)
    declared = load_scenario("hst-1990").references.checks
    assert [c["id"] for c in doc["checks"]] == [c.id for c in declared]
    rows = {c["id"]: c for c in doc["checks"]}
    assert rows["orbital_period"]["verdict"] == "pass"
    dn = rows["day_night_pattern"]
    assert dn["band"] == CRITERIA["day_night_pattern"] and dn["value"] is None and dn["verdict"] == "expected-fail"
    ol = rows["open_loop_v1_ratio"]
    assert ol["band"] == [0.00316, 0.0316] and ol["basis"] == "predicted" and ol["value"] is None
    assert "check run: this scenario attitude.sun_angle_from_v1=0 deg" in cap.err
