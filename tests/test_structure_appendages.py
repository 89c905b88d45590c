"""Appendage builders (structure.appendages) and the FE capabilities they use (bushings, hinges,
damping, CB projection, coupled damping): invariants and analytic multibody solutions."""

import numpy as np
import pytest
import scipy.linalg
from scipy.spatial.transform import Rotation

from jitterlab.errors import InputError
from jitterlab.structure.appendages import (appendage_component, build_hinged_panels, build_tip_mass_boom,
                                            plate_inertia)
from jitterlab.structure.coupling import (couple, couple_matrix, free_free_modes,
                                          modal_damping_ratios, rigid_body_mass_matrix, skew)
from jitterlab.structure.craig_bampton import craig_bampton
from jitterlab.structure.fe import COMPONENTS, FEAssembler

ARRAY = dict(name="arr", mount_point=(0.3, 1.2, -0.2), hinge_axis=(1.0, 0.0, 0.0), deploy_axis=(0.0, 1.0, 0.0),
             n_panels=3, panel_length=1.8, panel_width=1.1, panel_mass=12.0, hinge_stiffness=(40.0, 25.0, 15.0),
             hinge_damping=(0.4, 0.3, 0.2), yoke_length=0.6, yoke_mass=1.5)
BOOM = dict(name="mag", mount_point=(0.0, -0.8, 0.5), axis=(0.0, -1.0, 0.0), length=4.0, EI=(180.0, 120.0),
            GJ=90.0, EA=2e6, mass_per_length=0.35, tip_mass=1.8, tip_inertia=(0.01, 0.02, 0.015), n_elements=12)


def clamped(a, matrix):
    """`matrix` of the FE with the attach node's six DOFs removed (dense)."""
    keep = np.flatnonzero(a.fe.dof_node != a.fe.node_index(a.attach_node))
    return matrix.toarray()[np.ix_(keep, keep)], keep


def chain_lagrange(a, cfg, hub=None):
    """Linearised Lagrange M, K, C of the chain (optionally on a free rigid hub, coordinates first).

    Body j (yoke + panel 1 for j = 1) turns with the sum of hinge angles 1..j about w; its
    c.g. moves by Σ_{i≤j} θ̇_i w × (r_cg − h_i), h_i the hinge positions.
    """
    n = cfg["n_panels"]
    w = np.asarray(cfg["hinge_axis"], float)
    ell = np.asarray(cfg["deploy_axis"], float)
    A = np.asarray(cfg["mount_point"], float)
    y, L, m = cfg["yoke_length"], cfg["panel_length"], cfg["panel_mass"]
    nrm = np.cross(ell, w)
    axes = np.array([ell, w, nrm])
    hinge_x = [A] + [A + ell * (y + j * L) for j in range(1, n)]
    nh = 6 if hub is not None else 0
    N = nh + n
    M, K, C = np.zeros((N, N)), np.zeros((N, N)), np.zeros((N, N))
    bodies = []
    for j in range(n):
        cg = A + ell * (y + j * L + L / 2)
        bodies.append((j, m, cg, axes.T @ np.diag(plate_inertia(m, L, cfg["panel_width"])) @ axes))
    if cfg.get("yoke_mass", 0.0):
        rod = cfg["yoke_mass"] * y**2 / 12
        bodies.append((0, cfg["yoke_mass"], A + ell * y / 2, axes.T @ np.diag([0.0, rod, rod]) @ axes))
    for j, mj, cg, Ic in bodies:
        J = np.zeros((6, N))
        if hub is not None:
            J[:3, :3] = np.eye(3)
            J[:3, 3:6] = -skew(cg)
            J[3:, 3:6] = np.eye(3)
        for i in range(j + 1):
            J[:3, nh + i] = np.cross(w, cg - hinge_x[i])
            J[3:, nh + i] = w
        M += J.T @ rigid_body_mass_matrix(mj, Ic) @ J
    if hub is not None:
        M[:6, :6] += rigid_body_mass_matrix(*hub)
    K[nh:, nh:] = np.diag(np.broadcast_to(cfg["hinge_stiffness"], (n,)))
    C[nh:, nh:] = np.diag(np.broadcast_to(cfg["hinge_damping"], (n,)))
    return M, K, C


