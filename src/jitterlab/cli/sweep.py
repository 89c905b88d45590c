"""``jitterlab sweep``: grids and Monte Carlo over scenario parameters on Dask distributed."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import emit_json, progress, stderr_console


def register(app: typer.Typer) -> None:
    @app.command("sweep")
    def sweep_cmd(
        spec_file: Path = typer.Argument(..., help="Sweep spec (TOML): scenario, grid, monte_carlo, compute."),
        scheduler: str = typer.Option(None, "--scheduler",
                                      help="Address of a running Dask scheduler (tcp://HOST:PORT); "
                                      "default: a local cluster."),
        workers: int = typer.Option(2, "--workers", help="Worker processes of the local cluster (>= 1)."),
        out: Path = typer.Option(None, "--out", help="Output directory: the result store (sweep.json and one "
                                 "Parquet file per case, written as each case finishes); default: <spec "
                                 "name>.sweep in the working directory."),
        seed: int = typer.Option(None, "--seed", help="Base seed of the per-case seeds (overrides the spec's "
                                 "seed; the same spec and seed give the same cases)."),
        resume: bool = typer.Option(False, "--resume", help="Skip the cases already in the store."),
        batch: int = typer.Option(None, "--batch", help="Cases per Dask task (>= 1); default: automatic, "
                                  "from the measured time per case (tasks of about 0.5 s)."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
    ):
        """Run a parameter sweep / Monte Carlo; every case is stored as soon as it finishes."""
        from jitterlab.errors import InputError
        from jitterlab.sweep import check_cases, load_spec, run_sweep

        import dataclasses

        spec = load_spec(spec_file, where=str(spec_file))
        check_cases(spec)  # a sweep whose every case would fail is refused before anything starts
        if seed is not None:
            if seed < 0:
                raise InputError(f"--seed: expected a non-negative integer, got {seed}")
            spec = dataclasses.replace(spec, seed=int(seed))
        if workers < 1:
            raise InputError(f"--workers: expected a positive integer, got {workers}")
        if batch is not None and batch < 1:
            raise InputError(f"--batch: expected a positive integer, got {batch}")
        if scheduler is not None and "://" not in scheduler:
            raise InputError(f"--scheduler: expected an address such as tcp://127.0.0.1:8786, got {scheduler!r}")
        store = out if out is not None else Path(f"{spec.name}.sweep")
        with progress(f"sweep {spec.name}: {spec.n_cases} cases", total=spec.n_cases) as advance:
            def on_case(rec):
                advance(1)

            rep = run_sweep(spec, store, scheduler=scheduler, workers=workers, resume=resume, on_case=on_case,
                            batch=batch)
        if rep.n_errors:
            stderr_console.print(f"{rep.n_errors} case(s) failed validation; see the 'error' field of their records")
        if json_out:
            emit_json(rep.summary)
        else:
            typer.echo(f"sweep {spec.name}: {rep.n_run} cases run, {rep.n_skipped} already stored, "
                       f"{rep.n_errors} with errors -> {store}")
