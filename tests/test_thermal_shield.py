"""The finite boom shield: end view factors against closed forms, and its limits."""

import dataclasses
import math

import numpy as np
import pytest

from jitterlab.orbit import OrbitConfig, orbit_geometry
from jitterlab.thermal.bistem import build_boom, shield_end_view_factors
from jitterlab.thermal.config import ShieldConfig, ThermalConfig
from jitterlab.thermal.network import steady_state
from jitterlab.thermal.viewfactors import annulus_end_view_factors, annulus_wall_view_factors

GEOM = orbit_geometry(OrbitConfig(beta=0.0))
# 2¹⁸ quasi-random rays: the counted fractions are good to ~1e-4 (checked against the closed
# forms below); 2e-3 leaves room for the derived quantities' amplification by A_e / A_wall
TOL = 2e-3


def _disc_to_disc(a, c):
    """Two coaxial equal discs of radius a, c apart (Howell catalogue C-41)."""
    X = 2.0 + (c / a) ** 2
    return 0.5 * (X - math.sqrt(X * X - 4.0))


def _concentric(r1, r2, length):
    """Finite concentric cylinders (Howell catalogue C-91/C-92): F₂→₁ outer face to inner
    cylinder and F₂→₂ outer face to itself."""
    R, L = r2 / r1, length / r1
    A, B = L * L + R * R - 1.0, L * L - R * R + 1.0
    F21 = 1.0 / R - 1.0 / (math.pi * R) * (
        math.acos(B / A) - 1.0 / (2.0 * L) * (math.sqrt((A + 2.0) ** 2 - (2.0 * R) ** 2) * math.acos(B / (R * A))
                                               + B * math.asin(1.0 / R) - math.pi * A / 2.0))
    q = math.sqrt(4.0 * R * R + L * L) / L
    F22 = (1.0 - 1.0 / R + 2.0 / (math.pi * R) * math.atan(2.0 * math.sqrt(R * R - 1.0) / L)
           - L / (2.0 * math.pi * R) * (q * math.asin((4.0 * (R * R - 1.0) + L * L / (R * R) * (R * R - 2.0))
                                                      / (L * L + 4.0 * (R * R - 1.0)))
                                        - math.asin((R * R - 2.0) / (R * R)) + math.pi / 2.0 * (q - 1.0)))
    return F21, F22


@pytest.mark.parametrize("c", [0.3, 1.0, 4.0])
def test_disc_end_of_a_cylinder_sees_the_other_end_as_the_closed_form(c):
    v = annulus_end_view_factors(0.0, 1.0, c)
    assert v["inner"] == 0.0
    assert v["end"] == pytest.approx(_disc_to_disc(1.0, c), abs=TOL)
    assert v["end"] + v["outer"] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("r1,r2,length", [(1.0, 2.0, 1.0), (1.0, 2.0, 5.0), (0.011, 0.025, 0.2)])
def test_annulus_end_factors_reproduce_the_concentric_cylinders(r1, r2, length):
    # by reciprocity from the two open ends: F₂→₁ = (r1/r2)(1 − 2A_e F_e→1/A_1) and
    # F₂→₂ = 1 − F₂→₁ − 2A_e F_e→2/A_2: independent of the closed forms they are compared with
    v = annulus_end_view_factors(r1, r2, length)
    Ae = math.pi * (r2**2 - r1**2)
    f_b = 2 * Ae * v["inner"] / (2 * math.pi * r1 * length)
    f_s = 2 * Ae * v["outer"] / (2 * math.pi * r2 * length)
    F21, F22 = _concentric(r1, r2, length)
    assert r1 / r2 * (1.0 - f_b) == pytest.approx(F21, abs=TOL)
    assert 1.0 - r1 / r2 * (1.0 - f_b) - f_s == pytest.approx(F22, abs=TOL)


@pytest.mark.parametrize("r1,r2,length", [(1.0, 2.0, 0.2), (1.0, 2.0, 1.0), (1.0, 3.0, 5.0)])
def test_wall_rays_reproduce_the_concentric_cylinders_directly(r1, r2, length):
    F21, F22 = _concentric(r1, r2, length)
    out = annulus_wall_view_factors(r1, r2, length, "outer")
    assert out["inner"] == pytest.approx(F21, abs=TOL)
    assert out["outer"] == pytest.approx(F22, abs=TOL)
    inner = annulus_wall_view_factors(r1, r2, length, "inner")
    assert inner["inner"] == 0.0
    # reciprocity A₁F₁₂ = A₂F₂₁ between the two independent ray sets
    assert r1 * inner["outer"] == pytest.approx(r2 * out["inner"], abs=TOL * r2)


def test_end_and_wall_routes_agree():
    # the two routes of shield_end_view_factors where both are well conditioned
    r1, r2, length = 1.0, 2.0, 3.0
    v = annulus_end_view_factors(r1, r2, length)
    Ae = math.pi * (r2**2 - r1**2)
    f_b = 2 * Ae * v["inner"] / (2 * math.pi * r1 * length)
    assert f_b == pytest.approx(annulus_wall_view_factors(r1, r2, length, "inner")["ends"], abs=TOL)


def test_a_long_cavity_hardly_sees_its_ends():
    # the boom's view of the ends falls like gap/length: ×10 longer, ×10 smaller (to 5 %)
    sh = ShieldConfig(enabled=True, diameter=0.05, ends="both")
    f1 = shield_end_view_factors(sh, 0.011, 5.9)["f_boom"]
    f10 = shield_end_view_factors(sh, 0.011, 59.0)["f_boom"]
    assert 0 < f1 < 0.01
    assert f1 / f10 == pytest.approx(10.0, rel=0.05)
    # a closed end is a mirror: one open end of a cavity = half of one twice as long, open at both
    one = shield_end_view_factors(dataclasses.replace(sh, ends="tip"), 0.011, 5.9)
    two = shield_end_view_factors(sh, 0.011, 11.8)
    assert one["f_boom"] == pytest.approx(two["f_boom"], rel=1e-12)


