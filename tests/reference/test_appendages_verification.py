"""Tip-mass boom builder against exact continuum solutions (clamped at its attach node).

References (λ roots solved here by brentq):

- bending, Euler–Bernoulli cantilever with a tip mass m_t (no tip rotary inertia about the
  bending axes), Blevins (1979) Table 8-1:
  ``1 + cos λ cosh λ + μλ(cos λ sinh λ − sin λ cosh λ) = 0``, μ = m_t / (m'L),
  ω = λ² √(EI / (m'L⁴)); and Rayleigh's upper bound with the static deflection shape,
  ω_R² = (3EI/L³) / (m_t + (33/140) m'L) ≥ ω²;
- torsion with a tip inertia J_t about the axis: ``λ tan λ = ρI_p L / J_t``, ω = (λ/L)√(GJ/ρI_p);
- axial with the tip mass: ``λ tan λ = m'L / m_t``, ω = (λ/L)√(EA/m').

The boom points along an oblique axis with different EI about its width and normal axes, so
each family is picked out by its mode shape and each EI is checked to act in its own plane.
"""

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from jitterlab.structure.appendages import build_tip_mass_boom

AXIS = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
BOOM = dict(name="boom", mount_point=(0.2, 0.3, 0.4), axis=AXIS, length=3.0, EI=(60.0, 150.0), GJ=40.0,
            EA=4e5, mass_per_length=0.5, tip_mass=0.9, polar_inertia_per_length=0.02, orientation=(0.0, 0.0, 1.0))
J_TIP = 0.05          # [kg·m²] tip inertia about the boom axis only (bending refs have none)


def fe_modes(n_elements):
    """Clamped-boom ω [rad/s] by family: 'n' (displacement along the normal axis), 'w', 'axial', 'torsion'."""
    b = build_tip_mass_boom(**BOOM, tip_inertia=J_TIP * np.outer(AXIS, AXIS), n_elements=n_elements)
    keep = np.flatnonzero(b.fe.dof_node != b.fe.node_index(b.attach_node))
    lam, V = scipy.linalg.eigh(b.fe.K.toarray()[np.ix_(keep, keep)], b.fe.M.toarray()[np.ix_(keep, keep)])
    full = np.zeros((b.fe.n_dof, len(lam)))
    full[keep] = V
    X = (b.fe.T @ full).reshape(-1, 6, len(lam))
    u, th = X[:, :3], X[:, 3:]
    share = np.array([(np.einsum("ick,c->ik", u, b.normal_axis) ** 2).sum(0),
                      (np.einsum("ick,c->ik", u, b.width_axis) ** 2).sum(0),
                      (np.einsum("ick,c->ik", u, b.length_axis) ** 2).sum(0),
                      (np.einsum("ick,c->ik", th, b.length_axis) ** 2).sum(0) * BOOM["length"] ** 2])
    family = np.array(["n", "w", "axial", "torsion"])[share.argmax(0)]
    return {f: np.sqrt(lam[family == f]) for f in ("n", "w", "axial", "torsion")}


def _root(f, lo, hi):
    return scipy.optimize.brentq(f, lo, hi, xtol=1e-15)


def exact():
    L, m = BOOM["length"], BOOM["mass_per_length"]
    mu = BOOM["tip_mass"] / (m * L)
    lb = _root(lambda x: 1 + np.cos(x) * np.cosh(x) + mu * x * (np.cos(x) * np.sinh(x) - np.sin(x) * np.cosh(x)),
               0.3, 1.8751)   # below the bare cantilever's 1.8751: a tip mass lowers it
    la = _root(lambda x: x * np.tan(x) - m * L / BOOM["tip_mass"], 1e-9, np.pi / 2 - 1e-12)
    rho_ip = BOOM["polar_inertia_per_length"]
    lt = _root(lambda x: x * np.tan(x) - rho_ip * L / J_TIP, 1e-9, np.pi / 2 - 1e-12)
    return {"n": lb**2 * np.sqrt(BOOM["EI"][0] / (m * L**4)),      # bending about w: EI[0]
            "w": lb**2 * np.sqrt(BOOM["EI"][1] / (m * L**4)),      # bending about n: EI[1]
            "axial": la / L * np.sqrt(BOOM["EA"] / m),
            "torsion": lt / L * np.sqrt(BOOM["GJ"] / rho_ip)}


def test_first_frequencies_match_exact_solutions():
    ref = exact()
    fe = fe_modes(16)
    # measured errors at 16 elements: bending 1.1e-8 (cubic elements, O(h⁴)), axial 6.7e-5 and
    # torsion 4.3e-5 (linear elements, O(h²)); the tolerances are ~3× those (the next halving
    # of h takes them down 16× and 4×, test_mesh_convergence)
    assert fe["n"][0] == pytest.approx(ref["n"], rel=3e-8)
    assert fe["w"][0] == pytest.approx(ref["w"], rel=3e-8)
    assert fe["axial"][0] == pytest.approx(ref["axial"], rel=2e-4)
    assert fe["torsion"][0] == pytest.approx(ref["torsion"], rel=1.5e-4)
    # the FE is stiffer than the continuum (consistent mass: an upper bound) in every family
    assert all(fe[k][0] > ref[k] for k in ref)


def test_rayleigh_bound_brackets_the_bending_root():
    # Rayleigh with the static tip-load shape: an upper bound a fraction of a per cent above
    # the exact root for this μ = 0.6 (Blevins' 0.24 m'L effective boom mass)
    L, m = BOOM["length"], BOOM["mass_per_length"]
    w_r = np.sqrt(3 * BOOM["EI"][0] / L**3 / (BOOM["tip_mass"] + 33 / 140 * m * L))
    assert exact()["n"] < w_r < 1.005 * exact()["n"]


def test_mesh_convergence():
    ref = exact()
    errs = {k: [] for k in ref}
    for ne in (2, 4, 8, 16):
        fe = fe_modes(ne)
        for k in ref:
            errs[k].append(fe[k][0] / ref[k] - 1)
    for k, p in (("n", 4), ("w", 4), ("axial", 2), ("torsion", 2)):
        order = np.log2(np.array(errs[k][:-1]) / np.array(errs[k][1:]))
        # asymptotic order p (consistent-mass cubic bending: h⁴; linear bars: h²), ±0.2
        assert np.all(np.abs(order - p) < 0.2), (k, order)


def test_homogeneous_polar_inertia_default():
    b = build_tip_mass_boom(**dict(BOOM, polar_inertia_per_length=None), tip_inertia=0.0, n_elements=1)
    # consistent mass of one bar element: the tip DOF's torsional mass is ρI_p L / 3
    R = np.zeros(b.fe.n_dof)
    R[[b.fe.dof_index("boom/tip", c) for c in ("rx", "ry", "rz")]] = AXIS
    rho_ip = BOOM["mass_per_length"] * sum(BOOM["EI"]) / BOOM["EA"]   # ρ(I_w + I_n), one material
    assert R @ (b.fe.M @ R) == pytest.approx(rho_ip * BOOM["length"] / 3, rel=1e-12)
