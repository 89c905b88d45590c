"""Finite-element core: nodes with six DOFs, sparse assembly, constraints, labelled DOFs.

`FEAssembler` collects nodes, elements (beams, trusses, point masses, springs, bushings and hinges
between coincident nodes), rigid links (multi-point constraints) and fixed DOFs, then
`FEAssembler.build` assembles sparse K and M (and the viscous damping C of dampers, if any) and eliminates the
constraints through one transformation ``u_full = T u`` (so ``K = Tᵀ K_full T``). DOFs that no
element touches (the rotations of a node that only trusses meet) are dropped the same way. The
result, `FEModel`, is frozen: matrices in the independent DOFs, each DOF labelled by its node
name and component (``ux, uy, uz, rx, ry, rz``, global axes).

Offers
------
COMPONENTS            the six DOF components of a node
BeamSection           section properties of a beam (frozen)
FEAssembler           mutable collector -> `FEModel`
FEModel               K, M (and C, if the model has dampers; scipy.sparse CSC), DOF labels,
                      `dof_index`, `rigid_body_modes`
hinge_stiffness       6x6 rotational stiffness of a hinge about an arbitrary axis (free + locked parts)
rigid_body_field      6 rigid-body displacement fields at given nodes about a reference point

References
----------
- R. D. Cook et al., *Concepts and Applications of FEA*, 4th ed., §9.2 (multipoint constraints
  by transformation), §2.7 (sparse assembly).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp

from jitterlab.errors import InputError
from jitterlab.structure import beams

__all__ = ["COMPONENTS", "BeamSection", "FEAssembler", "FEModel", "rigid_body_field", "hinge_stiffness"]

#: Components of a node's six DOFs (global axes; in jitterlab's structure models global = V1,V2,V3).
COMPONENTS = ("ux", "uy", "uz", "rx", "ry", "rz")


@dataclasses.dataclass(frozen=True)
class BeamSection:
    """Section and material of a beam.

    Attributes
    ----------
    E, G : float [Pa]
    A : float [m²]
    Iy, Iz : float [m⁴]
        Second moments about the local y and z axes.
    J : float [m⁴]
        Torsion constant.
    mass_per_length : float [kg/m]
    polar_inertia_per_length : float [kg·m]
        Rotary inertia about the axis per length (ρ·(Iy + Iz) for a solid or closed section).
    shear_area_y, shear_area_z : float [m²] or None
        κA for Timoshenko elements; None for Euler–Bernoulli.
    """

    E: float
    G: float
    A: float
    Iy: float
    Iz: float
    J: float
    mass_per_length: float
    polar_inertia_per_length: float = 0.0
    shear_area_y: float | None = None
    shear_area_z: float | None = None

    @classmethod
    def thin_tube(cls, E, G, density, diameter, wall, torsion_constant=None, timoshenko=False):
        """Closed thin circular tube (I = π R³ t); `torsion_constant` overrides J = 2 π R³ t.

        Examples
        --------
        >>> s = BeamSection.thin_tube(193e9, 74e9, 7900.0, 0.022, 1e-4)
        >>> round(s.E * s.Iy, 1)      # N·m², hst-parameters.md §5.4 (D = 21.8 mm: 79)
        80.7
        """
        R = diameter / 2.0
        A = 2.0 * np.pi * R * wall
        I = np.pi * R**3 * wall
        J = 2.0 * I if torsion_constant is None else torsion_constant
        sa = 0.5 * A if timoshenko else None  # κ = 1/2 for a thin circular tube
        return cls(E=E, G=G, A=A, Iy=I, Iz=I, J=J, mass_per_length=density * A,
                   polar_inertia_per_length=density * 2.0 * I, shear_area_y=sa, shear_area_z=sa)


def rigid_body_field(xyz, ref=(0.0, 0.0, 0.0)):
    """Rigid-body displacement of nodes for the 6 unit motions of a reference point.

    Parameters
    ----------
    xyz : array_like (nn, 3) [m]
    ref : array_like (3,) [m]

    Returns
    -------
    ndarray (nn, 6, 6): ``out[n, c, j]`` is component ``c`` (ux..rz) of node ``n`` for unit
    motion ``j`` (translations x, y, z [m], then rotations about x, y, z [rad]) of `ref`.

    Examples
    --------
    >>> rigid_body_field([[0.0, 2.0, 0.0]])[0, :3, 3:] + 0.0  # u = θ × r, r = (0, 2, 0)
    array([[ 0.,  0., -2.],
           [ 0.,  0.,  0.],
           [ 2.,  0.,  0.]])
    """
    r = np.atleast_2d(np.asarray(xyz, dtype=float)) - np.asarray(ref, dtype=float)
    nn = len(r)
    out = np.zeros((nn, 6, 6))
    out[:, :3, :3] = np.eye(3)
    out[:, 3:, 3:] = np.eye(3)
    # θ × r = −[r]× θ
    out[:, 0, 4], out[:, 0, 5] = r[:, 2], -r[:, 1]
    out[:, 1, 3], out[:, 1, 5] = -r[:, 2], r[:, 0]
    out[:, 2, 3], out[:, 2, 4] = r[:, 1], -r[:, 0]
    return out


def hinge_stiffness(axis, stiffness, lock_stiffness):
    """3x3 rotational stiffness of a hinge: `stiffness` about `axis`, `lock_stiffness` about the other two.

    ``K_r = k a aᵀ + k_lock (I − a aᵀ)`` with ``a`` the unit hinge axis (global axes): a relative
    rotation ``φ a`` about the axis meets the hinge spring k, any rotation perpendicular to it the
    (stiff) lock. Also gives the damping matrix of a hinge damper (``lock_stiffness = 0``).

    Parameters
    ----------
    axis : array_like (3,)
        Hinge axis (normalised here).
    stiffness, lock_stiffness : float [N·m/rad]  (or [N·m·s/rad] for a damper)

    Returns
    -------
    ndarray (3, 3)

    Examples
    --------
    >>> hinge_stiffness((0.0, 0.0, 2.0), 5.0, 1e6).diagonal()
    array([1.e+06, 1.e+06, 5.e+00])
    """
    a = np.asarray(axis, dtype=float).reshape(3)
    norm = np.linalg.norm(a)
    if not norm > 0.0:
        raise InputError("hinge axis: expected a non-zero vector")
    a = a / norm
    P = np.outer(a, a)
    return float(stiffness) * P + float(lock_stiffness) * (np.eye(3) - P)


def _as_3x3(v, name):
    """A 3x3 matrix from a scalar (isotropic), a (3,) diagonal or a (3, 3) matrix."""
    v = np.asarray(v, dtype=float)
    if v.ndim == 0:
        return float(v) * np.eye(3)
    if v.shape == (3,):
        return np.diag(v)
    if v.shape == (3, 3):
        return 0.5 * (v + v.T)
    raise InputError(f"{name}: expected a scalar, 3 values or a 3x3 matrix, got shape {v.shape}")


@dataclasses.dataclass(frozen=True)
class FEModel:
    """An assembled finite-element model in its independent DOFs.

    Attributes
    ----------
    node_names : tuple of str
    xyz : ndarray (nn, 3) [m]
    K, M : scipy.sparse.csc_matrix (n, n)
        Stiffness (elastic + geometric) [N/m, N, N·m] and mass [kg, kg·m, kg·m²].
    dof_node : ndarray (n,) int
        Node index of each independent DOF.
    dof_comp : ndarray (n,) int
        Component index (into `COMPONENTS`) of each independent DOF.
    T : scipy.sparse.csr_matrix (6·nn, n)
        Full node DOFs (node-major, ux..rz) from the independent DOFs.
    C : scipy.sparse.csc_matrix (n, n) or None
        Viscous damping [N·s/m, N·m·s/rad] of the model's dampers (bushings, hinges); None if
        it has none.
    """

    node_names: tuple
    xyz: np.ndarray
    K: sp.csc_matrix
    M: sp.csc_matrix
    dof_node: np.ndarray
    dof_comp: np.ndarray
    T: sp.csr_matrix
    C: sp.csc_matrix | None = None

    @property
    def n_dof(self) -> int:
        """Number of independent DOFs."""
        return self.K.shape[0]

    def node_index(self, name: str) -> int:
        try:
            return self.node_names.index(name)
        except ValueError:
            raise InputError(f"unknown node {name!r}") from None

    def dof_index(self, node: str, comp: str) -> int:
        """Index of the independent DOF `comp` of `node` (InputError if it is constrained)."""
        n = self.node_index(node)
        c = COMPONENTS.index(comp)
        hit = np.flatnonzero((self.dof_node == n) & (self.dof_comp == c))
        if len(hit) != 1:
            raise InputError(f"DOF {node}:{comp} is constrained or dropped, not independent")
        return int(hit[0])

    def full_rows(self, node: str, comps=COMPONENTS) -> sp.csr_matrix:
        """Rows of `T` giving DOFs `comps` of `node` (also for constrained nodes)."""
        n = self.node_index(node)
        return self.T[[6 * n + COMPONENTS.index(c) for c in comps]]

    def rigid_body_modes(self, ref=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(n, 6) rigid-body motions of the independent DOFs about `ref` (translations, rotations)."""
        field = rigid_body_field(self.xyz[self.dof_node], ref)
        return field[np.arange(self.n_dof), self.dof_comp, :]

    def labels(self) -> list[str]:
        """``"node:comp"`` for every independent DOF."""
        return [f"{self.node_names[n]}:{COMPONENTS[c]}" for n, c in zip(self.dof_node, self.dof_comp)]


