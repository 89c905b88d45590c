"""Open-loop transition response of the coupled free-free vehicle to array loads (paper
"Analytical Modeling of Transitional Disturbances", Figs. 21-22, Eqs. 10-11).

Loads on named DOFs of a `jitterlab.modal.ModalModel` become generalised forces Φ_loadsᵀ F(t);
the modal equations are integrated exactly for piecewise-linear forces by the structure stage's
first-order-hold recursion (`jitterlab.structure.transient.modal_foh_response`); the c.g. rates
are Φ_cg,rot q̇ (Eq. 11).

Thermal and mechanism loads are internal to the vehicle. The booms' thermal curvature is applied
as its consistent loads, end moments at the tip and (reacted) at the root of each boom, which
are self-equilibrated by construction. The paper's quarter-sine tip forces have their reaction
at the boom root; it does no work on a rigid-body motion, so applying the loads
"self-equilibrated" is done by zeroing their generalised force on the rigid-body modes (the
flexible work of the root reaction, at the stiff drum, is neglected). With
``self_equilibrated=False`` the tip forces act alone, as written in the paper's Eq. (3), and
the vehicle also drifts.

Offers
------
quarter_sine_loads(...)       the paper's quarter-sine tip forces over 60 s (Fig. 21)
thermal_transition_loads(...) the physics-derived boom end moments around sun entry
TransitionResult              c.g. rates and their peaks, dominant frequencies, beat period
transition_response(...)      loads on a ModalModel -> TransitionResult
dominant_frequency(t, x)      the spectral peak of a record [Hz]
beat_period(t, x, f0)         the period of the envelope of a record near f0 [s]
mode_split_beat_period(...)   1/Δf of the two modes that dominate an axis

References
----------
Foster, Tinker, Nurre & Till 1995: Eqs. (10)-(11), Figs. 21-22; V1 response about two orders of
magnitude below V2/V3 for out-of-plane tip forces; beating from a 10 % frequency split.
Boley, B. A., "Thermally induced vibrations of beams", J. Aero. Sci. 23 (1956) 179-181.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.signal

from jitterlab.constants import ARCSEC
from jitterlab.errors import InputError
from jitterlab.loads.config import BOOMS, LoadsConfig
from jitterlab.loads.mechanisms import BoomThermal, boom_case, quarter_sine, section_EI
from jitterlab.loads.thermoelastic import (cosine_section, equivalent_tip_force, section_properties,
                                          thermal_load_columns, tip_deflection, tip_force_columns)

__all__ = [
    "quarter_sine_loads",
    "thermal_transition_loads",
    "TransitionResult",
    "transition_response",
    "dominant_frequency",
    "beat_period",
    "mode_split_beat_period",
    "AXES",
]

AXES = ("V1", "V2", "V3")


def merge_columns(parts):
    """Join (names, loads) column sets of several wings (names are unique per wing)."""
    names = tuple(n for p in parts for n in p[0])
    arrays = [p[1] for p in parts if len(p[0])]
    return names, (np.column_stack(arrays) if arrays else np.zeros((0, 0)))


def quarter_sine_loads(t, cfg: LoadsConfig, EI: float | None = None):
    """The paper's transition loads: at every boom tip, the equivalent tip force of the boom's
    gradient, built up as a quarter sine over `transition_rise_time` (Fig. 21).

    A gradient ΔT (hottest − coldest) on a closed tube is T₁ = ΔT/2 in T₀ + T₁ cos φ, so
    κ = α ΔT / (2R), δ = −κ L²/2 and F = 3 EI δ / L³, directed away from the Sun. Seams-toward
    booms get `seams_toward_ratio` of the gradient.

    Parameters
    ----------
    t : array_like (nt,) [s]
        From sun entry.
    cfg : LoadsConfig
    EI : float [N·m²], optional
        Boom bending stiffness (default: the FE beam's, ``cfg.section_EI`` with the knockdown,
        else the closed tube of `section_radius`, `section_wall`).

    Returns
    -------
    names : tuple of str
    loads : ndarray (nt, k) [N]

    Examples
    --------
    >>> from jitterlab.loads.config import LoadsConfig
    >>> names, F = quarter_sine_loads([0.0, 60.0], LoadsConfig())   # seams away: aft
    >>> i = names.index('+V2/aft/boom-inboard-tip:V3')
    >>> round(float(F[0, i]), 3), round(float(F[1, i]), 3)
    (0.0, -0.666)
    """
    t = np.asarray(t, dtype=float)
    R = cfg.section_radius
    if EI is None:
        phi, arc, r, h, _ = cosine_section(360, R, cfg.section_wall, 0.0, 0.0)
        EI = float(section_EI(cfg, section_properties(phi, arc, r, h, cfg.boom_modulus).EI)[0, 0])
    shape = quarter_sine(t, cfg.transition_rise_time)
    forces = {}
    w = cfg.wing
    for bl in cfg.blankets:
        for bm in BOOMS:
            b = f"{w}/{bl}/{bm}"
            ratio = 1.0 if boom_case(b, cfg) == "seams_away" else cfg.seams_toward_ratio
            kappa = cfg.boom_expansion * 0.5 * cfg.transition_gradient * ratio / R
            F0 = float(equivalent_tip_force(EI, tip_deflection(kappa, cfg.boom_length), cfg.boom_length))
            forces[b] = np.column_stack([F0 * shape, np.zeros_like(t)])
    return tip_force_columns(forces, cfg, t.size)


def thermal_transition_loads(t, thermal: BoomThermal, t_entry: float, cfg: LoadsConfig, *,
                             form: str = "consistent"):
    """Physics-derived transition loads: the booms' thermal curvature (from node temperatures)
    at times `t_entry + t`, relative to its value at ``t_entry + t[0]``, as the consistent end
    moments ±EI κ at each boom's tip and root (`thermoelastic.thermal_load_columns`; with
    ``form="tip_force"`` the paper's equivalent tip forces instead, for comparison).

    Returns
    -------
    names : tuple of str
    loads : ndarray (nt, k) [N·m, or N for the tip forces]
    """
    t = np.asarray(t, dtype=float)
    return thermal_load_columns(thermal, cfg, t_entry + t, form=form, relative_to=t_entry + t[0])


def dominant_frequency(t, x, f_min: float = 0.02) -> float:
    """Frequency [Hz] of the largest spectral peak of `x` above `f_min` (Hann window, linear
    trend removed, 8× zero padding, parabolic peak interpolation).

    Examples
    --------
    >>> t = np.arange(0.0, 300.0, 0.05)
    >>> round(dominant_frequency(t, np.sin(2 * np.pi * 0.1 * t)), 4)
    0.1
    """
    t = np.asarray(t, dtype=float)
    x = scipy.signal.detrend(np.asarray(x, dtype=float))
    dt = t[1] - t[0]
    n = 8 * len(x)
    X = np.abs(np.fft.rfft(x * np.hanning(len(x)), n))
    f = np.fft.rfftfreq(n, dt)
    X[f < f_min] = 0.0
    k = int(np.argmax(X))
    if 0 < k < len(X) - 1 and X[k] > 0:
        a, b, c = np.log(X[k - 1] + 1e-300), np.log(X[k]), np.log(X[k + 1] + 1e-300)
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
        return float(f[k] + shift * (f[1] - f[0]))
    return float(f[k])


def beat_period(t, x, f0: float, band: float = 0.4) -> float:
    """Period [s] of the beating of `x` near `f0`: the dominant period of its envelope.

    The record is band-passed to f0·(1 ± band) in the frequency domain, its Hilbert envelope is
    taken, and the dominant frequency f_b (between 2/T and f0/2) of its logarithm, less the
    linear trend of a damped decay, gives 1/f_b.
    NaN if the record is shorter than two beats or shows none.

    Examples
    --------
    >>> t = np.arange(0.0, 600.0, 0.05)
    >>> x = np.sin(2 * np.pi * 0.10 * t) + np.sin(2 * np.pi * 0.11 * t)
    >>> round(beat_period(t, x, 0.105), 0)
    100.0
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    dt = t[1] - t[0]
    T = t[-1] - t[0]
    X = np.fft.rfft(x - x.mean())
    f = np.fft.rfftfreq(len(x), dt)
    X[(f < f0 * (1 - band)) | (f > f0 * (1 + band))] = 0.0
    xb = np.fft.irfft(X, len(x))
    env = np.abs(scipy.signal.hilbert(xb))
    # drop the ends (filter edge effects), then find the envelope's periodicity
    edge = max(1, int(len(env) * 0.05))
    te, ee = t[edge:-edge], env[edge:-edge]
    if te.size < 16 or np.ptp(ee) < 1e-3 * np.max(ee):
        return float("nan")
    # damping makes the envelope decay: work on its logarithm with the linear trend (the
    # exponential decay) removed, so that only the beating remains periodic
    le = np.log(np.maximum(ee, 1e-12 * np.max(ee)))
    le = scipy.signal.detrend(le)
    fb = dominant_frequency(te, le, f_min=2.0 / T)
    if not (2.0 / T <= fb <= 0.5 * f0):
        return float("nan")
    return 1.0 / fb


