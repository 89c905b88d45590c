"""Benchmark: closed-loop orbit at 40 Hz, rigid body + 50 flexible modes + PID + compensators.

Compares jitterlab's diagonalised linear path and its compiled step-by-step path with
``control.forced_response`` on the *same* discrete closed-loop system (same A, B, C, inputs),
in the same run, and reports the speed ratios and the agreement.

Run:  .venv/bin/python benchmarks/bench_control.py [--steps N] [--modes M] [--repeat R]
"""

from __future__ import annotations

import argparse
import time

import control
import numpy as np

from jitterlab.config import parse_section
from jitterlab.control import (ControlConfig, build_plant, closed_loop, design_controllers, discretize_plant,
                               reference_modal_model, simulate_closed_loop)
from jitterlab.control.config import ReferenceModeConfig, ReferencePlantConfig
from jitterlab.control.simulate import linear_response, nonlinear_response


def synthetic_plant(n_modes: int, seed: int = 0):
    """HST inertia + the three array modes + further modes spread over 1-15 Hz (EST, benchmark only)."""
    rng = np.random.default_rng(seed)
    modes = [ReferenceModeConfig(frequency_hz=0.11, axis="V2", inertia_fraction=0.003, damping_ratio=0.005),
             ReferenceModeConfig(frequency_hz=0.12, axis="V1", inertia_fraction=0.005, damping_ratio=0.005),
             ReferenceModeConfig(frequency_hz=0.66, axis="V3", inertia_fraction=0.002, damping_ratio=0.005)]
    for f in np.geomspace(1.0, 15.0, n_modes - 3):
        modes.append(ReferenceModeConfig(frequency_hz=float(f), axis=str(rng.choice(["V1", "V2", "V3"])),
                                         inertia_fraction=float(rng.uniform(1e-4, 2e-3)), damping_ratio=0.005))
    return build_plant(reference_modal_model(ReferencePlantConfig(modes=tuple(modes))))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=232_600, help="40 Hz steps (232,600 = one 96.9 min orbit)")
    ap.add_argument("--modes", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dense-loads", action="store_true",
                    help="white noise on every load DOF at every step (no zero loads to skip)")
    args = ap.parse_args(argv)
    plant = synthetic_plant(args.modes)
    cfg = parse_section(ControlConfig, {"active": "phase3", "controllers": {"phase3": {"filters": [
        {"frequency_hz": 0.11, "gain_db": 20, "damping_ratio": 0.2},
        {"frequency_hz": 0.62, "gain_db": 16, "damping_ratio": 0.12}]}}}, "bench")
    k = design_controllers(cfg, plant.inertia)["phase3"]
    dp = discretize_plant(plant, k.dt)
    cl = closed_loop(dp, k)
    n = args.steps
    t = np.arange(n) * k.dt
    rng = np.random.default_rng(1)
    loads = np.zeros((n, plant.n_loads))
    # quarter-sine build-ups over 60 s (paper Fig. 21) at a few times, plus small random impulses
    for t0 in (600.0, 2600.0, 4600.0):
        m = (t >= t0) & (t < t0 + 60.0)
        loads[m, :3] += np.sin(0.5 * np.pi * (t[m] - t0) / 60.0)[:, None] * 1e-2
        loads[t >= t0 + 60.0, :3] += 1e-2
    if args.dense_loads:
        loads += 1e-4 * rng.standard_normal(loads.shape)
    else:
        loads += 1e-4 * rng.standard_normal(loads.shape) * (rng.random(loads.shape) < 1e-3)
    A, B, C = (np.asarray(x) for x in (cl.sys.A, cl.sys.B, cl.sys.C))
    w = np.hstack([loads, np.zeros((n, 9))])
    C9 = C[:9]
    sys9 = control.ss(A, B, C9, np.zeros((9, B.shape[1])), k.dt)
    print(f"loads: {'dense white noise on every DOF' if args.dense_loads else '3 quarter-sine DOFs + sparse impulses'}")
    print(f"closed loop: {A.shape[0]} states, {B.shape[1]} inputs, {n} steps; plant {plant.n_modes} modes "
          f"({plant.n_flexible} flexible)")

    # warm-up (numba compile, BLAS threads)
    z3 = np.zeros((n, 3))
    linear_response(dp, k, loads[:1000], z3[:1000], z3[:1000], z3[:1000])
    nonlinear_response(dp, k, loads[:1000], np.zeros((1000, 3)), np.zeros((1000, 3)), np.zeros((1000, 3)))

    def best(fn):
        """Best of `--repeat` runs, wall clock and process CPU time (all threads).

        The development machine is shared by several engineers (load average often > 4 on 2
        cores), so wall times swing; the CPU time of this process is the steadier measure.
        """
        wall, cpu, out = [], [], None
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            out = fn()
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        return min(wall), min(cpu), out

    t_fast, c_fast, y_fast = best(lambda: np.hstack(linear_response(dp, k, loads, z3, z3, z3)))
    t_step, c_step, y_step = best(lambda: np.hstack(nonlinear_response(dp, k, loads, z3, z3, z3)[:3]))
    t_ref, c_ref, ref = best(lambda: control.forced_response(sys9, T=t, U=w.T))
    y_ref = np.asarray(ref.outputs).T

    def err(y):
        return float(np.max(np.abs(y - y_ref)) / np.max(np.abs(y_ref)))

    print(f"{'':24s}  wall [s]  cpu [s]  ratio wall  ratio cpu  max rel. error vs forced_response")
    print(f"control.forced_response : {t_ref:8.3f} {c_ref:8.3f}")
    print(f"jitterlab linear (modal): {t_fast:8.3f} {c_fast:8.3f} {t_ref / t_fast:10.1f}x {c_ref / c_fast:9.1f}x  "
          f"{err(y_fast):.2e}")
    print(f"jitterlab step-by-step  : {t_step:8.3f} {c_step:8.3f} {t_ref / t_step:10.1f}x {c_ref / c_step:9.1f}x  "
          f"{err(y_step):.2e}")
    ds = simulate_closed_loop(dp, k, t[:4000], loads=loads[:4000])
    assert ds.sizes["time"] == 4000


if __name__ == "__main__":
    main()
