"""Thermoelastic bending of thin-walled booms from cross-section node temperatures.

A boom cross-section is a set of thin arc segments ("nodes": the sleeves of a BI-STEM, the
seams being where a sleeve has no node) with centre angle φ, angular width w, radius r and wall
thickness h. The node temperature T is uniform over a segment. Integrating over the real
segments (not only the first harmonic of T), with modulus-weighted section properties about the
section's own centroid (a seam moves it):

    N_T = Σ E α T r h w                                   thermal axial force [N]
    M_T = Σ E α T ∫ y dA − ȳ N_T,  ∫ y dA over an arc     thermal moments [N·m], y = (s, p)
    EI  = Σ E ∫ y yᵀ dA − EA ȳ ȳᵀ                         2×2 bending stiffness [N·m²]
    κ   = EI⁻¹ M_T,   ε₀ = N_T / EA                       thermal curvature [1/m], axial strain

The section axes are s (toward the Sun, φ = 0) and p = ŝ × â (φ = 90°, â the boom axis), so a
node centre sits at r (cos φ ŝ + sin φ p̂). The free thermal strain is ε = ε₀ + κ_s s + κ_p p; a
cantilever of length L with uniform κ has tip deflection −κ L²/2 (away from the hot side) and
tip slope −κ L along each axis.

Loads for the structural model, both ways:

- thermal curvature on beam elements (what the chain applies): an Euler-Bernoulli element with
  curvature κ_e carries the consistent nodal load (0, +EI κ_e, 0, −EI κ_e) on (w₁, θ₁, w₂, θ₂),
  which an FE model solves exactly (Hermite shape functions reproduce a uniform curvature). For
  a boom of uniform κ the interior nodes cancel and only the end moments remain: −EI κ at the
  tip and +EI κ at the root (reacted on the drum/spar), a self-equilibrated pair;
- the paper's equivalent tip force F = 3 EI δ / L³ (the cantilever tip force that gives the same
  tip deflection δ), kept as the paper's comparison case (its Fig. 21 quarter-sine transition).
  On a cantilever it gives the same tip deflection but the tip slope −(3/4) κ L instead of
  −κ L, a curvature growing linearly from 0 at the tip to (3/2) κ at the root, and it needs a
  root force and moment to be in equilibrium.

Offers
------
SectionProperties           modulus-weighted area, centroid, 2×2 bending stiffness
section_properties(...)     from node arrays
thermal_bending(...)        N_T, M_T, κ, ε₀ from node temperatures (any leading time/case axes)
tip_deflection(kappa, L)    δ = −κ L²/2 [m];  tip_slope(kappa, L) = −κ L [rad]
equivalent_tip_force(...)   F = 3 EI δ / L³ [N]
element_thermal_loads(...)  consistent nodal loads of thermal curvature on beam elements
thermal_load_columns(...)   one wing's boom thermal loads on the structure's named DOFs
tip_force_columns(...)      tip forces given per boom in section axes -> body-axis load columns
                            (consistent end moments, or the paper's tip forces)
cosine_section(...)         a closed thin tube of n nodes with T = T₀ + T₁ cos φ (for checks)

References
----------
Boley, B. A., Weiner, J. H., *Theory of Thermal Stresses*, Wiley 1960, ch. 9 (thermal moments).
Thornton, E. A., *Thermal Structures for Aerospace Applications*, AIAA 1996 (κ = α T₁ / R).
Foster, Tinker, Nurre & Till 1995: equivalent tip forces for a 28 °C gradient (Fig. 21); a
10-in. tip deflection gives torques consistent with telemetry.
Note: verification.md and hst-parameters.md §5.3 write M_T = E α π R³ h T₁; the dimensionally
correct thermal moment of a thin tube is E α π R² h T₁ (its ratio to EI = E π R³ h is α T₁/R).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jitterlab.errors import InputError

__all__ = [
    "SectionProperties",
    "section_properties",
    "thermal_bending",
    "tip_deflection",
    "tip_slope",
    "equivalent_tip_force",
    "element_thermal_loads",
    "cosine_section",
    "ThermalBending",
    "thermal_load_columns",
    "tip_force_columns",
    "THERMAL_LOAD_FORMS",
]

#: Forms of the booms' thermal loads on the structure (see `thermal_load_columns`).
THERMAL_LOAD_FORMS = ("consistent", "tip_force")


def _arc_integrals(phi, arc):
    """∫cos, ∫sin, ∫cos², ∫sin², ∫sin·cos over [φ − w/2, φ + w/2] (per unit r)."""
    hw = 0.5 * arc
    c1 = 2.0 * np.sin(hw) * np.cos(phi)
    s1 = 2.0 * np.sin(hw) * np.sin(phi)
    cc = 0.5 * arc + 0.5 * np.sin(arc) * np.cos(2.0 * phi)
    ss = 0.5 * arc - 0.5 * np.sin(arc) * np.cos(2.0 * phi)
    sc = 0.5 * np.sin(arc) * np.sin(2.0 * phi)
    return c1, s1, cc, ss, sc


@dataclasses.dataclass(frozen=True)
class SectionProperties:
    """Modulus-weighted properties of a thin-walled section about its centroid.

    Attributes
    ----------
    EA : float [N]
    centroid : ndarray (2,) [m]
        (s, p) of the centroid.
    EI : ndarray (2, 2) [N·m²]
        Bending stiffness matrix [[EI_ss, EI_sp], [EI_sp, EI_pp]] (EI_ss bends in the Sun plane:
        ∫E s² dA).
    """

    EA: float
    centroid: np.ndarray
    EI: np.ndarray


def _check_nodes(phi, arc, radius, thickness):
    phi, arc, radius, thickness = (np.asarray(a, dtype=float) for a in (phi, arc, radius, thickness))
    phi, arc, radius, thickness = np.broadcast_arrays(phi, arc, radius, thickness)
    if phi.ndim != 1 or phi.size == 0:
        raise InputError("boom section: expected a 1-D array of node angles phi")
    if np.any(~(arc > 0)) or np.any(arc > 2 * np.pi + 1e-12):
        raise InputError("boom section arc: expected node arcs in (0, 2π] rad")
    if np.any(~(radius > 0)) or np.any(~(thickness > 0)):
        raise InputError("boom section: expected positive node radius and thickness")
    return phi, arc, radius, thickness


def section_properties(phi, arc, radius, thickness, youngs_modulus) -> SectionProperties:
    """Modulus-weighted area, centroid and bending stiffness of thin arc segments.

    Parameters
    ----------
    phi : array_like (n,) [rad]
        Node-centre angle from the Sun direction.
    arc : array_like (n,) [rad]
        Angular width of each node.
    radius, thickness : array_like (n,) [m]
        Mid-wall radius and wall thickness of each node.
    youngs_modulus : float or array_like (n,) [Pa]

    Returns
    -------
    SectionProperties

    Examples
    --------
    A closed tube, R = 11 mm, h = 0.1 mm, E = 193 GPa: EI = E π R³ h ≈ 80.7 N·m².

    >>> import numpy as np
    >>> n = 12; phi = np.arange(n) * 2 * np.pi / n
    >>> sp = section_properties(phi, 2 * np.pi / n, 0.011, 1e-4, 193e9)
    >>> round(float(sp.EI[0, 0]), 2), round(float(sp.EI[0, 1]), 6)
    (80.7, 0.0)
    """
    phi, arc, r, h = _check_nodes(phi, arc, radius, thickness)
    E = np.broadcast_to(np.asarray(youngs_modulus, dtype=float), phi.shape)
    c1, s1, cc, ss, sc = _arc_integrals(phi, arc)
    w = E * r * h
    EA = float(np.sum(w * arc))
    first = np.array([np.sum(w * r * c1), np.sum(w * r * s1)])
    ybar = first / EA
    EI = np.array([[np.sum(w * r**2 * cc), np.sum(w * r**2 * sc)],
                   [np.sum(w * r**2 * sc), np.sum(w * r**2 * ss)]]) - EA * np.outer(ybar, ybar)
    return SectionProperties(EA=EA, centroid=ybar, EI=EI)


@dataclasses.dataclass(frozen=True)
class ThermalBending:
    """Thermal resultants of a section (leading axes are those of the temperatures).

    Attributes
    ----------
    axial_force : ndarray (...) [N]
        N_T (relative to the reference temperature).
    moment : ndarray (..., 2) [N·m]
        Thermal moments (M_s, M_p) about the centroid.
    curvature : ndarray (..., 2) [1/m]
        κ = EI⁻¹ M_T in the (s, p) axes.
    axial_strain : ndarray (...)
        ε₀ = N_T / EA (boom length change = ε₀ L).
    section : SectionProperties
    """

    axial_force: np.ndarray
    moment: np.ndarray
    curvature: np.ndarray
    axial_strain: np.ndarray
    section: SectionProperties


def thermal_bending(temperature, phi, arc, radius, thickness, youngs_modulus, expansion_coefficient,
                    reference_temperature: float = 0.0) -> ThermalBending:
    """Thermal axial force, moments and curvature of a boom section from node temperatures.

    Parameters
    ----------
    temperature : array_like (..., n) [K]
        Node temperatures; any leading axes (time, case) are kept.
    phi, arc, radius, thickness : array_like (n,) [rad, rad, m, m]
        Node geometry (see `section_properties`).
    youngs_modulus : float [Pa]
    expansion_coefficient : float [1/K]
    reference_temperature : float [K]
        Stress-free temperature (only the axial strain depends on it; a uniform temperature
        bends nothing).

    Returns
    -------
    ThermalBending

    References
    ----------
    Boley & Weiner (1960), §9.2; Thornton (1996): κ = α T₁ / R for T = T₀ + T₁ cos φ.

    Examples
    --------
    The cosine case, κ = α T₁ / R (hst-parameters.md §5.3: 17e-6 × 23.2 K / 11 mm = 3.585e-2 /m);
    node-uniform temperatures on n arcs of width w give α T₁/R · sin(w/2)/(w/2):

    >>> phi, arc, r, h, T = cosine_section(360, 0.011, 1e-4, 400.0, 23.2)
    >>> tb = thermal_bending(T, phi, arc, r, h, 193e9, 17e-6)
    >>> round(float(tb.curvature[0]), 5), abs(round(float(tb.curvature[1]), 12))
    (0.03585, 0.0)
    """
    phi, arc, r, h = _check_nodes(phi, arc, radius, thickness)
    T = np.asarray(temperature, dtype=float)
    if T.shape[-1] != phi.size:
        raise InputError(f"boom temperature: expected {phi.size} nodes on the last axis, got shape {T.shape}")
    if not (np.isfinite(youngs_modulus) and youngs_modulus > 0):
        raise InputError(f"boom youngs_modulus: expected a positive value, got {youngs_modulus!r}")
    sec = section_properties(phi, arc, r, h, youngs_modulus)
    c1, s1, _, _, _ = _arc_integrals(phi, arc)
    w = youngs_modulus * expansion_coefficient * r * h
    dT = T - reference_temperature
    N = dT @ (w * arc)
    Ms = dT @ (w * r * c1) - sec.centroid[0] * N
    Mp = dT @ (w * r * s1) - sec.centroid[1] * N
    M = np.stack([Ms, Mp], axis=-1)
    kappa = np.linalg.solve(sec.EI, M[..., None])[..., 0] if M.ndim > 1 else np.linalg.solve(sec.EI, M)
    return ThermalBending(axial_force=N, moment=M, curvature=kappa, axial_strain=N / sec.EA, section=sec)


def tip_deflection(curvature, length):
    """Tip deflection δ = −κ L²/2 [m] of a cantilever with uniform thermal curvature κ [1/m].

    Examples
    --------
    >>> round(float(tip_deflection(0.0358, 5.9)), 4)
    -0.6231
    """
    return -0.5 * np.asarray(curvature, dtype=float) * length**2


def tip_slope(curvature, length):
    """Tip slope −κ L [rad] of a cantilever with uniform thermal curvature κ [1/m].

    Examples
    --------
    >>> round(float(tip_slope(0.01, 5.0)), 3)
    -0.05
    """
    return -np.asarray(curvature, dtype=float) * length


def equivalent_tip_force(EI, deflection, length):
    """The paper's equivalent tip force: F = 3 EI δ / L³ [N] (a cantilever tip force giving the
    same tip deflection δ). For a coupled section pass the 2×2 EI and δ of shape (..., 2).

    Parameters
    ----------
    EI : float or ndarray (2, 2) [N·m²]
    deflection : array_like [m]
    length : float [m]

    References
    ----------
    Foster et al. 1995, Fig. 21 (tip forces equivalent to the 28 °C gradient).

    Examples
    --------
    A 10-in. (0.254 m) tip deflection of a 5.9 m boom with EI = 80 N·m²:

    >>> round(float(equivalent_tip_force(80.0, 0.254, 5.9)), 4)
    0.2968
    """
    d = np.asarray(deflection, dtype=float)
    EI = np.asarray(EI, dtype=float)
    if EI.ndim == 2:
        return 3.0 / length**3 * (d @ EI.T)
    return 3.0 * EI * d / length**3


def element_thermal_loads(EI, curvature) -> np.ndarray:
    """Consistent nodal loads of thermal curvature on a chain of Euler-Bernoulli elements.

    Element e (nodes e, e+1) with bending stiffness EI_e and thermal curvature κ_e (free strain
    ε = κ y) contributes +EI_e κ_e to the rotation DOF of its first node and −EI_e κ_e to its
    second; the transverse DOFs get nothing. Solving K u = f gives the exact thermal shape.

    Parameters
    ----------
    EI : float or array_like (n_el,) [N·m²]
    curvature : array_like (..., n_el) [1/m]
        Any leading axes (time) are kept.

    Returns
    -------
    ndarray (..., n_el + 1) [N·m]
        Nodal moments, root to tip (the transverse nodal forces are zero).

    Examples
    --------
    Uniform curvature: only the end nodes are loaded (the tip with −EI κ).

    >>> element_thermal_loads(80.0, [0.01, 0.01, 0.01]).round(6).tolist()
    [0.8, 0.0, 0.0, -0.8]
    """
    k = np.asarray(curvature, dtype=float)
    m = np.asarray(EI, dtype=float) * k
    out = np.zeros(k.shape[:-1] + (k.shape[-1] + 1,))
    out[..., :-1] += m
    out[..., 1:] -= m
    return out


def cosine_section(n_nodes: int, radius: float, thickness: float, mean_temperature: float,
                   first_harmonic: float):
    """A closed thin tube of `n_nodes` equal arcs with T = T₀ + T₁ cos φ at the node centres.

    Returns
    -------
    phi, arc, radius, thickness, temperature : ndarray (n,) [rad, rad, m, m, K]

    Examples
    --------
    >>> phi, arc, r, h, T = cosine_section(4, 0.01, 1e-4, 300.0, 10.0)
    >>> T.round(6).tolist()
    [310.0, 300.0, 290.0, 300.0]
    """
    if n_nodes < 3:
        raise InputError(f"cosine_section n_nodes: expected >= 3, got {n_nodes}")
    w = 2.0 * np.pi / n_nodes
    phi = np.arange(n_nodes) * w
    return (phi, np.full(n_nodes, w), np.full(n_nodes, float(radius)), np.full(n_nodes, float(thickness)),
            mean_temperature + first_harmonic * np.cos(phi))


def thermal_load_columns(thermal, cfg, t, *, form: str = "consistent", relative_to: float | None = None):
    """Load columns of one wing's booms' thermal bending on the structure's named DOFs.

    Each boom's curvature κ = (κ_s, κ_p) (uniform along it) at times `t` becomes, in body axes:

    - ``form="consistent"``: the consistent element loads of `element_thermal_loads`, which for a
      uniform curvature are the end moments M = EI κ: −M at the tip
      (``W/B/boom-X-tip:rot_V*``) and +M at the root (``W/B/boom-X-root:rot_V*``, reacted on the
      drum). The moment about â × ŝ bends the boom in the (â, ŝ) plane (â from root to tip);
      the pair is self-equilibrated (zero net force and moment).
    - ``form="tip_force"``: the paper's equivalent tip force F = 3 EI δ / L³ along ŝ and p̂
      (``W/B/boom-X-tip:V*``), without a root reaction (the paper's Eq. 3).

    The section axes are ŝ = the wing normal n (toward the Sun) and p̂ = ŝ × ℓ (ℓ the wing's
    length axis, the thermal network's boom axis), fixed in the body for both blankets.

    Parameters
    ----------
    thermal : jitterlab.loads.mechanisms.BoomThermal
        The wing's booms (``thermal.at(t)`` gives their curvature).
    cfg : jitterlab.loads.config.LoadsConfig
        The wing's loads problem (its frame, boom length and the FE beam's EI).
    t : array_like (nt,) [s]
    form : {"consistent", "tip_force"}
    relative_to : float [s], optional
        Subtract the curvature at this time (loads relative to that state).

    Returns
    -------
    names : tuple of str
        Sorted load DOF names (only columns that are not identically zero).
    loads : ndarray (nt, k) [N·m or N]

    Examples
    --------
    Every boom of the wing at κ_s = 0.01 /m with EI = 100 N·m²: end moments of ±1 N·m about
    the axis â × ŝ (+V2 for the aft blanket, whose booms point along −V1):

    >>> from jitterlab.loads.config import LoadsConfig, boom_names
    >>> from jitterlab.loads.mechanisms import BoomThermal
    >>> th = BoomThermal(time=np.arange(2.0), period=2.0, booms=boom_names("+V2"),
    ...                  curvature=np.tile([0.01, 0.0], (4, 2, 1)), axial_strain=np.zeros((4, 2)),
    ...                  EI=np.diag([100.0, 100.0]), gradient=np.zeros((4, 2)), source="example")
    >>> names, M = thermal_load_columns(th, LoadsConfig(), [0.0])
    >>> names[:2], M[0, :2].round(6).tolist()
    (('+V2/aft/boom-inboard-root:rot_V2', '+V2/aft/boom-inboard-tip:rot_V2'), [1.0, -1.0])
    """
    from jitterlab.loads.config import BOOMS
    from jitterlab.loads.mechanisms import blanket_direction, section_EI, wing_frame

    if form not in THERMAL_LOAD_FORMS:
        raise InputError(f"thermal load form: expected one of {', '.join(THERMAL_LOAD_FORMS)}, got {form!r}")
    t = np.atleast_1d(np.asarray(t, dtype=float))
    kap, _ = thermal.at(t)                                   # (nb, nt, 2)
    if relative_to is not None:
        kap = kap - thermal.at(np.array([float(relative_to)]))[0]
    EI = section_EI(cfg, thermal.EI)
    L = cfg.boom_length
    ell, _, n = wing_frame(cfg)
    p_hat = np.cross(n, ell)
    idx = {b: i for i, b in enumerate(thermal.booms)}
    cols: dict[str, np.ndarray] = {}
    forces: dict[str, np.ndarray] = {}

    def put(point, kind, vec):                               # vec (nt, 3) in body axes
        for j, ax in enumerate(("V1", "V2", "V3")):
            if np.any(vec[:, j] != 0.0):
                name = f"{point}:{kind}{ax}"
                cols[name] = cols.get(name, 0.0) + vec[:, j]

    for bl in cfg.blankets:
        a = blanket_direction(cfg, bl)
        for bm in BOOMS:
            k = kap[idx[f"{cfg.wing}/{bl}/{bm}"]]            # (nt, 2)
            base = f"{cfg.wing}/{bl}/boom-{bm}"
            if form == "consistent":
                M = k @ EI.T                                 # (M_s, M_p) = EI κ
                # one element of uniform κ: (root, tip) = (+EI κ, −EI κ) per bending plane
                ms = element_thermal_loads(1.0, M[:, :1])
                mp = element_thermal_loads(1.0, M[:, 1:])
                ax_s, ax_p = np.cross(a, n), np.cross(a, p_hat)
                for end, e in (("root", 0), ("tip", 1)):
                    put(f"{base}-{end}", "rot_", ms[:, e:e + 1] * ax_s + mp[:, e:e + 1] * ax_p)
            else:
                forces[f"{cfg.wing}/{bl}/{bm}"] = equivalent_tip_force(EI, tip_deflection(k, L), L)   # (nt, 2)
    if form == "tip_force":
        return tip_force_columns(forces, cfg, t.size)
    names = tuple(sorted(cols))
    return names, (np.column_stack([cols[c] for c in names]) if names else np.zeros((t.size, 0)))


def tip_force_columns(forces_sp, cfg, nt: int):
    """Load columns of tip forces given per boom in its section axes: ``forces_sp[boom]`` (nt, 2)
    = (F_s, F_p) [N] -> ``W/B/boom-X-tip:V*`` in body axes (ŝ the wing normal, p̂ = ŝ × ℓ, as
    `thermal_load_columns`). Returns sorted (names, loads (nt, k)), columns that are not
    identically zero only."""
    from jitterlab.loads.config import BOOMS
    from jitterlab.loads.mechanisms import wing_frame

    ell, _, n = wing_frame(cfg)
    p_hat = np.cross(n, ell)
    cols: dict[str, np.ndarray] = {}
    for bl in cfg.blankets:
        for bm in BOOMS:
            f = forces_sp.get(f"{cfg.wing}/{bl}/{bm}")
            if f is None:
                continue
            vec = f[:, :1] * n + f[:, 1:2] * p_hat
            for j, ax in enumerate(("V1", "V2", "V3")):
                if np.any(vec[:, j] != 0.0):
                    cols[f"{cfg.wing}/{bl}/boom-{bm}-tip:{ax}"] = vec[:, j]
    names = tuple(sorted(cols))
    return names, (np.column_stack([cols[c] for c in names]) if names else np.zeros((nt, 0)))
