"""The structure stage: beam FE of the solar arrays, Craig–Bampton, coupling to the rigid
telescope, free-free system modes and the exact modal transient response (paper Eqs. 1–11).

Offers
------
coupled_modal_model(scenario)        the free-free coupled spacecraft as a `jitterlab.modal.ModalModel`
build_coupled_system(scenario)       the same with everything it was built from (appendages, CB, matrices)
modal_response(model, t, F, ...)     exact first-order-hold modal transient -> `ModalResponse`
run_stage(scenario, upstream)        the chain's structure stage -> `StructureResult`
load_dof_names, load_dof_groups      names of the load DOFs (by wing / blanket)
craig_bampton, CraigBamptonModel     reduction of any K, M (sparse shift-invert Lanczos; N = 0: Guyan)
FEAssembler, FEModel, BeamSection    the FE core (`fe`, `beams`)
build_wing, WingModel                the solar-array wing builder (`wing`)
build_hinged_panels, build_tip_mass_boom, AppendageModel
                                     rigid hinged panel arrays and tip-mass booms (`appendages`)
StructureConfig                      the ``[structure]`` scenario table (`config`)
read_matrix, read_boundary           user matrices (.mtx, .npy, .npz, .op4) (`matrices_io`)
modes_summary(model)                 ``[{frequency_hz, damping_ratio, label}]`` for JSON
plots.plot_mode_shapes               the array mode-shape figure (paper Fig. 14)

Load DOFs of the coupled model
------------------------------
Forces [N] along V1, V2, V3 (body axes) at every BI-STEM boom tip and at the spreader-bar centre
of each blanket of both wings, and the moment [N·m] about the drum axis (V2) at each drum::

    "+V2/fwd/boom-inboard-tip:V1"  … ":V3"    (also boom-outboard-tip, spreader-bar-mid;
    "-V2/aft/spreader-bar-mid:V2"                wings +V2/-V2, blankets fwd/aft)
    "+V2/drum:rot_V2"                         (drum stick-slip torque)
    "+V2/fwd/boom-inboard-tip:rot_V1" … ":rot_V3", "+V2/fwd/boom-inboard-root:rot_V1" …
                                              (boom end moments: thermal curvature loads)

``model.phi_loads`` gives the displacement [m] / rotation [rad] at those DOFs per unit modal
coordinate (array tip motion), ``model.phi_cg`` the c.g. translations and rotations; the
generalised force of a load history F (nt, k) is ``F @ model.phi_loads``. Blanket axes
(length/width/normal) for projecting in-plane and out-of-plane loads: `jitterlab.spacecraft.appendage_frame`.
"""

from __future__ import annotations

import dataclasses

from typing import TYPE_CHECKING

import numpy as np

from jitterlab.display import StageResult
from jitterlab.errors import InputError
from jitterlab.modal import CG_DOFS, ModalModel
from jitterlab.structure.config import StructureConfig

if TYPE_CHECKING:  # imported where used: reading the [structure] table stays light
    import xarray as xr

    from jitterlab.structure.system import CoupledArraySystem
    from jitterlab.structure.transient import ModalResponse

#: Attribute -> submodule, imported on first use (PEP 562): loading a scenario reads the
#: [structure] table without scipy.linalg, the FE builders or the numba transient kernel.
_LAZY = {
    "AppendageModel": "appendages", "build_hinged_panels": "appendages", "build_tip_mass_boom": "appendages",
    "CraigBamptonModel": "craig_bampton", "craig_bampton": "craig_bampton",
    "BeamSection": "fe", "FEAssembler": "fe", "FEModel": "fe",
    "read_boundary": "matrices_io", "read_matrix": "matrices_io",
    "CoupledArraySystem": "system", "build_coupled_system": "system", "load_dof_groups": "system",
    "load_dof_names": "system", "WingModel": "wing", "build_wing": "wing",
    "ModalResponse": "transient", "modal_foh_response": "transient",
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"jitterlab.structure.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "coupled_modal_model",
    "build_coupled_system",
    "CoupledArraySystem",
    "modal_response",
    "ModalResponse",
    "run_stage",
    "StructureResult",
    "load_dof_names",
    "load_dof_groups",
    "craig_bampton",
    "CraigBamptonModel",
    "FEAssembler",
    "FEModel",
    "BeamSection",
    "build_wing",
    "WingModel",
    "build_hinged_panels",
    "build_tip_mass_boom",
    "AppendageModel",
    "StructureConfig",
    "modes_summary",
    "read_matrix",
    "read_boundary",
]


def coupled_modal_model(scenario) -> ModalModel:
    """The free-free coupled telescope + solar-array system of a scenario.

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
        Its ``[spacecraft]``, ``[attitude]`` and ``[structure]``.

    Returns
    -------
    ModalModel
        Six rigid-body modes (0 Hz) then the flexible modes up to ``max_frequency_hz``; load
        DOFs as listed in this module's docstring.

    Examples
    --------
    >>> from jitterlab.config import load_scenario
    >>> m = coupled_modal_model(load_scenario("hst-1990"))
    >>> m.labels[6], round(float(m.frequencies_hz[6]), 3)
    ('-V2 wing out-of-plane 1', 0.128)
    >>> "+V2/drum:rot_V2" in m.load_dofs
    True
    """
    from jitterlab.structure.system import build_coupled_system

    return build_coupled_system(scenario).model


