"""A sparse thermal network (lumped parameter, in the manner of SINDA/ESATAN) and its solvers.

Nodes are *diffusion* nodes (capacitance C(T) = m c_p(T)) or *boundary* nodes (fixed
temperature, e.g. deep space). Linear conductors carry ``G (T_i − T_j)`` with G constant,
proportional to a material's k(T) at the mean temperature, and/or floored by a linearised
radiation coupling ``4 σ A ε* T̄³``; radiative conductors GR [m²] carry ``σ GR (T_i⁴ − T_j⁴)``.
Heat loads are a function of time returning W per node.

Offers
------
ThermalNetwork                 the network (frozen); `build_network` validates and assembles it
build_network(...)             from node and conductor lists -> ThermalNetwork
ConstantLoads, TabulatedLoads  simple heat-load functions of time (W per node)
net_heat(net, T, Q)            net heat flow into each node [W] and its Jacobian
integrate(net, T0, t0, t1, loads, ...)      implicit θ-method (Crank–Nicolson by default) with
                               Newton on the radiation and k(T) terms, adaptive steps, breakpoints
integrate_ivp(net, T0, t0, t1, loads, ...)  reference path: scipy ``solve_ivp`` (BDF, sparse
                               analytic Jacobian), restarted at breakpoints
steady_state(net, Q, T_guess)  damped Newton on Σ heat = 0
periodic_state(net, loads, period, T0, ...) repeat an orbit until T(t+P) = T(t)
TransientResult                times, temperatures, dT/dt, per-step energy ledger, statistics

Energy bookkeeping
------------------
The θ-method is written for the enthalpy H = Σ m h(T): over a step,
``H(T⁺) − H(T) = Δt [θ F(T⁺, t⁺) + (1 − θ) F(T, t)]`` with F the net heat into the diffusion
nodes. Because conductor flows cancel pairwise, this is exactly
``stored = absorbed − emitted``, with *absorbed* the θ-weighted loads and *emitted* the
θ-weighted heat into boundary nodes. The ledger of every step is kept in `TransientResult`;
its residual is the Newton residual, closed to round-off.

Error control (Crank–Nicolson)
------------------------------
A second-order Adams–Bashforth predictor gives the local truncation error estimate
``(T_CN − T_AB2) / (3 (1 + Δt_prev/Δt))`` (Gresho & Sani); steps are accepted when it is below
``atol + rtol |T|``. Breakpoints (kinks in the loads: the penumbra's start and end) are hit
exactly and restart the predictor; `windows` cap the step (e.g. through the penumbra ramp).

References
----------
- Gilmore (ed.), *Spacecraft Thermal Control Handbook*, Vol. I, 2nd ed., ch. 15 (thermal
  network method, SINDA conventions).
- Gresho & Sani, *Incompressible Flow and the Finite Element Method*, Wiley 1998, §3.16
  (AB2/TR step control).
- Crank & Nicolson, Proc. Camb. Phil. Soc. 43 (1947) 50-67.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from jitterlab.constants import STEFAN_BOLTZMANN as SIGMA
from jitterlab.errors import ConvergenceError, InputError
from jitterlab.thermal import _kernels
from jitterlab.thermal.materials import TabulatedMaterial, constant_material

__all__ = [
    "ThermalNetwork",
    "build_network",
    "ConstantLoads",
    "TabulatedLoads",
    "net_heat",
    "integrate",
    "integrate_ivp",
    "steady_state",
    "periodic_state",
    "TransientResult",
]

#: Above this many diffusion nodes the Newton systems are solved with sparse LU.
DENSE_LIMIT = 150


@dataclasses.dataclass(frozen=True, eq=False)
class ThermalNetwork:
    """A validated thermal network (use `build_network` to make one).

    Attributes
    ----------
    names : tuple of str
    boundary : ndarray of bool (n,)
        True for fixed-temperature nodes.
    T_boundary : ndarray (n,) [K]
        Temperatures of the boundary nodes (ignored for diffusion nodes).
    mass : ndarray (n,) [kg]
        Capacitance scale: C_i(T) = mass_i c_p,mat_i(T) [J/K].
    mat : ndarray of int (n,)
        Index into `materials` for each node's c_p(T).
    materials : tuple of TabulatedMaterial
    g_i, g_j : ndarray of int (m,)
        Linear conductors' end nodes.
    g0 : ndarray (m,) [W/K, or W m/K when `g_mat` >= 0]
        G = g0 (constant) or G = g0 k_mat(T̄) (T̄ = (T_i + T_j)/2).
    g_mat : ndarray of int (m,)
        Material whose k(T) scales the conductor, −1 for none.
    g_floor : ndarray (m,) [m²]
        Linearised-radiation lower bound: G = max(G, 4 σ g_floor T̄³) (0 for none). A conductor
        with g0 = 0 and a floor is a pure linearised radiation conductor; beside a contact
        conductor between the same nodes it adds to it (the two paths in parallel).
    r_i, r_j : ndarray of int (p,)
        Radiative conductors' end nodes.
    gr : ndarray (p,) [m²]
    """

    names: tuple
    boundary: np.ndarray
    T_boundary: np.ndarray
    mass: np.ndarray
    mat: np.ndarray
    materials: tuple
    g_i: np.ndarray
    g_j: np.ndarray
    g0: np.ndarray
    g_mat: np.ndarray
    g_floor: np.ndarray
    r_i: np.ndarray
    r_j: np.ndarray
    gr: np.ndarray
    # assembled helpers (filled by build_network)
    free: np.ndarray = dataclasses.field(repr=False, default=None)
    _pattern: tuple = dataclasses.field(repr=False, default=None)

    @property
    def n(self) -> int:
        """Number of nodes (diffusion + boundary)."""
        return len(self.names)

    @property
    def n_free(self) -> int:
        """Number of diffusion nodes."""
        return int(self.free.size)

    # ------------------------------------------------------------------ material lookups
    def _tables(self):
        return self._pattern[0]

    def capacitance(self, T):
        """C(T) [J/K] of every node (zero for boundary nodes)."""
        cp = _interp_tables(self._tables(), "cp", self.mat, T)
        return np.where(self.boundary, 0.0, self.mass * cp)

    def enthalpy(self, T):
        """Stored energy of every node relative to its material's table origin [J]."""
        return np.where(self.boundary, 0.0, self.mass * _enthalpy_tables(self._tables(), self.mat, T))

    def full_temperature(self, T_free):
        """Full temperature vector (boundary nodes at their fixed values) from the free part."""
        T = self.T_boundary.copy()
        T[self.free] = T_free
        return T


