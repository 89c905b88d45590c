"""Loop analysis: loop gains, margins, sensitivity and disturbance-to-line-of-sight responses.

All responses are of the discrete loop at the control rate (ZOH plant, controller with its
computation delay), evaluated on the unit circle z = e^{j2πfT}. Loops are broken one at a time
at the torque input of one axis with the other two axes closed ("loop-at-a-time"), so that the
inertia products and the flexible modes' cross-axis coupling are kept.

Offers
------
ClosedLoop, closed_loop     discrete closed loop as a python-control `StateSpace`; refuses an
                            unstable design with a clear `InputError`
loop_transfer               the loop-at-a-time loop gain of one axis as a `StateSpace`
LoopResponse, loop_response plant/controller/loop/sensitivity matrices on a frequency grid
Margins, margins            gain / phase / disk margins from a loop-gain function
analysis_grid_hz            log grid with points clustered at the modes and disturbances
ControllerAnalysis, analyze_controller   everything above for one controller and its summary

Margins of a high-order discrete loop: use the frequency response
----------------------------------------------------------------------
The loop gain of a flexible spacecraft is of high order (2 states per mode plus the controller:
168 states for hst-1990) with poles and zeros a hair inside the unit circle (lightly damped
modes sampled at 40 Hz: |z| ≈ 1 − ζωT). ``control.margin(loop_transfer(...))`` converts it to a
transfer function and finds the crossovers as roots of polynomials of that order in z; the
coefficients lose all precision and the answer is nonsense (GM 0.4 dB, PM −6° for hst-1990).
`margins` instead evaluates the loop gain on a frequency grid from the modal form and the
controller's state space and refines each crossover with Brent's method; python-control's
frequency-response path gives the same numbers::

    f = analysis.response.f_hz
    L = analysis.response.loop[:, 1]                              # axis V2
    control.stability_margins(control.frd(L, 2 * np.pi * f))      # GM (linear), PM [deg], ...

References
----------
- Foster et al. 1995, Figs. 23-25 (closed-loop frequency responses about V2).
- Skogestad & Postlethwaite, *Multivariable Feedback Control*, 2nd ed., §2.4 and §9.2.
- Seiler, Packard & Gahinet, "An introduction to disk margins", IEEE CSM 40(5), 2020.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import scipy.optimize

from jitterlab.control.config import AXES, ControlConfig
from jitterlab.control.controllers import DiscreteController
from jitterlab.control.plant import DiscretePlant
from jitterlab.errors import InputError

__all__ = [
    "ClosedLoop",
    "closed_loop",
    "loop_transfer",
    "LoopResponse",
    "loop_response",
    "Margins",
    "margins",
    "analysis_grid_hz",
    "ControllerAnalysis",
    "analyze_controller",
]


@dataclasses.dataclass(frozen=True)
class ClosedLoop:
    """The discrete closed loop.

    Attributes
    ----------
    sys : control.StateSpace
        States [plant (2n); controller]. Inputs: the loads (k) [N, N·m], a body torque
        disturbance ``dtau_V1..3`` [N·m], attitude sensor noise ``n_theta_V1..3`` [rad] and rate
        noise ``n_omega_V1..3`` [rad/s]. Outputs: ``theta_V1..3`` [rad], ``omega_V1..3``
        [rad/s], ``tau_V1..3`` (applied torque) [N·m], gyro rates [rad/s].
    eigenvalues : ndarray (complex)
    spectral_radius : float
    dplant : DiscretePlant
    controller : DiscreteController
    """

    sys: control.StateSpace
    eigenvalues: np.ndarray
    spectral_radius: float
    dplant: DiscretePlant
    controller: DiscreteController


def closed_loop(dplant: DiscretePlant, controller: DiscreteController, check_stable: bool = True) -> ClosedLoop:
    """Assemble the discrete closed loop of plant and controller.

    x_p+ = A_p x_p + B_τ (u + d) + B_F F;   y = [θ; ω] + n;   x_c+ = A_c x_c + B_c y;  u = C_c x_c
    (the computation delay makes the controller strictly proper, D_c = 0).

    Raises
    ------
    InputError
        If the controller has a direct feedthrough (no computation delay) or, with
        `check_stable`, if a closed-loop pole lies on or outside the unit circle: the design is
        refused, the message names the controller, the pole's radius and frequency.
    """
    if abs(controller.dt - dplant.dt) > 1e-12 * dplant.dt:
        raise InputError(f"controller {controller.name!r}: sample time {controller.dt} s differs from the "
                         f"plant's {dplant.dt} s")
    P = dplant.sys
    K = controller.sys
    Ap, Bp, Cp = np.asarray(P.A), np.asarray(P.B), np.asarray(P.C)
    Ac, Bc, Cc, Dc = np.asarray(K.A), np.asarray(K.B), np.asarray(K.C), np.asarray(K.D)
    if np.any(Dc != 0):
        raise InputError(f"controller {controller.name!r}: direct feedthrough; the loop needs at least "
                         "one sample of computation delay (delay_samples >= 1)")
    n_p, n_c = Ap.shape[0], Ac.shape[0]
    k = dplant.plant.n_loads
    m = Cp.shape[0] - 6
    Bt, Bf = Bp[:, :3], Bp[:, 3:]
    Cy = Cp[:6]
    A = np.block([[Ap, Bt @ Cc], [Bc @ Cy, Ac]])
    B = np.block([[Bf, Bt, np.zeros((n_p, 6))],
                  [np.zeros((n_c, k + 3)), Bc]])
    C = np.block([[Cp, np.zeros((Cp.shape[0], n_c))], [np.zeros((3, n_p)), Cc]])
    # reorder outputs: theta, omega, tau, gyro
    order = list(range(6)) + list(range(6 + m, 9 + m)) + list(range(6, 6 + m))
    C = C[order]
    D = np.zeros((C.shape[0], B.shape[1]))
    ins = (list(dplant.plant.input_names[3:]) + [f"dtau_{a}" for a in AXES]
           + [f"n_theta_{a}" for a in AXES] + [f"n_omega_{a}" for a in AXES])
    outs = ([f"theta_{a}" for a in AXES] + [f"omega_{a}" for a in AXES] + [f"tau_{a}" for a in AXES]
            + list(dplant.plant.output_names[6:]))
    sys = control.ss(A, B, C, D, dplant.dt, inputs=ins, outputs=outs, name=f"closed_loop_{controller.name}")
    ev = np.linalg.eigvals(A)
    rho = float(np.max(np.abs(ev))) if ev.size else 0.0
    if check_stable and rho >= 1.0 - 1e-12:
        worst = ev[np.argmax(np.abs(ev))]
        f_hz = abs(np.angle(worst)) / (2 * np.pi * dplant.dt)
        raise InputError(
            f"controller {controller.name!r} does not stabilise the plant: closed-loop pole at "
            f"|z| = {abs(worst):.6g} (must be < 1) near {f_hz:.4g} Hz; lower its bandwidth_hz or filter "
            f"gain_db, or change the filters' phase/damping")
    return ClosedLoop(sys=sys, eigenvalues=ev, spectral_radius=rho, dplant=dplant, controller=controller)


def loop_transfer(dplant: DiscretePlant, controller: DiscreteController, axis: str) -> control.StateSpace:
    """Loop-at-a-time loop gain L_i(z) of `axis`, broken at its torque input, others closed.

    L = −K P is the 3×3 torque-to-torque loop; closing channels j ≠ i with u_r = −y_r gives the
    SISO L_i (negative-feedback convention: the loop is stable with margins of 1 + L_i).

    Examples
    --------
    >>> from jitterlab.control.config import ReferencePlantConfig, ControllerConfig
    >>> from jitterlab.control.plant import build_plant, discretize_plant, reference_modal_model
    >>> from jitterlab.control.controllers import design_controller
    >>> dp = discretize_plant(build_plant(reference_modal_model(ReferencePlantConfig())), 0.025)
    >>> k = design_controller(ControllerConfig(), "baseline", dp.plant.inertia, 0.025)
    >>> L = loop_transfer(dp, k, "V2")
    >>> L.ninputs, L.noutputs, L.dt
    (1, 1, 0.025)
    """
    i = AXES.index(axis)
    P = dplant.sys
    Pt = control.ss(P.A, np.asarray(P.B)[:, :3], np.asarray(P.C)[:6], np.zeros((6, 3)), dplant.dt)
    L = -1.0 * (controller.sys * Pt)
    A, B, C, D = (np.asarray(x) for x in (L.A, L.B, L.C, L.D))
    Pr = np.eye(3)
    Pr[i, i] = 0.0
    e = np.zeros((3, 1))
    e[i] = 1.0
    M = np.linalg.inv(np.eye(3) + Pr @ D)
    A2 = A - B @ M @ Pr @ C
    B2 = B @ M @ e
    C2 = e.T @ (C - D @ M @ Pr @ C)
    D2 = e.T @ D @ M @ e
    return control.ss(A2, B2, C2, D2, dplant.dt, name=f"L_{axis}")


def analysis_grid_hz(f_min_hz: float, f_max_hz: float, n: int, extra_hz=(), modes_hz=(), zetas=()) -> np.ndarray:
    """Log-spaced grid with points added at `extra_hz` and clustered (±5ζ) around each mode.

    Examples
    --------
    >>> g = analysis_grid_hz(0.01, 10.0, 100, extra_hz=[0.1234])
    >>> bool(np.any(g == 0.1234)), bool(np.all(np.diff(g) > 0))
    (True, True)
    """
    parts = [np.geomspace(f_min_hz, f_max_hz, n), np.asarray(extra_hz, dtype=float)]
    for f, z in zip(modes_hz, zetas):
        if f <= 0:
            continue
        w = max(5.0 * max(z, 1e-4), 0.01)
        parts.append(f * (1.0 + np.linspace(-w, w, 41)))
    g = np.unique(np.concatenate(parts))
    return g[(g >= f_min_hz) & (g <= f_max_hz)]


def _mode_responses(dplant: DiscretePlant, z):
    """Per mode discrete responses of q and q̇ to the generalised force: (nf, n) each."""
    Ad, g = dplant.Ad, dplant.gamma
    zz = z[:, None]
    a, b, c, d = Ad[:, 0, 0], Ad[:, 0, 1], Ad[:, 1, 0], Ad[:, 1, 1]
    det = (zz - a) * (zz - d) - b * c
    gq = ((zz - d) * g[:, 0] + b * g[:, 1]) / det
    gv = (c * g[:, 0] + (zz - a) * g[:, 1]) / det
    return gq, gv


@dataclasses.dataclass(frozen=True)
class LoopResponse:
    """Frequency responses of one controller on one plant, on a frequency grid.

    Attributes
    ----------
    f_hz : ndarray (nf,) [Hz]
    loop : ndarray (nf, 3) complex
        Loop-at-a-time L_i per axis V1..V3.
    sensitivity : ndarray (nf, 3) complex
        S_i = 1/(1 + L_i).
    torque_to_los : ndarray (nf, 3, 3) complex
        Closed-loop body-torque disturbance -> attitude θ_V1..3 [rad/(N·m)].
    load_to_los : ndarray (nf, 3, k) complex
        Closed-loop load -> attitude [rad/N or rad/(N·m)].
    """

    f_hz: np.ndarray
    loop: np.ndarray
    sensitivity: np.ndarray
    torque_to_los: np.ndarray
    load_to_los: np.ndarray


def _loop_at_a_time(Lfull):
    """Loop-at-a-time gains L_i (nf, 3) of the 3×3 loop matrix: the other two loops closed."""
    loop = np.empty((Lfull.shape[0], 3), dtype=complex)
    for i in range(3):
        r = [j for j in range(3) if j != i]
        Lrr = Lfull[:, r][:, :, r]
        Lir = Lfull[:, i, r]
        Lri = Lfull[:, r, i]
        sol = np.linalg.solve(np.eye(2) + Lrr, Lri[:, :, None])[:, :, 0]
        loop[:, i] = Lfull[:, i, i] - np.einsum("fj,fj->f", Lir, sol)
    return loop


def _open_loop(dplant: DiscretePlant, controller: DiscreteController, f_hz):
    """The open loop on `f_hz`: (R, gq, gv, Pth, kth, kom, L) with the attitude response Pth
    (nf, 3, 3), the controller's attitude and rate gains and L = −K P (nf, 3, 3)."""
    f_hz = np.asarray(f_hz, dtype=float)
    z = np.exp(2j * np.pi * f_hz * dplant.dt)
    gq, gv = _mode_responses(dplant, z)
    R = dplant.plant.phi_rot.astype(complex)
    RgT = R.T  # (n, 3)
    Pth = (R[None, :, :] * gq[:, None, :]) @ RgT
    Pom = (R[None, :, :] * gv[:, None, :]) @ RgT
    K = controller.frequency_response(z)  # (nf, 3, 6): τ = K [θ; ω]
    kth, kom = K[:, :, :3], K[:, :, 3:]
    return R, gq, gv, Pth, kth, kom, -(kth @ Pth + kom @ Pom)


