"""The spacecraft model: one description that every stage derives from.

Consistency (a boom changed once moves the thermal gradient, the section EI, the first mode,
the tip deflection and the tip force together; the loads use the FE beam's EI), the c.g. and
rigid modes of a one-wing spacecraft, mirror symmetry of two wings, four wings through the
chain, templates and per-instance overrides, the Sun-tracking frame, and the bad inputs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from jitterlab.chain import run_chain
from jitterlab.cli import main
from jitterlab.config import load_scenario, resolved_document
from jitterlab.errors import InputError
from jitterlab.spacecraft import (MATERIALS, BistemWingConfig, BoomConfig, appendage_frame, boom_section,
                                  expand_templates)
from jitterlab.structure import build_coupled_system

WING = "spacecraft.templates.hst-array"
FAST = {"loads.warmup_orbits": 0, "loads.transition_duration": "240 s"}


# ------------------------------------------------------------------ one boom, every stage
def _stages(overrides):
    r = run_chain(load_scenario("hst-1990", {**FAST, **overrides}), until="structure")
    return r.summary()


@pytest.fixture(scope="module")
def boom_variants():
    """hst-1990 with its boom as is, 30 % larger in diameter, and with 50 % thicker sleeves."""
    return {
        "base": _stages({}),
        "diameter": _stages({f"{WING}.boom.diameter": "28.6 mm"}),
        "wall": _stages({f"{WING}.boom.outer.thickness": "0.15 mm", f"{WING}.boom.inner.thickness": "0.15 mm"}),
    }


def _sleeves_ei(D, t):
    """Σ t R_mid³ of a BI-STEM's two sleeves of thickness t (thin-wall EI / (E π), seams aside)."""
    R = D / 2
    return t * ((R - t / 2) ** 3 + (R - 1.5 * t) ** 3)


def _first_mode(doc, wing="+V2"):
    return min(m["frequency_hz"] for m in doc["modes"] if m["label"].startswith(f"{wing} wing out-of-plane"))


def test_loads_use_the_ei_of_the_fe_beam(boom_variants):
    """The tip forces are computed with the EI the structure stage builds the booms with, read
    through both stages' outputs (the -V2 wing has its knockdown in both)."""
    for doc in boom_variants.values():
        for wing in ("+V2", "-V2"):
            fe = doc["structure"]["appendages"][wing]["boom_bending_stiffness_N_m2"]
            loads = doc["loads"]["boom_bending_stiffness_N_m2"][wing]
            np.testing.assert_allclose(loads, fe, rtol=1e-12)


def test_a_larger_boom_diameter_moves_every_stage(boom_variants):
    """D × 1.3 (conduction-dominated section: k h / R² ≈ 25 W/(m² K) ≫ 4 ε σ T³ ≈ 1): the
    circumferential conduction path grows as R², so the gradient grows; κ = α ΔT/(2R) grows
    ∝ R, so does the tip deflection; EI ∝ R³ and the first mode rise; F = 3 EI δ / L³ grows
    fastest."""
    b, d = boom_variants["base"], boom_variants["diameter"]
    EI0 = b["structure"]["appendages"]["+V2"]["boom_bending_stiffness_N_m2"][0]
    EI1 = d["structure"]["appendages"]["+V2"]["boom_bending_stiffness_N_m2"][0]
    # EI of two thin sleeves ∝ Σ t R_mid³ (R_mid = R − t/2 and R − 3t/2); 1e-5: the seams' shift
    # of the centroid couples the sleeves at that level (measured 6e-7)
    assert EI1 / EI0 == pytest.approx(_sleeves_ei(28.6e-3, 1e-4) / _sleeves_ei(22e-3, 1e-4), rel=1e-5)
    assert d["thermal"]["max_gradient_K"] > 1.1 * b["thermal"]["max_gradient_K"]
    assert d["loads"]["max_tip_deflection_m"] > 1.1 * b["loads"]["max_tip_deflection_m"]
    assert d["loads"]["equivalent_tip_force_N"] > 1.5 * b["loads"]["equivalent_tip_force_N"]
    assert _first_mode(d) > 1.05 * _first_mode(b)