def _stack_materials(materials: Sequence[TabulatedMaterial]):
    """Material tables padded to a common length so that one fancy-index serves all nodes."""
    M = max(m.cp.size for m in materials)

    def pad(arr):
        return np.concatenate([arr, np.full(M - arr.size, arr[-1])])

    T0 = np.array([m.T0 for m in materials])
    dT = np.array([m.dT for m in materials])
    last = np.array([m.cp.size - 1 for m in materials])
    cp = np.vstack([pad(m.cp) for m in materials])
    k = np.vstack([pad(m.k) for m in materials])
    h = np.vstack([pad(m.h) for m in materials])
    return {"T0": T0, "dT": dT, "last": last, "cp": cp, "k": k, "h": h}


def _locate(tab, mat, T):
    x = (T - tab["T0"][mat]) / tab["dT"][mat]
    last = tab["last"][mat]
    i = np.clip(np.floor(x).astype(np.int64), 0, last - 1)
    u = x - i
    return i, u, x, last


def _interp_tables(tab, key, mat, T):
    """Property `key` (cp or k) by linear interpolation, constant beyond the table."""
    i, u, _, _ = _locate(tab, mat, T)
    u = np.clip(u, 0.0, 1.0)
    y = tab[key]
    return y[mat, i] * (1.0 - u) + y[mat, i + 1] * u


def _slope_tables(tab, key, mat, T):
    """d(property)/dT of the piecewise-linear table (0 beyond it)."""
    i, u, x, last = _locate(tab, mat, T)
    y = tab[key]
    s = (y[mat, i + 1] - y[mat, i]) / tab["dT"][mat]
    return np.where((x < 0) | (x > last), 0.0, s)


def _enthalpy_tables(tab, mat, T):
    i, u, x, last = _locate(tab, mat, T)
    uc = np.clip(u, 0.0, 1.0)
    cp = tab["cp"]
    c0 = cp[mat, i]
    c1 = cp[mat, i + 1]
    dT = tab["dT"][mat]
    out = tab["h"][mat, i] + dT * (c0 * uc + 0.5 * (c1 - c0) * uc * uc)
    T_last = tab["T0"][mat] + last * dT
    out = np.where(x > last, tab["h"][mat, last] + cp[mat, last] * (T - T_last), out)
    return np.where(x < 0, cp[mat, 0] * (T - tab["T0"][mat]), out)


