"""Appendage FE builders besides the BI-STEM wing: rigid hinged panel arrays and tip-mass booms.

Each builder takes plain SI parameters and returns an `AppendageModel` with what the coupled
system needs from a component (the same attributes as `jitterlab.structure.wing.WingModel`):
its `FEModel` (free-free, global axes = body axes), the attach node whose six DOFs are the
Craig–Bampton boundary, the attach point, named nodes for loads and outputs, the total mass and
the appendage's unit axes.

Hinged panel array (`build_hinged_panels`)
-------------------------------------------
A chain of ``n_panels`` rigid panels unfolded along ``deploy_axis`` (ℓ) from ``mount_point``;
every hinge line is parallel to ``hinge_axis`` (w); normal ``n = ℓ × w``. Hinge 1 sits at the
mount, between the bus and a rigid yoke of length ``yoke_length`` that carries panel 1 (yoke and
panel 1 are one rigid body); hinge k (k ≥ 2) joins panel k − 1's outboard edge to panel k's
inboard edge. Each hinge is a rotational spring (and viscous damper) about w between two
coincident nodes (`FEAssembler.add_hinge`); its other five relative DOFs are held by lock
springs. A positive hinge angle is a right-handed rotation about w of the outboard body
relative to the inboard one; it moves the panel tips toward −n.

A panel is a rigid body: mass ``panel_mass`` at its centre, inertia about its own c.g. that of
a thin plate ``panel_length`` (along ℓ) × ``panel_width`` (along w) unless ``panel_inertia``
(principal moments about ℓ, w, n) is given. The yoke (``yoke_mass``, a slender rod) is optional.

Lock springs (a numerical stand-in for "rigid", not a hinge property): sized so that their
eigenvalues are about ``lock_ratio`` times a low estimate of the hinge eigenvalues, λ_est =
(weakest hinge spring) / (inertia of the whole chain about the root hinge): at hinge k,
``lock_ratio · λ_est`` times the mass outboard of it (translations) and times the outboard
inertia about ℓ and about n through the hinge (the two locked rotations). An ideal hinge
(five DOFs rigidly constrained) differs from this by a relative amount ~1/lock_ratio in the
hinge eigenvalues, and round-off in them grows as ~1e-16 · lock_ratio; the default 1e8
(≈ 1/√ε) balances the two (measured: 4.5e-9 in the hinge frequencies of a hub with two
panels, 4e-8 at 1e7, 4e-7 at 1e6 and at 1e9) and puts the lock modes ~1e4 times above the
hinge frequencies. The six rigid-body eigenvalues of a coupled system stay round-off, well
inside `coupling.free_free_modes`' 1e-6 gap check.

Named points (node names), panel k in 1..n_panels: ``NAME/attach`` (bus side of hinge 1, the
boundary node), ``NAME/panelK/hinge`` (panel k's side of its inboard hinge, on the hinge line),
``NAME/panelK/cg`` (its centre), ``NAME/panelK/tip`` (middle of its outboard edge; for k < n the
inboard side of hinge k + 1). Hinge angles: `AppendageModel.hinge_angle_rows`.

Tip-mass boom (`build_tip_mass_boom`)
-------------------------------------
A straight Euler–Bernoulli beam (`beams`, consistent mass) of ``n_elements`` from ``mount_point``
along ``axis`` (ℓ), ``length`` long, with a rigid tip mass (mass, inertia about its own c.g.,
optional c.g. offset) at its end: an antenna or magnetometer boom. Width axis w = the
``orientation`` vector made perpendicular to ℓ, normal ``n = ℓ × w``; ``EI`` may differ about w
and n. Named points: ``NAME/attach`` (boundary node), ``NAME/boom/I`` (I = 1..n_elements − 1),
``NAME/tip``.

Offers
------
AppendageModel          FE model of one appendage + attach node/point, axes, named points, mass
build_hinged_panels     rigid hinged panel array -> AppendageModel
build_tip_mass_boom     cantilever boom with a tip mass -> AppendageModel
plate_inertia           principal inertia of a thin rectangular plate about its c.g.
appendage_component     Craig–Bampton at the attach node -> coupling.Component (+ reduced damping)
panels_from_config      `spacecraft.HingedPanelsConfig` + its `AppendageFrame` -> build_hinged_panels
tip_mass_boom_from_config  `spacecraft.TipMassBoomConfig` + frame + material -> build_tip_mass_boom

References
----------
- R. D. Blevins, *Formulas for Natural Frequency and Mode Shape*, Van Nostrand 1979, Table 8-1
  (cantilever with tip mass: 1 + cos λ cosh λ + (m_tip λ / m L)(cos λ sinh λ − sin λ cosh λ) = 0).
- MSC Nastran Quick Reference Guide, CBUSH (six-DOF spring/damper between coincident points).
- C. Allard, H. Schaub, S. Piggott, "General hinged rigid-body dynamics approximating first-order
  spacecraft solar panel flexing", J. Spacecraft Rockets 55(5) 2018 (the hub + hinged panel
  model that the peer tests compare against).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jitterlab.errors import InputError
from jitterlab.structure.coupling import Component
from jitterlab.structure.craig_bampton import craig_bampton
from jitterlab.structure.fe import COMPONENTS, BeamSection, FEAssembler, FEModel

__all__ = ["AppendageModel", "build_hinged_panels", "build_tip_mass_boom", "plate_inertia", "appendage_component",
           "panels_from_config", "tip_mass_boom_from_config"]

#: Default ratio of the lock-spring eigenvalues to the hinge eigenvalues (see the module docstring).
LOCK_RATIO = 1e8
#: Upper bounds on user-controlled sizes (a model far beyond any real appendage is an input error).
MAX_PANELS = 100
MAX_ELEMENTS = 10_000


@dataclasses.dataclass(frozen=True)
class AppendageModel:
    """One appendage's free-free FE model (global axes = body axes).

    Attributes
    ----------
    name : str
        Prefix of every node name.
    kind : str
        "hinged-panels" or "tip-mass-boom".
    fe : FEModel
    attach_node : str
        The boundary node whose six DOFs couple to the bus.
    attach_point : ndarray (3,) [m]
    length_axis, width_axis, normal_axis : ndarray (3,)
        Unit axes (right-handed): along the deployment / boom, along the hinge lines / the
        boom's width reference, and their cross product.
    points : tuple of str
        Named nodes for loads and outputs (see the module docstring).
    mass : float [kg]
        Total mass.
    hinges : tuple of (str, str, ndarray (3,))
        Per hinge: inboard node, outboard node, unit axis (empty for a boom).
    massless_attach : bool
        The attach node has no mass of its own (it meets the appendage through a hinge): pass
        it as ``craig_bampton(..., massless_boundary=...)``.
    damping_ratio : float
        Modal damping ratio of the appendage's structure besides its dampers in ``fe.C`` (an
        estimate carried from the configuration; 0 unless given).
    """

    name: str
    kind: str
    fe: FEModel
    attach_node: str
    attach_point: np.ndarray
    length_axis: np.ndarray
    width_axis: np.ndarray
    normal_axis: np.ndarray
    points: tuple
    mass: float
    hinges: tuple = ()
    massless_attach: bool = False
    damping_ratio: float = 0.0

    @property
    def side(self) -> str:
        """The appendage's name (what `WingModel.side` is for a wing)."""
        return self.name

    @property
    def kind_word(self) -> str:
        """One word for mode labels: "panels" or "boom"."""
        return "panels" if self.kind == "hinged-panels" else "boom"

    def hinge_angle_rows(self) -> np.ndarray:
        """(n_hinges, fe.n_dof): hinge angles [rad] from the FE's independent DOFs.

        Angle of hinge k = ``a_k · (θ_outboard − θ_inboard)``, the relative rotation about its
        axis (right-handed), in the small-angle (linear) model.
        """
        rows = np.zeros((len(self.hinges), self.fe.n_dof))
        for k, (n1, n2, a) in enumerate(self.hinges):
            r1 = self.fe.full_rows(n1, COMPONENTS[3:]).toarray()
            r2 = self.fe.full_rows(n2, COMPONENTS[3:]).toarray()
            rows[k] = a @ (r2 - r1)
        return rows


