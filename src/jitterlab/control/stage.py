"""The control stage of the chain: plant, controllers, analysis, closed-loop simulation.

`run_stage(scenario, upstream)` builds the plant from the structure stage's coupled modal model
(``upstream["structure"]``: the first of its attributes ``modal_model``, ``model``, ``modal``
that is a `jitterlab.modal.ModalModel`, else ``jitterlab.structure.coupled_modal_model(scenario)``),
or, when neither is available, from the ``[control.reference_plant]`` stand-in (then
``summary["plant_source"] == "reference"``). It designs every named controller, analyses each
(margins, sensitivities, disturbance-to-LOS responses; an unstable design stops the stage with
an `InputError` naming it), and simulates the ``active`` controller at the control rate.

Loads come from ``upstream["loads"]`` when it offers a force history: a `xarray.DataArray` (as
attribute ``forces`` or as variable ``forces``/``force`` of its ``dataset``) with dims
``(time, load_dof)`` whose ``load_dof`` labels name the plant's ``load_dofs``, or variables of
its ``dataset`` named exactly like the load DOFs [N or N·m]. They are linearly interpolated to
the control rate; DOFs the loads do not give are zero, load DOFs unknown to the plant are
listed in ``summary["simulation"]["unmatched_load_dofs"]``.

Which closed loop flies (``summary["simulation"]["closed_loop_path"]``, with
``closed_loop_path_reason`` and ``peak_wheel_torque_fraction``): with ``[control]
mechanisms_in_loop`` and a structure model of wings with mechanisms, ``"nonlinear+mechanisms"``
(`jitterlab.control.mechanism_loop`: the drums and spreader bars integrated inside the loop, the
the booms' thermal end moments as the prescribed history); otherwise `simulate_closed_loop` with
``nonlinear="auto"``: ``"linear"`` when the linear run's minimum-norm wheel torques stay within
95 % of every wheel's limit and no nonlinear element is on (the two paths then agree to
rounding), else ``"nonlinear"`` (``[control] nonlinear = true`` always takes it).

Offers
------
ControlResult   frozen result: ``summary`` (the ``jitterlab control --json`` document),
                ``dataset``, plant, controllers, analyses
run_stage       the chain entry point
simulation_inputs   the closed loop's time grid and loads from the upstream stages
mechanism_grid      the loads stage's orbit grid from its settings (a loop flying the mechanisms)
control_summary analysis only (no simulation), for the CLI
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from jitterlab.constants import ARCSEC
from jitterlab.control.analysis import analyze_controller
from jitterlab.control.config import AXES, ControlConfig, flies_mechanisms
from jitterlab.control.controllers import design_controllers
from jitterlab.control.plant import build_plant, discretize_plant, reference_modal_model
from jitterlab.display import StageResult
from jitterlab.errors import InputError
from jitterlab.modal import ModalModel

__all__ = ["ControlResult", "run_stage", "control_summary", "modal_model_for", "simulation_inputs", "control_loop", "noise_steps",
           "mechanism_grid"]


@dataclasses.dataclass(frozen=True, repr=False)
class ControlResult(StageResult):
    """Result of the control stage.

    Attributes
    ----------
    summary : dict
        ``disturbance_frequencies_hz``, ``controllers{NAME: {gain_margin_db, phase_margin_deg,
        sensitivity_db, ...}}``, ``plant_source``, ``active``, ``simulation{...}``.
    dataset : xarray.Dataset
        Frequency responses (dims ``controller``, ``frequency``, ``axis``) and, when simulated,
        the closed-loop history on ``time`` [s]: ``attitude_V*`` [rad], ``rate_V*`` [rad/s],
        ``torque_V*`` [N·m], ``phase`` (transition/day/night when the orbit is known).
    plant : jitterlab.control.plant.Plant
    controllers : dict
    analyses : dict
    """

    summary: dict
    dataset: Any
    plant: Any
    controllers: dict
    analyses: dict


def modal_model_for(scenario, upstream: dict) -> tuple[ModalModel, str]:
    """The modal model to control and where it came from (``"structure"`` or ``"reference"``)."""
    cfg: ControlConfig = scenario.require("control")
    st = upstream.get("structure")
    if st is not None:
        if isinstance(st, ModalModel):
            return st, "structure"
        for name in ("modal_model", "model", "modal"):
            m = getattr(st, name, None)
            if isinstance(m, ModalModel):
                return m, "structure"
    if getattr(scenario, "spacecraft", None) is not None:
        try:
            from jitterlab.structure import coupled_modal_model  # type: ignore[attr-defined]
        except ImportError:
            coupled_modal_model = None
        if coupled_modal_model is not None:
            return coupled_modal_model(scenario), "structure"
    return reference_modal_model(cfg.reference_plant), "reference"


def disturbance_frequencies(cfg: ControlConfig, model: ModalModel, n: int = 4) -> tuple[float, ...]:
    """Where |S| is reported: ``cfg.disturbance_frequencies_hz``, else the model's `n` lowest
    flexible modes (at least 1 % apart), so that another spacecraft is judged at its own modes."""
    if cfg.disturbance_frequencies_hz:
        return tuple(cfg.disturbance_frequencies_hz)
    out: list[float] = []
    nyq = 0.5 * cfg.sample_rate_hz
    for f in np.sort(np.asarray(model.frequencies_hz)[~model.rigid_mask()]):
        if len(out) < n and f < nyq and all(abs(f - g) > 0.01 * g for g in out):
            out.append(float(f))
    return tuple(out) or (0.1,)


def _base_dir(scenario):
    src = str(getattr(scenario, "source", ""))
    return None if not src or src.startswith("builtin:") else Path(src).parent


#: The last analysis (`_analyse`) as ``(model, key config, source, result)``. The analysis of
#: every controller does not depend on which one is flown (``active``), so flying the
#: scenario's other controllers on the same structure (`jitterlab.chain.rerun` with
#: ``control.active``) reuses it instead of recomputing every controller's frequency responses.
#: Hit only for the very same model object and an equal configuration (``active`` aside).
_LAST_ANALYSIS: list = []


def _analysis_key(cfg: ControlConfig) -> ControlConfig:
    """`cfg` with ``active`` set to the first controller: what the analysis depends on."""
    return dataclasses.replace(cfg, active=next(iter(cfg.controllers)))


def _analyse(cfg: ControlConfig, model: ModalModel, source: str, base_dir=None, dataset: bool = True):
    """Plant, controllers, their analyses, the summary and the response dataset (memoised once).

    ``dataset=False``: the summary alone (the dataset is None, the analyses without their
    load-to-LOS responses); the same summary, to the bit."""
    key = _analysis_key(cfg)
    if _LAST_ANALYSIS:
        m0, k0, s0, out = _LAST_ANALYSIS[0]
        try:
            same = m0 is model and s0 == (source, base_dir) and k0 == key and (out[5] is not None or not dataset)
        except (ValueError, TypeError):  # a field that does not compare as one bool
            same = False
        if same:
            plant, dplant, ctrls, analyses, summary, ds = out
            summary = copy.deepcopy(summary)
            summary["active"] = cfg.active
            return plant, dplant, ctrls, analyses, summary, (ds.copy() if dataset else None)
    out = _analyse_uncached(cfg, model, source, base_dir, dataset)
    _LAST_ANALYSIS[:] = [(model, key, (source, base_dir), (*out[:4], copy.deepcopy(out[4]), out[5]))]
    return out


def control_loop(cfg: ControlConfig, model: ModalModel, base_dir=None):
    """The chain's plant, its discretisation at the control rate and every designed controller:
    ``(cfg with the model's disturbance frequencies, plant, dplant, controllers)``."""
    cfg = dataclasses.replace(cfg, disturbance_frequencies_hz=disturbance_frequencies(cfg, model))
    G = [g.direction for g in cfg.sensors.gyros] or None
    plant = build_plant(model, gyro_axes=G, max_flexible_modes=cfg.max_flexible_modes)
    ctrls = design_controllers(cfg, plant.inertia, base_dir=base_dir)
    dplant = discretize_plant(plant, 1.0 / cfg.sample_rate_hz)
    return cfg, plant, dplant, ctrls


def _analyse_uncached(cfg: ControlConfig, model: ModalModel, source: str, base_dir=None, dataset: bool = True):
    cfg, plant, dplant, ctrls = control_loop(cfg, model, base_dir)
    analyses = {name: analyze_controller(dplant, k, cfg, disturbances=dataset) for name, k in ctrls.items()}
    summary = {
        "plant_source": source,
        "n_modes": plant.n_modes,
        "n_flexible_modes": plant.n_flexible,
        "sample_rate_hz": cfg.sample_rate_hz,
        "delay_samples": cfg.delay_samples,
        "active": cfg.active,
        "disturbance_frequencies_hz": list(cfg.disturbance_frequencies_hz),
        "requirements": {"gain_margin_db": cfg.requirement_gain_margin_db,
                         "phase_margin_deg": cfg.requirement_phase_margin_deg},
        "controllers": {name: a.summary for name, a in analyses.items()},
    }
    if not dataset:
        return plant, dplant, ctrls, analyses, summary, None
    import xarray as xr  # (the summary alone needs neither xarray nor the compiled loop)

    names = list(analyses)
    f = analyses[names[0]].response.f_hz
    ds = xr.Dataset(
        {
            "loop_gain_db": (("controller", "frequency", "axis"),
                             np.stack([20 * np.log10(np.abs(analyses[n].response.loop)) for n in names]),
                             {"units": "dB", "long_name": "loop-at-a-time loop gain |L|"}),
            "loop_phase_deg": (("controller", "frequency", "axis"),
                               np.stack([np.angle(analyses[n].response.loop, deg=True) for n in names]),
                               {"units": "deg", "long_name": "loop gain phase"}),
            "sensitivity_db": (("controller", "frequency", "axis"),
                               np.stack([20 * np.log10(np.abs(analyses[n].response.sensitivity)) for n in names]),
                               {"units": "dB", "long_name": "sensitivity |S| = |1/(1+L)|"}),
            "torque_to_los": (("controller", "frequency", "axis", "torque_axis"),
                              np.stack([np.abs(analyses[n].response.torque_to_los) for n in names]),
                              {"units": "rad/(N m)",
                               "long_name": "closed-loop body-torque disturbance to attitude (Figs. 23-25)"}),
        },
        coords={"controller": names, "frequency": ("frequency", f, {"units": "Hz"}),
                "axis": list(AXES), "torque_axis": list(AXES)},
    )
    if plant.n_loads:
        ds["load_to_los"] = (("controller", "frequency", "axis", "load_dof"),
                             np.stack([np.abs(analyses[n].response.load_to_los) for n in names]),
                             {"units": "rad/N", "long_name": "closed-loop load to attitude"})
        ds = ds.assign_coords(load_dof=list(plant.model.load_dofs))
    return plant, dplant, ctrls, analyses, summary, ds


def control_summary(scenario, upstream: dict | None = None, dataset: bool = True) -> ControlResult:
    """Analysis only (plant, controllers, margins, sensitivities): the ``jitterlab control`` document.

    ``dataset=False``: the summary alone (``dataset`` None; the load-to-LOS responses, which the
    summary does not read, not computed)."""
    cfg: ControlConfig = scenario.require("control")
    model, source = modal_model_for(scenario, upstream or {})
    plant, _, ctrls, analyses, summary, ds = _analyse(cfg, model, source, _base_dir(scenario), dataset)
    return ControlResult(summary=summary, dataset=ds, plant=plant, controllers=ctrls, analyses=analyses)


def _loads_history(loads_stage, plant):
    """(t, F (N, k), unmatched names) from the loads stage, or None when it has no force history."""
    if loads_stage is None:
        return None
    import xarray as xr
    da = getattr(loads_stage, "forces", None)
    ds = getattr(loads_stage, "dataset", None)
    if not isinstance(da, xr.DataArray) and isinstance(ds, xr.Dataset):
        for name in ("forces", "force"):
            if name in ds and "load_dof" in ds[name].dims:
                da = ds[name]
                break
    dofs = list(plant.model.load_dofs)
    if isinstance(da, xr.DataArray) and "load_dof" in da.dims:
        tdim = [d for d in da.dims if d != "load_dof"][0]
        t = np.asarray(da[tdim].values, dtype=float)
        names = [str(x) for x in da["load_dof"].values]
        vals = np.asarray(da.transpose(tdim, "load_dof").values, dtype=float)
    elif isinstance(ds, xr.Dataset) and any(d in ds for d in dofs):
        names = [d for d in dofs if d in ds]
        tdim = ds[names[0]].dims[0]
        t = np.asarray(ds[tdim].values, dtype=float)
        vals = np.column_stack([np.asarray(ds[d].values, dtype=float) for d in names])
    else:
        return None
    F = np.zeros((t.size, len(dofs)))
    unmatched = []
    for j, nm in enumerate(names):
        if nm in dofs:
            F[:, dofs.index(nm)] = vals[:, j]
        else:
            unmatched.append(nm)
    return t, F, unmatched


def _phases(t, orbit_stage, transition):
    geom = getattr(orbit_stage, "geometry", None)
    if geom is None:
        return None
    e = geom.eclipse
    if not np.isfinite(e.penumbra_start):
        return np.full(t.size, "day")
    f = geom.visible_fraction(t)
    lab = np.where(f > 0.5, "day", "night").astype(object)
    T = e.period
    for start, end in ((e.penumbra_start, e.umbra_start), (e.umbra_end, e.penumbra_end)):
        for k in range(int(np.floor(t.min() / T)) - 1, int(np.ceil(t.max() / T)) + 1):
            a = start + k * T
            b = end + k * T + transition
            lab[(t >= a) & (t <= b)] = "transition"
    return lab.astype(str)


def simulation_inputs(cfg: ControlConfig, dt: float, plant, upstream: dict, interpolate: bool = True,
                      grid=None):
    """The closed-loop simulation's time grid and loads from the upstream stages.

    With `interpolate` false the loads are not put on the grid (``loads`` is None): a loop that
    flies the mechanisms itself needs only the grid. `grid` (the loads stage's time grid,
    `mechanism_grid`): the loads stage's result is not read (``hist`` holds that grid and no
    load), and the loop's span is the one the loads stage's history would give.

    Returns
    -------
    t : ndarray (N,) [s]
        At the control period `dt`: ``cfg.simulation_duration`` from the loads' start, else the
        loads' span, else one orbit, else 600 s.
    loads : ndarray (N, k) or None
        The loads stage's history on the plant's load DOFs, linearly interpolated to `t`.
    hist : tuple or None
        ``(t, F, unmatched)`` as the loads stage gave it.
    unmatched : list of str
        Load DOFs of the loads stage the plant does not know.
    """
    if grid is None:
        hist = _loads_history(upstream.get("loads"), plant)
    else:
        grid = np.asarray(grid, dtype=float)
        hist = (grid, np.zeros((grid.size, 0)), [])
    orbit = upstream.get("orbit")
    t0 = float(hist[0][0]) if hist is not None else 0.0
    whole = _whole_span(hist, orbit)
    dur = cfg.simulation_duration if cfg.simulation_duration > 0 else (600.0 if whole is None else whole)
    n = int(np.floor(dur / dt + 1e-9)) + 1
    t = t0 + np.arange(n) * dt
    loads = None
    unmatched: list = []
    if hist is not None:
        th, F, unmatched = hist
    if hist is not None and interpolate:
        loads = np.column_stack([np.interp(t, th, F[:, j], left=0.0, right=F[-1, j])
                                 for j in range(F.shape[1])]) if F.shape[1] else None
    return t, loads, hist, unmatched


def mechanism_grid(scenario, orbit=None) -> np.ndarray:
    """[s] The loads stage's orbit grid from its settings (`jitterlab.loads.mechanisms.orbit_output_grid`
    of ``[loads]`` and the orbit period), the loads stage not run: the grid of its histories, to
    the bit. A loop that flies the mechanisms itself reads nothing else of the loads stage."""
    from jitterlab.loads.config import loads_problem
    from jitterlab.loads.mechanisms import orbit_output_grid
    from jitterlab.orbit import scenario_orbit_geometry
    from jitterlab.spacecraft import wings

    geom = getattr(orbit, "geometry", None) or scenario_orbit_geometry(scenario)
    cfg = loads_problem(scenario, next(iter(wings(scenario.require("spacecraft")))))
    return orbit_output_grid(cfg, geom.period)[1]


def noise_steps(dt: float, hist, orbit, n: int) -> int:
    """Samples of the record whose sensor noise a run of `n` samples flies: the grid of the whole
    simulation without ``simulation_duration`` (the loads' span `hist` of `simulation_inputs`,
    else one orbit) when that is longer, so that a shorter run is the first part of the whole
    one (the same seed, the same noise sample for sample). Without either, `n`."""
    span = _whole_span(hist, orbit)
    return int(n) if span is None else max(int(n), int(np.floor(span / dt + 1e-9)) + 1)


def _whole_span(hist, orbit) -> float | None:
    """[s] The whole simulation's span without ``simulation_duration``: the loads' span, else one
    orbit, else None."""
    if hist is not None:
        return float(hist[0][-1] - hist[0][0])
    if getattr(orbit, "geometry", None) is not None:
        return float(orbit.geometry.period)
    return None


def _fly_mechanisms(scenario, model, plant, k, t, upstream, cfg: ControlConfig, n_noise: int | None = None):
    """The closed loop with the mechanisms in it, as the Dataset of `simulate_closed_loop`."""
    from jitterlab.control.mechanism_loop import fly_mechanisms
    from jitterlab.control.simulate import history_dataset

    r = fly_mechanisms(scenario, model, k, t, upstream, cfg.actuators, cfg.sensors, noise_steps=n_noise)
    m = r.report
    w = r.wheels
    wh = dataclasses.replace(w, speed=w.speed[m], torque=w.torque[m], scale=w.scale[m])   # the reported orbit
    attrs = {"controller": k.name, "dt_s": k.dt,
             "path": f"nonlinear with the mechanisms (sub-stepped at {r.mechanism_step_s:.4g} s)",
             "closed_loop_path": "nonlinear+mechanisms",
             "closed_loop_path_reason": "the array mechanisms (drums, spreader bars) fly inside the loop: their "
                                        "stick-slip is nonlinear, so the step-by-step path with the wheels' limits",
             "peak_wheel_torque_fraction": wh.peak_torque_fraction,
             "linear_peak_wheel_torque_fraction": float("nan"),
             "saturated_fraction": wh.saturated_fraction,
             "wheel_set": cfg.actuators.wheel_set, "n_wheels": int(w.spin_axes.shape[0]),
             "initial_state": f"pre-roll of {float(t[0] - r.t[0]):.0f} s from static equilibrium"}
    sim = history_dataset(np.asarray(t, float), r.theta[m], r.omega[m], r.tau[m], wh, plant.gyro_axes, attrs)
    return sim, r


def _nan_none(x):
    return None if x is None or not np.isfinite(x) else float(x)


def _anti_windup(k) -> str:
    """What the nonlinear path does against integrator windup for controller `k`."""
    from jitterlab.control.simulate import integrator_modes

    Ac, _, Cc, integ = k.blocks()
    if np.any(integ >= 0):
        return "conditional integration of the per-axis PID integrators while the wheel command is scaled down"
    if np.any(integrator_modes(Ac, Cc, integ)[3] > 0):
        return ("conditional integration of the controller's integrating modes (eigenvalue 1) while the wheel "
                "command is scaled down")
    return ("none: the controller has no integrating mode; it runs unmodified through saturation, the body "
            "torque keeping its direction")


def run_stage(scenario, upstream: dict) -> ControlResult:
    """Chain stage: analyse every controller and simulate the active one (see module docstring)."""
    from jitterlab.control.simulate import detect_limit_cycle, simulate_closed_loop

    cfg: ControlConfig = scenario.require("control")
    model, source = modal_model_for(scenario, upstream)
    plant, dplant, ctrls, analyses, summary, ds = _analyse(cfg, model, source, _base_dir(scenario))
    if cfg.simulate:
        k = ctrls[cfg.active]
        fly = source == "structure" and flies_mechanisms(scenario)
        # a loop that flies the mechanisms needs the loads stage's grid alone (the stage can run beside it)
        grid = mechanism_grid(scenario, upstream.get("orbit")) if fly else None
        t, loads, hist, unmatched = simulation_inputs(cfg, k.dt, plant, upstream, interpolate=not fly, grid=grid)
        orbit = upstream.get("orbit")
        n = t.size
        n_noise = noise_steps(k.dt, hist, orbit, n)
        mech = None
        if fly:
            sim, mech = _fly_mechanisms(scenario, model, plant, k, t, upstream, cfg, n_noise)
        else:
            sim = simulate_closed_loop(dplant, k, t, loads=loads, sensors=cfg.sensors, actuators=cfg.actuators,
                                       nonlinear=True if cfg.nonlinear else "auto", initial=cfg.initial_state,
                                       noise_steps=n_noise)
        nl = sim.attrs["closed_loop_path"] != "linear"
        ph = _phases(t, orbit, cfg.transition_duration)
        if ph is not None:
            sim["phase"] = ("time", ph, {"long_name": "orbital phase (transition, day, night)"})
        att = {a: sim[f"attitude_{a}"].values for a in AXES}
        # limit cycles exist only in the nonlinear loop (a stable linear loop only shows the
        # forced response); under steady forcing a sustained forced oscillation also counts
        lcs = {a: detect_limit_cycle(t, att[a]) for a in AXES} if nl else None
        summary["simulation"] = {
            "controller": cfg.active,
            "path": sim.attrs["path"],
            "closed_loop_path": sim.attrs["closed_loop_path"],
            "closed_loop_path_reason": sim.attrs["closed_loop_path_reason"] + (
                "; mechanisms_in_loop is set but needs the structure stage's model and BI-STEM wings: the loop "
                "flies the loads stage's history instead" if cfg.mechanisms_in_loop and not fly else ""),
            "peak_wheel_torque_fraction": sim.attrs["peak_wheel_torque_fraction"],
            "linear_peak_wheel_torque_fraction": _nan_none(sim.attrs["linear_peak_wheel_torque_fraction"]),
            "saturated_fraction": sim.attrs["saturated_fraction"],
            "wheel_set": sim.attrs["wheel_set"],
            "n_wheels": sim.attrs["n_wheels"],
            "anti_windup": _anti_windup(k) if nl else None,
            "peak_wheel_speed_rad_s": float(np.abs(sim["wheel_speed"].values).max()) if nl else None,
            "initial_state": sim.attrs["initial_state"],
            "duration_s": float(t[-1] - t[0]),
            "steps": int(n),
            "loads": ("array mechanisms in the loop + the booms' thermal end moments" if mech is not None else
                      "loads stage" if hist is not None else "none (sensor noise only)"),
            "mechanisms": None if mech is None else {
                "step_s": mech.mechanism_step_s, "sub_steps": mech.n_sub,
                "pre_roll_s": float(t[0] - mech.t[0]), "slip_events": mech.slip_events},
            "unmatched_load_dofs": unmatched,
            "peak_attitude_arcsec": {a: float(np.max(np.abs(att[a] - att[a].mean())) / ARCSEC) for a in AXES},
            "rms_attitude_arcsec": {a: float(np.std(att[a]) / ARCSEC) for a in AXES},
            "limit_cycles": None if lcs is None else {
                a: {"detected": lc.detected, "amplitude_arcsec": lc.amplitude / ARCSEC,
                    "period_s": lc.period_s, "growth_ratio": lc.growth_ratio} for a, lc in lcs.items()},
        }
        import xarray as xr

        ds = xr.merge([ds, sim], combine_attrs="drop_conflicts")
    return ControlResult(summary=summary, dataset=ds, plant=plant, controllers=ctrls, analyses=analyses)
