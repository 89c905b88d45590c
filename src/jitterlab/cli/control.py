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

from jitterlab.cli._common import OUT_HELP, emit_json, parse_set, print_table, stderr_console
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
    ):
        """Gain/phase/disk margins and |S| at the disturbance frequencies of each controller."""
        from jitterlab.config import load_scenario
        from jitterlab.control.stage import control_summary, run_stage
        from jitterlab.io import atomic_path, write_json

        sc = load_scenario(scenario, parse_set(set_) or None)
        sc.require("control")
        if out is not None and out.exists() and not out.is_dir():
            raise InputError(f"--out: {str(out)!r} exists and is not a directory")
        stderr_console.print(f"control: {sc.name} ...")
        if simulate:
            from jitterlab.chain import run_chain

            res = run_chain(sc, until="control") if _chain_has_until() else None
            result = res.control if res is not None and res.control is not None else run_stage(sc, {})
        else:
            result = control_summary(sc)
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


def _chain_has_until() -> bool:
    import inspect

    from jitterlab.chain import run_chain

    return "until" in inspect.signature(run_chain).parameters
