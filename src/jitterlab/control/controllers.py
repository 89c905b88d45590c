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
design_controllers      every controller of a ControlConfig (PID or ``kind = "lti"``)
lti_controller          the user's own python-control LTI (continuous or discrete; per axis or
                        3×3 / 3×6 MIMO) -> DiscreteController
read_lti_matrices       A, B, C, D (and dt) from a .npz (no pickle) or .json file
DISCRETIZATION_METHODS  continuous-to-discrete methods lti_controller offers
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
    "lti_controller",
    "read_lti_matrices",
    "DISCRETIZATION_METHODS",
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
    """A discrete pointing controller at the control rate, as it flies in the loop.

    Built by `design_controller` (the PID + filters of a `ControllerConfig`) or by
    `lti_controller` (any python-control LTI of the user's). Analysis (`analyze_controller`)
    and simulation (`simulate_closed_loop`) use only `sys` and its block layout (`blocks`),
    so a controller of either origin is analysed exactly as it flies.

    Attributes
    ----------
    name : str
    config : ControllerConfig or None
        The configuration it was designed from (None for an LTI given in Python).
    dt : float [s]
    sys : control.StateSpace
        Discrete; inputs ``theta_V1..3`` [rad], ``omega_V1..3`` [rad/s]; outputs ``tau_V1..3``
        [N·m] (commanded body torque, delay and wheel loop included). The torque is the
        output itself (no sign flip: a user's compensator K enters as −K, see `lti_controller`).
    gains : ndarray (3, 3)
        Rows = axes, columns K_p, K_d, K_i times J_ii [N·m/rad, N·m·s/rad, N·m/(rad·s)]
        (NaN for an LTI controller, which has no PID gains).
    filter_phases_deg : tuple of tuple of float
        Per axis, the resonant phase φ used by each filter (NaN for a dipole or an unaugmented
        axis; empty for an LTI controller).
    axis_shaping : tuple of tuple of control.TransferFunction
        Per axis, the sections of A(z) z^{−d} R(z) Π F_j(z) (each of unit DC gain), for analysis;
        `shaping_response` evaluates their product (empty for an LTI controller).
    axis_systems : tuple of control.StateSpace
        Per axis, the controller from (θ_i, ω_i) to τ_i; ``sys`` is their block diagonal. Empty
        for a MIMO controller (one block from all six measurements to all three torques).
    integrator_states : tuple of int
        Per block, the index of the PID integrator state (−1: none), for the anti-windup of the
        nonlinear loop.
    description : str
        One line for listings.
    """

    name: str
    config: ControllerConfig | None
    dt: float
    sys: control.StateSpace
    gains: np.ndarray
    filter_phases_deg: tuple
    axis_shaping: tuple
    axis_systems: tuple = ()
    integrator_states: tuple = ()
    description: str = ""

    @property
    def is_mimo(self) -> bool:
        """True when the controller couples the axes (no per-axis decomposition)."""
        return not self.axis_systems

    def blocks(self):
        """The controller as independent state blocks padded to a common order m.

        A per-axis controller has three blocks (block i reads θ_i, ω_i and drives τ_i); a MIMO
        controller has one. Padding states stay zero.

        Returns
        -------
        A : ndarray (nb, m, m)
        B : ndarray (nb, m, 6)   (inputs θ_V1..3, ω_V1..3)
        C : ndarray (nb, 3, m)   (outputs τ_V1..3)
        integ : ndarray (nb,) of int
            Integrator state index per block (−1: none).
        """
        if self.is_mimo:
            s = self.sys
            m = s.nstates
            A = np.asarray(s.A, dtype=float).reshape(1, m, m)
            B = np.asarray(s.B, dtype=float).reshape(1, m, 6)
            C = np.asarray(s.C, dtype=float).reshape(1, 3, m)
            integ = np.full(1, -1, dtype=np.int64)
            return A, B, C, integ
        m = max(max(s.nstates for s in self.axis_systems), 1)
        A = np.zeros((3, m, m))
        B = np.zeros((3, m, 6))
        C = np.zeros((3, 3, m))
        for i, s in enumerate(self.axis_systems):
            k = s.nstates
            A[i, :k, :k] = s.A
            B[i, :k, i] = np.asarray(s.B)[:, 0]
            B[i, :k, 3 + i] = np.asarray(s.B)[:, 1]
            C[i, i, :k] = np.asarray(s.C)[0]
        integ = np.array(self.integrator_states if self.integrator_states else (-1, -1, -1), dtype=np.int64)
        return A, B, C, integ

    def frequency_response(self, z) -> np.ndarray:
        """K(z) of `sys` at the points `z`: (nz, 3, 6) complex, τ = K·[θ; ω].

        Evaluated block by block from the state-space matrices (a per-axis controller as three
        small blocks), in chunks of frequencies; exact up to rounding.
        """
        z = np.atleast_1d(np.asarray(z, dtype=complex)).reshape(-1)
        out = np.zeros((z.size, 3, 6), dtype=complex)
        if self.is_mimo:
            parts = [(self.sys, list(range(3)), list(range(6)))]
        else:
            parts = [(s, [i], [i, 3 + i]) for i, s in enumerate(self.axis_systems)]
        for s, rows, cols in parts:
            out[np.ix_(range(z.size), rows, cols)] = _ss_response(s, z)
        return out

    def shaping_response(self, axis: int, z) -> np.ndarray:
        """A(z) z^{−d} R(z) Π F_j(z) of axis index `axis` at the points `z` (designed PID only)."""
        if not self.axis_shaping:
            raise InputError(f"controller {self.name!r}: no PID shaping sections (an LTI controller)")
        return _eval_parts(self.axis_shaping[axis], z)


