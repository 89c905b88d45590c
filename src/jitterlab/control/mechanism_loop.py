"""The closed pointing loop flying the array mechanisms themselves (drums, spreader bars).

Instead of a precomputed open-loop load history, the structure's modes and the mechanism DOFs of
`jitterlab.loads.coupled` are integrated together inside the control loop: per control period
the sensors read the attitude, the controller and the wheel assembly give the body torque
(`jitterlab.control.simulate.control_step`, `wheel_step`: minimum-norm split, whole-command
scaling at a wheel's limit, anti-windup, wheel friction), and that torque is held while
`jitterlab.loads.coupled.advance` sub-steps modes + mechanisms at the mechanism step
dt_c / n_sub (n_sub = ⌈dt_c / ``[loads] friction_step``⌉, so the step is never coarser than the
loads stage's). The mechanisms thus see the pointing loop's motion of their mounts and the loop
sees their slips as they happen. The booms' thermal end moments stay a prescribed load history
(``CoupledArrays.G``): they are quasi-static.

Attitude and torque use the full modal model (all modes, in the model's order): θ = Φ_rot q
with Φ_rot the c.g. rotation rows, the body torque entering as Φ_rotᵀ τ.

Start (the loads stage's own procedure, `jitterlab.loads.mechanisms.simulate_mechanisms`): the
mechanisms run on a rigid structure from the start of the warm-up orbits; the coupled closed
loop then starts with the flexible modes in static equilibrium (``_static_start``), the rigid
modes and the controller at rest, a pre-roll of five decay times of the least-damped flexible
mode (at most the warm-up) before the reported orbit, so the closed loop has settled by t = 0.

Offers
------
MechanismLoop           histories of one closed-loop run with the mechanisms in it
fly_mechanisms          scenario + modal model + controller -> MechanismLoop over the orbit
closed_loop_mechanisms  the compiled driver for an already built coupled system (tests, users)
loop_system             the scenario's mechanisms + structure at a whole fraction of the control period
mechanism_step          the mechanism sub-step for a control period dt_c and a largest step
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from jitterlab.control.config import ActuatorConfig, SensorConfig
from jitterlab.control.controllers import DiscreteController
from jitterlab.control.simulate import FRIC_EPS, WheelHistory, control_step, loop_arrays, measure, wheel_step
from jitterlab.errors import InputError
from jitterlab.loads.coupled import advance

__all__ = ["MechanismLoop", "fly_mechanisms", "closed_loop_mechanisms", "mechanism_step", "loop_system"]



@numba.njit(cache=True, nogil=True)
def _cl_kernel(a, s, n_sub, phi_rot, Ac, Bc, Cc, integ, im_w, im_v, im_cv, im_n, dtau, n_th, n_om, lsb_th, lsb_om, lsb_tau,
               Aw, Pw, wlim, fric, Iw, W, dt, xc, th, om, tau, ws, wt, scale,
               out_loads):  # pragma: no cover - compiled
    N = dtau.shape[0]
    n = s.q.shape[0]
    nc = Ac.shape[1]
    nw = Aw.shape[1]
    xc2 = np.zeros(nc)
    sats = np.zeros(3, dtype=np.int64)
    cmd = np.zeros(3)
    w = np.zeros(nw)
    y = np.zeros(6)
    tb = np.zeros(3)
    f_hold = np.zeros(n)
    acc_x = np.zeros(a.mass.shape[0])
    acc_f = np.zeros(a.mass.shape[0])
    inv = 1.0 / n_sub
    for k in range(N):
        measure(phi_rot, s.q, s.qd, n_th[k], n_om[k], lsb_th, lsb_om, th[k], om[k], y)
        scale[k] = control_step(Ac, Bc, Cc, integ, im_w, im_v, im_cv, im_n, xc, xc2, y, cmd, sats, Pw, wlim,
                                lsb_tau, w)
        wheel_step(Aw, w, W, fric, FRIC_EPS, Iw, dt, tb)
        for i in range(nw):
            wt[k, i] = w[i]
            ws[k, i] = W[i]
        for c in range(3):
            tau[k, c] = tb[c]
        for j in range(n):
            f_hold[j] = phi_rot[0, j] * (tb[0] + dtau[k, 0]) + phi_rot[1, j] * (tb[1] + dtau[k, 1]) \
                + phi_rot[2, j] * (tb[2] + dtau[k, 2])
        advance(a, s, n_sub, f_hold, out_loads[k], acc_x, acc_f)
        for p in range(out_loads.shape[1]):
            out_loads[k, p] *= inv


def mechanism_step(dt_control: float, max_step: float) -> tuple[int, float]:
    """(n_sub, step): the fewest equal sub-steps of the control period not longer than `max_step`.

    Examples
    --------
    >>> mechanism_step(0.025, 2e-3)
    (13, 0.0019230769230769232)
    >>> mechanism_step(0.025, 1e-3)
    (25, 0.001)
    """
    n_sub = max(1, int(math.ceil(dt_control / max_step - 1e-9)))
    return n_sub, dt_control / n_sub


@dataclasses.dataclass(frozen=True)
class MechanismLoop:
    """One closed-loop run with the mechanisms in the loop.

    Attributes
    ----------
    t : ndarray (N,) [s]
        Control-period start times (the pre-roll included; see ``report``).
    theta, omega, tau : ndarray (N, 3)
        Attitude [rad], body rate [rad/s], body torque of the wheels [N·m] at each period start
        (torque: held over the period).
    wheels : WheelHistory
    loads : ndarray (N, k) [N or N·m]
        The mechanisms' period-mean loads on ``load_dofs`` (what they did to the structure).
    load_dofs : tuple of str
    report : ndarray (N,) of bool
        The reported orbit (t ≥ the loads stage's start).
    n_sub, mechanism_step_s : int, float
    slip_events : int
        Slips of the counted mechanisms over the whole run.
    """

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    tau: np.ndarray
    wheels: WheelHistory
    loads: np.ndarray
    load_dofs: tuple
    report: np.ndarray
    n_sub: int
    mechanism_step_s: float
    slip_events: int


def closed_loop_mechanisms(arrays, state, layout, phi_rot, controller: DiscreteController, n_steps: int,
                           actuators: ActuatorConfig | None = None, sensors: SensorConfig | None = None,
                           noise=None, torque_disturbance=None, anti_windup: bool = True, xc0=None):
    """Fly `n_steps` control periods of an already built coupled system (`build_coupled`).

    The control period must be a whole number of the system's steps: n_sub = dt_c / arrays.dt.
    `state` is advanced in place. `phi_rot` (3, n) maps the system's modal coordinates to the
    body attitude. `noise` = (n_theta, n_omega), each (n_steps, 3) (None: noise-free).

    Returns
    -------
    theta, omega, tau : ndarray (n_steps, 3)
    wheels : WheelHistory
    loads : ndarray (n_steps, k)
        Period-mean mechanism loads on ``layout.load_dofs``.
    """
    dt = controller.dt
    n_sub = int(round(dt / arrays.dt))
    if n_sub < 1 or abs(n_sub * arrays.dt - dt) > 1e-9 * dt:
        raise InputError(f"mechanism step {arrays.dt:g} s: expected a whole fraction of the control period {dt:g} s")
    n_steps = int(n_steps)
    n = state.q.shape[0]
    phi_rot = np.ascontiguousarray(phi_rot, dtype=float)
    if phi_rot.shape != (3, n):
        raise InputError(f"phi_rot: expected shape (3, {n}), got {phi_rot.shape}")
    la = loop_arrays(controller, actuators, sensors, anti_windup)
    Ac, Bc, Cc, integ = la["blocks"]
    modes, act, sen, S, Aw, Pw, wlim, W = (la[k] for k in ("modes", "act", "sen", "S", "Aw", "Pw", "wlim", "W0"))
    xc = np.zeros(Ac.shape[:2]) if xc0 is None else np.array(xc0, dtype=float)
    n_th, n_om = (np.zeros((n_steps, 3)), np.zeros((n_steps, 3))) if noise is None else noise
    dtau = np.zeros((n_steps, 3)) if torque_disturbance is None else np.asarray(torque_disturbance, dtype=float)
    th, om, tau = np.zeros((n_steps, 3)), np.zeros((n_steps, 3)), np.zeros((n_steps, 3))
    nw = S.shape[0]
    ws, wt, sc = np.zeros((n_steps, nw)), np.zeros((n_steps, nw)), np.ones(n_steps)
    out_loads = np.zeros((n_steps, len(layout.load_dofs)))
    _cl_kernel(arrays, state, n_sub, phi_rot, Ac, Bc, Cc, integ, *modes,
               np.ascontiguousarray(dtau),
               np.ascontiguousarray(n_th, dtype=float), np.ascontiguousarray(n_om, dtype=float),
               float(sen.fgs_lsb), float(sen.gyro_lsb), float(act.torque_lsb), Aw, Pw, wlim,
               float(act.friction_torque), float(act.wheel_inertia), W, float(dt), xc,
               th, om, tau, ws, wt, sc, out_loads)
    wh = WheelHistory(act.wheel_names(), S, wlim, ws, wt, sc)
    return th, om, tau, wh, out_loads


def loop_system(scenario, model, dt_control: float, upstream=None):
    """The scenario's mechanisms + structure built at a whole fraction of the control period.

    Returns
    -------
    arrays, state, layout
        `jitterlab.loads.coupled.build_coupled` at the mechanism step (state at the start of
        the drive grid: mechanisms relaxed, structure at rest).
    n_sub, step : int, float [s]
        `mechanism_step` of the control period and ``[loads] friction_step``.
    (geom, thermals, cfgs) : the orbit geometry, per-wing boom thermal histories and loads problems.
    """
    from jitterlab.loads import scenario_wings
    from jitterlab.loads.mechanisms import build_wings

    geom, thermals, cfgs = scenario_wings(scenario, upstream)
    n_sub, h = mechanism_step(dt_control, next(iter(cfgs.values())).friction_step)
    a, s, lay = build_wings(geom, thermals, cfgs, model, h)
    return a, s, lay, n_sub, h, (geom, thermals, cfgs)


def fly_mechanisms(scenario, model, controller: DiscreteController, t_report, upstream=None,
                   actuators: ActuatorConfig | None = None, sensors: SensorConfig | None = None,
                   seed: int | None = None, noise_steps: int | None = None) -> MechanismLoop:
    """The closed loop with the scenario's array mechanisms in it, over the reported grid `t_report`.

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
        With a spacecraft whose wings have mechanisms (and a ``[loads]`` table).
    model : jitterlab.modal.ModalModel
        The coupled structure (the control plant's model).
    controller : DiscreteController
    t_report : array_like (N,) [s]
        The reported grid at the control period (`jitterlab.control.stage.simulation_inputs`).
    upstream : dict, optional
        ``orbit`` and ``thermal`` results already computed.
    actuators, sensors : optional
    seed : int, optional
        Sensor-noise seed (default ``sensors.seed``).
    noise_steps : int, optional
        The sensor noise is that of a reported grid this long (default `t_report`'s): a shorter
        run flies the first part of the longer one, pre-roll included.

    Returns
    -------
    MechanismLoop
    """
    from jitterlab.control.sensors import sensor_noise
    from jitterlab.loads.mechanisms import _copy_mechanisms, _static_start, coupled_pre_roll, prepare_coupled

    t_report = np.asarray(t_report, dtype=float)
    dt = controller.dt
    a, s, lay, n_sub, h, (geom, thermals, cfgs) = loop_system(scenario, model, dt, upstream)
    # the coupled pre-roll (the loads stage's own rule)
    t_c = coupled_pre_roll(model, next(iter(cfgs.values())), float(geom.period))
    n_pre = int(math.ceil(t_c / dt - 1e-9))
    t_start = float(t_report[0]) - n_pre * dt
    if t_start < a.td0 - 1e-9:
        raise InputError("mechanism loop: the reported grid starts before the mechanisms' drives")
    t_end = a.td0 + (a.U.shape[0] - 1) * a.tdh
    if t_report.size and float(t_report[-1]) + dt > t_end + 1e-9:
        raise InputError(f"control.simulation_duration: the mechanisms in the loop fly the loads stage's span "
                         f"(one orbit, to {t_end:.1f} s from orbital noon); the run reaches "
                         f"{float(t_report[-1]) + dt:.1f} s: expected at most one orbit")
    # mechanisms alone (rigid structure) up to the pre-roll, then coupled from static equilibrium
    _, s0, _, _, _ = prepare_coupled(geom, thermals, cfgs, None, t_start=t_start)
    _copy_mechanisms(s0, s)
    s.t[0] = t_start
    _static_start(a, s, model)
    n_steps = n_pre + t_report.size
    if sensors is not None:
        noise = sensor_noise(sensors, n_steps, dt, seed, n_draw=n_pre + int(noise_steps or 0))
    else:
        noise = None
    phi_rot = np.asarray(model.phi_cg, dtype=float)[3:6]
    th, om, tau, wh, loads = closed_loop_mechanisms(a, s, lay, phi_rot, controller, n_steps, actuators, sensors,
                                                    noise=noise)
    t = t_start + np.arange(n_steps) * dt
    report = np.zeros(n_steps, dtype=bool)
    report[n_pre:] = True
    return MechanismLoop(t=t, theta=th, omega=om, tau=tau, wheels=wh, loads=loads, load_dofs=tuple(lay.load_dofs),
                         report=report, n_sub=n_sub, mechanism_step_s=h, slip_events=int(s.n_events[0]))
