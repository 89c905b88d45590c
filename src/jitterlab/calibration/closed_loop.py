"""Closed-loop poles of the pointing loop, labelled by the structural mode each one continues.

Flight telemetry taken with the attitude controller active shows the poles of the closed
loop, not of the structure: the controller's gain at a mode's frequency moves it (for
hst-1990's 0.2 Hz baseline controller the first -V2 out-of-plane mode is at 0.1277 Hz with
ζ = 1.09 % in the loop against 0.1282 Hz, ζ = 1.00 % in free drift). A calibration from such a
record compares the identified poles with these.

Definition
----------
The loop is the chain's own: the plant of the control stage (`jitterlab.control.plant.build_plant`
of the coupled modal model, the scenario's gyros and ``max_flexible_modes``), the scenario's
``active`` controller (`jitterlab.control.controllers.design_controllers`), discretised at the
control rate, and closed by `jitterlab.control.analysis.closed_loop`. Each eigenvalue z of the
discrete closed loop with Im z > 0 is mapped to s = ln(z)/T: frequency |s|/2π, damping
−Re(s)/|s|.

Labels (the matching rule)
--------------------------
A closed-loop pole is given the label of the plant mode that holds most of its eigenvector's
modal energy, e_j = ω_j² |q_j|² + |q̇_j|² over the plant's modal coordinates (the controller's
states are not counted). When several poles fall to one mode, the one with the largest energy
fraction keeps the label. Poles dominated by a rigid-body rotation are the attitude loop's own
poles: they are listed with ``rigid = True`` and are not addressable as ``closed_loop_modes``
(they have no structural counterpart), but telemetry pairing uses them so that an identified
attitude-loop pole is not mistaken for a structural one.

Visibility in a pulse test: the residue of the pole in the torque-to-rate response,
‖C_ω v_k‖ · |w_kᵀ b_a| (v_k, w_k the right and left eigenvectors, b_a the body-torque input
about axis a, C_ω the body-rate outputs).

Offers
------
closed_loop_system     scenario (+ modal model) -> (ClosedLoop, DiscretePlant)
closed_loop_poles      the labelled poles (``closed_loop_modes`` of a calibration summary)
LoopPoles              all poles with labels and per-axis visibility (for pairing)
loop_poles
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jitterlab.errors import InputError

__all__ = ["closed_loop_system", "closed_loop_poles", "LoopPoles", "loop_poles", "F_MAX_HZ"]

#: Poles above this frequency are not reported (the pulse tests identify below 1.2 Hz).
F_MAX_HZ = 2.0


def closed_loop_system(scenario, model=None):
    """The discrete closed loop of the scenario's plant and its ``active`` controller.

    Parameters
    ----------
    scenario : Scenario
        Needs a ``[control]`` table.
    model : jitterlab.modal.ModalModel, optional
        Default `jitterlab.structure.coupled_modal_model` (scenario).

    Returns
    -------
    (jitterlab.control.analysis.ClosedLoop, jitterlab.control.plant.DiscretePlant)
    """
    from jitterlab.control.analysis import closed_loop
    from jitterlab.control.stage import _base_dir, control_loop

    cfg = getattr(scenario, "control", None)
    if cfg is None:
        raise InputError(f"scenario {scenario.name!r} has no [control] table: closed-loop poles need the attitude "
                         "controller (use open-loop matching for a free-drift record)")
    if model is None:
        from jitterlab.structure import coupled_modal_model

        model = coupled_modal_model(scenario)
    cfg, _, dplant, ctrls = control_loop(cfg, model, _base_dir(scenario))   # the chain's own loop
    return closed_loop(dplant, ctrls[cfg.active]), dplant


@dataclasses.dataclass(frozen=True)
class LoopPoles:
    """Closed-loop poles with Im z > 0 below `F_MAX_HZ`, labelled (module docstring).

    Attributes
    ----------
    frequency_hz, damping_ratio : ndarray (K,)
    labels : tuple of str          the dominant plant mode's label
    rigid : ndarray of bool (K,)   dominated by a rigid-body rotation (the attitude loop)
    unique : ndarray of bool (K,)  holds its label (largest energy fraction among poles of that mode)
    energy_fraction : ndarray (K,)
    open_loop_frequency_hz, open_loop_damping_ratio : ndarray (K,)   of the dominant plant mode
    visibility : ndarray (3, K)    residue in the rate response to a torque about V1, V2, V3
    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    labels: tuple
    rigid: np.ndarray
    unique: np.ndarray
    energy_fraction: np.ndarray
    open_loop_frequency_hz: np.ndarray
    open_loop_damping_ratio: np.ndarray
    visibility: np.ndarray


