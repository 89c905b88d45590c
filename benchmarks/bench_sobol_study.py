"""Sobol' cases per second of the hst-1990 jitter study, serial vs 2 Dask workers.

    nice -n 10 env OPENBLAS_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python benchmarks/bench_sobol_study.py \
        --cases 4 --repeat 3

The cases are the first `--cases` of the study of docs/calibration.md (examples/
sensitivity-hst-1990-sobol.toml, N = 64, metrics the worst 60-s window and the fraction within
the requirement: each case the chain through the control stage). Serial: `sensitivity.run_cases`
in this process; 2 workers: the same cases as one Dask task each (`sensitivity.run_cases`, the task
`run_study` sends) on a LocalCluster of 2 single-threaded workers started beforehand. Each worker process
and this one evaluate one case before timing (imports, numba kernels). Alternating serial and
parallel, median of `--repeat`; the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PARAMS = ROOT / "examples" / "sensitivity-hst-1990-sobol.toml"
METRICS = ["pointing.worst_window_rms_arcsec", "pointing.fraction_within_requirement"]


def main() -> int:
    from jitterlab.calibration import dask_client
    from jitterlab.sensitivity import make_study, run_cases

    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    print(f"load average at start: {os.getloadavg()}")
    study = make_study("hst-1990", PARAMS, METRICS, samples=64, seed=0)
    ids = list(range(1, 1 + a.cases))
    ser, par = [], []
    with dask_client(workers=2) as client:
        run_cases(study, [0])
        client.run(lambda: __import__("jitterlab.sensitivity").sensitivity.run_cases(study, [0]) and None)
        for k in range(a.repeat):
            t0 = time.perf_counter()
            run_cases(study, ids)
            ser.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            futs = client.map(run_cases, [study] * len(ids), [[i] for i in ids], pure=False)
            client.gather(futs)
            par.append(time.perf_counter() - t0)
            print(f"  repeat {k}: serial {ser[-1]:.1f} s, 2 workers {par[-1]:.1f} s", flush=True)
    n = len(ids)
    rs, rp = n / statistics.median(ser), n / statistics.median(par)
    print(f"{n} cases, median of {a.repeat}: serial {rs:.3f} cases/s ({statistics.median(ser) / n:.1f} s/case), "
          f"2 Dask workers {rp:.3f} cases/s, 2-worker efficiency {rp / (2 * rs):.2f}")
    print(f"runs: serial {[round(x, 1) for x in ser]} s, 2 workers {[round(x, 1) for x in par]} s")
    print(f"load average at end: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
