"""Array mechanisms over an orbit: thermal growth of booms and blankets -> drum and spreader-bar
stick-slip -> force and torque histories on the array's named load points.

Kinematics (paper, "Description of Original Solar-Array Mechanisms"; one wing):

- The two blankets of a wing roll off one drum (fwd and aft). A drum rotation θ pays out r θ of
  each. The blanket load path (blanket in series with the compensator springs, stiffness k_b)
  carries the tension change ΔT_b = k_b (u_b − r θ), u_b = (growth of blanket b's booms) −
  (growth of blanket b). The drum therefore sees J θ̈ = r Σ_b ΔT_b − friction, a 1-DOF
  stick-slip oscillator of stiffness 2 r² k_b driven by θ_d = Σ_b u_b / (2 r)
  (`jitterlab.loads.friction`). With the 1993 drum brake θ ≡ 0: no slips, and ΔT_b follows u_b
  through the (soft) bedsprings.
- The spreader bar of blanket b rides on compensator rails at its two boom tips. A length
  difference between those two booms (thermal strain, and the chord change of a bowed boom whose
  curvature changes with the gradient) is the drive x_d = (ΔL_inboard − ΔL_outboard)/2 of a
  slider (mass, tension spring, rail friction). Its spring force pushes the two tips in opposite
  directions along the booms (an in-plane couple). The 1993 bedsprings have no sliding parts.
- Thermal bending of each boom (`jitterlab.loads.thermoelastic`) gives the quasi-static
  consistent loads of its curvature, end moments ±EI κ at its tip and root
  (`thermal_load_columns`), and a tension change ΔT_b gives ΔT_b·e/L out of plane at the
  tips (e the offset of boom and blanket base, paper Fig. 2).

The drum and the compensators are simulated separately (their coupling through the blanket is
neglected: the drum is ≈100 times softer in its path than a rail slider is stiff).

Loads are named like the structure stage's points, ``"+V2/fwd/boom-inboard-tip:V3"`` (force
along V3 [N]) and ``"+V2/drum:rot_V2"`` (moment about V2 [N·m]). All of them are internal to the
vehicle: the consumer applies them with their reactions (see `jitterlab.loads.transition`).

Offers
------
BoomThermal                 per-boom curvature and axial strain histories over an orbit
boom_thermal_from_nodes     node temperatures (thermal stage layout) -> BoomThermal
paper_boom_thermal          the paper's quarter-sine gradient on a closed tube (no thermal stage)
lumped_temperature          one-node radiative temperature history under the orbit's sunlight
MechanismsResult            slip events, histories and loads of all mechanisms over one orbit
simulate_mechanisms         the orbit simulation for both wings
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from jitterlab.constants import STEFAN_BOLTZMANN
from jitterlab.errors import InputError
from jitterlab.loads.config import BOOMS, LoadsConfig, boom_names
from jitterlab.loads.friction import FrictionParams, simulate_stick_slip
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
        Total internal loads: the booms' thermal end moments (consistent curvature loads) +
        tension changes + compensator couples + drum friction torque.
    slip_events : list of dict
        ``{"mechanism", "t_s", "duration_s", "size", "size_unit", "load_step"}`` sorted by time.
    mechanism_histories : dict
        name -> dict of arrays (``x``: drum angle [rad] or slider position [m], ``drive``,
        ``force``) on `time`.
    tip_deflection : ndarray (8, nt, 2) [m]
        Quasi-static thermal tip deflection of each boom (s, p axes).
    booms : tuple of str
    dissipated : dict
        Energy dissipated by friction per mechanism over the orbit [J].
    thermal_source : str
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


def _events(res, name, unit, t_lo, t_hi, P):
    out = []
    for row in res.events:
        if t_lo <= row[0] < t_hi:
            out.append({"mechanism": name, "t_s": float(row[0] - t_lo), "duration_s": float(row[1] - row[0]),
                        "size": float(row[2]), "size_unit": unit, "load_step": float(row[4])})
    return out


def simulate_mechanisms(geom, thermals, cfgs) -> MechanismsResult:
    """Simulate drum and spreader-bar stick-slip of every wing over one orbit (after warm-up).

    Parameters
    ----------
    geom : jitterlab.orbit.OrbitGeometry
        Sunlight over the orbit (drives the blanket temperature).
    thermals : Mapping[str, BoomThermal]
        Per wing: its booms' curvature and axial strain over the orbit.
    cfgs : Mapping[str, LoadsConfig]
        Per wing: its loads problem (`jitterlab.loads.config.loads_problem`).

    Returns
    -------
    MechanismsResult
    """
    P = geom.period
    cfg0 = next(iter(cfgs.values()))
    nw = cfg0.warmup_orbits
    t0 = -nw * P
    # drive grid: 0.5 s is far finer than the thermal time constants (tens of s)
    td = np.arange(t0, P + 0.25, 0.5)
    tb = np.arange(0.0, P, 1.0)
    t_out = np.arange(0.0, P, cfg0.output_step)
    book = _LoadBook(len(t_out))
    events: list = []
    hist: dict = {}
    dissipated: dict = {}
    defls = []
    for w, cfg in cfgs.items():
        thermal = thermals[w]
        L = cfg.boom_length
        offset = cfg.tension_offset
        kap, eps = thermal.at(td)
        # blanket temperature (lumped plate facing the Sun)
        Tbl = lumped_temperature(tb, geom.visible_fraction(tb), cfg.blanket_absorptance * geom.solar_constant,
                                 cfg.blanket_emittance, cfg.blanket_heat_capacity, period=P)
        Tbl_d = np.interp(np.mod(td, P), np.concatenate([tb, [P]]), np.concatenate([Tbl, Tbl[:1]]))
        dL_blanket = cfg.blanket_expansion * cfg.boom_length * (Tbl_d - Tbl.mean())  # the blanket spans the boom
        idx = {b: i for i, b in enumerate(thermal.booms)}
        bow = 2.0 * cfg.bow_tip_deflection / L**2
        # boom length change: axial strain minus the chord shortening of its (bow + thermal) curvature
        dL = {}
        for b in thermal.booms:
            k_tot = kap[idx[b], :, 0] + (bow if b == cfg.bowed_boom else 0.0)
            short = chord_shortening(np.hypot(k_tot, kap[idx[b], :, 1]), L)
            dL[b] = eps[idx[b]] * L - (short - short.mean())
        comp = cfg.compensator
        drum = cfg.drum

        def run(name, drive, mass, k, fr: FrictionParams, zeta, cfg=cfg):
            res = simulate_stick_slip(td, drive, mass=mass, stiffness=k, friction=fr,
                                      damping=2 * zeta * math.sqrt(k * mass), model=cfg.friction_model,
                                      dt=cfg.friction_step, t_start=t0, t_end=P, output_step=cfg.output_step,
                                      x0=float(drive[0]))
            keep = res.time >= -1e-9
            x = np.interp(t_out, res.time[keep], res.x[keep])
            force = np.interp(t_out, res.time[keep], res.spring[keep])
            fric = np.interp(t_out, res.time[keep], res.friction[keep])
            dissipated[name] = float(res.dissipated)
            return res, x, force, fric

        # thermal bending of the booms (quasi-static): the consistent loads of their curvature
        th_names, th_loads = thermal_load_columns(thermal, cfg, t_out)
        for name, col in zip(th_names, th_loads.T):
            book.add_dof(name, col)
        defls.append(tip_deflection(thermal.at(t_out)[0], L))   # (nb, nt, 2)
        ell, width, n = wing_frame(cfg)
        u = {}
        for bl in cfg.blankets:
            u[bl] = 0.5 * (dL[f"{w}/{bl}/inboard"] + dL[f"{w}/{bl}/outboard"]) - dL_blanket
        nb = len(cfg.blankets)
        # ---- drum
        r = drum.radius
        k_path = comp.bedspring_stiffness if comp.kind == "bedsprings" else drum.blanket_stiffness
        theta_d = sum(u[bl] for bl in cfg.blankets) / (nb * r)
        if drum.brake:
            tension = {bl: k_path * np.interp(t_out, td, u[bl]) for bl in cfg.blankets}
            hist[f"{w}/drum"] = {"x": np.zeros_like(t_out), "drive": np.interp(t_out, td, theta_d),
                                 "force": np.zeros_like(t_out)}
        else:
            fr = FrictionParams(static=drum.static_torque, kinetic=drum.kinetic_torque,
                                stribeck_velocity=drum.stribeck_velocity, stribeck_exponent=1.0)
            res, theta, torque, fric = run(f"{w}/drum", theta_d, drum.inertia, nb * r * r * k_path, fr,
                                           drum.damping_ratio)
            events += _events(res, f"{w}/drum", "rad", 0.0, P, P)
            tension = {bl: k_path * (np.interp(t_out, td, u[bl]) - r * theta) for bl in cfg.blankets}
            hist[f"{w}/drum"] = {"x": theta, "drive": np.interp(t_out, td, theta_d), "force": torque}
            # the bearing friction reacts on the spar, about the drum axis (the wing's drive axis,
            # outward), so two opposite wings' drums turn in mirror image
            book.add_moment(f"{w}/drum", width, -fric)
        for bl in cfg.blankets:
            a = blanket_direction(cfg, bl)
            dT = tension[bl] - tension[bl].mean()
            # tension change: pulls both tips toward the drum and the drum toward the blanket
            sgn_n = 1.0 if boom_case(f"{w}/{bl}/inboard", cfg) == "seams_toward" else -1.0
            for bm in BOOMS:
                pt = f"{w}/{bl}/boom-{bm}-tip"
                book.add(pt, -a, 0.5 * dT)
                # offset of boom and blanket base: one blanket pulled toward the Sun, one away (paper)
                book.add(pt, sgn_n * n, 0.5 * dT * offset / L)
            # (the pull on the drum is reacted by the stiff spar; the structure has no drum force DOF)
            # ---- compensator
            x_d = 0.5 * (dL[f"{w}/{bl}/inboard"] - dL[f"{w}/{bl}/outboard"])
            name = f"{w}/{bl}/compensator"
            if comp.kind == "bedsprings":
                force = comp.bedspring_stiffness * np.interp(t_out, td, x_d - x_d.mean())
                hist[name] = {"x": np.zeros_like(t_out), "drive": np.interp(t_out, td, x_d), "force": force}
            else:
                fr = FrictionParams(static=comp.static_force, kinetic=comp.kinetic_force,
                                    stribeck_velocity=comp.stribeck_velocity, stribeck_exponent=1.0)
                res, x, force, _ = run(name, x_d, comp.slider_mass, comp.spring_stiffness, fr, comp.damping_ratio)
                events += _events(res, name, "m", 0.0, P, P)
                force = force - force.mean()
                hist[name] = {"x": x, "drive": np.interp(t_out, td, x_d), "force": force}
            book.add(f"{w}/{bl}/boom-inboard-tip", a, force)
            book.add(f"{w}/{bl}/boom-outboard-tip", -a, force)
    names, loads = book.finish()
    events.sort(key=lambda e: e["t_s"])
    allb = tuple(b for w in cfgs for b in thermals[w].booms)
    return MechanismsResult(time=t_out, load_dofs=names, loads=loads, slip_events=events, mechanism_histories=hist,
                            tip_deflection=np.concatenate(defls), booms=allb, dissipated=dissipated,
                            thermal_source=next(iter(thermals.values())).source)
