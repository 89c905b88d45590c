"""The orchestrator: runs the stages of the chain in order for one scenario.

Only sequencing lives here, no physics: each stage is a function ``run_stage(scenario,
upstream) -> result`` defined in the stage's own module (``jitterlab.<stage>``), where
`upstream` maps the names of the stages already run to their results. A stage whose module has
not landed yet (or does not import), or whose upstream stages did not run, is listed in
`ChainResult.missing` and skipped, so that ``jitterlab run`` always does what exists and says
what does not.

Offers
------
STAGES          the stage names, in order
REQUIRES        stage -> the upstream stages it needs
RUNNERS         stage -> runner, for the stages that are available in this installation
ChainResult     one documented field per stage
run_chain       run every available stage for a scenario (optionally up to a given stage)
rerun           the same run with overrides, recomputing only the later stages
available_runners   stage -> runner, discovered now (``jitterlab.<stage>.run_stage``)
run_telemetry   the run's own simulated telemetry (what the two below read)
diagnose_run    diagnosis of the run's own simulated telemetry (simulate -> diagnose)
analyze_run     forensics of that telemetry and the structure modes it recovers
body_rates      the run's body-rate history (closed loop, else open loop)
dominant_frequencies   largest spectral line per axis of those rates
jitter_profile  the windowed LOS rms over the orbit with the terminator times (summary key)
attitude_bands  third-octave band rms of the closed-loop attitude (summary key)
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import importlib
import importlib.util
import types
from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from jitterlab.config import Scenario
from jitterlab.display import StageResult
from jitterlab.errors import InputError

__all__ = ["STAGES", "REQUIRES", "RUNNERS", "ChainResult", "run_chain", "OrbitStage", "available_runners", "LazyStage", "StageUnavailable", "diagnose_run", "analyze_run", "run_telemetry", "rerun", "with_overrides",
           "body_rates", "dominant_frequencies", "transition_peaks", "jitter_profile", "attitude_bands",
]

from jitterlab.constants import STAGES  # noqa: E402 (one definition, importable without the chain)

#: Upstream stages each stage needs; a stage is skipped (reported missing) without them.
REQUIRES: dict[str, tuple[str, ...]] = {
    "orbit": (),
    "thermal": ("orbit",),
    "loads": ("orbit",),
    "structure": (),
    "control": ("structure",),
    "pointing": ("control",),
}

#: Scenario tables each stage cannot run without (the others have usable defaults).
_NEEDS_TABLES = {"orbit": ("orbit",), "thermal": ("thermal", "spacecraft"), "loads": ("loads", "spacecraft"),
                 "structure": ("spacecraft",), "control": ("control",)}


@dataclasses.dataclass(frozen=True, repr=False)
class OrbitStage(StageResult):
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

    @property
    def dataset(self) -> xr.Dataset:
        """The illumination history (the common ``dataset`` name of every stage result)."""
        return self.illumination


def _run_orbit(scenario: Scenario, upstream: dict) -> OrbitStage:
    from jitterlab.orbit import orbit_summary, scenario_orbit_geometry, sun_earth_angle, time_grid

    geom = scenario_orbit_geometry(scenario)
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


class StageUnavailable(Exception):
    """A stage module exists but cannot be used (does not import, or has no ``run_stage``)."""


@dataclasses.dataclass(frozen=True)
class LazyStage:
    """``jitterlab.<name>.run_stage``, imported on first use.

    Importing every stage (python-control, numba kernels, ...) costs seconds; a sweep worker
    that only needs the orbit stage should not pay it, and a stage module that is being
    written must not break the others.
    """

    name: str

    def resolve(self) -> Callable[[Scenario, dict], Any]:
        """The stage's ``run_stage``; `StageUnavailable` naming the cause if it cannot be had."""
        try:
            mod = importlib.import_module(f"jitterlab.{self.name}")
        except Exception as exc:  # a stage being written must not break `jitterlab run`
            raise StageUnavailable(f"{type(exc).__name__}: {exc}") from None
        fn = getattr(mod, "run_stage", None)
        if not callable(fn):
            raise StageUnavailable(f"jitterlab.{self.name} has no run_stage")
        return fn

    def __call__(self, scenario: Scenario, upstream: dict):
        return self.resolve()(scenario, upstream)


