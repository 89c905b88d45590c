"""Stick-slip kernels: the mass on a moving belt, Karnopp vs LuGre, energy, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from jitterlab.errors import InputError
from jitterlab.loads.friction import (
    FrictionParams,
    belt_stick_slip_analytic,
    simulate_stick_slip,
    stribeck_curve,
)

M, K, VB, FS, FC = 1.0, 100.0, 0.1, 2.0, 1.0


def _belt(p, model="karnopp", dt=1e-4, t_end=20.0, damping=0.0):
    t = np.array([0.0, t_end])
    return simulate_stick_slip(t, np.zeros(2), mass=M, stiffness=K, surface_velocity=np.full(2, VB),
                               friction=p, model=model, dt=dt, damping=damping)


def _cycle(r, n_last=5):
    """Period from slip starts and the stick-slip amplitude of the last cycles (after the start-up)."""
    starts = r.events[:, 0]
    period = float(np.mean(np.diff(starts[-n_last - 1:-1])))
    sel = r.time > starts[-n_last - 1]
    sel &= r.time < starts[-1]
    return period, float(r.x[sel].max()), float(r.x[sel].min())


def test_belt_stick_slip_against_known_solution():
    # undamped mass on a belt, static/kinetic Coulomb friction: stick time 2(Fs−Fc)/(k v), slip
    # time (π + 2θ)/ω, swinging through Fc/k ± A, A = √(((Fs−Fc)/k)² + (v/ω)²), re-sticking at
    # (2Fc − Fs)/k.
    # The semi-implicit Euler step (dt ω = 1e-3) errs by O(dt): 0.2 % on the period, and the sticking
    # point is resolved to v·dt = 1e-5 m, 0.05 % of the amplitude.
    a = belt_stick_slip_analytic(M, K, VB, FS, FC)
    r = _belt(FrictionParams(static=FS, kinetic=FC))
    period, xmax, xmin = _cycle(r)
    assert period == pytest.approx(a["period"], rel=2e-3)
    assert xmax == pytest.approx(a["x_max"], rel=2e-3)
    assert xmin == pytest.approx(a["x_min"], rel=2e-3)
    assert xmax - xmin == pytest.approx(a["amplitude"], rel=2e-3)
    # sticking starts where the analysis says, and lasts the stick time
    i = np.searchsorted(r.time, r.events[-2, 1])
    assert r.x[i] == pytest.approx(a["x_stick"], abs=VB * 2e-4)
    # the slips last the analytic slip time (to one step)
    durations = r.events[-5:-1, 1] - r.events[-5:-1, 0]
    np.testing.assert_allclose(durations, a["slip_time"], atol=3e-4)
    # slip size ∫v_r dt = (x_end − x_start) − v·t_slip = −2(Fs−Fc)/k − v·t_slip
    np.testing.assert_allclose(r.events[-5:-1, 2], -2 * (FS - FC) / K - VB * a["slip_time"], rtol=2e-3)


def test_belt_analytic_solution_is_self_consistent():
    a = belt_stick_slip_analytic(2.0, 50.0, 0.05, 3.0, 1.5)
    w = math.sqrt(25.0)
    # at the end of the slip the mass is back at the belt speed at x = 2x_c − x_s (energy: the
    # kinetic friction is conservative about x_c during one slip)
    xs, xc = 3.0 / 50.0, 1.5 / 50.0
    R = math.hypot(xs - xc, 0.05 / w)
    assert a["x_max"] - xc == pytest.approx(R)
    assert a["stick_time"] * 0.05 == pytest.approx(xs - a["x_stick"])
    # energy: over one slip the kinetic friction does −Fc·(path), and the spring+kinetic energy
    # at start and end of the slip are equal (same speed, positions symmetric about x_c)
    e = lambda x: 0.5 * 50.0 * x**2 - 1.5 * x   # potential of spring + constant kinetic friction
    assert e(xs) == pytest.approx(e(a["x_stick"]))


@pytest.mark.parametrize("sigma0, rtol_period, rtol_amp", [(1e5, 0.03, 0.06), (1e6, 0.01, 0.02)])
def test_karnopp_and_lugre_agree_with_stiff_bristles(sigma0, rtol_period, rtol_amp):
    # With a Stribeck curve both models give the same stick-slip cycle once the LuGre bristles are
    # stiff compared with the spring (σ₀/k = 1e3..1e4); the gap closes as σ₀ grows (measured:
    # 1.9 %/4.7 % at 1e5 N/m, 0.6 %/1.5 % at 1e6 N/m on period/amplitude).
    p = dict(static=FS, kinetic=FC, stribeck_velocity=0.02)
    rk = _belt(FrictionParams(**p), "karnopp", dt=5e-5)
    rl = _belt(FrictionParams(**p, bristle_stiffness=sigma0), "lugre", dt=5e-5)
    pk, xk, nk = _cycle(rk)
    pl, xl, nl = _cycle(rl)
    assert pl == pytest.approx(pk, rel=rtol_period)
    assert xl - nl == pytest.approx(xk - nk, rel=rtol_amp)
    assert rl.n_slips == pytest.approx(rk.n_slips, abs=2)


def test_karnopp_and_lugre_agree_on_a_slow_thermal_drive():
    # the orbit regime: a spring end dragged 5 mm over 97 min (1e-6 m/s, far below v_s = 1e-5 m/s).
    # Each slip drops the spring force by ≈2(Fs−Fc) (Karnopp, exact for Coulomb: slip 2(Fs−Fc)/k).
    t = np.array([0.0, 5815.0])
    x = np.array([0.0, 0.005])
    p = dict(static=2.0, kinetic=1.2, stribeck_velocity=1e-5, stribeck_exponent=1.0)
    rk = simulate_stick_slip(t, x, mass=1.0, stiffness=2000.0, friction=FrictionParams(**p), dt=5e-4,
                             output_step=0.1)
    rl = simulate_stick_slip(t, x, mass=1.0, stiffness=2000.0, friction=FrictionParams(**p), dt=5e-4,
                             output_step=0.1, model="lugre")
    assert rk.n_slips == pytest.approx(rl.n_slips, abs=1)
    np.testing.assert_allclose(rk.events[:, 2], 2 * 0.8 / 2000.0, rtol=0.01)
    # LuGre's bristles pre-slide, so it breaks away slightly earlier and slips ≈6 % less
    np.testing.assert_allclose(rl.events[:, 2], rk.events[0, 2], rtol=0.1)
    assert rk.events[0, 0] == pytest.approx(rl.events[0, 0], rel=0.03)


@pytest.mark.parametrize("model", ["karnopp", "lugre"])
@pytest.mark.parametrize("damping", [0.0, 0.5])
def test_energy_balance_and_nonnegative_dissipation(model, damping):
    # work in by the belt = Δ(kinetic + spring [+ bristle]) + friction loss + damper loss; the
    # friction loss is ≥ 0. The bookkeeping uses mid-step velocities: O(dt) error, < 0.5 % here.
    p = FrictionParams(static=FS, kinetic=FC, stribeck_velocity=0.02, bristle_stiffness=1e5)
    r = _belt(p, model, dt=5e-5, t_end=10.0, damping=damping)
    assert r.dissipated > 0
    assert r.damper_dissipated >= 0
    closure = r.work_in - r.energy_change - r.dissipated - r.damper_dissipated
    assert abs(closure) < 5e-3 * r.work_in


@settings(max_examples=12, deadline=None)
@given(fs=st.floats(0.5, 5.0), ratio=st.floats(0.1, 1.0), vs=st.floats(0.0, 0.05),
       model=st.sampled_from(["karnopp", "lugre"]))
def test_dissipated_energy_is_never_negative(fs, ratio, vs, model):
    p = FrictionParams(static=fs, kinetic=fs * ratio, stribeck_velocity=vs, bristle_stiffness=1e5)
    r = _belt(p, model, dt=1e-4, t_end=3.0)
    assert r.dissipated >= -1e-9 * max(1.0, r.work_in)


def test_no_slip_when_the_drive_never_exceeds_breakaway():
    # a spring pulled to 90 % of the static force: it never moves (Karnopp) and never slips (LuGre)
    t = np.array([0.0, 100.0])
    x = np.array([0.0, 0.9 * 2.0 / 2000.0])
    for model in ("karnopp", "lugre"):
        r = simulate_stick_slip(t, x, mass=1.0, stiffness=2000.0, model=model, dt=5e-4,
                                friction=FrictionParams(static=2.0, kinetic=1.2, stribeck_velocity=1e-5))
        assert r.n_slips == 0
        if model == "karnopp":
            assert np.max(np.abs(r.x)) == 0.0
        else:
            # LuGre creeps below breakaway (bristle deflection ≈ F/σ₀ = 9 µm plus a slow drift): a
            # known property of the model; it stays a few percent of the 0.9 mm the drive moved
            assert np.max(np.abs(r.x)) < 0.03 * x[-1]


def test_stribeck_curve_limits():
    p = FrictionParams(static=2.0, kinetic=1.0, stribeck_velocity=0.01, viscous=0.5)
    v = np.array([1e-9, -1e-9, 10.0])
    np.testing.assert_allclose(stribeck_curve(v, p), [2.0, -2.0, 1.0 + 5.0], rtol=1e-6)


@pytest.mark.parametrize("kw, match", [
    ({"static": -1.0, "kinetic": 0.0}, "static"),
    ({"static": 1.0, "kinetic": -0.5}, "kinetic"),
    ({"static": 1.0, "kinetic": 2.0}, "static: expected a value >= kinetic"),
    ({"static": 1.0, "kinetic": 0.5, "viscous": -1.0}, "viscous"),
    ({"static": 1.0, "kinetic": 0.5, "stribeck_velocity": -1e-3}, "stribeck_velocity"),
])
def test_bad_friction_parameters(kw, match):
    with pytest.raises(InputError, match=match):
        FrictionParams(**kw)


def test_bad_simulation_input():
    p = FrictionParams(static=1.0, kinetic=0.5)
    t = np.array([0.0, 1.0])
    with pytest.raises(InputError, match="model"):
        simulate_stick_slip(t, np.zeros(2), mass=1.0, stiffness=1.0, friction=p, model="coulomb")
    with pytest.raises(InputError, match="mass"):
        simulate_stick_slip(t, np.zeros(2), mass=0.0, stiffness=1.0, friction=p)
    with pytest.raises(InputError, match="dt"):
        simulate_stick_slip(t, np.zeros(2), mass=1.0, stiffness=1e6, friction=p, dt=1e-2)
    with pytest.raises(InputError, match="increasing"):
        simulate_stick_slip(np.array([1.0, 0.0]), np.zeros(2), mass=1.0, stiffness=1.0, friction=p)
