"""Global sensitivity of reported metrics to a scenario's estimates (Sobol' or Morris, SALib).

The parameters are the calibration's ``[[parameter]]`` file (`jitterlab.calibration.spec`):
dotted scenario keys with bounds, sampled uniformly within the bounds (start and prior are not
used). The metrics are summary paths (``pointing.fraction_within_requirement``,
``thermal.max_gradient_K``, ``modes["-V2 wing out-of-plane 1"].frequency_hz`` ...). Each case is
one evaluation of `jitterlab.calibration.model.ChainModel` at one row of SALib's sample
matrix, run only as far as the metrics need.

Cases run on Dask through `jitterlab.sweep.run_sweep` and are stored as the sweep stores them
(one Parquet file per case, written atomically, fingerprinted by the study), so an interrupted
study is resumed with ``--resume`` and only the missing cases run. The sample matrix is a
deterministic function of the study (SALib with the study's seed), so a worker regenerates the
rows it needs from the study itself.

Methods
-------
``sobol``: Saltelli/Sobol' sequence with N base samples (a power of two), N (D + 2) cases;
first-order S1 and total ST indices with bootstrap 95 % confidence intervals (Saltelli 2010
estimators, SALib ``sobol.analyze`` without second-order terms; the bootstrap seeded with the
study's seed + 1, so the intervals are reproducible: SALib leaves seed 0 unseeded). ``morris``: N trajectories on a
4-level grid, N (D + 1) cases; μ* (mean absolute elementary effect), σ and μ*'s 95 % interval.

Offers
------
SensitivityStudy    validated study (frozen; what is stored and sent to workers)
make_study          scenario + parameters + metrics + method -> SensitivityStudy
sample_matrix       the study's SALib sample (n_cases, D)
run_cases           evaluate some cases (the Dask task)
run_study           all cases (Dask, resumable store) -> records
analyse             records -> ranked indices per metric
tornado_figure, summary_html   outputs
write_outputs       JSON, HTML and figures beside the store
ishigami, ishigami_indices   the Ishigami test function and its exact Sobol' indices
nested_study        the Sobol' study of N' < N base samples whose cases are the first of N's
convergence         indices at N/2 and N from one store, and the convergence criterion
convergence_markdown    its tables (the generated block of docs/calibration.md)
CONVERGENCE_CRITERION   the criterion, in words
screening           a Morris study's μ* per metric, against a noise factor's
stored_study        the study whose cases a store holds
screening_markdown  its tables (the generated block of docs/calibration.md)

Convergence of a Sobol' study
-----------------------------
SALib's Sobol' sample of N base points (scrambled, seeded) begins with the sample of N/2 of the
same seed, and its cases are ordered by base point, so the first N/2 (D + 2) cases of a study
are the study at N/2 (`nested_study` checks the rows are equal). `convergence` analyses both
from one store. A study is called converged for a metric when every parameter's bootstrap 95 %
half-width of ST at N is below `MAX_HALF_WIDTH` or below a third of its ST, and every ST moved
from N/2 to N by at most the half-width at N/2 (the estimate at N lies inside the interval of
N/2).

References
----------
Saltelli et al., "Variance based sensitivity analysis of model output", Comput. Phys. Commun.
181 (2010); Morris, Technometrics 33 (1991); Campolongo et al. (2007) for μ*; Ishigami &
Homma (1990) for the test function.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from jitterlab.errors import ConvergenceError, InputError

__all__ = ["SensitivityStudy", "make_study", "sample_matrix", "run_cases", "run_study", "analyse",
           "tornado_figure", "summary_html", "write_outputs", "ishigami", "ishigami_indices", "ISHIGAMI_INDICES", "METHODS", "MAX_CASES",
           "nested_study", "convergence", "CONVERGENCE_CRITERION", "MAX_HALF_WIDTH",
           "convergence_markdown", "screening", "screening_markdown", "stored_study"]

METHODS = ("sobol", "morris")
#: Bound on the number of cases of one study, checked before any work.
MAX_CASES = 1_000_000
MAX_METRICS = 32


@dataclasses.dataclass(frozen=True)
class SensitivityStudy:
    """A validated sensitivity study (plain data).

    Attributes
    ----------
    name : str
    scenario : str                built-in name or absolute TOML path
    keys : tuple of str           scenario keys
    bounds : tuple of (float, float)   SI
    units : tuple of str
    metrics : tuple of str        summary paths
    method : str                  "sobol" or "morris"
    samples : int                 N (Sobol' base samples, or Morris trajectories)
    seed : int
    """

    name: str
    scenario: str
    keys: tuple
    bounds: tuple
    units: tuple
    metrics: tuple
    method: str = "sobol"
    samples: int = 64
    seed: int = 0

    @property
    def n_params(self) -> int:
        return len(self.keys)

    @property
    def n_cases(self) -> int:
        """Cases: N (D + 2) for Sobol' (no second order), N (D + 1) for Morris."""
        d = self.n_params
        return self.samples * (d + 2 if self.method == "sobol" else d + 1)

    @property
    def compute(self) -> str:
        """The last chain stage the metrics need (what `jitterlab.sweep` calls ``compute``)."""
        from jitterlab.calibration.spec import parse_summary_path, stages_for

        st = stages_for([parse_summary_path(m) for m in self.metrics])
        return st[-1]

    def problem(self) -> dict:
        """SALib's problem dict."""
        return {"num_vars": self.n_params, "names": list(self.keys), "bounds": [list(b) for b in self.bounds]}

    def to_dict(self) -> dict:
        return {"kind": "sensitivity", "name": self.name, "scenario": self.scenario, "keys": list(self.keys),
                "bounds": [list(b) for b in self.bounds], "units": list(self.units), "metrics": list(self.metrics),
                "method": self.method, "samples": self.samples, "seed": self.seed}

    @classmethod
    def from_dict(cls, d: Mapping) -> "SensitivityStudy":
        return cls(name=d["name"], scenario=d["scenario"], keys=tuple(d["keys"]),
                   bounds=tuple(tuple(b) for b in d["bounds"]), units=tuple(d["units"]),
                   metrics=tuple(d["metrics"]), method=d["method"], samples=int(d["samples"]), seed=int(d["seed"]))

    def fingerprint(self) -> str:
        """A store may only be resumed by the study that started it."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()[:16]


def make_study(scenario: str, params_file, metrics: Sequence[str], method: str = "sobol", samples: int = 64,
               seed: int = 0, name: str | None = None) -> SensitivityStudy:
    """Validate a study: the parameter file against the scenario, the metrics as summary paths,
    the method and the sample size (bounded before any evaluation).

    Raises
    ------
    InputError
        Unknown key or metric path, bad bounds, unknown method, Sobol' N not a power of two,
        more than `MAX_CASES` cases; naming the option or entry.
    """
    from jitterlab.calibration import scenario_ref
    from jitterlab.calibration.spec import load_parameters, parse_summary_path
    from jitterlab.config import load_scenario

    if method not in METHODS:
        raise InputError(f"--method: expected one of {', '.join(METHODS)}, got {method!r}")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise InputError(f"--samples: expected an integer >= 2, got {samples!r}")
    if method == "sobol" and samples & (samples - 1):
        raise InputError(f"--samples: Sobol' sampling needs a power of two (e.g. 64, 128, 256), got {samples}")
    metrics = list(metrics)
    if not metrics or len(metrics) > MAX_METRICS:
        raise InputError(f"--metric: expected 1..{MAX_METRICS} metrics, got {len(metrics)}")
    for k in metrics:
        parse_summary_path(k, "--metric")
    ref = scenario_ref(scenario)
    sc = load_scenario(ref)
    params = load_parameters(params_file, sc, what="--params", require_start_inside=False, integers=True)
    study = SensitivityStudy(name=name or f"{sc.name}-{method}", scenario=ref, keys=tuple(p.name for p in params),
                             bounds=tuple((p.lower, p.upper) for p in params), units=tuple(p.unit for p in params),
                             metrics=tuple(metrics), method=method, samples=samples, seed=int(seed))
    if study.n_cases > MAX_CASES:
        raise InputError(f"--samples: {study.n_cases} cases; at most {MAX_CASES} are supported")
    return study


@functools.lru_cache(maxsize=4)
def _sample_cached(study_json: str) -> np.ndarray:
    study = SensitivityStudy.from_dict(json.loads(study_json))
    problem = study.problem()
    if study.method == "sobol":
        from SALib.sample import sobol

        return sobol.sample(problem, study.samples, calc_second_order=False, scramble=True, seed=study.seed)
    from SALib.sample import morris

    return morris.sample(problem, study.samples, num_levels=4, seed=study.seed)


def sample_matrix(study: SensitivityStudy) -> np.ndarray:
    """The study's sample matrix (n_cases, D), SI values; deterministic."""
    x = _sample_cached(json.dumps(study.to_dict(), sort_keys=True))
    return x.copy()


def _model(study: SensitivityStudy):
    from jitterlab.calibration.model import ChainModel

    return ChainModel(study.scenario, tuple(study.keys), tuple(study.metrics))


def run_cases(study: Mapping | SensitivityStudy, case_ids, model: Callable | None = None) -> list[dict]:
    """Evaluate the cases `case_ids`: ``{"case_id", "seed", "param.<key>", "metric.<i>", "error"}``
    per case (the Dask task of `run_study`; `model` replaces the chain, for tests)."""
    if isinstance(study, Mapping):
        study = SensitivityStudy.from_dict(study)
    x = sample_matrix(study)
    fn = model if model is not None else _model(study)
    out = []
    for i in case_ids:
        i = int(i)
        rec: dict = {"case_id": i, "seed": study.seed}
        rec.update({f"param.{k}": float(v) for k, v in zip(study.keys, x[i])})
        try:
            y = np.asarray(fn(x[i]), float)
            rec.update({f"metric.{j}": float(v) for j, v in enumerate(y)})
            rec["error"] = ""
        except (InputError, ConvergenceError) as exc:
            if "does not report" in str(exc):
                raise
            rec.update({f"metric.{j}": math.nan for j in range(len(study.metrics))})
            rec["error"] = f"{type(exc).__name__}: {exc}"
        out.append(rec)
    return out


def run_study(study: SensitivityStudy, store, *, scheduler: str | None = None, workers: int = 2,
              resume: bool = False, on_case: Callable[[dict], None] | None = None, batch: int = 1,
              client=None) -> list[dict]:
    """Every case of `study` not yet in `store`, on Dask (`jitterlab.sweep.run_sweep`'s store and
    scheduling); returns all stored records sorted by case id.

    The first case is evaluated here first, so a metric the chain does not report is an
    `InputError` before any cluster starts.
    """
    from jitterlab.sweep import read_store, run_sweep

    run_cases(study, [0])  # fail fast: a metric the chain does not report
    if resume:
        _extend_store(study, Path(store))
    run_sweep(study, store, scheduler=scheduler, workers=workers, resume=resume, on_case=on_case, batch=batch,
              client=client, task=run_cases)
    df = read_store(store)
    return df.to_dict("records")


def _extend_store(study: SensitivityStudy, store: Path) -> None:
    """Let a resumed Sobol' study of N base samples take over a store of the same study at fewer
    (a power of two below N): its cases are the first of N's (`nested_study` checks the rows), so
    only the new ones run. Anything else is left to the store's own check."""
    from jitterlab.sweep import _STORE_META, write_store_meta

    if study.method != "sobol" or not (store / _STORE_META).is_file():
        return
    try:
        old = stored_study(store)
    except InputError:
        return
    if old.samples >= study.samples or dataclasses.replace(old, samples=study.samples) != study:
        return
    try:
        nested_study(study, old.samples)
    except InputError:
        raise InputError(f"--resume: {store} holds this study at N = {old.samples}, whose sample is not the head "
                         f"of the sample at N = {study.samples}; use another --out") from None
    write_store_meta(store, study)


def analyse(study: SensitivityStudy, records: Sequence[Mapping] | None = None, y: np.ndarray | None = None) -> dict:
    """Ranked indices per metric from the records (or an output matrix `y` (n_cases, n_metrics)).

    Returns
    -------
    dict
        ``{"method", "samples", "n_cases", "parameters": [{key, bounds, unit}], "metrics": {path:
        {"ranking": [...], "variance"}}}``; Sobol' ranking entries ``key, S1, S1_conf, ST,
        ST_conf`` (95 % intervals, ranked by ST), Morris ``key, mu_star, mu_star_conf, sigma, mu``
        (ranked by μ*).

    Raises
    ------
    InputError
        Missing cases, or cases whose evaluation failed (naming the first).
    """
    x = sample_matrix(study)
    if y is None:
        recs = sorted(records or [], key=lambda r: int(r["case_id"]))
        if len(recs) != study.n_cases:
            raise InputError(f"sensitivity: {len(recs)} of {study.n_cases} cases stored; run with --resume to "
                             "finish the study")
        bad = [r for r in recs if r.get("error")]
        if bad:
            raise InputError(f"sensitivity: {len(bad)} case(s) failed, e.g. case {bad[0]['case_id']}: {bad[0]['error']}")
        y = np.array([[float(r[f"metric.{j}"]) for j in range(len(study.metrics))] for r in recs])
    y = np.asarray(y, float).reshape(study.n_cases, -1)
    problem = study.problem()
    out = {"method": study.method, "samples": study.samples, "n_cases": study.n_cases, "scenario": study.scenario,
           "parameters": [{"key": k, "bounds": list(b), "unit": u} for k, b, u in zip(study.keys, study.bounds,
                                                                                       study.units)],
           "metrics": {}}
    for j, metric in enumerate(study.metrics):
        yj = y[:, j]
        var = float(np.var(yj))
        rows = []
        if var == 0.0:  # a constant metric: no parameter matters (SALib would divide by zero)
            for k in study.keys:
                rows.append({"key": k, "S1": 0.0, "S1_conf": 0.0, "ST": 0.0, "ST_conf": 0.0} if study.method == "sobol"
                            else {"key": k, "mu_star": 0.0, "mu_star_conf": 0.0, "sigma": 0.0, "mu": 0.0})
        elif study.method == "sobol":
            from SALib.analyze import sobol

            with np.errstate(divide="ignore", invalid="ignore"):
                # SALib leaves the bootstrap unseeded for seed 0 (falsy): the study's seed + 1
                si = sobol.analyze(problem, yj, calc_second_order=False, conf_level=0.95, seed=study.seed + 1)
            for i, k in enumerate(study.keys):
                rows.append({"key": k, "S1": float(si["S1"][i]), "S1_conf": float(si["S1_conf"][i]),
                             "ST": float(si["ST"][i]), "ST_conf": float(si["ST_conf"][i])})
            rows.sort(key=lambda r: -r["ST"])
        else:
            from SALib.analyze import morris

            si = morris.analyze(problem, x, yj, conf_level=0.95, num_levels=4, seed=study.seed)
            for i, k in enumerate(study.keys):
                rows.append({"key": k, "mu_star": float(si["mu_star"][i]), "mu_star_conf": float(si["mu_star_conf"][i]),
                             "sigma": float(si["sigma"][i]), "mu": float(si["mu"][i])})
            rows.sort(key=lambda r: -r["mu_star"])
        out["metrics"][metric] = {"ranking": rows, "mean": float(np.mean(yj)), "variance": var}
    return out


def tornado_figure(result: Mapping, metric: str):
    """Horizontal bars of the ranked indices (S1 and ST with 95 % intervals, or μ*) for `metric`."""
    from matplotlib.figure import Figure

    rows = result["metrics"][metric]["ranking"][::-1]
    names = [r["key"] for r in rows]
    fig = Figure(figsize=(8, 1.2 + 0.45 * len(rows)))
    ax = fig.subplots()
    yk = np.arange(len(rows))
    if result["method"] == "sobol":
        ax.barh(yk + 0.2, [r["ST"] for r in rows], 0.4, xerr=[r["ST_conf"] for r in rows], label="total ST")
        ax.barh(yk - 0.2, [r["S1"] for r in rows], 0.4, xerr=[r["S1_conf"] for r in rows], label="first order S1")
        ax.set_xlabel("Sobol' index (95 % interval)")
    else:
        ax.barh(yk, [r["mu_star"] for r in rows], 0.6, xerr=[r["mu_star_conf"] for r in rows], label="mu*")
        ax.set_xlabel("Morris mu* (95 % interval), metric units")
    ax.set_yticks(yk, names)
    ax.set_title(metric)
    ax.legend(loc="lower right")
    fig.tight_layout()
    return fig


def summary_html(result: Mapping) -> str:
    """The ranked indices of every metric as HTML tables."""
    import html

    e = html.escape
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>sensitivity</title><style>"
             "body{font-family:sans-serif;margin:2em} table{border-collapse:collapse;margin-bottom:1.5em}"
             "td,th{border:1px solid #999;padding:3px 8px;text-align:right} td:first-child{text-align:left}"
             f"</style></head><body><h1>Sensitivity of {e(str(result['scenario']))}</h1>"
             f"<p>{e(result['method'])}, N = {result['samples']}, {result['n_cases']} cases; 95 % confidence "
             "intervals</p>"]
    for metric, m in result["metrics"].items():
        parts.append(f"<h2>{e(metric)}</h2><p>mean {m['mean']:.6g}, variance {m['variance']:.4g}</p><table>")
        if result["method"] == "sobol":
            parts.append("<tr><th>rank</th><th>parameter</th><th>S1</th><th>± S1</th><th>ST</th><th>± ST</th></tr>")
            for i, r in enumerate(m["ranking"], 1):
                parts.append(f"<tr><td>{i}</td><td>{e(r['key'])}</td><td>{r['S1']:.3f}</td><td>{r['S1_conf']:.3f}</td>"
                             f"<td>{r['ST']:.3f}</td><td>{r['ST_conf']:.3f}</td></tr>")
        else:
            parts.append("<tr><th>rank</th><th>parameter</th><th>mu*</th><th>± mu*</th><th>sigma</th><th>mu</th></tr>")
            for i, r in enumerate(m["ranking"], 1):
                parts.append(f"<tr><td>{i}</td><td>{e(r['key'])}</td><td>{r['mu_star']:.4g}</td>"
                             f"<td>{r['mu_star_conf']:.3g}</td><td>{r['sigma']:.4g}</td><td>{r['mu']:.4g}</td></tr>")
        parts.append("</table>")
    parts.append("</body></html>\n")
    return "".join(parts)


