"""Sweeps on Dask distributed: a real scheduler and two worker processes on loopback.

The distributed runs are checked against `run_serial` (the same cases computed in this
process): records are deterministic functions of (spec, case id), so "equal to a serial run"
is exact equality, and "stored exactly once" is one file per case id with no id missing.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from jitterlab.cli import main
from jitterlab.errors import InputError
from jitterlab.sweep import (case_overrides, case_seed, load_spec, read_store, records_frame, run_case,
                             run_serial, run_sweep)

TESTS = Path(__file__).resolve().parent
DASK = Path(sys.executable).with_name("dask")


def slow_orbit_case(scenario, seed):
    """Case function for the worker-kill test: the orbit summary, made to last 0.15 s on a Dask
    worker so the sweep is still running when the test kills one; adds a seeded random draw so
    that a case computed with the wrong seed would be caught by the serial comparison."""
    from distributed import get_worker

    from jitterlab.orbit import orbit_geometry, orbit_summary

    try:
        get_worker()
        time.sleep(0.15)
    except ValueError:  # not on a worker: the serial reference needs no delay
        pass
    s = orbit_summary(orbit_geometry(scenario.orbit))
    return {"eclipse_s": s["eclipse_s"], "penumbra_s": s["penumbra_s"],
            "draw": float(np.random.default_rng(seed).standard_normal())}


def _spec(compute="orbit", samples=4, **extra):
    d = {"name": "t", "scenario": "hst-1990", "seed": 7, "compute": compute,
         "grid": {"orbit.beta": ["0 deg", "30 deg", "60 deg"]},
         "monte_carlo": {"samples": samples,
                         "params": {"orbit.altitude": {"dist": "uniform", "low": 590, "high": 615, "unit": "km"}}}}
    d.update(extra)
    return load_spec(d)


def _frames_equal(a: pd.DataFrame, b: pd.DataFrame):
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True), check_exact=True)


# ------------------------------------------------------------------------------ pure parts
def test_case_enumeration_is_grid_times_samples():
    s = _spec(samples=4)
    assert s.n_cases == 12
    betas = [case_overrides(s, i)["orbit.beta"] for i in range(s.n_cases)]
    assert betas == ["0 deg"] * 4 + ["30 deg"] * 4 + ["60 deg"] * 4
    alts = [float(case_overrides(s, i)["orbit.altitude"].split()[0]) for i in range(s.n_cases)]
    assert all(590 <= a <= 615 for a in alts)
    assert len(set(alts)) == 12  # every case has its own draw
    # The draw depends only on (seed, case id): recomputing case 5 alone gives the same value.
    assert case_overrides(s, 5) == case_overrides(_spec(samples=4), 5)
    assert case_seed(7, 5) != case_seed(8, 5)


def test_grid_over_an_array_parameter():
    """A wing's mount point is an array parameter: grid values replace it whole."""
    from jitterlab.config import load_scenario

    key = "spacecraft.appendages.-V2.mount"
    s = load_spec({"grid": {key: [[0.5, -2.1, 0.0], [0.6, -2.1, 0.0]]}})
    assert [case_overrides(s, i) for i in range(2)] == [{key: [0.5, -2.1, 0.0]}, {key: [0.6, -2.1, 0.0]}]
    sc = load_scenario("hst-1990", overrides=case_overrides(s, 1))
    assert tuple(sc.spacecraft.appendages["-V2"].mount) == (0.6, -2.1, 0.0)
    # The spec goes to workers and into the store as JSON: the round trip keeps it identical.
    from jitterlab.sweep import SweepSpec

    back = SweepSpec.from_dict(json.loads(json.dumps(s.to_dict())))
    assert back.fingerprint() == s.fingerprint() and case_overrides(back, 1) == case_overrides(s, 1)


def test_monte_carlo_draws_follow_the_distribution():
    s = load_spec({"monte_carlo": {"samples": 2000, "params": {"orbit.albedo": {"dist": "normal", "mean": 0.3,
                                                                                "std": 0.02}}}})
    x = np.array([case_overrides(s, i)["orbit.albedo"] for i in range(s.n_cases)])
    # Standard error of the mean is 0.02/sqrt(2000) = 4.5e-4: 5 sigma bounds.
    assert abs(x.mean() - 0.3) < 5 * 0.02 / math.sqrt(2000)
    # The sample std of 2000 normals is within ~3 % (1/sqrt(2n) relative) of the true one: 5 sigma.
    assert abs(x.std(ddof=1) / 0.02 - 1) < 5 / math.sqrt(4000)