def available_runners() -> tuple[dict[str, Callable[[Scenario, dict], Any]], dict[str, str]]:
    """Discover the stages now, importing them: ``jitterlab.<stage>.run_stage`` for each.

    Returns
    -------
    runners : dict
        Stage name -> runner; the orbit stage is this module's `_run_orbit`.
    import_errors : dict
        Stage name -> why its module exists but cannot be used. Absent modules are not errors.
    """
    out: dict[str, Callable[[Scenario, dict], Any]] = {"orbit": _run_orbit}
    errors: dict[str, str] = {}
    for name in STAGES[1:]:
        try:
            out[name] = LazyStage(name).resolve()
        except StageUnavailable as exc:
            if importlib.util.find_spec(f"jitterlab.{name}") is not None:
                errors[name] = str(exc)
    return out, errors


def _lazy_runners() -> dict[str, Callable[[Scenario, dict], Any]]:
    out: dict[str, Callable[[Scenario, dict], Any]] = {"orbit": _run_orbit}
    for name in STAGES[1:]:
        if importlib.util.find_spec(f"jitterlab.{name}") is not None:
            out[name] = LazyStage(name)
    return out


#: Stage name -> runner (read-only): the orbit stage, and a `LazyStage` for every stage module
#: present in this installation (imported when first run). Stages that have not landed are absent.
RUNNERS = types.MappingProxyType(_lazy_runners())


