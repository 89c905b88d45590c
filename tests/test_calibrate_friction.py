"""Calibration of the drums' friction from per-orbit-phase disturbance levels: what the levels
allow, measured.

The drums' breakaway (static) friction torque, one value for both wings (the scenario's
``hst-array`` template; tied in the parameter file), is fitted to the per-phase levels of a
flight record (`jitterlab.calibration.phases`). The scenario is hst-1990 with the closed loop
on the loads stage's mechanism loads (``control.mechanisms_in_loop = false``), as in
``tests/test_calibrate.py::test_phase_levels_recover_the_controller_bandwidth``: the friction
then acts only through the loads stage, where the drums and spreader bars slip against the
flexible structure (`jitterlab.loads.coupled`) thousands of times per orbit.

That slip sequence is a chaotic function of the friction: a change of the breakaway torque by
one part in a million, far below anything physical or measurable, gives another sequence, and
the phase's rms and peak levels move, in norm, by about half of what a 15 % change of the
friction moves them. A least-squares Jacobian of such levels (forward differences, `jitterlab.calibration.fit`)
measures the chaos, not the trend, so the recovery is an expected failure until the model's
levels are averaged over an ensemble of slip sequences. Every evaluation reruns the structure,
loads and control stages (about 25 s each on a 2-core machine).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from jitterlab.calibration import ChainModel
from jitterlab.calibration.fit import FD_STEP
from jitterlab.calibration.phases import PHASES, QUANTITIES, SIGMA_REL_PEAK, SIGMA_REL_RMS
from jitterlab.calibration.spec import parse_scenario_key

KEY = "spacecraft.appendages.+V2.drum.static_torque"
TIED = "spacecraft.appendages.-V2.drum.static_torque"
#: The scenario's breakaway torque (template ``hst-array``, an ESTIMATE) and the fit's bounds: the
#: lower bound stays above the kinetic torque 0.154 N m (breakaway is never below running friction).
START = 0.20
BOUNDS = (0.16, 0.26)
#: The perturbation a calibration would have to recover (+15 %).
TRUTH = 1.15 * START
PATHS = tuple(f"phase_levels.{ph}.{q}" for ph in PHASES for q in QUANTITIES)


@dataclasses.dataclass(frozen=True)
class _PowerLevels:
    """Five observations x**k (k = 1..5) of one parameter x, optionally with a relative part
    `chaos` sin(1e9 k x) that is unrelated between two values one finite-difference step apart
    (the step is 8e-5 in x over the bounds [0.2, 1]: 8e4 rad of the sine): a stand-in for levels
    that are chaotic at the step's scale, with an exactly known smooth trend."""

    chaos: float = 0.0

    def __call__(self, theta):
        x = float(theta[0])
        k = np.arange(1.0, 6.0)
        return x**k * (1.0 + self.chaos * np.sin(1e9 * k * x))


def _power_fit(chaos):
    from jitterlab.calibration import calibrate
    from jitterlab.calibration.spec import Observation, Parameter, parse_summary_path

    y = _PowerLevels()([0.5])
    obs = [Observation(parse_summary_path(f"phase_levels.{ph}.los_rms_arcsec"), float(v), 0.01 * float(v))
           for ph, v in zip(PHASES, y)]
    par = Parameter(key=parse_scenario_key("x"), lower=0.2, upper=1.0, start=0.6, unit="1", nominal=0.6)
    return calibrate([par], obs, _PowerLevels(chaos))


def test_smooth_model_passes_the_smoothness_check():
    """The smooth trend alone: recovered to 1e-6 with a finite uncertainty and no warning (its
    forward and backward quotients differ by O(step), far below `SMOOTHNESS_TOLERANCE`)."""
    cal = _power_fit(0.0)
    assert cal.estimate[0] == pytest.approx(0.5, rel=1e-6)
    assert cal.identifiable[0] and np.isfinite(cal.uncertainty[0]) and cal.uncertainty[0] > 0
    assert not any("smooth" in w for w in cal.warnings)


def test_chaotic_model_gets_no_uncertainty():
    """A 5 % chaotic part on the same trend: the forward-difference Jacobian is its noise over
    the step (hundreds of times the trend), which would give an uncertainty far below the
    trend's; the fit reports the parameter not smooth instead, with a null uncertainty, in the
    ``--json`` document as well."""
    cal = _power_fit(0.05)
    assert not cal.identifiable[0] and np.isnan(cal.uncertainty[0])
    assert any("not a smooth function" in w and "x:" in w for w in cal.warnings), cal.warnings
    doc = cal.document()
    assert doc["parameters"][0]["uncertainty"] is None and doc["parameters"][0]["set_by"] == []


def _scenario(tmp_path: Path) -> Path:
    p = tmp_path / "loads-history.toml"
    p.write_text('name = "hst-1990-loads-history"\nextends = "hst-1990"\n[control]\nmechanisms_in_loop = false\n',
                 encoding="utf-8")
    return p


def _fresh(model: ChainModel, value: float) -> np.ndarray:
    """The levels at `value` for both wings, with nothing reused from an earlier evaluation."""
    from jitterlab.calibration import model as model_mod

    model_mod._REUSED.clear()
    return model([value, value])


