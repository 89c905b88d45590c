"""On-disk cache of the chain's stage results, keyed by the content of what each stage reads.

A second ``jitterlab run`` of a scenario with only a controller (or only the pointing window)
changed recomputes only the stages downstream of the change. A stage's key is the SHA-256 of

- the resolved (validated, SI) scenario tables the stage reads (`STAGE_INPUTS`),
- the keys of the upstream stages whose results it reads (`STAGE_UPSTREAM`; an upstream stage
  that did not run counts as absent, which is a different key),
- the jitterlab version and a digest of the package's source code, and the numpy/scipy
  versions,

so an entry is found again only for the same inputs and the same code: a cache cannot return a
stale result. Entries are stored as JSON (summaries, attributes, the layout of a dataset) and one
uncompressed ``.npz`` of plain numeric/string arrays (read with ``allow_pickle=False``); never
pickle. A cache file is an input: an entry that does not read back exactly as written is a miss
(and is removed), never an error.

What is kept of a stage result: its ``summary``, its ``dataset`` (an `xarray.Dataset`) and, for
the structure stage, its ``model`` (`jitterlab.modal.ModalModel`): what the later stages, the
report and ``summary.json`` read. A hit returns a `CachedStage` with those attributes. The
orbit stage is cheap and its result is an object (the orbit geometry), so it always runs; its
key still enters the keys downstream.

Offers
------
STAGE_INPUTS    stage -> the scenario tables it reads (the one place to change when a table moves)
STAGE_UPSTREAM  stage -> the upstream stages whose results it reads
CACHED_STAGES   the stages whose results are stored
CACHE_DIR_ENV   environment variable that overrides the cache directory (tests, CI)
CACHE_MAX_MB_ENV  environment variable bounding the cache size [MiB] (default 4096)
default_cache_dir   ``$JITTERLAB_CACHE_DIR``, else the user cache dir (platformdirs, XDG_CACHE_HOME)
StageCache      lookups and stores in one directory; ``hits`` / ``stored`` name what it did
CachedStage     a stage result read back from the cache
stage_keys      every stage's key for a scenario
content_key     the key of any other stored product (a rendered figure) from what it shows
Uncacheable     raised (internally) for a value the formats here cannot store exactly
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
import shutil
import tempfile
import types
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["STAGE_INPUTS", "STAGE_UPSTREAM", "CACHED_STAGES", "CACHE_DIR_ENV", "CACHE_MAX_MB_ENV",
           "default_cache_dir", "StageCache", "CachedStage", "stage_keys", "content_key", "Uncacheable"]

#: Scenario tables each stage reads (attribute names of `jitterlab.config.Scenario`). When a
#: table moves (e.g. the spacecraft description into ``[spacecraft]``, the Sun direction into
#: ``[attitude]``), this map is the one place to change.
#: A table the scenario does not have (or a schema without it) enters the key as absent, so the
#: ``[spacecraft]`` and ``[attitude]`` entries are already in place for the one-spacecraft schema
#: (the spacecraft description that thermal, loads and structure read; the Sun direction of the
#: orbit geometry).
STAGE_INPUTS: dict[str, tuple[str, ...]] = {
    "orbit": ("orbit", "attitude"),
    "thermal": ("orbit", "attitude", "thermal", "spacecraft"),
    "loads": ("orbit", "attitude", "thermal", "loads", "structure", "spacecraft"),  # + the coupled model
    "structure": ("structure", "spacecraft", "attitude"),  # the arrays' normals follow the Sun
    # the model when no structure result is upstream; the mechanisms flown inside the loop
    # (their [loads] integration settings)
    "control": ("control", "structure", "spacecraft", "attitude", "loads"),
    "pointing": ("pointing",),
}

#: Upstream stages whose results each stage reads (``upstream[...]``).
STAGE_UPSTREAM: dict[str, tuple[str, ...]] = {
    "orbit": (),
    "thermal": ("orbit",),
    "loads": ("orbit", "thermal"),
    "structure": (),
    "control": ("orbit", "thermal", "loads", "structure"),  # thermal: the mechanisms' drives in the loop
    "pointing": ("control",),
}

#: Stages whose results are stored (the orbit stage is cheaper to run than to read back).
CACHED_STAGES = ("thermal", "loads", "structure", "control", "pointing")

CACHE_DIR_ENV = "JITTERLAB_CACHE_DIR"
CACHE_MAX_MB_ENV = "JITTERLAB_CACHE_MAX_MB"
_FORMAT = 1


class Uncacheable(Exception):
    """A value that the JSON/npz formats of this module cannot store (and read back) exactly."""


def default_cache_dir() -> Path:
    """``$JITTERLAB_CACHE_DIR`` if set, else ``<user cache dir>/jitterlab/stages`` (platformdirs:
    ``$XDG_CACHE_HOME`` or ``~/.cache`` on Linux)."""
    env = os.environ.get(CACHE_DIR_ENV)
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("jitterlab", appauthor=False)) / "stages"


@functools.cache
def _code_digest() -> str:
    """SHA-256 over the package's Python sources (path and bytes), with its version and the
    numpy/scipy versions: any change of the code that computes a stage changes every key."""
    from importlib import metadata

    from jitterlab._version import __version__

    h = hashlib.sha256(f"jitterlab {__version__} format {_FORMAT}".encode())
    for lib in ("numpy", "scipy"):
        try:
            h.update(f"{lib} {metadata.version(lib)}".encode())
        except metadata.PackageNotFoundError:
            h.update(f"{lib} absent".encode())
    root = Path(__file__).resolve().parent
    for p in sorted(root.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def _canonical(obj) -> Any:
    """A JSON-able, type-tagged image of a resolved scenario value, for hashing."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, (int, np.integer)) and not isinstance(obj, bool):
        return {"i": int(obj)}
    if isinstance(obj, (float, np.floating)):
        return {"f": float(obj).hex()}
    if isinstance(obj, (complex, np.complexfloating)):
        return {"c": [float(obj.real).hex(), float(obj.imag).hex()]}
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "O":
            return {"nd": obj.dtype.str, "shape": list(obj.shape), "items": [_canonical(x) for x in obj.ravel()]}
        a = np.ascontiguousarray(obj)
        return {"nd": a.dtype.str, "shape": list(a.shape), "sha256": hashlib.sha256(a.tobytes()).hexdigest()}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"dc": f"{type(obj).__module__}.{type(obj).__qualname__}",
                "fields": {f.name: _canonical(getattr(obj, f.name)) for f in dataclasses.fields(obj)}}
    if isinstance(obj, Mapping):
        if not all(isinstance(k, str) for k in obj):
            raise Uncacheable(f"mapping with non-string keys: {list(obj)[:3]}")
        return {"map": [[k, _canonical(obj[k])] for k in sorted(obj)]}
    if isinstance(obj, (list, tuple)):
        return {type(obj).__name__: [_canonical(x) for x in obj]}
    raise Uncacheable(f"cannot hash a {type(obj).__name__}")


