"""Exact discrete-time modal transient response for piecewise-linear forces (paper Eqs. 10–11).

Each modal equation q̈ + 2ζωq̇ + ω²q = f(t) is integrated exactly between samples when f is
linear between them (first-order hold): with x = [q, q̇],

    x_{k+1} = Φ x_k + Γ₀ f_k + Γ₁ f_{k+1},   Φ = e^{Ah},

where Φ, Γ₀ and Γ₁ come from one matrix exponential of the augmented system per mode (Van Loan),
so rigid-body (ω = 0), undamped, under- and over-damped modes are all exact. The recursion runs
in a compiled loop (numba) vectorised over modes: no time-step error, only round-off.

Offers
------
foh_coefficients     Φ (n,2,2), Γ₀ (n,2), Γ₁ (n,2) for frequencies ω, damping ζ and step h
modal_foh_response   q, q̇ (nt, n) for generalised forces (nt, n) on a uniform grid
ModalResponse        result of `jitterlab.structure.modal_response` (t, q, qd; c.g. outputs)

References
----------
- C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 23(3) 1978.
- G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of Dynamic Systems*, 3rd ed., §6.3.2
  (triangle / first-order-hold equivalent).
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
import scipy.linalg

from jitterlab.errors import InputError

__all__ = ["foh_coefficients", "modal_foh_response", "ModalResponse"]


def foh_coefficients(omega, zeta, h):
    """First-order-hold transition coefficients of uncoupled modal equations.

    Parameters
    ----------
    omega : array_like (n,) [rad/s]
    zeta : array_like (n,)
    h : float [s]
        Time step.

    Returns
    -------
    Phi : ndarray (n, 2, 2)
    G0, G1 : ndarray (n, 2)
        ``x_{k+1} = Phi x_k + G0 f_k + G1 f_{k+1}``.

    Examples
    --------
    A free mass (ω = 0) under a unit ramp from 0 to 1 over h = 1 s moves 1/6 m:

    >>> Phi, G0, G1 = foh_coefficients([0.0], [0.0], 1.0)
    >>> float(G1[0, 0]), float(G1[0, 1])
    (0.16666666666666666, 0.5)
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), omega.shape)
    n = len(omega)
    Z = np.zeros((n, 4, 4))
    Z[:, 0, 1] = 1.0
    Z[:, 1, 0] = -omega**2
    Z[:, 1, 1] = -2.0 * zeta * omega
    Z[:, 1, 2] = 1.0     # B = [0, 1]
    Z[:, 2, 3] = 1.0     # f' = slope
    E = scipy.linalg.expm(Z * h)
    Phi = E[:, :2, :2]
    P0 = E[:, :2, 2]      # ∫ e^{Aτ} B dτ
    P1 = E[:, :2, 3]      # ∫ e^{Aτ}(h − τ) B dτ
    G1 = P1 / h
    G0 = P0 - G1
    return Phi, G0, G1


@numba.njit(cache=True)
def _recur(Phi, G0, G1, f, x0, q, qd):  # pragma: no cover - compiled
    # Time outer, modes inner: rows of f, q, qd are contiguous (cache-friendly, vectorisable).
    # |x| < 1e-280 is flushed to 0: a free decay over an orbit reaches subnormal numbers, which
    # slow the loop ~50-fold, and such values are ~1e-270 below any physical response.
    nt, n = f.shape
    for j in range(n):
        q[0, j] = x0[j, 0]
        qd[0, j] = x0[j, 1]
    for k in range(nt - 1):
        for j in range(n):
            x1 = q[k, j]
            x2 = qd[k, j]
            fk = f[k, j]
            fk1 = f[k + 1, j]
            y1 = Phi[j, 0, 0] * x1 + Phi[j, 0, 1] * x2 + G0[j, 0] * fk + G1[j, 0] * fk1
            y2 = Phi[j, 1, 0] * x1 + Phi[j, 1, 1] * x2 + G0[j, 1] * fk + G1[j, 1] * fk1
            q[k + 1, j] = y1 if abs(y1) > 1e-280 else 0.0
            qd[k + 1, j] = y2 if abs(y2) > 1e-280 else 0.0


def modal_foh_response(omega, zeta, h, f, q0=None, qd0=None):
    """Exact response of uncoupled modal equations to piecewise-linear generalised forces.

    Parameters
    ----------
    omega, zeta : array_like (n,)
        Natural frequencies [rad/s] and damping ratios.
    h : float [s]
        Uniform time step.
    f : array_like (nt, n)
        Generalised forces at the samples (linear between them) [N·m/√kg-style modal units].
    q0, qd0 : array_like (n,), optional
        Initial modal displacements and velocities (default 0).

    Returns
    -------
    q, qd : ndarray (nt, n)

    Examples
    --------
    Unit step on a 1 rad/s undamped mode: q = 1 − cos t.

    >>> t = np.linspace(0.0, 3.0, 301)
    >>> q, qd = modal_foh_response([1.0], [0.0], 0.01, np.ones((301, 1)))
    >>> bool(np.allclose(q[:, 0], 1 - np.cos(t), rtol=0, atol=1e-13))
    True
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    n = len(omega)
    f = np.asarray(f, dtype=float)
    if f.ndim != 2 or f.shape[1] != n:
        raise InputError(f"forces: expected shape (n_times, {n}), got {f.shape}")
    if not (np.isfinite(h) and h > 0):
        raise InputError(f"time step: expected a positive step, got {h!r}")
    Phi, G0, G1 = foh_coefficients(omega, zeta, h)
    x0 = np.zeros((n, 2))
    if q0 is not None:
        x0[:, 0] = np.asarray(q0, dtype=float).reshape(n)
    if qd0 is not None:
        x0[:, 1] = np.asarray(qd0, dtype=float).reshape(n)
    nt = f.shape[0]
    q = np.empty((nt, n))
    qd = np.empty((nt, n))
    _recur(np.ascontiguousarray(Phi), np.ascontiguousarray(G0), np.ascontiguousarray(G1),
           np.ascontiguousarray(f), x0, q, qd)
    return q, qd


@dataclasses.dataclass(frozen=True)
class ModalResponse:
    """Modal transient response of a `jitterlab.modal.ModalModel` (paper Eqs. 10–11).

    Unpacks as ``q, qd = response`` for callers that only need the modal histories.

    Attributes
    ----------
    t : ndarray (nt,) [s]
    q, qd : ndarray (nt, n)
        Modal displacements and velocities.
    phi_cg : ndarray (6, n)
        The model's c.g. output matrix (rows `jitterlab.modal.CG_DOFS`).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    phi_cg: np.ndarray

    def __iter__(self):
        yield self.q
        yield self.qd

    @property
    def cg_displacement(self) -> np.ndarray:
        """(nt, 6) c.g. translations [m] and rotations [rad], x_cg = Φ_cg q."""
        return self.q @ self.phi_cg.T

    @property
    def cg_rate(self) -> np.ndarray:
        """(nt, 6) c.g. velocities [m/s] and body rates about V1..V3 [rad/s], Eq. (11)."""
        return self.qd @ self.phi_cg.T