def _ss_response(s, z, chunk: int = 512) -> np.ndarray:
    """C (zI − A)⁻¹ B + D of a state-space system at points z: (nz, ny, nu)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (s.A, s.B, s.C, s.D))
    n = A.shape[0]
    out = np.empty((z.size, D.shape[0], D.shape[1]), dtype=complex)
    if n == 0:
        out[:] = D
        return out
    eye = np.eye(n)
    for a in range(0, z.size, chunk):
        zz = z[a:a + chunk]
        M = zz[:, None, None] * eye - A
        X = np.linalg.solve(M, np.broadcast_to(B, (zz.size,) + B.shape))
        out[a:a + chunk] = C @ X + D
    return out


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
    if cfg.kind == "lti":
        return _lti_from_config(cfg, name, dt, delay_samples)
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
    sys = _per_axis_system(axis_sys, dt, name)
    return DiscreteController(name=name, config=cfg, dt=float(dt), sys=sys, gains=gains,
                              filter_phases_deg=tuple(phases), axis_shaping=tuple(shapings),
                              axis_systems=tuple(axis_sys), integrator_states=(0 if ki > 0 else -1,) * 3,
                              description=cfg.description)


def _per_axis_system(axis_sys, dt, name):
    """Block-diagonal controller (θ_V1..3, ω_V1..3 -> τ_V1..3) from three (θ_i, ω_i) -> τ_i systems."""
    big = control.append(*axis_sys)  # inputs θ1, ω1, θ2, ω2, θ3, ω3
    perm = [0, 2, 4, 1, 3, 5]
    B = np.asarray(big.B)[:, perm]
    D = np.asarray(big.D)[:, perm]
    return control.ss(big.A, B, big.C, D, dt,
                      inputs=[f"theta_{a}" for a in AXES] + [f"omega_{a}" for a in AXES],
                      outputs=[f"tau_{a}" for a in AXES], name=name)


#: Continuous-to-discrete methods `lti_controller` offers (python-control `sample_system` names).
DISCRETIZATION_METHODS = ("tustin", "zoh", "foh", "matched", "backward_diff", "euler")


def _delay(d: int, dt: float):
    """z^{−d} as a state-space system (d ≥ 0)."""
    if d == 0:
        return control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], dt)
    A = np.eye(d, k=-1)
    B = np.zeros((d, 1))
    B[0, 0] = 1.0
    C = np.zeros((1, d))
    C[0, -1] = 1.0
    return control.ss(A, B, C, [[0.0]], dt)


def _mimo_tf_to_ss(K):
    """State space of a MIMO transfer function, one SISO realisation per non-zero entry.

    Not minimal (python-control's minimal MIMO realisation needs Slycot), but exact: the
    frequency response and the simulated loop are those of the transfer-function matrix.
    """
    ny, nu = K.noutputs, K.ninputs
    As, Bs, Cs = [], [], []
    D = np.zeros((ny, nu))
    for j in range(ny):
        for k in range(nu):
            num = np.atleast_1d(np.asarray(K.num[j][k], dtype=float))
            if not np.any(num):
                continue
            e = control.ss(control.tf(num, K.den[j][k], K.dt))
            n = e.nstates
            As.append(np.asarray(e.A))
            b = np.zeros((n, nu))
            b[:, k] = np.asarray(e.B)[:, 0]
            c = np.zeros((ny, n))
            c[j] = np.asarray(e.C)[0]
            Bs.append(b)
            Cs.append(c)
            D[j, k] = float(np.asarray(e.D)[0, 0])
    n = sum(a.shape[0] for a in As)
    A = np.zeros((n, n))
    o = 0
    for a in As:
        A[o:o + a.shape[0], o:o + a.shape[0]] = a
        o += a.shape[0]
    B = np.vstack(Bs) if Bs else np.zeros((0, nu))
    C = np.hstack(Cs) if Cs else np.zeros((ny, 0))
    return control.ss(A, B, C, D, K.dt)


def _to_discrete(K, what: str, dt: float, method: str, prewarp_hz):
    if not isinstance(K, (control.StateSpace, control.TransferFunction)):
        raise InputError(f"{what}: expected a python-control StateSpace or TransferFunction, got "
                         f"{type(K).__name__} (a nonlinear or frequency-data system cannot be flown)")
    if method not in DISCRETIZATION_METHODS:
        raise InputError(f"{what}: discretisation method {method!r}: expected one of "
                         f"{', '.join(DISCRETIZATION_METHODS)}")
    if isinstance(K, control.TransferFunction):
        for j in range(K.noutputs):
            for k in range(K.ninputs):
                num, den = np.atleast_1d(np.trim_zeros(K.num[j][k], "f")), np.trim_zeros(K.den[j][k], "f")
                if num.size and num.size > den.size:
                    raise InputError(f"{what}: transfer function is improper (numerator degree "
                                     f"{num.size - 1} > denominator degree {den.size - 1}); add a "
                                     "roll-off so that it can be realised")
    if K.isctime(strict=True):
        kw = {}
        if prewarp_hz is not None:
            if method != "tustin":
                raise InputError(f"{what}: prewarp_hz applies to the 'tustin' method only")
            kw["prewarp_frequency"] = 2.0 * np.pi * float(prewarp_hz)
        if method == "matched" and not (isinstance(K, control.TransferFunction) and K.issiso()):
            raise InputError(f"{what}: the 'matched' method needs a SISO transfer function")
        if isinstance(K, control.TransferFunction) and not K.issiso():
            K = _mimo_tf_to_ss(K)  # python-control samples MIMO systems in state space only
        Kd = control.sample_system(K, dt, method=method, **kw)
    else:
        if K.dt is True or K.dt is None:
            raise InputError(f"{what}: discrete system without a sample time; expected dt = {dt:g} s "
                             "(the control period)")
        if abs(float(K.dt) - dt) > 1e-9 * dt:
            raise InputError(f"{what}: sample time {float(K.dt):g} s differs from the control period "
                             f"{dt:g} s; expected a discrete system at the loop rate or a continuous one")
        Kd = K
    Kss = _mimo_tf_to_ss(Kd) if isinstance(Kd, control.TransferFunction) and not Kd.issiso() else control.ss(Kd)
    mats = [np.asarray(x, dtype=float) for x in (Kss.A, Kss.B, Kss.C, Kss.D)]
    if not all(np.all(np.isfinite(m)) for m in mats):
        raise InputError(f"{what}: non-finite coefficients")
    return control.ss(*mats, dt)


def lti_controller(K, name: str = "lti", dt: float = 0.025, *, method: str = "tustin",
                   prewarp_hz: float | None = None, delay_samples: int = 1, description: str = "",
                   config: ControllerConfig | None = None) -> DiscreteController:
    """A pointing controller from the user's own python-control LTI system(s).

    The compensator K is in python-control's negative-feedback convention
    (``control.feedback(P, K)``): the commanded torque is τ = −K(z)·y. A continuous K(s) is
    discretised at the control period `dt` with `method` (default Tustin, optionally prewarped
    at `prewarp_hz`); a discrete K(z) must already run at `dt`. The loop's computation delay
    z^{−d} (``[control] delay_samples``) is put in series with K, as for the built-in
    controllers, so that what is analysed is what flies.

    Parameters
    ----------
    K : control.StateSpace or control.TransferFunction, or a sequence / mapping of three
        One system for every axis (1 output; input θ_i, or inputs (θ_i, ω_i)), a sequence of
        three such systems or a mapping ``{"V1": K1, "V2": K2, "V3": K3}`` (per axis), or one
        MIMO system with 3 outputs τ_V1..3 [N·m] and 3 inputs θ_V1..3 [rad] or 6 inputs
        θ_V1..3 [rad], ω_V1..3 [rad/s].
    name : str
    dt : float [s]
        Control period.
    method : str
        Continuous-to-discrete method, one of `DISCRETIZATION_METHODS` (python-control
        `sample_system`).
    prewarp_hz : float, optional [Hz]
        Tustin prewarping frequency (the response there is matched exactly).
    delay_samples : int
        Computation delay [samples] put in series.
    description : str
    config : ControllerConfig, optional
        The scenario entry it came from (kept for provenance).

    Returns
    -------
    DiscreteController

    Raises
    ------
    InputError
        Not an LTI system (a nonlinear system, frequency data), an improper transfer function,
        a discrete system at another rate or without one, the wrong numbers of inputs/outputs,
        non-finite coefficients.

    Examples
    --------
    >>> import control as ct
    >>> J = 86868.0                                    # HST V2 inertia [kg·m²]
    >>> K = ct.tf([J * 1.76, J * 1.58], [0.01, 1.0])   # PD with a 100 rad/s roll-off [N·m/rad]
    >>> k = lti_controller(K, "pd", 0.025)
    >>> k.sys.ninputs, k.sys.noutputs, k.is_mimo
    (6, 3, False)
    """
    dt = float(dt)
    if not (dt > 0 and np.isfinite(dt)):
        raise InputError(f"controller {name!r}: dt: expected a positive control period [s], got {dt!r}")
    if isinstance(delay_samples, bool) or not isinstance(delay_samples, (int, np.integer)) or delay_samples < 0:
        raise InputError(f"controller {name!r}: delay_samples: expected an integer >= 0, got {delay_samples!r}")
    delay = _delay(int(delay_samples), dt)
    if isinstance(K, dict) or hasattr(K, "keys"):
        keys = set(K.keys())
        if keys != set(AXES):
            raise InputError(f"controller {name!r}: expected per-axis systems for exactly {', '.join(AXES)}, "
                             f"got {', '.join(sorted(map(str, keys)))}")
        per_axis = [K[a] for a in AXES]
    elif isinstance(K, (list, tuple)):
        if len(K) != 3:
            raise InputError(f"controller {name!r}: expected three per-axis systems (V1, V2, V3), got {len(K)}")
        per_axis = list(K)
    elif getattr(K, "noutputs", None) == 3:
        per_axis = None
    else:
        per_axis = [K, K, K]
    nan_gains = np.full((3, 3), np.nan)
    if per_axis is None:
        Kd = _to_discrete(K, f"controller {name!r}", dt, method, prewarp_hz)
        if Kd.ninputs not in (3, 6):
            raise InputError(f"controller {name!r}: a MIMO controller needs 3 inputs (θ_V1..3) or 6 "
                             f"(θ_V1..3, ω_V1..3), got {Kd.ninputs}")
        if Kd.ninputs == 3:
            Kd = control.ss(Kd.A, np.hstack([Kd.B, np.zeros((Kd.nstates, 3))]), Kd.C,
                            np.hstack([Kd.D, np.zeros((3, 3))]), dt)
        delays = control.append(delay, delay, delay)
        chain = -1.0 * (delays * Kd)
        sys = control.ss(chain.A, chain.B, chain.C, chain.D, dt,
                         inputs=[f"theta_{a}" for a in AXES] + [f"omega_{a}" for a in AXES],
                         outputs=[f"tau_{a}" for a in AXES], name=name)
        return DiscreteController(name=name, config=config, dt=dt, sys=sys, gains=nan_gains,
                                  filter_phases_deg=(), axis_shaping=(), axis_systems=(),
                                  integrator_states=(-1,), description=description)
    axis_sys = []
    for ax, Ki in zip(AXES, per_axis):
        what = f"controller {name!r} axis {ax}"
        Kd = _to_discrete(Ki, what, dt, method, prewarp_hz)
        if Kd.noutputs != 1 or Kd.ninputs not in (1, 2):
            raise InputError(f"{what}: a per-axis controller needs 1 output (τ) and 1 input (θ) or 2 "
                             f"(θ, ω), got {Kd.noutputs} output(s), {Kd.ninputs} input(s)")
        if Kd.ninputs == 1:
            Kd = control.ss(Kd.A, np.hstack([Kd.B, np.zeros((Kd.nstates, 1))]), Kd.C,
                            np.hstack([Kd.D, np.zeros((1, 1))]), dt)
        axis_sys.append(-1.0 * (delay * Kd))
    sys = _per_axis_system(axis_sys, dt, name)
    return DiscreteController(name=name, config=config, dt=dt, sys=sys, gains=nan_gains,
                              filter_phases_deg=(), axis_shaping=(), axis_systems=tuple(axis_sys),
                              integrator_states=(-1, -1, -1), description=description)


def read_lti_matrices(path) -> dict:
    """Read the state-space matrices A, B, C, D of a controller from a data file.

    ``.npz`` (numpy, read without pickle) or ``.json`` (an object with keys ``A``, ``B``,
    ``C``, ``D``, each a list of rows). Optional ``dt`` [s] (a scalar) marks a discrete system.

    Returns
    -------
    dict
        ``A``, ``B``, ``C``, ``D`` as 2-D float arrays and ``dt`` (float or None).

    Raises
    ------
    InputError
        Unreadable file, unknown suffix, missing matrix, non-numeric or non-finite entries,
        inconsistent shapes, more than 10 000 states.
    """
    import json
    from pathlib import Path

    path = Path(path)
    suffix = path.suffix.lower()
    try:
        if suffix == ".npz":
            with np.load(path, allow_pickle=False) as f:
                raw = {k: f[k] for k in f.files}
        elif suffix == ".json":
            raw = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(raw, dict):
                raise InputError(f"{path}: expected a JSON object with keys A, B, C, D")
        else:
            raise InputError(f"{path}: expected a .npz or .json matrices file, got {suffix or 'no suffix'!r}")
    except InputError:
        raise
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the matrices file ({exc})") from None
    out = {}
    for key in ("A", "B", "C", "D"):
        if key not in raw:
            raise InputError(f"{path}: missing matrix {key!r} (expected A, B, C, D)")
        try:
            m = np.array(raw[key], dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{path}: {key}: expected a numeric matrix") from None
        if m.ndim == 0 and m.size == 1:
            m = m.reshape(1, 1)
        if m.ndim != 2:
            raise InputError(f"{path}: {key}: expected a 2-D matrix, got {m.ndim} dimension(s)")
        if not np.all(np.isfinite(m)):
            raise InputError(f"{path}: {key}: expected finite values")
        out[key] = m
    n = out["A"].shape[0]
    if n > 10000:
        raise InputError(f"{path}: A: at most 10000 states, got {n}")
    if out["A"].shape != (n, n) or out["B"].shape[0] != n or out["C"].shape[1] != n or \
            out["D"].shape != (out["C"].shape[0], out["B"].shape[1]):
        raise InputError(f"{path}: inconsistent shapes A {out['A'].shape}, B {out['B'].shape}, "
                         f"C {out['C'].shape}, D {out['D'].shape} (expected n×n, n×m, p×n, p×m)")
    dt = raw.get("dt")
    if dt is not None:
        try:
            dt = float(np.asarray(dt, dtype=float).reshape(()))
        except (TypeError, ValueError):
            raise InputError(f"{path}: dt: expected a number [s]") from None
    out["dt"] = dt
    return out


def _lti_from_config(cfg: ControllerConfig, name: str, dt: float, delay_samples: int, base_dir=None):
    """`lti_controller` for a ``kind = "lti"`` scenario entry (transfer functions or matrices file)."""
    from pathlib import Path

    sample = 0 if cfg.domain == "s" else dt
    if cfg.matrices:
        path = Path(cfg.matrices)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        m = read_lti_matrices(path)
        if m["dt"] is not None and cfg.domain == "s":
            raise InputError(f"controller {name!r} matrices: the file gives dt = {m['dt']:g} s but domain = 's'")
        K = control.ss(m["A"], m["B"], m["C"], m["D"], sample)
    else:
        tfs = {}
        for ax in AXES:
            tf = cfg.transfer_functions.get(ax, cfg.transfer_functions.get("all"))
            tfs[ax] = control.tf(list(tf.num), list(tf.den), sample)
        K = tfs
    return lti_controller(K, name, dt, method=cfg.discretization, prewarp_hz=cfg.prewarp_hz,
                          delay_samples=delay_samples, description=cfg.description, config=cfg)


def design_controllers(cfg: ControlConfig, inertia, base_dir=None) -> dict[str, DiscreteController]:
    """Design every named controller of `cfg` for a plant of the given inertia.

    ``kind = "lti"`` entries are built with `lti_controller` (their ``matrices`` file resolved
    against `base_dir`, the scenario file's folder, when relative).
    """
    dt = 1.0 / cfg.sample_rate_hz
    out = {}
    for name, c in cfg.controllers.items():
        if c.kind == "lti":
            out[name] = _lti_from_config(c, name, dt, cfg.delay_samples, base_dir)
        else:
            out[name] = design_controller(c, name, inertia, dt, cfg.delay_samples, cfg.actuators.bandwidth_hz)
    return out