def build_network(
    names: Sequence[str],
    *,
    mass: Sequence[float] | None = None,
    capacitance: Sequence[float] | None = None,
    material: Sequence[int] | None = None,
    materials: Sequence[TabulatedMaterial] = (),
    boundary: dict[str, float] | None = None,
    conductors: Sequence[tuple] = (),
    radiators: Sequence[tuple] = (),
) -> ThermalNetwork:
    """Validate and assemble a `ThermalNetwork`.

    Parameters
    ----------
    names : sequence of str
        Unique node names.
    mass : sequence of float [kg], optional
        With `material`: C_i(T) = mass_i c_p(T) of material `material[i]`.
    capacitance : sequence of float [J/K], optional
        Constant capacitances instead of `mass`/`material` (boundary entries ignored).
    material : sequence of int, optional
        Index into `materials` per node (for `mass`).
    materials : sequence of TabulatedMaterial
        Materials referenced by nodes and by k(T) conductors.
    boundary : dict, optional
        Boundary node name -> fixed temperature [K].
    conductors : sequence of tuples
        ``(i, j, g0)``, ``(i, j, g0, k_material)`` or ``(i, j, g0, k_material, floor)`` with
        node names or indices; ``k_material`` = −1 (or None) for a constant G = g0 [W/K], else
        G = g0 k(T̄) [g0 in m]; ``floor`` [m²] the linearised radiation lower bound (see
        `ThermalNetwork`).
    radiators : sequence of tuples
        ``(i, j, GR)`` with GR [m²].

    Raises
    ------
    InputError
        Duplicate or unknown node names, a negative or zero capacitance, a negative conductor,
        a non-positive boundary temperature, or a diffusion node with no conductor at all.

    Examples
    --------
    >>> net = build_network(["a", "b"], capacitance=[10.0, 10.0], conductors=[("a", "b", 1.0)])
    >>> net.n, net.n_free
    (2, 2)
    """
    names = tuple(str(x) for x in names)
    n = len(names)
    if n == 0:
        raise InputError("thermal network: no nodes")
    index = {}
    for k, name in enumerate(names):
        if name in index:
            raise InputError(f"thermal network: duplicate node name {name!r}")
        index[name] = k

    def idx(x, what):
        if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
            if not 0 <= int(x) < n:
                raise InputError(f"thermal network: {what}: node index {x} out of range 0..{n - 1}")
            return int(x)
        if x not in index:
            raise InputError(f"thermal network: {what}: unknown node {x!r}")
        return index[x]

    boundary = dict(boundary or {})
    is_b = np.zeros(n, dtype=bool)
    T_b = np.zeros(n)
    for name, Tb in boundary.items():
        k = idx(name, "boundary")
        if not (math.isfinite(Tb) and Tb >= 0.0):
            raise InputError(f"thermal network: boundary node {name!r}: expected a temperature >= 0 K, got {Tb}")
        is_b[k] = True
        T_b[k] = float(Tb)

    mats = list(materials)
    if capacitance is not None:
        if mass is not None:
            raise InputError("thermal network: give either capacitance or mass/material, not both")
        C = np.asarray(capacitance, dtype=float)
        if C.shape != (n,):
            raise InputError(f"thermal network: capacitance: expected {n} values, got shape {C.shape}")
        mats.append(constant_material("unit", 0.0, 1.0, 1.0))
        mass_arr = np.where(is_b, 0.0, C)
        mat_arr = np.full(n, len(mats) - 1, dtype=np.int64)
    else:
        if mass is None or material is None:
            raise InputError("thermal network: give capacitance, or mass and material")
        mass_arr = np.asarray(mass, dtype=float)
        mat_arr = np.asarray(material, dtype=np.int64)
        if mass_arr.shape != (n,) or mat_arr.shape != (n,):
            raise InputError(f"thermal network: mass and material need {n} values each")
        if np.any((mat_arr < 0) | (mat_arr >= len(mats))):
            raise InputError("thermal network: material index out of range")
        mass_arr = np.where(is_b, 0.0, mass_arr)
    bad = np.flatnonzero(~is_b & ~(mass_arr > 0))
    if bad.size:
        k = int(bad[0])
        raise InputError(f"thermal network: node {names[k]!r}: capacitance must be positive "
                         f"(got {mass_arr[k]:g}); use a boundary node for a fixed temperature")
    if not mats:
        raise InputError("thermal network: no materials")

    gi, gj, g0, gm, gf = [], [], [], [], []
    for c in conductors:
        if len(c) not in (3, 4, 5):
            raise InputError(f"thermal network: conductor {c!r}: expected (i, j, G[, material[, floor]])")
        i, j = idx(c[0], f"conductor {c!r}"), idx(c[1], f"conductor {c!r}")
        G = float(c[2])
        m = -1 if len(c) < 4 or c[3] is None else int(c[3])
        fl = 0.0 if len(c) < 5 else float(c[4])
        if i == j:
            raise InputError(f"thermal network: conductor {c!r} connects a node to itself")
        if not (G >= 0 and math.isfinite(G)) or not fl >= 0:
            raise InputError(f"thermal network: conductor {c!r}: expected G >= 0 and floor >= 0")
        if m >= len(mats):
            raise InputError(f"thermal network: conductor {c!r}: material index out of range")
        gi.append(i); gj.append(j); g0.append(G); gm.append(m); gf.append(fl)
    ri, rj, gr = [], [], []
    for c in radiators:
        if len(c) != 3:
            raise InputError(f"thermal network: radiator {c!r}: expected (i, j, GR)")
        i, j = idx(c[0], f"radiator {c!r}"), idx(c[1], f"radiator {c!r}")
        GR = float(c[2])
        if i == j:
            continue  # self-exchange carries no heat
        if not (GR >= 0 and math.isfinite(GR)):
            raise InputError(f"thermal network: radiator {c!r}: expected GR >= 0 m^2")
        ri.append(i); rj.append(j); gr.append(GR)

    arr_i = lambda v: np.asarray(v, dtype=np.int64)  # noqa: E731
    arr_f = lambda v: np.asarray(v, dtype=float)  # noqa: E731
    # a diffusion node with no conductor at all can only heat up or cool down forever
    deg = np.zeros(n, dtype=int)
    for a, b, w in ((gi, gj, g0), (ri, rj, gr)):
        for i, j, x in zip(a, b, w):
            if x > 0 or (a is gi):
                deg[i] += 1
                deg[j] += 1
    iso = np.flatnonzero((deg == 0) & ~is_b)
    if iso.size and n > 1:
        raise InputError(f"thermal network: node {names[int(iso[0])]!r} has no conductor or radiator "
                         "to any other node (no path to anything)")

    net = ThermalNetwork(
        names=names, boundary=is_b, T_boundary=T_b, mass=mass_arr, mat=mat_arr, materials=tuple(mats),
        g_i=arr_i(gi), g_j=arr_i(gj), g0=arr_f(g0), g_mat=arr_i(gm), g_floor=arr_f(gf),
        r_i=arr_i(ri), r_j=arr_i(rj), gr=arr_f(gr),
    )
    free = np.flatnonzero(~is_b)
    object.__setattr__(net, "free", free)
    object.__setattr__(net, "_pattern", _assemble_pattern(net, free))
    return net


def _kernel_args(net: ThermalNetwork):
    """Arrays passed to the compiled kernels (see `jitterlab.thermal._kernels`)."""
    pos = net._pattern[7]
    return (net.g_i, net.g_j, net.g0, net.g_mat, net.g_floor, net.r_i, net.r_j, net.gr, net.mat, net.mass,
            net.boundary, pos)


def _table_args(net: ThermalNetwork):
    tab = net._pattern[0]
    return (tab["T0"], tab["dT"], tab["last"].astype(np.int64), tab["cp"], tab["k"], tab["h"])


def _assemble_pattern(net: ThermalNetwork, free: np.ndarray):
    """Index maps for the Jacobian of the free nodes: COO entries -> dense flat / CSR data."""
    tab = _stack_materials(net.materials)
    n = net.n
    pos = np.full(n, -1, dtype=np.int64)
    pos[free] = np.arange(free.size)
    # each two-node element contributes 4 entries: (i,i), (i,j), (j,i), (j,j)
    ei = np.concatenate([net.g_i, net.r_i])
    ej = np.concatenate([net.g_j, net.r_j])
    rows = np.concatenate([pos[ei], pos[ei], pos[ej], pos[ej]])
    cols = np.concatenate([pos[ei], pos[ej], pos[ei], pos[ej]])
    keep = (rows >= 0) & (cols >= 0)
    nf = free.size
    flat = rows * nf + cols
    # CSR structure (diagonal always present)
    r_all = np.concatenate([rows[keep], np.arange(nf)])
    c_all = np.concatenate([cols[keep], np.arange(nf)])
    A = sp.csr_matrix((np.ones(r_all.size), (r_all, c_all)), shape=(nf, nf))
    A.sum_duplicates()
    A.sort_indices()
    # position of each (r, c) in A.data
    lookup = {}
    for r in range(nf):
        for p in range(A.indptr[r], A.indptr[r + 1]):
            lookup[(r, int(A.indices[p]))] = p
    csr_pos = np.array([lookup[(int(r), int(c))] for r, c in zip(rows[keep], cols[keep])], dtype=np.int64)
    diag_pos = np.array([lookup[(r, r)] for r in range(nf)], dtype=np.int64)
    return (tab, keep, flat[keep], csr_pos, diag_pos, A.indptr.copy(), A.indices.copy(), pos)


