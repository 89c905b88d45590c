"""Notebook friendliness: short reprs, HTML reprs, stage results to pandas/xarray in one call."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from jitterlab.chain import run_chain
from jitterlab.config import load_scenario
from jitterlab.control import control_summary, reference_modal_model
from jitterlab.display import dataset_frame
from jitterlab.errors import InputError


@pytest.fixture(scope="module")
def orbit_run():
    return run_chain(load_scenario("hst-1990"), until="orbit")


def test_chain_result_repr_is_short_and_says_what_ran(orbit_run):
    text = repr(orbit_run)
    assert len(text) < 400 and "hst-1990" in text and "orbit" in text and "not run: thermal" in text
    page = orbit_run._repr_html_()
    assert page.startswith("<div>") and "<code>.orbit</code>" in page and "not run" in page


def test_stage_repr_html_and_conversions(orbit_run):
    st = orbit_run.orbit
    text = repr(st)
    assert text.startswith("OrbitStage(") and "period_s=5815" in text and "time=" in text and len(text) < 300
    assert "<table>" in st._repr_html_()
    assert st.to_xarray() is st.dataset
    df = st.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == ["f", "psi"] and df.index.name == "time"
    np.testing.assert_array_equal(df["f"].to_numpy(), st.dataset["f"].values)
    s = orbit_run.to_pandas()
    assert s["orbit.period_s"] == orbit_run.summary()["orbit"]["period_s"]
    assert isinstance(orbit_run.to_xarray(), xr.DataTree)


def test_control_result_repr_and_per_axis_columns():
    sc = load_scenario("hst-1990")
    res = control_summary(sc, {"structure": reference_modal_model(sc.control.reference_plant)})
    assert len(repr(res)) < 300 and repr(res).startswith("ControlResult(")
    df = res.to_pandas(dim="frequency")
    # a (controller, frequency, axis) variable has three dims: left out; select first
    assert "loop_gain_db_V1" not in df
    one = dataset_frame(res.to_xarray().sel(controller="baseline"), "frequency")
    assert {"loop_gain_db_V1", "loop_gain_db_V2", "sensitivity_db_V3"} <= set(one.columns)
    np.testing.assert_array_equal(one["sensitivity_db_V2"].to_numpy(),
                                  res.dataset["sensitivity_db"].sel(controller="baseline", axis="V2").values)
    with pytest.raises(InputError, match="dim"):
        res.to_pandas(dim="nope")
