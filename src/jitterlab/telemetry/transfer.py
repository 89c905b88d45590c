"""Transfer-function test: frequency response from a commanded torque to the gyro rate, and a
modal fit of it (the paper's on-orbit test that informed the final compensator).

H1 = G_uy / G_uu (unbiased by output noise), H2 = G_yy / G_yu (unbiased by input noise),
coherence γ² = |G_uy|² / (G_uu G_yy) = H1/H2. The fit model for torque about one axis to the
rate about the same axis is a rigid body plus lightly damped modes,

    H(jω) = [1/(J jω) + Σ_k r_k jω / (ω_k² − ω² + 2 j ζ_k ω_k ω)] e^(−jωτ),

fitted by weighted non-linear least squares (weights γ²/(1 − γ²), the inverse variance of H1)
from peak-picking initial values. The delay τ is fitted too: a sampled torque command is held
(zero-order hold, half a sample of delay) and flight software adds computation delay; without
it a 0.6 Hz mode at 4 Hz sampling would be biased by tenths of a percent. The result's ``modes`` (frequency, damping) can replace a
model's in a scenario.

Offers
------
frf_estimate     u, y -> `FrequencyResponse` (H1, H2, coherence)
fit_modal_frf    FrequencyResponse -> `ModalFit`
frf_model        the fit's model H(jω)
frf_jacobian     the Jacobian of the fit's weighted residuals
FrequencyResponse, ModalFit

References
----------
Bendat & Piersol, Random Data, 4th ed. (2010), ch. 9 (H1, H2, coherence, their variances).
Foster et al. (1995): "an on-orbit transfer-function test was only partially completed ... useful,
however, in design of the final or phase 3 compensator".
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import optimize, signal

from jitterlab.errors import InputError

__all__ = ["FrequencyResponse", "frf_estimate", "ModalFit", "fit_modal_frf", "frf_model", "frf_jacobian",
           "MAX_FIT_MODES"]

#: Peaks a transfer-function fit takes by default (the most prominent). A flight record's H1
#: under feedback shows many small peaks; each adds three parameters, and the fit's cost grows
#: with their number squared per iteration and with its iterations (22 peaks of one 10 Hz orbit
#: of hst-1990 with the mechanisms in the loop: 68 parameters, 2000 evaluations without
#: converging, 50 s). A test that injects its signal shows its few modes well inside this, and
#: its fit converges in a few evaluations (6 for the tests' injected records), far inside the
#: default bound of 300; a fit that has not converged by then is reported so, not waited for.
MAX_FIT_MODES = 8


@dataclasses.dataclass(frozen=True)
class FrequencyResponse:
    """Estimated frequency response.

    Attributes
    ----------
    frequency_hz : ndarray (nf,)
    h1, h2 : ndarray complex (nf,)   [output unit / input unit], e.g. (rad/s)/(N m)
    coherence : ndarray (nf,)        0..1
    n_averages : int
    """

    frequency_hz: np.ndarray
    h1: np.ndarray
    h2: np.ndarray
    coherence: np.ndarray
    n_averages: int


def frf_estimate(u, y, fs: float, nperseg: int, overlap: float = 0.5, window="hann") -> FrequencyResponse:
    """H1, H2 and coherence from input `u` (torque) and output `y` (rate), Welch-averaged.

    Examples
    --------
    A pure gain of 2 with independent output noise: H1 ≈ 2, coherence < 1.

    >>> rng = np.random.default_rng(0)
    >>> u = rng.standard_normal(20000)
    >>> fr = frf_estimate(u, 2 * u + 0.5 * rng.standard_normal(u.size), 1.0, 256)
    >>> bool(np.allclose(fr.h1[1:].real, 2, atol=0.1)), bool(np.all(fr.coherence[1:] > 0.9))
    (True, True)
    """
    u = np.asarray(u, float)
    y = np.asarray(y, float)
    if u.shape != y.shape or u.ndim != 1:
        raise InputError("transfer function: input and output must be 1-D records of equal length")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise InputError("transfer function: input and output must be finite (use a contiguous segment)")
    nperseg = int(nperseg)
    if nperseg > u.size:
        raise InputError(f"transfer function: nperseg {nperseg} exceeds the record ({u.size} samples)")
    nov = int(overlap * nperseg)
    kw = dict(fs=fs, window=window, nperseg=nperseg, noverlap=nov, detrend="constant")
    f, guu = signal.welch(u, **kw)
    _, gyy = signal.welch(y, **kw)
    _, guy = signal.csd(u, y, **kw)  # conj(U) Y
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = guy / guu
        h2 = gyy / np.conj(guy)
        coh = np.abs(guy) ** 2 / (guu * gyy)
    navg = (u.size - nov) // (nperseg - nov)
    return FrequencyResponse(frequency_hz=f, h1=h1, h2=h2, coherence=np.nan_to_num(np.clip(coh, 0, 1)),
                             n_averages=int(navg))


def frf_model(f_hz, inv_inertia: float, modes) -> np.ndarray:
    """Rate-per-torque model: 1/(J jω) + Σ r jω/(ω_k² − ω² + 2jζω_kω); modes = [(f_k, ζ_k, r_k)]."""
    w = 2 * np.pi * np.asarray(f_hz, float)
    return _model_terms(w, 1j * w, w ** 2, inv_inertia, modes)[0]


def _model_terms(w, jw, w2, inv_inertia, modes):
    """`frf_model` at ω = `w` (with jω and ω² given), and each mode's denominator ω_k² − ω² + 2jζω_kω."""
    with np.errstate(divide="ignore", invalid="ignore"):
        h = inv_inertia / jw
    dens = []
    for fk, zk, rk in modes:
        wk = 2 * np.pi * fk
        d = wk ** 2 - w2 + 2j * zk * wk * w
        h = h + rk * jw / d
        dens.append(d)
    return h, dens


