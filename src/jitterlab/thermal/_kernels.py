"""Compiled (numba) kernels of the thermal network: evaluation of the net heat, its dense
Jacobian, enthalpy and capacitance in one pass, and the Newton iteration of one θ-method step.

Internal to `jitterlab.thermal.network`; the arithmetic is the same as the numpy reference
implementation there (`net_heat`), which the tests compare against. ``cache=True`` keeps the
compile cost to the first use on a machine.
"""

from __future__ import annotations

import numpy as np
from numba import njit

SIGMA = 5.670374419e-8  # W/(m^2 K^4), CODATA 2018; same as jitterlab.constants.STEFAN_BOLTZMANN


@njit(cache=True)
def _table(m, T, T0s, dTs, lasts, tab):
    """Value and slope of a piecewise-linear table, constant beyond its ends."""
    x = (T - T0s[m]) / dTs[m]
    last = lasts[m]
    if x <= 0.0:
        return tab[m, 0], 0.0
    if x >= last:
        return tab[m, last], 0.0
    i = int(x)
    u = x - i
    return tab[m, i] * (1.0 - u) + tab[m, i + 1] * u, (tab[m, i + 1] - tab[m, i]) / dTs[m]


@njit(cache=True)
def _enthalpy(m, T, T0s, dTs, lasts, cp, h):
    x = (T - T0s[m]) / dTs[m]
    last = lasts[m]
    if x < 0.0:
        return cp[m, 0] * (T - T0s[m])
    if x > last:
        return h[m, last] + cp[m, last] * (T - (T0s[m] + last * dTs[m]))
    i = min(int(x), last - 1)
    u = x - i
    c0 = cp[m, i]
    c1 = cp[m, i + 1]
    return h[m, i] + dTs[m] * (c0 * u + 0.5 * (c1 - c0) * u * u)


@njit(cache=True)
def _exchange(i, j, q, dqi, dqj, want_jac, F, J, boundary, pos):
    """Book the heat q [W] flowing i -> j through one conductor: net heats, the dense Jacobian
    (dq/dT_i = dqi, dq/dT_j = dqj, free nodes only) and the return value, the heat this
    conductor carries into boundary nodes."""
    F[i] -= q
    F[j] += q
    if want_jac:
        pi = pos[i]
        pj = pos[j]
        if pi >= 0:
            J[pi, pi] -= dqi
            if pj >= 0:
                J[pi, pj] -= dqj
        if pj >= 0:
            J[pj, pj] += dqj
            if pi >= 0:
                J[pj, pi] += dqi
    if boundary[j] and not boundary[i]:
        return q
    if boundary[i] and not boundary[j]:
        return -q
    return 0.0


@njit(cache=True)
def evaluate(T, Q, want_jac, J, F, H, C,
             g_i, g_j, g0, g_mat, g_floor, r_i, r_j, gr, mat, mass, boundary, pos,
             T0s, dTs, lasts, cp, k, h):
    """Fill F (net heat, all nodes), H, C (all nodes) and, if `want_jac`, the dense ∂F/∂T over
    the free nodes into J; return the heat flowing into boundary nodes."""
    n = T.size
    for a in range(n):
        F[a] = Q[a]
        if boundary[a]:
            H[a] = 0.0
            C[a] = 0.0
        else:
            m = mat[a]
            H[a] = mass[a] * _enthalpy(m, T[a], T0s, dTs, lasts, cp, h)
            c, _ = _table(m, T[a], T0s, dTs, lasts, cp)
            C[a] = mass[a] * c
    if want_jac:
        J[:, :] = 0.0
    to_b = 0.0
    for e in range(g_i.size):
        i = g_i[e]
        j = g_j[e]
        Ti = T[i]
        Tj = T[j]
        Tm = 0.5 * (Ti + Tj)
        if g_mat[e] >= 0:
            kv, dk = _table(g_mat[e], Tm, T0s, dTs, lasts, k)
            G = g0[e] * kv
            dG = g0[e] * dk
        else:
            G = g0[e]
            dG = 0.0
        Gf = 4.0 * SIGMA * g_floor[e] * Tm * Tm * Tm
        if Gf > G:
            G = Gf
            dG = 12.0 * SIGMA * g_floor[e] * Tm * Tm
        d = Ti - Tj
        q = G * d
        to_b += _exchange(i, j, q, G + 0.5 * dG * d, -G + 0.5 * dG * d, want_jac, F, J, boundary, pos)
    for e in range(r_i.size):
        i = r_i[e]
        j = r_j[e]
        Ti = T[i]
        Tj = T[j]
        Ti2 = Ti * Ti
        Tj2 = Tj * Tj
        q = SIGMA * gr[e] * (Ti2 * Ti2 - Tj2 * Tj2)
        to_b += _exchange(i, j, q, 4.0 * SIGMA * gr[e] * Ti2 * Ti, -4.0 * SIGMA * gr[e] * Tj2 * Tj,
                          want_jac, F, J, boundary, pos)
    return to_b