def test_matrices_symmetric_rigid_modes_strain_free_mass_total():
    a = build_hinged_panels(**ARRAY)
    for A in (a.fe.K, a.fe.M, a.fe.C):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
    R = a.fe.rigid_body_modes(a.attach_point)
    # rigid motions strain no spring and work no damper: |K R| against the lock-spring scale
    assert np.abs(a.fe.K @ R).max() < 1e-9 * abs(a.fe.K).max()
    assert np.abs(a.fe.C @ R).max() < 1e-12 * abs(a.fe.C).max()
    assert a.mass == pytest.approx(3 * 12.0 + 1.5, rel=1e-12)
    assert len(a.hinges) == 3 and a.points[0] == "arr/attach"
    assert set(a.points) == {"arr/attach"} | {f"arr/panel{j}/{p}" for j in (1, 2, 3) for p in ("hinge", "cg", "tip")}
    np.testing.assert_allclose(a.normal_axis, np.cross(a.length_axis, a.width_axis))
    b = build_tip_mass_boom(**BOOM)
    R = b.fe.rigid_body_modes(b.attach_point)
    assert np.abs(b.fe.K @ R).max() < 1e-9 * abs(b.fe.K).max()
    assert b.mass == pytest.approx(0.35 * 4.0 + 1.8, rel=1e-12)
    assert b.fe.C is None


def test_clamped_single_panel_frequency_and_damping_exact():
    cfg = dict(ARRAY, n_panels=1, hinge_stiffness=40.0, hinge_damping=0.4, yoke_mass=0.0)
    a = build_hinged_panels(**cfg)
    K, keep = clamped(a, a.fe.K)
    M, _ = clamped(a, a.fe.M)
    lam, V = scipy.linalg.eigh(K, M)
    I_h = plate_inertia(12.0, 1.8, 1.1)[1] + 12.0 * (0.6 + 0.9) ** 2
    # lock springs and round-off: a few 1e-8 in ω² (appendages module docstring)
    assert lam[0] == pytest.approx(40.0 / I_h, rel=1e-6)
    assert lam[1] > 1e6 * lam[0]
    Cc, _ = clamped(a, a.fe.C)
    zeta = V[:, 0] @ Cc @ V[:, 0] / (2 * np.sqrt(lam[0]))
    assert zeta == pytest.approx(0.4 / (2 * np.sqrt(40.0 * I_h)), rel=1e-6)
    # the hinge angle of that mode is the panel's rotation about w
    x = np.zeros(a.fe.n_dof)
    x[keep] = V[:, 0]
    th = a.hinge_angle_rows() @ x
    rot = [x[a.fe.dof_index("arr/panel1/hinge", c)] for c in ("rx", "ry", "rz")]
    assert th[0] == pytest.approx(np.dot(rot, a.width_axis), rel=1e-12)
    assert abs(th[0]) > 0


def test_clamped_chain_matches_lagrange():
    a = build_hinged_panels(**ARRAY)
    K, _ = clamped(a, a.fe.K)
    M, _ = clamped(a, a.fe.M)
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)[:3]
    Ml, Kl, _ = chain_lagrange(a, ARRAY)
    ref = scipy.linalg.eigh(Kl, Ml, eigvals_only=True)
    np.testing.assert_allclose(lam, ref, rtol=1e-6)   # lock springs and round-off: a few 1e-8


