"""Per-orbit-phase disturbance levels: one definition for flight telemetry and the model's record.

The solar-array disturbance changes over the orbit (the terminator transients, then the slower
day and night behaviour), so the level of the body rates and of the line of sight in each phase
of the orbit is an observation a calibration can fit: the record's levels against the same
quantities computed from the chain's simulated record, sampled at the record's times and
passed through the same code (`phase_levels`).

Phases (per orbit)
------------------
From the terminator events (`jitterlab.telemetry.events.terminators_from_sun`: a sunrise or a
sunset spans the penumbra, from the last sample fully on the old side to the first fully on the
new side) and a transition length T_tr (default the scenario's ``control.transition_duration``,
an ESTIMATE of the paper's 3–5 min):

=============  =====================================================================
``sun_entry``  sunrise start → sunrise end + T_tr
``early_day``  sunrise end + T_tr → midpoint of the day (between the two transitions)
``late_day``   midpoint of the day → sunset start
``sun_exit``   sunset start → sunset end + T_tr
``night``      sunset end + T_tr → next sunrise start
=============  =====================================================================

These phases tile the orbit (every sample in one). They are not the day/night segments of the
paper check (`jitterlab.pointing.orbit_segments`), whose ``late_day`` is only the quiet last
minutes before sunset and which leave gaps; here ``late_day`` is the whole second half of the day.

The terminators come from the record's ``sun`` channel when it has one, else from the
scenario's eclipse times (`jitterlab.orbit`, time 0 at orbital noon) with record time t at
orbit time t + ``t_offset_s`` (default: the record's ``t`` column is orbit time, as in a record
the chain simulates). Terminators are repeated with the orbit period (the scenario's) so that a
record that starts or ends inside a phase still gets its phases' windows, which are then clipped
to the record. The windows are fixed once, from the record, and the model's levels are taken
over the same windows.

Quantities (per phase; every window's samples pooled)
------------------------------------------------------
``rate_rms.V1..V3`` [rad/s]      rms of the body rate about each window's mean (a gyro bias is not jitter)
``rate_peak.V1..V3`` [rad/s]     largest |rate − window mean|
``los_rms_arcsec``, ``los_peak_arcsec``   the line of sight: the attitude integrated from the rates
                                 (`jitterlab.telemetry.attitude.integrate_rates`, bias and drift
                                 removed per contiguous segment), V2 and V3 about each window's
                                 mean, rms and largest of √(θ₂² + θ₃²)

The model's record: the control stage's simulated body rates ``rate_V1..3``, linearly
interpolated to the record's sample times (exact sampling when the record's rate divides the
control rate), plus white gyro rate noise of the scenario's ``control.sensors.gyro_arw`` at the
record's rate (fixed seed, so that the model is a deterministic function of the parameters),
then `phase_levels` with the record's windows and valid segments.

Uncertainty (ESTIMATES): 5 % of an rms level, 10 % of a peak (record-to-record scatter of a
phase's level between orbits and what the model's disturbance description leaves out), with a
floor of the white gyro noise's own rms at the record's rate (rate levels) or its integrated
value over 60 s (LOS levels); set per table with ``sigma_rel_rms`` / ``sigma_rel_peak``.

Offers
------
PHASES, QUANTITIES            phase names and quantity paths
phase_windows                 terminators + period -> [(phase, start, end)] clipped to a record
windows_from_sun, windows_from_orbit
phase_levels                  (t, rates, windows) -> {phase: levels}: the one definition
RecordSpec                    the record the model is sampled at (plain data, travels to workers)
levels_from_telemetry         a flight record -> (observations, RecordSpec, levels)
model_phase_levels            a chain result + RecordSpec -> {phase: levels}
chain_record                  a chain result -> telemetry columns (t, v1..v3, sun): a simulated flight record
validate_table                the ``[phase_levels]`` table of an observation file
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from jitterlab.constants import ARCSEC
from jitterlab.errors import InputError

__all__ = ["PHASES", "QUANTITIES", "phase_windows", "windows_from_sun", "windows_from_orbit", "phase_levels",
           "RecordSpec", "levels_from_telemetry", "model_phase_levels", "chain_record", "validate_table",
           "SIGMA_REL_RMS", "SIGMA_REL_PEAK", "NOISE_SEED", "MAX_RECORD_SAMPLES"]

PHASES = ("sun_entry", "early_day", "late_day", "sun_exit", "night")
_AXES = ("V1", "V2", "V3")
QUANTITIES = tuple(f"rate_rms.{a}" for a in _AXES) + tuple(f"rate_peak.{a}" for a in _AXES) + (
    "los_rms_arcsec", "los_peak_arcsec")
#: Relative uncertainties of a phase's rms and peak level (ESTIMATES, module docstring).
SIGMA_REL_RMS = 0.05
SIGMA_REL_PEAK = 0.10
#: Seed of the model record's gyro noise.
NOISE_SEED = 20260
#: Bound on the record's length (samples), checked before any work.
MAX_RECORD_SAMPLES = 20_000_000

_TABLE_KEYS = {"file", "phases", "quantities", "transition_s", "t_offset_s", "sigma_rel_rms", "sigma_rel_peak"}


# ------------------------------------------------------------------------------ windows
def phase_windows(terminators, period_s: float, t_first: float, t_last: float,
                  transition_s: float) -> list[tuple[str, float, float]]:
    """The phase windows (module docstring) over the record span [t_first, t_last].

    Parameters
    ----------
    terminators : list of jitterlab.telemetry.events.Event
        ``sunrise`` / ``sunset`` events (at least one of each, or one of either with the period).
    period_s : float
        Orbit period: the events are repeated with it to cover the record.
    t_first, t_last : float [s]
    transition_s : float [s]

    Returns
    -------
    list of (phase, start, end), sorted by start, clipped to the record, empty ones dropped.

    Examples
    --------
    >>> from jitterlab.telemetry.events import Event
    >>> ev = [Event(1000.0, 1010.0, "sunset"), Event(3000.0, 3010.0, "sunrise")]
    >>> phase_windows(ev, 6000.0, 0.0, 6000.0, 300.0)   # the day's midpoint (-845 s) is before the record
    [('late_day', 0.0, 1000.0), ('sun_exit', 1000.0, 1310.0), ('night', 1310.0, 3000.0), ('sun_entry', 3000.0, 3310.0), ('early_day', 3310.0, 5155.0), ('late_day', 5155.0, 6000.0)]
    """
    if not (period_s > 0 and math.isfinite(period_s)):
        raise InputError(f"phase windows: expected a positive orbit period, got {period_s!r}")
    rises = sorted({(e.t_start_s, e.t_end_s) for e in terminators if e.kind == "sunrise"})
    sets = sorted({(e.t_start_s, e.t_end_s) for e in terminators if e.kind == "sunset"})
    if not rises or not sets:
        raise InputError("phase windows: the record shows no sunrise or no sunset and the orbit gives none; "
                         "per-phase levels need both terminators")
    r0, s0 = rises[0], sets[0]
    k_lo = int(math.floor((t_first - max(r0[1], s0[1])) / period_s)) - 1
    k_hi = int(math.ceil((t_last - min(r0[0], s0[0])) / period_s)) + 1
    ev = []
    for k in range(k_lo, k_hi + 1):
        ev.append((r0[0] + k * period_s, r0[1] + k * period_s, "sunrise"))
        ev.append((s0[0] + k * period_s, s0[1] + k * period_s, "sunset"))
    ev.sort()
    out = []
    for (a0, a1, ka), (b0, b1, kb) in zip(ev[:-1], ev[1:]):
        if ka == kb:
            continue
        if ka == "sunrise":          # day: sun_entry, early_day, late_day
            tr_end = min(a1 + transition_s, b0)
            mid = 0.5 * (tr_end + b0)
            out += [("sun_entry", a0, tr_end), ("early_day", tr_end, mid), ("late_day", mid, b0)]
        else:                        # night: sun_exit, night
            tr_end = min(a1 + transition_s, b0)
            out += [("sun_exit", a0, tr_end), ("night", tr_end, b0)]
    clipped = []
    for p, a, b in out:
        a, b = max(a, t_first), min(b, t_last)
        if b > a:
            clipped.append((p, float(a), float(b)))
    return clipped


def windows_from_sun(t, sun, period_s: float, transition_s: float) -> list[tuple[str, float, float]]:
    """Phase windows from an illumination channel (0..1 or a 0/1 flag) on record times `t`."""
    from jitterlab.telemetry.events import terminators_from_sun

    t = np.asarray(t, float)
    return phase_windows(terminators_from_sun(t, sun), period_s, float(t[0]), float(t[-1]), transition_s)


def windows_from_orbit(t, geometry, transition_s: float) -> list[tuple[str, float, float]]:
    """Phase windows of orbit times `t` from an `jitterlab.orbit.OrbitGeometry`: its terminators
    are the eclipse's own times (sunset: penumbra start to umbra start; sunrise: umbra end to
    penumbra end; without an umbra the dimmest point, orbital midnight, divides the penumbra),
    repeated with the period."""
    from jitterlab.telemetry.events import Event

    t = np.asarray(t, float)
    e = geometry.eclipse
    T = float(geometry.period)
    if not (math.isfinite(e.penumbra_start) and math.isfinite(e.penumbra_end)):
        raise InputError("phase windows: the orbit has no eclipse (no terminator crossing); per-phase levels "
                         "need both terminators")
    mid = 0.5 * T
    u0 = e.umbra_start if math.isfinite(e.umbra_start) else mid
    u1 = e.umbra_end if math.isfinite(e.umbra_end) else mid
    ev = [Event(float(e.penumbra_start), float(u0), "sunset"), Event(float(u1), float(e.penumbra_end), "sunrise")]
    return phase_windows(ev, T, float(t[0]), float(t[-1]), transition_s)


# ------------------------------------------------------------------------------ levels
def phase_levels(t, rates, windows: Sequence[tuple[str, float, float]], segments=None) -> dict:
    """Per-phase levels of a body-rate record (module docstring): the one definition.

    Parameters
    ----------
    t : ndarray (n,) [s]
    rates : ndarray (3, n) [rad/s]
    windows : list of (phase, start, end)
    segments : list of (i0, i1), optional
        Contiguous valid samples (default: the whole record); samples outside are not used.

    Returns
    -------
    dict
        ``{phase: {"rate_rms": {V1..V3}, "rate_peak": {...}, "los_rms_arcsec", "los_peak_arcsec",
        "duration_s", "windows": [[start, end], ...]}}`` for every phase with samples.

    Examples
    --------
    A 1e-6 rad/s sinusoid about V2 during one window: its rms is 1e-6/√2.

    >>> t = np.arange(0.0, 200.0, 0.1)
    >>> r = np.zeros((3, t.size)); r[1] = 1e-6 * np.sin(2 * np.pi * 0.1 * t)
    >>> lv = phase_levels(t, r, [("night", 0.0, 200.0)])
    >>> round(lv["night"]["rate_rms"]["V2"] * 1e6, 4)
    0.7071
    """
    from jitterlab.telemetry.attitude import integrate_rates

    t = np.asarray(t, float)
    r = np.asarray(rates, float)
    if r.shape != (3, t.size):
        raise InputError(f"phase levels: expected rates of shape (3, {t.size}), got {r.shape}")
    if segments is None:
        segments = [(0, t.size)]
    valid = np.zeros(t.size, bool)
    for i0, i1 in segments:
        valid[i0:i1] = True
    att = integrate_rates(t, np.where(valid[None, :], r, np.nan), segments=list(segments))
    acc: dict[str, dict] = {}
    for phase, a, b in windows:
        sel = (t >= a) & (t < b) & valid
        if np.count_nonzero(sel) < 2:
            continue
        d = acc.setdefault(phase, {"r2": np.zeros(3), "rp": np.zeros(3), "n": 0, "l2": 0.0, "lp": 0.0,
                                   "dur": 0.0, "win": []})
        x = r[:, sel]
        x = x - x.mean(axis=1, keepdims=True)
        th = att[1:, sel]
        th = th - th.mean(axis=1, keepdims=True)
        los2 = th[0] ** 2 + th[1] ** 2
        d["r2"] += np.sum(x * x, axis=1)
        d["rp"] = np.maximum(d["rp"], np.max(np.abs(x), axis=1))
        d["l2"] += float(np.sum(los2))
        d["lp"] = max(d["lp"], float(np.sqrt(np.max(los2))))
        d["n"] += int(x.shape[1])
        d["dur"] += float(b - a)
        d["win"].append([float(a), float(b)])
    out = {}
    for phase in PHASES:
        if phase not in acc:
            continue
        d = acc[phase]
        out[phase] = {"rate_rms": {ax: float(np.sqrt(d["r2"][i] / d["n"])) for i, ax in enumerate(_AXES)},
                      "rate_peak": {ax: float(d["rp"][i]) for i, ax in enumerate(_AXES)},
                      "los_rms_arcsec": float(np.sqrt(d["l2"] / d["n"])) / ARCSEC,
                      "los_peak_arcsec": d["lp"] / ARCSEC,
                      "duration_s": d["dur"], "windows": d["win"]}
    return out


def _value(levels: Mapping, quantity: str) -> float:
    node = levels
    for part in quantity.split("."):
        node = node[part]
    return float(node)


# ------------------------------------------------------------------------------ the record
@dataclasses.dataclass(frozen=True)
class RecordSpec:
    """The record the model's levels are computed at (plain, hashable data).

    Attributes
    ----------
    t0_s : float        orbit time of the first sample [s after orbital noon]
    dt_s : float        sample spacing [s]
    n : int             samples
    windows : tuple of (phase, start, end)   in orbit time [s]
    segments : tuple of (i0, i1)             valid contiguous samples
    noise_rate : float  white gyro rate noise rms per sample [rad/s]
    """

    t0_s: float
    dt_s: float
    n: int
    windows: tuple
    segments: tuple
    noise_rate: float = 0.0

    @property
    def times(self) -> np.ndarray:
        return self.t0_s + np.arange(self.n) * self.dt_s


def _gyro_noise_rate(scenario, dt_s: float) -> float:
    from jitterlab.control.sensors import rate_noise_std, scenario_gyro_arw

    return rate_noise_std(scenario_gyro_arw(scenario), dt_s)


def _transition_s(scenario, table) -> float:
    if table.get("transition_s") is not None:
        return float(table["transition_s"])
    from jitterlab.control.config import ControlConfig

    cfg = getattr(scenario, "control", None) or ControlConfig()   # (the control stage's default)
    return float(cfg.transition_duration)


def validate_table(table, base: Path, where: str) -> dict:
    """Validate a ``[phase_levels]`` table (keys in `jitterlab.calibration.spec`); ``file``
    resolved against `base` and checked to exist."""
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: expected a table")
    bad = [k for k in table if k not in _TABLE_KEYS]
    if bad:
        raise InputError(f"{where}: unknown key {bad[0]!r}; allowed: {', '.join(sorted(_TABLE_KEYS))}")
    out = dict(table)
    if "file" not in out:  # every other key describes that record: without it the table would do nothing
        raise InputError(f"{where}: no 'file'; expected the flight record whose per-phase levels to fit "
                         "(file = \"flight.parquet\"); levels of the model's own record are [[observation]] "
                         "entries with keys phase_levels.<phase>.<quantity>")
    if not isinstance(out["file"], str):
        raise InputError(f"{where} file: expected a path")
    p = Path(out["file"])
    p = p if p.is_absolute() else base / p
    if not p.is_file():
        raise InputError(f"{where} file: {p} not found")
    out["file"] = p
    ph = out.get("phases", list(PHASES))
    if not isinstance(ph, list) or not ph or any(x not in PHASES for x in ph):
        raise InputError(f"{where} phases: expected a list of {', '.join(PHASES)}, got {ph!r}")
    out["phases"] = tuple(ph)
    q = out.get("quantities", list(QUANTITIES))
    if not isinstance(q, list) or not q or any(x not in QUANTITIES for x in q):
        raise InputError(f"{where} quantities: expected a list of {', '.join(QUANTITIES)}, got {q!r}")
    out["quantities"] = tuple(q)
    for k, lo in (("transition_s", 0.0), ("sigma_rel_rms", 0.0), ("sigma_rel_peak", 0.0)):
        if k in out:
            v = out[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not v > lo:
                raise InputError(f"{where} {k}: expected a number > {lo:g}, got {v!r}")
            out[k] = float(v)
    if "t_offset_s" in out:
        v = out["t_offset_s"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"{where} t_offset_s: expected a finite number of seconds, got {v!r}")
        out["t_offset_s"] = float(v)
    return out


def _needed_channels(quantities) -> list[str]:
    need = set()
    for q in quantities:
        if q.startswith("los"):
            need |= {"v2", "v3"}
        else:
            need.add(f"v{q[-1]}")
    return sorted(need)


def levels_from_telemetry(table: Mapping, scenario, what: str = "[phase_levels]"):
    """The per-phase levels of the flight record ``table["file"]`` as observations.

    Parameters
    ----------
    table : Mapping
        A validated ``[phase_levels]`` table (`validate_table`).
    scenario : Scenario
        Its orbit (period; the terminators when the record has no ``sun``), transition length
        and gyro noise.

    Returns
    -------
    observations : list of jitterlab.calibration.spec.Observation
        ``phase_levels.<phase>.<quantity>`` for each phase with samples and each quantity.
    spec : RecordSpec
    info : dict
        ``levels`` (all of them), ``phase_basis`` ("sun channel" or "orbit geometry"),
        ``windows``, ``sample_rate_hz``, ``file``.

    Raises
    ------
    InputError
        A channel the quantities need is missing (naming it and the quantity), no time column,
        a record of non-uniform sampling, no terminator, too many samples.
    """
    from jitterlab.calibration.spec import Observation, parse_summary_path
    from jitterlab.orbit import scenario_orbit_geometry
    from jitterlab.telemetry.readers import file_columns, read_frame, read_telemetry_and_frame

    path = Path(table["file"])
    try:
        cols = set(file_columns(path))
    except (InputError, ValueError, OSError):
        cols = set(read_frame(path).columns)
    quantities = table.get("quantities", QUANTITIES)
    for c in _needed_channels(quantities):
        if c not in cols:
            users = [q for q in quantities if c in _needed_channels([q])]
            raise InputError(f"{what}: {path}: the telemetry has no {c!r} column (body rate about V{c[1]}), which "
                             f"the per-phase level {users[0]!r} needs; columns: {', '.join(sorted(cols))}")
    tel, raw = read_telemetry_and_frame(path)  # one read: the validated record and the file's own times
    if tel.t.size > MAX_RECORD_SAMPLES:
        raise InputError(f"{what}: {path}: {tel.t.size} samples; at most {MAX_RECORD_SAMPLES} are supported")
    dt = float(tel.nominal_dt)
    if np.any(np.abs(np.diff(tel.t) - dt) > 0.01 * dt):
        raise InputError(f"{what}: {path}: the sample spacing is not uniform (gaps or jitter in 't'); per-phase "
                         "levels need a uniformly sampled record (invalid samples may be NaN)")
    t_col = tel.columns.get("t")
    t_first_raw = float(raw[t_col].iloc[0]) if t_col in raw.columns else 0.0
    t_orbit = tel.t + t_first_raw + float(table.get("t_offset_s", 0.0))
    geom = scenario_orbit_geometry(scenario)
    tr = _transition_s(scenario, table)
    if tel.sun is not None and np.any(np.isfinite(tel.sun)):
        windows = windows_from_sun(t_orbit, tel.sun, float(geom.period), tr)
        basis = "sun channel"
    else:
        windows = windows_from_orbit(t_orbit, geom, tr)
        basis = "orbit geometry"
    segs = tel.segments()
    spec = RecordSpec(t0_s=float(t_orbit[0]), dt_s=dt, n=int(tel.t.size), windows=tuple(windows),
                      segments=tuple((int(a), int(b)) for a, b in segs), noise_rate=_gyro_noise_rate(scenario, dt))
    levels = phase_levels(t_orbit, tel.rates, windows, segs)
    sr = float(table.get("sigma_rel_rms", SIGMA_REL_RMS))
    sp = float(table.get("sigma_rel_peak", SIGMA_REL_PEAK))
    floor_rate = spec.noise_rate
    floor_los = spec.noise_rate * dt * math.sqrt(60.0 / dt) / ARCSEC  # integrated white noise over 60 s
    obs = []
    for phase in table.get("phases", PHASES):
        if phase not in levels:
            continue
        lv = levels[phase]
        win = ", ".join(f"{a:.0f}-{b:.0f} s" for a, b in lv["windows"])
        for q in quantities:
            v = _value(lv, q)
            rel = sp if "peak" in q else sr
            floor = floor_los if q.startswith("los") else floor_rate
            sigma = max(rel * abs(v), floor, 1e-300)
            obs.append(Observation(path=parse_summary_path(f"phase_levels.{phase}.{q}"), value=v, sigma=sigma,
                                   source=f"{path.name}: {phase} ({win}, orbit time; phases from the {basis})"))
    if not obs:
        raise InputError(f"{what}: {path}: none of the phases {', '.join(table.get('phases', PHASES))} has samples "
                         "in the record")
    info = {"file": str(path), "phase_basis": basis, "windows": [list(w) for w in windows],
            "sample_rate_hz": 1.0 / dt, "levels": levels, "transition_s": tr}
    return obs, spec, info


def _model_rates(control_dataset, times: np.ndarray) -> np.ndarray:
    ds = control_dataset
    names = [f"rate_{a}" for a in _AXES]
    if ds is None or any(n not in ds for n in names):
        raise InputError("phase levels: the control stage produced no simulated rate_V1..V3 history "
                         "(control.simulate must be on)")
    tm = np.asarray(ds["time"].values, float)
    lo, hi = float(tm[0]), float(tm[-1])
    tol = 1e-6 * max(1.0, abs(hi))
    if times[0] < lo - tol or times[-1] > hi + tol:
        raise InputError(f"phase levels: the record spans orbit time {times[0]:.1f}-{times[-1]:.1f} s, the model's "
                         f"simulated record {lo:.1f}-{hi:.1f} s; set control.simulation_duration (or the record's "
                         "t_offset_s) so that the model covers the record")
    return np.vstack([np.interp(times, tm, np.asarray(ds[n].values, float)) for n in names])


def model_phase_levels(chain_result, scenario, spec: RecordSpec | None = None) -> dict:
    """The per-phase levels of the chain's simulated record (module docstring).

    With `spec` the record's times, windows, segments and gyro noise; without, the model's own
    record at the control rate with the windows of the scenario's orbit.
    """
    ctrl = getattr(chain_result, "control", None)
    ds = getattr(ctrl, "dataset", None)
    if spec is None:
        from jitterlab.orbit import scenario_orbit_geometry

        if ds is None or "time" not in ds:
            raise InputError("phase levels: the control stage produced no simulated history")
        tm = np.asarray(ds["time"].values, float)
        dt = float(np.median(np.diff(tm)))
        windows = windows_from_orbit(tm, scenario_orbit_geometry(scenario), _transition_s(scenario, {}))
        spec = RecordSpec(t0_s=float(tm[0]), dt_s=dt, n=int(tm.size), windows=tuple(windows),
                          segments=((0, int(tm.size)),), noise_rate=_gyro_noise_rate(scenario, dt))
    times = spec.times
    rates = _model_rates(ds, times)
    if spec.noise_rate > 0:
        rates = rates + spec.noise_rate * np.random.default_rng(NOISE_SEED).standard_normal(rates.shape)
    return phase_levels(times, rates, spec.windows, [tuple(s) for s in spec.segments])


def chain_record(chain_result, scenario, rate_hz: float | None = None, seed: int = 0, noise: bool = True) -> dict:
    """A flight-like telemetry record from a chain run: ``t`` (orbit time) [s], ``v1..v3``
    [rad/s] (the simulated body rates, sampled at `rate_hz`, default the control rate, plus the
    scenario's white gyro noise of seed `seed`) and ``sun`` (the orbit's illumination)."""
    from jitterlab.orbit import scenario_orbit_geometry

    ds = chain_result.control.dataset
    tm = np.asarray(ds["time"].values, float)
    dtc = float(np.median(np.diff(tm)))
    step = 1 if rate_hz is None else int(round(1.0 / (rate_hz * dtc)))
    if step < 1 or (rate_hz is not None and abs(step * dtc * rate_hz - 1.0) > 1e-9):
        raise InputError(f"rate_hz: {rate_hz!r} must divide the control rate {1.0 / dtc:g} Hz")
    t = tm[::step]
    rates = np.vstack([np.asarray(ds[f"rate_{a}"].values, float)[::step] for a in _AXES])
    if noise:
        rates = rates + _gyro_noise_rate(scenario, dtc * step) * np.random.default_rng(seed).standard_normal(
            rates.shape)
    sun = scenario_orbit_geometry(scenario).visible_fraction(t)
    return {"t": t, "v1": rates[0], "v2": rates[1], "v3": rates[2], "sun": np.asarray(sun, float)}
