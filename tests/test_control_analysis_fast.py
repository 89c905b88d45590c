"""The margins' one-frequency loop gain equals the full loop response's, to the last bit."""

import numpy as np

from jitterlab.config import parse_section
from jitterlab.control import ControlConfig, build_plant
from jitterlab.control.analysis import _loop_gain, analysis_grid_hz, loop_response
from jitterlab.control.config import ReferenceModeConfig, ReferencePlantConfig
from jitterlab.control.controllers import design_controllers
from jitterlab.control.plant import discretize_plant, reference_modal_model

J_HST = (36046.0, -706.0, 1491.0, -706.0, 86868.0, 449.0, 1491.0, 449.0, 93848.0)
MODES = (ReferenceModeConfig(frequency_hz=0.11, axis="V2", inertia_fraction=0.003, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=0.12, axis="V1", inertia_fraction=0.005, damping_ratio=0.005),
         ReferenceModeConfig(frequency_hz=0.66, axis="V3", inertia_fraction=0.002, damping_ratio=0.005))
PHASE3 = {"filters": [{"frequency_hz": 0.11, "gain_db": 20.0, "damping_ratio": 0.2},
                      {"frequency_hz": 0.62, "gain_db": 16.0, "damping_ratio": 0.12}]}


def test_loop_gain_alone_equals_loop_response_exactly():
    dplant = discretize_plant(build_plant(reference_modal_model(ReferencePlantConfig(inertia=J_HST, modes=MODES))),
                              0.025)
    cfg = parse_section(ControlConfig, {"controllers": {"baseline": {}, "p3": PHASE3}, "active": "p3"}, "[control]")
    ctrls = design_controllers(cfg, dplant.plant.inertia)
    f = analysis_grid_hz(1e-3, 19.9, 500, modes_hz=[0.11, 0.12, 0.66], zetas=[0.005] * 3)
    for k in ctrls.values():
        ref = loop_response(dplant, k, f, disturbances=False).loop
        assert np.array_equal(_loop_gain(dplant, k, f), ref)
        for x in (1e-3, 0.1101, 0.66, 3.0):   # one frequency at a time, as the refinement calls it
            one = loop_response(dplant, k, np.atleast_1d(x), disturbances=False).loop
            assert np.array_equal(_loop_gain(dplant, k, np.atleast_1d(x)), one)
        assert np.all(np.isfinite(ref)) and np.ptp(np.abs(ref)) > 1.0  # a real loop gain, not zeros
