"""Unit conversion at the config boundary (jitterlab.units)."""

import math

import numpy as np
import pytest

from jitterlab.errors import InputError
from jitterlab.units import dimension_name, to_si, to_si_array


@pytest.mark.parametrize(
    ("text", "unit", "expected"),
    [
        ("330 nmi", "m", 330 * 1852.0),  # the international nautical mile is exactly 1852 m
        ("0.074 psi", "Pa", 0.074 * 6894.757293168),  # 1 psi = 6894.757293168 Pa (exact via lbf, in)
        ("2.5 Btu/(h*ft**2*degF)", "W/(m**2*K)", 2.5 * 5.678263337),  # IT Btu; per degree of difference
        ("20 degC", "K", 293.15),  # a bare degC is an absolute temperature
        ("0.007 arcsec", "rad", 0.007 * math.pi / 648000.0),
        ("15.3 W/(m*K)", "W/(m*K)", 15.3),
        ("1 lbf*in", "N*m", 0.1129848290276167),
    ],
)
def test_to_si_converts_known_units(text, unit, expected):
    # 1e-6: the Btu has several definitions (IT 1055.05585 J, ISO 1055.056 J: 1.4e-7 apart);
    # the others are exact in pint and agree to round-off
    assert to_si(text, unit, "x") == pytest.approx(expected, rel=1e-6)


def test_plain_number_is_si():
    assert to_si(611e3, "m", "altitude") == 611e3
    assert to_si(3, "m", "altitude") == 3.0


def test_wrong_dimension_names_the_key_and_the_dimension():
    with pytest.raises(InputError) as exc:
        to_si("3 s", "m", "my.toml: [orbit] altitude")
    msg = str(exc.value)
    assert "my.toml: [orbit] altitude" in msg and "length" in msg and "time" in msg


@pytest.mark.parametrize("bad", ["three meters", "1 parsecs_per_banana", "", True, None, [1.0]])
def test_unreadable_values_are_input_errors(bad):
    with pytest.raises(InputError, match="alt"):
        to_si(bad, "m", "alt")


def test_non_finite_refused():
    with pytest.raises(InputError, match="finite"):
        to_si(float("nan"), "m", "alt")


def test_to_si_array_mixes_numbers_and_strings():
    np.testing.assert_allclose(to_si_array(["1 km", 2.0, "30 cm"], "m", "x"), [1000.0, 2.0, 0.3])
    with pytest.raises(InputError, match=r"x\[1\]"):
        to_si_array(["1 km", "2 s"], "m", "x")
    with pytest.raises(InputError, match="list"):
        to_si_array("1 km", "m", "x")


def test_dimension_names():
    assert dimension_name("m") == "length"
    assert dimension_name("Pa") == "pressure"
