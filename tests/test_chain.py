"""The orchestrator: sequencing, skipping what is missing, one result field per stage.

Stand-in stages (runners passed to `run_chain`) make the sequencing testable independently of
the physics stages, which have their own tests.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import xarray as xr

from jitterlab import chain
from jitterlab.chain import REQUIRES, RUNNERS, STAGES, ChainResult, run_chain
from jitterlab.config import load_scenario
from jitterlab.errors import InputError


@dataclasses.dataclass(frozen=True)
class _R:
    summary: dict
    dataset: xr.Dataset | None = None


def _recorder(name, log, dataset=None):
    def run(scenario, upstream):
        log.append((name, tuple(upstream)))
        return _R({"ran": name}, dataset)

    return run


@pytest.fixture(scope="module")
def hst():
    return load_scenario("hst-1990")


def _all_tables(sc):
    tables = {t for ts in chain._NEEDS_TABLES.values() for t in ts}
    return dataclasses.replace(sc, **{n: (getattr(sc, n) or object()) for n in tables})


def test_stages_run_in_order_with_their_upstream(hst):
    log, started = [], []
    runners = {n: _recorder(n, log) for n in STAGES}
    res = run_chain(_all_tables(hst), runners=runners, on_stage=started.append)
    assert [n for n, _ in log] == list(STAGES) == started
    for k, (name, upstream) in enumerate(log):
        assert upstream == STAGES[:k]  # each stage sees exactly the stages before it
        assert getattr(res, name).summary == {"ran": name}
    assert res.missing == ()


def test_missing_stage_skips_its_dependents(hst):
    log = []
    runners = {n: _recorder(n, log) for n in STAGES if n != "structure"}
    res = run_chain(_all_tables(hst), runners=runners)
    # control needs structure, pointing needs control: neither can run.
    assert {"structure", "control", "pointing"} <= set(res.missing)
    assert res.why_missing["control"] == "needs structure"
    assert res.why_missing["structure"].startswith("not available")
    assert res.control is None and res.pointing is None
    s = res.summary()
    assert s["stages_missing_reasons"]["pointing"] == "needs control"
    assert s["thermal"] == {"ran": "thermal"}


def test_until_stops_after_the_named_stage(hst):
    res = run_chain(hst, until="orbit")
    assert res.orbit is not None and res.missing == STAGES[1:]
    assert res.why_missing["thermal"] == "after until='orbit'"
    with pytest.raises(InputError, match="until"):
        run_chain(hst, until="telemetry")


def test_stage_without_its_table_is_reported_not_run(hst):
    sc = dataclasses.replace(hst, orbit=None)
    res = run_chain(sc, runners={"orbit": RUNNERS["orbit"]})
    assert res.orbit is None and res.why_missing["orbit"] == "the scenario has no [orbit] table"


def test_summary_keys_follow_design(hst):
    pt = _R({"requirement_arcsec": 0.007, "dominant_frequencies_hz": {"V1": 0.1, "V2": 0.1, "V3": 0.6}})
    st = _R({"modes": [{"frequency_hz": 0.1, "damping_ratio": 0.005, "label": "wing"}]})
    res = ChainResult(scenario=hst, orbit=RUNNERS["orbit"](hst, {}), structure=st, pointing=pt,
                      missing=("thermal", "loads", "control"))
    s = res.summary()
    assert s["scenario"] == "hst-1990"
    assert s["modes"] == st.summary["modes"]
    assert "modes" not in s["structure"] and "dominant_frequencies_hz" not in s["pointing"]  # once only
    assert s["dominant_frequencies_hz"] == {"V1": 0.1, "V2": 0.1, "V3": 0.6}
    from jitterlab.provenance import jitterlab_version, scenario_hash

    assert s["jitterlab_version"] == jitterlab_version() and s["scenario_hash"] == scenario_hash(hst)
    assert s["stages_missing"] == ["thermal", "loads", "control"]
    # The orbit stage's summary is the orbit module's (no re-computation in the chain).
    from jitterlab.orbit import orbit_geometry, orbit_summary

    assert s["orbit"] == orbit_summary(orbit_geometry(hst.orbit))
    # computed once; each call hands out its own copy, so a caller's change stays its own
    s["modes"][0]["frequency_hz"] = 99.0
    s["orbit"].clear()
    again = res.summary()
    assert again["modes"] == st.summary["modes"] and again["orbit"] == orbit_summary(orbit_geometry(hst.orbit))
    # a result with another stage (dataclasses.replace) has its own summary
    assert "structure" not in dataclasses.replace(res, structure=None).summary()


def test_dataset_prefixes_each_stage(hst):
    t1, t2 = np.arange(3.0), np.arange(5.0)
    th = _R({}, xr.Dataset({"gradient": ("time", t1 * 2, {"units": "K"})}, coords={"time": t1},
                           attrs={"sun_entry_s": 3975.7, "boom_axis_B": [1.0, 0.0, 0.0], "shield": False,
                                  "cases": {"a": 1}}))
    ct = _R({}, xr.Dataset({"attitude_V2": ("time", t2, {"units": "rad"}),
                            "phase": ("time", np.array(["day"] * 5))}, coords={"time": t2}))
    res = ChainResult(scenario=hst, orbit=RUNNERS["orbit"](hst, {}), thermal=th, control=ct)
    ds = res.dataset()
    assert ds["thermal_gradient"].dims == ("thermal_time",) and ds["thermal_gradient"].attrs["units"] == "K"
    assert ds.sizes["control_time"] == 5 and ds.sizes["thermal_time"] == 3
    assert "orbit_f" in ds and ds.attrs["scenario"] == "hst-1990"
    assert "control_phase" not in ds  # text labels are not written to NetCDF
    # Stage attributes survive, prefixed, as NetCDF-storable values.
    assert ds.attrs["thermal_sun_entry_s"] == 3975.7 and ds.attrs["thermal_shield"] == 0
    assert list(ds.attrs["thermal_boom_axis_B"]) == [1.0, 0.0, 0.0] and ds.attrs["thermal_cases"] == "{'a': 1}"


def test_broken_stage_module_is_reported_not_fatal(monkeypatch):
    real = chain.importlib.import_module

    def fake(name):
        if name == "jitterlab.thermal":
            raise SyntaxError("half-written file")
        if name == "jitterlab.loads":
            raise ModuleNotFoundError("No module named 'jitterlab.loads'", name="jitterlab.loads")
        return real(name)

    monkeypatch.setattr(chain.importlib, "import_module", fake)
    runners, errors = chain.available_runners()
    assert "thermal" not in runners and "SyntaxError" in errors["thermal"]
    assert "loads" not in runners
    assert runners["orbit"] is RUNNERS["orbit"]
    # The lazy runner of the chain reports the broken stage and goes on.
    res = run_chain(load_scenario("hst-1990"), until="thermal",
                    runners={"orbit": RUNNERS["orbit"], "thermal": chain.LazyStage("thermal")})
    assert res.thermal is None and "SyntaxError: half-written file" in res.why_missing["thermal"]
    assert res.orbit is not None


def test_diagnose_run_blames_the_arrays_for_terminator_modes(hst):
    """Closed-loop stand-in with the paper's signature: 0.1/0.12 Hz (V2) and 0.6 Hz (V3)
    transients after each terminator, control torque opposing the rates (so the controller is
    not the source). The run's own simulated telemetry must be blamed on the solar arrays."""
    from jitterlab.constants import ARCSEC

    pytest.importorskip("jitterlab.diagnose")
    res = run_chain(hst, until="orbit")
    e = res.orbit.geometry.eclipse
    t = np.arange(0.0, e.period, 0.025)
    env = np.exp(-((t - e.umbra_end) % e.period) / 120.0) + np.exp(-((t - e.penumbra_start) % e.period) / 120.0)
    att = {"V1": 0.002 * env * np.sin(2 * np.pi * 0.1 * t),
           "V2": 0.1 * env * (np.sin(2 * np.pi * 0.10 * t) + np.sin(2 * np.pi * 0.12 * t)),
           "V3": 0.05 * env * np.sin(2 * np.pi * 0.6 * t)}
    rate = {a: np.gradient(att[a] * ARCSEC, t) for a in att}
    ds = xr.Dataset({f"rate_{a}": ("time", rate[a]) for a in att} | {f"torque_{a}": ("time", -50 * rate[a]) for a in att},
                    coords={"time": t})
    run = dataclasses.replace(res, control=_R({}, ds))
    d = chain.diagnose_run(run)
    assert chain.diagnose_run(run, telemetry=chain.run_telemetry(run)) == d  # the record simulated once
    assert d.ranking[0].source == "solar_arrays" and d.ranking[0].verdict == "consistent"
    # The dominant lines of the simulated telemetry are the injected ones, within a Welch bin.
    assert d.dominant_frequencies_hz["V3"] == pytest.approx(0.6, abs=0.01)
    assert d.dominant_frequencies_hz["V2"] in (pytest.approx(0.10, abs=0.01), pytest.approx(0.12, abs=0.01))
    assert chain.diagnose_run(res) is None  # no closed loop: no diagnosis