def _cfg(**shield):
    return ThermalConfig(shield=ShieldConfig(enabled=True, **shield), boom_length=shield.pop("length", 5.9))


def _sun_state(m):
    T0 = np.full(m.network.n, 250.0)
    T0[-1] = m.network.T_boundary[-1]
    return steady_state(m.network, m.loads(0.0), T0)


def _radiators(m, i):
    net = m.network
    sel = (net.r_i == i) | (net.r_j == i)
    other = np.where(net.r_i[sel] == i, net.r_j[sel], net.r_i[sel])
    return dict(zip(other.tolist(), net.gr[sel].tolist()))


def test_a_very_long_open_shield_tends_to_the_closed_ideal_one():
    closed = build_boom(_cfg(), GEOM)
    T_c = _sun_state(closed)
    errs = []
    for length in (5.9, 590.0):
        cfg = dataclasses.replace(_cfg(ends="both"), boom_length=length)
        T = _sun_state(build_boom(cfg, GEOM))
        errs.append(np.max(np.abs(T - T_c)[:-1]))
    # the boom's view of the ends ~ 3e-3 at 5.9 m cools it by a few K; 100 times longer, 100 times less
    assert errs[0] > 0.5
    assert errs[1] < errs[0] / 30


def test_a_shield_whose_ends_fill_the_view_leaves_the_boom_radiating_to_space():
    # a 0.1-mm-long cavity: the boom sees space through the ends almost everywhere, so its
    # radiators to space approach its own ε·perimeter (the bare boom's) and those to the
    # shield vanish
    cfg = dataclasses.replace(_cfg(ends="both"), boom_length=1e-4)
    m = build_boom(cfg, GEOM)
    f_b = m.shield_openings["f_boom"]
    assert f_b > 0.9
    space = m.network.n - 1
    eps = cfg.surfaces[cfg.outer.outside].emittance
    R = 0.5 * cfg.diameter
    to_space = sum(_radiators(m, i).get(space, 0.0) for i in np.flatnonzero(m.sleeve == "outer"))
    to_shield = sum(g for i in np.flatnonzero(m.sleeve == "outer") for j, g in _radiators(m, i).items()
                    if j < m.n_nodes and m.sleeve[j] == "shield")
    outer_arc = float(np.sum(m.arc[m.sleeve == "outer"]))
    # the boom's outer faces (outer sleeve; the seam's inner-sleeve face aside) exchange with
    # space ε A f_b (1 + O(ρ (1 − f_b))) and with the shield O(1 − f_b)
    assert to_space == pytest.approx(eps * R * outer_arc * f_b, rel=2 * (1 - f_b))
    assert to_shield < 2 * (1 - f_b) * eps * R * outer_arc


def test_the_bellows_folds_raise_the_apparent_optics_and_the_film():
    flat = build_boom(_cfg(), GEOM)
    fold = build_boom(_cfg(convolution_half_angle=math.radians(30.0)), GEOM)
    sh = flat.sleeve == "shield"
    # sin 30° = 1/2: twice the film per metre
    np.testing.assert_allclose(fold.network.mass[:-1][sh], 2.0 * flat.network.mass[:-1][sh], rtol=1e-12)
    # apparent emittance of the aluminium inner face: 0.05 / (0.05 + 0.95 · 0.5)
    space = flat.network.n - 1
    i = int(np.flatnonzero(sh)[0])
    r_flat, r_fold = _radiators(flat, i)[space], _radiators(fold, i)[space]
    eps_o = ThermalConfig().surfaces["teflon"].emittance
    assert r_fold / r_flat == pytest.approx(1.0 / (eps_o + (1 - eps_o) * 0.5), rel=1e-12)


def test_the_default_shield_is_the_closed_ideal_cylinder():
    # ends closed, smooth film: no opening to space inside the cavity (the ideal 2-D enclosure)
    m = build_boom(_cfg(), GEOM)
    space = m.network.n - 1
    for i in np.flatnonzero(m.boom):
        assert space not in _radiators(m, i)
    assert m.shield_openings["f_boom"] == 0.0


def test_axial_conduction_of_the_film_reaches_only_millimetres():
    # the module's reason for leaving the shield's axial conduction out: the fin length of the
    # film, √(k t / (4 Σε σ T³)), with both faces radiating, is ≈ 4 mm at 220 K (vs a 5.9 m shield)
    from jitterlab.constants import STEFAN_BOLTZMANN as SIGMA

    sh, surf = ShieldConfig(enabled=True), ThermalConfig().surfaces
    sum_eps = surf[sh.outside].emittance + surf[sh.inside].emittance
    fin = math.sqrt(sh.conductivity * sh.thickness / (4.0 * sum_eps * SIGMA * 220.0**3))
    assert fin == pytest.approx(4e-3, abs=0.5e-3)


def test_open_ends_with_sunlight_along_the_boom_are_refused():
    from jitterlab.errors import InputError

    sun = tuple(float(x) for x in GEOM.sun_B)
    cfg = dataclasses.replace(_cfg(ends="tip"), boom_axis=sun)      # the Sun straight down the boom
    with pytest.raises(InputError, match="shield.ends"):
        build_boom(cfg, GEOM)
    # closed ends take any Sun direction
    build_boom(dataclasses.replace(cfg, shield=ShieldConfig(enabled=True)), GEOM)
