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


def side_threads(n_side: int) -> int:
    """Threads for the runs beside the main one (other controllers, check runs): one per CPU this
    process may use, at most one per run; 0 (all in turn on the main thread) on one CPU.

    The heavy work of a run is compiled code that releases the GIL (the closed loop with the
    mechanisms, the coupled loads), so the runs share the cores; each run's result is the same
    as alone (no shared random state, the stage cache writes whole entries atomically).
    """
    import os

    try:
        n_cpu = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n_cpu = os.cpu_count() or 1
    return 0 if n_cpu < 2 or n_side < 1 else min(n_cpu, n_side + 1)


def _loads_beside(sc) -> bool:
    """Whether the loads stage can run beside the controllers' runs: their loop flies the
    mechanisms itself (`jitterlab.control.stage.mechanism_grid`: it reads only the loads stage's
    grid) and the stage will run (its tables and its upstream orbit are there)."""
    from jitterlab.chain import _NEEDS_TABLES, RUNNERS, LazyStage, StageUnavailable
    from jitterlab.control.config import flies_mechanisms

    runner = RUNNERS.get("loads")
    if runner is None or "orbit" not in RUNNERS:
        return False
    if isinstance(runner, LazyStage):
        try:
            runner.resolve()
        except StageUnavailable:
            return False
    if any(getattr(sc, t, None) is None for t in (*_NEEDS_TABLES["loads"], *_NEEDS_TABLES["orbit"])):
        return False
    return sc.control.simulate and flies_mechanisms(sc)


def _chain_with_side_runs(sc, steps, others, cache, executor):
    """The main run, the other controllers' runs and the scenario's check runs, the side runs on
    `executor` as soon as what they reuse exists.

    Returns (the main run, controller name -> Future of its run, the checks' runner).
    """
    from jitterlab.cache import stage_keys
    from jitterlab.chain import RUNNERS, STAGES, run_chain, with_overrides
    from jitterlab.checks import chain_runner

    on_stage = lambda name: steps.start(f"stage: {name}")  # noqa: E731
    runner = chain_runner(scenario=sc, cache=cache, executor=executor,
                          on_run=lambda label: steps.start(f"check run: {label}"))

    checks = [r for c in (sc.references.checks if sc.references else ()) for r in c.runs]
    before_control = set(STAGES[: STAGES.index("control")])
    # a run that ends before the control stage, or has loads of its own, can reuse nothing but
    # the main run's cheap first stages: it starts at once
    main_loads = stage_keys(sc)["loads"]
    for rc in checks:
        if (rc.until and rc.until in before_control) or stage_keys(runner.scenario_of(rc))["loads"] != main_loads:
            runner.prefetch(rc)
    if _loads_beside(sc):
        # the loop flies the mechanisms itself and reads only the loads stage's grid: the loads
        # stage runs on a side thread beside the controllers' runs, which wait for it at their end
        pre = run_chain(sc, on_stage=on_stage, until="structure", cache=cache,
                        runners={n: r for n, r in RUNNERS.items() if n != "loads"})
        ready = {n: getattr(pre, n) for n in before_control if getattr(pre, n) is not None}
        keep = {**ready, "loads": executor.submit(lambda: run_chain(sc, on_stage, until="loads", reuse=ready,
                                                                     cache=cache).loads)}
    else:
        pre = run_chain(sc, on_stage=on_stage, until=STAGES[STAGES.index("control") - 1], cache=cache)
        keep = {n: getattr(pre, n) for n in before_control if getattr(pre, n) is not None}
    runner.add_known(pre)
    main = executor.submit(run_chain, sc, on_stage, reuse=keep, cache=cache)
    runner.add_known((sc, main))

    def compare(name):
        steps.start(f"controller {name} on the same loads")
        return run_chain(with_overrides(sc, {"control.active": name}), reuse=keep, cache=cache)

    futures = {}
    if others and sc.control is not None:
        for name in others:
            futures[name] = executor.submit(compare, name)
            runner.add_known((with_overrides(sc, {"control.active": name}), futures[name]))
    for rc in checks:
        runner.prefetch(rc)
    import concurrent.futures

    # a loads stage that fails (its input) stops the run at once, not when the main run ends
    concurrent.futures.wait([f for f in (main, keep.get("loads")) if isinstance(f, concurrent.futures.Future)],
                            return_when=concurrent.futures.FIRST_EXCEPTION)
    if isinstance(keep.get("loads"), concurrent.futures.Future) and keep["loads"].done():
        keep["loads"].result()
    return main.result(), futures, runner


