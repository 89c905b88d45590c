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
