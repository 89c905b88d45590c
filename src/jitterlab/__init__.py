"""jitterlab: spacecraft pointing jitter caused by flexible appendages.

The stages of the chain, one module or sub-package each (see docs/design.md):

=============  ==================================================================
orbit          circular orbit, beta angle, conical shadow (umbra/penumbra), fluxes
thermal        thermal network solver; BI-STEM boom cross-section; shields
loads          thermoelastic tip forces; stick-slip of drum and spreader bar
structure      beam FE, Craig-Bampton, coupling to the rigid telescope, modal response
control        plant, PID and compensators, margins, closed-loop simulation
pointing       line-of-sight jitter metrics against the requirement
telemetry      readers, attitude, spectra, beats, modal identification, events
diagnose       candidate-source catalog + evidence -> ranked verdicts
chain          the orchestrator (scenario -> all stages)
sweep          parameter sweeps / Monte Carlo on Dask
report         figures and the self-contained HTML report
config         scenario TOML -> validated frozen dataclasses (SI)
=============  ==================================================================

Sub-modules are imported on first attribute access (``jitterlab.orbit``), so ``import
jitterlab`` stays cheap.
"""

from __future__ import annotations

import importlib

from jitterlab._version import __version__

__all__ = ["__version__", "load_scenario"]

_SUBMODULES = {"orbit", "thermal", "loads", "structure", "control", "pointing", "telemetry", "diagnose",
               "chain", "sweep", "report", "config", "modal", "units", "errors", "io", "constants",
               "simulate"}


def load_scenario(name_or_path="hst-1990", overrides=None):
    """Load and validate a scenario (see `jitterlab.config.load_scenario`)."""
    from jitterlab.config import load_scenario as _load

    return _load(name_or_path, overrides)


def __getattr__(name):
    if name in _SUBMODULES:
        return importlib.import_module(f"jitterlab.{name}")
    raise AttributeError(f"module 'jitterlab' has no attribute {name!r}")
