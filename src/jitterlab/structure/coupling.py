"""Coupling of Craig–Bampton components to a rigid body (paper Eqs. 2–9) and the free-free
eigen-solution of the coupled system.

Each component is attached to the rigid body at one point through its six boundary DOFs
(ux, uy, uz, rx, ry, rz in body axes). The rigid-body transformation R (paper Eq. 9's R_sa)
maps the body's c.g. motion to the attach point,

    x_b = R x_cg,   R = [[I, −[r]×], [0, I]],   r = attach point − c.g.,

and the system coordinates are ``[x_cg; q_1; q_2; …]``: component c's coordinates are
``[x_b; q]_c = T2_c x_sys`` (Eq. 8) and the system matrices are
``M_sys = M_body + Σ T2_cᵀ M_c T2_c`` (same for K). Its free-free eigenvectors Φ*_sys give the
c.g. rows Φ_cg = T1 Φ*_sys (Eq. 5, T1 = the first six rows) and each component's physical
motion through its Craig–Bampton basis (Eq. 6).

Offers
------
skew                       [r]× (3, 3)
rigid_transform            R (6, 6) from the c.g. to a point
rigid_body_mass_matrix     6x6 mass of a rigid body about its c.g.
Component                  a CB-reduced component with its attach point
CoupledSystem, couple      assembled system matrices and the component maps T2
free_free_modes            mass-normalised modes, six exact rigid-body modes, ascending
couple_matrix              another component matrix (e.g. CB-reduced damping) in system coordinates
modal_damping_ratios       ζ_j = φ_jᵀ C φ_j / (2 ω_j) of mass-normalised modes, and the neglected coupling

References
----------
Foster, Tinker, Nurre & Till (1995), Eqs. (2)–(9); Craig & Bampton (1968).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg

from jitterlab.errors import InputError
from jitterlab.structure.craig_bampton import CraigBamptonModel

__all__ = ["skew", "rigid_transform", "rigid_body_mass_matrix", "Component", "CoupledSystem", "couple",
           "free_free_modes", "couple_matrix", "modal_damping_ratios"]


def skew(r) -> np.ndarray:
    """Cross-product matrix: ``skew(r) @ v == np.cross(r, v)``."""
    x, y, z = np.asarray(r, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rigid_transform(r) -> np.ndarray:
    """R (6, 6): motion of a point at `r` [m] from the c.g. motion (translations, rotations).

    Examples
    --------
    A rotation of 1 rad about V3 moves a point at +2 m on V2 by −2 m along V1:

    >>> rigid_transform([0.0, 2.0, 0.0])[:3, 5] + 0.0
    array([-2.,  0.,  0.])
    """
    R = np.eye(6)
    R[:3, 3:] = -skew(r)
    return R


def rigid_body_mass_matrix(mass: float, inertia) -> np.ndarray:
    """6x6 mass matrix of a rigid body about its c.g.: diag(m, m, m) and the inertia tensor J [kg·m²]."""
    M = np.zeros((6, 6))
    M[:3, :3] = mass * np.eye(3)
    M[3:, 3:] = np.asarray(inertia, dtype=float)
    return M


@dataclasses.dataclass(frozen=True)
class Component:
    """A Craig–Bampton component whose six boundary DOFs (ux..rz, body axes) sit at `attach_point`."""

    name: str
    cb: CraigBamptonModel
    attach_point: np.ndarray

    def __post_init__(self):
        if self.cb.n_boundary != 6:
            raise InputError(f"component {self.name!r}: expected 6 boundary DOFs (one attach node), "
                             f"got {self.cb.n_boundary}")

    @property
    def R(self) -> np.ndarray:
        return rigid_transform(self.attach_point)

    def rigid_mass_about_cg(self) -> np.ndarray:
        """The component's rigid-body mass matrix about the body c.g. (Rᵀ M_bb R, exact for CB)."""
        return self.R.T @ self.cb.M[:6, :6] @ self.R


