"""Gyro channels -> body rates by least squares over any three or more non-coplanar gyros.

Each gyro k measures the projection of the body rate on its input axis a_k (unit vector in
V1-V2-V3): g_k = a_k · ω_B (+ noise). With the gyros available at a sample (finite values),
ω_B is the least-squares solution of A ω = g, which exists when their axes span 3-D (at least
three non-coplanar axes). A failed gyro (NaN) simply drops out of that sample's fit.

Offers
------
hst_gyro_axes       HST-like skewed six-gyro set (EST geometry), (6, 3)
read_gyro_axes      axes file (N lines of V1 V2 V3 components) -> (N, 3) unit vectors
write_gyro_axes     the inverse (used to make the example file)
gyro_rates_to_body  (N, n) gyro rates + (N, 3) axes -> `GyroSolution`
GyroSolution        rates (3, n), which gyros were used, warnings
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np

from jitterlab.errors import InputError

__all__ = ["hst_gyro_axes", "read_gyro_axes", "write_gyro_axes", "gyro_rates_to_body", "GyroSolution"]


def hst_gyro_axes(half_angle_deg: float = math.degrees(math.acos(1 / math.sqrt(3)))) -> np.ndarray:
    """An HST-like skewed set of six gyro input axes (rows, unit vectors in V1-V2-V3).

    EST: HST has three Rate Sensor Units of two gyros each, 'skewed' (hst-parameters.md §2);
    the actual input-axis orientations were not found. This is the estimate given there: a
    hexad on a cone of half-angle 54.74° (the angle of a cube diagonal) about +V1, 60° apart
    in azimuth. Any three non-adjacent-coplanar subset spans 3-D.

    Examples
    --------
    >>> a = hst_gyro_axes()
    >>> a.shape, bool(np.allclose(np.linalg.norm(a, axis=1), 1.0))
    ((6, 3), True)
    """
    th = math.radians(half_angle_deg)
    az = np.radians(np.arange(6) * 60.0)
    return np.column_stack([np.full(6, math.cos(th)), math.sin(th) * np.cos(az), math.sin(th) * np.sin(az)])


def _is_number(tok: str) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False


def read_gyro_axes(path) -> np.ndarray:
    """Read a gyro-axes file: one gyro per line, ``V1 V2 V3`` components (comma or space separated).

    A header line of names is allowed, as is a leading gyro-name column (``g1, 0.577, ...``);
    ``#`` starts a comment. Rows are gyros g1..gN in order. Each vector must have unit length
    within 1 % (it is then normalised); anything else is an error naming the line.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "axes.csv"
    >>> _ = p.write_text("gyro,v1,v2,v3\\ng1,1,0,0\\ng2,0,1,0\\ng3,0,0,1\\n")
    >>> read_gyro_axes(p).tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"--gyro-axes: no such file {str(path)!r}")
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--gyro-axes {path}: cannot read the file ({exc})") from None
    rows = []
    for lineno, line in enumerate(lines, start=1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        toks = [x for x in re.split(r"[,\s;]+", text) if x]
        nums = [x for x in toks if _is_number(x)]
        if not rows and len(nums) == 0:
            continue  # header
        if len(toks) == 4 and not _is_number(toks[0]) and len(nums) == 3:
            toks = toks[1:]
        if len(toks) != 3 or len(nums) != 3:
            raise InputError(f"--gyro-axes {path}: line {lineno}: expected three numbers (V1 V2 V3 components "
                             f"of a unit input axis), got {text[:200]!r}")
        v = np.array([float(x) for x in toks])
        # components of a unit vector are within [-1, 1]: anything else is refused before the norm
        # (which would overflow for components near 1e154)
        nrm = float(np.linalg.norm(v)) if np.all(np.abs(v) <= 2.0) else float("inf")
        if not np.all(np.isfinite(v)) or abs(nrm - 1.0) > 0.01:
            raise InputError(f"--gyro-axes {path}: line {lineno}: expected a unit vector, got length {nrm:.4g}")
        rows.append(v / nrm)
    if len(rows) < 3:
        raise InputError(f"--gyro-axes {path}: expected at least 3 gyro axes, got {len(rows)}")
    axes = np.array(rows)
    s = np.linalg.svd(axes, compute_uv=False)
    if s[-1] / s[0] < 1e-6:
        raise InputError(f"--gyro-axes {path}: the axes are coplanar; body rates need three non-coplanar gyros")
    return axes


def write_gyro_axes(path, axes: np.ndarray, comment: str = "") -> None:
    """Write axes (N, 3) in the format `read_gyro_axes` reads (with a gyro-name column)."""
    lines = [f"# {c}" for c in comment.splitlines()] + ["gyro,v1,v2,v3"]
    lines += [f"g{i + 1},{a[0]:.12f},{a[1]:.12f},{a[2]:.12f}" for i, a in enumerate(np.asarray(axes))]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


@dataclasses.dataclass(frozen=True)
class GyroSolution:
    """Body rates from gyros.

    Attributes
    ----------
    rates : ndarray (3, n) [rad/s]
        ω about V1, V2, V3; NaN where fewer than three non-coplanar gyros were available.
    used : tuple of str
        Gyros that entered the fit in at least one sample.
    n_used : ndarray of int (n,)
        Number of gyros used per sample.
    patterns : dict
        Combination of gyros used (names joined by '+') -> number of samples.
    warnings : tuple of str
    """

    rates: np.ndarray
    used: tuple
    n_used: np.ndarray
    patterns: dict
    warnings: tuple


def gyro_rates_to_body(gyros, axes, names: tuple | None = None, min_rcond: float = 1e-3) -> GyroSolution:
    """Least-squares body rates from any ≥ 3 non-coplanar gyros, per sample.

    Parameters
    ----------
    gyros : ndarray (N, n) [rad/s]
        Gyro readings; NaN where a gyro failed or has no data.
    axes : ndarray (N, 3)
        Unit input axes in V1-V2-V3.
    names : tuple of str, optional
        Gyro names for messages (default g1..gN).
    min_rcond : float
        Smallest accepted ratio of singular values of the used axes (smaller: near-coplanar,
        the fit would amplify noise by more than 1/min_rcond; those samples get NaN).

    Returns
    -------
    GyroSolution

    References
    ----------
    Foster et al. (1995): gyro data "integrated and resolved into the principal spacecraft
    coordinates" (V1, V2, V3).

    Examples
    --------
    Six skewed gyros, gyro 2 failed: the other five still give the rates exactly.

    >>> a = hst_gyro_axes()
    >>> w = np.array([[1e-6], [2e-6], [-3e-6]])
    >>> g = a @ w
    >>> g[1] = np.nan
    >>> sol = gyro_rates_to_body(g, a)
    >>> bool(np.allclose(sol.rates, w)), sol.used
    (True, ('g1', 'g3', 'g4', 'g5', 'g6'))
    """
    g = np.asarray(gyros, dtype=float)
    a = np.asarray(axes, dtype=float)
    if g.ndim == 1:
        g = g[:, None]
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] != g.shape[0]:
        raise InputError(f"gyro axes: expected shape ({g.shape[0]}, 3), got {a.shape}")
    names = tuple(names) if names is not None else tuple(f"g{i + 1}" for i in range(g.shape[0]))
    n = g.shape[1]
    avail = np.isfinite(g)
    weights = 1 << np.arange(g.shape[0], dtype=np.int64)
    code = (avail.T.astype(np.int64) * weights).sum(axis=1)
    rates = np.full((3, n), np.nan)
    n_used = np.zeros(n, dtype=int)
    used = np.zeros(g.shape[0], dtype=bool)
    patterns = {}
    warnings = []
    for c in np.unique(code):
        cols = np.flatnonzero(code == c)
        m = avail[:, cols[0]]
        label = "+".join(nm for nm, ok in zip(names, m) if ok) or "none"
        if m.sum() < 3:
            warnings.append(f"gyros: {cols.size} samples with fewer than 3 gyros ({label}); body rates missing there")
            continue
        sub = a[m]
        s = np.linalg.svd(sub, compute_uv=False)
        if s[-1] / s[0] < min_rcond:
            warnings.append(f"gyros: {cols.size} samples with only coplanar gyros ({label}); body rates missing there")
            continue
        rates[:, cols] = np.linalg.pinv(sub) @ g[m][:, cols]
        n_used[cols] = int(m.sum())
        used |= m
        patterns[label] = int(cols.size)
    return GyroSolution(rates=rates, used=tuple(nm for nm, u in zip(names, used) if u), n_used=n_used,
                        patterns=patterns, warnings=tuple(warnings))
