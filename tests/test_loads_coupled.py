"""Mechanisms integrated together with the modal structure (jitterlab.loads.coupled): an
independent linear solution, the one-way limit, energy, Karnopp vs LuGre, the brake, step
convergence."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from jitterlab.config import load_scenario
from jitterlab.errors import InputError
from jitterlab.loads.config import loads_problem
from jitterlab.loads.coupled import (
    all_wing_mechanisms,
    ENERGY_TERMS,
    MechanismSpec,
    PathSpec,
    advance,
    blanket_path_stiffness,
    build_coupled,
    run_bins,
    stored_energy,
    wing_mechanisms,
)
from jitterlab.loads.friction import FrictionParams, merge_events, simulate_stick_slip
from jitterlab.loads.mechanisms import _static_start, mechanism_drives, paper_boom_thermal
from jitterlab.modal import ModalModel
from jitterlab.orbit import OrbitConfig, orbit_geometry

DOFS = ("A:V1", "B:V1")


def _model(freqs, zetas, phi):
    n = len(freqs)
    return ModalModel(frequencies_hz=np.asarray(freqs, dtype=float), damping_ratio=np.asarray(zetas, dtype=float),
                      labels=tuple(f"mode {i}" for i in range(n)),
                      phi_cg=np.vstack([np.zeros((3, n)), np.full((3, n), 1e-2)]), load_dofs=DOFS,
                      phi_loads=np.asarray(phi, dtype=float))


def _run(a, s, n_steps):
    acc = (np.zeros(a.C.shape[0]), np.zeros(len(s.x)), np.zeros(len(s.x)))
    advance(a, s, n_steps, np.zeros(len(a.omega)), *acc)
    return acc


# ---- a small linear system: a "drum" and a "slider" joined by a strip, on a 3-mode structure
# one rigid mode (A and B move together with S = B − A/2 = 0 on it, as a rigid body must) and
# two flexible modes whose strip stiffness 5000·S² stays below ω² (the FE model has it)
PHI = [[0.02, 0.010, -0.012],
       [0.01, 0.015, 0.008]]
LIN_MODEL = _model([0.0, 0.3, 1.1], [0.0, 0.02, 0.01], PHI)
LIN_MECHS = [MechanismSpec(name="drum", unit="rad", mass=0.5, mount={"A:V1": 1.0}),
             MechanismSpec(name="slider", unit="m", mass=2.0, mount={"B:V1": 1.0})]
LIN_PATHS = [PathSpec(name="strip", mechanisms=(("slider", -1.0), ("drum", 0.1)), stiffness=5000.0,
                      fe_stiffness=5000.0, stretch={"B:V1": 1.0, "A:V1": -0.5}, drive="d1"),
             PathSpec(name="spring", mechanisms=(("slider", 1.0),), stiffness=800.0, damping=3.0, drive="d2"),
             PathSpec(name="damper", mechanisms=(("drum", 1.0),), stiffness=0.0, damping=0.2)]
TD = np.arange(0.0, 6.0 + 1e-9, 0.01)
DRIVES = {"d1": 1e-3 * np.sin(2 * np.pi * 0.5 * TD) * (TD / 6.0), "d2": 2e-3 * np.minimum(TD, 2.0)}


def _linear_reference(model, mechs, paths, td, drives, t_eval):
    """The same equations assembled as M z̈ + D ż + K z = f(t), z = [q, x] (Lagrangian:
    ½ qᵀΩ²q − ½ Σ k_fe (S q)² + ½ Σ k e², e = u + E z), integrated by scipy."""
    names = list(DOFS)
    Phi = np.asarray(model.phi_loads)[[list(model.load_dofs).index(d) for d in names]]
    n, nm = model.n_modes, len(mechs)
    mi = {m.name: i for i, m in enumerate(mechs)}
    R = np.array([sum(c * Phi[names.index(k)] for k, c in m.mount.items()) for m in mechs])
    K = np.zeros((n + nm, n + nm))
    D = np.zeros_like(K)
    K[:n, :n] = np.diag(model.omega**2)
    D[:n, :n] = np.diag(2 * np.asarray(model.damping_ratio) * model.omega)
    E = []
    for p in paths:
        S = sum((c * Phi[names.index(k)] for k, c in p.stretch.items()), np.zeros(n))
        row = np.zeros(n + nm)
        row[:n] = S
        for mn, g in p.mechanisms:
            row[:n] += g * R[mi[mn]]
            row[n + mi[mn]] -= g
        K[:n, :n] -= p.fe_stiffness * np.outer(S, S)
        K += p.stiffness * np.outer(row, row)
        D += p.damping * np.outer(row, row)
        E.append(row)
    Minv = 1.0 / np.concatenate([np.ones(n), [m.mass for m in mechs]])

    def u_and_rate(t):
        i = min(max(int(np.searchsorted(td, t, side="right")) - 1, 0), len(td) - 2)
        out = []
        for p in paths:
            if p.drive is None:
                out.append((0.0, 0.0))
                continue
            d = drives[p.drive]
            slope = (d[i + 1] - d[i]) / (td[i + 1] - td[i])
            out.append((d[i] + slope * (t - td[i]), slope))
        return out

    def rhs(t, zz):
        z, zd = zz[:n + nm], zz[n + nm:]
        f = -K @ z - D @ zd
        for row, p, (u, ud) in zip(E, paths, u_and_rate(t)):
            f -= (p.stiffness * u + p.damping * ud) * row
        return np.concatenate([zd, Minv * f])

    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), np.zeros(2 * (n + nm)), method="DOP853", t_eval=t_eval,
                    rtol=1e-10, atol=1e-14, max_step=float(td[1] - td[0]))
    return sol.y[:n + nm].T


def test_frictionless_linear_paths_match_an_independent_solution():
    # friction off: the coupled kernel (exact modal hold + semi-implicit Euler mechanisms at
    # dt = 2e-5 s) against scipy's DOP853 on the assembled linear system. The mechanisms'
    # first-order step errs by ~ω dt/2 of the response (ω ≤ 60 rad/s here: 6e-4): 2e-3 of the
    # peak response, for the modes and the mechanisms
    dt = 2e-5
    a, s, lay = build_coupled(LIN_MECHS, LIN_PATHS, LIN_MODEL, dt, TD, DRIVES)
    t_eval = np.arange(0.0, 6.0 + 1e-9, 0.05)
    got = []
    for k, t in enumerate(t_eval):
        if k:
            _run(a, s, int(round(0.05 / dt)))
        got.append(np.concatenate([s.q, s.x]))
    got = np.array(got)
    ref = _linear_reference(LIN_MODEL, LIN_MECHS, LIN_PATHS, TD, DRIVES, t_eval)
    for j in range(got.shape[1]):
        assert np.max(np.abs(got[:, j] - ref[:, j])) < 2e-3 * np.max(np.abs(ref[:, j])), j
    # the mechanisms moved and the flexible modes responded (the comparison is not of zeros)
    assert np.max(np.abs(ref[:, 1])) > 1e-5 and np.max(np.abs(ref[:, 3])) > 1e-4


def test_energy_balance_of_the_linear_system():
    # work by the drives = stored + dissipated (path dashpots, modal damping) to 1e-3 of the work:
    # the modal part is exact (the held force's work f·Δq), the mechanisms' step is first order
    a, s, _ = build_coupled(LIN_MECHS, LIN_PATHS, LIN_MODEL, 1e-4, TD, DRIVES)
    E0 = stored_energy(a, s)
    _run(a, s, 59000)
    e = dict(zip(ENERGY_TERMS, s.energy))
    closure = e["work_drive"] + e["work_external"] - (stored_energy(a, s) - E0) - e["path_damping"] \
        - e["modal_damping"] - e["friction"]
    assert e["work_drive"] > 1e-5 and e["path_damping"] > 0 and e["modal_damping"] > 0
    assert abs(closure) < 1e-3 * e["work_drive"]


# ---- the one-way limit
def _one_dof(fr, model=None, mount=None, dt=1e-4):
    t = np.arange(0.0, 40.0 + 1e-9, 0.01)
    drive = 0.02 * np.sin(2 * np.pi * 0.1 * t)
    mech = [MechanismSpec(name="m", unit="m", mass=1.0, mount=mount or {"A:V1": 1.0}, friction=fr)]
    path = [PathSpec(name="p", mechanisms=(("m", 1.0),), stiffness=400.0, damping=2.0, drive="u")]
    a, s, lay = build_coupled(mech, path, model, dt, t, {"u": drive})
    _run(a, s, int(round(40.0 / dt)))
    ev = merge_events(s.events[:s.n_events[0], 1:], float(lay.merge_gap[0]))
    return t, drive, ev, s


def test_rigid_structure_reduces_to_the_one_way_oscillator():
    fr = FrictionParams(static=2.0, kinetic=1.2, stribeck_velocity=1e-3, stribeck_exponent=1.0)
    t, drive, ev, s = _one_dof(fr)
    ref = simulate_stick_slip(t, drive, mass=1.0, stiffness=400.0, damping=2.0, friction=fr, dt=1e-4)
    # the 1-DOF kernel closes a slip still running at the end; the coupled one keeps it open
    closed = ref.events[ref.events[:, 1] < t[-1] - 1e-9]
    assert closed.shape[0] > 10 and s.slipping[0] == (ref.n_slips - closed.shape[0])
    assert ev.shape[0] == closed.shape[0]
    # the same slips: the kernels differ only in when a landing decides stick or slip (the
    # same step, or the next with the same force): start and end times to one step, sizes
    # to 1e-5 (round-off of a different summation order)
    np.testing.assert_allclose(ev[:, :2], closed[:, :2], atol=1.5e-4)
    np.testing.assert_allclose(ev[:, 2], closed[:, 2], rtol=1e-5)
    # the end state: a one-step shift of a landing moves x by ≤ v dt (here < 1e-3 of its range)
    assert s.x[0] == pytest.approx(float(ref.x[-1]), abs=1e-3 * np.max(np.abs(ref.x)))
    # and a very stiff structure (its one mode at 300 Hz) changes the slips by < 1 %: its mount
    # deflects by F·φ²/ω² ≈ 1e-9 m against slips of 4 mm
    stiff = _model([300.0], [0.02], [[0.05], [0.0]])
    _, _, ev2, _ = _one_dof(fr, stiff)
    assert ev2.shape[0] == closed.shape[0]
    np.testing.assert_allclose(ev2[:, 2], closed[:, 2], rtol=1e-2)


def test_internal_forces_conserve_momentum():
    # a frictionless mass on a spring anchored on a free body (one rigid mode of unit modal mass,
    # φ = 0.1 at the mount: a 100 kg body), the spring's length driven (an internal actuator):
    # m v + M_b ẋ_mount = m v + q̇/φ stays zero, to round-off (the mechanism and the held modal
    # force get the same impulse every step)
    body = _model([0.0], [0.0], [[0.1], [0.0]])
    mech = [MechanismSpec(name="m", unit="m", mass=2.0, mount={"A:V1": 1.0})]
    path = [PathSpec(name="p", mechanisms=(("m", 1.0),), stiffness=50.0, drive="u")]
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    a, s, _ = build_coupled(mech, path, body, 1e-4, t, {"u": 0.01 * np.sin(t)})
    for _ in range(10):
        _run(a, s, 10000)
        assert 2.0 * s.v[0] + s.qd[0] / 0.1 == pytest.approx(0.0, abs=1e-12)
    assert abs(s.v[0]) > 1e-4


# ---- the HST wing mechanisms on the coupled structure model
GEOM = orbit_geometry(OrbitConfig(beta=0.0))


@pytest.fixture(scope="module")
def hst():
    from jitterlab.loads import coupled_model

    sc = load_scenario("hst-1990")
    cfgs = {w: loads_problem(sc, w) for w in ("+V2", "-V2")}
    thermals = {w: paper_boom_thermal(GEOM, c) for w, c in cfgs.items()}
    return sc, cfgs, mechanism_drives(GEOM, thermals, cfgs), coupled_model(sc)


def _window(hst, dt, model="karnopp", overrides=None, span=240.0, bins=False):
    sc, cfgs, (td, drives, prescribed), m = hst
    if overrides:
        sc2 = load_scenario("hst-1990", overrides)
        cfgs = {w: loads_problem(sc2, w) for w in cfgs}
    mechs, paths = all_wing_mechanisms(cfgs)
    t_in = float(np.mod(GEOM.eclipse.penumbra_end, GEOM.period))
    a, s, lay = build_coupled(mechs, paths, m, dt, td, drives, prescribed=prescribed, friction_model=model,
                              t0=t_in - 30.0)
    _static_start(a, s, m)
    E0 = stored_energy(a, s)
    n_sub = int(round(0.1 / dt))
    nb = int(round(span / 0.1))
    out = (np.zeros((nb, len(lay.load_dofs))), np.zeros((nb, len(s.x))), np.zeros((nb, len(s.x))), np.zeros((nb, 3)))
    run_bins(a, s, nb, n_sub, np.ascontiguousarray(np.asarray(m.phi_cg)[3:6]), *out)
    return a, s, lay, lay.slip_events(s), E0, out


def test_blanket_path_is_the_fe_blanket():
    # one definition: the strips' stiffness is the blanket's E·t·W/L, as the FE model builds them
    from jitterlab.spacecraft import appendage_frame
    from jitterlab.structure.wing import build_wing

    sc = load_scenario("hst-1990")
    cfg = loads_problem(sc, "+V2")
    app = sc.spacecraft.appendages["+V2"]
    _, paths = wing_mechanisms(cfg)
    strips = [p for p in paths if "/strip" in p.name]
    assert len(strips) == 2 * app.blanket.n_strips
    k_total = sum(p.stiffness for p in strips) / 2
    assert k_total == pytest.approx(blanket_path_stiffness(app.blanket.axial_stiffness, app.drum.length,
                                                           app.boom.length), rel=1e-12)
    assert all(p.fe_stiffness == p.stiffness for p in strips)
    # as many strips as the FE model has (its trusses are E·t·(W/n) each over the boom length)
    wm = build_wing(app, appendage_frame("+V2", app, (0.0, 0.0, 1.0)))
    n = app.blanket.n_strips
    assert f"+V2/fwd/strip{n - 1}/1" in wm.fe.node_names and f"+V2/fwd/strip{n}/1" not in wm.fe.node_names


def test_energy_balance_through_sun_entry(hst):
    # the whole HST system (86 modes, 10 mechanisms, 26 paths) through sun entry: work by the
    # thermal drives and tip forces = stored + dissipated to 1 % (first-order mechanism step;
    # friction dissipation is most of the budget)
    a, s, lay, events, E0, _ = _window(hst, 2e-3)
    e = dict(zip(ENERGY_TERMS, s.energy))
    W = e["work_drive"] + e["work_external"]
    D = e["friction"] + e["path_damping"] + e["modal_damping"]
    assert sum(len(v) for v in events.values()) > 20
    assert e["friction"] > 0 and e["modal_damping"] > 0
    assert abs(W - (stored_energy(a, s) - E0) - D) < 1e-2 * D


def test_karnopp_and_lugre_agree_on_the_drum_slips(hst):
    # LuGre creeps before it breaks away (bristles σ0 = 100× the path stiffness) and its slips
    # end at 10 % of v_s instead of exactly at zero, so single events split or merge
    # differently: their number agrees within 35 % (measured +30 %, −13 %); the drum's total
    # payout over the window is set by the thermal drive, not by the law: the summed slip sizes
    # agree within 5 % (measured 1.5 %). The c.g. rates are set by the phases of individual slips
    # against the 0.12 Hz modes (the booms' thermal end moments do no rigid-body work, so the
    # slips drive the rates): V1 agrees within 10 % (measured 6 %), V2 within 40 % (measured
    # 34 %), no closer than one law's own rates from one step size to the next
    # (test_the_step_size_converges: up to 27 %)
    dt = 2e-4       # the rails' LuGre bristles need < 2.4e-4 s
    _, _, _, ek, _, ok = _window(hst, dt, "karnopp", span=120.0)
    _, _, _, el, _, ol = _window(hst, dt, "lugre", span=120.0)
    for name in ("+V2/drum", "-V2/drum"):
        nk, nl = len(ek[name]), len(el[name])
        assert nk > 10
        assert abs(nl - nk) <= 0.35 * nk, (name, nk, nl)
        pk, pl = np.sum(np.abs(ek[name][:, 2])), np.sum(np.abs(el[name][:, 2]))
        assert pl == pytest.approx(pk, rel=0.05), name
    rms_k = np.sqrt(np.mean(ok[3] ** 2, axis=0))
    rms_l = np.sqrt(np.mean(ol[3] ** 2, axis=0))
    np.testing.assert_allclose(rms_l[0], rms_k[0], rtol=0.1)
    np.testing.assert_allclose(rms_l[1], rms_k[1], rtol=0.4)


def test_a_locked_drum_never_slips_and_follows_its_spar(hst):
    a, s, lay, events, _, out = _window(hst, 2e-3, overrides={"spacecraft.templates.hst-array.drum.brake": True},
                                        span=60.0)
    for name in ("+V2/drum", "-V2/drum"):
        i = lay.mechanisms.index(name)
        assert len(events[name]) == 0
        x_rel = out[1][:, i]
        # locked: its angle relative to the spar stays where it was (to round-off; a slip is 1e-4 rad)
        assert np.ptp(x_rel) < 1e-12
    assert np.all(np.isfinite(out[3]))


def test_the_step_size_converges(hst):
    # stick-slip through sun entry at 2 (the default), 1 and 0.5 ms against 0.25 ms. A slip
    # sequence is sensitive to its start (each slip's timing moves by a step and the later ones
    # follow), so what converges is what the thermal drive sets: the drums' total payout (within
    # 1.5 %; measured ≤ 0.3 %) and their number of slips (within 5 %; measured ≤ 2.7 %). The c.g.
    # rates are set by the phases of individual drum slips against the 0.12 Hz modes (the booms'
    # thermal end moments do no rigid-body work, so the slips drive them): their rms over the
    # window is not a converging quantity (measured V1 +4.5/+8.6/+12.7 %, V2 −1.7/+6.4/−27 % at
    # 2/1/0.5 ms) but stays within 30 % of the reference at every step: the level is the drive's,
    # the phases are not.
    def measures(dt):
        _, _, _, ev, _, out = _window(hst, dt, span=120.0)
        drums = [ev[n] for n in ("+V2/drum", "-V2/drum")]
        return np.array([sum(np.sum(np.abs(e[:, 2])) for e in drums), sum(len(e) for e in drums),
                         np.sqrt(np.mean(out[3][:, 0] ** 2)), np.sqrt(np.mean(out[3][:, 1] ** 2))])

    ref = measures(2.5e-4)
    assert ref[1] > 300
    for dt in (2e-3, 1e-3, 5e-4):
        e = np.abs(measures(dt) / ref - 1.0)
        assert e[0] < 0.015 and e[1] < 0.05 and e[2] < 0.3 and e[3] < 0.3, (dt, e)


def test_bad_step_and_bad_paths_are_input_errors():
    with pytest.raises(InputError, match="friction_step"):
        build_coupled(LIN_MECHS, LIN_PATHS, LIN_MODEL, 0.05, TD, DRIVES)
    with pytest.raises(InputError, match="unknown mechanism"):
        build_coupled(LIN_MECHS, [PathSpec(name="x", mechanisms=(("nope", 1.0),), stiffness=1.0)], LIN_MODEL, 1e-3,
                      TD, DRIVES)
    with pytest.raises(InputError, match="LuGre"):
        fr = FrictionParams(static=1.0, kinetic=0.5, stribeck_velocity=1e-3)
        mech = [MechanismSpec(name="m", unit="m", mass=1.0, mount={"A:V1": 1.0}, friction=fr)]
        build_coupled(mech, [PathSpec(name="p", mechanisms=(("m", 1.0),), stiffness=1e4)], None, 1e-3, TD, DRIVES,
                      friction_model="lugre")


def test_coupled_from_scenario_gives_a_steppable_system():
    # the closed loop's entry: a scenario (here without a thermal stage: the paper's gradient)
    # -> arrays and a state warmed up to orbital noon; one control period of 25 ms = 12.5 steps
    # of 2 ms is not a whole number, so a caller takes n_sub = 12 or 13 with dt as given
    from jitterlab.config import scenario_from_raw
    from jitterlab.loads.coupled import coupled_from_scenario

    sc = load_scenario("hst-1990", {"orbit.beta": 0.0})
    raw = {k: v for k, v in sc.raw.items() if k not in ("thermal", "structure")}
    a, s, lay = coupled_from_scenario(scenario_from_raw(raw, "t"), None, t_start=0.0)
    assert s.t[0] == pytest.approx(0.0, abs=a.dt)
    assert lay.mechanisms[0] == "+V2/drum" and len(lay.mechanisms) == 10 and a.C.shape == (len(lay.load_dofs), 0)
    acc = (np.zeros(len(lay.load_dofs)), np.zeros(len(s.x)), np.zeros(len(s.x)))
    advance(a, s, 13, np.zeros(0), *acc)
    assert s.t[0] == pytest.approx(13 * a.dt, abs=a.dt)
    assert np.all(np.isfinite(acc[0])) and np.any(acc[2] != 0)


def test_a_start_without_warm_up_is_in_equilibrium(hst):
    # the mechanisms and the structure put in static equilibrium together: nothing breaks away
    # in the first step and the structure barely moves (the drives change by ≈1e-8 m per step;
    # measured |q̇| 7e-9 against ≈1e-3 of a slip's ring)
    sc, cfgs, (td, drives, prescribed), m = hst
    mechs, paths = all_wing_mechanisms(cfgs)
    a, s, lay = build_coupled(mechs, paths, m, 2e-3, td, drives, prescribed=prescribed, t0=float(td[0]))
    _static_start(a, s, m, free=True)
    _run(a, s, 1)
    assert np.all(s.stick == 1)
    assert np.max(np.abs(s.qd)) < 1e-7


def test_each_bar_end_carries_half_the_wings_spreader_bar():
    # one definition: the rails' sliding masses are the spreader bar the FE model builds
    sc = load_scenario("hst-1990", {"spacecraft.templates.hst-array.spreader_bar_mass": "4.2 kg"})
    mechs, _ = wing_mechanisms(loads_problem(sc, "+V2"))
    ends = [m for m in mechs if "/compensator-" in m.name]
    assert len(ends) == 4 and all(m.mass == pytest.approx(2.1, rel=1e-12) for m in ends)
    sc0 = load_scenario("hst-1990", {"spacecraft.templates.hst-array.spreader_bar_mass": "0 kg"})
    with pytest.raises(InputError, match="spreader_bar_mass: expected > 0"):
        loads_problem(sc0, "+V2")


def test_a_resumed_rigid_warm_up_is_the_direct_one_to_the_bit(hst):
    """The warm-up memo (runs of one scenario share their mechanisms' warm-up on a rigid
    structure) resumes a stored state: the same steps from the same state, so the same bits."""
    from jitterlab.loads import mechanisms as mech_mod

    sc, cfgs, (td, drives, prescribed), _ = hst
    mechs, paths = all_wing_mechanisms(cfgs)
    t_in = float(np.mod(GEOM.eclipse.penumbra_end, GEOM.period))
    dt = 2e-3

    def fresh():
        return build_coupled(mechs, paths, None, dt, td, drives, prescribed=prescribed, t0=t_in - 5.0)[:2]

    n1, n2 = 2500, 6000                      # 5 s and 12 s: through the sun entry's first slips
    a, s = fresh()
    nl, nm = len(a.C), len(s.x)
    advance(a, s, n2, np.zeros(0), np.zeros(nl), np.zeros(nm), np.zeros(nm))
    mech_mod._WARMUPS.clear()
    a1, s1 = fresh()
    mech_mod._rigid_warmup(a1, s1, n1)       # stored at n1 ...
    a2, s2 = fresh()
    mech_mod._rigid_warmup(a2, s2, n2)       # ... resumed from there to n2
    assert sorted(k for k, _ in next(iter(mech_mod._WARMUPS.values()))) == [n1, n2]
    assert int(s.n_events[0]) > 0
    for name, x, y in zip(s._fields, s, s2):
        assert np.array_equal(np.asarray(x), np.asarray(y)), name
    a3, s3 = fresh()
    mech_mod._rigid_warmup(a3, s3, n2)       # asked again: the stored state itself
    assert all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(s, s3))
    # another system (another step) is another warm-up, not a stored one
    b, sb = build_coupled(mechs, paths, None, 1e-3, td, drives, prescribed=prescribed, t0=t_in - 5.0)[:2]
    mech_mod._rigid_warmup(b, sb, n1)
    assert abs(float(sb.t[0]) - (t_in - 5.0 + n1 * 1e-3)) < 1e-9 and len(mech_mod._WARMUPS) == 2
