"""Benchmark: hub + two hinged panels, 600-s free response, jitterlab against Basilisk.

Run: ``OPENBLAS_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python benchmarks/bench_appendages.py [--repeat 3]``

The case and both models are those of ``tests/test_structure_peers_basilisk.py`` (imported from
there, one definition): 750 kg hub, two 100 kg panels on spring-damper hinges, panel 1 turned
by 0.1°, hub at rest, outputs every 0.1 s for 600 s.

- jitterlab: build both appendages (`build_hinged_panels`), Craig–Bampton, couple, free-free
  modes, then the linear response on the 6001 output times, (a) with modal damping
  (ζ from ΦᵀCΦ, closed-form modal solution) and (b) with the hinge dampers' C in the coupled
  first-order form (one matrix exponential, then 6000 steps);
- Basilisk: `Spacecraft` + two `HingedRigidBodyStateEffector`, RK4 at 0.01 s, or `--bsk-dt`
  (the setup is timed with it).

Reported: median wall times of `--repeat` runs, their ratio, and the agreement (max error over
the 600 s against Basilisk, relative to the peak of each signal).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import pathlib
import statistics
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent


def _case():
    path = HERE.parent / "tests" / "test_structure_peers_basilisk.py"
    spec = importlib.util.spec_from_file_location("peer_case", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--bsk-dt", type=float, default=0.01, help="Basilisk RK4 step [s] (default 0.01)")
    args = ap.parse_args(argv)
    if not 1 <= args.repeat <= 50:
        ap.error("--repeat: expected 1..50")
    case = _case()
    steps = case.DT_OUT / args.bsk_dt
    if not 1e-4 <= args.bsk_dt <= case.DT_OUT or abs(steps - round(steps)) > 1e-9:
        ap.error(f"--bsk-dt: expected a divisor of {case.DT_OUT} s, at least 1e-4 s")
    case.DT_BSK = args.bsk_dt
    t = np.arange(0.0, case.DURATION + case.DT_OUT / 2, case.DT_OUT)
    times = {"jitterlab_modal_s": [], "jitterlab_fe_damping_s": [], "basilisk_s": [], "basilisk_execute_s": []}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        w_md, th_md = case.jitterlab_free_response(t, damping="modal")
        t1 = time.perf_counter()
        w_fe, th_fe = case.jitterlab_free_response(t, damping="fe")
        t2 = time.perf_counter()
        tb, w_b, th_b, execute = case.basilisk_free_response()
        t3 = time.perf_counter()
        times["jitterlab_modal_s"].append(t1 - t0)
        times["jitterlab_fe_damping_s"].append(t2 - t1)
        times["basilisk_s"].append(t3 - t2)
        times["basilisk_execute_s"].append(execute)
    assert np.allclose(tb, t)
    med = {k: statistics.median(v) for k, v in times.items()}
    out = {
        "repeat": args.repeat,
        "load_average": os.getloadavg(),
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "default"),
        "basilisk_dt_s": case.DT_BSK,
        **{k: round(v, 4) for k, v in med.items()},
        "basilisk_over_jitterlab_modal": round(med["basilisk_s"] / med["jitterlab_modal_s"], 1),
        "basilisk_over_jitterlab_fe_damping": round(med["basilisk_s"] / med["jitterlab_fe_damping_s"], 1),
        "max_err_theta_rel_peak_modal": float(np.abs(th_md - th_b).max() / np.abs(th_b).max()),
        "max_err_hub_rate_rel_peak_modal": float(np.abs(w_md - w_b).max() / np.abs(w_b).max()),
        "max_err_theta_rel_peak_fe_damping": float(np.abs(th_fe - th_b).max() / np.abs(th_b).max()),
        "max_err_hub_rate_rel_peak_fe_damping": float(np.abs(w_fe - w_b).max() / np.abs(w_b).max()),
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
