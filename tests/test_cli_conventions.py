"""The conventions every command follows: --out is the output directory, -q/-v through logging
(anywhere on the line), plain progress lines off a terminal, Dask quiet, --seed on run and
sweep, byte-identical summaries for identical inputs and seed.
"""

from __future__ import annotations

import json
import logging

import numpy as np
import pandas as pd
import pytest

from jitterlab import chain
from jitterlab.cli import main
from jitterlab.cli._common import OUT_HELP


def run_cli(capsys, *args):
    rc = main(list(args))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.fixture
def orbit_only(monkeypatch):
    monkeypatch.setattr(chain, "RUNNERS", {"orbit": chain.RUNNERS["orbit"]})


@pytest.fixture(scope="module")
def telemetry_csv(tmp_path_factory):
    """Ten minutes of 10 Hz body rates with a 0.11 Hz decaying line about V2."""
    t = np.arange(0.0, 600.0, 0.1)
    rng = np.random.default_rng(0)
    v2 = 1e-6 * np.exp(-t / 200.0) * np.sin(2 * np.pi * 0.11 * t)
    df = pd.DataFrame({"t": t, "v1": 1e-9 * rng.standard_normal(t.size), "v2": v2 + 1e-9 * rng.standard_normal(t.size),
                       "v3": 1e-9 * rng.standard_normal(t.size)})
    p = tmp_path_factory.mktemp("tlm") / "rec.csv"
    df.to_csv(p, index=False)
    return p


def _help(capsys, *cmd):
    rc, out, _ = run_cli(capsys, *cmd, "--help")
    assert rc == 0
    return "".join(out.split())  # help text is wrapped (and hyphenated words split) at any width


@pytest.mark.parametrize("cmd", [["run"], ["analyze"], ["diagnose"], ["control"], ["loads"], ["modes"],
                                 ["thermal"], ["simulate-telemetry"], ["reduce"]])
def test_out_means_the_output_directory_in_every_help(capsys, cmd):
    text = _help(capsys, *cmd)
    assert "".join(OUT_HELP.split()) in text


def test_root_help_states_the_conventions(capsys):
    text = _help(capsys)
    for words in ("--out DIR is the output directory", "-q", "-v", "one JSON document"):
        assert "".join(words.split()) in text


@pytest.mark.parametrize("args", [
    ["run", "hst-1990"], ["diagnose", "{tlm}", "--no-modes"], ["analyze", "{tlm}"], ["control", "hst-1990"],
    ["thermal", "hst-1990"], ["modes", "hst-1990"], ["loads", "hst-1990"],
])
def test_out_naming_a_file_is_a_user_error_for_every_command(capsys, tmp_path, telemetry_csv, args, orbit_only):
    f = tmp_path / "afile"
    f.write_text("keep")
    argv = [a.format(tlm=telemetry_csv) for a in args] + ["--out", str(f)]
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2 and "--out" in err and "Traceback" not in err
    assert f.read_text() == "keep"


def test_diagnose_out_writes_json_and_html(capsys, tmp_path, telemetry_csv):
    out = tmp_path / "d"
    rc, stdout, err = run_cli(capsys, "diagnose", str(telemetry_csv), "--no-modes", "--out", str(out), "--json")
    assert rc == 0, err
    doc = json.loads(stdout)
    assert json.loads((out / "diagnosis.json").read_text()) == doc
    assert "<section" in (out / "diagnosis.html").read_text()


def test_reduce_out_directory_and_legacy_file(capsys, tmp_path):
    n = 6
    K = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    np.save(tmp_path / "K.npy", K)
    np.save(tmp_path / "M.npy", np.eye(n))
    (tmp_path / "b.txt").write_text("0\n")
    base = ["reduce", "--mass", str(tmp_path / "M.npy"), "--stiffness", str(tmp_path / "K.npy"),
            "--boundary", str(tmp_path / "b.txt"), "--modes", "2"]
    rc, _, err = run_cli(capsys, *base, "--out", str(tmp_path / "outdir"))
    assert rc == 0, err and (tmp_path / "outdir" / "reduced.npz").is_file()
    assert (tmp_path / "outdir" / "reduced.npz").is_file()
    rc, _, err = run_cli(capsys, *base, "--out", str(tmp_path / "model.npz"))
    assert rc == 0, err
    assert (tmp_path / "model.npz").is_file()


