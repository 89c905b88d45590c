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

Open or closed loop
-------------------
A free-drift record (controller inhibited) shows the structure's poles, which compare with the
structure stage's modes directly (``modes[...]``). A record taken with the attitude controller
active shows the closed loop's poles; they are compared with the model's closed-loop poles
(`jitterlab.calibration.closed_loop`), addressed as ``closed_loop_modes["label"].frequency_hz``
/ ``.damping_ratio``, and paired with the closed loop's poles (attitude-loop poles included, so
that an identified attitude-loop pole pairs with it and not with a structural mode; only the
structural pairs become observations). ``loop = "auto"`` decides from the record
(`loop_state`): after a pulse of impulse I about axis a the free body keeps drifting at the
rigid rate I/J_aa (J the model's effective inertia), while the closed loop brings the rate back
to zero; the record is closed loop when the mean rate about the pulse axis over the last
`DRIFT_TAIL_S` of each decay is below `DRIFT_RATIO` of I/J_aa (the median over the pulses).

Pairing also requires the damping ratios to agree within a factor `DAMPING_PAIR_FACTOR`: a
structural mode (ζ ~ 1 %) is not paired with a heavily damped pole (an attitude-loop pole,
ζ ~ 0.7, or an identification artefact) of similar frequency.

Offers
------
STRUCTURE_PARAMETERS        the per-wing structure parameters a telemetry calibration fits by default
PULSE_TORQUE_N_M, PULSE_S   the simulated test's pulse
pulse_test_record           simulate the test from a scenario's structure, free drift or in the
                            closed loop of its active controller (telemetry columns)
loop_state                  "open" or "closed": what a record shows (the rigid-drift test)
observations_from_telemetry  identified modes of a record -> Observation list, paired with the model
LOOPS                       the accepted values of ``loop``
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from jitterlab.calibration.spec import LOOPS, Observation, parse_summary_path
from jitterlab.control.sensors import rate_noise_std, scenario_gyro_arw
from jitterlab.errors import InputError

__all__ = ["STRUCTURE_PARAMETERS", "pulse_test_record", "observations_from_telemetry", "PULSE_TORQUE_N_M",
           "PULSE_S", "VISIBLE_FRACTION", "PAIR_TOLERANCE", "FREQUENCY_SIGMA_FLOOR", "DAMPING_SIGMA_FLOOR",
           "DAMPING_PAIR_FACTOR", "DRIFT_RATIO", "DRIFT_TAIL_S", "LOOPS", "loop_state"]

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
#: Largest ratio of the damping ratios of a pair (either way round).
DAMPING_PAIR_FACTOR = 4.0
#: Rigid-drift test of `loop_state`: tail of each decay averaged [s], and the fraction of the
#: free body's drift rate below which the record is taken as closed loop.
DRIFT_TAIL_S = 100.0
DRIFT_RATIO = 0.5

_AXES = ("V1", "V2", "V3")


def pulse_test_record(scenario, *, axes: Sequence[str] = _AXES, decay_s: float = 1500.0, rate_hz: float = 10.0,
                      gyro_arw: float | None = None, seed: int = 0, f_max_hz: float = 1.2,
                      loop: str = "open") -> dict:
    """Simulate the pulse test on the structure of `scenario`: one pulse about each axis, then a
    decay of `decay_s`, in free drift (``loop="open"``) or with the scenario's active attitude
    controller closing the loop (``loop="closed"``).

    Free drift: the exact modal solution (each mode a damped oscillator driven by the
    rectangular pulse through φ_rot); the rigid-body rate the pulse leaves is included (a constant
    per decay, removed by the identification). Closed loop: the chain's discrete closed loop
    (`jitterlab.calibration.closed_loop.closed_loop_system`, every plant mode) simulated at the
    control rate by `jitterlab.control.simulate.simulate_closed_loop` with the pulse as a body
    torque disturbance, sampled at `rate_hz` (which must divide the control rate). Gyro noise:
    white rate noise of the angle random walk `gyro_arw` [rad/√s] (default the scenario's
    ``control.sensors.gyro_arw``) at `rate_hz`.

    Returns
    -------
    dict
        Telemetry columns: ``t`` [s], ``v1..v3`` [rad/s], ``torque_v1..v3`` [N m] (the pulse).
    """
    from jitterlab.structure import coupled_modal_model

    if loop not in ("open", "closed"):
        raise InputError(f"loop: expected 'open' or 'closed', got {loop!r}")
    model = coupled_modal_model(scenario)
    if gyro_arw is None:
        gyro_arw = scenario_gyro_arw(scenario)
    dt = 1.0 / rate_hz
    n_each = int(round((decay_s + PULSE_S) / dt))
    if loop == "closed":
        return _closed_loop_pulse_record(scenario, model, axes, n_each, dt, rate_hz, gyro_arw, seed)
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
    rates += rate_noise_std(gyro_arw, dt) * rng.standard_normal(rates.shape)
    return {"t": t, "v1": rates[0], "v2": rates[1], "v3": rates[2],
            "torque_v1": torque[0], "torque_v2": torque[1], "torque_v3": torque[2]}


def _closed_loop_pulse_record(scenario, model, axes, n_each, dt, rate_hz, gyro_arw, seed):
    from jitterlab.calibration.closed_loop import closed_loop_system
    from jitterlab.control.simulate import simulate_closed_loop

    cl, dplant = closed_loop_system(scenario, model)
    r = int(round(dt / dplant.dt))
    if r < 1 or abs(r * dplant.dt - dt) > 1e-9 * dt:
        raise InputError(f"rate_hz: {rate_hz:g} Hz must divide the control rate {1 / dplant.dt:g} Hz")
    n = len(axes) * n_each * r
    tc = np.arange(n) * dplant.dt
    dtau = np.zeros((n, 3))
    for k, ax in enumerate(axes):
        a = _AXES.index(ax)
        tau = tc - k * n_each * dt
        dtau[:, a] = np.where((tau >= 0) & (tau < PULSE_S - 1e-9), PULSE_TORQUE_N_M, 0.0)
    ds = simulate_closed_loop(dplant, cl.controller, tc, torque_disturbance=dtau)
    rates = np.vstack([np.asarray(ds[f"rate_{a}"].values, float)[::r] for a in _AXES])
    rng = np.random.default_rng(seed)
    rates = rates + rate_noise_std(gyro_arw, dt) * rng.standard_normal(rates.shape)
    out = {"t": tc[::r], "v1": rates[0], "v2": rates[1], "v3": rates[2]}
    out.update({f"torque_v{b + 1}": dtau[::r, b].copy() for b in range(3)})
    return out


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


@dataclasses.dataclass(frozen=True)
class _Candidates:
    """What identified modes are paired with: frequencies, damping, labels, per-axis visibility,
    and which of them may become observations (structural, addressed under `prefix`)."""

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    labels: tuple
    visibility: np.ndarray       # (3, K)
    observable: np.ndarray       # (K,) bool
    prefix: str


def _open_loop_candidates(model_modes, f_max_hz):
    f = np.asarray(model_modes.frequencies_hz, float)
    rot = np.asarray(model_modes.phi_cg)[3:]
    flex = np.flatnonzero((f > 1e-3) & (f <= f_max_hz))
    vis = np.abs(rot[:, flex]) * np.linalg.norm(rot[:, flex], axis=0)[None, :]
    return _Candidates(frequency_hz=f[flex], damping_ratio=np.asarray(model_modes.damping_ratio, float)[flex],
                       labels=tuple(model_modes.labels[j] for j in flex), visibility=vis,
                       observable=np.ones(flex.size, bool), prefix="modes")


def _closed_loop_candidates(scenario, model_modes, f_max_hz):
    from jitterlab.calibration.closed_loop import loop_poles

    lp = loop_poles(scenario, model_modes, f_max_hz=max(f_max_hz, 1e-3))
    return _Candidates(frequency_hz=lp.frequency_hz, damping_ratio=lp.damping_ratio, labels=lp.labels,
                       visibility=lp.visibility, observable=(~lp.rigid) & lp.unique, prefix="closed_loop_modes")


def loop_state(t, rates, torque, inertia, axes: Sequence[str] = _AXES) -> tuple[str, float]:
    """Whether a pulse-test record was taken in free drift or with the controller active.

    Parameters
    ----------
    t : ndarray (n,) [s]
    rates : ndarray (3, n) [rad/s]
    torque : ndarray (3, n) [N m]      the pulses
    inertia : ndarray (3, 3) [kg m²]   the model's effective rigid-body inertia
    axes : sequence of str

    Returns
    -------
    ("open" | "closed", ratio)
        `ratio` is the median over the pulses of |mean rate over the last `DRIFT_TAIL_S` of the
        decay| / (impulse / J_aa): ≈ 1 in free drift, ≈ 0 in the closed loop.
    """
    from scipy.integrate import trapezoid  # (numpy's own is numpy >= 2 only)

    ratios = []
    total = np.abs(torque).sum(axis=0)
    starts = [a for a, _ in _pulses(t, total, "torque")]
    for ax in axes:
        a = _AXES.index(ax)
        for (i0, i1) in _pulses(t, torque[a], f"torque_v{a + 1}"):
            nxt = [s0 for s0 in starts if s0 > i1]
            stop = nxt[0] if nxt else t.size
            impulse = float(trapezoid(torque[a, i0:i1 + 1], t[i0:i1 + 1])) if i1 > i0 else 0.0
            drift = impulse / float(inertia[a, a])
            tail = (t >= t[stop - 1] - DRIFT_TAIL_S) & (np.arange(t.size) < stop) & (np.arange(t.size) >= i1)
            if drift == 0 or not tail.any():
                continue
            ratios.append(abs(float(np.mean(rates[a, tail]))) / abs(drift))
    if not ratios:
        raise InputError("telemetry: no pulse with a decay to tell free drift from closed loop; give loop = "
                         "'open' or 'closed'")
    r = float(np.median(ratios))
    return ("closed" if r < DRIFT_RATIO else "open"), r


def observations_from_telemetry(path, model_modes, axes: Sequence[str] = _AXES, f_max_hz: float = 1.0,
                                f_min_hz: float = 0.03, *, loop: str = "open",
                                scenario=None) -> tuple[list[Observation], list[dict], dict]:
    """Identify the pulse test's decays in telemetry `path` and pair them with the model.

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
    loop : {"open", "closed", "auto"}
        Compare with the structure's modes (free drift) or with the closed loop's poles of
        `scenario` (controller active); "auto": decide from the record (`loop_state`).
    scenario : Scenario, optional
        The scenario at the start values; needed for the closed loop.

    Returns
    -------
    observations : list of Observation
    identified : list of dict
        Every identified mode (axis of the pulse, frequency, damping, uncertainties, the model
        mode or closed-loop pole it was paired with or None).
    matching : dict
        ``loop``: the matching used ("open" or "closed"); ``drift_ratio``: the record's measure
        that decided it with "auto" (`loop_state`), else None.

    Raises
    ------
    InputError
        Missing channel (naming it), no pulse, a decay too short to identify, no pair.
    """
    from jitterlab.telemetry.modal_id import identify_decay

    if loop not in LOOPS:
        raise InputError(f"loop: expected one of {', '.join(LOOPS)}, got {loop!r}")
    path = Path(path)
    t, df = _read(path, axes)
    fs = 1.0 / float(np.median(np.diff(t)))
    torque_all = np.vstack([df[f"torque_v{b + 1}"].to_numpy(float) if f"torque_v{b + 1}" in df else np.zeros(t.size)
                            for b in range(3)])
    y_all = np.vstack([df[f"v{b + 1}"].to_numpy(float) for b in range(3)])
    drift = None
    if loop == "auto":
        from jitterlab.control.plant import effective_inertia

        loop, drift = loop_state(t, y_all, torque_all, effective_inertia(model_modes), axes)
    if loop == "closed":
        if scenario is None:
            raise InputError("closed-loop matching needs the scenario (its controller)")
        cands = _closed_loop_candidates(scenario, model_modes, max(f_max_hz, 1.2))
    else:
        cands = _open_loop_candidates(model_modes, f_max_hz)
    f = cands.frequency_hz
    z = cands.damping_ratio
    best: dict[int, dict] = {}
    identified = []
    starts = [s0 for s0, _ in _pulses(t, np.abs(torque_all).sum(axis=0), str(path))]
    for ax in axes:
        a = _AXES.index(ax)
        u = torque_all[a]
        for (i0, i1) in _pulses(t, u, f"{path}: torque_v{a + 1}"):
            nxt = [s0 for s0 in starts if s0 > i1]
            stop = nxt[0] if nxt else t.size
            y = y_all[:, i1:stop]
            if y.shape[1] < 16:
                raise InputError(f"{path}: the decay after the {ax} pulse at t = {t[i0]:.1f} s is too short to identify")
            try:
                ident = identify_decay(y, fs, fmin_hz=f_min_hz, fmax_hz=f_max_hz)
            except InputError as exc:
                raise InputError(f"{path}: {ax} pulse at t = {t[i0]:.1f} s: {exc}") from None
            vis = cands.visibility[a] if f.size else np.zeros(0)
            ref = vis[cands.observable].max() if np.any(cands.observable) else (vis.max() if vis.size else 0.0)
            cand = np.flatnonzero(vis >= VISIBLE_FRACTION * ref) if vis.size else np.zeros(0, int)
            for md in ident:
                rec = {"axis": ax, "t_pulse_s": float(t[i0]), **md, "paired_with": None}
                identified.append(rec)
                zc = z[cand]
                ok = cand[(np.maximum(zc / md["damping_ratio"], md["damping_ratio"] / zc) <= DAMPING_PAIR_FACTOR)
                          if md["damping_ratio"] > 0 else np.zeros(cand.size, bool)]
                if ok.size == 0:
                    continue
                rel = np.abs(f[ok] - md["frequency_hz"]) / f[ok]
                j = int(ok[np.argmin(rel)])
                if rel.min() > PAIR_TOLERANCE:
                    continue
                score = md.get("amplitude", 0.0)
                if j not in best or score > best[j]["amplitude"]:
                    if j in best:
                        best[j]["paired_with"] = None
                    best[j] = rec
                    rec["paired_with"] = cands.labels[j]
    obs: list[Observation] = []
    for j in sorted(best, key=lambda j: f[j]):
        if not cands.observable[j]:
            continue
        rec = best[j]
        label = cands.labels[j]
        what = "closed-loop pole" if loop == "closed" else "mode"
        src = (f"{path.name}: {rec['axis']} pulse at {rec['t_pulse_s']:.0f} s, identified {rec['frequency_hz']:.5f} Hz "
               f"({what})")
        sf = max(rec.get("frequency_std_hz", 0.0), FREQUENCY_SIGMA_FLOOR * rec["frequency_hz"])
        sz = max(rec.get("damping_std", 0.0), DAMPING_SIGMA_FLOOR * rec["damping_ratio"])
        for q, v, s_ in (("frequency_hz", rec["frequency_hz"], sf), ("damping_ratio", rec["damping_ratio"], sz)):
            p = parse_summary_path(f"{cands.prefix}[{_quote(label)}].{q}")
            obs.append(Observation(path=p, value=float(v), sigma=float(s_), source=src))
    if not obs:
        raise InputError(f"{path}: no identified mode could be paired with a mode of the model")
    return obs, identified, {"loop": loop, "drift_ratio": drift}


def _quote(label: str) -> str:
    if '"' in label:
        return "'" + label + "'"
    return '"' + label + '"'
