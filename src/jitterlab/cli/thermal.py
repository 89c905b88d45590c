"""``jitterlab thermal``: boom cross-section temperatures over an orbit and the gradient metrics."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import (NO_CACHE_HELP, OUT_HELP, emit_json, parse_set, print_table, progress,
                                   stage_summary_through_cache)
from jitterlab.errors import InputError


def register(app: typer.Typer) -> None:
    @app.command("thermal")
    def thermal_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or a TOML file."),
        set_: list[str] = typer.Option([], "--set", help="PATH=VALUE: set a scenario key (dotted, as in "
                                       "'scenarios --show --json'; units as in TOML). Repeatable."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
        out: Path | None = typer.Option(None, "--out", help=OUT_HELP + " Gets thermal.nc, summary.json and figures."),
        nodes: int | None = typer.Option(None, "--nodes", help="Override nodes per sleeve (>= 2)."),
        no_cache: bool = typer.Option(False, "--no-cache", help=NO_CACHE_HELP + " With --out the stage is "
                                      "computed (its figures need the whole result)."),
    ):
        """Boom temperatures over an orbit: max_gradient_K, gradient_rise_time_s, max_gradient_rate_K_per_s.

        Without --out the result comes from the stage cache when `run` (or an earlier call) stored
        one for the same inputs."""
        from jitterlab.config import load_scenario

        overrides = {}
        if nodes is not None:
            if nodes < 2:
                raise InputError(f"--nodes: expected an integer >= 2, got {nodes}")
            overrides["thermal.nodes_per_sleeve"] = nodes
        if out is not None and out.exists() and not out.is_dir():
            raise InputError(f"--out: {out} exists and is not a directory")
        sc = load_scenario(scenario, {**parse_set(set_), **overrides} or None)
        with progress("thermal: boom cross-section over an orbit", total=None):
            res = unshielded = None
            if out is None:
                summary = stage_summary_through_cache(sc, "thermal", no_cache)
            else:
                from jitterlab.thermal import run_stage

                res = run_stage(sc, {})
                summary = dict(res.summary)
            if res is not None and res.config is not None and res.config.shield.enabled:
                import dataclasses

                from jitterlab.orbit import scenario_orbit_geometry
                from jitterlab.thermal import simulate_config

                bare = dataclasses.replace(res.config, shield=dataclasses.replace(res.config.shield, enabled=False))
                unshielded = simulate_config(bare, scenario_orbit_geometry(sc))
        summary["scenario"] = sc.name
        if unshielded is not None:
            u = unshielded.summary["max_gradient_K"]
            summary["unshielded_max_gradient_K"] = u
            summary["shield_reduction_factor"] = u / summary["max_gradient_K"] if summary["max_gradient_K"] > 0 else None
        if out is not None:
            _write(out, res, summary, unshielded)
        if json_out:
            emit_json(summary)
            return
        print_table(
            f"Boom thermal gradient, {sc.name} ({summary['case']})",
            [
                ("max gradient", f"{summary['max_gradient_K']:.2f} K"),
                ("10-90 % rise time after sun entry", f"{summary['gradient_rise_time_s']:.1f} s"),
                ("max gradient rate", f"{summary['max_gradient_rate_K_per_s']:.3f} K/s"),
                ("gradient 30 s after first light", f"{summary['gradient_30s_after_first_light_K']:.2f} K"),
                ("quarter-sine build-up time", f"{summary['quarter_sine_buildup_s']:.1f} s"),
                ("temperature range", f"{summary['min_temperature_K']:.1f} .. {summary['max_temperature_K']:.1f} K"),
                ("energy ledger residual", f"{summary['energy_balance_error']:.1e} (relative, per step)"),
            ],
        )


def _write(out: Path, res, summary: dict, unshielded) -> None:
    """All-or-nothing: stage every file beside `out`, then move them in."""
    from jitterlab.io import staged_directory, write_json
    from jitterlab.thermal.figures import write_figures

    with staged_directory(out) as stage:
        res.dataset.to_netcdf(stage / "thermal.nc")
        write_json(stage / "summary.json", summary)
        write_figures(res, stage / "figures", unshielded=unshielded)
