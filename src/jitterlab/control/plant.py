"""The pointing-control plant: rigid telescope + coupled flexible modes as a state-space model.

The plant is the structure stage's `jitterlab.modal.ModalModel` written as first-order ODEs,

    q̈ + 2ζωq̇ + ω²q = Φ_rotᵀ τ + Φ_loadsᵀ F,     θ = Φ_rot q,  ω_B = Φ_rot q̇,  g = G Φ_rot q̇

(paper Eqs. 10-11) with state x = [q; q̇], inputs [τ_V1, τ_V2, τ_V3, F_1 … F_k] (reaction-wheel
torques on the body [N·m], then the loads at the model's ``load_dofs`` [N or N·m]) and outputs
[θ_V1..V3 [rad], ω_V1..V3 [rad/s], gyro rates g_1..g_m [rad/s]]. Modes that neither rotate the
c.g. nor can be seen in rotation (pure rigid translations) are dropped: they are uncontrollable
by torques and unobservable in attitude, and a double integrator at z = 1 would only spoil the
closed-loop eigen-decomposition.

Offers
------
Plant                   the continuous plant (python-control `StateSpace` in ``.sys``) + arrays
build_plant             ModalModel -> Plant
effective_inertia       rigid-body inertia about the c.g. seen by the torques [kg·m²]
reference_modal_model   rigid inertia + a few flexible modes -> ModalModel (stand-in plant)
DiscretePlant           exact zero-order-hold discretisation, per mode (2×2 blocks)
discretize_plant        Plant, dt -> DiscretePlant

References
----------
- Foster, Tinker, Nurre & Till, "The Solar Array-Induced Disturbance of the Hubble Space Telescope
  Pointing System", NASA TP-3556 / JSR 1995, Eqs. (10)-(11).
- Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed., §4.3 (ZOH
  equivalent via the matrix exponential of the augmented matrix).
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import scipy.linalg

from jitterlab.control.config import AXES, ReferencePlantConfig
from jitterlab.errors import InputError
from jitterlab.modal import ModalModel

__all__ = [
    "Plant",
    "build_plant",
    "effective_inertia",
    "reference_modal_model",
    "DiscretePlant",
    "discretize_plant",
]

_ROT = slice(3, 6)


def reference_modal_model(cfg: ReferencePlantConfig) -> ModalModel:
    """A rigid telescope with flexible modes each coupled to one body axis (a stand-in plant).

    The rigid rotations are mass-normalised with the inertia J (Φ_rot,r = U Λ^{-1/2} with
    J = U Λ Uᵀ), so Φ_rot,r Φ_rot,rᵀ = J⁻¹. A flexible mode of inertia fraction σ on axis a has
    c.g. rotation √(σ/J_aa) per unit modal coordinate: its torque-to-attitude residue is σ/J_aa,
    the modal-inertia ratio of a free-free appendage mode. Its load DOF ``"<label>:modal"`` is
    the generalised force of that mode (Φ_loads = identity on the flexible modes).

    Parameters
    ----------
    cfg : ReferencePlantConfig

    Returns
    -------
    ModalModel
        Three rigid rotations (ω = 0) followed by the flexible modes in ascending frequency.

    Examples
    --------
    >>> from jitterlab.control.config import ReferencePlantConfig, ReferenceModeConfig
    >>> m = reference_modal_model(ReferencePlantConfig(inertia=(10., 0, 0, 0, 20., 0, 0, 0, 30.),
    ...     modes=(ReferenceModeConfig(frequency_hz=0.1, axis="V2", inertia_fraction=0.2),)))
    >>> m.frequencies_hz.tolist(), m.load_dofs
    ([0.0, 0.0, 0.0, 0.1], ('mode 4:modal',))
    >>> np.round(effective_inertia(m), 6).diagonal().tolist()
    [10.0, 20.0, 30.0]
    """
    J = np.asarray(cfg.inertia, dtype=float).reshape(3, 3)
    if not np.allclose(J, J.T, rtol=0, atol=1e-9 * np.abs(J).max()):
        raise InputError("reference_plant inertia: expected a symmetric 3×3 matrix")
    lam, U = np.linalg.eigh(J)
    if lam.min() <= 0:
        raise InputError("reference_plant inertia: expected a positive-definite matrix")
    phi_r = U / np.sqrt(lam)
    modes = sorted(cfg.modes, key=lambda m: m.frequency_hz)
    nf = len(modes)
    n = 3 + nf
    phi_cg = np.zeros((6, n))
    phi_cg[3:, :3] = phi_r
    labels = ["rigid rotation 1", "rigid rotation 2", "rigid rotation 3"]
    for j, m in enumerate(modes):
        a = AXES.index(m.axis)
        phi_cg[3 + a, 3 + j] = np.sqrt(m.inertia_fraction / J[a, a])
        labels.append(m.label or f"mode {3 + j + 1}")
    phi_loads = np.hstack([np.zeros((nf, 3)), np.eye(nf)])
    return ModalModel(
        frequencies_hz=np.array([0.0] * 3 + [m.frequency_hz for m in modes]),
        damping_ratio=np.array([0.0] * 3 + [m.damping_ratio for m in modes]),
        labels=tuple(labels),
        phi_cg=phi_cg,
        load_dofs=tuple(f"{lab}:modal" for lab in labels[3:]),
        phi_loads=phi_loads,
    )


def effective_inertia(model: ModalModel, rigid_threshold_hz: float = 1e-3) -> np.ndarray:
    """Rigid-body inertia about the c.g. [kg·m²] from the rigid modes: (Φ_rot,r Φ_rot,rᵀ)⁻¹.

    For mass-normalised rigid-body modes Φ_r Φ_rᵀ = M_rb⁻¹ restricted to the c.g. DOFs, so the
    rotation block's inverse is the inertia the attitude controller sees (for a c.g. origin).

    Raises
    ------
    InputError
        If the rigid modes do not span the three rotations.
    """
    r = model.rigid_mask(rigid_threshold_hz)
    phi = np.asarray(model.phi_cg, dtype=float)
    flex = phi[:, r]
    minv = flex @ flex.T
    rot = minv[_ROT, _ROT]
    if np.linalg.matrix_rank(rot, tol=1e-12 * max(np.abs(rot).max(), 1e-300)) < 3:
        raise InputError("modal model: the rigid-body modes do not span the three c.g. rotations; "
                         "the attitude plant needs a free-free model with its rigid-body modes")
    # Rigid translations and rotations couple when the origin is not the c.g.; the attitude loop
    # sees the Schur complement of the full rigid-body mass matrix on the rotations.
    try:
        m_rb = np.linalg.inv(minv) if np.linalg.matrix_rank(minv) == 6 else None
    except np.linalg.LinAlgError:
        m_rb = None
    if m_rb is not None:
        return m_rb[_ROT, _ROT] - m_rb[_ROT, :3] @ np.linalg.solve(m_rb[:3, :3], m_rb[:3, _ROT])
    return np.linalg.inv(rot)


@dataclasses.dataclass(frozen=True)
class Plant:
    """The continuous plant.

    Attributes
    ----------
    sys : control.StateSpace
        States [q; q̇] (2n), inputs ``input_names``, outputs ``output_names``.
    model : ModalModel
        The modes kept (rigid rotations first as in the source, then flexible ascending).
    omega : ndarray (n,) [rad/s]
    zeta : ndarray (n,)
    phi_rot : ndarray (3, n) [rad per unit modal coordinate]
    phi_loads : ndarray (k, n)
    gyro_axes : ndarray (m, 3)
        Unit input axes of the gyros in V1-V2-V3.
    inertia : ndarray (3, 3) [kg·m²]
        `effective_inertia` of the model.
    input_names, output_names : tuple of str
    """

    sys: control.StateSpace
    model: ModalModel
    omega: np.ndarray
    zeta: np.ndarray
    phi_rot: np.ndarray
    phi_loads: np.ndarray
    gyro_axes: np.ndarray
    inertia: np.ndarray
    input_names: tuple
    output_names: tuple

    @property
    def n_modes(self) -> int:
        return len(self.omega)

    @property
    def n_loads(self) -> int:
        return self.phi_loads.shape[0]

    @property
    def n_flexible(self) -> int:
        return int(np.sum(self.omega > 0))


def build_plant(model: ModalModel, gyro_axes=None, max_flexible_modes: int | None = None,
                rigid_threshold_hz: float = 1e-3, internal_loads: bool = True) -> Plant:
    """Build the rigid + flexible pointing plant from a modal model.

    Parameters
    ----------
    model : ModalModel
        Free-free coupled model with its rigid-body modes (structure stage).
    gyro_axes : array_like (m, 3), optional
        Gyro input axes in V1-V2-V3 (normalised here); their rates are extra outputs.
    max_flexible_modes : int, optional
        Keep only the lowest flexible modes (all when None).
    rigid_threshold_hz : float
        Modes below this frequency [Hz] are rigid (ω set to exactly 0).
    internal_loads : bool
        The loads are internal to the spacecraft (array forces applied with their reactions at
        the body, as the loads stage gives them): their rigid-body generalised force is zero, so
        the rigid-mode columns of Φ_loadsᵀ are dropped. False: external loads.

    Returns
    -------
    Plant

    Examples
    --------
    >>> from jitterlab.control.config import ReferencePlantConfig, ReferenceModeConfig
    >>> m = reference_modal_model(ReferencePlantConfig(inertia=(10., 0, 0, 0, 20., 0, 0, 0, 30.)))
    >>> p = build_plant(m, gyro_axes=[[1, 1, 0]])
    >>> p.sys.nstates, p.sys.ninputs, p.sys.noutputs
    (6, 3, 7)
    >>> # torque-to-rate of the rigid V2 axis: 1/(J s)
    >>> round(float(abs(p.sys(1j)[4, 1])), 6)
    0.05
    """
    phi_cg = np.asarray(model.phi_cg, dtype=float)
    rot = phi_cg[_ROT]
    scale = max(np.abs(rot).max(), 1e-300)
    observable = np.linalg.norm(rot, axis=0) > 1e-9 * scale
    f = np.asarray(model.frequencies_hz, dtype=float)
    rigid = f < rigid_threshold_hz
    keep = observable.copy()
    if max_flexible_modes is not None:
        flex_idx = np.flatnonzero(observable & ~rigid)
        keep[flex_idx[max_flexible_modes:]] = False
    inertia = effective_inertia(model, rigid_threshold_hz)
    m = model.select(keep)
    omega = np.where(np.asarray(m.frequencies_hz) < rigid_threshold_hz, 0.0, m.omega)
    zeta = np.asarray(m.damping_ratio, dtype=float)
    phi_rot = np.asarray(m.phi_cg, dtype=float)[_ROT]
    phi_loads = np.asarray(m.phi_loads, dtype=float).copy()
    if internal_loads:
        phi_loads[:, omega == 0] = 0.0
    if gyro_axes is None or len(gyro_axes) == 0:
        G = np.zeros((0, 3))
    else:
        G = np.atleast_2d(np.asarray(gyro_axes, dtype=float))
        if G.shape[1] != 3:
            raise InputError(f"gyro axes: expected rows of three components, got shape {G.shape}")
        norms = np.linalg.norm(G, axis=1)
        if np.any(norms == 0):
            raise InputError("gyro axes: a gyro axis is the zero vector")
        G = G / norms[:, None]
    n = len(omega)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.diag(omega**2), -np.diag(2 * zeta * omega)]])
    B = np.vstack([np.zeros((n, 3 + phi_loads.shape[0])), np.hstack([phi_rot.T, phi_loads.T])])
    C = np.vstack([np.hstack([phi_rot, np.zeros((3, n))]),
                   np.hstack([np.zeros((3, n)), phi_rot]),
                   np.hstack([np.zeros((G.shape[0], n)), G @ phi_rot])])
    D = np.zeros((C.shape[0], B.shape[1]))
    in_names = tuple(f"tau_{a}" for a in AXES) + tuple(f"load:{d}" for d in m.load_dofs)
    out_names = (tuple(f"theta_{a}" for a in AXES) + tuple(f"omega_{a}" for a in AXES)
                 + tuple(f"gyro_{i + 1}" for i in range(G.shape[0])))
    sys = control.ss(A, B, C, D, inputs=list(in_names), outputs=list(out_names), name="plant")
    return Plant(sys=sys, model=m, omega=omega, zeta=zeta, phi_rot=phi_rot, phi_loads=phi_loads,
                 gyro_axes=G, inertia=inertia, input_names=in_names, output_names=out_names)


@dataclasses.dataclass(frozen=True)
class DiscretePlant:
    """Exact zero-order-hold discretisation of a `Plant`, kept mode by mode.

    For each mode i: [q, q̇]_{k+1} = Ad[i] [q, q̇]_k + gamma[i] · f_i,k where f_i is the mode's
    generalised force held over the sample, f = Φ_rotᵀ τ + Φ_loadsᵀ F.

    Attributes
    ----------
    dt : float [s]
    Ad : ndarray (n, 2, 2)
    gamma : ndarray (n, 2)
    sys : control.StateSpace
        The same discretisation as one discrete `StateSpace` (states [q; q̇]).
    plant : Plant
    """

    dt: float
    Ad: np.ndarray
    gamma: np.ndarray
    sys: control.StateSpace
    plant: Plant


def discretize_plant(plant: Plant, dt: float) -> DiscretePlant:
    """Exact ZOH discretisation per mode (expm of the 3×3 augmented matrix of each mode).

    Parameters
    ----------
    plant : Plant
    dt : float
        Sample interval [s].

    Examples
    --------
    >>> from jitterlab.control.config import ReferencePlantConfig
    >>> p = build_plant(reference_modal_model(ReferencePlantConfig(inertia=(1., 0, 0, 0, 1., 0, 0, 0, 1.))))
    >>> dp = discretize_plant(p, 0.5)
    >>> dp.Ad[0].tolist(), dp.gamma[0].tolist()   # double integrator: [[1, T], [0, 1]], [T²/2, T]
    ([[1.0, 0.5], [0.0, 1.0]], [0.125, 0.5])
    """
    if not (dt > 0 and np.isfinite(dt)):
        raise InputError(f"dt: expected a positive sample interval in s, got {dt!r}")
    n = plant.n_modes
    Ad = np.empty((n, 2, 2))
    gam = np.empty((n, 2))
    for i, (w, z) in enumerate(zip(plant.omega, plant.zeta)):
        M = np.zeros((3, 3))
        M[0, 1] = 1.0
        M[1, 0] = -w * w
        M[1, 1] = -2.0 * z * w
        M[1, 2] = 1.0
        E = scipy.linalg.expm(M * dt)
        Ad[i] = E[:2, :2]
        gam[i] = E[:2, 2]
    # assemble the [q; q̇] ordering
    A = np.zeros((2 * n, 2 * n))
    idx = np.arange(n)
    A[idx, idx] = Ad[:, 0, 0]
    A[idx, n + idx] = Ad[:, 0, 1]
    A[n + idx, idx] = Ad[:, 1, 0]
    A[n + idx, n + idx] = Ad[:, 1, 1]
    Bgen = np.hstack([plant.phi_rot.T, plant.phi_loads.T])  # (n, 3 + k)
    B = np.vstack([gam[:, :1] * Bgen, gam[:, 1:] * Bgen])
    s = plant.sys
    sys = control.ss(A, B, s.C, s.D, dt, inputs=list(plant.input_names),
                     outputs=list(plant.output_names), name="plant_d")
    return DiscretePlant(dt=float(dt), Ad=Ad, gamma=gam, sys=sys, plant=plant)
