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
pulse_test_record, observations_from_telemetry, STRUCTURE_PARAMETERS      (`telemetry`)
"""

from __future__ import annotations

from pathlib import Path

from jitterlab.calibration.fit import Calibration, calibrate
from jitterlab.calibration.model import ChainModel, dask_client, evaluate_many
from jitterlab.calibration.report import calibrated_toml, summary_html, write_outputs
from jitterlab.calibration.spec import (Observation, Parameter, load_observations, load_parameters,
                                        overrides_for, parse_scenario_key, parse_summary_path, resolve_summary,
                                        scenario_value, stages_for)
from jitterlab.calibration.telemetry import STRUCTURE_PARAMETERS, observations_from_telemetry, pulse_test_record
from jitterlab.errors import InputError

__all__ = ["run_calibration", "calibrate", "Calibration", "ChainModel", "evaluate_many", "dask_client",
           "load_parameters", "load_observations", "parse_summary_path", "resolve_summary", "parse_scenario_key",
           "scenario_value", "overrides_for", "stages_for", "Observation", "Parameter", "calibrated_toml",
           "summary_html", "write_outputs", "pulse_test_record", "observations_from_telemetry",
           "STRUCTURE_PARAMETERS", "scenario_ref"]


def scenario_ref(name_or_path) -> str:
    """A scenario reference that workers in another folder can load (absolute for a path)."""
    text = str(name_or_path)
    return str(Path(text).resolve()) if text.endswith(".toml") else text


def run_calibration(scenario, observe, fit=None, *, client=None, mcmc_steps: int = 0, absolute_sigma: bool = True,
                    seed: int = 0, on_eval=None):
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

    Returns
    -------
    cal : Calibration
    sc : Scenario
    extras : dict
        ``stages`` (run per evaluation), ``identified_modes`` (telemetry), ``scenario``.
    """
    from jitterlab.config import load_scenario

    ref = scenario_ref(scenario)
    sc = load_scenario(ref)
    obsset = load_observations(observe)
    if fit is None:
        if obsset.telemetry is None:
            raise InputError("--fit: a parameter file is required when --observe gives no telemetry "
                             "(the default parameters are the per-wing structure of a telemetry fit)")
        fit = {"parameter": [dict(p) for p in STRUCTURE_PARAMETERS]}
    params = load_parameters(fit, sc)
    obs = list(obsset.observations)
    extras: dict = {"scenario": sc.name, "scenario_source": sc.source}
    if obsset.telemetry is not None:
        from jitterlab.structure import coupled_modal_model

        start = load_scenario(ref, overrides=overrides_for(sc, [p.key for p in params], [p.start for p in params]))
        tel_obs, identified = observations_from_telemetry(obsset.telemetry, coupled_modal_model(start),
                                                          axes=obsset.axes)
        obs += tel_obs
        extras["identified_modes"] = identified
        extras["telemetry"] = str(obsset.telemetry)
    model = ChainModel(ref, tuple(p.key.text for p in params), tuple(o.key for o in obs))
    extras["stages"] = list(model.stages)
    cal = calibrate(params, obs, model, client=client, mcmc_steps=mcmc_steps, absolute_sigma=absolute_sigma,
                    seed=seed, on_eval=on_eval)
    return cal, sc, extras