def _loop_gain(dplant: DiscretePlant, controller: DiscreteController, f_hz) -> np.ndarray:
    """`loop_response(...).loop` alone (nf, 3), the same computation, without the sensitivities
    and disturbance responses: the margins' crossover refinement evaluates it at one frequency
    at a time."""
    return _loop_at_a_time(_open_loop(dplant, controller, f_hz)[-1])


def loop_response(dplant: DiscretePlant, controller: DiscreteController, f_hz,
                  disturbances: bool = True) -> LoopResponse:
    """Loop gains, sensitivities and disturbance-to-attitude responses on `f_hz`.

    Computed from the modal form (2×2 per mode) and the controller's own state-space response
    (`DiscreteController.frequency_response`: per-axis or MIMO, designed or the user's LTI),
    so the cost is linear in the number of modes. With ``disturbances=False`` the load
    responses are skipped (``load_to_los`` is then empty).
    """
    f_hz = np.asarray(f_hz, dtype=float)
    R, gq, gv, Pth, kth, kom, Lfull = _open_loop(dplant, controller, f_hz)
    F = dplant.plant.phi_loads if disturbances else np.zeros((0, R.shape[1]))
    loop = _loop_at_a_time(Lfull)
    Sfull = np.linalg.inv(np.eye(3) + Lfull)
    torque_to_los = Pth @ Sfull
    # load -> LOS = Qθ + Pθ S (kθ Qθ + kω Qω) with Qθ = R diag(gq) Fᵀ, Qω = R diag(gv) Fᵀ, i.e.
    # [(I + Pθ S kθ) R diag(gq) + Pθ S kω R diag(gv)] Fᵀ: the per-frequency 3×n factor first,
    # then one matrix product over all frequencies with Fᵀ (n × loads)
    nf, n = gq.shape
    if F.shape[0]:
        T = torque_to_los
        W = ((np.eye(3) + T @ kth) @ R) * gq[:, None, :] + (T @ kom @ R) * gv[:, None, :]
        load_to_los = (W.reshape(nf * 3, n) @ F.T.astype(complex)).reshape(nf, 3, F.shape[0])
    else:
        load_to_los = np.zeros((nf, 3, 0), dtype=complex)
    return LoopResponse(f_hz=f_hz, loop=loop, sensitivity=1.0 / (1.0 + loop),
                        torque_to_los=torque_to_los, load_to_los=load_to_los)


