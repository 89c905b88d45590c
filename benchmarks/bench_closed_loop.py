"""Benchmark: one orbit of a built-in scenario's closed loop, linear path vs the nonlinear path
with the wheel assembly (and with the array mechanisms in the loop, where available).

The plant, the controller and the loads are the chain's own (structure stage + loads stage of
the scenario, the active controller), built once; then, in the same run and process:

- ``linear``    `linear_response` (the modal recursion; no actuator limits),
- ``nonlinear`` `nonlinear_response` with the scenario's wheel set and limits,
- ``nonlinear, limits far``  the same with every wheel limit at 1e6 N·m: it must agree with the
  linear path to rounding (its deviation is printed relative to the peak attitude),
- ``mechanisms in the loop`` (``--mechanisms``) `jitterlab.control.mechanism_loop.fly_mechanisms`:
  the drums and spreader bars integrated with the modes inside the loop at the mechanism step
  (pre-roll included), the thermal tip forces as the prescribed history. Different physics from
  the others (the mechanisms feel the loop), so its rms attitude is printed beside the linear
  path's rather than an agreement.

Medians of ``--repeat`` wall and CPU timings each (after one warm-up call that compiles the kernels); BLAS
threads as set by the environment (print below); the machine load is printed.

Run:  OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_closed_loop.py [--scenario hst-1990-phase3] [--repeat 3]
      [--mechanisms]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

import numpy as np

from jitterlab.chain import run_chain
from jitterlab.config import load_scenario
from jitterlab.constants import ARCSEC
from jitterlab.control.controllers import design_controllers
from jitterlab.control.plant import build_plant, discretize_plant
from jitterlab.control.simulate import equilibrium_state, linear_response, nonlinear_response
from jitterlab.control.stage import modal_model_for, simulation_inputs


def _median_time(fn, repeat, warm=None):
    (warm or fn)()  # warm-up (numba compile / cache load)
    ts, cs = [], []
    out = None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    return (statistics.median(ts), statistics.median(cs)), ts, out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="hst-1990-phase3")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--mechanisms", action="store_true", help="also the closed loop with the mechanisms in it")
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario)
    up = run_chain(sc, until="structure")
    upstream = {s: getattr(up, s) for s in ("orbit", "thermal", "loads", "structure") if getattr(up, s) is not None}
    cfg = sc.control
    model, _ = modal_model_for(sc, upstream)
    G = [g.direction for g in cfg.sensors.gyros] or None
    plant = build_plant(model, gyro_axes=G, max_flexible_modes=cfg.max_flexible_modes)
    k = design_controllers(cfg, plant.inertia)[cfg.active]
    dp = discretize_plant(plant, k.dt)
    t, loads, _, _ = simulation_inputs(cfg, k.dt, plant, upstream)
    n = t.size
    loads = np.zeros((n, plant.n_loads)) if loads is None else loads
    z = np.zeros((n, 3))
    x0 = equilibrium_state(dp, k, loads[0], z[0])
    act = cfg.actuators
    far = dataclasses.replace(act, torque_limit=1e6)
    print(f"scenario {args.scenario}, controller {cfg.active}: {plant.n_modes} modes, {plant.n_loads} load DOFs, "
          f"{n} steps at {1 / k.dt:g} Hz ({t[-1] - t[0]:.0f} s), wheel set {act.wheel_set}")
    print(f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}, "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    cases = {
        "linear": lambda: linear_response(dp, k, loads, z, z, z, x0=x0),
        "nonlinear (wheel limits)": lambda: nonlinear_response(dp, k, loads, z, z, z, act, x0=x0, wheels=True),
        "nonlinear, limits far": lambda: nonlinear_response(dp, k, loads, z, z, z, far, x0=x0),
    }
    warm = {}
    if args.mechanisms:
        from jitterlab.control.mechanism_loop import fly_mechanisms

        cases["mechanisms in the loop"] = lambda: fly_mechanisms(sc, model, k, t, upstream, act)
        warm["mechanisms in the loop"] = lambda: fly_mechanisms(sc, model, k, t[:40], upstream, act)
    res = {}
    for name, fn in cases.items():
        med, ts, out = _median_time(fn, args.repeat, warm.get(name))
        res[name] = (med, out)
        print(f"{name:28s} median wall {med[0]:7.3f} s, cpu {med[1]:7.3f} s  (wall {', '.join(f'{x:.3f}' for x in ts)})")
    th_l = res["linear"][1][0]
    th_f = res["nonlinear, limits far"][1][0]
    th_n = res["nonlinear (wheel limits)"][1][0]
    wh = res["nonlinear (wheel limits)"][1][4]
    peak = np.abs(th_l).max()
    print(f"nonlinear (limits far) vs linear: max |Δθ| / peak |θ| = {np.abs(th_f - th_l).max() / peak:.2e}")
    print(f"nonlinear (wheel limits) vs linear: max |Δθ| = {np.abs(th_n - th_l).max() / ARCSEC:.3e} arcsec "
          f"(peak wheel torque {wh.peak_torque_fraction:.3f} of the limit, saturated {wh.saturated_fraction:.4f})")
    if args.mechanisms:
        r = res["mechanisms in the loop"][1]
        th_m = r.theta[r.report]
        print(f"mechanisms in the loop: {r.t.size} periods ({r.report.sum()} reported, pre-roll "
              f"{t[0] - r.t[0]:.0f} s), {r.n_sub} sub-steps of {r.mechanism_step_s * 1e3:.3f} ms, "
              f"{r.slip_events} slips; rms attitude [arcsec] "
              f"{np.round(th_m.std(axis=0) / ARCSEC, 5).tolist()} vs linear with the loads stage's history "
              f"{np.round(th_l.std(axis=0) / ARCSEC, 5).tolist()}")
    base = res["linear"][0]
    for name, (med, _) in res.items():
        print(f"ratio {name} / linear: wall {med[0] / base[0]:.2f}, cpu {med[1] / base[1]:.2f}")


if __name__ == "__main__":
    main()
