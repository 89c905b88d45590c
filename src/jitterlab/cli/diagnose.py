"""``jitterlab diagnose FILE``: ranked candidate disturbance sources with their evidence."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from jitterlab.cli._common import OUT_HELP, emit_json, output_dir, stderr_console
from jitterlab.errors import InputError


def register(app: typer.Typer) -> None:
    @app.command("diagnose")
    def diagnose_cmd(
        file: Path = typer.Argument(..., help="Telemetry file (CSV, Parquet, HDF5, NetCDF) in the telemetry "
                                    "schema, or an 'analyze --json' document (.json)."),
        catalog: str | None = typer.Option(None, "--catalog", help="Built-in catalog name, path of a catalog TOML "
                                           "file, or 'auto' (the appendages and coupled modes of --scenario); "
                                           "default: 'auto' with --scenario, else 'hst'."),
        scenario: str | None = typer.Option(None, "--scenario", help="The spacecraft the telemetry comes from "
                                            "(built-in name or TOML path): its own appendages and modes make the "
                                            "candidate sources."),
        telemetry: Path = typer.Option(None, "--telemetry", help="With a .json analyze document: the telemetry "
                                       "file it came from, for the time-domain tests."),
        rate_unit: str = typer.Option("rad/s", "--rate-unit", help="Unit of v1..v3 (e.g. deg/s)."),
        gyro_axes: Path = typer.Option(None, "--gyro-axes", help="Gyro input axes file for g1..gN columns."),
        no_modes: bool = typer.Option(False, "--no-modes", help="Skip modal identification (faster; the decay "
                                      "test then uses the band envelopes)."),
        antialiased: bool = typer.Option(False, "--antialiased", help="The telemetry was low-pass filtered before "
                                         "sampling: nothing above Nyquist is aliased into it."),
        out: Path = typer.Option(None, "--out", help=OUT_HELP + " Gets diagnosis.json and diagnosis.html "
                                 "(the report's section)."),
        html_out: Path = typer.Option(None, "--html", help="Also write the diagnosis as an HTML fragment "
                                      "(the report's section) to this file (kept; --out DIR writes it too)."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
    ):
        """Weigh every candidate source of the catalog against the telemetry evidence.

        Verdicts: consistent, eliminated or undetermined (missing data never passes a test).
        """
        from jitterlab.diagnose import diagnose, evidence_from_analysis, evidence_from_file, load_catalog, read_series

        output_dir(out)
        if catalog is None:
            catalog = "auto" if scenario is not None else "hst"
        if catalog == "auto":
            if scenario is None:
                raise InputError("--catalog auto: needs --scenario NAME_OR_TOML (the spacecraft whose modes it uses)")
            from jitterlab.config import load_scenario
            from jitterlab.diagnose.catalog import catalog_from_scenario
            from jitterlab.structure import run_stage as structure_stage

            sc = load_scenario(scenario)
            cat = catalog_from_scenario(sc, structure_stage(sc, {}))
        else:
            cat = load_catalog(catalog)
        axes = str(gyro_axes) if gyro_axes is not None else None
        if file.suffix.lower() == ".json":
            if not file.is_file():
                raise InputError(f"{file}: no such analyze document")
            try:
                doc = json.loads(file.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
                raise InputError(f"{file}: not a readable JSON document ({exc})") from None
            series, warnings = (read_series(telemetry, rate_unit=rate_unit, gyro_axes=axes)
                                if telemetry is not None else (None, ()))
            ev = evidence_from_analysis(doc, series, where=str(file))
            if warnings:
                import dataclasses

                ev = dataclasses.replace(ev, warnings=ev.warnings + tuple(warnings))
        else:
            if telemetry is not None:
                raise InputError("--telemetry: only used with an analyze document (.json) as FILE")
            ev = evidence_from_file(file, rate_unit=rate_unit, gyro_axes=axes, identify_modes=not no_modes)
        if antialiased:
            import dataclasses as _dc

            ev = _dc.replace(ev, antialiased=True)
        result = diagnose(ev, cat)
        if html_out is not None:
            from jitterlab.diagnose import render_html
            from jitterlab.io import atomic_path

            try:
                with atomic_path(html_out, clean_stale=True) as tmp:
                    tmp.write_text(render_html(result), encoding="utf-8")
            except OSError as exc:
                raise InputError(f"--html: cannot write {html_out} ({exc})") from None
        if out is not None:
            from jitterlab.diagnose import render_html
            from jitterlab.io import staged_directory, write_json

            with staged_directory(out) as stage:
                write_json(stage / "diagnosis.json", result.to_dict())
                (stage / "diagnosis.html").write_text(render_html(result), encoding="utf-8")
        if json_out:
            emit_json(result.to_dict())
            return
        from rich.console import Console
        from rich.table import Table

        table = Table(title=f"Diagnosis of {file.name} (catalog {cat.name})")
        for col in ("#", "source", "verdict", "score", "in its bands"):
            table.add_column(col, justify="right" if col in ("#", "score", "in its bands") else "left")
        for i, v in enumerate(result.ranking, 1):
            share = f"{100 * v.explained_fraction:.1f} %" if v.bands else "any frequency"
            table.add_row(str(i), v.name, v.verdict, f"{v.score:.3f}", share)
        out = Console(highlight=False)
        out.print(table)
        for v in result.ranking:
            out.print(f"\n[bold]{v.name}[/bold]: {v.verdict}", highlight=False)
            for line in v.evidence:
                out.print(f"  {line}", markup=False, highlight=False)
        for w in result.warnings:
            stderr_console.print(f"warning: {w}", markup=False)
