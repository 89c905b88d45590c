"""Array mechanisms over an orbit: thermal growth of booms and blankets -> drum and spreader-bar
stick-slip, integrated together with the flexible structure -> loads on the array's named load
points and the open-loop c.g. rates.

Kinematics (paper, "Description of Original Solar-Array Mechanisms"; one wing): the blankets
roll off one drum on dry-lubricated ball bearings; each blanket's spreader bar hangs on rails at
its two boom tips through the compensator's tension springs. The drum (one DOF) and the two
ends of each spreader bar on their rails (two DOFs) are mechanisms with their own inertia and
dry friction, joined by the blanket (the FE model's strips, E·t·(W/n)/L each) and the rail
springs, and mounted on the structure: `jitterlab.loads.coupled.wing_mechanisms` has the
equations, `jitterlab.loads.coupled` integrates them with the modal structure in one compiled
loop (the structure sees the mechanism forces at every step and the mechanisms see its motion).
The drives are thermal: the booms' length changes (axial strain less the chord shortening of
their curvature, the bow of a bowed boom included) and the blanket's expansion
(`mechanism_drives`). With the 1993 drum brake the drum is locked to its spar; the 1993
bedsprings are springs without friction.

The thermal bending of each boom (`jitterlab.loads.thermoelastic`) is a prescribed load: the
quasi-static consistent loads of its curvature, end moments ±EI κ at its tip and root
(`thermal_loads`, from `thermal_load_columns`; reacted on the drum/spar, so self-equilibrated).
The paper's equivalent tip force 3 EI δ / L³ is kept only for its quarter-sine comparison case
(`jitterlab.loads.transition.quarter_sine_loads`).

Loads are named like the structure stage's points, ``"+V2/fwd/spreader-bar-inboard:V1"`` (force
along V1 [N]) and ``"+V2/drum:rot_V2"`` (moment about V2 [N·m]). All of them are internal to the
vehicle: the mechanism loads carry their reactions (blanket tension at the spreader-bar ends and
the drum; rail friction at the bar ends; bearing torque on the spar; the booms' end moments at
tip and root).

Offers
------
BoomThermal                 per-boom curvature and axial strain histories over an orbit
boom_thermal_from_nodes     node temperatures (thermal stage layout) -> BoomThermal
paper_boom_thermal          the paper's quarter-sine gradient on a closed tube (no thermal stage)
lumped_temperature          one-node radiative temperature history under the orbit's sunlight
thermal_loads               the booms' thermal end moments (consistent loads) at given times
mechanism_drives            the mechanisms' thermal drives and the thermal end moments on a uniform grid
build_wings                 every wing's mechanisms + a structure as one coupled system on those drives
coupled_pre_roll            the coupled pre-roll before a reported span (five decay times, at most the warm-up)
prepare_coupled             the coupled system warmed up to a given time (for a closed loop)
MechanismsResult            slip events, histories, loads and c.g. rates of all mechanisms over one orbit
simulate_mechanisms         the orbit simulation for every wing, coupled with a ModalModel (or rigid)
orbit_output_grid           the orbit histories' sampling (output_step in whole friction steps)
thermal_orbit               the orbit's thermal loads alone, no mechanisms (``simulate_orbit = false``)
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import threading

import numpy as np

from jitterlab.constants import STEFAN_BOLTZMANN
from jitterlab.errors import InputError
from jitterlab.loads.config import BOOMS, LoadsConfig, boom_names

from jitterlab.loads.thermoelastic import (
    cosine_section,
    thermal_bending,
    thermal_load_columns,
    tip_deflection,
)

__all__ = [
    "BoomThermal",
    "boom_thermal_from_nodes",
    "paper_boom_thermal",
    "lumped_temperature",
    "MechanismsResult",
    "simulate_mechanisms",
    "orbit_output_grid",
    "thermal_orbit",
    "wing_frame",
    "blanket_direction",
    "section_EI",
    "concat_boom_thermal",
    "boom_case",
    "chord_shortening",
    "quarter_sine",
]


def boom_case(boom: str, cfg: LoadsConfig) -> str:
    """Thermal case of a boom: ``"seams_away"`` or ``"seams_toward"`` (by its blanket).

    Examples
    --------
    >>> from jitterlab.loads.config import LoadsConfig
    >>> boom_case("+V2/aft/inboard", LoadsConfig()), boom_case("+V2/fwd/outboard", LoadsConfig())
    ('seams_away', 'seams_toward')
    """
    blanket = boom.split("/")[1]
    away = cfg.seams_away_blanket
    return "seams_away" if blanket == away else "seams_toward"


def wing_frame(cfg: LoadsConfig):
    """(ℓ, w, n) unit vectors of the wing of `cfg` in the body frame."""
    return (np.asarray(cfg.length_axis, dtype=float), np.asarray(cfg.width_axis, dtype=float),
            np.asarray(cfg.normal_axis, dtype=float))


def blanket_direction(cfg: LoadsConfig, blanket: str):
    """Unit vector along which `blanket` rolls out (+ℓ for the first, −ℓ for the second)."""
    ell = np.asarray(cfg.length_axis, dtype=float)
    return ell if blanket == cfg.blankets[0] else -ell


def section_EI(cfg: LoadsConfig, fallback):
    """The booms' EI (2×2) as the FE beam has it (section EI × knockdown), else `fallback`."""
    EI = np.reshape(cfg.section_EI, (2, 2)) if len(cfg.section_EI) == 4 else np.asarray(fallback, dtype=float)
    return cfg.stiffness_factor * EI