def test_arbitrary_axes_rotation_invariant():
    # the same array turned by an arbitrary rotation: same frequencies (the hinge about an
    # arbitrary axis, not only about a body axis)
    R = Rotation.from_rotvec([0.3, -0.7, 0.45]).as_matrix()
    turned = dict(ARRAY, mount_point=R @ ARRAY["mount_point"], hinge_axis=R @ ARRAY["hinge_axis"],
                  deploy_axis=R @ ARRAY["deploy_axis"])
    out = []
    for cfg in (ARRAY, turned):
        a = build_hinged_panels(**cfg)
        K, _ = clamped(a, a.fe.K)
        M, _ = clamped(a, a.fe.M)
        out.append(scipy.linalg.eigh(K, M, eigvals_only=True)[:3])
    # a different rounding of the same matrices: round-off ~1e-16 · lock_ratio (1e8)
    np.testing.assert_allclose(out[1], out[0], rtol=1e-7)


def _couple(apps, hub, n_modes=None):
    comps, damp = [], []
    for a in apps:
        comp, C = appendage_component(a, a.fe.n_dof - 6 if n_modes is None else n_modes, check=True)
        comps.append(comp)
        damp.append(C)
    system = couple(rigid_body_mass_matrix(*hub), comps)
    return system, comps, damp


def test_free_free_on_hub_six_rigid_modes_and_hinge_modes():
    hub = (420.0, np.array([[310.0, 4.0, -6.0], [4.0, 280.0, 2.0], [-6.0, 2.0, 350.0]]))
    a = build_hinged_panels(**ARRAY)
    system, comps, damp = _couple([a], hub)
    freqs, Phi = free_free_modes(system)
    Ml, Kl, Cl = chain_lagrange(a, ARRAY, hub=hub)
    lam, V = scipy.linalg.eigh(Kl, Ml)
    ref = np.sqrt(lam[6:]) / (2 * np.pi)
    assert np.all(freqs[:6] == 0.0)
    np.testing.assert_allclose(freqs[6:9], ref, rtol=1e-6)
    assert freqs[9] > 100 * freqs[8]       # then the lock modes
    # modal damping from the CB-reduced hinge dampers equals the analytic model's
    Cs = couple_matrix(system, damp)
    zeta, coupling = modal_damping_ratios(Phi[:, :9], Cs, freqs[:9])
    Dl = V.T @ Cl @ V
    np.testing.assert_allclose(zeta[6:], np.diag(Dl)[6:] / (4 * np.pi * ref), rtol=1e-5)
    assert np.all(zeta[:6] == 0.0) and coupling[6:].max() < 0.1   # the diagonal model is a fair one here
    # keeping only the n_panels hinge modes (the lock modes are ~1e4 above) loses nothing
    reduced, _, _ = _couple([a], hub, n_modes=ARRAY["n_panels"])
    f3, _ = free_free_modes(reduced)
    assert len(f3) == 6 + 3
    np.testing.assert_allclose(f3[6:], ref, rtol=1e-6)


def test_guyan_of_hinged_panels_keeps_rigid_mass():
    # N = 0 fixed-interface modes: the array moves rigidly with the hub; CB's boundary mass is
    # the array's rigid-body mass about the attach point
    a = build_hinged_panels(**ARRAY)
    system, comps, _ = _couple([a], (400.0, np.diag([300.0, 300.0, 300.0])), n_modes=0)
    R = a.fe.rigid_body_modes(a.attach_point)
    # (Ψ = −K_ii⁻¹K_ib is the rigid transmission up to the solve's round-off, ~1e-16 · lock_ratio)
    np.testing.assert_allclose(comps[0].cb.M, R.T @ a.fe.M @ R, rtol=1e-7, atol=1e-7)


def test_appendage_component_takes_the_wing_too():
    # the same helper reduces the solar-array wing (a WingModel: `side`, no dampers)
    from jitterlab.spacecraft import BistemWingConfig, BoomConfig, appendage_frame
    from jitterlab.structure.wing import build_wing

    cfg = BistemWingConfig(mount=(0.5, 2.1, 0.0), drive_axis=(0, 1, 0), mass=159.0,
                           boom=BoomConfig(length=5.9, diameter=0.022))
    w = build_wing(cfg, appendage_frame("+V2", cfg, (0, 0, 1)))
    comp, C = appendage_component(w, 5)
    assert comp.name == "+V2" and comp.cb.n_modes == 5 and C is None
    np.testing.assert_array_equal(comp.attach_point, w.attach_point)


