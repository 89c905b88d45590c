"""Telemetry forensics on a synthetic HST-like record, end to end (copy and adapt).

Makes one orbit of six-gyro telemetry whose truth is known (0.100/0.120/0.600 Hz array modes
ringing down after each terminator, gyro 5 failing half-way), writes it as CSV with the gyro-axes
file, and runs what ``jitterlab analyze FILE --gyro-axes AXES --out DIR`` runs:

    .venv/bin/python examples/telemetry_forensics.py [OUTDIR]
"""

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from jitterlab.telemetry.analyze import analyze, write_figures
from jitterlab.telemetry.gyros import hst_gyro_axes, write_gyro_axes
from jitterlab.telemetry.readers import read_telemetry
from jitterlab.telemetry.synthetic import TRUTH_HST, synthetic_telemetry

out = Path(sys.argv[1] if len(sys.argv) > 1 else "forensics-out")
out.mkdir(parents=True, exist_ok=True)

d = synthetic_telemetry(duration_s=5800.0, fs=5.0, seed=1)
axes = hst_gyro_axes()
g = axes @ np.vstack([d["v1"], d["v2"], d["v3"]])   # what each gyro sees
g[4, g.shape[1] // 2:] = np.nan                      # gyro 5 fails half-way
frame = pd.DataFrame({"t": d["t"], **{f"g{k + 1}": g[k] for k in range(6)}, "sun": d["sun"]})
frame.to_csv(out / "telemetry.csv", index=False)
write_gyro_axes(out / "gyro_axes.csv", axes, comment="HST-like skewed six-gyro set (EST geometry)")

tel = read_telemetry(out / "telemetry.csv", gyro_axes=out / "gyro_axes.csv")
an = analyze(tel)
write_figures(an, out / "figures")
s = an.summary
print(f"gyros used: {', '.join(s['gyros_used'])}")
print("identified modes (truth " + ", ".join(f"{f:.3f} Hz / {100 * z:.1f} %" for f, z in TRUTH_HST) + "):")
for m in s["modes"]:
    print(f"  {m['axis']}: {m['frequency_hz']:.4f} Hz, zeta {100 * m['damping_ratio']:.2f} % "
          f"(+/- {100 * m['damping_std']:.2f} %), {m['method'].upper()}")
for b in s["beats"]:
    print(f"  beat on {b['axis']}: {b['frequencies_hz'][0]:.4f} / {b['frequencies_hz'][1]:.4f} Hz -> "
          f"{b['beat_period_s']:.1f} s")
j = s["jitter"]
print(f"LOS jitter within {j['requirement_arcsec']:.3f} arcsec for {100 * j['fraction_within_requirement']:.1f} % "
      f"of the {j['window_s']:.0f}-s windows; worst {j['worst_window_rms_arcsec']:.3f} arcsec")
for w in s["warnings"]:
    print("warning:", w)
print(f"figures in {out / 'figures'}")
