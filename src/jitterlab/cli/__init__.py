"""The ``jitterlab`` command line.

Each module in this package defines ``register(app)`` adding its commands to the Typer app;
`main` discovers them, so a stage adds a command by adding a module (``cli/<stage>.py``).
`main` is the only place that turns user errors (`jitterlab.errors.InputError`,
`ConvergenceError`, click usage errors) into one line on stderr and exit code 2.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import click
import typer

from jitterlab._version import __version__
from jitterlab.errors import ConvergenceError, InputError

__all__ = ["app", "main", "build_app"]

#: Order of commands in ``--help`` (modules not listed come after, alphabetically).
COMMAND_ORDER = ["run", "scenarios", "orbit", "thermal", "modes", "reduce", "loads", "control",
                 "simulate", "analyze", "diagnose", "sweep", "calibrate", "sensitivity"]


def _version_callback(value: bool):
    if value:
        typer.echo(f"jitterlab {__version__}")
        raise typer.Exit()


def build_app() -> typer.Typer:
    """Create the Typer app with every command module of this package registered."""
    app = typer.Typer(
        name="jitterlab",
        help="Spacecraft pointing jitter from flexible appendages: the HST 1990 solar-array "
        "disturbance as software, for any spacecraft.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
    )

    @app.callback()
    def _root(
        version: bool = typer.Option(False, "--version", callback=_version_callback, is_eager=True,
                                     help="Print the version and exit."),
    ):
        """jitterlab: pointing jitter from flexible appendages."""

    names = [m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_")]
    rank = {n: i for i, n in enumerate(COMMAND_ORDER)}
    for name in sorted(names, key=lambda n: (rank.get(n, len(rank)), n)):
        mod = importlib.import_module(f"{__name__}.{name}")
        reg = getattr(mod, "register", None)
        if reg is not None:
            reg(app)
    return app


app = build_app()


def _click_flavours():
    """click's exception classes, from click itself and from the copy newer Typer vendors."""
    mods = [click]
    try:
        import typer._click as vendored

        mods.append(vendored)
    except ImportError:
        pass

    def collect(name):
        return tuple(getattr(m.exceptions, name) for m in mods if hasattr(m.exceptions, name))

    return collect("NoArgsIsHelpError"), collect("ClickException"), collect("Abort"), collect("Exit")


_NO_ARGS, _CLICK_ERROR, _ABORT, _EXIT = _click_flavours()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``jitterlab`` script; returns (and exits with) the exit code."""
    cmd = typer.main.get_command(app)
    try:
        rc = cmd.main(args=argv if argv is not None else sys.argv[1:], prog_name="jitterlab",
                      standalone_mode=False)
    except _NO_ARGS as exc:  # bare `jitterlab`
        click.echo(exc.ctx.get_help() if exc.ctx else str(exc))
        rc = 0
    except _CLICK_ERROR as exc:
        exc.show(file=sys.stderr)
        rc = 2
    except _ABORT:
        click.echo("jitterlab: aborted", err=True)
        rc = 1
    except (InputError, ConvergenceError) as exc:
        click.echo(f"jitterlab: error: {exc}", err=True)
        rc = 2
    except _EXIT as exc:
        rc = exc.exit_code
    if isinstance(rc, int):
        return rc
    return 0


def _script():  # pragma: no cover - console_scripts shim
    sys.exit(main())
