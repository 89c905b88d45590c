"""``jitterlab run``: the whole chain for a scenario, with its output files.

Writes ``DIR/summary.json``, ``DIR/results.nc``, ``DIR/figures/*.png`` and ``DIR/report.html``.
All of them are first written into a staging directory beside ``DIR`` and moved into place only
when every one exists (`jitterlab.io.staged_directory`), so a failure leaves nothing
half-written (and no new ``DIR``).
"""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import emit_json, progress, stderr_console

_CMP_KEYS = ("fraction_within_requirement", "worst_window_rms_arcsec", "rms_arcsec", "peak_arcsec")


def _compare_controllers(result, advance, cache=None) -> dict:
    """Controller name -> the run with that controller on the same loads (`chain.rerun`)."""
    from jitterlab.chain import rerun

    ctrl = result.scenario.control
    if result.pointing is None or ctrl is None:
        return {}
    out = {}
    for name in ctrl.controllers:
        if name != ctrl.active:
            advance(0, description=f"controller {name} on the same loads")
            out[name] = rerun(result, {"control.active": name}, cache=cache)
    return out


def _diagnosis_summary(diag) -> dict:
    """The ``diagnosis`` key of ``summary.json``: top source and the ranking."""
    doc = diag.to_dict()
    top = diag.ranking[0] if diag.ranking else None
    return {"top_source": top.source if top is not None else None,
            "top_verdict": top.verdict if top is not None else None, **doc}


def _diagnosis_html(diag) -> str | None:
    if diag is None:
        return None
    from jitterlab.diagnose import render_html

    return ("<p>Diagnosis of this run's own simulated gyro telemetry (10 Hz, sensor noise, catalog "
            "<code>hst</code>), as <code>simulate-telemetry</code> + <code>diagnose</code> would give.</p>"
            + render_html(diag))


def write_outputs(result, out_dir: Path, *, report: bool = True, diagnosis_html: str | None = None,
                  extra: dict | None = None, comparisons: dict | None = None) -> list[Path]:
    """Write the run's files into `out_dir` all-or-nothing; returns their final paths.

    Parameters
    ----------
    result : jitterlab.chain.ChainResult
    out_dir : Path
        Created if absent. Existing files of the same names are replaced; others are kept.
    report : bool
        Also write ``figures/*.png`` and ``report.html``.
    diagnosis_html : str, optional
        Diagnosis fragment for the report.
    extra : dict, optional
        Keys added to ``summary.json`` beyond the chain's (e.g. ``diagnosis``).
    comparisons : dict, optional
        Controller name -> ChainResult with that controller, for the report's jitter figure.
    """
    from jitterlab.io import staged_directory, write_json

    out_dir = Path(out_dir)
    with staged_directory(out_dir) as stage:
        summary = result.summary() | dict(extra or {})
        result.dataset().to_netcdf(stage / "results.nc")
        write_json(stage / "summary.json", summary)
        if report:
            from jitterlab.report import write_report

            write_report(result, stage, summary=summary, diagnosis_html=diagnosis_html, comparisons=comparisons)
        rel = sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())
    return [out_dir / r for r in rel]


def register(app: typer.Typer) -> None:
    @app.command("run")
    def run_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or path to a TOML file."),
        out: Path = typer.Option(Path("jitterlab-out"), "--out", help="Output directory."),
        json_out: bool = typer.Option(False, "--json", help="Print the summary as one JSON document on stdout."),
        no_report: bool = typer.Option(False, "--no-report", help="Skip figures/, report.html and the analysis "
                                       "and diagnosis of the run's simulated telemetry."),
        compare: bool = typer.Option(True, "--compare-controllers/--no-compare-controllers",
                                     help="Also fly the scenario's other controllers on the same loads "
                                     "(jitter before/after in the report)."),
        no_cache: bool = typer.Option(False, "--no-cache", help="Recompute every stage: neither read nor "
                                      "write the stage cache ($JITTERLAB_CACHE_DIR, else the user cache "
                                      "directory; entries are keyed by the content of each stage's inputs "
                                      "and the jitterlab code)."),
    ):
        """Run the whole chain (orbit -> thermal -> loads -> structure -> control -> pointing)."""
        from jitterlab.chain import STAGES, analyze_run, diagnose_run, run_chain
        from jitterlab.config import load_scenario
        from jitterlab.errors import InputError

        if out.exists() and not out.is_dir():
            raise InputError(f"--out: {out} exists and is not a directory")
        sc = load_scenario(scenario)
        cache = None
        if not no_cache:
            from jitterlab.cache import StageCache

            cache = StageCache()
        with progress(f"jitterlab run {sc.name}", total=len(STAGES) + 1) as advance:
            result = run_chain(sc, on_stage=lambda name: advance(1, description=f"stage: {name}"), cache=cache)
            advance(1, description="diagnosing simulated telemetry, writing results and report")
            diag = None if no_report else diagnose_run(result)
            extra = {"diagnosis": _diagnosis_summary(diag)} if diag is not None else {}
            ident = None if no_report else analyze_run(result)
            if ident is not None:
                extra["telemetry_analysis"] = ident
            comparisons = {} if no_report or not compare else _compare_controllers(result, advance, cache)
            if comparisons:
                extra["controllers_compared"] = {
                    name: {**{k: r.pointing.summary.get(k) for k in _CMP_KEYS}, "flown": False}
                    for name, r in comparisons.items()}
                extra["controllers_compared"][result.scenario.control.active] = {
                    **{k: result.pointing.summary.get(k) for k in _CMP_KEYS}, "flown": True}
            written = write_outputs(result, out, report=not no_report, extra=extra,
                                    diagnosis_html=_diagnosis_html(diag), comparisons=comparisons)
        for name, why in result.why_missing.items():
            stderr_console.print(f"stage {name} not run: {why}")
        if cache is not None and cache.hits:
            stderr_console.print(f"from the stage cache ({cache.root}): {', '.join(cache.hits)}")
        summary = result.summary() | extra
        if json_out:
            emit_json(summary)
        else:
            typer.echo(f"scenario {sc.name}: wrote {len(written)} files under {out}/ "
                       "(summary.json, results.nc, figures/, report.html)")
            o = summary.get("orbit")
            if o:
                typer.echo(f"  orbit: period {o['period_s']:.1f} s, umbra {o['eclipse_s']:.1f} s, "
                           f"penumbra {o['penumbra_s']:.2f} s per crossing")
            p = summary.get("pointing")
            if p:
                typer.echo(f"  pointing: worst {p['window_s']:g}-s window rms {p['worst_window_rms_arcsec']:.4g} arcsec, "
                           f"{100 * p['fraction_within_requirement']:.1f} % within {p['requirement_arcsec']:g} arcsec")
