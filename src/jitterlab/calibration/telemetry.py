"""Observations from telemetry: identified modes of a torque-pulse test, paired with model modes.

A modal survey on orbit is a free-decay test: a known torque pulse about each body axis (the
input channels ``torque_v1..3``), then the rates (``v1..v3``) decay freely. Each decay is
identified by `jitterlab.telemetry.modal_id.identify_decay` (ERA, per-mode windows); each
identified mode is *paired* with a mode of the structure model at the calibration's start, and
becomes two observations addressed by the model mode's label::

    modes["-V2 wing out-of-plane 1"].frequency_hz
    modes["-V2 wing out-of-plane 1"].damping_ratio

Pairing (done once, at the start values, then fixed): the candidates are the model's flexible
modes that the pulse about that axis makes visible in the rates (participation |φ_a,j|·‖φ_rot,j‖
at least `VISIBLE_FRACTION` of the largest), and the nearest of them in frequency within
`PAIR_TOLERANCE` is taken; a model mode is paired once (with the identification whose decay
shows it best).

Free drift: the record is the open-loop (controller inhibited) response, so the identified
poles are the structure's poles and compare with the structure stage's modes directly; a record
taken under closed-loop control would have to be compared with the closed-loop poles instead.

Offers
------
STRUCTURE_PARAMETERS        the per-wing structure parameters a telemetry calibration fits by default
PULSE_TORQUE_N_M, PULSE_S   the simulated test's pulse
pulse_test_record           simulate the test from a scenario's structure (telemetry columns)
observations_from_telemetry  identified modes of a record -> Observation list, paired with the model
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from jitterlab.calibration.spec import Observation, parse_summary_path
from jitterlab.errors import InputError

__all__ = ["STRUCTURE_PARAMETERS", "pulse_test_record", "observations_from_telemetry", "PULSE_TORQUE_N_M",
           "PULSE_S", "VISIBLE_FRACTION", "PAIR_TOLERANCE", "FREQUENCY_SIGMA_FLOOR", "DAMPING_SIGMA_FLOOR"]

#: Per-wing structure parameters fitted from telemetry when no ``--fit`` file is given: one
#: table of scenario keys (renamed here, and only here, when the scenario schema moves).
#: Bounds are ESTIMATES: a factor ~2 around the hand-tuned values, damping 0.2-3 % (§3.2 gives
#: 0.5-2 %).
STRUCTURE_PARAMETERS: tuple[dict, ...] = (
    {"key": "spacecraft.appendages.+V2.stiffness_factor", "bounds": [0.5, 1.5], "label": "+V2 wing boom EI factor"},
    {"key": "spacecraft.appendages.-V2.stiffness_factor", "bounds": [0.35, 1.05], "label": "-V2 wing boom EI factor"},
    {"key": "spacecraft.appendages.+V2.damping_ratio", "bounds": [0.002, 0.03], "label": "+V2 wing damping ratio"},
    {"key": "spacecraft.appendages.-V2.damping_ratio", "bounds": [0.002, 0.03], "label": "-V2 wing damping ratio"},
)

#: Simulated pulse: the wheels' 0.8 N m (hst-1990 [control.actuators] torque_limit, EST) for 2 s.
PULSE_TORQUE_N_M = 0.8
PULSE_S = 2.0
#: A model mode is a pairing candidate in a decay if its participation is at least this
#: fraction of the largest there (modes below it are invisible under gyro noise).
VISIBLE_FRACTION = 0.08
#: Largest relative frequency difference of a pair at the start values.
PAIR_TOLERANCE = 0.25
#: Floors of the observations' uncertainties (ESTIMATES of what a free decay of ~20 min with gyro
#: noise supports: 0.05 % in frequency, 5 % in damping); the identification's own order scatter
#: is used when larger.
FREQUENCY_SIGMA_FLOOR = 5e-4
DAMPING_SIGMA_FLOOR = 0.05

_AXES = ("V1", "V2", "V3")


def pulse_test_record(scenario, *, axes: Sequence[str] = _AXES, decay_s: float = 1500.0, rate_hz: float = 10.0,
                      gyro_arw: float | None = None, seed: int = 0, f_max_hz: float = 1.2) -> dict:
    """Simulate the pulse test on the structure of `scenario`: one pulse about each axis, then a
    free decay of `decay_s`.

    The response is the exact modal solution (each mode a damped oscillator driven by the
    rectangular pulse through φ_rot); the rigid-body rate the pulse leaves is included (a constant
    per decay, removed by the identification). Gyro noise: white rate noise of the angle random
    walk `gyro_arw` [rad/√s] (default the scenario's ``control.sensors.gyro_arw``) at `rate_hz`.

    Returns
    -------
    dict
        Telemetry columns: ``t`` [s], ``v1..v3`` [rad/s], ``torque_v1..v3`` [N m].
    """
    from jitterlab.structure import coupled_modal_model

    model = coupled_modal_model(scenario)
    if gyro_arw is None:
        sens = getattr(getattr(scenario, "control", None), "sensors", None)
        gyro_arw = float(getattr(sens, "gyro_arw", 1.7e-9))
    dt = 1.0 / rate_hz
    n_each = int(round((decay_s + PULSE_S) / dt))
    t = np.arange(len(axes) * n_each) * dt
    rates = np.zeros((3, t.size))
    torque = np.zeros((3, t.size))
    f = np.asarray(model.frequencies_hz)
    zeta = np.asarray(model.damping_ratio)
    rot = np.asarray(model.phi_cg)[3:]
    keep = f <= f_max_hz
    for k, ax in enumerate(axes):
        a = _AXES.index(ax)
        t0 = k * n_each * dt
        m = (t >= t0) & (t < t0 + n_each * dt)
        tau = t[m] - t0
        torque[a, m] = np.where(tau < PULSE_S, PULSE_TORQUE_N_M, 0.0)
        for j in np.flatnonzero(keep):
            g = rot[a, j] * PULSE_TORQUE_N_M      # modal force of the pulse
            if f[j] < 1e-3:                        # rigid: q'' = g during the pulse
                qd = g * np.minimum(tau, PULSE_S)
            else:
                qd = g * (_step_rate(tau, f[j], zeta[j]) - _step_rate(tau - PULSE_S, f[j], zeta[j]))
            rates[:, m] += rot[:, j:j + 1] * qd[None, :]
    rng = np.random.default_rng(seed)
    rates += gyro_arw * np.sqrt(rate_hz) * rng.standard_normal(rates.shape)
    return {"t": t, "v1": rates[0], "v2": rates[1], "v3": rates[2],
            "torque_v1": torque[0], "torque_v2": torque[1], "torque_v3": torque[2]}


def _step_rate(tau, f_hz, zeta):
    """Modal velocity of q'' + 2ζω q' + ω² q = H(τ) (unit step): e^{-ζωτ} sin(ω_d τ)/ω_d, 0 before."""
    w = 2 * np.pi * f_hz
    wd = w * np.sqrt(1 - zeta * zeta)
    out = np.exp(-zeta * w * np.maximum(tau, 0.0)) * np.sin(wd * np.maximum(tau, 0.0)) / wd
    return np.where(tau > 0, out, 0.0)


def _read(path: Path, axes):
    from jitterlab.telemetry.readers import read_frame

    df = read_frame(path)
    cols = set(df.columns)
    for ax in axes:
        for c in (f"v{ax[1]}", f"torque_v{ax[1]}"):
            if c not in cols:
                what = "rate" if c.startswith("v") else "input torque"
                raise InputError(f"{path}: the telemetry has no {c!r} column ({what} of {ax}), which the mode "
                                 f"identification of the {ax} pulse needs; columns: {', '.join(sorted(cols))}")
    if "t" not in cols:
        raise InputError(f"{path}: the telemetry has no 't' column; columns: {', '.join(sorted(cols))}")
    t = df["t"].to_numpy(float)
    return t, df


def _pulses(t, u, what):
    """(start, end) sample indices of the pulses in one torque channel."""
    on = np.abs(u) > 0.5 * np.max(np.abs(u)) if np.max(np.abs(u)) > 0 else np.zeros(u.size, bool)
    edges = np.flatnonzero(np.diff(on.astype(int)))
    starts = list(edges[::2] + 1) if on[0] == 0 else [0] + list(edges[1::2] + 1)
    ends = list(edges[1::2] + 1) if on[0] == 0 else list(edges[::2] + 1)
    if on[-1]:
        ends.append(u.size)
    if not starts:
        raise InputError(f"{what}: no torque pulse in the record")
    return list(zip(starts, ends))


def observations_from_telemetry(path, model_modes, axes: Sequence[str] = _AXES, f_max_hz: float = 1.0,
                                f_min_hz: float = 0.03) -> tuple[list[Observation], list[dict]]:
    """Identify the pulse test's decays in telemetry `path` and pair them with `model_modes`.

    Parameters
    ----------
    path : path
        Telemetry with ``t``, ``v1..v3`` [rad/s] and ``torque_v1..v3`` [N m] for `axes`.
    model_modes : jitterlab.modal.ModalModel
        The structure model at the start values (pairing; module docstring).
    axes : sequence of str
        Pulse axes to use.
    f_max_hz, f_min_hz : float
        Identification band.

    Returns
    -------
    observations : list of Observation
    identified : list of dict
        Every identified mode (axis of the pulse, frequency, damping, uncertainties, the model
        mode it was paired with or None).

    Raises
    ------
    InputError
        Missing channel (naming it), no pulse, a decay too short to identify.
    """
    from jitterlab.telemetry.modal_id import identify_decay

    path = Path(path)
    t, df = _read(path, axes)
    fs = 1.0 / float(np.median(np.diff(t)))
    f = np.asarray(model_modes.frequencies_hz)
    rot = np.asarray(model_modes.phi_cg)[3:]
    flex = np.flatnonzero((f > 1e-3) & (f <= f_max_hz))
    best: dict[int, dict] = {}
    identified = []
    for ax in axes:
        a = _AXES.index(ax)
        u = df[f"torque_v{a + 1}"].to_numpy(float)
        y_all = np.vstack([df[f"v{b + 1}"].to_numpy(float) for b in range(3)])
        for (i0, i1) in _pulses(t, u, f"{path}: torque_v{a + 1}"):
            nxt = [s for s, _ in _pulses(t, np.abs(df[[f"torque_v{b + 1}" for b in range(3)]].to_numpy()).sum(axis=1),
                                         str(path)) if s > i1]
            stop = nxt[0] if nxt else t.size
            y = y_all[:, i1:stop]
            if y.shape[1] < 16:
                raise InputError(f"{path}: the decay after the {ax} pulse at t = {t[i0]:.1f} s is too short to identify")
            try:
                ident = identify_decay(y, fs, fmin_hz=f_min_hz, fmax_hz=f_max_hz)
            except InputError as exc:
                raise InputError(f"{path}: {ax} pulse at t = {t[i0]:.1f} s: {exc}") from None
            vis = np.abs(rot[a, flex]) * np.linalg.norm(rot[:, flex], axis=0)
            cand = flex[vis >= VISIBLE_FRACTION * vis.max()] if vis.size else flex
            for md in ident:
                rec = {"axis": ax, "t_pulse_s": float(t[i0]), **md, "paired_with": None}
                identified.append(rec)
                if cand.size == 0:
                    continue
                rel = np.abs(f[cand] - md["frequency_hz"]) / f[cand]
                j = int(cand[np.argmin(rel)])
                if rel.min() > PAIR_TOLERANCE:
                    continue
                score = md.get("amplitude", 0.0)
                if j not in best or score > best[j]["amplitude"]:
                    if j in best:
                        best[j]["paired_with"] = None
                    best[j] = rec
                    rec["paired_with"] = model_modes.labels[j]
    obs: list[Observation] = []
    for j in sorted(best, key=lambda j: f[j]):
        rec = best[j]
        label = model_modes.labels[j]
        src = f"{path.name}: {rec['axis']} pulse at {rec['t_pulse_s']:.0f} s, identified {rec['frequency_hz']:.5f} Hz"
        sf = max(rec.get("frequency_std_hz", 0.0), FREQUENCY_SIGMA_FLOOR * rec["frequency_hz"])
        sz = max(rec.get("damping_std", 0.0), DAMPING_SIGMA_FLOOR * rec["damping_ratio"])
        for q, v, s in (("frequency_hz", rec["frequency_hz"], sf), ("damping_ratio", rec["damping_ratio"], sz)):
            p = parse_summary_path(f"modes[{_quote(label)}].{q}")
            obs.append(Observation(path=p, value=float(v), sigma=float(s), source=src))
    if not obs:
        raise InputError(f"{path}: no identified mode could be paired with a mode of the model")
    return obs, identified


def _quote(label: str) -> str:
    if '"' in label:
        return "'" + label + "'"
    return '"' + label + '"'
