"""``jitterlab scenarios``: the built-in scenarios, one line each."""

from __future__ import annotations

import typer

from jitterlab.cli._common import emit_json


def register(app: typer.Typer) -> None:
    @app.command("scenarios")
    def scenarios_cmd(json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout.")):
        """List the built-in scenarios (any of them, or a TOML path, is a SCENARIO argument)."""
        from jitterlab.config import builtin_scenarios

        items = builtin_scenarios()
        if json_out:
            emit_json({"scenarios": [{"name": k, "description": v} for k, v in items.items()]})
            return
        width = max(len(k) for k in items)
        for name, desc in items.items():
            typer.echo(f"{name:<{width}}  {desc}")
