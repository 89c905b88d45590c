"""BI-STEM cross-section builder, the thermal stage's dataset contract and the CLI."""

import json
import math

import numpy as np
import pytest

from jitterlab.cli import main
from jitterlab.config import load_scenario
from jitterlab.errors import InputError
from jitterlab.orbit import OrbitConfig, orbit_geometry
from jitterlab.thermal import run_stage, simulate_case
from jitterlab.thermal.bistem import arc_cosine_integral, build_boom, visible_fraction
from jitterlab.thermal.config import ShieldConfig, SleeveConfig, SolverConfig, SurfaceConfig, ThermalConfig

GEOM = orbit_geometry(OrbitConfig(beta=0.0))


@pytest.fixture(scope="module")
def hst1990():
    return run_stage(load_scenario("hst-1990"), {})


def _deg(x):
    return np.round(np.degrees(x), 9)


def test_seam_geometry_away_and_toward():
    cfg = ThermalConfig()
    away = build_boom(cfg, GEOM, "seams_away")
    toward = build_boom(cfg, GEOM, "seams_toward")
    for m in (away, toward):
        assert m.n_nodes == 22
        assert np.allclose(_deg(m.arc), 30.0)
    # seams away: an outer node faces the Sun; the inner node under the outer seam faces away
    assert 0.0 in _deg(away.phi[away.sleeve == "outer"])
    assert 180.0 in np.abs(_deg(away.phi[away.sleeve == "inner"]))
    assert 180.0 not in np.abs(_deg(away.phi[away.sleeve == "outer"]))
    # seams toward: the inner sleeve shows through the outer seam on the Sun side
    assert 0.0 in _deg(toward.phi[toward.sleeve == "inner"])
    assert 0.0 not in _deg(toward.phi[toward.sleeve == "outer"])


def test_direct_solar_load_is_absorptance_times_projected_width():
    cfg = ThermalConfig()
    S, alpha = GEOM.solar_constant, cfg.surfaces["bare_ss"].absorptance
    away = build_boom(cfg, GEOM, "seams_away")
    # the Sun side is wholly outer sleeve: α S · 2R per metre, exactly
    assert away.loads.q_direct.sum() == pytest.approx(alpha * S * cfg.diameter, rel=1e-12)
    toward = build_boom(cfg, GEOM, "seams_toward")
    # the strip seen through the seam sits one strip thickness lower: 2R within t/R
    assert toward.loads.q_direct.sum() == pytest.approx(alpha * S * cfg.diameter, rel=2 * cfg.outer.thickness / cfg.diameter)
    assert toward.loads.q_direct.sum() < away.loads.q_direct.sum()


def test_arc_cosine_integral_against_quadrature():
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.uniform(-7, 7)
        b = a + rng.uniform(0, 7)
        x = np.linspace(a, b, 200001)
        ref = np.trapezoid(np.maximum(np.cos(x), 0.0), x) if hasattr(np, "trapezoid") else np.trapz(np.maximum(np.cos(x), 0.0), x)
        assert float(arc_cosine_integral(a, b)) == pytest.approx(ref, abs=1e-8)


def test_linear_penumbra_ramp_against_disk_overlap():
    e = GEOM.eclipse
    t = np.linspace(e.umbra_end, e.penumbra_end, 41)
    lin = visible_fraction(GEOM, t, "linear")
    disk = visible_fraction(GEOM, t, "disk")
    assert lin[0] == 0.0 and lin[-1] == 1.0
    assert np.allclose(np.diff(lin), np.diff(lin)[0])
    # same end points; the disk overlap is S-shaped about the midpoint (symmetric: equal area)
    assert disk[0] == pytest.approx(0.0, abs=1e-4) and disk[-1] == pytest.approx(1.0, abs=1e-4)
    assert np.mean(disk) == pytest.approx(np.mean(lin), abs=0.01)
    assert 0.01 < np.max(np.abs(disk - lin)) < 0.2


def test_interior_enclosure_conserves_radiation():
    # boom alone with space removed from the budget: interior radiators only couple boom nodes
    cfg = ThermalConfig()
    m = build_boom(cfg, GEOM, "seams_away")
    net = m.network
    space = net.n - 1
    to_space = net.gr[(net.r_j == space) | (net.r_i == space)].sum()
    # radiators to space: ε × exposed outer area (outer sleeve faces + inner strip behind the seam)
    R = cfg.diameter / 2
    eps = cfg.surfaces["bare_ss"].emittance
    area = R * (2 * math.pi - cfg.outer.seam_gap) + (R - cfg.outer.thickness) * cfg.outer.seam_gap
    assert to_space == pytest.approx(eps * area, rel=1e-12)


def test_mesh_convergence_11_to_44_nodes_per_sleeve():
    def peak(n):
        cfg = ThermalConfig(nodes_per_sleeve=n, cases=("seams_away",), penumbra="linear",
                            outer=SleeveConfig(thickness=1e-4), inner=SleeveConfig(thickness=1e-4))
        return simulate_case(cfg, GEOM, "seams_away").metrics["max_gradient_K"]

    g11, g22, g44 = peak(11), peak(22), peak(44)
    # second-order spatial scheme: successive differences shrink (about 4x per halving)
    assert abs(g44 - g22) < 0.5 * abs(g22 - g11)
    # and the paper's 11-node mesh is within 10 % of the fine one
    assert g11 == pytest.approx(g44, rel=0.10)


