"""The thermal stage: a thermal network solver and the BI-STEM boom cross-section (with shield).

The paper's "Thermal Analysis of Solar-Array Booms" as software: the gradient across the boom
is what bends it at every terminator crossing.

Offers
------
run_stage(scenario, upstream) -> ThermalResult     the chain's entry point
simulate_case(cfg, geom, case) -> CaseResult       one boom configuration, periodic orbit
ThermalResult, CaseResult                           results (frozen)
output_times(geom, solver)                         the output time grid
network      ThermalNetwork, build_network, integrate (Crank–Nicolson + Newton), integrate_ivp,
             steady_state, periodic_state
bistem       build_boom, BoomModel, BoomLoads, thin_tube, visible_fraction
viewfactors  crossed strings, gray exchange
materials    NIST 304 stainless k(T), c_p(T)
metrics      gradient, rise time, rate, quarter-sine fit
config       ThermalConfig (the ``[thermal]`` table)

Dataset contract (``ThermalResult.dataset``, used by the loads stage)
--------------------------------------------------------------------
- ``temperature`` (case, time, node) [K]: every cross-section node (sleeves and, with the
  shield, the shield); the deep-space boundary node is not included.
- ``gradient`` (case, time) [K]: hottest − coolest *boom* (sleeve) node.
- ``case``: the simulated boom configurations (``"seams_away"``, ``"seams_toward"``).
- ``time`` [s]: the orbit clock of `jitterlab.orbit` (t = 0 at orbital noon), one full orbit
  [0, P] of the converged periodic state; 10 s spacing, 0.5 s around the terminators.
- node coordinates: ``sleeve`` (node) "outer" / "inner" / "shield"; ``phi`` (case, node) [rad]
  node-centre angle from the Sun direction, positive counter-clockwise looking along the boom
  axis (it depends on the case because the seams turn); ``arc`` (node) [rad] node arc width;
  ``radius`` (node) [m] mid-wall radius; ``thickness`` (node) [m]; ``index_from_seam`` (node).
- attrs: ``sun_entry_s`` (end of the penumbra at sun entry), ``first_light_s`` (its start),
  ``sunset_start_s`` (penumbra start before eclipse), ``period_s``, ``boom_axis_B``,
  ``worst_case``.

A node's wall area per metre of boom is ``radius · arc`` and its material area
``radius · arc · thickness``, so the thermal moment is ∫ E α_T T y dA ≈ Σ E α_T T_i y_i A_i with
``y_i = radius_i · sin/cos(phi_i)`` in the cross-section frame of the docstring of `bistem`.
"""

from __future__ import annotations

import dataclasses
import math

from typing import TYPE_CHECKING

import numpy as np

from jitterlab.display import StageResult
from jitterlab.thermal.config import SolverConfig, ThermalConfig
from jitterlab.thermal.metrics import cross_section_gradient, gradient_rate, sun_entry_metrics

if TYPE_CHECKING:  # imported where used: reading the [thermal] table must not compile kernels
    import xarray as xr

    from jitterlab.thermal.bistem import BoomModel
    from jitterlab.thermal.network import TransientResult

__all__ = ["run_stage", "simulate_case", "simulate_config", "ThermalResult", "CaseResult", "output_times", "ThermalConfig"]


def output_times(geom, solver: SolverConfig) -> np.ndarray:
    """Output grid over one orbit [0, P] [s]: `solver.output_dt`, refined to `output_dt_fine`
    from 20 s before each penumbra to `solver.fine_window` after sun entry (60 s after the
    sunset penumbra).

    Examples
    --------
    >>> from jitterlab.orbit import OrbitConfig, orbit_geometry
    >>> g = orbit_geometry(OrbitConfig(beta=0.0))
    >>> t = output_times(g, SolverConfig())
    >>> float(t[0]), round(float(t[-1]), 3) == round(g.period, 3), float(np.diff(t).min()) <= 0.5
    (0.0, True, True)
    """
    P = geom.period
    n = max(1, int(math.ceil(P / solver.output_dt)))
    pieces = [np.linspace(0.0, P, n + 1)]
    e = geom.eclipse
    if e.penumbra > 0 and np.isfinite(e.penumbra_start):
        spans = [(e.penumbra_start - 20.0, (e.umbra_start if np.isfinite(e.umbra_start) else 0.5 * P) + 60.0),
                 ((e.umbra_end if np.isfinite(e.umbra_end) else 0.5 * P) - 20.0, e.penumbra_end + solver.fine_window)]
        for a, b in spans:
            a, b = max(0.0, a), min(P, b)
            if b > a:
                m = max(1, int(math.ceil((b - a) / solver.output_dt_fine)))
                pieces.append(np.linspace(a, b, m + 1))
    t = np.unique(np.concatenate(pieces))
    keep = np.concatenate([[True], np.diff(t) > 1e-6])
    return t[keep]


