"""Small I/O helpers shared by the stages: atomic writes, whole-directory outputs, JSON encoding.

Offers
------
atomic_path(path)     context manager yielding a temporary path beside `path`, renamed onto it
                      only if the block succeeds (nothing half-written on failure); the file gets
                      the permissions an ordinary write would give it
staged_directory(dir) context manager yielding a private staging folder beside `dir`; on success
                      the folder *replaces* `dir` as a whole (one atomic exchange where the
                      system has it), so a directory holds one run only; on failure `dir` is left
                      as it was
check_output_dir(dir) refuse, before any work, an output directory that cannot be replaced
remove_stale(folder)  remove the temporaries (``.NAME.partial-PID-*``, ``.NAME.tmp-PID-*``,
                      ``.NAME.old-PID-*``) that a killed process left in `folder`
write_json(path, obj) atomic JSON write (numpy scalars/arrays converted)
to_jsonable(obj)      numpy/NaN-safe conversion for ``json.dumps`` (NaN/inf -> None)
marked_block(text, start, end)   the text between two marker lines (a document's generated part)
replace_marked_block(path, start, end, body)   replace it in a file, atomically
OUTPUT_NAMES          the entries a jitterlab command writes into an output directory

Interrupted writes
------------------
Temporaries carry the writing process's id. A process stopped by SIGTERM or SIGHUP (the
``jitterlab`` command turns both into an exception, see `jitterlab.cli.main`) removes its own on
the way out; one killed outright leaves them, and the next write into the same place removes
every temporary whose process no longer exists.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import math
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["atomic_path", "staged_directory", "check_output_dir", "remove_stale", "write_json", "to_jsonable",
           "literal_text", "marked_block", "replace_marked_block", "OUTPUT_NAMES"]

#: Entries a jitterlab command writes into an output directory (`staged_directory` replaces a
#: directory holding nothing else; anything else in it is the user's and is never deleted).
OUTPUT_NAMES = frozenset({"summary.json", "results.nc", "report.html", "figures", "analysis.json", "modes.json",
                          "mode_shapes.png", "thermal.nc", "loads.nc", "control.nc"})

_STALE_RE = re.compile(r"^\.(?P<name>.+)\.(?:partial|tmp|old)-(?P<pid>\d+)-")
#: A temporary without a process id (older versions) is stale once it is this old [s].
_LEGACY_STALE_S = 3600.0
_LEGACY_RE = re.compile(r"^\.(?P<name>.+)\.partial-[a-z0-9_]{8}$")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    except OSError:
        return True
    return True


def remove_stale(folder, name: str | None = None) -> list[Path]:
    """Remove temporaries left in `folder` by processes that no longer exist; return them.

    Parameters
    ----------
    folder : path
    name : str, optional
        Only the temporaries of this entry (``.NAME.partial-...``); default: all.
    """
    folder = Path(folder)
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    now = time.time()
    for e in entries:
        if not e.name.startswith("."):
            continue
        m = _STALE_RE.match(e.name)
        if m is not None:
            stale = not _alive(int(m.group("pid")))
        else:
            m = _LEGACY_RE.match(e.name)
            try:
                stale = m is not None and now - e.stat(follow_symlinks=False).st_mtime > _LEGACY_STALE_S
            except OSError:
                stale = False
        if not stale or (name is not None and m.group("name") != name):
            continue
        p = Path(e.path)
        if e.is_dir(follow_symlinks=False):
            shutil.rmtree(p, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                p.unlink()
        removed.append(p)
    return removed


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None, clean_stale: bool = False):
    """Yield a temporary path in the same directory; `os.replace` it onto `path` on success.

    The temporary file is removed if the block raises (including SIGTERM/SIGHUP under the
    ``jitterlab`` command). Parent directories are created. The result has the mode an
    ordinary write gives: an existing file's mode is kept, a new file gets 0666 & ~umask.

    Parameters
    ----------
    path : path
    suffix : str, optional
        Suffix of the temporary (default: that of `path`).
    clean_stale : bool
        First remove the temporaries of `path` left by killed processes (one directory scan:
        for single-file outputs, not for stores written file by file).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "x.txt") as tmp:
    ...     _ = tmp.write_text("hello")
    >>> (d / "x.txt").read_text(), oct((d / "x.txt").stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    ('hello', True)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if clean_stale:
        remove_stale(path.parent, path.name)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-{os.getpid()}-", suffix=suffix or path.suffix or ".tmp",
                               dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        try:
            mode = path.stat().st_mode & 0o7777
        except FileNotFoundError:
            mode = 0o666 & ~_umask()  # mkstemp makes 0600; a result gets what open() would give
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def _replaceable(out_dir: Path) -> list[str]:
    """Entries of an existing output directory that jitterlab did not write (empty: replaceable)."""
    foreign = []
    for e in os.scandir(out_dir):
        if e.name not in OUTPUT_NAMES:
            foreign.append(e.name)
        elif e.name == "figures" and e.is_dir(follow_symlinks=False):
            foreign += [f"figures/{f.name}" for f in os.scandir(e.path)
                        if not (f.name.endswith(".png") and f.is_file(follow_symlinks=False))]
        elif e.is_dir(follow_symlinks=False) or e.is_symlink():
            foreign.append(e.name)
    return sorted(foreign)


def check_output_dir(out_dir, option: str = "--out") -> Path:
    """Refuse an output directory that `staged_directory` could not replace; return its absolute path.

    Call it before the work, so that a bad ``--out`` costs the user nothing.

    Raises
    ------
    InputError
        `out_dir` is a file, the working directory or one of its parents, or a directory holding
        entries that no jitterlab command writes (they are the user's).
    """
    from jitterlab.errors import InputError

    target = Path(os.path.abspath(out_dir))
    if target.exists() and not target.is_dir():
        raise InputError(f"{option}: {out_dir} exists and is not a directory")
    cwd = Path.cwd()
    if target == cwd or target in cwd.parents or target.parent == target:
        raise InputError(f"{option}: {out_dir} is the working directory or contains it; the output directory is "
                         "replaced as a whole, choose a new or empty one")
    if target.is_dir():
        try:
            foreign = _replaceable(target)
        except OSError as exc:
            raise InputError(f"{option}: cannot read {out_dir} ({exc.strerror or exc})") from None
        if foreign:
            shown = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
            raise InputError(f"{option}: {out_dir} holds files that are not a jitterlab output ({shown}); the "
                             "output directory is replaced as a whole: choose a new or empty one")
    return target


_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_fdcwd = -100
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, getattr(errno, "ENOTSUP", errno.EINVAL), errno.EPERM):
        return False  # kernel or file system without the exchange: two renames instead
    raise OSError(err, os.strerror(err), str(b))


