"""Speed-ups of the chain that must not change what it computes: light scenario loading, the
CLI's BLAS/OpenMP thread limit, and the on-disk stage cache."""

from __future__ import annotations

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