def test_boom_free_free_on_hub():
    b = build_tip_mass_boom(**BOOM)
    system, comps, _ = _couple([b], (300.0, np.diag([200.0, 150.0, 180.0])), n_modes=20)
    freqs, _ = free_free_modes(system)
    assert np.all(freqs[:6] == 0.0)
    # interlacing (six constraints): the clamped boom's first eigenvalue is at most the
    # free-free system's seventh; the free hub takes part, so here it is strictly above
    clamped_f = comps[0].cb.fixed_interface_frequencies_hz[0]
    assert freqs[6] > 1.05 * clamped_f
    # and a hub a million times heavier clamps the boom: the clamped frequency to ~1e-6
    heavy, _, _ = _couple([b], (3e8, np.diag([2e8, 1.5e8, 1.8e8])), n_modes=20)
    assert free_free_modes(heavy)[0][6] == pytest.approx(clamped_f, rel=1e-5)


def test_hinged_panel_cb_needs_massless_boundary_flag():
    a = build_hinged_panels(**dict(ARRAY, n_panels=1, hinge_stiffness=40.0, hinge_damping=0.0, yoke_mass=0.0))
    b = [a.fe.dof_index(a.attach_node, c) for c in COMPONENTS]
    with pytest.raises(InputError, match="not positive definite"):
        craig_bampton(a.fe.K, a.fe.M, b, 6)
    cb = craig_bampton(a.fe.K, a.fe.M, b, 6, massless_boundary=True)
    assert cb.n_modes == 6
    assert a.fe.C is None       # no damper, no C


def test_bushing_requires_coincident_nodes():
    fe = FEAssembler()
    i, j = fe.add_node("a", (0, 0, 0)), fe.add_node("b", (0, 0, 1e-3))
    with pytest.raises(InputError, match="coincident"):
        fe.add_hinge(i, j, (0, 0, 1), 1.0, lock_translational=1.0, lock_rotational=1.0)


@pytest.mark.parametrize("change, field", [
    (dict(deploy_axis=(0.1, 1.0, 0.0)), "deploy_axis"),
    (dict(n_panels=0), "n_panels"),
    (dict(n_panels=1000), "n_panels"),
    (dict(hinge_stiffness=(1.0, 2.0)), "hinge_stiffness"),
    (dict(hinge_stiffness=-1.0), "hinge_stiffness"),
    (dict(hinge_damping=-0.1), "hinge_damping"),
    (dict(panel_mass=0.0), "panel_mass"),
    (dict(yoke_length=0.0), "yoke_mass"),
    (dict(panel_inertia=(1.0, 1.0, 5.0)), "panel_inertia"),
    (dict(mount_point=(0.0, np.nan, 0.0)), "mount_point"),
])
def test_hinged_panels_bad_input_names_the_field(change, field):
    with pytest.raises(InputError, match=field):
        build_hinged_panels(**dict(ARRAY, **change))


@pytest.mark.parametrize("change, field", [
    (dict(EI=(1.0, 2.0, 3.0)), "EI"),
    (dict(GJ=0.0), "GJ"),
    (dict(n_elements=0), "n_elements"),
    (dict(orientation=(0.0, 2.0, 0.0)), "orientation"),
    (dict(tip_inertia=(-1.0, 0.0, 0.0)), "tip_inertia"),
    (dict(mass="diagonal"), "mass"),
])
def test_boom_bad_input_names_the_field(change, field):
    with pytest.raises(InputError, match=field):
        build_tip_mass_boom(**dict(BOOM, **change))