@dataclasses.dataclass(frozen=True, repr=False)
class ChainResult:
    """Everything one run of the chain produced, one field per stage (None if not run).

    Attributes
    ----------
    scenario : Scenario
        The validated scenario the chain ran.
    orbit : OrbitStage or None
        Orbit geometry, eclipse times and the illumination history.
    thermal : jitterlab.thermal result or None
        Boom temperatures and gradients over the orbit (``summary``: ``max_gradient_K`` ...).
    loads : jitterlab.loads result or None
        Thermal tip forces and stick-slip loads on the modal model's load DOFs.
    structure : jitterlab.structure result or None
        Coupled free-free modes (``.model``: a `jitterlab.modal.ModalModel`).
    control : jitterlab.control result or None
        Controller margins and the closed-loop attitude/rate/torque histories.
    pointing : jitterlab.pointing.PointingStage or None
        Jitter metrics of the closed-loop attitude against the requirement.
    missing : tuple of str
        Stages of `STAGES` that were not run: not available in this installation, beyond
        ``until``, lacking an upstream stage, or lacking their scenario table.
    why_missing : Mapping
        Stage -> why it was not run (``summary.json`` key ``stages_missing_reasons``).
    """

    scenario: Scenario
    orbit: Any = None
    thermal: Any = None
    loads: Any = None
    structure: Any = None
    control: Any = None
    pointing: Any = None
    missing: tuple[str, ...] = ()
    why_missing: Any = dataclasses.field(default_factory=dict)

    def summary(self) -> dict:
        """The ``summary.json`` document (``run --json``): a new copy on each call of the one
        computed on the first (the result's fields do not change).

        Keys: ``scenario``, ``description``, ``scenario_source``, ``scenario_hash``
        (`jitterlab.provenance.scenario_hash` of the resolved scenario), ``jitterlab_version``;
        one key per stage that ran with that stage's ``summary`` (the structure stage's modes
        moved to the top-level ``modes``, per DESIGN.md, and not repeated under
        ``structure``; the control block's copy of the attitude rms/peak left to
        ``pointing``); the pointing stage's ``dominant_frequencies_hz`` lifted to the top
        level, else `dominant_frequencies`;
        ``transition_peak_arcsec`` (`transition_peaks`); ``jitter_profile`` (`jitter_profile`);
        ``attitude_band_rms_arcsec`` (`attitude_bands`);
        ``stages_missing`` and ``stages_missing_reasons``.
        """
        import copy

        return copy.deepcopy(self._summary)

    @functools.cached_property
    def _summary(self) -> dict:
        from jitterlab.provenance import jitterlab_version, scenario_hash

        out: dict = {"scenario": self.scenario.name, "description": self.scenario.description,
                     "scenario_source": self.scenario.source, "scenario_hash": scenario_hash(self.scenario),
                     "jitterlab_version": jitterlab_version()}
        for name in STAGES:
            res = getattr(self, name)
            if res is None:
                continue
            summ = dict(res.summary)
            if name == "structure" and "modes" in summ:
                out["modes"] = summ.pop("modes")  # top level only (DESIGN.md), not twice
            if "dominant_frequencies_hz" in summ and "dominant_frequencies_hz" not in out:
                out["dominant_frequencies_hz"] = summ.pop("dominant_frequencies_hz")
            out[name] = summ
        sim = (out.get("control") or {}).get("simulation")
        if isinstance(sim, dict) and "pointing" in out:
            # the pointing block states the attitude's rms and peak; the control block keeps the
            # rest of its simulation record
            out["control"] = {**out["control"], "simulation": {k: v for k, v in sim.items() if k not in
                                                               ("peak_attitude_arcsec", "rms_attitude_arcsec")}}
        if "dominant_frequencies_hz" not in out:
            dom = dominant_frequencies(self)
            if dom is not None:
                out["dominant_frequencies_hz"] = dom
        tp = transition_peaks(self)
        if tp is not None:
            out["transition_peak_arcsec"] = tp
        prof = jitter_profile(self)
        if prof is not None:
            out["jitter_profile"] = prof
        bands = attitude_bands(self)
        if bands is not None:
            out["attitude_band_rms_arcsec"] = bands
        out["stages_missing"] = list(self.missing)
        out["stages_missing_reasons"] = dict(self.why_missing)
        return out

    def __repr__(self) -> str:
        ran = [n for n in STAGES if getattr(self, n) is not None]
        head = f"ChainResult(scenario={self.scenario.name!r}, stages run: {', '.join(ran) or 'none'}"
        if self.missing:
            head += f"; not run: {', '.join(self.missing)}"
        p = getattr(self.pointing, "summary", None) or {}
        if "worst_window_rms_arcsec" in p:
            head += (f"; worst {p.get('window_s', 0):g}-s window rms {p['worst_window_rms_arcsec']:.3g} arcsec, "
                     f"{100 * p.get('fraction_within_requirement', float('nan')):.1f} % within requirement")
        return head + ")"

    def _repr_html_(self) -> str:
        import html

        rows = []
        for n in STAGES:
            r = getattr(self, n)
            txt = repr(r) if r is not None else f"not run: {self.why_missing.get(n, '')}"
            rows.append(f"<tr><td><code>.{n}</code></td><td>{html.escape(txt)}</td></tr>")
        return (f"<div><b>ChainResult</b> of scenario <code>{html.escape(self.scenario.name)}</code>"
                f"<table>{''.join(rows)}</table><p><code>.summary()</code>, <code>.to_pandas()</code>, "
                "<code>.to_xarray()</code>; each stage: <code>.to_pandas()</code>, <code>.to_xarray()</code>"
                "</p></div>")

    def to_pandas(self):
        """The summary's numbers and labels as a `pandas.Series` indexed by dotted key
        (``pointing.rms_arcsec.V2`` ...); lists of tables (modes, events) are in `summary`."""
        import pandas as pd

        from jitterlab.display import flat_summary

        return pd.Series(flat_summary(self.summary()), dtype=object, name=self.scenario.name)

    def to_xarray(self) -> xr.DataTree:
        """The run as an `xarray.DataTree`, one group per stage (`to_datatree`, what results.nc holds)."""
        return self.to_datatree()

    def to_datatree(self, history: str | None = None) -> xr.DataTree:
        """The run as a CF-1.10 `xarray.DataTree`, one group per stage: what ``results.nc`` holds
        (`jitterlab.netcdf.cf_datatree`)."""
        from jitterlab.netcdf import cf_datatree

        return cf_datatree(self, history=history)

    def dataset(self) -> xr.Dataset:
        """All time histories of the run as one flat Dataset, prefixed by stage (in memory).

        Variables and dimensions of stage ``s`` are renamed ``s_<name>`` so that stages with
        different time grids coexist. ``results.nc`` holds the CF-conventional form with one
        group per stage instead (`to_datatree`).
        """
        parts = []
        attrs: dict = {}
        for name in STAGES:
            ds = getattr(getattr(self, name), "dataset", None)
            if isinstance(ds, xr.Dataset):
                ds = ds.drop_vars([v for v in ds.data_vars if ds[v].dtype.kind in "OU"] or [])
                renames = {v: f"{name}_{v}" for v in ds.variables}
                parts.append(ds.rename(renames))
                attrs.update({f"{name}_{k}": _netcdf_attr(v) for k, v in ds.attrs.items()})
        merged = xr.merge(parts, compat="no_conflicts", join="outer") if parts else xr.Dataset()
        merged.attrs.clear()  # the first stage's attributes would otherwise pose as the run's
        merged.attrs.update(attrs)
        merged.attrs.update({"scenario": self.scenario.name, "source": self.scenario.source,
                             "stages_missing": ",".join(self.missing) or "none"})
        return merged