def net_heat(net: ThermalNetwork, T: np.ndarray, Q: np.ndarray, jacobian: bool = True):
    """Net heat flow into every node and the Jacobian over the diffusion nodes.

    Parameters
    ----------
    net : ThermalNetwork
    T : ndarray (n,) [K]
        Temperatures of all nodes (boundary nodes at their fixed values).
    Q : ndarray (n,) [W]
        Heat loads.
    jacobian : bool
        Whether to return the Jacobian entries.

    Returns
    -------
    F : ndarray (n,) [W]
        Q_i − Σ_j flow(i→j).
    jac_entries : ndarray or None
        ∂F/∂T entries in the order of the network's Jacobian pattern (see `_jacobian_matrix`).
    to_boundary : float [W]
        Net heat flowing from diffusion nodes into boundary nodes (the "emitted" heat).

    Examples
    --------
    >>> net = build_network(["a", "space"], capacitance=[1.0, 0.0], boundary={"space": 0.0},
    ...                     radiators=[("a", "space", 1.0)])
    >>> F, _, out = net_heat(net, np.array([100.0, 0.0]), np.zeros(2), jacobian=False)
    >>> round(float(F[0]), 4), round(out, 4)      # σ·100⁴
    (-5.6704, 5.6704)
    """
    tab = net._pattern[0]
    Ti, Tj = T[net.g_i], T[net.g_j]
    dTij = Ti - Tj
    Tm = 0.5 * (Ti + Tj)
    has_k = net.g_mat >= 0
    mk = np.where(has_k, net.g_mat, 0)
    kval = np.where(has_k, _interp_tables(tab, "k", mk, Tm), 1.0)
    G = net.g0 * kval
    Gfl = 4.0 * SIGMA * net.g_floor * Tm**3
    use_floor = Gfl > G
    Geff = np.where(use_floor, Gfl, G)
    q = Geff * dTij
    Ri, Rj = T[net.r_i], T[net.r_j]
    qr = SIGMA * net.gr * (Ri**4 - Rj**4)
    F = np.array(Q, dtype=float, copy=True)
    n = net.n
    F -= np.bincount(net.g_i, q, n) - np.bincount(net.g_j, q, n)
    F -= np.bincount(net.r_i, qr, n) - np.bincount(net.r_j, qr, n)
    b = net.boundary
    to_b = float(np.sum(q[b[net.g_j] & ~b[net.g_i]]) - np.sum(q[b[net.g_i] & ~b[net.g_j]])
                 + np.sum(qr[b[net.r_j] & ~b[net.r_i]]) - np.sum(qr[b[net.r_i] & ~b[net.r_j]]))
    if not jacobian:
        return F, None, to_b
    dk = np.where(has_k, _slope_tables(tab, "k", mk, Tm), 0.0)
    dG = np.where(use_floor, 12.0 * SIGMA * net.g_floor * Tm**2, net.g0 * dk)
    # flow q(Ti, Tj) = Geff(Tm) (Ti - Tj)
    dq_i = Geff + 0.5 * dG * dTij
    dq_j = -Geff + 0.5 * dG * dTij
    dr_i = 4.0 * SIGMA * net.gr * Ri**3
    dr_j = -4.0 * SIGMA * net.gr * Rj**3
    a_i = np.concatenate([dq_i, dr_i])
    a_j = np.concatenate([dq_j, dr_j])
    # F_i -= flow, F_j += flow
    entries = np.concatenate([-a_i, -a_j, a_i, a_j])
    return F, entries, to_b


def _jacobian_matrix(net: ThermalNetwork, entries: np.ndarray, diag_add: np.ndarray, scale: float):
    """Matrix diag(diag_add) − scale·∂F/∂T over the free nodes (dense or CSR)."""
    _, keep, flat, csr_pos, diag_pos, indptr, indices, _ = net._pattern
    nf = net.n_free
    e = entries[keep]
    if nf <= DENSE_LIMIT:
        A = (-scale * np.bincount(flat, e, nf * nf)).reshape(nf, nf)
        A[np.diag_indices(nf)] += diag_add
        return A
    data = -scale * np.bincount(csr_pos, e, indices.size)
    data[diag_pos] += diag_add
    return sp.csr_matrix((data, indices, indptr), shape=(nf, nf))


def _solve(A, b):
    if sp.issparse(A):
        return spla.spsolve(A.tocsc(), b)
    return np.linalg.solve(A, b)


# ----------------------------------------------------------------------------------- loads
@dataclasses.dataclass(frozen=True, eq=False)
class ConstantLoads:
    """Time-independent heat loads Q [W] per node.

    Examples
    --------
    >>> ConstantLoads(np.array([1.0, 2.0]))(123.0)
    array([1., 2.])
    """

    Q: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        return self.Q

    breakpoints: tuple = ()


@dataclasses.dataclass(frozen=True, eq=False)
class TabulatedLoads:
    """Heat loads [W] tabulated in time, linear between samples, optionally periodic.

    Attributes
    ----------
    t : ndarray (m,) [s]
        Increasing sample times.
    Q : ndarray (m, n) [W]
    period : float or None [s]
        If given, ``Q(t) = Q(t mod period)`` (t measured from ``t[0]``).

    Examples
    --------
    >>> L = TabulatedLoads(np.array([0.0, 10.0]), np.array([[0.0], [10.0]]))
    >>> L(2.5)
    array([2.5])
    """

    t: np.ndarray
    Q: np.ndarray
    period: float | None = None
    breakpoints: tuple = ()

    def __call__(self, t: float) -> np.ndarray:
        tt = float(t)
        if self.period is not None:
            tt = self.t[0] + (tt - self.t[0]) % self.period
        k = int(np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.t.size - 2))
        u = (tt - self.t[k]) / (self.t[k + 1] - self.t[k])
        u = min(max(u, 0.0), 1.0)
        return self.Q[k] * (1.0 - u) + self.Q[k + 1] * u


