"""Catalog format of the diagnosis: the built-in HST catalog and validation of user catalogs."""

from __future__ import annotations

import pytest

from jitterlab.diagnose.catalog import builtin_catalogs, load_catalog
from jitterlab.errors import InputError

MINIMAL = """
name = "mine"
[sources.wheel]
name = "Wheel"
bands = [{ center_hz = 0.35, tolerance_hz = 0.02 }]
"""


def test_hst_catalog_holds_every_candidate_of_the_paper():
    # Foster et al. 1995, "Determination of Disturbance Source": nine candidate mechanisms.
    cat = load_catalog("hst")
    assert set(cat.sources) == {
        "reaction_wheels", "data_recorders", "fine_guidance_sensors", "high_gain_antennas", "aperture_door",
        "magnetic_torquers", "ssm_thermal_creak", "pointing_control_system", "solar_arrays",
    }
    s = cat.sources
    assert any(b.center_hz == pytest.approx(0.35) for b in s["reaction_wheels"].bands)
    assert s["reaction_wheels"].level == "very-low"
    assert s["data_recorders"].bands[0].center_hz == pytest.approx(1.4)
    assert min(b.low_hz for b in s["fine_guidance_sensors"].bands) == pytest.approx(1.0)  # no output below 1 Hz
    assert [c.channel for c in s["fine_guidance_sensors"].conditions] == ["fgs_active"]
    hga = s["high_gain_antennas"]
    assert (hga.bands[0].low_hz, hga.bands[0].high_hz) == (pytest.approx(0.4), pytest.approx(1.0))
    kinds = {c.channel: (c.active_when, c.threshold) for c in hga.conditions}
    assert kinds["sun_v1"] == ("below", pytest.approx(-0.5))  # -V1 toward the Sun
    assert kinds["hga_gimbal"][0] == "moving"
    creak = s["ssm_thermal_creak"]
    assert creak.character == "broadband" and (creak.bands[0].low_hz, creak.bands[0].high_hz) == (50.0, 100.0)
    assert s["pointing_control_system"].controller
    arrays = s["solar_arrays"]
    assert any(b.low_hz <= 0.1 <= b.high_hz and b.low_hz <= 0.12 <= b.high_hz for b in arrays.bands)
    assert any(b.low_hz <= 0.6 <= b.high_hz and b.axes == ("V3",) for b in arrays.bands)
    assert arrays.beating and arrays.allows("terminator-locked") and arrays.orientation_channel == "array_angle"
    assert s["magnetic_torquers"].temporal == ("continuous",)
    assert not s["aperture_door"].allows("terminator-locked")
    assert cat.spacecraft.inertia_kgm2 == (36046.0, 86868.0, 93848.0)
    assert "hst" in builtin_catalogs()