class _Upstream(dict):
    """The upstream results a stage runner receives. One still being computed beside the run (a
    `concurrent.futures.Future` given in `run_chain`'s ``reuse``) is waited for when the runner
    reads it, so a stage that does not read it runs at once."""

    def __getitem__(self, name):
        value = super().__getitem__(name)
        if isinstance(value, concurrent.futures.Future):
            value = value.result()
            super().__setitem__(name, value)
        return value

    def get(self, name, default=None):
        return self[name] if name in self else default

    def values(self):
        return [self[name] for name in self]

    def items(self):
        return [(name, self[name]) for name in self]


def run_chain(scenario: Scenario, on_stage: Callable[[str], None] | None = None, *,
              until: str | None = None, runners: dict | None = None,
              reuse: dict | None = None, cache=None) -> ChainResult:
    """Run every available stage of the chain for `scenario`, in the order of `STAGES`.

    Parameters
    ----------
    scenario : Scenario
    on_stage : callable, optional
        Called with each stage name as it starts (progress reporting).
    until : str, optional
        Last stage to run (e.g. ``"thermal"`` for a sweep over thermal parameters).
    runners : dict, optional
        Stage -> runner (default `RUNNERS`); lets a caller substitute a stage.
    reuse : dict, optional
        Stage -> an already computed result to take as is instead of running the stage (see
        `rerun`); the caller vouches that it belongs to this scenario. A
        `concurrent.futures.Future` of one is waited for only when a later stage reads it (and
        before returning): e.g. the control stage flying the mechanisms itself runs beside the
        loads stage.
    cache : jitterlab.cache.StageCache, optional
        Read each stage's result from this on-disk cache when it holds one for the stage's key
        (the content of the scenario tables it reads and of its upstream stages' keys), and
        store what is computed; a hit is a `jitterlab.cache.CachedStage`. None: no cache.

    Returns
    -------
    ChainResult

    Examples
    --------
    >>> from jitterlab.config import load_scenario
    >>> r = run_chain(load_scenario("hst-1990"), until="orbit")
    >>> round(r.summary()["orbit"]["period_s"] / 60, 1), r.missing[:1]
    (96.9, ('thermal',))
    """
    if until is not None and until not in STAGES:
        raise InputError(f"until: expected one of {', '.join(STAGES)}, got {until!r}")
    runners = RUNNERS if runners is None else runners
    last = STAGES.index(until) if until is not None else len(STAGES) - 1
    results: dict[str, Any] = {}
    why: dict[str, str] = {}
    keys: dict[str, str | None] = {}
    for k, name in enumerate(STAGES):
        runner = runners.get(name)
        lacking = [r for r in REQUIRES.get(name, ()) if r not in results]
        if reuse and reuse.get(name) is not None and k <= last:
            if cache is not None:  # its key still enters the later stages' keys
                from jitterlab.cache import _stage_key

                keys[name] = _stage_key(name, scenario, keys, present=results)
            results[name] = reuse[name]
        elif k > last:
            why[name] = f"after until={until!r}"
        elif runner is None:
            why[name] = "not available in this version"
        elif lacking:
            why[name] = f"needs {', '.join(lacking)}"
        elif any(getattr(scenario, t, None) is None for t in _NEEDS_TABLES.get(name, ())):
            absent = [t for t in _NEEDS_TABLES[name] if getattr(scenario, t, None) is None]
            why[name] = f"the scenario has no [{absent[0]}] table"
        else:
            key = None
            if cache is not None:  # a hit needs no stage module (python-control, numba kernels)
                from jitterlab.cache import _stage_key

                keys[name] = key = _stage_key(name, scenario, keys, present=results)
                hit = cache.load(name, key)
                if hit is not None:
                    if on_stage is not None:
                        on_stage(name)
                    results[name] = hit
                    continue
            if isinstance(runner, LazyStage):
                try:
                    runner = runner.resolve()
                except StageUnavailable as exc:
                    why[name] = f"not available in this version ({exc})"
                    continue
            if on_stage is not None:
                on_stage(name)
            results[name] = runner(scenario, _Upstream(results))
            if cache is not None:
                cache.store(name, key, results[name])
    results = dict(_Upstream(results).items())
    return ChainResult(scenario=scenario, missing=tuple(why), why_missing=types.MappingProxyType(why), **results)


