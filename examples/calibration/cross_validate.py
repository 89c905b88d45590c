"""Cross-validation of the HST worked case: fit on hst-1990's observations only, predict the
other scenarios.

1. Calibrate the hst-1990 structure and thermal estimates from the worked-case files in this
   folder (`jitterlab.calibration.run_calibration`).
2. For every built-in HST scenario, carry a fitted value over only where the scenario has the
   same hardware as hst-1990 for that key (its own value equals hst-1990's): the 1993 arrays
   (SA-II) and their shields are different hardware, so the SA-I fit says nothing about them.
   (Equal values are a proxy for the same hardware: a scenario that inherits a key unchanged
   from hst-1990 gets the fitted value.)
3. Run the whole chain with and without the carried-over values and print the paper's checks
   side by side: dominant frequencies, V2 rms and the fraction of 60-s windows within the
   0.007-arcsec requirement.

Run:  OPENBLAS_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python examples/calibration/cross_validate.py
(minutes: a calibration with ~20 + ~80 evaluations, then eight whole-chain runs).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
SCENARIOS = ("hst-1990", "hst-1990-phase1", "hst-1990-phase3", "hst-1993")
#: The paper's numbers each row is checked against (paper words in docs/paper-checks.md).
CHECKS = (("dominant_frequencies_hz.V2", "≈0.1 Hz (V1, V2)"), ("dominant_frequencies_hz.V3", "≈0.6 Hz"),
          ("pointing.rms_arcsec.V2", "—"), ("pointing.fraction_within_requirement", "phase3 only: ≈95 % of the time"))


def _get(summary, dotted):
    node = summary
    for p in dotted.split("."):
        if not isinstance(node, dict) or p not in node:
            return None
        node = node[p]
    return node


def main():
    from jitterlab.calibration import overrides_for, run_calibration, scenario_value
    from jitterlab.chain import run_chain
    from jitterlab.config import load_scenario

    fitted = []
    for case in ("structure", "thermal"):
        cal, sc, _ = run_calibration("hst-1990", HERE / f"hst-1990-{case}-observations.toml",
                                     HERE / f"hst-1990-{case}-params.toml")
        for p, v, u, ok in zip(cal.parameters, cal.estimate, cal.uncertainty, cal.identifiable):
            print(f"fitted on hst-1990: {p.name} = {v:.6g} ± {u:.2g} {p.unit}{'' if ok else ' (not constrained)'}")
            fitted.append((p, v))
    base = load_scenario("hst-1990")
    print()
    print("| scenario | check | paper | hand-tuned | calibrated on hst-1990 |")
    print("|---|---|---|---|---|")
    for name in SCENARIOS:
        sc = load_scenario(name)
        carry = [(p, v) for p, v in fitted
                 if scenario_value(sc, p.key)[0] == scenario_value(base, p.key)[0]]
        over = overrides_for(sc, [p.key for p, _ in carry], [v for _, v in carry])
        a = run_chain(sc).summary()
        b = run_chain(load_scenario(name, overrides=over)).summary() if over else a
        for key, paper in CHECKS:
            va, vb = _get(a, key), _get(b, key)
            fmt = (lambda x: "—" if x is None else f"{x:.4g}")
            print(f"| {name} | `{key}` | {paper} | {fmt(va)} | {fmt(vb)}"
                  f"{'' if over else ' (no value carried over)'} |")


if __name__ == "__main__":
    main()
