"""``jitterlab control``: margins and sensitivities of the scenario's named controllers.

``--json`` prints ``disturbance_frequencies_hz`` and ``controllers{NAME: {gain_margin_db,
phase_margin_deg, sensitivity_db: [one per disturbance frequency], ...}}`` (DESIGN.md), plus the
plant's source and, with ``--simulate``, the active controller's closed-loop orbit summary.
``--out DIR`` writes ``DIR/control.json`` and ``DIR/control.nc`` (loop gains, sensitivities,
disturbance-to-LOS responses; the closed-loop history with ``--simulate``) all-or-nothing.
"""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import (NO_CACHE_HELP, OUT_HELP, emit_json, parse_set, print_table, stage_through_cache,
                                   stderr_console, stored_summary)
from jitterlab.errors import InputError


def register(app: typer.Typer) -> None:
    @app.command("control")
    def control_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or TOML path."),
        set_: list[str] = typer.Option([], "--set", help="PATH=VALUE: set a scenario key (dotted, as in "
                                       "'scenarios --show --json'; units as in TOML). Repeatable."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
        out: Path = typer.Option(None, "--out", help=OUT_HELP + " Gets control.json and control.nc."),
        simulate: bool = typer.Option(False, "--simulate",
                                      help="Also simulate the active controller over one orbit (loads when "
                                      "the loads stage is available)."),
        no_cache: bool = typer.Option(False, "--no-cache", help=NO_CACHE_HELP + " With --out the analysis "
                                      "is computed (control.nc holds the analysis alone)."),
    ):
        """Gain/phase/disk margins and |S| at the disturbance frequencies of each controller.

        The document comes from the stage cache when `run` stored the control stage of the same
        inputs (its analysis part; with --simulate, the whole stage)."""
        from jitterlab.config import load_scenario
        from jitterlab.io import atomic_path, write_json

        sc = load_scenario(scenario, parse_set(set_) or None)
        sc.require("control")
        if out is not None and out.exists() and not out.is_dir():
            raise InputError(f"--out: {str(out)!r} exists and is not a directory")
        stderr_console.print(f"control: {sc.name} ...")
        stored = None if (simulate or no_cache or out is not None) else _stored_analysis(sc)
        if simulate:
            result = stage_through_cache(sc, "control", no_cache)
            summary = result.summary
        elif stored is not None:
            result, summary = None, stored
        else:
            from jitterlab.control.stage import control_summary  # python-control: only to compute

            result = control_summary(sc, dataset=out is not None)  # the dataset only for --out
            summary = result.summary
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            with atomic_path(out / "control.nc") as tmp:
                result.dataset.to_netcdf(tmp)
            write_json(out / "control.json", summary)
        if json_out:
            emit_json(summary)
            return
        rows = [("plant", f"{summary['plant_source']} ({summary['n_flexible_modes']} flexible modes)"),
                ("disturbance frequencies", ", ".join(f"{f:g} Hz" for f in summary["disturbance_frequencies_hz"]))]
        for name, c in summary["controllers"].items():
            s = ", ".join(f"{x:.1f}" for x in c["sensitivity_db"])
            rows.append((name, f"GM {c['lower_gain_margin_db']:.1f}/+{c['upper_gain_margin_db']:.1f} dB, "
                               f"PM {c['phase_margin_deg']:.1f} deg @ {c['phase_margin_frequency_hz']:.3g} Hz, "
                               f"|S| [{s}] dB"))
        print_table(f"Pointing control, {sc.name}", rows)


def _stored_analysis(sc) -> dict | None:
    """The analysis part of a control stage `run` stored for the same inputs (the stage's summary
    without its ``simulation``: the analysis is computed first, the same way), or None."""
    hit = stored_summary(sc, "control", "the analysis")
    return None if hit is None else {k: v for k, v in hit.items() if k != "simulation"}