def test_quiet_and_verbose_anywhere_through_logging(capsys, tmp_path, orbit_only):
    rc, _, err = run_cli(capsys, "run", "hst-1990", "--out", str(tmp_path / "a"), "--json")
    assert rc == 0 and "stage: orbit" in err
    # stderr is not a terminal here: plain progress lines, one per step, no blank line, no bar
    lines = err.splitlines()
    assert lines and all(ln.strip() for ln in lines)
    assert any(ln.startswith("jitterlab run hst-1990 [") and "stage: orbit" in ln for ln in lines)
    assert not any("━" in ln for ln in lines)
    rc, _, err = run_cli(capsys, "run", "hst-1990", "--out", str(tmp_path / "b"), "--json", "-q")
    assert rc == 0 and err == ""
    rc, _, err = run_cli(capsys, "-q", "run", "hst-1990", "--out", str(tmp_path / "c"), "--json")
    assert rc == 0 and err == ""
    rc, _, err = run_cli(capsys, "run", "hst-1990", "--out", str(tmp_path / "d"), "--json", "-v")
    assert rc == 0 and "stage: orbit" in err
    assert logging.getLogger("jitterlab").level == logging.DEBUG
    assert logging.getLogger("distributed").level == logging.INFO
    run_cli(capsys, "orbit", "--altitude-km", "600", "--beta-deg", "0", "--json")
    # Dask's own loggers are silent again without -v (its "killing worker" warnings and the
    # tracebacks of workers closed under a running case included)
    assert logging.getLogger("distributed").level == logging.CRITICAL


def test_run_seed_is_applied_and_recorded(capsys, tmp_path, orbit_only):
    rc, out, err = run_cli(capsys, "run", "hst-1990", "--out", str(tmp_path / "s"), "--json", "--seed", "5")
    assert rc == 0, err
    assert json.loads(out)["seed"] == 5
    rc, _, err = run_cli(capsys, "run", "hst-1990", "--out", str(tmp_path / "t"), "--seed", "-1")
    assert rc == 2 and "--seed" in err


def test_identical_runs_give_byte_identical_summaries(capsys, tmp_path, orbit_only):
    for name in ("a", "b"):
        rc, _, err = run_cli(capsys, "run", "hst-1990", "--out", str(tmp_path / name), "--seed", "3")
        assert rc == 0, err
    assert (tmp_path / "a" / "summary.json").read_bytes() == (tmp_path / "b" / "summary.json").read_bytes()


def test_sweep_seed_overrides_the_spec(capsys, tmp_path):
    from jitterlab.sweep import case_seed, read_store

    spec = tmp_path / "spec.toml"
    spec.write_text('name = "s"\ncompute = "orbit"\noutputs = ["orbit.eclipse_s"]\nseed = 1\n'
                    '[grid]\n"orbit.beta" = ["0 deg"]\n')
    rc, _, err = run_cli(capsys, "sweep", str(spec), "--workers", "1", "--out", str(tmp_path / "st"), "--seed", "9")
    assert rc == 0, err
    df = read_store(tmp_path / "st")
    assert int(df["seed"].iloc[0]) == case_seed(9, 0) != case_seed(1, 0)


def test_craig_bampton_is_deterministic():
    """ARPACK starts from a random vector unless given one: the same reduction twice must agree
    to the last bit (it did not, and near-degenerate modes swapped labels between runs)."""
    import scipy.sparse as sp

    from jitterlab.structure.craig_bampton import craig_bampton

    n = 400
    K = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc") * 1e4
    M = sp.identity(n, format="csc")
    a = craig_bampton(K, M, np.array([0, n - 1]), 12)
    b = craig_bampton(K, M, np.array([0, n - 1]), 12)
    assert np.array_equal(a.fixed_interface_frequencies_hz, b.fixed_interface_frequencies_hz)
    assert np.array_equal(a.K, b.K) and np.array_equal(a.M, b.M)


@pytest.mark.slow
def test_whole_chain_reruns_are_byte_identical(capsys, tmp_path):
    """hst-1990 twice with the same seed (no report: the report's date differs by design)."""
    for name in ("a", "b"):
        rc, _, err = run_cli(capsys, "-q", "run", "hst-1990", "--out", str(tmp_path / name), "--no-report",
                             "--seed", "2")
        assert rc == 0, err[-2000:]
    assert (tmp_path / "a" / "summary.json").read_bytes() == (tmp_path / "b" / "summary.json").read_bytes()
