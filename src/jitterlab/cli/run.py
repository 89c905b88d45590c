"""``jitterlab run``: the whole chain for a scenario, with its output files.

Writes ``DIR/summary.json``, ``DIR/results.nc``, ``DIR/figures/*.png`` and ``DIR/report.html``.
All of them are first written into a staging directory beside ``DIR`` and moved into place only
when every one exists, so a failure leaves nothing half-written (and no new ``DIR``).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

import typer

from jitterlab.cli._common import emit_json, progress, stderr_console


def write_outputs(result, out_dir: Path, *, report: bool = True, diagnosis_html: str | None = None) -> list[Path]:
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
    """
    from jitterlab.errors import InputError
    from jitterlab.io import write_json

    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out: {out_dir} exists and is not a directory")
    parent = out_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=parent))
    try:
        summary = result.summary()
        result.dataset().to_netcdf(stage / "results.nc")
        write_json(stage / "summary.json", summary)
        if report:
            from jitterlab.report import write_report

            write_report(result, stage, summary=summary, diagnosis_html=diagnosis_html)
        rel = sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())
        out_dir.mkdir(parents=True, exist_ok=True)
        for r in rel:  # same file system: each move is an atomic rename
            (out_dir / r).parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / r, out_dir / r)
        return [out_dir / r for r in rel]
    finally:
        with contextlib.suppress(OSError):
            shutil.rmtree(stage)


def diagnosis_fragment(result) -> str | None:
    """HTML of the diagnosis of this run's own simulated telemetry, or None if unavailable.

    Simulates an orbit of noise-bearing gyro telemetry (`jitterlab.simulate`), analyses it and
    diagnoses it with the scenario's catalogue, exactly as a user would with
    ``simulate-telemetry`` + ``diagnose``. Any stage missing -> None (the report says so).
    """
    try:
        from jitterlab.diagnose import diagnose_series, render_html_fragment  # noqa: F401
    except ImportError:
        return None
    from jitterlab.simulate import telemetry_from_chain

    try:
        frame, _ = telemetry_from_chain(result, rate_hz=10.0, seed=0)
    except Exception:  # noqa: BLE001 - no closed-loop history: no diagnosis section
        return None
    return render_html_fragment(diagnose_series(frame))


def register(app: typer.Typer) -> None:
    @app.command("run")
    def run_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or path to a TOML file."),
        out: Path = typer.Option(Path("jitterlab-out"), "--out", help="Output directory."),
        json_out: bool = typer.Option(False, "--json", help="Print the summary as one JSON document on stdout."),
        no_report: bool = typer.Option(False, "--no-report", help="Skip figures/ and report.html."),
    ):
        """Run the whole chain (orbit -> thermal -> loads -> structure -> control -> pointing)."""
        from jitterlab.chain import IMPORT_ERRORS, STAGES, run_chain
        from jitterlab.config import load_scenario
        from jitterlab.errors import InputError

        if out.exists() and not out.is_dir():
            raise InputError(f"--out: {out} exists and is not a directory")
        sc = load_scenario(scenario)
        with progress(f"jitterlab run {sc.name}", total=len(STAGES) + 1) as advance:
            result = run_chain(sc, on_stage=lambda name: advance(1, description=f"stage: {name}"))
            advance(1, description="writing results and report")
            diag = None if no_report else diagnosis_fragment(result)
            written = write_outputs(result, out, report=not no_report, diagnosis_html=diag)
        for name, why in IMPORT_ERRORS.items():
            stderr_console.print(f"stage {name} is present but does not import: {why}")
        if result.missing:
            stderr_console.print(f"stages not run: {', '.join(result.missing)}")
        summary = result.summary()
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
