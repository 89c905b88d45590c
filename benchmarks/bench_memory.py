"""Benchmark: ``jitterlab run`` with numpy's transparent huge-page requests (numpy's default) and
without them (what the CLI does, `jitterlab.memory`), side by side in one run.

Each run is a fresh ``jitterlab run SCENARIO --no-cache`` process, alternately with
``NUMPY_MADVISE_HUGEPAGE=1`` (the user's own choice, which the CLI keeps: numpy's default
behaviour) and without the variable (the CLI turns the requests off), ``--repeat`` times.
Reported per setting: the median wall time, user and system CPU time of the process (its
children included, from ``resource.getrusage``) and minor page faults; the 1-minute load
average before and after; the kernel's ``transparent_hugepage`` settings, on which the effect
depends (with ``defrag = madvise`` a huge-page fault may compact memory synchronously). No
thread variables are set: the CLI runs its BLAS with one thread in both settings.

Usage::

    .venv/bin/python benchmarks/bench_memory.py [--scenario hst-1990] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXE = str(Path(sys.executable).with_name("jitterlab"))


def _thp() -> str:
    out = []
    for name in ("enabled", "defrag"):
        try:
            out.append(f"{name}: {Path('/sys/kernel/mm/transparent_hugepage', name).read_text().strip()}")
        except OSError:
            out.append(f"{name}: (not readable)")
    return "; ".join(out)


def _one(scenario: str, huge: bool, out: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "NUMPY_MADVISE_HUGEPAGE"}
    if huge:
        env["NUMPY_MADVISE_HUGEPAGE"] = "1"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([EXE, "run", scenario, "--no-cache", "--out", str(out)], env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"wall": wall, "user": after.ru_utime - before.ru_utime, "sys": after.ru_stime - before.ru_stime,
            "minflt": after.ru_minflt - before.ru_minflt}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="hst-1990")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    print(f"transparent huge pages: {_thp()}")
    print(f"load average at start: {os.getloadavg()}")
    runs: dict[bool, list[dict]] = {True: [], False: []}
    with tempfile.TemporaryDirectory(prefix="bench-memory-") as tmp:
        for k in range(a.repeat):
            for huge in (True, False):
                r = _one(a.scenario, huge, Path(tmp) / f"r{k}-{int(huge)}")
                runs[huge].append(r)
                print(f"  repeat {k}, huge pages {'on ' if huge else 'off'}: wall {r['wall']:.1f} s, "
                      f"user {r['user']:.1f} s, sys {r['sys']:.1f} s, {r['minflt']:,} minor faults", flush=True)
    print(f"load average at end: {os.getloadavg()}")
    print(f"\n`run {a.scenario} --no-cache`, median of {a.repeat}:\n")
    print("| numpy huge-page requests | wall [s] | user [s] | sys [s] | minor faults |")
    print("|---|---|---|---|---|")
    for huge, label in ((True, "on (numpy's default, NUMPY_MADVISE_HUGEPAGE=1)"), (False, "off (the CLI's setting)")):
        med = {f: statistics.median(r[f] for r in runs[huge]) for f in ("wall", "user", "sys", "minflt")}
        print(f"| {label} | {med['wall']:.1f} | {med['user']:.1f} | {med['sys']:.1f} | {med['minflt']:,.0f} |")
    on = statistics.median(r["wall"] for r in runs[True])
    off = statistics.median(r["wall"] for r in runs[False])
    print(f"\nwall time on / off: {on / off:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
