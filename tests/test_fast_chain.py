"""Speed-ups of the chain that must not change what it computes: light scenario loading, the
CLI's BLAS/OpenMP thread limit, and the on-disk stage cache."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


def _fresh_python(code: str) -> str:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([p for p in sys.path if p])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return out.stdout.strip()


def test_loading_a_scenario_imports_no_stage_machinery():
    """Reading and validating every table of a scenario needs neither python-control (which
    pulls in matplotlib.pyplot), nor xarray, nor the numba kernels: a stage imports them when it
    runs."""
    heavy = ("control", "matplotlib", "xarray", "numba")
    loaded = _fresh_python(
        "import sys\n"
        "from jitterlab.config import load_scenario\n"
        "sc = load_scenario('hst-1990')\n"
        "assert sc.control is not None and sc.thermal is not None and sc.loads is not None\n"
        f"print(','.join(m for m in {heavy!r} if m in sys.modules))")
    assert loaded == ""


def test_lazy_package_attributes_are_the_submodules_objects():
    from jitterlab import control, structure
    from jitterlab.control import analysis, stage
    from jitterlab.structure import transient

    assert control.margins is analysis.margins and control.run_stage is stage.run_stage
    assert structure.modal_foh_response is transient.modal_foh_response
    assert "run_stage" in dir(control)
    with pytest.raises(AttributeError):
        control.no_such_name  # noqa: B018


def test_cli_limits_blas_threads_unless_the_user_chose_a_count(monkeypatch):
    from threadpoolctl import threadpool_info

    from jitterlab.cli import THREAD_VARIABLES, limited_threads

    import numpy  # noqa: F401  (a BLAS loaded before entry is limited through threadpoolctl)

    for v in THREAD_VARIABLES:
        monkeypatch.delenv(v, raising=False)
    before = {lib["filepath"]: lib["num_threads"] for lib in threadpool_info()}
    with limited_threads():
        assert all(os.environ[v] == "1" for v in THREAD_VARIABLES)
        assert all(lib["num_threads"] == 1 for lib in threadpool_info() if lib["filepath"] in before)
    assert not any(v in os.environ for v in THREAD_VARIABLES)
    assert {lib["filepath"]: lib["num_threads"] for lib in threadpool_info() if lib["filepath"] in before} == before
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    with limited_threads():
        assert os.environ["OPENBLAS_NUM_THREADS"] == "2" and "OMP_NUM_THREADS" not in os.environ


# --- the on-disk stage cache -----------------------------------------------------------------

#: One override per scenario table, each a valid value different from hst-1990's (the thermal,
#: loads and structure keys are grouped here so that they can follow a schema change).
CHANGE_ONE_INPUT = {
    "orbit": ("orbit.beta", "10 deg"),
    "thermal": ("thermal.worst_case", "seams_toward"),
    "loads": ("loads.transition_gradient", "25 K"),
    "structure": ("structure.max_frequency_hz", 4.0),
    "spacecraft": ("spacecraft.appendages.-V2.damping_ratio", 0.02),
    "attitude": ("attitude.sun_angle_from_v1", "80 deg"),
    "control": ("control.active", "phase3"),
    "pointing": ("pointing.window", "30 s"),
}

#: The stages each change must recompute: the stage reading the table and everything downstream
#: of it (the loads stage reads [structure] too: it builds the coupled model for its open-loop
#: responses). The orbit stage is never cached (it always runs).
RECOMPUTED = {
    "orbit": {"orbit", "thermal", "loads", "control", "pointing"},
    "thermal": {"orbit", "thermal", "loads", "control", "pointing"},
    "loads": {"orbit", "loads", "control", "pointing"},
    "structure": {"orbit", "loads", "structure", "control", "pointing"},
    # the spacecraft is read by every stage that derives from it
    "spacecraft": {"orbit", "thermal", "loads", "structure", "control", "pointing"},
    # the Sun direction places the orbit's attitude and the arrays' orientation
    "attitude": {"orbit", "thermal", "loads", "structure", "control", "pointing"},
    "control": {"orbit", "control", "pointing"},
    "pointing": {"orbit", "pointing"},
}


class _Recorded:
    """A stand-in stage result: a summary and a small dataset naming the inputs it saw."""

    def __init__(self, name, upstream):
        import numpy as np
        import xarray as xr

        self.summary = {"stage": name, "upstream": tuple(sorted(upstream))}
        self.dataset = xr.Dataset({"x": ("t", np.arange(3.0) + len(upstream))}, coords={"t": [0.0, 1.0, 2.0]})


def _recording_runners(calls):
    from jitterlab.chain import STAGES

    def make(name):
        def run(scenario, upstream):
            calls.append(name)
            return _Recorded(name, upstream)
        return run

    return {name: make(name) for name in STAGES}


@pytest.mark.parametrize("table", list(CHANGE_ONE_INPUT))
def test_changing_one_input_recomputes_exactly_the_downstream_stages(table, tmp_path):
    from jitterlab.cache import StageCache
    from jitterlab.chain import run_chain
    from jitterlab.config import apply_overrides, load_scenario, scenario_from_raw

    sc = load_scenario("hst-1990")
    cache = StageCache(tmp_path)
    calls: list = []
    run_chain(sc, runners=_recording_runners(calls), cache=cache)
    assert set(calls) == {"orbit", "thermal", "loads", "structure", "control", "pointing"}
    calls.clear()
    run_chain(sc, runners=_recording_runners(calls), cache=cache)
    assert calls == ["orbit"]  # same inputs: everything else read back
    path, value = CHANGE_ONE_INPUT[table]
    changed = scenario_from_raw(apply_overrides(sc.raw, {path: value}, where="test"), sc.source, sc.name)
    calls.clear()
    again = run_chain(changed, runners=_recording_runners(calls), cache=cache)
    assert set(calls) == RECOMPUTED[table]
    assert again.pointing.summary["stage"] == "pointing"


def test_an_absent_upstream_stage_is_part_of_the_key(tmp_path):
    """The loads stage without a thermal stage upstream (it then takes the paper's gradient) is
    another computation than with one: not read back from the run that had it."""
    from jitterlab.cache import StageCache
    from jitterlab.chain import run_chain
    from jitterlab.config import load_scenario

    sc = load_scenario("hst-1990")
    cache = StageCache(tmp_path)
    run_chain(sc, runners=_recording_runners([]), cache=cache)
    calls: list = []
    runners = _recording_runners(calls)
    del runners["thermal"]
    run_chain(sc, runners=runners, cache=cache)
    assert set(calls) == {"orbit", "loads", "control", "pointing"}


def test_stage_results_read_back_exactly(tmp_path):
    """Summaries (tuples, inf/nan, numpy scalars, nested mappings), datasets (dtypes incl.
    strings and complex, coordinates, attributes) and the structure's modal model come back
    equal and of the same types."""
    import types

    import numpy as np
    import xarray as xr

    from jitterlab.cache import StageCache
    from jitterlab.modal import ModalModel

    summary = {"a": 1, "b": (0.1, 2), "c": float("inf"), "d": float("nan"), "e": np.float64(3.5),
               "f": [{"g": None, "h": "text"}], "i": types.MappingProxyType({"j": True}), "k": np.arange(3)}
    ds = xr.Dataset({"x": (("time", "axis"), np.random.default_rng(0).normal(size=(5, 3)), {"units": "rad"}),
                     "phase": ("time", np.array(["day", "night", "day", "transition", "day"])),
                     "z": ("f", np.array([1 + 2j, 3 - 1j])), "n": ("time", np.arange(5, dtype=np.int32))},
                    coords={"time": ("time", np.linspace(0, 4, 5), {"units": "s"}), "axis": ["V1", "V2", "V3"],
                            "f": [0.1, 0.2], "w": ("time", np.ones(5))},
                    attrs={"period_s": 5815.2, "flag": True, "axis_B": (1.0, 0.0, 0.0), "arr": np.array([1.0, 2.0])})
    model = ModalModel(np.array([0.0, 0.5]), np.array([0.0, 0.01]), ("rigid", "mode"),
                       np.ones((6, 2)), ("a:V1",), np.array([[0.1, 0.2]]))

    class Result:
        pass

    res = Result()
    res.summary, res.dataset, res.model = summary, ds, model
    cache = StageCache(tmp_path)
    assert cache.store("structure", "k1", res) and cache.stored == ["structure"]
    back = cache.load("structure", "k1")
    xr.testing.assert_identical(back.dataset, ds)
    for v in ds.variables:
        assert back.dataset[v].dtype == ds[v].dtype
    assert back.dataset.attrs["flag"] is True and back.dataset.attrs["axis_B"] == (1.0, 0.0, 0.0)
    s = back.summary
    assert s["b"] == (0.1, 2) and s["c"] == float("inf") and np.isnan(s["d"])
    assert type(s["e"]) is np.float64 and isinstance(s["i"], types.MappingProxyType) and s["f"] == summary["f"]
    np.testing.assert_array_equal(s["k"], summary["k"])
    for name in ("frequencies_hz", "damping_ratio", "phi_cg", "phi_loads"):
        np.testing.assert_array_equal(getattr(back.model, name), getattr(model, name))
    assert back.model.labels == model.labels and back.model.load_dofs == model.load_dofs
    assert cache.load("structure", "another key") is None
    alone = cache.load("structure", "k1", summary_only=True)      # the summary alone, the same
    assert alone.dataset is None and alone.model is None and alone.key == "k1"
    assert alone.summary.keys() == s.keys() and np.isnan(alone.summary["d"])
    assert {k: v for k, v in alone.summary.items() if k not in ("d", "k")} == \
        {k: v for k, v in s.items() if k not in ("d", "k")}
    assert type(alone.summary["e"]) is np.float64 and isinstance(alone.summary["i"], types.MappingProxyType)
    np.testing.assert_array_equal(alone.summary["k"], summary["k"])


def test_unstorable_results_are_not_stored_and_damaged_entries_are_misses(tmp_path):
    import numpy as np
    import xarray as xr

    from jitterlab.cache import StageCache

    class Result:
        summary = {"a": 1}
        dataset = xr.Dataset({"o": ("n", np.array([{"x": 1}], dtype=object))})

    cache = StageCache(tmp_path)
    assert not cache.store("control", "k", Result())  # an object array needs pickle: refused
    assert not any(tmp_path.iterdir())

    class Fine:
        summary = {"a": 1}
        dataset = xr.Dataset({"x": ("n", np.arange(3.0))})

    assert cache.store("control", "k", Fine())
    entry = next(tmp_path.iterdir())
    (entry / "arrays.npz").write_bytes(b"not an npz")
    assert cache.load("control", "k") is None and not entry.exists()


def test_cache_directory_from_the_environment(monkeypatch, tmp_path):
    from jitterlab.cache import CACHE_DIR_ENV, StageCache, default_cache_dir

    monkeypatch.setenv(CACHE_DIR_ENV, str(tmp_path / "c"))
    assert default_cache_dir() == tmp_path / "c" and StageCache().root == tmp_path / "c"
    monkeypatch.delenv(CACHE_DIR_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "jitterlab" / "stages"


def test_the_cache_stays_within_its_size_bound(tmp_path):
    import numpy as np
    import xarray as xr

    from jitterlab.cache import StageCache

    class Big:
        summary = {}
        dataset = xr.Dataset({"x": ("n", np.zeros(200_000))})  # 1.6 MB

    cache = StageCache(tmp_path, max_mb=4.0)
    for k in range(5):
        assert cache.store("loads", f"k{k}", Big())
    size = sum(f.stat().st_size for f in tmp_path.rglob("*") if f.is_file())
    assert size <= 4 * 2**20
    assert cache.load("loads", "k4") is not None  # the newest entry is kept


@pytest.mark.slow
def test_a_run_read_from_the_cache_equals_the_computed_run(tmp_path):
    """The whole hst-1990 chain: the second run reads every cached stage back, and its summary
    and every time history equal the first run's exactly (the cache stores the values as they
    were computed, no conversion)."""
    import xarray as xr

    from jitterlab.cache import StageCache
    from jitterlab.chain import run_chain
    from jitterlab.config import load_scenario

    sc = load_scenario("hst-1990")
    first = run_chain(sc, cache=StageCache(tmp_path))
    cache = StageCache(tmp_path)
    second = run_chain(sc, cache=cache)
    assert cache.hits == ["thermal", "loads", "structure", "control", "pointing"]
    assert second.summary() == first.summary()
    xr.testing.assert_identical(second.dataset(), first.dataset())


@pytest.mark.slow
def test_a_run_from_the_cache_imports_no_stage_machinery(tmp_path):
    """Every stage read from the cache: the chain never imports the stage modules' machinery
    (python-control, numba), and the summary is the computed run's."""
    code = ("import json, sys; from jitterlab.chain import run_chain; from jitterlab.config import load_scenario; "
            "from jitterlab.cache import StageCache; c = StageCache(sys.argv[1]); "
            "r = run_chain(load_scenario('smallsat-550'), cache=c); "
            "print(json.dumps([c.hits, 'control' in sys.modules, 'numba' in sys.modules, r.summary()], default=str))")
    run = lambda: json.loads(subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,  # noqa: E731
                                            text=True, check=True).stdout)
    hits, _, _, first = run()
    assert hits == []
    hits, ctl, nb, second = run()
    assert hits == ["thermal", "loads", "structure", "control", "pointing"]
    assert (ctl, nb) == (False, False)
    assert second == first


