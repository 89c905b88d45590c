"""Scenario configuration: TOML -> frozen validated dataclasses (jitterlab.config)."""

import dataclasses
import importlib
import math
import textwrap

import pytest

from jitterlab.config import (
    SECTIONS,
    Scenario,
    apply_overrides,
    builtin_scenarios,
    load_scenario,
    param,
    parse_section,
)
from jitterlab.errors import InputError


def write(tmp_path, text, name="user.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


@dataclasses.dataclass(frozen=True)
class _Inner:
    k: float = param(1.0, unit="W/(m*K)", gt=0)


@dataclasses.dataclass(frozen=True)
class _Outer:
    length: float = param(unit="m", gt=0.0)
    count: int = param(3, ge=1)
    mode: str = param("a", choices=("a", "b"))
    flag: bool = param(False)
    radii: tuple[float, ...] = param((1.0,), unit="m", ge=0)
    inner: _Inner = param(_Inner())
    named: dict[str, _Inner] = param(None)
    items: tuple[_Inner, ...] = param(())


def test_parse_section_converts_every_kind_of_field():
    out = parse_section(
        _Outer,
        {"length": "2 ft", "count": 5, "mode": "b", "flag": True, "radii": ["1 mm", 2],
         "inner": {"k": "1 Btu/(h*ft*degF)"}, "named": {"x": {"k": 2.0}}, "items": [{"k": 3.0}]},
        "t.toml: [s]",
    )
    assert out.length == pytest.approx(0.6096)
    assert out.count == 5 and out.mode == "b" and out.flag is True
    assert out.radii == pytest.approx((1e-3, 2.0))
    assert out.inner.k == pytest.approx(1.730735, rel=1e-6)  # 1 Btu/(h ft F) = 1.730735 W/(m K)
    assert out.named["x"].k == 2.0 and out.items[0].k == 3.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        out.count = 1


@pytest.mark.parametrize(
    ("table", "fragment"),
    [
        ({}, "length: required key is missing"),
        ({"length": 1.0, "colour": 1}, "unknown key 'colour'"),
        ({"length": "1 s"}, "length: expected a length"),
        ({"length": -1.0}, "length: expected a value > 0"),
        ({"length": 1.0, "count": 0}, "count: expected a value >= 1"),
        ({"length": 1.0, "count": 2.5}, "count: expected an integer"),
        ({"length": 1.0, "mode": "c"}, "mode: expected one of 'a', 'b'"),
        ({"length": 1.0, "flag": "yes"}, "flag: expected true or false"),
        ({"length": 1.0, "radii": ["-1 m"]}, "radii: expected a value >= 0"),
        ({"length": 1.0, "inner": {"k": -1}}, "inner k: expected a value > 0"),
        ({"length": 1.0, "named": {"x": {"q": 1}}}, "named.x: unknown key 'q'"),
    ],
)
def test_parse_section_errors_name_the_key(table, fragment):
    with pytest.raises(InputError) as exc:
        parse_section(_Outer, table, "t.toml: [s]")
    assert str(exc.value).startswith("t.toml: [s]")
    assert fragment in str(exc.value)


def test_builtin_hst_1990_in_si():
    sc = load_scenario("hst-1990")
    assert isinstance(sc, Scenario)
    assert sc.name == "hst-1990" and sc.source == "builtin:hst-1990"
    assert sc.orbit.altitude == pytest.approx(330 * 1852.0)
    assert sc.orbit.beta == 0.0
    assert sc.orbit.inclination == pytest.approx(math.radians(28.5))


@pytest.mark.parametrize("name", sorted(builtin_scenarios()))
def test_every_builtin_scenario_validates(name):
    sc = load_scenario(name)
    assert sc.orbit is not None
    assert builtin_scenarios()[name], "each built-in scenario has a one-line description"


def test_user_toml_extends_a_builtin(tmp_path):
    p = write(tmp_path, """
        name = "mine"
        extends = "hst-1990"
        [orbit]
        beta = "20 deg"
    """)
    sc = load_scenario(p)
    assert sc.name == "mine" and sc.source == str(p)
    assert sc.orbit.beta == pytest.approx(math.radians(20))
    assert sc.orbit.altitude == pytest.approx(330 * 1852.0)  # inherited


def test_user_toml_extends_a_relative_path(tmp_path):
    write(tmp_path, '[orbit]\naltitude = "500 km"\nbeta = 0\n', name="base.toml")
    p = write(tmp_path, 'extends = "base.toml"\n[orbit]\nbeta = "10 deg"\n')
    sc = load_scenario(p)
    assert sc.orbit.altitude == 500e3 and sc.orbit.beta == pytest.approx(math.radians(10))


def test_overrides_apply_before_validation():
    sc = load_scenario("hst-1990", overrides={"orbit.beta": "30 deg"})
    assert sc.orbit.beta == pytest.approx(math.radians(30))
    with pytest.raises(InputError, match="unknown key 'betta'"):
        load_scenario("hst-1990", overrides={"orbit.betta": 0.1})
    assert apply_overrides({"a": {"b": 1}}, {"a.c.d": 2}) == {"a": {"b": 1, "c": {"d": 2}}}


@pytest.mark.parametrize(
    ("body", "fragment"),
    [
        ('[orbit]\naltitude = "611 km"\nbeta = 0\ncolour = "red"\n', "[orbit]: unknown key 'colour'"),
        ('[orbit]\naltitude = "96 min"\nbeta = 0\n', "[orbit] altitude: expected a length"),
        ('[orbit]\naltitude = "-5 km"\nbeta = 0\n', "[orbit] altitude: expected a value > 0"),
        ('[orbit]\naltitude = "611 km"\nbeta = "95 deg"\n', "[orbit] beta: expected a value <= 1.5708"),
        ('[orbit]\naltitude = "611 km"\n', "beta: give beta, or both epoch and raan"),
        ('[orbitt]\naltitude = 1\n', "unknown key or table 'orbitt'"),
        ('[orbit\n', "not valid TOML"),
        ('extends = "no-such-scenario"\n', "unknown scenario 'no-such-scenario'"),
        ('[orbit]\nbeta = 0\nepoch = "yesterday"\nraan = 0\n', "epoch: expected an ISO-8601"),
    ],
)
def test_bad_user_toml_names_file_table_and_key(tmp_path, body, fragment):
    p = write(tmp_path, body)
    with pytest.raises(InputError) as exc:
        load_scenario(p)
    assert str(p) in str(exc.value)
    assert fragment in str(exc.value)


def test_extends_cycle_is_refused(tmp_path):
    write(tmp_path, 'extends = "b.toml"\n', name="a.toml")
    write(tmp_path, 'extends = "a.toml"\n', name="b.toml")
    with pytest.raises(InputError, match="cycle"):
        load_scenario(tmp_path / "a.toml")


def test_unknown_scenario_lists_the_builtins():
    with pytest.raises(InputError) as exc:
        load_scenario("hst-2099")
    assert "hst-1990" in str(exc.value) and "hst-1993" in str(exc.value)


def test_beta_from_epoch_and_raan(tmp_path):
    p = write(tmp_path, '[orbit]\nepoch = "2000-03-20T07:35:00Z"\nraan = "90 deg"\ninclination = "28.5 deg"\n')
    from jitterlab.orbit import orbit_geometry

    g = orbit_geometry(load_scenario(p).orbit)
    assert math.degrees(g.beta) == pytest.approx(28.5, abs=0.02)  # low-precision ephemeris, ~0.01 deg


def _section_classes():
    out = []
    for name, target in SECTIONS.items():
        mod, cls = target.split(":")
        try:
            out.append((name, getattr(importlib.import_module(mod), cls)))
        except ModuleNotFoundError:
            continue
    return out


def _walk_fields(cls, seen=None):
    seen = set() if seen is None else seen
    if cls in seen:
        return
    seen.add(cls)
    import typing

    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        yield cls, f
        for tp in (hints[f.name], *typing.get_args(hints[f.name])):
            for sub in (tp, *typing.get_args(tp)):
                if dataclasses.is_dataclass(sub):
                    yield from _walk_fields(sub, seen)


@pytest.mark.parametrize(("name", "cls"), _section_classes(), ids=[n for n, _ in _section_classes()])
def test_section_parameters_are_documented_and_estimates_sourced(name, cls):
    """API police: every scenario parameter says what it is, and every estimate says why."""
    for owner, f in _walk_fields(cls):
        if not f.init:
            continue
        meta = f.metadata
        assert meta.get("doc"), f"[{name}] {owner.__name__}.{f.name}: param(doc=...) is empty"
        if meta.get("estimate"):
            assert meta.get("source"), f"[{name}] {owner.__name__}.{f.name}: an estimate needs source= reasoning"
