"""Pointing controllers: HST-style PID per axis at the control rate, with augmentation filters.

Each body axis i gets, at the control rate 1/T (40 Hz for HST),

    τ_i(z) = −J_ii · A(z) · z^{−d} · R(z) · Π_j F_j(z) · [ (K_p + K_i T/2 (z+1)/(z−1)) θ_i + K_d ω_i ]

with θ the measured attitude (FGS-derived) and ω the gyro rate, K_p = ω_n², K_d = 2ζω_n,
K_i = r ω_n³ (hst-parameters.md §2.2), R a second-order roll-off, F_j the gain-augmentation
("SAGA", disturbance-rejection) filters of `jitterlab.control.config.FilterConfig`, z^{−d} the
computation delay (one sample: the torque computed from sample k is applied from k+1) and A a
first-order wheel torque loop (omitted for an ideal wheel). R and F_j are designed in continuous
time and discretised with Tustin prewarped at their centre frequency; the integral is the
Tustin integral.

Offers
------
pid_gains               K_p [1/s²], K_d [1/s], K_i [1/s³] per unit inertia
resonant_filter         (num, den) of the phase-rotated peak filter F(s)
dipole_filter           (num, den) of the §2.3 dipole F(s)
DiscreteController      a designed controller: `StateSpace` (inputs θ_V1..3, ω_V1..3 -> τ_V1..3)
design_controller       ControllerConfig + inertia + rate -> DiscreteController
design_controllers      every controller of a ControlConfig
rigid_axis_loop         loop gain of one axis on the rigid body (design aid), at points z

References
----------
- Foster et al. 1995, "Control-System Modifications" (phase 1: 0.1 Hz, phase 3: 0.6 Hz).
- hst-parameters.md §2.2-2.3 (EST gains and SAGA filter form).
- Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, §6.3 (Tustin with prewarping).
- Teodorescu et al., "Proportional-resonant controllers and filters", IEE Proc. EPA 153(5), 2006
  (resonant terms with a phase-compensating numerator).
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np

from jitterlab.control.config import AXES, ControlConfig, ControllerConfig, FilterConfig
from jitterlab.errors import InputError

__all__ = [
    "pid_gains",
    "resonant_filter",
    "dipole_filter",
    "DiscreteController",
    "design_controller",
    "design_controllers",
    "rigid_axis_loop",
]


def pid_gains(cfg: ControllerConfig) -> tuple[float, float, float]:
    """PID gains per unit inertia from the design bandwidth and damping.

    Returns
    -------
    kp : float [1/s²]
    kd : float [1/s]
    ki : float [1/s³]

    Examples
    --------
    >>> from jitterlab.control.config import ControllerConfig
    >>> [round(g, 3) for g in pid_gains(ControllerConfig())]   # hst-parameters.md §2.2
    [1.579, 1.759, 0.198]
    """
    wn = 2.0 * np.pi * cfg.bandwidth_hz
    return wn * wn, 2.0 * cfg.damping_ratio * wn, cfg.integral_ratio * wn**3


def resonant_filter(omega: float, zeta: float, gain: float, phase: float):
    """Peak filter F(s) = 1 + (k−1)·r(s), r(s) = 2ζ(sin φ s² + ω cos φ s)/(s² + 2ζωs + ω²).

    r(jω) = e^{jφ}, r(0) = 0 (the low-frequency loop gain is untouched), r(∞) = 2ζ sin φ.

    Parameters
    ----------
    omega : float [rad/s]
    zeta : float
        Damping of the filter poles (relative half-width).
    gain : float
        k (linear), > 0.
    phase : float [rad]
        φ.

    Returns
    -------
    num, den : ndarray
        Polynomial coefficients in s, highest power first.

    Examples
    --------
    >>> num, den = resonant_filter(2.0, 0.05, 10.0, 0.0)
    >>> s = 2.0j
    >>> round(float(abs(np.polyval(num, s) / np.polyval(den, s))), 12)
    10.0
    """
    c = (gain - 1.0) * 2.0 * zeta
    num = np.array([1.0 + c * np.sin(phase), 2.0 * zeta * omega + c * omega * np.cos(phase), omega**2])
    den = np.array([1.0, 2.0 * zeta * omega, omega**2])
    return num, den


def dipole_filter(omega: float, zeta: float, gain: float):
    """Dipole F(s) = (s² + 2kζωs + ω²)/(s² + 2ζωs + ω²), peak gain k at ω (hst-parameters.md §2.3).

    Examples
    --------
    >>> num, den = dipole_filter(1.0, 0.02, 25.0)
    >>> round(float(abs(np.polyval(num, 1j) / np.polyval(den, 1j))), 12)
    25.0
    """
    return (np.array([1.0, 2.0 * gain * zeta * omega, omega**2]),
            np.array([1.0, 2.0 * zeta * omega, omega**2]))


def _tustin(num, den, dt, prewarp=None):
    sysc = control.tf(num, den)
    return control.sample_system(sysc, dt, method="tustin", prewarp_frequency=prewarp)


@dataclasses.dataclass(frozen=True)
class DiscreteController:
    """A designed discrete pointing controller.

    Attributes
    ----------
    name : str
    config : ControllerConfig
    dt : float [s]
    sys : control.StateSpace
        Discrete; inputs ``theta_V1..3`` [rad], ``omega_V1..3`` [rad/s]; outputs ``tau_V1..3``
        [N·m] (commanded body torque, delay and wheel loop included).
    gains : ndarray (3, 3)
        Rows = axes, columns K_p, K_d, K_i times J_ii [N·m/rad, N·m·s/rad, N·m/(rad·s)].
    filter_phases_deg : tuple of tuple of float
        Per axis, the resonant phase φ used by each filter (NaN for a dipole or an unaugmented
        axis).
    axis_shaping : tuple of tuple of control.TransferFunction
        Per axis, the sections of A(z) z^{−d} R(z) Π F_j(z) (each of unit DC gain), for analysis;
        `shaping_response` evaluates their product.
    axis_systems : tuple of control.StateSpace
        Per axis, the controller from (θ_i, ω_i) to τ_i; ``sys`` is their block diagonal.
    """

    name: str
    config: ControllerConfig
    dt: float
    sys: control.StateSpace
    gains: np.ndarray
    filter_phases_deg: tuple
    axis_shaping: tuple
    axis_systems: tuple = ()

    def axis_blocks(self):
        """Per-axis controller matrices padded to a common order m (zero states stay zero).

        Returns
        -------
        A : ndarray (3, m, m)
        B : ndarray (3, m, 2)   (inputs θ_i, ω_i)
        C : ndarray (3, m)
        """
        m = max(s.nstates for s in self.axis_systems)
        A = np.zeros((3, m, m))
        B = np.zeros((3, m, 2))
        C = np.zeros((3, m))
        for i, s in enumerate(self.axis_systems):
            k = s.nstates
            A[i, :k, :k] = s.A
            B[i, :k] = s.B
            C[i, :k] = np.asarray(s.C)[0]
        return A, B, C

    def shaping_response(self, axis: int, z) -> np.ndarray:
        """A(z) z^{−d} R(z) Π F_j(z) of axis index `axis` at the points `z`."""
        return _eval_parts(self.axis_shaping[axis], z)


def rigid_axis_loop(kp, kd, ki, dt, shaping, z):
    """Loop gain L₀(z) of one rigid axis broken at the torque input (inertia cancels).

    L₀ = S(z)·[(K_p + K_i T/2 (z+1)/(z−1))·T²(z+1)/(2(z−1)²) + K_d T/(z−1)], the ZOH rigid body.

    Parameters
    ----------
    kp, kd, ki : float
        Gains per unit inertia (`pid_gains`).
    dt : float [s]
    shaping : callable or None
        z -> complex response of the series shaping (roll-off, filters, delay, wheel).
    z : complex ndarray
        Points on the unit circle.

    Examples
    --------
    >>> import numpy as np
    >>> z = np.exp(1j * 2 * np.pi * 0.01 * 0.025)   # 0.01 Hz: |L| ≈ K_i/ω³ dominates
    >>> bool(abs(rigid_axis_loop(1.58, 1.76, 0.2, 0.025, None, z)) > 100)
    True
    """
    z = np.asarray(z, dtype=complex)
    integ = ki * dt / 2.0 * (z + 1.0) / (z - 1.0)
    p_theta = dt * dt * (z + 1.0) / (2.0 * (z - 1.0) ** 2)
    p_omega = dt / (z - 1.0)
    L = (kp + integ) * p_theta + kd * p_omega
    if shaping is not None:
        L = L * shaping(z)
    return L


def _eval_parts(parts, z):
    z = np.asarray(z, dtype=complex)
    out = np.ones(np.shape(z), dtype=complex)
    for p in parts:
        out = out * np.asarray(p(z), dtype=complex).reshape(np.shape(z))
    return out


def design_controller(cfg: ControllerConfig, name: str, inertia, dt: float, delay_samples: int = 1,
                      wheel_bandwidth_hz: float = 0.0) -> DiscreteController:
    """Design the discrete per-axis controller `name` from its configuration.

    Parameters
    ----------
    cfg : ControllerConfig
    name : str
    inertia : array_like (3, 3) [kg·m²]
        The plant's rigid-body inertia (`jitterlab.control.plant.effective_inertia`); each axis
        uses its diagonal element.
    dt : float [s]
        Control period.
    delay_samples : int
        Computation delay [samples].
    wheel_bandwidth_hz : float [Hz]
        First-order wheel torque-loop bandwidth, matched-pole discretised (0: ideal wheel).

    Returns
    -------
    DiscreteController

    Examples
    --------
    >>> from jitterlab.control.config import ControllerConfig
    >>> k = design_controller(ControllerConfig(), "baseline", np.diag([1.0, 2.0, 3.0]), 0.025)
    >>> k.sys.ninputs, k.sys.noutputs, k.sys.dt
    (6, 3, 0.025)
    >>> k.gains[1].round(3).tolist()     # V2 (J = 2): J K_p, J K_d, J K_i
    [3.158, 3.519, 0.397]
    """
    J = np.asarray(inertia, dtype=float).reshape(3, 3)
    kp, kd, ki = pid_gains(cfg)
    nyq = 0.5 / dt
    if cfg.rolloff_hz >= nyq:
        raise InputError(f"controller {name!r} rolloff_hz: expected below Nyquist ({nyq:g} Hz)")
    base = []
    for _ in range(delay_samples):
        base.append(control.tf([1.0], [1.0, 0.0], dt))  # z^-1
    if wheel_bandwidth_hz > 0:
        a = np.exp(-2.0 * np.pi * wheel_bandwidth_hz * dt)
        base.append(control.tf([1.0 - a], [1.0, -a], dt))
    if cfg.rolloff_hz > 0:
        wr = 2.0 * np.pi * cfg.rolloff_hz
        base.append(_tustin([wr * wr], [1.0, 2.0 * cfg.rolloff_damping * wr, wr * wr], dt, prewarp=wr))
    axis_sys = []
    shapings = []
    phases = []
    gains = np.zeros((3, 3))
    for i, ax in enumerate(AXES):
        parts = list(base)
        ph = []
        for j, f in enumerate(cfg.filters):
            if ax not in f.axes:
                continue
            w = 2.0 * np.pi * f.frequency_hz
            if f.frequency_hz >= nyq:
                raise InputError(f"controller {name!r} filters[{j}] frequency_hz: expected below Nyquist")
            k = 10.0 ** (f.gain_db / 20.0)
            if f.kind == "dipole":
                num, den = dipole_filter(w, f.damping_ratio, k)
                ph.append(float("nan"))
            else:
                if f.phase_deg is None:
                    z0 = np.exp(1j * w * dt)
                    L0 = rigid_axis_loop(kp, kd, ki, dt, lambda z, p=tuple(parts): _eval_parts(p, z), z0)
                    phi = float(np.angle(1.0 + L0) - np.angle(L0))
                else:
                    phi = np.deg2rad(f.phase_deg)
                num, den = resonant_filter(w, f.damping_ratio, k, phi)
                ph.append(float(np.rad2deg(phi)))
            parts.append(_tustin(num, den, dt, prewarp=w))
        phases.append(tuple(ph))
        shapings.append(tuple(parts))
        Jii = J[i, i]
        gains[i] = (Jii * kp, Jii * kd, Jii * ki)
        # PID row: x+ = x + T θ ; u = Ki x + (Kp + Ki T/2) θ + Kd ω   (Tustin integral). The
        # series products below append the sections' states after it, so the integrator is
        # state 0 of each axis block (the nonlinear loop's anti-windup relies on that).
        if ki > 0:
            chain = control.ss([[1.0]], [[dt, 0.0]], [[Jii * ki]], [[Jii * (kp + ki * dt / 2.0), Jii * kd]], dt)
        else:  # PD: no integrator state (it would leave an unobservable pole at z = 1)
            chain = control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[Jii * kp, Jii * kd]], dt)
        for part in parts:  # a series of low-order sections: better conditioned than one product
            chain = control.ss(part) * chain
        axis_sys.append(-1.0 * chain)
    big = control.append(*axis_sys)  # inputs θ1, ω1, θ2, ω2, θ3, ω3
    perm = [0, 2, 4, 1, 3, 5]
    B = np.asarray(big.B)[:, perm]
    D = np.asarray(big.D)[:, perm]
    sys = control.ss(big.A, B, big.C, D, dt,
                     inputs=[f"theta_{a}" for a in AXES] + [f"omega_{a}" for a in AXES],
                     outputs=[f"tau_{a}" for a in AXES], name=name)
    return DiscreteController(name=name, config=cfg, dt=float(dt), sys=sys, gains=gains,
                              filter_phases_deg=tuple(phases), axis_shaping=tuple(shapings),
                              axis_systems=tuple(axis_sys))


def design_controllers(cfg: ControlConfig, inertia) -> dict[str, DiscreteController]:
    """Design every named controller of `cfg` for a plant of the given inertia."""
    dt = 1.0 / cfg.sample_rate_hz
    return {name: design_controller(c, name, inertia, dt, cfg.delay_samples, cfg.actuators.bandwidth_hz)
            for name, c in cfg.controllers.items()}