def write_outputs(result: Mapping, out_dir) -> list[Path]:
    """``sensitivity.json``, ``sensitivity.html`` and one ``tornado-<i>.png`` per metric into
    `out_dir` (each written atomically, beside the case store)."""
    from jitterlab.io import atomic_path, write_json

    out_dir = Path(out_dir)
    written = [out_dir / "sensitivity.json", out_dir / "sensitivity.html"]
    figs = [tornado_figure(result, m) for m in result["metrics"]]
    write_json(written[0], result)
    with atomic_path(written[1]) as tmp:
        tmp.write_text(summary_html(result), encoding="utf-8")
    for i, fig in enumerate(figs):
        p = out_dir / f"tornado-{i}.png"
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=100, format="png")
        written.append(p)
    return written


def ishigami_indices(a: float = 7.0, b: float = 0.1) -> dict:
    """Exact first-order and total Sobol' indices of `ishigami` on [-π, π]³:
    V1 = ½(1 + bπ⁴/5)², V2 = a²/8, V13 = b²π⁸·8/225, V = V1 + V2 + V13.

    Examples
    --------
    >>> [round(v, 4) for v in ishigami_indices()["S1"]]
    [0.3139, 0.4424, 0.0]
    """
    v1 = 0.5 * (1 + b * np.pi ** 4 / 5) ** 2
    v2 = a * a / 8
    v13 = b * b * np.pi ** 8 * 8 / 225
    v = v1 + v2 + v13
    return {"S1": (v1 / v, v2 / v, 0.0), "ST": ((v1 + v13) / v, v2 / v, v13 / v)}


