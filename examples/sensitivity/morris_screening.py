"""Analyse a Morris screening's store and write the generated parts of the docs.

    PYTHONPATH=src python examples/sensitivity/morris_screening.py STORE \
        [--json docs/morris-hst-1990.json] [--doc docs/calibration.md] \
        [--wall-s SECONDS] [--note TEXT] [--noise-key KEY ...]

The study is read from the store (its ``sweep.json``); the JSON holds the
`jitterlab.sensitivity.screening` result (and the run's wall time and note when given); in
`--doc` the block between ``<!-- morris-screening:start -->`` and
``<!-- morris-screening:end -->`` is replaced by `jitterlab.sensitivity.screening_markdown` of
the JSON (tests/test_sensitivity.py checks that the doc's block is exactly that).
``--noise-key`` names a parameter that is a noise realisation (a seed), not an estimate: the
tables say which estimates stand above its μ*.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

START, END = "<!-- morris-screening:start -->", "<!-- morris-screening:end -->"


def main(argv=None) -> int:
    from jitterlab.sensitivity import SensitivityStudy, screening, screening_markdown
    from jitterlab.sweep import read_store

    ap = argparse.ArgumentParser()
    ap.add_argument("store", type=Path)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--doc", type=Path, default=None)
    ap.add_argument("--wall-s", type=float, default=None)
    ap.add_argument("--note", default="")
    ap.add_argument("--noise-key", action="append", default=[])
    a = ap.parse_args(argv)
    meta = json.loads((a.store / "sweep.json").read_text())
    study = SensitivityStudy.from_dict(meta["spec"])
    res = screening(study, read_store(a.store).to_dict("records"), noise_keys=a.noise_key)
    res["study"] = study.to_dict()
    if a.wall_s is not None:
        res["wall_s"] = a.wall_s
    if a.note:
        res["note"] = a.note
    text = screening_markdown(res)
    print(text)
    if a.json:
        a.json.write_text(json.dumps(res, indent=1) + "\n", encoding="utf-8")
    if a.doc:
        doc = a.doc.read_text(encoding="utf-8")
        i, j = doc.index(START) + len(START), doc.index(END)
        a.doc.write_text(doc[:i] + "\n" + text + doc[j:], encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
