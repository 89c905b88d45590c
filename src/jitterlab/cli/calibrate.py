"""``jitterlab calibrate``: fit scenario estimates to observations or telemetry."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import emit_json, print_table, stderr_console


def register(app: typer.Typer) -> None:
    @app.command("calibrate")
    def calibrate_cmd(
        scenario: str = typer.Argument(..., help="Built-in scenario name or scenario TOML path."),
        observe: Path = typer.Option(..., "--observe", help="Observations: a TOML of [[observation]] entries "
                                     "(summary paths, values, sigmas) or a telemetry file of a torque-pulse test."),
        fit: Path = typer.Option(None, "--fit", help="Parameters to fit: a TOML of [[parameter]] entries (key, "
                                 "bounds, optional start and prior); default with telemetry: per-wing structure."),
        out: Path = typer.Option(None, "--out", help="Folder for calibrated.toml, calibration.json and "
                                 "calibration.html (written all or nothing)."),
        json_out: bool = typer.Option(False, "--json", help="Print the calibration document on stdout."),
        workers: int = typer.Option(None, "--workers", help="Evaluate the Jacobian's columns on a local Dask "
                                    "cluster of this many worker processes."),
        scheduler: str = typer.Option(None, "--scheduler", help="Address of a running Dask scheduler "
                                      "(tcp://HOST:PORT) for the evaluations."),
        mcmc: int = typer.Option(0, "--mcmc", help="Also sample the posterior with emcee for this many steps "
                                 "(0: least squares only; at most 100000)."),
        relative_sigma: bool = typer.Option(False, "--relative-sigma", help="Take the sigmas as relative weights: "
                                            "scale the covariance by the residual variance."),
        loop: str = typer.Option(None, "--loop", help="Pulse-test telemetry: compare the identified modes with the "
                                 "structure's modes (open, free drift), the closed loop's poles (closed, controller "
                                 "active), or decide from the record (auto); default the file's [telemetry] loop, "
                                 "else auto."),
    ):
        """Fit declared parameters of SCENARIO to observations; write the calibrated scenario."""
        from jitterlab.calibration import dask_client, run_calibration, write_outputs
        from jitterlab.errors import InputError

        if workers is not None and not 1 <= workers <= 256:
            raise InputError(f"--workers: expected an integer 1..256, got {workers}")
        if not 0 <= mcmc <= 100000:
            raise InputError(f"--mcmc: expected 0..100000 steps, got {mcmc}")
        if out is not None and out.exists() and not out.is_dir():
            raise InputError(f"--out: {out} exists and is not a directory")
        def on_eval(n, what):
            if what != "residual":  # one line per Jacobian / start / sampling run, on stderr
                stderr_console.print(f"calibrate {scenario}: {n} model evaluations ({what})", markup=False,
                                     highlight=False)

        with dask_client(workers, scheduler) as client:
            cal, sc, extras = run_calibration(scenario, observe, fit, client=client, mcmc_steps=mcmc,
                                              absolute_sigma=not relative_sigma, on_eval=on_eval, loop=loop)
        if out is not None:
            write_outputs(cal, sc, str(scenario), out, extra=extras)
        for w in cal.warnings:
            stderr_console.print(f"warning: {w}", markup=False, highlight=False, soft_wrap=True)
        doc = cal.document()
        if json_out:
            doc.update({k: v for k, v in extras.items() if k not in doc})
            emit_json(doc)
            return
        rows = []
        for p in doc["parameters"]:
            unc = "not constrained" if p["uncertainty"] is None else f"± {p['uncertainty']:.3g}"
            unit = "" if p["unit"] == "1" else f" {p['unit']}"
            rows.append((p["key"], f"{p['start']:.6g} -> {p['value']:.6g} {unc}{unit}"))
        rows.append(("chi2 before -> after", f"{doc['chi2_before']:.4g} -> {doc['chi2_after']:.4g} "
                                             f"({doc['dof']} dof)"))
        rows.append(("model evaluations", str(doc["n_evaluations"])))
        print_table(f"calibrate {sc.name}", rows)
        if out is not None:
            typer.echo(f"calibrated scenario -> {out / 'calibrated.toml'}")
