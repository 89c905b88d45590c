"""``jitterlab run``: the whole chain for a scenario, with its output files."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import emit_json, progress, stderr_console


def write_outputs(result, out_dir: Path) -> list[Path]:
    """Write ``summary.json`` and ``results.nc`` into `out_dir`, each atomically."""
    from jitterlab.io import atomic_path, write_json

    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    ds = result.dataset()
    with atomic_path(out_dir / "results.nc") as tmp:
        ds.to_netcdf(tmp)
    written.append(out_dir / "results.nc")
    write_json(out_dir / "summary.json", result.summary())
    written.append(out_dir / "summary.json")
    return written


def register(app: typer.Typer) -> None:
    @app.command("run")
    def run_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or path to a TOML file."),
        out: Path = typer.Option(Path("jitterlab-out"), "--out", help="Output directory."),
        json_out: bool = typer.Option(False, "--json", help="Print the summary as one JSON document on stdout."),
    ):
        """Run the whole chain (orbit -> thermal -> loads -> structure -> control -> pointing)."""
        from jitterlab.chain import STAGES, run_chain
        from jitterlab.config import load_scenario

        sc = load_scenario(scenario)
        with progress(f"jitterlab run {sc.name}", total=len(STAGES)) as advance:
            result = run_chain(sc, on_stage=lambda name: advance(1, description=f"stage: {name}"))
        if out.exists() and not out.is_dir():
            from jitterlab.errors import InputError

            raise InputError(f"--out: {out} exists and is not a directory")
        write_outputs(result, out)
        if result.missing:
            stderr_console.print(f"stages not implemented yet (skipped): {', '.join(result.missing)}")
        if json_out:
            emit_json(result.summary())
        else:
            typer.echo(f"scenario {sc.name}: wrote {out}/summary.json and {out}/results.nc")
            o = result.summary().get("orbit")
            if o:
                typer.echo(f"  orbit: period {o['period_s']:.1f} s, umbra {o['eclipse_s']:.1f} s, "
                           f"penumbra {o['penumbra_s']:.2f} s per crossing")