def test_user_catalog_from_path(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text(MINIMAL)
    cat = load_catalog(str(p))
    assert cat.name == "mine"
    assert cat.sources["wheel"].bands[0].high_hz == pytest.approx(0.37)
    assert cat.sources["wheel"].temporal == ("any",)


@pytest.mark.parametrize(
    "text, needles",
    [
        (MINIMAL + "colour = 'red'\n", ["sources.wheel", "'colour'"]),
        ("bogus = 1\n" + MINIMAL, ["'bogus'", "allowed keys"]),
        (MINIMAL.replace("center_hz = 0.35, tolerance_hz = 0.02", "low_hz = 1.0, high_hz = 0.4"),
         ["sources.wheel", "bands[0]", "inverted band", "low_hz"]),
        (MINIMAL.replace("tolerance_hz = 0.02", "tolerance_hz = 0.5"), ["sources.wheel", "tolerance_hz"]),
        (MINIMAL.replace(", tolerance_hz = 0.02", ""), ["bands[0]", "tolerance_hz"]),
        (MINIMAL.replace("center_hz = 0.35, tolerance_hz = 0.02", "low_hz = 0.1, high_hz = 0.4, center_hz = 0.2"),
         ["bands[0]", "either low_hz/high_hz or center_hz"]),
        (MINIMAL.replace("{ center_hz = 0.35, tolerance_hz = 0.02 }",
                         "{ low_hz = 0.1, high_hz = 0.4 }, { low_hz = 0.3, high_hz = 0.5 }"),
         ["sources.wheel", "overlap"]),
        (MINIMAL.replace("tolerance_hz = 0.02 }", "tolerance_hz = 0.02, axes = ['V4'] }"), ["bands[0]", "'V4'"]),
        (MINIMAL.replace("tolerance_hz = 0.02 }", "tolerance_hz = 0.02, width = 1 }"), ["bands[0]", "'width'"]),
        (MINIMAL + "temporal = ['sometimes']\n", ["sources.wheel", "temporal", "'sometimes'"]),
        (MINIMAL + "character = 'pink'\n", ["sources.wheel", "character", "'pink'"]),
        (MINIMAL + "conditions = [{ channel = 'x', active_when = 'often' }]\n", ["conditions[0]", "active_when"]),
        (MINIMAL + "conditions = [{ channel = 'g', active_when = 'moving' }]\n", ["conditions[0]", "threshold"]),
        (MINIMAL.replace("0.35", "'0.35 m'"), ["center_hz"]),
        ('name = "empty"\n', ["sources"]),
        ("name = [", ["not valid TOML"]),
    ],
)
def test_bad_catalog_names_file_entry_and_key(tmp_path, text, needles):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(InputError) as err:
        load_catalog(str(p))
    msg = str(err.value)
    assert msg.startswith(str(p)), msg
    for needle in needles:
        assert needle in msg, msg


def test_unknown_catalog_name_lists_builtins():
    with pytest.raises(InputError, match=r"--catalog: unknown catalog 'nope'.*hst"):
        load_catalog("nope")


def test_cli_bad_catalog_exits_2_without_traceback(tmp_path, capsys):
    from jitterlab.cli import main

    p = tmp_path / "bad.toml"
    p.write_text(MINIMAL.replace("center_hz = 0.35, tolerance_hz = 0.02", "low_hz = 1.0, high_hz = 0.4"))
    tlm = tmp_path / "t.csv"
    tlm.write_text("t,v1,v2,v3\n" + "".join(f"{i},0,0,0\n" for i in range(40)))
    rc = main(["diagnose", str(tlm), "--catalog", str(p), "--json"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert "inverted band" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_every_catalog_field_is_documented():
    # API policing: a catalog key a user cannot look up is a defect
    import dataclasses

    from jitterlab.diagnose import catalog as c

    for cls in (c.Band, c.Condition, c.Spacecraft, c.AnalysisSettings, c.Source, c.Catalog):
        for f in dataclasses.fields(cls):
            if f.init and f.name != "origin":
                assert f.metadata.get("doc"), f"{cls.__name__}.{f.name} has no doc"


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5), st.text(max_size=6),
                    st.booleans(), st.lists(st.floats(-2, 2), max_size=3))
_band = st.dictionaries(st.sampled_from(["low_hz", "high_hz", "center_hz", "tolerance_hz", "axes", "label", "x"]),
                        _values, max_size=4)
_source = st.fixed_dictionaries(
    {"name": st.text(min_size=1, max_size=5)},
    optional={"bands": st.lists(_band, max_size=3), "temporal": st.lists(st.text(max_size=12), max_size=2),
              "character": _values, "torque_nm": _values, "beating": _values,
              "conditions": st.lists(st.dictionaries(st.sampled_from(["channel", "active_when", "threshold"]),
                                                     _values, max_size=3), max_size=2)})


@settings(max_examples=150, deadline=None)
@given(st.dictionaries(st.text(min_size=1, max_size=4), _source, min_size=1, max_size=3))
def test_any_malformed_catalog_gives_an_input_error_or_a_catalog(sources):
    # whatever a user writes, the loader answers with a Catalog or one InputError, never a crash
    from jitterlab.diagnose.catalog import Catalog, parse_catalog

    try:
        cat = parse_catalog({"name": "fuzz", "sources": sources}, "fuzz.toml")
    except InputError as exc:
        assert str(exc).startswith("fuzz.toml")
    else:
        assert isinstance(cat, Catalog)
        for src in cat.sources.values():
            for b in src.bands:
                assert b.low_hz < b.high_hz


def test_the_builtin_catalogs_load_without_building_pints_registry():
    """Their quantities ("0.01 lbf*inch", "0.1 N*m") convert through `jitterlab.simple_units`
    (pint's factors, equal to the bit): a diagnosis does not pay the registry's second."""
    import subprocess
    import sys

    code = ("import sys\nfrom jitterlab.diagnose import builtin_catalogs, load_catalog\n"
            "for name in builtin_catalogs():\n    load_catalog(name)\nprint('pint' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out.stderr
