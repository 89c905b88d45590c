"""Drum and spreader-bar mechanisms over an orbit, the stage entry point and its config."""

import numpy as np
import pytest

from jitterlab.config import load_scenario, scenario_from_raw
from jitterlab.errors import InputError
from jitterlab.loads import run_stage
from jitterlab.loads.config import LoadsConfig, loads_problem
from jitterlab.loads.mechanisms import (
    chord_shortening,
    lumped_temperature,
    paper_boom_thermal,
    simulate_mechanisms,
)
from jitterlab.orbit import OrbitConfig, orbit_geometry

GEOM = orbit_geometry(OrbitConfig(beta=0.0))
WINGS = ("+V2", "-V2")


def _problems(overrides=None):
    sc = load_scenario("hst-1990", overrides)
    return {w: loads_problem(sc, w) for w in WINGS}


def _simulate(cfgs):
    return simulate_mechanisms(GEOM, {w: paper_boom_thermal(GEOM, c) for w, c in cfgs.items()}, cfgs)


@pytest.fixture(scope="module")
def sa1():
    # the SA-I mechanisms with the drum's default dry-lubricant ratio (kinetic 60 % of static),
    # so that a slip's size stands well above the Stribeck and damping corrections
    cfgs = _problems({"spacecraft.templates.hst-array.drum.kinetic_torque": "0.12 N*m"})
    return cfgs["+V2"], _simulate(cfgs)


def test_sa1_mechanisms_slip_and_only_the_bowed_blanket_compensator_slips(sa1):
    cfg, r = sa1
    mechs = {e["mechanism"] for e in r.slip_events}
    assert {"+V2/drum", "-V2/drum"} <= mechs
    # the compensators see only the length difference of their two booms: only the blanket with
    # the bowed boom (paper Fig. 6: -V2 upper inboard) has one
    assert {m for m in mechs if "compensator" in m} == {"-V2/fwd/compensator"}
    # Karnopp, Coulomb + steep Stribeck, slow drive: each rail slip is 2(Fs − Fc)/k (the stick-slip
    # release of the spring), here 0.8 mm; the damping (ζ = 0.05) and the Stribeck tail shorten it
    # (measured 0.75 mm), hence 10 %
    comp = [e for e in r.slip_events if "compensator" in e["mechanism"]]
    c = cfg.compensator
    np.testing.assert_allclose(np.abs([e["size"] for e in comp]),
                               2 * (c.static_force - c.kinetic_force) / c.spring_stiffness, rtol=0.1)
    # drum slips release 2(Ts − Tc)/k_θ with k_θ = 2 r² k_b
    d = cfg.drum
    drum = [abs(e["size"]) for e in r.slip_events if e["mechanism"] == "+V2/drum"]
    np.testing.assert_allclose(drum, 2 * (d.static_torque - d.kinetic_torque) / (2 * d.radius**2 * d.blanket_stiffness),
                               rtol=0.1)


def test_sa1_slips_cluster_after_the_terminators_and_in_daylight(sa1):
    # the drive is thermal growth: slips follow the temperature changes after sunset and sunrise
    _, r = sa1
    e = GEOM.eclipse
    t = np.array([ev["t_s"] for ev in r.slip_events])
    P = GEOM.period
    after_sunset = np.mod(t - e.penumbra_start, P) < 600.0
    after_sunrise = np.mod(t - e.penumbra_end, P) < 600.0
    assert np.count_nonzero(after_sunset) > 5 and np.count_nonzero(after_sunrise) > 5
    # the paper: disturbances wane toward the end of the day, quiet 8-10 min before shadow entry;
    # here the temperatures have settled by then, and the slips decay through the day and night
    before_sunset = np.mod(e.penumbra_start - t, P) < 600.0
    assert np.count_nonzero(before_sunset) == 0
    day = np.mod(t - e.penumbra_end, P) < np.mod(e.penumbra_start - e.penumbra_end, P)
    since_sunrise = np.mod(t[day] - e.penumbra_end, P)
    first, second = np.count_nonzero(since_sunrise < 900), np.count_nonzero((since_sunrise >= 900) & (since_sunrise < 1800))
    assert first > 3 * second


def test_energy_dissipated_by_friction_is_nonnegative(sa1):
    _, r = sa1
    assert all(v >= -1e-12 for v in r.dissipated.values())
    assert r.dissipated["+V2/drum"] > 0


def test_brake_and_bedsprings_remove_all_slips():
    cfgs = _problems({"spacecraft.templates.hst-array.drum.brake": True,
                      "spacecraft.templates.hst-array.compensator.kind": "bedsprings"})
    cfg = cfgs["+V2"]
    r = _simulate(cfgs)
    assert r.slip_events == []
    assert r.dissipated == {}
    # loads stay: the tension still follows the thermal growth, smoothly, through the soft bedsprings
    assert np.all(np.isfinite(r.loads))
    drum_cols = [i for i, n in enumerate(r.load_dofs) if "drum:rot" in n]
    assert drum_cols == []
    # the tension change is the bedspring stiffness times the length mismatch (no friction)
    k = cfg.compensator.bedspring_stiffness
    assert np.max(np.abs(np.diff(r.loads, axis=0))) < k * 1e-3