def with_overrides(scenario: Scenario, overrides: dict) -> Scenario:
    """`scenario` with dotted-key `overrides` applied (the scenario `rerun` flies)."""
    from jitterlab.config import apply_overrides, scenario_from_raw

    raw = apply_overrides(scenario.raw, overrides, where=f"{scenario.source} (overrides)")
    return scenario_from_raw(raw, scenario.source, scenario.name)


def rerun(result: ChainResult, overrides: dict, from_stage: str = "control",
          on_stage: Callable[[str], None] | None = None, until: str | None = None,
          cache=None) -> ChainResult:
    """The same run with scenario `overrides`, recomputing only `from_stage` and after.

    The stages before `from_stage` are reused as they are, so the overrides must only concern
    `from_stage` and later stages (e.g. ``{"control.active": "phase3"}`` with the default
    ``from_stage="control"``: the same loads flown with another controller). `cache` as for
    `run_chain`.

    Examples
    --------
    >>> from jitterlab.config import load_scenario
    >>> r = run_chain(load_scenario("hst-1990"), until="orbit")
    >>> r2 = rerun(r, {"orbit.beta": "30 deg"}, from_stage="orbit", until="orbit")
    >>> round(r2.summary()["orbit"]["beta_deg"]), r2.orbit is r.orbit
    (30, False)
    """
    if from_stage not in STAGES:
        raise InputError(f"from_stage: expected one of {', '.join(STAGES)}, got {from_stage!r}")
    sc = with_overrides(result.scenario, overrides)
    keep = STAGES[: STAGES.index(from_stage)]
    return run_chain(sc, on_stage, until=until, reuse={n: getattr(result, n) for n in keep}, cache=cache)


def body_rates(result: ChainResult):
    """The run's body-rate history: ``(t [s], rates (3, n) [rad/s], kind)`` or None.

    The control stage's closed-loop ``rate_V1..3`` (or the time derivative of its
    ``attitude_V1..3``), kind ``"closed loop"``; without a control stage, the loads stage's
    open-loop c.g. ``orbit_rate``, kind ``"open loop"``.
    """
    ds = getattr(result.control, "dataset", None)
    if isinstance(ds, xr.Dataset) and "time" in ds.coords:
        t = np.asarray(ds["time"].values, dtype=float)
        if all(f"rate_{a}" in ds for a in ("V1", "V2", "V3")):
            return t, np.vstack([np.asarray(ds[f"rate_{a}"].values, float) for a in ("V1", "V2", "V3")]), "closed loop"
        if all(f"attitude_{a}" in ds for a in ("V1", "V2", "V3")):
            att = np.vstack([np.asarray(ds[f"attitude_{a}"].values, float) for a in ("V1", "V2", "V3")])
            return t, np.gradient(att, t, axis=1), "closed loop"
    ds = getattr(result.loads, "dataset", None)
    if isinstance(ds, xr.Dataset) and "orbit_rate" in ds:
        da = ds["orbit_rate"].transpose("time", ...)
        return np.asarray(ds["time"].values, float), np.asarray(da.values, float).T, "open loop"
    return None


