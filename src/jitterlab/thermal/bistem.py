"""BI-STEM boom cross-section as a thermal network: two nested open sleeves (and a shield).

The paper's model (Foster et al. 1995, "Thermal Analysis of Solar-Array Booms"; Figs. 15-20):
a finite-difference cross-section of the boom, inner and outer sleeves of 11 nodes of 30° each,
seams diametrically opposed, seams toward or away from the Sun, temperature-dependent k and c_p,
contact conductance between the sleeves proportional to an estimated contact pressure (average
0.074 psi ↔ 2.5 Btu/(h·ft²·°F)) with the linearised inter-sleeve radiation as a lower bound,
330 n mi, β = 0, solar flux ramped through the penumbra. Here the radiation across the interface
is by default added to the contact conductance (``contact.radiation = "parallel"``: the two
heat paths act at once); the paper's lower-bound form is ``"floor"``.

Geometry (per metre of boom; the cross-section is 2-D)
------------------------------------------------------
Angles φ are measured in the cross-section from the Sun direction (its component normal to the
boom axis â), positive counter-clockwise looking along +â: the outward normal at φ is
``cos φ ŝ⊥ + sin φ (ŝ⊥ × â)``. Each sleeve covers 2π − gap; its N nodes have equal arcs
``(2π − gap)/N`` starting at the seam edge. *seams_away*: the outer seam is centred at φ = π (in
the shadow side), the inner seam at φ = 0; *seams_toward*: the reverse. The outer sleeve's outer
face radiates to space and takes the external fluxes; where the outer seam leaves the inner
sleeve uncovered, the inner sleeve's outer face does instead (the paper's coolest spot for seams
away). Inside the tube, the inner sleeve's inner faces and the outer sleeve's inner face behind
the inner seam form one enclosure (crossed-strings view factors, gray exchange). With the shield,
the boom's outer faces and the shield's inner (aluminium) face form an annular enclosure and the
shield's Teflon face takes the external fluxes.

The shield is finite: as long as the boom, open to space at none, one or both ends. The
cross-section is then the length average of the annular cavity: its 2-D view factors are scaled
so that the boom and the shield see space through the ends with the length-averaged view
factors of the cavity (`shield_end_view_factors`, Monte Carlo from the end annulus), the ends
being a black surface at the space node. A bellows' folds (V-grooves) raise the apparent
emittance and absorptance of both faces and add film per metre. Not modelled: sunlight and
Earth fluxes entering through the open ends (no sunlight enters for a Sun normal to the boom,
which holds for every wing tracking the Sun about its drive axis: the Sun stays in the plane of
the array normal and the drive axis, both normal to the booms; `build_boom` refuses open ends
otherwise; the diffuse Earth fluxes through ends of ~0.2 % of the boom's view are negligible)
and the shield's axial conduction, which only matters
within a fin length √(k t / (4 Σε σ T³)) ≈ 4 mm of an end for a 0.13 mm FEP film at 220 K
(Σε = 0.75 + 0.05, both faces).

Offers
------
BoomModel                 network + node metadata + loads for one case
build_boom(cfg, geom, case)   -> BoomModel
BoomLoads                 heat loads (direct solar × visible fraction, tabulated albedo + Earth IR)
visible_fraction(geom, t, mode)   solar-disk visible fraction, "disk" or "linear" penumbra ramp
arc_cosine_integral(a, b) ∫ max(cos φ, 0) dφ over [a, b] (exact)
thin_tube(...)            the closed thin tube of verification.md (for tests and benchmarks)
shield_end_view_factors(shield, r_boom, boom_length)   length-averaged views through the shield's ends
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from jitterlab.errors import InputError
from jitterlab.thermal.config import SurfaceConfig, ThermalConfig
from jitterlab.thermal.materials import (constant_material, ss304, ss304_conductivity, ss304_specific_heat,
                                         tabulate)
from jitterlab.thermal.network import ThermalNetwork, build_network
from jitterlab.thermal.viewfactors import (annulus_end_view_factors, annulus_wall_view_factors, arc_view_factors,
                                          gray_exchange)

__all__ = ["BoomModel", "BoomLoads", "build_boom", "visible_fraction", "arc_cosine_integral",
           "thin_tube", "shield_end_view_factors", "CASES"]

CASES = ("seams_away", "seams_toward")


def arc_cosine_integral(a, b):
    """Exact ∫_a^b max(cos φ, 0) dφ for b ≥ a [rad] (projected width of an arc per unit radius).

    Examples
    --------
    >>> round(float(arc_cosine_integral(-math.pi, math.pi)), 12)   # whole circle: 2
    2.0
    >>> round(float(arc_cosine_integral(0.0, math.pi / 6)), 12)     # sin 30°
    0.5
    """
    def G(x):
        x = np.asarray(x, dtype=float)
        k = np.floor((x + np.pi) / (2 * np.pi))
        y = x - 2 * np.pi * k            # in [-π, π)
        g = np.where(y < -np.pi / 2, -1.0, np.where(y > np.pi / 2, 1.0, np.sin(y)))
        return 2.0 * k + g

    return G(b) - G(a)


def visible_fraction(geom, t, mode: str = "disk"):
    """Visible fraction of the solar disk [-] at times `t` [s] (orbit clock, t = 0 at noon).

    Parameters
    ----------
    geom : jitterlab.orbit.OrbitGeometry
    t : array_like [s]
    mode : {"disk", "linear"}
        "disk": the disk-overlap fraction of `jitterlab.orbit`; "linear": a linear ramp over
        each penumbra crossing (the paper's model: "linearly ramping the solar heating over
        the 8.5-s periods").

    Examples
    --------
    >>> from jitterlab.orbit import OrbitConfig, orbit_geometry
    >>> g = orbit_geometry(OrbitConfig(beta=0.0))
    >>> e = g.eclipse
    >>> float(visible_fraction(g, 0.5 * (e.umbra_end + e.penumbra_end), "linear"))
    0.5
    """
    t = np.asarray(t, dtype=float)
    if mode == "disk":
        return geom.visible_fraction(t)
    if mode != "linear":
        raise InputError(f"penumbra: expected 'disk' or 'linear', got {mode!r}")
    e = geom.eclipse
    if not e.penumbra > 0:
        return np.ones_like(t)
    tm = np.mod(t, e.period)
    if np.isnan(e.umbra_start):   # grazing: dim down to the deepest point at half period
        mid = 0.5 * e.period
        f_mid = float(geom.visible_fraction(mid))
        return np.interp(tm, [e.penumbra_start, mid, e.penumbra_end], [1.0, f_mid, 1.0])
    return np.interp(tm, [e.penumbra_start, e.umbra_start, e.umbra_end, e.penumbra_end], [1.0, 0.0, 0.0, 1.0])


@dataclasses.dataclass(frozen=True, eq=False)
class BoomLoads:
    """Heat loads [W per metre of boom] of the boom nodes over the orbit.

    ``Q(t) = q_direct f(t) + interp(t mod P; t_table, q_table)``, with f the visible solar-disk
    fraction (see `visible_fraction`) and the table holding albedo + Earth IR.

    Attributes
    ----------
    q_direct : ndarray (n,) [W/m]
        Absorbed direct solar power in full Sun.
    t_table : ndarray (m,) [s]
    q_table : ndarray (m, n) [W/m]
        Albedo (×α) + Earth IR (×ε) on one orbit, t from 0 to the period.
    geom : OrbitGeometry
    mode : str
    breakpoints_orbit : tuple of float [s]
        Penumbra start/umbra start/umbra end/penumbra end within [0, period).
    """

    q_direct: np.ndarray
    t_table: np.ndarray
    q_table: np.ndarray
    geom: object
    mode: str
    breakpoints_orbit: tuple

    def __call__(self, t: float) -> np.ndarray:
        P = self.geom.period
        tm = float(t) % P
        k = int(min(max(np.searchsorted(self.t_table, tm, side="right") - 1, 0), self.t_table.size - 2))
        u = (tm - self.t_table[k]) / (self.t_table[k + 1] - self.t_table[k])
        q = self.q_table[k] * (1.0 - u) + self.q_table[k + 1] * u
        f = float(visible_fraction(self.geom, tm, self.mode))
        return q + self.q_direct * f

    def breakpoints(self, t0: float, t1: float) -> list[float]:
        """Load kinks in [t0, t1] [s] (every orbit's penumbra events)."""
        P = self.geom.period
        out = []
        for k in range(math.floor(t0 / P) - 1, math.ceil(t1 / P) + 1):
            out += [b + k * P for b in self.breakpoints_orbit if t0 < b + k * P < t1]
        return sorted(out)


@dataclasses.dataclass(frozen=True, eq=False)
class BoomModel:
    """A boom cross-section for one case: network, node metadata and loads.

    Attributes
    ----------
    case : str
    network : ThermalNetwork
        Nodes: the boom (and shield) nodes in `sleeve`/`phi` order, then ``space``.
    sleeve : ndarray of str (k,)
        "outer", "inner" or "shield" for the k non-boundary nodes.
    phi, arc, radius, thickness : ndarray (k,) [rad, rad, m, m]
        Node-centre angle from the Sun direction, arc width, mid-wall radius, wall thickness.
    index_from_seam : ndarray of int (k,)
        Position of the node counted from its sleeve's seam edge (counter-clockwise).
    loads : BoomLoads
    boom : ndarray of bool (k,)
        True for sleeve nodes (the gradient is taken over these).
    shield_openings : dict or None
        With a shield: `shield_end_view_factors` (the boom's and the shield's view of space
        through the open ends, averaged over the length).
    """

    case: str
    network: ThermalNetwork
    sleeve: np.ndarray
    phi: np.ndarray
    arc: np.ndarray
    radius: np.ndarray
    thickness: np.ndarray
    index_from_seam: np.ndarray
    loads: BoomLoads
    boom: np.ndarray
    shield_openings: dict | None = None

    @property
    def n_nodes(self) -> int:
        """Number of cross-section nodes (without the space node)."""
        return int(self.sleeve.size)


def _arc_overlap(a0, a1, b0, b1):
    """Angular overlap [rad] of arcs [a0,a1] and [b0,b1] on the circle (each shorter than 2π)."""
    tot = 0.0
    for s in (-2 * np.pi, 0.0, 2 * np.pi):
        tot += max(0.0, min(a1, b1 + s) - max(a0, b0 + s))
    return tot


def _wrap(x):
    return float(np.angle(np.exp(1j * x)))


def _cross_section_frame(geom, axis):
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    s = np.asarray(geom.sun_B, dtype=float)
    s_perp = s - (s @ a) * a
    norm = float(np.linalg.norm(s_perp))
    if norm < 1e-9:   # Sun along the boom: pick any reference direction normal to it
        trial = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        s_perp = trial - (trial @ a) * a
        s_perp /= np.linalg.norm(s_perp)
        return a, s_perp, np.cross(s_perp, a), 0.0
    s_perp = s_perp / norm
    return a, s_perp, np.cross(s_perp, a), norm


def build_boom(cfg: ThermalConfig, geom, case: str = "seams_away", *, table_dt: float = 10.0,
               sub_normals: int = 4) -> BoomModel:
    """Build the BI-STEM cross-section network of one case.

    Parameters
    ----------
    cfg : ThermalConfig
    geom : jitterlab.orbit.OrbitGeometry
    case : {"seams_away", "seams_toward"}
    table_dt : float [s]
        Spacing of the albedo / Earth-IR table (these vary over minutes).
    sub_normals : int
        Normals per node arc averaged for albedo and Earth IR.

    Returns
    -------
    BoomModel

    References
    ----------
    Foster, Tinker, Nurre & Till (1995), "Thermal Analysis of Solar-Array Booms" and Figs. 15-20.

    Examples
    --------
    >>> from jitterlab.orbit import OrbitConfig, orbit_geometry
    >>> m = build_boom(ThermalConfig(), orbit_geometry(OrbitConfig(beta=0.0)))
    >>> m.n_nodes, sorted(set(m.sleeve.tolist()))
    (22, ['inner', 'outer'])
    >>> float(np.degrees(m.phi[m.sleeve == "outer"]).round(6).min())   # a node faces the Sun
    -150.0
    """
    if case not in CASES:
        raise InputError(f"thermal case: expected one of {', '.join(CASES)}, got {case!r}")
    surf = dict(cfg.surfaces)
    sh = cfg.shield
    fold = 1.0
    sh_out, sh_in = sh.outside, sh.inside
    if sh.enabled and sh.convolution_half_angle < math.pi / 2:
        # bellows folds: V-grooves of half-angle θ; each face's apparent emittance and
        # absorptance from the uniform-radiosity cavity, x_a = x / (x + (1 − x) sin θ), and
        # 1/sin θ of film per metre of shield
        sin_t = math.sin(sh.convolution_half_angle)
        fold = 1.0 / sin_t
        for key, name in (("shield:outside", sh.outside), ("shield:inside", sh.inside)):
            base = surf[name]
            surf[key] = SurfaceConfig(absorptance=_groove(base.absorptance, sin_t),
                                      emittance=_groove(base.emittance, sin_t))
        sh_out, sh_in = "shield:outside", "shield:inside"
    N = cfg.nodes_per_sleeve
    R = 0.5 * cfg.diameter
    to, ti = cfg.outer.thickness, cfg.inner.thickness
    r_out_face = R                       # outer face of the outer sleeve
    r_contact = R - to                   # outer sleeve inner face = inner sleeve outer face
    r_int = R - to - ti                  # inner face of the inner sleeve (tube interior)
    seam_outer = math.pi if case == "seams_away" else 0.0
    seam_inner = seam_outer + math.pi

    names, sleeve, phi, arc, rad, thick, idx_seam, starts = [], [], [], [], [], [], [], []
    for label, sc, seam, rmid in (("outer", cfg.outer, seam_outer, R - 0.5 * to),
                                  ("inner", cfg.inner, seam_inner, R - to - 0.5 * ti)):
        w = (2 * math.pi - sc.seam_gap) / N
        a0 = seam + 0.5 * sc.seam_gap
        for k in range(N):
            start = a0 + k * w
            names.append(f"{label}{k:03d}")
            sleeve.append(label)
            phi.append(_wrap(start + 0.5 * w))
            arc.append(w)
            rad.append(rmid)
            thick.append(sc.thickness)
            idx_seam.append(k)
            starts.append(start)
    if sh.enabled:
        Rs = 0.5 * sh.diameter
        ws = 2 * math.pi / sh.nodes
        for k in range(sh.nodes):
            start = -0.5 * ws + k * ws
            names.append(f"shield{k:03d}")
            sleeve.append("shield")
            phi.append(_wrap(start + 0.5 * ws))
            arc.append(ws)
            rad.append(Rs)
            thick.append(sh.thickness)
            idx_seam.append(k)
            starts.append(start)
    nb = len(names)
    names.append("space")
    sleeve_a = np.array(sleeve)
    arc_a = np.array(arc)
    rad_a = np.array(rad)
    thick_a = np.array(thick)
    starts_a = np.array(starts)
    space = nb

    if cfg.material_law == "ss304":
        steel = tabulate("ss304", ss304_conductivity, ss304_specific_heat, cfg.density)
    else:  # another material by name: its constant k and c_p (jitterlab.spacecraft.MATERIALS)
        steel = constant_material("strip", cfg.conductivity, cfg.specific_heat, cfg.density)
    materials = [steel]
    mat = np.zeros(nb + 1, dtype=np.int64)
    if sh.enabled:
        materials.append(constant_material("shield", sh.conductivity, sh.specific_heat, sh.density))
        mat[:nb][sleeve_a == "shield"] = 1
    dens = np.where(sleeve_a == "shield", sh.density, cfg.density)
    film = np.where(sleeve_a == "shield", fold, 1.0)        # bellows: more film per metre
    mass = np.concatenate([dens * thick_a * rad_a * arc_a * film, [0.0]])

    conductors = []
    # circumferential conduction: G = k t / (r Δs), per metre of boom
    for label in ("outer", "inner", "shield"):
        ids = np.flatnonzero(sleeve_a == label)
        if ids.size < 2:
            continue
        closed = label == "shield"
        pairs = list(zip(ids[:-1], ids[1:])) + ([(ids[-1], ids[0])] if closed else [])
        for i, j in pairs:
            length = rad_a[i] * 0.5 * (arc_a[i] + arc_a[j])
            conductors.append((int(i), int(j), thick_a[i] * film[i] / length, int(mat[i])))

    # inter-sleeve interface: contact proportional to pressure, and the linearised radiation
    # between the facing faces (parallel plates across the micro-gap, ε* = 1/(1/ε₁ + 1/ε₂ − 1)):
    # 'parallel' as a second conductor (G = h L + 4σε*L T̄³), 'floor' as max(h L, 4σε*L T̄³)
    ct = cfg.contact
    prof = np.asarray(ct.pressure_profile, dtype=float)
    e_star = 1.0 / (1.0 / surf[cfg.outer.inside].emittance + 1.0 / surf[cfg.inner.outside].emittance - 1.0)
    out_ids = np.flatnonzero(sleeve_a == "outer")
    in_ids = np.flatnonzero(sleeve_a == "inner")
    for i in out_ids:
        for j in in_ids:
            a0, a1 = starts_a[i], starts_a[i] + arc_a[i]
            b0, b1 = starts_a[j], starts_a[j] + arc_a[j]
            ov = _arc_overlap(a0, a1, b0, b1)
            if ov <= 1e-12:
                continue
            # centre of the overlap, measured from the outer seam centre
            c = _overlap_centre(a0, a1, b0, b1)
            theta = np.mod(c - seam_outer, 2 * np.pi)
            p = _periodic_interp(prof, theta)
            L = r_contact * ov
            h = ct.mean_conductance * p / ct.mean_pressure
            if ct.radiation == "floor":
                if h * L > 0 or e_star * L > 0:
                    conductors.append((int(i), int(j), h * L, -1, e_star * L))
                continue
            if h * L > 0:
                conductors.append((int(i), int(j), h * L, -1))
            if ct.radiation == "parallel":
                conductors.append((int(i), int(j), 0.0, -1, e_star * L))   # max(0, 4σε*L T̄³): radiation alone

    # exterior surfaces: (node, start, end, radius, surface name)
    ext = []
    if not sh.enabled:
        for i in out_ids:
            ext.append((int(i), starts_a[i], starts_a[i] + arc_a[i], r_out_face, cfg.outer.outside))
    gap_o = (seam_outer - 0.5 * cfg.outer.seam_gap, seam_outer + 0.5 * cfg.outer.seam_gap)
    for j in in_ids:
        ov = _arc_overlap(gap_o[0], gap_o[1], starts_a[j], starts_a[j] + arc_a[j])
        if ov > 1e-12:
            lo, hi = _overlap_bounds(gap_o[0], gap_o[1], starts_a[j], starts_a[j] + arc_a[j])
            ext.append((int(j), lo, hi, r_contact, cfg.inner.outside))
    radiators = []
    shield_openings = None
    a_hat, s_perp, s_side, s_norm = _cross_section_frame(geom, cfg.boom_axis)
    if sh.enabled and sh.ends != "closed":
        s_axial = abs(float(np.asarray(geom.sun_B, dtype=float) @ a_hat))
        if s_axial > 0.01:
            raise InputError(f"shield.ends = {sh.ends!r}: the Sun has a component {s_axial:.3f} along the boom "
                             "axis, and sunlight entering the open ends is not modelled; expected the Sun normal "
                             "to the boom (as for an array tracking it about its drive axis) or ends = 'closed'")

    def normal(ph):
        return np.cos(ph)[:, None] * s_perp[None, :] + np.sin(ph)[:, None] * s_side[None, :]

    if sh.enabled:
        # the shield takes the environment; the boom's outer faces see the shield's inner face
        sh_ids = np.flatnonzero(sleeve_a == "shield")
        env = [(int(i), starts_a[i], starts_a[i] + arc_a[i], 0.5 * sh.diameter, sh_out) for i in sh_ids]
        boom_faces = [(int(i), starts_a[i], starts_a[i] + arc_a[i], r_out_face, cfg.outer.outside) for i in out_ids]
        boom_faces += [(n_, lo, hi, r_out_face, s_) for (n_, lo, hi, _, s_) in ext]
        encl = [(int(i), starts_a[i], starts_a[i] + arc_a[i], 0.5 * sh.diameter, sh_in) for i in sh_ids]
        encl += boom_faces
        shield_openings = shield_end_view_factors(sh, r_out_face, cfg.boom_length)
        radiators += _enclosure(encl, surf, r_inner=r_out_face, opening=shield_openings, opening_node=space)
    else:
        env = ext
    for node, lo, hi, r, s in env:
        radiators.append((node, space, surf[s].emittance * r * (hi - lo)))

    # tube interior: inner sleeve's inner faces + the outer sleeve's inner face behind the inner seam
    if cfg.internal_radiation:
        encl = [(int(j), starts_a[j], starts_a[j] + arc_a[j], r_int, cfg.inner.inside) for j in in_ids]
        gap_i = (seam_inner - 0.5 * cfg.inner.seam_gap, seam_inner + 0.5 * cfg.inner.seam_gap)
        for i in out_ids:
            ov = _arc_overlap(gap_i[0], gap_i[1], starts_a[i], starts_a[i] + arc_a[i])
            if ov > 1e-12:
                lo, hi = _overlap_bounds(gap_i[0], gap_i[1], starts_a[i], starts_a[i] + arc_a[i])
                encl.append((int(i), lo, hi, r_int, cfg.outer.inside))
        radiators += _enclosure(encl, surf, r_inner=0.0)

    # loads: direct solar (exact arc integral), albedo and Earth IR (sub-normal average)
    S = geom.solar_constant
    q_direct = np.zeros(nb + 1)
    t_tab = np.linspace(0.0, geom.period, max(2, int(math.ceil(geom.period / table_dt))) + 1)
    q_tab = np.zeros((t_tab.size, nb + 1))
    for node, lo, hi, r, s in env:
        alpha, eps = surf[s].absorptance, surf[s].emittance
        q_direct[node] += alpha * S * s_norm * r * float(arc_cosine_integral(lo, hi))
        sub = lo + (np.arange(sub_normals) + 0.5) * (hi - lo) / sub_normals
        _, alb, ir = geom.plate_fluxes(normal(sub), t_tab)
        q_tab[:, node] += r * (hi - lo) * (alpha * alb.mean(axis=0) + eps * ir.mean(axis=0))
    e = geom.eclipse
    bps = tuple(float(x) for x in (e.penumbra_start, e.umbra_start, e.umbra_end, e.penumbra_end)
                if np.isfinite(x))
    loads = BoomLoads(q_direct=q_direct, t_table=t_tab, q_table=q_tab, geom=geom, mode=cfg.penumbra,
                      breakpoints_orbit=bps)
    net = build_network(names, mass=mass, material=mat, materials=materials,
                        boundary={"space": cfg.space_temperature}, conductors=conductors, radiators=radiators)
    return BoomModel(case=case, network=net, sleeve=sleeve_a, phi=np.array(phi), arc=arc_a, radius=rad_a,
                     thickness=thick_a, index_from_seam=np.array(idx_seam), loads=loads,
                     boom=sleeve_a != "shield", shield_openings=shield_openings)


def _overlap_bounds(a0, a1, b0, b1):
    for s in (-2 * np.pi, 0.0, 2 * np.pi):
        lo, hi = max(a0, b0 + s), min(a1, b1 + s)
        if hi > lo:
            return lo, hi
    raise ValueError("arcs do not overlap")


def _overlap_centre(a0, a1, b0, b1):
    lo, hi = _overlap_bounds(a0, a1, b0, b1)
    return 0.5 * (lo + hi)


def _periodic_interp(values, theta):
    m = values.size
    if m == 1:
        return float(values[0])
    x = theta / (2 * np.pi) * m
    k = int(np.floor(x)) % m
    u = x - np.floor(x)
    return float(values[k] * (1 - u) + values[(k + 1) % m] * u)


def _groove(x, sin_t):
    """Apparent emittance (or absorptance) of a diffuse gray V-groove of half-angle θ with
    uniform radiosity: x / (x + (1 − x) sin θ) (Modest §6, isothermal cavities)."""
    return x / (x + (1.0 - x) * sin_t)


def shield_end_view_factors(shield, r_boom: float, boom_length: float) -> dict:
    """View factors to space through the open ends of a shield, averaged over its length.

    The annular cavity between the boom (radius `r_boom`) and the shield (``diameter/2``) is as
    long as the boom. A closed end is a mirror, so a shield open at one end is the half of a
    cavity twice as long open at both (image method). With F_e→1 and F_e→2 the view factors of
    an open end to the boom and to the shield (`annulus_end_view_factors`), reciprocity gives

        f_boom = 2 A_e F_e→1 / A_1,   f_shield = 2 A_e F_e→2 / A_2

    (A_e = π(R_s² − R_b²) one end, A_1, A_2 the walls of the cavity, both ends open), times
    ``end_open_fraction``. For a short cavity (2 A_e ≥ A_1) the walls' views of the ends are
    traced from the walls instead (`annulus_wall_view_factors`).

    Parameters
    ----------
    shield : ShieldConfig
        Its diameter, ``ends`` and ``end_open_fraction``.
    r_boom : float [m]
        Outer radius of the boom.
    boom_length : float [m]
        Length of the boom (and of the shield that deploys with it).

    Returns
    -------
    dict
        ``f_boom``, ``f_shield`` (fractions of their views that leave through the ends),
        ``area_per_length`` [m²/m] (open area per metre of boom), ``ends``.

    Examples
    --------
    A 5.9 m boom of 22 mm in a 50 mm shield open at both ends sees space over ~0.2 % of its view:

    >>> from jitterlab.thermal.config import ShieldConfig
    >>> f = shield_end_view_factors(ShieldConfig(enabled=True, ends="both"), 0.011, 5.9)
    >>> round(f["f_boom"], 4)
    0.0017
    """
    if shield.ends == "closed":
        return {"f_boom": 0.0, "f_shield": 0.0, "area_per_length": 0.0, "ends": "closed"}
    Rs = 0.5 * shield.diameter
    n_open = 2 if shield.ends == "both" else 1
    l_cav = boom_length * (2 // n_open)
    Ae = math.pi * (Rs * Rs - r_boom * r_boom)
    frac = shield.end_open_fraction
    if 2.0 * Ae < 2.0 * math.pi * r_boom * l_cav:
        # a long cavity: rays from the ends (reciprocity keeps the small f well resolved)
        v = annulus_end_view_factors(r_boom, Rs, l_cav)
        f_b = 2.0 * Ae * v["inner"] / (2.0 * math.pi * r_boom * l_cav)
        f_s = 2.0 * Ae * v["outer"] / (2.0 * math.pi * Rs * l_cav)
    else:
        # a short one: rays from the walls
        f_b = annulus_wall_view_factors(r_boom, Rs, l_cav, "inner")["ends"]
        f_s = annulus_wall_view_factors(r_boom, Rs, l_cav, "outer")["ends"]
    return {"f_boom": frac * f_b, "f_shield": frac * f_s,
            "area_per_length": frac * n_open * Ae / boom_length, "ends": shield.ends}


def _enclosure(surfaces, surf_props, r_inner, opening=None, opening_node=None):
    """Radiators (node_i, node_j, GR) of a 2-D enclosure of arcs, closed, or (`opening`) open
    to space through the ends of a finite annular cavity.

    The crossed-strings matrix F of the cross-section is made three-dimensional with the
    length-averaged views through the ends: the boom (convex arcs) sees the ends with f_boom and
    the shield with 1 − f_boom; the shield sees the boom with (R_b/R_s)(1 − f_boom) (reciprocity),
    the ends with f_shield and itself with the rest. Each block of F is scaled by one factor
    (so F stays reciprocal), the angular distribution inside a block is the 2-D one, and the
    ends are a black surface at the space node.
    """
    arcs = [(r, lo, hi) for (_, lo, hi, r, _) in surfaces]
    F = arc_view_factors(arcs, r_inner=r_inner)
    area = np.array([r * (hi - lo) for (_, lo, hi, r, _) in surfaces])
    eps = np.array([surf_props[s].emittance for (*_, s) in surfaces])
    nodes = [s[0] for s in surfaces]
    if opening is not None and (opening["f_boom"] > 0 or opening["f_shield"] > 0):
        radii = np.array([a[0] for a in arcs])
        convex = radii <= r_inner * (1 + 1e-12)
        rr = r_inner / float(radii[~convex].max())
        fb, fs = opening["f_boom"], opening["f_shield"]
        c_ss = max(0.0, 1.0 - rr * (1.0 - fb) - fs) / (1.0 - rr)
        F = F.copy()
        F[np.ix_(convex, ~convex)] *= 1.0 - fb
        F[np.ix_(~convex, convex)] *= 1.0 - fb
        F[np.ix_(~convex, ~convex)] *= c_ss
        col = np.where(convex, fb, fs)
        A_o = opening["area_per_length"]
        row = area * col / A_o
        F = np.block([[F, col[:, None]], [row[None, :], np.array([[max(0.0, 1.0 - row.sum())]])]])
        area = np.append(area, A_o)
        eps = np.append(eps, 1.0)
        nodes.append(opening_node)
    GR = gray_exchange(F, area, eps)
    acc: dict = {}
    for a in range(len(nodes)):
        for b in range(a + 1, len(nodes)):
            i, j = nodes[a], nodes[b]
            if i == j or GR[a, b] <= 0:
                continue
            key = (min(i, j), max(i, j))
            acc[key] = acc.get(key, 0.0) + GR[a, b]
    return [(i, j, g) for (i, j), g in acc.items()]


def thin_tube(n_nodes: int, *, radius: float = 17e-3, thickness: float = 0.1e-3, conductivity: float | None = None,
              density: float = 7900.0, specific_heat: float | None = None, absorptance: float = 0.4,
              emittance: float = 0.3, solar_flux: float = 1367.0, flux_at_centre: bool = False):
    """The closed thin tube of verification.md as a network (sun fixed at φ = 0, no interior radiation).

    Parameters
    ----------
    n_nodes : int
        Equal nodes around the tube, node 0 centred on φ = 0.
    radius, thickness : float [m]
    conductivity, specific_heat : float, optional
        Constant values; default the NIST 304 k(T), c_p(T).
    density : float [kg/m³]
    absorptance, emittance : float
    solar_flux : float [W/m²]
    flux_at_centre : bool
        Absorbed flux from the node-centre cosine instead of the exact arc integral.

    Returns
    -------
    network : ThermalNetwork
    q_sun : ndarray (n+1,) [W/m]
        Absorbed solar power per node in full Sun.
    phi : ndarray (n,) [rad]
        Node-centre angles.

    Examples
    --------
    >>> net, q, phi = thin_tube(12)
    >>> round(float(q.sum()), 4) == round(0.4 * 1367.0 * 2 * 17e-3, 4)
    True
    """
    if n_nodes < 3:
        raise InputError(f"thin_tube: expected at least 3 nodes, got {n_nodes}")
    w = 2 * np.pi / n_nodes
    phi = w * np.arange(n_nodes)
    if conductivity is None or specific_heat is None:
        base = ss304()
        mat = tabulate("tube", (lambda T: np.full_like(T, conductivity)) if conductivity is not None else base.conductivity,
                       (lambda T: np.full_like(T, specific_heat)) if specific_heat is not None else base.specific_heat,
                       density)
    else:
        mat = constant_material("tube", conductivity, specific_heat, density)
    names = [f"n{k:03d}" for k in range(n_nodes)] + ["space"]
    mass = np.concatenate([np.full(n_nodes, density * thickness * radius * w), [0.0]])
    cond = [(k, (k + 1) % n_nodes, thickness / (radius * w), 0) for k in range(n_nodes)]
    rads = [(k, n_nodes, emittance * radius * w) for k in range(n_nodes)]
    if flux_at_centre:
        proj = np.maximum(np.cos(phi), 0.0) * w
    else:
        proj = arc_cosine_integral(phi - 0.5 * w, phi + 0.5 * w)
    q = np.concatenate([absorptance * solar_flux * radius * proj, [0.0]])
    net = build_network(names, mass=mass, material=np.zeros(n_nodes + 1, dtype=np.int64), materials=[mat],
                        boundary={"space": 0.0}, conductors=cond, radiators=rads)
    return net, q, phi
