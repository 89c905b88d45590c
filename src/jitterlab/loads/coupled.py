"""Array mechanisms integrated together with the flexible structure (open loop, and one step
for a closed loop).

The drum of each wing and the two ends of each blanket's spreader bar on their compensator
rails are mechanism DOFs (inertia, dry friction, elastic paths) integrated in one compiled loop
with the modal coordinates of the coupled vehicle (`jitterlab.modal.ModalModel`): the
structure sees the mechanism forces at every mechanism step, and the mechanisms see the
structure's motion. `wing_mechanisms` describes the HST-type wing (drum, rails, springs,
blanket strips); `build_coupled` accepts any such description.

Equations
---------
Modes j (all of them, rigid-body modes included): q̈_j + 2ζ_jω_j q̇_j + ω_j² q_j = f_j, advanced
by the exact zero-order hold over one step dt (`jitterlab.structure.transient.foh_coefficients`
with the force held, Γ = Γ₀ + Γ₁): no step error for a force held over the step. The named load
DOFs the mechanisms use move as y = C q (C: the model's ``phi_loads`` rows).

Mechanism m (coordinate x_m [m or rad], absolute, inertia m_m) rubs on its mount, which moves
as r_m = R_m·y (plus, for a rail on a boom tip, the boom's thermal growth). An elastic path p
has the stretch

    e_p = u_p(t) + S_p·y − Σ_m g_pm (x_m − R_m·y)

(u_p: prescribed thermal drive; S_p·y: the structural stretch of the path; g_pm: gear ratios,
e.g. the drum radius) and the force F_p = k_p e_p + c_p ė_p. Mechanism m feels
Σ_p g_pm F_p + F_f(v_m − ṙ_m), the friction law of `jitterlab.loads.friction` (Karnopp or
LuGre: the same compiled functions). The structure feels the reactions, as loads on the named
DOFs (then f = Cᵀ loads):

    loads = Σ_p [−F_p (S_p + Σ_m g_pm R_m) + k_fe,p (S_p·y) S_p] − Σ_m F_f,m R_m

where k_fe,p is the part of the path's stiffness that the FE model already has (its blanket
strips join the drum to the spreader bar: only the mechanisms' increment is added, so nothing
is counted twice). A prescribed generalised force G(t) (the booms' thermal end moments)
and an external held force f_ext are added. The system is energy-consistent: the paths store
½ k_p e_p² less ½ k_fe,p (S_p·y)², and a stuck mechanism passes its path forces to its mount.

Step (per dt): drives and prescribed force at t; path forces and friction from the state at t;
the modes by the exact hold; then the mechanisms by semi-implicit Euler (v⁺ = v + dt a,
x⁺ = x + dt v⁺). Karnopp sticking: the body follows its mount exactly (x, v with the mount);
the breakaway test uses the friction that needs, −(applied − m·a_mount) with the mount
acceleration of the last step; a zero crossing of the relative velocity within a step lands on
the mount and the next step decides stick or slip. The momentum such a kinematic step gives
the body, m (v⁺ − v_free), is taken from the mount in the next step, so that momentum is
conserved (without it a chattering rail pumps the structure by O(dt)). A locked mechanism (the 1993 drum brake) is a Karnopp element that never breaks away; a
frictionless one (the 1993 bedsprings) has no friction and reports no slips.

Contract of the step function (for a closed loop)
-------------------------------------------------
``advance(a, s, n_sub, f_hold, acc_loads, acc_x, acc_force)`` (numba ``njit``; callable from
other njit code and from Python):

- ``a`` : `CoupledArrays` (namedtuple of arrays and floats, read only) from `build_coupled` or
  `coupled_from_scenario`; ``a.dt`` is the mechanism step, ``a.Ad`` / ``a.Bd`` the modes'
  exact hold over it, ``a.C`` the mode shapes at ``layout.load_dofs``.
- ``s`` : `CoupledState` (namedtuple of arrays, updated in place): ``t[0]`` time [s], ``q``,
  ``qd`` (n,) modal state (same modes and order as the ModalModel), ``y``/``yd`` the cached
  C q / C q̇, ``x``, ``v`` (n_mech,), bristles ``z``, Karnopp ``stick``, slip bookkeeping and
  ``events`` (rows: mechanism, t_start, t_end, slip size ∫v_r dt, peak |v_r|, change of the
  applied force; up to its capacity, ``n_events[0]`` counts all), ``energy`` (see
  `ENERGY_TERMS`) and ``dissipated`` (n_mech,) by each mechanism's friction [J].
  A caller that changes ``s.q`` / ``s.qd`` itself must call ``refresh_mounts(a, s)`` next.
- ``n_sub`` : int, steps of ``a.dt`` to take (e.g. one control period = n_sub·dt).
- ``f_hold`` : (n,) external generalised force held over the n_sub steps (e.g. the control
  torques Φ_actᵀ u), added to the mechanism reactions and the prescribed G(t). From
  `coupled_from_scenario`, G(t) already holds the booms' thermal end moments (rigid-body
  share zeroed): a closed loop stepping with `advance` must not also apply the loads stage's
  ``force`` history, which is the same open-loop mechanism loads plus those end moments.
  The time ``s.t[0]`` runs on the drive grid (``a.td0`` … warm-up orbits before orbital noon,
  then one orbit; past its end the drive positions hold their last value while their rates keep
  the last segment's, so a caller stays within it): a caller that flies several
  orbits maps its time into that span itself.
- ``acc_loads`` (n_dof,), ``acc_x`` (n_mech,), ``acc_force`` (n_mech,): accumulators, each
  step ADDS the mechanism loads on the named DOFs ``layout.load_dofs`` [N, N·m], each
  mechanism's coordinate relative to its mount x − R y, and its applied (path) force. Divide
  by n_sub for means over the call.

Offers
------
CoupledArrays, CoupledState   the kernel's inputs (namedtuples of arrays)
ENERGY_TERMS                  names of ``CoupledState.energy``
MechanismSpec, PathSpec       one mechanism / one elastic path (pure Python description)
CoupledLayout                 names of a built system
build_coupled(...)            specs + ModalModel + drives -> (CoupledArrays, CoupledState, CoupledLayout)
wing_mechanisms(cfg)          the drum and spreader-bar specs of one BI-STEM wing (`LoadsConfig`)
all_wing_mechanisms(cfgs)     those of every wing, in order
coupled_from_scenario(...)    a scenario + ModalModel -> the built system, warmed up to orbital noon
advance(a, s, n_sub, f_hold, acc_loads, acc_x, acc_force)   the compiled step
refresh_mounts(a, s)          recompute the cached DOF motions after editing q, q̇
stored_energy(a, s)           modal + kinetic + path (+ bristle) energy of a state
run_bins(a, s, n_bins, n_sub, cg, ...)   the compiled orbit driver: period means of loads and rates
blanket_path_stiffness(E·t, W, L)        the blanket's axial stiffness drum -> spreader bar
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
    "all_wing_mechanisms",
    "coupled_from_scenario",
    "advance",
    "refresh_mounts",
    "stored_energy",
    "run_bins",
    "blanket_path_stiffness",
    "MAX_PATH_MECHANISMS",
]

#: Most mechanisms one path joins (a blanket strip: the drum and the two ends of its spreader bar).
MAX_PATH_MECHANISMS = 3

#: Arrays of a built mechanism + structure system (read-only for the kernel).
CoupledArrays = collections.namedtuple("CoupledArrays", [
    "dt",        # float [s] mechanism step
    "Ad",        # (n, 2, 2) exact modal transition over dt
    "Bd",        # (n, 2) exact modal response to a unit generalised force held over dt
    "omega",     # (n,) [rad/s]
    "C",         # (n_dof, n) mode shapes at the named load DOFs the mechanisms use (layout.load_dofs)
    "LS",        # (n_path, n_dof) structural stretch of each path on those DOFs
    "LR",        # (n_mech, n_dof) mount of each mechanism on those DOFs
    "sp_ptr",    # (n_path + 1,) int64 LS in compressed rows: row p is sp_idx/sp_val[sp_ptr[p]:sp_ptr[p+1]]
    "sp_idx",    # int64
    "sp_val",
    "rm_ptr",    # (n_mech + 1,) int64 LR in compressed rows
    "rm_idx",    # int64
    "rm_val",
    "kfe",       # (n_path,) path stiffness already in the FE model
    "pm",        # (n_path, 3) int64 mechanisms of each path (-1: unused)
    "pg",        # (n_path, 3) their gear ratios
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
    "t", "q", "qd", "y", "yd", "x", "v", "z", "stick", "rd_prev", "dp",
    "slipping", "slip", "events", "n_events", "energy", "dissipated",
])

#: Order of ``CoupledState.energy`` [J]: work by the drives and by the external/prescribed
#: generalised forces; dissipated by friction (bristle energy included), by the path dashpots
#: and by the modal damping.
ENERGY_TERMS = ("work_drive", "work_external", "friction", "path_damping", "modal_damping")


@numba.njit(cache=True)
def refresh_mounts(a, s):
    """Recompute the cached DOF motions ``s.y = C q``, ``s.yd = C q̇`` (compiled)."""
    # four DOFs per pass: each DOF's sum runs over the modes in the same order as a plain dot
    # product (the same result to the bit), but the eight sums are independent chains
    n = s.q.shape[0]
    nd = a.C.shape[0]
    c = 0
    while c + 4 <= nd:
        y0 = y1 = y2 = y3 = 0.0
        d0 = d1 = d2 = d3 = 0.0
        for j in range(n):
            q = s.q[j]
            qd = s.qd[j]
            y0 += a.C[c, j] * q
            d0 += a.C[c, j] * qd
            y1 += a.C[c + 1, j] * q
            d1 += a.C[c + 1, j] * qd
            y2 += a.C[c + 2, j] * q
            d2 += a.C[c + 2, j] * qd
            y3 += a.C[c + 3, j] * q
            d3 += a.C[c + 3, j] * qd
        s.y[c] = y0
        s.y[c + 1] = y1
        s.y[c + 2] = y2
        s.y[c + 3] = y3
        s.yd[c] = d0
        s.yd[c + 1] = d1
        s.yd[c + 2] = d2
        s.yd[c + 3] = d3
        c += 4
    while c < nd:
        y = 0.0
        yd = 0.0
        for j in range(n):
            y += a.C[c, j] * s.q[j]
            yd += a.C[c, j] * s.qd[j]
        s.y[c] = y
        s.yd[c] = yd
        c += 1


@numba.njit(cache=True)
def _spdot(ptr, idx, val, i, y):
    acc = 0.0
    for k in range(ptr[i], ptr[i + 1]):
        acc += val[k] * y[idx[k]]
    return acc


@numba.njit(cache=True)
def _drive(a, t):
    nd = a.U.shape[0]
    k = (t - a.td0) / a.tdh
    if k <= 0.0:
        return 0, 0.0
    i = int(k)
    if i >= nd - 1:
        return nd - 2, 1.0
    return i, k - i


@numba.njit(cache=True, nogil=True)
def advance(a, s, n_sub, f_hold, acc_loads, acc_x, acc_force):  # pragma: no cover - compiled
    """Advance mechanisms and modes by `n_sub` steps of ``a.dt`` (see the module docstring)."""
    n = a.omega.shape[0]
    n_dof = a.C.shape[0]
    n_path = a.pk.shape[0]
    n_mech = a.mass.shape[0]
    K = a.pm.shape[1]
    dt = a.dt
    f = np.empty(n)
    fx = np.empty(n)
    lc = np.empty(n_dof)
    F = np.empty(n_path)
    fa = np.empty(n_mech)
    Ffm = np.empty(n_mech)
    vsurf = np.empty(n_mech)
    rm = np.empty(n_mech)
    rdm = np.empty(n_mech)
    for _ in range(n_sub):
        t = s.t[0]
        i, w = _drive(a, t)
        for j in range(n):
            fx[j] = f_hold[j] + a.G[i, j] * (1.0 - w) + a.G[i + 1, j] * w
        for c in range(n_dof):
            lc[c] = 0.0
        for m in range(n_mech):
            fa[m] = 0.0
            rm[m] = _spdot(a.rm_ptr, a.rm_idx, a.rm_val, m, s.y)
            rdm[m] = _spdot(a.rm_ptr, a.rm_idx, a.rm_val, m, s.yd)
        w_drive = 0.0
        d_path = 0.0
        # elastic paths: e = u + S·y − Σ g (x − R·y)
        for p in range(n_path):
            cu = a.pu[p]
            u = 0.0
            ud = 0.0
            if cu >= 0:
                u = a.U[i, cu] * (1.0 - w) + a.U[i + 1, cu] * w
                ud = (a.U[i + 1, cu] - a.U[i, cu]) / a.tdh
            s_p = _spdot(a.sp_ptr, a.sp_idx, a.sp_val, p, s.y)
            e = u + s_p
            ed = ud + _spdot(a.sp_ptr, a.sp_idx, a.sp_val, p, s.yd)
            for k in range(K):
                m = a.pm[p, k]
                if m >= 0:
                    g = a.pg[p, k]
                    e -= g * (s.x[m] - rm[m])
                    ed -= g * (s.v[m] - rdm[m])
            Fp = a.pk[p] * e + a.pc[p] * ed
            F[p] = Fp
            w_drive += Fp * ud * dt
            d_path += a.pc[p] * ed * ed * dt
            # reactions on the structure: −F (S + Σ g R) + k_fe (S·y) S
            cs = -Fp + a.kfe[p] * s_p
            for k in range(a.sp_ptr[p], a.sp_ptr[p + 1]):
                lc[a.sp_idx[k]] += cs * a.sp_val[k]
            for k in range(K):
                m = a.pm[p, k]
                if m >= 0:
                    g = a.pg[p, k]
                    fa[m] += g * Fp
                    for kk in range(a.rm_ptr[m], a.rm_ptr[m + 1]):
                        lc[a.rm_idx[kk]] -= g * Fp * a.rm_val[kk]
        # friction
        for m in range(n_mech):
            cs = a.su[m]
            uds = 0.0
            if cs >= 0:
                uds = (a.U[i + 1, cs] - a.U[i, cs]) / a.tdh
            vsurf[m] = rdm[m] + uds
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
            w_drive += Ff * uds * dt      # a rail moved by its boom's growth works through friction
            # the friction's reaction, and the momentum a Karnopp stick or landing gave the body
            # in the last step (the mount's constraint impulse), back on the mount
            rf = -Ff + s.dp[m] / dt
            s.dp[m] = 0.0
            for kk in range(a.rm_ptr[m], a.rm_ptr[m + 1]):
                lc[a.rm_idx[kk]] += rf * a.rm_val[kk]
            acc_x[m] += s.x[m] - rm[m]
            acc_force[m] += fa[m]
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
        for c in range(n_dof):
            acc_loads[c] += lc[c]
        # generalised force: f = f_ext + G + Cᵀ (loads on the named DOFs)
        for j in range(n):
            f[j] = fx[j]
        for c in range(n_dof):
            l = lc[c]
            if l != 0.0:
                for j in range(n):
                    f[j] += l * a.C[c, j]
        # modes: exact hold over dt; f·Δq is the held force's exact work, so the modal damping
        # follows exactly from the energy change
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
        s.energy[1] += w_ext
        s.energy[4] += w_f - (e_mod1 - e_mod0)
        # mechanisms: semi-implicit Euler; Karnopp stick / landing on the mount
        t1 = t + dt
        for m in range(n_mech):
            s.rd_prev[m] = vsurf[m]
        refresh_mounts(a, s)
        i1, w1 = _drive(a, t1)
        d_fric = 0.0
        for m in range(n_mech):
            ud1 = 0.0
            dus = 0.0
            cs = a.su[m]
            if cs >= 0:
                ud1 = (a.U[i1 + 1, cs] - a.U[i1, cs]) / a.tdh
                dus = (a.U[i1, cs] * (1.0 - w1) + a.U[i1 + 1, cs] * w1) - (a.U[i, cs] * (1.0 - w) + a.U[i + 1, cs] * w)
            vs1 = _spdot(a.rm_ptr, a.rm_idx, a.rm_val, m, s.yd) + ud1
            v0 = s.v[m]
            vr0 = v0 - vsurf[m]
            v_raw = v0 + dt * (fa[m] + Ffm[m]) / a.mass[m]
            v_new = v_raw
            x_new = s.x[m] + dt * v_new
            if a.law[m] == 0:
                if s.stick[m] != 0:
                    # stuck: it moves exactly with its mount
                    v_new = vs1
                    x_new = s.x[m] + (_spdot(a.rm_ptr, a.rm_idx, a.rm_val, m, s.y) - rm[m]) + dus
                elif vr0 != 0.0 and (v_new - vs1) * vr0 <= 0.0:
                    v_new = vs1
                    x_new = s.x[m] + dt * 0.5 * (v0 + vs1)
                    s.stick[m] = 1
                s.dp[m] = a.mass[m] * (v_raw - v_new)
            dm = -Ffm[m] * (0.5 * (v0 + v_new) - 0.5 * (vsurf[m] + vs1)) * dt
            s.dissipated[m] += dm
            d_fric += dm
            s.x[m] = x_new
            s.v[m] = v_new
        s.energy[0] += w_drive
        s.energy[2] += d_fric
        s.energy[3] += d_path
        s.t[0] = t1


def _path_stretch(a, s, p, y):
    t = float(s.t[0])
    i, w = _drive(a, t)
    c = int(a.pu[p])
    u = (a.U[i, c] * (1 - w) + a.U[i + 1, c] * w) if c >= 0 else 0.0
    sp = float(a.LS[p] @ y)
    e = u + sp
    for k in range(a.pm.shape[1]):
        m = int(a.pm[p, k])
        if m >= 0:
            e -= a.pg[p, k] * (s.x[m] - float(a.LR[m] @ y))
    return e, sp


def stored_energy(a, s) -> float:
    """Modal + mechanism kinetic + path potential (less the FE model's own share) + LuGre
    bristle energy of state `s` [J]."""
    q, qd = np.asarray(s.q), np.asarray(s.qd)
    E = 0.5 * float(np.sum(qd**2 + (np.asarray(a.omega) * q) ** 2))
    E += 0.5 * float(np.sum(np.asarray(a.mass) * np.asarray(s.v) ** 2))
    y = np.asarray(a.C) @ q
    for p in range(len(a.pk)):
        e, sp = _path_stretch(a, s, p, y)
        E += 0.5 * a.pk[p] * e * e - 0.5 * a.kfe[p] * sp * sp
    lug = np.asarray(a.law) == 1
    E += 0.5 * float(np.sum(np.asarray(a.fric)[lug, 5] * np.asarray(s.z)[lug] ** 2))
    return E


@numba.njit(cache=True, nogil=True)
def run_bins(a, s, n_bins, n_sub, cg, out_loads, out_x, out_force, out_rate):  # pragma: no cover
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
        advance(a, s, n_sub, zero, out_loads[k], out_x[k], out_force[k])
        for c in range(out_loads.shape[1]):
            out_loads[k, c] *= inv
        for m in range(out_x.shape[1]):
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
    """One elastic path: e = u(t) + S·y − Σ_m gear_m (x_m − R_m·y), force k e + c ė.

    Attributes
    ----------
    name : str
    mechanisms : tuple of (str, float)
        The mechanisms it joins with their gear ratios [m/rad or 1] (at most
        `MAX_PATH_MECHANISMS`).
    stiffness : float [N/m]
    damping : float [N·s/m]
    fe_stiffness : float [N/m]
        The part of `stiffness` on `stretch` that the FE model already has.
    stretch : dict
        Load DOF name -> coefficient of the structural stretch S·y.
    drive : str or None
        Prescribed drive u(t) (name in the drive table).
    """

    name: str
    mechanisms: tuple
    stiffness: float
    damping: float = 0.0
    fe_stiffness: float = 0.0
    stretch: dict = dataclasses.field(default_factory=dict)
    drive: str | None = None


@dataclasses.dataclass(frozen=True)
class CoupledLayout:
    """Names of a built system.

    Attributes
    ----------
    mechanisms, units, paths : tuple of str
    load_dofs : tuple of str
        Named load DOFs the mechanisms act on (structure-stage names): the columns of
        ``acc_loads`` (the mechanism loads on the structure) and the rows of ``CoupledArrays.C``.
    missing_dofs : tuple of str
        Load DOFs the structural model lacks (taken as not moving, their loads not applied).
    merge_gap : ndarray (n_mech,) [s]
        5 % of each mechanism's own period: slips closer than that are one event.
    drives : tuple of str
        Columns of ``CoupledArrays.U``.
    min_slip : ndarray (n_mech,) [m or rad]
        Smallest motion that counts as a slip: 0 for Karnopp; for LuGre twice the bristles'
        elastic range 2 F_s/σ₀ (motion within it is pre-sliding, not sliding).
    """

    mechanisms: tuple
    units: tuple
    paths: tuple
    load_dofs: tuple
    missing_dofs: tuple
    merge_gap: np.ndarray
    drives: tuple
    min_slip: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))

    def slip_events(self, state) -> dict:
        """Mechanism name -> its slips (rows t_start, t_end, size, peak |v_r|, load step),
        merged over `merge_gap` and without pre-sliding (`min_slip`)."""
        from jitterlab.loads.friction import merge_events

        ev = state.events[:min(int(state.n_events[0]), state.events.shape[0])]
        out = {}
        for m, name in enumerate(self.mechanisms):
            rows = merge_events(ev[ev[:, 0] == m][:, 1:], float(self.merge_gap[m]))
            if rows.size and self.min_slip.size:
                rows = rows[np.abs(rows[:, 2]) >= self.min_slip[m]]
            out[name] = rows.reshape(-1, 5)
        return out


def blanket_path_stiffness(axial_stiffness: float, width: float, length: float) -> float:
    """Axial stiffness of a blanket from the drum to the spreader bar, E·t·W / L [N/m] (the FE
    model's strips together: each strip is E·t·(W/n)/L).

    Examples
    --------
    >>> round(blanket_path_stiffness(1.25e5, 2.5, 5.9), 1)
    52966.1
    """
    return axial_stiffness * width / length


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
        Prescribed loads on named DOFs on `drive_t` (e.g. the booms' thermal end moments).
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
        At `t0`: structure at rest, the mechanisms relaxed on their paths, sticking.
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
    if td.ndim != 1 or td.size < 2 or td[1] <= td[0] or not np.allclose(np.diff(td), td[1] - td[0], rtol=1e-9):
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
        if not 1 <= len(pa.mechanisms) <= MAX_PATH_MECHANISMS:
            raise InputError(f"path {pa.name}: expected 1..{MAX_PATH_MECHANISMS} mechanisms")
        for mn, _ in pa.mechanisms:
            if mn not in mnames:
                raise InputError(f"path {pa.name}: unknown mechanism {mn!r}")
        if pa.drive is not None and pa.drive not in dnames:
            raise InputError(f"path {pa.name}: unknown drive {pa.drive!r}")
    nl = len(names)
    LS = np.zeros((len(paths), nl))
    LR = np.zeros((len(mechanisms), nl))
    for i, sp in enumerate(mechanisms):
        for k, c in sp.mount.items():
            LR[i, names.index(k)] += c
    for i, pa in enumerate(paths):
        for k, c in pa.stretch.items():
            LS[i, names.index(k)] += c
    missing: tuple = ()
    if model is not None:
        known = {d: i for i, d in enumerate(model.load_dofs)}
        phi_all = np.asarray(model.phi_loads, dtype=float)
        n = phi_all.shape[1]
        C = np.array([phi_all[known[k]] if k in known else np.zeros(n) for k in names]).reshape(nl, n)
        missing = tuple(k for k in names if k not in known)
        omega = np.asarray(model.omega, dtype=float)
        zeta = np.asarray(model.damping_ratio, dtype=float)
        rigid = np.asarray(model.rigid_mask())
    else:
        n = 0
        C = np.zeros((nl, 0))
        omega = zeta = np.zeros(0)
    G = np.zeros((td.size, n))
    if prescribed is not None and n:
        pre_names, pre_loads = tuple(prescribed[0]), np.asarray(prescribed[1], dtype=float)
        if pre_loads.shape != (td.size, len(pre_names)):
            raise InputError(f"prescribed loads: expected shape ({td.size}, {len(pre_names)}), got {pre_loads.shape}")
        use = [i for i, k in enumerate(pre_names) if k in known]
        if use:
            G = pre_loads[:, use] @ phi_all[[known[pre_names[i]] for i in use]]
        if self_equilibrated:
            G[:, rigid] = 0.0
        missing = missing + tuple(k for k in pre_names if k not in known and k not in missing)
    if n:
        Phi_d, G0, G1 = foh_coefficients(omega, zeta, dt)
        Ad, Bd = np.ascontiguousarray(Phi_d), np.ascontiguousarray(G0 + G1)
    else:
        Ad, Bd = np.zeros((0, 2, 2)), np.zeros((0, 2))
    npth, nm = len(paths), len(mechanisms)
    pm = np.full((npth, MAX_PATH_MECHANISMS), -1, dtype=np.int64)
    pg = np.zeros((npth, MAX_PATH_MECHANISMS))
    for i, pa in enumerate(paths):
        for k, (mn, g) in enumerate(pa.mechanisms):
            pm[i, k] = mnames.index(mn)
            pg[i, k] = g
    pk = np.array([pa.stiffness for pa in paths], dtype=float)
    pc = np.array([pa.damping for pa in paths], dtype=float)
    kfe = np.array([pa.fe_stiffness for pa in paths], dtype=float)
    pu = np.array([dnames.index(pa.drive) if pa.drive is not None else -1 for pa in paths], dtype=np.int64)
    mass = np.array([sp.mass for sp in mechanisms], dtype=float)
    # the mechanisms' own stiffness matrix (structure held): K x = Σ k u g at rest
    Kmm = np.zeros((nm, nm))
    Gp = np.zeros((npth, nm))
    for i in range(npth):
        for k in range(MAX_PATH_MECHANISMS):
            if pm[i, k] >= 0:
                Gp[i, pm[i, k]] += pg[i, k]
    Kmm = Gp.T @ (pk[:, None] * Gp)
    law, count, fric, gaps = [], [], [], []
    for i, sp in enumerate(mechanisms):
        k_m = float(Kmm[i, i])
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
    def csr(A):
        ptr = np.zeros(A.shape[0] + 1, dtype=np.int64)
        idx, val = [], []
        for i, row in enumerate(A):
            nz = np.flatnonzero(row)
            idx += list(nz)
            val += list(row[nz])
            ptr[i + 1] = len(idx)
        return ptr, np.array(idx, dtype=np.int64), np.array(val, dtype=float)

    sp_ptr, sp_idx, sp_val = csr(LS)
    rm_ptr, rm_idx, rm_val = csr(LR)
    arrays = CoupledArrays(dt=float(dt), Ad=Ad, Bd=Bd, omega=np.ascontiguousarray(omega), C=np.ascontiguousarray(C),
                           LS=np.ascontiguousarray(LS), LR=np.ascontiguousarray(LR), sp_ptr=sp_ptr, sp_idx=sp_idx,
                           sp_val=sp_val, rm_ptr=rm_ptr, rm_idx=rm_idx, rm_val=rm_val, kfe=kfe, pm=pm, pg=pg, pk=pk,
                           pc=pc, pu=pu, mass=mass, fric=np.array(fric, dtype=float).reshape(nm, 8),
                           law=np.array(law, dtype=np.int64), count=np.array(count, dtype=np.int64), su=su,
                           td0=float(td[0]), tdh=float(td[1] - td[0]), U=np.ascontiguousarray(U),
                           G=np.ascontiguousarray(G))
    start = float(td[0] if t0 is None else t0)
    u0 = np.array([np.interp(start, td, U[:, c]) if c >= 0 else 0.0 for c in pu])
    x0 = np.linalg.solve(Kmm, Gp.T @ (pk * u0)) if nm else np.zeros(0)
    state = CoupledState(t=np.array([start]), q=np.zeros(n), qd=np.zeros(n), y=np.zeros(nl), yd=np.zeros(nl),
                         x=x0, v=np.zeros(nm), z=np.zeros(nm), stick=(np.asarray(law) != 2).astype(np.int64),
                         rd_prev=np.zeros(nm), dp=np.zeros(nm), slipping=np.zeros(nm, dtype=np.int64), slip=np.zeros((nm, 4)),
                         events=np.zeros((int(event_capacity), 6)), n_events=np.zeros(1, dtype=np.int64),
                         energy=np.zeros(len(ENERGY_TERMS)), dissipated=np.zeros(nm))
    layout = CoupledLayout(mechanisms=tuple(mnames), units=tuple(sp.unit for sp in mechanisms),
                           paths=tuple(pa.name for pa in paths), load_dofs=tuple(names), missing_dofs=missing,
                           merge_gap=np.array(gaps), drives=dnames,
                           min_slip=np.array([2.0 * r[0] / r[5] if lw == 1 else 0.0 for lw, r in zip(law, fric)]))
    return arrays, state, layout


def all_wing_mechanisms(cfgs) -> tuple[list, list]:
    """The mechanism and path specs of every wing (`wing_mechanisms` of each, in `cfgs`' order)."""
    mechs, paths = [], []
    for cfg in cfgs.values():
        m, p = wing_mechanisms(cfg)
        mechs += m
        paths += p
    return mechs, paths


def wing_mechanisms(cfg) -> tuple[list, list]:
    """The drum and spreader-bar mechanisms of one BI-STEM wing (its `LoadsConfig`).

    Kinematics (paper, "Description of Original Solar-Array Mechanisms"): the blankets roll off
    one drum; each blanket's spreader bar hangs on rails at its two boom tips through the
    compensator's tension springs, which with the drum's negator springs set the tension.

    - Drum: the absolute drum angle θ about the drive axis w [rad], inertia ``drum.inertia``;
      its mount is the spar's rotation ψ about w at the drum (``W/drum:rot_*``); bearing friction
      ``static_torque`` / ``kinetic_torque`` (locked with ``brake``). A rotation θ − ψ pays out
      r (θ − ψ) of every blanket (r = ``drum.radius``). A dashpot to the spar gives
      ``drum.damping_ratio`` on the blankets' stiffness.
    - Spreader bar ends (two per blanket): the position ξ of the bar end along the blanket's
      roll-out direction a at each rail [m], inertia half the wing's ``spreader_bar_mass``, friction of
      one rail ``static_force`` / ``kinetic_force`` (none for ``bedsprings``); its mount is the
      rail at its boom tip, which the FE model holds rigidly to the bar's end node
      (``W/B/spreader-bar-inboard|outboard``, a·d_end) and which also moves with the boom's
      thermal length change ΔL. The rail's tension spring (``spring_stiffness``, or the
      ``bedspring_stiffness`` of one tip) pulls the bar end toward the tip: stretch
      ΔL + a·d_end − ξ.
    - Blanket: the FE model's strips (``n_strips`` across the width W, each E·t·(W/n)/L,
      `blanket_path_stiffness`), each joining the drum rim to the (rigid) spreader bar at its
      station y: stretch ξ(y) − (drum station at y along a) − r (θ − ψ) − ΔL_blanket, with
      ξ(y) = (1 − y/W) ξ_inboard + (y/W) ξ_outboard. The FE model already has the strips between
      the drum and the bar it holds rigidly at the tips (``fe_stiffness``): the mechanisms add
      the payout, the bar's sliding and the thermal growth.

    Returns
    -------
    mechanisms : list of MechanismSpec
    paths : list of PathSpec
        Drives ``W/B/boom-inboard``, ``W/B/boom-outboard`` (the booms' length changes ΔL) and
        ``W/B/blanket`` (−ΔL_blanket, the blanket's thermal shortening) [m].
    """
    from jitterlab.loads.mechanisms import blanket_direction, wing_frame

    w = cfg.wing
    drum, comp = cfg.drum, cfg.compensator
    _, width, _ = wing_frame(cfg)
    W, L, r = drum.length, cfg.boom_length, drum.radius
    axes = ("V1", "V2", "V3")
    ns = cfg.blanket_strips
    k_strip = blanket_path_stiffness(cfg.blanket_axial_stiffness, W, L) / ns
    nb = len(cfg.blankets)
    mechs, paths = [], []
    dname = f"{w}/drum"
    rot = {f"{w}/drum:rot_{ax}": float(width[c]) for c, ax in enumerate(axes) if abs(width[c]) > 1e-15}
    fr = None if drum.brake else FrictionParams(static=drum.static_torque, kinetic=drum.kinetic_torque,
                                                stribeck_velocity=drum.stribeck_velocity, stribeck_exponent=1.0)
    mechs.append(MechanismSpec(name=dname, unit="rad", mass=drum.inertia, mount=rot, friction=fr, locked=drum.brake))
    k_theta = nb * ns * k_strip * r * r
    paths.append(PathSpec(name=f"{dname}/damper", mechanisms=((dname, 1.0),), stiffness=0.0,
                          damping=2.0 * drum.damping_ratio * math.sqrt(k_theta * drum.inertia)))
    bedsprings = comp.kind == "bedsprings"
    k_rail = comp.bedspring_stiffness if bedsprings else comp.spring_stiffness
    m_end = 0.5 * cfg.spreader_bar_mass        # each end of the bar on its rail carries half of it
    c_rail = 2.0 * comp.damping_ratio * math.sqrt((k_rail + 0.5 * ns * k_strip) * m_end)
    for bl in cfg.blankets:
        a = blanket_direction(cfg, bl)
        q = f"{w}/{bl}"
        ends = {}
        for edge in ("inboard", "outboard"):
            name = f"{q}/compensator-{edge}"
            ends[edge] = name
            mount = {f"{q}/spreader-bar-{edge}:{ax}": float(a[c]) for c, ax in enumerate(axes)
                     if abs(a[c]) > 1e-15}
            frc = None if bedsprings else FrictionParams(static=comp.static_force, kinetic=comp.kinetic_force,
                                                         stribeck_velocity=comp.stribeck_velocity,
                                                         stribeck_exponent=1.0)
            mechs.append(MechanismSpec(name=name, unit="m", mass=m_end, mount=mount, friction=frc,
                                       surface_drive=f"{q}/boom-{edge}"))
            paths.append(PathSpec(name=f"{name}/spring", mechanisms=((name, 1.0),), stiffness=k_rail,
                                  damping=c_rail, drive=f"{q}/boom-{edge}"))
        wa = np.cross(width, a)
        for j in range(ns):
            lam = (j + 0.5) / ns
            stretch: dict = {}

            def add(key, val, stretch=stretch):
                if abs(val) > 1e-15:
                    stretch[key] = stretch.get(key, 0.0) + val

            for c, ax in enumerate(axes):
                add(f"{q}/spreader-bar-inboard:{ax}", (1.0 - lam) * float(a[c]))
                add(f"{q}/spreader-bar-outboard:{ax}", lam * float(a[c]))
                add(f"{w}/drum:{ax}", -float(a[c]))
                # the drum station at y = λW turns with the spar about its centre (W/2)
                add(f"{w}/drum:rot_{ax}", -(lam - 0.5) * W * float(wa[c]))
            paths.append(PathSpec(name=f"{q}/strip{j}", stiffness=k_strip, fe_stiffness=k_strip, stretch=stretch,
                                  mechanisms=((ends["inboard"], -(1.0 - lam)), (ends["outboard"], -lam), (dname, r)),
                                  drive=f"{q}/blanket"))
    return mechs, paths


def coupled_from_scenario(scenario, model, upstream=None, *, t_start: float | None = 0.0):
    """A scenario + `ModalModel` -> the built mechanism + structure system over its orbit.

    The drives and the prescribed thermal end moments cover the loads stage's span (warm-up
    orbits before orbital noon, then one orbit), from the thermal stage when the scenario has
    one (``upstream["thermal"]`` if it ran), else the paper's quarter sine; the mechanism step
    is ``[loads] friction_step``.

    Parameters
    ----------
    scenario : jitterlab.config.Scenario
    model : jitterlab.modal.ModalModel or None
    upstream : dict, optional
        Stage results already computed (``orbit``, ``thermal``).
    t_start : float or None [s]
        Warm the system up to this time from orbital noon
        (`jitterlab.loads.mechanisms.prepare_coupled`); None: the state at the start of the
        drive grid, the mechanisms relaxed and the structure at rest.

    Returns
    -------
    arrays, state, layout
        As `build_coupled`.
    """
    from jitterlab.loads import scenario_wings
    from jitterlab.loads.mechanisms import build_wings, prepare_coupled

    geom, thermals, cfgs = scenario_wings(scenario, upstream)
    if t_start is not None:
        a, s, lay, _, _ = prepare_coupled(geom, thermals, cfgs, model, t_start=t_start)
        return a, s, lay
    return build_wings(geom, thermals, cfgs, model)