def transition_peaks(result: ChainResult) -> dict | None:
    """Largest closed-loop attitude excursion [arcsec] per axis within the terminator
    transitions (samples the control stage labels ``phase == "transition"``), about each axis'
    mean over those samples: the paper's "transition disturbances of 0.1-0.2 arcsec".

    None when the control history has no phase labels or no transition samples.
    """
    from jitterlab.constants import ARCSEC

    ds = getattr(result.control, "dataset", None)
    if not isinstance(ds, xr.Dataset) or "phase" not in ds:
        return None
    m = np.asarray(ds["phase"].values).astype(str) == "transition"
    if not m.any() or not all(f"attitude_{a}" in ds for a in ("V1", "V2", "V3")):
        return None
    out = {}
    for a in ("V1", "V2", "V3"):
        x = np.asarray(ds[f"attitude_{a}"].values, float)[m]
        out[a] = float(np.max(np.abs(x - x.mean())) / ARCSEC)
    return out


def jitter_profile(result: ChainResult) -> dict | None:
    """The windowed LOS rms over the run, at window centres half a window apart, with the
    orbit's terminator times: what the paper's day/night pattern and terminator checks read.

    Sequencing only: `jitterlab.pointing.window_profile` of the pointing stage's
    ``los_window_rms``. Keys: ``window_s``, ``requirement_arcsec``, ``t_s`` and
    ``los_rms_arcsec`` (lists), ``period_s``, ``sunset_s`` and ``sunrise_s`` (the centre-line
    shadow entry and exit, times from orbital noon as the control history's; None without an
    eclipse), ``transition_s`` (the control stage's ``transition_duration``). None without a
    pointing history.
    """
    from jitterlab.constants import ARCSEC
    from jitterlab.pointing import window_profile

    ds = getattr(result.pointing, "dataset", None)
    summ = getattr(result.pointing, "summary", None) or {}
    if not isinstance(ds, xr.Dataset) or "los_window_rms" not in ds or "window_s" not in summ:
        return None
    t = np.asarray(ds["time"].values, dtype=float)
    w = float(summ["window_s"])
    tc, v = window_profile(t, np.asarray(ds["los_window_rms"].values, dtype=float), w)
    out: dict = {"window_s": w, "requirement_arcsec": summ.get("requirement_arcsec"),
                 "t_s": [float(x) for x in tc], "los_rms_arcsec": [float(x) / ARCSEC for x in v],
                 "period_s": None, "sunset_s": None, "sunrise_s": None, "transition_s": None}
    geom = getattr(result.orbit, "geometry", None)
    if geom is not None:
        e = geom.eclipse
        out["period_s"] = float(e.period)
        if e.shadow > 0:
            out["sunset_s"] = float(0.5 * (e.period - e.shadow))
            out["sunrise_s"] = float(0.5 * (e.period + e.shadow))
    ctrl = getattr(result.scenario, "control", None)
    if ctrl is not None:
        out["transition_s"] = float(ctrl.transition_duration)
    return out


