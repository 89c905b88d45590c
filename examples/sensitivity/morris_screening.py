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

from _study_docs import parser, publish

START, END = "<!-- morris-screening:start -->", "<!-- morris-screening:end -->"


def main(argv=None) -> int:
    from jitterlab.sensitivity import screening, screening_markdown, stored_study
    from jitterlab.sweep import read_store

    a = parser(__doc__.splitlines()[0]).parse_args(argv)
    study = stored_study(a.store)
    res = screening(study, read_store(a.store).to_dict("records"), noise_keys=a.noise_key)
    publish(res, study, screening_markdown(res), a, START, END)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