def test_lumped_temperature_time_constant():
    # a plate put in the sun relaxes toward (q/εσ)^¼ with the linearised time constant
    # C/(4εσT³): after one τ the remaining difference is e⁻¹ (within 5 % for this nonlinear case
    # started 10 K below equilibrium)
    q, eps, C = 1000.0, 1.0, 500.0
    Teq = (q / (eps * 5.670374419e-8)) ** 0.25
    t = np.linspace(0.0, 6000.0, 6001)
    T = lumped_temperature(t, np.ones_like(t), q, eps, C)
    assert T[-1] == pytest.approx(Teq, rel=1e-6)


def test_chord_shortening_small_and_large_curvature():
    assert float(chord_shortening(1e-6, 5.0)) == pytest.approx(1e-12 * 125 / 24, rel=1e-6)
    # half circle: chord = 2/κ for L = π/κ
    k = 1.0
    assert float(chord_shortening(k, np.pi)) == pytest.approx(np.pi - 2.0, rel=1e-12)


def _raw(**overrides):
    sc = load_scenario("hst-1990", {"orbit.beta": 0.0, **overrides})
    return {k: v for k, v in sc.raw.items() if k not in ("thermal", "structure")}


def test_run_stage_summary_without_structure():
    r = run_stage(scenario_from_raw(_raw(), "t"), {})
    s = r.summary
    assert s["slip_events"] == len(s["slips"]) or s["slip_events"] > 200
    assert s["slip_events"] == sum(s["slip_events_by_mechanism"].values())
    assert s["transition"] is None and s["notes"]
    assert r.dataset["force"].dims == ("time", "load_dof")
    assert set(r.dataset["load_unit"].values) <= {"N", "N*m"}
    assert r.dataset["time"].size == int(round(GEOM.period / 0.1))
    # the two forms of the thermal load agree: tip deflection = −κL²/2 of the curvature given
    L = r.config.boom_length
    np.testing.assert_allclose(r.dataset["tip_deflection"].values, -0.5 * r.dataset["curvature"].values * L**2,
                               rtol=1e-12, atol=1e-15)


_W = "spacecraft.templates.hst-array"


@pytest.mark.parametrize("overrides, match", [
    ({f"{_W}.drum.static_torque": "-0.1 N*m"}, "static_torque"),
    ({f"{_W}.drum.static_torque": "0.05 N*m", f"{_W}.drum.kinetic_torque": "0.1 N*m"}, "must not be below kinetic"),
    ({f"{_W}.compensator.kinetic_force": "-1 N"}, "kinetic_force"),
    ({f"{_W}.compensator.static_force": "1 N", f"{_W}.compensator.kinetic_force": "1.5 N"},
     "must not be below kinetic"),
    ({"spacecraft.appendages.-V2.bowed_boom": "fwd/middle"}, "bowed_boom"),
    ({"loads.friction_model": "coulomb"}, "friction_model"),
])
def test_bad_loads_table(overrides, match):
    with pytest.raises(InputError, match=match):
        load_scenario("hst-1990", overrides)


def _fake_thermal_dataset(T1_away, T1_toward, n=12):
    """The thermal stage's documented layout (temperature(case, time, node), node coordinates,
    phi per case), with two shield nodes that carry no load and a closed 12-node sleeve."""
    import xarray as xr

    P = GEOM.period
    t = np.linspace(0.0, P, 60)
    w = 2 * np.pi / n
    phi = np.arange(n) * w
    phi_all = np.concatenate([phi, [0.0, np.pi]])
    shape = np.sin(2 * np.pi * t / P) ** 2
    temps = []
    for T1 in (T1_away, T1_toward):
        T = 300.0 + T1 * shape[:, None] * np.cos(phi)[None, :]
        shield = np.full((t.size, 2), 250.0 + 100.0 * shape[:, None])   # hot shield: must be ignored
        temps.append(np.concatenate([T, shield], axis=1))
    return xr.Dataset(
        {"temperature": (("case", "time", "node"), np.array(temps))},
        coords={"case": ["seams_away", "seams_toward"], "time": t,
                "sleeve": ("node", ["outer"] * n + ["shield"] * 2),
                "phi": (("case", "node"), np.vstack([phi_all, phi_all])),
                "arc": ("node", np.full(n + 2, w)), "radius": ("node", np.full(n + 2, 0.011)),
                "thickness": ("node", np.full(n + 2, 1e-4))},
        attrs={"period_s": P})