@pytest.mark.slow
def test_phase_levels_are_chaotic_in_the_drum_friction(tmp_path):
    """The 40 per-phase levels (5 phases x 8 quantities, the model's own record) as a function
    of the drums' breakaway torque, weighted with the calibration's own uncertainties (5 % of an
    rms, 10 % of a peak: `phases.SIGMA_REL_RMS` / `SIGMA_REL_PEAK`):

    - the model is deterministic: the same value twice, from scratch, gives the same numbers
      to the bit (so what follows is the dynamics, not run-to-run noise);
    - a change of 1e-6 of the torque moves the levels by more than 5 of their σ in norm
      (χ² > 25; numerically insignificant changes of the slip thresholds reorder the slips);
    - that is at least a quarter of what the +15 % change to be recovered does: at any
      resolvable scale the levels scatter by as much as the friction's trend moves them;
    - the forward-difference Jacobian the calibration driver takes (step `FD_STEP` of the
      bounds, 5e-5 of the value here) is more than 100 times the secant over the 15 %: in a
      linear picture a Gauss-Newton step from it moves the torque by ~1 % of the way or less.

    Measured with this model (2026-12-16), here: 17.4 σ for the 1e-6 change (median relative
    change of a level 12 %), 37.4 σ for +15 % (median 18 %), 13.2 σ for the driver's step, a
    forward-difference Jacobian 1060 times the secant; the running torque (0.154 N m) alike,
    20.2 σ for 1e-6 and 25.7 σ for +15 %. Over a 10 Hz record's windows, six changes of at most
    3e-6 scattered each level by 12 % (median over the levels; 1–42 %), while its slope
    d ln(level)/d ln(torque) fitted over seven values in ±20 % is 0.45 in median with 14 %
    residual scatter about that line: the norms were 17–36 σ for changes of 1e-6..3e-6 and
    21–43 σ for changes of 7–20 %.
    """
    model = ChainModel(str(_scenario(tmp_path)), (KEY, TIED), PATHS)
    y0 = _fresh(model, START)
    assert np.array_equal(_fresh(model, START), y0)
    sig = np.array([(SIGMA_REL_PEAK if "peak" in p else SIGMA_REL_RMS) for p in PATHS]) * np.abs(y0)
    assert np.all(np.isfinite(y0)) and np.all(sig > 0)

    def moved(value):
        return float(np.linalg.norm((_fresh(model, value) - y0) / sig))

    tiny = moved(START * (1.0 + 1e-6))
    h = FD_STEP * (BOUNDS[1] - BOUNDS[0])                 # the driver's step in the torque [N m]
    step = moved(START + h)
    signal = moved(TRUTH)
    assert tiny > 5.0, tiny
    assert tiny > 0.25 * signal, (tiny, signal)
    assert step / h > 100.0 * signal / (TRUTH - START), (step, h, signal)


@pytest.mark.slow
def test_a_fit_of_the_drum_friction_from_phase_levels_says_it_is_not_a_fit(tmp_path):
    """A flight record (10 Hz gyro rates with the scenario's gyro noise, and the sun channel)
    simulated with the drums' breakaway torque 15 % above the scenario's, calibrated from the
    scenario's value (both wings tied). A recovery would give an estimate with an uncertainty,
    within 2 of it and 5 % (a third of the perturbation) of the truth; it does not exist
    (`test_phase_levels_are_chaotic_in_the_drum_friction`): the driver's forward and backward
    difference quotients at the estimate are unrelated (chaos over a step of 5e-5 of the
    value), and the fit says so: the torque is reported not smooth, with no uncertainty (not the
    tiny fake one a fit without the smoothness check gave, below). The fit is held to 2 least-squares
    iterations (each evaluation costs ~25 s), which keeps the test's cost down and is not what
    makes it fail: measured without the bound and before the smoothness check existed
    (2026-12-16), the fit took 16 evaluations, 400 s, and "converged" (xtol)
    at 0.200017 N m ± 8.2e-7 N m from the start 0.2 N m, with the truth 0.23 N m 36 000 of those
    standard deviations away and no warning."""
    import pandas as pd

    from jitterlab.calibration import chain_record, run_calibration
    from jitterlab.chain import RUNNERS, run_chain
    from jitterlab.config import load_scenario

    scenario = _scenario(tmp_path)
    sc = load_scenario(scenario, overrides={KEY: TRUTH, TIED: TRUTH})
    res = run_chain(sc, runners={s: RUNNERS[s] for s in ("orbit", "thermal", "loads", "structure", "control")})
    pd.DataFrame(chain_record(res, sc, rate_hz=10.0, seed=3)).to_parquet(tmp_path / "flight.parquet")
    obs = tmp_path / "obs.toml"
    obs.write_text('[phase_levels]\nfile = "flight.parquet"\n', encoding="utf-8")
    fit = tmp_path / "fit.toml"
    fit.write_text(f'[[parameter]]\nkey = "{KEY}"\ntied = ["{TIED}"]\n'
                   f'bounds = ["{BOUNDS[0]} N*m", "{BOUNDS[1]} N*m"]\n', encoding="utf-8")
    cal, _, _ = run_calibration(scenario, obs, fit, max_nfev=2)
    unc = float(cal.uncertainty[0])
    assert not np.isfinite(unc), (cal.estimate, unc)
    assert any("not a smooth function" in w and KEY.rsplit(".", 1)[-1] in w for w in cal.warnings), cal.warnings