@njit(cache=True)
def lu_factor(A, piv):
    """In-place LU factorisation with partial pivoting (small dense systems, single thread)."""
    n = A.shape[0]
    for c in range(n):
        p = c
        big = abs(A[c, c])
        for r in range(c + 1, n):
            if abs(A[r, c]) > big:
                big = abs(A[r, c])
                p = r
        piv[c] = p
        if p != c:
            for q in range(n):
                tmp = A[c, q]
                A[c, q] = A[p, q]
                A[p, q] = tmp
        d = A[c, c]
        if d == 0.0:
            return False
        for r in range(c + 1, n):
            f = A[r, c] / d
            A[r, c] = f
            if f != 0.0:
                for q in range(c + 1, n):
                    A[r, q] -= f * A[c, q]
    return True


@njit(cache=True)
def lu_solve(LU, piv, b):
    """Solve with the factors of `lu_factor` (b is overwritten and returned)."""
    n = LU.shape[0]
    for c in range(n):
        p = piv[c]
        if p != c:
            tmp = b[c]
            b[c] = b[p]
            b[p] = tmp
    for r in range(n):
        acc = b[r]
        for q in range(r):
            acc -= LU[r, q] * b[q]
        b[r] = acc
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for q in range(r + 1, n):
            acc -= LU[r, q] * b[q]
        b[r] = acc / LU[r, r]
    return b


@njit(cache=True)
def newton_step(x, T_full, H_old, rhs_old, Q, dt, theta, tol, max_iter, A, piv, reuse,
                g_i, g_j, g0, g_mat, g_floor, r_i, r_j, gr, mat, mass, boundary, pos, free,
                T0s, dTs, lasts, cp, k, h):
    """Simplified-Newton iteration of one θ-step on the free nodes (dense LU).

    Solves H(x) − H_old − dt (θ F(x) + rhs_old) = 0 (free nodes). `A`, `piv` hold the LU
    factors of the iteration matrix C − dt θ ∂F/∂T; with `reuse` those of an earlier step with
    the same dt are used until three iterates have not converged, then refreshed. Returns
    (x, converged, iterations, F, H, C, to_boundary, residual max-norm, refreshed) at the final x.
    """
    n = T_full.size
    nf = free.size
    T = T_full.copy()
    J = np.zeros((nf, nf))
    F = np.zeros(n)
    H = np.zeros(n)
    C = np.zeros(n)
    R = np.zeros(nf)
    ok = False
    it = 0
    delta = np.zeros(nf)
    refreshed = False
    age = 0
    for it in range(1, max_iter + 1):
        for a in range(nf):
            T[free[a]] = x[a]
        # simplified Newton: one factorisation serves several iterates (and, with `reuse`,
        # several steps); the step's temperature change is small, so convergence stays fast
        fresh = (it == 1 and not reuse) or age >= 3
        if fresh:
            age = 0
            refreshed = True
        age += 1
        evaluate(T, Q, fresh, J, F, H, C, g_i, g_j, g0, g_mat, g_floor, r_i, r_j, gr, mat, mass,
                 boundary, pos, T0s, dTs, lasts, cp, k, h)
        for a in range(nf):
            fa = free[a]
            R[a] = H[fa] - H_old[a] - dt * (theta * F[fa] + rhs_old[a])
        if fresh:
            for a in range(nf):
                for b in range(nf):
                    A[a, b] = -dt * theta * J[a, b]
                A[a, a] += C[free[a]]
            if not lu_factor(A, piv):
                break
        for a in range(nf):
            delta[a] = -R[a]
        lu_solve(A, piv, delta)
        dmax = 0.0
        finite = True
        for a in range(nf):
            if not np.isfinite(delta[a]):
                finite = False
                break
            lim = 0.5 * max(x[a], 1.0)
            d = min(max(delta[a], -lim), lim)
            x[a] += d
            if abs(d) > dmax:
                dmax = abs(d)
        if not finite:
            break
        if dmax < tol:
            ok = True
            break
    for a in range(nf):
        T[free[a]] = x[a]
    to_b = evaluate(T, Q, False, J, F, H, C, g_i, g_j, g0, g_mat, g_floor, r_i, r_j, gr, mat, mass,
                    boundary, pos, T0s, dTs, lasts, cp, k, h)
    rmax = 0.0
    for a in range(nf):
        fa = free[a]
        r = abs(H[fa] - H_old[a] - dt * (theta * F[fa] + rhs_old[a]))
        if r > rmax:
            rmax = r
        if x[a] <= 0.0:
            ok = False
    return x, ok, it, F, H, C, to_b, rmax, refreshed
