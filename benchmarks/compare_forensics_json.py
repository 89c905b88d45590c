"""Compare the ``analyze --json`` and ``diagnose --json`` documents of two source trees on one file.

Runs ``jitterlab analyze FILE --json`` and ``jitterlab diagnose FILE --json`` (each a fresh
process) with ``PYTHONPATH=BEFORE`` and ``PYTHONPATH=AFTER`` and compares the documents: first
the bytes, then, where they differ, every value (path, before, after, relative difference of
numbers). Exit status 0 when every document is byte-identical, 1 otherwise (with
``--rtol R``: 0 when every number agrees within R relative and everything else is equal).

Usage::

    .venv/bin/python benchmarks/compare_forensics_json.py --before BEFORE/src --after src \
        --telemetry orbit.csv [--rtol 0]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

EXE = str(Path(sys.executable).with_name("jitterlab"))


def _doc(src: Path, argv: list[str]) -> bytes:
    env = dict(os.environ, PYTHONPATH=str(src))
    return subprocess.run([EXE, *argv], check=True, capture_output=True, env=env).stdout


def _diff(a, b, path="$"):
    """Yield (path, a, b, relative difference or None) for every differing leaf."""
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            yield path + " (keys)", list(a), list(b), None
        for k in a:
            if k in b:
                yield from _diff(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield path + " (length)", len(a), len(b), None
        for i, (x, y) in enumerate(zip(a, b)):
            yield from _diff(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float) and a != b:
        scale = max(abs(a), abs(b))
        yield path, a, b, (abs(a - b) / scale if scale > 0 and math.isfinite(scale) else math.inf)
    elif a != b or type(a) is not type(b):
        yield path, a, b, None


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--telemetry", required=True)
    ap.add_argument("--rtol", type=float, default=0.0, help="accepted relative difference of numbers")
    a = ap.parse_args()
    tel = str(Path(a.telemetry).resolve())
    ok = True
    for cmd in ("analyze", "diagnose"):
        argv = [cmd, tel, "--json"]
        db, da = _doc(Path(a.before).resolve(), argv), _doc(Path(a.after).resolve(), argv)
        if db == da:
            print(f"{cmd}: byte-identical ({len(da)} bytes)")
            continue
        diffs = list(_diff(json.loads(db), json.loads(da)))
        bad = [d for d in diffs if d[3] is None or d[3] > a.rtol]
        print(f"{cmd}: {len(diffs)} differing values, {len(bad)} beyond rtol {a.rtol:g}")
        for path, x, y, rel in diffs[:50]:
            print(f"  {path}: {x!r} -> {y!r}" + (f" (rel {rel:.2e})" if rel is not None else ""))
        ok = ok and (not bad if a.rtol > 0 else False)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
