"""The orchestrator: runs the stages of the chain in order for one scenario.

Only sequencing lives here, no physics: each stage is a function from the scenario and the
upstream results to that stage's result object, defined in the stage's own module. A stage
whose module has not landed yet is listed in `ChainResult.missing` and skipped, so that
``jitterlab run`` always does what exists and says what does not.

Offers
------
STAGES          the stage names, in order
ChainResult     one documented field per stage
run_chain       run every available stage for a scenario
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from jitterlab.config import Scenario

__all__ = ["STAGES", "ChainResult", "run_chain", "OrbitStage"]

STAGES = ("orbit", "thermal", "loads", "structure", "control", "pointing")


@dataclasses.dataclass(frozen=True)
class OrbitStage:
    """Result of the orbit stage.

    Attributes
    ----------
    geometry : jitterlab.orbit.OrbitGeometry
    illumination : xarray.Dataset
        ``f`` (visible solar-disk fraction) and ``psi`` [rad] over one orbit from orbital noon,
        on a grid refined through the penumbra.
    summary : dict
        The ``orbit`` part of ``summary.json`` (`jitterlab.orbit.orbit_summary`).
    """

    geometry: Any
    illumination: xr.Dataset
    summary: dict


def _run_orbit(scenario: Scenario, upstream: dict) -> OrbitStage:
    from jitterlab.orbit import orbit_geometry, orbit_summary, sun_earth_angle, time_grid

    geom = orbit_geometry(scenario.require("orbit"))
    t = time_grid(geom, 0.0, geom.period, dt=10.0, dt_fine=0.25)
    ds = xr.Dataset(
        {
            "f": ("time", geom.visible_fraction(t), {"units": "1", "long_name": "visible fraction of the solar disk"}),
            "psi": ("time", sun_earth_angle(geom.orbit_angle(t), geom.beta), {"units": "rad",
                                                                               "long_name": "Earth-centre to Sun angle"}),
        },
        coords={"time": ("time", t, {"units": "s", "long_name": "time from orbital noon"})},
    )
    return OrbitStage(geometry=geom, illumination=ds, summary=orbit_summary(geom))


#: Stage name -> runner. Stages that have not landed are absent and reported as missing.
RUNNERS: dict[str, Callable[[Scenario, dict], Any]] = {"orbit": _run_orbit}


@dataclasses.dataclass(frozen=True)
class ChainResult:
    """Everything one run of the chain produced, one field per stage (None if not run).

    Attributes
    ----------
    scenario : Scenario
    orbit : OrbitStage or None
    thermal, loads, structure, control, pointing : stage results or None
    missing : tuple of str
        Stages of `STAGES` that this version could not run (not implemented yet).
    """

    scenario: Scenario
    orbit: Any = None
    thermal: Any = None
    loads: Any = None
    structure: Any = None
    control: Any = None
    pointing: Any = None
    missing: tuple[str, ...] = ()

    def summary(self) -> dict:
        """The ``summary.json`` document (``run --json``)."""
        out: dict = {"scenario": self.scenario.name}
        for name in STAGES:
            res = getattr(self, name)
            if res is not None:
                out[name] = res.summary
        out["stages_missing"] = list(self.missing)
        return out

    def dataset(self) -> xr.Dataset:
        """All time histories of the run as one Dataset (``results.nc``), prefixed by stage."""
        parts = []
        for name in STAGES:
            res = getattr(self, name)
            ds = getattr(res, "illumination", None) if name == "orbit" else getattr(res, "dataset", None)
            if isinstance(ds, xr.Dataset):
                parts.append(ds.rename({v: f"{name}_{v}" for v in ds.data_vars})
                             .rename({d: f"{name}_{d}" for d in ds.dims}))
        merged = xr.merge(parts, compat="no_conflicts", join="outer") if parts else xr.Dataset()
        merged.attrs.update({"scenario": self.scenario.name, "source": self.scenario.source,
                             "stages_missing": ",".join(self.missing) or "none"})
        return merged


def run_chain(scenario: Scenario, on_stage: Callable[[str], None] | None = None) -> ChainResult:
    """Run every available stage of the chain for `scenario`, in the order of `STAGES`.

    Parameters
    ----------
    scenario : Scenario
    on_stage : callable, optional
        Called with each stage name as it starts (progress reporting).
    """
    results: dict[str, Any] = {}
    missing = []
    for name in STAGES:
        runner = RUNNERS.get(name)
        if runner is None:
            missing.append(name)
            continue
        if on_stage is not None:
            on_stage(name)
        results[name] = runner(scenario, results)
    return ChainResult(scenario=scenario, missing=tuple(missing), **results)


def _finite(x) -> bool:
    return bool(np.all(np.isfinite(x)))