@dataclasses.dataclass(frozen=True)
class Margins:
    """Classical and disk margins of a SISO loop gain (negative feedback, 1 + L).

    Attributes
    ----------
    gain_margin_db : float
        Smallest |20 log10(1/|L|)| over the phase crossovers (Im L = 0, Re L < 0); negative
        means a gain *reduction* destabilises (a conditionally stable loop); inf if none.
    gain_margin_frequency_hz : float
    phase_margin_deg : float
        Smallest |∠L + 180°| (signed) over the gain crossovers |L| = 1; inf if none.
    phase_margin_frequency_hz : float
    disk_margin : float
        α = 1/max|S − 1/2| (balanced, skew 0).
    disk_gain_margin_db, disk_phase_margin_deg : float
    peak_sensitivity_db : float
    gain_crossovers_hz, phase_crossovers_hz : tuple of float
    lower_gain_margin_db : float
        The negative gain margin closest to 0 dB (gain reduction that destabilises a
        conditionally stable loop, e.g. the PID's low-frequency phase crossover); -inf if none.
    lower_gain_margin_frequency_hz : float
    upper_gain_margin_db : float
        The smallest positive gain margin; inf if none.
    upper_gain_margin_frequency_hz : float
    """

    gain_margin_db: float
    gain_margin_frequency_hz: float
    phase_margin_deg: float
    phase_margin_frequency_hz: float
    disk_margin: float
    disk_gain_margin_db: float
    disk_phase_margin_deg: float
    peak_sensitivity_db: float
    gain_crossovers_hz: tuple
    phase_crossovers_hz: tuple
    lower_gain_margin_db: float = -float("inf")
    lower_gain_margin_frequency_hz: float = float("nan")
    upper_gain_margin_db: float = float("inf")
    upper_gain_margin_frequency_hz: float = float("nan")

    @property
    def summary(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}