@pytest.mark.parametrize("command, scenario, stage", [("thermal", "smallsat-550", "thermal"),
                                                     ("loads", "smallsat-550", "loads")])
def test_stage_commands_read_what_the_chain_stored(command, scenario, stage, tmp_path, monkeypatch, capsys):
    """A stage command gives the stage's result as `run` computes it: from the stage cache once an
    entry of the same inputs is there (the same JSON as computed), and --no-cache neither reads
    nor writes it."""
    from jitterlab.cache import CACHE_DIR_ENV
    from jitterlab.cli import main

    monkeypatch.setenv(CACHE_DIR_ENV, str(tmp_path / "c"))
    outs = []
    for extra in (["--no-cache"], [], []):
        assert main([command, scenario, "--json", *extra]) == 0
        cap = capsys.readouterr()
        outs.append((json.loads(cap.out), f"{stage}: from the stage cache" in cap.err))
        if extra:
            assert not (tmp_path / "c").exists()
    assert [hit for _, hit in outs] == [False, False, True]
    assert outs[0][0] == outs[1][0] == outs[2][0]
    entries = {p.name.split("-")[0] for p in (tmp_path / "c").iterdir()}
    assert stage in entries and entries <= {"thermal", "loads"}


@pytest.mark.slow
def test_a_stage_command_from_the_cache_loads_no_stage_machinery(tmp_path):
    """Once the chain stored its stages, `thermal`, `loads` and `control` (its analysis) answer
    from the cache without importing the stages' machinery (xarray, python-control, numba,
    scipy.signal, matplotlib), with the document computed before."""
    code = ("import contextlib, io, json, sys; from jitterlab.cli import main; out = io.StringIO()\n"
            "with contextlib.redirect_stdout(out): rc = main([sys.argv[1], 'smallsat-550', '--json'])\n"
            "print(json.dumps([rc, json.loads(out.getvalue()), sorted(m for m in ('xarray', 'control', 'numba', "
            "'scipy.signal', 'matplotlib') if m in sys.modules)]))")
    env = {**os.environ, "JITTERLAB_CACHE_DIR": str(tmp_path / "c")}

    def command(name):
        done = subprocess.run([sys.executable, "-c", code, name], capture_output=True, text=True, check=True, env=env)
        return json.loads(done.stdout.strip().splitlines()[-1])

    computed = {name: command(name) for name in ("thermal", "loads", "control")}
    # the analysis computed (no --out) needs python-control, not xarray nor the compiled loop
    assert not {"xarray", "numba"} & set(computed["control"][2])
    assert subprocess.run([sys.executable, "-m", "jitterlab", "-q", "run", "smallsat-550", "--out",
                           str(tmp_path / "r")], env=env, capture_output=True).returncode == 0
    for name, (rc, doc, _) in computed.items():
        assert command(name) == [rc, doc, []]


