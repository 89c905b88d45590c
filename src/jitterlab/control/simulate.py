"""Closed-loop simulation at the control rate: a fast linear path and a step-by-step nonlinear path.

Signature for the chain (and users)::

    simulate_closed_loop(plant, controller, t, loads=None, torque_disturbance=None,
                         sensors=None, actuators=None, nonlinear=False, seed=None,
                         initial="rest", n_sub=1) -> xarray.Dataset

``plant`` is a `jitterlab.control.plant.Plant` (discretised here at the controller's rate) or a
`DiscretePlant`; ``t`` [s] is uniformly spaced at the controller's period; ``loads`` is an
(N, k) array [N or N·m] of the plant's ``load_dofs`` at ``t`` (held over each sample, the exact
ZOH discretisation then applies); ``torque_disturbance`` (N, 3) [N·m] acts on the body. The
Dataset has ``time`` [s] and, per axis V1..V3, ``attitude_V*`` [rad], ``rate_V*`` [rad/s] and
``torque_V*`` [N·m] (actuator torque on the body), plus ``gyro_*`` [rad/s] for the plant's
gyros and, on the nonlinear path, ``wheel_speed`` [rad/s] and ``wheel_torque`` [N·m] on
(``time``, ``wheel``) and ``wheel_command_scale``. Its attrs say which path ran and why
(``closed_loop_path``, ``closed_loop_path_reason``, ``peak_wheel_torque_fraction``).

Linear path (``nonlinear=False``): the exact ZOH plant is diagonal in its modes (2×2 blocks),
the loads' and torque disturbance's generalised forces are formed by one matrix product per
block of time, and the loop, closed only through three torques, runs as a compiled recursion of
O(n_modes + n_controller²) per step (see `linear_response`), instead of a dense O(n_states²)
state-space step. Sensor noise enters as white attitude and
rate noise; the nonlinear elements are not applied.

Nonlinear path (``nonlinear=True``): a compiled (numba) step-by-step loop over the same
discrete plant (2×2 blocks per mode) and controller, with sensor quantisation and the reaction
wheel assembly of `ActuatorConfig` (a wheel per axis, HST's skewed four wheels, or the user's
set): the body torque command is split among the wheels by the pseudo-inverse of the spin-axis
matrix (minimum-norm wheel torques), the whole wheel command scaled down when any wheel would
exceed its own limit (the body torque keeps its direction), each wheel's command quantised, and
each wheel's speed and bearing Coulomb friction (regularised sign) integrated at the control
rate. Wheel gyroscopic torque (h × ω) is neglected: at the loop's ≤1e-5 rad/s body rates it is
below 1e-3 N·m even at 260 N·m·s. With the nonlinear elements off and the limits out of reach the
two paths agree to rounding. ``nonlinear="auto"`` (the chain's choice) runs the linear path
and keeps it only if its wheel torques stay within `LINEAR_TORQUE_MARGIN` of the limits.

Initial state (``initial``): ``"rest"`` starts plant and controller at zero, so loads already
present at t[0] (the static thermal bending of an orbit record) act as a step and ring the
lightly damped modes for minutes; ``"equilibrium"`` (the chain's choice, ``[control]
initial_state``) starts at the closed loop's fixed point under the first sample's loads,
x0 = (I − A)⁻¹ B u0 (`equilibrium_state`), on both paths.

Offers
------
simulate_closed_loop    the function above
linear_response, nonlinear_response   the two paths' kernels (modal states in, histories out)
WheelHistory            per-wheel speed, torque and saturation scale of a nonlinear run
wheel_torques, peak_wheel_torque_fraction   minimum-norm wheel split of a body-torque history
nonlinear_elements, friction_body_torque, LINEAR_TORQUE_MARGIN   the "auto" path's rule
sensor_noise            white attitude/rate noise histories from a SensorConfig
InitialState, equilibrium_state   the loop's fixed point under the first sample's loads
LimitCycle, detect_limit_cycle   sustained oscillation: amplitude, period, growth ratio

References
----------
- Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, §4.3 (ZOH), §13 (quantisation
  limit cycles).
- Foster et al. 1995: "the initial phase 1 controller ... showed undesirable limit-cycle
  behavior under some conditions".
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
import xarray as xr

from jitterlab.control.analysis import closed_loop
from jitterlab.control.config import AXES, ActuatorConfig, SensorConfig
from jitterlab.control.controllers import DiscreteController
from jitterlab.control.plant import DiscretePlant, Plant, discretize_plant
from jitterlab.control.sensors import sensor_noise
from jitterlab.errors import InputError

__all__ = ["simulate_closed_loop", "sensor_noise", "LimitCycle", "detect_limit_cycle",
           "linear_response", "nonlinear_response", "InitialState", "equilibrium_state", "WheelHistory",
           "wheel_torques", "peak_wheel_torque_fraction", "nonlinear_elements", "friction_body_torque",
           "LINEAR_TORQUE_MARGIN", "history_dataset", "integrator_modes", "measure", "control_step",
           "wheel_step", "FRIC_EPS", "loop_arrays"]

#: [rad/s] Wheel speed that regularises sign(Ω) in the wheels' Coulomb friction, F tanh(Ω/ε):
#: far below any bias speed (tens of rad/s), so the friction is F·sign(Ω) except within ±ε of 0.
FRIC_EPS = 1e-3


def _check_inputs(dplant, t, loads, torque_disturbance, dt):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InputError("t: expected a 1-D array of at least two times [s]")
    d = np.diff(t)
    if not np.allclose(d, dt, rtol=1e-6, atol=0):
        raise InputError(f"t: expected uniform spacing equal to the control period {dt:g} s, "
                         f"got steps {d.min():g}..{d.max():g} s")
    n = t.size
    k = dplant.plant.n_loads
    if loads is None:
        loads = np.zeros((n, k))
    loads = np.asarray(loads, dtype=float)
    if loads.ndim == 1 and k == 1:
        loads = loads[:, None]
    if loads.shape != (n, k):
        raise InputError(f"loads: expected shape ({n}, {k}) (time × the plant's load_dofs), got {loads.shape}")
    if torque_disturbance is None:
        torque_disturbance = np.zeros((n, 3))
    torque_disturbance = np.asarray(torque_disturbance, dtype=float)
    if torque_disturbance.shape != (n, 3):
        raise InputError(f"torque_disturbance: expected shape ({n}, 3) [N·m], got {torque_disturbance.shape}")
    if not (np.all(np.isfinite(loads)) and np.all(np.isfinite(torque_disturbance))):
        raise InputError("loads / torque_disturbance: expected finite values")
    return t, loads, torque_disturbance


@numba.njit(cache=True, fastmath=True, nogil=True)
def _lin_kernel(a00, a01, a10, a11, g0, g1, r0, r1, r2, Ac, Bc, Cc, loads, phiL, phiT, dtau, n_th, n_om, q, v,
                xc, th, om, tau):  # pragma: no cover - compiled
    # Per-mode coefficients are separate contiguous vectors so the loops over modes vectorise;
    # the loads' generalised force is formed in the step (no N × n intermediate in memory).
    N = loads.shape[0]
    n = a00.shape[0]
    k = loads.shape[1]
    gf = np.empty(n)
    nb = Ac.shape[0]
    nc = Ac.shape[1]
    xc2 = np.empty(nc)
    y = np.empty(6)
    u = np.empty(3)
    ct = np.zeros(3)
    co = np.zeros(3)
    for i in range(n):
        ct[0] += r0[i] * q[i]
        ct[1] += r1[i] * q[i]
        ct[2] += r2[i] * q[i]
        co[0] += r0[i] * v[i]
        co[1] += r1[i] * v[i]
        co[2] += r2[i] * v[i]
    for s in range(N):
        for a in range(3):
            th[s, a] = ct[a]
            om[s, a] = co[a]
            y[a] = ct[a] + n_th[s, a]
            y[3 + a] = co[a] + n_om[s, a]
        for a in range(3):
            acc = 0.0
            for b in range(nb):
                for j in range(nc):
                    acc += Cc[b, a, j] * xc[b, j]
            u[a] = acc
            tau[s, a] = acc
        for b in range(nb):
            for j in range(nc):
                acc = 0.0
                for c in range(6):
                    acc += Bc[b, j, c] * y[c]
                for l in range(nc):
                    acc += Ac[b, j, l] * xc[b, l]
                xc2[j] = acc
            for j in range(nc):
                xc[b, j] = xc2[j]
        u0 = u[0] + dtau[s, 0]
        u1 = u[1] + dtau[s, 1]
        u2 = u[2] + dtau[s, 2]
        fs = loads[s]
        nnz = 0
        for l in range(k):
            if fs[l] != 0.0:
                nnz += 1
        if 4 * nnz < k:  # few loads act at this step: add their rows
            for i in range(n):
                gf[i] = 0.0
            for l in range(k):
                f = fs[l]
                if f != 0.0:
                    row = phiL[l]
                    for i in range(n):
                        gf[i] += row[i] * f
        else:  # dense: one dot product per mode (vectorised reduction)
            for i in range(n):
                acc = 0.0
                col = phiT[i]
                for l in range(k):
                    acc += col[l] * fs[l]
                gf[i] = acc
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        o0 = 0.0
        o1 = 0.0
        o2 = 0.0
        for i in range(n):
            g = gf[i] + r0[i] * u0 + r1[i] * u1 + r2[i] * u2
            qi = q[i]
            vi = v[i]
            qn = a00[i] * qi + a01[i] * vi + g0[i] * g
            vn = a10[i] * qi + a11[i] * vi + g1[i] * g
            q[i] = qn
            v[i] = vn
            t0 += r0[i] * qn
            t1 += r1[i] * qn
            t2 += r2[i] * qn
            o0 += r0[i] * vn
            o1 += r1[i] * vn
            o2 += r2[i] * vn
        ct[0] = t0
        ct[1] = t1
        ct[2] = t2
        co[0] = o0
        co[1] = o1
        co[2] = o2


def linear_response(dplant: DiscretePlant, controller: DiscreteController, loads, dtau, n_theta, n_omega,
                    x0=None):
    """The linear closed loop, exploiting the plant's modal structure.

    The exactly discretised plant is diagonal in its modes (2×2 blocks, `DiscretePlant`), and
    the loop closes only through the three torques (the controller: independent state blocks,
    `DiscreteController.blocks`, three per-axis ones or one MIMO block).
    So one step costs O(n·k) for the loads' generalised force f = Φ_loadsᵀF (skipping loads that
    are zero at that step), O(n) for the modes and O(n_c²) for the controller, instead of the
    O((2n + n_c)² + (2n + n_c)·k) of a dense state-space step.

    Parameters
    ----------
    x0 : InitialState, optional
        Initial modal coordinates, rates and controller states (None: at rest).

    Returns
    -------
    theta, omega, tau : ndarray (N, 3)
        Attitude [rad], rate [rad/s] and actuator torque [N·m] (the controller's command).
    """
    Ac, Bc, Cc, _ = (np.ascontiguousarray(x) for x in controller.blocks())
    P = dplant.plant
    R = np.ascontiguousarray(P.phi_rot)
    N = loads.shape[0]
    n = P.n_modes
    if x0 is None:
        q, v, xc = np.zeros(n), np.zeros(n), np.zeros(Ac.shape[:2])
    else:
        q, v, xc = x0.q.copy(), x0.v.copy(), x0.xc.copy()
    Ad, gm = dplant.Ad, dplant.gamma
    coef = tuple(np.ascontiguousarray(x) for x in (Ad[:, 0, 0], Ad[:, 0, 1], Ad[:, 1, 0], Ad[:, 1, 1],
                                                    gm[:, 0], gm[:, 1], R[0], R[1], R[2]))
    th = np.empty((N, 3))
    om = np.empty((N, 3))
    tau = np.empty((N, 3))
    _lin_kernel(*coef, Ac, Bc, Cc, np.ascontiguousarray(loads, dtype=float),
                np.ascontiguousarray(P.phi_loads, dtype=float), np.ascontiguousarray(P.phi_loads.T, dtype=float),
                np.ascontiguousarray(dtau, dtype=float),
                np.ascontiguousarray(n_theta), np.ascontiguousarray(n_omega), q, v, xc, th, om, tau)
    return th, om, tau


@numba.njit(cache=True, nogil=True)
def measure(phi_rot, q, v, n_th_s, n_om_s, lsb_th, lsb_om, th_s, om_s, y):  # pragma: no cover - compiled
    """Attitude and rate (true, into `th_s`, `om_s`) and the sensors' reading `y` (6,)."""
    n = q.shape[0]
    for a in range(3):
        acc_t = 0.0
        acc_o = 0.0
        for i in range(n):
            acc_t += phi_rot[a, i] * q[i]
            acc_o += phi_rot[a, i] * v[i]
        th_s[a] = acc_t
        om_s[a] = acc_o
        mt = acc_t + n_th_s[a]
        mo = acc_o + n_om_s[a]
        if lsb_th > 0.0:  # same mid-tread rule as sensors.quantize
            mt = lsb_th * np.round(mt / lsb_th)
        if lsb_om > 0.0:
            mo = lsb_om * np.round(mo / lsb_om)
        y[a] = mt
        y[3 + a] = mo


@numba.njit(cache=True, nogil=True)
def control_step(Ac, Bc, Cc, integ, im_w, im_v, im_cv, im_n, xc, xc2, y, cmd, sats, Pw, wlim, lsb_tau,
                 w):  # pragma: no cover - compiled
    """One control period: the body torque command from the controller state, its wheel torques
    `w` (minimum-norm, scaled as a whole at a wheel's limit, quantised), the controller update
    with conditional integration (`integrator_modes`); returns the saturation scale."""
    nb = Ac.shape[0]
    nc = Ac.shape[1]
    nw = Pw.shape[0]
    # controller output (strictly proper: from the state): the body torque command
    for a in range(3):
        c = 0.0
        for b in range(nb):
            for j in range(nc):
                c += Cc[b, a, j] * xc[b, j]
        cmd[a] = c
    # minimum-norm wheel torques; if any wheel exceeds its limit, scale the whole command
    # (the body torque keeps its direction), then quantise each wheel's command
    sc = 1.0
    for i in range(nw):
        wi = Pw[i, 0] * cmd[0] + Pw[i, 1] * cmd[1] + Pw[i, 2] * cmd[2]
        w[i] = wi
        if abs(wi) * sc > wlim[i]:
            sc = wlim[i] / abs(wi)
    for i in range(nw):
        wi = w[i] * sc
        if lsb_tau > 0.0:
            wi = lsb_tau * np.round(wi / lsb_tau)
            if wi > wlim[i]:
                wi = wlim[i]
            elif wi < -wlim[i]:
                wi = -wlim[i]
        w[i] = wi
    for a in range(3):
        sats[a] = 0
        if sc < 1.0:  # every axis' torque is cut back: flag the direction it was cut in
            if cmd[a] > 0.0:
                sats[a] = 1
            elif cmd[a] < 0.0:
                sats[a] = -1
    for b in range(nb):
        for j in range(nc):
            acc = 0.0
            for cc in range(6):
                acc += Bc[b, j, cc] * y[cc]
            for l in range(nc):
                acc += Ac[b, j, l] * xc[b, l]
            xc2[j] = acc
        i0 = integ[b]
        # a block with an integrator is a per-axis PID block: block b drives axis b
        if i0 >= 0 and sats[b] != 0:
            # anti-windup by conditional integration: hold the integrator when its step
            # would drive the torque further into the limit. The integrator state
            # accumulates B[0,0]·θ and the law is τ = −J K_i ∫θ, so its torque moves with
            # −sign(B[0,0]) times its step.
            step = xc2[i0] - xc[b, i0]
            push = step * (-1.0 if Bc[b, i0, b] > 0 else 1.0)
            if push * sats[b] > 0:
                xc2[i0] = xc[b, i0]
        elif i0 < 0 and sc < 1.0:
            # any other block: hold each of its integrating modes (eigenvalue 1) whose step
            # would push the torque command further out while the wheels limit it
            for r in range(im_n[b]):
                dxi = 0.0
                for j in range(nc):
                    dxi += im_w[b, r, j] * (xc2[j] - xc[b, j])
                push = 0.0
                for a in range(3):
                    push += im_cv[b, a, r] * dxi * cmd[a]
                if push > 0.0:
                    for j in range(nc):
                        xc2[j] -= im_v[b, j, r] * dxi
        for j in range(nc):
            xc[b, j] = xc2[j]
    return sc


@numba.njit(cache=True, nogil=True)
def wheel_step(Aw, w, W, fric, fric_eps, Iw, dt, tb):  # pragma: no cover - compiled
    """Wheel speeds `W` over one period under motor torques `w` and bearing friction; the body
    torque `tb` (3,) of motors and friction."""
    tb[0] = 0.0
    tb[1] = 0.0
    tb[2] = 0.0
    for i in range(w.shape[0]):
        f = 0.0
        if fric > 0.0:
            f = fric * np.tanh(W[i] / fric_eps)
        # motor torque on the wheel is -w; bearing friction -f on the wheel, +f on the body
        W[i] += dt * (-w[i] - f) / Iw
        for a in range(3):
            tb[a] += Aw[a, i] * (w[i] + f)


@numba.njit(cache=True, nogil=True)
def _nl_kernel(Ad, gam, phi_rot, phi_loads, Ac, Bc, Cc, integ, im_w, im_v, im_cv, im_n, loads, dtau, n_th, n_om,
               lsb_th, lsb_om, lsb_tau, Aw, Pw, wlim, fric, fric_eps, Iw, wheel0, dt,
               q0, v0, xc0, n_sub):  # pragma: no cover - compiled
    # Aw (3, nw): wheel spin axes as columns; Pw (nw, 3) its pseudo-inverse; wlim (nw,) limits.
    # Ad, gam: the plant's exact ZOH over one sub-step dt / n_sub; the body torque and the loads
    # are held over the control period, so n_sub sub-steps equal one control-period step.
    N = loads.shape[0]
    n = Ad.shape[0]
    k = loads.shape[1]
    nc = Ac.shape[1]
    nw = Aw.shape[1]
    q = q0.copy()
    v = v0.copy()
    xc = xc0.copy()
    xc2 = np.zeros(nc)
    sats = np.zeros(3, dtype=np.int64)
    cmd = np.zeros(3)
    w = np.zeros(nw)
    W = wheel0.copy()
    th = np.zeros((N, 3))
    om = np.zeros((N, 3))
    tau = np.zeros((N, 3))
    ws = np.zeros((N, nw))
    wt = np.zeros((N, nw))
    scale = np.ones(N)
    y = np.zeros(6)
    tb = np.zeros(3)
    g = np.zeros(n)
    for s in range(N):
        measure(phi_rot, q, v, n_th[s], n_om[s], lsb_th, lsb_om, th[s], om[s], y)
        scale[s] = control_step(Ac, Bc, Cc, integ, im_w, im_v, im_cv, im_n, xc, xc2, y, cmd, sats, Pw, wlim,
                                lsb_tau, w)
        wheel_step(Aw, w, W, fric, fric_eps, Iw, dt, tb)
        for i in range(nw):
            wt[s, i] = w[i]
            ws[s, i] = W[i]
        for a in range(3):
            tau[s, a] = tb[a]
        for i in range(n):
            gi = 0.0
            for a in range(3):
                gi += phi_rot[a, i] * (tb[a] + dtau[s, a])
            for l in range(k):
                gi += phi_loads[l, i] * loads[s, l]
            g[i] = gi
        for _ in range(n_sub):
            for i in range(n):
                q_new = Ad[i, 0, 0] * q[i] + Ad[i, 0, 1] * v[i] + gam[i, 0] * g[i]
                v_new = Ad[i, 1, 0] * q[i] + Ad[i, 1, 1] * v[i] + gam[i, 1] * g[i]
                q[i] = q_new
                v[i] = v_new
    return th, om, tau, ws, wt, scale


@dataclasses.dataclass(frozen=True)
class WheelHistory:
    """Per-wheel histories of the nonlinear path.

    Attributes
    ----------
    names : tuple of str
        Wheel names (V1..V3 for a wheel per axis, else W1..WN).
    spin_axes : ndarray (nw, 3)
    torque_limits : ndarray (nw,) [N·m]
    speed : ndarray (N, nw) [rad/s]
        Wheel speed after each control period.
    torque : ndarray (N, nw) [N·m]
        Motor torque command of each wheel after saturation (its reaction acts on the body).
    scale : ndarray (N,)
        Saturation scale of the whole wheel command (1: no wheel at its limit).
    """

    names: tuple
    spin_axes: np.ndarray
    torque_limits: np.ndarray
    speed: np.ndarray
    torque: np.ndarray
    scale: np.ndarray

    @property
    def peak_torque_fraction(self) -> float:
        """Largest |wheel torque| / its limit over the run (1.0: a wheel reached its limit)."""
        return float(np.max(np.abs(self.torque) / self.torque_limits)) if self.torque.size else 0.0

    @property
    def saturated_fraction(self) -> float:
        """Fraction of control periods in which the wheel command was scaled down."""
        return float(np.mean(self.scale < 1.0)) if self.scale.size else 0.0


def wheel_torques(actuators: ActuatorConfig, body_torque) -> np.ndarray:
    """Minimum-norm wheel torques (N, nw) [N·m] that give `body_torque` (N, 3) [N·m]: w = A⁺τ.

    A (3 × nw) holds the spin axes as columns; A⁺ = Aᵀ(AAᵀ)⁻¹ is its pseudo-inverse, so A·w = τ
    exactly and |w| is the smallest of all wheel torques that do so. Used to judge a linear
    run against the per-wheel limits (`peak_wheel_torque_fraction`).
    """
    A = actuators.spin_axes().T
    return np.asarray(body_torque, dtype=float) @ np.linalg.pinv(A).T


def peak_wheel_torque_fraction(actuators: ActuatorConfig, body_torque) -> float:
    """max over time and wheels of |wheel torque| / the wheel's limit, for the minimum-norm split."""
    w = wheel_torques(actuators, body_torque)
    return float(np.max(np.abs(w) / actuators.wheel_torque_limits())) if w.size else 0.0


def integrator_modes(Ac, Cc, integ, tol: float = 1e-9):
    """The integrating modes (eigenvalue 1) of the controller blocks without a PID integrator.

    For block b with ``integ[b] < 0`` the right and left null spaces of A_b − I give the modes
    ξ = W x (W V = I) that a constant measurement integrates; their torque per unit is C_b V.
    While the wheels limit the command, the nonlinear kernels hold a mode whose step would push
    the command further out (Δτ · τ_cmd > 0): conditional integration of the controller's own
    integrators, whatever its realisation. A block whose eigenvalue 1 is not semisimple (a
    double integrator) gets none.

    Returns
    -------
    im_w : ndarray (nb, m, m)   left vectors (rows r < im_n[b])
    im_v : ndarray (nb, m, m)   right vectors (columns r < im_n[b])
    im_cv : ndarray (nb, 3, m)  torque per unit mode, C_b V
    im_n : ndarray (nb,) of int
    """
    nb, m = Ac.shape[0], Ac.shape[1]
    im_w, im_v, im_cv = np.zeros((nb, m, m)), np.zeros((nb, m, m)), np.zeros((nb, 3, m))
    im_n = np.zeros(nb, dtype=np.int64)
    for b in range(nb):
        if integ[b] >= 0:
            continue
        M = Ac[b] - np.eye(m)
        u, sv, vt = np.linalg.svd(M)
        scale = max(1.0, float(sv[0]) if sv.size else 1.0)
        r = int(np.sum(sv <= tol * scale))
        if r == 0:
            continue
        V = vt[m - r:].T                 # right null space: (A − I) V = 0
        W = u[:, m - r:].T               # left null space: W (A − I) = 0
        WV = W @ V
        if np.linalg.cond(WV) > 1e8:     # eigenvalue 1 not semisimple
            continue
        V = V @ np.linalg.inv(WV)
        im_w[b, :r] = W
        im_v[b, :, :r] = V
        im_cv[b, :, :r] = Cc[b] @ V
        im_n[b] = r
    return (np.ascontiguousarray(im_w), np.ascontiguousarray(im_v), np.ascontiguousarray(im_cv),
            np.ascontiguousarray(im_n))


def loop_arrays(controller: DiscreteController, actuators: ActuatorConfig | None = None,
                sensors: SensorConfig | None = None, anti_windup: bool = True) -> dict:
    """What a step-by-step loop kernel reads of the controller, the wheels and the sensors.

    Returns
    -------
    dict
        ``blocks`` (Ac, Bc, Cc, integ, contiguous), ``modes`` (`integrator_modes`, without
        `anti_windup` none held: integ −1 and no modes), ``act``/``sen`` (the defaults: ideal,
        unlimited), ``S`` (wheel spin axes), ``Aw`` = Sᵀ, ``Pw`` its pseudo-inverse (the
        minimum-norm split), ``wlim`` (per-wheel limits), ``W0`` (the wheels' bias speeds).
    """
    Ac, Bc, Cc, integ = (np.ascontiguousarray(x) for x in controller.blocks())
    modes = integrator_modes(Ac, Cc, integ)
    if not anti_windup:
        integ = np.full_like(integ, -1)
        modes = (*modes[:3], np.zeros_like(modes[3]))
    act = actuators if actuators is not None else ActuatorConfig(torque_limit=np.inf)
    sen = sensors if sensors is not None else SensorConfig(gyro_arw=0.0, fgs_noise=0.0)
    S = act.spin_axes()
    Aw = np.ascontiguousarray(S.T)
    return {"blocks": (Ac, Bc, Cc, integ), "modes": modes, "act": act, "sen": sen, "S": S, "Aw": Aw,
            "Pw": np.ascontiguousarray(np.linalg.pinv(Aw)),
            "wlim": np.ascontiguousarray(act.wheel_torque_limits(), dtype=float),
            "W0": np.full(S.shape[0], float(act.wheel_bias_speed))}


def nonlinear_response(dplant: DiscretePlant, controller: DiscreteController, loads, dtau, n_theta, n_omega,
                       actuators: ActuatorConfig | None = None, sensors: SensorConfig | None = None,
                       anti_windup: bool = True, x0=None, n_sub: int = 1, wheels: bool = False):
    """Step-by-step closed loop with the nonlinear elements (see the module docstring).

    `x0` (an `InitialState`, None: at rest) is the initial plant and controller state.

    The body torque command is shared among the wheels of ``actuators`` by the pseudo-inverse of
    their spin-axis matrix (minimum-norm wheel torques); when any wheel would exceed its own
    limit, the whole wheel command is scaled by the largest factor that keeps every wheel
    within its limit, so the body torque keeps the commanded direction (clipping the wheels one
    by one would rotate it and couple the axes' loops). Each wheel's command is then quantised
    (``torque_lsb``), and its speed and bearing Coulomb friction are integrated at the control
    rate.

    With `anti_windup`, a per-axis PID integrator is held while the wheel command is scaled
    down and its next step would push its axis' torque further into the limit (conditional
    integration; Åström & Hägglund, *Advanced PID Control*, 2006, §3.5). Controllers without an
    identified PID integrator (``kind = "lti"``, MIMO) get the same rule on their integrating
    modes (eigenvalue 1 of the block, `integrator_modes`): a mode is held while the wheels limit
    the command and its step would push the command further out.

    `n_sub` sub-steps the plant within each control period (the torque and loads held), at
    dt / n_sub; with the plant's exact discretisation it equals one period's step to rounding.

    Returns
    -------
    theta, omega, tau, wheel_speed : ndarray (N, 3), (N, 3), (N, 3), (N, nw)
        and, with `wheels`, a fifth item: the `WheelHistory`.
    """
    la = loop_arrays(controller, actuators, sensors, anti_windup)
    Ac, Bc, Cc, integ = la["blocks"]
    modes, act, sen, S, Aw, Pw, wlim = la["modes"], la["act"], la["sen"], la["S"], la["Aw"], la["Pw"], la["wlim"]
    n = dplant.plant.n_modes
    if x0 is None:
        q0, v0, xc0 = np.zeros(n), np.zeros(n), np.zeros(Ac.shape[:2])
    else:
        q0, v0, xc0 = x0.q, x0.v, x0.xc
    n_sub = int(n_sub)
    if n_sub < 1:
        raise InputError(f"n_sub: expected a positive number of sub-steps, got {n_sub}")
    sub = dplant if n_sub == 1 else discretize_plant(dplant.plant, dplant.dt / n_sub)
    th, om, tau, ws, wt, sc = _nl_kernel(
        np.ascontiguousarray(sub.Ad), np.ascontiguousarray(sub.gamma),
        np.ascontiguousarray(dplant.plant.phi_rot), np.ascontiguousarray(dplant.plant.phi_loads),
        Ac, Bc, Cc, integ, *modes,
        np.ascontiguousarray(loads, dtype=float), np.ascontiguousarray(dtau, dtype=float),
        np.ascontiguousarray(n_theta), np.ascontiguousarray(n_omega),
        float(sen.fgs_lsb), float(sen.gyro_lsb), float(act.torque_lsb), Aw, Pw, wlim,
        float(act.friction_torque), FRIC_EPS, float(act.wheel_inertia),
        la["W0"], float(dplant.dt),
        np.ascontiguousarray(q0, dtype=float), np.ascontiguousarray(v0, dtype=float),
        np.ascontiguousarray(xc0, dtype=float), n_sub)
    if wheels:
        return th, om, tau, ws, WheelHistory(act.wheel_names(), S, wlim, ws, wt, sc)
    return th, om, tau, ws


def friction_body_torque(actuators: ActuatorConfig, wheel_speed=None) -> np.ndarray:
    """Body torque (3,) [N·m] of the wheels' regularised Coulomb friction at `wheel_speed`
    (default: every wheel at ``wheel_bias_speed``), as the nonlinear kernel applies it."""
    S = actuators.spin_axes()
    W = np.full(S.shape[0], actuators.wheel_bias_speed) if wheel_speed is None else np.asarray(wheel_speed)
    return S.T @ (actuators.friction_torque * np.tanh(W / FRIC_EPS))


@dataclasses.dataclass(frozen=True)
class InitialState:
    """Initial state of the closed loop in the simulation kernels' layout.

    Attributes
    ----------
    q, v : ndarray (n,)
        Modal coordinates [m·√kg] and their rates of the plant's modes.
    xc : ndarray (nb, m)
        Controller states per block, padded as `DiscreteController.blocks`.
    """

    q: np.ndarray
    v: np.ndarray
    xc: np.ndarray


def equilibrium_state(dplant: DiscretePlant, controller: DiscreteController, loads0, dtau0=None,
                      cl=None) -> InitialState:
    """The closed loop's fixed point under constant loads and torque disturbance.

    For the discrete loop x_{k+1} = A x_k + B u (`closed_loop`), a constant input u0 is held by
    x0 = (I − A)⁻¹ B u0, exact because the loop is stable (all eigenvalues of A inside the unit
    circle, so I − A is regular even with rigid-body modes and an integrator). Started there, a
    constant load gives a constant response from t = 0 instead of the start-up transient of a
    step from rest; the flexible modes carry their static deflection, the rigid rotation and the
    integrator cancel its attitude.

    Parameters
    ----------
    dplant : DiscretePlant
    controller : DiscreteController
    loads0 : array_like (k,) [N or N·m]
        The loads of the first sample.
    dtau0 : array_like (3,), optional [N·m]
        Body torque disturbance of the first sample.
    cl : ClosedLoop, optional
        Already assembled closed loop (saves the assembly).

    Returns
    -------
    InitialState

    Examples
    --------
    >>> from jitterlab.control.config import ReferencePlantConfig, ControllerConfig
    >>> from jitterlab.control.plant import build_plant, reference_modal_model
    >>> from jitterlab.control.controllers import design_controller
    >>> p = discretize_plant(build_plant(reference_modal_model(ReferencePlantConfig())), 0.025)
    >>> k = design_controller(ControllerConfig(), "baseline", p.plant.inertia, 0.025)
    >>> x0 = equilibrium_state(p, k, np.zeros(0), [0.0, 1e-3, 0.0])
    >>> bool(np.all(x0.v == 0) or np.allclose(x0.v, 0, atol=1e-15))   # at rest at equilibrium
    True
    """
    if cl is None:
        cl = closed_loop(dplant, controller)
    A = np.asarray(cl.sys.A)
    B = np.asarray(cl.sys.B)
    k = dplant.plant.n_loads
    u0 = np.zeros(B.shape[1])
    u0[:k] = np.asarray(loads0, dtype=float).reshape(k)
    if dtau0 is not None:
        u0[k:k + 3] = np.asarray(dtau0, dtype=float).reshape(3)
    x = np.linalg.solve(np.eye(A.shape[0]) - A, B @ u0)
    n = dplant.plant.n_modes
    Ac = controller.blocks()[0]
    xc = np.zeros(Ac.shape[:2])
    off = 2 * n
    for b, s in enumerate(controller.axis_systems or (controller.sys,)):
        xc[b, :s.nstates] = x[off:off + s.nstates]
        off += s.nstates
    return InitialState(q=x[:n].copy(), v=x[n:2 * n].copy(), xc=xc)


#: The "auto" path keeps the linear run only when its peak minimum-norm wheel torque stays at or
#: below this fraction of every wheel's limit. Below 1 no wheel saturates and, with no other
#: nonlinear element on, the nonlinear path gives the same history to rounding; the 5 % margin
#: sends a run that grazes a limit to the path that enforces it, at the cost of one more run.
LINEAR_TORQUE_MARGIN = 0.95


def nonlinear_elements(actuators: ActuatorConfig | None, sensors: SensorConfig | None) -> list[str]:
    """The nonlinear elements switched on (names of the keys), beyond the wheels' torque limits."""
    out = []
    if actuators is not None:
        out += [k for k in ("friction_torque", "torque_lsb") if getattr(actuators, k) > 0]
    if sensors is not None:
        out += [k for k in ("fgs_lsb", "gyro_lsb") if getattr(sensors, k) > 0]
    return out


def simulate_closed_loop(plant, controller: DiscreteController, t, loads=None, torque_disturbance=None,
                         sensors: SensorConfig | None = None, actuators: ActuatorConfig | None = None,
                         nonlinear: bool | str = False, seed: int | None = None,
                         initial: str = "rest", n_sub: int = 1, noise_steps: int | None = None) -> xr.Dataset:
    """Simulate the closed pointing loop at the control rate (see the module docstring).

    Parameters
    ----------
    plant : Plant or DiscretePlant
    controller : DiscreteController
    t : array_like (N,) [s]
        Uniform, spaced by the controller's period.
    loads : array_like (N, k), optional [N or N·m]
    torque_disturbance : array_like (N, 3), optional [N·m]
    sensors : SensorConfig, optional
        Noise (both paths) and quantisation (nonlinear path); None: ideal sensors.
    actuators : ActuatorConfig, optional
        Saturation, quantisation, friction (nonlinear path only); None: ideal.
    nonlinear : bool or "auto"
        True: the step-by-step path with the nonlinear elements. False: the linear path.
        ``"auto"`` (the chain's choice): the nonlinear path whenever the actuators or sensors
        have a nonlinear element switched on (friction, quantisation); otherwise the linear
        path first, kept only if its minimum-norm wheel torques stay below
        `LINEAR_TORQUE_MARGIN` of every wheel's limit (then no wheel saturates and the two
        paths agree to rounding), else the run is repeated on the nonlinear path. The Dataset's
        attrs ``closed_loop_path``, ``closed_loop_path_reason`` and
        ``peak_wheel_torque_fraction`` say which and why.
    seed : int, optional
        Noise seed (default ``sensors.seed``).
    initial : {"rest", "equilibrium"}
        Initial state. ``"rest"``: plant and controller at zero, so loads already present at
        t[0] act as a step (a start-up transient). ``"equilibrium"``: the closed loop's fixed
        point under the loads and torque disturbance of the first sample (`equilibrium_state`;
        on the nonlinear path the wheel friction at the initial wheel speed is included in the
        torque), so a constant load gives a flat response from t[0] and a slowly varying one
        starts on its quasi-static response. The chain uses ``"equilibrium"``.
    n_sub : int
        Nonlinear path: plant sub-steps per control period (see `nonlinear_response`).
    noise_steps : int, optional
        The sensor noise is that of a record this long (`jitterlab.control.sensors.sensor_noise`'s
        ``n_draw``): a shorter run flies the first part of the longer one.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        Bad shapes or time grid, or a controller that does not stabilise the plant.

    Examples
    --------
    >>> from jitterlab.control.config import ReferencePlantConfig, ControllerConfig
    >>> from jitterlab.control.plant import build_plant, reference_modal_model
    >>> from jitterlab.control.controllers import design_controller
    >>> p = build_plant(reference_modal_model(ReferencePlantConfig()))
    >>> k = design_controller(ControllerConfig(), "baseline", p.inertia, 0.025)
    >>> t = np.arange(4000) * 0.025
    >>> d = np.zeros((t.size, 3)); d[:, 1] = 1e-3          # 1 mN·m step about V2
    >>> ds = simulate_closed_loop(p, k, t, torque_disturbance=d)
    >>> bool(abs(ds.attitude_V2.values[-1]) < 1e-3 * abs(ds.attitude_V2).max())  # integral action
    True
    """
    dt = controller.dt
    if isinstance(plant, Plant):
        dplant = discretize_plant(plant, dt)
    elif isinstance(plant, DiscretePlant):
        dplant = plant
        if abs(dplant.dt - dt) > 1e-12 * dt:
            raise InputError(f"plant: discretised at {dplant.dt} s, the controller runs at {dt} s")
    else:
        raise InputError(f"plant: expected a Plant or DiscretePlant, got {type(plant).__name__}")
    t, loads, dtau = _check_inputs(dplant, t, loads, torque_disturbance, dt)
    if nonlinear not in (True, False, "auto"):
        raise InputError(f"nonlinear: expected true, false or 'auto', got {nonlinear!r}")
    n = t.size
    if sensors is not None:
        n_th, n_om = sensor_noise(sensors, n, dt, seed, n_draw=noise_steps)
    else:
        n_th, n_om = np.zeros((n, 3)), np.zeros((n, 3))
    if initial not in ("rest", "equilibrium"):
        raise InputError(f"initial: expected 'rest' or 'equilibrium', got {initial!r}")
    cl = closed_loop(dplant, controller)  # refuses an unstable design
    G = dplant.plant.gyro_axes
    act = actuators if actuators is not None else ActuatorConfig(torque_limit=np.inf)
    elements = nonlinear_elements(act, sensors)

    def x0_for(nl):
        if initial != "equilibrium":
            return None
        d0 = dtau[0].copy()
        if nl and act.friction_torque > 0:
            # same regularised friction as the kernel, at the initial wheel speed, on the body
            d0 += friction_body_torque(act)
        return equilibrium_state(dplant, controller, loads[0], d0, cl=cl)

    peak_lin = None
    if nonlinear is True:
        use_nl, reason = True, "nonlinear path requested"
    elif nonlinear is False:
        use_nl, reason = False, "linear path requested (actuator limits not enforced)"
    elif elements:
        use_nl, reason = True, f"nonlinear elements switched on ({', '.join(elements)})"
    else:
        use_nl = False
    if not use_nl:
        th, om, tau = linear_response(dplant, controller, loads, dtau, n_th, n_om, x0=x0_for(False))
        peak_lin = peak_wheel_torque_fraction(act, tau)
        if nonlinear == "auto":
            if peak_lin > LINEAR_TORQUE_MARGIN:
                use_nl = True
                reason = (f"the linear run's peak wheel torque is {peak_lin:.3g} of the limit "
                          f"(> {LINEAR_TORQUE_MARGIN:g}): flown again with the actuator limits")
            else:
                reason = (f"the linear run's peak wheel torque is {peak_lin:.3g} of the limit "
                          f"(<= {LINEAR_TORQUE_MARGIN:g}): no wheel saturates, the paths agree")
    wh = None
    if use_nl:
        th, om, tau, ws, wh = nonlinear_response(dplant, controller, loads, dtau, n_th, n_om, act, sensors,
                                                 x0=x0_for(True), n_sub=n_sub, wheels=True)
        path = "nonlinear (step-by-step)"
        peak = wh.peak_torque_fraction
    else:
        path = "linear (modal recursion)"
        peak = peak_lin
    attrs = {"controller": controller.name, "path": path, "dt_s": dt,
             "closed_loop_path": "nonlinear" if use_nl else "linear",
             "closed_loop_path_reason": reason,
             "peak_wheel_torque_fraction": float(peak) if peak is not None else float("nan"),
             "linear_peak_wheel_torque_fraction": float(peak_lin) if peak_lin is not None else float("nan"),
             "saturated_fraction": wh.saturated_fraction if wh is not None else 0.0,
             "wheel_set": act.wheel_set, "n_wheels": int(act.spin_axes().shape[0]),
             "closed_loop_spectral_radius": cl.spectral_radius, "initial_state": initial}
    return history_dataset(t, th, om, tau, wh, G, attrs)


def history_dataset(t, th, om, tau, wh, G, attrs) -> xr.Dataset:
    """The closed-loop history as the Dataset `simulate_closed_loop` returns (see the module doc)."""
    data = {}
    for i, a in enumerate(AXES):
        data[f"attitude_{a}"] = ("time", th[:, i], {"units": "rad", "long_name": f"attitude about {a}"})
        data[f"rate_{a}"] = ("time", om[:, i], {"units": "rad/s", "long_name": f"body rate about {a}"})
        data[f"torque_{a}"] = ("time", tau[:, i], {"units": "N m", "long_name": f"actuator torque about {a}"})
    coords = {"time": ("time", t, {"units": "s"})}
    if wh is not None:
        data["wheel_speed"] = (("time", "wheel"), wh.speed, {"units": "rad/s", "long_name": "wheel speed"})
        data["wheel_torque"] = (("time", "wheel"), wh.torque,
                                {"units": "N m", "long_name": "wheel motor torque (after saturation)"})
        data["wheel_command_scale"] = ("time", wh.scale, {"long_name": "saturation scale of the wheel command"})
        coords["wheel"] = ("wheel", list(wh.names), {"long_name": "reaction wheel"})
    for j in range(G.shape[0]):
        data[f"gyro_{j + 1}"] = ("time", om @ G[j], {"units": "rad/s", "long_name": f"gyro {j + 1} rate"})
    return xr.Dataset(data, coords=coords, attrs=attrs)


@dataclasses.dataclass(frozen=True)
class LimitCycle:
    """Result of `detect_limit_cycle`.

    Attributes
    ----------
    detected : bool
    amplitude : float
        Half the median peak-to-peak swing per period over the analysed tail [signal units].
    period_s : float [s]
        From the dominant spectral peak, refined by the mean spacing of upward zero crossings
        when the two agree within 10 %; NaN if none.
    growth_ratio : float
        rms of the last quarter over rms of the third quarter of the tail (≈1 sustained,
        < 1 decaying).
    """

    detected: bool
    amplitude: float
    period_s: float
    growth_ratio: float

    @property
    def summary(self) -> dict:
        return dataclasses.asdict(self)


def detect_limit_cycle(t, x, tail_fraction: float = 0.5, min_amplitude: float = 0.0,
                       decay_tolerance: float = 0.2) -> LimitCycle:
    """Detect a sustained oscillation in the tail of a time history.

    The tail (last `tail_fraction` of the record, mean removed) holds a limit cycle when its
    rms does not decay (growth ratio ≥ 1 − `decay_tolerance`), its dominant spectral peak is a
    clear line, and its amplitude exceeds `min_amplitude`.

    Parameters
    ----------
    t : array_like (N,) [s], uniform
    x : array_like (N,)
    tail_fraction : float
    min_amplitude : float
    decay_tolerance : float

    Examples
    --------
    >>> t = np.arange(0, 200, 0.025)
    >>> lc = detect_limit_cycle(t, 2e-8 * np.sin(2 * np.pi * t / 7.0))
    >>> lc.detected, round(lc.period_s, 3), round(lc.amplitude / 2e-8, 3)
    (True, 7.0, 1.0)
    >>> detect_limit_cycle(t, np.exp(-t / 10) * np.sin(2 * np.pi * t / 7.0)).detected
    False
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    n0 = int(len(t) * (1.0 - tail_fraction))
    tt, xx = t[n0:], x[n0:] - np.mean(x[n0:])
    nq = len(xx) // 4
    if nq < 4:
        raise InputError("detect_limit_cycle: the tail is too short")
    r3 = np.sqrt(np.mean(xx[2 * nq:3 * nq] ** 2))
    r4 = np.sqrt(np.mean(xx[3 * nq:] ** 2))
    growth = float(r4 / r3) if r3 > 0 else (0.0 if r4 == 0 else np.inf)
    dt = tt[1] - tt[0]
    win = np.hanning(len(xx))
    spec = np.abs(np.fft.rfft(xx * win))
    freqs = np.fft.rfftfreq(len(xx), dt)
    if spec.size < 3 or not np.any(spec[1:] > 0):
        return LimitCycle(False, 0.0, float("nan"), growth)
    k = 1 + int(np.argmax(spec[1:]))
    if 1 <= k < spec.size - 1:
        a, b, c = np.log(spec[k - 1:k + 2] + 1e-300)
        den = a - 2 * b + c
        delta = 0.5 * (a - c) / den if den != 0 else 0.0
    else:
        delta = 0.0
    f0 = (k + delta) * (freqs[1] - freqs[0])
    period = float(1.0 / f0) if f0 > 0 else float("nan")
    # refine with the upward zero crossings when they agree with the spectral estimate
    up = np.flatnonzero((xx[:-1] < 0) & (xx[1:] >= 0))
    if up.size >= 3 and np.isfinite(period):
        tc = tt[up] - xx[up] * dt / (xx[up + 1] - xx[up])
        p_zc = (tc[-1] - tc[0]) / (up.size - 1)
        if abs(p_zc - period) < 0.1 * period:
            period = float(p_zc)
    # amplitude: median half peak-to-peak over whole periods
    amps = []
    if np.isfinite(period):
        m = max(int(round(period / dt)), 2)
        for s in range(0, len(xx) - m + 1, m):
            seg = xx[s:s + m]
            amps.append(0.5 * (seg.max() - seg.min()))
    amp = float(np.median(amps)) if amps else 0.0
    line = spec[k] > 5.0 * np.median(spec[1:])
    detected = bool(line and growth >= 1.0 - decay_tolerance and amp > min_amplitude and amp > 0)
    return LimitCycle(detected, amp, period, growth)