def concat_boom_thermal(parts) -> "BoomThermal":
    """One `BoomThermal` of several wings' booms (same time grid); EI of the first."""
    parts = list(parts)
    first = parts[0]
    return dataclasses.replace(first, booms=tuple(b for p in parts for b in p.booms),
                               curvature=np.concatenate([p.curvature for p in parts]),
                               axial_strain=np.concatenate([p.axial_strain for p in parts]),
                               gradient=np.concatenate([p.gradient for p in parts]))


def quarter_sine(t, rise_time: float):
    """The paper's build-up shape: sin(π t / (2 t_r)) for 0 ≤ t ≤ t_r, 1 after, 0 before.

    Examples
    --------
    >>> quarter_sine([-1.0, 30.0, 60.0, 90.0], 60.0).round(4).tolist()
    [0.0, 0.7071, 1.0, 1.0]
    """
    t = np.asarray(t, dtype=float)
    return np.where(t <= 0, 0.0, np.sin(0.5 * np.pi * np.clip(t / rise_time, 0.0, 1.0)))


def chord_shortening(curvature, length):
    """Shortening of the chord of a uniformly curved beam, L − (2/κ) sin(κL/2) ≈ κ² L³ / 24 [m].

    Examples
    --------
    >>> round(float(chord_shortening(0.01, 6.0)), 7)
    0.0009
    """
    k = np.abs(np.asarray(curvature, dtype=float))
    x = 0.5 * k * length
    small = x < 1e-4
    safe = np.where(small, 1.0, k)
    exact = length - 2.0 / safe * np.sin(np.where(small, 1.0, x))
    return np.where(small, k**2 * length**3 / 24.0, exact)


@dataclasses.dataclass(frozen=True)
class BoomThermal:
    """Thermoelastic state of every boom over an orbit.

    Attributes
    ----------
    time : ndarray (nt,) [s]
        From orbital noon, covering one period (treated as periodic).
    period : float [s]
    booms : tuple of str (8,)
        ``"WING/BLANKET/BOOM"``.
    curvature : ndarray (8, nt, 2) [1/m]
        Thermal curvature (κ_s toward the Sun, κ_p) of each boom.
    axial_strain : ndarray (8, nt)
        Free thermal axial strain (relative to the orbit mean).
    EI : ndarray (2, 2) [N·m²]
        Bending stiffness of the section.
    gradient : ndarray (8, nt) [K]
        Hottest minus coldest node.
    source : str
        ``"thermal stage"`` or ``"paper quarter-sine (no thermal stage)"``.
    """

    time: np.ndarray
    period: float
    booms: tuple
    curvature: np.ndarray
    axial_strain: np.ndarray
    EI: np.ndarray
    gradient: np.ndarray
    source: str

    def at(self, t):
        """Curvature (8, len(t), 2) and axial strain (8, len(t)) at times t (periodic)."""
        tm = np.mod(np.asarray(t, dtype=float) - self.time[0], self.period) + self.time[0]
        tt = np.concatenate([self.time, [self.time[0] + self.period]])

        def wrap(a):
            return np.concatenate([a, a[..., :1]], axis=-1)

        k = np.stack([np.stack([np.interp(tm, tt, wrap(self.curvature[i, :, j])) for j in range(2)], axis=-1)
                      for i in range(len(self.booms))])
        e = np.stack([np.interp(tm, tt, wrap(self.axial_strain[i])) for i in range(len(self.booms))])
        return k, e


def boom_thermal_from_nodes(time, period, temperature_by_case, phi, arc, radius, thickness, cfg: LoadsConfig,
                            source="thermal stage") -> BoomThermal:
    """Build `BoomThermal` from cross-section node temperatures per thermal case.

    Parameters
    ----------
    time : array_like (nt,) [s]
    period : float [s]
    temperature_by_case : Mapping[str, array_like (nt, n)] [K]
        Node temperatures for ``"seams_away"`` and ``"seams_toward"``.
    phi, arc, radius, thickness : array_like (n,)
        Node geometry (see `jitterlab.loads.thermoelastic.section_properties`).
    cfg : LoadsConfig
    """
    out_k, out_e, out_g = [], [], []
    EI = None
    cache = {}
    for boom in boom_names(cfg.wing, cfg.blankets):
        case = boom_case(boom, cfg)
        if case not in temperature_by_case:
            raise InputError(f"thermal data: no case {case!r} (have {', '.join(temperature_by_case)})")
        if case not in cache:
            T = np.asarray(temperature_by_case[case], dtype=float)
            tb = thermal_bending(T, phi, arc, radius, thickness, cfg.boom_modulus, cfg.boom_expansion,
                                 reference_temperature=float(np.mean(T)))
            eps = tb.axial_strain - np.mean(tb.axial_strain)
            cache[case] = (tb.curvature, eps, T.max(axis=-1) - T.min(axis=-1), tb.section.EI)
        k, e, g, EI = cache[case]
        out_k.append(k)
        out_e.append(e)
        out_g.append(g)
    return BoomThermal(time=np.asarray(time, dtype=float), period=float(period),
                       booms=boom_names(cfg.wing, cfg.blankets),
                       curvature=np.array(out_k), axial_strain=np.array(out_e), EI=EI,
                       gradient=np.array(out_g), source=source)


