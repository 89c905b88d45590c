"""Element matrices: 3-D beams (Euler–Bernoulli or Timoshenko), trusses, point masses.

Every function is vectorised over elements: lengths and section properties are arrays of shape
``(ne,)`` (or scalars) and the matrices come back as ``(ne, 12, 12)`` (beams) or ``(ne, 6, 6)``
(trusses). Local DOF order per node: ``ux, uy, uz, rx, ry, rz``; local x runs from node 1 to
node 2, local y and z are principal axes of the section.

Offers
------
beam_stiffness_local     elastic stiffness, Euler–Bernoulli or Timoshenko (shear areas given)
beam_mass_local          consistent or lumped (HRZ) mass
beam_geometric_local     geometric (pre-stress) stiffness for an axial force N (tension > 0)
beam_rotation            3x3 direction cosines from the element axis and an orientation vector
transform_12             λᵀ k λ for 12x12 element matrices
truss_matrices           axial stiffness, geometric stiffness and mass of 2-node trusses
point_mass_matrix        6x6 mass of a rigid point mass with rotary inertia, offset allowed

References
----------
- J. S. Przemieniecki, *Theory of Matrix Structural Analysis*, McGraw-Hill 1968, §5.6
  (shear-deformable beam stiffness), §11 (consistent mass), §15 (geometric stiffness).
- E. Hinton, T. Rock, O. C. Zienkiewicz, "A note on mass lumping and related processes in the
  finite element method", Earthquake Eng. Struct. Dyn. 4 (1976) 245–249 (HRZ lumping).
- R. D. Cook et al., *Concepts and Applications of Finite Element Analysis*, 4th ed., §18.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "beam_stiffness_local",
    "beam_mass_local",
    "beam_geometric_local",
    "beam_rotation",
    "transform_12",
    "truss_matrices",
    "point_mass_matrix",
]


def _b(x, ne):
    return np.broadcast_to(np.asarray(x, dtype=float), (ne,)).copy()


def _bending_block(c, L, phi, sign):
    """4x4 bending stiffness for (u, r, u, r); `sign` = +1 for the x-y plane, -1 for x-z."""
    s = sign
    k = np.zeros((len(L), 4, 4))
    k[:, 0, 0] = k[:, 2, 2] = 12.0
    k[:, 0, 2] = k[:, 2, 0] = -12.0
    k[:, 0, 1] = k[:, 1, 0] = k[:, 0, 3] = k[:, 3, 0] = s * 6.0 * L
    k[:, 2, 1] = k[:, 1, 2] = k[:, 2, 3] = k[:, 3, 2] = -s * 6.0 * L
    k[:, 1, 1] = k[:, 3, 3] = (4.0 + phi) * L**2
    k[:, 1, 3] = k[:, 3, 1] = (2.0 - phi) * L**2
    return k * (c / ((1.0 + phi) * L**3))[:, None, None]


def beam_stiffness_local(L, E, G, A, Iy, Iz, J, shear_area_y=None, shear_area_z=None):
    """Local 12x12 stiffness of 3-D beam elements.

    Parameters
    ----------
    L : array_like (ne,) [m]
        Element lengths.
    E, G : array_like [Pa]
        Young's and shear moduli.
    A : array_like [m²]
        Cross-section area.
    Iy, Iz : array_like [m⁴]
        Second moments about local y and z (bending in the x-z and x-y planes).
    J : array_like [m⁴]
        Torsion constant (St Venant).
    shear_area_y, shear_area_z : array_like [m²], optional
        Effective shear areas κA for shear along y and z. ``None`` (default): Euler–Bernoulli.

    Returns
    -------
    ndarray (ne, 12, 12) [N/m, N, N·m]

    References
    ----------
    Przemieniecki (1968), Eq. (5.116).

    Examples
    --------
    Tip deflection of a cantilever under a unit tip load is L³/(3EI):

    >>> k = beam_stiffness_local(2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)[0]
    >>> free = [7, 11]                 # uy2, rz2 of node 2 (node 1 clamped)
    >>> round(float(np.linalg.solve(k[np.ix_(free, free)], [1.0, 0.0])[0]), 12)
    2.666666666667
    """
    L = np.atleast_1d(np.asarray(L, dtype=float))
    ne = len(L)
    E, G, A, Iy, Iz, J = (_b(x, ne) for x in (E, G, A, Iy, Iz, J))
    phi_y = np.zeros(ne) if shear_area_y is None else 12.0 * E * Iz / (G * _b(shear_area_y, ne) * L**2)
    phi_z = np.zeros(ne) if shear_area_z is None else 12.0 * E * Iy / (G * _b(shear_area_z, ne) * L**2)
    k = np.zeros((ne, 12, 12))
    ax = E * A / L
    tor = G * J / L
    for (i, j), c in (((0, 6), ax), ((3, 9), tor)):
        k[:, i, i] = k[:, j, j] = c
        k[:, i, j] = k[:, j, i] = -c
    idx_xy = [1, 5, 7, 11]
    idx_xz = [2, 4, 8, 10]
    k[:, np.array(idx_xy)[:, None], np.array(idx_xy)[None, :]] = _bending_block(E * Iz, L, phi_y, +1)
    k[:, np.array(idx_xz)[:, None], np.array(idx_xz)[None, :]] = _bending_block(E * Iy, L, phi_z, -1)
    return k


def beam_mass_local(L, mass_per_length, polar_inertia_per_length=0.0, kind="consistent"):
    """Local 12x12 mass of 3-D beam elements.

    Parameters
    ----------
    L : array_like (ne,) [m]
    mass_per_length : array_like [kg/m]
    polar_inertia_per_length : array_like [kg·m]
        Rotary inertia about the element axis per unit length (ρ·I_p).
    kind : {"consistent", "lumped"}
        Consistent (cubic Hermite, Euler–Bernoulli shape functions; also used for Timoshenko
        elements, which is accurate for slender members) or HRZ-lumped (diagonal: mL/2 per
        translation, mL³/78 per bending rotation).

    Returns
    -------
    ndarray (ne, 12, 12) [kg, kg·m, kg·m²]

    Examples
    --------
    Both kinds keep the element's total mass:

    >>> for kind in ("consistent", "lumped"):
    ...     m = beam_mass_local(2.0, 3.0, kind=kind)[0]
    ...     print(kind, round(float(m[np.ix_([0, 6], [0, 6])].sum()), 12))
    consistent 6.0
    lumped 6.0
    """
    L = np.atleast_1d(np.asarray(L, dtype=float))
    ne = len(L)
    m = _b(mass_per_length, ne) * L
    jp = _b(polar_inertia_per_length, ne) * L
    out = np.zeros((ne, 12, 12))
    if kind == "lumped":
        for i in (0, 1, 2, 6, 7, 8):
            out[:, i, i] = m / 2.0
        for i in (3, 9):
            out[:, i, i] = jp / 2.0
        for i in (4, 5, 10, 11):
            out[:, i, i] = m * L**2 / 78.0
        return out
    if kind != "consistent":
        raise ValueError(f"kind: expected 'consistent' or 'lumped', got {kind!r}")
    for (i, j), c in (((0, 6), m), ((3, 9), jp)):
        out[:, i, i] = out[:, j, j] = c / 3.0
        out[:, i, j] = out[:, j, i] = c / 6.0
    for idx, s in (([1, 5, 7, 11], +1.0), ([2, 4, 8, 10], -1.0)):
        b = np.zeros((ne, 4, 4))
        b[:, 0, 0] = b[:, 2, 2] = 156.0
        b[:, 0, 2] = b[:, 2, 0] = 54.0
        b[:, 0, 1] = b[:, 1, 0] = s * 22.0 * L
        b[:, 2, 3] = b[:, 3, 2] = -s * 22.0 * L
        b[:, 0, 3] = b[:, 3, 0] = -s * 13.0 * L
        b[:, 1, 2] = b[:, 2, 1] = s * 13.0 * L
        b[:, 1, 1] = b[:, 3, 3] = 4.0 * L**2
        b[:, 1, 3] = b[:, 3, 1] = -3.0 * L**2
        ii = np.array(idx)
        out[:, ii[:, None], ii[None, :]] = b * (m / 420.0)[:, None, None]
    return out


def beam_geometric_local(L, axial_force, A=None, Ip=None):
    """Local 12x12 geometric stiffness for a constant axial force (tension positive).

    Parameters
    ----------
    L : array_like (ne,) [m]
    axial_force : array_like [N]
        Axial force N, tension > 0 (compression lowers the bending stiffness).
    A, Ip : array_like [m², m⁴], optional
        Area and polar moment; when given, the torsional (Wagner) term N·Ip/(A·L) is included.

    Returns
    -------
    ndarray (ne, 12, 12) [N/m, N, N·m]

    References
    ----------
    Przemieniecki (1968), Eq. (15.24) (consistent geometric stiffness, cubic shape functions).

    Examples
    --------
    A pinned-pinned column of one element: the smallest eigenvalue of K + λ K_g estimates the
    Euler load π²EI/L²; one element with only its end rotations free gives 12 EI/L², 22 %
    high (cubic shape functions), and refinement converges to π²:

    >>> import scipy.linalg
    >>> k = beam_stiffness_local(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)[0]
    >>> kg = beam_geometric_local(1.0, -1.0)[0]
    >>> free = [5, 11]               # the two end rotations in the x-y plane
    >>> lam = scipy.linalg.eigh(k[np.ix_(free, free)], -kg[np.ix_(free, free)], eigvals_only=True)
    >>> round(float(lam[0]), 6)
    12.0
    """
    L = np.atleast_1d(np.asarray(L, dtype=float))
    ne = len(L)
    N = _b(axial_force, ne)
    out = np.zeros((ne, 12, 12))
    for idx, s in (([1, 5, 7, 11], +1.0), ([2, 4, 8, 10], -1.0)):
        b = np.zeros((ne, 4, 4))
        b[:, 0, 0] = b[:, 2, 2] = 36.0
        b[:, 0, 2] = b[:, 2, 0] = -36.0
        b[:, 0, 1] = b[:, 1, 0] = b[:, 0, 3] = b[:, 3, 0] = s * 3.0 * L
        b[:, 2, 1] = b[:, 1, 2] = b[:, 2, 3] = b[:, 3, 2] = -s * 3.0 * L
        b[:, 1, 1] = b[:, 3, 3] = 4.0 * L**2
        b[:, 1, 3] = b[:, 3, 1] = -(L**2)
        ii = np.array(idx)
        out[:, ii[:, None], ii[None, :]] = b * (N / (30.0 * L))[:, None, None]
    if A is not None and Ip is not None:
        c = N * _b(Ip, ne) / (_b(A, ne) * L)
        out[:, 3, 3] = out[:, 9, 9] = c
        out[:, 3, 9] = out[:, 9, 3] = -c
    return out


def beam_rotation(x1, x2, orientation):
    """Direction cosines λ (ne, 3, 3): rows are the local x, y, z axes in global coordinates.

    Parameters
    ----------
    x1, x2 : array_like (ne, 3) [m]
        End-node coordinates.
    orientation : array_like (3,) or (ne, 3)
        A vector in the local x-y plane (not parallel to the axis); local z = x × v.

    Examples
    --------
    >>> beam_rotation([[0, 0, 0]], [[0, 2, 0]], [1, 0, 0])[0].round(12) + 0.0
    array([[ 0.,  1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0., -1.]])
    """
    x1 = np.atleast_2d(np.asarray(x1, dtype=float))
    x2 = np.atleast_2d(np.asarray(x2, dtype=float))
    ex = x2 - x1
    L = np.linalg.norm(ex, axis=1)
    if np.any(L <= 0):
        raise ValueError("beam_rotation: zero-length element")
    ex = ex / L[:, None]
    v = np.broadcast_to(np.asarray(orientation, dtype=float), ex.shape)
    ez = np.cross(ex, v)
    nz = np.linalg.norm(ez, axis=1)
    if np.any(nz < 1e-9 * np.linalg.norm(v, axis=1)):
        raise ValueError("beam_rotation: orientation vector parallel to the element axis")
    ez = ez / nz[:, None]
    ey = np.cross(ez, ex)
    return np.stack([ex, ey, ez], axis=1)


def transform_12(k_local, lam):
    """Global element matrices Tᵀ k T with T = blockdiag(λ, λ, λ, λ), shape (ne, 12, 12)."""
    ne = k_local.shape[0]
    T = np.zeros((ne, 12, 12))
    for b in range(4):
        T[:, 3 * b:3 * b + 3, 3 * b:3 * b + 3] = lam
    return np.einsum("eji,ejk,ekl->eil", T, k_local, T)


def truss_matrices(x1, x2, EA, axial_force=0.0, mass_per_length=0.0, kind="lumped"):
    """Global 6x6 stiffness, geometric stiffness and mass of 2-node trusses (translations only).

    Parameters
    ----------
    x1, x2 : array_like (ne, 3) [m]
    EA : array_like [N]
        Axial rigidity.
    axial_force : array_like [N]
        Pre-tension (> 0) or compression; the geometric stiffness is (N/L)(I − e eᵀ) per node
        pair, the string stiffness of a tensioned cable.
    mass_per_length : array_like [kg/m]
    kind : {"lumped", "consistent"}

    Returns
    -------
    k, kg, m : ndarray (ne, 6, 6)

    Examples
    --------
    A taut string element resists transverse motion with N/L:

    >>> k, kg, m = truss_matrices([[0, 0, 0]], [[2, 0, 0]], 1e3, axial_force=10.0, mass_per_length=1.0)
    >>> float(kg[0, 4, 4]), float(k[0, 0, 0]), float(m[0].sum())
    (5.0, 500.0, 6.0)
    """
    x1 = np.atleast_2d(np.asarray(x1, dtype=float))
    x2 = np.atleast_2d(np.asarray(x2, dtype=float))
    d = x2 - x1
    L = np.linalg.norm(d, axis=1)
    if np.any(L <= 0):
        raise ValueError("truss_matrices: zero-length element")
    ne = len(L)
    e = d / L[:, None]
    ee = np.einsum("ei,ej->eij", e, e)
    pat = np.array([[1.0, -1.0], [-1.0, 1.0]])
    k = np.kron(pat, np.ones((3, 3)))[None] * np.tile(ee, (1, 2, 2)) * (_b(EA, ne) / L)[:, None, None]
    perp = np.eye(3)[None] - ee
    kg = np.kron(pat, np.ones((3, 3)))[None] * np.tile(perp, (1, 2, 2)) * (_b(axial_force, ne) / L)[:, None, None]
    mt = _b(mass_per_length, ne) * L
    if kind == "lumped":
        m = np.eye(6)[None] * (mt / 2.0)[:, None, None]
    elif kind == "consistent":
        m = np.kron(np.array([[2.0, 1.0], [1.0, 2.0]]), np.eye(3))[None] * (mt / 6.0)[:, None, None]
    else:
        raise ValueError(f"kind: expected 'consistent' or 'lumped', got {kind!r}")
    return k, kg, m


def point_mass_matrix(mass, inertia=None, offset=(0.0, 0.0, 0.0)):
    """6x6 mass matrix at a node of a rigid body with its c.g. at `offset` from the node.

    Parameters
    ----------
    mass : float [kg]
    inertia : array_like (3, 3) [kg·m²], optional
        Inertia tensor about the body's own c.g. (global axes); default zero.
    offset : array_like (3,) [m]
        Position of the c.g. relative to the node.

    Returns
    -------
    ndarray (6, 6): DOFs ux, uy, uz, rx, ry, rz of the node.

    Examples
    --------
    A 2 kg mass 1 m along x from the node adds 2 kg·m² about y and z:

    >>> point_mass_matrix(2.0, offset=(1.0, 0.0, 0.0)).diagonal()
    array([2., 2., 2., 0., 2., 2.])
    """
    r = np.asarray(offset, dtype=float)
    J = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    S = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    # u_cg = u + θ × r = u − S θ: transformation [I, −S; 0, I].
    T = np.block([[np.eye(3), -S], [np.zeros((3, 3)), np.eye(3)]])
    Mc = np.block([[mass * np.eye(3), np.zeros((3, 3))], [np.zeros((3, 3)), J]])
    return T.T @ Mc @ T
