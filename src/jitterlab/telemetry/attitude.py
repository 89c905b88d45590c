"""Attitude from body rates: integration per contiguous segment, gyro bias and drift removed.

Integrating a rate gyro turns a constant bias b into a ramp b·t and a slowly drifting bias into
a parabola; jitter is the oscillation about that. Each contiguous segment is integrated with
the trapezoidal rule and a least-squares polynomial in time of order `detrend_order` is removed
(1: constant bias; 2, the default: bias plus linear bias drift). Outside segments the attitude
is NaN: nothing is integrated across a gap.

Offers
------
integrate_rates     (3, n) or (n,) rates [rad/s] -> attitude [rad], NaN outside segments
attitude_arcsec     the same in arcsec (the paper's unit)
"""

from __future__ import annotations

import numpy as np

from jitterlab.constants import ARCSEC
from jitterlab.errors import InputError

__all__ = ["integrate_rates", "attitude_arcsec"]


def _detrend_poly(t: np.ndarray, y: np.ndarray, order: int) -> np.ndarray:
    if order < 0 or t.size <= order + 1:
        return y - (np.mean(y, axis=-1, keepdims=True) if order >= 0 else 0.0)
    tn = (t - t.mean()) / max(np.ptp(t), 1e-300)  # scaled for a well-conditioned fit
    v = np.vander(tn, order + 1)
    coef, *_ = np.linalg.lstsq(v, y.T, rcond=None)
    return y - (v @ coef).T


def integrate_rates(t, rates, segments=None, detrend_order: int = 2) -> np.ndarray:
    """Integrate body rates to attitude, per segment, removing bias and drift.

    Parameters
    ----------
    t : ndarray (n,) [s]
    rates : ndarray (3, n) or (n,) [rad/s]
    segments : list of (i0, i1), optional
        Contiguous index ranges to integrate (e.g. `Telemetry.segments()`); default the whole
        record, which must then be finite.
    detrend_order : int
        Order of the polynomial in time removed from each segment's angle (>= 0).

    Returns
    -------
    ndarray, same shape as `rates` [rad]
        Attitude about each axis, NaN outside the segments.

    References
    ----------
    Foster et al. (1995): "the gyro data, available every second, were integrated and resolved
    into the principal spacecraft coordinates".

    Examples
    --------
    A 0.1 Hz oscillation of 0.1 arcsec amplitude on top of a 1e-7 rad/s gyro bias:

    >>> t = np.arange(0.0, 600.0, 0.1)
    >>> w = 2 * np.pi * 0.1
    >>> rate = 0.1 * ARCSEC * w * np.cos(w * t) + 1e-7
    >>> theta = attitude_arcsec(t, rate)
    >>> round(float(np.std(theta) * np.sqrt(2)), 3)   # amplitude from the rms
    0.1
    """
    t = np.asarray(t, float)
    r = np.asarray(rates, float)
    one = r.ndim == 1
    r2 = r[None, :] if one else r
    if r2.shape[-1] != t.size:
        raise InputError(f"rates: expected {t.size} samples along the last axis, got shape {r.shape}")
    if segments is None:
        if not np.all(np.isfinite(r2)):
            raise InputError("rates: NaN/inf present; pass segments of valid samples")
        segments = [(0, t.size)]
    out = np.full_like(r2, np.nan)
    for i0, i1 in segments:
        if i1 - i0 < 2:
            continue
        tt = t[i0:i1]
        rr = r2[:, i0:i1]
        ang = np.concatenate([np.zeros((rr.shape[0], 1)),
                              np.cumsum(0.5 * (rr[:, 1:] + rr[:, :-1]) * np.diff(tt), axis=1)], axis=1)
        out[:, i0:i1] = _detrend_poly(tt, ang, detrend_order)
    return out[0] if one else out


def attitude_arcsec(t, rates, segments=None, detrend_order: int = 2) -> np.ndarray:
    """`integrate_rates` in arcsec."""
    return integrate_rates(t, rates, segments, detrend_order) / ARCSEC
