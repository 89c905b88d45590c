"""A closed-loop run shorter than the orbit (``control.simulation_duration``) is the first part of
the whole orbit's run, sample for sample: the same sensor noise (`noise_steps`), the same
start, the same loop. ``simulate-telemetry --duration-s D`` flies only D seconds for that."""

from __future__ import annotations

import numpy as np
import pytest

from jitterlab.chain import STAGES, run_chain, with_overrides
from jitterlab.cli import main
from jitterlab.config import load_scenario

VARS = ("attitude_V1", "attitude_V2", "attitude_V3", "rate_V1", "rate_V2", "rate_V3", "torque_V1", "torque_V3")


def _prefix_equal(name, seconds):
    sc = load_scenario(name)
    whole = run_chain(sc, until="control")
    keep = {n: getattr(whole, n) for n in STAGES[: STAGES.index("control")]}
    short = run_chain(with_overrides(sc, {"control.simulation_duration": seconds}), until="control", reuse=keep)
    a, b = whole.control.dataset, short.control.dataset
    n = b.sizes["time"]
    assert n == int(round(seconds * sc.control.sample_rate_hz)) + 1 < a.sizes["time"] // 10
    assert np.array_equal(a["time"].values[:n], b["time"].values)
    for v in VARS:
        assert np.array_equal(a[v].values[:n], b[v].values), v      # to the bit
    assert b.attrs.get("closed_loop_path") == a.attrs.get("closed_loop_path")
    return whole, short


def test_a_short_loads_history_run_is_the_whole_runs_first_part():
    # smallsat-550: the loop flies the loads stage's history, with sensor noise
    whole, _ = _prefix_equal("smallsat-550", 300.0)
    assert whole.scenario.control.sensors.gyro_arw > 0


@pytest.mark.slow
def test_a_short_run_with_the_mechanisms_in_the_loop_is_the_whole_runs_first_part():
    whole, short = _prefix_equal("hst-1990", 200.0)
    assert whole.control.summary["simulation"]["closed_loop_path"] == "nonlinear+mechanisms"
    assert short.control.summary["simulation"]["mechanisms"]["pre_roll_s"] == \
        whole.control.summary["simulation"]["mechanisms"]["pre_roll_s"]


def test_simulate_telemetry_flies_only_the_record_and_gives_the_whole_orbits_samples(tmp_path, capsys):
    import pandas as pd

    base = ["simulate-telemetry", "smallsat-550", "--no-cache", "--json", "--format", "csv"]
    assert main([*base, "--out", str(tmp_path / "whole")]) == 0
    assert main([*base, "--duration-s", "120", "--out", str(tmp_path / "short")]) == 0
    capsys.readouterr()
    a = pd.read_csv(tmp_path / "whole" / "telemetry.csv")
    b = pd.read_csv(tmp_path / "short" / "telemetry.csv")
    assert len(b) == 1201 and len(a) > 10 * len(b)
    # (the short record sees only daylight: its sun column reads back as integers)
    pd.testing.assert_frame_equal(a.iloc[: len(b)].reset_index(drop=True), b.astype(float), check_exact=True)


def test_the_loop_flying_the_mechanisms_does_not_wait_for_the_loads_stage():
    # `jitterlab run` gives the chain the loads stage as a Future still being computed: a loop
    # that flies the mechanisms reads only the loads stage's grid (`mechanism_grid`, from its
    # settings), so the control stage runs without reading the loads result, and its result is
    # the sequential chain's to the bit. The orbit simulation is skipped to keep the loads stage
    # cheap (the loop does not use it).
    import concurrent.futures

    from jitterlab.chain import RUNNERS
    from jitterlab.control.stage import mechanism_grid

    sc = load_scenario("hst-1990", {"control.simulation_duration": 60.0, "loads.simulate_orbit": False})
    seq = run_chain(sc, until="control")
    assert np.array_equal(mechanism_grid(sc, seq.orbit), seq.loads.dataset["time"].values)
    pre = run_chain(sc, until="structure", runners={n: r for n, r in RUNNERS.items() if n != "loads"})
    assert pre.loads is None and "loads" in pre.missing

    now = {"stage": None}
    reads = []

    class Pending(concurrent.futures.Future):
        def result(self, timeout=None):
            reads.append(now["stage"])
            return super().result(timeout)

    loads = Pending()
    loads.set_result(seq.loads)
    keep = {n: getattr(pre, n) for n in ("orbit", "thermal", "structure")}
    control = RUNNERS["control"]

    def watched(scenario, upstream):
        now["stage"] = "control running"
        out = control(scenario, upstream)
        now["stage"] = "control done"
        return out

    beside = run_chain(sc, until="control", reuse={**keep, "loads": loads}, runners={**RUNNERS, "control": watched})
    assert reads and set(reads) == {"control done"}  # read only as the chain returns its result
    assert beside.loads is seq.loads
    a, b = seq.control.dataset, beside.control.dataset
    for v in VARS:
        assert np.array_equal(a[v].values, b[v].values), v
    assert beside.control.summary == seq.control.summary
