"""``jitterlab run``: the whole chain for a scenario, with its output files.

Writes ``DIR/summary.json``, ``DIR/results.nc``, ``DIR/figures/*.png`` and ``DIR/report.html``.
All of them are first written into a staging directory beside ``DIR`` and moved into place only
when every one exists (`jitterlab.io.staged_directory`), so a failure leaves nothing
half-written (and no new ``DIR``).
"""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import OUT_HELP, Steps, emit_json, log, output_dir, progress

_CMP_KEYS = ("fraction_within_requirement", "worst_window_rms_arcsec", "rms_arcsec", "peak_arcsec")


def _other_controllers(sc) -> list[str]:
    ctrl = sc.control
    return [n for n in ctrl.controllers if n != ctrl.active] if ctrl is not None else []


def _compare_controllers(result, steps, cache=None) -> dict:
    """Controller name -> the run with that controller on the same loads (`chain.rerun`)."""
    from jitterlab.chain import rerun

    if result.pointing is None or result.scenario.control is None:
        return {}
    out = {}
    for name in _other_controllers(result.scenario):
        steps.start(f"controller {name} on the same loads")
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
                  extra: dict | None = None, comparisons: dict | None = None, steps=None) -> list[Path]:
    """Write the run's files into `out_dir` all-or-nothing; returns their final paths.

    Parameters
    ----------
    result : jitterlab.chain.ChainResult
    out_dir : Path
        Created if absent, replaced as a whole if it holds an earlier output (one run per
        directory); a directory holding other files is refused (`jitterlab.io.check_output_dir`).
    report : bool
        Also write ``figures/*.png`` and ``report.html``.
    diagnosis_html : str, optional
        Diagnosis fragment for the report.
    extra : dict, optional
        Keys added to ``summary.json`` beyond the chain's (e.g. ``diagnosis``).
    comparisons : dict, optional
        Controller name -> ChainResult with that controller, for the report's jitter figure.
    steps : jitterlab.cli._common.Steps, optional
        Progress: the writing of results.nc and of the report are steps.
    """
    from jitterlab.io import staged_directory, write_json

    out_dir = Path(out_dir)
    with staged_directory(out_dir) as stage:
        from jitterlab.netcdf import write_results

        summary = result.summary() | dict(extra or {})
        if steps is not None:
            steps.start("writing summary.json and results.nc")
        write_results(result, stage / "results.nc")
        write_json(stage / "summary.json", summary)
        if report:
            from jitterlab.report import write_report

            if steps is not None:
                steps.start("writing figures and report.html")
            write_report(result, stage, summary=summary, diagnosis_html=diagnosis_html, comparisons=comparisons)
        rel = sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())
    return [out_dir / r for r in rel]


def register(app: typer.Typer) -> None:
    @app.command("run")
    def run_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or path to a TOML file."),
        out: Path = typer.Option(Path("jitterlab-out"), "--out", help=OUT_HELP + " Gets summary.json, "
                                 "results.nc, figures/*.png and report.html."),
        json_out: bool = typer.Option(False, "--json", help="Print the summary as one JSON document on stdout."),
        seed: int = typer.Option(None, "--seed", help="Seed of the random sensor noise (closed loop and the "
                                 "simulated telemetry); default: the scenario's control.sensors.seed."),
        no_report: bool = typer.Option(False, "--no-report", help="Skip figures/, report.html and the analysis "
                                       "and diagnosis of the run's simulated telemetry."),
        catalog: str | None = typer.Option(None, "--catalog", help="Candidate-source catalog for the diagnosis of "
                                           "the run's telemetry: 'auto' (the scenario's own appendages and modes), "
                                           "a built-in name or a TOML path; default: the scenario's [diagnosis]."),
        set_: list[str] = typer.Option([], "--set", help="PATH=VALUE: set a scenario key (dotted, as in "
                                       "'scenarios --show --json'; units as in TOML). Repeatable."),
        compare: bool = typer.Option(True, "--compare-controllers/--no-compare-controllers",
                                     help="Also fly the scenario's other controllers on the same loads "
                                     "(jitter before/after in the report)."),
        no_cache: bool = typer.Option(False, "--no-cache", help="Recompute every stage: neither read nor "
                                      "write the stage cache ($JITTERLAB_CACHE_DIR, else the user cache "
                                      "directory; entries are keyed by the content of each stage's inputs "
                                      "and the jitterlab code)."),
    ):
        """Run the whole chain (orbit -> thermal -> loads -> structure -> control -> pointing).

        The same scenario and --seed give a byte-identical summary.json.
        """
        from jitterlab.chain import STAGES, analyze_run, diagnose_run, run_chain
        from jitterlab.config import load_scenario

        from jitterlab.cli._common import parse_set
        from jitterlab.errors import InputError
        from jitterlab.io import check_output_dir

        output_dir(out)
        check_output_dir(out)  # a directory it could not replace is refused before the chain runs
        if seed is not None and seed < 0:
            raise InputError(f"--seed: expected a non-negative integer, got {seed}")
        overrides = parse_set(set_)
        sc = load_scenario(scenario, overrides or None)
        if seed is not None and sc.control is not None:
            sc = load_scenario(scenario, {**overrides, "control.sensors.seed": seed})
        used_seed = seed if seed is not None else (sc.control.sensors.seed if sc.control is not None else 0)
        others = [] if no_report or not compare else _other_controllers(sc)
        check_runs = {(r.scenario, r.set, r.until) for c in (sc.references.checks if sc.references else ())
                      for r in c.runs}
        n_steps = len(STAGES) + (0 if no_report else 3) + len(others) + len(check_runs) + 1
        cache = None
        if not no_cache:
            from jitterlab.cache import StageCache

            cache = StageCache()
        with progress(f"jitterlab run {sc.name}", total=n_steps) as advance:
            steps = Steps(advance)
            result = run_chain(sc, on_stage=lambda name: steps.start(f"stage: {name}"), cache=cache)
            for name in result.missing:  # stages not run still count, so that the bar completes
                advance(1)
            extra: dict = {"seed": used_seed}
            diag = None
            if not no_report:
                steps.start("diagnosing the simulated telemetry")
                diag = diagnose_run(result, seed=used_seed, catalog=catalog)
                if diag is not None:
                    extra["diagnosis"] = _diagnosis_summary(diag)
                steps.start("analysing the simulated telemetry")
                ident = analyze_run(result, seed=used_seed)
                if ident is not None:
                    extra["telemetry_analysis"] = ident
            comparisons = _compare_controllers(result, steps, cache) if others else {}
            if comparisons:
                extra["controllers_compared"] = {
                    name: {**{k: r.pointing.summary.get(k) for k in _CMP_KEYS}, "flown": False}
                    for name, r in comparisons.items()}
                extra["controllers_compared"][result.scenario.control.active] = {
                    **{k: result.pointing.summary.get(k) for k in _CMP_KEYS}, "flown": True}
            from jitterlab.checks import chain_runner, evaluate_checks

            runner = chain_runner(result, known=comparisons.values(), cache=cache,
                                  on_run=lambda label: steps.start(f"check run: {label}"))
            extra["checks"] = evaluate_checks(result.summary() | extra, sc.references, runner=runner)
            written = write_outputs(result, out, report=not no_report, extra=extra,
                                    diagnosis_html=_diagnosis_html(diag), comparisons=comparisons, steps=steps)
            steps.done()
        for name, why in result.why_missing.items():
            log.info(f"stage {name} not run: {why}")
        if cache is not None and cache.hits:
            log.info(f"from the stage cache ({cache.root}): {', '.join(cache.hits)}")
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