#: `ishigami_indices` for the usual a = 7, b = 0.1.
ISHIGAMI_INDICES = ishigami_indices()


def ishigami(x, a: float = 7.0, b: float = 0.1) -> np.ndarray:
    """Ishigami & Homma's test function sin x1 + a sin² x2 + b x3⁴ sin x1 (rows of `x`).

    Examples
    --------
    >>> float(ishigami(np.array([[0.0, 0.0, 0.0]]))[0])
    0.0
    """
    x = np.atleast_2d(np.asarray(x, float))
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


#: Convergence criterion of `convergence` (module docstring).
MAX_HALF_WIDTH = 0.1
CONVERGENCE_CRITERION = (f"every parameter's 95 % half-width of ST < {MAX_HALF_WIDTH} or < ST/3, and every ST at N "
                         "inside the 95 % interval at N/2")


def nested_study(study: SensitivityStudy, samples: int) -> SensitivityStudy:
    """The Sobol' study of `samples` (< N, a power of two) base points whose cases are the first
    ``samples (D + 2)`` cases of `study`.

    Raises
    ------
    InputError
        Not a Sobol' study, `samples` not a smaller power of two, or the sample rows differ.
    """
    if study.method != "sobol":
        raise InputError("convergence: only a Sobol' study has nested samples")
    if samples < 2 or samples >= study.samples or samples & (samples - 1):
        raise InputError(f"convergence: expected a power of two below {study.samples}, got {samples}")
    sub = dataclasses.replace(study, samples=int(samples))
    if not np.array_equal(sample_matrix(study)[:sub.n_cases], sample_matrix(sub)):
        raise InputError("convergence: the sample of the smaller study is not the head of the larger one")
    return sub


