"""results.nc: CF-1.10 groups per stage, UDUNITS units, an axis dimension, bounded size.

The CF check is the IOOS compliance-checker (cf:1.10) on the file and on each of its groups
(`conftest.cf_findings`), plus the rules it cannot see: every ``units`` parses with UDUNITS-2
(cf-units), groups are self-contained, the global attributes name the version and scenario.
The whole-run size limit (15 MB for hst-1990) is asserted in the slow whole-chain test of
tests/test_cli_run.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import xarray as xr

from jitterlab.chain import ChainResult, run_chain
from jitterlab.config import load_scenario
from jitterlab.netcdf import bitround32, cf_stage_dataset, write_results
from jitterlab.provenance import jitterlab_version, scenario_hash

AX = ("V1", "V2", "V3")


@dataclasses.dataclass(frozen=True)
class _Stage:
    dataset: xr.Dataset
    summary: dict = dataclasses.field(default_factory=dict)


def _control_ds():
    t = np.arange(0.0, 20.0, 0.025)
    f = np.geomspace(0.01, 10.0, 50)
    data = {f"attitude_{a}": ("time", 1e-8 * np.sin(t + i), {"units": "rad", "long_name": f"attitude about {a}"})
            for i, a in enumerate(AX)}
    data |= {f"torque_{a}": ("time", 1e-3 * np.cos(t), {"units": "N m"}) for a in AX}
    data["phase"] = ("time", np.where(t < 10, "day", "transition"), {"long_name": "orbital phase"})
    data["loop_gain_db"] = (("controller", "frequency", "axis"), np.full((2, f.size, 3), 20.0), {"units": "dB"})
    data["loop_phase_deg"] = (("controller", "frequency", "axis"), np.full((2, f.size, 3), -120.0), {"units": "deg"})
    data["load_to_los"] = (("controller", "frequency", "axis", "load_dof"), np.ones((2, f.size, 3, 2)),
                           {"units": "rad/N"})
    return xr.Dataset(data, coords={"time": ("time", t, {"units": "s"}), "frequency": ("frequency", f, {"units": "Hz"}),
                                    "controller": ["baseline", "phase3"], "axis": list(AX),
                                    "load_dof": ["a", "b"]}, attrs={"controller": "phase3", "dt_s": 0.025})


def _loads_ds():
    t = np.arange(0.0, 10.0, 0.1)
    return xr.Dataset({
        "force": (("time", "load_dof"), np.column_stack([t, 2 * t, 3 * t]), {"units": "N or N*m (see load_unit)"}),
        "mechanism_x": (("mechanism", "time"), np.vstack([t, -t]), {"units": "rad (drum) or m (compensator)"}),
        "tip_deflection": (("boom", "time"), -0.5 * 4.0 * np.vstack([t, t]), {"units": "m"}),
        "curvature": (("boom", "time"), np.vstack([t, t]), {"units": "1/m", "boom_length_m": 2.0}),
    }, coords={"time": ("time", t, {"units": "s"}), "load_dof": ["tip:V1", "tip:V2", "drum:M"],
               "load_unit": ("load_dof", ["N", "N", "N*m"]), "mechanism": ["+V2/drum", "+V2/fwd/compensator"],
               "boom": ["b1", "b2"]})


def test_per_axis_variables_become_an_axis_dimension_and_units_are_udunits():
    cf_units = pytest.importorskip("cf_units")
    ds = cf_stage_dataset("control", _control_ds())
    assert ds["attitude"].dims == ("time", "axis") and ds["axis"].values.tolist() == list(AX)
    np.testing.assert_allclose(ds["attitude"].sel(axis="V2"), _control_ds()["attitude_V2"], rtol=4e-6)
    assert "attitude_V1" not in ds and ds["torque"].attrs["units"] == "N m"
    # dB -> linear magnitude, deg -> degree
    assert "loop_gain_db" not in ds and np.allclose(ds["loop_gain"], 10.0) and ds["loop_gain"].attrs["units"] == "1"
    assert ds["loop_phase_deg"].attrs["units"] == "degree"
    # the flown controller's load responses only
    assert ds["load_to_los"].dims == ("frequency", "axis", "load_dof")
    # text labels -> CF flags
    ph = ds["phase"]
    assert ph.dtype == np.int8 and ph.attrs["flag_meanings"] == "day transition"
    assert ph.values[0] == 0 and ph.values[-1] == 1
    for v in ds.variables:
        if "units" in ds[v].attrs:
            cf_units.Unit(ds[v].attrs["units"])       # raises on a unit UDUNITS-2 cannot parse
        assert "long_name" in ds[v].attrs, v


def test_mixed_unit_variables_are_split_by_unit():
    ds = cf_stage_dataset("loads", _loads_ds())
    assert ds["force"].attrs["units"] == "N" and ds["force"]["force_dof"].values.tolist() == ["tip:V1", "tip:V2"]
    assert ds["moment"].attrs["units"] == "N m" and ds["moment"]["moment_dof"].values.tolist() == ["drum:M"]
    np.testing.assert_allclose(ds["moment"].values[:, 0], 3 * np.arange(0.0, 10.0, 0.1))
    assert ds["drum_angle"].attrs["units"] == "rad" and ds["compensator_position"].attrs["units"] == "m"
    assert "mechanism_x" not in ds and "curvature" not in ds        # derivable: stated on tip_deflection
    assert ds["tip_deflection"].attrs["boom_length_m"] == 2.0


def test_bitround_error_bound_and_zero_bits():
    x = np.random.default_rng(1).normal(size=100_000) * 10.0 ** np.random.default_rng(2).uniform(-12, 3, 100_000)
    y = bitround32(x, 17)
    x32 = x.astype(np.float32).astype(float)
    assert np.max(np.abs(y - x32) / np.abs(x32)) <= 2.0**-18 * (1 + 1e-7)
    assert np.all((y.view(np.uint32) & np.uint32(0x3F)) == 0)       # the 6 dropped bits are zero


@pytest.fixture(scope="module")
def small_run():
    sc = load_scenario("hst-1990")
    res = run_chain(sc, until="orbit")
    return dataclasses.replace(res, control=_Stage(_control_ds()), loads=_Stage(_loads_ds()))


def test_results_file_is_cf_conventional_with_one_group_per_stage(small_run, tmp_path, cf_check):
    path = write_results(small_run, tmp_path / "results.nc")
    with xr.open_datatree(path) as dt:
        assert dt.attrs["Conventions"] == "CF-1.10"
        assert dt.attrs["jitterlab_version"] == jitterlab_version() and jitterlab_version() in dt.attrs["history"]
        assert dt.attrs["scenario_hash"] == scenario_hash(small_run.scenario)
        assert set(dt.children) == {"orbit", "loads", "control"}
        assert dt["control"]["attitude"].dims == ("time", "axis")
        # groups are self-contained: every dimension a variable uses is defined in its own group
        for node in dt.subtree:
            ds = node.to_dataset(inherit=False)
            for v in ds.variables:
                assert set(ds[v].dims) <= set(ds.dims), (node.path, v)
        assert dt["orbit"]["f"].attrs["units"] == "1"
    assert cf_check(path) == {}


def test_the_cf_check_finds_what_it_should(tmp_path, cf_check):
    """The check is not vacuous: a group variable with a unit UDUNITS does not know is reported."""
    bad = xr.DataTree.from_dict({"/": xr.Dataset(attrs={"Conventions": "CF-1.10"}),
                                 "/g": xr.Dataset({"x": ("n", np.arange(3.0), {"units": "furlongs per week",
                                                                              "long_name": "x"})})})
    p = tmp_path / "bad.nc"
    bad.to_netcdf(p)
    found = cf_check(p)
    assert any(k.startswith("/g") for k in found), found


def test_chain_result_to_datatree_is_what_the_file_holds(small_run):
    dt = small_run.to_datatree()
    assert isinstance(small_run, ChainResult) and "control" in dt.children and dt.attrs["Conventions"] == "CF-1.10"


def test_load_to_los_is_kept_for_the_flown_controller_and_the_loaded_dofs_only():
    from jitterlab.netcdf import _control_reduce

    f = np.array([0.1, 0.2])
    ds = xr.Dataset({"load_to_los": (("controller", "frequency", "axis", "load_dof"), np.arange(2 * 2 * 3 * 3.0)
                                     .reshape(2, 2, 3, 3))},
                    coords={"controller": ["baseline", "phase1"], "frequency": f, "axis": ["V1", "V2", "V3"],
                            "load_dof": ["a:V1", "b:V1", "c:rot_V2"]}, attrs={"controller": "phase1"})
    out = _control_reduce(ds, {"a:V1", "c:rot_V2"})
    assert out["load_to_los"].dims == ("frequency", "axis", "load_dof")
    assert out["load_dof"].values.tolist() == ["a:V1", "c:rot_V2"]
    np.testing.assert_array_equal(out["load_to_los"].values, ds["load_to_los"].values[1][:, :, [0, 2]])
    assert "load DOFs the run's loads act on" in out["load_to_los"].attrs["comment"]
    # without the loads stage's DOF names every column stays
    assert _control_reduce(ds)["load_to_los"].sizes["load_dof"] == 3
