"""The modal model: the contract between the structure stage and the loads and control stages.

A `ModalModel` is a free-free (or constrained) structure in mass-normalised modal coordinates q,

    q̈ + 2 ζ ω q̇ + ω² q = Φ_loadsᵀ F(t) + Φ_cg,rotᵀ τ(t)

with output c.g. motion x_cg = Φ_cg q (translations along V1..V3 [m], rotations about V1..V3
[rad]) and physical motion at the named load points x_load = Φ_loads q (paper Eqs. 10-11).
Rigid-body modes are included with ω = 0 (six for a free-free model), so a torque τ applied to
the telescope body drives both the rigid-body rotation and the flexible modes through Φ_cg's
rotation rows.

Offers
------
ModalModel       frozen dataclass of the arrays above, with labels
CG_DOFS          names of the six rows of ``phi_cg``
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jitterlab.errors import InputError

__all__ = ["ModalModel", "CG_DOFS"]

#: Rows of `ModalModel.phi_cg`: c.g. translations [m] then rotations [rad], body axes V1..V3.
CG_DOFS = ("x_V1", "x_V2", "x_V3", "rot_V1", "rot_V2", "rot_V3")


@dataclasses.dataclass(frozen=True)
class ModalModel:
    """A structure in mass-normalised modal coordinates (the structure stage's output).

    Attributes
    ----------
    frequencies_hz : ndarray (n,)
        Natural frequencies, ascending; rigid-body modes ≈ 0.
    damping_ratio : ndarray (n,)
        Modal damping ratios ζ (0 for rigid-body modes).
    labels : tuple of str (n,)
        One label per mode ("rigid V2 rotation", "+V2 wing out-of-plane bending 1", ...).
    phi_cg : ndarray (6, n)
        c.g. translation [m] and rotation [rad] per unit modal coordinate; rows `CG_DOFS`.
    load_dofs : tuple of str (k,)
        Names of the physical DOFs where loads are applied and motion is read, e.g.
        ``"+V2/upper/inboard-boom-tip:V1"`` (force along V1 at that point) or
        ``"-V2/drum:rot_V2"`` (moment about V2 there). The structure stage documents them.
    phi_loads : ndarray (k, n)
        Mode shapes at `load_dofs` (m or rad per unit modal coordinate); the generalised force
        of a load vector F is ``phi_loads.T @ F``.
    """

    frequencies_hz: np.ndarray
    damping_ratio: np.ndarray
    labels: tuple
    phi_cg: np.ndarray
    load_dofs: tuple
    phi_loads: np.ndarray

    def __post_init__(self):
        n = len(self.frequencies_hz)
        f = np.asarray(self.frequencies_hz)
        if f.ndim != 1 or np.any(f < 0) or not np.all(np.isfinite(f)):
            raise InputError("ModalModel.frequencies_hz: expected a 1-D array of finite values >= 0 Hz")
        if np.any(np.diff(f) < 0):
            raise InputError("ModalModel.frequencies_hz: expected ascending frequencies")
        if np.shape(self.damping_ratio) != (n,) or np.any(np.asarray(self.damping_ratio) < 0):
            raise InputError(f"ModalModel.damping_ratio: expected {n} values >= 0")
        if len(self.labels) != n:
            raise InputError(f"ModalModel.labels: expected {n} labels, got {len(self.labels)}")
        if np.shape(self.phi_cg) != (6, n):
            raise InputError(f"ModalModel.phi_cg: expected shape (6, {n}), got {np.shape(self.phi_cg)}")
        if np.shape(self.phi_loads) != (len(self.load_dofs), n):
            raise InputError(
                f"ModalModel.phi_loads: expected shape ({len(self.load_dofs)}, {n}), got {np.shape(self.phi_loads)}"
            )

    @property
    def n_modes(self) -> int:
        """Number of modes, rigid-body modes included."""
        return len(self.frequencies_hz)

    @property
    def omega(self) -> np.ndarray:
        """Natural frequencies [rad/s]."""
        return 2.0 * np.pi * np.asarray(self.frequencies_hz, dtype=float)

    def rigid_mask(self, threshold_hz: float = 1e-3) -> np.ndarray:
        """True for rigid-body modes (frequency below `threshold_hz`)."""
        return np.asarray(self.frequencies_hz) < threshold_hz

    def load_index(self, names) -> np.ndarray:
        """Row indices of `load_dofs` for the given names (InputError for an unknown name)."""
        lookup = {n: i for i, n in enumerate(self.load_dofs)}
        try:
            return np.array([lookup[n] for n in names], dtype=int)
        except KeyError as exc:
            raise InputError(f"unknown load DOF {exc.args[0]!r}; known: {', '.join(self.load_dofs)}") from None

    def select(self, mask) -> "ModalModel":
        """A new model keeping only the modes where `mask` is True."""
        mask = np.asarray(mask, dtype=bool)
        return dataclasses.replace(
            self,
            frequencies_hz=np.asarray(self.frequencies_hz)[mask],
            damping_ratio=np.asarray(self.damping_ratio)[mask],
            labels=tuple(l for l, m in zip(self.labels, mask) if m),
            phi_cg=np.asarray(self.phi_cg)[:, mask],
            phi_loads=np.asarray(self.phi_loads)[:, mask],
        )
