"""Bad input costs the user one clear line (exit 2), never a traceback, their machine or their files.

One regression test per failure found by trying the commands as an attacker and as a careless
user would: paths escaping their folder, inputs that crashed a command, sizes that exhausted the
machine, output left behind by an interrupted or repeated run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from jitterlab.cli import main
from jitterlab.errors import InputError


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def _one_line_error(capsys, rc, *words):
    err = _err(capsys)
    assert rc == 2, err
    assert err.startswith("jitterlab: error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)
    return err


def _telemetry_csv(path, n=400, fs=10.0, seed=0, noise=1e-8, tone_hz=None):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    v = noise * rng.standard_normal((3, n))
    if tone_hz is not None:
        v[1] += 2e-7 * np.sin(2 * np.pi * tone_hz * t)
    pd.DataFrame({"t": t, "v1": v[0], "v2": v[1], "v3": v[2]}).to_csv(path, index=False, float_format="%.17g")
    return path


# ---------------------------------------------------------------- paths confined to their folder
def test_extends_cannot_escape_the_builtin_folder(tmp_path, capsys):
    """A non-.toml ``extends`` is a built-in *name*, never a path resolved inside the package."""
    sc = tmp_path / "s.toml"
    sc.write_text('extends = "../../../../../../../etc/hostname"\n')
    from jitterlab.config import load_scenario

    with pytest.raises(InputError, match="extends: unknown scenario"):
        load_scenario(str(sc))
    _one_line_error(capsys, main(["modes", str(sc)]), "extends")
    sc.write_text('extends = "../scenarios/hst-1990"\n')
    with pytest.raises(InputError, match="extends: unknown scenario"):
        load_scenario(str(sc))


def test_builtin_lookup_is_by_exact_name():
    from jitterlab.config import load_scenario

    with pytest.raises(InputError, match="unknown scenario"):
        load_scenario("../scenarios/hst-1990")
    from jitterlab.diagnose import load_catalog

    with pytest.raises(InputError, match="unknown catalog"):
        load_catalog("../diagnose/catalogs/hst")


@pytest.mark.parametrize("name", ["../../../tmp/x", "/tmp/x", "a/b", "..", ".hidden", "x" * 101, ""])
def test_sweep_name_is_a_plain_name(name):
    from jitterlab.sweep import load_spec

    with pytest.raises(InputError, match="name: expected a plain name"):
        load_spec({"name": name})


def test_sweep_default_store_stays_in_the_working_directory(tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    spec = work / "spec.toml"
    spec.write_text('name = "../escaped"\n[grid]\n"orbit.beta" = ["0 deg"]\n')
    _one_line_error(capsys, main(["sweep", str(spec), "--workers", "1"]), "name")
    assert not (tmp_path / "escaped.sweep").exists() and list(tmp_path.iterdir()) == [work]


def test_hdf5_links_are_not_followed(tmp_path, capsys):
    import h5py

    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["v1"] = np.zeros(10)
    path = tmp_path / "links.h5"
    with h5py.File(path, "w") as f:
        f["t"] = np.arange(10.0)
        f["v2"] = np.zeros(10)
        f["v3"] = np.zeros(10)
        f["v1"] = h5py.ExternalLink(str(other), "/v1")
    _one_line_error(capsys, main(["analyze", str(path)]), "external link", "not followed")
    with h5py.File(path, "r+") as f:
        del f["v1"]
        f["v1"] = h5py.SoftLink("/missing")
    _one_line_error(capsys, main(["diagnose", str(path)]), "soft link")


# ------------------------------------------------------------------------ no tracebacks
@pytest.mark.parametrize("n", [17, 20, 23, 27, 40])
def test_diagnose_short_record_gives_a_verdict(tmp_path, capsys, n):
    """Records of 17-27 samples crashed the band-pass filter; now: too short to tell."""
    p = _telemetry_csv(tmp_path / "short.csv", n=n, tone_hz=1.4)
    assert main(["diagnose", str(p), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert all(v["verdict"] == "undetermined" for v in doc["ranking"])
    assert any("too short to tell" in w and "64 samples" in w for w in doc["warnings"])


def test_diagnose_long_enough_record_is_judged(tmp_path, capsys):
    """The "too short" bound is not a blanket refusal: 2000 samples with a 1.4 Hz line get a
    consistent source (the data recorders' band)."""
    p = _telemetry_csv(tmp_path / "tone.csv", n=20000, fs=5.0, noise=1e-9, tone_hz=1.4)
    assert main(["diagnose", str(p), "--json", "--no-modes"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ranking"][0]["verdict"] == "consistent"


@pytest.mark.parametrize("fs", [1e6, 1e9])
def test_diagnose_high_sample_rates(tmp_path, capsys, fs):
    p = _telemetry_csv(tmp_path / "fast.csv", n=3000, fs=fs)
    rc = main(["diagnose", str(p), "--json", "--no-modes"])
    _err(capsys)
    assert rc == 0


def test_diagnose_noise_only_ranks_nothing(tmp_path, capsys):
    p = _telemetry_csv(tmp_path / "noise.csv", n=6000, fs=10.0, noise=1e-8)
    assert main(["diagnose", str(p), "--json", "--no-modes"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert not any(v["verdict"] == "consistent" for v in doc["ranking"])
    assert all(v["score"] == 0.0 for v in doc["ranking"])
    w = [w for w in doc["warnings"] if "nothing rises above the noise floor" in w]
    assert len(w) == 1
    # white noise of 1e-8 rad/s per axis: the floor's white-noise rms is that, within the
    # scatter of a 10th-percentile estimate over ~250 bins (a few %; 30 % is generous)
    rms = [float(x.split()[1].rstrip(",")) for x in w[0].split("floor: ")[1].split(" rad/s")[0].split(", ")]
    assert all(0.7e-8 < r < 1.3e-8 for r in rms), rms


def test_orbit_huge_altitude(capsys):
    _one_line_error(capsys, main(["orbit", "--altitude-km", "1e308", "--beta-deg", "0"]), "--altitude-km",
                    "100000")


def test_reduce_huge_boundary_index(tmp_path, capsys):
    np.save(tmp_path / "k.npy", np.eye(3))
    (tmp_path / "b.txt").write_text("99999999999999999999999\n")
    rc = main(["reduce", "--mass", str(tmp_path / "k.npy"), "--stiffness", str(tmp_path / "k.npy"),
               "--boundary", str(tmp_path / "b.txt"), "--modes", "1"])
    _one_line_error(capsys, rc, "--boundary", "line 1")


@pytest.mark.parametrize("header", ["2000000000 2000000000 5", "3 3 4000000000", "3 3 50"])
def test_reduce_forged_mtx_header(tmp_path, capsys, header):
    p = tmp_path / "k.mtx"
    p.write_text(f"%%MatrixMarket matrix coordinate real general\n{header}\n1 1 1.0\n")
    (tmp_path / "b.txt").write_text("0\n")
    rc = main(["reduce", "--mass", str(p), "--stiffness", str(p), "--boundary", str(tmp_path / "b.txt"),
               "--modes", "1"])
    _one_line_error(capsys, rc, "--mass")


def test_reduce_forged_npy_header(tmp_path, capsys):
    p = tmp_path / "k.npy"
    np.save(p, np.eye(2))
    raw = p.read_bytes().replace(b"(2, 2)", b"(90000, 90000)".ljust(6)[:14])
    p.write_bytes(raw)
    (tmp_path / "b.txt").write_text("0\n")
    rc = main(["reduce", "--mass", str(p), "--stiffness", str(p), "--boundary", str(tmp_path / "b.txt"),
               "--modes", "1"])
    _one_line_error(capsys, rc, "--mass")


@pytest.mark.parametrize("content", [b"", b"\x00\xff\xfe garbage \x81\n\x00", b"t,v1,v2,v3\n", b"a,b\n1,2\n",
                                     b"t,v1,v2,v3\n1,2,3\n\"unterminated\n"])
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_analyze_stream_on_empty_or_random_file(tmp_path, capsys, content, suffix):
    p = tmp_path / f"x{suffix}"
    p.write_bytes(content)
    _one_line_error(capsys, main(["analyze", str(p), "--stream", "--json"]))


@pytest.mark.parametrize("fs", [1e9, 1e-3])
def test_analyze_stream_on_extreme_sample_rates(tmp_path, capsys, fs):
    """1 GHz asked for 512e9-sample Welch segments (MemoryError); the segment is now bounded."""
    p = _telemetry_csv(tmp_path / "fast.csv", n=3000, fs=fs)
    rc = main(["analyze", str(p), "--stream", "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    if rc == 0:
        doc = json.loads(out)
        assert doc["sample_rate_hz"] == pytest.approx(fs)
    else:
        assert rc == 2 and err.count("\n") == 1


def test_analyze_out_unwritable(tmp_path, capsys):
    p = _telemetry_csv(tmp_path / "ok.csv")
    _one_line_error(capsys, main(["analyze", str(p), "--out", "/proc/nope/x"]), "--out")


@pytest.mark.parametrize("rate", ['"10"', '"abc"', "null", "-1", "1e999", "true"])
def test_diagnose_analysis_document_with_bad_sample_rate(tmp_path, capsys, rate):
    doc = ('{"sample_rate_hz": RATE, "duration_s": 100.0, "axes": {"V1": {"peaks": []}, "V2": {"peaks": []}, '
           '"V3": {"peaks": []}}}').replace("RATE", rate)
    p = tmp_path / "a.json"
    p.write_text(doc)
    _one_line_error(capsys, main(["diagnose", str(p)]), "sample_rate_hz")


@pytest.mark.parametrize("doc", ['[]', '{"axes": 3}', '{"axes": {"V1": {"peaks": "x"}}}',
                                 '{"axes": {"V1": {"peaks": [1]}, "V2": {}, "V3": {}}}',
                                 '{"axes": {"V1": {}, "V2": {}, "V3": {}}, "beats": [{"axis": "V9"}]}',
                                 '{"axes": {"V1": {}, "V2": {}, "V3": {}}, "warnings": 5}'])
def test_diagnose_malformed_analysis_document(tmp_path, capsys, doc):
    p = tmp_path / "a.json"
    p.write_text(doc)
    _one_line_error(capsys, main(["diagnose", str(p)]))


def test_dollar_in_names_does_not_break_figures():
    """An odd number of '$' in a title or legend (a scenario or controller name) is drawn as
    written: mathtext would fail at draw time after the whole chain ran."""
    from jitterlab.report.figures import _figure, figure_png

    fig, axs = _figure()
    axs[0, 0].plot([0, 1], [0, 1], label="ctrl $x")
    axs[0, 0].set_title("scenario $ with one dollar")
    axs[0, 0].legend()
    assert figure_png(fig)[:8] == b"\x89PNG\r\n\x1a\n"


def test_dollar_in_scenario_name_through_a_command(tmp_path, capsys):
    sc = tmp_path / "d.toml"
    sc.write_text('name = "cost $ 5"\nextends = "hst-1990"\n')
    assert main(["thermal", str(sc), "--out", str(tmp_path / "o")]) == 0, _err(capsys)
    assert (tmp_path / "o").is_dir()


@pytest.mark.parametrize("text", ["a = " + "[" * 5000 + "]" * 5000, "a = " + "{b = " * 3000 + "1" + "}" * 3000,
                                  "a = " + "[" * 40 + "]" * 40,
                                  "\n".join(f"[{'.'.join(['t'] * k)}]" for k in range(1, 60))])
def test_deeply_nested_toml(tmp_path, capsys, text):
    sc = tmp_path / "deep.toml"
    sc.write_text(text + "\n")
    _one_line_error(capsys, main(["modes", str(sc)]), "nested too deeply")
    spec = tmp_path / "deep_spec.toml"
    spec.write_text(text + "\n")
    _one_line_error(capsys, main(["sweep", str(spec)]), "nested too deeply")
    _one_line_error(capsys, main(["diagnose", str(_telemetry_csv(tmp_path / "t.csv")), "--catalog", str(sc)]),
                    "nested too deeply")


# ------------------------------------------------------- every size bounded before work starts
@pytest.mark.parametrize("value, word", [("1e12 s", "<= 86400"), ("1e5 s", "<= 86400"), ("80000 s", "control samples")])
def test_simulation_duration_is_bounded(value, word):
    from jitterlab.config import load_scenario

    over = {"control.simulation_duration": value}
    if word == "control samples":
        over["control.sample_rate_hz"] = "200 Hz"  # 80 000 s x 200 Hz = 1.6e7 samples
    with pytest.raises(InputError, match="simulation_duration") as exc:
        load_scenario("hst-1990", overrides=over)
    assert word in str(exc.value)


@pytest.mark.parametrize("samples, word", [(10**12, "at most 100,000"), (1e12, "positive integer"),
                                           (200_001, "at most 100,000")])
def test_monte_carlo_samples_bounded(samples, word):
    from jitterlab.sweep import load_spec

    with pytest.raises(InputError, match=word):
        load_spec({"monte_carlo": {"samples": samples, "params": {"orbit.albedo": {"dist": "uniform", "low": 0.2,
                                                                                  "high": 0.3}}}})


def test_grid_product_bounded():
    from jitterlab.sweep import load_spec

    grid = {f"orbit.k{i}": list(range(10)) for i in range(8)}  # 1e8 grid points
    with pytest.raises(InputError, match="100,000,000 cases"):
        load_spec({"grid": grid})


@pytest.mark.parametrize("rate", ["inf", "nan", "-1", "1e9"])
def test_simulate_rate_refused_before_the_chain_runs(tmp_path, capsys, monkeypatch, rate):
    import jitterlab.chain

    def no_chain(*a, **k):
        raise AssertionError("the chain ran before the option was checked")

    monkeypatch.setattr(jitterlab.chain, "run_chain", no_chain)
    rc = main(["simulate-telemetry", "hst-1990", "--out", str(tmp_path / "t.csv"), "--rate-hz", rate])
    _one_line_error(capsys, rc, "--rate-hz")
    assert not list(tmp_path.iterdir())


def test_unit_string_length_is_capped_and_not_echoed_whole():
    from jitterlab.units import MAX_TEXT, _registry, to_si

    _registry()  # pint's registry (about a second to build, once per process) is not what is timed
    for text in ("1 m" + " " * 40_000 + "s", "1 " + "m*" * 50_000 + "m", "x" * 1_000_000):
        t0 = time.perf_counter()
        with pytest.raises(InputError) as exc:
            to_si(text, "m/s", "[orbit] altitude")
        assert time.perf_counter() - t0 < 1.0  # refused by length, not parsed (was 11.7 s at 40 k spaces)
        assert len(str(exc.value)) < 2 * MAX_TEXT + 100
    # within the cap, runs of spaces inside the unit are still read
    assert to_si("3 m" + " " * 150 + "/s", "m/s", "v") == 3.0


def test_error_messages_echo_a_bounded_part_of_the_input(tmp_path, capsys):
    sc = tmp_path / "long.toml"
    sc.write_text(f'[orbit]\naltitude = "{"9" * 5000} parsecs"\n')
    rc = main(["modes", str(sc)])
    err = _one_line_error(capsys, rc, "altitude")
    assert len(err) < 600


# ---------------------------------------------------------------------------------- output
_SLOW_WRITER = """
import sys, time
import jitterlab.telemetry.analyze as A
real = A.write_figures
def slow(an, outdir):
    paths = real(an, outdir)
    (outdir.parent / "analysis.json.part").write_text("half")
    print("WRITING", flush=True)
    time.sleep(60)
    return paths
A.write_figures = slow
from jitterlab.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _start_killable_analyze(tmp_path, tel, out):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[1] / "src"),
                                                       os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_WRITER, "analyze", str(tel), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    line = proc.stdout.readline()  # the figures are in the stage, the process is still writing
    assert line.strip() == "WRITING", proc.stderr.read()
    assert [p for p in tmp_path.iterdir() if ".partial-" in p.name]
    return proc


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP"])
def test_signal_while_writing_leaves_no_partial_files(tmp_path, sig):
    import signal

    tel = _telemetry_csv(tmp_path / "tel.csv", n=600)
    out = tmp_path / "out"
    proc = _start_killable_analyze(tmp_path, tel, out)
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + getattr(signal, sig)
    assert "Traceback" not in err and f"stopped by {sig}" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tel.csv"]  # no out/, no .out.partial-*


def test_killed_run_leaves_partials_that_the_next_run_removes(tmp_path, capsys):
    import signal

    tel = _telemetry_csv(tmp_path / "tel.csv", n=600)
    out = tmp_path / "out"
    proc = _start_killable_analyze(tmp_path, tel, out)
    proc.send_signal(signal.SIGKILL)  # nothing can clean up after this one
    proc.communicate(timeout=30)
    assert [p for p in tmp_path.iterdir() if ".partial-" in p.name]
    assert main(["analyze", str(tel), "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "tel.csv"]
    assert (out / "analysis.json").is_file() and not list(out.glob(".*"))


def test_output_directory_holds_one_run_only(tmp_path, capsys):
    """analyze into an earlier run's directory: the run's report and figures do not survive."""
    from jitterlab.io import staged_directory

    out = tmp_path / "out"
    with staged_directory(out) as stage:
        (stage / "figures").mkdir()
        (stage / "figures" / "jitter.png").write_bytes(b"\x89PNG")
        (stage / "summary.json").write_text("{}")
        (stage / "report.html").write_text("<html>")
    tel = _telemetry_csv(tmp_path / "tel.csv", n=600)
    assert main(["analyze", str(tel), "--out", str(out)]) == 0
    names = {p.relative_to(out).as_posix() for p in out.rglob("*")}
    assert "analysis.json" in names and not names & {"summary.json", "report.html", "figures/jitter.png"}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_output_directory_with_user_files_is_refused_before_work(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    tel = _telemetry_csv(tmp_path / "tel.csv", n=600)
    _one_line_error(capsys, main(["analyze", str(tel), "--out", str(out)]), "--out", "thesis.tex")
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]


def test_working_directory_is_never_replaced(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    tel = _telemetry_csv(tmp_path / "tel.csv", n=600)
    _one_line_error(capsys, main(["analyze", str(tel), "--out", "."]), "--out", "working directory")
    _one_line_error(capsys, main(["analyze", str(tel), "--out", ".."]), "--out")


def test_written_files_have_ordinary_permissions(tmp_path):
    from jitterlab.io import atomic_path, staged_directory, write_json

    old = os.umask(0o022)
    try:
        write_json(tmp_path / "a.json", {"x": 1})
        assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o644
        (tmp_path / "b.txt").write_text("x")
        os.chmod(tmp_path / "b.txt", 0o640)
        with atomic_path(tmp_path / "b.txt") as tmp:
            tmp.write_text("y")
        assert (tmp_path / "b.txt").stat().st_mode & 0o777 == 0o640  # an existing file keeps its mode
        with staged_directory(tmp_path / "out") as stage:
            write_json(stage / "summary.json", {})
            (stage / "figures").mkdir()
            with atomic_path(stage / "figures" / "f.png") as tmp:
                tmp.write_bytes(b"png")
        out = tmp_path / "out"
        assert out.stat().st_mode & 0o777 == 0o755
        assert (out / "summary.json").stat().st_mode & 0o777 == 0o644
        assert (out / "figures" / "f.png").stat().st_mode & 0o777 == 0o644
    finally:
        os.umask(old)


@pytest.mark.parametrize("spec, word", [
    ('scenario = "no-such-base"\n[grid]\n"orbit.beta" = ["0 deg"]\n', "scenario"),
    ('[grid]\n"orbit.betta" = ["0 deg", "10 deg"]\n', "orbit.betta"),
    ('[grid]\n"orbit.albedo" = [1.5, 2.5]\n', "orbit.albedo"),
    ('[monte_carlo]\nsamples = 4\n[monte_carlo.params."orbit.albedo"]\ndist = "uniform"\nlow = 2\nhigh = 3\n',
     "orbit.albedo"),
])
def test_sweep_whose_every_case_fails_is_refused_up_front(tmp_path, capsys, monkeypatch, spec, word):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(spec)
    rc = main(["sweep", "s.toml", "--workers", "1"])
    err = _one_line_error(capsys, rc, word)
    assert "every case would fail" in err or "scenario" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]  # no store, nothing marked done


def test_sweep_with_some_failing_cases_still_runs():
    """One bad corner of a grid is recorded, not refused (check_cases only refuses all-fail)."""
    from jitterlab.sweep import check_cases, load_spec

    check_cases(load_spec({"grid": {"orbit.albedo": [0.3, 1.5]}}))


def _dask_children_after(args, tmp_path, signal_after=None):
    """Run `jitterlab sweep` in a subprocess; return its exit code and the pids of every process
    it started (Dask scheduler threads live in it; workers and nannies are its children)."""
    import psutil

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[1] / "src"),
                                                       os.environ.get("PYTHONPATH", "")]),
               PYTHONWARNINGS="ignore")
    proc = subprocess.Popen([sys.executable, "-m", "jitterlab", "sweep", *args], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen: set[int] = set()
    t_end = time.monotonic() + 120
    sent = False
    while proc.poll() is None and time.monotonic() < t_end:
        try:
            seen |= {c.pid for c in psutil.Process(proc.pid).children(recursive=True)}
        except psutil.NoSuchProcess:
            break
        if signal_after is not None and not sent and list((tmp_path).glob("*.sweep/case-*.parquet")):
            proc.send_signal(signal_after)
            sent = True
        time.sleep(0.05)
    out, err = proc.communicate(timeout=60)
    deadline = time.monotonic() + 20
    alive = set(seen)
    while alive and time.monotonic() < deadline:
        alive = {p for p in alive if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE}
        time.sleep(0.2)
    return proc.returncode, seen, alive, err


def test_sweep_leaves_no_dask_processes(tmp_path):
    (tmp_path / "s.toml").write_text('name = "s"\n[grid]\n"orbit.beta" = ["0 deg", "10 deg"]\n')
    rc, seen, alive, err = _dask_children_after(["s.toml", "--workers", "2"], tmp_path)
    assert rc == 0, err
    assert seen and not alive


def test_sweep_stopped_by_sigterm_leaves_no_dask_processes(tmp_path):
    import signal

    (tmp_path / "s.toml").write_text('name = "s"\n[monte_carlo]\nsamples = 2000\n'
                                     '[monte_carlo.params."orbit.albedo"]\ndist = "uniform"\nlow = 0.2\nhigh = 0.4\n')
    rc, seen, alive, err = _dask_children_after(["s.toml", "--workers", "2"], tmp_path, signal_after=signal.SIGTERM)
    assert rc == 128 + signal.SIGTERM, err
    assert "Traceback" not in err
    assert seen and not alive
    store = tmp_path / "s.sweep"
    assert not [p for p in store.iterdir() if p.name.startswith(".")]  # no temporaries


@pytest.mark.parametrize("args, first", [
    (["orbit", "--altitude-km", "abc", "--beta-deg", "0"], "--altitude-km"),
    (["orbit", "--beta-deg", "0"], "--altitude-km"),
    (["orbit", "--altitude-km", "600", "--beta-deg", "0", "--jsn"], "--jsn"),
    (["analyze"], "FILE"),
    (["reduce", "--mass"], "--mass"),
    (["sweep", "s.toml", "--workers", "many"], "--workers"),
])
def test_usage_errors_are_one_line_naming_the_option(capsys, args, first):
    rc = main(args)
    err = _one_line_error(capsys, rc)
    assert err.startswith(f"jitterlab: error: {first}"), err
    assert "--help" in err


# ----------------------------------------------------------------------- options and times
@pytest.mark.parametrize("args, word", [
    (["--expected-hz", "nan"], "--expected-hz"), (["--expected-hz", "-1"], "--expected-hz"),
    (["--expected-hz", "inf"], "--expected-hz"), (["--altitude-km", "600", "--noon-s", "nan"], "--noon-s"),
    (["--noon-s", "5"], "--noon-s"), (["--window-s", "inf"], "--window-s"), (["--chunk-rows", "1000000000000"], "--chunk-rows"),
])
def test_analyze_numeric_options(tmp_path, capsys, args, word):
    tel = _telemetry_csv(tmp_path / "tel.csv", n=600)
    _one_line_error(capsys, main(["analyze", str(tel), *args]), word)


def test_iso_time_outside_the_nanosecond_range_names_the_right_row(tmp_path, capsys):
    """Year 1500 overflowed nanoseconds (wrapped) and the error named the next row."""
    p = tmp_path / "y.csv"
    p.write_text("time,v1,v2,v3\n2026-01-01T00:00:00Z,0,0,0\n2026-01-01T00:00:01Z,0,0,0\n"
                 "1500-01-01T00:00:02Z,0,0,0\n2026-01-01T00:00:03Z,0,0,0\n")
    _one_line_error(capsys, main(["analyze", str(p)]), "row 4", "1500-01-01T00:00:02Z", "before the previous")


def test_old_and_far_iso_times_are_read_exactly(tmp_path):
    from jitterlab.telemetry.readers import read_telemetry

    for year in (1500, 2026, 9999):
        p = tmp_path / f"y{year}.csv"
        rows = "".join(f"{year}-06-01T00:00:{k:02d}.5Z,0,1e-7,0\n" for k in range(20))
        p.write_text("time,v1,v2,v3\n" + rows)
        tel = read_telemetry(p)
        np.testing.assert_array_equal(tel.t, np.arange(20.0))
        assert tel.epoch.startswith(f"{year}-06-01T00:00:00.5")