def test_dominant_frequencies_of_the_closed_loop_rates(hst):
    pytest.importorskip("jitterlab.telemetry.spectra")
    t = np.arange(0.0, 3000.0, 0.1)
    rates = {"V1": 1e-7 * np.sin(2 * np.pi * 0.1 * t), "V2": 1e-7 * np.sin(2 * np.pi * 0.12 * t),
             "V3": 1e-7 * np.sin(2 * np.pi * 0.6 * t) + 3e-8 * np.sin(2 * np.pi * 0.1 * t)}
    ds = xr.Dataset({f"rate_{a}": ("time", v) for a, v in rates.items()}, coords={"time": t})
    res = ChainResult(scenario=hst, control=_R({}, ds))
    dom = res.summary()["dominant_frequencies_hz"]
    # 512-s Welch segments: bins 1/512 Hz = 0.002 Hz apart; the peak bin is within half a bin.
    for a, f0 in (("V1", 0.1), ("V2", 0.12), ("V3", 0.6)):
        assert dom[a] == pytest.approx(f0, abs=1 / 1024 + 1e-9)
    # Without rates: attitude is differentiated (same lines).
    att = xr.Dataset({f"attitude_{a}": ("time", np.cumsum(v) * 0.1) for a, v in rates.items()}, coords={"time": t})
    dom2 = ChainResult(scenario=hst, control=_R({}, att)).summary()["dominant_frequencies_hz"]
    assert dom2 == pytest.approx(dom, abs=1 / 1024)
    assert "dominant_frequencies_hz" not in ChainResult(scenario=hst).summary()