@contextlib.contextmanager
def staged_directory(out_dir):
    """Stage a whole output directory, then let it replace `out_dir` only if the block succeeds.

    Yields a fresh folder on the same file system as `out_dir`; write every output there. On
    success the folder takes the place of `out_dir` (created if absent, replaced as a whole if
    it held an earlier output: one atomic exchange on Linux, two renames elsewhere), with the
    permissions of an ordinary directory and files. If the block raises, `out_dir` is left as it
    was. The staging folder (afterwards holding the previous output) is always removed, and
    temporaries of killed earlier runs into the same place are removed first.

    Raises
    ------
    InputError
        If `out_dir` cannot be replaced (`check_output_dir`) or its parent cannot be created.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()) / "out"
    >>> with staged_directory(d) as stage:
    ...     _ = (stage / "summary.json").write_text("1")
    >>> with staged_directory(d) as stage:
    ...     _ = (stage / "analysis.json").write_text("2")
    >>> sorted(p.name for p in d.iterdir())   # one run only: the earlier summary.json is gone
    ['analysis.json']
    """
    from jitterlab.errors import InputError

    target = check_output_dir(out_dir)
    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out: cannot create {parent} ({exc.strerror or exc})") from None
    remove_stale(parent, target.name)
    try:
        stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-{os.getpid()}-", dir=parent))
    except OSError as exc:
        raise InputError(f"--out: cannot write in {parent} ({exc.strerror or exc})") from None
    try:
        yield stage
        mask = _umask()
        for root, dirs, files in os.walk(stage):  # mkdtemp/mkstemp are private (0700/0600)
            os.chmod(root, 0o777 & ~mask)
            for f in files:
                os.chmod(os.path.join(root, f), 0o666 & ~mask)
        check_output_dir(target)  # the user may have put files in it meanwhile
        if target.is_dir() and _exchange(stage, target):
            pass  # stage now holds the previous output, removed below
        elif target.is_dir():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-{os.getpid()}-", dir=parent))
            os.replace(target, old / "previous")
            try:
                os.rename(stage, target)
            except BaseException:
                os.replace(old / "previous", target)  # put the earlier output back
                raise
            finally:
                shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(stage, target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def to_jsonable(obj):
    """Convert numpy types, tuples, mappings and non-finite floats into JSON-ready values.

    Examples
    --------
    >>> to_jsonable({"a": np.float64(1.5), "b": np.array([1, 2]), "c": float("nan")})
    {'a': 1.5, 'b': [1, 2], 'c': None}
    """
    if isinstance(obj, dict) or hasattr(obj, "items"):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    return obj


def write_json(path, obj) -> None:
    """Write `obj` as indented JSON to `path` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(to_jsonable(obj), indent=2) + "\n", encoding="utf-8")


def _marked_span(text: str, start: str, end: str) -> tuple[int, int]:
    i = text.index(start) + len(start)
    return i, text.index(end, i)


def marked_block(text: str, start: str, end: str) -> str:
    """The part of `text` between the markers `start` and `end` (ValueError if either is absent).

    Examples
    --------
    >>> marked_block("a <!-- s --> body <!-- e --> b", "<!-- s -->", "<!-- e -->")
    ' body '
    """
    i, j = _marked_span(text, start, end)
    return text[i:j]


def replace_marked_block(path, start: str, end: str, body: str) -> None:
    """Replace the part of the file `path` between the markers `start` and `end` by a newline and
    `body`, atomically (the markers and the rest of the file stay as they are)."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    i, j = _marked_span(text, start, end)
    with atomic_path(path) as tmp:
        tmp.write_text(text[:i] + "\n" + body + text[j:], encoding="utf-8")


def literal_text(fig):
    """Turn off mathtext parsing for every text artist of `fig`; returns `fig`.

    jitterlab's own labels use Unicode, never mathtext, while titles and legends carry names the
    user chose (scenario, controller, appendage, channel): an odd number of ``$`` in one of them
    would make matplotlib fail at draw time. Call this just before saving.
    """
    from matplotlib.axis import Axis, Tick
    from matplotlib.text import Text

    # Tick labels and an axis's offset text are the formatters' own mathtext (10^-5 on log axes):
    # keep them. An axis's other child is its label. The walk does not ask an axis for its
    # children: that would build its ticks for the limits of the moment (on log axes, every
    # minor tick: about a tenth of the figure's rendering time), before the draw builds them.
    def walk(artist):
        if isinstance(artist, Axis):
            artist.label.set_parse_math(False)
            return
        if isinstance(artist, Tick):
            return
        if isinstance(artist, Text):
            artist.set_parse_math(False)
        for child in artist.get_children():
            walk(child)

    walk(fig)
    return fig