def _noise_keys(study: SensitivityStudy, noise_keys: Sequence[str]) -> list[str]:
    """`noise_keys` as a list, each a parameter of `study` (else InputError naming it)."""
    noise_keys = list(noise_keys)
    unknown = [k for k in noise_keys if k not in study.keys]
    if unknown:
        raise InputError(f"noise key {unknown[0]!r} is not a parameter of the study; parameters: "
                         f"{', '.join(study.keys)}")
    return noise_keys


def _mark_above_noise(rows: Sequence[dict], noise_keys: Sequence[str], index: str) -> float | None:
    """Set each row's ``above_noise``: the lower end of its 95 % interval of `index` (``index``
    ± ``index_conf``) above the upper end of the noise rows' (the highest of them); None for the
    noise rows and for every row without `noise_keys`. Returns the noise row's `index`, or None."""
    noise = [r for r in rows if r["key"] in noise_keys]
    top = max(noise, key=lambda r: r[index] + r[f"{index}_conf"]) if noise else None
    for r in rows:
        r["above_noise"] = (None if top is None or r["key"] in noise_keys
                            else bool(r[index] - r[f"{index}_conf"] > top[index] + top[f"{index}_conf"]))
    return top[index] if top else None


def stored_study(store) -> SensitivityStudy:
    """The sensitivity study whose cases `store` holds (its ``sweep.json``).

    Raises
    ------
    InputError
        No readable ``sweep.json``, or one that is not a sensitivity study's.
    """
    from jitterlab.sweep import _STORE_META

    path = Path(store) / _STORE_META
    try:
        spec = json.loads(path.read_text(encoding="utf-8"))["spec"]
        if spec.get("kind") != "sensitivity":
            raise ValueError("not a sensitivity study")
        return SensitivityStudy.from_dict(spec)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputError(f"{path}: not the store of a sensitivity study ({exc})") from None