def test_run_case_reproduces_the_orbit_stage():
    from jitterlab.config import load_scenario
    from jitterlab.orbit import orbit_geometry, orbit_summary

    s = _spec()
    rec = run_case(s, 9)
    sc = load_scenario("hst-1990", overrides=case_overrides(s, 9))
    ref = orbit_summary(orbit_geometry(sc.orbit))
    assert rec["orbit.eclipse_s"] == ref["eclipse_s"]
    assert rec["param.orbit.beta"] == "60 deg" and rec["error"] == ""
    # Beta 60 deg at ~600 km is below the eclipse limit (66 deg): still an umbra, but shorter.
    assert 0 < rec["orbit.eclipse_s"] < run_case(s, 0)["orbit.eclipse_s"]


def test_invalid_case_is_recorded_not_fatal():
    s = load_spec({"grid": {"orbit.albedo": [0.3, 1.5]}, "outputs": ["orbit.eclipse_s"]})
    recs = run_serial(s)
    assert recs[0]["error"] == "" and "albedo" in recs[1]["error"] and "<= 1" in recs[1]["error"]
    assert recs[1]["error"].startswith("InputError: ") and "orbit.eclipse_s" not in recs[1]


@pytest.mark.parametrize("bad, word", [
    ({"grdi": {}}, "unknown key 'grdi'"),
    ({"grid": {"orbit.beta": []}}, "non-empty list"),
    ({"grid": {"orbit": {"beta": [1]}}}, "quote dotted keys"),
    ({"compute": "nonsense"}, "compute"),
    ({"seed": -1}, "seed"),
    ({"monte_carlo": {"samples": 0, "params": {"a.b": {"dist": "uniform", "low": 0, "high": 1}}}}, "samples"),
    ({"monte_carlo": {"samples": 2, "params": {"a.b": {"dist": "beta", "low": 0, "high": 1}}}}, "dist"),
    ({"monte_carlo": {"samples": 2, "params": {"a.b": {"dist": "uniform", "low": 1, "high": 0}}}}, "high > low"),
    ({"monte_carlo": {"samples": 2, "params": {"a.b": {"dist": "normal", "mean": 0}}}}, "std"),
])
def test_bad_spec_names_the_key(bad, word):
    with pytest.raises(InputError, match=None) as exc:
        load_spec(bad)
    assert word in str(exc.value)


