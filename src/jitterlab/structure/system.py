"""The coupled telescope + solar-array system from a scenario: the structure stage's model.

`build_coupled_system` builds both wings (`jitterlab.structure.wing`), reduces each by
Craig–Bampton at its attach node, couples them to the rigid telescope (`coupling`), solves the
free-free problem and packs the result into a `jitterlab.modal.ModalModel` with:

- six rigid-body modes (0 Hz, labelled ``"rigid x_V1"`` … ``"rigid rot_V3"``) and the flexible
  modes up to ``max_frequency_hz`` (at most ``max_flexible_modes``), labelled by the wing that
  carries most of their kinetic energy and its dominant direction, e.g.
  ``"+V2 wing out-of-plane 1"``, ``"both wings in-plane 2"``, and ``"-V2 wing blanket
  out-of-plane 1"`` for modes of the tensioned blankets alone (>90 % of the kinetic energy in the strips);
- damping ``damping_ratio`` (or ``damping_ratios`` per mode) on the flexible modes, 0 on rigid;
- ``load_dofs`` (forces [N] / moments [N·m] in body axes; ``phi_loads`` rows are the
  displacements [m] / rotations [rad] there):

  ``W/B/boom-inboard-tip:V1|V2|V3``, ``W/B/boom-outboard-tip:V1|V2|V3`` (BI-STEM boom tips),
  ``W/B/spreader-bar-mid:V1|V2|V3`` (spreader-bar centre),
  ``W/B/spreader-bar-inboard|outboard:V1|V2|V3`` (the bar's ends on the compensator rails:
  the rail friction and spring forces act there),
  ``W/B/boom-inboard-tip:rot_V1|rot_V2|rot_V3``, ``W/B/boom-outboard-tip:rot_V*`` and
  ``W/B/boom-inboard-root:rot_V*``, ``W/B/boom-outboard-root:rot_V*`` (moments [N·m] at the
  booms' two ends: the consistent loads of their thermal curvature, the root ones reacted on
  the drum/spar), for W in {+V2, -V2}, B in {fwd, aft}; and
  ``W/drum:V1|V2|V3`` and ``W/drum:rot_V1|rot_V2|rot_V3`` (the drum centre on its spar: the
  blanket tension's reaction at the axle, the bearing friction torque about the drum axis).

Offers
------
CoupledArraySystem     everything built: wings, CB components, system matrices, modes, model
build_coupled_system   StructureConfig -> CoupledArraySystem
load_dof_names         the load DOF names of one wing / blanket
load_dof_groups        {wing: {"drum": [...], "fwd": [...], "aft": [...]}} for a ModalModel
"""

from __future__ import annotations

import collections
import dataclasses

import numpy as np

from jitterlab.errors import InputError
from jitterlab.modal import CG_DOFS, ModalModel
from jitterlab.structure.coupling import (Component, couple, couple_matrix, free_free_modes, modal_damping_ratios,
                                          rigid_body_mass_matrix, rigid_transform)
from jitterlab.structure.wing import build_wing

__all__ = ["CoupledArraySystem", "build_coupled_system", "build_appendages", "load_dof_names", "load_dof_groups"]

_AXES = ("V1", "V2", "V3")
_POINT_KINDS = ("boom-inboard-tip", "boom-outboard-tip", "spreader-bar-mid", "spreader-bar-inboard",
                "spreader-bar-outboard")


def load_dof_names(side: str, blanket: str | None = None) -> list[str]:
    """Load DOF names of wing `side` ("+V2"/"-V2"): one blanket's points, or the drum if None.

    Examples
    --------
    >>> load_dof_names("+V2")[-3:]
    ['+V2/drum:rot_V1', '+V2/drum:rot_V2', '+V2/drum:rot_V3']
    >>> load_dof_names("-V2", "aft")[:2]
    ['-V2/aft/boom-inboard-tip:V1', '-V2/aft/boom-inboard-tip:V2']
    """
    if blanket is None:
        return [f"{side}/drum:{a}" for a in _AXES] + [f"{side}/drum:rot_{a}" for a in _AXES]
    forces = [f"{side}/{blanket}/{p}:{a}" for p in _POINT_KINDS for a in _AXES]
    moments = [f"{side}/{blanket}/boom-{e}-{end}:rot_{a}" for e in ("inboard", "outboard")
               for end in ("root", "tip") for a in _AXES]
    return forces + moments