def convergence(study: SensitivityStudy, records: Sequence[Mapping], samples: int | None = None,
                noise_keys: Sequence[str] = ()) -> dict:
    """Sobol' indices at N/2 and N from the stored cases, and the convergence criterion.

    Parameters
    ----------
    study : SensitivityStudy
    records : sequence of Mapping
        Stored cases (`run_study`); the first N (D + 2) must be complete.
    samples : int, optional
        N (default: the study's); N/2 is the nested half.
    noise_keys : sequence of str, optional
        Parameters that are not estimates but the realisation of a noise (a seed). Where a
        metric is chaotic in the inputs (slip sequences), changing any input also draws a new
        realisation, so the noise factor's ST is a floor under every other ST. A row is
        ``above_noise`` when the lower end of its 95 % interval of ST lies above the upper end of
        the noise factor's (the largest of them); None for the noise factors themselves, and
        for every row without `noise_keys`.

    Returns
    -------
    dict
        ``{"criterion", "samples": [N/2, N], "n_cases": [...], "noise_keys": [...], "metrics":
        {path: {"rows": [{key, ST, ST_conf, S1, S1_conf, ST_half, ST_conf_half, above_noise}],
        "converged": bool, "why": [..], "noise_ST": float or None}}}``.
    """
    noise_keys = _noise_keys(study, noise_keys)
    n = int(samples or study.samples)
    full = study if n == study.samples else nested_study(study, n)
    half = nested_study(full, n // 2)
    by_id = {int(r["case_id"]): r for r in records}
    res = {}
    for st in (half, full):
        recs = [by_id[i] for i in range(st.n_cases) if i in by_id]
        res[st.samples] = analyse(st, recs)
    out = {"criterion": CONVERGENCE_CRITERION, "samples": [half.samples, full.samples],
           "n_cases": [half.n_cases, full.n_cases], "parameters": res[full.samples]["parameters"],
           "noise_keys": noise_keys, "metrics": {}}
    for metric in study.metrics:
        big = {r["key"]: r for r in res[full.samples]["metrics"][metric]["ranking"]}
        small = {r["key"]: r for r in res[half.samples]["metrics"][metric]["ranking"]}
        rows, why = [], []
        for key in [r["key"] for r in res[full.samples]["metrics"][metric]["ranking"]]:
            b, h = big[key], small[key]
            rows.append({"key": key, "ST": b["ST"], "ST_conf": b["ST_conf"], "S1": b["S1"], "S1_conf": b["S1_conf"],
                         "ST_half": h["ST"], "ST_conf_half": h["ST_conf"]})
            if not (b["ST_conf"] < MAX_HALF_WIDTH or b["ST_conf"] < b["ST"] / 3):
                why.append(f"{key}: ST {b['ST']:.3f} ± {b['ST_conf']:.3f} (half-width neither below {MAX_HALF_WIDTH} "
                           "nor below ST/3)")
            if not abs(b["ST"] - h["ST"]) <= h["ST_conf"]:
                why.append(f"{key}: ST moved {h['ST']:.3f} -> {b['ST']:.3f}, more than the N/2 half-width "
                           f"{h['ST_conf']:.3f}")
        noise_st = _mark_above_noise(rows, noise_keys, "ST")
        out["metrics"][metric] = {"rows": rows, "converged": not why, "why": why, "noise_ST": noise_st,
                                  "mean": res[full.samples]["metrics"][metric]["mean"],
                                  "variance": res[full.samples]["metrics"][metric]["variance"]}
    return out


def convergence_markdown(conv: Mapping) -> str:
    """Markdown tables of a `convergence` result: per metric, ST ± half-width and S1 ± half-width
    at N, ST ± half-width at N/2, ranked by ST at N, and the verdict."""
    n_half, n_full = conv["samples"]
    c_half, c_full = conv["n_cases"]
    noise = list(conv.get("noise_keys") or [])
    lines = []
    for metric, m in conv["metrics"].items():
        lines.append(f"`{metric}` (mean {m['mean']:.4g}, variance {m['variance']:.3g}):")
        lines.append("")
        head = (f"| rank | estimate | ST (N = {n_full}, {c_full} cases) | S1 (N = {n_full}) | "
                f"ST (N = {n_half}, {c_half} cases) |")
        lines.append(head + (" above the noise's ST |" if noise else ""))
        lines.append("|---|---|---|---|---|" + ("---|" if noise else ""))
        for i, r in enumerate(m["rows"], 1):
            row = (f"| {i} | `{r['key']}` | {r['ST']:.3f} ± {r['ST_conf']:.3f} | {r['S1']:.3f} ± "
                   f"{r['S1_conf']:.3f} | {r['ST_half']:.3f} ± {r['ST_conf_half']:.3f} |")
            if noise:
                a = r.get("above_noise")
                row += " (the noise) |" if r["key"] in noise else (" yes |" if a else " no |")
            lines.append(row)
        lines.append("")
        if m["converged"]:
            lines.append(f"Converged by the criterion ({conv['criterion']}).")
        else:
            lines.append(f"Not converged by the criterion ({conv['criterion']}): " + "; ".join(m["why"]) + ".")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def screening(study: SensitivityStudy, records: Sequence[Mapping], noise_keys: Sequence[str] = ()) -> dict:
    """A Morris study's ranked μ* per metric (`analyse`), each row marked against a noise factor.

    Changing a factor by one step of the grid gives one elementary effect. Where the metric is
    chaotic in its inputs (slip sequences), a step of any factor also draws a new realisation,
    so a noise factor's μ* (a seed's: its steps change nothing but the realisation) is the part
    of every factor's μ* that is scatter. A row is ``above_noise`` when the lower end of its
    95 % interval of μ* lies above the upper end of the noise factor's (the largest of them);
    None for the noise factors themselves, and for every row without `noise_keys`.

    Returns
    -------
    dict
        `analyse`'s result with ``noise_keys``, each ranking row's ``above_noise`` and each
        metric's ``noise_mu_star`` (None without `noise_keys`).

    Raises
    ------
    InputError
        Not a Morris study, an unknown noise key, or the cases `analyse` refuses.
    """
    if study.method != "morris":
        raise InputError(f"screening: expected a Morris study, got {study.method!r}")
    noise_keys = _noise_keys(study, noise_keys)
    out = analyse(study, records)
    out["noise_keys"] = noise_keys
    for m in out["metrics"].values():
        m["noise_mu_star"] = _mark_above_noise(m["ranking"], noise_keys, "mu_star")
    return out


def screening_markdown(result: Mapping) -> str:
    """Markdown tables of a `screening` result: per metric, μ* ± its 95 % half-width, σ and μ,
    ranked by μ*, and whether each row stands above the noise factor's μ*."""
    noise = list(result.get("noise_keys") or [])
    lines = []
    for metric, m in result["metrics"].items():
        lines.append(f"`{metric}` (mean over the {result['n_cases']} cases {m['mean']:.4g}):")
        lines.append("")
        lines.append("| rank | estimate | μ* | ± (95 %) | σ | μ |" + (" above the noise's μ* |" if noise else ""))
        lines.append("|---|---|---|---|---|---|" + ("---|" if noise else ""))
        for i, r in enumerate(m["ranking"], 1):
            row = (f"| {i} | `{r['key']}` | {r['mu_star']:.3g} | {r['mu_star_conf']:.2g} | {r['sigma']:.3g} | "
                   f"{r['mu']:.3g} |")
            if noise:
                row += " (the noise) |" if r["key"] in noise else (" yes |" if r["above_noise"] else " no |")
            lines.append(row)
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"
