"""``jitterlab loads``: thermoelastic tip loads, drum/spreader-bar stick-slip over an orbit, and the
open-loop transition response of the coupled vehicle."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import (NO_CACHE_HELP, OUT_HELP, emit_json, parse_set, print_table, progress,
                                   stage_summary_through_cache)
from jitterlab.errors import InputError


def register(app: typer.Typer) -> None:
    @app.command("loads")
    def loads_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or a TOML file."),
        set_: list[str] = typer.Option([], "--set", help="PATH=VALUE: set a scenario key (dotted, as in "
                                       "'scenarios --show --json'; units as in TOML). Repeatable."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
        out: Path | None = typer.Option(None, "--out", help=OUT_HELP + " Gets loads.nc, summary.json and figures."),
        friction_model: str | None = typer.Option(None, "--friction-model",
                                                  help="Override [loads] friction_model: karnopp or lugre."),
        no_cache: bool = typer.Option(False, "--no-cache", help=NO_CACHE_HELP + " With --out the stage is "
                                      "computed (its figures need the whole result)."),
    ):
        """max_tip_deflection_m, slip_events (per orbit) and transition{peak_rate_arcsec_s,
        dominant_frequency_hz, beat_period_s}.

        Without --out the result comes from the stage cache when `run` (or an earlier call) stored
        one for the same inputs."""
        from jitterlab.config import load_scenario

        overrides = {}
        if friction_model is not None:
            if friction_model not in ("karnopp", "lugre"):
                raise InputError(f"--friction-model: expected 'karnopp' or 'lugre', got {friction_model!r}")
            overrides["loads.friction_model"] = friction_model
        if out is not None and out.exists() and not out.is_dir():
            raise InputError(f"--out: {out} exists and is not a directory")
        sc = load_scenario(scenario, {**parse_set(set_), **overrides} or None)
        sc.require("loads")
        with progress("loads: thermoelastic loads, stick-slip over an orbit, transition response", total=None):
            if out is None:
                res, summary = None, {"scenario": sc.name, **stage_summary_through_cache(sc, "loads", no_cache)}
            else:
                from jitterlab.loads import run_stage

                res = run_stage(sc, {})
                summary = {"scenario": sc.name, **res.summary}
        if out is not None:
            _write(out, res, summary)
        if json_out:
            emit_json(summary)
            return
        tr = summary.get("transition") or {}
        pk = tr.get("peak_rate_arcsec_s") or {}
        fd = tr.get("dominant_frequency_hz") or {}
        rows = [
            ("max thermal tip deflection", f"{summary['max_tip_deflection_m']:.4f} m"),
            ("slip events per orbit", "not simulated" if summary["slip_events"] is None else f"{summary['slip_events']}"),
            ("equivalent tip force (seams away)", f"{summary['equivalent_tip_force_N']:.3f} N"),
        ]
        for ax in ("V1", "V2", "V3"):
            if ax in pk:
                rows.append((f"transition peak rate {ax}", f"{pk[ax]:.4g} arcsec/s at {fd[ax]:.4f} Hz"))
        if tr.get("beat_period_s"):
            rows.append(("beat period (V2)", f"{tr['beat_period_s']:.1f} s"))
        for n in summary.get("notes", []):
            rows.append(("note", n))
        print_table(f"Array loads, {sc.name}", rows)


def _write(out: Path, res, summary: dict) -> None:
    """All-or-nothing: stage every file beside `out`, then move them in."""
    from jitterlab.io import staged_directory, write_json
    from jitterlab.loads.figures import write_figures

    with staged_directory(out) as stage:
        res.dataset.to_netcdf(stage / "loads.nc")
        write_json(stage / "summary.json", summary)
        write_figures(res, stage / "figures")
