"""Pointing control: plant, controllers, loop analysis, closed-loop simulation.

For the chain: ``run_stage(scenario, upstream) -> ControlResult`` (``.summary`` is the
``jitterlab control --json`` document plus ``simulation{...}``; ``.dataset`` holds the loop
responses and the closed-loop history ``attitude_V*`` [rad], ``rate_V*`` [rad/s], ``torque_V*``
[N·m], ``phase``), and the closed-loop simulation with the loads stage's forces::

    simulate_closed_loop(plant, controller, t, loads=None, torque_disturbance=None,
                         sensors=None, actuators=None, nonlinear=False, seed=None) -> xarray.Dataset

(`jitterlab.control.simulate` documents the arguments).

Offers
------
ControlConfig, ControllerConfig, FilterConfig, SensorConfig, ActuatorConfig   the [control] table
Plant, build_plant, reference_modal_model, effective_inertia, discretize_plant   the plant
DiscreteController, design_controller, design_controllers, pid_gains      controllers
lti_controller, read_lti_matrices          your own python-control LTI (per axis or MIMO)
closed_loop, loop_transfer, loop_response, margins, analyze_controller    analysis
simulate_closed_loop, detect_limit_cycle, sensor_noise                    simulation
ControlResult, run_stage, control_summary                                 the chain stage
"""

import importlib

#: Public name -> the submodule that defines it. Imported on first use (PEP 562), so that
#: reading the ``[control]`` table (`jitterlab.control.config`) does not import python-control,
#: matplotlib or numba.
_SOURCES = {
    "analysis": ("ClosedLoop", "ControllerAnalysis", "LoopResponse", "Margins", "analysis_grid_hz",
                 "analyze_controller", "closed_loop", "loop_response", "loop_transfer", "margins"),
    "config": ("ActuatorConfig", "ControlConfig", "ControllerConfig", "FilterConfig", "GyroConfig",
               "ReferenceModeConfig", "ReferencePlantConfig", "SensorConfig", "TransferFunctionConfig"),
    "controllers": ("DISCRETIZATION_METHODS", "DiscreteController", "design_controller", "design_controllers",
                    "dipole_filter", "lti_controller", "pid_gains", "read_lti_matrices", "resonant_filter"),
    "plant": ("DiscretePlant", "Plant", "build_plant", "discretize_plant", "effective_inertia",
              "reference_modal_model"),
    "sensors": ("gyro_rates", "quantize", "saturate", "sensor_noise"),
    "simulate": ("LimitCycle", "detect_limit_cycle", "simulate_closed_loop"),
    "stage": ("ControlResult", "control_summary", "modal_model_for", "run_stage"),
}
_WHERE = {name: mod for mod, names in _SOURCES.items() for name in names}


def __getattr__(name):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))


__all__ = [
    "ActuatorConfig", "ControlConfig", "ControllerConfig", "FilterConfig", "GyroConfig",
    "ReferenceModeConfig", "ReferencePlantConfig", "SensorConfig", "TransferFunctionConfig",
    "Plant", "DiscretePlant", "build_plant", "discretize_plant", "effective_inertia", "reference_modal_model",
    "DiscreteController", "design_controller", "design_controllers", "dipole_filter", "pid_gains",
    "resonant_filter", "lti_controller", "read_lti_matrices", "DISCRETIZATION_METHODS",
    "ClosedLoop", "ControllerAnalysis", "LoopResponse", "Margins", "analysis_grid_hz", "analyze_controller",
    "closed_loop", "loop_response", "loop_transfer", "margins",
    "LimitCycle", "detect_limit_cycle", "sensor_noise", "simulate_closed_loop", "gyro_rates", "quantize",
    "saturate", "ControlResult", "control_summary", "modal_model_for", "run_stage",
]
