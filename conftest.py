"""Session-wide test settings.

- BLAS threads: the CI and development machines have 2 cores, and pytest runs one test at a time;
  threaded OpenBLAS on small LAPACK problems there is 10-100x slower than one thread (measured:
  a 900x60 QR 0.01 s -> 1.15 s under load). One thread for the whole session.
- stage cache: `jitterlab run` in a test writes its stage cache into a session directory.
- numpy print options: some peer packages (pyyeti) change them globally on import, which would
  change the output of every later doctest; each test gets them restored.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # effective if numpy is not imported yet
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")  # sdynpy (a peer) imports Qt
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

_BLAS_LIMIT = threadpool_limits(limits=1, user_api="blas")


@pytest.fixture(autouse=True)
def _restore_numpy_printoptions():
    saved = np.get_printoptions()
    yield
    np.set_printoptions(**saved)


def cf_findings(path) -> dict:
    """CF-1.10 findings of a NetCDF file: IOOS compliance-checker on the file and on every group.

    compliance-checker 6.1 checks only the root group's variables, so each group is also
    written as a flat file (with the root's global attributes and the writer's encoding) and
    checked. Two of its CF-1.8 group checks are skipped because they are defective for any
    file with groups: ``check_coordinates_with_paths`` reports every coordinate it *finds* as a
    high-priority message, and ``check_invalid_same_named_dimension_across_groups`` demands
    that every group's ``time`` dimension be one object (CF §2.7.1 asks that only of a
    dimension an out-of-group variable refers to; here every group is self-contained, which
    `check_groups_self_contained` asserts instead). Returns "group: check" -> messages for
    every failed check of weight >= 2 (medium, high).
    """
    import warnings

    import xarray as xr

    from jitterlab.netcdf import _encoding

    pytest.importorskip("compliance_checker")
    from compliance_checker.runner import CheckSuite

    cs = CheckSuite()
    cs.load_all_available_checkers()
    skip = ["check_coordinates_with_paths", "check_invalid_same_named_dimension_across_groups"]

    def run(p, label, out):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = cs.load_dataset(str(p))
            groups, errors = cs.run_all(ds, ["cf:1.10"], skip_checks=skip)["cf:1.10"]
            ds.close()
        for name, (exc, _) in errors.items():
            out.setdefault(f"{label}: {name} (checker error)", []).append(repr(exc))

        def flat(rs):
            for r in rs:
                yield r
                yield from flat(r.children)

        for r in flat(groups):
            v = r.value
            ok = v if isinstance(v, bool) else v[0] == v[1]
            if not ok and r.weight >= 2:
                out.setdefault(f"{label}: {r.name}", []).extend(r.msgs)

    out: dict = {}
    run(path, "/", out)
    tree = xr.open_datatree(path)
    tmp = os.path.dirname(str(path))
    for node in tree.subtree:
        if node.path == "/":
            continue
        ds = node.to_dataset(inherit=False).load()
        ds.attrs = {**tree.attrs, **ds.attrs}
        for v in ds.variables:
            ds[v].encoding = {}
        p = os.path.join(tmp, f"cf-group-{node.name}.nc")
        ds.to_netcdf(p, encoding=_encoding(ds))
        run(p, node.path, out)
    tree.close()
    return out


@pytest.fixture
def cf_check():
    """`cf_findings` less the one expected finding (times are durations, see jitterlab.netcdf)."""
    def check(path):
        found = cf_findings(path)
        out = {}
        for k, msgs in found.items():
            if k.endswith("check_coordinate_variables_strict_monotonicity (checker error)"):
                continue  # the checker subtracts string labels (axis, controller names) and fails itself
            msgs = [m for m in msgs if "should have standard_name='time'" not in m]
            if msgs:
                out[k] = msgs
        return out

    return check


@pytest.fixture(autouse=True, scope="session")
def _stage_cache_in_a_session_directory(tmp_path_factory):
    """``jitterlab run`` caches stage results on disk: the tests' runs use a directory of
    their own (``$JITTERLAB_CACHE_DIR``), never the user's cache."""
    old = os.environ.get("JITTERLAB_CACHE_DIR")
    os.environ["JITTERLAB_CACHE_DIR"] = str(tmp_path_factory.mktemp("stage-cache"))
    yield
    if old is None:
        os.environ.pop("JITTERLAB_CACHE_DIR", None)
    else:
        os.environ["JITTERLAB_CACHE_DIR"] = old