def _refine(fun, f, idx):
    out = []
    for i in idx:
        a, b = f[i], f[i + 1]
        try:
            out.append(scipy.optimize.brentq(fun, a, b, xtol=1e-14 * b, rtol=1e-12))
        except ValueError:
            out.append(0.5 * (a + b))
    return np.array(out)


def margins(loop_fn, f_hz, loop=None) -> Margins:
    """Gain, phase and disk margins of the loop gain ``loop_fn(f_hz) -> L`` (complex, vectorised).

    Crossings are located on the grid `f_hz` and refined with Brent's method on `loop_fn`.
    `loop`, when given, is ``loop_fn(f_hz)`` already evaluated (it is then not evaluated again
    on the whole grid; the result is the same).

    Examples
    --------
    >>> import numpy as np
    >>> # L(s) = 4/(s+1)^3 at s = j2πf: phase crossover at ω = √3 with |L| = 0.5 -> GM 6.02 dB
    >>> L = lambda f: 4.0 / (1 + 2j * np.pi * np.asarray(f)) ** 3
    >>> m = margins(L, np.geomspace(1e-3, 10, 2000))
    >>> round(m.gain_margin_db, 4), round(m.gain_margin_frequency_hz * 2 * np.pi, 6)
    (6.0206, 1.732051)
    """
    f = np.asarray(f_hz, dtype=float)
    L = np.asarray(loop_fn(f) if loop is None else loop, dtype=complex)
    if L.shape != f.shape:
        raise ValueError(f"loop: expected shape {f.shape} (one value per frequency), got {L.shape}")
    im = L.imag
    idx = np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)
    pc = _refine(lambda x: float(np.imag(loop_fn(np.array([x]))[0])), f, idx)
    if pc.size:
        Lpc = np.asarray(loop_fn(pc))
        neg = Lpc.real < 0
        pc, Lpc = pc[neg], Lpc[neg]
    if pc.size:
        gm_all = -20.0 * np.log10(np.abs(Lpc))
        j = int(np.argmin(np.abs(gm_all)))
        gm, gm_f = float(gm_all[j]), float(pc[j])
    else:
        gm, gm_f, gm_all = float("inf"), float("nan"), np.zeros(0)
    lo = np.flatnonzero(gm_all < 0)
    hi = np.flatnonzero(gm_all >= 0)
    lgm, lgm_f = ((float(gm_all[lo].max()), float(pc[lo][np.argmax(gm_all[lo])])) if lo.size
                  else (-float("inf"), float("nan")))
    ugm, ugm_f = ((float(gm_all[hi].min()), float(pc[hi][np.argmin(gm_all[hi])])) if hi.size
                  else (float("inf"), float("nan")))
    mag = np.abs(L) - 1.0
    idx = np.flatnonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0)
    gc = _refine(lambda x: float(np.abs(loop_fn(np.array([x]))[0]) - 1.0), f, idx)
    if gc.size:
        pm_all = np.remainder(np.angle(np.asarray(loop_fn(gc)), deg=True), 360.0) - 180.0
        j = int(np.argmin(np.abs(pm_all)))
        pm, pm_f = float(pm_all[j]), float(gc[j])
    else:
        pm, pm_f = float("inf"), float("nan")
    S = 1.0 / (1.0 + L)
    alpha = float(1.0 / np.max(np.abs(S - 0.5)))
    if alpha < 2.0:
        gmin = (1 - alpha / 2) / (1 + alpha / 2)
        dgm = float(-20.0 * np.log10(gmin))
        dpm = float(np.rad2deg(np.arccos(2.0 / (gmin + 1.0 / gmin))))
    else:
        dgm, dpm = float("inf"), 90.0
    return Margins(gain_margin_db=gm, gain_margin_frequency_hz=gm_f, phase_margin_deg=pm,
                   phase_margin_frequency_hz=pm_f, disk_margin=alpha, disk_gain_margin_db=dgm,
                   disk_phase_margin_deg=dpm, peak_sensitivity_db=float(20 * np.log10(np.max(np.abs(S)))),
                   gain_crossovers_hz=tuple(float(x) for x in gc), phase_crossovers_hz=tuple(float(x) for x in pc),
                   lower_gain_margin_db=lgm, lower_gain_margin_frequency_hz=lgm_f,
                   upper_gain_margin_db=ugm, upper_gain_margin_frequency_hz=ugm_f)