def _windows(geom, solver: SolverConfig):
    e = geom.eclipse
    if not e.penumbra > 0 or not np.isfinite(e.penumbra_start):
        return []
    cap = e.penumbra / solver.penumbra_steps
    if np.isfinite(e.umbra_start):
        ramps = [(e.penumbra_start, e.umbra_start), (e.umbra_end, e.penumbra_end)]
    else:
        ramps = [(e.penumbra_start, e.penumbra_end)]
    wins = [(a - 1.0, b + 1.0, cap) for a, b in ramps]
    wins.append((ramps[-1][1] + 1.0, ramps[-1][1] + solver.fine_window, solver.dt_after_sun_entry))
    return wins


@dataclasses.dataclass(frozen=True, eq=False)
class CaseResult:
    """One boom configuration over the converged periodic orbit.

    Attributes
    ----------
    model : BoomModel
    transient : TransientResult
        The accepted Crank–Nicolson steps of the last (periodic) orbit.
    n_orbits : int
        Orbits integrated to reach the periodic state.
    t : ndarray (m,) [s]
        Output times (see `output_times`).
    T : ndarray (m, k) [K]
        Cross-section temperatures at `t` (no space node).
    gradient : ndarray (m,) [K]
    metrics : dict
        `sun_entry_metrics` plus orbit-wide ``max_gradient_K`` and ``max_gradient_rate_K_per_s``.
    """

    model: BoomModel
    transient: TransientResult
    n_orbits: int
    t: np.ndarray
    T: np.ndarray
    gradient: np.ndarray
    metrics: dict


def simulate_case(cfg: ThermalConfig, geom, case: str) -> CaseResult:
    """Build one case, start from the steady state of the orbit-mean loads, iterate orbits to the
    periodic state, sample the last orbit on `output_times` and compute the metrics.

    Parameters
    ----------
    cfg : ThermalConfig
    geom : jitterlab.orbit.OrbitGeometry
    case : {"seams_away", "seams_toward"}

    Returns
    -------
    CaseResult

    Examples
    --------
    >>> from jitterlab.orbit import OrbitConfig, orbit_geometry
    >>> r = simulate_case(ThermalConfig(), orbit_geometry(OrbitConfig(beta=0.0)), "seams_away")
    >>> r.T.shape[1], r.transient.energy_error < 1e-9
    (22, True)
    """
    from jitterlab.thermal.bistem import build_boom
    from jitterlab.thermal.network import integrate_ivp, periodic_state, steady_state

    model = build_boom(cfg, geom, case)
    net = model.network
    s = cfg.solver
    P = geom.period
    # start from the steady state of the orbit-mean loads: close to the periodic state even for
    # the slow shielded boom, so that few orbits are needed
    t_mean = np.linspace(0.0, P, 720, endpoint=False)
    T0 = steady_state(net, np.mean([model.loads(x) for x in t_mean], axis=0))
    bps = model.loads.breakpoints(0.0, P)
    if s.method == "bdf":
        res, k = periodic_state(net, model.loads, P, T0, tol=s.periodic_tol, max_periods=s.max_orbits,
                                integrator=integrate_ivp, method="BDF", rtol=s.ivp_rtol, atol=s.atol,
                                max_step=min(s.dt_max, s.dt_after_sun_entry * 10), breakpoints=bps)
    else:
        res, k = periodic_state(net, model.loads, P, T0, tol=s.periodic_tol, max_periods=s.max_orbits,
                                theta=s.theta, atol=s.atol, dt_max=s.dt_max, dt_min=s.dt_min,
                                breakpoints=bps, windows=_windows(geom, s))
    t = output_times(geom, s)
    T = res.sample(t)[:, : model.n_nodes]
    g = cross_section_gradient(T[:, model.boom])
    e = geom.eclipse
    t_light = e.umbra_end if np.isfinite(e.umbra_end) else (e.penumbra_start + e.penumbra if np.isfinite(e.penumbra_start) else 0.0)
    met = sun_entry_metrics(t, g, t_light)
    rate = gradient_rate(t, g)
    k_max = int(np.argmax(g))
    Tb = T[k_max, model.boom]
    ids = np.flatnonzero(model.boom)
    hot, cold = int(ids[np.argmax(Tb)]), int(ids[np.argmin(Tb)])
    met.update(hottest_node_at_max={"sleeve": str(model.sleeve[hot]), "phi_deg": round(math.degrees(model.phi[hot]), 6),
                                    "temperature_K": float(T[k_max, hot])},
               coolest_node_at_max={"sleeve": str(model.sleeve[cold]), "phi_deg": round(math.degrees(model.phi[cold]), 6),
                                    "temperature_K": float(T[k_max, cold])})
    met.update(max_gradient_K=float(g[k_max]), max_gradient_time_s=float(t[k_max]),
               max_gradient_rate_K_per_s=float(np.max(np.abs(rate))),
               min_temperature_K=float(T[:, model.boom].min()), max_temperature_K=float(T[:, model.boom].max()),
               n_orbits=k, n_steps=res.n_steps, integrator=res.method, n_rejected=res.n_rejected, energy_error=res.energy_error)
    return CaseResult(model=model, transient=res, n_orbits=k, t=t, T=T, gradient=g, metrics=met)


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class ThermalResult(StageResult):
    """Result of the thermal stage.

    Attributes
    ----------
    summary : dict
        The ``thermal`` part of ``summary.json``; DESIGN keys ``max_gradient_K``,
        ``gradient_rise_time_s``, ``max_gradient_rate_K_per_s`` for `worst_case`, plus
        ``cases{NAME: {...}}`` and more.
    dataset : xarray.Dataset
        See the module docstring ("Dataset contract").
    cases : dict
        Case name -> `CaseResult`.
    """

    summary: dict
    dataset: xr.Dataset
    cases: dict
    by_appendage: dict = dataclasses.field(default_factory=dict)
    config: ThermalConfig | None = None


