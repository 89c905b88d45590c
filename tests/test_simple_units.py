"""The registry-free unit conversion equals pint's, and leaves everything else to pint."""

import sys

import pytest

from jitterlab import simple_units, units
from jitterlab.config import builtin_scenarios, load_scenario
from jitterlab.errors import InputError


def _pint(text, unit):
    q = units._parse(text, "test")
    return float(q.to(units._registry().Unit(unit)).magnitude)


@pytest.mark.parametrize("name", sorted(simple_units.UNITS))
def test_each_table_unit_equals_pint(name):
    factor, dims = simple_units.UNITS[name]
    si = "*".join(f"{b}**{p:g}" for b, p in zip(("m", "kg", "s", "K"), dims) if p) or "rad"
    got = simple_units.convert(f"1.7 {name}", si)
    assert got == _pint(f"1.7 {name}", si)  # to the bit


def test_scenario_texts_equal_pint(monkeypatch):
    # every (text, unit) the built-in scenarios convert, through the fast path and through pint
    seen = []
    real = simple_units.convert

    def spy(text, unit):
        out = real(text, unit)
        seen.append((text, unit, out))
        return out

    monkeypatch.setattr(simple_units, "convert", spy)
    monkeypatch.setattr(units, "_CONVERTED", {})
    for name in builtin_scenarios():
        load_scenario(name)
    assert len(seen) > 100
    left = {text for text, _, out in seen if out is None}
    assert left == set()
    for text, unit, out in seen:
        if out is not None:
            assert out == _pint(text, unit), (text, unit)  # to the bit: a chain run is unchanged


@pytest.mark.parametrize("name", sorted(simple_units.COMPOUNDS))
def test_each_compound_equals_pint_for_any_value(name):
    import numpy as np

    _, dims = simple_units.COMPOUNDS[name]
    si = "*".join(f"{b}**{p:g}" for b, p in zip(("m", "kg", "s", "K"), dims) if p)
    values = [2.5, 1.0, 0.1, 1e-3, 7e5] + [float(v) for v in np.random.default_rng(0).uniform(0, 100, 300)]
    for v in values:
        text = f"{v!r} {name.replace('^', '**')}"
        assert simple_units.convert(text, si) == _pint(text, si), text  # to the bit


@pytest.mark.parametrize("text, unit", [
    ("20 degC", "K"),            # absolute temperature with an offset: pint
    ("3 furlong", "m"),          # not in the table
    ("1 m", "s"),                # dimension mismatch: pint words the error
    ("1 m/(s*(kg))", "m/s/kg"),  # nested parentheses
    ("2 m/s/s", "m/s**2"),       # two slashes
    ("0.01 lbf*ft", "N*m"),      # imperial units inside a compound that is not one of the whole compounds
    ("2 Btu/(h*ft**2)", "W/m**2"),  # not one of the whole compounds
])
def test_other_texts_are_left_to_pint(text, unit):
    assert simple_units.convert(text, unit) is None


def test_dimension_mismatch_still_reported_by_name():
    with pytest.raises(InputError, match="altitude.*length"):
        units.to_si("30 s", "m", "altitude")


def test_loading_a_scenario_needs_no_unit_registry():
    import subprocess

    code = ("import sys; from jitterlab.config import load_scenario; load_scenario('smallsat-550'); load_scenario('hst-1990'); "
            "print('pint' in sys.modules, 'scipy.signal' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
