"""Modal identification against known truth: 0.100 / 0.120 / 0.600 Hz, zeta 0.5-1 %.

Issue 7 acceptance: frequencies within 0.5 %, damping within 30 %, the 0.10/0.12 pair resolved.
"""

import numpy as np
import pytest

from jitterlab.telemetry import modal_id as mi
from jitterlab.telemetry.synthetic import TRUTH_HST, modal_ambient, modal_free_decay

F_TOL = 0.005  # issue 7: frequency within 0.5 %
Z_TOL = 0.30   # issue 7: damping within 30 %


def _match(modes, truth=TRUTH_HST):
    """Each true mode -> the identified mode nearest in frequency (must be unique)."""
    got = []
    for f, z in truth:
        m = min(modes, key=lambda md: abs(md.frequency_hz - f))
        got.append(m)
    assert len({id(m) for m in got}) == len(truth), "the 0.10/0.12 Hz pair was not resolved"
    return got


def _check(modes, truth=TRUTH_HST):
    for m, (f, z) in zip(_match(modes, truth), truth):
        assert m.frequency_hz == pytest.approx(f, rel=F_TOL)
        assert m.damping_ratio == pytest.approx(z, rel=Z_TOL)


@pytest.mark.parametrize("noise", [0.0, 0.02])
def test_era_free_decay(noise):
    # 10 Hz, 1200 s free decay, 3 outputs; noise: white, rms 2 % of the initial modal amplitude
    fs = 10.0
    t = np.arange(0, 1200, 1 / fs)
    y = modal_free_decay(t, amplitudes=[1.0, 0.7, 0.5], phases=[0.3, 1.1, 2.0])
    y = y + noise * np.random.default_rng(1).standard_normal(y.shape)
    res = mi.identify(y, fs, "era", orders=range(6, 31, 2), fmin_hz=0.03, fmax_hz=1.0)
    _check(res.modes)
    assert len(res.modes) == 3  # nothing spurious
    if noise == 0:  # noise-free: exact to numerical precision of the realisation
        for m, (f, z) in zip(_match(res.modes), TRUTH_HST):
            assert m.frequency_hz == pytest.approx(f, rel=1e-6)
            assert m.damping_ratio == pytest.approx(z, rel=1e-3)
    else:  # with noise every order up to 30 has a pole per mode: stable over most orders
        assert all(m.n_poles >= 8 and m.frequency_std_hz < 1e-3 * m.frequency_hz for m in res.modes)


def test_ssi_cov_ambient():
    # 20000 s (5.6 h) of white-noise-driven response at 5 Hz plus 5 % white measurement noise.
    # Ambient damping estimates of 0.1 Hz modes need hours of data (verification.md).
    fs = 5.0
    n = int(20000 * fs)
    y = modal_ambient(n, fs, seed=2) + 0.05 * np.random.default_rng(3).standard_normal((3, n))
    res = mi.identify(y, fs, "ssi", orders=range(6, 41, 2), fmin_hz=0.05, fmax_hz=1.0)
    _check(res.modes)
    assert len(res.modes) == 3


def test_stabilisation_flags_and_clusters():
    fs = 5.0
    t = np.arange(0, 600, 1 / fs)
    # a little noise (0.1 %) so that every order is realised (noise-free data have rank 6)
    y = modal_free_decay(t) + 1e-3 * np.random.default_rng(0).standard_normal((3, t.size))
    poles = mi.era_poles(y, 1 / fs, orders=range(2, 21, 2), fmax_hz=1.0)
    stable = mi.stabilise(poles)
    assert not stable[0].any()  # the first order has nothing to compare with
    assert all(st.sum() == 3 for st in stable[3:])  # from order 8 on the 3 modes are stable
    modes = mi.cluster_modes(poles, stable)
    assert [round(m.frequency_hz, 4) for m in modes] == [0.1, 0.12, 0.6]


def test_mpc_of_real_and_complex_shapes():
    assert mi.mpc(np.array([[1.0 + 1j], [2.0 + 2j], [0.5 + 0.5j]]))[0] == pytest.approx(1.0)
    assert mi.mpc(np.array([[1.0], [1j]]))[0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("fn", [mi.log_decrement_damping, mi.hilbert_damping])
@pytest.mark.parametrize("f, z", [(0.1, 0.01), (0.6, 0.005)])
def test_isolated_decay_damping(fn, f, z):
    fs = 10.0
    t = np.arange(0, 1500, 1 / fs)
    x = np.exp(-z * 2 * np.pi * f * t) * np.cos(2 * np.pi * f * np.sqrt(1 - z * z) * t)
    x += 0.002 * np.random.default_rng(0).standard_normal(t.size)
    # an unrelated tone far away must be filtered out
    x += 0.5 * np.sin(2 * np.pi * 2.5 * f * t)
    assert fn(t, x, f) == pytest.approx(z, rel=0.05)  # 0.2 % noise: a few % from the fit


def test_decimate_for_keeps_the_band():
    fs = 40.0
    t = np.arange(0, 200, 1 / fs)
    x = np.sin(2 * np.pi * 0.6 * t)
    y, fs2 = mi.decimate_for(x, fs, 1.0)
    assert fs2 == 4.0 and y.size == x.size // 10
    n = y.size
    core = slice(n // 10, n - n // 10)
    # scipy.signal.decimate FIR (20q+1 Hamming taps): passband ripple ~0.3 % in amplitude, no phase shift
    np.testing.assert_allclose(y[core], np.sin(2 * np.pi * 0.6 * t[::10])[core], atol=5e-3)


def test_output_covariances_match_direct_sum():
    y = np.random.default_rng(0).standard_normal((2, 500))
    r = mi.output_covariances(y, 5)
    yc = y - y.mean(axis=1, keepdims=True)
    lag = 3
    direct = np.array([[yc[i, lag:] @ yc[j, :500 - lag] / (500 - lag) for j in range(2)] for i in range(2)])
    np.testing.assert_allclose(r[lag], direct, rtol=1e-10)