def _case_summary(m: dict) -> dict:
    return {
        "max_gradient_K": m["max_gradient_K"],
        "gradient_rise_time_s": m["rise_time_s"],
        "max_gradient_rate_K_per_s": m["max_gradient_rate_K_per_s"],
        "max_gradient_time_s": m["max_gradient_time_s"],
        "peak_after_sun_entry_K": m["peak_K"],
        "peak_time_after_first_light_s": m["peak_time_after_light_s"],
        "gradient_30s_after_first_light_K": m["gradient_30s_after_light_K"],
        "gradient_at_first_light_K": m["base_K"],
        "t10_after_first_light_s": m["t10_after_light_s"],
        "t90_after_first_light_s": m["t90_after_light_s"],
        "quarter_sine_buildup_s": m["quarter_sine_buildup_s"],
        "quarter_sine_rms_fraction": m["quarter_sine_rms_fraction"],
        "hottest_node_at_max": m["hottest_node_at_max"],
        "coolest_node_at_max": m["coolest_node_at_max"],
        "min_temperature_K": m["min_temperature_K"],
        "max_temperature_K": m["max_temperature_K"],
        "orbits_to_periodic": m["n_orbits"],
        "integrator": m["integrator"],
        "steps_per_orbit": m["n_steps"],
        "energy_balance_error": m["energy_error"],
    }


