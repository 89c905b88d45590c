"""Orbit and illumination stage (jitterlab.orbit): geometry, shadow, fluxes, ephemeris."""

import math

import numpy as np
import pytest
from scipy import integrate, optimize

from jitterlab.constants import R_EARTH, SUN_ANGULAR_RADIUS
from jitterlab.errors import InputError
from jitterlab.orbit import (
    OrbitConfig,
    beta_angle_from_epoch,
    disk_visible_fraction,
    eclipse_times,
    orbit_geometry,
    sun_direction_eci,
    time_grid,
    view_factor_cylinder_sphere,
    view_factor_plate_sphere,
)


def _overlap_fraction_by_grid(d, R, r, n=1201):
    """Independent visible fraction: count grid points of the solar disk outside the Earth disk."""
    x = np.linspace(-r, r, n)
    X, Y = np.meshgrid(x, x)
    inside_sun = X**2 + Y**2 <= r * r
    outside_earth = (X + d) ** 2 + Y**2 > R * R  # Earth centre at (-d, 0), Sun centre at origin
    return np.count_nonzero(inside_sun & outside_earth) / np.count_nonzero(inside_sun)


@pytest.mark.parametrize("frac_through", [0.05, 0.25, 0.5, 0.75, 0.95])
def test_visible_fraction_equals_disk_overlap_area(frac_through):
    R, r = math.radians(65.86), SUN_ANGULAR_RADIUS
    d = (R - r) + frac_through * 2 * r
    f = float(disk_visible_fraction(d, R, r))
    # a 1201-point grid resolves the area fraction to ~1e-3 (boundary pixels ~ 4/n)
    assert f == pytest.approx(_overlap_fraction_by_grid(d, R, r), abs=3e-3)


def test_visible_fraction_hand_computed_straight_edge_limit():
    # For R >> r the Earth limb is a straight chord: with the Sun centre on the limb half the disk
    # shows; with the limb at r/2 beyond the Sun centre, the visible segment is
    # (acos(1/2) - (1/2) sqrt(3/4)) / pi = 0.19550 of the disk.
    R, r = 1.0, 1e-4
    assert float(disk_visible_fraction(R, R, r)) == pytest.approx(0.5, abs=1e-4)
    seg = (math.acos(0.5) - 0.5 * math.sqrt(0.75)) / math.pi
    assert float(disk_visible_fraction(R + 0.5 * r, R, r)) == pytest.approx(1 - seg, abs=1e-4)
    assert float(disk_visible_fraction(R - 0.5 * r, R, r)) == pytest.approx(seg, abs=1e-4)


def test_visible_fraction_is_monotone_through_both_penumbra_crossings():
    g = orbit_geometry(OrbitConfig(beta=math.radians(20)))
    e = g.eclipse
    t_in = np.linspace(e.penumbra_start - 1, e.umbra_start + 1, 2001)
    t_out = np.linspace(e.umbra_end - 1, e.penumbra_end + 1, 2001)
    f_in, f_out = g.visible_fraction(t_in), g.visible_fraction(t_out)
    assert np.all(np.diff(f_in) <= 1e-15) and f_in[0] == 1.0 and f_in[-1] == 0.0
    assert np.all(np.diff(f_out) >= -1e-15) and f_out[0] == 0.0 and f_out[-1] == 1.0
    # a smooth ramp, not a step: many intermediate values inside the crossing
    assert np.count_nonzero((f_in > 0.01) & (f_in < 0.99)) > 1000


def test_eclipse_disappears_at_the_geometric_limits():
    h = 611.16e3
    rho = math.asin(R_EARTH / (R_EARTH + h))
    a = SUN_ANGULAR_RADIUS
    just_below_umbra_limit = eclipse_times(h, rho - a - 1e-6)
    assert 0 < just_below_umbra_limit.umbra < 60.0  # shrinking to zero
    grazing = eclipse_times(h, rho - 0.5 * a)  # penumbra only: no umbra, centre-line shadow remains
    assert grazing.umbra == 0.0 and grazing.shadow > 0 and grazing.penumbra > 0
    assert eclipse_times(h, rho + 0.5 * a).shadow == 0.0  # beyond beta = rho: no centre-line eclipse
    none = eclipse_times(h, rho + a + 1e-6)
    assert none.umbra == none.shadow == none.penumbra == 0.0 and none.sunlit_fraction == 1.0
    # the centre-line shadow vanishes continuously at beta = rho
    assert eclipse_times(h, rho - 1e-7).shadow < 0.02 * eclipse_times(h, 0.0).shadow


