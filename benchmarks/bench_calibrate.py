"""Benchmarks of calibration and sensitivity.

1. Calibration of the hst-1990 structure from telemetry (a pulse-test record of the structure
   with the -V2 boom EI 15 % low and damping 0.6 %): wall time serial vs a LocalCluster of 2
   workers (median of --repeat runs each, alternated), and the estimates.
2. Model evaluations of that fit: jitterlab's Jacobian (forward differences in scaled
   parameters, step 1e-4 of the bounds, the residual reused) vs scipy ``least_squares`` with its
   default finite differences (``jac="2-point"``, relative step √ε), same scaled problem, same
   start and tolerances.
3. Sobol' analysis of 8 parameters (structure estimates of hst-1990, metric: the first -V2
   out-of-plane frequency): cases per second serial (in this process) and on 2 Dask workers,
   2-worker efficiency = (rate on 2) / (2 × serial rate).

Run:  OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_calibrate.py [--repeat 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

#: Sobol' benchmark: 8 structure estimates of hst-1990 (keys in one table).
SOBOL_PARAMS = """
[[parameter]]
key = "spacecraft.appendages.+V2.blanket.areal_mass"
tied = ["spacecraft.appendages.-V2.blanket.areal_mass"]
bounds = ["0.8 kg/m**2", "1.2 kg/m**2"]
[[parameter]]
key = "spacecraft.appendages.+V2.blanket.tension"
tied = ["spacecraft.appendages.-V2.blanket.tension"]
bounds = ["10 N", "50 N"]
[[parameter]]
key = "spacecraft.appendages.+V2.blanket.shear_stiffness"
tied = ["spacecraft.appendages.-V2.blanket.shear_stiffness"]
bounds = ["300 N/m", "700 N/m"]
[[parameter]]
key = "spacecraft.appendages.+V2.boom.diameter"
tied = ["spacecraft.appendages.-V2.boom.diameter"]
bounds = ["20 mm", "24 mm"]
[[parameter]]
key = "spacecraft.appendages.+V2.boom.outer.thickness"
tied = ["spacecraft.appendages.-V2.boom.outer.thickness"]
bounds = ["0.08 mm", "0.12 mm"]
[[parameter]]
key = "structure.spreader_bar_mass"
bounds = ["2 kg", "5 kg"]
[[parameter]]
key = "spacecraft.appendages.-V2.stiffness_factor"
bounds = [0.6, 0.8]
[[parameter]]
key = "spacecraft.appendages.+V2.damping_ratio"
tied = ["spacecraft.appendages.-V2.damping_ratio"]
bounds = [0.005, 0.02]
"""
SOBOL_METRIC = 'modes["-V2 wing out-of-plane 1"].frequency_hz'


def _record(tmp: Path) -> Path:
    import pandas as pd

    from jitterlab.calibration import overrides_for, parse_scenario_key, pulse_test_record
    from jitterlab.config import load_scenario

    base = load_scenario("hst-1990")
    truth = {"spacecraft.appendages.-V2.stiffness_factor": 0.85 * base.spacecraft.appendages["-V2"].stiffness_factor,
             "spacecraft.appendages.+V2.damping_ratio": 0.006, "spacecraft.appendages.-V2.damping_ratio": 0.006}
    pert = load_scenario("hst-1990", overrides=overrides_for(base, [parse_scenario_key(k) for k in truth],
                                                               list(truth.values())))
    path = tmp / "pulse.parquet"
    pd.DataFrame(pulse_test_record(pert, seed=4)).to_parquet(path)
    return path


def bench_calibration(repeat: int):
    from jitterlab.calibration import dask_client, run_calibration

    with tempfile.TemporaryDirectory() as d:
        rec = _record(Path(d))
        serial, dask2, nev = [], [], []
        cal = None
        with dask_client(workers=2) as client:
            run_calibration("hst-1990", rec, client=client)  # warm the workers' imports
            for _ in range(repeat):
                t0 = time.perf_counter()
                cal, _, _ = run_calibration("hst-1990", rec)
                serial.append(time.perf_counter() - t0)
                nev.append(cal.n_evaluations)
                t0 = time.perf_counter()
                cal2, _, _ = run_calibration("hst-1990", rec, client=client)
                dask2.append(time.perf_counter() - t0)
                nev.append(cal2.n_evaluations)
        s, p = statistics.median(serial), statistics.median(dask2)
        print(f"calibration from telemetry (3 parameters, {len(cal.observations)} observations, "
              f"{cal.n_evaluations} evaluations, {cal.n_jacobians} Jacobians), median of {repeat}:")
        print(f"  serial {s:.1f} s, 2 Dask workers {p:.1f} s, speed-up {s / p:.2f}x "
              f"(runs: {', '.join(f'{x:.1f}' for x in serial)} / {', '.join(f'{x:.1f}' for x in dask2)})")
        print(f"  evaluations per run (serial, 2 workers alternating): {nev}")
        for prm, v, u in zip(cal.parameters, cal.estimate, cal.uncertainty):
            print(f"  {prm.name} = {v:.6g} ± {u:.2g}")
        rel = np.max(np.abs(cal2.estimate - cal.estimate) / np.abs(cal.estimate))
        print(f"  estimates on 2 workers vs serial: max relative difference {rel:.1e}")
        for _ in range(repeat):
            bench_evaluations(rec, cal)


def bench_evaluations(rec, cal):
    """The same fit with scipy's default finite-difference Jacobian."""
    from scipy.optimize import least_squares

    from jitterlab.calibration import ChainModel

    params, obs = cal.parameters, cal.observations
    model = ChainModel("hst-1990", tuple(p.name for p in params), tuple(o.key for o in obs))
    lo = np.array([p.lower for p in params])
    span = np.array([p.span for p in params])
    y = np.array([o.value for o in obs])
    sig = np.array([o.sigma for o in obs])
    n_eval = [0]

    def fun(u):
        n_eval[0] += 1
        return (model(lo + np.clip(u, 0, 1) * span) - y) / sig

    u0 = np.array([p.to_scaled(p.start) for p in params])
    t0 = time.perf_counter()
    res = least_squares(fun, u0, bounds=(0, 1), method="trf", x_scale="jac", xtol=1e-8, ftol=1e-8, gtol=1e-8,
                        max_nfev=60)
    dt = time.perf_counter() - t0
    est = lo + res.x * span
    print("model evaluations, same fit:")
    print(f"  jitterlab Jacobian (step 1e-4 of the bounds): {cal.n_evaluations} evaluations "
          f"(incl. the start and the final Jacobian for the covariance), chi2 {cal.chi2_after:.4g}")
    print(f"  scipy default '2-point' (step sqrt(eps)): {n_eval[0]} evaluations, {res.njev} Jacobians, "
          f"chi2 {2 * res.cost:.4g}, {dt:.0f} s, status {res.status}: {res.message}")
    print("  scipy estimates: " + ", ".join(f"{p.name} = {v:.6g}" for p, v in zip(params, est)))