def attitude_bands(result: ChainResult) -> dict | None:
    """Third-octave band rms [arcsec] of the closed-loop attitude about V1, V2, V3 (0.02 Hz up to
    5 Hz or the Nyquist frequency): how much of the pointing error each frequency band carries.

    Sequencing only: `jitterlab.pointing.band_rms` of the control stage's ``attitude_V*``.
    Keys: ``f_lo_hz``, ``f_hi_hz``, ``f_centre_hz`` and ``V1``, ``V2``, ``V3`` (lists). None
    without a uniformly sampled closed-loop attitude history.
    """
    from jitterlab.constants import ARCSEC
    from jitterlab.pointing import band_rms

    ds = getattr(result.control, "dataset", None)
    if not isinstance(ds, xr.Dataset) or "time" not in ds.coords or not all(
            f"attitude_{a}" in ds for a in ("V1", "V2", "V3")):
        return None
    t = np.asarray(ds["time"].values, dtype=float)
    dt = np.diff(t)
    if t.size < 64 or np.ptp(dt) > 1e-6 * np.median(dt) or t[-1] - t[0] < 100.0:
        return None
    out: dict = {}
    for a in ("V1", "V2", "V3"):
        b = band_rms(t, np.asarray(ds[f"attitude_{a}"].values, dtype=float), fraction=3, f_min=0.02, f_max=5.0)
        out.setdefault("f_lo_hz", b["f_lo_hz"])
        out.setdefault("f_hi_hz", b["f_hi_hz"])
        out.setdefault("f_centre_hz", b["f_centre_hz"])
        out[a] = [x / ARCSEC for x in b["rms"]]
    return out


def dominant_frequencies(result: ChainResult, f_min_hz: float = 0.02) -> dict | None:
    """Frequency [Hz] of the largest Welch-PSD peak of each body rate (`body_rates`) above
    `f_min_hz`, as a gyro spectrum shows it (paper: 0.1 Hz in V1/V2, 0.6 Hz in V3).

    Sequencing only: `jitterlab.telemetry.spectra.welch_psd` with its default 512-s segments.
    None when the run has no rate history or the telemetry package is unavailable.
    """
    hist = body_rates(result)
    if hist is None:
        return None
    try:
        from jitterlab.telemetry.spectra import default_nperseg, welch_psd
    except ImportError:
        return None
    t, rates, _ = hist
    dt = np.diff(t)
    if t.size < 32 or np.ptp(dt) > 1e-6 * np.median(dt):
        return None
    fs = 1.0 / float(np.median(dt))
    out = {}
    for k, a in enumerate(("V1", "V2", "V3")):
        f, p = welch_psd(rates[k], fs, default_nperseg(t.size, fs))
        m = f >= f_min_hz
        out[a] = float(f[m][np.argmax(p[m])]) if np.any(m) and np.max(p[m]) > 0 else None
    return out


def run_telemetry(result: ChainResult, *, rate_hz: float = 10.0, seed: int = 0):
    """The run's own simulated telemetry (`jitterlab.simulate.telemetry_from_chain`, noise
    included) that `diagnose_run` and `analyze_run` read: a pandas DataFrame, or None without a
    closed loop."""
    if getattr(result, "control", None) is None:
        return None
    from jitterlab.simulate import telemetry_from_chain

    return telemetry_from_chain(result, rate_hz=rate_hz, seed=seed)[0]


def analyze_run(result: ChainResult, *, rate_hz: float = 10.0, seed: int = 0, telemetry=None):
    """Telemetry forensics on the run's own simulated gyro telemetry, and which of the
    structure's modes it recovered.

    Sequencing only: `jitterlab.simulate.telemetry_from_chain` -> `jitterlab.telemetry`
    validation and `analyze` (modal identification included). `telemetry`: that record already
    simulated (`run_telemetry` of the same rate and seed), not simulated again.

    Returns
    -------
    dict or None
        ``modes`` (identified: axis, frequency_hz, damping_ratio, nearest_model_hz,
        relative_error), ``peaks_hz`` {axis: [f...]}, ``max_relative_error`` over the identified
        modes; None without a closed loop, a structure model or the telemetry package.
    """
    model = getattr(result.structure, "model", None)
    if getattr(result, "control", None) is None or model is None:
        return None
    try:
        from jitterlab.telemetry.analyze import analyze
        from jitterlab.telemetry.readers import validate_frame
    except ImportError:
        return None
    frame = run_telemetry(result, rate_hz=rate_hz, seed=seed) if telemetry is None else telemetry
    # Modes only: without the torque columns `analyze` skips its torque-to-rate transfer fit,
    # which costs most of its time and says nothing about the structure's modes.
    frame = frame.drop(columns=[c for c in frame.columns if c.startswith("torque_")])
    an = analyze(validate_frame(frame, source="simulated telemetry"))
    f_model = np.asarray(model.frequencies_hz)[~model.rigid_mask()]
    modes = []
    for m in an.summary.get("modes", []):
        f = m.get("frequency_hz")
        if f is None or f_model.size == 0:
            continue
        near = float(f_model[np.argmin(np.abs(f_model - f))])
        modes.append({**m, "nearest_model_hz": near, "relative_error": abs(f - near) / near})
    peaks = {a: [p["frequency_hz"] for p in v.get("peaks", [])] for a, v in an.summary.get("axes", {}).items()}
    f_id = np.array([m["frequency_hz"] for m in modes])
    lowest: list[float] = []  # the two lowest model frequencies more than 2 % apart (e.g. one per wing)
    for f in np.sort(f_model):
        if len(lowest) < 2 and all(abs(f - g) > 0.02 * g for g in lowest):
            lowest.append(float(f))
    recovered = {f"{f:.4f}": bool(f_id.size and np.min(np.abs(f_id - f)) <= 0.01 * f) for f in lowest}
    return {"modes": modes, "peaks_hz": peaks,
            "max_relative_error": max((m["relative_error"] for m in modes), default=None),
            "fraction_within_2pct": (float(np.mean([m["relative_error"] <= 0.02 for m in modes]))
                                     if modes else None),
            "lowest_modes_recovered_1pct": recovered,
            "warnings": list(an.summary.get("warnings", []))}