# ------------------------------------------------------------------------------ transients
@dataclasses.dataclass(frozen=True, eq=False)
class TransientResult:
    """Accepted steps of a transient run.

    Attributes
    ----------
    t : ndarray (m,) [s]
    T : ndarray (m, n) [K]
    dTdt : ndarray (m, n) [K/s]
        Time derivative at each accepted point (for Hermite interpolation).
    absorbed, emitted, stored : ndarray (m-1,) [J]
        Per-step energy ledger: θ-weighted loads into diffusion nodes, θ-weighted heat into
        boundary nodes, and the change of enthalpy.
    residual : ndarray (m-1,) [J]
        stored + emitted − absorbed (round-off for a converged Newton step).
    n_steps, n_rejected, n_newton : int
        Accepted steps, rejected steps (error or Newton failure), Newton iterations in all.
    method : str
    """

    t: np.ndarray
    T: np.ndarray
    dTdt: np.ndarray
    absorbed: np.ndarray
    emitted: np.ndarray
    stored: np.ndarray
    residual: np.ndarray
    n_steps: int
    n_rejected: int
    n_newton: int
    method: str

    @property
    def energy_error(self) -> float:
        """max |residual| / max |absorbed per step| (dimensionless); NaN without a ledger."""
        if self.residual.size == 0:
            return math.nan
        scale = max(float(np.max(np.abs(self.absorbed))), float(np.max(np.abs(self.stored))), 1e-300)
        return float(np.max(np.abs(self.residual)) / scale)

    def sample(self, t_out) -> np.ndarray:
        """Temperatures at `t_out` [s] by cubic Hermite interpolation between accepted steps.

        Returns
        -------
        ndarray (len(t_out), n) [K]
        """
        t_out = np.asarray(t_out, dtype=float)
        k = np.clip(np.searchsorted(self.t, t_out, side="right") - 1, 0, self.t.size - 2)
        h = self.t[k + 1] - self.t[k]
        s = ((t_out - self.t[k]) / h)[:, None]
        h = h[:, None]
        y0, y1 = self.T[k], self.T[k + 1]
        d0, d1 = self.dTdt[k], self.dTdt[k + 1]
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        return h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1


def _check_T0(net, T0):
    T0 = np.asarray(T0, dtype=float)
    if T0.shape == (net.n_free,):
        T0 = net.full_temperature(T0)
    if T0.shape != (net.n,):
        raise InputError(f"initial temperatures: expected {net.n} values, got shape {T0.shape}")
    if not np.all(np.isfinite(T0)) or np.any(T0[net.free] <= 0):
        raise InputError("initial temperatures: expected finite values > 0 K")
    T0 = T0.copy()
    T0[net.boundary] = net.T_boundary[net.boundary]
    return T0