def stage_keys(scenario, present=None) -> dict[str, str | None]:
    """Every stage's cache key for `scenario` (None where a table value cannot be hashed).

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
    present : collection of str, optional
        The upstream stages that ran (default: all); an absent one is part of the key.
    """
    from jitterlab.constants import STAGES

    keys: dict[str, str | None] = {}
    for name in STAGES:
        keys[name] = _stage_key(name, scenario, keys, present)
    return keys


def _stage_key(name, scenario, keys, present=None) -> str | None:
    ups = {}
    for u in STAGE_UPSTREAM.get(name, ()):
        if present is not None and u not in present:
            ups[u] = "absent"
        elif keys.get(u) is None:
            return None
        else:
            ups[u] = keys[u]
    try:
        tables = {t: _canonical(getattr(scenario, t, None)) for t in STAGE_INPUTS.get(name, ())}
    except Uncacheable:
        return None
    return _digest({"code": _code_digest(), "stage": name, "inputs": tables, "upstream": ups})


def _digest(doc) -> str:
    """SHA-256 of a JSON-able key document (sorted keys, no spaces)."""
    return hashlib.sha256(json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def content_key(kind: str, content) -> str | None:
    """Cache key of a product of `kind` (e.g. ``"figure"``) made from `content` alone: SHA-256
    of `content` (scenario-like values and arrays, every bit; `_canonical`) and the code digest;
    None if `content` holds a value that cannot be hashed exactly."""
    try:
        doc = {"code": _code_digest(), "kind": kind, "content": _canonical(content)}
    except Uncacheable:
        return None
    return _digest(doc)


# --- the stored formats -----------------------------------------------------------------------

def _encode(obj, arrays: dict) -> Any:
    """JSON image of a summary / attribute value; arrays go into `arrays` (npz) by reference."""
    if isinstance(obj, np.generic):  # before float: np.float64 is a float
        if obj.dtype.kind in "biuf":
            return {"np": obj.dtype.str, "v": _encode(obj.item(), arrays)}
        raise Uncacheable(f"numpy scalar of dtype {obj.dtype}")
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else {"float": repr(obj)}
    if isinstance(obj, np.ndarray):
        return {"array": _put(obj, arrays)}
    if isinstance(obj, tuple):
        return {"tuple": [_encode(x, arrays) for x in obj]}
    if isinstance(obj, list):
        return [_encode(x, arrays) for x in obj]
    if isinstance(obj, (dict, types.MappingProxyType)):
        if not all(isinstance(k, str) for k in obj):
            raise Uncacheable("mapping with non-string keys")
        enc = {"dict": {k: _encode(v, arrays) for k, v in obj.items()}}
        if isinstance(obj, types.MappingProxyType):
            enc["proxy"] = True
        return enc
    raise Uncacheable(f"cannot store a {type(obj).__name__}")


def _decode(doc, arrays) -> Any:
    if doc is None or isinstance(doc, (bool, str, int, float)):
        return doc
    if isinstance(doc, list):
        return [_decode(x, arrays) for x in doc]
    if "float" in doc:
        return float(doc["float"])
    if "np" in doc:
        return np.dtype(doc["np"]).type(_decode(doc["v"], arrays))
    if "array" in doc:
        return arrays[doc["array"]]
    if "tuple" in doc:
        return tuple(_decode(x, arrays) for x in doc["tuple"])
    if "dict" in doc:
        d = {k: _decode(v, arrays) for k, v in doc["dict"].items()}
        return types.MappingProxyType(d) if doc.get("proxy") else d
    raise ValueError(f"unknown cache entry item {sorted(doc)}")


def _put(a: np.ndarray, arrays: dict) -> str:
    if a.dtype.kind not in "biufcUSMm":
        raise Uncacheable(f"array of dtype {a.dtype}")
    name = f"a{len(arrays)}"
    arrays[name] = a
    return name


def _encode_dataset(ds, arrays: dict) -> dict:
    variables = []
    for name, var in ds.variables.items():
        if not isinstance(name, str):
            raise Uncacheable("variable with a non-string name")
        values = np.asarray(var.values)
        variables.append({"name": name, "dims": list(var.dims), "coord": name in ds.coords,
                          "data": _put(values, arrays), "attrs": _encode(dict(var.attrs), arrays)})
    return {"variables": variables, "attrs": _encode(dict(ds.attrs), arrays)}


def _decode_dataset(doc, arrays):
    import xarray as xr

    coords, data = {}, {}
    for v in doc["variables"]:
        var = xr.Variable(tuple(v["dims"]), arrays[v["data"]], attrs=_decode(v["attrs"], arrays))
        (coords if v["coord"] else data)[v["name"]] = var
    return xr.Dataset(data, coords=coords, attrs=_decode(doc["attrs"], arrays))


@dataclasses.dataclass(frozen=True, eq=False)
class CachedStage:
    """A stage result read back from the cache.

    Attributes
    ----------
    summary : dict
        The stage's ``summary`` as it was stored.
    dataset : xarray.Dataset or None
        The stage's ``dataset``, variables, coordinates, dtypes and attributes as stored.
    model : jitterlab.modal.ModalModel or None
        The structure stage's coupled modal model.
    key : str
        The entry's key.
    """

    summary: dict
    dataset: Any = None
    model: Any = None
    key: str = ""


def _encode_result(result, arrays: dict) -> dict:
    import xarray as xr

    summary = getattr(result, "summary", None)
    if not isinstance(summary, Mapping):
        raise Uncacheable("the result has no summary mapping")
    doc: dict = {"summary": _encode(summary, arrays)}
    ds = getattr(result, "dataset", None)
    if callable(ds) and not isinstance(ds, xr.Dataset):
        raise Uncacheable("dataset is a method")
    if ds is not None:
        if not isinstance(ds, xr.Dataset):
            raise Uncacheable(f"dataset is a {type(ds).__name__}")
        doc["dataset"] = _encode_dataset(ds, arrays)
    model = getattr(result, "model", None)
    if model is not None:
        from jitterlab.modal import ModalModel

        if not isinstance(model, ModalModel):
            raise Uncacheable(f"model is a {type(model).__name__}")
        doc["model"] = {f.name: _encode(getattr(model, f.name), arrays) for f in dataclasses.fields(model)}
    return doc


def _decode_result(doc, arrays, key) -> CachedStage:
    ds = _decode_dataset(doc["dataset"], arrays) if "dataset" in doc else None
    model = None
    if "model" in doc:
        from jitterlab.modal import ModalModel

        model = ModalModel(**{k: _decode(v, arrays) for k, v in doc["model"].items()})
    return CachedStage(summary=_decode(doc["summary"], arrays), dataset=ds, model=model, key=key)


class StageCache:
    """Stage results stored under `root` (default `default_cache_dir`), one folder per key.

    Parameters
    ----------
    root : path, optional
    max_mb : float, optional
        Size bound [MiB] of the whole cache (default ``$JITTERLAB_CACHE_MAX_MB`` or 4096); the
        least recently used entries are removed after a store beyond it.

    Attributes
    ----------
    hits, stored : list of str
        Stages read from / written to the cache, in order.
    figure_hits, figures_stored : int
        Rendered figures read from / written to the cache.
    """

    def __init__(self, root=None, max_mb: float | None = None):
        self.root = Path(root) if root is not None else default_cache_dir()
        if max_mb is None:
            try:
                max_mb = float(os.environ.get(CACHE_MAX_MB_ENV, "4096"))
            except ValueError:
                max_mb = 4096.0
        self.max_bytes = max(0.0, max_mb) * 2**20
        self.hits: list[str] = []
        self.stored: list[str] = []
        self.figure_hits = 0
        self.figures_stored = 0

    def _entry(self, stage: str, key: str) -> Path:
        return self.root / f"{stage}-{key}"

    def _read(self, kind: str, key: str | None, read):
        """``read(entry folder)`` of the entry `kind`-`key`, or None: absent, or damaged or foreign
        (`read` raised: the entry is removed). A hit marks the entry as recently used."""
        if key is None:
            return None
        d = self._entry(kind, key)
        try:
            out = read(d)
        except FileNotFoundError:
            return None
        except Exception:  # a damaged or foreign entry is a miss, and is removed
            shutil.rmtree(d, ignore_errors=True)
            return None
        try:
            os.utime(d)
        except OSError:
            pass
        return out

    def _write(self, kind: str, key: str | None, write) -> bool | None:
        """Write the entry `kind`-`key` whole (``write(folder)`` into a temporary folder, then one
        rename): True if written, False if nothing could be, None if it was there already."""
        if key is None:
            return False
        final = self._entry(kind, key)
        if final.exists():
            return None
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=f".{kind}-", dir=self.root))
        except OSError:
            return False
        try:
            write(tmp)
            os.replace(tmp, final)
        except OSError:
            shutil.rmtree(tmp, ignore_errors=True)
            return None if final.exists() else False
        self._evict()
        return True

    def load(self, stage: str, key: str | None, summary_only: bool = False) -> CachedStage | None:
        """The stored result of `stage` under `key`, or None (absent, unreadable or not matching).

        With `summary_only` the result has its summary alone (no dataset, no model): only the
        arrays the summary holds are read, and xarray is not imported.
        """
        if stage not in CACHED_STAGES:
            return None

        def read(d):
            meta = json.loads((d / "entry.json").read_text())
            if meta.get("key") != key or meta.get("stage") != stage or meta.get("format") != _FORMAT:
                raise ValueError("entry does not match its key")
            with np.load(d / "arrays.npz", allow_pickle=False) as z:
                if summary_only:  # the archive's members are read as the summary names them
                    return CachedStage(summary=_decode(meta["result"]["summary"], z), key=key)
                arrays = {k: z[k] for k in z.files}
            return _decode_result(meta["result"], arrays, key)

        out = self._read(stage, key, read)
        if out is not None:
            self.hits.append(stage)
        return out

    def store(self, stage: str, key: str | None, result) -> bool:
        """Store `result` of `stage` under `key`; False (nothing written) if it cannot be stored
        exactly or the directory is not writable."""
        if key is None or stage not in CACHED_STAGES:
            return False
        if self._entry(stage, key).exists():
            return True
        arrays: dict = {}
        try:
            doc = {"format": _FORMAT, "stage": stage, "key": key, "result": _encode_result(result, arrays)}
        except Uncacheable:
            return False

        def write(tmp):
            np.savez(tmp / "arrays.npz", **arrays)
            (tmp / "entry.json").write_text(json.dumps(doc, allow_nan=False))

        done = self._write(stage, key, write)
        if done:
            self.stored.append(stage)
        return done is not False

    def load_figure(self, key: str | None) -> bytes | None:
        """The PNG stored under `key` (`jitterlab.report.figures.figure_key`), or None (absent,
        or an entry that does not match its key or its checksum: removed)."""

        def read(d):
            meta = json.loads((d / "entry.json").read_text())
            png = (d / "figure.png").read_bytes()
            if (meta.get("key") != key or meta.get("format") != _FORMAT
                    or meta.get("sha256") != hashlib.sha256(png).hexdigest()):
                raise ValueError("entry does not match its key")
            return png

        png = self._read("figure", key, read)
        if png is not None:
            self.figure_hits += 1
        return png

    def store_figure(self, key: str | None, png: bytes) -> bool:
        """Store a rendered figure under `key`; False if nothing could be written."""

        def write(tmp):
            (tmp / "figure.png").write_bytes(png)
            (tmp / "entry.json").write_text(json.dumps({"format": _FORMAT, "key": key,
                                                        "sha256": hashlib.sha256(png).hexdigest()}))

        done = self._write("figure", key, write)
        if done:
            self.figures_stored += 1
        return done is not False

    def _evict(self) -> None:
        entries = []
        for d in self.root.iterdir():
            if d.is_dir() and not d.name.startswith("."):
                try:
                    size = sum(f.stat().st_size for f in d.iterdir())
                    entries.append((d.stat().st_mtime, size, d))
                except OSError:
                    continue
        total = sum(s for _, s, _ in entries)
        for _, size, d in sorted(entries):
            if total <= self.max_bytes:
                break
            shutil.rmtree(d, ignore_errors=True)
            total -= size
