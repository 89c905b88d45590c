"""Solar-array wing builder: one roll-out BI-STEM blanket wing as a beam/truss FE model.

Geometry (body axes V1, V2, V3) from the wing's `jitterlab.spacecraft.AppendageFrame`:

- unit axes: width ``w`` (the drive axis, along the mast and drum), length ``ℓ`` (along the
  booms) and normal ``n`` (out of the array plane, facing the Sun as the array tracks it);
- attach point (the Craig–Bampton boundary node) ``A``: the wing's ``mount``;
- mast: beam from A along w, ``mast_length`` long, to the drum's inboard end;
- drum + spar: beam along w, ``drum.length`` long, mass = the wing's ``mass`` less every other
  part, with the two boom actuators as point masses at its ends;
- one or two blankets (the first along +ℓ, the second along −ℓ), each ``boom.length`` long: ``n_strips`` tensioned
  strips (trusses with pre-tension T/n_strips and the blanket's distributed mass; their string
  stiffness is the membrane's out-of-plane stiffness), cross-braced by truss diagonals that give
  the membrane's in-plane shear stiffness G·t;
- two BI-STEM booms per blanket (inboard and outboard edge), beams with the section of the
  boom's two sleeves (`jitterlab.spacecraft.boom_section`, the thermal network's sleeves), offset by
  ``boom_offset`` toward −n by rigid links at the drum and at the spreader bar; each carries the
  compression T/2 that reacts the blanket tension (geometric stiffness). Because the same
  tension acts in the strips, which pull the spreader bar back toward the drum, the pre-load is
  a *follower* load (hst-parameters.md §5.2): it does not soften the boom–blanket mode the way a
  dead compressive load would;
- spreader bar: beam along w across the blanket tip.

Named points (node names) for loads and outputs, per wing ``W`` (its appendage name, e.g.
"+V2") and blanket ``B`` (its blanket names, e.g. "fwd", "aft"): ``W/attach``, ``W/drum`` (drum centre), ``W/B/boom-inboard-tip``,
``W/B/boom-outboard-tip``, ``W/B/spreader-bar-mid``, and the booms' first nodes
``W/B/boom-inboard-root``, ``W/B/boom-outboard-root`` (rigidly linked to the drum: the end
moments of the booms' thermal curvature react there).

Offers
------
WingModel        the FE model of one wing plus its axes and named points
build_wing       a `jitterlab.spacecraft.BistemWingConfig` + its frame -> WingModel
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jitterlab.errors import InputError
from jitterlab.structure.fe import BeamSection, FEAssembler, FEModel

__all__ = ["WingModel", "build_wing"]

@dataclasses.dataclass(frozen=True)
class WingModel:
    """One wing's FE model (global axes = body axes V1, V2, V3).

    Attributes
    ----------
    side : str
        "+V2" or "-V2".
    fe : FEModel
    attach_node : str
        The boundary node (mast root) whose 6 DOFs couple to the telescope.
    attach_point : ndarray (3,) [m]
    length_axis, width_axis, normal_axis : ndarray (3,)
    points : tuple of str
        Named nodes for loads and outputs (see the module docstring).
    mass : float [kg]
        Total mass, mast included.
    blankets : tuple of str
    damping_ratio : float
        The wing's structural damping (coupled modes take the energy-weighted mean).
    boom_bending_stiffness : tuple (EI_out_of_plane, EI_in_plane) [N·m²]
        The booms' beam EI as built (section EI of the sleeves × the wing's knockdown).
    """

    side: str
    fe: FEModel
    attach_node: str
    attach_point: np.ndarray
    length_axis: np.ndarray
    width_axis: np.ndarray
    normal_axis: np.ndarray
    points: tuple
    mass: float
    blankets: tuple = ("fwd", "aft")
    damping_ratio: float = 0.01
    boom_bending_stiffness: tuple = ()


def _stations(W, n_strips):
    strips = (np.arange(n_strips) + 0.5) * W / n_strips
    allst = np.unique(np.round(np.concatenate([[0.0, W, W / 2.0], strips]), 12))
    return allst, strips


def build_wing(wing, frame, settings=None, mat=None, name: str | None = None) -> WingModel:
    """Build the FE model of one BI-STEM blanket wing.

    Parameters
    ----------
    wing : jitterlab.spacecraft.BistemWingConfig
    frame : jitterlab.spacecraft.AppendageFrame
        Mount point and axes (ℓ, w, n) in the body frame, relative to the bus c.g.
    settings : jitterlab.structure.config.StructureConfig, optional
        Mesh settings (default: the table's defaults).
    mat : jitterlab.spacecraft.MaterialConfig, optional
        The booms' material (default: the built-in of ``wing.boom.material``).
    name : str, optional
        Node-name prefix (default: ``frame.name``).

    Returns
    -------
    WingModel

    Examples
    --------
    >>> from jitterlab.spacecraft import BistemWingConfig, BoomConfig, appendage_frame
    >>> w = BistemWingConfig(mount=(0.5, 2.1, 0.0), drive_axis=(0, 1, 0), mass=159.0,
    ...                      boom=BoomConfig(length=5.9, diameter=0.022))
    >>> m = build_wing(w, appendage_frame("+V2", w, (0, 0, 1)))
    >>> round(m.mass - w.mast_mass, 6)        # = the wing's mass
    159.0
    >>> m.attach_point.tolist()
    [0.5, 2.1, 0.0]
    """
    from jitterlab.spacecraft import MATERIALS, boom_section
    from jitterlab.structure.config import StructureConfig

    cfg = settings if settings is not None else StructureConfig()
    mat = mat if mat is not None else MATERIALS[wing.boom.material]
    p = name or frame.name
    scale = wing.stiffness_factor
    ell, w, n = frame.length_axis, frame.width_axis, frame.normal_axis
    A = np.asarray(frame.mount, dtype=float)
    W, L, ne = wing.drum.length, wing.boom.length, cfg.boom_elements
    T = wing.blanket.tension
    stations, strip_y = _stations(W, wing.blanket.n_strips)
    k_in, k_out = 0, len(stations) - 1
    k_mid = int(np.argmin(abs(stations - W / 2.0)))
    D0 = A + w * wing.mast_length
    fe = FEAssembler()

    def tube_section(EI, mass_per_length):
        return BeamSection(E=EI, G=0.77 * EI, A=1e3, Iy=1.0, Iz=1.0, J=1.0,  # EA huge (stiff members)
                           mass_per_length=mass_per_length, polar_inertia_per_length=1e-3 * mass_per_length)

    # mast
    nm = 4
    mast = fe.add_nodes([f"{p}/attach"] + [f"{p}/mast/{i}" for i in range(1, nm)],
                        [A + w * wing.mast_length * i / nm for i in range(nm)])
    drum = fe.add_nodes([f"{p}/drum" if k == k_mid else f"{p}/drum/{k}" for k in range(len(stations))],
                        [D0 + w * y for y in stations])
    mast = np.append(mast, drum[0])
    fe.add_beams(mast[:-1], mast[1:], tube_section(wing.mast_bending_stiffness, wing.mast_mass / wing.mast_length),
                 orientation=n, mass=cfg.mass_matrix)

    # the booms' section from the same sleeves and material as the thermal network and the loads;
    # local y of a beam is along n, so Iz resists out-of-plane (along n = s) bending
    sec = boom_section(wing.boom, mat)
    E = mat.youngs_modulus
    boom_sec = BeamSection(E=E * scale, G=mat.shear_modulus, A=sec.EA / E, Iy=float(sec.EI[1, 1]) / E,
                           Iz=float(sec.EI[0, 0]) / E, J=sec.GJ / mat.shear_modulus,
                           mass_per_length=sec.mass_per_length,
                           polar_inertia_per_length=mat.density * float(sec.EI[0, 0] + sec.EI[1, 1]) / E,
                           shear_area_y=0.5 * sec.area if cfg.timoshenko else None,
                           shear_area_z=0.5 * sec.area if cfg.timoshenko else None)
    nb = len(wing.blankets)
    m_boom = boom_sec.mass_per_length * L
    m_blanket = wing.blanket.areal_mass * W * L
    m_drum = wing.mass - nb * (m_blanket + 2 * m_boom + wing.spreader_bar_mass) - 2 * wing.drum.actuator_mass
    if m_drum <= 0:
        raise InputError(f"[spacecraft.appendages.{p}] mass: {wing.mass:g} kg is less than the blankets, booms, "
                         f"spreader bars and actuators ({wing.mass - m_drum:g} kg)")
    fe.add_beams(drum[:-1], drum[1:], tube_section(wing.drum.bending_stiffness, m_drum / W),
                 orientation=n, mass=cfg.mass_matrix)
    fe.add_point_mass(drum[k_in], wing.drum.actuator_mass)
    fe.add_point_mass(drum[k_out], wing.drum.actuator_mass)

    n_s = wing.blanket.n_strips
    b = W / n_s
    EA_strip = wing.blanket.axial_stiffness * b
    mpl_strip = m_blanket / (L * n_s)
    Gt = wing.blanket.shear_stiffness * scale * (n_s / (n_s - 1) if n_s > 1 else 0.0)
    a = L / ne
    d = np.hypot(a, b)
    EA_diag = Gt * d**3 / (2.0 * a * b)
    points = [f"{p}/attach", f"{p}/drum"]
    for blk, sign in zip(wing.blankets, (1.0, -1.0)):
        dirn = sign * ell
        q = f"{p}/{blk}"
        tip = fe.add_nodes([f"{q}/spreader-bar-mid" if k == k_mid else f"{q}/spreader/{k}"
                            for k in range(len(stations))], [D0 + w * y + dirn * L for y in stations])
        fe.add_beams(tip[:-1], tip[1:], tube_section(wing.spreader_bar_bending_stiffness, wing.spreader_bar_mass / W),
                     orientation=n, mass=cfg.mass_matrix)
        # strips: root at the drum station, end at the spreader-bar station
        grid = []
        for j, y in enumerate(strip_y):
            kst = int(np.argmin(abs(stations - y)))
            mid = fe.add_nodes([f"{q}/strip{j}/{i}" for i in range(1, ne)],
                               [D0 + w * y + dirn * L * i / ne for i in range(1, ne)])
            line = np.concatenate([[drum[kst]], mid, [tip[kst]]])
            fe.add_trusses(line[:-1], line[1:], EA_strip, axial_force=T / n_s, mass_per_length=mpl_strip)
            grid.append(line)
        if EA_diag > 0 and n_s > 1:
            g = np.array(grid)   # (n_s, ne+1)
            fe.add_trusses(np.concatenate([g[:-1, :-1].ravel(), g[1:, :-1].ravel()]),
                           np.concatenate([g[1:, 1:].ravel(), g[:-1, 1:].ravel()]), EA_diag)
        # booms, offset toward -n, rigidly linked to the drum and spreader-bar edge nodes
        for edge, kst in (("inboard", k_in), ("outboard", k_out)):
            y = stations[kst]
            names = ([f"{q}/boom-{edge}-root"] + [f"{q}/boom-{edge}/{i}" for i in range(1, ne)]
                     + [f"{q}/boom-{edge}-tip"])
            nodes = fe.add_nodes(names, [D0 + w * y + dirn * L * i / ne - n * wing.boom_offset for i in range(ne + 1)])
            fe.add_beams(nodes[:-1], nodes[1:], boom_sec, orientation=n, axial_force=-T / 2.0, mass=cfg.mass_matrix)
            fe.add_rigid_link(drum[kst], nodes[0])
            fe.add_rigid_link(tip[kst], nodes[-1])
            points += [f"{q}/boom-{edge}-root", f"{q}/boom-{edge}-tip"]
        points.append(f"{q}/spreader-bar-mid")
    model = fe.build(corotational_node=f"{p}/attach")
    rb = model.rigid_body_modes(A)
    mass = float(rb[:, 0] @ (model.M @ rb[:, 0]))
    return WingModel(side=p, fe=model, attach_node=f"{p}/attach", attach_point=A, length_axis=ell,
                     width_axis=w, normal_axis=n, points=tuple(points), mass=mass, blankets=tuple(wing.blankets),
                     damping_ratio=wing.damping_ratio,
                     boom_bending_stiffness=(boom_sec.E * boom_sec.Iz, boom_sec.E * boom_sec.Iy))
