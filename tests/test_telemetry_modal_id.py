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


# --- free decays whose modes decay at very different rates (per-mode analysis windows) -------
#: a 0.1 Hz pair at zeta 0.6-0.8 % (time constants 265 / 200 s) beside a 0.6 Hz mode at 1.5 %
#: (18 s), 3e-7 rad/s initial modal rates (0.1 arcsec at 0.1 Hz, the paper's amplitude) and
#: gyro noise of the hst-1990 angle random walk, 1.7e-9 rad/s^0.5 at 10 Hz.
MIXED = ((0.100, 0.006), (0.120, 0.008), (0.600, 0.015))
SHAPES = np.array([[0.6, 0.4, 0.1], [0.8, 0.6, 0.2], [0.3, 0.2, 1.0]])
GYRO_SIGMA = 1.7e-9 * np.sqrt(10.0)


def _decay(modes, seed, duration=2400.0, fs=10.0, noise=GYRO_SIGMA, shapes=SHAPES):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1 / fs)
    y = modal_free_decay(t, modes, shapes, 3e-7 * np.ones(len(modes)), rng.uniform(0, 2 * np.pi, len(modes)))
    return y + noise * rng.standard_normal(y.shape), fs


def _nearest(found, modes):
    out = []
    for f, z in modes:
        d = min(found, key=lambda q: abs(q[0] - f))
        out.append((abs(d[0] - f) / f, abs(d[1] - z) / z))
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1])
def test_identify_decay_mixed_decay_times(seed):
    """Frequency within 0.1 % and damping within 10 % for every mode, nothing spurious."""
    y, fs = _decay(MIXED, seed)
    res = mi.identify_decay(y, fs, fmin_hz=0.03, fmax_hz=0.9)
    assert len(res) == 3
    err = _nearest([(d["frequency_hz"], d["damping_ratio"]) for d in res], MIXED)
    assert np.all(err[:, 0] < 1e-3) and np.all(err[:, 1] < 0.10)
    # each mode analysed over its own decay: the 0.6 Hz mode's window is a few of its 18-s time
    # constants, the 0.1 Hz mode's several hundred seconds
    win = {round(d["frequency_hz"], 1): d["window_s"] for d in res}
    assert win[0.6] < 100.0 < win[0.1]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_close_pair_kept_and_noise_poles_dropped(seed):
    """0.100 / 0.102 Hz with different damping, at 30x the gyro noise (the pair's damping
    scatters by ~10 % across seeds): both members kept, the noise poles that ERA fits at high
    order dropped by their amplitude significance."""
    pair = ((0.100, 0.007), (0.102, 0.006), (0.600, 0.015))
    shapes = np.array([[0.6, 0.4, 0.1], [0.8, -0.6, 0.2], [0.3, 0.2, 1.0]])
    y, fs = _decay(pair, seed, duration=1200.0, noise=30 * GYRO_SIGMA, shapes=shapes)
    res = mi.identify_decay(y, fs, fmin_hz=0.03, fmax_hz=0.9)
    f = sorted(d["frequency_hz"] for d in res)
    assert len(f) == 3
    assert f[0] == pytest.approx(0.100, rel=1e-3) and f[1] == pytest.approx(0.102, rel=1e-3)


def test_identify_decay_at_least_as_good_as_pyoma2_ssi():
    """pyOMA2's covariance SSI on the same decimated records, poles picked at the true
    frequencies (its best case): jitterlab's mean damping and frequency errors are no larger."""
    pytest.importorskip("pyoma2")
    import contextlib
    import io
    import logging
    import warnings

    from pyoma2.algorithms import SSI
    from pyoma2.setup import SingleSetup

    logging.getLogger("pyoma2").setLevel(logging.ERROR)
    ours, theirs = [], []
    for seed in (0, 1):
        y, fs = _decay(MIXED, seed)
        res = mi.identify_decay(y, fs, fmin_hz=0.03, fmax_hz=0.9)
        ours.append(_nearest([(d["frequency_hz"], d["damping_ratio"]) for d in res], MIXED))
        yd, fsd = mi.decimate_for(y, fs, 0.9)
        with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()), \
                contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            ss = SingleSetup(yd.T.copy(), fs=fsd)
            alg = SSI(name="SSIcov", method="cov", br=int(30 * fsd), ordmax=40)
            ss.add_algorithms(alg)
            ss.run_by_name("SSIcov")
            ss.mpe("SSIcov", sel_freq=[f for f, _ in MIXED], order_in=40)
        theirs.append(_nearest(list(zip(np.ravel(alg.result.Fn), np.ravel(alg.result.Xi))), MIXED))
    ours, theirs = np.array(ours), np.array(theirs)
    assert ours[..., 1].mean() <= theirs[..., 1].mean()
    assert ours[..., 0].mean() <= theirs[..., 0].mean()


@pytest.mark.parametrize("seed", [9, 11])
def test_ssi_default_block_rows_no_spurious_neighbours(seed):
    """SSI-cov with its default block rows (3 / fmin: 100 s of lags) on a 5.6-h ambient record:
    these seeds gave consistent poles 2-5 % beside the 0.1, 0.12 and 0.6 Hz modes (0.0953 /
    0.1097, 0.1173, 0.6102 Hz), each contributing 2-4 % of its strong neighbour; exactly the
    three true modes are reported."""
    fs, n = 2.5, int(20000 * 2.5)
    y = modal_ambient(n, fs, seed=seed) + 0.05 * np.random.default_rng(seed + 100).standard_normal((3, n))
    poles = mi.ssi_cov_poles(y, 1 / fs, orders=range(2, 41, 2), fmin_hz=0.03, fmax_hz=1.0)
    modes = mi.cluster_modes(poles, mi.stabilise(poles))
    assert len(modes) == 3
    _check(modes)