def test_analyze_run_recovers_the_model_modes(hst):
    """Free decays of the model's own modes (0.10/0.12 Hz in V2, 0.6 Hz in V3) after each
    terminator, through simulated 10 Hz telemetry with gyro noise: identified within 1 %
    (the ERA on a 3000-s decay resolves far better; 1 % leaves room for the noise)."""
    from jitterlab.modal import ModalModel

    pytest.importorskip("jitterlab.telemetry.analyze")
    res = run_chain(hst, until="orbit")
    e = res.orbit.geometry.eclipse
    t = np.arange(0.0, e.period, 0.025)

    def decay(f, z, t0):
        s = (t - t0) % e.period
        return np.exp(-2 * np.pi * f * z * s) * np.sin(2 * np.pi * f * np.sqrt(1 - z * z) * s)

    A = 5e-7
    r = {"V1": 0.05 * A * decay(0.1, 0.005, e.umbra_end),
         "V2": A * (decay(0.1, 0.005, e.umbra_end) + decay(0.12, 0.005, e.umbra_end)),
         "V3": A * decay(0.6, 0.01, e.umbra_end)}
    ds = xr.Dataset({f"rate_{a}": ("time", v) for a, v in r.items()}, coords={"time": t})
    phi = np.zeros((6, 4))
    phi[3:, 0] = 1e-3
    model = ModalModel(np.array([0, 0.1, 0.12, 0.6]), np.array([0, 0.005, 0.005, 0.01]), ("rigid", "a", "b", "c"),
                       phi, (), np.zeros((0, 4)))

    @dataclasses.dataclass(frozen=True)
    class _S:
        summary: dict
        model: ModalModel
        dataset: None = None

    run = dataclasses.replace(res, control=_R({}, ds), structure=_S({}, model))
    out = chain.analyze_run(run)
    # the record simulated once (as `jitterlab run` shares it with the diagnosis) gives the same
    assert chain.analyze_run(run, telemetry=chain.run_telemetry(run)) == out
    found = sorted(round(m["nearest_model_hz"], 3) for m in out["modes"])
    assert {0.1, 0.12, 0.6} <= set(found)
    assert out["max_relative_error"] < 0.01
    assert out["lowest_modes_recovered_1pct"] == {"0.1000": True, "0.1200": True}
    assert out["fraction_within_2pct"] == 1.0
    assert chain.analyze_run(res) is None