def lumped_temperature(t, sun_fraction, absorbed_flux, emittance, heat_capacity, n_orbits: int = 3,
                       period: float | None = None):
    """Periodic temperature of a one-node radiator: C dT/dt = q_abs f(t) − ε σ T⁴.

    Parameters
    ----------
    t : array_like (nt,) [s]
        Increasing times covering one period.
    sun_fraction : array_like (nt,)
        Visible solar-disk fraction f(t) on `t`.
    absorbed_flux : float [W/m²]
        Absorbed solar flux per radiating area in full sun.
    emittance : float
        Effective emittance per radiating area (sum of both faces for a plate).
    heat_capacity : float [J/(m²·K)]
    n_orbits : int
        Orbits integrated before the returned (periodic) one.
    period : float [s], optional
        Default ``t[-1] − t[0]``.

    Returns
    -------
    ndarray (nt,) [K]

    Examples
    --------
    Always in the sun, the plate settles at (q/εσ)^¼:

    >>> t = np.linspace(0.0, 6000.0, 61)
    >>> T = lumped_temperature(t, np.ones_like(t), 1000.0, 1.0, 500.0)
    >>> round(float(T[-1]), 1), round((1000.0 / 5.670374419e-8) ** 0.25, 1)
    (364.4, 364.4)
    """
    t = np.asarray(t, dtype=float)
    f = np.asarray(sun_fraction, dtype=float)
    P = float(period if period is not None else t[-1] - t[0])
    tau_min = heat_capacity / (4.0 * emittance * STEFAN_BOLTZMANN * 400.0**3)
    dt = min(1.0, 0.2 * tau_min)
    n = int(math.ceil(P / dt))
    tg = t[0] + np.arange(n + 1) * (P / n)
    fg = np.interp(np.mod(tg - t[0], P) + t[0], t, f)
    h = P / n
    T = (absorbed_flux * float(np.mean(f)) / (emittance * STEFAN_BOLTZMANN)) ** 0.25
    out = np.empty(n + 1)
    for _ in range(n_orbits + 1):
        for i in range(n + 1):
            out[i] = T
            if i == n:
                break
            # implicit Euler, one Newton step from T (T changes little per step)
            q = absorbed_flux * fg[i + 1]
            r = -(q - emittance * STEFAN_BOLTZMANN * T**4)
            d = heat_capacity / h + 4.0 * emittance * STEFAN_BOLTZMANN * T**3
            T = T - r / d
    return np.interp(t, tg, out)


def _sun_entry(geom) -> float:
    e = geom.eclipse
    return float(np.mod(e.penumbra_end, e.period)) if np.isfinite(e.penumbra_end) else float("nan")


def _sun_exit(geom) -> float:
    e = geom.eclipse
    return float(np.mod(e.penumbra_start, e.period)) if np.isfinite(e.penumbra_start) else float("nan")


def paper_boom_thermal(geom, cfg: LoadsConfig, dt: float = 1.0) -> BoomThermal:
    """Boom thermal history without a thermal stage: the paper's assumption.

    The gradient (hottest − coldest, `transition_gradient` for seams away, times
    `seams_toward_ratio` for seams toward) builds up as a quarter sine over
    `transition_rise_time` after sun entry and decays the same way after sun exit, on a closed
    tube (`section_radius`, `section_wall`) with T = T₀ + (ΔT/2) cos φ; T₀ is a lumped radiator
    with the boom optics. Used when the scenario has no thermal stage.
    """
    P = geom.period
    t = np.arange(0.0, P, dt)
    f = geom.visible_fraction(t)
    t_in, t_out = _sun_entry(geom), _sun_exit(geom)
    if np.isfinite(t_in):
        since_in = np.mod(t - t_in, P)
        since_out = np.mod(t - t_out, P)
        day = since_in < np.mod(t_out - t_in, P)
        shape = np.where(day, quarter_sine(since_in, cfg.transition_rise_time),
                         1.0 - quarter_sine(since_out, cfg.transition_rise_time))
    else:
        shape = np.ones_like(t)
    T0 = lumped_temperature(t, f, cfg.boom_absorptance * geom.solar_constant / math.pi, cfg.boom_emittance,
                            cfg.boom_heat_capacity, period=P)
    phi, arc, r, h, _ = cosine_section(12, cfg.section_radius, cfg.section_wall, 0.0, 0.0)
    temps = {}
    for case, ratio in (("seams_away", 1.0), ("seams_toward", cfg.seams_toward_ratio)):
        T1 = 0.5 * cfg.transition_gradient * ratio * shape
        temps[case] = T0[:, None] + T1[:, None] * np.cos(phi)[None, :]
    return boom_thermal_from_nodes(t, P, temps, phi, arc, r, h, cfg, source="paper quarter-sine (no thermal stage)")


