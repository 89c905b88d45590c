"""Array mechanisms integrated together with the flexible structure (open loop, and one step
for a closed loop).

The drum of each wing and the spreader bar of each blanket are mechanism DOFs (inertia, dry
friction, elastic paths) integrated in one compiled loop with the modal coordinates of the
coupled vehicle (`jitterlab.modal.ModalModel`): the structure sees the mechanism forces at
every mechanism step, and the mechanisms see the structure's motion.

Equations
---------
Modes j (all of them, rigid-body modes included): q̈_j + 2ζ_jω_j q̇_j + ω_j² q_j = f_j, advanced
by the exact zero-order hold over one step dt (`jitterlab.structure.transient.foh_coefficients`
with the force held: Γ = Γ₀ + Γ₁), so the structure has no step error for a held force.

Mechanism m (coordinate x_m [m or rad], absolute, inertia m_m): its mount (the surface it rubs
on) moves as r_m = R_m·q. Each elastic path p of mechanism m has the stretch

    e_p = u_p(t) + S_p·q − g_p (x_m − R_m·q)

(u_p: prescribed thermal drive, S_p·q: the structural stretch of the path beyond the mount,
g_p: gear ratio, e.g. the drum radius) and the force F_p = k_p e_p + c_p ė_p. The mechanism
feels Σ_p g_p F_p + F_f(v_m − ṙ_m − u̇_surface), the friction law of
`jitterlab.loads.friction` (Karnopp or LuGre, the same compiled functions). The structure feels
the reactions, as generalised forces:

    f = f_ext + G(t) + Σ_p [−F_p (S_p + g_p R_m) + k_fe,p (S_p·q) S_p] − Σ_m F_f,m R_m

where k_fe,p is the part of the path stiffness the FE model already has (the blanket strips
join the drum to the spreader bar in the FE model: only the mechanism's increment is added, so
the path is not counted twice) and G(t) is a prescribed generalised force (the thermal
equivalent tip forces). The system is energy-consistent: the path potential is ½ k_p e_p²
less ½ k_fe,p (S_p·q)², and a stuck mechanism passes its path force to its mount.

Step (per dt): drive and prescribed force at t; path forces and friction from the state at t;
the modes by the exact hold; then the mechanism by semi-implicit Euler (v⁺ = v + dt a,
x⁺ = x + dt v⁺). Karnopp sticking: the body follows its mount exactly (v⁺ = ṙ⁺); the friction
needed is −(applied − m·a_mount) with the mount acceleration of the last step; a zero crossing
of the relative velocity within a step lands on the mount and the next step decides stick or
slip. A locked mechanism (the 1993 drum brake) is a Karnopp element that never breaks away; a
frictionless one (the 1993 bedsprings) has no friction and reports no slips.

Contract of the step function (for a closed loop)
-------------------------------------------------
``advance(a, s, n_sub, f_hold, acc_path, acc_mount, acc_x, acc_force)`` (numba ``njit``;
callable from other njit code and from Python):

- ``a`` : `CoupledArrays` (namedtuple of arrays, read only) from `build_coupled` /
  `coupled_from_scenario`; ``a.dt`` is the mechanism step, ``a.Ad``/``a.Bd`` the modes' hold.
- ``s`` : `CoupledState` (namedtuple of arrays, updated in place): ``t[0]`` time [s], ``q``,
  ``qd`` (n,) modal state, ``x``, ``v`` (n_mech,), bristles ``z``, Karnopp ``stick``, the
  mounts' cached ``r = R q`` and ``rd = R q̇``, slip bookkeeping and ``events`` (up to its
  capacity; ``n_events[0]`` counts all; rows: mechanism, t_start, t_end, slip size ∫v_r dt,
  peak |v_r|, change of the applied force), ``energy`` (see `ENERGY_TERMS`) and ``dissipated``
  (n_mech,) by each mechanism's friction [J].
  If the caller changes ``s.q``/``s.qd`` itself, it must call ``refresh_mounts(a, s)`` next.
- ``n_sub`` : int, steps of ``a.dt`` to take (e.g. one control period = n_sub·dt).
- ``f_hold`` : (n,) external generalised force held over the n_sub steps (e.g. the control
  torques Φ_actᵀ u), added to the mechanism reactions and the prescribed G(t).
- ``acc_path`` (n_path,), ``acc_mount`` (n_mech,), ``acc_x`` (n_mech,), ``acc_force``
  (n_mech,): accumulators, each step ADDS its coefficient of the path load vectors, of the
  mount load vectors, the mechanism's relative coordinate x − R q, and its applied force.
  Divide by n_sub for period means. The physical loads on the named load DOFs
  (``layout.load_dofs``) are ``acc_path @ layout.path_loads + acc_mount @ layout.mount_loads``.

Offers
------
CoupledArrays, CoupledState   the kernel's inputs (namedtuples of arrays)
ENERGY_TERMS                  names of ``CoupledState.energy``
MechanismSpec, PathSpec       one mechanism / one elastic path (pure Python description)
CoupledLayout                 names and load vectors of a built system
build_coupled(...)            specs + ModalModel + drives -> (CoupledArrays, CoupledState, CoupledLayout)
wing_mechanisms(cfg, ...)     the drum and compensator specs of one BI-STEM wing (`LoadsConfig`)
coupled_from_scenario(...)    a scenario + ModalModel -> the built system over one orbit
advance(a, s, n_sub, f_hold, acc_path, acc_mount, acc_x, acc_force)   the compiled step
refresh_mounts(a, s)          recompute the cached mount coordinates after editing q, q̇
stored_energy(a, s)           modal + kinetic + path (+ bristle) energy of a state
run_bins(a, s, n_bins, n_sub, ...)   the compiled orbit driver: bin means of loads and rates
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numba
import numpy as np

from jitterlab.errors import InputError
from jitterlab.loads.friction import FrictionParams, karnopp_friction, lugre_friction

__all__ = [
    "CoupledArrays",
    "CoupledState",
    "ENERGY_TERMS",
    "MechanismSpec",
    "PathSpec",
    "CoupledLayout",
    "build_coupled",
    "wing_mechanisms",
    "coupled_from_scenario",
    "advance",
    "refresh_mounts",
    "stored_energy",
    "run_bins",
    "blanket_path_stiffness",
    "blanket_tilt_stiffness",
]

#: Arrays of a built mechanism + structure system (read-only for the kernel).
CoupledArrays = collections.namedtuple("CoupledArrays", [
    "dt",        # float [s] mechanism step
    "Ad",        # (n, 2, 2) exact modal transition over dt
    "Bd",        # (n, 2) exact modal response to a unit generalised force held over dt
    "omega",     # (n,) [rad/s]
    "S",         # (n_path, n) structural stretch rows of the paths
    "kfe",       # (n_path,) path stiffness already in the FE model
    "R",         # (n_mech, n) mount rows
    "pm",        # (n_path,) int64 mechanism of each path
    "pg",        # (n_path,) gear ratio
    "pk",        # (n_path,) stiffness
    "pc",        # (n_path,) damping
    "pu",        # (n_path,) int64 drive column of the path (-1: none)
    "mass",      # (n_mech,)
    "fric",      # (n_mech, 8) Fs, Fc, v_s, delta, sigma2, sigma0, sigma1, band
    "law",       # (n_mech,) int64: 0 Karnopp (a locked one: Fs = inf), 1 LuGre, 2 frictionless
    "count",     # (n_mech,) int64: 1 = record slips
    "su",        # (n_mech,) int64 drive column of the mount surface's own thermal motion (-1: none)
    "td0",       # float [s] first drive time
    "tdh",       # float [s] drive grid step
    "U",         # (n_drive_t, n_drive) drive positions, linear between samples
    "G",         # (n_drive_t, n) prescribed generalised force, linear between samples
])

#: Mutable state of a built system (arrays updated in place by `advance`).
CoupledState = collections.namedtuple("CoupledState", [
    "t", "q", "qd", "x", "v", "z", "stick", "r", "rd", "rd_prev",
    "slipping", "slip", "events", "n_events", "energy", "dissipated",
])

#: Order of ``CoupledState.energy`` [J]: work by the drives and by the external/prescribed
#: generalised forces; dissipated by friction (bristle energy included), by the path dashpots
#: and by the modal damping.
ENERGY_TERMS = ("work_drive", "work_external", "friction", "path_damping", "modal_damping")


@numba.njit(cache=True)
def _dot(A, i, y):
    acc = 0.0
    for j in range(y.shape[0]):
        acc += A[i, j] * y[j]
    return acc


@numba.njit(cache=True)
def refresh_mounts(a, s):
    """Recompute the cached mount coordinates ``s.r = R q``, ``s.rd = R q̇`` (compiled)."""
    for m in range(a.R.shape[0]):
        s.r[m] = _dot(a.R, m, s.q)
        s.rd[m] = _dot(a.R, m, s.qd)


@numba.njit(cache=True)
def _drive(a, t):
    nd = a.U.shape[0]
    h = a.tdh
    k = (t - a.td0) / h
    if k <= 0.0:
        return 0, 0.0
    i = int(k)
    if i >= nd - 1:
        return nd - 2, 1.0
    return i, k - i


@numba.njit(cache=True)
def advance(a, s, n_sub, f_hold, acc_path, acc_mount, acc_x, acc_force):  # pragma: no cover - compiled
    """Advance mechanisms and modes by `n_sub` steps of ``a.dt`` (see the module docstring)."""
    n = a.omega.shape[0]
    n_path = a.pk.shape[0]
    n_mech = a.mass.shape[0]
    dt = a.dt
    f = np.empty(n)
    fx = np.empty(n)
    F = np.empty(n_path)
    sp = np.empty(n_path)
    fa = np.empty(n_mech)
    bm = np.empty(n_mech)
    Ffm = np.empty(n_mech)
    vsurf = np.empty(n_mech)
    ud_s = np.empty(n_mech)
    for _ in range(n_sub):
        t = s.t[0]
        i, w = _drive(a, t)
        # prescribed and external generalised forces (the drive grid's linear interpolation)
        for j in range(n):
            fx[j] = f_hold[j] + a.G[i, j] * (1.0 - w) + a.G[i + 1, j] * w
            f[j] = fx[j]
        for m in range(n_mech):
            fa[m] = 0.0
            bm[m] = 0.0
        w_drive = 0.0
        d_path = 0.0
        for p in range(n_path):
            m = a.pm[p]
            c = a.pu[p]
            u = 0.0
            ud = 0.0
            if c >= 0:
                u = a.U[i, c] * (1.0 - w) + a.U[i + 1, c] * w
                ud = (a.U[i + 1, c] - a.U[i, c]) / a.tdh
            s_p = _dot(a.S, p, s.q)
            sd_p = _dot(a.S, p, s.qd)
            g = a.pg[p]
            e = u + s_p - g * (s.x[m] - s.r[m])
            ed = ud + sd_p - g * (s.v[m] - s.rd[m])
            F[p] = a.pk[p] * e + a.pc[p] * ed
            sp[p] = s_p
            fa[m] += g * F[p]
            bm[m] -= g * F[p]
            w_drive += F[p] * ud * dt
            d_path += a.pc[p] * ed * ed * dt
            acc_path[p] += -F[p] + a.kfe[p] * s_p
        # friction
        for m in range(n_mech):
            cs = a.su[m]
            ud_s[m] = 0.0
            if cs >= 0:
                ud_s[m] = (a.U[i + 1, cs] - a.U[i, cs]) / a.tdh
            vsurf[m] = s.rd[m] + ud_s[m]
            vr = s.v[m] - vsurf[m]
            Fs = a.fric[m, 0]
            Fc = a.fric[m, 1]
            vs = a.fric[m, 2]
            de = a.fric[m, 3]
            s2 = a.fric[m, 4]
            if a.law[m] == 0:
                a_s = (vsurf[m] - s.rd_prev[m]) / dt
                st = s.stick[m] != 0
                Ff, st = karnopp_friction(st, fa[m] - a.mass[m] * a_s, vr, Fs, Fc, vs, de, s2)
                s.stick[m] = 1 if st else 0
                moving = not st
            elif a.law[m] == 1:
                Ff, zn = lugre_friction(s.z[m], vr, dt, Fs, Fc, vs, de, a.fric[m, 5], a.fric[m, 6], s2)
                s.z[m] = zn
                moving = abs(vr) > a.fric[m, 7]
            else:
                Ff = 0.0
                moving = False
            Ffm[m] = Ff
            bm[m] -= Ff
            acc_mount[m] += bm[m]
            acc_x[m] += s.x[m] - s.r[m]
            acc_force[m] += fa[m]
            # slip bookkeeping
            if a.count[m] != 0:
                if moving and s.slipping[m] == 0:
                    s.slipping[m] = 1
                    s.slip[m, 0] = t
                    s.slip[m, 1] = 0.0
                    s.slip[m, 2] = 0.0
                    s.slip[m, 3] = fa[m]
                elif (not moving) and s.slipping[m] != 0:
                    s.slipping[m] = 0
                    k = s.n_events[0]
                    if k < s.events.shape[0]:
                        s.events[k, 0] = m
                        s.events[k, 1] = s.slip[m, 0]
                        s.events[k, 2] = t
                        s.events[k, 3] = s.slip[m, 1]
                        s.events[k, 4] = s.slip[m, 2]
                        s.events[k, 5] = fa[m] - s.slip[m, 3]
                    s.n_events[0] = k + 1
                if s.slipping[m] != 0:
                    s.slip[m, 1] += vr * dt
                    s.slip[m, 2] = max(s.slip[m, 2], abs(vr))
        # generalised force of the paths and the mount reactions
        for p in range(n_path):
            cp = -F[p] + a.kfe[p] * sp[p]
            if cp != 0.0:
                for j in range(n):
                    f[j] += cp * a.S[p, j]
        for m in range(n_mech):
            b = bm[m]
            if b != 0.0:
                for j in range(n):
                    f[j] += b * a.R[m, j]
        # modes: exact hold over dt
        e_mod0 = 0.0
        e_mod1 = 0.0
        w_f = 0.0
        w_ext = 0.0
        for j in range(n):
            x1 = s.q[j]
            x2 = s.qd[j]
            y1 = a.Ad[j, 0, 0] * x1 + a.Ad[j, 0, 1] * x2 + a.Bd[j, 0] * f[j]
            y2 = a.Ad[j, 1, 0] * x1 + a.Ad[j, 1, 1] * x2 + a.Bd[j, 1] * f[j]
            if abs(y1) < 1e-280:
                y1 = 0.0
            if abs(y2) < 1e-280:
                y2 = 0.0
            om2 = a.omega[j] * a.omega[j]
            e_mod0 += 0.5 * (x2 * x2 + om2 * x1 * x1)
            e_mod1 += 0.5 * (y2 * y2 + om2 * y1 * y1)
            w_f += f[j] * (y1 - x1)
            w_ext += fx[j] * (y1 - x1)
            s.q[j] = y1
            s.qd[j] = y2
        # held force: f·Δq is its exact work on the modes, so the modal damping is exact too
        s.energy[1] += w_ext
        s.energy[4] += w_f - (e_mod1 - e_mod0)
        # mechanisms: semi-implicit Euler, Karnopp stick / landing on the mount
        t1 = t + dt
        for m in range(n_mech):
            s.rd_prev[m] = vsurf[m]
        refresh_mounts(a, s)
        i1, w1 = _drive(a, t1)
        d_fric = 0.0
        for m in range(n_mech):
            ud1 = 0.0
            cs = a.su[m]
            if cs >= 0:
                ud1 = (a.U[i1 + 1, cs] - a.U[i1, cs]) / a.tdh
            vs1 = s.rd[m] + ud1
            v0 = s.v[m]
            vr0 = v0 - vsurf[m]
            v_new = v0 + dt * (fa[m] + Ffm[m]) / a.mass[m]
            x_new = s.x[m] + dt * v_new
            if a.law[m] == 0:
                if s.stick[m] != 0:
                    v_new = vs1
                    x_new = s.x[m] + dt * 0.5 * (vsurf[m] + vs1)
                elif vr0 != 0.0 and (v_new - vs1) * vr0 <= 0.0:
                    v_new = vs1
                    x_new = s.x[m] + dt * 0.5 * (v0 + vs1)
                    s.stick[m] = 1
            dm = -Ffm[m] * (0.5 * (v0 + v_new) - 0.5 * (vsurf[m] + vs1)) * dt
            s.dissipated[m] += dm
            d_fric += dm
            s.x[m] = x_new
            s.v[m] = v_new
        s.energy[0] += w_drive
        s.energy[2] += d_fric
        s.energy[3] += d_path
        s.t[0] = t1


def stored_energy(a, s) -> float:
    """Modal + mechanism kinetic + path potential (less the FE's own share) + LuGre bristle
    energy of state `s` [J]."""
    q, qd = np.asarray(s.q), np.asarray(s.qd)
    E = 0.5 * float(np.sum(qd**2 + (np.asarray(a.omega) * q) ** 2))
    E += 0.5 * float(np.sum(np.asarray(a.mass) * np.asarray(s.v) ** 2))
    t = float(s.t[0])
    i, w = _drive(a, t)
    for p in range(len(a.pk)):
        m = int(a.pm[p])
        c = int(a.pu[p])
        u = (a.U[i, c] * (1 - w) + a.U[i + 1, c] * w) if c >= 0 else 0.0
        sp = float(a.S[p] @ q)
        e = u + sp - a.pg[p] * (s.x[m] - float(a.R[m] @ q))
        E += 0.5 * a.pk[p] * e * e - 0.5 * a.kfe[p] * sp * sp
    lug = np.asarray(a.law) == 1
    E += 0.5 * float(np.sum(np.asarray(a.fric)[lug, 5] * np.asarray(s.z)[lug] ** 2))
    return E


@numba.njit(cache=True)
def run_bins(a, s, n_bins, n_sub, cg, out_path, out_mount, out_x, out_force, out_rate):  # pragma: no cover
    """Advance `n_bins` periods of `n_sub` steps with no external force, storing per period the
    means of the accumulators (`advance`) and the mean c.g. rates ``cg @ Δq / (n_sub dt)``
    (exact period means of ``cg @ q̇``) (compiled)."""
    n = s.q.shape[0]
    zero = np.zeros(n)
    q0 = np.empty(n)
    inv = 1.0 / n_sub
    for k in range(n_bins):
        for j in range(n):
            q0[j] = s.q[j]
        advance(a, s, n_sub, zero, out_path[k], out_mount[k], out_x[k], out_force[k])
        for p in range(out_path.shape[1]):
            out_path[k, p] *= inv
        for m in range(out_mount.shape[1]):
            out_mount[k, m] *= inv
            out_x[k, m] *= inv
            out_force[k, m] *= inv
        for r in range(cg.shape[0]):
            acc = 0.0
            for j in range(n):
                acc += cg[r, j] * (s.q[j] - q0[j])
            out_rate[k, r] = acc / (n_sub * a.dt)


@dataclasses.dataclass(frozen=True)
class MechanismSpec:
    """One mechanism DOF.

    Attributes
    ----------
    name : str
    unit : str
        ``"rad"`` (a rotation: forces are torques) or ``"m"``.
    mass : float [kg or kg·m²]
    mount : dict
        Load DOF name -> coefficient: the mount (the surface it rubs on) moves as
        Σ coefficient × (that DOF's displacement).
    friction : FrictionParams or None
        None: frictionless (an elastic element, no slips).
    locked : bool
        Locked to its mount (a brake): a Karnopp element that never breaks away.
    surface_drive : str or None
        Drive whose rate is the mount surface's own (thermal) velocity.
    """

    name: str
    unit: str
    mass: float
    mount: dict
    friction: FrictionParams | None = None
    locked: bool = False
    surface_drive: str | None = None


@dataclasses.dataclass(frozen=True)
class PathSpec:
    """One elastic path of a mechanism: e = u(t) + S·q − gear (x − R·q), force k e + c ė.

    Attributes
    ----------
    name, mechanism : str
    stiffness : float [N/m]
    gear : float [m/rad or 1]
    damping : float [N·s/m]
    fe_stiffness : float [N/m]
        The part of `stiffness` on `stretch` that the FE model already has.
    stretch : dict
        Load DOF name -> coefficient of the structural stretch S·q.
    drive : str or None
        Prescribed drive u(t) (name in the drive table).
    """

    name: str
    mechanism: str
    stiffness: float
    gear: float = 1.0
    damping: float = 0.0
    fe_stiffness: float = 0.0
    stretch: dict = dataclasses.field(default_factory=dict)
    drive: str | None = None


@dataclasses.dataclass(frozen=True)
class CoupledLayout:
    """Names and load vectors of a built system.

    Attributes
    ----------
    mechanisms, units, paths : tuple of str
    load_dofs : tuple of str
        Named load DOFs the mechanisms act on (structure-stage names).
    path_loads : ndarray (n_path, n_load)
        Loads per unit of a path's accumulator (``acc_path``).
    mount_loads : ndarray (n_mech, n_load)
        Loads per unit of a mount accumulator (``acc_mount``).
    missing_dofs : tuple of str
        Load DOFs the structural model lacks (taken as not moving, their loads not applied).
    merge_gap : ndarray (n_mech,) [s]
        5 % of each mechanism's own period: slips closer than that are one event.
    drives : tuple of str
        Columns of ``CoupledArrays.U``.
    """

    mechanisms: tuple
    units: tuple
    paths: tuple
    load_dofs: tuple
    path_loads: np.ndarray
    mount_loads: np.ndarray
    missing_dofs: tuple
    merge_gap: np.ndarray
    drives: tuple

    def loads(self, acc_path, acc_mount) -> np.ndarray:
        """Loads on `load_dofs` from accumulated coefficients (..., n_path), (..., n_mech)."""
        return np.asarray(acc_path) @ self.path_loads + np.asarray(acc_mount) @ self.mount_loads


def blanket_path_stiffness(axial_stiffness: float, width: float, length: float) -> float:
    """Axial stiffness of a blanket from the drum to the spreader bar, E·t·W / L [N/m] (the FE
    model's strips together: each strip is E·t·(W/n)/L).

    Examples
    --------
    >>> round(blanket_path_stiffness(1.25e5, 2.5, 5.9), 1)
    52966.1
    """
    return axial_stiffness * width / length


def blanket_tilt_stiffness(axial_stiffness: float, width: float, length: float, n_strips: int) -> float:
    """Stiffness of the blanket against an in-plane tilt of the spreader bar, per unit of the
    inboard end's displacement x (the outboard end −x): Σ_j k_strip (1 − 2 y_j / W)² with the
    FE model's strips at y_j = (j + ½) W / n, k_strip = E·t·(W/n)/L [N/m].

    Examples
    --------
    >>> round(blanket_tilt_stiffness(1.25e5, 2.5, 5.9, 4), 1)
    16551.9
    """
    y = (np.arange(n_strips) + 0.5) * width / n_strips
    return float(np.sum(axial_stiffness * width / n_strips / length * (1.0 - 2.0 * y / width) ** 2))


def _friction_row(spec: MechanismSpec, model: str, k_mech: float, dt: float):
    """(law, count, [Fs, Fc, v_s, δ, σ₂, σ₀, σ₁, band]) of one mechanism."""
    if spec.locked:
        return 0, 0, [math.inf, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    p = spec.friction
    if p is None:
        return 2, 0, [0.0] * 8
    if model == "lugre":
        s0 = p.bristle_stiffness if p.bristle_stiffness > 0 else 1e2 * k_mech
        s1 = p.bristle_damping if p.bristle_damping >= 0 else 2.0 * math.sqrt(s0 * spec.mass)
        band = p.stick_band if p.stick_band > 0 else (0.1 * p.stribeck_velocity if p.stribeck_velocity > 0 else 1e-6)
        wb = math.sqrt(s0 / spec.mass)
        if dt * wb > 0.5 or dt * s1 / spec.mass > 0.5:
            raise InputError(f"[loads] friction_step: LuGre bristles of {spec.name} (σ0={s0:.3g}, σ1={s1:.3g}) need a "
                             f"step below {0.5 / max(wb, s1 / spec.mass):.3g} s, got {dt!r}")
        return 1, 1, [p.static, p.kinetic, p.stribeck_velocity, p.stribeck_exponent, p.viscous, s0, s1, band]
    band = p.stick_band if p.stick_band > 0 else (1e-3 * p.stribeck_velocity if p.stribeck_velocity > 0 else 1e-9)
    return 0, 1, [p.static, p.kinetic, p.stribeck_velocity, p.stribeck_exponent, p.viscous, 0.0, 0.0, band]


def build_coupled(mechanisms, paths, model, dt: float, drive_t, drives: dict, *, prescribed=None,
                  friction_model: str = "karnopp", t0: float | None = None, self_equilibrated: bool = True,
                  event_capacity: int = 200_000):
    """Build the kernel's arrays and initial state (pure Python).

    Parameters
    ----------
    mechanisms : sequence of MechanismSpec
    paths : sequence of PathSpec
    model : jitterlab.modal.ModalModel or None
        The coupled structure (None: a rigid, motionless structure: the one-way mechanisms).
    dt : float [s]
        Mechanism step.
    drive_t : array_like (nd,) [s]
        Uniform drive grid.
    drives : dict
        Drive name -> (nd,) positions [m] (linear between samples).
    prescribed : (names, loads (nd, k)), optional
        Prescribed loads on named DOFs on `drive_t` (e.g. thermal tip forces).
    friction_model : {"karnopp", "lugre"}
    t0 : float [s], optional
        Start time (default ``drive_t[0]``).
    self_equilibrated : bool
        Zero the rigid-body modes' share of the prescribed loads (internal loads whose
        reactions are not load DOFs, as in `jitterlab.loads.transition`).
    event_capacity : int
        Slip events stored (all are counted).

    Returns
    -------
    arrays : CoupledArrays
    state : CoupledState
        At `t0`: structure at rest, each mechanism relaxed on its paths, sticking.
    layout : CoupledLayout

    Raises
    ------
    InputError
        A step that does not resolve a mechanism, a bad drive grid, an unknown drive or
        mechanism name.
    """
    from jitterlab.structure.transient import foh_coefficients

    mechanisms = list(mechanisms)
    paths = list(paths)
    if friction_model not in ("karnopp", "lugre"):
        raise InputError(f"friction model: expected 'karnopp' or 'lugre', got {friction_model!r}")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"[loads] friction_step: expected a positive step, got {dt!r}")
    td = np.asarray(drive_t, dtype=float)
    if td.ndim != 1 or td.size < 2 or not np.allclose(np.diff(td), td[1] - td[0], rtol=1e-9, atol=1e-12) \
            or td[1] <= td[0]:
        raise InputError("mechanism drives: expected a uniform, increasing time grid (>= 2 samples)")
    dnames = tuple(drives)
    U = np.column_stack([np.asarray(drives[d], dtype=float) for d in dnames]) if dnames else np.zeros((td.size, 0))
    if U.shape[0] != td.size:
        raise InputError("mechanism drives: expected one value per drive time")
    mnames = [m.name for m in mechanisms]
    names: list = []
    for sp in mechanisms:
        names += [k for k in sp.mount if k not in names]
    for pa in paths:
        names += [k for k in pa.stretch if k not in names]
        if pa.mechanism not in mnames:
            raise InputError(f"path {pa.name}: unknown mechanism {pa.mechanism!r}")
        if pa.drive is not None and pa.drive not in dnames:
            raise InputError(f"path {pa.name}: unknown drive {pa.drive!r}")
    pre_names, pre_loads = (tuple(prescribed[0]), np.asarray(prescribed[1], dtype=float)) if prescribed else ((), None)
    nl = len(names)
    LS = np.zeros((len(paths), nl))
    LR = np.zeros((len(mechanisms), nl))
    for i, sp in enumerate(mechanisms):
        for k, c in sp.mount.items():
            LR[i, names.index(k)] += c
    for i, pa in enumerate(paths):
        for k, c in pa.stretch.items():
            LS[i, names.index(k)] += c
    if model is not None:
        known = {d: i for i, d in enumerate(model.load_dofs)}
        phi_all = np.asarray(model.phi_loads, dtype=float)
        n = phi_all.shape[1]
        Phi = np.array([phi_all[known[k]] if k in known else np.zeros(n) for k in names]).reshape(nl, n)
        missing = tuple(k for k in names if k not in known)
        omega = np.asarray(model.omega, dtype=float)
        zeta = np.asarray(model.damping_ratio, dtype=float)
        rigid = np.asarray(model.rigid_mask())
    else:
        n = 0
        Phi = np.zeros((nl, 0))
        missing = ()
        omega = zeta = np.zeros(0)
        rigid = np.zeros(0, dtype=bool)
    S = LS @ Phi
    R = LR @ Phi
    if pre_loads is not None and n:
        if pre_loads.shape != (td.size, len(pre_names)):
            raise InputError(f"prescribed loads: expected shape ({td.size}, {len(pre_names)}), got {pre_loads.shape}")
        known = {d: i for i, d in enumerate(model.load_dofs)}
        use = [i for i, k in enumerate(pre_names) if k in known]
        G = pre_loads[:, use] @ phi_all[[known[pre_names[i]] for i in use]] if use else np.zeros((td.size, n))
        if self_equilibrated:
            G[:, rigid] = 0.0
        missing = missing + tuple(k for k in pre_names if k not in known and k not in missing)
    else:
        G = np.zeros((td.size, n))
    if n:
        Phi_d, G0, G1 = foh_coefficients(omega, zeta, dt)
        Ad, Bd = np.ascontiguousarray(Phi_d), np.ascontiguousarray(G0 + G1)
    else:
        Ad, Bd = np.zeros((0, 2, 2)), np.zeros((0, 2))
    # mechanism rows
    pm = np.array([mnames.index(pa.mechanism) for pa in paths], dtype=np.int64)
    pg = np.array([pa.gear for pa in paths], dtype=float)
    pk = np.array([pa.stiffness for pa in paths], dtype=float)
    pc = np.array([pa.damping for pa in paths], dtype=float)
    kfe = np.array([pa.fe_stiffness for pa in paths], dtype=float)
    pu = np.array([dnames.index(pa.drive) if pa.drive is not None else -1 for pa in paths], dtype=np.int64)
    mass = np.array([sp.mass for sp in mechanisms], dtype=float)
    law, count, fric, gaps = [], [], [], []
    for i, sp in enumerate(mechanisms):
        k_m = float(np.sum((pg**2 * pk)[pm == i]))
        if not (sp.mass > 0 and k_m > 0):
            raise InputError(f"mechanism {sp.name}: expected a positive inertia and path stiffness")
        wm = math.sqrt(k_m / sp.mass)
        if dt * wm >= 0.5:
            raise InputError(f"[loads] friction_step: {sp.name} (ω = {wm:.3g} rad/s) needs a step below "
                             f"{0.5 / wm:.3g} s, got {dt!r}")
        lw, ct, row = _friction_row(sp, friction_model, k_m, dt)
        law.append(lw)
        count.append(ct)
        fric.append(row)
        gaps.append(0.05 * 2.0 * math.pi / wm)
    su = np.array([dnames.index(sp.surface_drive) if sp.surface_drive else -1 for sp in mechanisms], dtype=np.int64)
    arrays = CoupledArrays(dt=float(dt), Ad=Ad, Bd=Bd, omega=np.ascontiguousarray(omega), S=np.ascontiguousarray(S),
                           kfe=kfe, R=np.ascontiguousarray(R), pm=pm, pg=pg, pk=pk, pc=pc, pu=pu, mass=mass,
                           fric=np.array(fric, dtype=float).reshape(len(mechanisms), 8),
                           law=np.array(law, dtype=np.int64), count=np.array(count, dtype=np.int64), su=su,
                           td0=float(td[0]), tdh=float(td[1] - td[0]), U=np.ascontiguousarray(U),
                           G=np.ascontiguousarray(G))
    start = float(td[0] if t0 is None else t0)
    nm = len(mechanisms)
    # each mechanism relaxed on its paths at the start: Σ g k (u − g x) = 0
    u0 = np.array([np.interp(start, td, U[:, c]) if c >= 0 else 0.0 for c in pu])
    x0 = np.zeros(nm)
    for i in range(nm):
        sel = pm == i
        x0[i] = float(np.sum(pg[sel] * pk[sel] * u0[sel]) / np.sum(pg[sel] ** 2 * pk[sel]))
    state = CoupledState(t=np.array([start]), q=np.zeros(n), qd=np.zeros(n), x=x0, v=np.zeros(nm), z=np.zeros(nm),
                         stick=(np.asarray(law) != 2).astype(np.int64), r=np.zeros(nm), rd=np.zeros(nm),
                         rd_prev=np.zeros(nm), slipping=np.zeros(nm, dtype=np.int64), slip=np.zeros((nm, 4)),
                         events=np.zeros((int(event_capacity), 6)), n_events=np.zeros(1, dtype=np.int64),
                         energy=np.zeros(len(ENERGY_TERMS)), dissipated=np.zeros(nm))
    layout = CoupledLayout(mechanisms=tuple(mnames), units=tuple(sp.unit for sp in mechanisms),
                           paths=tuple(pa.name for pa in paths), load_dofs=tuple(names), path_loads=LS,
                           mount_loads=LR, missing_dofs=missing, merge_gap=np.array(gaps), drives=dnames)
    return arrays, state, layout


def wing_mechanisms(cfg) -> tuple[list, list]:
    """The drum and compensator mechanisms of one BI-STEM wing (its `LoadsConfig`).

    Drum (one per wing): the absolute drum angle θ about the drive axis w [rad], inertia
    ``drum.inertia``, mount = the spar's rotation about w at the drum (``W/drum:rot_*``), bearing
    friction ``static_torque``/``kinetic_torque`` (locked with ``brake``). One path per blanket b
    with gear r (``drum.radius``: a rotation θ − ψ pays out r(θ − ψ) of every blanket), drive
    u_b = (mean growth of b's two booms) − (growth of the blanket) and structural stretch
    a_b·(d_spreader-bar-mid − d_drum) (a_b the blanket's roll-out direction). Its stiffness is
    the blanket's own, E·t·W/L (`blanket_path_stiffness`, exactly the FE strips' total, which the
    FE model already has: ``fe_stiffness``). With the ``rails`` compensator the spreader bar's
    rollers do not slide symmetrically, since the free drum lets the tension change by at most
    τ_s/(n_b r) per blanket (1 N for HST) while the two rails hold 2 F_s (4 N); with
    ``bedsprings`` the blanket pulls the bar through the bedsprings of its two tips, in series
    (1/k = 1/k_blanket + 1/(2 k_bedspring); the bar's own mode, ≈20 Hz for HST, is condensed).
    The dashpot gives ``drum.damping_ratio`` of the drum on its paths.

    Compensator (one per blanket): the spreader bar's in-plane tilt on its rails, x [m] = the
    inboard end's displacement along a_b (the outboard end −x), inertia 2 ``slider_mass``, friction
    of the two rails 2 ``static_force`` / 2 ``kinetic_force`` (none for ``bedsprings``); mount =
    the rails at the boom tips, ½ a_b·(d_inboard-tip − d_outboard-tip), which also move with the
    booms' differential thermal growth x_d = (ΔL_inboard − ΔL_outboard)/2. Two paths: the
    compensator springs of the two rails (2 ``spring_stiffness``, or 2 ``bedspring_stiffness``)
    from the rails' anchors (drive x_d) to the bar; and the blanket, which resists the tilt
    against the drum (`blanket_tilt_stiffness`, in the FE model), stretch = the bar ends relative
    to the drum's root stations (the spar's in-plane rotation × W/2). The dashpot gives
    ``compensator.damping_ratio`` on the springs and blanket together.

    Returns
    -------
    mechanisms : list of MechanismSpec
    paths : list of PathSpec
        Drive names ``W/B/u`` (blanket path) and ``W/B/xd`` (differential boom growth).
    """
    from jitterlab.loads.mechanisms import blanket_direction, wing_frame

    w = cfg.wing
    drum, comp = cfg.drum, cfg.compensator
    ell, width, n = wing_frame(cfg)
    W, L, r = drum.length, cfg.boom_length, drum.radius
    axes = ("V1", "V2", "V3")
    k_bl = blanket_path_stiffness(cfg.blanket_axial_stiffness, W, L)
    k_tilt = blanket_tilt_stiffness(cfg.blanket_axial_stiffness, W, L, cfg.blanket_strips)
    nb = len(cfg.blankets)
    if comp.kind == "bedsprings":
        k_path = 1.0 / (1.0 / k_bl + 1.0 / (2.0 * comp.bedspring_stiffness))
        k_spring = 2.0 * comp.bedspring_stiffness
    else:
        k_path = k_bl
        k_spring = 2.0 * comp.spring_stiffness
    mechs, paths = [], []
    rot = {f"{w}/drum:rot_{ax}": float(width[c]) for c, ax in enumerate(axes) if abs(width[c]) > 1e-15}
    fr = None if drum.brake else FrictionParams(static=drum.static_torque, kinetic=drum.kinetic_torque,
                                                stribeck_velocity=drum.stribeck_velocity, stribeck_exponent=1.0)
    mechs.append(MechanismSpec(name=f"{w}/drum", unit="rad", mass=drum.inertia, mount=rot, friction=fr,
                               locked=drum.brake))
    k_theta = nb * r * r * k_path
    c_drum = 2.0 * drum.damping_ratio * math.sqrt(k_theta * drum.inertia) / (nb * r * r)
    m_bar = 2.0 * comp.slider_mass
    for bl in cfg.blankets:
        a = blanket_direction(cfg, bl)
        q = f"{w}/{bl}"
        stretch = {}
        for c, ax in enumerate(axes):
            if abs(a[c]) > 1e-15:
                stretch[f"{q}/spreader-bar-mid:{ax}"] = float(a[c])
                stretch[f"{w}/drum:{ax}"] = -float(a[c])
        paths.append(PathSpec(name=f"{q}/blanket", mechanism=f"{w}/drum", stiffness=k_path, gear=r, damping=c_drum,
                              fe_stiffness=k_bl, stretch=stretch, drive=f"{q}/u"))
        mount = {}
        for c, ax in enumerate(axes):
            if abs(a[c]) > 1e-15:
                mount[f"{q}/boom-inboard-tip:{ax}"] = 0.5 * float(a[c])
                mount[f"{q}/boom-outboard-tip:{ax}"] = -0.5 * float(a[c])
        # the drum's root stations: D = ½ a·(θ × (r_in − r_out)) = (W/2) (w × a)·θ with r_in − r_out = −W w
        wa = np.cross(width, a)
        tilt = dict(mount)
        for c, ax in enumerate(axes):
            if abs(wa[c]) > 1e-15:
                tilt[f"{w}/drum:rot_{ax}"] = tilt.get(f"{w}/drum:rot_{ax}", 0.0) + 0.5 * W * float(wa[c])
        name = f"{q}/compensator"
        frc = None if comp.kind == "bedsprings" else FrictionParams(
            static=2.0 * comp.static_force, kinetic=2.0 * comp.kinetic_force,
            stribeck_velocity=comp.stribeck_velocity, stribeck_exponent=1.0)
        mechs.append(MechanismSpec(name=name, unit="m", mass=m_bar, mount=mount, friction=frc,
                                   surface_drive=f"{q}/xd"))
        c_comp = 2.0 * comp.damping_ratio * math.sqrt((k_spring + k_tilt) * m_bar)
        paths.append(PathSpec(name=f"{q}/compensator-springs", mechanism=name, stiffness=k_spring, gear=1.0,
                              damping=c_comp, drive=f"{q}/xd"))
        paths.append(PathSpec(name=f"{q}/blanket-tilt", mechanism=name, stiffness=k_tilt, gear=-1.0,
                              fe_stiffness=k_tilt, stretch=tilt))
    return mechs, paths


def coupled_from_scenario(scenario, model, upstream=None, *, dt: float | None = None):
    """A scenario + `ModalModel` -> the built mechanism + structure system over its orbit.

    The drives and the prescribed thermal tip forces cover the loads stage's span (warm-up
    orbits before orbital noon, then one orbit), from the thermal stage when the scenario has
    one (``upstream["thermal"]`` if it ran), else the paper's quarter sine.

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
    model : jitterlab.modal.ModalModel or None
    upstream : dict, optional
        Stage results already computed (``orbit``, ``thermal``).
    dt : float [s], optional
        Mechanism step (default ``[loads] friction_step``).

    Returns
    -------
    arrays, state, layout
        As `build_coupled`; the state at the start of the drive grid.
    """
    from jitterlab.loads import _thermal
    from jitterlab.loads.config import loads_problem
    from jitterlab.loads.mechanisms import mechanism_drives
    from jitterlab.orbit import scenario_orbit_geometry
    from jitterlab.spacecraft import wings

    upstream = upstream or {}
    geom = getattr(upstream.get("orbit"), "geometry", None) or scenario_orbit_geometry(scenario)
    cfgs = {w: loads_problem(scenario, w) for w in wings(scenario.require("spacecraft"))}
    thermals = _thermal(scenario, upstream, geom, cfgs)
    cfg0 = next(iter(cfgs.values()))
    td, drives, prescribed = mechanism_drives(geom, thermals, cfgs)
    mechs, paths = [], []
    for cfg in cfgs.values():
        m, p = wing_mechanisms(cfg)
        mechs += m
        paths += p
    return build_coupled(mechs, paths, model, cfg0.friction_step if dt is None else dt, td, drives,
                         prescribed=prescribed, friction_model=cfg0.friction_model)
