"""The model a calibration or a sensitivity study evaluates: parameter values -> reported numbers.

`ChainModel` is plain data (a scenario reference, the parameter keys, the summary paths and,
for per-phase levels, the record they are sampled at), so it travels to Dask workers as it is;
each evaluation loads the scenario with the parameter values as overrides and runs only the
stages the paths need (`jitterlab.calibration.spec.stages_for`).

Two summary entries are computed here from the stage results, only when a path needs them:
``closed_loop_modes`` (the closed loop's structural poles,
`jitterlab.calibration.closed_loop.closed_loop_poles`, from the structure stage's modal model and
the scenario's active controller) and ``phase_levels`` (the per-orbit-phase levels of the
control stage's simulated record, `jitterlab.calibration.phases.model_phase_levels`).

Reuse between evaluations: the results of the stages in `REUSE_STAGES` are kept in the process
(the last `REUSE_PER_STAGE` of each) by their content key (`jitterlab.cache.stage_keys`: the
scenario tables the stage reads and its upstream stages' keys, and the code), so that an
evaluation that changes only a downstream parameter (a controller's bandwidth) reruns only the
stages from the first one whose inputs changed; the numbers are the same as without reuse.

Offers
------
ChainModel       scenario + keys + paths -> ``model(values) -> ndarray``
REUSE_STAGES     the upstream stages whose results are reused between evaluations
evaluate_many    several parameter vectors, serially or on a Dask client (one task per vector)
dask_client      context manager: a LocalCluster of N workers, or a client of a running scheduler
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
from collections.abc import Callable, Sequence

import numpy as np

from jitterlab.errors import ConvergenceError, InputError

__all__ = ["ChainModel", "evaluate_many", "dask_client", "REUSE_STAGES", "REUSE_PER_STAGE"]

#: Stages whose results `ChainModel` reuses between evaluations of equal inputs.
REUSE_STAGES = ("orbit", "thermal", "loads", "structure")
REUSE_PER_STAGE = 2
_REUSED: dict = {}      # stage -> list of (key, result), most recent last


@functools.lru_cache(maxsize=8)
def _base_scenario(ref: str):
    from jitterlab.config import load_scenario

    return load_scenario(ref)


@dataclasses.dataclass(frozen=True)
class ChainModel:
    """Scenario `ref` evaluated at parameter values: the numbers at `paths` of its summary.

    Attributes
    ----------
    ref : str                built-in scenario name or TOML path
    keys : tuple of str      scenario keys (`spec.parse_scenario_key` syntax), SI values
    paths : tuple of str     summary paths (`spec.parse_summary_path` syntax)
    record : jitterlab.calibration.phases.RecordSpec or None
        The record ``phase_levels`` paths are computed at (None: the model's own record).

    Examples
    --------
    >>> m = ChainModel("hst-1990", ("orbit.altitude",), ("orbit.period_s",))
    >>> m.stages
    ('orbit',)
    >>> round(float(m([611160.0])[0]), 1)
    5815.2
    """

    ref: str
    keys: tuple
    paths: tuple
    record: object = None

    def __post_init__(self):
        from jitterlab.calibration.phases import RecordSpec

        if self.record is not None and not isinstance(self.record, RecordSpec):
            raise InputError(f"ChainModel.record: expected a RecordSpec, got {type(self.record).__name__}")

    @functools.cached_property
    def _parsed(self):
        from jitterlab.calibration.spec import parse_scenario_key, parse_summary_path, stages_for

        keys = tuple(parse_scenario_key(k) for k in self.keys)
        paths = tuple(parse_summary_path(p) for p in self.paths)
        return keys, paths, stages_for(paths)

    @property
    def stages(self) -> tuple[str, ...]:
        """The chain stages an evaluation runs."""
        return self._parsed[2]

    def summary(self, values: Sequence[float]) -> dict:
        """The ``run --json`` summary of the stages `stages` at `values`."""
        from jitterlab.calibration.spec import overrides_for
        from jitterlab.chain import RUNNERS, run_chain
        from jitterlab.config import load_scenario

        keys, paths, stages = self._parsed
        base = _base_scenario(self.ref)
        over = overrides_for(base, keys, values)
        sc = load_scenario(self.ref, overrides=over)
        runners = {s: RUNNERS[s] for s in stages if s in RUNNERS}
        from jitterlab.cache import stage_keys

        keys_now = stage_keys(sc, present=set(stages))   # None where a table cannot be hashed: no reuse
        res = run_chain(sc, runners=runners, reuse=_reusable(keys_now, stages))
        _remember(keys_now, stages, res)
        summ = res.summary()
        heads = {p.steps[0] for q in paths for p in ((q,) + ((q.denominator,) if q.denominator else ()))}
        if "closed_loop_modes" in heads:
            from jitterlab.calibration.closed_loop import closed_loop_poles
            from jitterlab.control.stage import modal_model_for

            model, _ = modal_model_for(sc, {"structure": res.structure})
            summ["closed_loop_modes"] = closed_loop_poles(sc, model)
        if "phase_levels" in heads:
            from jitterlab.calibration.phases import model_phase_levels

            summ["phase_levels"] = model_phase_levels(res, sc, self.record)
        return summ

    def __call__(self, values: Sequence[float]) -> np.ndarray:
        """The reported numbers at `values` (SI, one per key) -> ndarray (len(paths),)."""
        from jitterlab.calibration.spec import resolve_summary

        _, paths, _ = self._parsed
        try:
            summ = self.summary(values)
        except (InputError, ConvergenceError) as exc:
            at = ", ".join(f"{k} = {v:.6g}" for k, v in zip(self.keys, values))
            raise type(exc)(f"model evaluation at {at}: {exc}") from None
        return np.array([resolve_summary(summ, p) for p in paths], dtype=float)


def _reusable(keys, stages) -> dict:
    out = {}
    for s in stages:
        if s not in REUSE_STAGES:
            continue
        k = keys.get(s)
        hit = next((r for kk, r in _REUSED.get(s, ()) if k is not None and kk == k), None)
        if hit is not None:     # the key holds the upstream stages' keys: a changed input misses
            out[s] = hit
    return out


def _remember(keys, stages, res) -> None:
    for s in stages:
        k = keys.get(s)
        r = getattr(res, s, None)
        if s not in REUSE_STAGES or k is None or r is None:
            continue
        lst = [(kk, rr) for kk, rr in _REUSED.get(s, []) if kk != k]
        lst.append((k, r))
        _REUSED[s] = lst[-REUSE_PER_STAGE:]


def _call(model: Callable, values) -> np.ndarray:
    return np.asarray(model(np.asarray(values, float)), dtype=float)


def evaluate_many(model: Callable, points: Sequence[Sequence[float]], client=None) -> list[np.ndarray]:
    """``model(p)`` for every point, in order; on `client` (Dask) one task per point.

    A model raising `InputError` or `ConvergenceError` on a worker raises it here.
    """
    pts = [np.asarray(p, float) for p in points]
    if client is None or len(pts) <= 1:
        return [_call(model, p) for p in pts]
    futs = client.map(_call, [model] * len(pts), pts, pure=False)
    try:
        return client.gather(futs)
    finally:
        for f in futs:
            f.release()


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A Dask client: of `scheduler` if given, else of a LocalCluster of `workers` single-threaded
    processes (closed at the end); None when neither is given (serial evaluation)."""
    if scheduler is None and not workers:
        yield None
        return
    from distributed import Client

    if scheduler is not None:
        if "://" not in scheduler:
            raise InputError(f"--scheduler: expected an address such as tcp://127.0.0.1:8786, got {scheduler!r}")
        try:
            client = Client(scheduler, timeout=20)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler: cannot connect to {scheduler!r} ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise InputError(f"--workers: expected an integer 1..256, got {workers!r}")
    from jitterlab.sweep import local_cluster

    cluster = local_cluster(workers, worker_profile=True)  # the sweeps' cluster (Dask's profiler kept)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()