@dataclasses.dataclass(frozen=True)
class MechanismsResult:
    """All mechanisms of both wings over one orbit.

    Attributes
    ----------
    time : ndarray (nt,) [s]
        Output times from orbital noon, one period.
    load_dofs : tuple of str (k,)
        Names of the loaded DOFs (structure-stage point names + ``:V1`` .. ``:rot_V3``).
    loads : ndarray (nt, k) [N or N·m]
        Total internal loads: the mechanisms' loads on the structure in the coupled run (0.1-s
        means) + the booms' thermal end moments.
    slip_events : list of dict
        ``{"mechanism", "t_s", "duration_s", "size", "size_unit", "load_step"}`` sorted by time
        (mechanisms ``W/drum`` and ``W/B/compensator-inboard|outboard``, the spreader-bar ends).
    mechanism_histories : dict
        name -> dict of arrays on `time` (0.1-s means): ``x`` its coordinate relative to its
        mount (drum angle on the spar [rad], bar end on its rail [m]), ``drive`` (the drum's
        payout that keeps the tension [rad]; a rail's thermal motion [m]), ``force`` (the
        path force on it [N·m or N]).
    tip_deflection : ndarray (8, nt, 2) [m]
        Quasi-static thermal tip deflection of each boom (s, p axes).
    booms : tuple of str
    dissipated : dict
        Energy dissipated by friction per mechanism over the orbit [J].
    thermal_source : str
    orbit_rate : ndarray (nt, 3) or None [rad/s]
        Open-loop c.g. rates about V1..V3 of the coupled run (0.1-s means); None without a
        structural model.
    energy : dict
        `jitterlab.loads.coupled.ENERGY_TERMS` over the reported orbit [J].
    missing_dofs : tuple of str
        Mechanism load DOFs the structural model lacks (taken as not moving).
    coupled_from_s : float or None
        Start of the coupled integration (s from orbital noon; before it, the warm-up on a
        rigid structure).
    """

    time: np.ndarray
    load_dofs: tuple
    loads: np.ndarray
    slip_events: list
    mechanism_histories: dict
    tip_deflection: np.ndarray
    booms: tuple
    dissipated: dict
    thermal_source: str
    orbit_rate: np.ndarray | None = None
    energy: dict = dataclasses.field(default_factory=dict)
    missing_dofs: tuple = ()
    coupled_from_s: float | None = None

    @property
    def max_tip_deflection(self) -> float:
        """Largest |δ| of any boom over the orbit [m]."""
        return float(np.max(np.linalg.norm(self.tip_deflection, axis=-1)))


class _LoadBook:
    """Accumulates load histories on named DOFs."""

    def __init__(self, nt):
        self.nt = nt
        self.cols: dict[str, np.ndarray] = {}

    def add(self, point: str, vec_B, values):
        vec_B = np.asarray(vec_B, dtype=float)
        values = np.broadcast_to(np.asarray(values, dtype=float), (self.nt,))
        for axis, comp in zip(("V1", "V2", "V3"), vec_B):
            if abs(comp) > 1e-15:
                self.add_dof(f"{point}:{axis}", comp * values)

    def add_moment(self, point: str, vec_B, values):
        vec_B = np.asarray(vec_B, dtype=float)
        for axis, comp in zip(("rot_V1", "rot_V2", "rot_V3"), vec_B):
            if abs(comp) > 1e-15:
                self.add_dof(f"{point}:{axis}", comp * np.asarray(values, dtype=float))

    def add_dof(self, name, values):
        if name in self.cols:
            self.cols[name] = self.cols[name] + values
        else:
            self.cols[name] = np.array(values, dtype=float)

    def finish(self):
        names = tuple(sorted(self.cols))
        return names, (np.column_stack([self.cols[n] for n in names]) if names else np.zeros((self.nt, 0)))