def run_stage(scenario, upstream: dict | None = None) -> ThermalResult:
    """Run the thermal stage for a scenario: every case of ``[thermal] cases`` over one orbit.

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
        Needs ``[orbit]`` and ``[thermal]``.
    upstream : dict, optional
        Earlier stage results; ``upstream["orbit"].geometry`` is used when present.

    Returns
    -------
    ThermalResult

    Examples
    --------
    >>> from jitterlab.config import load_scenario
    >>> r = run_stage(load_scenario("hst-1990"), {})
    >>> sorted(r.dataset["temperature"].dims)
    ['case', 'node', 'time']
    >>> r.summary["max_gradient_K"] > 0
    True
    """
    from jitterlab.orbit import scenario_orbit_geometry
    from jitterlab.spacecraft import wings
    from jitterlab.thermal.config import thermal_problem

    import xarray as xr

    upstream = upstream or {}
    orb = upstream.get("orbit")
    geom = getattr(orb, "geometry", None) or scenario_orbit_geometry(scenario)
    names = list(wings(scenario.require("spacecraft")))
    if not names:
        from jitterlab.errors import InputError

        raise InputError(f"{scenario.source}: [thermal] needs a BI-STEM boom: the spacecraft has no "
                         "appendage of kind 'bistem_wing'")
    solved: dict = {}
    by_app: dict = {}
    for name in names:
        cfg = thermal_problem(scenario, name)
        key = repr(cfg)
        if key not in solved:
            solved[key] = simulate_config(cfg, geom)
        by_app[name] = solved[key]
    first = by_app[names[0]]
    summary = dict(first.summary)
    summary["appendages"] = {n: {k: r.summary[k] for k in ("max_gradient_K", "gradient_rise_time_s",
                                                             "max_gradient_rate_K_per_s")}
                             for n, r in by_app.items()}
    return dataclasses.replace(first, summary=summary, by_appendage=by_app)


def simulate_config(cfg: ThermalConfig, geom) -> ThermalResult:
    """Every case of one boom's thermal problem over one orbit (`ThermalResult` without
    ``by_appendage``).

    Parameters
    ----------
    cfg : ThermalConfig
        One boom's problem (`jitterlab.thermal.config.thermal_problem`).
    geom : jitterlab.orbit.OrbitGeometry

    Returns
    -------
    ThermalResult

    Examples
    --------
    >>> from jitterlab.orbit import OrbitConfig, orbit_geometry
    >>> r = simulate_config(ThermalConfig(cases=("seams_away",)), orbit_geometry(OrbitConfig(beta=0.0)))
    >>> list(r.summary["cases"]), r.summary["max_gradient_K"] > 0
    (['seams_away'], True)
    """
    import xarray as xr

    cases = {c: simulate_case(cfg, geom, c) for c in cfg.cases}
    first = cases[cfg.cases[0]]
    m0 = first.model
    t = first.t
    e = geom.eclipse
    coords = {
        "case": ("case", list(cfg.cases)),
        "time": ("time", t, {"units": "s", "long_name": "time from orbital noon"}),
        "node": ("node", np.arange(m0.n_nodes)),
        "sleeve": ("node", m0.sleeve.astype(str)),
        "phi": (("case", "node"), np.vstack([cases[c].model.phi for c in cfg.cases]),
                {"units": "rad", "long_name": "node-centre angle from the Sun direction, CCW looking along the boom axis"}),
        "arc": ("node", m0.arc, {"units": "rad", "long_name": "node arc width"}),
        "radius": ("node", m0.radius, {"units": "m", "long_name": "mid-wall radius"}),
        "thickness": ("node", m0.thickness, {"units": "m", "long_name": "wall thickness"}),
        "index_from_seam": ("node", m0.index_from_seam),
    }
    ds = xr.Dataset(
        {
            "temperature": (("case", "time", "node"), np.stack([cases[c].T for c in cfg.cases]),
                            {"units": "K", "long_name": "boom cross-section temperature"}),
            "gradient": (("case", "time"), np.stack([cases[c].gradient for c in cfg.cases]),
                         {"units": "K", "long_name": "hottest minus coolest boom node"}),
        },
        coords=coords,
        attrs={
            "sun_entry_s": float(e.penumbra_end),
            "first_light_s": float(e.umbra_end),
            "sunset_start_s": float(e.penumbra_start),
            "period_s": float(geom.period),
            "boom_axis_B": list(cfg.boom_axis),
            "worst_case": cfg.worst_case,
            "shield": int(cfg.shield.enabled),
        },
    )
    worst = _case_summary(cases[cfg.worst_case].metrics)
    summary = dict(worst)
    summary.update({
        "case": cfg.worst_case,
        "shield": bool(cfg.shield.enabled),
        "shield_end_view_factors": ({k: m0.shield_openings[k] for k in ("f_boom", "f_shield")}
                                    if m0.shield_openings is not None else None),
        "nodes_per_sleeve": cfg.nodes_per_sleeve,
        "sun_entry_s": float(e.penumbra_end),
        "cases": {c: _case_summary(cases[c].metrics) for c in cfg.cases},
    })
    return ThermalResult(summary=summary, dataset=ds, cases=cases, config=cfg)
