"""Unit-string parsing: the previous path (regex, then pint on the raw unit text) against `to_si`.

pint's unit parser is quadratic in a run of spaces inside the unit text ("1 m<N spaces>s"): the
previous `to_si` handed the text to pint as written. The current one refuses strings longer than
`jitterlab.units.MAX_TEXT` before parsing, and collapses whitespace runs (linear) before pint.
Both are timed on the same strings, medians of --repeat runs, after one warm-up call (pint's
registry is built once per process).

    python benchmarks/bench_units.py --repeat 3
"""

from __future__ import annotations

import argparse
import re
import statistics
import time

_PREVIOUS = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def previous_to_si(text):
    """The previous parse path, as it was: the pattern, then pint on the unit text as written."""
    from jitterlab.units import _registry

    m = _PREVIOUS.match(text)
    try:
        return _registry().Quantity(float(m.group(1)), m.group(2)).to("m").magnitude
    except Exception:
        return None


def _time(fn, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main():
    from jitterlab.errors import InputError
    from jitterlab.units import MAX_TEXT, to_si

    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sizes", type=int, nargs="+", default=[190, 2_000, 4_000, 8_000, 16_000])
    args = ap.parse_args()
    previous_to_si("1 m")
    to_si("1 m", "m", "x")

    def current(text):
        try:
            return to_si(text, "m/s", "x")
        except InputError:
            return None

    print(f"| spaces inside the unit | previous [s] | current [s] | current: refused (> {MAX_TEXT} chars)? |")
    print("|---|---|---|---|")
    for n in args.sizes:
        text = "1 m" + " " * n + "/s"
        t_old = _time(lambda: previous_to_si(text), args.repeat)
        t_new = _time(lambda: current(text), args.repeat)
        print(f"| {n:,} | {t_old:.3g} | {t_new:.2g} | {'yes' if len(text) > MAX_TEXT else 'no, parsed'} |")


if __name__ == "__main__":
    main()