def thermal_loads(thermals, cfgs, t):
    """Quasi-static consistent loads of every boom's thermal curvature (end moments ±EI κ at its
    tip and root, body frame, the FE beam's EI; `thermal_load_columns`) at times `t`: the loads
    the thermal bending puts on the structure.

    Parameters
    ----------
    thermals : Mapping[str, BoomThermal]
    cfgs : Mapping[str, LoadsConfig]
    t : array_like (nt,) [s]

    Returns
    -------
    names : tuple of str
        ``W/B/boom-*-tip:rot_V*`` and ``W/B/boom-*-root:rot_V*``.
    loads : ndarray (nt, k) [N·m]
    tip_deflection : ndarray (n_booms, nt, 2) [m]
        The booms' quasi-static thermal tip deflection (s, p axes).
    """
    t = np.asarray(t, dtype=float)
    book = _LoadBook(len(t))
    defls = []
    for w, cfg in cfgs.items():
        thermal = thermals[w]
        defls.append(tip_deflection(thermal.at(t)[0], cfg.boom_length))   # (nb, nt, 2)
        th_names, th_loads = thermal_load_columns(thermal, cfg, t)
        for name, col in zip(th_names, th_loads.T):
            book.add_dof(name, col)
    names, loads = book.finish()
    return names, loads, np.concatenate(defls)


def mechanism_drives(geom, thermals, cfgs, step: float = 0.5):
    """The mechanisms' thermal drives and the prescribed thermal end moments on a uniform grid
    from the start of the warm-up orbits to the end of the reported orbit.

    Per wing W and blanket B: ``W/B/boom-inboard``, ``W/B/boom-outboard`` = the booms' length
    changes ΔL (axial thermal strain less the chord shortening of the (bow + thermal)
    curvature) and ``W/B/blanket`` = −ΔL_blanket (the blanket's thermal shortening) [m], each
    relative to its mean over the reported orbit (the FE model is the mean state).

    Parameters
    ----------
    geom : jitterlab.orbit.OrbitGeometry
    thermals, cfgs : Mapping[str, BoomThermal], Mapping[str, LoadsConfig]
    step : float [s]
        Grid step (0.5 s is far finer than the thermal time constants, tens of s).

    Returns
    -------
    t : ndarray (nd,) [s]
    drives : dict
        Name -> (nd,) [m].
    prescribed : (names, loads (nd, k))
        `thermal_loads` on the grid.
    """
    P = geom.period
    cfg0 = next(iter(cfgs.values()))
    t0 = -cfg0.warmup_orbits * P
    td = t0 + np.arange(int(math.ceil((P - t0) / step)) + 2) * step
    orbit = (td >= 0.0) & (td < P)
    tb = np.arange(0.0, P, 1.0)
    drives = {}
    for w, cfg in cfgs.items():
        thermal = thermals[w]
        L = cfg.boom_length
        kap, eps = thermal.at(td)
        # blanket temperature (lumped plate facing the Sun); the blanket spans the boom
        Tbl = lumped_temperature(tb, geom.visible_fraction(tb), cfg.blanket_absorptance * geom.solar_constant,
                                 cfg.blanket_emittance, cfg.blanket_heat_capacity, period=P)
        Tbl_d = np.interp(np.mod(td, P), np.concatenate([tb, [P]]), np.concatenate([Tbl, Tbl[:1]]))
        dL_blanket = cfg.blanket_expansion * L * (Tbl_d - Tbl.mean())
        idx = {b: i for i, b in enumerate(thermal.booms)}
        bow = 2.0 * cfg.bow_tip_deflection / L**2
        dL = {}
        for b in thermal.booms:
            k_tot = kap[idx[b], :, 0] + (bow if b == cfg.bowed_boom else 0.0)
            short = chord_shortening(np.hypot(k_tot, kap[idx[b], :, 1]), L)
            dL[b] = eps[idx[b]] * L - (short - short.mean())
        for bl in cfg.blankets:
            for bm in BOOMS:
                x = dL[f"{w}/{bl}/{bm}"]
                drives[f"{w}/{bl}/boom-{bm}"] = x - x[orbit].mean()
            drives[f"{w}/{bl}/blanket"] = -(dL_blanket - dL_blanket[orbit].mean())
    names, loads, _ = thermal_loads(thermals, cfgs, td)
    return td, drives, (names, loads)


def _static_start(a, s, model, free: bool = False):
    """Put the flexible modes in static equilibrium with the drives and prescribed loads at the
    state's time: with the mechanisms stuck where they are (their coordinates relative to their
    mounts kept, as a warm-up left them), or, with `free`, with the mechanisms too in
    equilibrium on their paths (no friction needed: a start without a warm-up)."""
    from jitterlab.loads.coupled import _drive, _path_stretch, refresh_mounts

    if free:
        _free_static_start(a, s, model)
        return
    refresh_mounts(a, s)
    x_rel = s.x - a.LR @ s.y
    s.q[:] = 0.0
    s.qd[:] = 0.0
    refresh_mounts(a, s)
    s.x[:] = x_rel
    i, w = _drive(a, float(s.t[0]))
    C = np.asarray(a.C)
    K = np.diag(np.asarray(a.omega) ** 2)
    f = a.G[i] * (1 - w) + a.G[i + 1] * w
    zero = np.zeros(C.shape[0])
    for p in range(len(a.pk)):
        e0, _ = _path_stretch(a, s, p, zero)      # stretch with the structure undeformed
        Sp = C.T @ a.LS[p]
        f = f - a.pk[p] * e0 * Sp
        K = K + (a.pk[p] - a.kfe[p]) * np.outer(Sp, Sp)
    flex = ~np.asarray(model.rigid_mask())
    q = np.zeros(len(a.omega))
    if np.any(flex):
        q[flex] = np.linalg.solve(K[np.ix_(flex, flex)], f[flex])
    s.q[:] = q
    refresh_mounts(a, s)
    s.x[:] = x_rel + a.LR @ s.y
    s.v[:] = 0.0
    s.rd_prev[:] = 0.0
    s.dp[:] = 0.0


