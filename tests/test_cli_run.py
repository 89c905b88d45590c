"""``jitterlab run``: files, the JSON contract of DESIGN.md, all-or-nothing output, errors.

These tests run the chain with the orbit stage only (``until``-style stand-in runners), so
that they stay fast whatever the physics stages cost; the full built-in scenarios are run by
the slow test at the end and by benchmarks/bench_chain.py.
"""

from __future__ import annotations

import json

import pytest

from jitterlab import chain
from jitterlab.cli import main
from jitterlab.config import builtin_scenarios
from jitterlab.errors import InputError


@pytest.fixture
def orbit_only(monkeypatch):
    monkeypatch.setattr(chain, "RUNNERS", {"orbit": chain.RUNNERS["orbit"]})


def test_run_writes_every_file_and_one_json_document(tmp_path, capsys, orbit_only):
    out = tmp_path / "out"
    rc = main(["run", "hst-1990", "--out", str(out), "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    doc = json.loads(cap.out)  # stdout is exactly one JSON document
    assert doc["scenario"] == "hst-1990"
    assert doc["orbit"]["period_s"] == pytest.approx(96.92 * 60, abs=1.0)  # 330 n mi (verification.md)
    assert doc["stages_missing"] == list(chain.STAGES[1:])
    assert json.loads((out / "summary.json").read_text()) == doc
    assert (out / "results.nc").stat().st_size > 0
    assert (out / "figures" / "illumination.png").read_bytes()[:4] == b"\x89PNG"
    assert "<!DOCTYPE html>" in (out / "report.html").read_text()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # staging removed
    import xarray as xr

    with xr.open_datatree(out / "results.nc") as dt:
        f = dt["orbit"]["f"]
        assert f.attrs["units"] == "1" and float(f.min()) == 0.0
        assert dt.attrs["Conventions"] == "CF-1.10" and dt.attrs["scenario_hash"] == doc["scenario_hash"]


def test_failing_stage_leaves_nothing(tmp_path, capsys, monkeypatch):
    def bad(scenario, upstream):
        raise InputError("[thermal] absorptance: expected a value <= 1, got 2")

    monkeypatch.setattr(chain, "RUNNERS", {"orbit": chain.RUNNERS["orbit"], "thermal": bad})
    monkeypatch.setattr(chain, "_NEEDS_TABLES", {"orbit": ("orbit",)})
    out = tmp_path / "out"
    rc = main(["run", "hst-1990", "--out", str(out), "--no-cache"])  # the stand-in must run
    cap = capsys.readouterr()
    assert rc == 2 and "absorptance" in cap.err and "Traceback" not in cap.err
    assert list(tmp_path.iterdir()) == []


def test_failing_report_leaves_nothing(tmp_path, capsys, monkeypatch, orbit_only):
    import jitterlab.report

    def broken(*a, **k):
        raise InputError("report: cannot render")

    monkeypatch.setattr(jitterlab.report, "write_report", broken)
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"earlier": "run"}')  # an earlier run's output
    rc = main(["run", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot render" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]          # no staging directory left
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]       # nothing half-written
    assert (out / "summary.json").read_text() == '{"earlier": "run"}'     # the earlier run intact


def test_bad_scenario_and_out_are_user_errors(tmp_path, capsys, orbit_only):
    rc = main(["run", "no-such-scenario", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "unknown scenario" in err and "hst-1990" in err and "Traceback" not in err
    f = tmp_path / "file"
    f.write_text("x")
    rc = main(["run", "--out", str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and "--out" in err and f.read_text() == "x"
    bad = tmp_path / "bad.toml"
    bad.write_text('extends = "hst-1990"\n[orbit]\nbeta = "1 m"\n')
    rc = main(["run", str(bad), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "beta" in err and not (tmp_path / "o").exists()


def test_builtin_scenarios_are_listed():
    from jitterlab.config import builtin_scenarios, load_scenario

    names = builtin_scenarios()
    for n in ("hst-1990", "hst-1990-phase1", "hst-1990-phase3", "hst-1993"):
        assert n in names and names[n]
        assert load_scenario(n).name == n


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(builtin_scenarios()))
def test_full_builtin_scenario_runs_and_meets_its_checks(tmp_path, capsys, name, cf_check):
    """Every built-in scenario runs end to end; every reference check it declares passes, or
    fails as the scenario declares (expected-fail, with its reason); one without references
    gets no verdicts."""
    from jitterlab.config import load_scenario

    sc = load_scenario(name)
    out = tmp_path / name
    rc = main(["run", name, "--out", str(out), "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err[-2000:]
    doc = json.loads(cap.out)
    assert doc["scenario"] == name and doc["stages_missing"] == []
    for key in ("requirement_arcsec", "window_s", "rms_arcsec", "peak_arcsec", "fraction_within_requirement",
                "worst_window_rms_arcsec"):
        assert key in doc["pointing"]
    assert set(doc["dominant_frequencies_hz"]) == {"V1", "V2", "V3"} and doc["modes"]
    declared = {c.id: c for c in (sc.references.checks if sc.references else ())}
    assert [c["id"] for c in doc["checks"]] == list(declared)
    for c in doc["checks"]:
        assert set(c) >= {"id", "claim", "value", "band", "basis", "verdict"}
        assert c["basis"] in ("predicted", "fitted")
        want = "pass" if declared[c["id"]].expected == "pass" else "expected-fail"
        assert c["verdict"] == want, c
        assert c["value"] is not None, c  # every check has its number (no metric left unproduced)
        if declared[c["id"]].holds:       # a check of several parts says which hold
            assert c["parts"] and all(c["parts"].values()) == (c["verdict"] == "pass"), c
    # the generated checks tables of docs/paper-checks.md and the README are this run's numbers
    # (3 significant digits: what they print is 4; the runs reproduce to ~1e-9)
    from pathlib import Path

    from jitterlab.report.paper import parse_checks_markdown

    root = Path(__file__).resolve().parents[1]
    for doc_file in ("docs/paper-checks.md", "README.md"):
        table = parse_checks_markdown((root / doc_file).read_text(encoding="utf-8"))
        for c in doc["checks"]:
            shown, verdict = table[(name, c["id"])]
            assert verdict == c["verdict"], (doc_file, c["id"])
            if isinstance(c["value"], float):
                assert float(shown) == pytest.approx(c["value"], rel=1e-3), (doc_file, c["id"], shown)
            else:
                assert shown == str(c["value"]), (doc_file, c["id"])
    assert "data:image/png;base64," in (out / "report.html").read_text()
    if not declared:
        # no references: no verdicts, and the diagnosis names the scenario's own appendages
        from jitterlab.diagnose.catalog import source_key

        top = doc["diagnosis"]["top_source"]
        ranking = {r["source"]: r for r in doc["diagnosis"]["ranking"]}
        if top == "pointing_control_system" and ranking[top]["verdict"] == "undetermined":
            # Known limit, kept visible: with the mechanisms inside the dynamics these small
            # vehicles' slips ring modes inside the attitude loop's band, where the control
            # torque both feeds the line (positive control power) and balances an external torque
            # of the same size, so the controller test is undetermined; an undetermined control
            # system (it covers every frequency) then outranks the appendage whose frequency and
            # axes pass. The engine cannot separate the two from one record without a quiet-loop
            # or transfer-function test.
            assert any(r["verdict"] != "eliminated" for k, r in ranking.items()
                       if k in {source_key(n) for n in sc.spacecraft.appendages})
            pytest.xfail("the control system's test is undetermined and outranks the appendage (see comment)")
        assert top in {source_key(n) for n in sc.spacecraft.appendages}, top
    if name in ("hst-1990-phase3", "hst-1993"):
        # the before/after table and the prose of docs/paper-checks.md state these runs' numbers
        text = (root / "docs/paper-checks.md").read_text(encoding="utf-8")
        if name == "hst-1990-phase3":
            science = next(c["value"] for c in doc["checks"] if c["id"] == "phase3_science_fraction")
            assert f"| {science:.3f} |" in text, science
        else:
            assert f"| {doc['pointing']['worst_window_rms_arcsec']:.4f}″ | {doc['pointing']['worst_window_rms_arcsec']:.4f}″ |" in text
            assert f"shield ({doc['thermal']['max_gradient_K']:.2f} K gradient)" in text
    if name == "hst-1990":
        # the before/after table of docs/paper-checks.md states this run's numbers
        text = (root / "docs/paper-checks.md").read_text(encoding="utf-8")
        ei = doc["structure"]["appendages"]
        modes = {m["label"]: m["frequency_hz"] for m in doc["modes"]}
        p = doc["pointing"]
        for shown in (f"{ei['+V2']['boom_bending_stiffness_N_m2'][0]:.1f} N·m² (+V2), "
                      f"{ei['-V2']['boom_bending_stiffness_N_m2'][0]:.1f} (−V2)",
                      f"{modes['-V2 wing out-of-plane 1']:.3f} / {modes['+V2 wing out-of-plane 1']:.3f} Hz",
                      f"{modes['-V2 wing in-plane 1']:.3f} / {modes['+V2 wing in-plane 1']:.3f} Hz",
                      f"| {doc['thermal']['max_gradient_K']:.1f} K |",
                      f"| {doc['loads']['max_tip_deflection_m']:.3f} m |",
                      f"| {doc['loads']['equivalent_tip_force_N']:.3f} N |",
                      f"| {doc['loads']['slip_events']} |",
                      f"| {doc['loads']['transition']['beat_period_s']:.0f} s |",
                      f"| {100 * p['fraction_within_requirement']:.1f} % |",
                      f"| {p['worst_window_rms_arcsec']:.3f}″ |",
                      f"peak 0.45 → {doc['loads']['orbit_response']['peak_rate_arcsec_s']['V1']:.1f}″/s",
                      f"`transition_peak_arcsec` V1 ({doc['transition_peak_arcsec']['V1']:.2f}″)"):
            assert shown in text, shown
        # results.nc: CF-1.10 (compliance-checker on the file and each group) and at most 15 MB
        # (what jitterlab.netcdf keeps at which resolution is stated there)
        nc = out / "results.nc"
        assert nc.stat().st_size <= 15e6, nc.stat().st_size
        assert cf_check(nc) == {}
        # Forensics on the run's own telemetry finds the lowest mode of each wing within 1 %
        # (the full "modes recovered" row is marginal: closed-loop modes near the control
        # bandwidth shift by 2-3 % from the open-loop model's).
        low = doc["telemetry_analysis"]["lowest_modes_recovered_1pct"]
        # With the mechanisms slipping inside the dynamics the flown lowest lines lie 3-7 % below
        # the FE model's modes: the lowest modes are recovered exactly when the declared
        # modes_recovered check is expected to hold.
        assert len(low) == 2 and all(low.values()) == (declared["modes_recovered"].expected == "pass"), low


def test_side_threads_one_per_cpu_at_most_one_per_run(monkeypatch):
    import os

    from jitterlab.cli.run import side_threads

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    assert side_threads(0) == 0 and side_threads(1) == 2 and side_threads(6) == 2
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(16)), raising=False)
    assert side_threads(4) == 5          # four side runs + the main one's control stage
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0}, raising=False)
    assert side_threads(6) == 0          # one CPU: everything in turn on the main thread


def test_side_threads_run_calls_and_a_stopped_command_cancels_what_has_not_started():
    import threading

    from jitterlab.cli.run import SideThreads

    gate, started = threading.Event(), threading.Event()

    def first_call():
        started.set()
        return gate.wait(10) and 42

    with pytest.raises(RuntimeError, match="stop"):
        with SideThreads(1) as ex:
            first = ex.submit(first_call)
            queued = ex.submit(lambda: 1)
            assert started.wait(10)
            raise RuntimeError("stop")
    gate.set()
    assert first.result(timeout=10) == 42 and queued.cancelled()
    with SideThreads(2) as ex:
        boom = ex.submit(lambda: 1 / 0)
        fine = ex.submit(lambda x: 2 * x, 21)
    assert fine.result(timeout=10) == 42
    with pytest.raises(ZeroDivisionError):
        boom.result(timeout=10)


@pytest.mark.slow
def test_run_with_side_threads_equals_the_run_in_turn(tmp_path, capsys, monkeypatch):
    """The other controllers and the check runs flown beside the main run give the same
    summary.json and the same figures, byte for byte, as all in turn on one thread (short
    closed-loop flights keep it affordable; the loads stage is the whole orbit)."""
    from jitterlab.cli import run as run_mod

    args = ["run", "hst-1990", "--no-cache", "--set", "control.simulation_duration=200 s"]
    monkeypatch.setattr(run_mod, "side_threads", lambda n: 2)
    assert main([*args, "--out", str(tmp_path / "threads")]) == 0
    monkeypatch.setattr(run_mod, "side_threads", lambda n: 0)
    assert main([*args, "--out", str(tmp_path / "serial")]) == 0
    capsys.readouterr()
    a, b = tmp_path / "threads", tmp_path / "serial"
    doc = json.loads((a / "summary.json").read_text())
    assert len(doc["controllers_compared"]) == 4 and doc["checks"]
    assert (a / "summary.json").read_bytes() == (b / "summary.json").read_bytes()
    figs = sorted(p.name for p in (a / "figures").iterdir())
    assert figs == sorted(p.name for p in (b / "figures").iterdir()) and "jitter.png" in figs
    for name in figs:
        assert (a / "figures" / name).read_bytes() == (b / "figures" / name).read_bytes(), name


def test_a_failing_loads_stage_beside_the_flights_stops_the_run_at_once(tmp_path, capsys, monkeypatch):
    # hst-1990 flies the mechanisms in its loop, so `run` starts the controllers' runs beside the
    # loads stage; the loads stage's bad input is reported (one line, exit 2, nothing written)
    # while the flights are still under way, not when they end (here they would never end)
    import threading

    release = threading.Event()
    stages = dict(chain.RUNNERS)
    orbit = stages["orbit"]

    def loads(scenario, upstream):
        raise InputError("[loads] a stand-in failure of the loads stage")

    def control(scenario, upstream):
        release.wait(60.0)
        raise InputError("released")

    def structure(scenario, upstream):
        import types

        return types.SimpleNamespace(summary={}, dataset=None)

    monkeypatch.setattr(chain, "RUNNERS", {"orbit": orbit, "loads": loads, "structure": structure,
                                           "control": control})
    out = tmp_path / "out"
    try:
        rc = main(["run", "hst-1990", "--out", str(out), "--no-cache"])
        cap = capsys.readouterr()
    finally:
        release.set()
    assert rc == 2
    # the loads stage's error, not the one of the flights released afterwards
    assert cap.err.strip().splitlines()[-1].endswith("[loads] a stand-in failure of the loads stage")
    assert "Traceback" not in cap.err and not out.exists()