def test_thicker_sleeves_move_every_stage(boom_variants):
    """t × 1.5: EI ∝ t; the conduction that evens out the section grows ∝ t, so the gradient
    and the curvature fall (∝ 1/t in the conduction limit), and the thermal tip force
    3 EI δ / L³ stays of the same size (t · 1/t); the paper's quarter-sine force (a fixed 28 K
    gradient) grows with EI alone; the boom is stiffer, the mode higher."""
    b, w = boom_variants["base"], boom_variants["wall"]
    EI0 = b["structure"]["appendages"]["+V2"]["boom_bending_stiffness_N_m2"][0]
    EI1 = w["structure"]["appendages"]["+V2"]["boom_bending_stiffness_N_m2"][0]
    assert EI1 / EI0 == pytest.approx(_sleeves_ei(22e-3, 1.5e-4) / _sleeves_ei(22e-3, 1e-4), rel=1e-5)
    assert w["thermal"]["max_gradient_K"] < 0.85 * b["thermal"]["max_gradient_K"]
    assert w["loads"]["max_tip_deflection_m"] < 0.85 * b["loads"]["max_tip_deflection_m"]
    thermal_force = (EI1 * w["loads"]["max_tip_deflection_m"]) / (EI0 * b["loads"]["max_tip_deflection_m"])
    assert 0.8 < thermal_force < 1.25
    quarter_sine = w["loads"]["equivalent_tip_force_N"] / b["loads"]["equivalent_tip_force_N"]
    assert quarter_sine == pytest.approx(EI1 / EI0, rel=1e-9)
    assert _first_mode(w) > _first_mode(b)


# ------------------------------------------------------------------ section properties
def test_bistem_section_is_the_two_open_sleeves():
    """Two 330-deg sleeves with opposed seams: EA and mass add exactly; EI about each axis lies
    between the closed tubes of the sleeves' arcs and below their sum (the seams remove wall)."""
    boom = load_scenario("hst-1990").spacecraft.appendages["+V2"].boom
    mat = MATERIALS["stainless-304"]
    sec = boom_section(boom, mat)
    R, t = 0.011, 1e-4
    r_o, r_i = R - t / 2, R - 1.5 * t
    arc = 2 * math.pi - math.radians(30)
    assert sec.EA == pytest.approx(mat.youngs_modulus * t * arc * (r_o + r_i), rel=1e-12)
    assert sec.mass_per_length == pytest.approx(mat.density * t * arc * (r_o + r_i), rel=1e-12)
    closed = mat.youngs_modulus * math.pi * t * (r_o**3 + r_i**3)
    for k in range(2):
        assert 0.8 * closed < sec.EI[k, k] < closed


# ------------------------------------------------------------------ one wing, mirror wings, four wings
def test_one_wing_keeps_six_rigid_modes_about_the_composite_cg():
    sc = load_scenario("smallsat-550")
    cs = build_coupled_system(sc)
    assert np.all(cs.frequencies_hz[:6] == 0.0) and cs.frequencies_hz[6] > 0.1
    # the c.g. offset the wing brings: its first mass moment over the total mass, from its own FE
    w = cs.wings[0]
    rb = w.fe.rigid_body_modes(np.zeros(3))
    m_w = float(rb[:, 0] @ (w.fe.M @ rb[:, 0]))
    first = np.array([float(rb[:, 5] @ (w.fe.M @ rb[:, 1])), float(rb[:, 3] @ (w.fe.M @ rb[:, 2])),
                      float(rb[:, 4] @ (w.fe.M @ rb[:, 0]))])   # ∫x dm, ∫y dm, ∫z dm (ω × r of the rotations)
    r_w = first / m_w
    np.testing.assert_allclose(cs.cg, m_w * r_w / (m_w + sc.spacecraft.bus.mass), rtol=1e-9, atol=1e-12)
    assert np.linalg.norm(cs.cg) > 0.01
    # about that point a torque turns the body and moves no mass: the rigid rotations carry no
    # c.g. translation (to round-off)
    rot = cs.model.phi_cg[:, 3:6]
    assert np.abs(rot[:3]).max() < 1e-9 * np.abs(rot[3:]).max()


def test_two_mirror_image_wings_give_symmetric_modes():
    """HST's two wings alike (no knockdown, no bow) on a bus without products of inertia: every
    eigenspace is invariant under the mirror, so in each (near-)degenerate group of modes each
    wing carries half the kinetic energy (a single mode is symmetric or antisymmetric)."""
    sc = load_scenario("hst-1990", {"spacecraft.appendages.-V2.stiffness_factor": 1.0,
                                    "spacecraft.appendages.-V2.bowed_boom": "",
                                    "spacecraft.bus.inertia": [36046, 0, 0, 0, 86868, 0, 0, 0, 93848],
                                    "structure.max_frequency_hz": 1.0})
    cs = build_coupled_system(sc)
    f = np.asarray(cs.model.frequencies_hz)[6:]
    flex = cs.shares[6:]
    groups, start = [], 0
    for j in range(1, len(f) + 1):
        if j == len(f) or f[j] - f[j - 1] > 1e-4 * f[j]:
            groups.append(slice(start, j))
            start = j
    assert len(groups) >= 5
    for g in groups:
        np.testing.assert_allclose(flex[g].sum(axis=0), (g.stop - g.start) / 2, rtol=1e-6)


