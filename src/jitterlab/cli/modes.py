"""``jitterlab modes``: free-free modes of the coupled telescope + solar-array system."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import OUT_HELP, emit_json, parse_set, print_table


def register(app: typer.Typer) -> None:
    @app.command("modes")
    def modes_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or a TOML path."),
        set_: list[str] = typer.Option([], "--set", help="PATH=VALUE: set a scenario key (dotted, as in "
                                       "'scenarios --show --json'; units as in TOML). Repeatable."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
        out: Path | None = typer.Option(None, "--out", help=OUT_HELP + " Gets modes.json and the "
                                        "array mode-shape figure (paper Fig. 14)."),
    ):
        """Coupled free-free modes: modes: [{frequency_hz, damping_ratio, label}]."""
        from jitterlab.config import load_scenario
        from jitterlab.io import staged_directory, write_json
        from jitterlab.structure import build_coupled_system, modes_summary

        sc = load_scenario(scenario, parse_set(set_) or None)
        cs = build_coupled_system(sc)
        doc = {"scenario": sc.name, "modes": modes_summary(cs.model)}
        if out is not None:
            from jitterlab.structure.plots import plot_mode_shapes

            with staged_directory(out) as stage:  # all-or-nothing; --out naming a file is a user error
                write_json(stage / "modes.json", doc)
                plot_mode_shapes(cs, stage / "mode_shapes.png")
        if json_out:
            emit_json(doc)
            return
        rows = [(f"{m['label']}", f"{m['frequency_hz']:.4f} Hz  zeta {m['damping_ratio']:.3f}") for m in doc["modes"][:30]]
        print_table(f"Coupled modes of {sc.name} ({len(doc['modes'])} kept, first 30 shown)", rows)
