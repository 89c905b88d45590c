"""Benchmark: ``analyze``/``diagnose`` of one telemetry file, a 'before' and an 'after' tree, with CPU time.

Each command runs as a fresh ``jitterlab`` process, alternately with ``PYTHONPATH=BEFORE`` and
``PYTHONPATH=AFTER``, ``--repeat`` times; the table gives the median wall time, the median CPU
time (user + system of the process) and the shortest wall time of each, and the 1-minute load
average around the runs. On a shared machine the shortest run is the one least disturbed by
the others. A command is ``analyze`` or ``diagnose`` (run on the file with ``--json``) or a
whole argument list in quotes, where ``TEL`` stands for the file.

Usage::

    .venv/bin/python benchmarks/bench_forensics.py --before BEFORE/src --after src --telemetry orbit.csv \
        [--repeat 7] [analyze diagnose 'diagnose analysis.json --telemetry TEL --json']
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

EXE = str(Path(sys.executable).with_name("jitterlab"))


def _run(src: str, argv: list[str]) -> tuple[float, float]:
    env = dict(os.environ, PYTHONPATH=src)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([EXE, *argv], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--telemetry", required=True)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("commands", nargs="*", default=["analyze", "diagnose"])
    a = ap.parse_args()
    tel = str(Path(a.telemetry).resolve())
    trees = {"before": str(Path(a.before).resolve()), "after": str(Path(a.after).resolve())}
    print("| command | before: median wall / median CPU / shortest wall [s] | after: the same [s] | "
          "before / after (median wall) | load avg (1 min) |")
    print("|---|---|---|---|---|")
    for c in a.commands:
        argv = [x if x != "TEL" else tel for x in c.split()] if " " in c else [c, tel, "--json"]
        res: dict[str, list] = {k: [] for k in trees}
        loads = []
        for _ in range(a.repeat):
            loads.append(os.getloadavg()[0])
            for k, src in trees.items():
                res[k].append(_run(src, argv))
        loads.append(os.getloadavg()[0])
        cells = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v), min(w for w, _ in v))
                 for k, v in res.items()}
        text = " ".join(argv).replace(tel, Path(tel).name)
        print(f"| `jitterlab {text}` | " + " | ".join("{:.2f} / {:.2f} / {:.2f}".format(*cells[k]) for k in trees)
              + f" | {cells['before'][0] / cells['after'][0]:.2f}x | {min(loads):.1f}-{max(loads):.1f} |", flush=True)


if __name__ == "__main__":
    main()