def frf_jacobian(p, w, weight, _terms=None) -> np.ndarray:
    """Jacobian of the weighted fit residuals (real parts over imaginary parts) of `fit_modal_frf`.

    The residual at ω is weight · (H(jω; p) e^(−jωτ) − H_measured); `p` is (log(1/J),
    (log f_k, log ζ_k, r_k) per mode, τ). Columns in the order of `p`.

    Parameters
    ----------
    p : ndarray (3 K + 2,)
    w : ndarray (nf,) [rad/s]      the fitted frequencies
    weight : ndarray (nf,)         the residuals' weights
    _terms : (delay, denominators), optional
        e^(−jωτ) and the modes' denominators at this `p` (`_model_terms`), when the residuals
        have just been evaluated there: the same numbers, not computed twice.

    Returns
    -------
    ndarray (2 nf, 3 K + 2), C-ordered

    Examples
    --------
    Against central differences of the model:

    >>> w = 2 * np.pi * np.linspace(0.05, 1.0, 50)
    >>> p = np.array([np.log(1e-4), np.log(0.3), np.log(0.02), 1e-4, 0.1])
    >>> def r(p):
    ...     e = frf_model(w / (2 * np.pi), np.exp(p[0]), [(np.exp(p[1]), np.exp(p[2]), p[3])]) * np.exp(-1j * w * p[-1])
    ...     return np.concatenate([e.real, e.imag])
    >>> fd = np.column_stack([(r(p + h) - r(p - h)) / 2e-7 for h in 1e-7 * np.eye(p.size)])
    >>> bool(np.allclose(frf_jacobian(p, w, np.ones_like(w)), fd, rtol=1e-5, atol=1e-9))
    True
    """
    w = np.asarray(w, float)
    n_modes = (p.size - 2) // 3
    jw = 1j * w
    w2 = w ** 2
    invj = np.exp(p[0])
    delay, dens = _terms if _terms is not None else (np.exp(-1j * w * p[-1]), None)
    rows = np.empty((p.size, w.size), dtype=complex)  # one row per parameter: contiguous writes
    rows[0] = invj / jw
    total = rows[0]
    for k in range(n_modes):
        fk, zk, rk = np.exp(p[1 + 3 * k]), np.exp(p[2 + 3 * k]), p[3 + 3 * k]
        wk = 2 * np.pi * fk
        d = dens[k] if dens is not None else wk ** 2 - w2 + 2j * zk * wk * w
        t = jw / d
        total = total + rk * t
        rows[3 + 3 * k] = t                                        # d/d r_k
        g = -rk * t / d
        rows[1 + 3 * k] = g * (2 * wk + 2j * zk * w) * wk          # d/d log f_k (dω_k = ω_k d log f_k)
        rows[2 + 3 * k] = g * (2j * wk * w) * zk                   # d/d log ζ_k
    rows[:-1] *= delay
    rows[-1] = -jw * total * delay
    rows *= weight
    out = np.empty((2 * w.size, p.size))
    out[: w.size] = rows.real.T
    out[w.size:] = rows.imag.T
    return out


