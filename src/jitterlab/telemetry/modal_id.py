"""Modal identification from telemetry: ERA on free decays, SSI-cov on ambient response,
stabilisation diagram, pole clustering, and damping from log decrement / Hilbert envelope.

Both identification methods build a discrete state matrix A from a block-Hankel (ERA, of the
free-decay samples) or block-Toeplitz (SSI-cov, of the output covariances) matrix by SVD,
for a range of model orders; a pole z of A gives λ = ln(z)/Δt, f = |λ|/2π, ζ = −Re λ/|λ|.
Poles that persist across orders (stable in frequency, damping and mode shape) are kept and
clustered; each cluster is one identified mode, its spread across orders the uncertainty.

Offers
------
era_poles          free decay (m, n) -> poles for each model order
ssi_cov_poles      ambient response (m, n) -> poles for each model order
stabilise          poles by order -> stability flags (the stabilisation diagram)
cluster_modes      stable poles -> `IdentifiedMode` list (frequency, damping, uncertainty)
identify           one call: method + orders -> `Identification`
identify_decay     free decay -> modes, each re-identified in a window matched to its own decay
modal_amplitudes   complex amplitudes of identified poles in a record (linear least squares)
log_decrement_damping, hilbert_damping   damping of an isolated, band-passed decay
decimate_for       integer decimation keeping a band of interest (zero-phase FIR)
Poles, IdentifiedMode, Identification

References
----------
Juang & Pappa, "An eigensystem realization algorithm for modal parameter identification and
model reduction", J. Guidance 8(5), 1985.
Peeters & De Roeck, "Reference-based stochastic subspace identification for output-only modal
analysis", MSSP 13(6), 1999 (covariance-driven SSI).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg
from scipy import signal

from jitterlab.errors import InputError

__all__ = [
    "Poles",
    "era_poles",
    "ssi_cov_poles",
    "stabilise",
    "cluster_modes",
    "IdentifiedMode",
    "Identification",
    "identify",
    "log_decrement_damping",
    "hilbert_damping",
    "decimate_for",
    "output_covariances",
    "identify_decay",
    "modal_amplitudes",
]


@dataclasses.dataclass(frozen=True)
class Poles:
    """Physical poles of one model order.

    Attributes
    ----------
    order : int
    frequency_hz : ndarray (k,)
    damping_ratio : ndarray (k,)
    shapes : ndarray (m, k) complex    output mode shapes (unit norm)
    contribution : ndarray (k,)        modal contribution |C ψ| |ψ⁻¹ g| (None if not computed)
    """

    order: int
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    contribution: np.ndarray | None = None


def mpc(shapes: np.ndarray) -> np.ndarray:
    """Modal phase collinearity of complex shapes (m, k): 1 for a real (normal) mode shape, 0 for
    a shape whose real and imaginary parts are uncorrelated (typical of noise poles)."""
    sh = np.atleast_2d(shapes)
    out = np.ones(sh.shape[1])
    for j in range(sh.shape[1]):
        v = sh[:, j]
        re, im = v.real, v.imag
        sxx, syy, sxy = re @ re, im @ im, re @ im
        tr = sxx + syy
        if tr <= 0:
            continue
        disc = np.sqrt((sxx - syy) ** 2 + 4 * sxy ** 2)
        l1, l2 = 0.5 * (tr + disc), 0.5 * (tr - disc)
        out[j] = ((l1 - l2) / (l1 + l2)) ** 2
    return out


def _poles_from_A(a: np.ndarray, c: np.ndarray, g: np.ndarray, dt: float, order: int, fmin: float, fmax: float,
                  zeta_max: float, mpc_min: float = 0.0, contribution_min: float = 0.02) -> Poles:
    z, psi = np.linalg.eig(a)
    # modal contribution |C psi_j| |(psi^-1 g)_j|: noise poles that split off a strong mode at
    # high model order are consistent across orders but contribute ~1 % or less.
    try:
        gm = np.linalg.solve(psi, g)
    except np.linalg.LinAlgError:
        gm = np.linalg.lstsq(psi, g, rcond=None)[0]
    contrib = np.linalg.norm(c @ psi, axis=0) * np.linalg.norm(gm, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.log(z.astype(complex)) / dt
    wn = np.abs(lam)
    fr = wn / (2 * np.pi)
    zeta = -lam.real / np.where(wn > 0, wn, np.inf)
    keep = (lam.imag > 0) & (fr >= fmin) & (fr <= fmax) & (zeta > 0) & (zeta < zeta_max) & np.isfinite(fr)
    if np.any(keep) and contribution_min > 0:
        keep &= contrib >= contribution_min * np.max(contrib[keep])
    shapes = c @ psi[:, keep]
    nrm = np.linalg.norm(shapes, axis=0)
    shapes = shapes / np.where(nrm > 0, nrm, 1.0)
    fr, zeta, contrib = fr[keep], zeta[keep], contrib[keep]
    if mpc_min > 0 and shapes.shape[0] > 1:
        ok = mpc(shapes) >= mpc_min
        fr, zeta, shapes, contrib = fr[ok], zeta[ok], shapes[:, ok], contrib[ok]
    o = np.argsort(fr)
    return Poles(order=order, frequency_hz=fr[o], damping_ratio=zeta[o], shapes=shapes[:, o], contribution=contrib[o])


def _check_y(y, what="y"):
    y = np.asarray(y, float)
    if y.ndim == 1:
        y = y[None, :]
    if y.ndim != 2 or not np.all(np.isfinite(y)):
        raise InputError(f"{what}: expected a finite (outputs, samples) array")
    return y


def era_poles(y, dt: float, orders=range(2, 41, 2), n_rows: int | None = None, fmin_hz: float = 0.0,
              fmax_hz: float | None = None, zeta_max: float = 0.2, mpc_min: float = 0.0,
              contribution_min: float = 0.02) -> list[Poles]:
    """ERA poles of a free-decay record for each model order.

    The free response of a linear system, y_k = C A^k x0, has the structure of Markov
    parameters, so the block-Hankel matrices H(0) = [y_{i+j}] and H(1) = [y_{i+j+1}] give
    A = S^-½ Uᵀ H(1) V S^-½ from the SVD H(0) = U S Vᵀ truncated to each order.

    Parameters
    ----------
    y : ndarray (m, n)
        Free decay of m outputs (start after the excitation has ended).
    dt : float [s]
    orders : iterable of int
        Model orders (state dimensions) to realise; even numbers (one per mode pair).
    n_rows : int, optional
        Block rows of the Hankel matrix (default: about 600 rows in all, at most n/(m+1), where
        the Hankel matrix is square); columns use the rest of the record. More rows average
        noise better (a square Hankel matrix is best) at a cost of O(min(p·m, q)² · max(p·m, q)).
    fmin_hz, fmax_hz : float
        Frequency band of physical poles (default 0 .. 0.95 Nyquist).
    zeta_max : float
        Poles more damped than this are discarded as noise.
    mpc_min : float
        With several outputs, poles whose shape has a modal phase collinearity (`mpc`) below
        this are discarded (structural modes with light, proportional damping have real shapes).
    contribution_min : float
        Poles whose modal contribution is below this fraction of the largest at that order are
        discarded (spurious poles that split off strong modes at high orders contribute ≲1 %).

    Returns
    -------
    list of Poles, one per order

    Examples
    --------
    >>> dt = 0.2
    >>> t = np.arange(0, 300, dt)
    >>> y = np.exp(-0.01 * 2 * np.pi * 0.1 * t) * np.cos(2 * np.pi * 0.1 * t)
    >>> p = era_poles(y, dt, orders=[2])[0]
    >>> round(float(p.frequency_hz[0]), 5), round(float(p.damping_ratio[0]), 5)
    (0.1, 0.01)
    """
    y = _check_y(y)
    orders = [int(r) for r in orders]
    m, n = y.shape
    fmax_hz = 0.95 / (2 * dt) if fmax_hz is None else fmax_hz
    p = n_rows or max(2, min(n // (m + 1), 600 // m))
    q = n - p - 1
    if q < 2:
        raise InputError(f"ERA: record too short ({n} samples) for {p} block rows")
    # SVD of H(0) through the Gram matrix of its smaller side (same U, S, V for the retained
    # orders, whose singular values are far above sqrt(eps) of the largest), much faster.
    if p * m <= q:
        # one Gram product of the (p+1)-block-row Hankel matrix holds both H0 H0ᵀ (its leading
        # p×p blocks) and H1 H0ᵀ (the same rows shifted by one block): half the flops of two
        # products, and H(1) is never formed
        idx = np.arange(p + 1)[:, None] + np.arange(q)[None, :]
        hx = y[:, idx].transpose(1, 0, 2).reshape((p + 1) * m, q)
        gx = hx @ hx[: p * m].T
        # only the leading max(orders) eigenpairs are used: LAPACK's MRRR for that subset
        r_top = int(min(max(orders, default=1), p * m))
        ev, u = scipy.linalg.eigh(gx[: p * m], subset_by_index=[p * m - r_top, p * m - 1], check_finite=False)
        o = np.argsort(ev)[::-1]
        s, u = np.sqrt(np.clip(ev[o], 0.0, None)), u[:, o]
        pm = u.T @ gx[m:] @ u                  # Uᵀ H1 H0ᵀ U = (Uᵀ H1 V) S
        c_all = u[:m]                          # C = U_r S_r^½  (scaled below)
        x0_all = u.T @ hx[: p * m, 0]          # S Vᵀ e_0
        wide = True
    else:
        idx = np.arange(p)[:, None] + np.arange(q)[None, :]
        h0 = y[:, idx].transpose(1, 0, 2).reshape(p * m, q)
        h1 = y[:, idx + 1].transpose(1, 0, 2).reshape(p * m, q)
        ev, v = np.linalg.eigh(h0.T @ h0)
        o = np.argsort(ev)[::-1]
        s, v = np.sqrt(np.clip(ev[o], 0.0, None)), v[:, o]
        pm = v.T @ (h0.T @ h1) @ v            # Vᵀ H0ᵀ H1 V = S (Uᵀ H1 V)
        c_all = h0[:m] @ v                     # = U S (first block row)
        x0_all = v[0]                          # Vᵀ e_0
        wide = False
    out = []
    for r in orders:
        r = int(min(r, s.size))
        if r < 1 or s[r - 1] <= s[0] * 1e-7:
            continue
        sr = s[:r]
        # A = S^-½ Uᵀ H1 V S^-½ ; both branches hold S·(Uᵀ H1 V) in pm (left or right factor S)
        if wide:
            a = pm[:r, :r] / np.sqrt(sr)[:, None] / (sr ** 1.5)[None, :]
            c = c_all[:, :r] * np.sqrt(sr)
            x0 = (x0_all[:r] / np.sqrt(sr))[:, None]
        else:
            a = pm[:r, :r] / (sr ** 1.5)[:, None] / np.sqrt(sr)[None, :]
            c = c_all[:, :r] / np.sqrt(sr)
            x0 = (np.sqrt(sr) * x0_all[:r])[:, None]
        out.append(_poles_from_A(a, c, x0, dt, r, fmin_hz, fmax_hz, zeta_max, mpc_min, contribution_min))
    return out


def output_covariances(y, max_lag: int) -> np.ndarray:
    """Unbiased output covariances R_k = E[y_{t+k} y_tᵀ], k = 0..max_lag -> (max_lag+1, m, m).

    Computed by FFT in O(m² n log n).
    """
    y = _check_y(y)
    m, n = y.shape
    y = y - y.mean(axis=1, keepdims=True)
    nfft = 1 << int(np.ceil(np.log2(n + max_lag + 1)))
    fy = np.fft.rfft(y, nfft, axis=1)
    r = np.empty((max_lag + 1, m, m))
    for i in range(m):
        cc = np.fft.irfft(fy[i][None, :] * np.conj(fy), nfft, axis=1)[:, : max_lag + 1]  # (m, lags)
        r[:, i, :] = cc.T
    return r / (n - np.arange(max_lag + 1))[:, None, None]


def _leading_svd(a: np.ndarray, k: int, n_power: int = 6):
    """Leading `k` singular triplets of `a` by a seeded randomised range finder with power
    iterations (Halko, Martinsson & Tropp 2011); the full SVD when `a` is small. Deterministic."""
    if min(a.shape) <= 2 * k:
        return np.linalg.svd(a, full_matrices=False)
    rng = np.random.default_rng(12345)
    q, _ = np.linalg.qr(a @ rng.standard_normal((a.shape[1], k + 10)))
    for _ in range(n_power):
        q, _ = np.linalg.qr(a.T @ q)
        q, _ = np.linalg.qr(a @ q)
    ub, s, vt = np.linalg.svd(q.T @ a, full_matrices=False)
    return (q @ ub)[:, :k], s[:k], vt[:k]


def ssi_cov_poles(y, dt: float, orders=range(2, 41, 2), n_block_rows: int | None = None, fmin_hz: float = 0.0,
                  fmax_hz: float | None = None, zeta_max: float = 0.2, min_period_s: float | None = None,
                  mpc_min: float = 0.0, contribution_min: float = 0.02) -> list[Poles]:
    """Covariance-driven stochastic subspace identification (SSI-cov), all outputs as references.

    Block Toeplitz T = [R_{i+j-k}] (i block rows, lags 1..2i-1), SVD T = U S Vᵀ, observability
    O = U_r S_r^½, A from its shift invariance (A = O↑⁺ O↓), C = first block row.

    Parameters
    ----------
    y : ndarray (m, n)
        Ambient (stochastically excited) response.
    dt : float [s]
    orders : iterable of int
    n_block_rows : int, optional
        Block rows i; default covers `min_period_s` (3 periods of the lowest mode of interest,
        default 3/fmin or 60 samples).

    Examples
    --------
    One 0.1 Hz mode (ζ = 1 %) in white-noise-driven response, 10000 s at 2 Hz:

    >>> from jitterlab.telemetry.synthetic import modal_ambient
    >>> y = modal_ambient(20000, 2.0, modes=((0.1, 0.01),), shapes=[[1.0]], seed=0)
    >>> p = ssi_cov_poles(y, 0.5, orders=[2], n_block_rows=40)[0]
    >>> bool(abs(p.frequency_hz[0] - 0.1) < 0.001)
    True
    """
    y = _check_y(y)
    m, n = y.shape
    fmax_hz = 0.95 / (2 * dt) if fmax_hz is None else fmax_hz
    if n_block_rows is None:
        span = min_period_s if min_period_s is not None else (3.0 / fmin_hz if fmin_hz > 0 else 60 * dt)
        n_block_rows = int(np.clip(np.ceil(span / dt), 10, max(10, n // 20)))
    i = int(n_block_rows)
    r = output_covariances(y, 2 * i)
    # T[a, b] = R_{i + a - b}, a, b = 0..i-1  (lags 1..2i-1)
    t = np.empty((i * m, i * m))
    for a in range(i):
        for b in range(i):
            t[a * m:(a + 1) * m, b * m:(b + 1) * m] = r[i + a - b]
    u, s, vt = _leading_svd(t, max(orders) + 20)
    out = []
    for order in orders:
        order = int(min(order, s.size))
        if order < 1 or s[order - 1] <= s[0] * 1e-13:
            continue
        o = u[:, :order] * np.sqrt(s[:order])
        g = (np.sqrt(s[:order])[:, None] * vt[:order])[:, -m:]  # next-state-output covariance G
        a_mat = np.linalg.pinv(o[:-m]) @ o[m:]
        out.append(_poles_from_A(a_mat, o[:m], g, dt, order, fmin_hz, fmax_hz, zeta_max, mpc_min, contribution_min))
    return out


def stabilise(poles: list[Poles], df_rel: float = 0.01, dzeta_rel: float = 0.3, mac_min: float = 0.9) -> list[np.ndarray]:
    """Stabilisation flags: a pole is stable if the previous order has a pole within `df_rel` in
    frequency, `dzeta_rel` (relative) in damping and MAC ≥ `mac_min` in shape.

    Returns one boolean array per order (aligned with ``poles[k].frequency_hz``).
    """
    flags = []
    for k, p in enumerate(poles):
        st = np.zeros(p.frequency_hz.size, bool)
        if k > 0:
            q = poles[k - 1]
            for j in range(p.frequency_hz.size):
                if q.frequency_hz.size == 0:
                    break
                dfr = np.abs(q.frequency_hz - p.frequency_hz[j]) / p.frequency_hz[j]
                dz = np.abs(q.damping_ratio - p.damping_ratio[j]) / p.damping_ratio[j]
                mac = np.abs(np.conj(q.shapes).T @ p.shapes[:, j]) ** 2
                st[j] = bool(np.any((dfr < df_rel) & (dz < dzeta_rel) & (mac >= mac_min)))
        flags.append(st)
    return flags


@dataclasses.dataclass(frozen=True)
class IdentifiedMode:
    """One identified mode (a cluster of stable poles).

    Attributes
    ----------
    frequency_hz, damping_ratio : float       cluster medians
    frequency_std_hz, damping_std : float     spread over the cluster (model-order scatter, a
                                              lower bound on the statistical uncertainty)
    n_poles : int                             stable poles in the cluster
    shape : ndarray (m,) complex              median-order mode shape
    contribution : float                      median modal contribution of the cluster's poles
    """

    frequency_hz: float
    damping_ratio: float
    frequency_std_hz: float
    damping_std: float
    n_poles: int
    shape: np.ndarray = dataclasses.field(repr=False)
    contribution: float = float("nan")


def cluster_modes(poles: list[Poles], stable: list[np.ndarray], rel_tol: float = 0.01,
                  min_fraction: float = 0.3, neighbour_rel: float = 0.15,
                  neighbour_ratio: float = 0.2) -> list[IdentifiedMode]:
    """Cluster stable poles by frequency (single linkage, relative gap `rel_tol`); clusters with
    at least `min_fraction` of the orders (and ≥ 3 poles) are modes. Ascending frequency.

    A cluster whose median modal contribution is below `neighbour_ratio` of a cluster within
    `neighbour_rel` in frequency is dropped: at high model orders and many block rows the
    subspace methods fit the estimation error of a strong mode's covariance with consistent
    poles a few percent to either side of it, contributing 2-18 % of it (a real neighbour, such as
    the other wing's mode, contributes half of it or more)."""
    fs, zs, sh, cs = [], [], [], []
    for p, st in zip(poles, stable):
        fs.extend(p.frequency_hz[st])
        zs.extend(p.damping_ratio[st])
        sh.extend(p.shapes[:, st].T)
        cs.extend(p.contribution[st] if p.contribution is not None else np.full(int(st.sum()), np.nan))
    if not fs:
        return []
    fs, zs, cs = np.array(fs), np.array(zs), np.array(cs, float)
    o = np.argsort(fs)
    fs, zs, cs = fs[o], zs[o], cs[o]
    sh = [sh[i] for i in o]
    cuts = np.flatnonzero(np.diff(fs) / fs[:-1] > rel_tol) + 1
    bounds = np.concatenate(([0], cuts, [fs.size]))
    need = max(3, int(np.ceil(min_fraction * len(poles))))
    out = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        if b - a < need:
            continue
        ff, zz, cc = fs[a:b], zs[a:b], cs[a:b]
        # robust core: poles within 3 scaled-MAD of the median
        mf = np.median(ff)
        mad = 1.4826 * np.median(np.abs(ff - mf)) + 1e-12 * mf
        core = np.abs(ff - mf) <= 3 * mad
        ff, zz, cc = ff[core], zz[core], cc[core]
        mid = a + int(np.flatnonzero(core)[len(ff) // 2])
        out.append(IdentifiedMode(
            frequency_hz=float(np.median(ff)), damping_ratio=float(np.median(zz)),
            frequency_std_hz=float(np.std(ff, ddof=1)) if ff.size > 1 else 0.0,
            damping_std=float(np.std(zz, ddof=1)) if zz.size > 1 else 0.0,
            n_poles=int(ff.size), shape=np.asarray(sh[mid]),
            contribution=float(np.nanmedian(cc)) if np.any(np.isfinite(cc)) else float("nan")))
    if neighbour_ratio > 0 and len(out) > 1:
        keep = []
        for md in out:
            near = [q.contribution for q in out if q is not md
                    and abs(q.frequency_hz - md.frequency_hz) <= neighbour_rel * md.frequency_hz]
            strongest = max(near, default=np.nan)
            keep.append(not (np.isfinite(md.contribution) and np.isfinite(strongest)
                             and md.contribution < neighbour_ratio * strongest))
        out = [md for md, k in zip(out, keep) if k]
    return out


@dataclasses.dataclass(frozen=True)
class Identification:
    """Result of `identify`: the modes, and what the stabilisation diagram needs."""

    method: str
    modes: tuple
    poles: tuple
    stable: tuple
    dt: float


def decimate_for(y, fs: float, fmax_hz: float, oversample: float = 4.0) -> tuple[np.ndarray, float]:
    """Decimate (zero-phase FIR, integer factor) so that fs' ≥ `oversample` × `fmax_hz`.

    Identification of 0.1 Hz modes from 10 Hz data puts all poles near z = 1; decimating
    to a few times the highest mode of interest conditions ERA/SSI much better.
    Returns ``(y_decimated, fs_new)``.
    """
    y = np.asarray(y, float)
    q = int(np.floor(fs / (oversample * fmax_hz))) if fmax_hz > 0 else 1
    if q < 2:
        return y, fs
    out = y
    fs_new = fs
    while q > 1:  # scipy recommends factors <= 13 per stage
        step = min(q, 10)
        while q % step and step > 2:
            step -= 1
        out = signal.decimate(out, step, ftype="fir", zero_phase=True, axis=-1)
        fs_new /= step
        q //= step
    return out, fs_new


def identify(y, fs: float, method: str = "era", orders=range(2, 41, 2), fmin_hz: float = 0.01,
             fmax_hz: float | None = None, decimate: bool = True, **kw) -> Identification:
    """Identify modes of a free decay (``method="era"``) or an ambient record (``"ssi"``).

    Parameters
    ----------
    y : ndarray (m, n) or (n,)
    fs : float [Hz]
    method : {"era", "ssi"}
    orders : iterable of int
    fmin_hz, fmax_hz : float
        Band of interest; with `decimate`, the data are decimated to ≈4 × fmax_hz first.
    **kw
        Passed to `era_poles` / `ssi_cov_poles`.

    Examples
    --------
    >>> fs = 10.0
    >>> t = np.arange(0, 600, 1 / fs)
    >>> y = np.vstack([np.exp(-2 * np.pi * 0.1 * 0.01 * t) * np.cos(2 * np.pi * 0.1 * t),
    ...                np.exp(-2 * np.pi * 0.6 * 0.005 * t) * np.sin(2 * np.pi * 0.6 * t)])
    >>> res = identify(y, fs, "era", orders=range(4, 21, 2), fmax_hz=1.0)
    >>> [(round(md.frequency_hz, 4), round(md.damping_ratio, 4)) for md in res.modes]
    [(0.1, 0.01), (0.6, 0.005)]
    """
    y = _check_y(y)
    if method not in ("era", "ssi"):
        raise InputError(f"method: expected 'era' or 'ssi', got {method!r}")
    dt = 1.0 / fs
    if decimate and fmax_hz is not None:
        y, fs2 = decimate_for(y, fs, fmax_hz)
        dt = 1.0 / fs2
    fmax = fmax_hz if fmax_hz is not None else 0.95 / (2 * dt)
    fn = era_poles if method == "era" else ssi_cov_poles
    poles = fn(y, dt, orders=orders, fmin_hz=fmin_hz, fmax_hz=min(fmax, 0.95 / (2 * dt)), **kw)
    stable = stabilise(poles)
    modes = cluster_modes(poles, stable)
    return Identification(method=method, modes=tuple(modes), poles=tuple(poles), stable=tuple(stable), dt=dt)


def _bandpass(x, fs, f_hz, bandwidth_hz):
    lo = max(f_hz - bandwidth_hz, 0.05 * f_hz)
    hi = min(f_hz + bandwidth_hz, 0.95 * fs / 2)
    sos = signal.butter(3, [lo, hi], btype="bandpass", fs=fs, output="sos")
    return signal.sosfiltfilt(sos, np.asarray(x, float) - np.mean(x))


def _fit_envelope(t, env, f_hz):
    ln = np.log(env)
    slope = np.polyfit(t, ln, 1)[0]
    sigma = -slope
    wd = 2 * np.pi * f_hz
    return float(sigma / np.sqrt(sigma ** 2 + wd ** 2))


def _decay_window(env, fs, f_hz, floor_ratio):
    i_peak = int(np.argmax(env))
    start = i_peak + int(round(fs / f_hz))  # one period after the envelope maximum
    thr = floor_ratio * env[i_peak]
    below = np.flatnonzero(env[start:] < thr)
    stop = start + (int(below[0]) if below.size else env.size - start)
    stop = min(stop, env.size - int(round(2 * fs / f_hz)))  # filtfilt edge effects
    return start, stop


def log_decrement_damping(t, x, f_hz: float, bandwidth_hz: float | None = None, floor_ratio: float = 0.1) -> float:
    """Damping ratio of an isolated decay by the logarithmic decrement of successive peaks.

    The signal is band-passed around `f_hz` (± `bandwidth_hz`, default 0.3 f) to isolate one
    mode; ln(peak amplitude) is fitted linearly in time from one period after the largest peak
    until the amplitude falls to `floor_ratio` of it: slope −σ, ζ = σ/√(σ² + ω_d²).

    Examples
    --------
    >>> fs = 10.0
    >>> t = np.arange(0, 800, 1 / fs)
    >>> x = np.exp(-2 * np.pi * 0.1 * 0.008 * t) * np.cos(2 * np.pi * 0.1 * t)
    >>> round(log_decrement_damping(t, x, 0.1), 4)
    0.008
    """
    t = np.asarray(t, float)
    fs = 1.0 / np.median(np.diff(t))
    y = _bandpass(x, fs, f_hz, bandwidth_hz or 0.3 * f_hz)
    pk, _ = signal.find_peaks(y, distance=max(1, int(0.7 * fs / f_hz)))
    if pk.size < 4:
        raise InputError(f"log decrement at {f_hz:g} Hz: fewer than 4 cycles in the record")
    amp = y[pk]
    env = np.interp(np.arange(y.size), pk, amp)
    a0, a1 = _decay_window(env, fs, f_hz, floor_ratio)
    sel = (pk >= a0) & (pk < a1) & (amp > 0)
    if sel.sum() < 3:
        raise InputError(f"log decrement at {f_hz:g} Hz: fewer than 3 decaying peaks")
    return _fit_envelope(t[pk[sel]], amp[sel], f_hz)


def hilbert_damping(t, x, f_hz: float, bandwidth_hz: float | None = None, floor_ratio: float = 0.1) -> float:
    """Damping ratio from the slope of ln|analytic signal| of the band-passed decay.

    Examples
    --------
    >>> fs = 10.0
    >>> t = np.arange(0, 800, 1 / fs)
    >>> x = np.exp(-2 * np.pi * 0.1 * 0.008 * t) * np.cos(2 * np.pi * 0.1 * t)
    >>> round(hilbert_damping(t, x, 0.1), 4)
    0.008
    """
    t = np.asarray(t, float)
    fs = 1.0 / np.median(np.diff(t))
    y = _bandpass(x, fs, f_hz, bandwidth_hz or 0.3 * f_hz)
    env = np.abs(signal.hilbert(y))
    a0, a1 = _decay_window(env, fs, f_hz, floor_ratio)
    if a1 - a0 < 3 * fs / f_hz:
        raise InputError(f"Hilbert damping at {f_hz:g} Hz: decay shorter than 3 cycles")
    return _fit_envelope(t[a0:a1], env[a0:a1], f_hz)


def modal_amplitudes(y, dt: float, frequency_hz, damping_ratio) -> np.ndarray:
    """Complex amplitudes (m, k) of damped oscillations with the given poles in a free decay:
    y(t_n) ≈ Re Σ_k a_k e^(λ_k t_n), λ_k = −ζ_k ω_k + i ω_k √(1 − ζ_k²), by linear least squares
    (a constant per output absorbs a rigid-body rate)."""
    y = _check_y(y)
    m, n = y.shape
    tt = np.arange(n) * dt
    w = 2 * np.pi * np.asarray(frequency_hz, float)
    z = np.asarray(damping_ratio, float)
    lam = -z * w + 1j * w * np.sqrt(1 - z * z)
    e = np.exp(np.outer(tt, lam))
    basis = np.hstack([e.real, -e.imag, np.ones((n, 1))])
    coef, *_ = np.linalg.lstsq(basis, y.T, rcond=None)
    k = lam.size
    return (coef[:k] + 1j * coef[k:2 * k]).T


def identify_decay(y, fs: float, fmin_hz: float = 0.01, fmax_hz: float | None = None,
                   orders=range(2, 41, 2), n_time_constants: float = 4.0, min_periods: float = 20.0,
                   mpc_min: float = 0.0, snr_min: float = 10.0, return_identification: bool = False):
    """Modes of a free decay, each re-identified in an analysis window matched to its own decay.

    Modes of very different decay time coexist in one record (the 0.1 Hz arrays' out-of-plane
    pair at ζ ≈ 0.7 %, time constant ≈ 230 s, beside an in-plane 0.6 Hz mode at 1.5 %, ≈ 18 s):
    one window is too short for the first or mostly noise for the second. So:

    1. ERA on the whole record (decimated to the band) gives every mode's first estimate;
    2. for each mode k, ERA again on the first ``n_time_constants / (ζ_k ω_k)`` seconds (at least
       `min_periods` periods, at most the record), low-pass decimated to ≈ 4 × f_k (the FIR
       filter removes the higher modes before they could alias), keeping the pole nearest the
       first estimate. A mode the refined pass does not find keeps its first estimate.
    3. amplitudes of all refined poles together by linear least squares (`modal_amplitudes`);
       a mode whose amplitude is below `snr_min` standard errors of the residual noise is a
       noise pole and is dropped (the weakest first, refitting after each).

    Parameters
    ----------
    y : ndarray (m, n) or (n,)
        The decay (starting after the excitation), rates or displacements.
    fs : float [Hz]
    fmin_hz, fmax_hz : float
        Band of interest.
    orders : iterable of int
        ERA model orders.
    n_time_constants : float
        Window length in time constants 1/(ζω): 4 leaves e⁻⁴ ≈ 2 % of the initial amplitude, below
        which a mode ringing at gyro-noise level adds noise, not information.
    min_periods : float
        Shortest window, in periods of the mode.
    mpc_min : float
        Passed to `era_poles`.
    snr_min : float
        Least amplitude of a kept mode, in standard errors of its amplitude (10: a physical mode
        that rings well above the noise; noise poles at high model order sit at 1-5).

    Returns
    -------
    list of dict
        Ascending frequency: ``frequency_hz``, ``damping_ratio``, ``frequency_std_hz``,
        ``damping_std`` (order scatter of the refined cluster), ``n_poles``, ``window_s``,
        ``amplitude`` (largest |a| over the outputs), ``shape`` (|a| per output, unit norm),
        ``snr`` (amplitude / its standard error),
        ``refined`` (False when the first estimate was kept). With `return_identification`,
        ``(modes, first)`` where `first` is the whole-record `Identification` (for the
        stabilisation diagram).

    Examples
    --------
    >>> fs = 10.0
    >>> t = np.arange(0, 2000, 1 / fs)
    >>> y = (np.exp(-2 * np.pi * 0.1 * 0.007 * t) * np.cos(2 * np.pi * 0.1 * t)
    ...      + 0.5 * np.exp(-2 * np.pi * 0.6 * 0.015 * t) * np.sin(2 * np.pi * 0.6 * t))
    >>> [(round(d["frequency_hz"], 3), round(d["damping_ratio"], 4)) for d in identify_decay(y, fs, 0.03, 1.0)]
    [(0.1, 0.007), (0.6, 0.015)]
    """
    y = _check_y(y)
    m, n = y.shape
    y = y - y.mean(axis=1, keepdims=True)
    first = identify(y, fs, "era", orders=orders, fmin_hz=fmin_hz, fmax_hz=fmax_hz, mpc_min=mpc_min)
    out = []
    for md in first.modes:
        f0, z0 = md.frequency_hz, md.damping_ratio
        tau = 1.0 / max(z0 * 2 * np.pi * f0, 1e-12)
        win = float(np.clip(n_time_constants * tau, min_periods / f0, n / fs))
        nw = int(round(win * fs))
        rec = {"frequency_hz": f0, "damping_ratio": z0, "frequency_std_hz": md.frequency_std_hz,
               "damping_std": md.damping_std, "n_poles": md.n_poles, "window_s": n / fs, "refined": False}
        try:
            # decimate the whole record, then cut the window: the zero-phase filter's edge
            # transient then stays at the record's end, not at the window's
            yd, fsd = decimate_for(y, fs, 1.25 * f0)
            yd = yd[:, :max(16, int(round(win * fsd)))]
            res = identify(yd, fsd, "era", orders=orders, fmin_hz=max(fmin_hz, 0.5 * f0),
                           fmax_hz=min(1.5 * f0, 0.95 * fsd / 2), decimate=False, mpc_min=mpc_min)
        except InputError:
            res = None
        if res is not None and res.modes:
            near = min(res.modes, key=lambda q: abs(q.frequency_hz - f0))
            if abs(near.frequency_hz - f0) <= 0.01 * f0:
                rec.update(frequency_hz=near.frequency_hz, damping_ratio=near.damping_ratio,
                           frequency_std_hz=near.frequency_std_hz, damping_std=near.damping_std,
                           n_poles=near.n_poles, window_s=nw / fs, refined=True)
        out.append(rec)
    out.sort(key=lambda r: r["frequency_hz"])
    # drop duplicates: two first-pass clusters refined onto the same pole
    uniq: list[dict] = []
    for r in out:
        if uniq and abs(r["frequency_hz"] - uniq[-1]["frequency_hz"]) <= 1e-4 * r["frequency_hz"]:
            if r["n_poles"] > uniq[-1]["n_poles"]:
                uniq[-1] = r
            continue
        uniq.append(r)
    # amplitudes, and the significance of each mode against the residual noise: a mode whose
    # amplitude is below `snr_min` standard errors (σ_r √(2/N_eff), N_eff = the samples within
    # its energy decay time τ/2) is a noise pole and is dropped; amplitudes are then refitted.
    while uniq:
        fr = [r["frequency_hz"] for r in uniq]
        zr = [r["damping_ratio"] for r in uniq]
        amps = modal_amplitudes(y, 1.0 / fs, fr, zr)
        tt = np.arange(n) / fs
        w = 2 * np.pi * np.asarray(fr)
        lam = -np.asarray(zr) * w + 1j * w * np.sqrt(1 - np.asarray(zr) ** 2)
        fit = (amps @ np.exp(np.outer(lam, tt))).real
        resid = y - fit
        sig_r = float(np.max(np.std(resid - resid.mean(axis=1, keepdims=True), axis=1)))
        snr = []
        for k, r in enumerate(uniq):
            a = np.abs(amps[:, k])
            r["amplitude"] = float(a.max())
            r["shape"] = [float(x) for x in a / (np.linalg.norm(a) or 1.0)]
            n_eff = min(n, fs / (2 * zr[k] * w[k]))
            se = sig_r * np.sqrt(2.0 / max(n_eff, 1.0))
            snr.append(r["amplitude"] / se if se > 0 else np.inf)
            r["snr"] = float(snr[-1])
        weak = int(np.argmin(snr))
        if snr[weak] >= snr_min:
            break
        uniq.pop(weak)
    return (uniq, first) if return_identification else uniq