def diagnose_run(result: ChainResult, *, rate_hz: float = 10.0, seed: int = 0, catalog: str | None = None,
                 telemetry=None):
    """Diagnose a run's own simulated gyro telemetry, as a user would its flight telemetry.

    Sequencing only: `jitterlab.simulate.telemetry_from_chain` (noise included) ->
    `jitterlab.diagnose` evidence -> verdicts against `catalog`: a built-in name or TOML path,
    or ``"auto"`` (the scenario's own appendages and modes,
    `jitterlab.diagnose.catalog.catalog_from_scenario`); default: the scenario's
    ``[diagnosis] catalog``, else ``"auto"``. `telemetry`: that record already simulated
    (`run_telemetry` of the same rate and seed).

    Returns
    -------
    jitterlab.diagnose.Diagnosis or None
        None when the run has no closed-loop history or the diagnose package is unavailable.
    """
    try:
        from jitterlab.diagnose import diagnose, evidence_from_series, load_catalog, series_from_arrays
    except ImportError:
        return None
    if getattr(result, "control", None) is None:
        return None
    frame = run_telemetry(result, rate_hz=rate_hz, seed=seed) if telemetry is None else telemetry
    rates = frame[["v1", "v2", "v3"]].to_numpy().T
    torque = frame[["torque_v1", "torque_v2", "torque_v3"]].to_numpy().T if "torque_v1" in frame else None
    sun = frame["sun"].to_numpy() if "sun" in frame else None
    series = series_from_arrays(frame["t"].to_numpy(), rates, sun=sun, torque_B=torque, where="simulated telemetry")
    if catalog is None:
        catalog = getattr(result.scenario.diagnosis, "catalog", None) or "auto"
    if catalog == "auto":
        from jitterlab.diagnose.catalog import catalog_from_scenario

        structure = result.structure
        if structure is None:
            return None
        if getattr(structure, "system", None) is None:  # read back from the stage cache: rebuild it
            from jitterlab.structure import run_stage as structure_stage

            structure = structure_stage(result.scenario, {})
        cat = catalog_from_scenario(result.scenario, structure)
    else:
        cat = load_catalog(catalog)
    return diagnose(evidence_from_series(series), cat)


def _netcdf_attr(v):
    """A NetCDF-storable attribute value (numbers, strings, numeric arrays; else its text)."""
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (int, float, str, np.integer, np.floating)):
        return v
    arr = np.asarray(v) if isinstance(v, (list, tuple, np.ndarray)) else None
    if arr is not None and arr.dtype.kind in "if" and arr.ndim == 1:
        return arr
    return str(v)


def _finite(x) -> bool:
    return bool(np.all(np.isfinite(x)))
