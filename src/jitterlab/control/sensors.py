"""Sensor and actuator models of the pointing loop (all parameters EST, hst-parameters.md §2.4).

Sensors: FGS-derived attitude with white noise σ_θ per sample and an optional quantisation
step; rate gyros with angle random walk N [rad/√s] (white rate noise σ_ω = N/√T per sample),
an optional quantisation step, and any number of skewed input axes. Actuators: a reaction wheel
per body axis with a torque limit, command quantisation, first-order torque loop (linear, in
the controller chain: `jitterlab.control.controllers.design_controller`) and Coulomb bearing
friction (in the step-by-step loop of `jitterlab.control.simulate`).

Offers
------
quantize        round to a step (mid-tread), identity for step 0
saturate        clip to ±limit
sensor_noise    white attitude / rate noise histories from a `SensorConfig`
rate_noise_std  σ_ω = N/√T, the white rate noise per sample of an angle random walk
scenario_gyro_arw   a scenario's gyro angle random walk (SensorConfig's default without one)
gyro_rates      project body rates on gyro input axes

References
----------
- IEEE Std 952-1997, *Specification format for single-axis interferometric fiber optic gyros*
  (angle random walk and its white-rate-noise equivalent σ = N/√T).
"""

from __future__ import annotations

import numpy as np

from jitterlab.control.config import SensorConfig

__all__ = ["quantize", "saturate", "sensor_noise", "gyro_rates", "rate_noise_std", "scenario_gyro_arw"]


def rate_noise_std(gyro_arw: float, dt: float) -> float:
    """White rate noise per sample σ_ω = N/√T [rad/s] of an angle random walk N [rad/√s] sampled
    every T = `dt` [s] (IEEE Std 952-1997).

    Examples
    --------
    >>> round(rate_noise_std(1e-6, 0.01), 12)
    1e-05
    """
    return float(gyro_arw / np.sqrt(dt))


def scenario_gyro_arw(scenario) -> float:
    """The gyro angle random walk [rad/√s] of `scenario` (``control.sensors.gyro_arw``), or
    `SensorConfig`'s default where the scenario has no control table."""
    sensors = getattr(getattr(scenario, "control", None), "sensors", None)
    return float(sensors.gyro_arw if sensors is not None else SensorConfig().gyro_arw)


def quantize(x, step: float):
    """Mid-tread quantiser: ``step * round(x / step)``; the identity for ``step == 0``.

    Examples
    --------
    >>> quantize(np.array([0.04, 0.06, -0.26]), 0.1).round(12).tolist()
    [0.0, 0.1, -0.3]
    """
    x = np.asarray(x, dtype=float)
    return x if step == 0 else step * np.round(x / step)


def saturate(x, limit: float):
    """Clip to ±`limit`.

    Examples
    --------
    >>> saturate(np.array([-2.0, 0.5, 3.0]), 1.0).tolist()
    [-1.0, 0.5, 1.0]
    """
    return np.clip(np.asarray(x, dtype=float), -limit, limit)


def sensor_noise(sensors: SensorConfig, n: int, dt: float, seed: int | None = None, n_draw: int | None = None):
    """White attitude and rate noise per axis.

    With `n_draw` > `n` the noise is that of an `n_draw`-sample record, of which the first `n`
    samples are returned: a shorter simulation with the same seed flies the first part of the
    longer one, sample for sample.

    Parameters
    ----------
    sensors : SensorConfig
    n : int
        Samples.
    dt : float [s]
        Sample interval.
    seed : int, optional
        Default ``sensors.seed``.
    n_draw : int, optional
        Length of the record whose noise this is (default `n`).

    Returns
    -------
    n_theta : ndarray (n, 3) [rad]
    n_omega : ndarray (n, 3) [rad/s]

    Examples
    --------
    >>> from jitterlab.control.config import SensorConfig
    >>> nt, no = sensor_noise(SensorConfig(gyro_arw=1e-6, fgs_noise=1e-8), 100000, 0.025, seed=1)
    >>> round(float(no.std() * np.sqrt(0.025) / 1e-6), 2), round(float(nt.std() / 1e-8), 2)
    (1.0, 1.0)
    >>> s_nt, s_no = sensor_noise(SensorConfig(gyro_arw=1e-6, fgs_noise=1e-8), 100, 0.025, seed=1, n_draw=100000)
    >>> bool(np.array_equal(s_nt, nt[:100]) and np.array_equal(s_no, no[:100]))
    True
    """
    rng = np.random.default_rng(sensors.seed if seed is None else seed)
    m = max(int(n), int(n_draw or 0))
    n_theta = rng.standard_normal((m, 3))[:n] * sensors.fgs_noise
    n_omega = rng.standard_normal((m, 3))[:n] * rate_noise_std(sensors.gyro_arw, dt)
    return n_theta, n_omega


def gyro_rates(omega_B, axes):
    """Rates along gyro input axes: g = ω_B · a_j (axes normalised).

    Parameters
    ----------
    omega_B : ndarray (N, 3) [rad/s]
    axes : array_like (m, 3)

    Examples
    --------
    >>> gyro_rates(np.array([[1.0, 2.0, 0.0]]), [[1, 1, 0]]).round(6).tolist()
    [[2.12132]]
    """
    a = np.atleast_2d(np.asarray(axes, dtype=float))
    a = a / np.linalg.norm(a, axis=1)[:, None]
    return np.asarray(omega_B, dtype=float) @ a.T
