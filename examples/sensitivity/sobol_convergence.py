"""Analyse a Sobol' study's store at N and N/2 and write the generated parts of the docs.

    PYTHONPATH=src python examples/sensitivity/sobol_convergence.py STORE [--samples N] \
        [--json docs/sobol-hst-1990.json] [--figure docs/sobol-hst-1990.png] [--doc docs/calibration.md] \
        [--wall-s SECONDS] [--note TEXT] [--noise-key KEY ...]

The study is read from the store (its ``sweep.json``); the JSON holds the `convergence`
result (and the run's wall time and note when given); the figure is ST with its 95 % interval at
N/2 and N per metric; in `--doc` the block between ``<!-- sobol-convergence:start -->`` and
``<!-- sobol-convergence:end -->`` is replaced by `jitterlab.sensitivity.convergence_markdown`
of the JSON (tests/test_sensitivity.py checks that the doc's block is exactly that).
``--noise-key`` names a parameter that is a noise realisation (a seed), not an estimate: the
tables say which estimates stand above its total index, and the figure shades its interval.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

START, END = "<!-- sobol-convergence:start -->", "<!-- sobol-convergence:end -->"


def figure(conv, path: Path) -> None:
    from matplotlib.figure import Figure

    metrics = list(conv["metrics"])
    fig = Figure(figsize=(6.5 * len(metrics), 3.2))
    axs = fig.subplots(1, len(metrics), squeeze=False)[0]
    n_half, n_full = conv["samples"]
    for ax, metric in zip(axs, metrics):
        rows = conv["metrics"][metric]["rows"][::-1]
        y = list(range(len(rows)))
        ax.errorbar([r["ST_half"] for r in rows], [k + 0.15 for k in y], xerr=[r["ST_conf_half"] for r in rows],
                    fmt="o", capsize=3, label=f"ST, N = {n_half}")
        ax.errorbar([r["ST"] for r in rows], [k - 0.15 for k in y], xerr=[r["ST_conf"] for r in rows],
                    fmt="s", capsize=3, label=f"ST, N = {n_full}")
        ax.set_yticks(y, [r["key"].replace("spacecraft.appendages.", "").replace("control.controllers.", "")
                          for r in rows])
        ax.axvline(0.0, color="0.7", lw=0.8)
        noise = [r for r in rows if r["key"] in conv.get("noise_keys", [])]
        if noise:
            top = max(noise, key=lambda r: r["ST"] + r["ST_conf"])
            ax.axvspan(top["ST"] - top["ST_conf"], top["ST"] + top["ST_conf"], color="0.85", zorder=0,
                       label="the noise's ST (95 %)")
        ax.set_xlabel("total Sobol' index ST (95 % interval)")
        ax.set_title(metric, fontsize=9)
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main(argv=None) -> int:
    from jitterlab.sensitivity import SensitivityStudy, convergence, convergence_markdown
    from jitterlab.sweep import read_store

    ap = argparse.ArgumentParser()
    ap.add_argument("store", type=Path)
    ap.add_argument("--samples", type=int, default=None)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--figure", type=Path, default=None)
    ap.add_argument("--doc", type=Path, default=None)
    ap.add_argument("--wall-s", type=float, default=None)
    ap.add_argument("--note", default="")
    ap.add_argument("--noise-key", action="append", default=[])
    a = ap.parse_args(argv)
    meta = json.loads((a.store / "sweep.json").read_text())
    study = SensitivityStudy.from_dict(meta["spec"])
    recs = read_store(a.store).to_dict("records")
    conv = convergence(study, recs, a.samples, noise_keys=a.noise_key)
    conv["study"] = study.to_dict()
    if a.wall_s is not None:
        conv["wall_s"] = a.wall_s
    if a.note:
        conv["note"] = a.note
    text = convergence_markdown(conv)
    print(text)
    if a.json:
        a.json.write_text(json.dumps(conv, indent=1) + "\n", encoding="utf-8")
    if a.figure:
        figure(conv, a.figure)
    if a.doc:
        doc = a.doc.read_text(encoding="utf-8")
        i, j = doc.index(START) + len(START), doc.index(END)
        a.doc.write_text(doc[:i] + "\n" + text + doc[j:], encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
