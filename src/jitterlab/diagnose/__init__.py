"""Diagnosis: which candidate source caused a disturbance seen in gyro telemetry.

The paper's "Determination of Disturbance Source" as software: a catalog of candidate sources
(what each could and could not produce), evidence from the telemetry, and a ranked, explained
verdict per source (``consistent``, ``eliminated`` or ``undetermined``).

Modules
-------
catalog    TOML catalog format, validation, built-in catalogs (``hst``)
evidence   evidence from a telemetry record and/or the ``analyze --json`` document
engine     the tests, verdicts and ranking (`diagnose`)
report     the diagnosis as an HTML fragment (`render_html`)

Offers
------
load_catalog, builtin_catalogs, Catalog, Source
Series, Evidence, read_series, series_from_arrays, evidence_from_series, evidence_from_analysis
diagnose, Diagnosis, SourceVerdict, Check
render_html
evidence_from_file(path)               telemetry analyze + record -> Evidence
diagnose_file(path, catalog="hst")     read + evidence + diagnose, one call
run_stage(scenario, upstream)          the chain's entry point -> `DiagnoseStage`

References
----------
Foster, Tinker, Nurre & Till, "Solar-Array-Induced Disturbance of the Hubble Space Telescope
Pointing System", J. Spacecraft and Rockets 32(4), 1995 (NASA TP-3556).

Examples
--------
>>> import numpy as np
>>> from jitterlab.diagnose import diagnose, evidence_from_series, load_catalog, series_from_arrays
>>> t = np.arange(0.0, 2000.0, 0.2)
>>> rate = 1e-9 * np.random.default_rng(2).standard_normal((3, t.size))
>>> rate[0] += 2e-8 * np.sin(2 * np.pi * 1.4 * t)
>>> d = diagnose(evidence_from_series(series_from_arrays(t, rate)), load_catalog("hst"))
>>> d.verdict("data_recorders").verdict, d.verdict("solar_arrays").verdict
('consistent', 'eliminated')
"""

from __future__ import annotations

import dataclasses
from typing import Any

from typing import TYPE_CHECKING

from jitterlab.diagnose.catalog import Catalog, Source, builtin_catalogs, load_catalog
from jitterlab.errors import InputError

if TYPE_CHECKING:  # the engine and evidence modules (scipy.signal, ndimage) load on first use
    from jitterlab.diagnose.engine import Check, Diagnosis, SourceVerdict, diagnose
    from jitterlab.diagnose.evidence import (Evidence, Series, evidence_from_analysis, evidence_from_series,
                                             read_series, series_from_arrays)
    from jitterlab.diagnose.report import render_html

#: Attribute -> submodule, imported on first access (PEP 562): loading a scenario reads the
#: `[diagnosis]` table through `jitterlab.diagnose.catalog` without importing scipy.signal.
_LAZY = {
    "Check": "engine", "Diagnosis": "engine", "SourceVerdict": "engine", "diagnose": "engine",
    "Evidence": "evidence", "Series": "evidence", "evidence_from_analysis": "evidence",
    "evidence_from_series": "evidence", "read_series": "evidence", "series_from_arrays": "evidence",
    "render_html": "report",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f"jitterlab.diagnose.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'jitterlab.diagnose' has no attribute {name!r}")

__all__ = [
    "Catalog",
    "Source",
    "load_catalog",
    "builtin_catalogs",
    "Series",
    "Evidence",
    "read_series",
    "series_from_arrays",
    "evidence_from_series",
    "evidence_from_analysis",
    "diagnose",
    "Diagnosis",
    "SourceVerdict",
    "Check",
    "render_html",
    "evidence_from_file",
    "diagnose_file",
    "DiagnoseStage",
    "run_stage",
]


