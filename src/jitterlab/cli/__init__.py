"""The ``jitterlab`` command line.

Each module in this package defines ``register(app)`` adding its commands to the Typer app;
`main` discovers them, so a stage adds a command by adding a module (``cli/<stage>.py``).
`main` is the only place that turns user errors (`jitterlab.errors.InputError`,
`ConvergenceError`, click usage errors) into one line on stderr and exit code 2. It also runs
every command with one BLAS/OpenMP thread (`limited_threads`) unless the user chose a count.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import pkgutil
import sys

import click
import typer

from jitterlab._version import __version__
from jitterlab.errors import ConvergenceError, InputError

__all__ = ["app", "main", "build_app", "limited_threads", "THREAD_VARIABLES"]

#: Environment variables that set the thread count of the BLAS/OpenMP libraries. When the user
#: sets any of them, `limited_threads` leaves the threading alone.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS",
                    "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


@contextlib.contextmanager
def limited_threads(n: int = 1):
    """Run the enclosed code with `n` BLAS/OpenMP threads, unless the user chose a count.

    The chain's linear algebra is many small and medium products and solves, for which a
    multi-threaded BLAS costs more in synchronisation than it gains (``jitterlab run hst-1990``
    ran 1.85x faster with one OpenBLAS thread on a 2-core machine, see benchmarks/RESULTS.md),
    and a sweep's workers are already one process per core. Libraries loaded before entry are
    limited through threadpoolctl (and restored on exit); libraries loaded inside read the
    ``*_NUM_THREADS`` variables set here (restored on exit; a library loaded inside keeps `n`).
    Where the user set any of `THREAD_VARIABLES`, nothing is changed.
    """
    if any(os.environ.get(v) for v in THREAD_VARIABLES):
        yield
        return
    saved = {v: os.environ.get(v) for v in THREAD_VARIABLES}
    os.environ.update({v: str(n) for v in THREAD_VARIABLES})
    try:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=n):
            yield
    finally:
        for v, old in saved.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old

#: Order of commands in ``--help`` (modules not listed come after, alphabetically).
COMMAND_ORDER = ["run", "scenarios", "orbit", "thermal", "modes", "reduce", "loads", "control",
                 "simulate", "analyze", "diagnose", "sweep"]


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
        with limited_threads():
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
