"""Transfer-function test: H1/H2 + coherence from random torque and gyro rate; modal fit."""

import numpy as np
import pytest
from scipy import signal

from jitterlab.telemetry.transfer import fit_modal_frf, frf_estimate, frf_model

J = 8.0e4  # kg m^2, EST HST-like inertia about V2 (order of magnitude)
MODES = [(0.10, 0.010, 3e-5), (0.60, 0.005, 1e-5)]  # (f [Hz], zeta, residue [1/(kg m^2)])


def _plant_tf():
    num, den = np.array([1.0 / J]), np.array([1.0, 0.0])
    for f, z, r in MODES:
        w = 2 * np.pi * f
        n2, d2 = np.array([r, 0.0]), np.array([1.0, 2 * z * w, w * w])
        num, den = np.polyadd(np.polymul(num, d2), np.polymul(n2, den)), np.polymul(den, d2)
    return num, den


def _simulate(fs=4.0, duration=40000.0, noise=0.02, seed=4):
    rng = np.random.default_rng(seed)
    n = int(duration * fs)
    u = 0.5 * rng.standard_normal(n)  # random torque command [N m], held for one sample
    bd, ad, _ = signal.cont2discrete(_plant_tf(), 1 / fs, method="zoh")
    y = signal.lfilter(np.ravel(bd), ad, u)
    return u, y + noise * np.std(y) * rng.standard_normal(n)


def test_h1_h2_coherence_recover_the_plant():
    fs = 4.0
    u, y = _simulate(fs)
    fr = frf_estimate(u, y, fs, nperseg=int(2000 * fs))
    band = (fr.frequency_hz > 0.03) & (fr.frequency_hz < 0.7)
    h = frf_model(fr.frequency_hz[band], 1 / J, MODES) * np.exp(-1j * np.pi * fr.frequency_hz[band] / fs)
    # Away from resonances (window bias) H1 matches the ZOH plant within its random error,
    # eps = sqrt(1 - g2) / sqrt(2 n_d g2) (Bendat & Piersol eq. 9.90): the error / (eps + 1 %)
    # has a median below 1.5 and a 95th percentile below 3 (a Rayleigh-like magnitude).
    # Antiresonances (low output, low coherence) are left out: coherence >= 0.6 only.
    off = np.abs(fr.frequency_hz[band] - 0.1) > 0.02
    off &= np.abs(fr.frequency_hz[band] - 0.6) > 0.02
    off &= fr.coherence[band] >= 0.6
    assert off.sum() > 0.3 * band.sum()
    g2 = fr.coherence[band][off]
    eps = np.sqrt((1 - g2) / (2 * fr.n_averages * g2))
    err = np.abs(fr.h1[band][off] - h[off]) / np.abs(h[off])
    ratio = err / (eps + 0.01)
    assert np.median(ratio) < 1.5 and np.percentile(ratio, 95) < 3.0
    # output noise only: H2 >= H1 in magnitude and coherence = H1/H2
    np.testing.assert_allclose(fr.coherence[band], np.abs(fr.h1[band] / fr.h2[band]), rtol=1e-8)
    # at the resonances the response dominates the 2 % output noise (at 0.1 Hz the half-power
    # band is 0.002 Hz, four 0.0005-Hz bins: window leakage costs a few % of coherence)
    for f0 in (0.1, 0.6):
        assert fr.coherence[np.argmin(abs(fr.frequency_hz - f0))] > 0.85


def test_modal_fit_recovers_modes():
    fs = 4.0
    u, y = _simulate(fs)
    fit = fit_modal_frf(frf_estimate(u, y, fs, nperseg=int(2000 * fs)), fmin_hz=0.02, fmax_hz=1.5)
    assert len(fit.modes) == 2
    for m, (f, z, r) in zip(fit.modes, MODES):
        assert m["frequency_hz"] == pytest.approx(f, rel=0.005)  # issue 7 tolerance
        assert m["damping_ratio"] == pytest.approx(z, rel=0.30)
        assert m["residue"] == pytest.approx(r, rel=0.2)
    assert fit.inertia == pytest.approx(J, rel=0.1)
    assert fit.delay_s == pytest.approx(0.5 / fs, rel=0.2)  # the zero-order hold's half sample
    assert fit.scenario_modes()[0].keys() == {"frequency_hz", "damping_ratio"}