# ------------------------------------------------------------------- real Dask cluster
@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A `dask scheduler` and two single-threaded `dask worker` processes on 127.0.0.1."""
    d = tmp_path_factory.mktemp("dask")
    sched_file = d / "scheduler.json"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]),
               PYTHONWARNINGS="ignore")
    log = open(d / "dask.log", "wb")
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--dashboard-address", "127.0.0.1:0",
                               "--scheduler-file", str(sched_file)], stdout=log, stderr=log, env=env)]
    deadline = time.monotonic() + 30
    while not sched_file.is_file() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert sched_file.is_file(), (d / "dask.log").read_text()
    time.sleep(0.2)  # the file is written before it is complete on some versions
    address = json.loads(sched_file.read_text())["address"]
    workers = [subprocess.Popen([str(DASK), "worker", address, "--nthreads", "1", "--no-nanny",
                                 "--no-dashboard", "--host", "127.0.0.1", "--name", f"w{i}"],
                                stdout=log, stderr=log, env=env) for i in range(2)]
    procs += workers
    from distributed import Client

    with Client(address, timeout=30) as c:
        c.wait_for_workers(2, timeout=30)
    yield {"address": address, "workers": workers, "dir": d}
    for p in workers:  # our own worker processes, by pid; a worker has nothing to save
        if p.poll() is None:
            p.kill()
        p.wait(timeout=10)
    procs[0].terminate()
    try:
        procs[0].wait(timeout=10)
    except subprocess.TimeoutExpired:
        procs[0].kill()
        procs[0].wait(timeout=10)
    log.close()


def test_sweep_on_cluster_equals_serial_and_resumes(cluster, tmp_path):
    s = _spec(samples=4)
    store = tmp_path / "a.sweep"
    rep = run_sweep(s, store, scheduler=cluster["address"])
    assert (rep.n_cases, rep.n_run, rep.n_skipped, rep.n_errors) == (12, 12, 0, 0)
    serial = records_frame(run_serial(s))
    _frames_equal(read_store(store), serial)

    # Resume: drop three finished cases, run again: only those three are computed.
    for cid in (1, 6, 11):
        (store / f"case-{cid:06d}.parquet").unlink()
    rep2 = run_sweep(s, store, scheduler=cluster["address"], resume=True, batch=2)
    assert (rep2.n_skipped, rep2.n_run) == (9, 3)
    _frames_equal(read_store(store), serial)

    with pytest.raises(InputError, match="--resume"):
        run_sweep(s, store, scheduler=cluster["address"])
    with pytest.raises(InputError, match="different sweep"):
        run_sweep(_spec(samples=5), store, scheduler=cluster["address"], resume=True)


def test_killing_a_worker_mid_sweep_stores_every_case_once(cluster, tmp_path, monkeypatch):
    # The computation is installed as an entry point (tests/*.dist-info, on the workers' path too).
    monkeypatch.syspath_prepend(str(TESTS))
    s = _spec(compute="test-slow-orbit", samples=10)  # 30 cases x 0.15 s, 2 per task
    store = tmp_path / "k.sweep"
    victim = cluster["workers"][0]
    stored = []

    def on_case(rec):
        stored.append(rec["case_id"])
        if len(stored) == 6:
            victim.send_signal(signal.SIGKILL)  # the worker started by the fixture, by its pid

    rep = run_sweep(s, store, scheduler=cluster["address"], on_case=on_case, batch=2)
    assert victim.wait(timeout=10) == -signal.SIGKILL
    assert rep.n_run == s.n_cases == 30
    assert sorted(stored) == list(range(30))                      # each reported once
    files = sorted(p.name for p in store.glob("case-*.parquet"))
    assert files == [f"case-{i:06d}.parquet" for i in range(30)]  # each stored once
    assert not list(store.glob(".*"))                             # no temporary leftovers
    _frames_equal(read_store(store), records_frame(run_serial(s)))


# ----------------------------------------------------------------------------------- CLI
@pytest.mark.parametrize("workers, where", [("1", "in-process"), ("2", "local")])
def test_cli_sweep_local_cluster(tmp_path, capsys, workers, where):
    spec = tmp_path / "spec.toml"
    spec.write_text('name = "cli"\ncompute = "orbit"\noutputs = ["orbit.eclipse_s"]\n'
                    '[grid]\n"orbit.beta" = ["0 deg", "70 deg"]\n')
    store = tmp_path / "cli.sweep"
    rc = main(["sweep", str(spec), "--workers", workers, "--out", str(store), "--json"])
    out = capsys.readouterr().out
    assert rc == 0, out
    doc = json.loads(out)
    assert doc["n_run"] == 2 and doc["scheduler"] == where
    df = read_store(store)
    # parameters come back typed: the number as given and its unit
    assert df["param.orbit.beta"].tolist() == [0.0, 70.0] and df["param.orbit.beta.unit"].tolist() == ["deg"] * 2
    # 70 deg exceeds the eclipse limit (66.1 deg at 611 km): no umbra at all.
    assert df["orbit.eclipse_s"].iloc[1] == 0.0 and df["orbit.eclipse_s"].iloc[0] > 2000


@pytest.mark.parametrize("args, word", [
    (["--workers", "0"], "--workers"),
    (["--scheduler", "nonsense"], "--scheduler"),
    (["--batch", "0"], "--batch"),
])
def test_cli_sweep_bad_options(tmp_path, capsys, args, word):
    spec = tmp_path / "spec.toml"
    spec.write_text('[grid]\n"orbit.beta" = ["0 deg"]\n')
    rc = main(["sweep", str(spec), "--out", str(tmp_path / "x"), *args])
    err = capsys.readouterr().err
    assert rc == 2 and word in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_cli_sweep_bad_spec_file(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('[grid]\n"orbit.beta" = "0 deg"\n')
    rc = main(["sweep", str(spec)])
    err = capsys.readouterr().err
    assert rc == 2 and "orbit.beta" in err and "Traceback" not in err
    rc = main(["sweep", str(tmp_path / "missing.toml")])
    assert rc == 2 and "not found" in capsys.readouterr().err


@pytest.mark.parametrize("path", sorted((TESTS.parent / "examples").glob("sweep-*.toml")), ids=lambda p: p.name)
def test_example_specs_validate(path):
    """Every example spec parses and its first and last cases are valid scenarios."""
    from jitterlab.config import load_scenario

    s = load_spec(path)
    assert s.n_cases >= 2
    for i in (0, s.n_cases - 1):
        load_scenario(s.scenario, overrides=case_overrides(s, i))


def test_one_worker_without_a_scheduler_runs_in_process_and_equals_serial(tmp_path):
    s = _spec(samples=3)
    rep = run_sweep(s, tmp_path / "st", workers=1)
    assert rep.scheduler == "in-process" and rep.n_run == s.n_cases
    _frames_equal(read_store(tmp_path / "st"), records_frame(run_serial(s)))


def test_automatic_batch_size():
    from jitterlab.sweep import auto_batch_size

    assert auto_batch_size(0.001, 10_000, 2) == 500      # 0.5 s tasks of 1-ms cases
    assert auto_batch_size(0.001, 40, 2) == 5             # but a quarter of each worker's share
    assert auto_batch_size(3.0, 20, 2) == 1               # whole-chain cases one by one
    assert auto_batch_size(0.0, 100, 2) == 12             # no estimate yet: bounded by the share