def mode_split_beat_period(model, axis: str = "V2") -> dict:
    """1/|f₁ − f₂| of the two flexible modes with the largest c.g. rotation about `axis`.

    Returns
    -------
    dict
        ``frequencies_hz`` [f₁, f₂], ``labels``, ``beat_period_s``.
    """
    row = 3 + AXES.index(axis)
    flex = ~model.rigid_mask()
    w = np.abs(np.asarray(model.phi_cg)[row]) * flex
    if np.count_nonzero(w) < 2:
        return {"frequencies_hz": [], "labels": [], "beat_period_s": None}
    i, j = np.argsort(w)[-2:][::-1]
    f1, f2 = float(model.frequencies_hz[i]), float(model.frequencies_hz[j])
    return {"frequencies_hz": [f1, f2], "labels": [model.labels[i], model.labels[j]],
            "beat_period_s": 1.0 / abs(f1 - f2) if f1 != f2 else None}


@dataclasses.dataclass(frozen=True)
class TransitionResult:
    """Open-loop c.g. response to a transition.

    Attributes
    ----------
    time : ndarray (nt,) [s]
    rate : ndarray (nt, 3) [rad/s]
        c.g. rotation rates about V1, V2, V3.
    peak_rate_arcsec_s : dict
        V1..V3 -> max |rate| [arcsec/s].
    dominant_frequency_hz : dict
        V1..V3 -> spectral peak [Hz].
    beat_period_s : float
        Envelope period of the V2 rate (NaN if none).
    unmapped_load_dofs : tuple of str
        Load names the model does not have (their loads were not applied).
    """

    time: np.ndarray
    rate: np.ndarray
    peak_rate_arcsec_s: dict
    dominant_frequency_hz: dict
    beat_period_s: float
    unmapped_load_dofs: tuple

    @property
    def summary(self) -> dict:
        """The ``transition`` part of ``loads --json``."""
        return {"peak_rate_arcsec_s": dict(self.peak_rate_arcsec_s),
                "dominant_frequency_hz": dict(self.dominant_frequency_hz),
                "beat_period_s": None if not np.isfinite(self.beat_period_s) else float(self.beat_period_s),
                "unmapped_load_dofs": list(self.unmapped_load_dofs)}