def _free_static_start(a, s, model):
    """Static equilibrium of the flexible modes and the mechanisms together (rigid modes at 0):
    K z = f with the paths' stiffness (½ Σ k e² less the FE's share) and the prescribed loads."""
    from jitterlab.loads.coupled import _drive, refresh_mounts

    n, nm = len(a.omega), len(a.mass)
    C = np.asarray(a.C)
    i, w = _drive(a, float(s.t[0]))
    K = np.zeros((n + nm, n + nm))
    K[:n, :n] = np.diag(np.asarray(a.omega) ** 2)
    f = np.zeros(n + nm)
    f[:n] = a.G[i] * (1 - w) + a.G[i + 1] * w
    for p in range(len(a.pk)):
        c = int(a.pu[p])
        u = (a.U[i, c] * (1 - w) + a.U[i + 1, c] * w) if c >= 0 else 0.0
        Sp = C.T @ a.LS[p]
        row = np.zeros(n + nm)
        row[:n] = Sp
        for k in range(a.pm.shape[1]):
            m = int(a.pm[p, k])
            if m >= 0:
                row[:n] += a.pg[p, k] * (C.T @ a.LR[m])
                row[n + m] -= a.pg[p, k]
        K[:n, :n] -= a.kfe[p] * np.outer(Sp, Sp)
        K += a.pk[p] * np.outer(row, row)
        f -= a.pk[p] * u * row
    keep = np.concatenate([~np.asarray(model.rigid_mask()), np.ones(nm, dtype=bool)])
    z = np.zeros(n + nm)
    z[keep] = np.linalg.solve(K[np.ix_(keep, keep)], f[keep])
    s.q[:] = z[:n]
    s.qd[:] = 0.0
    refresh_mounts(a, s)
    s.x[:] = z[n:]
    s.v[:] = 0.0
    s.rd_prev[:] = 0.0
    s.dp[:] = 0.0


def _events(state, layout, t_lo, t_hi):
    out = []
    for m, (name, rows) in enumerate(layout.slip_events(state).items()):
        for row in rows:
            if t_lo <= row[0] < t_hi:
                out.append({"mechanism": name, "t_s": float(row[0] - t_lo), "duration_s": float(row[1] - row[0]),
                            "size": float(row[2]), "size_unit": layout.units[m], "load_step": float(row[4])})
    return out


def _copy_mechanisms(src, dst):
    for f in ("x", "v", "z", "stick", "slipping", "slip", "dissipated", "dp"):
        getattr(dst, f)[...] = getattr(src, f)
    dst.t[0] = src.t[0]


#: Warm-ups of the mechanisms on a rigid structure already flown in this process: content digest
#: of the system and its initial state -> [(steps, state after them)]. Several runs of one
#: scenario (the controller comparison, the loads stage) share the same warm-up; resuming a
#: stored state is the same computation step for step (the state is all `advance` reads).
_WARMUPS: dict = {}
_WARMUP_LOCKS: dict = {}
_WARMUP_GUARD = threading.Lock()
_WARMUP_KEYS = 4


def _digest(*tuples) -> bytes:
    h = hashlib.blake2b(digest_size=20)
    for tup in tuples:
        for x in tup:
            arr = np.ascontiguousarray(x)
            h.update(f"{arr.dtype}{arr.shape}".encode())
            h.update(arr.tobytes())
    return h.digest()


def _copy_state(src, dst):
    for x, y in zip(src, dst):
        y[...] = x


def _rigid_warmup(a0, s0, n: int):
    """``advance(a0, s0, n)`` for a system without modes, resuming the longest stored warm-up of
    the same system that is not past `n` steps (`s0` is updated in place)."""
    from jitterlab.loads.coupled import advance

    key = _digest(a0, s0)
    with _WARMUP_GUARD:
        lock = _WARMUP_LOCKS.setdefault(key, threading.Lock())
    nl = len(a0.C)
    with lock:
        done = 0
        for k, st in _WARMUPS.get(key, ()):
            if done < k <= n:
                done = k
                _copy_state(st, s0)
        advance(a0, s0, n - done, np.zeros(0), np.zeros(nl), np.zeros(len(s0.x)), np.zeros(len(s0.x)))
        with _WARMUP_GUARD:
            runs = _WARMUPS.setdefault(key, [])
            if all(k != n for k, _ in runs):
                runs.append((n, type(s0)(*[np.array(x, copy=True) for x in s0])))
                del runs[:-2]
            while len(_WARMUPS) > _WARMUP_KEYS:
                old = next(iter(_WARMUPS))
                del _WARMUPS[old]
                _WARMUP_LOCKS.pop(old, None)


