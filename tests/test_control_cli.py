"""`jitterlab control` and the chain stage `jitterlab.control.run_stage` (issue 6)."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
import xarray as xr

from jitterlab.cli import main
from jitterlab.config import load_scenario

TOML = """
name = "toy"
description = "control only, reference plant"
[control]
active = "phase3"
disturbance_frequencies_hz = [0.1, 0.6]
simulation_duration = "120 s"
n_frequencies = 600
[control.controllers.baseline]
[control.controllers.phase3]
[[control.controllers.phase3.filters]]
frequency_hz = 0.11
gain_db = 20
damping_ratio = 0.2
[[control.controllers.phase3.filters]]
frequency_hz = 0.62
gain_db = 16
damping_ratio = 0.12
[control.reference_plant]
inertia = [36046.0, 0, 0, 0, 86868.0, 0, 0, 0, 93848.0]
[[control.reference_plant.modes]]
frequency_hz = 0.11
axis = "V2"
inertia_fraction = 0.003
"""


@pytest.fixture()
def toy(tmp_path):
    p = tmp_path / "toy.toml"
    p.write_text(TOML)
    return p


def test_control_json_has_the_design_keys(toy, capsys):
    assert main(["control", str(toy), "--json"]) == 0
    out = capsys.readouterr().out
    doc = json.loads(out)
    assert doc["disturbance_frequencies_hz"] == [0.1, 0.6]
    assert doc["plant_source"] == "reference"
    for name in ("baseline", "phase3"):
        c = doc["controllers"][name]
        assert {"gain_margin_db", "phase_margin_deg", "sensitivity_db"} <= set(c)
        assert len(c["sensitivity_db"]) == 2
    # the phase-3 augmentation lowers |S| at both disturbance frequencies
    b, p3 = doc["controllers"]["baseline"]["sensitivity_db"], doc["controllers"]["phase3"]["sensitivity_db"]
    assert p3[0] < b[0] - 10 and p3[1] < b[1] - 10


def test_control_out_writes_json_and_netcdf(toy, tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["control", str(toy), "--out", str(out)]) == 0
    doc = json.loads((out / "control.json").read_text())
    ds = xr.open_dataset(out / "control.nc")
    assert set(ds["controller"].values) == {"baseline", "phase3"}
    f = ds["frequency"].values
    i = int(np.argmin(np.abs(f - 0.1)))
    # the stored |S| is the summary's at the same frequency (the grid contains 0.1 Hz exactly)
    assert f[i] == 0.1
    assert float(ds["sensitivity_db"].sel(controller="phase3").isel(frequency=i).max()) == pytest.approx(
        doc["controllers"]["phase3"]["sensitivity_db"][0], abs=1e-9)
    ds.close()


@pytest.mark.parametrize("args, words", [
    (["control", "no-such-scenario", "--json"], ["unknown scenario"]),
    (["control", "hst-1990", "--out"], []),
])
def test_control_user_errors_exit_2_without_traceback(args, words, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    for w in words:
        assert w in err


def test_unstable_controller_in_a_scenario_exits_2(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(TOML.replace("[control.controllers.baseline]", "[control.controllers.baseline]\nbandwidth_hz = 3.0"))
    assert main(["control", str(p), "--json"]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and "'baseline' does not stabilise" in cap.err and "Traceback" not in cap.err


def test_run_stage_feeds_the_pointing_stage(toy):
    from jitterlab.control import run_stage
    from jitterlab.pointing import run_stage as pointing_stage

    sc = load_scenario(str(toy))
    res = run_stage(sc, {})
    ds = res.dataset
    assert ds.sizes["time"] == 4801                      # 120 s at 40 Hz, both ends
    assert res.summary["simulation"]["path"].startswith("linear")
    for a in ("V1", "V2", "V3"):
        assert ds[f"attitude_{a}"].attrs["units"] == "rad"
        assert ds[f"rate_{a}"].attrs["units"] == "rad/s"
    sim = res.summary["simulation"]
    assert sim["controller"] == "phase3" and sim["loads"].startswith("none")
    # with sensor noise only, the LOS jitter is the closed-loop noise floor: below the 7 mas requirement
    pt = pointing_stage(sc, {"control": res})
    assert pt.summary["fraction_within_requirement"] == pytest.approx(1.0)


def test_run_stage_takes_the_loads_history_by_dof_name(toy):
    from jitterlab.control import run_stage

    sc = load_scenario(str(toy))
    t = np.arange(0.0, 120.0, 0.5)
    f = np.where(t > 10, 0.1, 0.0)   # generalised-force step on the 0.11 Hz mode
    da = xr.DataArray(np.column_stack([f, f]), dims=("time", "load_dof"),
                      coords={"time": t, "load_dof": ["mode 4:modal", "somewhere:V1"]})
    res = run_stage(sc, {"loads": types.SimpleNamespace(forces=da)})
    sim = res.summary["simulation"]
    assert sim["loads"] == "loads stage" and sim["unmatched_load_dofs"] == ["somewhere:V1"]
    assert sim["peak_attitude_arcsec"]["V2"] > 10 * sim["peak_attitude_arcsec"]["V1"]


def test_run_stage_labels_orbital_phases_for_the_pointing_stage(tmp_path):
    from jitterlab.chain import OrbitStage, _run_orbit
    from jitterlab.control import run_stage

    p = tmp_path / "toy_orbit.toml"
    p.write_text(TOML.replace('simulation_duration = "120 s"\n', "")
                 + '\n[orbit]\naltitude = "611.2 km"\nbeta = "0 deg"\n')
    sc = load_scenario(str(p))
    orbit = _run_orbit(sc, {})
    assert isinstance(orbit, OrbitStage)
    res = run_stage(sc, {"orbit": orbit})
    e = orbit.geometry.eclipse
    ds = res.dataset
    assert ds["time"].values[-1] == pytest.approx(e.period, abs=0.025)       # one orbit by default
    ph = ds["phase"].values
    # two terminator crossings, each penumbra + the 300 s transition_duration
    assert np.mean(ph == "transition") == pytest.approx(2 * (e.penumbra + 300.0) / e.period, abs=2e-3)
    assert np.mean(ph == "night") == pytest.approx((e.umbra - 300.0) / e.period, abs=2e-3)
    assert res.summary["simulation"]["limit_cycles"] is None          # linear path: none possible
    nl = run_stage(load_scenario(str(p), overrides={"control.nonlinear": True,
                                                    "control.simulation_duration": "300 s"}), {"orbit": orbit})
    assert nl.summary["simulation"]["path"].startswith("nonlinear")
    assert set(nl.summary["simulation"]["limit_cycles"]) == {"V1", "V2", "V3"}


def test_run_stage_starts_at_equilibrium_so_a_load_present_from_t0_does_not_ring(toy, tmp_path):
    """The chain's start: a constant load from t = 0 (static thermal bending) gives no transient
    with the default initial_state = 'equilibrium'; initial_state = 'rest' keeps the step."""
    from jitterlab.control import run_stage

    # the loads span the simulated 120 s exactly, so that the run without loads flies the same
    # sensor noise (a run's noise is that of its whole loads span, `noise_steps`)
    t = np.arange(0.0, 120.25, 0.5)
    f = np.full(t.size, 0.1)        # constant generalised force on the 0.11 Hz mode from t = 0
    da = xr.DataArray(f[:, None], dims=("time", "load_dof"), coords={"time": t, "load_dof": ["mode 4:modal"]})
    up = {"loads": types.SimpleNamespace(forces=da)}
    eq = run_stage(load_scenario(str(toy)), up)
    assert eq.summary["simulation"]["initial_state"] == "equilibrium"
    rest_toml = tmp_path / "rest.toml"
    rest_toml.write_text(toy.read_text().replace("[control]\n", "[control]\ninitial_state = \"rest\"\n", 1))
    rest = run_stage(load_scenario(str(rest_toml)), up)
    assert rest.summary["simulation"]["initial_state"] == "rest"
    p_eq = eq.summary["simulation"]["peak_attitude_arcsec"]["V2"]
    p_rest = rest.summary["simulation"]["peak_attitude_arcsec"]["V2"]
    p_noise = run_stage(load_scenario(str(toy)), {}).summary["simulation"]["peak_attitude_arcsec"]["V2"]
    # from rest the 0.1 N step rings the mode (0.6 arcsec, ≫ the 2 mas sensor-noise floor); at
    # equilibrium the load adds nothing to the noise response (linear: the load part is flat)
    assert p_rest > 100 * p_noise
    assert abs(p_eq - p_noise) < 1e-6 * p_rest


def test_mechanisms_in_the_loop_without_a_structure_says_what_it_flies_instead(toy, tmp_path):
    """A reference-plant scenario cannot fly the mechanisms: the summary says so (it is not
    silently the loads history)."""
    from jitterlab.control import run_stage

    p = tmp_path / "mech.toml"
    p.write_text(toy.read_text().replace("[control]\n", "[control]\nmechanisms_in_loop = true\n", 1))
    sim = run_stage(load_scenario(str(p)), {}).summary["simulation"]
    assert sim["closed_loop_path"] != "nonlinear+mechanisms"
    assert "mechanisms_in_loop is set but needs the structure stage's model" in sim["closed_loop_path_reason"]
    plain = run_stage(load_scenario(str(toy)), {}).summary["simulation"]
    assert "mechanisms_in_loop" not in plain["closed_loop_path_reason"]