class FEAssembler:
    """Collects a model; `build` returns the frozen `FEModel`.

    Examples
    --------
    A 2 m cantilever of one beam element; its tip flexibility is L³/(3EI):

    >>> fe = FEAssembler()
    >>> a, b = fe.add_node("root", (0, 0, 0)), fe.add_node("tip", (2, 0, 0))
    >>> fe.add_beams([a], [b], BeamSection(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0), orientation=(0, 1, 0))
    >>> fe.fix("root")
    >>> m = fe.build()
    >>> i = m.dof_index("tip", "uy")
    >>> round(float(np.linalg.inv(m.K.toarray())[i, i]), 12)
    2.666666666667
    """

    def __init__(self):
        self._names: list[str] = []
        self._index: dict[str, int] = {}
        self._xyz: list = []
        self._k: list = []   # (dofs (ne, nd), mats (ne, nd, nd))
        self._kg: list = []  # geometric (pre-stress) stiffness, kept apart for the co-rotational correction
        self._m: list = []
        self._c: list = []   # viscous damping (bushings, hinge dampers)
        self._links: dict[int, int] = {}
        self._fixed: set[int] = set()

    # ---------------------------------------------------------------- nodes
    def add_node(self, name: str, xyz) -> int:
        if name in self._index:
            raise ValueError(f"duplicate node name {name!r}")
        self._index[name] = len(self._names)
        self._names.append(name)
        self._xyz.append(np.asarray(xyz, dtype=float).reshape(3))
        return len(self._names) - 1

    def add_nodes(self, names, xyz) -> np.ndarray:
        return np.array([self.add_node(n, x) for n, x in zip(names, np.asarray(xyz, dtype=float))], dtype=int)

    def xyz(self, idx):
        return np.array(self._xyz)[np.atleast_1d(idx)]

    # ---------------------------------------------------------------- elements
    def add_beams(self, n1, n2, section: BeamSection, orientation, axial_force=0.0, mass="consistent"):
        """Beam elements between node arrays `n1`, `n2` (local y in the plane of `orientation`).

        `axial_force` [N] (tension > 0) adds the geometric stiffness of that pre-load.
        """
        n1 = np.atleast_1d(np.asarray(n1, dtype=int))
        n2 = np.atleast_1d(np.asarray(n2, dtype=int))
        x1, x2 = self.xyz(n1), self.xyz(n2)
        L = np.linalg.norm(x2 - x1, axis=1)
        lam = beams.beam_rotation(x1, x2, orientation)
        s = section
        k = beams.beam_stiffness_local(L, s.E, s.G, s.A, s.Iy, s.Iz, s.J, s.shear_area_y, s.shear_area_z)
        m = beams.beam_mass_local(L, s.mass_per_length, s.polar_inertia_per_length, kind=mass)
        dofs = np.concatenate([6 * n1[:, None] + np.arange(6), 6 * n2[:, None] + np.arange(6)], axis=1)
        if np.any(np.asarray(axial_force) != 0.0):
            kg = beams.beam_geometric_local(L, axial_force, s.A, s.Iy + s.Iz)
            self._kg.append((dofs, beams.transform_12(kg, lam)))
        self._k.append((dofs, beams.transform_12(k, lam)))
        self._m.append((dofs, beams.transform_12(m, lam)))

    def add_trusses(self, n1, n2, EA, axial_force=0.0, mass_per_length=0.0, mass="lumped"):
        """Truss (cable/strip) elements: translations only; `axial_force` > 0 is a pre-tension."""
        n1 = np.atleast_1d(np.asarray(n1, dtype=int))
        n2 = np.atleast_1d(np.asarray(n2, dtype=int))
        k, kg, m = beams.truss_matrices(self.xyz(n1), self.xyz(n2), EA, axial_force, mass_per_length, kind=mass)
        dofs = np.concatenate([6 * n1[:, None] + np.arange(3), 6 * n2[:, None] + np.arange(3)], axis=1)
        self._k.append((dofs, k))
        if np.any(np.asarray(axial_force) != 0.0):
            self._kg.append((dofs, kg))
        self._m.append((dofs, m))

    def add_point_mass(self, node: int, mass: float, inertia=None, offset=(0.0, 0.0, 0.0)):
        """Rigid point mass with rotary inertia (about its own c.g., at `offset` from the node)."""
        dofs = (6 * node + np.arange(6))[None]
        self._m.append((dofs, beams.point_mass_matrix(mass, inertia, offset)[None]))

    def add_spring(self, node: int, comp: str, stiffness: float, node2: int | None = None):
        """Grounded (or node-to-node) spring on one component [N/m or N·m/rad]."""
        c = COMPONENTS.index(comp)
        if node2 is None:
            self._k.append((np.array([[6 * node + c]]), np.array([[[stiffness]]])))
        else:
            kk = stiffness * np.array([[[1.0, -1.0], [-1.0, 1.0]]])
            self._k.append((np.array([[6 * node + c, 6 * node2 + c]]), kk))

    def add_bushing(self, node1: int, node2: int, translational, rotational,
                    translational_damping=0.0, rotational_damping=0.0):
        """Six-DOF spring (and viscous damper) between two coincident nodes (a CBUSH-like joint).

        The force on node 2 is ``−K_t (u₂ − u₁)``, the moment ``−K_r (θ₂ − θ₁)`` (damping alike
        on the relative velocities). Each stiffness or damping is a scalar (isotropic), 3 values
        (diagonal, global axes) or a 3x3 matrix in global axes. The nodes must coincide: a
        translational spring between distinct points would be strained by a rigid rotation.

        Parameters
        ----------
        node1, node2 : int
        translational : float or array_like [N/m]
        rotational : float or array_like [N·m/rad]
        translational_damping : float or array_like [N·s/m]
        rotational_damping : float or array_like [N·m·s/rad]
        """
        x1, x2 = self.xyz(node1)[0], self.xyz(node2)[0]
        if np.linalg.norm(x2 - x1) > 1e-9 * max(1.0, np.linalg.norm(x1)):
            raise InputError(f"bushing {self._names[node1]!r}-{self._names[node2]!r}: expected coincident "
                             f"nodes, they are {np.linalg.norm(x2 - x1):.3g} m apart")
        dofs = np.concatenate([6 * node1 + np.arange(6), 6 * node2 + np.arange(6)])[None]
        pair = np.array([[1.0, -1.0], [-1.0, 1.0]])

        def block(t, r, nt, nr):
            b = np.zeros((6, 6))
            b[:3, :3] = _as_3x3(t, nt)
            b[3:, 3:] = _as_3x3(r, nr)
            return np.kron(pair, b)[None]

        self._k.append((dofs, block(translational, rotational, "translational stiffness", "rotational stiffness")))
        Cb = block(translational_damping, rotational_damping, "translational damping", "rotational damping")
        if np.any(Cb != 0.0):
            self._c.append((dofs, Cb))

    def add_hinge(self, node1: int, node2: int, axis, stiffness: float, damping: float = 0.0, *,
                  lock_translational: float, lock_rotational: float):
        """Hinge between two coincident nodes: a rotational spring and damper about `axis`.

        The other five relative DOFs are held by lock springs (`lock_translational` [N/m] on the
        three translations, `lock_rotational` [N·m/rad] on the two rotations perpendicular to
        the axis); `hinge_stiffness` gives the rotational part.

        Parameters
        ----------
        node1, node2 : int
        axis : array_like (3,)
            Hinge axis, global axes (normalised here).
        stiffness : float [N·m/rad]
        damping : float [N·m·s/rad]
        lock_translational : float [N/m]
        lock_rotational : float [N·m/rad]
        """
        self.add_bushing(node1, node2, lock_translational, hinge_stiffness(axis, stiffness, lock_rotational),
                         rotational_damping=hinge_stiffness(axis, damping, 0.0))

    # ---------------------------------------------------------------- constraints
    def add_rigid_link(self, master: int, slave: int):
        """Rigid link (RBE2-like): all six DOFs of `slave` follow `master` rigidly."""
        if slave in self._links or slave == master:
            raise ValueError(f"node {self._names[slave]!r} is already a dependent node")
        self._links[slave] = master

    def fix(self, node, comps=COMPONENTS):
        """Single-point constraints: fix components `comps` of `node` (name or index)."""
        n = self._index[node] if isinstance(node, str) else int(node)
        for c in comps:
            self._fixed.add(6 * n + COMPONENTS.index(c))

    # ---------------------------------------------------------------- build
    def _assemble(self, parts, n):
        if not parts:
            return sp.csr_matrix((n, n))
        rows, cols, vals = [], [], []
        for dofs, mats in parts:
            nd = dofs.shape[1]
            rows.append(np.repeat(dofs, nd, axis=1).ravel())
            cols.append(np.tile(dofs, (1, nd)).ravel())
            vals.append(mats.reshape(len(dofs), -1).ravel())
        A = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
        A.sum_duplicates()
        return A

    def build(self, corotational_node: str | None = None) -> FEModel:
        """Assemble K and M, apply rigid links and fixed DOFs, drop untouched DOFs.

        Parameters
        ----------
        corotational_node : str, optional
            Refer the geometric (pre-stress) stiffness to the frame of this node:
            ``K_g ← Pᵀ K_g P`` with ``P = I − R E`` (R: rigid-body modes about the node, E: its six
            DOFs), i.e. the pre-stress rotates with that node. A pre-stress that is not in
            equilibrium node by node in the model (the blanket tension is carried between strips
            and booms by spreader-bar bending, which a linear axial-force K_g omits) otherwise
            makes rigid rotations strain the structure; this makes them exactly stress-free,
            and leaves the matrices with that node clamped unchanged. Sparse: the correction only
            touches the node's DOFs and the nodes whose pre-stress is unbalanced.
        """
        nn = len(self._names)
        n = 6 * nn
        Kf = self._assemble(self._k, n) + self._assemble(self._kg, n)
        Kgf = self._assemble(self._kg, n) if self._kg else None
        Mf = self._assemble(self._m, n)
        Cf = self._assemble(self._c, n) if self._c else None
        xyz = np.array(self._xyz).reshape(nn, 3)
        for s, m in self._links.items():
            if m in self._links:
                raise ValueError(f"rigid link: master {self._names[m]!r} is itself a dependent node")
        touched = np.asarray(abs(Kf).sum(axis=1)).ravel() + np.asarray(abs(Mf).sum(axis=1)).ravel() > 0
        if Cf is not None:
            touched |= np.asarray(abs(Cf).sum(axis=1)).ravel() > 0
        # A master node must keep its DOFs if any slave of it is touched.
        dependent = np.zeros(n, bool)
        for s in self._links:
            dependent[6 * s:6 * s + 6] = True
            if touched[6 * s:6 * s + 6].any():
                touched[6 * self._links[s]:6 * self._links[s] + 6] = True
        fixed = np.zeros(n, bool)
        fixed[list(self._fixed)] = True
        indep = np.flatnonzero(touched & ~dependent & ~fixed)
        col_of = -np.ones(n, int)
        col_of[indep] = np.arange(len(indep))
        rows, cols, vals = [indep], [np.arange(len(indep))], [np.ones(len(indep))]
        for s, m in self._links.items():
            field = rigid_body_field(xyz[s][None], xyz[m])[0]  # slave comps from master motion
            for cs in range(6):
                for cm in range(6):
                    w = field[cs, cm]
                    j = col_of[6 * m + cm]
                    if w != 0.0 and j >= 0:
                        rows.append(np.array([6 * s + cs]))
                        cols.append(np.array([j]))
                        vals.append(np.array([w]))
        T = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(n, len(indep))).tocsr()
        K = (T.T @ Kf @ T).tocsc()
        M = (T.T @ Mf @ T).tocsc()
        model = FEModel(node_names=tuple(self._names), xyz=xyz, K=K, M=M,
                        dof_node=indep // 6, dof_comp=indep % 6, T=T)
        if corotational_node is not None and Kgf is not None:
            Kg = (T.T @ Kgf @ T).tocsr()
            node = self._index[corotational_node]
            S = np.array([model.dof_index(corotational_node, c) for c in COMPONENTS])
            R = model.rigid_body_modes(xyz[node])
            G = sp.csr_matrix(Kg @ R)                       # (n, 6), rows only where unbalanced
            E = sp.csr_matrix((np.ones(6), (np.arange(6), S)), shape=(6, model.n_dof))
            RG = R.T @ G.toarray()
            corr = -(G @ E) - (G @ E).T + E.T @ sp.csr_matrix(0.5 * (RG + RG.T)) @ E
            K = (K + corr).tocsc()
        K = ((K + K.T) * 0.5).tocsc()
        M = ((M + M.T) * 0.5).tocsc()
        C = None
        if Cf is not None:
            C = T.T @ Cf @ T
            C = ((C + C.T) * 0.5).tocsc()
        return dataclasses.replace(model, K=K, M=M, C=C)