def transition_response(model, t, names, loads, *, self_equilibrated: bool = True,
                        beat_axis: str | None = "V2") -> TransitionResult:
    """Open-loop response of a `ModalModel` to loads on named DOFs (paper Eqs. 10-11).

    Parameters
    ----------
    model : jitterlab.modal.ModalModel
    t : array_like (nt,) [s]
        Uniform times.
    names : sequence of str (k,)
        Load DOF names (columns of `loads`).
    loads : array_like (nt, k) [N or N·m]
        Linear between samples.
    self_equilibrated : bool
        Zero the rigid-body modes' generalised forces (internal loads; see module docstring).
    beat_axis : str or None
        Axis whose envelope gives `beat_period_s` (None: not computed, NaN).

    Returns
    -------
    TransitionResult

    Raises
    ------
    InputError
        Non-uniform time grid, mismatched shapes, or no load DOF known to the model.
    """
    from jitterlab.structure.transient import modal_foh_response

    t = np.asarray(t, dtype=float)
    loads = np.asarray(loads, dtype=float)
    if t.ndim != 1 or t.size < 8:
        raise InputError("transition time grid: expected at least 8 samples")
    h = t[1] - t[0]
    if not (h > 0 and np.allclose(np.diff(t), h, rtol=1e-6, atol=1e-9)):
        raise InputError("transition time grid: expected a uniform, increasing grid")
    if loads.shape != (t.size, len(names)):
        raise InputError(f"transition loads: expected shape ({t.size}, {len(names)}), got {loads.shape}")
    known = set(model.load_dofs)
    use = [i for i, n in enumerate(names) if n in known]
    unmapped = tuple(n for n in names if n not in known)
    if not use:
        raise InputError(f"transition loads: none of the load DOFs ({', '.join(names[:4])}, ...) is in the "
                         f"structural model (it has {', '.join(model.load_dofs[:4])}, ...)")
    idx = model.load_index([names[i] for i in use])
    f = loads[:, use] @ np.asarray(model.phi_loads)[idx]
    if self_equilibrated:
        f[:, model.rigid_mask()] = 0.0
    _, qd = modal_foh_response(model.omega, model.damping_ratio, h, f)
    rate = qd @ np.asarray(model.phi_cg)[3:6].T
    peaks = {ax: float(np.max(np.abs(rate[:, i])) / ARCSEC) for i, ax in enumerate(AXES)}
    dom = {ax: dominant_frequency(t, rate[:, i]) if np.any(rate[:, i] != 0) else float("nan")
           for i, ax in enumerate(AXES)}
    bp = float("nan")
    if beat_axis is not None and np.isfinite(dom[beat_axis]):
        bp = beat_period(t, rate[:, AXES.index(beat_axis)], dom[beat_axis])
    return TransitionResult(time=t, rate=rate, peak_rate_arcsec_s=peaks, dominant_frequency_hz=dom,
                            beat_period_s=bp, unmapped_load_dofs=unmapped)
