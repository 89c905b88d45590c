"""The booms' thermal loads on the structure: consistent end moments against the analytic
thermal shape, self-equilibrium on the free-free wing, and the paper's tip-force form."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from jitterlab.loads.config import LoadsConfig
from jitterlab.loads.mechanisms import BoomThermal, blanket_direction
from jitterlab.loads.thermoelastic import thermal_load_columns
from jitterlab.structure.fe import COMPONENTS, BeamSection, FEAssembler

L = 5.9
EI_S, EI_P = 131.0, 156.0            # out-of-plane (along n = s) and in-plane bending stiffness
KAPPA = np.array([0.021, -0.007])    # (κ_s, κ_p) [1/m]
AXES = {"V1": 0, "V2": 1, "V3": 2}


def _thermal(cfg, kappa=KAPPA, nt=3):
    booms = tuple(f"{cfg.wing}/{bl}/{bm}" for bl in cfg.blankets for bm in ("inboard", "outboard"))
    k = np.broadcast_to(np.asarray(kappa, float), (len(booms), nt, 2)).copy()
    return BoomThermal(time=np.arange(nt, dtype=float), period=float(nt), booms=booms, curvature=k,
                       axial_strain=np.zeros((len(booms), nt)), EI=np.diag([EI_S, EI_P]),
                       gradient=np.zeros((len(booms), nt)), source="test")


def _cantilever(cfg, blanket, n_el=6):
    """The project's 3-D FE beam along the blanket's boom direction, clamped at the root; local
    y along n, so Iz resists bending along n (as the wing builder orients its booms)."""
    a = blanket_direction(cfg, blanket)
    n = np.asarray(cfg.normal_axis, float)
    fe = FEAssembler()
    E = 1e9
    sec = BeamSection(E=E, G=0.4e9, A=1e-3, Iy=EI_P / E, Iz=EI_S / E, J=1e-6, mass_per_length=0.1)
    names = ["root"] + [f"n{i}" for i in range(1, n_el)] + ["tip"]
    nodes = fe.add_nodes(names, [a * L * i / n_el for i in range(n_el + 1)])
    fe.add_beams(nodes[:-1], nodes[1:], sec, orientation=n)
    fe.fix("root")
    return fe.build()


def _solve(model, loads):
    """loads: {(node, comp): value} -> full displacement vector (6·nn,)."""
    f_full = np.zeros(model.T.shape[0])
    for (node, comp), v in loads.items():
        f_full[6 * model.node_index(node) + COMPONENTS.index(comp)] += v
    u = spla.spsolve(model.K.tocsc(), model.T.T @ f_full)
    return model.T @ u


def _as_fe_loads(names, cols, boom_prefix):
    out = {}
    for name, v in zip(names, cols[0]):
        point, dof = name.split(":")
        if not point.startswith(boom_prefix):
            continue
        end = "tip" if point.endswith("-tip") else "root"
        comp = ("r" if dof.startswith("rot_") else "u") + "xyz"[AXES[dof[-2:]]]
        out[(end, comp)] = out.get((end, comp), 0.0) + v
    return out


@pytest.mark.parametrize("blanket", ["fwd", "aft"])
def test_consistent_end_moments_give_the_exact_thermal_shape(blanket):
    # uniform κ on a cantilever: w(x) = -κ x²/2 along each section axis, slope -κ x (exact for
    # Hermite elements, so to round-off), in body axes: s = n, p = n × ℓ (fixed in the body)
    cfg = LoadsConfig(boom_length=L)
    names, cols = thermal_load_columns(_thermal(cfg), cfg, [0.0])
    assert any(nm.endswith("-root:rot_V2") for nm in names) and not any(":V" in nm for nm in names)
    model = _cantilever(cfg, blanket)
    u = _solve(model, _as_fe_loads(names, cols, f"+V2/{blanket}/boom-inboard"))
    n = np.asarray(cfg.normal_axis, float)
    p = np.cross(n, np.asarray(cfg.length_axis, float))
    a = blanket_direction(cfg, blanket)
    for node in range(model.xyz.shape[0]):
        x = float(model.xyz[node] @ a)
        disp, rot = u[6 * node:6 * node + 3], u[6 * node + 3:6 * node + 6]
        expected = -0.5 * x**2 * (KAPPA[0] * n + KAPPA[1] * p)
        np.testing.assert_allclose(disp, expected, atol=1e-12 * L**2)
        # the slope of w_s is the rotation about a × n (and of w_p about a × p)
        slope_s, slope_p = rot @ np.cross(a, n), rot @ np.cross(a, p)
        assert slope_s == pytest.approx(-KAPPA[0] * x, abs=1e-12)
        assert slope_p == pytest.approx(-KAPPA[1] * x, abs=1e-12)


def test_tip_force_form_matches_the_deflection_with_three_quarters_of_the_slope():
    # F = 3EIδ/L³ gives the cantilever tip deflection δ = -κL²/2 exactly, but its tip slope is
    # FL²/(2EI) = -(3/4)κL: the analytic ratio of the tip-force form to the thermal shape is 3/4
    cfg = LoadsConfig(boom_length=L)
    th = _thermal(cfg)
    names_c, cols_c = thermal_load_columns(th, cfg, [0.0])
    names_f, cols_f = thermal_load_columns(th, cfg, [0.0], form="tip_force")
    assert all(nm.split(":")[1] in ("V1", "V2", "V3") and "-tip" in nm for nm in names_f)
    model = _cantilever(cfg, "fwd")
    uc = _solve(model, _as_fe_loads(names_c, cols_c, "+V2/fwd/boom-outboard"))
    uf = _solve(model, _as_fe_loads(names_f, cols_f, "+V2/fwd/boom-outboard"))
    tip = model.node_index("tip")
    np.testing.assert_allclose(uf[6 * tip:6 * tip + 3], uc[6 * tip:6 * tip + 3], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(uf[6 * tip + 3:6 * tip + 6], 0.75 * uc[6 * tip + 3:6 * tip + 6], rtol=1e-10,
                               atol=1e-14)
    # mid-span: w(L/2) = -κL²/8 exactly vs the tip force's F(L/2)²(3L − L/2)/(6EI) = (5/16)·(-κL²/2)
    mid = model.node_index("n3")
    n = np.asarray(cfg.normal_axis, float)
    assert uc[6 * mid:6 * mid + 3] @ n == pytest.approx(-KAPPA[0] * L**2 / 8, rel=1e-10)
    assert uf[6 * mid:6 * mid + 3] @ n == pytest.approx(5.0 / 16.0 * -KAPPA[0] * L**2 / 2, rel=1e-10)


def test_consistent_loads_are_self_equilibrated_on_the_free_free_wing():
    # on the free-free wing FE model the end moments do no work on any rigid-body motion (zero
    # net force and moment); the paper's tip forces without their root reaction do
    from jitterlab.spacecraft import BistemWingConfig, BoomConfig, appendage_frame
    from jitterlab.structure.wing import build_wing

    w = BistemWingConfig(mount=(0.5, 2.1, 0.0), drive_axis=(0, 1, 0), mass=159.0,
                         boom=BoomConfig(length=L, diameter=0.022))
    frame = appendage_frame("+V2", w, (0, 0, 1))
    wing = build_wing(w, frame)
    cfg = LoadsConfig(boom_length=L, wing="+V2", length_axis=tuple(frame.length_axis),
                      width_axis=tuple(frame.width_axis), normal_axis=tuple(frame.normal_axis))
    R = wing.fe.rigid_body_modes(wing.attach_point)
    work = {}
    for form in ("consistent", "tip_force"):
        names, cols = thermal_load_columns(_thermal(cfg), cfg, [0.0], form=form)
        f_full = np.zeros(wing.fe.T.shape[0])
        for name, v in zip(names, cols[0]):
            point, dof = name.split(":")
            assert point in wing.points
            comp = ("r" if dof.startswith("rot_") else "u") + "xyz"[AXES[dof[-2:]]]
            f_full[6 * wing.fe.node_index(point) + COMPONENTS.index(comp)] += v
        work[form] = R.T @ (wing.fe.T.T @ f_full)
        scale = float(np.max(np.abs(cols)))
        work[form] = work[form] / scale
    np.testing.assert_allclose(work["consistent"], 0.0, atol=1e-12)
    # four booms, each F = -(3/2)EIκ/L along n: a net force 6 EI_s κ_s/L (relative to one |F|: 4)
    assert np.max(np.abs(work["tip_force"][:3])) == pytest.approx(4.0, rel=1e-9)


def test_relative_columns_subtract_the_reference_state():
    cfg = LoadsConfig(boom_length=L)
    th = _thermal(cfg)
    k = th.curvature.copy()
    k[:, 1] *= 2.0
    th2 = BoomThermal(time=th.time, period=th.period, booms=th.booms, curvature=k, axial_strain=th.axial_strain,
                      EI=th.EI, gradient=th.gradient, source="test")
    names, cols = thermal_load_columns(th2, cfg, [0.0, 1.0], relative_to=0.0)
    ref_names, ref = thermal_load_columns(th, cfg, [0.0])
    assert names == ref_names
    np.testing.assert_allclose(cols[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(cols[1], ref[0], rtol=1e-12)


def test_coupled_model_takes_the_end_moments_without_rigid_body_work():
    # the structure's load DOFs carry the booms' end moments at tips and roots; on the coupled
    # free-free vehicle their generalised force on the six rigid-body modes vanishes (to the
    # round-off of the modes), so they excite only flexible motion
    from jitterlab.config import load_scenario
    from jitterlab.loads.config import loads_problem
    from jitterlab.structure import coupled_modal_model

    sc = load_scenario("hst-1990", {"structure.max_flexible_modes": 12})
    model = coupled_modal_model(sc)
    for wing in ("+V2", "-V2"):
        cfg = loads_problem(sc, wing)
        names, cols = thermal_load_columns(_thermal(cfg), cfg, [0.0])
        assert len(names) >= 16 and set(names) <= set(model.load_dofs)
        q = cols[0] @ np.asarray(model.phi_loads)[model.load_index(list(names))]
        rigid = model.rigid_mask()
        assert np.max(np.abs(q[rigid])) < 1e-9 * np.max(np.abs(q[~rigid]))