def test_rerun_reuses_the_upstream_stages(hst, monkeypatch):
    log = []

    def control(scenario, upstream):
        log.append(("control", scenario.raw["control"]["active"], upstream["loads"]))
        return _R({"active": scenario.raw["control"]["active"]})

    runners = {n: _recorder(n, log) for n in STAGES}
    runners["control"] = control
    monkeypatch.setattr(chain, "RUNNERS", runners)
    monkeypatch.setattr(chain, "_NEEDS_TABLES", {})
    base = run_chain(hst)
    n_before = len(log)
    other = chain.rerun(base, {"control.active": "phase3"})
    assert other.loads is base.loads and other.structure is base.structure  # not recomputed
    assert other.control.summary == {"active": "phase3"} and base.control.summary == {"active": "baseline"}
    assert [e[0] for e in log[n_before:]] == ["control", "pointing"]
    assert log[n_before][2] is base.loads  # the new controller flies the same loads
    assert other.scenario.name == hst.name
    with pytest.raises(InputError, match="from_stage"):
        chain.rerun(base, {}, from_stage="nope")


def test_transition_peaks_use_only_the_transition_samples(hst):
    from jitterlab.constants import ARCSEC

    t = np.arange(0.0, 100.0, 0.5)
    phase = np.where((t >= 20) & (t < 40), "transition", "day")
    v2 = np.where(phase == "transition", 0.15 * np.sin(2 * np.pi * 0.1 * t), 0.0) * ARCSEC
    v2[-1] = 0.5 * ARCSEC  # a day-time excursion larger than the transition's: not counted
    ds = xr.Dataset({"attitude_V1": ("time", np.zeros_like(t)), "attitude_V2": ("time", v2),
                     "attitude_V3": ("time", 0.01 * v2), "phase": ("time", phase)}, coords={"time": t})
    tp = ChainResult(scenario=hst, control=_R({}, ds)).summary()["transition_peak_arcsec"]
    x = v2[phase == "transition"] / ARCSEC
    assert tp["V2"] == pytest.approx(np.max(np.abs(x - x.mean())), rel=1e-12) and tp["V2"] < 0.2
    assert tp["V1"] == 0.0 and tp["V3"] == pytest.approx(0.01 * tp["V2"])
    no_phase = ChainResult(scenario=hst, control=_R({}, ds.drop_vars("phase"))).summary()
    assert "transition_peak_arcsec" not in no_phase


def test_jitter_profile_and_attitude_bands_in_the_summary(hst):
    """The summary's ``jitter_profile`` (what the day/night checks read) samples the pointing
    stage's windowed LOS rms every half window with the orbit's terminators, and
    ``attitude_band_rms_arcsec`` puts a 0.6 Hz line of the attitude into its third-octave band."""
    from jitterlab.constants import ARCSEC
    from jitterlab.pointing import run_stage as pointing_stage

    orbit = chain._run_orbit(hst, {})
    t = np.arange(0.0, 1200.0, 0.05)
    v3 = 0.01 * ARCSEC * np.sin(2 * np.pi * 0.6 * t)
    ds = xr.Dataset({"attitude_V1": ("time", 0 * t), "attitude_V2": ("time", 0 * t), "attitude_V3": ("time", v3)},
                    coords={"time": t})
    ctrl = _R({}, ds)
    pt = pointing_stage(hst, {"control": ctrl})
    s = ChainResult(scenario=hst, orbit=orbit, control=ctrl, pointing=pt).summary()
    prof = s["jitter_profile"]
    assert prof["window_s"] == 60.0 and np.allclose(np.diff(prof["t_s"]), 30.0)
    assert prof["t_s"][0] == 30.0 and prof["t_s"][-1] <= t[-1] - 30.0
    # a steady 0.01 arcsec sinusoid: every full window has rms 0.01/sqrt(2)
    assert np.allclose(prof["los_rms_arcsec"], 0.01 / np.sqrt(2), rtol=2e-3)
    e = orbit.geometry.eclipse
    assert prof["sunset_s"] == pytest.approx((e.penumbra_start + e.umbra_start) / 2, abs=1.0)
    assert prof["sunrise_s"] == pytest.approx((e.umbra_end + e.penumbra_end) / 2, abs=1.0)
    assert prof["transition_s"] == hst.control.transition_duration and prof["period_s"] == e.period
    b = s["attitude_band_rms_arcsec"]
    k = int(np.argmax(b["V3"]))
    assert b["f_lo_hz"][k] < 0.6 < b["f_hi_hz"][k] and b["V3"][k] == pytest.approx(0.01 / np.sqrt(2), rel=1e-3)
    assert max(b["V1"]) == 0.0 and max(b["V2"]) == 0.0
    # without a pointing stage there is no profile
    assert "jitter_profile" not in ChainResult(scenario=hst, orbit=orbit, control=ctrl).summary()
