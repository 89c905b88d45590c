"""Paper check (slow): the chain's own simulated 1990 telemetry, diagnosed like flight data.

Foster et al. (1995), "Determination of Disturbance Source": every candidate but the solar
arrays is eliminated or left undetermined for lack of context, and the control torques oppose
and lag the rates (Fig. 13), so the controller is not the cause.
"""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.slow


def test_simulated_1990_telemetry_blames_the_arrays(tmp_path, capsys):
    from jitterlab.cli import main

    tlm = tmp_path / "hst1990.csv"
    assert main(["simulate-telemetry", "hst-1990", "--out", str(tlm)]) == 0
    capsys.readouterr()
    assert main(["diagnose", str(tlm), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    verdicts = {e["source"]: e for e in doc["ranking"]}
    assert doc["ranking"][0]["source"] == "solar_arrays"
    assert verdicts["solar_arrays"]["verdict"] == "consistent"
    ctrl = verdicts["pointing_control_system"]
    assert ctrl["verdict"] == "eliminated"
    vals = ctrl["tests"][0]["values"]
    lags = [v for k, v in vals.items() if k.endswith("_lag_deg")]
    assert lags and all(0.0 < lag < 90.0 for lag in lags)  # oppose and lag
    for src in ("data_recorders", "magnetic_torquers", "ssm_thermal_creak"):
        assert verdicts[src]["verdict"] == "eliminated", src
    assert all(verdicts[s]["verdict"] != "consistent" for s in verdicts if s != "solar_arrays")
