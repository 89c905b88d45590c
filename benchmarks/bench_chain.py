"""Benchmark: the whole chain (``jitterlab run hst-1990``) and sweep scaling on Dask.

Measures, in one invocation on the same machine:

1. ``jitterlab run SCENARIO --out DIR`` as a subprocess: wall time and peak resident memory
   (``ru_maxrss`` of the child), averaged over ``--repeat`` runs.
2. A sweep of ``--cases`` cases (grid over beta x Monte Carlo over altitude, ``compute`` =
   ``--compute``): a plain in-process loop (`jitterlab.sweep.run_serial`, the peer: no Dask),
   then a LocalCluster with 1 and with 2 workers, each with one case per task and with
   ``--batch`` cases per task. Cluster start-up is timed apart. Prints the ratios and the
   2-worker scaling efficiency ``T1 / (2 T2)``.

Usage::

    .venv/bin/python benchmarks/bench_chain.py [--scenario hst-1990] [--cases 200] [--compute thermal] [--core-rows]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def bench_run(scenario: str, repeat: int) -> tuple[float, float]:
    exe = Path(sys.executable).with_name("jitterlab")
    walls, peaks = [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
            subprocess.run([str(exe), "run", scenario, "--out", d], check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            walls.append(time.perf_counter() - t0)
            peaks.append(max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) / 1024.0)
    return min(walls), max(peaks)


def bench_sweep(n_cases: int, compute: str, batch: int, extra_rows: bool = True):
    from jitterlab.sweep import load_spec, run_serial, run_sweep

    n_beta = 5
    spec = load_spec({"name": "bench", "scenario": "hst-1990", "seed": 1, "compute": compute,
                      "grid": {"orbit.beta": [f"{b} deg" for b in range(0, 5 * n_beta, 5)]},
                      "monte_carlo": {"samples": max(1, n_cases // n_beta),
                                      "params": {"orbit.altitude": {"dist": "uniform", "low": 590, "high": 615,
                                                                    "unit": "km"}}}})
    times = {}
    from jitterlab.sweep import run_case

    run_case(spec, 0)  # imports and first validation, as the workers' warm-up below
    t0 = time.perf_counter()
    run_serial(spec)
    times["serial loop (no Dask)"] = time.perf_counter() - t0
    from distributed import Client

    startup = {}
    from jitterlab.sweep import local_cluster

    for w, prof in ((1, True), (1, False), (2, False)) if extra_rows else ((1, False), (2, False)):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            with local_cluster(w, worker_profile=prof) as cl, Client(cl) as client:
                # workers import the package and validate a scenario once (as the serial loop did)
                client.run(lambda: __import__("jitterlab.sweep").sweep.run_case(spec.to_dict(), 0))
                startup[w] = time.perf_counter() - t0
                for b in _batches(batch):
                    t0 = time.perf_counter()
                    rep = run_sweep(spec, Path(d) / f"s{b}", client=client, batch=b)
                    times[f"LocalCluster, {w} worker{'s' if w > 1 else ''}{', Dask profiler on' if prof else ''}, "
                          f"batch {b or 'auto'}"] = time.perf_counter() - t0
                    assert rep.n_run == spec.n_cases
    if not extra_rows:
        return spec.n_cases, times, startup
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        rep = run_sweep(spec, Path(d) / "inproc", workers=1)
        times["run_sweep --workers 1 (in-process)"] = time.perf_counter() - t0
        assert rep.n_run == spec.n_cases and rep.scheduler == "in-process"
    return spec.n_cases, times, startup


def _batches(batch: int) -> list:
    """Batch sizes measured: 1, `batch` and automatic (None); `batch` 0: only the automatic one."""
    return [None] if batch == 0 else [1, batch, None]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="hst-1990")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--compute", default="orbit", help="chain stage each sweep case runs up to")
    ap.add_argument("--batch", type=int, default=20, help="cases per task, besides 1 and automatic (0: none)")
    ap.add_argument("--skip-run", action="store_true")
    ap.add_argument("--core-rows", action="store_true", help="only the serial loop and 1 and 2 workers (no "
                    "profiler-on and in-process rows): the long whole-chain sweeps")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} CPUs, python {sys.version.split()[0]}")
    if not args.skip_run:
        wall, peak = bench_run(args.scenario, args.repeat)
        print(f"jitterlab run {args.scenario}: wall {wall:.2f} s (best of {args.repeat}), peak RSS {peak:.0f} MiB")
    from jitterlab.cli import limited_threads

    print(f"load average (1, 5, 15 min) at the start: {os.getloadavg()}")
    with limited_threads():  # the serial loop with one BLAS thread, as Dask's workers get
        n, times, startup = bench_sweep(args.cases, args.compute, args.batch, extra_rows=not args.core_rows)
    print(f"sweep of {n} cases, compute={args.compute!r} (cluster start-up excluded: "
          f"{startup[1]:.1f} s for 1 worker, {startup[2]:.1f} s for 2):")
    base = times["serial loop (no Dask)"]
    for k, v in times.items():
        print(f"  {k:<36} {v:8.2f} s   ratio to serial loop {v / base:6.2f}")
    for b in _batches(args.batch):
        b = b or "auto"
        t1, t2 = times[f"LocalCluster, 1 worker, batch {b}"], times[f"LocalCluster, 2 workers, batch {b}"]
        print(f"  batch {b}: speed-up 2 vs 1 worker {t1 / t2:.2f}x; scaling efficiency T1/(2 T2) = {t1 / (2 * t2):.0%}")
    print(f"load average (1, 5, 15 min) at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