def integrate(
    net: ThermalNetwork,
    T0,
    t0: float,
    t1: float,
    loads: Callable[[float], np.ndarray],
    *,
    theta: float = 0.5,
    dt_init: float = 1.0,
    dt_max: float = 60.0,
    dt_min: float = 1e-3,
    atol: float = 0.01,
    rtol: float = 0.0,
    breakpoints: Sequence[float] = (),
    windows: Sequence[tuple[float, float, float]] = (),
    adaptive: bool = True,
    newton_tol: float = 1e-11,
    newton_max_iter: int = 12,
) -> TransientResult:
    """Integrate the network from `t0` to `t1` with the implicit θ-method and Newton.

    Parameters
    ----------
    net : ThermalNetwork
    T0 : array_like (n,) or (n_free,) [K]
    t0, t1 : float [s]
    loads : callable
        t [s] -> Q (n,) [W].
    theta : float
        0.5: Crank–Nicolson (second order, A-stable); 1: backward Euler (L-stable).
    dt_init, dt_max, dt_min : float [s]
        First, largest and smallest step. A step that fails Newton at `dt_min` raises.
    atol, rtol : float [K, -]
        Local-error tolerance per step (adaptive mode).
    breakpoints : sequence of float [s]
        Times where the loads have kinks: hit exactly; the error predictor restarts there.
    windows : sequence of (t_start, t_end, dt_cap)
        Extra step caps [s] inside time windows (e.g. the penumbra ramp).
    adaptive : bool
        False: fixed steps of `dt_max` (still hitting breakpoints and honouring windows).
    newton_tol : float [K]
        Convergence of the Newton update (max |δT|).
    newton_max_iter : int

    Returns
    -------
    TransientResult

    Raises
    ------
    ConvergenceError
        Newton does not converge even at `dt_min`; the message gives the step number, the time
        and the residual.

    Examples
    --------
    Two nodes joined by a conductor relax with τ = C₁C₂/(G(C₁+C₂)) = 5 s:

    >>> net = build_network(["a", "b"], capacitance=[10.0, 10.0], conductors=[("a", "b", 1.0)])
    >>> r = integrate(net, [310.0, 290.0], 0.0, 10.0, ConstantLoads(np.zeros(2)), atol=1e-6)
    >>> round(float(r.T[-1, 0] - r.T[-1, 1]), 3), round(20.0 * math.exp(-2.0), 3)
    (2.707, 2.707)
    """
    if not (0.5 <= theta <= 1.0):
        raise InputError(f"theta: expected 0.5 (Crank-Nicolson) to 1 (backward Euler), got {theta}")
    if not (t1 > t0):
        raise InputError(f"integrate: t1 ({t1}) must exceed t0 ({t0})")
    if not (0 < dt_min <= dt_max):
        raise InputError(f"integrate: expected 0 < dt_min <= dt_max, got dt_min={dt_min}, dt_max={dt_max}")
    T = _check_T0(net, T0)
    free = net.free
    dense = net.n_free <= DENSE_LIMIT
    if dense:   # iteration-matrix factors kept across steps of equal dt
        LU = np.zeros((net.n_free, net.n_free))
        piv = np.zeros(net.n_free, dtype=np.int64)
    lu_dt = None
    kargs = _kernel_args(net)
    targs = _table_args(net)
    bps = np.array(sorted(b for b in breakpoints if t0 < b < t1) + [t1])
    wins = [(float(a), float(b), float(c)) for a, b, c in windows]

    def cap(t):
        c = dt_max
        for a, b, d in wins:
            if a - 1e-9 <= t < b:
                c = min(c, d)
        return c

    def win_start_after(t):
        starts = [a for a, b, d in wins if a > t + 1e-9]
        return min(starts) if starts else math.inf

    Q = np.asarray(loads(t0), dtype=float)
    F, _, out = net_heat(net, T, Q, jacobian=False)
    C = net.capacitance(T)
    H = net.enthalpy(T)
    ts, Ts, Ds = [t0], [T.copy()], [_rate(F, C, net)]
    led_abs, led_emit, led_st, led_res = [], [], [], []
    Qsum_prev = float(np.sum(Q[free]))
    out_prev = out
    n_rej = n_newton = 0
    t = t0
    dt = min(dt_init if adaptive else dt_max, cap(t0))
    prev_rate = None   # dT/dt at the previous accepted point (None right after a breakpoint)
    dt_prev = None
    step = 0
    while t < t1 - 1e-12 * max(1.0, abs(t1)):
        nb = bps[np.searchsorted(bps, t + 1e-9 * max(1.0, abs(t)))]
        dt = min(dt, cap(t))
        hit = False
        # land on breakpoints and window starts exactly
        target = min(nb, win_start_after(t))
        if t + dt >= target - 1e-9 * max(1.0, dt):
            dt = target - t
            hit = target == nb
        elif t + 2 * dt > target:   # avoid a sliver step before a breakpoint
            dt = 0.5 * (target - t)
        tn = t + dt
        Qn = np.asarray(loads(tn), dtype=float)
        rate_n = Ds[-1]
        # predictor: AB2 when a history exists, else forward Euler
        if prev_rate is not None and dt_prev is not None:
            r = dt / dt_prev
            pred = T[free] + 0.5 * dt * ((2.0 + r) * rate_n[free] - r * prev_rate[free])
        else:
            pred = T[free] + dt * rate_n[free]
        x = np.where(pred > 0.2 * T[free], pred, T[free])
        rhs_old = (1.0 - theta) * F[free]
        ok = False
        R = None
        if dense:
            x, ok, its, Fn, Hn, Cn, out_n, rmax, refreshed = _kernels.newton_step(
                np.ascontiguousarray(x), T, H[free], rhs_old, Qn, dt, theta, newton_tol, newton_max_iter,
                LU, piv, lu_dt is not None and abs(dt - lu_dt) <= 0.3 * lu_dt, *kargs, free, *targs)
            n_newton += its
            lu_dt = (dt if refreshed else lu_dt) if ok else None
            Tf = T.copy()
            Tf[free] = x
        else:
            for it in range(newton_max_iter):
                n_newton += 1
                Tf = T.copy()
                Tf[free] = x
                Fn, ent, out_n = net_heat(net, Tf, Qn)
                Hn = net.enthalpy(Tf)
                R = (Hn[free] - H[free]) - dt * (theta * Fn[free] + rhs_old)
                Cn = net.capacitance(Tf)
                A = _jacobian_matrix(net, ent, Cn[free], dt * theta)
                delta = -_solve(A, R)
                if not np.all(np.isfinite(delta)):
                    break
                lim = 0.5 * np.maximum(x, 1.0)
                delta = np.clip(delta, -lim, lim)
                x = x + delta
                if np.max(np.abs(delta)) < newton_tol:
                    ok = True
                    break
            if ok:
                Tf = T.copy()
                Tf[free] = x
                Fn, _, out_n = net_heat(net, Tf, Qn, jacobian=False)
                Hn = net.enthalpy(Tf)
                Cn = net.capacitance(Tf)
                R = (Hn[free] - H[free]) - dt * (theta * Fn[free] + rhs_old)
                rmax = float(np.max(np.abs(R)))
                if np.any(x <= 0):
                    ok = False
            else:
                rmax = float("nan") if R is None else float(np.max(np.abs(R)))
        if not ok:
            n_rej += 1
            if dt <= dt_min * (1 + 1e-9):
                raise ConvergenceError(
                    f"thermal transient: Newton did not converge at step {step + 1}, t = {tn:.6g} s "
                    f"(dt = {dt:.3g} s, residual {rmax:.3g} J after {newton_max_iter} iterations); "
                    "reduce dt_min/dt_max or check the network")
            dt = max(dt_min, 0.25 * dt)
            continue
        # local error estimate
        if adaptive:
            if prev_rate is not None and dt_prev is not None and theta == 0.5:
                est = (x - pred) / (3.0 * (1.0 + dt_prev / dt))
            else:
                est = 0.5 * (x - pred)
            err = float(np.max(np.abs(est) / (atol + rtol * np.abs(x))))
            if err > 1.0 and dt > dt_min * (1 + 1e-9):
                n_rej += 1
                dt = max(dt_min, dt * max(0.2, 0.9 * err ** (-1.0 / 3.0)))
                continue
            fac = 2.0 if err == 0 else min(2.0, max(0.5, 0.9 * err ** (-1.0 / 3.0)))
        else:
            fac = 1.0
        # accept
        step += 1
        Qsum = float(np.sum(Qn[free]))
        absorbed = dt * (theta * Qsum + (1.0 - theta) * Qsum_prev)
        emitted = dt * (theta * out_n + (1.0 - theta) * out_prev)
        stored = float(np.sum(Hn[free]) - np.sum(H[free]))
        led_abs.append(absorbed); led_emit.append(emitted); led_st.append(stored)
        led_res.append(stored + emitted - absorbed)
        prev_rate = None if hit else Ds[-1]
        dt_prev = dt
        T, F, H, Qsum_prev, out_prev = Tf, Fn, Hn, Qsum, out_n
        t = tn
        ts.append(t); Ts.append(T.copy()); Ds.append(_rate(F, Cn, net))
        dt = dt * fac if adaptive else dt_max
    return TransientResult(
        t=np.array(ts), T=np.array(Ts), dTdt=np.array(Ds), absorbed=np.array(led_abs),
        emitted=np.array(led_emit), stored=np.array(led_st), residual=np.array(led_res),
        n_steps=step, n_rejected=n_rej, n_newton=n_newton,
        method="crank-nicolson" if theta == 0.5 else f"theta={theta:g}",
    )