def test_analytic_jacobian_fit_equals_the_finite_difference_fit():
    """The analytic Jacobian of the modal model changes only the cost of the fit: the same
    Gauss-Newton iterations as scipy's finite differences, the same modes (to the optimizer's
    tolerance, relative 1e-6 here), and the parameter covariance within the finite-difference
    error of the Jacobian."""
    fs = 4.0
    u, y = _simulate(fs)
    fr = frf_estimate(u, y, fs, nperseg=int(2000 * fs))
    a = fit_modal_frf(fr, fmin_hz=0.02, fmax_hz=1.5)
    b = fit_modal_frf(fr, fmin_hz=0.02, fmax_hz=1.5, jacobian="2-point")
    assert len(a.modes) == len(b.modes) == 2
    for ma, mb in zip(a.modes, b.modes):
        for k in ("frequency_hz", "damping_ratio", "residue"):
            assert ma[k] == pytest.approx(mb[k], rel=1e-6)
        for k in ("frequency_std_hz", "damping_std"):
            assert ma[k] == pytest.approx(mb[k], rel=1e-3)
    assert a.inertia == pytest.approx(b.inertia, rel=1e-6)
    assert a.delay_s == pytest.approx(b.delay_s, rel=1e-5)
    with pytest.raises(Exception, match="jacobian"):
        fit_modal_frf(fr, jacobian="3-point")


def test_the_fit_takes_the_most_prominent_peaks_and_says_when_it_did_not_converge():
    """By default at most MAX_FIT_MODES peaks, the most prominent ones (a flight record's H1
    under feedback has many small ones); asked for all, it takes all; a fit stopped by its
    evaluation bound says so instead of passing its last iterate off as converged."""
    from jitterlab.telemetry.transfer import MAX_FIT_MODES, FrequencyResponse

    f = np.linspace(0.01, 3.0, 6000)
    fk = 0.12 * 1.35 ** np.arange(12)                       # well separated modes, 0.12-2.9 Hz
    rk = 2e-4 * np.where(np.arange(12) % 3 == 0, 4.0, 1.0)  # of unequal strength
    modes = [(float(a), 0.01, float(r)) for a, r in zip(fk[fk < 2.9], rk[fk < 2.9])]
    h = frf_model(f, 1e-4, modes)
    fr = FrequencyResponse(f, h, h, np.ones_like(f), 100)
    fit = fit_modal_frf(fr)
    assert len(modes) > MAX_FIT_MODES and len(fit.modes) == MAX_FIT_MODES and fit.converged
    # the peaks it took are the most prominent of |H jω| (as the function finds them) ...
    pk, props = signal.find_peaks(np.log(np.abs(h * 2j * np.pi * f)), prominence=0.5)
    top = np.sort(f[pk[np.argsort(props["prominences"])[::-1][:MAX_FIT_MODES]]])
    true_f = np.array([m[0] for m in modes])
    nearest = [int(np.argmin(np.abs(true_f - m["frequency_hz"]))) for m in fit.modes]
    assert sorted(set(nearest)) == sorted(int(np.argmin(np.abs(true_f - t))) for t in top)
    # ... each fitted near its true mode; the unfitted neighbours' tails pull it a little
    # (measured: frequency within 0.25 %, damping within 7 %)
    for m, k in zip(fit.modes, nearest):
        assert m["frequency_hz"] == pytest.approx(true_f[k], rel=5e-3)
        assert m["damping_ratio"] == pytest.approx(0.01, rel=0.1)
    full = fit_modal_frf(fr, n_modes=len(modes))   # asked for all: all (a 35-parameter fit)
    assert len(full.modes) == len(modes) and full.converged
    stopped = fit_modal_frf(fr, n_modes=len(modes), max_nfev=2)
    assert not stopped.converged and stopped.n_evaluations <= 3


