"""Benchmark: the diagnosis of one orbit of gyro telemetry, against the forensics it builds on.

Measures, in one invocation on the same machine and the same synthetic record (one 5815-s
orbit at 10 Hz: array ring-downs at both terminators, a 0.35 Hz wheel line, gyro noise and
PD control torques):

1. the forensics stage (`jitterlab.telemetry.analyze.analyze`, with and without modal
   identification), the peer workload a user runs anyway;
2. the diagnosis engine on evidence from the record (`evidence_from_series` + `diagnose`
   against the HST catalog), i.e. the cost the diagnosis adds;
3. the controller phase test (`controller_phase`, band-pass + Hilbert) against an
   independent estimate, the phase of `scipy.signal.csd` at the line: time and agreement.

Usage::

    .venv/bin/python benchmarks/bench_diagnose.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy import signal


def record(fs: float = 10.0, duration: float = 5815.0, seed: int = 0):
    t = np.arange(0.0, duration, 1.0 / fs)
    rng = np.random.default_rng(seed)

    def ring(t0, f, z):
        w = 2 * np.pi * f
        tau = np.clip(t - t0, 0, None)
        return np.where(t >= t0, np.exp(-z * w * tau) * np.sin(w * tau), 0.0)

    rate = 2e-9 * rng.standard_normal((3, t.size))
    for t0 in (1840.0, 3970.0):
        rate[0] += 1.8e-7 * (ring(t0, 0.10, 0.01) + 0.8 * ring(t0, 0.11, 0.01))
        rate[1] += 3.0e-7 * (ring(t0, 0.10, 0.01) + 0.8 * ring(t0, 0.11, 0.01))
        rate[2] += 1.5e-7 * ring(t0, 0.6, 0.005)
    rate += 2e-8 * np.sin(2 * np.pi * 0.35 * t)
    sun = ((t < 1840.0) | (t >= 3970.0)).astype(float)
    # a PD law reacting to the rates (phase known: lag atan(Kp / (W Kd)) behind -w)
    wn = 2 * np.pi * 0.2
    theta = np.cumsum(rate, axis=1) / fs
    J = np.array([36046.0, 86868.0, 93848.0])[:, None]
    torque = -J * (wn**2 * theta + 2 * 0.7 * wn * rate)
    return t, rate, sun, torque


def best(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)

    from jitterlab.diagnose import diagnose, evidence_from_series, load_catalog, series_from_arrays
    from jitterlab.diagnose.evidence import controller_phase
    from jitterlab.telemetry.analyze import analyze
    from jitterlab.telemetry.readers import Telemetry

    t, rate, sun, torque = record()
    series = series_from_arrays(t, rate, sun=sun, torque_B=torque)
    tel = Telemetry(t=t, rates=rate, valid=np.ones(t.size, bool), sun=sun, torque=torque, source="bench",
                    nominal_dt=0.1)
    cat = load_catalog("hst")

    t_an, _ = best(lambda: analyze(tel, identify_modes=True), args.repeat)
    t_an0, _ = best(lambda: analyze(tel, identify_modes=False), args.repeat)
    t_dg, d = best(lambda: diagnose(evidence_from_series(series), cat), args.repeat)
    f0 = 0.1
    t_ph, cp = best(lambda: controller_phase(series, 1, f0), args.repeat * 3)

    def csd_phase():
        f, pxy = signal.csd(rate[1], torque[1], fs=10.0, nperseg=8192)
        return np.degrees(np.angle(pxy[np.argmin(np.abs(f - f0))]))

    t_csd, ph_csd = best(csd_phase, args.repeat * 3)
    print(f"record: {t.size} samples ({t[-1]:.0f} s at 10 Hz), catalog of {len(cat.sources)} sources")
    print(f"analyze (with ERA/SSI modes)      {t_an:8.3f} s")
    print(f"analyze (no modes)                {t_an0:8.3f} s")
    print(f"evidence + diagnose               {t_dg:8.3f} s   -> {t_dg / t_an:.2f} x analyze with modes, "
          f"{t_dg / t_an0:.2f} x analyze without")
    print(f"controller_phase (Hilbert)        {t_ph * 1e3:8.1f} ms  phase {cp.phase_deg:+.2f} deg")
    print(f"scipy.signal.csd phase (peer)     {t_csd * 1e3:8.1f} ms  phase {ph_csd:+.2f} deg  "
          f"-> time ratio {t_ph / t_csd:.2f}, difference {abs(cp.phase_deg - ph_csd):.2f} deg")
    print(f"top source: {d.ranking[0].source} ({d.ranking[0].verdict}); controller: "
          f"{d.verdict('pointing_control_system').verdict}")


if __name__ == "__main__":
    main()