@dataclasses.dataclass(frozen=True)
class CoupledSystem:
    """System matrices in ``[x_cg (6); q_1; q_2; …]`` and the maps to each component.

    Attributes
    ----------
    M, K : ndarray (n, n)
    components : tuple of Component
    offsets : tuple of int
        Start index of each component's modal coordinates q in the system vector.
    body_mass : ndarray (6, 6)
        Rigid body's own mass matrix about the c.g.
    """

    M: np.ndarray
    K: np.ndarray
    components: tuple
    offsets: tuple
    body_mass: np.ndarray

    def T2(self, k: int) -> np.ndarray:
        """(6 + N_k, n): component k's ``[x_b; q]`` from the system coordinates (paper Eq. 8)."""
        c = self.components[k]
        N = c.cb.n_modes
        T = np.zeros((6 + N, self.M.shape[0]))
        T[:6, :6] = c.R
        T[6:, self.offsets[k]:self.offsets[k] + N] = np.eye(N)
        return T


def couple(body_mass, components) -> CoupledSystem:
    """Assemble the coupled rigid body + components system (paper Eq. 3).

    Parameters
    ----------
    body_mass : array_like (6, 6)
        The rigid body's mass matrix about the c.g. (`rigid_body_mass_matrix`).
    components : sequence of Component

    Returns
    -------
    CoupledSystem
    """
    components = tuple(components)
    n = 6 + sum(c.cb.n_modes for c in components)
    offsets, k0 = [], 6
    for c in components:
        offsets.append(k0)
        k0 += c.cb.n_modes
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    M[:6, :6] = np.asarray(body_mass, dtype=float)
    sys_ = CoupledSystem(M=M, K=K, components=components, offsets=tuple(offsets), body_mass=M[:6, :6].copy())
    for k, c in enumerate(components):
        T = sys_.T2(k)
        M += T.T @ c.cb.M @ T
        K += T.T @ c.cb.K @ T
    M[:] = 0.5 * (M + M.T)
    K[:] = 0.5 * (K + K.T)
    return sys_


def free_free_modes(system: CoupledSystem, n_rigid: int = 6):
    """Free-free modes of the coupled system: six exact rigid-body modes, then the flexible ones.

    The rigid-body modes are exactly ``[x_cg = e_j; q = 0]`` (the constraint modes carry rigid
    motion through each component); they are M-orthonormalised symmetrically (Löwdin,
    ``Φ_r = [I; 0] M_rr^{-1/2}``) so each stays closest to one c.g. DOF.

    Returns
    -------
    frequencies_hz : ndarray (n,)
        Ascending, the first `n_rigid` exactly 0.
    Phi : ndarray (n, n)
        Mass-normalised modes (ΦᵀMΦ = I).

    Raises
    ------
    InputError
        If the system does not have exactly `n_rigid` near-zero modes (a mechanism or a
        component restrained to ground).
    """
    lam, Phi = scipy.linalg.eigh(system.K, system.M)
    # rigid-body eigenvalues are round-off; require a clear gap to the first flexible one
    if len(lam) > n_rigid and not (np.abs(lam[:n_rigid]).max() < 1e-6 * lam[n_rigid]):
        raise InputError(f"coupled system: expected {n_rigid} rigid-body modes well separated from the flexible "
                         f"ones, got eigenvalues {lam[:n_rigid + 1]} (a mechanism or a grounded component)")
    E = np.zeros((system.M.shape[0], n_rigid))
    E[:n_rigid, :n_rigid] = np.eye(n_rigid)
    Mrr = E.T @ system.M @ E
    w, V = np.linalg.eigh(Mrr)
    Phi = Phi.copy()
    Phi[:, :n_rigid] = E @ (V @ np.diag(w**-0.5) @ V.T)
    lam = lam.copy()
    lam[:n_rigid] = 0.0
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi), Phi


