"""``jitterlab sensitivity``: global sensitivity (Sobol' / Morris) of reported metrics to estimates."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import emit_json, progress, stderr_console


def register(app: typer.Typer) -> None:
    @app.command("sensitivity")
    def sensitivity_cmd(
        scenario: str = typer.Argument(..., help="Built-in scenario name or scenario TOML path."),
        params: Path = typer.Option(..., "--params", help="Parameters: a TOML of [[parameter]] entries (key, "
                                    "bounds), sampled uniformly within the bounds."),
        method: str = typer.Option("sobol", "--method", help="sobol (S1 and ST indices) or morris (mu*)."),
        samples: int = typer.Option(64, "--samples", help="Sobol' base samples N (a power of two; N (D + 2) "
                                    "cases) or Morris trajectories (N (D + 1) cases)."),
        metric: list[str] = typer.Option(["pointing.fraction_within_requirement"], "--metric",
                                         help="Summary path of a reported number (repeatable), e.g. "
                                         "thermal.max_gradient_K or 'modes[\"-V2 wing out-of-plane 1\"].frequency_hz'."),
        out: Path = typer.Option(None, "--out", help="Study folder: the case store (resumable) and "
                                 "sensitivity.json/.html, tornado-*.png; default <scenario>-<method>.sensitivity."),
        resume: bool = typer.Option(False, "--resume", help="Run only the cases not yet in the store."),
        scheduler: str = typer.Option(None, "--scheduler", help="Address of a running Dask scheduler "
                                      "(tcp://HOST:PORT); default: a local cluster."),
        workers: int = typer.Option(2, "--workers", help="Worker processes of the local cluster (>= 1)."),
        batch: int = typer.Option(1, "--batch", help="Cases per Dask task (>= 1)."),
        seed: int = typer.Option(0, "--seed", help="Seed of the sample matrix and the bootstrap."),
        json_out: bool = typer.Option(False, "--json", help="Print the result document on stdout."),
    ):
        """Rank the scenario's estimates by how much of a metric's variance they explain."""
        from jitterlab.errors import InputError
        from jitterlab.sensitivity import analyse, make_study, run_study, write_outputs

        if workers < 1 or batch < 1:
            raise InputError(f"--workers/--batch: expected positive integers, got {workers}/{batch}")
        if scheduler is not None and "://" not in scheduler:
            raise InputError(f"--scheduler: expected an address such as tcp://127.0.0.1:8786, got {scheduler!r}")
        if seed < 0:
            raise InputError(f"--seed: expected a non-negative integer, got {seed}")
        study = make_study(scenario, params, metric, method=method, samples=samples, seed=seed)
        store = out if out is not None else Path(f"{study.name}.sensitivity")
        with progress(f"sensitivity {study.name}: {study.n_cases} cases", total=study.n_cases) as advance:
            recs = run_study(study, store, scheduler=scheduler, workers=workers, resume=resume,
                             on_case=lambda rec: advance(1), batch=batch)
        result = analyse(study, recs)
        result["store"] = str(store)
        write_outputs(result, store)
        if json_out:
            emit_json(result)
            return
        for m, r in result["metrics"].items():
            typer.echo(f"{m}:")
            for i, row in enumerate(r["ranking"], 1):
                if method == "sobol":
                    typer.echo(f"  {i}. {row['key']}: ST {row['ST']:.3f} ± {row['ST_conf']:.3f}, "
                               f"S1 {row['S1']:.3f} ± {row['S1_conf']:.3f}")
                else:
                    typer.echo(f"  {i}. {row['key']}: mu* {row['mu_star']:.4g} ± {row['mu_star_conf']:.3g}")
        stderr_console.print(f"tables and figures -> {store}", markup=False, highlight=False)