def _rate(F, C, net):
    out = np.zeros(net.n)
    out[net.free] = F[net.free] / C[net.free]
    return out


def integrate_ivp(
    net: ThermalNetwork,
    T0,
    t0: float,
    t1: float,
    loads: Callable[[float], np.ndarray],
    *,
    method: str = "BDF",
    rtol: float = 1e-6,
    atol: float = 1e-4,
    max_step: float = np.inf,
    breakpoints: Sequence[float] = (),
    t_eval=None,
    sparse_jacobian: bool = True,
) -> TransientResult:
    """Reference path: scipy ``solve_ivp`` on dT/dt = F(T, t)/C(T), restarted at breakpoints.

    Parameters
    ----------
    net, T0, t0, t1, loads
        As in `integrate`.
    method : str
        A ``solve_ivp`` method; implicit ones ("BDF", "Radau", "LSODA") use the analytic
        Jacobian, sparse when `sparse_jacobian`.
    rtol, atol, max_step
        Passed to ``solve_ivp``.
    breakpoints : sequence of float [s]
        The integration restarts at each (loads have kinks there).
    t_eval : array_like, optional
        Output times; default: the solver's own steps.

    Returns
    -------
    TransientResult
        With an empty energy ledger (``solve_ivp`` integrates T, not enthalpy) and ``n_newton``
        counting right-hand-side evaluations.

    Examples
    --------
    >>> net = build_network(["a", "b"], capacitance=[10.0, 10.0], conductors=[("a", "b", 1.0)])
    >>> r = integrate_ivp(net, [310.0, 290.0], 0.0, 10.0, ConstantLoads(np.zeros(2)), rtol=1e-9, atol=1e-9)
    >>> round(float(r.T[-1, 0] - r.T[-1, 1]), 4)
    2.7067
    """
    from scipy.integrate import solve_ivp

    T = _check_T0(net, T0)
    free = net.free
    _, keep, flat, csr_pos, diag_pos, indptr, indices, _ = net._pattern
    nf = net.n_free
    nfev = [0]

    def full(y):
        Tf = net.T_boundary.copy()
        Tf[free] = y
        return Tf

    kargs = _kernel_args(net)
    targs = _table_args(net)
    J1 = np.zeros((1, 1))
    Fb, Hb, Cb = np.zeros(net.n), np.zeros(net.n), np.zeros(net.n)

    def rhs(t, y):
        # the same compiled evaluation as the Crank-Nicolson path, so that the comparison is
        # between the integrators, not between right-hand-side implementations
        nfev[0] += 1
        Tf = full(y)
        _kernels.evaluate(Tf, np.asarray(loads(t), dtype=float), False, J1, Fb, Hb, Cb, *kargs, *targs)
        return Fb[free] / Cb[free]

    def jac(t, y):
        Tf = full(y)
        F, ent, _ = net_heat(net, Tf, np.asarray(loads(t), dtype=float))
        C = net.capacitance(Tf)[free]
        dC = net.mass[free] * _slope_tables(net._pattern[0], "cp", net.mat[free], y)
        # d(F/C)/dT = J/C (row-scaled) - diag(F C'/C^2)
        data = np.bincount(csr_pos, ent[keep], indices.size)
        J = sp.csr_matrix((data, indices, indptr), shape=(nf, nf))
        J = sp.diags(1.0 / C) @ J - sp.diags(F[free] * dC / C**2)
        return J if sparse_jacobian else J.toarray()

    edges = [t0] + sorted(b for b in breakpoints if t0 < b < t1) + [t1]
    ts, Ys = [np.array([t0])], [T[free][None, :]]
    y = T[free]
    n_steps = 0
    t_eval = None if t_eval is None else np.asarray(t_eval, dtype=float)
    for a, b in zip(edges[:-1], edges[1:]):
        te = None
        if t_eval is not None:
            te = t_eval[(t_eval > a) & (t_eval <= b)]
            if te.size == 0 or te[-1] != b:
                te = np.append(te, b)
        kw = {"jac": jac} if method in ("BDF", "Radau", "LSODA") else {}
        sol = solve_ivp(rhs, (a, b), y, method=method, rtol=rtol, atol=atol, max_step=max_step,
                        t_eval=te, **kw)
        if not sol.success:
            raise ConvergenceError(f"solve_ivp ({method}) failed between t = {a:.6g} s and {b:.6g} s: {sol.message}")
        n_steps += int(sol.t.size)
        keep_t = sol.t > a
        ts.append(sol.t[keep_t])
        Ys.append(sol.y.T[keep_t])
        y = sol.y[:, -1]
    t_all = np.concatenate(ts)
    Y = np.vstack(Ys)
    Tfull = np.tile(net.T_boundary, (t_all.size, 1))
    Tfull[:, free] = Y
    D = np.zeros_like(Tfull)
    for k in range(t_all.size):
        D[k, free] = rhs(t_all[k], Y[k])
    empty = np.zeros(0)
    return TransientResult(t=t_all, T=Tfull, dTdt=D, absorbed=empty, emitted=empty, stored=empty,
                           residual=empty, n_steps=n_steps, n_rejected=0, n_newton=nfev[0],
                           method=f"solve_ivp-{method}")