def test_energy_balance_and_periodicity_of_the_orbit(hst1990):
    for c in hst1990.cases.values():
        tr = c.transient
        assert tr.energy_error < 1e-12
        assert np.max(np.abs(tr.T[-1] - tr.T[0])) < 1e-3
        # orbit totals: what was absorbed over the periodic orbit was emitted (stored ≈ 0)
        assert abs(np.sum(tr.stored)) < 1e-5 * np.sum(tr.absorbed)


def test_dataset_contract(hst1990):
    ds = hst1990.dataset
    assert ds["temperature"].dims == ("case", "time", "node")
    assert list(ds["case"].values) == ["seams_away", "seams_toward"]
    assert ds["temperature"].attrs["units"] == "K" and ds["time"].attrs["units"] == "s"
    for name in ("sleeve", "phi", "arc", "radius", "thickness"):
        assert name in ds.coords
    assert ds["phi"].dims == ("case", "node")
    assert set(ds["sleeve"].values) == {"outer", "inner"}
    t = ds["time"].values
    assert t[0] == 0.0 and t[-1] == pytest.approx(ds.attrs["period_s"], rel=1e-12)
    e = GEOM.eclipse
    assert ds.attrs["sun_entry_s"] == pytest.approx(e.penumbra_end, rel=1e-6)
    T = ds["temperature"].values
    assert np.allclose(ds["gradient"].values, T.max(axis=2) - T.min(axis=2))
    # summary carries the DESIGN keys for the worst case
    s = hst1990.summary
    for key in ("max_gradient_K", "gradient_rise_time_s", "max_gradient_rate_K_per_s"):
        assert s[key] == s["cases"]["seams_away"][key]


def test_paper_trends_seams_away_is_worst_and_peak_follows_sun_entry(hst1990):
    s = hst1990.summary["cases"]
    # the paper: worst case with the seams away from the Sun
    assert s["seams_away"]["max_gradient_K"] > s["seams_toward"]["max_gradient_K"]
    # the largest gradient of the orbit comes just after sun entry (within 5 minutes)
    ds = hst1990.dataset
    t_max = s["seams_away"]["max_gradient_time_s"]
    assert 0.0 < t_max - ds.attrs["first_light_s"] < 300.0
    # the coldest node at the peak is the inner strip behind the outer seam (the paper's Fig. 17)
    g = ds["gradient"].sel(case="seams_away").values
    k = int(np.argmax(g))
    T = ds["temperature"].sel(case="seams_away").values[k]
    cold = int(np.argmin(T))
    assert ds["sleeve"].values[cold] == "inner"
    assert abs(abs(float(ds["phi"].sel(case="seams_away").values[cold])) - math.pi) < 1e-9


def test_shield_reduces_gradient_at_least_fivefold():
    # periodic_tol 0.01 K: the shielded boom settles slowly; the gradients compared are >> 0.01 K apart
    base = dict(cases=("seams_away",), outer=SleeveConfig(thickness=1e-4), inner=SleeveConfig(thickness=1e-4),
                solver=SolverConfig(periodic_tol=0.01))
    bare = simulate_case(ThermalConfig(**base), GEOM, "seams_away").metrics["max_gradient_K"]
    shielded = simulate_case(ThermalConfig(shield=ShieldConfig(enabled=True), **base), GEOM,
                             "seams_away").metrics["max_gradient_K"]
    # the paper's Fig. 27: "dramatic reduction"; the issue asks for at least 5x
    assert bare > 5.0 * shielded


def test_hst1993_enables_the_shield():
    from jitterlab.thermal.config import thermal_problem

    sc = load_scenario("hst-1993")
    for wing in ("+V2", "-V2"):
        shield = thermal_problem(sc, wing).shield
        assert shield.enabled and shield.outside == "teflon"
    assert not thermal_problem(load_scenario("hst-1990"), "+V2").shield.enabled


def test_unknown_surface_name_is_an_input_error():
    with pytest.raises(InputError, match=r"outer.outside: unknown surface 'chrome'"):
        load_scenario("hst-1990", {"spacecraft.templates.hst-array.boom.outer.outside": "chrome"})
    # a user surface is usable by name, and its values are range-checked
    cfg = ThermalConfig(surfaces={"gold": SurfaceConfig(absorptance=0.25, emittance=0.03)},
                        outer=SleeveConfig(outside="gold"))
    assert cfg.surfaces["gold"].emittance == 0.03 and "bare_ss" in cfg.surfaces
    with pytest.raises(InputError, match=r"surfaces.x absorptance: expected a value <= 1"):
        load_scenario("hst-1990", {"spacecraft.surfaces.x": {"absorptance": 1.5, "emittance": 0.1}})