#: A spacecraft of a hub and appendages of the two new kinds, in the scenario's own form
#: (``[spacecraft]`` keys; one place to rename them).
SPACECRAFT_RAW = {
    "bus": {"mass": 750.0, "inertia": [900.0, 0.0, 0.0, 0.0, 800.0, 0.0, 0.0, 0.0, 600.0],
            "include_appendages": False},
    "appendages": {
        "+X": {"kind": "hinged_panels", "mount": [0.5, 0.0, 1.0], "hinge_axis": [0.0, 1.0, 0.0],
               "deploy_axis": [1.0, 0.0, 0.0], "n_panels": 1, "panel_length": 2.0, "panel_width": 1.0,
               "panel_mass": 100.0, "hinge_stiffness": 100.0, "hinge_damping": 2.0, "yoke_length": 0.5},
        "-X": {"kind": "hinged_panels", "mount": [-0.5, 0.0, 1.0], "hinge_axis": [0.0, 1.0, 0.0],
               "deploy_axis": [-1.0, 0.0, 0.0], "n_panels": 1, "panel_length": 2.0, "panel_width": 1.0,
               "panel_mass": 100.0, "hinge_stiffness": 100.0, "hinge_damping": 2.0, "yoke_length": 0.5},
    },
}


def test_scenario_path_gives_the_hinge_modes():
    # through the stage's own path (config -> panels_from_config -> CB -> couple -> ModalModel):
    # the hub + two panels of the Basilisk comparison, whose hinge modes the linearised Lagrange
    # model gives (tests/test_structure_peers_basilisk.py): 0.1095759 and 0.1362049 Hz
    from jitterlab.config import scenario_from_raw
    from jitterlab.structure.system import build_coupled_system

    scen = scenario_from_raw({"spacecraft": SPACECRAFT_RAW}, "test")
    csys = build_coupled_system(scen)
    f = csys.model.frequencies_hz
    assert np.all(f[:6] == 0.0)
    np.testing.assert_allclose(f[6:8], [0.1095759, 0.1362049], rtol=1e-6)
    assert [w.kind for w in csys.wings] == ["hinged-panels", "hinged-panels"]
    assert "+X/panel1/tip:V1" in csys.model.load_dofs


def test_tip_mass_boom_from_config_section_from_the_boom():
    # the boom's EI, GJ, EA, m' come from its sleeves and material like the wings' booms
    from jitterlab.spacecraft import MATERIALS, BoomConfig, SleeveConfig, TipMassBoomConfig, appendage_frame, boom_section
    from jitterlab.structure.appendages import tip_mass_boom_from_config

    boom = BoomConfig(length=3.0, section="tube", diameter=0.03, outer=SleeveConfig(thickness=3e-4))
    app = TipMassBoomConfig(mount=(0.0, 0.0, 1.0), axis=(0.0, 0.0, 1.0), boom=boom, tip_mass=1.5)
    b = tip_mass_boom_from_config(app, appendage_frame("mag", app, (0.0, 0.0, 1.0)))
    sec = boom_section(boom, MATERIALS[boom.material])
    assert b.mass == pytest.approx(sec.mass_per_length * 3.0 + 1.5, rel=1e-12)
    assert b.kind_word == "boom" and b.side == "mag" and b.damping_ratio == app.damping_ratio
    # tip deflection under a unit tip force along n is L³/(3 EI[0, 0]) (cantilever)
    keep = np.flatnonzero(b.fe.dof_node != b.fe.node_index(b.attach_node))
    F = np.zeros(b.fe.n_dof)
    rows = b.fe.full_rows("mag/tip", ("ux", "uy", "uz")).toarray()
    F = rows.T @ b.normal_axis
    x = np.zeros(b.fe.n_dof)
    x[keep] = np.linalg.solve(b.fe.K.toarray()[np.ix_(keep, keep)], F[keep])
    assert b.normal_axis @ (rows @ x) == pytest.approx(27.0 / (3 * float(sec.EI[0, 0])), rel=1e-9)