def test_sunlit_fraction_is_the_mean_visible_fraction():
    g = orbit_geometry(OrbitConfig(beta=math.radians(35)))
    t = time_grid(g, 0.0, g.period, 5.0, 0.01)
    mean_f = integrate.trapezoid(g.visible_fraction(t), t) / g.period
    assert g.eclipse.sunlit_fraction == pytest.approx(mean_f, abs=1e-6)
    # and equals 1 - shadow/T to O(alpha^2)
    assert g.eclipse.sunlit_fraction == pytest.approx(1 - g.eclipse.shadow / g.period, abs=1e-4)


def test_eclipse_events_are_consistent():
    e = eclipse_times(611.16e3, 0.0)
    assert e.penumbra_start < e.umbra_start < e.period / 2 < e.umbra_end < e.penumbra_end < e.period
    assert e.umbra_start - e.penumbra_start == pytest.approx(e.penumbra)
    assert e.penumbra_end - e.umbra_end == pytest.approx(e.penumbra)
    assert e.umbra_end - e.umbra_start == pytest.approx(e.umbra)


@pytest.mark.parametrize(("alt", "beta"), [(-1.0, 0.0), (611e3, 1.6)])
def test_eclipse_times_bad_input(alt, beta):
    with pytest.raises(InputError):
        eclipse_times(alt, beta)


def _plate_sphere_by_quadrature(lam, rho, n=600):
    """Independent view factor: (1/pi) ∫ max(cos theta, 0) dOmega over the Earth's cone."""
    th = (np.arange(n) + 0.5) * rho / n
    ph = (np.arange(2 * n) + 0.5) * 2 * np.pi / (2 * n)
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    # directions around nadir (z); plate normal tilted by lam in the x-z plane
    dx, dy, dz = np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)
    cos_t = math.sin(lam) * dx + math.cos(lam) * dz
    dA = np.sin(TH) * (rho / n) * (2 * np.pi / (2 * n))
    return float(np.sum(np.maximum(cos_t, 0.0) * dA) / np.pi)


@pytest.mark.parametrize("alt_km", [400.0, 611.16, 2000.0])
@pytest.mark.parametrize("lam_deg", [0, 20, 45, 70, 90, 110, 130, 150])
def test_plate_sphere_view_factor_against_quadrature(alt_km, lam_deg):
    rho = math.asin(R_EARTH / (R_EARTH + alt_km * 1e3))
    lam = math.radians(lam_deg)
    # midpoint quadrature on a 600x1200 grid: ~1e-5 absolute, kinks at cos=0 included
    assert float(view_factor_plate_sphere(lam, rho)) == pytest.approx(_plate_sphere_by_quadrature(lam, rho), abs=2e-4)


def test_cylinder_view_factor_is_the_circumferential_mean():
    rho = math.asin(R_EARTH / (R_EARTH + 611.16e3))
    for axis_deg in (0.0, 30.0, 90.0):
        a = math.radians(axis_deg)

        def f(phi, a=a):
            return float(view_factor_plate_sphere(math.acos(math.sin(a) * math.cos(phi)), rho))

        ref = integrate.quad(f, 0, 2 * np.pi, limit=200, points=[np.pi / 2, np.pi, 3 * np.pi / 2])[0] / (2 * np.pi)
        assert view_factor_cylinder_sphere(a, rho) == pytest.approx(ref, abs=1e-5)