def test_four_wings_run_the_chain():
    """The smallsat's wing defined once as a template and instanced four times (drive axes ±V2,
    ±V1): every stage runs, each wing gets its thermal and mechanism loads, and each wing's frame
    follows its drive axis."""
    import copy

    from jitterlab.config import apply_overrides, scenario_from_raw

    raw = copy.deepcopy(dict(load_scenario("smallsat-550").raw))
    wing = raw["spacecraft"]["appendages"].pop("solar")
    raw["spacecraft"]["templates"] = {"w": wing}
    raw["spacecraft"]["appendages"] = {
        "a": {"template": "w", "mount": [0.0, 0.45, 0.1], "drive_axis": [0.0, 1.0, 0.0]},
        "b": {"template": "w", "mount": [0.0, -0.45, 0.1], "drive_axis": [0.0, -1.0, 0.0], "mirror": True},
        "c": {"template": "w", "mount": [0.45, 0.0, 0.1], "drive_axis": [1.0, 0.0, 0.0]},
        "d": {"template": "w", "mount": [-0.45, 0.0, 0.1], "drive_axis": [-1.0, 0.0, 0.0], "mirror": True},
    }
    raw = apply_overrides(raw, {**FAST, "control.simulation_duration": "300 s"})
    sc = scenario_from_raw(raw, "four-wings")
    assert [a.kind for a in sc.spacecraft.appendages.values()] == ["bistem_wing"] * 4
    r = run_chain(sc)
    s = r.summary()
    assert r.missing == ()
    assert set(s["thermal"]["appendages"]) == {"a", "b", "c", "d"}
    assert {m.split("/")[0] for m in s["loads"]["slip_events_by_mechanism"]} <= {"a", "b", "c", "d"}
    assert set(s["structure"]["appendages"]) == {"a", "b", "c", "d"}
    assert np.isfinite(s["pointing"]["worst_window_rms_arcsec"])
    # the booms of the ±V1 wings run along ±V2 (w × n with n = +V3; mirrored for d)
    np.testing.assert_allclose(r.loads.configs["c"].length_axis, [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(r.loads.configs["d"].length_axis, [0.0, -1.0, 0.0], atol=1e-12)


# ------------------------------------------------------------------ frame, templates, introspection
def test_array_normal_tracks_the_sun_about_the_drive_axis():
    wing = BistemWingConfig(mount=(0.5, 2.1, 0.0), drive_axis=(0.0, 1.0, 0.0), mass=159.0,
                            boom=BoomConfig(length=5.9, diameter=0.022))
    for a in np.radians([0.0, 30.0, 90.0, 150.0]):
        sun = np.array([math.cos(a), 0.3, math.sin(a)])   # any Sun; its component along V2 is dropped
        f = appendage_frame("w", wing, sun)
        s_perp = np.array([math.cos(a), 0.0, math.sin(a)])
        np.testing.assert_allclose(f.normal_axis, s_perp, atol=1e-12)
        np.testing.assert_allclose(np.cross(f.width_axis, f.normal_axis), f.length_axis, atol=1e-12)
    fixed = BistemWingConfig(mount=(0.5, 2.1, 0.0), drive_axis=(0.0, 1.0, 0.0), mass=159.0, orientation="fixed",
                             fixed_normal=(1.0, 0.0, 0.0), boom=BoomConfig(length=5.9, diameter=0.022))
    np.testing.assert_allclose(appendage_frame("w", fixed, (0.0, 0.0, 1.0)).normal_axis, [1.0, 0.0, 0.0])


def test_paper_transition_geometry_is_one_override_away():
    """Sun along +V1: the arrays face it in the V2-V3 plane and the tip forces act along V1."""
    from jitterlab.loads.config import loads_problem

    sc = load_scenario("hst-1990", {"attitude.sun_angle_from_v1": "0 deg"})
    for w in ("+V2", "-V2"):
        np.testing.assert_allclose(loads_problem(sc, w).normal_axis, [1.0, 0.0, 0.0], atol=1e-12)


def test_templates_and_per_instance_overrides():
    raw = {"spacecraft": {"templates": {"w": {"kind": "bistem_wing", "mass": 1.0, "drum": {"radius": 0.1}}},
                          "appendages": {"a": {"template": "w", "drum": {"brake": True}},
                                         "b": {"template": "w", "mass": 2.0}}}}
    apps = expand_templates(raw)["spacecraft"]["appendages"]
    assert apps["a"] == {"kind": "bistem_wing", "mass": 1.0, "drum": {"radius": 0.1, "brake": True}}
    assert apps["b"]["mass"] == 2.0 and apps["b"]["drum"] == {"radius": 0.1}
    with pytest.raises(InputError, match="unknown template 'x'"):
        expand_templates({"spacecraft": {"appendages": {"a": {"template": "x"}}}})
    sc = load_scenario("hst-1990", {"spacecraft.appendages.-V2.drum.brake": True})
    assert sc.spacecraft.appendages["-V2"].drum.brake and not sc.spacecraft.appendages["+V2"].drum.brake


def test_scenarios_show_json_and_set(capsys):
    rc = main(["scenarios", "--show", "hst-1990", "--json", "--set", "spacecraft.appendages.-V2.boom.diameter=30 mm"])
    import json

    doc = json.loads(capsys.readouterr().out)
    assert rc == 0
    apps = doc["spacecraft"]["appendages"]
    assert set(apps) == {"+V2", "-V2"} and apps["+V2"]["kind"] == "bistem_wing"
    assert apps["+V2"]["boom"]["diameter"] == pytest.approx(0.022) and apps["-V2"]["boom"]["diameter"] == 0.03
    assert doc["units"]["spacecraft.appendages.+V2.boom.diameter"] == "m"
    # every dotted key of the document is a key of --set / overrides (round trip of a value)
    back = resolved_document(load_scenario("hst-1990", {"spacecraft.appendages.+V2.mast_length":
                                                        apps["+V2"]["mast_length"]}))
    assert back["spacecraft"]["appendages"]["+V2"]["mast_length"] == apps["+V2"]["mast_length"]


# ------------------------------------------------------------------ bad input
def _bad(capsys, argv):
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == "" and "Traceback" not in cap.err
    assert len(cap.err.strip().splitlines()) == 1, cap.err
    return cap.err


@pytest.mark.parametrize("extra, needles", [
    # a value entered twice: the stage table's copy is refused, naming both keys
    ('[structure]\nboom_diameter = "22 mm"', ("structure", "boom_diameter", "spacecraft.appendages.NAME.boom.diameter")),
    ('[thermal]\ndiameter = "22 mm"', ("thermal", "diameter", "boom.diameter")),
    ('[loads]\nboom_modulus = "193 GPa"', ("loads", "boom_modulus", "youngs_modulus")),
    ('[spacecraft.appendages."+V2"]\nmass = "0 kg"', ("+V2", "mass", "> 0")),
    ('[spacecraft.appendages."+V2"]\nmass = "-5 kg"', ("+V2", "mass")),
    ('[spacecraft.appendages."+V2".boom]\nlength = "30 m"', ("+V2", "boom.length", "too long")),
    ('[spacecraft.appendages."+V2"]\nmount = ["0.1 m", "0.2 m", "0 m"]', ("+V2", "mount", "inside the bus")),
    ('[spacecraft.appendages."+V2".boom]\nmaterial = "unobtainium"', ("+V2", "material", "unobtainium")),
])
def test_bad_spacecraft_input_exit_2_naming_the_key(tmp_path, capsys, extra, needles):
    p = tmp_path / "bad.toml"
    p.write_text(f'extends = "hst-1990"\n{extra}\n', encoding="utf-8")
    err = _bad(capsys, ["modes", str(p), "--json"])
    for n in needles:
        assert n in err, err


def test_boom_material_by_name_reaches_the_thermal_network():
    """The boom's material is one name: beryllium copper (k = 105 W/(m K), 7x the stainless
    steel's) evens out the cross-section, so the same boom in the same orbit has a smaller
    gradient — conduction-dominated, roughly in proportion (k h / R² ≫ 4 ε σ T³)."""
    g = {}
    for m in ("stainless-304", "beryllium-copper"):
        sc = load_scenario("smallsat-550", {"spacecraft.appendages.solar.boom.material": m})
        g[m] = run_chain(sc, until="thermal").thermal.summary["max_gradient_K"]
    assert g["beryllium-copper"] < 0.5 * g["stainless-304"]