def load_dof_groups(model: ModalModel) -> dict:
    """The model's load DOFs grouped ``{wing: {"drum": [...], "fwd": [...], "aft": [...]}}``."""
    out: dict = {}
    for name in model.load_dofs:
        path, _ = name.split(":")
        parts = path.split("/")
        wing = parts[0]
        group = "drum" if parts[1] == "drum" else parts[1]
        out.setdefault(wing, {}).setdefault(group, []).append(name)
    return out


@dataclasses.dataclass(frozen=True)
class CoupledArraySystem:
    """The coupled HST-type system and how it was built (for plots, checks and tests).

    Attributes
    ----------
    config : StructureConfig
    wings : tuple of WingModel
    system : CoupledSystem
    frequencies_hz : ndarray (n_sys,)
        All free-free frequencies of the coupled system (6 rigid + every flexible).
    Phi : ndarray (n_sys, n_sys)
        Mass-normalised system modes.
    model : ModalModel
        The retained modes as the stage's output contract.
    keep : ndarray int
        Indices of the retained modes in `frequencies_hz`.
    cg : ndarray (3,) [m]
        The composite c.g. (the model's reference point) relative to the bus c.g.
    shares : ndarray (len(keep), n_appendages)
        Each appendage's share of each retained mode's kinetic energy (0 for rigid modes).
    """

    config: object
    wings: tuple
    system: object
    frequencies_hz: np.ndarray
    Phi: np.ndarray
    model: ModalModel
    keep: np.ndarray
    cg: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    shares: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 0)))

    def physical_shapes(self, k: int, modes=None) -> np.ndarray:
        """Wing k's full node DOFs (6·nn, m) for system modes `modes` (default: retained)."""
        modes = self.keep if modes is None else np.asarray(modes)
        wing = self.wings[k]
        cb = self.system.components[k].cb
        z = self.system.T2(k) @ self.Phi[:, modes]
        indep = cb.recovery(np.arange(cb.n_dof)) @ z
        return wing.fe.T @ indep


def _point_rows(wing, cb, node, comps):
    """(len(comps), 6+N) CB-coordinate rows of node DOFs (constrained nodes via the FE T map)."""
    Trows = wing.fe.full_rows(node, comps).tocsr()
    cols = np.unique(Trows.indices)
    rec = cb.recovery(cols)
    return Trows[:, cols].toarray() @ rec


def _labels(csys, freqs, Phi, keep, n_rigid=6):
    """Mode labels and each appendage's share of each mode's kinetic energy (len(keep), n_app).

    A flexible mode is labelled by the appendage that carries > 80 % of its kinetic energy
    (``"+V2 wing out-of-plane 1"``, or ``"both wings"`` / ``"several appendages"`` otherwise)
    and its dominant direction in the appendages' own axes.
    """
    counts = collections.Counter()
    labels = []
    ener = []
    wings = csys["wings"]
    for k, wing in enumerate(wings):
        cb = csys["system"].components[k].cb
        z = csys["system"].T2(k) @ Phi[:, keep]
        u = cb.recovery(np.arange(cb.n_dof)) @ z
        Md = wing.fe.M.diagonal()
        comp = wing.fe.dof_comp
        e = {}
        for nm, ax in (("n", wing.normal_axis), ("w", wing.width_axis), ("l", wing.length_axis)):
            e[nm] = sum((Md[comp == c][:, None] * u[comp == c] ** 2).sum(0) * ax[c] ** 2 for c in range(3))
        strip = np.array(["/strip" in wing.fe.node_names[k] for k in wing.fe.dof_node])
        e["strip"] = (Md[strip][:, None] * u[strip] ** 2).sum(0) if strip.size else np.zeros(len(keep))
        ener.append(e)
    shares = np.zeros((len(keep), len(wings)))
    for j, idx in enumerate(keep):
        if idx < n_rigid:
            labels.append(f"rigid {CG_DOFS[idx]}")
            continue
        tot = np.array([sum(e[nm][j] for nm in "nwl") for e in ener])
        shares[j] = tot / max(tot.sum(), 1e-300)
        order = np.argsort(-shares[j])
        group = [int(order[0])]
        while shares[j, group].sum() < 0.8 and len(group) < len(order):
            group.append(int(order[len(group)]))
        if len(group) == 1:
            who = f"{wings[group[0]].side} {_kind_word(wings[group[0]])}"
        elif len(group) == 2 and all(_kind_word(wings[g]) == "wing" for g in group):
            who = "both wings"
        else:
            who = "+".join(wings[g].side for g in sorted(group))
        dirs = {nm: sum(e[nm][j] for e in ener) for nm in "nwl"}
        s = sum(dirs.values()) or 1.0
        kind = ("out-of-plane" if dirs["n"] / s > 0.6 else "in-plane" if dirs["w"] / s > 0.6
                else "axial" if dirs["l"] / s > 0.6 else "mixed")
        if sum(e["strip"][j] for e in ener) / s > 0.9:
            kind = f"blanket {kind}"   # the tensioned membrane alone (string modes), booms nearly still
        counts[(who, kind)] += 1
        labels.append(f"{who} {kind} {counts[(who, kind)]}")
    return tuple(labels), shares