# ------------------------------------------------------------------------------------ CLI
def test_cli_json_keys(capsys):
    rc = main(["thermal", "--json"])
    out = capsys.readouterr()
    assert rc == 0
    doc = json.loads(out.out)
    for key in ("max_gradient_K", "gradient_rise_time_s", "max_gradient_rate_K_per_s"):
        assert isinstance(doc[key], float) and doc[key] > 0
    assert set(doc["cases"]) == {"seams_away", "seams_toward"}


@pytest.mark.parametrize("argv, needle", [
    (["thermal", "no-such-scenario", "--json"], "unknown scenario"),
    (["thermal", "--nodes", "1", "--json"], "--nodes"),
])
def test_cli_bad_input_exit_2_without_traceback(argv, needle, capsys):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert needle in err and "Traceback" not in err


def test_cli_bad_surface_in_user_toml(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text('extends = "hst-1990"\n[spacecraft.appendages."-V2".boom.inner]\ninside = "gold"\n',
                 encoding="utf-8")
    rc = main(["thermal", str(p), "--json"])
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == ""
    assert "inner.inside: unknown surface 'gold'" in cap.err and "Traceback" not in cap.err


def test_cli_out_writes_dataset_and_figures(tmp_path, capsys):
    out = tmp_path / "th"
    rc = main(["thermal", "--out", str(out), "--nodes", "6"])
    assert rc == 0
    import xarray as xr

    with xr.open_dataset(out / "thermal.nc") as ds:
        assert ds["temperature"].shape[2] == 12
    names = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert names == ["fig17_temperatures.png", "fig18_gradient_orbit.png", "fig19_gradient_sun_entry.png",
                     "fig20_gradient_rate.png"]
    assert json.loads((out / "summary.json").read_text())["nodes_per_sleeve"] == 6


def test_stage_metrics_same_through_crank_nicolson_and_solve_ivp_bdf(hst1990):
    cn = hst1990.cases["seams_away"].metrics
    sc = load_scenario("hst-1990", {"thermal.solver.method": "bdf", "thermal.cases": ["seams_away"]})
    from jitterlab.thermal.config import thermal_problem

    bdf = simulate_case(thermal_problem(sc, "+V2"), orbit_geometry(sc.orbit), "seams_away").metrics
    assert bdf["integrator"] == "solve_ivp-BDF" and cn["integrator"] == "crank-nicolson"
    # both integrate to ~0.01-0.04 K (benchmarks/RESULTS.md); metrics agree well inside that
    assert bdf["max_gradient_K"] == pytest.approx(cn["max_gradient_K"], abs=0.1)
    assert bdf["gradient_30s_after_light_K"] == pytest.approx(cn["gradient_30s_after_light_K"], abs=0.1)
    assert bdf["rise_time_s"] == pytest.approx(cn["rise_time_s"], abs=0.5)
    assert bdf["max_gradient_rate_K_per_s"] == pytest.approx(cn["max_gradient_rate_K_per_s"], rel=0.02)


def test_closed_bonded_sleeves_reduce_to_the_thin_tube_formula():
    # no seams, perfect contact, no interior radiation, full Sun: the two sleeves act as one tube
    # of wall t_o + t_i (verification.md: T1 = (αS/2) / (k h/R² + 4εσT̄³), εσT̄⁴ = αS/π)
    from jitterlab.constants import STEFAN_BOLTZMANN as SIGMA
    from jitterlab.thermal.config import PSI, ContactConfig
    from jitterlab.thermal.materials import ss304_conductivity
    from jitterlab.thermal.network import steady_state

    t, N = 1e-4, 36
    cfg = ThermalConfig(nodes_per_sleeve=N, outer=SleeveConfig(seam_gap=0.0, thickness=t),
                        inner=SleeveConfig(seam_gap=0.0, thickness=t), internal_radiation=False,
                        contact=ContactConfig(mean_conductance=1e6, pressure_profile=(0.074 * PSI,),
                                              radiation="none"))
    m = build_boom(cfg, GEOM, "seams_away")
    T = steady_state(m.network, m.loads.q_direct, np.full(m.network.n, 350.0))[:-1]
    outer = m.sleeve == "outer"
    a, e, S, R = 0.5, 0.13, GEOM.solar_constant, cfg.diameter / 2
    T_mean = (a * S / (math.pi * e * SIGMA)) ** 0.25
    # emitted = absorbed exactly: the radiating area and the projected width are consistent
    assert np.mean(T[outer] ** 4) ** 0.25 == pytest.approx(T_mean, rel=1e-9)
    T1 = 2.0 / N * np.sum(T[outer] * np.cos(m.phi[outer]))
    k = float(ss304_conductivity(T_mean))
    T1_lin = (a * S / 2) / (k * 2 * t / (R - t) ** 2 + 4 * e * SIGMA * T_mean**3)
    # 1.5 %: linearisation, k(T) varying by ±T1 around the tube, mid-wall radii R - t/2, R - 3t/2
    assert T1 == pytest.approx(T1_lin, rel=0.015)
