"""Parameter sweeps and Monte Carlo over any scenario parameter, as tasks on Dask distributed.

A sweep spec (TOML) names a base scenario, the cases (a grid over dotted scenario keys and/or
Monte Carlo samples drawn from distributions), and what each case computes. Every case is one
call of `run_case`, a pure function of the spec and the case index: it builds the scenario with
`jitterlab.config.load_scenario(..., overrides=...)`, runs the requested part of the chain and
returns one flat record. The client stores each record as soon as its task finishes, one
Parquet file per case written atomically, so an interrupted sweep keeps what it finished and
``--resume`` runs only the rest. Each case draws its random numbers from its own seed (derived
from the spec's seed and the case index by `numpy.random.SeedSequence`), so a case's record does
not depend on which worker ran it, on the order the cases ran, or on retries after a lost worker.

Offers
------
SweepSpec           validated sweep spec (frozen)
load_spec           TOML path or mapping -> SweepSpec
case_overrides      the dotted-key overrides of one case (grid point + Monte Carlo draw)
case_seed           per-case integer seed
run_case            compute one case's record (runs anywhere: client, worker, serial)
run_cases           several cases in one task
run_serial          all cases in this process (the reference for a distributed run)
local_cluster       the LocalCluster run_sweep starts (single-threaded workers, no profiler)
run_sweep           all cases on Dask (LocalCluster or a scheduler address), stored as they finish
read_store          the store as one pandas DataFrame, sorted by case id
flatten             nested summary dict -> flat {"a.b": scalar} record

Spec format
-----------
::

    scenario = "hst-1990"          # built-in name or TOML path (relative to the spec file)
    seed = 1                        # base seed of the per-case seeds
    compute = "orbit"               # last chain stage to run: orbit, thermal, loads, ...
                                    # or the name of an installed computation (entry point)
    outputs = ["orbit.eclipse_s"]   # optional: keep only these record fields

    [grid]                          # cartesian product over dotted scenario keys
    "orbit.beta" = ["0 deg", "20 deg", "40 deg"]
    "spacecraft.appendages.-V2.mount" = [[0.5, -2.1, 0.0], [0.6, -2.1, 0.0]]   # array values replace whole

    [monte_carlo]                   # optional: `samples` random draws per grid point
    samples = 50
    [monte_carlo.params."orbit.altitude"]
    dist = "uniform"                # uniform(low, high), normal(mean, std), lognormal(mean, sigma)
    low = 550
    high = 650
    unit = "km"                     # the drawn number is passed as "<x> km"

Case ``i`` enumerates the grid point ``i // samples`` and the sample ``i % samples``.

Computations
------------
A spec is data: it can only *name* a computation, never import code. The names are the chain
stages (`jitterlab.chain.STAGES`: run the chain up to that stage) and the entry points of group
``jitterlab.sweep_computations`` that a user installed deliberately with a package of their own
(``[project.entry-points."jitterlab.sweep_computations"] my-case = "mypkg.cases:my_case"``, a
function ``(scenario, seed) -> dict``). `computations` lists them.

Bounds
------
At most `MAX_CASES` cases per sweep; the spec ``name`` is a plain file name (letters, digits,
``.``, ``_``, ``-``), so the default store ``NAME.sweep`` stays in the working directory. A sweep
whose every case would fail validation (unknown base scenario, a mistyped key, every value of a
grid key out of range) is refused before anything runs (`check_cases`).
References
----------
- Dask distributed documentation, "Futures" and ``as_completed`` (tasks lost with a worker are
  recomputed on the remaining workers).
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import time
import json
import math
import re
import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from jitterlab.errors import ConvergenceError, InputError

__all__ = [
    "SweepSpec",
    "load_spec",
    "case_overrides",
    "case_seed",
    "run_case",
    "run_cases",
    "run_serial",
    "run_sweep",
    "records_frame",
    "read_store",
    "flatten",
    "DISTRIBUTIONS",
    "ENTRY_POINT_GROUP",
    "MAX_CASES",
    "computations",
    "check_cases",
]

#: Entry-point group of the computations a user installed (a package's ``entry-points``).
ENTRY_POINT_GROUP = "jitterlab.sweep_computations"

#: Most cases (grid points x Monte Carlo samples) one sweep may have: each case is one stored
#: file, and 100 000 files is already a large directory.
MAX_CASES = 100_000

#: A sweep name is a plain file name (its default store is NAME.sweep in the working directory).
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")

#: Monte Carlo distributions and their required parameters.
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "lognormal": ("mean", "sigma"),
}

_SPEC_KEYS = {"scenario", "seed", "compute", "outputs", "grid", "monte_carlo", "name"}


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification.

    Attributes
    ----------
    name : str
        Sweep name (spec ``name`` or the file stem).
    scenario : str
        Base scenario: built-in name or TOML path.
    seed : int
        Base seed; case ``i`` uses `case_seed` (seed, i).
    compute : str
        Last chain stage to run (one of `jitterlab.chain.STAGES`) or the name of an installed
        computation (`computations`).
    outputs : tuple of str
        Record fields to keep (empty: all).
    grid : tuple of (str, tuple)
        Dotted scenario key and its values, in spec order.
    samples : int
        Monte Carlo draws per grid point (1 and no draws when there is no ``[monte_carlo]``).
    distributions : tuple of (str, Mapping)
        Dotted key -> distribution table (``dist``, its parameters, optional ``unit``).
    """

    name: str
    scenario: str
    seed: int = 0
    compute: str = "orbit"
    outputs: tuple = ()
    grid: tuple = ()
    samples: int = 1
    distributions: tuple = ()

    @property
    def n_grid(self) -> int:
        """Number of grid points (1 without a grid)."""
        return math.prod(len(v) for _, v in self.grid)

    @property
    def n_cases(self) -> int:
        """Total number of cases: grid points × Monte Carlo samples."""
        return self.n_grid * self.samples

    def to_dict(self) -> dict:
        """Plain JSON-ready form (sent to workers, stored beside the results)."""
        return {
            "name": self.name,
            "scenario": self.scenario,
            "seed": self.seed,
            "compute": self.compute,
            "outputs": list(self.outputs),
            "grid": [[k, list(v)] for k, v in self.grid],
            "samples": self.samples,
            "distributions": [[k, dict(v)] for k, v in self.distributions],
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> "SweepSpec":
        """Inverse of `to_dict`."""
        return cls(
            name=d["name"], scenario=d["scenario"], seed=int(d["seed"]), compute=d["compute"],
            outputs=tuple(d["outputs"]), grid=tuple((k, tuple(v)) for k, v in d["grid"]),
            samples=int(d["samples"]), distributions=tuple((k, dict(v)) for k, v in d["distributions"]),
        )

    def fingerprint(self) -> str:
        """Hash of the spec: a store may only be resumed by the spec that started it."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()[:16]


def _check_value(v, what):
    if isinstance(v, bool) or isinstance(v, (int, float, str)):
        return v
    if isinstance(v, list) and v and all(isinstance(x, (int, float, str)) and not isinstance(x, bool) for x in v):
        return tuple(v)  # a whole array value, e.g. spacecraft.appendages.-V2.mount = [0.5, -2.1, 0.0]
    raise InputError(f"{what}: expected a number, a string with units or a list of them, got {v!r}")


def load_spec(spec: str | Path | Mapping, where: str | None = None) -> SweepSpec:
    """Read and validate a sweep spec (TOML path or an already parsed mapping).

    Raises
    ------
    InputError
        Unreadable file, invalid TOML, unknown key, bad grid, unknown distribution, or a bad
        distribution parameter; the message names the key.

    Examples
    --------
    >>> s = load_spec({"scenario": "hst-1990", "grid": {"orbit.beta": ["0 deg", "10 deg"]},
    ...                "monte_carlo": {"samples": 3, "params": {"orbit.albedo":
    ...                    {"dist": "uniform", "low": 0.25, "high": 0.35}}}})
    >>> s.n_cases
    6
    """
    base_dir = None
    if isinstance(spec, Mapping):
        data = dict(spec)
        where = where or "sweep spec"
        default_name = "sweep"
    else:
        path = Path(spec)
        where = where or str(path)
        if not path.is_file():
            raise InputError(f"{where}: sweep spec not found (expected a TOML file)")
        from jitterlab.config import MAX_TOML_BYTES, loads_toml

        try:
            if path.stat().st_size > MAX_TOML_BYTES:
                raise InputError(f"{where}: {path.stat().st_size:,} bytes; a sweep spec may have at most "
                                 f"{MAX_TOML_BYTES:,}")
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"{where}: cannot read the file ({exc})") from None
        data = loads_toml(text, where)
        base_dir = path.parent
        default_name = path.stem
    unknown = [k for k in data if k not in _SPEC_KEYS]
    if unknown:
        raise InputError(f"{where}: unknown key {unknown[0]!r}; allowed keys: {', '.join(sorted(_SPEC_KEYS))}")
    scenario = data.get("scenario", "hst-1990")
    if not isinstance(scenario, str):
        raise InputError(f"{where}: scenario: expected a built-in name or a TOML path, got {scenario!r}")
    if scenario.endswith(".toml") and base_dir is not None and not Path(scenario).is_absolute():
        scenario = str((base_dir / scenario).resolve())
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"{where}: seed: expected a non-negative integer, got {seed!r}")
    compute = data.get("compute", "orbit")
    names = computations()
    if not isinstance(compute, str) or compute not in names:
        raise InputError(f"{where}: compute: expected one of {', '.join(names)} (chain stages and installed "
                         f"'{ENTRY_POINT_GROUP}' entry points), got {_short(compute)}; a spec names a "
                         "computation, it never imports code")
    outputs = data.get("outputs", [])
    if not isinstance(outputs, list) or not all(isinstance(o, str) for o in outputs):
        raise InputError(f"{where}: outputs: expected a list of record field names, got {outputs!r}")
    grid_tbl = data.get("grid", {})
    if not isinstance(grid_tbl, Mapping):
        raise InputError(f"{where}: [grid]: expected a table of dotted scenario keys")
    grid = []
    for key, values in grid_tbl.items():
        if isinstance(values, Mapping):
            raise InputError(f"{where}: [grid] {key!r}: quote dotted keys (\"orbit.beta\" = [...]), "
                             f"expected a list of values")
        if not isinstance(values, list) or not values:
            raise InputError(f"{where}: [grid] {key!r}: expected a non-empty list of values, got {values!r}")
        grid.append((key, tuple(_check_value(v, f"{where}: [grid] {key!r}") for v in values)))
    mc = data.get("monte_carlo")
    samples, dists = 1, []
    if mc is not None:
        if not isinstance(mc, Mapping):
            raise InputError(f"{where}: [monte_carlo]: expected a table")
        bad = [k for k in mc if k not in ("samples", "params")]
        if bad:
            raise InputError(f"{where}: [monte_carlo]: unknown key {bad[0]!r}; allowed keys: params, samples")
        samples = mc.get("samples")
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise InputError(f"{where}: [monte_carlo] samples: expected a positive integer, got {samples!r}")
        params = mc.get("params", {})
        if not isinstance(params, Mapping) or not params:
            raise InputError(f"{where}: [monte_carlo.params]: expected a table of dotted keys -> distributions")
        for key, tbl in params.items():
            w = f"{where}: [monte_carlo.params] {key!r}"
            if not isinstance(tbl, Mapping) or "dist" not in tbl:
                raise InputError(f"{w}: expected a table with 'dist' ({', '.join(DISTRIBUTIONS)})")
            dist = tbl["dist"]
            if dist not in DISTRIBUTIONS:
                raise InputError(f"{w}: dist: expected one of {', '.join(DISTRIBUTIONS)}, got {dist!r}")
            need = DISTRIBUTIONS[dist]
            extra = [k for k in tbl if k not in need and k not in ("dist", "unit")]
            if extra:
                raise InputError(f"{w}: unknown key {extra[0]!r} for {dist}; expected {', '.join(need)} and optional unit")
            for k in need:
                v = tbl.get(k)
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise InputError(f"{w}: {k}: expected a number, got {v!r}")
            if dist == "uniform" and not tbl["high"] > tbl["low"]:
                raise InputError(f"{w}: expected high > low, got low={tbl['low']}, high={tbl['high']}")
            if dist == "normal" and not tbl["std"] >= 0:
                raise InputError(f"{w}: std: expected a value >= 0, got {tbl['std']}")
            if dist == "lognormal" and not tbl["sigma"] >= 0:
                raise InputError(f"{w}: sigma: expected a value >= 0, got {tbl['sigma']}")
            if "unit" in tbl and not isinstance(tbl["unit"], str):
                raise InputError(f"{w}: unit: expected a unit string such as 'km', got {tbl['unit']!r}")
            if any(key == g for g, _ in grid):
                raise InputError(f"{w}: the key is also in [grid]; sweep it in one of the two")
            dists.append((key, dict(tbl)))
    n_cases = math.prod(len(v) for _, v in grid) * samples
    if n_cases > MAX_CASES:
        raise InputError(f"{where}: {n_cases:,} cases (grid points x [monte_carlo] samples); at most "
                         f"{MAX_CASES:,} per sweep")
    name = data.get("name", default_name)
    if not isinstance(name, str) or _NAME_RE.fullmatch(name) is None or ".." in name:
        raise InputError(f"{where}: name: expected a plain name of letters, digits, '.', '_' or '-' (at most "
                         f"100; the store NAME.sweep is made in the working directory), got {_short(name)}")
    return SweepSpec(name=name, scenario=scenario, seed=seed, compute=compute,
                     outputs=tuple(outputs), grid=tuple(grid), samples=samples, distributions=tuple(dists))


def _short(x, n: int = 200) -> str:
    r = repr(x)
    return r if len(r) <= n else r[: n - 3] + "..."


def _entry_points() -> dict:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def computations() -> list[str]:
    """Names a spec's ``compute`` may take: the chain stages, then the installed entry points.

    Examples
    --------
    >>> computations()[:3]
    ['orbit', 'thermal', 'loads']
    """
    from jitterlab.chain import STAGES

    return list(STAGES) + sorted(n for n in _entry_points() if n not in STAGES)


def check_cases(spec: SweepSpec) -> None:
    """Refuse a sweep whose every case would fail validation, before any case runs.

    The base scenario must load; every grid and Monte Carlo key must be a scenario key; and at
    least one value of each grid key (and one of the first Monte Carlo draws of each key) must
    pass validation on the base scenario -- unless the first case passes with all its
    overrides together (values that only work in combination).

    Raises
    ------
    InputError
        Naming the key and the first validation error.
    """
    from jitterlab.config import load_scenario

    try:
        load_scenario(spec.scenario)
    except InputError as exc:
        raise InputError(f"sweep {spec.name!r}: scenario: {exc}") from None
    failing = []
    for key, values in spec.grid:
        errors = []
        for v in values:
            try:
                load_scenario(spec.scenario, overrides={key: list(v) if isinstance(v, tuple) else v})
                break
            except InputError as exc:
                errors.append(str(exc))
        else:
            failing.append(f"[grid] {key!r}: every value fails validation (first: {errors[0]})")
    for key, _ in spec.distributions:
        errors = []
        for cid in range(min(spec.n_cases, 20)):
            try:
                load_scenario(spec.scenario, overrides={key: case_overrides(spec, cid)[key]})
                break
            except InputError as exc:
                errors.append(str(exc))
        else:
            failing.append(f"[monte_carlo.params] {key!r}: the first {len(errors)} draws fail validation "
                           f"(first: {errors[0]})")
    if failing:
        try:
            load_scenario(spec.scenario, overrides=case_overrides(spec, 0))
        except InputError:
            raise InputError(f"sweep {spec.name!r}: every case would fail: {failing[0]}") from None


def case_seed(base_seed: int, case_id: int) -> int:
    """The integer seed of case `case_id`: independent streams from one base seed.

    Examples
    --------
    >>> case_seed(1, 0) == case_seed(1, 0) != case_seed(1, 1)
    True
    """
    ss = np.random.SeedSequence(entropy=int(base_seed), spawn_key=(int(case_id),))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def _draw(rng: np.random.Generator, tbl: Mapping) -> float:
    d = tbl["dist"]
    if d == "uniform":
        return float(rng.uniform(tbl["low"], tbl["high"]))
    if d == "normal":
        return float(rng.normal(tbl["mean"], tbl["std"]))
    return float(rng.lognormal(tbl["mean"], tbl["sigma"]))


def case_overrides(spec: SweepSpec, case_id: int) -> dict[str, Any]:
    """The dotted-key scenario overrides of case `case_id` (grid point and Monte Carlo draw).

    Examples
    --------
    >>> s = load_spec({"grid": {"orbit.beta": ["0 deg", "10 deg"], "orbit.albedo": [0.2, 0.3]}})
    >>> [case_overrides(s, i) for i in (0, 3)]
    [{'orbit.beta': '0 deg', 'orbit.albedo': 0.2}, {'orbit.beta': '10 deg', 'orbit.albedo': 0.3}]
    """
    if not 0 <= case_id < spec.n_cases:
        raise InputError(f"case id {case_id} out of range 0..{spec.n_cases - 1}")
    g, _ = divmod(case_id, spec.samples)
    out: dict[str, Any] = {}
    if spec.grid:
        point = next(itertools.islice(itertools.product(*[v for _, v in spec.grid]), g, None))
        out.update({k: list(v) if isinstance(v, tuple) else v for (k, _), v in zip(spec.grid, point)})
    if spec.distributions:
        rng = np.random.default_rng(case_seed(spec.seed, case_id))
        for key, tbl in spec.distributions:
            x = _draw(rng, tbl)
            out[key] = f"{x!r} {tbl['unit']}" if tbl.get("unit") else x
    return out


def flatten(obj, prefix: str = "") -> dict[str, Any]:
    """Flatten a nested summary into ``{"a.b": scalar}``; lists become JSON text.

    Examples
    --------
    >>> flatten({"orbit": {"period_s": 5.0, "events_s": {"a": None}}, "modes": [1, 2]})
    {'orbit.period_s': 5.0, 'orbit.events_s.a': nan, 'modes': '[1, 2]'}
    """
    from jitterlab.io import to_jsonable

    out: dict[str, Any] = {}
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            out.update(flatten(v, f"{prefix}{k}."))
        return out
    key = prefix[:-1]
    if obj is None:
        out[key] = math.nan
    elif isinstance(obj, (list, tuple, np.ndarray)):
        out[key] = json.dumps(to_jsonable(obj))
    elif isinstance(obj, (bool, np.bool_)):
        out[key] = bool(obj)
    elif isinstance(obj, (int, np.integer)):
        out[key] = int(obj)
    elif isinstance(obj, (float, np.floating)):
        out[key] = float(obj)
    else:
        out[key] = str(obj)
    return out


def _case_function(compute: str) -> Callable[[Any, int], dict]:
    """The function of a named computation: a chain stage, or an installed entry point."""
    from jitterlab.chain import STAGES

    if compute in STAGES:
        def run_until(scenario, seed):
            from jitterlab.chain import run_chain

            res = run_chain(scenario, until=compute)
            summ = res.summary()
            for k in ("scenario", "description", "scenario_source"):  # the same in every case
                summ.pop(k, None)
            return summ

        return run_until
    ep = _entry_points().get(compute) if isinstance(compute, str) else None
    if ep is None:
        raise InputError(f"compute: expected one of {', '.join(computations())}, got {_short(compute)}")
    try:
        fn = ep.load()  # installed deliberately by the user as a package entry point
    except Exception as exc:
        raise InputError(f"compute: the installed computation {compute!r} ({ep.value}) cannot be loaded "
                         f"({_short(exc)})") from None
    if not callable(fn):
        raise InputError(f"compute: the installed computation {compute!r} ({ep.value}) is not a function")
    return fn


def run_case(spec: SweepSpec | Mapping, case_id: int) -> dict[str, Any]:
    """Compute the record of one case: ``case_id``, ``seed``, ``param.<key>`` and results.

    Pure in the sense that matters: the record depends only on the spec and `case_id`.

    Parameters
    ----------
    spec : SweepSpec or its `SweepSpec.to_dict` form
    case_id : int

    Returns
    -------
    dict
        Flat record: ``case_id`` [-], ``seed`` [-], ``param.<dotted key>`` (the override as given
        or drawn, as text), and the flattened results (``orbit.eclipse_s`` ...). A case whose
        scenario is invalid or whose solver does not converge gets ``error`` (the message)
        instead of results, so one bad corner of a grid does not lose the sweep.

    Examples
    --------
    >>> s = load_spec({"grid": {"orbit.beta": ["0 deg", "80 deg"]}, "outputs": ["orbit.eclipse_s"]})
    >>> r = run_case(s, 1)
    >>> r["param.orbit.beta"], r["orbit.eclipse_s"]
    ('80 deg', 0.0)
    """
    from jitterlab.config import load_scenario

    if isinstance(spec, Mapping):
        spec = SweepSpec.from_dict(spec)
    over = case_overrides(spec, case_id)
    seed = case_seed(spec.seed, case_id)
    rec: dict[str, Any] = {"case_id": int(case_id), "seed": seed}
    rec.update({f"param.{k}": str(v) for k, v in over.items()})
    fn = _case_function(spec.compute)
    try:
        sc = load_scenario(spec.scenario, overrides=over)
        res = flatten(fn(sc, seed))
        if spec.outputs:
            missing = [o for o in spec.outputs if o not in res]
            if missing:
                raise InputError(f"outputs: {missing[0]!r} is not a result field; fields: {', '.join(sorted(res))}")
            res = {o: res[o] for o in spec.outputs}
        rec.update(res)
        rec["error"] = ""
    except (InputError, ConvergenceError) as exc:  # a bad corner of the grid, not a bad sweep
        if isinstance(exc, InputError) and ("outputs:" in str(exc) or "compute:" in str(exc)):
            raise
        rec["error"] = f"{type(exc).__name__}: {exc}"
    return rec


# ----------------------------------------------------------------------------------- store
_STORE_META = "sweep.json"


def _case_path(store: Path, case_id: int) -> Path:
    return store / f"case-{case_id:06d}.parquet"


def _open_store(store: Path, spec: SweepSpec, resume: bool) -> set[int]:
    """Prepare `store`; return the case ids already stored (only when resuming)."""
    from jitterlab.io import remove_stale

    meta_path = store / _STORE_META
    if store.exists() and not store.is_dir():
        raise InputError(f"--out: {store} exists and is not a directory")
    if store.is_dir():
        remove_stale(store)  # temporaries of a sweep killed while storing a case
    if store.is_dir() and meta_path.is_file():
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"--out: {meta_path} is unreadable ({exc})") from None
        if meta.get("fingerprint") != spec.fingerprint():
            raise InputError(f"--out: {store} holds a different sweep ({meta.get('name')!r}); "
                             "use another --out or the spec that started it")
        done = {int(p.stem.split("-")[1]) for p in store.glob("case-*.parquet")}
        if done and not resume:
            raise InputError(f"--out: {store} already holds {len(done)} finished cases; "
                             "pass --resume to continue it or choose another --out")
        return done
    if store.is_dir() and any(store.glob("case-*.parquet")):
        raise InputError(f"--out: {store} holds case files but no {_STORE_META}; choose another --out")
    write_store_meta(store, spec)
    return set()


def write_store_meta(store: Path, spec) -> None:
    """Write the store's ``sweep.json``: the spec and the fingerprint that a resume must match."""
    from jitterlab.io import write_json

    write_json(Path(store) / _STORE_META, {"name": spec.name, "fingerprint": spec.fingerprint(),
                                           "n_cases": spec.n_cases, "spec": spec.to_dict()})


def _store_record(store: Path, rec: Mapping) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from jitterlab.io import atomic_path

    table = pa.Table.from_pylist([dict(rec)])  # pyarrow directly: ~5x faster than via pandas
    with atomic_path(_case_path(store, int(rec["case_id"])), suffix=".tmp") as tmp:
        pq.write_table(table, tmp)


_NUMBER_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def _typed_parameters(df):
    """``param.<key>`` text columns ("15 deg", "0.3") -> numbers, plus ``param.<key>.unit``.

    A column is converted only when every value is a number with an optional unit; others
    (e.g. a choice such as "lugre", or a list) stay text.
    """
    for col in [c for c in df.columns if str(c).startswith("param.") and not str(c).endswith(".unit")]:
        vals = df[col]
        if vals.dtype.kind in "if":
            df[f"{col}.unit"] = ""
            continue
        parsed = [_NUMBER_UNIT.match(str(v)) if isinstance(v, str) else None for v in vals]
        if not parsed or not all(parsed):
            continue
        df[col] = [float(m.group(1)) for m in parsed]
        df[f"{col}.unit"] = [m.group(2) for m in parsed]
    return df


def records_frame(records) -> "pd.DataFrame":
    """Case records (`run_case`, `run_serial`) as the typed DataFrame `read_store` returns.

    Examples
    --------
    >>> df = records_frame([{"case_id": 0, "seed": 1, "param.orbit.beta": "15 deg"}])
    >>> float(df["param.orbit.beta"].iloc[0]), df["param.orbit.beta.unit"].iloc[0]
    (15.0, 'deg')
    """
    import pandas as pd

    return _typed_parameters(pd.DataFrame(list(records)))


def read_store(store: str | Path):
    """All stored case records as a pandas DataFrame sorted by ``case_id``.

    Parameter columns are typed: ``param.<key>`` holds the number as given (``15.0`` for
    ``"15 deg"``) and ``param.<key>.unit`` its unit (``"deg"``; ``""`` for a plain number);
    parameters that are not numbers (a choice, a list) stay text.

    Raises
    ------
    InputError
        `store` is not a sweep store.
    """
    import pandas as pd

    store = Path(store)
    if not (store / _STORE_META).is_file():
        raise InputError(f"{store}: not a sweep store (no {_STORE_META})")
    files = sorted(store.glob("case-*.parquet"))
    if not files:
        return pd.DataFrame(columns=["case_id", "seed"])
    df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
    df = df.sort_values("case_id", kind="stable").reset_index(drop=True)
    return _typed_parameters(df)


# ------------------------------------------------------------------------------ execution
def run_cases(spec: SweepSpec | Mapping, case_ids) -> list[dict]:
    """`run_case` for several cases in one task (see `run_sweep`'s ``batch``)."""
    if isinstance(spec, Mapping):
        spec = SweepSpec.from_dict(spec)
    return [run_case(spec, int(i)) for i in case_ids]


def _run_task_timed(task, spec_d: Mapping, case_ids) -> tuple[list[dict], float]:
    """``task(spec_d, case_ids)`` (default `run_cases`) and the worker's wall time for it [s] (for
    the automatic batch size)."""
    t0 = time.perf_counter()
    recs = (task or run_cases)(spec_d, case_ids)
    return recs, time.perf_counter() - t0


#: Wall time [s] a task of the automatic batch size aims at: long beside Dask's per-task
#: overhead (a few ms of scheduling and transfer), short enough to balance the workers.
AUTO_BATCH_TARGET_S = 0.5


def auto_batch_size(seconds_per_case: float, remaining: int, n_workers: int,
                    target_s: float = AUTO_BATCH_TARGET_S) -> int:
    """Cases per task for cases of `seconds_per_case`: about `target_s` per task, and at most
    a quarter of each worker's share of the `remaining` cases (so that the workers stay
    balanced to the end).

    Examples
    --------
    >>> auto_batch_size(0.004, 200, 2), auto_batch_size(5.0, 20, 2), auto_batch_size(0.001, 3, 2)
    (25, 1, 1)
    """
    if not seconds_per_case > 0:
        seconds_per_case = 1e-6
    share = max(1, remaining // (4 * max(1, n_workers)))
    return int(max(1, min(share, round(target_s / seconds_per_case))))


def run_serial(spec: SweepSpec, case_ids=None) -> list[dict]:
    """Every case (or `case_ids`) computed in this process, in order; nothing stored."""
    ids = range(spec.n_cases) if case_ids is None else case_ids
    return [run_case(spec, i) for i in ids]


def _run_in_process(spec: SweepSpec, store: Path, todo, done, on_case, task=None) -> "SweepReport":
    """`run_sweep` with one worker and no scheduler: the cases in this process, each stored
    as soon as it is computed (the store is the same as a Dask run's)."""
    n_err = 0
    spec_d = spec.to_dict() if task not in (None, run_cases) else None
    for cid in todo:
        rec = run_case(spec, cid) if spec_d is None else task(spec_d, [cid])[0]
        _store_record(store, rec)
        n_err += bool(rec.get("error"))
        if on_case is not None:
            on_case(rec)
    return SweepReport(store=store, n_cases=spec.n_cases, n_skipped=len(done), n_run=len(todo),
                       n_errors=n_err, scheduler="in-process")


@dataclasses.dataclass(frozen=True)
class SweepReport:
    """What `run_sweep` did.

    Attributes
    ----------
    store : Path
    n_cases, n_skipped, n_run, n_errors : int
        All cases; already stored (resume); computed now; with an ``error`` message.
    scheduler : str
        Scheduler address used ("local" for the LocalCluster, "in-process" for one worker
        without a scheduler).
    """

    store: Path
    n_cases: int
    n_skipped: int
    n_run: int
    n_errors: int
    scheduler: str

    @property
    def summary(self) -> dict:
        return {"store": str(self.store), "n_cases": self.n_cases, "n_skipped": self.n_skipped,
                "n_run": self.n_run, "n_errors": self.n_errors, "scheduler": self.scheduler}


#: Scheduler options of the local Dask clusters (these and the tests'): no dashboard, and its
#: HTTP server on a free loopback port, not 8787, which another cluster on the machine may hold.
SCHEDULER_KWARGS = {"dashboard": False, "dashboard_address": "127.0.0.1:0"}


def local_cluster(workers: int, *, worker_profile: bool = False):
    """The LocalCluster of `run_sweep`: `workers` single-threaded worker processes on the
    loopback interface, no dashboard, and (unless `worker_profile`) without Dask's statistical
    profiler, which samples the task thread's stack every 10 ms, with the GIL: CPU taken from
    the cases on a machine with one core per worker (the nannies hand the configuration to the
    worker processes)."""
    import dask.config
    from distributed import LocalCluster

    with dask.config.set({"distributed.worker.profile.enabled": bool(worker_profile)}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                            dashboard_address=None, scheduler_kwargs=dict(SCHEDULER_KWARGS))


def run_sweep(spec: SweepSpec, store: str | Path, *, scheduler: str | None = None, workers: int = 2,
              resume: bool = False, on_case: Callable[[dict], None] | None = None,
              max_in_flight: int | None = None, client=None, batch: int | None = None,
              task: Callable[[Mapping, list], list[dict]] | None = None) -> SweepReport:
    """Run every case not yet stored on Dask and store each record as soon as it finishes.

    Parameters
    ----------
    spec : SweepSpec
    store : path
        Directory: ``sweep.json`` (the spec and its fingerprint) and one ``case-NNNNNN.parquet``
        per finished case, each written atomically by this client process.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``); default: a LocalCluster of
        `workers` single-threaded worker processes, closed at the end.
    workers : int
        LocalCluster size (ignored with `scheduler`). ``workers=1`` without a scheduler or
        client runs the cases in this process (no cluster: the same records, without Dask's
        start-up and per-task costs).
    resume : bool
        Skip the cases already in `store` (otherwise a non-empty store is an error).
    on_case : callable, optional
        Called with each stored record (progress).
    max_in_flight : int, optional
        Tasks submitted ahead of completion (default 4 per worker): bounds memory on the
        scheduler for large sweeps.
    batch : int, optional
        Cases per Dask task. Default (None): automatic, from the workers' measured time per
        case (`auto_batch_size`: tasks of about `AUTO_BATCH_TARGET_S`); the first task per
        worker holds one case. Cases of a few milliseconds (orbit summaries) then go in
        batches of tens; cases of seconds one by one. Records are still stored one file per
        case, when their task finishes.
    client : distributed.Client, optional
        An existing client to use (and leave open) instead of `scheduler` / a LocalCluster.
    task : callable, optional
        ``task(spec.to_dict(), case_ids) -> records`` computing a batch of cases (default
        `run_cases`). Lets another kind of study (`jitterlab.sensitivity`) use this store and
        scheduling with its own spec: any object with ``name``, ``n_cases``, ``to_dict()`` and
        ``fingerprint()``.

    Notes
    -----
    A worker that dies takes its running tasks with it; the scheduler recomputes them on the
    remaining workers. Because records are stored by the client, keyed by case id and
    deterministic, every case is stored exactly once whatever the failures.
    """
    from distributed import Client, as_completed

    store = Path(store)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers: expected a positive integer, got {workers!r}")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise InputError(f"--batch: expected a positive integer, got {batch!r}")
    if task is None:
        _case_function(spec.compute)  # fail fast on a computation that is not installed
        check_cases(spec)  # a sweep whose every case would fail is refused before anything starts
        task = run_cases
    done = _open_store(store, spec, resume)
    todo = [i for i in range(spec.n_cases) if i not in done]
    if client is None and scheduler is None and workers == 1:
        return _run_in_process(spec, store, todo, done, on_case, task)
    cluster = None
    own_client = client is None
    if client is not None:
        address = str(getattr(client.scheduler, "address", "client"))
    elif scheduler is None:
        cluster = local_cluster(workers)
        client = Client(cluster)
        address = "local"
    else:
        try:
            client = Client(scheduler, timeout=20)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler: cannot connect to {scheduler!r} ({exc})") from None
        address = scheduler
    n_err = 0
    stored: set[int] = set()
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or workers)
        limit = max_in_flight or 4 * n_workers
        spec_d = spec.to_dict()
        fp = spec.fingerprint()
        queue = list(todo)
        per_case: list[float] = []  # warm per-case times reported by the workers [s]

        def next_ids(first_wave: bool):
            if not queue:
                return None
            if batch is not None:
                k = batch
            elif first_wave or not per_case:
                k = 1
            else:
                k = auto_batch_size(min(per_case), len(queue), n_workers)
            ids = queue[:k]
            del queue[:k]
            return ids

        def submit(ids):
            return client.submit(_run_task_timed, task, spec_d, ids,
                                 key=f"jitterlab-cases-{fp}-{ids[0]}-{ids[-1]}", pure=False)

        ac = as_completed()
        for k in range(limit):
            ids = next_ids(first_wave=True)
            if ids is None:
                break
            ac.add(submit(ids))
        for fut in ac:
            recs, seconds = fut.result()
            fut.release()
            per_case.append(seconds / max(1, len(recs)))
            for rec in recs:
                cid = int(rec["case_id"])
                if cid in stored:  # a case is stored once even if a retry reported it twice
                    continue
                _store_record(store, rec)
                stored.add(cid)
                n_err += bool(rec.get("error"))
                if on_case is not None:
                    on_case(rec)
            nxt = next_ids(first_wave=False)
            if nxt is not None:
                ac.add(submit(nxt))
    finally:
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()
    return SweepReport(store=store, n_cases=spec.n_cases, n_skipped=len(done), n_run=len(stored),
                       n_errors=n_err, scheduler=address)
