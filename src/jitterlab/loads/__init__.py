"""The loads stage: thermoelastic boom loads, drum and spreader-bar stick-slip, and the open-loop
transition response (the paper's "Mechanisms of the Solar-Array Disturbances" and "Analytical
Modeling of Transitional Disturbances" as software).

Offers
------
run_stage(scenario, upstream) -> LoadsResult   the chain's entry point (``jitterlab loads``)
LoadsResult                                    summary (the ``loads --json`` document) + dataset
thermoelastic   section_properties, thermal_bending, tip_deflection, tip_slope,
                equivalent_tip_force, element_thermal_loads, thermal_load_columns, cosine_section
friction        FrictionParams, simulate_stick_slip (Karnopp / LuGre, numba),
                belt_stick_slip_analytic, stribeck_curve
mechanisms      BoomThermal, boom_thermal_from_nodes, paper_boom_thermal, lumped_temperature,
                thermal_loads, mechanism_drives, simulate_mechanisms (both wings over one orbit)
coupled         the mechanisms integrated with the modal structure: build_coupled,
                wing_mechanisms, coupled_from_scenario, advance (the compiled step)
transition      quarter_sine_loads, thermal_transition_loads, transition_response,
                dominant_frequency, beat_period, mode_split_beat_period
config          LoadsConfig (the ``[loads]`` table), DrumConfig, CompensatorConfig

Dataset (``LoadsResult.dataset``)
---------------------------------
- ``force`` (time, load_dof) [N or N·m, see ``load_unit``]: the open-loop mechanism loads:
  the loads the mechanisms put on the structure stage's named points in the coupled open-loop
  run (blanket tension increments at the spreader-bar ends and the drum, rail spring and
  friction forces, drum bearing torque; means over each ``output_step`` centred on its time),
  plus the booms' thermal end moments (consistent curvature loads at their tips and roots),
  over one orbit from orbital noon. The control and chain stages fly these in their closed
  loop (all are internal loads that carry their reactions: zero their rigid-body
  generalised force).
- ``tip_deflection`` (boom, time, section_axis) [m]: quasi-static thermal tip deflection.
- ``curvature`` (boom, time, section_axis) [1/m]: the booms' thermal curvature behind the end
  moments of ``force`` (consistent element loads via `element_thermal_loads`; section axes s
  toward the Sun = the array normal, p = s × the wing's length axis).
- ``mechanism_x`` (mechanism, time): drum angle [rad] / slider position [m].
  Absent, as ``orbit_rate`` is, with ``[loads] simulate_orbit = false`` (``force`` then holds
  the thermal end moments alone).
- ``transition_rate`` (transition_time, axis) [rad/s]: c.g. rates after sun entry for the
  quarter-sine tip forces; ``transition_thermal_rate`` for the physics-derived ones.
- ``orbit_rate`` (time, axis) [rad/s]: open-loop c.g. rates of the coupled mechanisms +
  structure integration (means over each ``output_step``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from jitterlab.display import StageResult
from jitterlab.errors import InputError
from jitterlab.loads.config import LoadsConfig

if TYPE_CHECKING:  # imported where used: reading the [loads] table must not compile kernels
    import xarray as xr

    from jitterlab.loads.mechanisms import BoomThermal, MechanismsResult

__all__ = ["run_stage", "LoadsResult", "LoadsConfig", "boom_thermal_from_dataset", "coupled_model"]


@dataclasses.dataclass(frozen=True, repr=False)
class LoadsResult(StageResult):
    """Result of the loads stage.

    Attributes
    ----------
    summary : dict
        The ``loads --json`` document: ``max_tip_deflection_m``, ``slip_events`` (per orbit),
        ``transition{peak_rate_arcsec_s{V1,V2,V3}, dominant_frequency_hz{V1,V2,V3},
        beat_period_s}`` and more (see `run_stage`).
    dataset : xarray.Dataset
        See the module docstring.
    mechanisms : MechanismsResult
        With ``[loads] simulate_orbit = false``: the thermal loads alone (`thermal_orbit`).
    thermal : BoomThermal
    transition, transition_thermal, orbit_response : TransitionResult or None
        None when no structural model is available.
    config : LoadsConfig
        The first wing's loads problem.
    configs : dict
        Wing name -> its `LoadsConfig` (derived from ``[spacecraft]`` by `loads_problem`).
    """

    summary: dict
    dataset: xr.Dataset
    mechanisms: MechanismsResult
    thermal: BoomThermal
    transition: Any = None
    transition_thermal: Any = None
    orbit_response: Any = None
    config: Any = None
    configs: Any = None


def boom_thermal_from_dataset(ds: xr.Dataset, cfg: LoadsConfig) -> BoomThermal:
    """`BoomThermal` from the thermal stage's Dataset (``temperature(case, time, node)`` with the
    node coordinates ``sleeve``, ``phi(case, node)``, ``arc``, ``radius``, ``thickness``; shield
    nodes carry no load and are dropped)."""
    from jitterlab.loads.mechanisms import boom_case, boom_thermal_from_nodes

    try:
        T = ds["temperature"]
        sleeve = np.asarray(ds["sleeve"].values).astype(str)
        keep = sleeve != "shield"
        time = np.asarray(ds["time"].values, dtype=float)
        period = float(ds.attrs.get("period_s", time[-1] - time[0]))
        arc = np.asarray(ds["arc"].values, dtype=float)[keep]
        radius = np.asarray(ds["radius"].values, dtype=float)[keep]
        thick = np.asarray(ds["thickness"].values, dtype=float)[keep]
        cases = [str(c) for c in ds["case"].values]
    except KeyError as exc:
        raise InputError(f"thermal dataset: missing {exc.args[0]!r} (expected the thermal stage's layout)") from None
    if time[-1] - time[0] >= period - 1e-6:
        sel = time < time[0] + period - 1e-6
    else:
        sel = np.ones_like(time, dtype=bool)
    phis = np.asarray(ds["phi"].values, dtype=float)
    out = {}
    # per case, its own phi (the seams turn with the case)
    results = []
    for ci, c in enumerate(cases):
        phi = (phis[ci] if phis.ndim == 2 else phis)[keep]
        temps = {c: np.asarray(T.sel(case=c).values, dtype=float)[sel][:, keep]}
        out[c] = (phi, temps)
    needed = {"seams_away", "seams_toward"}
    if not needed <= set(cases):
        missing = ", ".join(sorted(needed - set(cases)))
        raise InputError(f"thermal dataset: loads need both boom cases, missing {missing} "
                         "(set [thermal] cases = ['seams_away', 'seams_toward'])")
    for c in ("seams_away", "seams_toward"):
        phi, temps = out[c]
        # every boom from this case's temperatures; the booms of the other case are swapped below
        results.append(boom_thermal_from_nodes(time[sel], period, {"seams_away": temps[c], "seams_toward": temps[c]},
                                               phi, arc, radius, thick, cfg))
    away, toward = results
    pick = np.array([boom_case(b, cfg) == "seams_away" for b in away.booms])
    return dataclasses.replace(
        away,
        curvature=np.where(pick[:, None, None], away.curvature, toward.curvature),
        axial_strain=np.where(pick[:, None], away.axial_strain, toward.axial_strain),
        gradient=np.where(pick[:, None], away.gradient, toward.gradient),
    )


def coupled_model(scenario, upstream=None):
    """The structure stage's coupled free-free `ModalModel` (from ``upstream`` when it ran), or
    None if that stage is not available in this version."""
    st = (upstream or {}).get("structure")
    if getattr(st, "model", None) is not None:
        return st.model
    try:
        from jitterlab.structure import coupled_modal_model
    except ImportError:
        return None
    return coupled_modal_model(scenario)


def _thermal(scenario, upstream, geom, cfgs):
    """Per wing: its booms' `BoomThermal` (thermal stage, else the paper's quarter sine)."""
    import xarray as xr

    from jitterlab.loads.mechanisms import paper_boom_thermal

    th = upstream.get("thermal")
    if th is None and scenario.thermal is not None:
        try:
            from jitterlab.thermal import run_stage as thermal_stage
        except ImportError:
            thermal_stage = None
        if thermal_stage is not None:
            th = thermal_stage(scenario, upstream)
    by_app = getattr(th, "by_appendage", None)
    if th is not None and not by_app and len(cfgs) > 1:
        # a thermal result without its per-wing parts (read back from the stage cache): its one
        # dataset serves every wing only if every wing has the same thermal problem
        from jitterlab.thermal.config import thermal_problem

        if len({repr(thermal_problem(scenario, w)) for w in cfgs}) > 1:
            from jitterlab.thermal import run_stage as thermal_stage

            th = thermal_stage(scenario, upstream)
            by_app = th.by_appendage
    out = {}
    for w, cfg in cfgs.items():
        res = (by_app or {}).get(w, th)
        ds = getattr(res, "dataset", None)
        out[w] = boom_thermal_from_dataset(ds, cfg) if isinstance(ds, xr.Dataset) else paper_boom_thermal(geom, cfg)
    return out


def scenario_wings(scenario, upstream=None):
    """(orbit geometry, per-wing `BoomThermal`, per-wing `LoadsConfig`) of a scenario's BI-STEM
    wings: what the mechanisms of every wing are built from (``upstream``: the orbit and thermal
    stages' results where they ran)."""
    from jitterlab.loads.config import loads_problem
    from jitterlab.orbit import scenario_orbit_geometry
    from jitterlab.spacecraft import wings

    upstream = upstream or {}
    geom = getattr(upstream.get("orbit"), "geometry", None) or scenario_orbit_geometry(scenario)
    names = list(wings(scenario.require("spacecraft")))
    if not names:
        raise InputError(f"{scenario.source}: [loads] needs a BI-STEM wing: the spacecraft has no appendage of "
                         "kind 'bistem_wing'")
    cfgs = {w: loads_problem(scenario, w) for w in names}
    return geom, _thermal(scenario, upstream, geom, cfgs), cfgs


def _orbit_rate_result(t, rate, unmapped=()):
    """A `TransitionResult` of the coupled run's c.g. rates: peaks and dominant frequencies, no
    beat period."""
    from jitterlab.constants import ARCSEC
    from jitterlab.loads.transition import AXES, TransitionResult, dominant_frequency

    rate = np.asarray(rate, dtype=float)
    peaks = {ax: float(np.max(np.abs(rate[:, i])) / ARCSEC) for i, ax in enumerate(AXES)}
    dom = {ax: dominant_frequency(t, rate[:, i]) if np.any(rate[:, i] != 0) else float("nan")
           for i, ax in enumerate(AXES)}
    return TransitionResult(time=np.asarray(t, dtype=float), rate=rate, peak_rate_arcsec_s=peaks,
                            dominant_frequency_hz=dom, beat_period_s=float("nan"), unmapped_load_dofs=tuple(unmapped))


def _events_summary(events, limit=200):
    return [{k: (round(v, 9) if isinstance(v, float) else v) for k, v in e.items()} for e in events[:limit]]


def run_stage(scenario, upstream: dict | None = None) -> LoadsResult:
    """Run the loads stage for a scenario.

    Needs ``[orbit]`` and ``[loads]``; uses the thermal stage (``upstream["thermal"]`` or run
    here when the scenario has ``[thermal]``; else the paper's quarter-sine gradient) and the
    structure stage's coupled model (when available) for the open-loop responses.

    Returns
    -------
    LoadsResult
        ``summary`` keys: ``max_tip_deflection_m``; ``slip_events`` (count per orbit);
        ``slip_events_by_mechanism``; ``slips`` (the events, up to 200: mechanism, t_s from
        orbital noon, duration_s, size [rad or m], load_step [N·m or N]);
        ``equivalent_tip_force_N`` (seams away, the quarter-sine amplitude);
        ``transition_gradient_K`` (the gradient behind it: the paper's, or the thermal stage's);
        ``transition`` (quarter-sine tip forces, DESIGN keys); ``transition_thermal`` (the
        physics-derived loads); ``orbit_response`` (all orbit loads); ``mode_split`` (1/Δf of
        the two modes dominating V2); ``thermal_source``; ``friction_model``;
        ``dissipated_J`` (the slip keys, ``orbit_response`` and ``dissipated_J`` are None with
        ``[loads] simulate_orbit = false``); ``boom_bending_stiffness_N_m2`` (per wing, the EI its thermal loads use:
        the FE beam's, out-of-plane and in-plane); ``notes``.

    Examples
    --------
    The 1993 mechanisms (drum brake, bedsprings) without the [thermal] and [structure] tables
    (no thermal stage: the paper's gradient; no structure: no transition response):

    >>> from jitterlab.config import load_scenario, scenario_from_raw
    >>> sc = load_scenario("hst-1993", {"loads.transition_gradient_source": "config"})
    >>> raw = {k: v for k, v in sc.raw.items() if k not in ("thermal", "structure")}
    >>> r = run_stage(scenario_from_raw(raw, "example"), {})
    >>> r.summary["slip_events"], r.summary["transition"], round(r.summary["max_tip_deflection_m"], 3)
    (0, None, 0.372)
    """
    from jitterlab.loads.transition import (
        mode_split_beat_period,
        quarter_sine_loads,
        thermal_transition_loads,
        transition_response,
    )

    from jitterlab.loads.transition import merge_columns
    from jitterlab.loads.mechanisms import boom_case, concat_boom_thermal, section_EI, simulate_mechanisms, thermal_orbit

    upstream = upstream or {}
    st = scenario.require("loads")
    geom, thermals, cfgs = scenario_wings(scenario, upstream)
    model = (coupled_model(scenario, upstream)
             if upstream.get("structure") is not None or scenario.structure is not None else None)
    # the mechanisms and the structure in one integration (jitterlab.loads.coupled)
    orbit = st.simulate_orbit
    mech = simulate_mechanisms(geom, thermals, cfgs, model) if orbit else thermal_orbit(geom, thermals, cfgs)
    thermal = concat_boom_thermal(thermals.values())
    notes = []
    if thermal.source != "thermal stage":
        notes.append("no thermal stage: boom gradients follow the paper's quarter-sine assumption")
    if not orbit:
        notes.append("[loads] simulate_orbit = false: the mechanisms are not simulated (no slips, mechanism "
                     "histories or orbit response); the orbit loads are the booms' thermal end moments alone")
    by_mech: dict = {}
    for e in mech.slip_events:
        by_mech[e["mechanism"]] = by_mech.get(e["mechanism"], 0) + 1
    t_tr = np.arange(0.0, st.transition_duration + 0.5 * st.transition_step, st.transition_step)
    quarter, physical = [], []
    t_entry = float(np.mod(geom.eclipse.penumbra_end, geom.period)) if math.isfinite(geom.eclipse.penumbra_end) else 0.0
    g_used = st.transition_gradient
    for w, cfg in cfgs.items():
        th_w = thermals[w]
        cfg_q = cfg
        if st.transition_gradient_source == "thermal":
            if th_w.source != "thermal stage":
                raise InputError("[loads] transition_gradient_source = 'thermal' needs a [thermal] table")
            away = [i for i, b in enumerate(th_w.booms) if boom_case(b, cfg) == "seams_away"]
            toward = [i for i, b in enumerate(th_w.booms) if boom_case(b, cfg) != "seams_away"]
            g_away = float(np.max(th_w.gradient[away]))
            g_toward = float(np.max(th_w.gradient[toward])) if toward else 0.0
            cfg_q = dataclasses.replace(cfg, transition_gradient=g_away,
                                        seams_toward_ratio=min(1.0, g_toward / g_away) if g_away > 0 else 0.0)
            g_used = g_away
        quarter.append(quarter_sine_loads(t_tr, cfg_q))
        physical.append(thermal_transition_loads(t_tr, th_w, t_entry - 20.0, cfg))
    names_q, F_q = merge_columns(quarter)
    F0 = float(np.max(np.abs(F_q))) if F_q.size else 0.0
    tr = trt = orr = None
    mode_split = None
    if model is None:
        notes.append("no structural model (structure stage or [structure] table missing): no transition response")
    else:
        tr = transition_response(model, t_tr, names_q, F_q)
        names_t, F_t = merge_columns(physical)
        trt = transition_response(model, t_tr, names_t, F_t)
        # the coupled integration's c.g. rates; over a whole orbit of slips an envelope period
        # means nothing: no beat estimate there
        orr = _orbit_rate_result(mech.time, mech.orbit_rate, mech.missing_dofs) if orbit else None
        if mech.missing_dofs:
            notes.append("the structural model lacks the mechanism load DOFs "
                         f"{', '.join(mech.missing_dofs[:4])}: taken as not moving")
        mode_split = mode_split_beat_period(model, "V2")
    cfg_q = dataclasses.replace(next(iter(cfgs.values())), transition_gradient=g_used)
    cfg = next(iter(cfgs.values()))
    summary = {
        "max_tip_deflection_m": mech.max_tip_deflection,
        "slip_events": len(mech.slip_events) if orbit else None,
        "slip_events_by_mechanism": by_mech if orbit else None,
        "slips": _events_summary(mech.slip_events) if orbit else None,
        "equivalent_tip_force_N": F0,
        "transition_gradient_K": cfg_q.transition_gradient,
        "transition": tr.summary if tr is not None else None,
        "transition_thermal": trt.summary if trt is not None else None,
        "orbit_response": orr.summary if orr is not None else None,
        "mode_split": mode_split,
        "sun_entry_s": t_entry,
        "thermal_source": thermal.source,
        "friction_model": cfg.friction_model,
        "dissipated_J": mech.dissipated if orbit else None,
        "boom_bending_stiffness_N_m2": {w: [float(x) for x in np.diag(section_EI(c, thermals[w].EI))]
                                        for w, c in cfgs.items()},
        "notes": notes,
    }
    return LoadsResult(summary=summary, dataset=_dataset(mech, thermal, t_tr, tr, trt, orr, cfg),
                       mechanisms=mech, thermal=thermal, transition=tr, transition_thermal=trt, orbit_response=orr,
                       config=cfg, configs=cfgs)


def _dataset(mech: MechanismsResult, thermal: BoomThermal, t_tr, tr, trt, orr, cfg) -> xr.Dataset:
    import xarray as xr

    from jitterlab.loads.mechanisms import section_EI

    units = ["N*m" if d.split(":")[1].startswith("rot_") else "N" for d in mech.load_dofs]
    mnames = sorted(mech.mechanism_histories)
    data = {
        "force": (("time", "load_dof"), mech.loads, {"units": "N or N*m (see load_unit)",
                                                     "long_name": "internal loads on the array's named points"}),
        "tip_deflection": (("boom", "time", "section_axis"), mech.tip_deflection,
                           {"units": "m", "long_name": "quasi-static thermal tip deflection"}),
        "curvature": (("boom", "time", "section_axis"), thermal.at(mech.time)[0],
                      {"units": "1/m", "long_name": "thermal curvature of each boom (uniform along it): apply "
                       "to beam elements with jitterlab.loads.thermoelastic.element_thermal_loads",
                       "bending_stiffness_N_m2": float(section_EI(cfg, thermal.EI)[0, 0]),
                       "boom_length_m": cfg.boom_length}),
    }
    if mnames:  # none when the orbit was not simulated
        data["mechanism_x"] = (("mechanism", "time"), np.array([mech.mechanism_histories[m]["x"] for m in mnames]),
                               {"units": "rad (drum) or m (compensator)", "long_name": "drum angle / slider position"})
        data["mechanism_force"] = (("mechanism", "time"),
                                   np.array([mech.mechanism_histories[m]["force"] for m in mnames]),
                                   {"units": "N*m (drum) or N (compensator)", "long_name": "spring force of the mechanism"})
    coords = {
        "time": ("time", mech.time, {"units": "s", "long_name": "time from orbital noon"}),
        "load_dof": ("load_dof", list(mech.load_dofs)),
        "load_unit": ("load_dof", units),
        "boom": ("boom", list(mech.booms)),
        "section_axis": ("section_axis", ["s", "p"]),
        **({"mechanism": ("mechanism", mnames)} if mnames else {}),
        "axis": ("axis", ["V1", "V2", "V3"]),
    }
    if tr is not None:
        coords["transition_time"] = ("transition_time", t_tr, {"units": "s", "long_name": "time from sun entry"})
        data["transition_rate"] = (("transition_time", "axis"), tr.rate,
                                   {"units": "rad/s", "long_name": "c.g. rates, quarter-sine tip forces"})
        data["transition_thermal_rate"] = (("transition_time", "axis"), trt.rate,
                                           {"units": "rad/s", "long_name": "c.g. rates, physics-derived boom end moments"})
    if orr is not None:
        data["orbit_rate"] = (("time", "axis"), orr.rate,
                              {"units": "rad/s", "long_name": "open-loop c.g. rates under the orbit loads"})
    return xr.Dataset(data, coords=coords, attrs={"thermal_source": thermal.source})
