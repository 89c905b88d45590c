"""Simulated gyro telemetry: a chain run written in the telemetry schema of DESIGN.md.

The simulated-telemetry link closes the loop of the design: the forensics side (``analyze``,
``diagnose``) is tested on telemetry whose truth the simulation knows. The closed-loop body
rates of the control stage are sampled at the telemetry rate, optionally projected on six
skewed gyro input axes, and given white rate noise of a stated angle random walk; the `sun`
column is the visible fraction of the solar disk and `torque_v1..3` the control torques.

Offers
------
TelemetryNoise        gyro noise model (angle random walk; EST default)
sample_history        linear interpolation of a simulated history onto telemetry times
gyro_channels         body rates (n, 3) -> gyro rates (n, m) on input axes (m, 3)
telemetry_frame       arrays -> pandas DataFrame in the telemetry schema
telemetry_from_chain  ChainResult -> DataFrame (+ gyro axes), the ``simulate-telemetry`` core
write_telemetry       DataFrame -> CSV / Parquet / HDF5 / NetCDF by suffix, atomically
WRITERS               suffix -> format name

Conventions
-----------
Time ``t`` [s] starts at 0 at the first telemetry sample; the chain's time coordinate is
measured from orbital noon, and the `t0_from_noon_s` attribute of the result records the
offset. Rates are rad/s about V1, V2, V3; gyro ``g_k = a_k · ω_B``.

References
----------
- DESIGN.md, "Telemetry schema".
- IEEE Std 952-1997 (single-axis interferometric gyro model): angle random walk N gives a
  white rate noise of standard deviation ``N sqrt(f_s)`` per sample at sample rate f_s.
- hst-parameters.md §2: six gyros in three RSUs (skewed; axes not found, EST hexad), gyro noise
  not found (EST angle random walk ≈ 1e-5 deg/√h).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from jitterlab.errors import InputError

__all__ = [
    "TelemetryNoise",
    "sample_history",
    "gyro_channels",
    "telemetry_frame",
    "telemetry_from_chain",
    "write_telemetry",
    "WRITERS",
]

#: Telemetry file suffix -> format (the same suffixes `jitterlab.telemetry` reads).
WRITERS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet", ".nc": "netcdf", ".h5": "hdf5",
           ".hdf5": "hdf5"}

#: 1 deg/sqrt(h) in rad/sqrt(s).
_DEG_PER_SQRT_HOUR = math.radians(1.0) / 60.0


@dataclasses.dataclass(frozen=True)
class TelemetryNoise:
    """White gyro rate noise from an angle random walk.

    Attributes
    ----------
    arw_deg_rt_h : float [deg/√h]
        Angle random walk. Default 1e-5 deg/√h: EST, hst-parameters.md §2 ("gyro noise not
        found; EST ARW ≈ 1e-5 deg/√h class").
    """

    arw_deg_rt_h: float = 1e-5

    def __post_init__(self):
        if not (math.isfinite(self.arw_deg_rt_h) and self.arw_deg_rt_h >= 0):
            raise InputError(f"noise: angle random walk must be >= 0 deg/sqrt(h), got {self.arw_deg_rt_h!r}")

    def rate_sigma(self, rate_hz: float) -> float:
        """Per-sample rate noise standard deviation [rad/s] at sample rate `rate_hz`.

        Examples
        --------
        >>> round(TelemetryNoise(1e-5).rate_sigma(40.0) * 1e9, 3)   # nrad/s
        18.397
        """
        return self.arw_deg_rt_h * _DEG_PER_SQRT_HOUR * math.sqrt(rate_hz)


def sample_history(t_src, x_src, t_out) -> np.ndarray:
    """Linear interpolation of a simulated history onto telemetry sample times.

    The simulation runs at the control rate (or finer); a telemetry stream at the same or a
    lower rate is a sampling of it. No anti-alias filter is applied, as with a sampled gyro:
    content above the telemetry Nyquist frequency aliases (verification.md, telemetry).

    Parameters
    ----------
    t_src : ndarray (n,) [s], increasing
    x_src : ndarray (n,) or (n, k)
    t_out : ndarray (m,) [s], within [t_src[0], t_src[-1]]

    Examples
    --------
    >>> sample_history([0.0, 1.0, 2.0], [0.0, 2.0, 0.0], [0.5, 1.5])
    array([1., 1.])
    """
    t_src = np.asarray(t_src, dtype=float)
    x_src = np.asarray(x_src, dtype=float)
    t_out = np.asarray(t_out, dtype=float)
    if t_out.size and (t_out[0] < t_src[0] - 1e-9 or t_out[-1] > t_src[-1] + 1e-9):
        raise InputError(f"telemetry times {t_out[0]:g}..{t_out[-1]:g} s lie outside the simulated span "
                         f"{t_src[0]:g}..{t_src[-1]:g} s")
    if x_src.ndim == 1:
        return np.interp(t_out, t_src, x_src)
    return np.column_stack([np.interp(t_out, t_src, x_src[:, j]) for j in range(x_src.shape[1])])


def gyro_channels(rates_B, axes) -> np.ndarray:
    """Rates along gyro input axes: ``g[:, k] = rates_B @ axes[k]``.

    Parameters
    ----------
    rates_B : ndarray (n, 3) [rad/s]
    axes : ndarray (m, 3), unit vectors in V1-V2-V3

    Examples
    --------
    >>> gyro_channels(np.array([[1.0, 2.0, 3.0]]), np.eye(3)[[2, 0]])
    array([[3., 1.]])
    """
    axes = np.asarray(axes, dtype=float)
    if axes.ndim != 2 or axes.shape[1] != 3:
        raise InputError(f"gyro axes: expected an (N, 3) array of unit vectors, got shape {axes.shape}")
    return np.asarray(rates_B, dtype=float) @ axes.T


def telemetry_frame(t, rates_B, *, sun=None, torque_B=None, gyro_axes=None, keep_body_rates: bool = True,
                    noise: TelemetryNoise | None = None, rate_hz: float | None = None, seed: int = 0):
    """Arrays -> a pandas DataFrame in the telemetry schema (columns in schema order).

    Parameters
    ----------
    t : ndarray (n,) [s]
    rates_B : ndarray (n, 3) [rad/s]
        True body rates about V1, V2, V3.
    sun : ndarray (n,), optional
        Visible fraction of the solar disk, 0..1.
    torque_B : ndarray (n, 3), optional [N·m]
    gyro_axes : ndarray (m, 3), optional
        Write gyro channels ``g1..gm`` (each with its own noise) in addition to, or instead of
        (``keep_body_rates=False``), the body rates.
    noise : TelemetryNoise, optional
        Gyro noise; None: noise-free. Body-rate columns get the noise a least-squares solution
        of three orthogonal gyros would have (the same sigma per axis).
    rate_hz : float, optional
        Sample rate for the noise level (default from the median step of `t`).
    seed : int
        Seed of the noise generator (the same seed gives the same file).

    Examples
    --------
    >>> df = telemetry_frame([0.0, 1.0], np.zeros((2, 3)), sun=[1.0, 0.5])
    >>> list(df.columns)
    ['t', 'v1', 'v2', 'v3', 'sun']
    """
    import pandas as pd

    t = np.asarray(t, dtype=float)
    rates_B = np.asarray(rates_B, dtype=float)
    if rates_B.shape != (t.size, 3):
        raise InputError(f"rates_B: expected shape ({t.size}, 3), got {rates_B.shape}")
    rng = np.random.default_rng(seed)
    if rate_hz is None:
        rate_hz = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else 1.0
    sigma = noise.rate_sigma(rate_hz) if noise is not None else 0.0
    cols: dict[str, np.ndarray] = {"t": t}
    if keep_body_rates or gyro_axes is None:
        noisy = rates_B + (rng.normal(0.0, sigma, rates_B.shape) if sigma > 0 else 0.0)
        cols.update({f"v{k + 1}": noisy[:, k] for k in range(3)})
    if gyro_axes is not None:
        g = gyro_channels(rates_B, gyro_axes)
        if sigma > 0:
            g = g + rng.normal(0.0, sigma, g.shape)
        cols.update({f"g{k + 1}": g[:, k] for k in range(g.shape[1])})
    if sun is not None:
        cols["sun"] = np.clip(np.asarray(sun, dtype=float), 0.0, 1.0)
    if torque_B is not None:
        tq = np.asarray(torque_B, dtype=float)
        cols.update({f"torque_v{k + 1}": tq[:, k] for k in range(3)})
    return pd.DataFrame(cols)


_RATE_NAMES = (("rate_V1", "rate_V2", "rate_V3"), ("omega_V1", "omega_V2", "omega_V3"))
_ATT_NAMES = ("attitude_V1", "attitude_V2", "attitude_V3")
_TORQUE_NAMES = (("torque_V1", "torque_V2", "torque_V3"), ("control_torque_V1", "control_torque_V2",
                                                          "control_torque_V3"))


def _find(ds, options):
    for names in options:
        if all(n in ds for n in names):
            return np.column_stack([np.asarray(ds[n].values, dtype=float) for n in names])
    return None


def telemetry_from_chain(result, *, duration_s: float | None = None, rate_hz: float = 10.0,
                         t_start_s: float | None = None, seed: int = 0, gyros: bool = False,
                         noise: TelemetryNoise | None = TelemetryNoise()):
    """The closed-loop body rates of a chain run as telemetry.

    Parameters
    ----------
    result : jitterlab.chain.ChainResult
        Needs the control stage's dataset: time ``time`` [s from orbital noon], body rates
        ``rate_V1..3`` [rad/s] (or, failing those, ``attitude_V1..3`` [rad], differentiated),
        optional ``torque_V1..3`` [N·m]. ``sun`` is the orbit stage's visible fraction.
    duration_s : float, optional [s]
        Record length (default: the whole simulated span from `t_start_s`). Longer than the
        span is allowed when the history is one whole orbit from orbital noon: the orbit then
        repeats (periodic loads and illumination; the closed loop is in its periodic state).
    rate_hz : float [Hz]
        Telemetry sample rate (> 0, at most the simulation's own rate).
    t_start_s : float, optional [s from orbital noon]
        First sample (default: the start of the simulated history).
    seed : int
    gyros : bool
        Write six skewed gyro channels (`jitterlab.telemetry.gyros.hst_gyro_axes`, EST geometry)
        instead of body rates.
    noise : TelemetryNoise or None

    Returns
    -------
    frame : pandas.DataFrame
    axes : ndarray (6, 3) or None
        Gyro input axes when `gyros`.
    """
    ctrl = getattr(result, "control", None)
    ds = getattr(ctrl, "dataset", None)
    if ds is None:
        raise InputError("simulate-telemetry: the scenario run produced no closed-loop history "
                         f"(stages not run: {', '.join(result.missing) or 'none'})")
    t_src = np.asarray(ds["time"].values, dtype=float)
    rates = _find(ds, _RATE_NAMES)
    if rates is None:
        att = _find(ds, (_ATT_NAMES,))
        if att is None:
            raise InputError("simulate-telemetry: the control stage's history has no rate_V1..3 or attitude_V1..3")
        rates = np.gradient(att, t_src, axis=0)
    sim_rate = 1.0 / float(np.median(np.diff(t_src)))
    if not (math.isfinite(rate_hz) and 0 < rate_hz <= sim_rate * (1 + 1e-9)):
        raise InputError(f"--rate-hz: expected 0 < rate <= {sim_rate:g} Hz (the simulation's rate), got {rate_hz:g}")
    t0 = float(t_src[0]) if t_start_s is None else float(t_start_s)
    span = float(t_src[-1]) - t0
    if duration_s is None:
        duration_s = span
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"--duration-s: expected a positive duration, got {duration_s:g}")
    orb = getattr(result, "orbit", None)
    period = orb.geometry.period if orb is not None else None
    dt_src = float(np.median(np.diff(t_src)))
    # A history of one whole orbit repeats: loads and illumination are periodic, and the
    # transients of each terminator die out within the orbit (checked: the wrap jump is small).
    periodic = (period is not None and t_src[0] <= 1e-9 and t_src[-1] >= period - 1.5 * dt_src)
    if duration_s > span * (1 + 1e-9) + 1e-9 and not periodic:
        raise InputError(f"--duration-s: the simulation covers {span:g} s from {t0:g} s; got {duration_s:g} s")
    n = int(math.floor(duration_s * rate_hz + 1e-9)) + 1
    t_abs = t0 + np.arange(n) / rate_hz
    if periodic and duration_s > span * (1 + 1e-9) + 1e-9:
        t_src_p = np.append(t_src[t_src < period - 1e-9], period)
        keep = t_src < period - 1e-9
        t_eval = np.mod(t_abs, period)
        r = sample_history(t_src_p, np.vstack([rates[keep], rates[:1]]), t_eval)
        torque = _find(ds, _TORQUE_NAMES)
        tq = (sample_history(t_src_p, np.vstack([torque[keep], torque[:1]]), t_eval)
              if torque is not None else None)
    else:
        t_abs = t_abs[t_abs <= t_src[-1] + 1e-9]
        r = sample_history(t_src, rates, t_abs)
        torque = _find(ds, _TORQUE_NAMES)
        tq = sample_history(t_src, torque, t_abs) if torque is not None else None
    sun = None
    if orb is not None:
        sun = orb.geometry.visible_fraction(t_abs)
    axes = None
    if gyros:
        from jitterlab.telemetry.gyros import hst_gyro_axes

        axes = hst_gyro_axes()
    df = telemetry_frame(t_abs - t0, r, sun=sun, torque_B=tq, gyro_axes=axes, keep_body_rates=not gyros,
                         noise=noise, rate_hz=rate_hz, seed=seed)
    df.attrs.update({"t0_from_noon_s": t0, "scenario": result.scenario.name})
    return df, axes


def write_telemetry(frame, path, axes=None) -> list[Path]:
    """Write a telemetry frame by suffix (CSV, Parquet, HDF5, NetCDF), atomically.

    With `axes`, also writes ``<path>.axes.csv`` (the ``--gyro-axes`` file of ``analyze``).
    Returns the paths written.
    """
    from jitterlab.io import atomic_path

    path = Path(path)
    fmt = WRITERS.get(path.suffix.lower())
    if fmt is None:
        raise InputError(f"--out: unknown telemetry file type {path.suffix!r}; expected one of "
                         f"{', '.join(sorted(WRITERS))}")
    if path.is_dir():
        raise InputError(f"--out: {path} is a directory, expected a file name")
    written = []
    with atomic_path(path) as tmp:
        if fmt == "csv":
            frame.to_csv(tmp, index=False, float_format="%.10g")
        elif fmt == "parquet":
            frame.to_parquet(tmp, index=False)
        elif fmt == "hdf5":
            import h5py

            with h5py.File(tmp, "w") as f:
                g = f.create_group("telemetry")
                for c in frame.columns:
                    g.create_dataset(c, data=frame[c].to_numpy())
        else:
            import xarray as xr

            units = {"t": "s", "sun": "1"}
            ds = xr.Dataset({c: ("sample", frame[c].to_numpy()) for c in frame.columns if c != "t"},
                            coords={"t": ("sample", frame["t"].to_numpy())})
            for c in ds.variables:
                ds[c].attrs["units"] = units.get(c, "N m" if c.startswith("torque") else "rad/s")
            ds.attrs.update({k: str(v) for k, v in frame.attrs.items()})
            ds.to_netcdf(tmp)
    written.append(path)
    if axes is not None:
        from jitterlab.telemetry.gyros import write_gyro_axes

        axes_path = path.with_name(path.name + ".axes.csv")
        with atomic_path(axes_path) as tmp:
            write_gyro_axes(tmp, axes, comment="gyro input axes (unit vectors, V1-V2-V3), EST hexad geometry")
        written.append(axes_path)
    return written
