"""Open-loop transition response on small ModalModels with known answers."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from jitterlab.constants import ARCSEC
from jitterlab.errors import InputError
from jitterlab.loads.config import LoadsConfig
from jitterlab.loads.mechanisms import quarter_sine
from jitterlab.loads.transition import (
    beat_period,
    dominant_frequency,
    mode_split_beat_period,
    quarter_sine_loads,
    transition_response,
)
from jitterlab.modal import ModalModel


def _model(freqs, zeta=0.0, rigid=False):
    n = len(freqs) + (1 if rigid else 0)
    f = ([0.0] if rigid else []) + list(freqs)
    phi_cg = np.zeros((6, n))
    phi_cg[4] = 1.0                      # every mode rotates the c.g. about V2 by 1 rad per unit q
    return ModalModel(frequencies_hz=np.array(f), damping_ratio=np.full(n, zeta) * (np.array(f) > 0),
                      labels=tuple(f"mode {i}" for i in range(n)), phi_cg=phi_cg,
                      load_dofs=("tip:V3",), phi_loads=np.ones((1, n)))


@pytest.mark.parametrize("f_hz, tau", [(0.1, 10.0), (0.1, 30.0), (0.65, 10.0)])
def test_single_mode_overshoot_ratio(f_hz, tau):
    # undamped mode driven by F0 (1 − e^(−t/τ)): the residual oscillation is 1/√(1 + (ωτ)²) of the
    # static deflection (verification.md; 0.157 for 0.1 Hz, τ = 10 s). Late-time rate amplitude is
    # then ω q_s/√(1+(ωτ)²). FOH integration is exact for linear-between-samples forces; the
    # exponential sampled at 0.01 s errs by (dt/τ)² ~ 1e-6.
    w = 2 * np.pi * f_hz
    t = np.arange(0.0, 20 * tau + 200.0, 0.01)
    F0 = 2.0
    F = (F0 * (1 - np.exp(-t / tau)))[:, None]
    r = transition_response(_model([f_hz]), t, ("tip:V3",), F)
    q_static = F0 / w**2
    late = t > 12 * tau
    amp = np.max(np.abs(r.rate[late, 1])) / (w * q_static)
    assert amp == pytest.approx(1 / np.sqrt(1 + (w * tau) ** 2), rel=2e-3)
    if (f_hz, tau) == (0.1, 10.0):
        assert amp == pytest.approx(0.157, abs=1e-3)
    assert r.dominant_frequency_hz["V2"] == pytest.approx(f_hz, rel=5e-3)


def test_quarter_sine_response_matches_independent_integration():
    # the paper's build-up shape on a damped mode, against scipy's adaptive RK45 (rtol 1e-9)
    f_hz, zeta, tr = 0.11, 0.01, 60.0
    w = 2 * np.pi * f_hz
    t = np.arange(0.0, 300.0, 0.02)
    F = quarter_sine(t, tr)[:, None]
    r = transition_response(_model([f_hz], zeta), t, ("tip:V3",), F)

    def rhs(tt, y):
        return [y[1], float(quarter_sine(tt, tr)) - 2 * zeta * w * y[1] - w**2 * y[0]]

    sol = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-13, max_step=0.05)
    # FOH of the sampled quarter sine vs the continuous one: error ~ (dt ω)²/12 of the response
    np.testing.assert_allclose(r.rate[:, 1], sol.y[1], atol=2e-4 * np.max(np.abs(sol.y[1])))


def test_two_modes_beat_with_period_one_over_delta_f():
    # two modes 10 % apart (the paper's assumption): the V2 rate beats with period 1/Δf
    m = _model([0.10, 0.11])
    t = np.arange(0.0, 800.0, 0.05)
    F = np.where(t < 1.0, t, 1.0)[:, None]        # a 1-s ramp: both modes ring
    r = transition_response(m, t, ("tip:V3",), F)
    assert r.beat_period_s == pytest.approx(100.0, rel=0.02)
    assert mode_split_beat_period(m, "V2")["beat_period_s"] == pytest.approx(100.0, rel=1e-9)
    assert 0.099 < r.dominant_frequency_hz["V2"] < 0.111


def test_self_equilibrated_loads_do_not_drive_the_rigid_body():
    # an internal load does no work on rigid motion: with the rigid generalised force removed the
    # c.g. rate has no ramp; with the tip force alone (paper Eq. 3) the body spins up at F/I
    m = _model([0.1], rigid=True)
    t = np.arange(0.0, 100.0, 0.05)
    F = np.ones((t.size, 1))
    F[0] = 0.0
    eq = transition_response(m, t, ("tip:V3",), F)
    free = transition_response(m, t, ("tip:V3",), F, self_equilibrated=False)
    assert abs(np.mean(eq.rate[-400:, 1])) < 1e-3 * np.max(np.abs(eq.rate[:, 1]))
    # rigid rate = ∫F dt (unit modal mass) = t − 0.025 after the first step (FOH ramp on step 1)
    assert np.mean(free.rate[-400:, 1] - eq.rate[-400:, 1]) == pytest.approx(np.mean(t[-400:] - 0.025), rel=1e-9)


def test_peak_rates_in_arcsec_and_unmapped_dofs_reported():
    m = _model([0.1])
    t = np.arange(0.0, 50.0, 0.05)
    F = np.column_stack([quarter_sine(t, 10.0), np.ones_like(t)])
    r = transition_response(m, t, ("tip:V3", "nowhere:V1"), F)
    assert r.unmapped_load_dofs == ("nowhere:V1",)
    assert r.peak_rate_arcsec_s["V2"] == pytest.approx(np.max(np.abs(r.rate[:, 1])) / ARCSEC)
    assert r.peak_rate_arcsec_s["V1"] == 0.0


def test_bad_transition_input():
    m = _model([0.1])
    t = np.arange(0.0, 10.0, 0.05)
    with pytest.raises(InputError, match="none of the load DOFs"):
        transition_response(m, t, ("elsewhere:V1",), np.ones((t.size, 1)))
    with pytest.raises(InputError, match="uniform"):
        transition_response(m, np.r_[t, 20.0], ("tip:V3",), np.ones((t.size + 1, 1)))
    with pytest.raises(InputError, match="shape"):
        transition_response(m, t, ("tip:V3",), np.ones((3, 1)))


def test_quarter_sine_loads_follow_the_paper_shape_and_seams():
    # 28 K gradient, seams away → κ = α·14 K/R, δ = −κL²/2, F = 3EIδ/L³; seams toward × 0.6
    cfg = LoadsConfig(wing="+V2", seams_away_blanket="aft")
    EI = 121.0
    t = np.array([0.0, 30.0, 60.0, 120.0])
    names, F = quarter_sine_loads(t, cfg, EI=EI)
    kappa = cfg.boom_expansion * 14.0 / cfg.section_radius
    F0 = 3 * EI * (-kappa * cfg.boom_length**2 / 2) / cfg.boom_length**3
    away = names.index("+V2/aft/boom-inboard-tip:V3")
    toward = names.index("+V2/fwd/boom-outboard-tip:V3")
    np.testing.assert_allclose(F[:, away], F0 * np.array([0.0, np.sin(np.pi / 4), 1.0, 1.0]), rtol=1e-12)
    np.testing.assert_allclose(F[:, toward], 0.6 * F[:, away], rtol=1e-12)
    # arrays turned 90 deg about V2 (paper's transition model): normal along V1, forces along V1
    cfg90 = LoadsConfig(wing="+V2", length_axis=(0.0, 0.0, -1.0), normal_axis=(1.0, 0.0, 0.0))
    names90, F90 = quarter_sine_loads(t, cfg90, EI=EI)
    assert all(n.endswith(":V1") for n in names90)


def test_spectral_helpers():
    t = np.arange(0.0, 400.0, 0.05)
    x = np.sin(2 * np.pi * 0.12 * t) * (1 + 0.5 * np.cos(2 * np.pi * t / 40.0))
    assert dominant_frequency(t, x) == pytest.approx(0.12, rel=1e-3)
    assert beat_period(t, x, 0.12) == pytest.approx(40.0, rel=0.02)
    assert np.isnan(beat_period(t, np.sin(2 * np.pi * 0.12 * t), 0.12))