def test_control_answers_from_the_stage_run_stored(tmp_path, monkeypatch, capsys):
    """`control` is the analysis part of the control stage: once a run (here `control --simulate`)
    stored the stage, `control --json` gives the computed document from the cache, and
    `--simulate` the stored stage itself."""
    from jitterlab.cache import CACHE_DIR_ENV
    from jitterlab.cli import main

    monkeypatch.setenv(CACHE_DIR_ENV, str(tmp_path / "c"))

    def doc(*extra):
        assert main(["control", "smallsat-550", "--json", *extra]) == 0
        cap = capsys.readouterr()
        return json.loads(cap.out), "from the stage cache" in cap.err

    analysis, hit = doc()
    assert not hit and not (tmp_path / "c").exists()  # the analysis alone is not a stage entry
    flown, hit = doc("--simulate")
    assert not hit and "simulation" in flown
    assert doc() == (analysis, True)
    assert doc("--simulate") == (flown, True)
    assert doc("--no-cache") == (analysis, False)
    assert {k: v for k, v in flown.items() if k != "simulation"} == analysis


# --- diagnose: the telemetry file read once ----------------------------------------------------

def test_diagnose_reads_the_file_once_and_keeps_the_same_context_channels(tmp_path, monkeypatch):
    """`evidence_from_file` takes the context channels (the file's columns beyond the schema)
    from the frame the telemetry reader read: one read of the file, the same channels as
    reading the file again for them."""
    import numpy as np
    import pandas as pd

    from jitterlab.diagnose import evidence_from_file
    from jitterlab.diagnose.evidence import series_from_telemetry
    from jitterlab.telemetry.readers import read_telemetry_and_frame

    rng = np.random.default_rng(3)
    t = np.arange(0.0, 600.0, 0.5)
    df = pd.DataFrame({"t": t, "v1": 1e-7 * np.sin(2 * np.pi * 0.1 * t), "v2": 1e-8 * rng.standard_normal(t.size),
                       "v3": 1e-7 * np.cos(2 * np.pi * 0.6 * t), "array_angle_deg": 0.01 * t + 1 / 3})
    path = tmp_path / "tlm.csv"
    df.to_csv(path, index=False)
    tel, raw = read_telemetry_and_frame(path)
    once, _ = series_from_telemetry(tel, path, frame=raw)
    again, _ = series_from_telemetry(tel, path)
    assert set(once.context) == set(again.context) == {"array_angle_deg"}
    np.testing.assert_array_equal(once.context["array_angle_deg"], again.context["array_angle_deg"])

    reads = []
    real = pd.read_csv
    monkeypatch.setattr(pd, "read_csv", lambda *a, **k: reads.append(a[0]) or real(*a, **k))
    ev = evidence_from_file(path, identify_modes=False)
    assert len(reads) == 1 and ev is not None
