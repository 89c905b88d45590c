"""The ``jitterlab`` command line.

Each module in this package defines ``register(app)`` adding its commands to the Typer app;
`main` discovers them, so a stage adds a command by adding a module (``cli/<stage>.py``).
`main` is the only place that turns user errors (`jitterlab.errors.InputError`,
`ConvergenceError`, click usage errors) into one line on stderr and exit code 2. It also turns
SIGTERM and SIGHUP into an exception (`Terminated`) for the length of the command, so that every
``finally`` runs -- temporaries are removed, Dask clusters closed -- before the process exits
with 128 + the signal number (Ctrl-C: 130). It also runs
every command with one BLAS/OpenMP thread (`limited_threads`) unless the user chose a count.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import pkgutil
import signal
import sys
import threading

import click
import typer

from jitterlab._version import __version__
from jitterlab.errors import ConvergenceError, InputError
from jitterlab.memory import small_pages

__all__ = ["app", "main", "build_app", "Terminated", "usage_error_line", "limited_threads", "THREAD_VARIABLES"]


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived during a command (a BaseException, like KeyboardInterrupt, so that
    no ``except Exception`` swallows it)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame):
    raise Terminated(signum)


@contextlib.contextmanager
def _signals_raise():
    """SIGTERM/SIGHUP -> `Terminated` in the main thread for the block; previous handlers restored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {}
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None:
            saved[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)


def usage_error_line(exc) -> str:
    """One line for a click usage error, naming the option (or argument) first.

    Examples
    --------
    >>> import click
    >>> usage_error_line(click.UsageError("No such command 'x'."))
    "No such command 'x'."
    """
    param = getattr(exc, "param", None)
    hint = getattr(exc, "param_hint", None)
    name = None
    if isinstance(hint, (list, tuple)):
        name = " / ".join(str(h) for h in hint)
    elif hint:
        name = str(hint)
    elif param is not None:
        opts = [o for o in getattr(param, "opts", []) if o.startswith("-")]
        name = max(opts, key=len) if opts else (getattr(param, "human_readable_name", None) or param.name).upper()
    kind = type(exc).__name__
    if kind == "NoSuchOption":
        msg = f"{exc.option_name}: no such option"
        if getattr(exc, "possibilities", None):
            msg += f" (did you mean {', '.join(sorted(exc.possibilities))}?)"
        return msg
    if kind == "MissingParameter":
        what = "argument" if getattr(param, "param_type_name", "") == "argument" else "option"
        return f"{name}: missing {what}" if name else exc.format_message()
    if kind == "BadOptionUsage" and getattr(exc, "option_name", None):
        if "requires an argument" in exc.message or "requires" in exc.message and "argument" in exc.message:
            return f"{exc.option_name}: expected a value after the option"
        return f"{exc.option_name}: {exc.message}"
    if kind in ("BadParameter", "BadOptionUsage", "BadArgumentUsage") and name:
        return f"{name}: {exc.message}"
    return exc.format_message()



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
        "disturbance as software, for any spacecraft.\n\n"
        "Conventions of every command: --out DIR is the output directory (every file the command "
        "writes goes into it, created if absent, all-or-nothing); --json prints exactly one JSON "
        "document on stdout; progress and messages go to stderr (-q quiet, -v verbose, anywhere on "
        "the line); a user error exits with code 2 and one line naming the option, field or row.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
    )

    @app.callback()
    def _root(
        version: bool = typer.Option(False, "--version", callback=_version_callback, is_eager=True,
                                     help="Print the version and exit."),
        verbose: int = typer.Option(0, "--verbose", "-v", count=True,
                                    help="More on stderr: debug messages and Dask's own logging (may be "
                                    "given after the command too)."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="Only warnings and errors on stderr; no "
                                   "progress (may be given after the command too)."),
    ):
        """jitterlab: pointing jitter from flexible appendages."""
        from jitterlab.cli._common import configure_logging

        configure_logging(-1 if quiet else verbose)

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

    return (collect("NoArgsIsHelpError"), collect("UsageError"), collect("ClickException"), collect("Abort"),
            collect("Exit"))


_NO_ARGS, _USAGE_ERROR, _CLICK_ERROR, _ABORT, _EXIT = _click_flavours()


_COMMAND = None


def _command():
    """The click command of `app`, built once per process (building it costs ~10 ms a call)."""
    global _COMMAND
    if _COMMAND is None:
        _COMMAND = typer.main.get_command(app)
    return _COMMAND


_VERBOSITY_FLAGS = ("-q", "--quiet", "-v", "-vv", "-vvv", "--verbose")


def _hoist_verbosity(args: list[str]) -> list[str]:
    """Move -q/-v given after the command name before it (they are options of the root).

    Examples
    --------
    >>> _hoist_verbosity(["run", "hst-1990", "-q", "--json"])
    ['-q', 'run', 'hst-1990', '--json']
    >>> _hoist_verbosity(["run", "--", "-v"])
    ['run', '--', '-v']
    """
    end = args.index("--") if "--" in args else len(args)
    flags = [a for a in args[:end] if a in _VERBOSITY_FLAGS]
    rest = [a for a in args[:end] if a not in _VERBOSITY_FLAGS]
    return flags + rest + args[end:]


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``jitterlab`` script; returns (and exits with) the exit code."""
    cmd = _command()
    try:
        args = _hoist_verbosity(list(argv if argv is not None else sys.argv[1:]))
        with _signals_raise(), limited_threads(), small_pages():
            rc = cmd.main(args=args, prog_name="jitterlab", standalone_mode=False)
    except _NO_ARGS as exc:  # bare `jitterlab`
        click.echo(exc.ctx.get_help() if exc.ctx else str(exc))
        rc = 0
    except _USAGE_ERROR as exc:  # one line, naming the option, and where the help is
        ctx = getattr(exc, "ctx", None)
        where = ctx.command_path if ctx is not None else "jitterlab"
        click.echo(f"jitterlab: error: {usage_error_line(exc)} (see '{where} --help')", err=True)
        rc = 2
    except _CLICK_ERROR as exc:
        click.echo(f"jitterlab: error: {exc.format_message()}", err=True)
        rc = 2
    except _ABORT:  # click turns Ctrl-C into Abort
        click.echo("jitterlab: interrupted; nothing half-written was left", err=True)
        rc = 130
    except KeyboardInterrupt:
        click.echo("jitterlab: interrupted; nothing half-written was left", err=True)
        rc = 130
    except Terminated as exc:
        click.echo(f"jitterlab: stopped by {signal.Signals(exc.signum).name}; nothing half-written was left",
                   err=True)
        rc = 128 + exc.signum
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
