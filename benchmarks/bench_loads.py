"""Benchmark: a whole orbit of stick-slip for both wings (2 drums + 4 compensators).

Work: `jitterlab.loads.mechanisms.simulate_mechanisms` on the hst-1990 [loads] table with the
paper's quarter-sine boom gradients (no thermal stage, so only the stick-slip is timed), one
orbit (5815 s) at the configured 2 ms step, no warm-up orbit. The peer is the same sequential
kernel run as plain Python (numba's ``py_func``) on a 1/50 slice of the orbit, scaled to an orbit
— the cost one would pay without compilation. Also timed: the LuGre model at 0.5 ms.

Run:  .venv/bin/python benchmarks/bench_loads.py
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from jitterlab.config import load_scenario
from jitterlab.loads import friction
from jitterlab.loads.mechanisms import paper_boom_thermal, simulate_mechanisms
from jitterlab.orbit import orbit_geometry


def _time(fn, repeat=3):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    from jitterlab.loads.config import loads_problem

    sc = load_scenario("hst-1990", {"loads.warmup_orbits": 0})
    cfgs = {w: loads_problem(sc, w) for w in ("+V2", "-V2")}
    cfg = cfgs["+V2"]
    geom = orbit_geometry(sc.orbit)
    th = {w: paper_boom_thermal(geom, c) for w, c in cfgs.items()}
    simulate_mechanisms(geom, th, cfgs)  # compile / load the numba cache
    t_k, r = _time(lambda: simulate_mechanisms(geom, th, cfgs))
    cfgs_l = {w: dataclasses.replace(c, friction_model="lugre", friction_step=5e-4) for w, c in cfgs.items()}
    simulate_mechanisms(geom, th, cfgs_l)
    t_l, rl = _time(lambda: simulate_mechanisms(geom, th, cfgs_l), repeat=1)

    # peer: the same kernel, interpreted, on one compensator over 1/50 orbit, scaled
    P = geom.period
    frac = 1.0 / 50.0
    td = np.array([0.0, P * frac])
    xd = np.array([0.0, 5e-3 * frac])
    p = friction.FrictionParams(static=2.0, kinetic=1.2, stribeck_velocity=1e-5, stribeck_exponent=1.0)
    steps = int(round(P * frac / cfg.friction_step))

    def kernel(fn):
        return fn(0, td, xd, np.zeros(2), 1.75, 2000.0, 5.9, 2.0, 1.2, 1e-5, 1.0, 0.0, 0.0, 0.0, 1e-8,
                  0.0, cfg.friction_step, steps, 50, 0.0, 0.0)

    kernel(friction._kernel)
    t_nb, _ = _time(lambda: kernel(friction._kernel))
    t_py, _ = _time(lambda: kernel(friction._kernel.py_func), repeat=1)
    n_mech = 6
    steps_orbit = int(round(P / cfg.friction_step))
    print(f"orbit {P:.1f} s, step {cfg.friction_step * 1e3:g} ms, {steps_orbit} steps x {n_mech} mechanisms")
    print(f"numba Karnopp, both wings, whole orbit : {t_k:8.3f} s per orbit  ({len(r.slip_events)} slips)")
    print(f"numba LuGre (0.5 ms), both wings, orbit: {t_l:8.3f} s per orbit  ({len(rl.slip_events)} slips)")
    per_step_nb = t_nb / steps
    per_step_py = t_py / steps
    print(f"kernel alone: numba {per_step_nb * 1e9:7.1f} ns/step, pure Python {per_step_py * 1e9:9.1f} ns/step")
    print(f"pure-Python peer, scaled to both wings x one orbit: {per_step_py * steps_orbit * n_mech:8.1f} s")
    print(f"ratio pure Python / numba (kernel)   : {per_step_py / per_step_nb:8.1f}x")
    print(f"ratio pure Python (scaled) / numba (whole simulate_mechanisms): "
          f"{per_step_py * steps_orbit * n_mech / t_k:8.1f}x")


if __name__ == "__main__":
    main()
