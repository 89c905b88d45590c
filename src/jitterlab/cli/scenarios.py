"""``jitterlab scenarios``: the built-in scenarios, one line each; ``--show`` one resolved."""

from __future__ import annotations

import typer

from jitterlab.cli._common import emit_json, parse_set


def _lines(node, prefix, units, out):
    for k, v in node.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            _lines(v, key, units, out)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for i, item in enumerate(v):
                _lines(item, f"{key}.{i}", units, out)
        else:
            unit = units.get(key)
            out.append(f"{key} = {v!r}" + (f"  # {unit}" if unit else ""))


def register(app: typer.Typer) -> None:
    @app.command("scenarios")
    def scenarios_cmd(
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
        show: str | None = typer.Option(None, "--show", help="Print this scenario (built-in name or TOML path) "
                                        "resolved: after extends, templates and --set, every value in SI with "
                                        "its unit."),
        set_: list[str] = typer.Option([], "--set", help="PATH=VALUE: set a scenario key (dotted, as in "
                                       "'scenarios --show --json'; units as in TOML). Repeatable; with --show."),
    ):
        """List the built-in scenarios (any of them, or a TOML path, is a SCENARIO argument)."""
        from jitterlab.config import builtin_scenarios, load_scenario, resolved_document
        from jitterlab.errors import InputError

        if show is not None:
            doc = resolved_document(load_scenario(show, parse_set(set_) or None))
            if json_out:
                emit_json(doc)
                return
            lines: list[str] = []
            units = doc.pop("units")
            _lines(doc, "", units, lines)
            typer.echo("\n".join(lines))
            return
        if set_:
            raise InputError("--set: only with --show NAME_OR_TOML")
        items = builtin_scenarios()
        if json_out:
            emit_json({"scenarios": [{"name": k, "description": v} for k, v in items.items()]})
            return
        width = max(len(k) for k in items)
        for name, desc in items.items():
            typer.echo(f"{name:<{width}}  {desc}")