@dataclasses.dataclass(frozen=True)
class ControllerAnalysis:
    """One controller on one plant: stability, margins per axis, sensitivities, responses.

    Attributes
    ----------
    name : str
    closed_loop : ClosedLoop
    margins : dict[str, Margins]
        Per axis V1..V3 (loop-at-a-time).
    response : LoopResponse
    sensitivity_db : ndarray (nd, 3)
        |S_i| at the disturbance frequencies [dB].
    summary : dict
        The controller's entry of ``jitterlab control --json``: worst case over the axes
        (smallest |gain margin|, smallest phase margin, largest |S|) and the per-axis details.
    """

    name: str
    closed_loop: ClosedLoop
    margins: dict
    response: LoopResponse
    sensitivity_db: np.ndarray
    summary: dict


def analyze_controller(dplant: DiscretePlant, controller: DiscreteController, cfg: ControlConfig,
                       f_hz=None, disturbances: bool = True) -> ControllerAnalysis:
    """Stability, loop-at-a-time margins and sensitivities of one controller.

    ``disturbances=False`` skips the load-to-LOS responses (``response.load_to_los`` empty),
    which nothing of the summary reads.

    Works for any `DiscreteController` (designed PID, the user's `lti_controller`, per axis or
    MIMO): the responses come from the controller's state-space matrices. A margin is ``inf``
    only when the loop gain has no such crossover on the analysis grid (f_min_hz up to 0.999 ×
    Nyquist), never because the controller could not be analysed: that raises.

    Raises
    ------
    InputError
        If the design does not stabilise the plant (see `closed_loop`), the controller runs at
        another rate, has a direct feedthrough, or its loop gain is not finite on the grid.
    """
    if not isinstance(controller, DiscreteController):
        raise InputError(f"controller: expected a DiscreteController (see lti_controller for a python-control "
                         f"system), got {type(controller).__name__}")
    cl = closed_loop(dplant, controller)
    nyq = 0.5 / dplant.dt
    fd = np.asarray(cfg.disturbance_frequencies_hz, dtype=float)
    if f_hz is None:
        f_hz = analysis_grid_hz(cfg.f_min_hz, 0.999 * nyq, cfg.n_frequencies, extra_hz=fd,
                                modes_hz=dplant.plant.omega / (2 * np.pi), zetas=dplant.plant.zeta)
    resp = loop_response(dplant, controller, f_hz, disturbances=disturbances)
    bad = ~np.all(np.isfinite(resp.loop), axis=1)
    if np.any(bad):
        raise InputError(f"controller {controller.name!r}: the loop gain is not finite at "
                         f"{f_hz[np.argmax(bad)]:.6g} Hz (a pole on the unit circle inside the analysis "
                         "band); its margins cannot be computed")
    mg = {}
    for i, ax in enumerate(AXES):
        fn = (lambda f, i=i: _loop_gain(dplant, controller, np.atleast_1d(f))[:, i])
        mg[ax] = margins(fn, f_hz, loop=resp.loop[:, i])
    s_d = loop_response(dplant, controller, fd, disturbances=False).sensitivity
    s_db = 20.0 * np.log10(np.abs(s_d))
    axes = {}
    for i, ax in enumerate(AXES):
        d = mg[ax].summary
        d["sensitivity_db"] = s_db[:, i].tolist()
        axes[ax] = d
    gm_axis = min(AXES, key=lambda a: abs(mg[a].gain_margin_db))
    pm_axis = min(AXES, key=lambda a: mg[a].phase_margin_deg)
    gm = mg[gm_axis].gain_margin_db
    pm = mg[pm_axis].phase_margin_deg
    summary = {
        "gain_margin_db": gm,
        "gain_margin_frequency_hz": mg[gm_axis].gain_margin_frequency_hz,
        "gain_margin_axis": gm_axis,
        "lower_gain_margin_db": max(m.lower_gain_margin_db for m in mg.values()),
        "lower_gain_margin_frequency_hz": max(mg.values(), key=lambda m: m.lower_gain_margin_db
                                              ).lower_gain_margin_frequency_hz,
        "upper_gain_margin_db": min(m.upper_gain_margin_db for m in mg.values()),
        "upper_gain_margin_frequency_hz": min(mg.values(), key=lambda m: m.upper_gain_margin_db
                                              ).upper_gain_margin_frequency_hz,
        "phase_margin_deg": pm,
        "phase_margin_frequency_hz": mg[pm_axis].phase_margin_frequency_hz,
        "phase_margin_axis": pm_axis,
        "disk_margin": min(m.disk_margin for m in mg.values()),
        "disk_gain_margin_db": min(m.disk_gain_margin_db for m in mg.values()),
        "disk_phase_margin_deg": min(m.disk_phase_margin_deg for m in mg.values()),
        "peak_sensitivity_db": max(m.peak_sensitivity_db for m in mg.values()),
        "sensitivity_db": np.max(s_db, axis=1).tolist(),
        "stable": True,
        "closed_loop_spectral_radius": cl.spectral_radius,
        "meets_margin_requirements": bool(abs(gm) >= cfg.requirement_gain_margin_db
                                          and pm >= cfg.requirement_phase_margin_deg),
        "description": controller.description,
        "kind": "pid" if controller.axis_shaping else "lti",
        "mimo": controller.is_mimo,
        "axes": axes,
    }
    return ControllerAnalysis(name=controller.name, closed_loop=cl, margins=mg, response=resp,
                              sensitivity_db=s_db, summary=summary)