def loop_poles(scenario, model=None, f_max_hz: float = F_MAX_HZ) -> LoopPoles:
    """All labelled closed-loop poles of `scenario` (see `LoopPoles`)."""
    cl, dplant = closed_loop_system(scenario, model)
    plant = dplant.plant
    n = plant.n_modes
    A = np.asarray(cl.sys.A)
    B = np.asarray(cl.sys.B)
    C = np.asarray(cl.sys.C)
    ev, V = np.linalg.eig(A)
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        W = np.linalg.pinv(V)
    k_loads = plant.n_loads
    b_tau = B[:, k_loads:k_loads + 3]               # dtau_V1..3
    c_om = C[3:6]                                   # omega_V1..3
    z = ev.astype(complex)
    with np.errstate(divide="ignore"):
        s = np.log(z) / dplant.dt
    f = np.abs(s) / (2 * np.pi)
    keep = np.flatnonzero((z.imag > 0) & (f <= f_max_hz) & (f > 0))
    omega2 = np.asarray(plant.omega, float) ** 2
    fr, zr, lab, rig, frac, f_ol, z_ol, vis = [], [], [], [], [], [], [], []
    fol_all = np.asarray(plant.model.frequencies_hz, float)
    for k in keep:
        v = V[:, k]
        e = omega2 * np.abs(v[:n]) ** 2 + np.abs(v[n:2 * n]) ** 2
        tot = float(e.sum())
        j = int(np.argmax(e))
        rigid_j = plant.omega[j] == 0     # a rigid coordinate counts by its rate alone (ω = 0)
        fr.append(float(f[k]))
        zr.append(float(-s[k].real / abs(s[k])))
        lab.append(plant.model.labels[j])
        rig.append(bool(rigid_j))
        frac.append(float(e[j] / tot) if tot > 0 else 0.0)
        f_ol.append(float(fol_all[j]))
        z_ol.append(float(plant.zeta[j]))
        vis.append(np.linalg.norm(c_om @ v) * np.abs(W[k] @ b_tau))
    frac_a = np.array(frac)
    unique = np.zeros(len(lab), bool)
    best: dict[str, int] = {}
    for i, lb in enumerate(lab):
        if lb not in best or frac_a[i] > frac_a[best[lb]]:
            best[lb] = i
    unique[list(best.values())] = True
    order = np.argsort(fr)
    pick = (lambda a: np.asarray(a)[order])
    return LoopPoles(frequency_hz=pick(fr), damping_ratio=pick(zr), labels=tuple(np.asarray(lab, object)[order]),
                     rigid=pick(rig).astype(bool), unique=pick(unique).astype(bool), energy_fraction=pick(frac),
                     open_loop_frequency_hz=pick(f_ol), open_loop_damping_ratio=pick(z_ol),
                     visibility=(np.array(vis).T[:, order] if vis else np.zeros((3, 0))))


def closed_loop_poles(scenario, model=None, f_max_hz: float = F_MAX_HZ) -> list[dict]:
    """The structural closed-loop poles, one per plant mode label (the ``closed_loop_modes`` of a
    calibration summary): ``label``, ``frequency_hz``, ``damping_ratio``,
    ``open_loop_frequency_hz``, ``open_loop_damping_ratio``, ``energy_fraction``.

    Examples
    --------
    >>> from jitterlab.config import load_scenario
    >>> p = {m["label"]: m for m in closed_loop_poles(load_scenario("hst-1990"))}
    >>> m = p["-V2 wing out-of-plane 1"]
    >>> m["damping_ratio"] > m["open_loop_damping_ratio"]      # the loop adds damping to the first mode
    True
    """
    lp = loop_poles(scenario, model, f_max_hz)
    out = []
    for i in range(lp.frequency_hz.size):
        if lp.rigid[i] or not lp.unique[i]:
            continue
        out.append({"label": lp.labels[i], "frequency_hz": float(lp.frequency_hz[i]),
                    "damping_ratio": float(lp.damping_ratio[i]),
                    "open_loop_frequency_hz": float(lp.open_loop_frequency_hz[i]),
                    "open_loop_damping_ratio": float(lp.open_loop_damping_ratio[i]),
                    "energy_fraction": float(lp.energy_fraction[i])})
    return out
