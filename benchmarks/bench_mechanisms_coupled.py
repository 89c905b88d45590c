"""Benchmark: the array mechanisms integrated with the flexible structure over one orbit, against
the one-way version and against scipy's solve_ivp on the same equations.

Work (coupled): `jitterlab.loads.mechanisms.simulate_mechanisms` with the hst-1990 coupled
`ModalModel` (86 modes, rigid ones included), 10 mechanisms (2 drums, 8 spreader-bar ends) and
26 paths (16 blanket strips, 8 rail springs, 2 drum dashpots), the paper's quarter-sine boom
gradients, one 5815-s orbit at the configured 2 ms step, no warm-up orbit (the orbit starts
from static equilibrium): mechanism forces and modal state exchanged at every step.

Peers, in the same run:

- one-way, same physics: the same mechanisms on a rigid structure (``model=None``), their loads
  sampled as 0.1-s means and applied to the same ModalModel afterwards by the exact
  first-order-hold response (`jitterlab.loads.transition.transition_response`): the mechanisms
  never see the structure. Time and agreement (slips, peak rates).
- one-way, the previous algorithm: six 1-DOF stick-slip oscillators (2 drums, 4 compensators,
  `jitterlab.loads.friction.simulate_stick_slip`) on the same drives + the same response:
  the cost of the loads stage's former mechanism step (time only: its physics differ).
- solve_ivp (RK45, rtol 1e-8) on the same equations with the LuGre law (a smooth ODE) over a
  10-s segment at sun entry (a whole orbit would take hours), against the coupled kernel with
  LuGre at 0.1 ms on the same segment: time (scaled to an orbit) and agreement (c.g. rates).

One BLAS thread for all (set below before numpy loads). Medians of 3 (solve_ivp: 1 run).

Run:  .venv/bin/python benchmarks/bench_mechanisms_coupled.py
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

ARCSEC = math.pi / 180.0 / 3600.0


def _median_time(fn, repeat=3):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def _rhs_factory(a, model_law):
    """The coupled equations with LuGre friction as one smooth ODE for solve_ivp (numpy)."""
    n, nm = len(a.omega), len(a.mass)
    npth = len(a.pk)
    Gm = np.zeros((npth, nm))
    for p in range(npth):
        for k in range(a.pm.shape[1]):
            if a.pm[p, k] >= 0:
                Gm[p, a.pm[p, k]] += a.pg[p, k]
    C, LS, LR = np.asarray(a.C), np.asarray(a.LS), np.asarray(a.LR)
    om2, dmp = np.asarray(a.omega) ** 2, None
    fr = np.asarray(a.fric)
    law = np.asarray(a.law)
    pu, su = np.asarray(a.pu), np.asarray(a.su)
    nd = a.U.shape[0]

    def drives(t):
        k = (t - a.td0) / a.tdh
        i = min(max(int(k), 0), nd - 2)
        w = min(max(k - i, 0.0), 1.0)
        U = a.U[i] * (1 - w) + a.U[i + 1] * w
        Ud = (a.U[i + 1] - a.U[i]) / a.tdh
        G = a.G[i] * (1 - w) + a.G[i + 1] * w
        u = np.where(pu >= 0, U[np.maximum(pu, 0)], 0.0)
        ud = np.where(pu >= 0, Ud[np.maximum(pu, 0)], 0.0)
        uds = np.where(su >= 0, Ud[np.maximum(su, 0)], 0.0)
        return u, ud, uds, G

    def rhs(t, z, zeta2w):
        q, qd, x, v, zb = z[:n], z[n:2 * n], z[2 * n:2 * n + nm], z[2 * n + nm:2 * n + 2 * nm], z[2 * n + 2 * nm:]
        u, ud, uds, G = drives(t)
        y, yd = C @ q, C @ qd
        rm, rdm = LR @ y, LR @ yd
        sp = LS @ y
        e = u + sp - Gm @ (x - rm)
        ed = ud + LS @ yd - Gm @ (v - rdm)
        F = a.pk * e + a.pc * ed
        fa = Gm.T @ F
        vr = v - (rdm + uds)
        Ff = np.zeros(nm)
        dz = np.zeros(nm)
        lug = law == 1
        if np.any(lug):
            Fs, Fc, vs, de, s2, s0, s1 = (fr[lug, j] for j in range(7))
            g = Fc + (Fs - Fc) * np.exp(-np.abs(vr[lug] / vs) ** de)
            dz[lug] = vr[lug] - s0 * np.abs(vr[lug]) * zb[lug] / g
            Ff[lug] = -(s0 * zb[lug] + s1 * dz[lug] + s2 * vr[lug])
        loads = LS.T @ (-F + a.kfe * sp) - LR.T @ (fa + Ff)
        qdd = -om2 * q - zeta2w * qd + G + C.T @ loads
        return np.concatenate([qd, qdd, v, (fa + Ff) / a.mass, dz])

    return rhs


def main():
    from scipy.integrate import solve_ivp

    from jitterlab.config import load_scenario
    from jitterlab.loads import coupled_model
    from jitterlab.loads.config import loads_problem
    from jitterlab.loads.coupled import advance, build_coupled, wing_mechanisms
    from jitterlab.loads.friction import FrictionParams, simulate_stick_slip
    from jitterlab.loads.mechanisms import _static_start, mechanism_drives, paper_boom_thermal, simulate_mechanisms
    from jitterlab.loads.transition import transition_response
    from jitterlab.orbit import orbit_geometry

    sc = load_scenario("hst-1990", {"loads.warmup_orbits": 0})
    cfgs = {w: loads_problem(sc, w) for w in ("+V2", "-V2")}
    geom = orbit_geometry(sc.orbit)
    th = {w: paper_boom_thermal(geom, c) for w, c in cfgs.items()}
    model = coupled_model(sc)
    cfg0 = cfgs["+V2"]
    P = geom.period
    print(f"orbit {P:.1f} s, step {cfg0.friction_step * 1e3:g} ms ({int(round(P / cfg0.friction_step))} steps), "
          f"{model.n_modes} modes; load average {os.getloadavg()[0]:.1f} at the start")

    # ---- coupled
    simulate_mechanisms(geom, th, cfgs, model)       # compile / load the numba cache
    t_c, rc = _median_time(lambda: simulate_mechanisms(geom, th, cfgs, model))

    # ---- one-way, same physics: rigid mechanisms, then the FOH response of their 0.1-s loads
    def one_way():
        r = simulate_mechanisms(geom, th, cfgs)
        o = transition_response(model, r.time, r.load_dofs, r.loads - r.loads[:1], beat_axis=None)
        return r, o
    one_way()
    t_o, (ro, oo) = _median_time(one_way)

    # ---- one-way, the previous algorithm: six 1-DOF oscillators on the same drives
    td, drives, _ = mechanism_drives(geom, th, cfgs)

    def previous():
        loads, names = [], []
        for w, c in cfgs.items():
            d, cp = c.drum, c.compensator
            theta = sum(0.5 * (drives[f"{w}/{b}/boom-inboard"] + drives[f"{w}/{b}/boom-outboard"])
                        + drives[f"{w}/{b}/blanket"] for b in c.blankets) / (2 * d.radius)
            k = 2 * d.radius**2 * 2000.0
            r = simulate_stick_slip(td, theta, mass=d.inertia, stiffness=k, damping=2 * 0.05 * math.sqrt(k * d.inertia),
                                    friction=FrictionParams(static=d.static_torque, kinetic=d.kinetic_torque,
                                                            stribeck_velocity=d.stribeck_velocity,
                                                            stribeck_exponent=1.0),
                                    dt=c.friction_step, t_start=0.0, t_end=P, output_step=c.output_step)
            loads.append(r.friction)
            names.append(f"{w}/drum:rot_V2")
            for b in c.blankets:
                xd = 0.5 * (drives[f"{w}/{b}/boom-inboard"] - drives[f"{w}/{b}/boom-outboard"])
                r = simulate_stick_slip(td, xd, mass=(0.5 * c.spreader_bar_mass), stiffness=cp.spring_stiffness,
                                        damping=2 * 0.05 * math.sqrt(cp.spring_stiffness * (0.5 * c.spreader_bar_mass)),
                                        friction=FrictionParams(static=cp.static_force, kinetic=cp.kinetic_force,
                                                                stribeck_velocity=cp.stribeck_velocity,
                                                                stribeck_exponent=1.0),
                                        dt=c.friction_step, t_start=0.0, t_end=P, output_step=c.output_step)
                loads += [r.spring, -r.spring]
                names += [f"{w}/{b}/boom-inboard-tip:V1", f"{w}/{b}/boom-outboard-tip:V1"]
        n = min(len(x) for x in loads)
        F = np.column_stack([x[:n] for x in loads])
        return transition_response(model, np.arange(n) * cfg0.output_step, names, F - F[:1], beat_axis=None)
    previous()
    t_p, _ = _median_time(previous)

    def summary(events):
        return len(events), sum(1 for e in events if "drum" in e["mechanism"])

    pk_c = np.abs(rc.orbit_rate).max(axis=0) / ARCSEC
    pk_o = np.array([oo.peak_rate_arcsec_s[a] for a in ("V1", "V2", "V3")])
    print(f"coupled, one orbit (median of 3)          : {t_c:8.2f} s  slips {summary(rc.slip_events)}  "
          f"peak rates {np.round(pk_c, 3)} arcsec/s")
    print(f"one-way same physics (rigid + FOH, med 3) : {t_o:8.2f} s  slips {summary(ro.slip_events)}  "
          f"peak rates {np.round(pk_o, 3)} arcsec/s")
    print(f"one-way previous algorithm (6 x 1-DOF)    : {t_p:8.2f} s")
    print(f"ratio coupled / one-way same physics      : {t_c / t_o:8.2f}x;  / previous: {t_c / t_p:8.2f}x")

    # ---- solve_ivp on the same equations (LuGre), 10 s at sun entry, against the kernel at 0.1 ms
    mechs, paths = [], []
    for c in cfgs.values():
        m, p = wing_mechanisms(c)
        mechs += m
        paths += p
    t_in = float(np.mod(geom.eclipse.penumbra_end, P))
    seg = 10.0
    dt = 1e-4
    a, s, lay = build_coupled(mechs, paths, model, dt, td, drives, prescribed=mechanism_drives(geom, th, cfgs)[2],
                              friction_model="lugre", t0=t_in)
    _static_start(a, s, model)
    z0 = np.concatenate([s.q, s.qd, s.x, s.v, s.z])
    cg = np.asarray(model.phi_cg)[3:6]
    n_out = 100
    acc = (np.zeros(len(lay.load_dofs)), np.zeros(len(s.x)), np.zeros(len(s.x)))
    state0 = type(s)(*[np.array(x, copy=True) for x in s])

    def kernel_seg():
        st = type(s)(*[np.array(x, copy=True) for x in state0])
        rates = [cg @ st.qd]
        for _ in range(n_out):
            advance(a, st, int(round(seg / n_out / dt)), np.zeros(len(a.omega)), *acc)
            rates.append(cg @ st.qd)
        return np.array(rates)
    kernel_seg()
    t_k, rk = _median_time(kernel_seg)
    rhs = _rhs_factory(a, "lugre")
    zeta2w = 2 * np.asarray(model.damping_ratio) * model.omega
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (t_in, t_in + seg), z0, method="RK45", rtol=1e-8, atol=1e-12, args=(zeta2w,),
                    t_eval=t_in + np.linspace(0.0, seg, n_out + 1))
    t_ivp = time.perf_counter() - t0
    n = model.n_modes
    ri = (cg @ sol.y[n:2 * n]).T
    err = np.sqrt(np.mean((rk - ri) ** 2, axis=0)) / np.maximum(np.sqrt(np.mean(ri**2, axis=0)), 1e-300)
    print(f"segment {seg:g} s at sun entry, LuGre: kernel (0.1 ms, median 3) {t_k:8.3f} s; "
          f"solve_ivp RK45 rtol 1e-8 ({sol.nfev} evaluations, {sol.status=}) {t_ivp:8.2f} s")
    print(f"  scaled to an orbit: kernel {t_k * P / seg:8.1f} s, solve_ivp {t_ivp * P / seg:8.0f} s; "
          f"ratio solve_ivp / kernel {t_ivp / t_k:8.1f}x")
    print(f"  c.g. rate rms difference / rms (V1, V2, V3): {np.round(err, 5)}")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
