"""What `sobol_convergence.py` and `morris_screening.py` share: their common options, and the
writing of a study's generated JSON and docs block."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def parser(description: str) -> argparse.ArgumentParser:
    """STORE, ``--json``, ``--doc``, ``--wall-s``, ``--note`` and ``--noise-key`` (repeatable)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("store", type=Path)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--doc", type=Path, default=None)
    ap.add_argument("--wall-s", type=float, default=None)
    ap.add_argument("--note", default="")
    ap.add_argument("--noise-key", action="append", default=[])
    return ap


def publish(result: dict, study, text: str, args, start: str, end: str) -> None:
    """Add the study (and the wall time and note when given) to `result`, print `text`, write
    the JSON (``--json``) and put `text` between `start` and `end` in ``--doc``."""
    from jitterlab.io import replace_marked_block

    result["study"] = study.to_dict()
    if args.wall_s is not None:
        result["wall_s"] = args.wall_s
    if args.note:
        result["note"] = args.note
    print(text)
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    if args.doc:
        replace_marked_block(args.doc, start, end, text)