def _kind_word(model) -> str:
    return getattr(model, "kind_word", "wing")


def _sun_B(scenario) -> np.ndarray:
    from jitterlab.orbit import AttitudeConfig, sun_direction_body

    att = getattr(scenario, "attitude", None) or AttitudeConfig()
    return sun_direction_body(att)


def build_appendages(scenario, settings=None) -> tuple:
    """The FE models of the scenario's appendages (`WingModel` or the panel / boom models)."""
    from jitterlab.spacecraft import BistemWingConfig, HingedPanelsConfig, appendage_frame, material
    from jitterlab.structure.config import StructureConfig

    sc = scenario.require("spacecraft")
    settings = settings if settings is not None else (getattr(scenario, "structure", None) or StructureConfig())
    sun = _sun_B(scenario)
    out = []
    for name, app in sc.appendages.items():
        frame = appendage_frame(name, app, sun, sc.bus.cg)
        if isinstance(app, BistemWingConfig):
            out.append(build_wing(app, frame, settings, material(sc, app.boom.material), name))
        elif isinstance(app, HingedPanelsConfig):
            from jitterlab.structure.appendages import panels_from_config

            out.append(panels_from_config(app, frame, settings, name))
        else:
            from jitterlab.structure.appendages import tip_mass_boom_from_config

            out.append(tip_mass_boom_from_config(app, frame, settings, material(sc, app.boom.material), name))
    return tuple(out)