def coupled_pre_roll(model, cfg, period: float) -> float:
    """Length [s] of the coupled pre-roll before a reported span: five decay times 1/(ζω) of the
    least-damped flexible mode of `model` (its start transient down to e⁻⁵ < 1 %), at most the
    ``[loads] warmup_orbits`` of `cfg` (orbits of `period`)."""
    flex = ~np.asarray(model.rigid_mask())
    decay = (np.asarray(model.damping_ratio) * np.asarray(model.omega))[flex]
    t_c = cfg.warmup_orbits * period
    if decay.size and np.all(decay > 0):
        t_c = min(t_c, 5.0 / float(decay.min()))
    return t_c


def build_wings(geom, thermals, cfgs, model=None, dt: float | None = None, *, grid=None, t0=None):
    """Every wing's mechanisms with `model` (None: a rigid structure) as one coupled system
    (`jitterlab.loads.coupled.build_coupled`) on the drives of `mechanism_drives` (or `grid`,
    its result already computed), at the step `dt` (default ``[loads] friction_step``), with the
    ``[loads]`` friction model; `t0`: the state's time (default the grid's start)."""
    from jitterlab.loads.coupled import all_wing_mechanisms, build_coupled

    cfg0 = next(iter(cfgs.values()))
    td, drives, prescribed = grid if grid is not None else mechanism_drives(geom, thermals, cfgs)
    mechs, paths = all_wing_mechanisms(cfgs)
    return build_coupled(mechs, paths, model, cfg0.friction_step if dt is None else dt, td, drives,
                         prescribed=prescribed, friction_model=cfg0.friction_model, t0=t0)


def prepare_coupled(geom, thermals, cfgs, model=None, t_start: float = 0.0):
    """The coupled mechanisms + structure system warmed up to `t_start` (s from orbital noon).

    The warm-up orbits (``[loads] warmup_orbits``) run the mechanisms on a rigid structure (the
    one-way mechanisms: fast) until a coupled pre-roll of five decay times of the least-damped
    flexible mode (at most the warm-up), which starts with the structure in static equilibrium.

    Parameters
    ----------
    geom, thermals, cfgs
        As `simulate_mechanisms`.
    model : jitterlab.modal.ModalModel, optional
        None: the mechanisms on a rigid structure.
    t_start : float [s]
        Time of the returned state (≤ the end of the drive grid).

    Returns
    -------
    arrays, state, layout
        As `jitterlab.loads.coupled.build_coupled`, the state at `t_start`.
    t_coupled : float [s]
        Length of the coupled pre-roll before `t_start` (0 without a model).
    (t, drives) : the drive grid and drives (`mechanism_drives`).
    """
    from jitterlab.loads.coupled import advance

    P = geom.period
    cfg0 = next(iter(cfgs.values()))
    dt = cfg0.friction_step
    grid = mechanism_drives(geom, thermals, cfgs)
    td, drives, _ = grid
    a0, s0, lay = build_wings(geom, thermals, cfgs, None, dt, grid=grid)
    nm = len(lay.mechanisms)

    def steps(t_from, t_to):
        return max(0, int(round((t_to - t_from) / dt)))

    def scratch():
        return np.zeros(len(lay.load_dofs)), np.zeros(nm), np.zeros(nm)

    t_c = min(coupled_pre_roll(model, cfg0, P), float(t_start - td[0])) if model is not None else 0.0
    t_switch = t_start - steps(t_start - t_c, t_start) * dt if model is not None else t_start
    _rigid_warmup(a0, s0, steps(float(td[0]), t_switch))
    if model is None:
        return a0, s0, lay, 0.0, (td, drives)
    a, s, lay = build_wings(geom, thermals, cfgs, model, dt, grid=grid)
    _copy_mechanisms(s0, s)
    # after a warm-up the mechanisms keep the offsets their friction left; without one, they
    # start in equilibrium with the structure
    _static_start(a, s, model, free=float(s.t[0]) <= float(td[0]) + 1e-9)
    advance(a, s, steps(float(s.t[0]), t_start), np.zeros(len(a.omega)), *scratch())
    return a, s, lay, t_c, (td, drives)


def orbit_output_grid(cfg, period: float) -> tuple[int, np.ndarray]:
    """(n_sub, t_out): the orbit histories' sampling, ``output_step`` rounded to a whole number
    n_sub of ``friction_step`` (each sample the mean over its n_sub steps), over one orbit of
    `period` from orbital noon."""
    n_sub = max(1, int(round(cfg.output_step / cfg.friction_step)))
    step_out = n_sub * cfg.friction_step
    return n_sub, np.arange(int(math.ceil(period / step_out - 1e-9))) * step_out