def _check_paths_to_boundary(net: ThermalNetwork):
    n = net.n
    i = np.concatenate([net.g_i, net.r_i])
    j = np.concatenate([net.g_j, net.r_j])
    w = np.concatenate([net.g0 + net.g_floor, net.gr])
    m = w > 0
    A = sp.csr_matrix((np.ones(int(m.sum())), (i[m], j[m])), shape=(n, n))
    ncomp, labels = csgraph.connected_components(A, directed=False)
    grounded = set(labels[net.boundary].tolist())
    bad = [k for k in net.free if labels[k] not in grounded]
    if bad:
        raise InputError(f"thermal network: node {net.names[bad[0]]!r} has no path to a boundary node, "
                         "so no steady state exists")


def steady_state(net: ThermalNetwork, Q, T_guess=None, *, tol: float = 1e-9, max_iter: int = 100) -> np.ndarray:
    """Steady temperatures [K]: solve Σ heat = 0 at every diffusion node by damped Newton.

    Parameters
    ----------
    net : ThermalNetwork
    Q : array_like (n,) [W]
        Constant loads.
    T_guess : array_like, optional
        Start (default 300 K).
    tol : float [K]
    max_iter : int

    Raises
    ------
    InputError
        A diffusion node without a path to any boundary node.
    ConvergenceError
        No convergence in `max_iter` iterations.

    Examples
    --------
    >>> net = build_network(["plate", "space"], capacitance=[1.0, 0.0], boundary={"space": 0.0},
    ...                     radiators=[("plate", "space", 1.0)])
    >>> T = steady_state(net, [1367.0, 0.0])
    >>> round(float(T[0]), 2), round((1367.0 / 5.670374419e-8) ** 0.25, 2)
    (394.04, 394.04)
    """
    _check_paths_to_boundary(net)
    Q = np.asarray(Q, dtype=float)
    T = _check_T0(net, np.full(net.n, 300.0) if T_guess is None else T_guess)
    free = net.free
    zero = np.zeros(net.n_free)
    norm0 = None
    for it in range(max_iter):
        F, ent, _ = net_heat(net, T, Q)
        A = _jacobian_matrix(net, ent, zero, 1.0)   # = −∂F/∂T
        delta = _solve(A, F[free])
        if not np.all(np.isfinite(delta)):
            break
        # damping: never more than half a node's absolute temperature per iteration
        s = min(1.0, float(np.min(0.5 * T[free] / np.maximum(np.abs(delta), 1e-300))))
        T = T.copy()
        T[free] += s * delta
        norm0 = float(np.max(np.abs(s * delta)))
        if s == 1.0 and norm0 < tol:
            return T
    raise ConvergenceError(f"steady state: Newton did not converge in {max_iter} iterations "
                           f"(last update {norm0} K)")


def periodic_state(net: ThermalNetwork, loads, period: float, T0, *, tol: float = 1e-3,
                   max_periods: int = 30, t0: float = 0.0, integrator=None, **kw):
    """Repeat one period until the temperatures come back to within `tol` [K].

    Parameters
    ----------
    net, loads
        As in `integrate` (loads periodic with `period`).
    period : float [s]
    T0 : array_like [K]
        Start of the first period.
    tol : float [K]
        max |T(t0 + P) − T(t0)| for convergence.
    max_periods : int
    t0 : float [s]
    integrator : callable, optional
        ``integrator(net, T0, t0, t1, loads, **kw) -> TransientResult``; default `integrate`
        (`integrate_ivp` gives the solve_ivp reference path).
    **kw
        Passed to the integrator (breakpoints are not shifted: give them for [t0, t0+P]).

    Returns
    -------
    result : TransientResult
        The last, converged period.
    n_periods : int

    Raises
    ------
    ConvergenceError
        Not periodic after `max_periods` periods.

    Notes
    -----
    When successive orbit-to-orbit changes shrink by a steady ratio (one slow mode, e.g. the
    shielded boom), an Aitken-type extrapolation jumps ahead along that mode.

    Examples
    --------
    A node heated half of each 100 s period and cooled through G to a 0 K sink:

    >>> net = build_network(["a", "sink"], capacitance=[100.0, 0.0], boundary={"sink": 0.0},
    ...                     conductors=[("a", "sink", 1.0)])
    >>> L = TabulatedLoads(np.array([0.0, 50.0, 50.0 + 1e-9, 100.0]),
    ...                    np.array([[400.0, 0.0], [400.0, 0.0], [0.0, 0.0], [0.0, 0.0]]), period=100.0)
    >>> res, k = periodic_state(net, L, 100.0, [300.0, 0.0], breakpoints=[50.0], atol=1e-4)
    >>> from scipy.integrate import trapezoid
    >>> bool(abs(res.T[-1, 0] - res.T[0, 0]) < 1e-3)
    True
    >>> round(float(trapezoid(res.T[:, 0], res.t)) / 100.0, 2)     # time mean = mean Q / G
    200.0
    """
    T = _check_T0(net, T0)
    d_prev = None
    for k in range(1, max_periods + 1):
        res = (integrator or integrate)(net, T, t0, t0 + period, loads, **kw)
        step = res.T[-1] - res.T[0]
        d = float(np.max(np.abs(step)))
        if d < tol:
            return res, k
        T = res.T[-1]
        # Aitken-type extrapolation along the slowest mode: when successive orbit-to-orbit
        # changes shrink by a steady ratio r, the fixed point lies r/(1-r) changes ahead
        if d_prev is not None:
            r = float(step @ d_prev / (d_prev @ d_prev))
            if 0.05 < r < 0.98 and np.linalg.norm(step - r * d_prev) < 0.3 * np.linalg.norm(step):
                T = T + (r / (1.0 - r)) * step
                T[net.free] = np.maximum(T[net.free], 0.5 * res.T[-1][net.free])
                d_prev = None
                continue
        d_prev = step
    raise ConvergenceError(f"periodic state: still changing by {d:.3g} K per period after {max_periods} periods")
