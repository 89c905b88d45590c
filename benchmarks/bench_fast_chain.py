"""Benchmark: wall time of the CLI commands, a 'before' and an 'after' source tree side by side.

Each command runs as a fresh ``jitterlab`` process (the user's view: imports, scenario loading,
kernel cache loading and the work), alternately with ``PYTHONPATH=BEFORE`` and
``PYTHONPATH=AFTER``, ``--repeat`` times; the table gives the median of each, the ratio, and the
1-minute load average of the (shared) machine around the runs. No thread variables are set
(the user's default environment); set them in the shell to measure otherwise.

The rows use ``--no-cache`` (every stage computed; the stage commands, which have no such option
before, an empty cache) unless the row says ``cached``: for each
tree, the first cached row runs ``run hst-1990`` once to fill a fresh cache of that tree's own
(not timed), and every cached command starts from that cache (the entries a timed command added
are removed before the next). ``run cached, controller changed`` then times a run of the same
scenario with only the flown controller changed (``extends`` + ``[control] active``), the
"second run"; the cached ``simulate-telemetry`` rows time records of several lengths from the
cached stages, and the cached stage rows the stage commands after a run. A row whose command the
'before' tree does not have is timed on the 'after' tree only.

Usage::

    .venv/bin/python benchmarks/bench_fast_chain.py --before /path/to/main/src --after src \
        [--repeat 3] [--only 'run;thermal'] [--telemetry orbit.csv]   (--only: exact row names)
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXE = str(Path(sys.executable).with_name("jitterlab"))


def _commands(tmp: Path) -> dict[str, tuple[list[str], list[str]]]:
    """Row name -> (argv before, argv after)."""
    out = lambda name: str(tmp / name)  # noqa: E731
    tel = str(tmp / "tel.csv")
    return {
        "run": (["run", "hst-1990", "--out", out("r"), "--no-cache"],) * 2,
        "run cached, controller changed": (["run", str(tmp / "phase3.toml"), "--out", out("r2")],) * 2,
        "thermal cached": (["thermal", "hst-1990", "--json"],) * 2,
        "modes cached": (["modes", "hst-1990", "--json"],) * 2,
        "loads cached": (["loads", "hst-1990", "--json"],) * 2,
        "control cached": (["control", "hst-1990", "--json"],) * 2,
        "thermal": (["thermal", "hst-1990", "--json"],) * 2,
        "modes": (["modes", "hst-1990", "--json"],) * 2,
        "loads": (["loads", "hst-1990", "--json"],) * 2,
        "control": (["control", "hst-1990", "--json"],) * 2,
        "scenarios": (["scenarios", "--json"],) * 2,
        "scenarios --show": (["scenarios", "--show", "hst-1990", "--json"],) * 2,
        "orbit": (["orbit", "--altitude-km", "611", "--beta-deg", "0", "--json"],) * 2,
        "simulate-telemetry 600 s": (["simulate-telemetry", "hst-1990", "--duration-s", "600", "--out", tel,
                                      "--no-cache"],) * 2,
        "simulate-telemetry 600 s cached": (["simulate-telemetry", "hst-1990", "--duration-s", "600",
                                             "--out", tel],) * 2,
        "simulate-telemetry 60 s cached": (["simulate-telemetry", "hst-1990", "--duration-s", "60",
                                            "--out", tel],) * 2,
        "simulate-telemetry 5815 s cached": (["simulate-telemetry", "hst-1990", "--out", tel],) * 2,
        "analyze": (["analyze", "ORBIT", "--json"],) * 2,
        "diagnose": (["diagnose", "ORBIT", "--json"],) * 2,
    }


def _time(argv, src, env_extra=None) -> float:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(src)
    env.update(env_extra or {})
    t0 = time.perf_counter()
    subprocess.run([EXE, *argv], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", default="", help="rows to run, separated by ';' (exact names)")
    ap.add_argument("--telemetry", default=None,
                    help="10 Hz telemetry of one orbit for the analyze/diagnose rows (simulate-telemetry "
                    "hst-1990 --out FILE.csv); without it those rows are skipped")
    a = ap.parse_args()
    before, after = Path(a.before).resolve(), Path(a.after).resolve()
    tmp = Path(tempfile.mkdtemp(prefix="bench-fast-chain-"))
    (tmp / "phase3.toml").write_text('name = "hst-1990-phase3-flown"\nextends = "hst-1990"\n\n'
                                     '[control]\nactive = "phase3"\n')
    caches = {"before": tmp / "cache-before", "after": tmp / "cache-after"}
    filled: dict[str, set] = {}  # tree -> entries of its one `run hst-1990` (the cached rows' start)
    rows = _commands(tmp)
    only = [s.strip() for s in a.only.split(";") if s.strip()]
    print("| command | before [s] | after [s] | before / after | load avg (1 min) |")
    print("|---|---|---|---|---|")

    def timed(tree, src, argv, cached):
        env = {"JITTERLAB_CACHE_DIR": str(caches[tree] if cached else tmp / "cache-empty")}
        shutil.rmtree(tmp / "cache-empty", ignore_errors=True)  # an uncached row finds nothing
        if cached:
            if tree not in filled:  # fill the tree's cache once (not timed) ...
                shutil.rmtree(caches[tree], ignore_errors=True)
                _time(["run", "hst-1990", "--out", str(tmp / f"fill-{tree}")], src, env)
                filled[tree] = {p.name for p in caches[tree].iterdir()}
            for p in caches[tree].iterdir():  # ... and drop what a timed command added
                if p.name not in filled[tree]:
                    shutil.rmtree(p, ignore_errors=True)
        elif "--no-cache" not in argv and argv[0] in ("run", "simulate-telemetry"):
            raise SystemExit(f"{' '.join(argv)}: an uncached row must say --no-cache")
        return _time(argv, src, env)

    for name, (argv_b, argv_a) in rows.items():
        if only and name not in only:
            continue
        if name in ("analyze", "diagnose"):
            if a.telemetry is None:
                continue
            argv_b = argv_a = [x if x != "ORBIT" else str(Path(a.telemetry).resolve()) for x in argv_a]
        tb, ta, loads = [], [], []
        for _ in range(a.repeat):
            loads.append(os.getloadavg()[0])
            if argv_b is not None:
                tb.append(timed("before", before, argv_b, "cached" in name))
            ta.append(timed("after", after, argv_a, "cached" in name))
            loads.append(os.getloadavg()[0])
        mb = statistics.median(tb) if tb else float("nan")
        ma = statistics.median(ta)
        print(f"| `jitterlab {' '.join(argv_a).replace(str(tmp) + '/', '')}` ({name}) | {mb:.2f} | {ma:.2f} | "
              f"{mb / ma:.2f}x | {min(loads):.1f}-{max(loads):.1f} |", flush=True)
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