def _admissible(n_params: int, f_lo_hz: float, f_hi_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the fit's parameters (log(1/J), (log f_k, log ζ_k, r_k) per mode, τ).

    - f_k inside the fitted band: the data outside it say nothing about a mode there (without
      the bound a flight record's fit under feedback walked modes to 23 and 56 Hz of a 10 Hz
      record);
    - ζ_k < 1: a resonance, not an overdamped pair of real poles;
    - 0 ≤ τ ≤ 1/f_hi: a hold and a computation delay are causal, and beyond one period at the
      band's top the delay's phase there wraps (the fit cannot tell τ from τ − 1/f_hi there).
    1/J and the residues are free.
    """
    lb = np.full(n_params, -np.inf)
    ub = np.full(n_params, np.inf)
    lb[1:-1:3], ub[1:-1:3] = np.log(f_lo_hz), np.log(f_hi_hz)
    ub[2:-1:3] = np.log(1.0 - 1e-9)
    lb[-1], ub[-1] = 0.0, 1.0 / f_hi_hz
    return lb, ub


@dataclasses.dataclass(frozen=True)
class ModalFit:
    """Modal fit of a frequency response.

    Attributes
    ----------
    inertia : float [kg m²]                      rigid-body inertia 1/J term
    modes : tuple of dict                        {frequency_hz, damping_ratio, residue,
                                                  frequency_std_hz, damping_std}
    band_hz : tuple (f_lo, f_hi)                 band used (coherence above the threshold)
    delay_s : float [s]                          fitted pure delay τ
    converged : bool                             the least-squares fit met its tolerances
    n_evaluations : int                          model evaluations it took
    """

    inertia: float
    modes: tuple
    band_hz: tuple
    delay_s: float = 0.0
    converged: bool = True
    n_evaluations: int = 0

    def scenario_modes(self) -> list[dict]:
        """``[{frequency_hz, damping_ratio}]`` to replace a model's modes in a scenario."""
        return [{"frequency_hz": m["frequency_hz"], "damping_ratio": m["damping_ratio"]} for m in self.modes]


def fit_modal_frf(fr: FrequencyResponse, n_modes: int | None = None, fmin_hz: float | None = None,
                  fmax_hz: float | None = None, min_coherence: float = 0.5, jacobian: str = "analytic",
                  max_modes: int = MAX_FIT_MODES, max_nfev: int = 300) -> ModalFit:
    """Fit rigid body + modes to H1 where the coherence is at least `min_coherence`.

    Initial modes: the `n_modes` (default: at most `max_modes`) most prominent peaks of |H1·jω|
    (the rigid-body 1/ω trend removed); initial damping from the half-power width (≥ one bin).
    The parameters are bounded to physical values (`_admissible`: each mode inside the fitted
    band and underdamped, the delay causal). The least-squares fit uses the model's analytic
    Jacobian; ``jacobian="2-point"`` takes scipy's finite differences instead (slower by about
    the number of parameters; kept to check the analytic one). At most `max_nfev` evaluations; ``ModalFit.converged`` says whether the
    fit met scipy's tolerances within them.

    Examples
    --------
    >>> f = np.linspace(0.01, 1.0, 2000)
    >>> h = frf_model(f, 1e-4, [(0.1, 0.01, 2e-4), (0.6, 0.005, 1e-4)])
    >>> fr = FrequencyResponse(f, h, h, np.ones_like(f), 100)
    >>> fit = fit_modal_frf(fr, n_modes=2)
    >>> [(round(m["frequency_hz"], 4), round(m["damping_ratio"], 4)) for m in fit.modes]
    [(0.1, 0.01), (0.6, 0.005)]
    """
    f = np.asarray(fr.frequency_hz, float)
    h = np.asarray(fr.h1)
    coh = np.asarray(fr.coherence, float)
    sel = (f > 0) & np.isfinite(h) & (coh >= min_coherence)
    if fmin_hz is not None:
        sel &= f >= fmin_hz
    if fmax_hz is not None:
        sel &= f <= fmax_hz
    if sel.sum() < 8:
        raise InputError(f"transfer-function fit: fewer than 8 frequencies with coherence >= {min_coherence:g}")
    ff, hh, cc = f[sel], h[sel], coh[sel]
    w = 2 * np.pi * ff
    # rigid-body inertia from the low end: H ≈ 1/(J jω)
    g = np.abs(hh * 1j * w)
    lg = np.log(g)
    pk, props = signal.find_peaks(lg, prominence=0.5)
    order = np.argsort(props["prominences"])[::-1] if pk.size else np.array([], int)
    order = order[: (n_modes if n_modes is not None else int(max_modes))]
    pk = np.sort(pk[order])
    if pk.size == 0:
        raise InputError("transfer-function fit: no resonance found in the coherent band")
    inv_j0 = float(np.median(g[: max(3, len(g) // 20)]))
    p0 = [np.log(inv_j0)]
    df = ff[1] - ff[0]
    for i in pk:
        half = g[i] / np.sqrt(2)
        lo = i
        while lo > 0 and g[lo] > half:
            lo -= 1
        hi = i
        while hi < g.size - 1 and g[hi] > half:
            hi += 1
        zeta0 = max((ff[hi] - ff[lo]) / (2 * ff[i]), df / (2 * ff[i]), 1e-4)
        # at resonance the mode term is r/(2 ζ ω_k); subtract the rigid part's magnitude
        r0 = max(g[i] - inv_j0, 0.1 * g[i]) * 2 * zeta0
        p0 += [np.log(ff[i]), np.log(zeta0), r0]
    fs_est = 2.0 * f[-1]  # one-sided spectrum up to Nyquist
    p0.append(0.5 / fs_est)  # zero-order-hold delay
    p0 = np.array(p0)
    wt = np.sqrt(np.clip(cc, 0, 0.999) / (1 - np.clip(cc, 0, 0.999)))
    scale = np.abs(hh)

    def unpack(p):
        modes = [(np.exp(p[1 + 3 * k]), np.exp(p[2 + 3 * k]), p[3 + 3 * k]) for k in range(pk.size)]
        return np.exp(p[0]), modes

    jw = 1j * w
    w2 = w ** 2
    last: dict = {}  # the model's terms at the last residual evaluation (where the Jacobian follows)

    def resid(p):
        invj, modes = unpack(p)
        h, dens = _model_terms(w, jw, w2, invj, modes)
        delay = np.exp(-1j * w * p[-1])
        last.update(p=np.array(p, copy=True), terms=(delay, dens))
        e = (h * delay - hh) / scale * wt
        return np.concatenate([e.real, e.imag])

    weight = wt / scale

    def jac(p):
        same = "p" in last and np.array_equal(last["p"], p)
        return frf_jacobian(p, w, weight, _terms=last["terms"] if same else None)

    if jacobian not in ("analytic", "2-point"):
        raise InputError(f"jacobian: expected 'analytic' or '2-point', got {jacobian!r}")
    lb, ub = _admissible(p0.size, ff[0], ff[-1])
    p0 = np.clip(p0, lb, ub)
    xs = np.ones_like(p0)
    xs[3:-1:3] = np.maximum(np.abs(p0[3:-1:3]), 1e-30)
    xs[-1] = max(p0[-1], 1e-6)
    sol = optimize.least_squares(resid, p0, jac=jac if jacobian == "analytic" else "2-point", x_scale=xs,
                                 method="trf", max_nfev=int(max_nfev), bounds=(lb, ub))
    invj, modes = unpack(sol.x)
    # parameter covariance from the Jacobian (residual variance scaled)
    jac = sol.jac
    dof = max(1, 2 * ff.size - sol.x.size)
    s2 = 2 * sol.cost / dof
    try:
        cov = np.linalg.pinv(jac.T @ jac) * s2
        sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        sd = np.full(sol.x.size, np.nan)
    out = []
    for k, (fk, zk, rk) in enumerate(modes):
        out.append({"frequency_hz": float(fk), "damping_ratio": float(zk), "residue": float(rk),
                    "frequency_std_hz": float(fk * sd[1 + 3 * k]), "damping_std": float(zk * sd[2 + 3 * k])})
    out.sort(key=lambda m: m["frequency_hz"])
    return ModalFit(inertia=float(1 / invj), modes=tuple(out), band_hz=(float(ff[0]), float(ff[-1])),
                    delay_s=float(sol.x[-1]), converged=bool(sol.status > 0), n_evaluations=int(sol.nfev))
