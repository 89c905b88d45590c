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

from pathlib import Path

from _study_docs import parser, publish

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
    from jitterlab.sensitivity import convergence, convergence_markdown, stored_study
    from jitterlab.sweep import read_store

    ap = parser(__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=None)
    ap.add_argument("--figure", type=Path, default=None)
    a = ap.parse_args(argv)
    study = stored_study(a.store)
    conv = convergence(study, read_store(a.store).to_dict("records"), a.samples, noise_keys=a.noise_key)
    publish(conv, study, convergence_markdown(conv), a, START, END)
    if a.figure:
        figure(conv, a.figure)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
