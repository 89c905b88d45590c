"""The command line: entry point, --help/--version, JSON purity, exit code 2 on user errors."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from jitterlab import __version__
from jitterlab.cli import main

BIN = Path(sys.executable).parent


def run_cli(capsys, *args):
    rc = main(list(args))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_help_lists_the_commands(capsys):
    rc, out, _ = run_cli(capsys, "--help")
    assert rc == 0
    for cmd in ("run", "scenarios", "orbit"):
        assert cmd in out


def test_version(capsys):
    rc, out, _ = run_cli(capsys, "--version")
    assert rc == 0 and __version__ in out


def test_scenarios_lists_builtins(capsys):
    rc, out, _ = run_cli(capsys, "scenarios")
    assert rc == 0
    names = [line.split()[0] for line in out.strip().splitlines()]
    assert "hst-1990" in names and "hst-1993" in names


def test_orbit_json_is_one_clean_document(capsys):
    rc, out, _ = run_cli(capsys, "orbit", "--altitude-km", "611.16", "--beta-deg", "0", "--json")
    assert rc == 0
    d = json.loads(out)  # the whole of stdout is one document
    for key in ("period_s", "eclipse_s", "penumbra_s", "sunlit_fraction"):
        assert isinstance(d[key], float)


def test_orbit_human_output(capsys):
    rc, out, _ = run_cli(capsys, "orbit", "--altitude-km", "611.16", "--beta-deg", "0")
    assert rc == 0 and "penumbra" in out


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["orbit", "--altitude-km", "-5", "--beta-deg", "0"], "--altitude-km"),
        (["orbit", "--altitude-km", "611", "--beta-deg", "95"], "--beta-deg"),
        (["orbit", "--altitude-km", "611", "--beta-deg", "nan"], "--beta-deg"),
        (["orbit", "--altitude-km", "abc", "--beta-deg", "0"], "--altitude-km"),
        (["orbit", "--beta-deg", "0"], "--altitude-km"),
        (["run", "hst-2099"], "unknown scenario 'hst-2099'"),
        (["nosuchcommand"], "nosuchcommand"),
    ],
)
def test_user_errors_exit_2_with_one_clear_line(capsys, args, fragment):
    rc, out, err = run_cli(capsys, *args)
    assert rc == 2
    assert fragment in err
    assert "Traceback" not in err and out == ""


@pytest.mark.parametrize(
    ("body", "fragment"),
    [
        ('extends = "hst-1990"\n[orbit]\ncolour = 1\n', "unknown key 'colour'"),
        ('extends = "hst-1990"\n[orbit]\naltitude = "90 min"\n', "altitude: expected a length"),
    ],
)
def test_run_with_bad_toml_names_file_and_key(capsys, tmp_path, body, fragment):
    p = tmp_path / "bad.toml"
    p.write_text(body)
    out_dir = tmp_path / "out"
    rc, out, err = run_cli(capsys, "run", str(p), "--out", str(out_dir), "--json")
    assert rc == 2 and fragment in err and str(p) in err
    assert out == "" and not out_dir.exists()  # nothing written


def test_run_writes_summary_and_results(capsys, tmp_path):
    import xarray as xr

    out_dir = tmp_path / "o"
    rc, out, _ = run_cli(capsys, "run", "hst-1990", "--out", str(out_dir), "--json")
    assert rc == 0
    summary = json.loads(out)
    assert summary["scenario"] == "hst-1990"
    assert json.loads((out_dir / "summary.json").read_text()) == summary
    with xr.open_dataset(out_dir / "results.nc") as ds:
        assert ds.attrs["scenario"] == "hst-1990"
    assert not [p for p in out_dir.iterdir() if p.name.startswith(".")]  # no temporary leftovers


def test_run_out_is_a_file_exits_2_and_leaves_it(capsys, tmp_path):
    f = tmp_path / "afile"
    f.write_text("keep")
    rc, out, err = run_cli(capsys, "run", "hst-1990", "--out", str(f), "--json")
    assert rc == 2 and "--out" in err and f.read_text() == "keep" and out == ""


def test_real_entry_point_console_script(tmp_path):
    exe = BIN / "jitterlab"
    assert exe.exists(), "the console script is installed beside the interpreter"
    res = subprocess.run([str(exe), "orbit", "--altitude-km", "611.16", "--beta-deg", "0", "--json"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["penumbra_s"] == pytest.approx(8.61, abs=0.01)
    bad = subprocess.run([str(exe), "orbit", "--altitude-km", "-1", "--beta-deg", "0"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--altitude-km" in bad.stderr and "Traceback" not in bad.stderr


def test_python_dash_m():
    res = subprocess.run([sys.executable, "-m", "jitterlab", "--version"], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0 and __version__ in res.stdout