def evidence_from_file(path, rate_unit: str = "rad/s", gyro_axes=None, identify_modes: bool = True) -> Evidence:
    """Evidence of a telemetry file: the forensics stage's analysis plus the record itself.

    Runs `jitterlab.telemetry.analyze` (peaks, beats, events and, with `identify_modes`, ERA/SSI
    modes whose damping is the decay evidence) and keeps the record for the time-domain tests.
    """
    import dataclasses as _dc

    from jitterlab.diagnose.evidence import evidence_from_analysis, series_from_telemetry
    from jitterlab.telemetry.analyze import analyze
    from jitterlab.telemetry.readers import read_telemetry_and_frame

    tel, raw = read_telemetry_and_frame(path, rate_unit=rate_unit, gyro_axes=gyro_axes)  # one read
    an = analyze(tel, identify_modes=identify_modes)
    # the same usable samples as the forensics stage (manoeuvres and their settling masked)
    series, warnings = series_from_telemetry(tel, path, mask=an.events.usable, frame=raw)
    ev = evidence_from_analysis(an.summary, series, where=str(path))
    extra = tuple(w for w in warnings if w not in ev.warnings)
    return _dc.replace(ev, warnings=ev.warnings + extra)


def diagnose_file(path, catalog: str | Catalog = "hst", rate_unit: str = "rad/s", gyro_axes=None,
                  identify_modes: bool = True) -> Diagnosis:
    """Read a telemetry file, gather the evidence (`evidence_from_file`) and diagnose it.

    Raises
    ------
    InputError
        Unreadable or invalid telemetry, unknown or invalid catalog.
    """
    from jitterlab.diagnose.engine import diagnose

    cat = catalog if isinstance(catalog, Catalog) else load_catalog(catalog)
    return diagnose(evidence_from_file(path, rate_unit, gyro_axes, identify_modes), cat)


@dataclasses.dataclass(frozen=True)
class DiagnoseStage:
    """Result of the diagnosis stage of the chain.

    Attributes
    ----------
    diagnosis : Diagnosis
    summary : dict
        ``Diagnosis.to_dict()``: the ``diagnose`` part of ``summary.json``.
    html : str
        `render_html` fragment for the report.
    dataset : None
        The diagnosis has no time history of its own.
    """

    diagnosis: Diagnosis
    summary: dict
    html: str
    dataset: Any = None


def _series_from_dataset(ds) -> Series:
    import numpy as np

    from jitterlab.diagnose.evidence import series_from_arrays

    tname = "t" if "t" in ds.coords or "t" in ds else ("time" if "time" in ds.coords else None)
    if tname is None or not all(v in ds for v in ("v1", "v2", "v3")):
        raise InputError("diagnose: the upstream telemetry dataset needs a 't' (or 'time') coordinate and v1, v2, v3")
    t = np.asarray(ds[tname].values, dtype=float)
    rate = np.vstack([np.asarray(ds[v].values, float) for v in ("v1", "v2", "v3")])
    sun = np.asarray(ds["sun"].values, float) if "sun" in ds else None
    tq = (np.vstack([np.asarray(ds[f"torque_v{i}"].values, float) for i in (1, 2, 3)])
          if all(f"torque_v{i}" in ds for i in (1, 2, 3)) else None)
    skip = {"v1", "v2", "v3", "sun", "torque_v1", "torque_v2", "torque_v3", tname}
    ctx = {str(k): np.asarray(ds[k].values, float) for k in ds.data_vars
           if k not in skip and ds[k].dims == ds["v1"].dims}
    return series_from_arrays(t, rate, sun=sun, torque_B=tq, context=ctx, where="upstream telemetry")


def run_stage(scenario, upstream: dict) -> DiagnoseStage:
    """The chain's diagnosis stage: diagnose the simulated telemetry of an upstream stage.

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
        Unused beyond provenance (the catalog is the built-in ``hst``; HST is the reference).
    upstream : dict
        Stage name -> result; the first result whose ``dataset`` has ``v1, v2, v3`` on a time
        coordinate (the telemetry schema) is diagnosed.

    Raises
    ------
    InputError
        No upstream result carries telemetry.
    """
    from jitterlab.diagnose.engine import diagnose
    from jitterlab.diagnose.evidence import evidence_from_series
    from jitterlab.diagnose.report import render_html

    for name in ("telemetry", "simulate", "pointing", "control"):
        res = upstream.get(name)
        ds = getattr(res, "dataset", None)
        if ds is not None and all(v in ds for v in ("v1", "v2", "v3")):
            d = diagnose(evidence_from_series(_series_from_dataset(ds)), load_catalog("hst"))
            return DiagnoseStage(diagnosis=d, summary=d.to_dict(), html=render_html(d))
    raise InputError("diagnose: no upstream stage produced telemetry (v1, v2, v3 on a time axis)")
