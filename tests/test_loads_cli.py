"""``jitterlab loads`` through `jitterlab.cli.main`."""

import json

import pytest

from jitterlab.cli import main

MINIMAL = """
name = "minimal"
extends = "hst-1990"
[orbit]
beta = "0 deg"
[loads]
warmup_orbits = 0
transition_duration = "300 s"
{extra}
"""
WING = "[spacecraft.templates.hst-array"


def _toml(tmp_path, extra=""):
    p = tmp_path / "s.toml"
    p.write_text(MINIMAL.format(extra=extra), encoding="utf-8")
    return str(p)


def test_loads_json_hst_1990_design_keys(tmp_path, capsys):
    # hst-1990 with thermal and structure stages; no warm-up orbit and a 300-s transition to keep
    # the CI budget (the full defaults are exercised by `jitterlab run`)
    p = tmp_path / "h.toml"
    p.write_text('extends = "hst-1990"\n[loads]\nwarmup_orbits = 0\ntransition_duration = "300 s"\n',
                 encoding="utf-8")
    rc = main(["loads", str(p), "--json"])
    out = capsys.readouterr().out
    assert rc == 0
    doc = json.loads(out)
    assert doc["max_tip_deflection_m"] > 0
    assert isinstance(doc["slip_events"], int) and doc["slip_events"] > 0
    tr = doc["transition"]
    for key in ("peak_rate_arcsec_s", "dominant_frequency_hz"):
        assert set(tr[key]) == {"V1", "V2", "V3"}
    assert tr["beat_period_s"] > 0
    # the wings' first out-of-plane modes dominate the response (paper: ≈0.1 Hz in V2)
    assert 0.09 < tr["dominant_frequency_hz"]["V2"] < 0.13


def test_loads_out_writes_files(tmp_path, capsys):
    out = tmp_path / "o"
    rc = main(["loads", _toml(tmp_path, f'{WING}.drum]\nbrake = true\n{WING}.compensator]\nkind = "bedsprings"'),
               "--out", str(out), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0 and doc["slip_events"] == 0
    assert (out / "loads.nc").is_file() and (out / "summary.json").is_file()
    assert (out / "figures" / "fig21_tip_forces.png").is_file()
    assert json.loads((out / "summary.json").read_text())["slip_events"] == 0


@pytest.mark.parametrize("extra, match", [
    (f'{WING}.drum]\nstatic_torque = "-0.2 N*m"', "static_torque"),
    (f'{WING}.compensator]\nstatic_force = "1 N"\nkinetic_force = "2 N"', "kinetic"),
    ('boom_length = "3 s"', "boom_length"),
    (f'{WING}.boom]\nlength = "3 s"', "length"),
])
def test_loads_bad_scenario_exit_2_no_traceback(tmp_path, capsys, extra, match):
    out = tmp_path / "o"
    rc = main(["loads", _toml(tmp_path, extra), "--json", "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 2
    assert cap.out == ""
    assert "Traceback" not in cap.err and match in cap.err
    assert len(cap.err.strip().splitlines()) == 1
    assert not out.exists()


def test_loads_bad_option_exit_2(tmp_path, capsys):
    rc = main(["loads", _toml(tmp_path), "--friction-model", "coulomb"])
    cap = capsys.readouterr()
    assert rc == 2 and "--friction-model" in cap.err and "Traceback" not in cap.err


def test_loads_scenario_without_loads_table(tmp_path, capsys):
    p = tmp_path / "n.toml"
    p.write_text('[orbit]\nbeta = 0.0\n', encoding="utf-8")
    rc = main(["loads", str(p), "--json"])
    cap = capsys.readouterr()
    assert rc == 2 and "[loads]" in cap.err and cap.out == ""


def test_loads_without_the_orbit_simulation(tmp_path, capsys):
    # [loads] simulate_orbit = false: the transition responses without the mechanisms' orbit; the
    # slips are "not simulated" (not 0), and the orbit's figures are not drawn
    out = tmp_path / "o"
    rc = main(["loads", _toml(tmp_path), "--set", "loads.simulate_orbit=false", "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "not simulated" in cap.out
    doc = json.loads((out / "summary.json").read_text())
    assert doc["slip_events"] is None and doc["transition"]["beat_period_s"] > 0
    figs = sorted(p.name for p in (out / "figures").iterdir())
    assert "fig22_transition_rates.png" in figs
    assert "fig12_orbit_rates.png" not in figs and "slips_orbit.png" not in figs