def build_coupled_system(scenario, settings=None) -> CoupledArraySystem:
    """Build the coupled rigid-bus + appendages system and its `ModalModel`.

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
        Its ``[spacecraft]`` (bus, appendages), ``[attitude]`` (Sun direction: the arrays' normal)
        and ``[structure]`` (mesh and truncation settings).
    settings : StructureConfig, optional
        Overrides the scenario's ``[structure]``.

    Returns
    -------
    CoupledArraySystem

    Raises
    ------
    InputError
        Inconsistent parameters (e.g. the appendages heavier than the vehicle's mass properties allow).
    """
    from jitterlab.structure.config import StructureConfig

    cfg = settings if settings is not None else (getattr(scenario, "structure", None) or StructureConfig())
    sc = scenario.require("spacecraft")
    wings = build_appendages(scenario, cfg)
    from jitterlab.structure.appendages import appendage_component

    comps, dampers = [], []
    for w in wings:
        comp, C = appendage_component(w, min(cfg.fixed_interface_modes, w.fe.n_dof - 6))
        comps.append(comp)
        dampers.append(C)
    M_body = rigid_body_mass_matrix(sc.bus.mass, sc.bus.inertia_matrix)
    if sc.bus.include_appendages:
        M_body = M_body - sum((c.rigid_mass_about_cg() for c in comps), np.zeros((6, 6)))
        if np.linalg.eigvalsh(M_body).min() <= 0:
            raise InputError("[spacecraft.bus] mass/inertia: smaller than the appendages' own rigid-body "
                             "mass, so the bus alone would have non-positive mass properties")
    # the coupled model's reference point is the composite c.g.: there a torque excites no
    # translation, so the three translational rigid modes stay decoupled from the attitude
    total = M_body + sum((c.rigid_mass_about_cg() for c in comps), np.zeros((6, 6)))
    S = -total[:3, 3:] / total[0, 0]
    cg = np.array([S[2, 1], S[0, 2], S[1, 0]])
    if np.linalg.norm(cg) > 1e-9 * max(1.0, max(np.linalg.norm(c.attach_point) for c in comps) if comps else 1.0):
        Rb = rigid_transform(-cg)
        M_body = Rb.T @ M_body @ Rb
        comps = [Component(name=c.name, cb=c.cb, attach_point=c.attach_point - cg) for c in comps]
    system = couple(M_body, comps)
    freqs, Phi = free_free_modes(system)
    flex = np.flatnonzero((np.arange(len(freqs)) >= 6) & (freqs <= cfg.max_frequency_hz))
    if cfg.max_flexible_modes:
        flex = flex[:cfg.max_flexible_modes]
    keep = np.concatenate([np.arange(6), flex])
    names, rows = [], []
    for k, w in enumerate(wings):
        cb = comps[k].cb
        T2 = system.T2(k)
        for p in w.points:
            if p.endswith("/attach"):
                continue
            if p.endswith("/drum"):
                # the drum centre on its spar: forces (blanket tension reacted at the axle) and
                # moments (bearing friction about the drive axis; the spar's in-plane rotation
                # carries the blankets' root stations), all in body axes
                rows.append(_point_rows(w, cb, p, ("ux", "uy", "uz", "rx", "ry", "rz")) @ T2)
                names += [f"{p}:{a}" for a in _AXES] + [f"{p}:rot_{a}" for a in _AXES]
                continue
            if not p.endswith("-root"):
                rows.append(_point_rows(w, cb, p, ("ux", "uy", "uz")) @ T2)
                names += [f"{p}:{a}" for a in _AXES]
            if "/boom-" in p and p.endswith(("-tip", "-root")):
                # boom end moments (the consistent loads of the booms' thermal curvature)
                rows.append(_point_rows(w, cb, p, ("rx", "ry", "rz")) @ T2)
                names += [f"{p}:rot_{a}" for a in _AXES]
            if p.endswith("/spreader-bar-mid"):
                # the bar's two ends (its nodes at the inboard and outboard boom stations), where
                # the compensator rails carry it: the spreader-bar mechanisms' mounts
                base = p[:-len("spreader-bar-mid")]
                ks = sorted(int(nm[len(base) + len("spreader/"):]) for nm in w.fe.node_names
                            if nm.startswith(base + "spreader/"))
                for edge, k in (("inboard", ks[0]), ("outboard", ks[-1])):
                    rows.append(_point_rows(w, cb, f"{base}spreader/{k}", ("ux", "uy", "uz")) @ T2)
                    names += [f"{base}spreader-bar-{edge}:{a}" for a in _AXES]
    phi_loads = np.vstack(rows) @ Phi[:, keep] if rows else np.zeros((0, len(keep)))
    labels, shares = _labels({"wings": wings, "system": system}, freqs, Phi, keep)
    zeta = np.zeros(len(keep))
    damp = np.array([w.damping_ratio for w in wings])
    if len(keep) > 6 and len(wings):
        zeta[6:] = (shares[6:] @ damp) / np.maximum(shares[6:].sum(axis=1), 1e-300)
    if any(C is not None for C in dampers):
        # discrete dampers (hinges) add their modal damping to the appendages' structural damping
        # (diagonal of Φᵀ C Φ: see coupling.modal_damping_ratios for when that holds)
        zeta_h, _ = modal_damping_ratios(Phi[:, keep], couple_matrix(system, dampers), freqs[keep])
        zeta = zeta + zeta_h
    nz = min(len(cfg.damping_ratios), len(keep) - 6)
    zeta[6:6 + nz] = cfg.damping_ratios[:nz]
    model = ModalModel(frequencies_hz=freqs[keep], damping_ratio=zeta, labels=labels,
                       phi_cg=Phi[:6, keep].copy(), load_dofs=tuple(names), phi_loads=phi_loads)
    return CoupledArraySystem(config=cfg, wings=wings, system=system, frequencies_hz=freqs, Phi=Phi,
                              model=model, keep=keep, cg=cg, shares=shares)
