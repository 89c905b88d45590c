"""Benchmark: one orbit of the BI-STEM boom network, Crank–Nicolson + Newton vs scipy solve_ivp.

Same network, same start (the converged periodic state at orbital noon), same orbit
(hst-1990: 330 n mi, β = 0, T-dependent k and c_p, linear penumbra ramp), same breakpoints.
The peer is ``scipy.integrate.solve_ivp(method="BDF")`` with the analytic sparse Jacobian.
Accuracy of both is measured against a tight Radau reference on the output grid.

Run:  .venv/bin/python benchmarks/bench_thermal.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from jitterlab.config import load_scenario
from jitterlab.orbit import orbit_geometry
from jitterlab.thermal import _windows, output_times, simulate_case
from jitterlab.thermal.network import integrate, integrate_ivp


def best_of(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sc = load_scenario("hst-1990")
    geom = orbit_geometry(sc.orbit)
    P = geom.period
    print(f"one orbit = {P:.1f} s; hst-1990 seams_away; best of {args.repeat}")
    print(f"{'nodes':>6} {'CN [s]':>8} {'steps':>6} {'BDF [s]':>8} {'steps':>6} {'BDF/CN':>7} "
          f"{'CN err [K]':>10} {'BDF err [K]':>11}")
    for n in (11, 44):
        cfg = sc.thermal.__class__(**{**{f: getattr(sc.thermal, f) for f in sc.thermal.__dataclass_fields__},
                                      "nodes_per_sleeve": n, "cases": ("seams_away",)})
        case = simulate_case(cfg, geom, "seams_away")
        m = case.model
        T0 = case.transient.T[0]
        bps = m.loads.breakpoints(0.0, P)
        s = cfg.solver
        wins = _windows(geom, s)
        t_out = output_times(geom, s)
        t_cn, cn = best_of(lambda: integrate(m.network, T0, 0.0, P, m.loads, theta=s.theta, atol=s.atol,
                                             dt_max=s.dt_max, breakpoints=bps, windows=wins), args.repeat)
        # BDF tolerances chosen for an accuracy comparable to CN's (see the error columns)
        t_bdf, bdf = best_of(lambda: integrate_ivp(m.network, T0, 0.0, P, m.loads, method="BDF", rtol=1e-5,
                                                   atol=1e-3, breakpoints=bps, max_step=s.dt_max), args.repeat)
        ref = integrate_ivp(m.network, T0, 0.0, P, m.loads, method="Radau", rtol=1e-10, atol=1e-8,
                            breakpoints=bps, t_eval=t_out, max_step=5.0)
        e_cn = float(np.max(np.abs(cn.sample(ref.t) - ref.T)))
        e_bdf = float(np.max(np.abs(bdf.sample(ref.t) - ref.T)))
        print(f"{2 * n:>6} {t_cn:8.3f} {cn.n_steps:6d} {t_bdf:8.3f} {bdf.n_steps:6d} {t_bdf / t_cn:7.2f} "
              f"{e_cn:10.4f} {e_bdf:11.4f}")


if __name__ == "__main__":
    main()