def plate_inertia(mass: float, length: float, width: float) -> np.ndarray:
    """Principal moments [kg·m²] of a thin uniform plate about its c.g.: about ℓ, w and the normal.

    Examples
    --------
    >>> plate_inertia(12.0, 2.0, 1.0).tolist()
    [1.0, 4.0, 5.0]
    """
    return mass / 12.0 * np.array([width**2, length**2, length**2 + width**2])


def _unit(v, name):
    v = np.asarray(v, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{name}: expected 3 finite components, got {np.asarray(v).tolist()!r}")
    n = np.linalg.norm(v)
    if not n > 0.0:
        raise InputError(f"{name}: expected a non-zero vector")
    return v / n


def _point(v, name):
    v = np.asarray(v, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{name}: expected 3 finite coordinates [m], got {np.asarray(v).tolist()!r}")
    return v


def _positive(x, name, allow_zero=False):
    x = float(x)
    if not np.isfinite(x) or x < 0.0 or (x == 0.0 and not allow_zero):
        raise InputError(f"{name}: expected a {'non-negative' if allow_zero else 'positive'} number, got {x!r}")
    return x


def _per_hinge(v, n, name, allow_zero):
    arr = np.atleast_1d(np.asarray(v, dtype=float))
    if arr.ndim != 1 or len(arr) not in (1, n):
        raise InputError(f"{name}: expected one value or {n} (one per hinge), got {len(arr)}")
    arr = np.broadcast_to(arr, (n,)).copy()
    for x in arr:
        _positive(x, name, allow_zero)
    return arr


def _ratio(z):
    z = float(z)
    if not 0.0 <= z < 1.0:
        raise InputError(f"damping_ratio: expected a value in [0, 1), got {z!r}")
    return z


def _count(v, name, lo, hi):
    if isinstance(v, bool) or int(v) != v or not lo <= v <= hi:
        raise InputError(f"{name}: expected an integer in {lo}..{hi}, got {v!r}")
    return int(v)


def _frame_inertia(moments, axes):
    """3x3 global inertia from principal moments about the unit `axes` (rows)."""
    axes = np.asarray(axes)
    return axes.T @ np.diag(moments) @ axes


def _total_mass(model: FEModel, ref) -> float:
    rb = model.rigid_body_modes(ref)
    return float(rb[:, 0] @ (model.M @ rb[:, 0]))


def build_hinged_panels(name: str, mount_point, hinge_axis, deploy_axis, n_panels: int, panel_length: float,
                        panel_width: float, panel_mass: float, hinge_stiffness, hinge_damping=0.0,
                        yoke_length: float = 0.0, yoke_mass: float = 0.0, panel_inertia=None,
                        lock_ratio: float = LOCK_RATIO, damping_ratio: float = 0.0) -> AppendageModel:
    """FE model of a rigid hinged panel array (see the module docstring for geometry and names).

    Parameters
    ----------
    name : str
        Node-name prefix (e.g. "+Y-array").
    mount_point : array_like (3,) [m]
        Position of hinge 1 (the attach point) in body axes, relative to the bus reference (c.g.).
    hinge_axis : array_like (3,)
        Direction of the hinge lines (normalised here).
    deploy_axis : array_like (3,)
        Direction in which the panels extend from the mount; perpendicular to `hinge_axis`.
    n_panels : int
        Number of panels (and hinges), 1..100.
    panel_length, panel_width : float [m]
        Panel size along `deploy_axis` and along `hinge_axis`.
    panel_mass : float [kg]
        Mass of one panel.
    hinge_stiffness : float or sequence of n_panels floats [N·m/rad]
        Rotational spring of each hinge (root first).
    hinge_damping : float or sequence of n_panels floats [N·m·s/rad]
        Viscous damper of each hinge (in ``fe.C``; the Craig–Bampton path carries it through
        `CraigBamptonModel.reduce` and `coupling.couple_matrix`).
    yoke_length : float [m]
        Distance from hinge 1 to panel 1's inboard edge (a rigid arm).
    yoke_mass : float [kg]
        Mass of the yoke (a slender rod between hinge 1 and panel 1).
    panel_inertia : array_like (3,) [kg·m²], optional
        Principal moments of one panel about its c.g., about (ℓ, w, n); default `plate_inertia`.
    lock_ratio : float
        Lock-spring ratio (default `LOCK_RATIO`, see the module docstring).
    damping_ratio : float
        Structural modal damping besides the hinge dampers, carried as
        `AppendageModel.damping_ratio`.

    Returns
    -------
    AppendageModel
        kind "hinged-panels"; `hinges` lists the n_panels hinges, root first.

    Examples
    --------
    One 100 kg, 2 m panel on a 0.5 m yoke; clamped at the mount its hinge mode is
    ω² = k / (I_w + m d²) with d = 1.5 m (here 100 / (33.3 + 225)):

    >>> import scipy.linalg
    >>> a = build_hinged_panels("p", (0.5, 0, 1), (0, 1, 0), (1, 0, 0), 1, 2.0, 1.0, 100.0, 100.0,
    ...                         yoke_length=0.5)
    >>> free = [i for i in range(a.fe.n_dof) if a.fe.dof_node[i] != a.fe.node_index(a.attach_node)]
    >>> K, M = a.fe.K.toarray()[np.ix_(free, free)], a.fe.M.toarray()[np.ix_(free, free)]
    >>> lam = scipy.linalg.eigh(K, M, eigvals_only=True)[0]
    >>> round(float(lam * (100.0 / 12 * 4 + 100.0 * 1.5**2) / 100.0), 6)
    1.0
    >>> a.points[:4]
    ('p/attach', 'p/panel1/hinge', 'p/panel1/cg', 'p/panel1/tip')
    """
    n = _count(n_panels, "n_panels", 1, MAX_PANELS)
    A = _point(mount_point, "mount_point")
    w = _unit(hinge_axis, "hinge_axis")
    ell = _unit(deploy_axis, "deploy_axis")
    if abs(w @ ell) > 1e-9:
        raise InputError(f"deploy_axis: expected a direction perpendicular to hinge_axis (cos = {w @ ell:.3g})")
    ell = ell - (ell @ w) * w
    ell /= np.linalg.norm(ell)
    nrm = np.cross(ell, w)
    L = _positive(panel_length, "panel_length")
    W = _positive(panel_width, "panel_width")
    m = _positive(panel_mass, "panel_mass")
    y = _positive(yoke_length, "yoke_length", allow_zero=True)
    my = _positive(yoke_mass, "yoke_mass", allow_zero=True)
    if my > 0.0 and y == 0.0:
        raise InputError("yoke_mass: a yoke of zero length cannot carry mass (set yoke_length > 0)")
    k = _per_hinge(hinge_stiffness, n, "hinge_stiffness", allow_zero=False)
    c = _per_hinge(hinge_damping, n, "hinge_damping", allow_zero=True)
    ratio = _positive(lock_ratio, "lock_ratio")
    if panel_inertia is None:
        Ip = plate_inertia(m, L, W)
    else:
        Ip = np.asarray(panel_inertia, dtype=float)
        if Ip.shape != (3,) or not np.all(np.isfinite(Ip)) or np.any(Ip <= 0):
            raise InputError("panel_inertia: expected 3 positive principal moments [kg·m²] about "
                             "(deploy, hinge, normal) axes")
        if Ip[0] + Ip[1] < Ip[2] * (1 - 1e-12) or Ip[1] + Ip[2] < Ip[0] * (1 - 1e-12) \
                or Ip[0] + Ip[2] < Ip[1] * (1 - 1e-12):
            raise InputError("panel_inertia: the moments violate the triangle inequality of a rigid body")
    J_panel = _frame_inertia(Ip, [ell, w, nrm])
    hinge_s = np.array([0.0] + [y + j * L for j in range(1, n)])     # hinge positions along ℓ
    cg_s = y + (np.arange(n) + 0.5) * L

    def outboard(j):
        """Mass and inertia about (w, n) through hinge j (0-based) of the bodies outboard of it."""
        r = cg_s[j:] - hinge_s[j]
        mass_ = m * (n - j) + (my if j == 0 else 0.0)
        I_w = np.sum(Ip[1] + m * r**2) + (my * y**2 / 3.0 if j == 0 else 0.0)
        I_n = np.sum(Ip[2] + m * r**2) + (my * y**2 / 3.0 if j == 0 else 0.0)
        return mass_, I_w, I_n

    lam_est = k.min() / outboard(0)[1]      # the weakest hinge turning the whole chain
    I_l = np.array([Ip[0] * (n - j) for j in range(n)])  # twist about ℓ: offsets along ℓ add nothing
    fe = FEAssembler()
    p = name
    attach = fe.add_node(f"{p}/attach", A)
    points = [f"{p}/attach"]
    hinges = []
    inboard = attach
    inboard_name = f"{p}/attach"
    for j in range(1, n + 1):
        x_h = A + ell * (0.0 if j == 1 else y + (j - 1) * L)   # this body's inboard hinge
        x_in = A + ell * (y + (j - 1) * L)                     # panel's inboard edge
        hinge = fe.add_node(f"{p}/panel{j}/hinge", x_h)
        cg = fe.add_node(f"{p}/panel{j}/cg", x_in + ell * L / 2.0)
        tip = fe.add_node(f"{p}/panel{j}/tip", x_in + ell * L)
        fe.add_rigid_link(hinge, cg)
        fe.add_rigid_link(hinge, tip)
        fe.add_point_mass(cg, m, J_panel)
        if j == 1 and my > 0.0:
            rod = my * y**2 / 12.0
            fe.add_point_mass(hinge, my, _frame_inertia([0.0, rod, rod], [ell, w, nrm]), offset=ell * y / 2.0)
        m_out, _, I_n_out = outboard(j - 1)
        lock = ratio * lam_est
        K_rot = k[j - 1] * np.outer(w, w) + lock * (I_l[j - 1] * np.outer(ell, ell) + I_n_out * np.outer(nrm, nrm))
        fe.add_bushing(inboard, hinge, lock * m_out, K_rot, rotational_damping=c[j - 1] * np.outer(w, w))
        hinges.append((inboard_name, f"{p}/panel{j}/hinge", w.copy()))
        points += [f"{p}/panel{j}/hinge", f"{p}/panel{j}/cg", f"{p}/panel{j}/tip"]
        inboard, inboard_name = tip, f"{p}/panel{j}/tip"
    model = fe.build()
    return AppendageModel(name=name, kind="hinged-panels", fe=model, attach_node=f"{p}/attach", attach_point=A,
                          length_axis=ell, width_axis=w, normal_axis=nrm, points=tuple(points),
                          mass=_total_mass(model, A), hinges=tuple(hinges), massless_attach=True,
                          damping_ratio=_ratio(damping_ratio))


def build_tip_mass_boom(name: str, mount_point, axis, length: float, EI, GJ: float, EA: float,
                        mass_per_length: float, tip_mass: float, tip_inertia=0.0, n_elements: int = 10,
                        orientation=None, tip_offset=(0.0, 0.0, 0.0), polar_inertia_per_length=None,
                        mass: str = "consistent", damping_ratio: float = 0.0) -> AppendageModel:
    """FE model of a cantilever boom with a rigid tip mass (see the module docstring).

    Parameters
    ----------
    name : str
        Node-name prefix (e.g. "magnetometer").
    mount_point : array_like (3,) [m]
        Boom root (the attach point) in body axes.
    axis : array_like (3,)
        Boom direction from the root to the tip (normalised here).
    length : float [m]
    EI : float or (float, float) [N·m²]
        Bending stiffness; a pair gives it about the width axis and about the normal axis.
    GJ : float [N·m²]
        Torsional stiffness.
    EA : float [N]
        Axial stiffness.
    mass_per_length : float [kg/m]
    tip_mass : float [kg]
    tip_inertia : float, (3,) or (3, 3) [kg·m²]
        Inertia of the tip mass about its own c.g. in body axes (scalar: isotropic, 3 values:
        diagonal).
    n_elements : int
        Beam elements, 1..10000.
    orientation : array_like (3,), optional
        Width reference (made perpendicular to `axis`); default the body axis least aligned
        with `axis`.
    tip_offset : array_like (3,) [m]
        Position of the tip mass's c.g. relative to the boom tip, body axes.
    polar_inertia_per_length : float [kg·m], optional
        Rotary inertia about the boom axis per length; default that of a homogeneous section,
        ``ρ(I_w + I_n) = m'·(EI_w + EI_n)/EA`` (an estimate: exact for one material).
    mass : {"consistent", "lumped"}
        Beam mass matrix.
    damping_ratio : float
        Modal damping ratio of the boom, carried as `AppendageModel.damping_ratio`.

    Returns
    -------
    AppendageModel
        kind "tip-mass-boom".

    Examples
    --------
    >>> b = build_tip_mass_boom("mag", (0, 0, 1), (0, 0, 1), 3.0, 50.0, 40.0, 1e6, 0.4, 2.0, n_elements=6)
    >>> round(b.mass, 12), b.points
    (3.2, ('mag/attach', 'mag/boom/1', 'mag/boom/2', 'mag/boom/3', 'mag/boom/4', 'mag/boom/5', 'mag/tip'))
    """
    ne = _count(n_elements, "n_elements", 1, MAX_ELEMENTS)
    A = _point(mount_point, "mount_point")
    ell = _unit(axis, "axis")
    Lb = _positive(length, "length")
    EIv = np.atleast_1d(np.asarray(EI, dtype=float))
    if EIv.ndim != 1 or len(EIv) not in (1, 2):
        raise InputError("EI: expected one bending stiffness or two (about the width and normal axes) [N·m²]")
    EI_w, EI_n = (EIv[0], EIv[0]) if len(EIv) == 1 else EIv
    _positive(EI_w, "EI")
    _positive(EI_n, "EI")
    GJ = _positive(GJ, "GJ")
    EA = _positive(EA, "EA")
    mpl = _positive(mass_per_length, "mass_per_length")
    mt = _positive(tip_mass, "tip_mass", allow_zero=True)
    Jt = np.asarray(tip_inertia, dtype=float)
    Jt = Jt * np.eye(3) if Jt.ndim == 0 else np.diag(Jt) if Jt.shape == (3,) else Jt
    if Jt.shape != (3, 3) or not np.all(np.isfinite(Jt)) or \
            np.linalg.eigvalsh(0.5 * (Jt + Jt.T)).min() < -1e-12 * np.abs(Jt).max():
        raise InputError("tip_inertia: expected a scalar, 3 values or a 3x3 positive semi-definite matrix [kg·m²]")
    off = _point(tip_offset, "tip_offset")
    if mass not in ("consistent", "lumped"):
        raise InputError(f"mass: expected 'consistent' or 'lumped', got {mass!r}")
    if orientation is None:
        orientation = np.eye(3)[int(np.argmin(np.abs(ell)))]
    o = _unit(orientation, "orientation")
    w = o - (o @ ell) * ell
    if np.linalg.norm(w) < 1e-6:
        raise InputError("orientation: expected a direction not parallel to the boom axis")
    w /= np.linalg.norm(w)
    nrm = np.cross(ell, w)
    if polar_inertia_per_length is None:
        rho_ip = mpl * (EI_w + EI_n) / EA
    else:
        rho_ip = _positive(polar_inertia_per_length, "polar_inertia_per_length")
    # E·A = EA, E·I_y = EI about local y (= w), E·I_z about local z (= n), G·J = GJ
    sec = BeamSection(E=EA, G=GJ, A=1.0, Iy=EI_w / EA, Iz=EI_n / EA, J=1.0, mass_per_length=mpl,
                      polar_inertia_per_length=rho_ip)
    fe = FEAssembler()
    p = name
    names = [f"{p}/attach"] + [f"{p}/boom/{i}" for i in range(1, ne)] + [f"{p}/tip"]
    nodes = fe.add_nodes(names, [A + ell * Lb * i / ne for i in range(ne + 1)])
    fe.add_beams(nodes[:-1], nodes[1:], sec, orientation=w, mass=mass)
    if mt > 0.0 or np.any(Jt != 0.0):
        fe.add_point_mass(nodes[-1], mt, Jt, offset=off)
    model = fe.build()
    return AppendageModel(name=name, kind="tip-mass-boom", fe=model, attach_node=f"{p}/attach", attach_point=A,
                          length_axis=ell, width_axis=w, normal_axis=nrm, points=tuple(names),
                          mass=_total_mass(model, A), damping_ratio=_ratio(damping_ratio))


def appendage_component(app, n_modes: int, *, check: bool = False):
    """Reduce an appendage by Craig–Bampton at its attach node for `coupling.couple`.

    Works for any model with the `AppendageModel` attributes (`fe`, `attach_node`,
    `attach_point`, and `name` or `side`), the solar-array `WingModel` included.

    Parameters
    ----------
    app : AppendageModel or WingModel
    n_modes : int
        Fixed-interface modes to keep, at most the interior DOFs (for hinged panels the lowest
        ``n_panels`` are the hinge modes; the lock modes above them add nothing physical).
    check : bool
        Run the matrix checks of `craig_bampton` (the builders' matrices are checked by tests).

    Returns
    -------
    component : coupling.Component
    damping : ndarray (6 + N, 6 + N) or None
        ``fe.C`` projected onto the CB basis (`CraigBamptonModel.reduce`), for
        `coupling.couple_matrix`; None if the appendage has no dampers.

    Examples
    --------
    >>> b = build_tip_mass_boom("mag", (0, 0, 1), (0, 0, 1), 3.0, 50.0, 40.0, 1e6, 0.4, 2.0, n_elements=6)
    >>> comp, C = appendage_component(b, 4)
    >>> comp.cb.n_modes, C is None
    (4, True)
    """
    b = [app.fe.dof_index(app.attach_node, c) for c in COMPONENTS]
    n_int = app.fe.n_dof - 6
    cb = craig_bampton(app.fe.K, app.fe.M, b, min(int(n_modes), n_int), check=check,
                       massless_boundary=getattr(app, "massless_attach", False))
    name = getattr(app, "name", None) or getattr(app, "side")
    C = None if app.fe.C is None else cb.reduce(app.fe.C)
    return Component(name=name, cb=cb, attach_point=np.asarray(app.attach_point, dtype=float)), C


def panels_from_config(app, frame, settings=None, name: str | None = None) -> AppendageModel:
    """`build_hinged_panels` from a ``[spacecraft.appendages.NAME]`` table of kind hinged_panels.

    Parameters
    ----------
    app : jitterlab.spacecraft.HingedPanelsConfig
    frame : jitterlab.spacecraft.AppendageFrame
        Mount relative to the bus c.g. and the axes (ℓ = deploy axis, w = hinge axis, n = ℓ × w).
    settings : jitterlab.structure.config.StructureConfig, optional
        Unused: the panels are rigid bodies, nothing to mesh.
    name : str, optional
        Node-name prefix (default ``frame.name``).
    """
    return build_hinged_panels(name or frame.name, frame.mount, frame.width_axis, frame.length_axis, app.n_panels,
                               app.panel_length, app.panel_width, app.panel_mass, app.hinge_stiffness,
                               app.hinge_damping, yoke_length=app.yoke_length, damping_ratio=app.damping_ratio)


def tip_mass_boom_from_config(app, frame, settings=None, mat=None, name: str | None = None) -> AppendageModel:
    """`build_tip_mass_boom` from a ``[spacecraft.appendages.NAME]`` table of kind tip_mass_boom.

    The section comes from the boom's sleeves and material (`jitterlab.spacecraft.boom_section`,
    the same as the wings' booms): EI[0, 0] (deflection along the section's s axis, here the
    frame's n) is the stiffness about w, EI[1, 1] that about n; the cross term of an open
    BI-STEM section, if any, is left out (principal axes taken as w, n).

    Parameters
    ----------
    app : jitterlab.spacecraft.TipMassBoomConfig
    frame : jitterlab.spacecraft.AppendageFrame
    settings : jitterlab.structure.config.StructureConfig, optional
        ``boom_elements`` and ``mass_matrix`` (Euler–Bernoulli elements: ``timoshenko`` is not
        applied to a slender boom).
    mat : jitterlab.spacecraft.MaterialConfig, optional
        Default: the built-in of ``app.boom.material``.
    name : str, optional
        Node-name prefix (default ``frame.name``).
    """
    from jitterlab.spacecraft import MATERIALS, boom_section
    from jitterlab.structure.config import StructureConfig

    cfg = settings if settings is not None else StructureConfig()
    mat = mat if mat is not None else MATERIALS[app.boom.material]
    sec = boom_section(app.boom, mat)
    EI = np.asarray(sec.EI, dtype=float)
    model = build_tip_mass_boom(name or frame.name, frame.mount, frame.length_axis, app.boom.length,
                                (float(EI[0, 0]), float(EI[1, 1])), sec.GJ, sec.EA, sec.mass_per_length,
                                app.tip_mass, tuple(app.tip_inertia), n_elements=cfg.boom_elements,
                                orientation=frame.width_axis, mass=cfg.mass_matrix, damping_ratio=app.damping_ratio)
    return model