def couple_matrix(system: CoupledSystem, component_matrices, body_matrix=None) -> np.ndarray:
    """Assemble one more matrix of the components in the system coordinates: ``Σ T2_cᵀ A_c T2_c``.

    The same map as `couple` uses for M and K, for a matrix the coupling does not carry itself,
    typically a component's viscous damping reduced onto its Craig–Bampton basis
    (`CraigBamptonModel.reduce`).

    Parameters
    ----------
    system : CoupledSystem
    component_matrices : sequence of (array_like (6 + N_c, 6 + N_c) or None)
        One per component, in its ``[x_b; q]`` coordinates; None for a component without one.
    body_matrix : array_like (6, 6), optional
        The rigid body's own contribution (about its c.g.).

    Returns
    -------
    ndarray (n, n)
    """
    mats = list(component_matrices)
    if len(mats) != len(system.components):
        raise InputError(f"couple_matrix: expected {len(system.components)} component matrices, got {len(mats)}")
    n = system.M.shape[0]
    A = np.zeros((n, n))
    if body_matrix is not None:
        A[:6, :6] = np.asarray(body_matrix, dtype=float)
    for k, Ak in enumerate(mats):
        if Ak is None:
            continue
        T = system.T2(k)
        Ak = np.asarray(Ak, dtype=float)
        if Ak.shape != (T.shape[0], T.shape[0]):
            raise InputError(f"couple_matrix: component {system.components[k].name!r}: expected a "
                             f"{T.shape[0]}x{T.shape[0]} matrix, got {Ak.shape}")
        A += T.T @ Ak @ T
    return 0.5 * (A + A.T)


def modal_damping_ratios(Phi, C, frequencies_hz, n_rigid: int = 6):
    """Modal damping ratios equivalent to a viscous damping matrix, and what the diagonal drops.

    For mass-normalised modes Φ the modal damping matrix is ``D = Φᵀ C Φ``; keeping its diagonal
    gives ``ζ_j = D_jj / (2 ω_j)`` (Rayleigh's first-order result: exact when D is diagonal, and
    to first order in the damping when the off-diagonal terms are small against the modal
    frequency separation, ``|D_jk| ≪ |ω_j² − ω_k²| / ω``). Over a long decay the energy the
    dropped terms exchange between modes accumulates: for a hub with two hinged panels whose
    dampers differ threefold the returned `coupling` is 0.04 and the diagonal model's free
    response is off by 0.06 of its peak after 600 s (about 70 cycles), while with equal dampers
    (D diagonal by symmetry) it is exact. The rigid-body modes get ζ = 0; a
    damper between parts of the structure does no work in a rigid motion, so their rows of D
    vanish.

    Parameters
    ----------
    Phi : ndarray (n, m)
        Mass-normalised modes, the first `n_rigid` rigid.
    C : ndarray (n, n)
    frequencies_hz : ndarray (m,)

    Returns
    -------
    zeta : ndarray (m,)
    coupling : ndarray (m,)
        ``max_k |D_jk| ω_j / |ω_j² − ω_k²|`` over the other flexible modes k: the size of the
        neglected off-diagonal terms against the frequency separation (≪ 1 for the diagonal
        model to hold); 0 for rigid modes and where there is only one flexible mode.

    Examples
    --------
    One mode of 1 Hz, unit modal mass, c = 2ζω with ζ = 0.01:

    >>> w = 2 * np.pi
    >>> z, c = modal_damping_ratios(np.eye(1), [[2 * 0.01 * w]], [1.0], n_rigid=0)
    >>> round(float(z[0]), 12), float(c[0])
    (0.01, 0.0)
    """
    Phi = np.asarray(Phi, dtype=float)
    D = Phi.T @ np.asarray(C, dtype=float) @ Phi
    w = 2.0 * np.pi * np.asarray(frequencies_hz, dtype=float)
    m = len(w)
    zeta = np.zeros(m)
    coupling = np.zeros(m)
    flex = np.arange(n_rigid, m)
    zeta[flex] = np.diagonal(D)[flex] / (2.0 * w[flex])
    for j in flex:
        others = flex[flex != j]
        if len(others):
            sep = np.abs(w[j] ** 2 - w[others] ** 2)
            with np.errstate(divide="ignore"):
                r = np.where(sep > 0, np.abs(D[j, others]) * w[j] / sep, np.where(D[j, others] == 0, 0.0, np.inf))
            coupling[j] = r.max()
    return zeta, coupling
