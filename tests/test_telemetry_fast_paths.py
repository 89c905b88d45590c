"""Fast paths of the telemetry stage equal the general code they stand in for."""

import numpy as np
import pytest

from jitterlab.telemetry import modal_id
from jitterlab.telemetry.readers import _RATE_UNITS, rate_unit_factor


@pytest.mark.parametrize("unit", sorted(_RATE_UNITS))
def test_rate_unit_fast_path_equals_pint(unit):
    # the table is exact: pint's conversion of the same text agrees to round-off
    from jitterlab import units

    pint_value = float(units._parse(f"1 {unit}", "unit").to(units._registry().Unit("rad/s")).magnitude)
    assert rate_unit_factor(unit) == pint_value  # to the bit
    assert rate_unit_factor(unit.replace("/", " / ")) == rate_unit_factor(unit)


def test_other_rate_units_still_go_through_pint():
    assert rate_unit_factor("deg/min") == pytest.approx(np.pi / 180 / 60, rel=1e-15)
    with pytest.raises(Exception, match="--rate-unit"):
        rate_unit_factor("m/s")


def _era_two_products(y, dt, orders, p):
    """ERA with H0 H0ᵀ and H1 H0ᵀ as two separate products (the textbook form), wide branch."""
    m, n = y.shape
    q = n - p - 1
    idx = np.arange(p)[:, None] + np.arange(q)[None, :]
    h0 = y[:, idx].transpose(1, 0, 2).reshape(p * m, q)
    h1 = y[:, idx + 1].transpose(1, 0, 2).reshape(p * m, q)
    ev, u = np.linalg.eigh(h0 @ h0.T)
    o = np.argsort(ev)[::-1]
    s, u = np.sqrt(np.clip(ev[o], 0, None)), u[:, o]
    pm = u.T @ (h1 @ h0.T) @ u
    out = []
    for r in orders:
        sr = s[:r]
        a = pm[:r, :r] / np.sqrt(sr)[:, None] / (sr ** 1.5)[None, :]
        lam = np.log(np.linalg.eigvals(a).astype(complex)) / dt
        lam = lam[lam.imag > 0]
        out.append(np.sort(np.abs(lam) / (2 * np.pi)))
    return out


def test_era_single_gram_product_equals_two_products():
    dt = 0.1
    t = np.arange(0, 400, dt)
    rng = np.random.default_rng(0)
    y = np.vstack([np.exp(-0.002 * t) * np.cos(2 * np.pi * 0.1 * t + ph) + 0.5 * np.exp(-0.01 * t)
                   * np.cos(2 * np.pi * 0.6 * t + 2 * ph) for ph in (0.0, 0.7, 1.9)])
    y = y + 1e-4 * rng.standard_normal(y.shape)
    p = 150
    ref = _era_two_products(y, dt, [4, 8], p)
    got = modal_id.era_poles(y, dt, orders=[4, 8], n_rows=p, zeta_max=1.0, contribution_min=0.0)
    for r, g in zip(ref, got):
        f_ref = r[(r >= 0) & (r <= 0.95 / (2 * dt))]
        assert g.frequency_hz.size == f_ref.size
        # the physical poles (the noise poles of an over-sized model, damping ~0.6 here, move
        # with the summation order at 1e-5: the stabilisation diagram and zeta_max drop them)
        # are the same realisation up to the summation order of the products: 1e-10 relative
        phys = g.damping_ratio < 0.2
        assert phys.sum() == 2
        assert np.allclose(g.frequency_hz[phys], f_ref[phys], rtol=1e-10)
    assert np.allclose(got[0].frequency_hz, [0.1, 0.6], rtol=1e-4)


def test_csv_read_as_numbers_equals_the_text_path(tmp_path):
    """The direct numeric CSV read gives the same columns and the same floats, bit for bit, as
    the text path it short-cuts (strip + `pd.to_numeric`), for 17- and 10-digit values."""
    import pandas as pd

    from jitterlab.telemetry import readers

    rng = np.random.default_rng(4)
    n = 5000
    cols = {"t": np.arange(n) * 0.1, "v1": rng.standard_normal(n) * 1e-7,
            "v2": rng.standard_normal(n) * 3e-9, "v3": np.exp(rng.uniform(-40, 5, n)), "sun": rng.integers(0, 2, n)}
    for digits in ("%.17g", "%.10g"):
        path = tmp_path / f"tel{digits[2:4]}.csv"
        pd.DataFrame(cols).to_csv(path, index=False, float_format=digits)
        fast = readers._read_csv_numbers(path)
        text = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True, comment="#")
        assert list(fast.columns) == list(text.columns)
        for c in text.columns:
            ref = readers._numeric(text[c], c, str(path), 2)
            assert np.array_equal(readers._numeric(fast[c], c, str(path), 2), ref), (digits, c)


def test_csv_with_text_or_missing_fields_takes_the_text_path(tmp_path):
    from jitterlab.telemetry import readers

    bad = tmp_path / "bad.csv"
    bad.write_text("t,v1,v2,v3\n0,1e-9,2e-9,3e-9\n0.1,oops,2e-9,3e-9\n")
    assert readers._read_csv_numbers(bad) is None
    with pytest.raises(Exception, match="row 3, column 'v1'"):
        readers.read_telemetry(bad)
    gap = tmp_path / "gap.csv"
    gap.write_text("t,v1,v2,v3\n0,1e-9,2e-9,3e-9\n0.1,,2e-9,3e-9\n")
    assert readers._read_csv_numbers(gap) is None