def test_plate_fluxes_limits():
    cfg = OrbitConfig(beta=0.0)
    g = orbit_geometry(cfg)
    e = g.eclipse
    t_noon, t_mid = 0.0, e.period / 2
    nadir_noon = g.nadir_B(t_noon)[0]
    direct, albedo, ir = g.plate_fluxes(np.vstack([g.sun_B, -g.sun_B, nadir_noon]), [t_noon, t_mid])
    assert direct[0, 0] == pytest.approx(cfg.solar_constant)  # sun-facing plate at noon
    assert direct[0, 1] == 0.0  # umbra
    assert direct[1, 0] == 0.0  # back side
    s2 = math.sin(g.rho) ** 2  # nadir-facing plate: F = (R/r)^2
    assert ir[2, 0] == pytest.approx(cfg.earth_ir * s2)
    assert albedo[2, 0] == pytest.approx(cfg.solar_constant * cfg.albedo * s2)  # sub-solar point at noon
    assert albedo[2, 1] == 0.0  # night side
    # at beta = 0 with the Sun along +V3 the Earth is seen in the orbit plane: sun and nadir
    # are antiparallel at noon
    assert float(nadir_noon @ g.sun_B) == pytest.approx(-1.0)


def test_time_grid_resolves_penumbra():
    g = orbit_geometry(OrbitConfig(beta=0.0))
    t = time_grid(g, 0.0, 2 * g.period, 30.0, 0.5)
    e = g.eclipse
    assert t[0] == 0.0 and t[-1] == pytest.approx(2 * g.period)
    assert np.all(np.diff(t) > 0)
    for k in range(2):
        for a, b in ((e.penumbra_start, e.umbra_start), (e.umbra_end, e.penumbra_end)):
            sel = (t >= a + k * g.period) & (t <= b + k * g.period)
            assert np.count_nonzero(sel) >= int(e.penumbra / 0.5)  # ~8.6 s at 0.5 s
    with pytest.raises(InputError):
        time_grid(g, 0.0, 10.0, -1.0)


def test_sun_direction_at_equinoxes_and_solstices():
    eps = math.radians(23.439)
    # 2000 March equinox 07:35 UTC, June solstice 01:48 UTC, December solstice 13:37 UTC
    # (US Naval Observatory). Ephemeris error ~0.01 deg ~ 2e-4 rad.
    assert sun_direction_eci("2000-03-20T07:35:00Z") == pytest.approx([1, 0, 0], abs=3e-4)
    assert sun_direction_eci("2000-06-21T01:48:00Z") == pytest.approx([0, math.cos(eps), math.sin(eps)], abs=3e-4)
    assert sun_direction_eci("2000-12-21T13:37:00Z") == pytest.approx([0, -math.cos(eps), -math.sin(eps)], abs=3e-4)


def test_beta_from_epoch_solstice_case():
    # June solstice, RAAN 0: beta = asin(sin(eps - i)) = eps - i
    b = beta_angle_from_epoch("2000-06-21T01:48:00Z", math.radians(28.5), 0.0)
    assert math.degrees(b) == pytest.approx(23.439 - 28.5, abs=0.02)


def test_orbit_config_needs_beta_or_epoch():
    with pytest.raises(InputError, match="beta"):
        OrbitConfig()


def test_penumbra_numerically_from_visible_fraction():
    """Independent path: crossing times from f(t) root-finding agree with the u(psi) formula."""
    g = orbit_geometry(OrbitConfig(altitude=611.16e3, beta=math.radians(40)))
    e = g.eclipse
    f = g.visible_fraction
    t_first_dim = optimize.brentq(lambda t: f(t) - (1 - 1e-9), e.penumbra_start - 5, e.penumbra_start + e.penumbra / 2)
    t_dark = optimize.brentq(lambda t: f(t) - 1e-9, e.penumbra_start + e.penumbra / 2, e.umbra_start + 5)
    # f departs from 1 and reaches 0 like (dt)^1.5 near the contacts; 1e-9 thresholds move the
    # roots by < 1e-3 s
    assert t_dark - t_first_dim == pytest.approx(e.penumbra, abs=2e-3)
