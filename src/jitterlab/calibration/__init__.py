"""Calibration: fit declared scenario estimates to declared observations (numbers the chain
reports, or modes identified in telemetry), with uncertainty, correlation and identifiability.

Offers
------
run_calibration        scenario + ``--observe`` + ``--fit`` -> (Calibration, scenario, extras): the command
calibrate              the least-squares fit itself (`fit`)
Calibration            its result; ``.document()`` is the ``calibrate --json`` document
ChainModel             parameter values -> reported numbers, running only the stages needed (`model`)
load_parameters, load_observations, parse_summary_path, resolve_summary   (`spec`)
calibrated_toml, summary_html, write_outputs                              (`report`)
pulse_test_record, observations_from_telemetry, loop_state, STRUCTURE_PARAMETERS   (`telemetry`)
closed_loop_poles, loop_poles, closed_loop_system                         (`closed_loop`)
phase_levels, levels_from_telemetry, model_phase_levels, chain_record, RecordSpec   (`phases`)
"""

from __future__ import annotations

from pathlib import Path

from jitterlab.calibration.fit import Calibration, calibrate
from jitterlab.calibration.model import ChainModel, dask_client, evaluate_many
from jitterlab.calibration.report import calibrated_toml, summary_html, write_outputs
from jitterlab.calibration.spec import (Observation, Parameter, load_observations, load_parameters,
                                        overrides_for, parse_scenario_key, parse_summary_path, resolve_summary,
                                        scenario_value, stages_for)
from jitterlab.calibration.closed_loop import closed_loop_poles, closed_loop_system, loop_poles
from jitterlab.calibration.phases import (RecordSpec, chain_record, levels_from_telemetry, model_phase_levels,
                                          phase_levels)
from jitterlab.calibration.telemetry import (STRUCTURE_PARAMETERS, loop_state, observations_from_telemetry,
                                             pulse_test_record)
from jitterlab.errors import InputError

__all__ = ["run_calibration", "calibrate", "Calibration", "ChainModel", "evaluate_many", "dask_client",
           "load_parameters", "load_observations", "parse_summary_path", "resolve_summary", "parse_scenario_key",
           "scenario_value", "overrides_for", "stages_for", "Observation", "Parameter", "calibrated_toml",
           "summary_html", "write_outputs", "pulse_test_record", "observations_from_telemetry",
           "STRUCTURE_PARAMETERS", "scenario_ref", "loop_state", "closed_loop_poles", "closed_loop_system",
           "loop_poles", "RecordSpec", "chain_record", "levels_from_telemetry", "model_phase_levels", "phase_levels"]


def scenario_ref(name_or_path) -> str:
    """A scenario reference that workers in another folder can load (absolute for a path)."""
    text = str(name_or_path)
    return str(Path(text).resolve()) if text.endswith(".toml") else text


def run_calibration(scenario, observe, fit=None, *, client=None, mcmc_steps: int = 0, absolute_sigma: bool = True,
                    seed: int = 0, on_eval=None, loop: str | None = None, max_nfev: int = 60):
    """The ``calibrate`` command without its I/O.

    Parameters
    ----------
    scenario : str or Path
        Built-in name or TOML path.
    observe : path
        Observation TOML or telemetry file (`load_observations`).
    fit : path or mapping, optional
        ``[[parameter]]`` file; default with telemetry: `STRUCTURE_PARAMETERS`. Without telemetry
        it is required.
    loop : {"auto", "open", "closed"}, optional
        What a pulse-test record's identified modes are compared with (`telemetry`): the
        structure's modes, the closed loop's poles, or decided from the record; default the
        observation file's ``[telemetry] loop`` (itself default "auto").
    max_nfev : int
        Bound on the least-squares iterations (`calibrate`): a fit whose evaluations are
        expensive (each reruns the loads stage) can be held to a few.

    Returns
    -------
    cal : Calibration
    sc : Scenario
    extras : dict
        ``stages`` (run per evaluation), ``identified_modes``, ``loop`` and, with ``loop = "auto"``,
        ``loop_drift_ratio`` (pulse-test telemetry), ``phase_levels`` (a flight record's levels, windows and phase basis),
        ``scenario``.
    """
    from jitterlab.config import load_scenario

    from jitterlab.calibration.spec import LOOPS

    if loop is not None and loop not in LOOPS:
        raise InputError(f"--loop: expected one of {', '.join(LOOPS)}, got {loop!r}")
    ref = scenario_ref(scenario)
    sc = load_scenario(ref)
    obsset = load_observations(observe)
    if loop is not None and obsset.telemetry is None:
        raise InputError(f"--loop: chooses how a pulse-test record's modes are compared; {observe} gives no "
                         "telemetry record")
    if fit is None:
        if obsset.telemetry is None:
            raise InputError("--fit: a parameter file is required when --observe gives no telemetry "
                             "(the default parameters are the per-wing structure of a telemetry fit)")
        fit = {"parameter": [dict(p) for p in STRUCTURE_PARAMETERS]}
    params = load_parameters(fit, sc)
    obs = list(obsset.observations)
    extras: dict = {"scenario": sc.name, "scenario_source": sc.source}
    start = None
    if obsset.telemetry is not None or obsset.phase_levels is not None:
        # the scenario at the parameters' start values (both kinds of record are read against it)
        start = load_scenario(ref, overrides=overrides_for(sc, [p.key for p in params], [p.start for p in params]))
    if obsset.telemetry is not None:
        from jitterlab.structure import coupled_modal_model

        tel_obs, identified, matching = observations_from_telemetry(
            obsset.telemetry, coupled_modal_model(start), axes=obsset.axes, loop=loop or obsset.loop, scenario=start)
        obs += tel_obs
        extras["identified_modes"] = identified
        extras["telemetry"] = str(obsset.telemetry)
        extras["loop"] = matching["loop"]
        if matching["drift_ratio"] is not None:
            extras["loop_drift_ratio"] = matching["drift_ratio"]
    record = None
    if obsset.phase_levels is not None:  # (a validated table always names its record)
        lv_obs, record, info = levels_from_telemetry(obsset.phase_levels, start)
        have = {o.key for o in obs}
        obs += [o for o in lv_obs if o.key not in have]   # an explicit [[observation]] takes precedence
        extras["phase_levels"] = info
    model = ChainModel(ref, tuple(p.key.text for p in params), tuple(o.key for o in obs), record=record)
    extras["stages"] = list(model.stages)
    cal = calibrate(params, obs, model, client=client, mcmc_steps=mcmc_steps, absolute_sigma=absolute_sigma,
                    seed=seed, on_eval=on_eval, max_nfev=max_nfev)
    return cal, sc, extras
