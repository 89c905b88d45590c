"""Helpers shared by the command modules: JSON on stdout, human output and progress on stderr."""

from __future__ import annotations

import contextlib
import json
import sys

from rich.console import Console
from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from jitterlab.io import to_jsonable

__all__ = ["emit_json", "stderr_console", "progress", "print_table", "parse_set"]


def parse_set(items) -> dict:
    """``--set PATH=VALUE`` options -> overrides ``{path: value}``.

    VALUE is read as a TOML value when it is one (``0.7``, ``true``, ``[1, 0, 0]``,
    ``"22 mm"``), else as a string (``22 mm``), so that units work as in a scenario file.

    Examples
    --------
    >>> parse_set(["spacecraft.bus.mass=200 kg", "structure.boom_elements=8"])
    {'spacecraft.bus.mass': '200 kg', 'structure.boom_elements': 8}
    """
    import tomllib

    from jitterlab.errors import InputError

    out = {}
    for item in items or ():
        if "=" not in item:
            raise InputError(f"--set: expected PATH=VALUE, got {item[:200]!r}")
        path, value = item.split("=", 1)
        path = path.strip()
        if not path or any(not p for p in path.split(".")):
            raise InputError(f"--set: expected a dotted key before '=', got {item[:200]!r}")
        try:
            val = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            val = value.strip()
        out[path] = val
    return out

#: All human-facing chatter goes to stderr so that ``--json`` stdout stays one clean document.
stderr_console = Console(stderr=True, highlight=False)


def emit_json(obj) -> None:
    """Print exactly one JSON document on stdout."""
    sys.stdout.write(json.dumps(to_jsonable(obj), indent=2) + "\n")
    sys.stdout.flush()


@contextlib.contextmanager
def progress(description: str, total: float | None = None):
    """A rich progress bar on stderr; yields ``advance(step=1, description=None)``."""
    prog = Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                    console=stderr_console, transient=False, disable=not stderr_console.is_terminal)
    with prog:
        task = prog.add_task(description, total=total)

        def advance(step: float = 1.0, description: str | None = None):
            kw = {"description": description} if description else {}
            prog.update(task, advance=step, **kw)
            if not stderr_console.is_terminal and description:
                stderr_console.print(f"[{description}]")

        if not stderr_console.is_terminal:
            stderr_console.print(f"{description} ...")
        yield advance


def print_table(title: str, rows: list[tuple[str, str]]) -> None:
    """Key/value table for human output (stdout)."""
    from rich.table import Table

    table = Table(title=title, show_header=False)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for k, v in rows:
        table.add_row(k, v)
    Console(highlight=False).print(table)