def modal_response(model: ModalModel, t, F, q0=None, qd0=None, generalized: bool = False) -> ModalResponse:
    """Exact modal transient response to piecewise-linear (first-order-hold) loads, Eqs. (10)–(11).

    Parameters
    ----------
    model : ModalModel
    t : array_like (nt,) [s]
        Uniformly spaced sample times.
    F : array_like (nt, k)
        Loads at the samples, linear in between: forces [N] / moments [N·m] on
        ``model.load_dofs`` (k = len(load_dofs)); or, with ``generalized=True``, generalised
        modal forces (k = model.n_modes), e.g. ``tau @ model.phi_cg[3:]`` for a body torque τ.
    q0, qd0 : array_like (n_modes,), optional
        Initial modal displacement and velocity.
    generalized : bool
        See `F`.

    Returns
    -------
    ModalResponse
        ``t, q, qd`` (unpacks as ``q, qd``); ``.cg_rate`` (nt, 6) are the c.g. velocities and the
        body rates about V1..V3 [rad/s] = Φ_cg q̇ (Eq. 11).

    Raises
    ------
    InputError
        Non-uniform or too short `t`, or `F` of the wrong shape.

    Examples
    --------
    A 1 N·m step torque about V1 on the rigid telescope alone: rate = τ t / J₁₁.

    >>> m = ModalModel(np.zeros(1), np.zeros(1), ("rigid",), np.array([[0], [0], [0], [0.01], [0], [0]]),
    ...                ("body:rot_V1",), np.array([[0.01]]))      # J11 = 1/0.01² = 1e4 kg·m²
    >>> r = modal_response(m, np.linspace(0, 10, 11), np.ones((11, 1)))
    >>> round(float(r.cg_rate[-1, 3]), 12)
    0.001
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        raise InputError("t: expected at least two sample times")
    dt = np.diff(t)
    h = float(dt.mean())
    if not (h > 0) or np.max(np.abs(dt - h)) > 1e-9 * max(abs(t[-1]), h):
        raise InputError("t: expected uniformly spaced, increasing sample times")
    F = np.asarray(F, dtype=float)
    if generalized:
        if F.shape != (len(t), model.n_modes):
            raise InputError(f"F: expected generalised forces of shape ({len(t)}, {model.n_modes}), got {F.shape}")
        f = F
    else:
        if F.shape != (len(t), len(model.load_dofs)):
            raise InputError(f"F: expected shape ({len(t)}, {len(model.load_dofs)}) on model.load_dofs, got {F.shape}")
        f = F @ np.asarray(model.phi_loads)
    from jitterlab.structure.transient import ModalResponse, modal_foh_response

    q, qd = modal_foh_response(model.omega, model.damping_ratio, h, f, q0, qd0)
    return ModalResponse(t=t, q=q, qd=qd, phi_cg=np.asarray(model.phi_cg))


def modes_summary(model: ModalModel) -> list[dict]:
    """``[{frequency_hz, damping_ratio, label}]`` (the ``modes`` part of DESIGN's JSON)."""
    return [{"frequency_hz": float(f), "damping_ratio": float(z), "label": l}
            for f, z, l in zip(model.frequencies_hz, model.damping_ratio, model.labels)]


@dataclasses.dataclass(frozen=True, repr=False)
class StructureResult(StageResult):
    """Result of the structure stage.

    Attributes
    ----------
    model : ModalModel
        The coupled free-free model (the contract for loads and control).
    system : CoupledArraySystem
        How it was built (wings, CB components, system matrices).
    summary : dict
        ``{"modes": [{frequency_hz, damping_ratio, label}], "n_rigid_modes", "n_flexible_modes",
        "array_mass_kg", "cg_offset_m", "appendages": {NAME: {kind, mass_kg,
        boom_bending_stiffness_N_m2}}}`` (the composite c.g. relative to the bus c.g.; the booms'
        beam EI as built, out-of-plane and in-plane).
    dataset : xarray.Dataset
        ``frequency`` [Hz], ``damping_ratio``, ``phi_cg`` (cg_dof, mode) per mode.
    """

    model: ModalModel
    system: CoupledArraySystem
    summary: dict
    dataset: xr.Dataset


def run_stage(scenario, upstream: dict | None = None) -> StructureResult:
    """The chain's structure stage: the coupled model of the scenario's ``[spacecraft]``."""
    import xarray as xr

    from jitterlab.structure.system import build_coupled_system

    cs = build_coupled_system(scenario)
    m = cs.model
    summary = {
        "modes": modes_summary(m),
        "n_rigid_modes": int(m.rigid_mask().sum()),
        "n_flexible_modes": int((~m.rigid_mask()).sum()),
        "array_mass_kg": float(sum(w.mass for w in cs.wings)),
        "cg_offset_m": [float(x) for x in cs.cg],
        "appendages": {w.side: {"kind": scenario.spacecraft.appendages[w.side].kind, "mass_kg": float(w.mass),
                                **({"boom_bending_stiffness_N_m2": [float(x) for x in w.boom_bending_stiffness]}
                                   if getattr(w, "boom_bending_stiffness", ()) else {})}
                       for w in cs.wings},
    }
    mode = np.arange(m.n_modes)
    ds = xr.Dataset(
        {
            "frequency": ("mode", np.asarray(m.frequencies_hz), {"units": "Hz", "long_name": "natural frequency"}),
            "damping_ratio": ("mode", np.asarray(m.damping_ratio), {"units": "1", "long_name": "modal damping ratio"}),
            "phi_cg": (("cg_dof", "mode"), np.asarray(m.phi_cg),
                       {"units": "m or rad per unit modal coordinate (kg^-1/2)",
                        "long_name": "c.g. mode shapes (translations V1..V3, rotations V1..V3)"}),
        },
        coords={"mode": ("mode", mode, {"units": "1"}), "cg_dof": ("cg_dof", list(CG_DOFS)),
                "label": ("mode", list(m.labels))},
    )
    return StructureResult(model=m, system=cs, summary=summary, dataset=ds)
