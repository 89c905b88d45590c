"""Gradient metrics of a boom cross-section over an orbit (the paper's Figs. 18-20).

The gradient is the hottest minus the coolest boom node at each time (the paper: "the
difference in these temperature extremes"). After sun entry it rises from its eclipse value
toward a peak; the metrics below describe that rise.

Offers
------
cross_section_gradient(T)           hottest − coolest node [K] per time
gradient_rate(t, g)                 dg/dt [K/s] (second-order finite differences)
sun_entry_metrics(t, g, t_light, period)   peak, 10→90 % rise time, rate, value 30 s after first
                                    light, quarter-sine equivalent build-up time and fit error
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["cross_section_gradient", "gradient_rate", "sun_entry_metrics"]


def cross_section_gradient(T) -> np.ndarray:
    """Hottest minus coolest node [K] at each time.

    Parameters
    ----------
    T : array_like (m, k) [K]

    Examples
    --------
    >>> cross_section_gradient([[300.0, 310.0, 305.0]])
    array([10.])
    """
    T = np.asarray(T, dtype=float)
    return T.max(axis=-1) - T.min(axis=-1)


def gradient_rate(t, g) -> np.ndarray:
    """Time derivative dg/dt [K/s] on a possibly non-uniform grid (numpy.gradient, 2nd order).

    Examples
    --------
    >>> t = np.linspace(0.0, 10.0, 101)
    >>> bool(np.allclose(gradient_rate(t, 3.0 * t), 3.0))
    True
    """
    return np.gradient(np.asarray(g, dtype=float), np.asarray(t, dtype=float))


def _crossing(t, g, level, start):
    """First time after index `start` where g reaches `level` (linear interpolation)."""
    above = np.flatnonzero(g[start:] >= level)
    if above.size == 0:
        return math.nan
    k = start + int(above[0])
    if k == 0 or g[k - 1] >= level:
        return float(t[k])
    return float(t[k - 1] + (level - g[k - 1]) * (t[k] - t[k - 1]) / (g[k] - g[k - 1]))


def sun_entry_metrics(t, g, t_light: float, *, window: float = 1200.0) -> dict:
    """Metrics of the gradient build-up after sun entry.

    Parameters
    ----------
    t : ndarray (m,) [s]
    g : ndarray (m,) [K]
        Gradient (hottest − coolest).
    t_light : float [s]
        First light at sun entry (end of umbra, start of the penumbra ramp).
    window : float [s]
        The peak is searched in [t_light, t_light + window].

    Returns
    -------
    dict
        ``peak_K``, ``peak_time_after_light_s``, ``base_K`` (gradient at first light),
        ``rise_time_s`` (10 % → 90 % of base → peak), ``t10_after_light_s``,
        ``t90_after_light_s``, ``gradient_30s_after_light_K``, ``max_rate_K_per_s`` (largest
        dg/dt in the window), ``quarter_sine_buildup_s`` (T_b of the quarter sine
        base + Δ sin(π t / (2 T_b)) with the same 90 % time) and ``quarter_sine_rms_fraction``
        (rms deviation from it over [0, T_b], relative to Δ).

    Examples
    --------
    A gradient that is exactly a quarter sine of 60 s:

    >>> t = np.linspace(-10.0, 300.0, 3101)
    >>> g = np.where(t < 0, 0.0, np.where(t < 60, 30 * np.sin(np.pi * t / 120), 30.0))
    >>> m = sun_entry_metrics(t, g, 0.0)
    >>> round(m["quarter_sine_buildup_s"], 1), m["quarter_sine_rms_fraction"] < 1e-3
    (60.0, True)
    """
    t = np.asarray(t, dtype=float)
    g = np.asarray(g, dtype=float)
    i0 = int(np.searchsorted(t, t_light))
    i1 = int(np.searchsorted(t, t_light + window, side="right"))
    seg = slice(i0, max(i1, i0 + 2))
    base = float(np.interp(t_light, t, g))
    k_peak = i0 + int(np.argmax(g[seg]))
    peak = float(g[k_peak])
    rise = peak - base
    rate = gradient_rate(t, g)
    out = {
        "peak_K": peak,
        "peak_time_after_light_s": float(t[k_peak] - t_light),
        "base_K": base,
        "gradient_30s_after_light_K": float(np.interp(t_light + 30.0, t, g)),
        "max_rate_K_per_s": float(np.max(rate[seg])),
    }
    if rise <= 0:
        out.update(rise_time_s=math.nan, t10_after_light_s=math.nan, t90_after_light_s=math.nan,
                   quarter_sine_buildup_s=math.nan, quarter_sine_rms_fraction=math.nan)
        return out
    t10 = _crossing(t, g, base + 0.1 * rise, i0)
    t90 = _crossing(t, g, base + 0.9 * rise, i0)
    # quarter sine with the same 90 % time: sin(π x / 2) = 0.9 at x = (2/π) asin 0.9
    x90 = 2.0 / math.pi * math.asin(0.9)
    Tb = (t90 - t_light) / x90
    tt = np.linspace(t_light, t_light + Tb, 200)
    model = base + rise * np.sin(0.5 * math.pi * (tt - t_light) / Tb)
    rms = float(np.sqrt(np.mean((np.interp(tt, t, g) - model) ** 2)) / rise)
    out.update(rise_time_s=t90 - t10, t10_after_light_s=t10 - t_light, t90_after_light_s=t90 - t_light,
               quarter_sine_buildup_s=Tb, quarter_sine_rms_fraction=rms)
    return out