class SideThreads:
    """A few daemon threads that run submitted calls (``submit`` -> `concurrent.futures.Future`).

    Leaving the block normally waits for every call. Unlike
    `concurrent.futures.ThreadPoolExecutor`, whose threads the interpreter joins at exit, a
    command stopped by a signal or an error exits at once: what is still queued is cancelled
    and what is running is abandoned (it writes nothing a user sees: the outputs are staged,
    and the stage cache writes whole entries atomically).
    """

    def __init__(self, n: int):
        import queue
        import threading

        self._queue = queue.SimpleQueue()
        self._threads = [threading.Thread(target=self._work, daemon=True, name=f"jitterlab-side-{k}")
                         for k in range(int(n))]
        for th in self._threads:
            th.start()

    def submit(self, fn, *args, **kwargs):
        import concurrent.futures

        fut = concurrent.futures.Future()
        self._queue.put((fut, fn, args, kwargs))
        return fut

    def _work(self):
        while True:
            item = self._queue.get()
            if item is None:
                return
            fut, fn, args, kwargs = item
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                fut.set_result(fn(*args, **kwargs))
            except BaseException as exc:  # delivered to whoever waits on the future
                fut.set_exception(exc)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        import queue

        while exc_type is not None:  # stopped: cancel what has not started, abandon the rest
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                break
            if item is not None:
                item[0].cancel()
        for _ in self._threads:
            self._queue.put(None)
        if exc_type is None:  # done: what was submitted finishes
            for th in self._threads:
                th.join()
        return False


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
                  extra: dict | None = None, comparisons: dict | None = None, steps=None,
                  figures: dict | None = None, cache=None) -> list[Path]:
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
    figures : dict, optional
        Figures already rendered (`jitterlab.report.render_figures`), not rendered again.
    cache : jitterlab.cache.StageCache, optional
        Where figures rendered before for the same data are found, and new ones kept.
    """
    from jitterlab.io import staged_directory

    with staged_directory(Path(out_dir)) as stage:
        return _write_into(stage, Path(out_dir), result, report=report, diagnosis_html=diagnosis_html,
                           extra=extra, comparisons=comparisons, steps=steps, figures=figures, cache=cache)


def _write_into(stage: Path, out_dir: Path, result, *, report, diagnosis_html, extra, comparisons, steps,
                figures, results_nc=None, cache=None) -> list[Path]:
    """`write_outputs` into the staging folder `stage` of `out_dir`; `results_nc`: a Future of
    results.nc already being written there (waited for), else it is written here."""
    from jitterlab.io import write_json

    summary = result.summary() | dict(extra or {})
    if steps is not None:
        steps.start("writing summary.json and results.nc")
    if results_nc is None:
        from jitterlab.netcdf import write_results

        write_results(result, stage / "results.nc")
    else:
        results_nc.result()
    write_json(stage / "summary.json", summary)
    if report:
        from jitterlab.report import write_report

        if steps is not None:
            steps.start("writing figures and report.html")
        write_report(result, stage, summary=summary, diagnosis_html=diagnosis_html, comparisons=comparisons,
                     figures=figures, cache=cache)
    return [out_dir / r for r in sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())]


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
        no_cache: bool = typer.Option(False, "--no-cache", help="Recompute every stage and figure: neither "
                                      "read nor write the stage cache ($JITTERLAB_CACHE_DIR, else the user cache "
                                      "directory; entries are keyed by the content of each stage's inputs "
                                      "and the jitterlab code)."),
    ):
        """Run the whole chain (orbit -> thermal -> loads -> structure -> control -> pointing).

        The same scenario and --seed give a byte-identical summary.json.
        """
        from jitterlab.chain import STAGES, analyze_run, diagnose_run, run_chain, run_telemetry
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
        n_threads = side_threads(len(others) + len(check_runs))
        n_steps = len(STAGES) + (0 if no_report else 3 + bool(n_threads)) + len(others) + len(check_runs) + 1
        cache = None
        if not no_cache:
            from jitterlab.cache import StageCache

            cache = StageCache()
        import contextlib

        with progress(f"jitterlab run {sc.name}", total=n_steps) as advance, contextlib.ExitStack() as stack:
            steps = Steps(advance)
            runner = None
            stage, results_nc = None, None
            if n_threads:
                from jitterlab.io import staged_directory
                from jitterlab.netcdf import write_results

                executor = stack.enter_context(SideThreads(n_threads))
                result, pending, runner = _chain_with_side_runs(sc, steps, others, cache, executor)
                # results.nc (compressed in C, without the GIL) is written beside the diagnosis, the
                # figures and the side runs, into the staged output
                stage = stack.enter_context(staged_directory(out))
                results_nc = stack.enter_context(SideThreads(1)).submit(write_results, result,
                                                                        stage / "results.nc")
            else:
                result = run_chain(sc, on_stage=lambda name: steps.start(f"stage: {name}"), cache=cache)
            for name in result.missing:  # stages not run still count, so that the bar completes
                advance(1)
            extra: dict = {"seed": used_seed}
            diag = None
            if not no_report:
                steps.start("diagnosing the simulated telemetry")
                tel = run_telemetry(result, seed=used_seed)  # one record for both
                diag = diagnose_run(result, seed=used_seed, catalog=catalog, telemetry=tel)
                if diag is not None:
                    extra["diagnosis"] = _diagnosis_summary(diag)
                steps.start("analysing the simulated telemetry")
                ident = analyze_run(result, seed=used_seed, telemetry=tel)
                if ident is not None:
                    extra["telemetry_analysis"] = ident
            figures = None
            if runner is None:
                comparisons = _compare_controllers(result, steps, cache) if others else {}
            else:
                if not no_report:  # while the side runs finish
                    from jitterlab.report.figures import WITH_COMPARISONS, render_figures

                    steps.start("rendering the figures")
                    figures = render_figures(result, skip=WITH_COMPARISONS, cache=cache)
                comparisons = {n: f.result() for n, f in pending.items()} if result.pointing is not None else {}
            if comparisons:
                extra["controllers_compared"] = {
                    name: {**{k: r.pointing.summary.get(k) for k in _CMP_KEYS}, "flown": False}
                    for name, r in comparisons.items()}
                extra["controllers_compared"][result.scenario.control.active] = {
                    **{k: result.pointing.summary.get(k) for k in _CMP_KEYS}, "flown": True}
            from jitterlab.checks import chain_runner, evaluate_checks

            if runner is None:
                runner = chain_runner(result, known=comparisons.values(), cache=cache,
                                      on_run=lambda label: steps.start(f"check run: {label}"))
            extra["checks"] = evaluate_checks(result.summary() | extra, sc.references, runner=runner)
            outputs = dict(report=not no_report, extra=extra, diagnosis_html=_diagnosis_html(diag),
                           comparisons=comparisons, steps=steps, figures=figures, cache=cache)
            if stage is None:
                written = write_outputs(result, out, **outputs)
            else:
                written = _write_into(stage, Path(out), result, results_nc=results_nc, **outputs)
            steps.done()
        for name, why in result.why_missing.items():
            log.info(f"stage {name} not run: {why}")
        if cache is not None and (cache.hits or cache.figure_hits):
            figs = f"; {cache.figure_hits} figure(s)" if cache.figure_hits else ""
            log.info(f"from the stage cache ({cache.root}): {', '.join(cache.hits) or 'no stage'}{figs}")
        summary = result.summary() | extra
        if json_out:
            emit_json(summary)
        else:
            kinds = "summary.json, results.nc" + ("" if no_report else ", figures/, report.html")
            typer.echo(f"scenario {sc.name}: wrote {len(written)} files under {out}/ ({kinds})")
            o = summary.get("orbit")
            if o:
                typer.echo(f"  orbit: period {o['period_s']:.1f} s, umbra {o['eclipse_s']:.1f} s, "
                           f"penumbra {o['penumbra_s']:.2f} s per crossing")
            p = summary.get("pointing")
            if p:
                typer.echo(f"  pointing: worst {p['window_s']:g}-s window rms {p['worst_window_rms_arcsec']:.4g} arcsec, "
                           f"{100 * p['fraction_within_requirement']:.1f} % within {p['requirement_arcsec']:g} arcsec")