def _jacobian_by_columns(p, w, weight):
    """The fit's Jacobian assembled column by column from the textbook derivatives (complex
    columns, then real parts over imaginary parts): an independent assembly of the same sums."""
    n_modes = (p.size - 2) // 3
    jw = 1j * w
    invj = np.exp(p[0])
    delay = np.exp(-1j * w * p[-1])
    cols = np.empty((w.size, p.size), dtype=complex)
    cols[:, 0] = invj / jw
    total = invj / jw
    for k in range(n_modes):
        fk, zk, rk = np.exp(p[1 + 3 * k]), np.exp(p[2 + 3 * k]), p[3 + 3 * k]
        wk = 2 * np.pi * fk
        d = wk ** 2 - w ** 2 + 2j * zk * wk * w
        t = jw / d
        total = total + rk * t
        cols[:, 3 + 3 * k] = t
        cols[:, 1 + 3 * k] = -rk * t / d * (2 * wk + 2j * zk * w) * wk
        cols[:, 2 + 3 * k] = -rk * t / d * (2j * wk * w) * zk
    cols[:, :-1] *= delay[:, None]
    cols[:, -1] = -jw * total * delay
    cols *= weight[:, None]
    return np.concatenate([cols.real, cols.imag])


def test_jacobian_equals_the_column_by_column_assembly_to_the_bit():
    """The row-wise Jacobian (the fast one the fit uses) does per element the same floating-point
    operations as the column-wise assembly of the same derivatives, so it equals it exactly,
    layout included (C order, as scipy's trust-region step gets it); a fit that runs into its
    evaluation bound, where any difference of one ulp would grow over the iterations, takes
    the same path."""
    from jitterlab.telemetry.transfer import _model_terms, frf_jacobian

    rng = np.random.default_rng(3)
    w = 2 * np.pi * np.linspace(0.02, 4.5, 3000)
    weight = rng.uniform(0.1, 30.0, w.size) / 1e-5
    for n_modes in (1, 8):
        p = np.concatenate([[np.log(4e-7)],
                            np.ravel([[np.log(f), np.log(z), r] for f, z, r in
                                      zip(rng.uniform(0.1, 3.0, n_modes), rng.uniform(0.005, 0.5, n_modes),
                                          rng.uniform(-6e-5, 6e-5, n_modes))]), [0.07]])
        got = frf_jacobian(p, w, weight)
        ref = _jacobian_by_columns(p, w, weight)
        assert got.flags.c_contiguous and got.shape == ref.shape == (2 * w.size, p.size)
        assert np.array_equal(got, ref)
        # with the residuals' terms at the same p handed over (as the fit does): the same
        modes = [(np.exp(p[1 + 3 * k]), np.exp(p[2 + 3 * k]), p[3 + 3 * k]) for k in range(n_modes)]
        _, dens = _model_terms(w, 1j * w, w ** 2, np.exp(p[0]), modes)
        assert np.array_equal(frf_jacobian(p, w, weight, _terms=(np.exp(-1j * w * p[-1]), dens)), ref)


def test_the_fit_of_a_response_that_is_no_plant_keeps_its_parameters_physical():
    """Under pure feedback H1 estimates the controller's inverse, not a rigid body plus modes.
    Fitted to such a response (a PID with a roll-off, inverted, with 40 % scatter), the
    unbounded least squares walked to ζ = 706 and to a mode above the band; the bounded fit
    keeps every mode inside the fitted band and underdamped, and the delay causal and within
    one period at the band's top."""
    from jitterlab.telemetry.transfer import FrequencyResponse

    f = np.linspace(0.005, 5.0, 2000)
    s = 2j * np.pi * f
    rng = np.random.default_rng(1)
    k = (3e3 + 8e2 / s + 2e3 * s) / (1 + s / (2 * np.pi * 2.0))
    h = -1 / k * np.exp(0.4 * rng.standard_normal(f.size) + 0.4j * rng.standard_normal(f.size))
    fit = fit_modal_frf(FrequencyResponse(f, h, h, np.full(f.size, 0.9), 14))
    lo, hi = fit.band_hz
    assert len(fit.modes) == 8
    for m in fit.modes:
        assert lo <= m["frequency_hz"] <= hi
        assert 0 < m["damping_ratio"] < 1
    assert 0 <= fit.delay_s <= 1 / hi
