"""Dry friction with stick-slip: Karnopp (stick band) and LuGre (bristle state) models.

One generalised coordinate x (a translation [m] or a rotation [rad]) of inertia m, tied by a
spring k and a dashpot c to a prescribed drive position x_d(t), rubbing on a surface that moves
at v_s(t):

    m ẍ = k (x_d − x) + c (ẋ_d − ẋ) + F_f,       F_f = friction on the body from the surface

The same kernel is a mass on a moving belt (x_d = 0, v_s = belt speed), a drum on its bearing
driven by thermal growth of the blankets (x = drum angle, v_s = 0), or a spreader bar sliding on
the compensator rails (x = slider position). Units are the caller's: forces become torques and
masses inertias for a rotation.

Friction laws (both with Coulomb + Stribeck + viscous, steady-state curve
g(v) = F_c + (F_s − F_c) exp(−(v/v_s)²), F_ss(v) = g(v) sgn v + σ₂ v):

- Karnopp: |v_r| below a small band (or a sign change of v_r within a step) and
  |applied| ≤ F_s → stick (v_r = 0, friction balances the applied force); otherwise slip with
  F_ss. Velocity zero crossings are caught exactly, so the band may be tiny.
- LuGre: bristle deflection z, ż = v_r − σ₀ |v_r| z / g(v_r),
  F_f = −(σ₀ z + σ₁ ż + σ₂ v_r); the z update is implicit (unconditionally stable).

The kernels are sequential and compiled with numba (``cache=True``): a whole orbit at 1 ms steps
takes well under a second per mechanism (benchmarks/bench_loads.py).

Offers
------
FrictionParams             validated friction law parameters (frozen dataclass)
StickSlipResult            a simulated history with its slip events and energy balance
simulate_stick_slip(...)   run one 1-DOF stick-slip simulation (Karnopp or LuGre)
stribeck_curve(v, p)       steady-state friction force F_ss(v)
belt_stick_slip_analytic(m, k, v_belt, F_s, F_c)   period and amplitude of the classic
                           undamped Coulomb stick-slip of a mass on a belt
merge_events(events, gap)  join slips separated by a short stick
karnopp_friction, lugre_friction   the compiled friction laws (numba), shared with
                           `jitterlab.loads.coupled`

References
----------
Karnopp, D., "Computer simulation of stick-slip friction in mechanical dynamic systems",
J. Dyn. Sys. Meas. Control 107 (1985) 100-103.
Canudas de Wit, C., Olsson, H., Åström, K. J., Lischinsky, P., "A new model for control of
systems with friction", IEEE TAC 40(3) (1995) 419-425.
Popp, K., Stelter, P., "Stick-slip vibrations and chaos", Phil. Trans. R. Soc. A 332 (1990).
Foster, Tinker, Nurre & Till 1995 (the paper): stick-slip of the drums and spreader bars as
the source of the orbital-day disturbances.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from jitterlab.errors import InputError

__all__ = [
    "FrictionParams",
    "StickSlipResult",
    "simulate_stick_slip",
    "stribeck_curve",
    "belt_stick_slip_analytic",
    "merge_events",
    "karnopp_friction",
    "lugre_friction",
    "MODELS",
]

#: Friction models understood by `simulate_stick_slip`.
MODELS = ("karnopp", "lugre")


@dataclasses.dataclass(frozen=True)
class FrictionParams:
    """Parameters of a friction law (forces in N, or torques in N·m for a rotation).

    Attributes
    ----------
    static : float [N]
        Breakaway (static) friction F_s, ≥ kinetic.
    kinetic : float [N]
        Coulomb (kinetic) friction F_c ≥ 0.
    stribeck_velocity : float [m/s]
        v_s of the Stribeck exponential; 0 gives a sharp drop from F_s to F_c (pure
        static/kinetic Coulomb).
    stribeck_exponent : float
        δ of g(v) = F_c + (F_s − F_c) exp(−|v/v_s|^δ): 2 (Gaussian, Canudas de Wit et al.) or
        1 (exponential, Armstrong-Hélouvry). With δ = 1 the curve falls steeply at v → 0, so a
        body driven far slower than v_s still breaks away violently; with δ = 2 it may creep.
    viscous : float [N·s/m]
        σ₂ ≥ 0.
    bristle_stiffness : float [N/m]
        LuGre σ₀ (unused by Karnopp). 0 means "choose": 100 times the spring it acts with.
    bristle_damping : float [N·s/m]
        LuGre σ₁ (unused by Karnopp). Negative means "choose": critical for σ₀ on the inertia.
    stick_band : float [m/s]
        Karnopp band |v_r| < stick_band treated as zero relative velocity (and the LuGre
        threshold above which motion counts as a slip). 0 means "choose": Karnopp 1e-3 v_s
        (or 1e-9), LuGre 0.1 v_s (or 1e-6), since LuGre creeps slowly while it sticks.

    Examples
    --------
    >>> FrictionParams(static=2.0, kinetic=1.0, stribeck_velocity=1e-3).static
    2.0
    >>> FrictionParams(static=1.0, kinetic=2.0)
    Traceback (most recent call last):
    ...
    jitterlab.errors.InputError: friction static: expected a value >= kinetic (2 N), got 1
    """

    static: float
    kinetic: float
    stribeck_velocity: float = 0.0
    stribeck_exponent: float = 2.0
    viscous: float = 0.0
    bristle_stiffness: float = 0.0
    bristle_damping: float = -1.0
    stick_band: float = 0.0

    def __post_init__(self):
        for name in ("static", "kinetic", "stribeck_velocity", "viscous", "bristle_stiffness", "stick_band"):
            val = getattr(self, name)
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val >= 0.0):
                raise InputError(f"friction {name}: expected a finite value >= 0, got {val!r}")
        if not (math.isfinite(self.stribeck_exponent) and 0.5 <= self.stribeck_exponent <= 4.0):
            raise InputError(f"friction stribeck_exponent: expected 0.5..4, got {self.stribeck_exponent!r}")
        if not math.isfinite(self.bristle_damping):
            raise InputError(f"friction bristle_damping: expected a finite value, got {self.bristle_damping!r}")
        if self.static < self.kinetic:
            raise InputError(
                f"friction static: expected a value >= kinetic ({self.kinetic:g} N), got {self.static:g}"
            )


def stribeck_curve(v, p: FrictionParams):
    """Steady-state friction force F_ss(v) = g(v) sgn v + σ₂ v [N] (opposes the motion when
    negated).

    Parameters
    ----------
    v : array_like [m/s]
        Relative sliding velocity.
    p : FrictionParams

    Examples
    --------
    >>> p = FrictionParams(static=2.0, kinetic=1.0, stribeck_velocity=0.1)
    >>> [round(float(x), 3) for x in stribeck_curve([1e-9, 0.1, 10.0], p)]
    [2.0, 1.368, 1.0]
    """
    v = np.asarray(v, dtype=float)
    if p.stribeck_velocity > 0:
        g = p.kinetic + (p.static - p.kinetic) * np.exp(-(np.abs(v / p.stribeck_velocity) ** p.stribeck_exponent))
    else:
        g = np.full_like(v, p.kinetic)
    return g * np.sign(v) + p.viscous * v


@dataclasses.dataclass(frozen=True)
class StickSlipResult:
    """History of one stick-slip simulation.

    Attributes
    ----------
    time : ndarray [s]
        Output times (every `output_step`).
    x, v : ndarray [m, m/s]
        Coordinate and velocity of the body.
    friction : ndarray [N]
        Friction force on the body from the surface (its reaction acts on the surface).
    spring : ndarray [N]
        Spring + dashpot force k (x_d − x) + c (ẋ_d − ẋ) on the body.
    events : ndarray (n, 5)
        One row per slip: t_start [s], t_end [s], slip size ∫v_r dt [m], peak |v_r| [m/s],
        change of the spring force over the slip [N] (the load step the slip puts on the
        structure).
    dissipated : float [J]
        Energy dissipated by friction −∫F_f v_r dt, less the bristle energy still stored (LuGre).
    damper_dissipated : float [J]
        Energy dissipated in the dashpot c.
    work_in : float [J]
        Work done on the system by the drive and the moving surface.
    energy_change : float [J]
        Change of kinetic + spring (+ bristle) energy from start to end.
    model : str
    """

    time: np.ndarray
    x: np.ndarray
    v: np.ndarray
    friction: np.ndarray
    spring: np.ndarray
    events: np.ndarray
    dissipated: float
    damper_dissipated: float
    work_in: float
    energy_change: float
    model: str

    @property
    def n_slips(self) -> int:
        """Number of slip events."""
        return int(self.events.shape[0])


@numba.njit(cache=True)
def _interp(t, tg, yg, j):
    # linear interpolation on a sorted grid; j is a running hint (monotone t)
    n = tg.shape[0]
    if t <= tg[0]:
        return yg[0], 0.0, 0
    if t >= tg[n - 1]:
        return yg[n - 1], 0.0, n - 2
    while j < n - 2 and tg[j + 1] < t:
        j += 1
    h = tg[j + 1] - tg[j]
    s = (yg[j + 1] - yg[j]) / h
    return yg[j] + s * (t - tg[j]), s, j


@numba.njit(cache=True)
def _g(vr, Fs, Fc, vs, delta):
    if vs > 0.0:
        return Fc + (Fs - Fc) * math.exp(-abs(vr / vs) ** delta)
    return Fc


@numba.njit(cache=True)
def karnopp_friction(stick, fa, vr, Fs, Fc, vs, delta, s2):
    """Karnopp friction on the body (compiled; shared by every stick-slip kernel).

    Parameters
    ----------
    stick : bool
        Whether the body sticks to the surface at the start of the step.
    fa : float [N]
        Applied force on the body (everything but friction).
    vr : float [m/s]
        Relative velocity body − surface.
    Fs, Fc, vs, delta, s2 : float
        `FrictionParams` static, kinetic, stribeck_velocity, stribeck_exponent, viscous.

    Returns
    -------
    Ff : float [N]
        Friction on the body: −fa while sticking, ±Fs at breakaway, −F_ss(v_r) while slipping.
    stick : bool
        Whether it still sticks.
    """
    if stick:
        if abs(fa) <= Fs:
            return -fa, True
        return (-Fs if fa > 0.0 else Fs), False
    return -(_g(vr, Fs, Fc, vs, delta) * (1.0 if vr > 0.0 else -1.0) + s2 * vr), False


@numba.njit(cache=True)
def lugre_friction(z, vr, dt, Fs, Fc, vs, delta, s0, s1, s2):
    """LuGre friction on the body with the implicit bristle update over one step (compiled; shared).

    Parameters
    ----------
    z : float [m]
        Bristle deflection at the start of the step.
    vr : float [m/s]
        Relative velocity body − surface.
    dt : float [s]
    Fs, Fc, vs, delta, s0, s1, s2 : float
        Static, kinetic, Stribeck velocity and exponent, σ₀, σ₁, σ₂.

    Returns
    -------
    Ff : float [N]
        −(σ₀ z⁺ + σ₁ ż + σ₂ v_r).
    z_new : float [m]
        z⁺ = (z + dt v_r) / (1 + dt σ₀ |v_r| / g(v_r)) (unconditionally stable).
    """
    gv = _g(vr, Fs, Fc, vs, delta)
    zn = (z + dt * vr) / (1.0 + dt * s0 * abs(vr) / gv)
    zdot = (zn - z) / dt
    return -(s0 * zn + s1 * zdot + s2 * vr), zn


@numba.njit(cache=True)
def _kernel(model, t_drive, x_drive, v_surf, m, k, c, Fs, Fc, vs, delta, s2, s0, s1, band,
            t0, dt, n_steps, out_every, x0, v0):
    n_out = n_steps // out_every + 1
    t_out = np.empty(n_out)
    x_out = np.empty(n_out)
    v_out = np.empty(n_out)
    f_out = np.empty(n_out)
    s_out = np.empty(n_out)
    ev = np.empty((max(16, n_steps // 50 + 16), 5))
    n_ev = 0
    x = x0
    v = v0
    z = 0.0
    j = 0
    jd = 0
    xd, vd, jd = _interp(t0, t_drive, x_drive, jd)
    vsf, _, j = _interp(t0, t_drive, v_surf, j)
    stick = abs(v - vsf) <= band
    slipping = False
    slip_t0 = 0.0
    slip_size = 0.0
    slip_peak = 0.0
    f_break = 0.0
    E_fric = 0.0
    E_damp = 0.0
    W_in = 0.0
    Ff = 0.0
    if model == 1:
        # bristles start in equilibrium with the initial spring force where possible
        fa = k * (xd - x) + c * (vd - v)
        z = min(max(-fa / s0, -Fs / s0), Fs / s0)
        Ff = -s0 * z
    E0 = 0.5 * m * v * v + 0.5 * k * (xd - x) ** 2 + 0.5 * s0 * z * z
    Eb0 = 0.5 * s0 * z * z
    io = 0
    for i in range(n_steps + 1):
        t = t0 + i * dt
        xd, vd, jd = _interp(t, t_drive, x_drive, jd)
        vsf, _, j = _interp(t, t_drive, v_surf, j)
        fa = k * (xd - x) + c * (vd - v)
        vr = v - vsf
        if model == 0:
            Ff, stick = karnopp_friction(stick, fa, vr, Fs, Fc, vs, delta, s2)
        else:
            Ff, z = lugre_friction(z, vr, dt, Fs, Fc, vs, delta, s0, s1, s2)
        if i % out_every == 0:
            t_out[io] = t
            x_out[io] = x
            v_out[io] = v
            f_out[io] = Ff
            s_out[io] = fa
            io += 1
        if i == n_steps:
            break
        # slip bookkeeping
        moving = (not stick) if model == 0 else abs(vr) > band
        if moving and not slipping:
            slipping = True
            slip_t0 = t
            slip_size = 0.0
            slip_peak = 0.0
            f_break = fa
        elif (not moving) and slipping:
            slipping = False
            if n_ev == ev.shape[0]:
                ev2 = np.empty((2 * ev.shape[0], 5))
                ev2[:n_ev] = ev[:n_ev]
                ev = ev2
            ev[n_ev, 0] = slip_t0
            ev[n_ev, 1] = t
            ev[n_ev, 2] = slip_size
            ev[n_ev, 3] = slip_peak
            ev[n_ev, 4] = fa - f_break
            n_ev += 1
        if slipping:
            slip_size += vr * dt
            slip_peak = max(slip_peak, abs(vr))
        # semi-implicit (symplectic) Euler step
        a = (fa + Ff) / m
        v_new = v + dt * a
        x_new = x + dt * v_new
        t1 = t + dt
        vs1, _, j = _interp(t1, t_drive, v_surf, j)
        if model == 0:
            if stick:
                v_new = vs1
                x_new = x + dt * 0.5 * (vsf + vs1)
            elif vr != 0.0 and (v_new - vs1) * vr <= 0.0:
                # relative velocity reached zero within the step: land exactly on the surface
                v_new = vs1
                x_new = x + dt * 0.5 * (v + vs1)
                xd1, vd1, jd = _interp(t1, t_drive, x_drive, jd)
                fa1 = k * (xd1 - x_new) + c * (vd1 - v_new)
                stick = abs(fa1) <= Fs
        # energy bookkeeping with the mid-step velocities
        vm = 0.5 * (v + v_new)
        xdm, vdm, jd = _interp(t + 0.5 * dt, t_drive, x_drive, jd)
        vsm = 0.5 * (vsf + vs1)
        dxd = dt * vdm
        # spring+dashpot force at mid-step does work on the drive side: −f·dx_d
        fam = k * (xdm - 0.5 * (x + x_new)) + c * (vdm - vm)
        W_in += fam * dxd
        W_in += Ff * vsm * dt
        E_fric += -Ff * (vm - vsm) * dt
        E_damp += c * (vdm - vm) ** 2 * dt
        x = x_new
        v = v_new
    if slipping:
        if n_ev == ev.shape[0]:
            ev2 = np.empty((ev.shape[0] + 1, 5))
            ev2[:n_ev] = ev[:n_ev]
            ev = ev2
        ev[n_ev, 0] = slip_t0
        ev[n_ev, 1] = t0 + n_steps * dt
        ev[n_ev, 2] = slip_size
        ev[n_ev, 3] = slip_peak
        ev[n_ev, 4] = fa - f_break
        n_ev += 1
    xd, vd, jd = _interp(t0 + n_steps * dt, t_drive, x_drive, jd)
    E1 = 0.5 * m * v * v + 0.5 * k * (xd - x) ** 2 + 0.5 * s0 * z * z
    return t_out[:io], x_out[:io], v_out[:io], f_out[:io], s_out[:io], ev[:n_ev].copy(), E_fric, E_damp, W_in, E1 - E0, 0.5 * s0 * z * z - Eb0


def simulate_stick_slip(
    t_drive,
    x_drive,
    *,
    mass: float,
    stiffness: float,
    friction: FrictionParams,
    damping: float = 0.0,
    surface_velocity=None,
    model: str = "karnopp",
    dt: float = 1e-3,
    t_start: float | None = None,
    t_end: float | None = None,
    output_step: float | None = None,
    x0: float | None = None,
    v0: float = 0.0,
    merge_gap: float | None = None,
) -> StickSlipResult:
    """Simulate a 1-DOF body with dry friction driven through a spring (see module docstring).

    Parameters
    ----------
    t_drive : array_like (n,) [s]
        Increasing times on which the drive is given (linear interpolation between them).
    x_drive : array_like (n,) [m]
        Drive position x_d(t) at the other end of the spring.
    mass : float [kg]
        Inertia m (kg·m² for a rotation).
    stiffness : float [N/m]
        Spring k (N·m/rad for a rotation).
    friction : FrictionParams
    damping : float [N·s/m]
        Dashpot c in parallel with the spring.
    surface_velocity : array_like (n,) [m/s], optional
        Velocity of the rubbing surface on `t_drive` (a belt); default at rest.
    model : {"karnopp", "lugre"}
    dt : float [s]
        Integration step; must resolve the spring-mass period (and the bristles for LuGre).
    t_start, t_end : float [s], optional
        Simulated span, default the span of `t_drive`.
    output_step : float [s], optional
        Spacing of the returned history (a multiple of `dt`), default `dt`.
    x0, v0 : float [m, m/s]
        Initial state; `x0` defaults to the drive position at `t_start` (spring relaxed).
    merge_gap : float [s], optional
        Slips separated by a stick shorter than this are one event (a body that chatters at
        the end of a slip); default 5 % of the spring-mass period.

    Returns
    -------
    StickSlipResult

    Raises
    ------
    InputError
        Non-positive mass or stiffness, negative damping, unknown model, a step that does not
        resolve the dynamics, or a bad drive grid.

    Examples
    --------
    A 1 kg mass on a 0.1 m/s belt, tied to a wall by a 100 N/m spring, F_s = 2 N, F_c = 1 N:
    it sticks until the spring pulls 2 N, then slips; the period is 2(F_s−F_c)/(k v) plus the
    slip time.

    >>> import numpy as np
    >>> t = np.array([0.0, 20.0]); zero = np.zeros(2); belt = np.full(2, 0.1)
    >>> r = simulate_stick_slip(t, zero, mass=1.0, stiffness=100.0, surface_velocity=belt,
    ...                         friction=FrictionParams(static=2.0, kinetic=1.0), dt=1e-4)
    >>> r.n_slips >= 5, round(float(r.x.max()), 3)
    (True, 0.024)
    """
    if model not in MODELS:
        raise InputError(f"friction model: expected one of {', '.join(map(repr, MODELS))}, got {model!r}")
    for name, val in (("mass", mass), ("stiffness", stiffness)):
        if not (math.isfinite(val) and val > 0):
            raise InputError(f"stick-slip {name}: expected a positive value, got {val!r}")
    if not (math.isfinite(damping) and damping >= 0):
        raise InputError(f"stick-slip damping: expected a value >= 0, got {damping!r}")
    t_drive = np.ascontiguousarray(t_drive, dtype=float)
    x_drive = np.ascontiguousarray(x_drive, dtype=float)
    if t_drive.ndim != 1 or t_drive.size < 2 or x_drive.shape != t_drive.shape or np.any(np.diff(t_drive) <= 0):
        raise InputError("stick-slip drive: expected increasing times (>= 2) and one position per time")
    if surface_velocity is None:
        v_surf = np.zeros_like(t_drive)
    else:
        v_surf = np.ascontiguousarray(surface_velocity, dtype=float)
        if v_surf.shape != t_drive.shape:
            raise InputError("stick-slip surface_velocity: expected one value per drive time")
    t0 = float(t_drive[0] if t_start is None else t_start)
    t1 = float(t_drive[-1] if t_end is None else t_end)
    if not t1 > t0:
        raise InputError(f"stick-slip span: t_end ({t1}) must exceed t_start ({t0})")
    omega = math.sqrt(stiffness / mass)
    if not (dt > 0 and dt * omega < 0.5):
        raise InputError(f"stick-slip dt: expected a step below 0.5/ω = {0.5 / omega:.3g} s, got {dt!r}")
    p = friction
    s0 = p.bristle_stiffness if p.bristle_stiffness > 0 else 1e2 * stiffness
    s1 = p.bristle_damping if p.bristle_damping >= 0 else 2.0 * math.sqrt(s0 * mass)
    if p.stick_band > 0:
        band = p.stick_band
    elif model == "lugre":
        # LuGre creeps (pre-sliding) while "stuck": count motion as a slip above 10 % of v_s
        band = 0.1 * p.stribeck_velocity if p.stribeck_velocity > 0 else 1e-6
    else:
        band = 1e-3 * p.stribeck_velocity if p.stribeck_velocity > 0 else 1e-9
    if model == "lugre":
        wb = math.sqrt(s0 / mass)
        if dt * wb > 0.5 or dt * s1 / mass > 0.5:
            raise InputError(
                f"stick-slip dt: LuGre bristles (σ0={s0:.3g}, σ1={s1:.3g}) need a step below "
                f"{0.5 / max(wb, s1 / mass):.3g} s, got {dt!r}"
            )
    n_steps = int(round((t1 - t0) / dt))
    out_every = max(1, int(round((output_step or dt) / dt)))
    if x0 is None:
        x0 = float(np.interp(t0, t_drive, x_drive))
    res = _kernel(1 if model == "lugre" else 0, t_drive, x_drive, v_surf, float(mass), float(stiffness),
                  float(damping), float(p.static), float(p.kinetic), float(p.stribeck_velocity), float(p.stribeck_exponent), float(p.viscous),
                  float(s0) if model == "lugre" else 0.0, float(s1), float(band), t0, float(dt), n_steps,
                  out_every, float(x0), float(v0))
    t_o, x_o, v_o, f_o, s_o, ev, e_fric, e_damp, w_in, de, e_bristle = res
    ev = merge_events(ev, 0.05 * 2.0 * math.pi / omega if merge_gap is None else merge_gap)
    return StickSlipResult(time=t_o, x=x_o, v=v_o, friction=f_o, spring=s_o, events=ev,
                           dissipated=float(e_fric - e_bristle), damper_dissipated=float(e_damp),
                           work_in=float(w_in), energy_change=float(de), model=model)


def merge_events(events: np.ndarray, gap: float) -> np.ndarray:
    """Merge slip-event rows (see `StickSlipResult.events`) separated by less than `gap` [s].

    Examples
    --------
    >>> ev = np.array([[0.0, 1.0, 0.1, 1.0, 0.5], [1.01, 2.0, 0.2, 2.0, 0.5], [5.0, 6.0, 0.1, 1.0, 0.1]])
    >>> merge_events(ev, 0.1)[:, [0, 1, 2, 3, 4]].tolist()
    [[0.0, 2.0, 0.30000000000000004, 2.0, 1.0], [5.0, 6.0, 0.1, 1.0, 0.1]]
    """
    events = np.asarray(events, dtype=float)
    if events.shape[0] < 2 or gap <= 0:
        return events
    out = [events[0].copy()]
    for row in events[1:]:
        last = out[-1]
        if row[0] - last[1] < gap:
            last[1] = row[1]
            last[2] += row[2]
            last[3] = max(last[3], row[3])
            last[4] += row[4]
        else:
            out.append(row.copy())
    return np.array(out)


def belt_stick_slip_analytic(mass: float, stiffness: float, belt_speed: float, static: float, kinetic: float) -> dict:
    """Closed-form stick-slip cycle of an undamped mass on a belt with static/kinetic Coulomb
    friction (the mass is tied to a fixed wall by a spring).

    Stick: the mass rides the belt from x_stick = (2F_c − F_s)/k to x_s = F_s/k. Slip: harmonic
    motion about x_c = F_c/k of amplitude A = √((x_s − x_c)² + (v/ω)²) starting at x_s with the
    belt speed v; with θ = atan(v/(ω (x_s − x_c))) it lasts (π + 2θ)/ω, swinging through
    x_c ± A, and ends back at the belt speed at x_stick.

    Parameters
    ----------
    mass, stiffness, belt_speed, static, kinetic : float [kg, N/m, m/s, N, N]

    Returns
    -------
    dict
        ``period`` [s], ``stick_time`` [s], ``slip_time`` [s], ``x_stick`` (where sticking
        starts), ``x_min``, ``x_max`` [m], ``amplitude`` (x_max − x_min = 2A) [m].

    References
    ----------
    Popp & Stelter (1990); Den Hartog, *Mechanical Vibrations* (friction-driven oscillations).

    Examples
    --------
    >>> r = belt_stick_slip_analytic(1.0, 100.0, 0.1, 2.0, 1.0)
    >>> round(r["period"], 4), round(r["x_max"], 5)
    (0.6712, 0.02414)
    """
    w = math.sqrt(stiffness / mass)
    xs = static / stiffness
    xc = kinetic / stiffness
    th = math.atan2(belt_speed / w, xs - xc)
    stick = 2.0 * (xs - xc) / belt_speed
    slip = (math.pi + 2.0 * th) / w
    A = math.hypot(xs - xc, belt_speed / w)
    return {"period": stick + slip, "stick_time": stick, "slip_time": slip, "x_stick": 2.0 * xc - xs,
            "x_min": xc - A, "x_max": xc + A, "amplitude": 2.0 * A}
