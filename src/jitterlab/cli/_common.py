"""Helpers shared by the command modules: JSON on stdout, human output, logging and progress on stderr.

Conventions every command follows (see also ``jitterlab --help``):

- ``--out DIR``: the output directory. Every file a command writes goes into it (created if
  absent; files of the same names are replaced, others kept), all-or-nothing. Two commands also
  accept, as before, a path with their file suffix naming the one file they write
  (``simulate-telemetry --out rec.csv``, ``reduce --out model.npz``).
- ``-q/--quiet`` and ``-v/--verbose`` (anywhere on the line): logging on stderr through the
  ``logging`` module, logger ``jitterlab``. Default: progress and notes (INFO); ``-q``:
  warnings and errors only, no progress; ``-v``: debug messages, and Dask's own logging
  (quiet otherwise).
- Progress: a bar on a terminal; otherwise one plain line per step (no bar, no blank lines).
- ``--json``: exactly one JSON document on stdout, nothing else there.

Offers
------
emit_json(obj)                 one JSON document on stdout
stderr_console                 rich console on stderr (tables, notes)
configure_logging(verbosity)   -1 quiet, 0 default, >= 1 verbose
progress(description, total)   context manager yielding ``advance(step=1, description=None)``
Steps                          progress over named steps: ``start(description)``, ``done()``
OUT_HELP                       the one help text of ``--out DIR``
output_dir(path)               check an ``--out DIR`` (InputError if it names a file)
print_table(title, rows)       key/value table for human output (stdout)
log                            the ``jitterlab`` logger
stage_through_cache(sc, stage) a stage's result as ``run`` computes it, through the stage cache
stored_summary(sc, stage)      a stage's summary from the stage cache alone, or None
stage_summary_through_cache(sc, stage)   that, else the stage's summary computed
NO_CACHE_HELP                  the one help text of a stage command's ``--no-cache``
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import sys
import time
from pathlib import Path

from rich.console import Console

from jitterlab.errors import InputError
from jitterlab.io import to_jsonable

__all__ = ["emit_json", "stderr_console", "progress", "print_table", "configure_logging", "Steps", "OUT_HELP",
           "output_dir", "log", "parse_set", "NO_CACHE_HELP", "stage_through_cache",
           "stage_summary_through_cache", "stored_summary"]


NO_CACHE_HELP = ("Compute the stage: neither read nor write the stage cache ($JITTERLAB_CACHE_DIR, else the "
                 "user cache directory; `run` fills it, entries are keyed by the content of the stage's "
                 "inputs and the jitterlab code).")


def stage_through_cache(sc, stage: str, no_cache: bool = False):
    """The result of `stage` for scenario `sc` as ``jitterlab run`` computes it (the chain, with
    only the upstream stages the stage reads), read from the stage cache when an entry of the
    same inputs is there, else computed and stored. A hit is a `jitterlab.cache.CachedStage`
    (``summary``, ``dataset``, ``model``)."""
    from jitterlab.cache import STAGE_UPSTREAM, StageCache
    from jitterlab.chain import RUNNERS, run_chain

    need = {stage, *STAGE_UPSTREAM.get(stage, ())}
    cache = None if no_cache else StageCache()
    result = run_chain(sc, until=stage, cache=cache, runners={n: r for n, r in RUNNERS.items() if n in need})
    if cache is not None and stage in cache.hits:
        log.info(f"{stage}: from the stage cache ({cache.root})")
    res = getattr(result, stage)
    if res is None:
        raise InputError(f"scenario {sc.name}: the {stage} stage did not run ({result.why_missing.get(stage, '')})")
    return res


def stored_summary(sc, stage: str, what: str | None = None) -> dict | None:
    """The summary of `stage` for scenario `sc` that the stage cache holds for the same inputs
    (read alone: the stage's modules, its dataset and xarray are not loaded), or None. A hit is
    logged as "`stage`: [`what`] from the stage cache"."""
    from jitterlab.cache import StageCache, stage_keys

    cache = StageCache()
    hit = cache.load(stage, stage_keys(sc)[stage], summary_only=True)
    if hit is None:
        return None
    log.info(f"{stage}: {what + ' ' if what else ''}from the stage cache ({cache.root})")
    return dict(hit.summary)


def stage_summary_through_cache(sc, stage: str, no_cache: bool = False) -> dict:
    """The summary of `stage` for scenario `sc`: `stored_summary` when the cache holds it, else
    `stage_through_cache`'s."""
    hit = None if no_cache else stored_summary(sc, stage)
    return hit if hit is not None else dict(stage_through_cache(sc, stage, no_cache).summary)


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

log = logging.getLogger("jitterlab")

OUT_HELP = ("Output directory: every file this command writes goes into it (created if absent, "
            "written all-or-nothing).")

#: Loggers of the libraries that talk on their own, silent unless -v: Dask's "killing worker"
#: warnings, and the tracebacks its workers log when a stopped sweep closes the cluster under a
#: running case (a heartbeat to a scheduler already gone). A Dask failure that matters reaches
#: jitterlab as the task's exception (or KilledWorker) and is reported by it in one line.
_NOISY = ("distributed", "dask", "bokeh", "tornado", "asyncio")


class _StderrHandler(logging.Handler):
    """Writes to the current ``sys.stderr`` (not the one at creation: tests swap it)."""

    def emit(self, record):
        try:
            sys.stderr.write(self.format(record) + "\n")
            sys.stderr.flush()
        except Exception:  # pragma: no cover - logging must never raise
            self.handleError(record)


def configure_logging(verbosity: int = 0) -> None:
    """Route the ``jitterlab`` logger to stderr at the level of `verbosity`.

    ``-1`` (``-q``): WARNING; ``0``: INFO (progress, notes); ``>= 1`` (``-v``): DEBUG, and the
    Dask / distributed loggers at INFO (CRITICAL otherwise; also for the workers of a local
    cluster, through ``DASK_LOGGING__DISTRIBUTED``). Calling it again replaces the setting.
    """
    level = logging.WARNING if verbosity < 0 else logging.INFO if verbosity == 0 else logging.DEBUG
    for h in [h for h in log.handlers if isinstance(h, _StderrHandler)]:
        log.removeHandler(h)
    h = _StderrHandler()
    h.setFormatter(logging.Formatter("%(message)s" if verbosity < 1 else "%(levelname)s %(name)s: %(message)s"))
    log.addHandler(h)
    log.setLevel(level)
    log.propagate = False
    noisy = logging.INFO if verbosity >= 1 else logging.CRITICAL
    for name in _NOISY:
        logging.getLogger(name).setLevel(noisy)
    os.environ["DASK_LOGGING__DISTRIBUTED"] = logging.getLevelName(noisy).lower()


def emit_json(obj) -> None:
    """Print exactly one JSON document on stdout."""
    sys.stdout.write(json.dumps(to_jsonable(obj), indent=2) + "\n")
    sys.stdout.flush()


def output_dir(path: Path | None, option: str = "--out") -> Path | None:
    """`path` as an output directory; `InputError` if it exists and is not a directory."""
    if path is not None and path.exists() and not path.is_dir():
        raise InputError(f"{option}: {path} exists and is not a directory (expected an output directory)")
    return path


@contextlib.contextmanager
def progress(description: str, total: float | None = None):
    """Progress of a long command on stderr; yields ``advance(step=1, description=None)``.

    On a terminal: a rich bar with the elapsed time. Otherwise (a log file, CI): one line per
    ``advance`` that names a step, ``"<description> [k/total, 12.3 s] <step>"``, and a closing
    line; nothing at all with ``-q``.
    """
    show = log.isEnabledFor(logging.INFO)
    t0 = time.monotonic()
    done = [0.0]
    if show and stderr_console.is_terminal:
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn,
                                   TimeElapsedColumn)

        cols = [SpinnerColumn(), TextColumn("{task.description}"), BarColumn()]
        if total:
            cols.append(MofNCompleteColumn())
        prog = Progress(*cols, TimeElapsedColumn(), console=stderr_console, transient=False,
                        refresh_per_second=4)
        with prog:
            task = prog.add_task(description, total=total)

            def advance(step: float = 1.0, description: str | None = None):
                kw = {"description": description} if description else {}
                prog.update(task, advance=step, **kw)

            yield advance
        return

    def advance(step: float = 1.0, description: str | None = None):
        done[0] += step
        if description and show:
            where = f"{int(done[0])}/{int(total)}, " if total else ""
            log.info(f"{head} [{where}{time.monotonic() - t0:.1f} s] {description}")

    head = description
    if show:
        log.info(f"{description} ...")
    yield advance
    if show:
        log.info(f"{description}: done in {time.monotonic() - t0:.1f} s")


class Steps:
    """Progress over named steps: ``start(name)`` completes the running step and shows the next.

    Examples
    --------
    >>> with progress("demo", total=2) as adv:
    ...     s = Steps(adv)
    ...     s.start("one"); s.start("two"); s.done()
    """

    def __init__(self, advance):
        import threading

        self._advance = advance
        self._running = False
        self._lock = threading.Lock()  # runs beside the main one report from their threads

    def start(self, description: str) -> None:
        with self._lock:
            self._advance(1 if self._running else 0, description=description)
            self._running = True

    def done(self) -> None:
        with self._lock:
            if self._running:
                self._advance(1)
            self._running = False


def print_table(title: str, rows: list[tuple[str, str]]) -> None:
    """Key/value table for human output (stdout)."""
    from rich.table import Table

    table = Table(title=title, show_header=False)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for k, v in rows:
        table.add_row(k, v)
    Console(highlight=False).print(table)