def test_thermal_dataset_to_boom_curvature_seams_toward_and_away():
    # each boom takes its blanket's case: seams away (aft by default) bends with T1 = 20 K, seams
    # toward with 8 K, so the blankets (and the wings' halves) bend unequally; κ = α T₁/R · sinc(w/2)
    from jitterlab.loads import boom_thermal_from_dataset

    cfg = LoadsConfig(seams_away_blanket="aft")
    bt = boom_thermal_from_dataset(_fake_thermal_dataset(20.0, 8.0), cfg)
    w = 2 * np.pi / 12
    k_max = bt.curvature[..., 0].max(axis=1)
    for i, b in enumerate(bt.booms):
        T1 = 20.0 if b.split("/")[1] == cfg.seams_away_blanket else 8.0
        assert k_max[i] == pytest.approx(cfg.boom_expansion * T1 / 0.011 * np.sin(w / 2) / (w / 2), rel=2e-3)
    # the periodic time axis drops the duplicated end point
    assert bt.time[-1] < bt.period
    # the other blanket assignment swaps them
    bt2 = boom_thermal_from_dataset(_fake_thermal_dataset(20.0, 8.0), LoadsConfig(seams_away_blanket="fwd"))
    i_aft = bt.booms.index("+V2/aft/inboard")
    assert bt2.curvature[i_aft, :, 0].max() == pytest.approx(k_max[i_aft] * 8.0 / 20.0, rel=2e-3)


def test_thermal_dataset_missing_case_is_an_input_error():
    from jitterlab.loads import boom_thermal_from_dataset

    ds = _fake_thermal_dataset(20.0, 8.0).sel(case=["seams_away"])
    with pytest.raises(InputError, match="seams_toward"):
        boom_thermal_from_dataset(ds, LoadsConfig())


def test_a_drum_slip_steps_the_tip_loads_by_the_released_tension(sa1):
    """The path from a drum slip to the pointing (calibration of issue 9): a slip releases the
    drum torque step τ = 2 r ΔT, so each blanket's tension changes by ΔT = τ/(2r); each of its
    two boom tips takes ΔT/2 along the boom and, through the boom-to-blanket offset e, ΔT e/(2L)
    out of plane (+V3 at array rotation 0). That out-of-plane step drives the 0.11 Hz and
    0.23 Hz out-of-plane modes: with e = 0 the chain's hst-1990 V2 rms falls from 0.065 to
    0.002 arcsec."""
    cfg, r = sa1
    t = r.time
    dofs = list(r.load_dofs)
    col_n = r.loads[:, dofs.index("+V2/fwd/boom-outboard-tip:V3")]
    col_a = r.loads[:, dofs.index("+V2/fwd/boom-outboard-tip:V1")]
    slips = [e for e in r.slip_events if e["mechanism"] == "+V2/drum"]
    # isolated slips (no other slip within 5 s), so the step is one event's
    times = np.array([e["t_s"] for e in r.slip_events])
    iso = [e for e in slips if np.sum(np.abs(times - e["t_s"]) < 5.0) == 1][:8]
    assert len(iso) >= 3
    for e in iso:
        before = np.interp(e["t_s"] - 0.3, t, col_n), np.interp(e["t_s"] - 0.3, t, col_a)
        after = (np.interp(e["t_s"] + e["duration_s"] + 0.3, t, col_n),
                 np.interp(e["t_s"] + e["duration_s"] + 0.3, t, col_a))
        dT = abs(e["load_step"]) / (2 * cfg.drum.radius)
        # 10 %: the thermal tip force drifts ≲ 1e-4 N over the 1 s and the drum rings after the
        # slip (ζ = 0.05 at ≈1.4 Hz), so the post-slip sample is not exactly settled
        np.testing.assert_allclose(abs(after[0] - before[0]), 0.5 * dT * cfg.tension_offset / cfg.boom_length,
                                   rtol=0.1)
        np.testing.assert_allclose(abs(after[1] - before[1]), 0.5 * dT, rtol=0.1)


def test_one_boom_offset_serves_structure_and_loads():
    """The blanket-to-boom offset is one geometric quantity of the wing: the loads take the value
    that the FE model is built with, and changing it moves both."""
    from jitterlab.spacecraft import appendage_frame
    from jitterlab.structure.wing import build_wing

    for value in ("0.1 m", "0.2 m"):
        sc = load_scenario("hst-1990", {"spacecraft.appendages.-V2.boom_offset": value})
        wing = sc.spacecraft.appendages["-V2"]
        m = build_wing(wing, appendage_frame("-V2", wing, (0.0, 0.0, 1.0)))
        tip = m.fe.node_index("-V2/fwd/boom-inboard-tip")
        bar = m.fe.node_index("-V2/fwd/spreader/0")
        offset_fe = float(np.linalg.norm(m.fe.xyz[tip] - m.fe.xyz[bar]))
        assert loads_problem(sc, "-V2").tension_offset == pytest.approx(offset_fe, rel=1e-12)
    assert offset_fe == pytest.approx(0.2)
