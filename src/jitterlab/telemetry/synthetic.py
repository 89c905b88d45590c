"""Synthetic telemetry with known truth, for tests, benchmarks and examples.

Offers
------
modal_free_decay    sum of damped sinusoids on m outputs (exact)
modal_ambient       modes driven by white noise (exact zero-order-hold discretisation)
TRUTH_HST           the reference modes of the HST forensics case: 0.100 / 0.120 / 0.600 Hz, ζ 0.5–1 %
"""

from __future__ import annotations

import numpy as np
from scipy import signal

__all__ = ["modal_free_decay", "modal_ambient", "synthetic_telemetry", "TRUTH_HST", "SHAPES_HST"]

#: (frequency [Hz], damping ratio): the paper's 0.1 Hz pair (the two arrays' out-of-plane
#: bending, 10-20 % apart, paper Fig. 9 / 22) and the 0.6 Hz V3 mode. Chosen to match the paper.
TRUTH_HST = ((0.100, 0.010), (0.120, 0.007), (0.600, 0.005))
#: Mode shapes on (V1, V2, V3) rates: 0.1 Hz mostly V1/V2, 0.6 Hz in V3 (paper: "dominant
#: frequencies of approximately 0.1 Hz for the V1 and V2 axes and 0.6 Hz for the V3 axis").
SHAPES_HST = np.array([[0.6, 0.4, 0.1], [0.8, 0.6, 0.2], [0.3, 0.2, 1.0]])


def modal_free_decay(t, modes=TRUTH_HST, shapes=SHAPES_HST, amplitudes=None, phases=None) -> np.ndarray:
    """Free decay y (m, n) = Σ_k φ_k a_k e^(−ζ_k ω_k t) cos(ω_dk t + p_k).

    Examples
    --------
    >>> y = modal_free_decay(np.array([0.0]))
    >>> y.shape
    (3, 1)
    """
    t = np.asarray(t, float)
    shapes = np.asarray(shapes, float)
    amps = np.ones(len(modes)) if amplitudes is None else np.asarray(amplitudes, float)
    ph = np.zeros(len(modes)) if phases is None else np.asarray(phases, float)
    y = np.zeros((shapes.shape[0], t.size))
    for k, (f, z) in enumerate(modes):
        w = 2 * np.pi * f
        wd = w * np.sqrt(1 - z * z)
        y += shapes[:, k:k + 1] * (amps[k] * np.exp(-z * w * t) * np.cos(wd * t + ph[k]))[None, :]
    return y


def modal_ambient(n: int, fs: float, modes=TRUTH_HST, shapes=SHAPES_HST, seed: int = 0,
                  amplitudes=None) -> np.ndarray:
    """Response (m, n) of modal rate outputs to independent white-noise modal forces.

    Each mode is ``q'' + 2ζω q' + ω² q = w(t)``; the output is the modal *rate* q' (gyros see
    rates), discretised exactly for a zero-order-hold input.

    Examples
    --------
    >>> modal_ambient(1000, 10.0).shape
    (3, 1000)
    """
    rng = np.random.default_rng(seed)
    shapes = np.asarray(shapes, float)
    amps = np.ones(len(modes)) if amplitudes is None else np.asarray(amplitudes, float)
    y = np.zeros((shapes.shape[0], n))
    for k, (f, z) in enumerate(modes):
        w = 2 * np.pi * f
        num, den = [1.0, 0.0], [1.0, 2 * z * w, w * w]
        bd, ad, _ = signal.cont2discrete((num, den), 1.0 / fs, method="zoh")
        q = signal.lfilter(np.ravel(bd), ad, rng.standard_normal(n + 2000))[2000:]
        q /= np.std(q)
        y += shapes[:, k:k + 1] * (amps[k] * q)[None, :]
    return y


def synthetic_telemetry(duration_s: float = 6000.0, fs: float = 10.0, sunset_s: float = 1500.0,
                        sunrise_s: float = 3600.0, rate_amplitude: float = 3e-7, noise: float = 2e-9,
                        bias=(1e-7, -5e-8, 2e-8), modes=TRUTH_HST, shapes=SHAPES_HST, seed: int = 0) -> dict:
    """A telemetry record with known truth: free decays of `modes` starting at each terminator.

    Body rates [rad/s] ``v1, v2, v3`` = gyro bias + white noise (`noise` rms) + at each terminator
    a free decay of every mode with modal rate amplitude `rate_amplitude` (3e-7 rad/s at 0.1 Hz is
    a 0.1 arcsec attitude oscillation, the paper's amplitude); ``sun`` 1 by day, 0 by night with
    8.5-s linear penumbrae (the paper's value). Returns a dict of columns (``t`` [s], ...).

    Examples
    --------
    >>> d = synthetic_telemetry(duration_s=100.0, fs=1.0, sunset_s=50.0, sunrise_s=80.0)
    >>> sorted(d), d["t"].size
    (['sun', 't', 'v1', 'v2', 'v3'], 100)
    """
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / fs)
    y = np.zeros((3, t.size))
    for k, t0 in enumerate((sunset_s, sunrise_s)):
        if t0 is None or t0 >= duration_s:
            continue
        m = t >= t0
        ph = rng.uniform(0, 2 * np.pi, len(modes))
        amps = rate_amplitude * (1.0 if k == 0 else 0.7) * np.ones(len(modes))
        y[:, m] += modal_free_decay(t[m] - t0, modes, shapes, amps, ph)
    y += np.asarray(bias, float)[:, None] + noise * rng.standard_normal(y.shape)
    pen = 8.5
    sun = np.ones_like(t)
    sun = np.where((t >= sunset_s) & (t < sunrise_s), 0.0, sun)
    sun = np.where((t >= sunset_s - pen) & (t < sunset_s), (sunset_s - t) / pen, sun)
    sun = np.where((t >= sunrise_s - pen) & (t < sunrise_s), (t - (sunrise_s - pen)) / pen, sun)
    return {"t": t, "v1": y[0], "v2": y[1], "v3": y[2], "sun": sun}
