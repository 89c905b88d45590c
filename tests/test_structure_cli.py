"""CLI: ``jitterlab reduce`` and ``jitterlab modes`` (JSON keys of DESIGN.md, user errors -> exit 2)."""

import json

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp

from jitterlab.cli import main
from jitterlab.structure.craig_bampton import free_frequencies_hz


def chain(n=12):
    K = sp.diags([2 * np.ones(n), -np.ones(n - 1), -np.ones(n - 1)], [0, -1, 1]).tolil()
    K[0, 0] = K[n - 1, n - 1] = 1.0          # free-free spring chain: one rigid mode
    return K.tocsc(), sp.identity(n, format="csc")


@pytest.mark.parametrize("fmt", ["npy", "mtx", "npz"])
def test_reduce_json(tmp_path, capsys, fmt):
    K, M = chain()
    paths = {}
    for name, A in (("k", K), ("m", M)):
        p = tmp_path / f"{name}.{fmt}"
        if fmt == "npy":
            np.save(p, A.toarray())
        elif fmt == "mtx":
            scipy.io.mmwrite(str(p), A)
        else:
            sp.save_npz(p, A)
        paths[name] = p
    (tmp_path / "b.txt").write_text("0\n11\n")
    rc = main(["reduce", "--mass", str(paths["m"]), "--stiffness", str(paths["k"]), "--boundary",
               str(tmp_path / "b.txt"), "--modes", "10", "--out", str(tmp_path / "red.npz"), "--json"])
    out = capsys.readouterr().out
    assert rc == 0
    doc = json.loads(out)
    assert {"n_dof", "n_boundary", "n_modes", "fixed_interface_frequencies_hz", "frequencies_hz"} <= set(doc)
    assert (doc["n_dof"], doc["n_boundary"], doc["n_modes"]) == (12, 2, 10)
    f = np.array(doc["frequencies_hz"])
    assert f[0] < 1e-6 and np.all(np.diff(f) >= 0)          # rigid-body mode first, ascending
    # all interior modes kept: the reduced model is exact
    np.testing.assert_allclose(f[1:], free_frequencies_hz(K.toarray(), M.toarray())[1:], rtol=1e-9)
    assert np.load(tmp_path / "red.npz")["K"].shape == (12, 12)


def _bad(tmp_path, capsys, args):
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    return err


def test_reduce_bad_input(tmp_path, capsys):
    K, M = chain()
    np.save(tmp_path / "k.npy", K.toarray())
    np.save(tmp_path / "m.npy", M.toarray())
    np.save(tmp_path / "k5.npy", np.eye(5))
    (tmp_path / "b.txt").write_text("0 12\n")
    (tmp_path / "rep.txt").write_text("0 0\n")
    (tmp_path / "ok.txt").write_text("0\n")
    base = ["reduce", "--mass", str(tmp_path / "m.npy"), "--modes", "3"]
    assert "out of range" in _bad(tmp_path, capsys, base + ["--stiffness", str(tmp_path / "k.npy"), "--boundary", str(tmp_path / "b.txt")])
    assert "repeated" in _bad(tmp_path, capsys, base + ["--stiffness", str(tmp_path / "k.npy"), "--boundary", str(tmp_path / "rep.txt")])
    assert "--stiffness" in _bad(tmp_path, capsys, base + ["--stiffness", str(tmp_path / "k5.npy"), "--boundary", str(tmp_path / "ok.txt")])
    assert "not found" in _bad(tmp_path, capsys, base + ["--stiffness", str(tmp_path / "nope.mtx"), "--boundary", str(tmp_path / "ok.txt")])
    assert "--modes" in _bad(tmp_path, capsys, ["reduce", "--mass", str(tmp_path / "m.npy"), "--modes", "30",
                                                 "--stiffness", str(tmp_path / "k.npy"), "--boundary", str(tmp_path / "ok.txt")])
    assert not list(tmp_path.glob("*.npz"))


def test_modes_json_and_figure(tmp_path, capsys):
    sc = tmp_path / "s.toml"
    sc.write_text('name = "t"\nextends = "hst-1990"\n[structure]\nmax_flexible_modes = 8\n')
    rc = main(["modes", str(sc), "--json", "--out", str(tmp_path / "o")])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0 and len(doc["modes"]) == 14
    assert set(doc["modes"][6]) == {"frequency_hz", "damping_ratio", "label"}
    assert (tmp_path / "o" / "mode_shapes.png").stat().st_size > 1000


def test_modes_bad_scenario(tmp_path, capsys):
    sc = tmp_path / "s.toml"
    sc.write_text('[structure]\nboom_wall = "3 s"\n')
    assert "boom_wall" in _bad(tmp_path, capsys, ["modes", str(sc), "--json"])


def test_unknown_matrix_format(tmp_path, capsys):
    (tmp_path / "k.csv").write_text("1,0\n0,1\n")
    (tmp_path / "b.txt").write_text("0\n")
    err = _bad(tmp_path, capsys, ["reduce", "--mass", str(tmp_path / "k.csv"), "--stiffness", str(tmp_path / "k.csv"),
                                  "--boundary", str(tmp_path / "b.txt"), "--modes", "1"])
    assert "unknown format" in err


def test_modes_out_naming_a_file_exits_2_and_leaves_it(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("keep")
    rc = main(["modes", "hst-1990", "--out", str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and "--out" in err and "Traceback" not in err and f.read_text() == "keep"
