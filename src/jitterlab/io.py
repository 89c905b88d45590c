"""Small I/O helpers shared by the stages: atomic writes and JSON encoding.

Offers
------
atomic_path(path)     context manager yielding a temporary path beside `path`, renamed onto it
                      only if the block succeeds (nothing half-written on failure)
staged_directory(dir) context manager yielding a private staging folder beside `dir`; on success
                      every file in it is moved into `dir` (one atomic rename each), on failure
                      nothing reaches `dir`
write_json(path, obj) atomic JSON write (numpy scalars/arrays converted)
to_jsonable(obj)      numpy/NaN-safe conversion for ``json.dumps`` (NaN/inf -> None)
literal_text(fig)     make every text of a matplotlib figure literal (no mathtext), so that a
                      ``$`` in a user's scenario, controller or channel name is drawn as written
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["atomic_path", "staged_directory", "write_json", "to_jsonable", "literal_text"]


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path in the same directory; `os.replace` it onto `path` on success.

    The temporary file is removed if the block raises. Parent directories are created.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "x.txt") as tmp:
    ...     _ = tmp.write_text("hello")
    >>> (d / "x.txt").read_text()
    'hello'
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or path.suffix or ".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def staged_directory(out_dir):
    """Stage several output files, then move them all into `out_dir` only if the block succeeds.

    Yields a fresh folder on the same file system as `out_dir`; write every output there. On
    success each file is renamed into `out_dir` (created if needed) with the usual permissions;
    if the block raises, `out_dir` is left as it was. The staging folder is always removed.

    Raises
    ------
    InputError
        If `out_dir` exists and is not a directory.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()) / "out"
    >>> with staged_directory(d) as stage:
    ...     _ = (stage / "a.txt").write_text("1")
    >>> sorted(p.name for p in d.iterdir())
    ['a.txt']
    """
    from jitterlab.errors import InputError

    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out: {out_dir} exists and is not a directory")
    parent = out_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=parent))
    try:
        yield stage
        rel = sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())
        mode = 0o666 & ~_umask()  # mkdtemp/mkstemp files are private (0600); results get the usual mode
        out_dir.mkdir(parents=True, exist_ok=True)
        for r in rel:  # same file system: each move is an atomic rename
            os.chmod(stage / r, mode)
            (out_dir / r).parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / r, out_dir / r)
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


def literal_text(fig):
    """Turn off mathtext parsing for every text artist of `fig`; returns `fig`.

    jitterlab's own labels use Unicode, never mathtext, while titles and legends carry names the
    user chose (scenario, controller, appendage, channel): an odd number of ``$`` in one of them
    would make matplotlib fail at draw time. Call this just before saving.
    """
    from matplotlib.text import Text

    for t in fig.findobj(Text):
        t.set_parse_math(False)
    return fig