def bench_sobol(repeat: int, samples: int = 4):
    from jitterlab.calibration import dask_client
    from jitterlab.sensitivity import make_study, run_cases, run_study

    with tempfile.TemporaryDirectory() as d:
        pfile = Path(d) / "p.toml"
        pfile.write_text(SOBOL_PARAMS)
        study = make_study("hst-1990", pfile, [SOBOL_METRIC], samples=samples, seed=0)
        n = study.n_cases
        run_cases(study, [0])  # warm this process
        ser, par = [], []
        with dask_client(workers=2) as client:
            run_cases(study, [0])
            client.run(lambda: __import__("jitterlab.structure"))
            for k in range(repeat):
                t0 = time.perf_counter()
                run_cases(study, range(n))
                ser.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                run_study(study, Path(d) / f"store{k}", client=client)
                par.append(time.perf_counter() - t0)
        rs, rp = n / statistics.median(ser), n / statistics.median(par)
        print(f"Sobol' of {study.n_params} parameters, N = {samples} ({n} cases, structure stage per case), "
              f"median of {repeat}:")
        print(f"  serial {rs:.2f} cases/s, 2 Dask workers {rp:.2f} cases/s, 2-worker efficiency {rp / (2 * rs):.2f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-calibration", action="store_true")
    ap.add_argument("--skip-sobol", action="store_true")
    a = ap.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.1f} (2 cores)")
    if not a.skip_calibration:
        bench_calibration(a.repeat)
    if not a.skip_sobol:
        bench_sobol(a.repeat)
    print(f"load average at end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