def thermal_orbit(geom, thermals, cfgs) -> MechanismsResult:
    """The orbit without the mechanisms (``[loads] simulate_orbit = false``): the booms' thermal
    end moments and tip deflections on the grid of `simulate_mechanisms`, no stick-slip (no
    slips, mechanism histories or orbit response)."""
    cfg0 = next(iter(cfgs.values()))
    _, t_out = orbit_output_grid(cfg0, geom.period)
    names, loads, defl = thermal_loads(thermals, cfgs, t_out)
    allb = tuple(b for w in cfgs for b in thermals[w].booms)
    return MechanismsResult(time=t_out, load_dofs=names, loads=loads, slip_events=[], mechanism_histories={},
                            tip_deflection=defl, booms=allb, dissipated={},
                            thermal_source=next(iter(thermals.values())).source)


def simulate_mechanisms(geom, thermals, cfgs, model=None) -> MechanismsResult:
    """Simulate the drums and spreader bars of every wing over one orbit (after warm-up), coupled
    with the flexible structure (`jitterlab.loads.coupled`).

    The warm-up runs the mechanisms on a rigid structure (the one-way mechanisms: fast) until a
    coupled pre-roll of five decay times of the least-damped flexible mode (at most the warm-up);
    the structure starts that pre-roll in static equilibrium. The reported orbit is coupled
    throughout, at the ``[loads] friction_step``; the histories are means over each
    ``output_step`` centred on its time.

    Parameters
    ----------
    geom : jitterlab.orbit.OrbitGeometry
        Sunlight over the orbit (drives the blanket temperature).
    thermals : Mapping[str, BoomThermal]
        Per wing: its booms' curvature and axial strain over the orbit.
    cfgs : Mapping[str, LoadsConfig]
        Per wing: its loads problem (`jitterlab.loads.config.loads_problem`).
    model : jitterlab.modal.ModalModel, optional
        The coupled structure; None: a rigid structure (no orbit response).

    Returns
    -------
    MechanismsResult
    """
    from jitterlab.loads.coupled import ENERGY_TERMS, run_bins

    P = geom.period
    cfg0 = next(iter(cfgs.values()))
    dt = cfg0.friction_step
    n_sub, t_out = orbit_output_grid(cfg0, P)
    n_bins = t_out.size
    a, s, lay, t_c, (td, drives) = prepare_coupled(geom, thermals, cfgs, model, t_start=-(n_sub // 2) * dt)
    nm = len(lay.mechanisms)
    cg = np.ascontiguousarray(np.asarray(model.phi_cg, dtype=float)[3:6]) if model is not None else np.zeros((3, 0))
    s.dissipated[:] = 0.0
    s.energy[:] = 0.0
    out_loads = np.zeros((n_bins, len(lay.load_dofs)))
    out_x = np.zeros((n_bins, nm))
    out_force = np.zeros((n_bins, nm))
    out_rate = np.zeros((n_bins, 3))
    run_bins(a, s, n_bins, n_sub, cg, out_loads, out_x, out_force, out_rate)
    book = _LoadBook(n_bins)
    mech_loads = out_loads
    for j, name in enumerate(lay.load_dofs):
        if np.any(mech_loads[:, j] != 0.0):
            book.add_dof(name, mech_loads[:, j])
    th_names, th_loads, defl = thermal_loads(thermals, cfgs, t_out)
    for j, name in enumerate(th_names):
        book.add_dof(name, th_loads[:, j])
    names, loads = book.finish()
    events = _events(s, lay, 0.0, P)
    events.sort(key=lambda e: e["t_s"])
    hist = {}
    for m, name in enumerate(lay.mechanisms):
        if name.endswith("/drum"):
            # the payout that would keep every blanket's tension: mean (boom growth − blanket growth) / r
            w = name[:-len("/drum")]
            cfg = cfgs[w]
            drive = sum(0.5 * (np.interp(t_out, td, drives[f"{w}/{bl}/boom-inboard"])
                               + np.interp(t_out, td, drives[f"{w}/{bl}/boom-outboard"]))
                        + np.interp(t_out, td, drives[f"{w}/{bl}/blanket"]) for bl in cfg.blankets) / (
                len(cfg.blankets) * cfg.drum.radius)
        else:
            # a bar end: its rail's thermal motion (the boom's length change)
            wb, edge = name.rsplit("/compensator-", 1)
            drive = np.interp(t_out, td, drives[f"{wb}/boom-{edge}"])
        hist[name] = {"x": out_x[:, m], "drive": drive, "force": out_force[:, m]}
    dissipated = {name: float(s.dissipated[m]) for m, name in enumerate(lay.mechanisms)
                  if a.count[m] != 0}
    allb = tuple(b for w in cfgs for b in thermals[w].booms)
    return MechanismsResult(time=t_out, load_dofs=names, loads=loads, slip_events=events, mechanism_histories=hist,
                            tip_deflection=defl, booms=allb, dissipated=dissipated,
                            thermal_source=next(iter(thermals.values())).source,
                            orbit_rate=out_rate if model is not None else None,
                            energy=dict(zip(ENERGY_TERMS, map(float, s.energy))),
                            missing_dofs=lay.missing_dofs, coupled_from_s=-t_c if model is not None else None)
