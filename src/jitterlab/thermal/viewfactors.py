"""Two-dimensional diffuse view factors by Hottel's crossed strings, and gray-body exchange.

The boom cross-section is two-dimensional (a long tube), so view factors between its surfaces
are those of infinitely long arcs, exactly given by Hottel's crossed-strings rule:
``L_i F_ij = ½ (Σ crossed strings − Σ uncrossed strings)``, the strings being taut between the
arcs' end points and wrapping around any convex obstruction.

Offers
------
tube_arc_view_factor(delta, w)        closed form F_ij for equal arcs inside a circle
geodesic_length(r1, a1, r2, a2, rb)   shortest path between two points outside a disk
arc_view_factors(arcs, r_inner)       crossed-strings matrix for arcs on two concentric circles
gray_exchange(F, area, emittance)     radiative conductors GR_ij = ε_i A_i 𝔅_ij (Gebhart)
annulus_end_view_factors(r1, r2, l)   3-D: from one end of a coaxial annular cavity to its walls
                                      and other end (quasi-Monte Carlo ray trace)
annulus_wall_view_factors(r1, r2, l, wall)   3-D: from one wall of that cavity to the walls and ends

Conventions
-----------
An arc is ``(radius, start, end)`` with angles in rad, ``end > start``, traversed
counter-clockwise. Arcs on the outer circle face inward (concave); arcs on the inner circle
(radius ``r_inner``) face outward (convex). ``r_inner = 0`` means a plain circular enclosure.

References
----------
- Hottel & Sarofim, *Radiative Transfer*, McGraw-Hill 1967, ch. 2 (crossed strings).
- Modest, *Radiative Heat Transfer*, 3rd ed., §4.7 (crossed strings) and §5 (gray enclosures,
  Gebhart absorption factors).
- docs/reference/verification.md: F_ij = (4/w) sin(Δ/2) sin²(w/4), F_ii = 1 − 2 sin(w/2)/w.
"""

from __future__ import annotations

import functools

import numpy as np

from jitterlab.errors import InputError

__all__ = ["tube_arc_view_factor", "geodesic_length", "arc_view_factors", "gray_exchange",
           "annulus_end_view_factors", "annulus_wall_view_factors"]


def tube_arc_view_factor(delta, w):
    """View factor between two equal arcs of width `w` inside a long circular tube.

    Parameters
    ----------
    delta : array_like [rad]
        Separation between the arcs' starts (0 for the self-view), 0 ≤ Δ ≤ 2π − w for distinct
        arcs.
    w : float [rad]
        Arc width.

    Returns
    -------
    ndarray
        ``(4/w) sin(Δ/2) sin²(w/4)`` for Δ ≥ w, and the self-view ``1 − 2 sin(w/2)/w`` at Δ = 0.

    References
    ----------
    verification.md, "Radiation inside a long circular tube".

    Examples
    --------
    >>> round(float(tube_arc_view_factor(0.0, np.radians(30))), 6)
    0.011384
    >>> d = np.radians(30) * np.arange(12)
    >>> round(float(tube_arc_view_factor(d, np.radians(30)).sum()), 12)
    1.0
    """
    delta = np.asarray(delta, dtype=float)
    other = 4.0 / w * np.abs(np.sin(delta / 2.0)) * np.sin(w / 4.0) ** 2
    return np.where(delta == 0.0, 1.0 - 2.0 * np.sin(w / 2.0) / w, other)


def geodesic_length(r1, a1, r2, a2, rb):
    """Length of the shortest path between two points outside (or on) a disk of radius `rb`.

    Points are given in polar coordinates (r, angle) about the disk's centre; r ≥ rb. The path
    is the straight segment if it misses the disk, otherwise tangent + arc + tangent.

    Parameters
    ----------
    r1, a1, r2, a2 : array_like [m, rad, m, rad]
    rb : float [m]
        Obstruction radius (0: none).

    Examples
    --------
    >>> round(float(geodesic_length(1.0, 0.0, 1.0, np.pi, 0.0)), 12)   # diameter
    2.0
    >>> round(float(geodesic_length(1.0, 0.0, 1.0, np.pi, 1.0)), 10)   # half circumference
    3.1415926536
    """
    r1 = np.asarray(r1, dtype=float)
    r2 = np.asarray(r2, dtype=float)
    th = np.abs(np.angle(np.exp(1j * (np.asarray(a2, dtype=float) - np.asarray(a1, dtype=float)))))
    chord = np.sqrt(np.maximum(r1 * r1 + r2 * r2 - 2.0 * r1 * r2 * np.cos(th), 0.0))
    if rb <= 0.0:
        return chord
    c1 = np.arccos(np.clip(rb / r1, -1.0, 1.0))
    c2 = np.arccos(np.clip(rb / r2, -1.0, 1.0))
    t1 = np.sqrt(np.maximum(r1 * r1 - rb * rb, 0.0))
    t2 = np.sqrt(np.maximum(r2 * r2 - rb * rb, 0.0))
    wrapped = t1 + t2 + rb * (th - c1 - c2)
    return np.where(th <= c1 + c2, chord, wrapped)


def _channel_length(r1, r2, travel, rb):
    """Taut-string length between two points whose angular travel (not reduced mod 2π) is
    `travel`, wrapping the central disk of radius `rb` when the segment would cross it."""
    chord = np.sqrt(np.maximum(r1 * r1 + r2 * r2 - 2.0 * r1 * r2 * np.cos(travel), 0.0))
    if rb <= 0.0:
        return chord
    c1 = np.arccos(np.clip(rb / r1, -1.0, 1.0))
    c2 = np.arccos(np.clip(rb / r2, -1.0, 1.0))
    t1 = np.sqrt(np.maximum(r1 * r1 - rb * rb, 0.0))
    t2 = np.sqrt(np.maximum(r2 * r2 - rb * rb, 0.0))
    return np.where(travel <= c1 + c2, chord, t1 + t2 + rb * (travel - c1 - c2))


def arc_view_factors(arcs, r_inner: float = 0.0) -> np.ndarray:
    """Crossed-strings view-factor matrix F (F[i, j] from arc i to arc j) for long arcs.

    Parameters
    ----------
    arcs : sequence of (radius, start, end)
        Radii must be either the enclosure's outer radius (concave arcs) or `r_inner` (convex
        arcs of a central cylinder). Angles in rad, end > start.
    r_inner : float [m]
        Radius of the central convex cylinder (0: none).

    Returns
    -------
    ndarray (n, n)
        Satisfies reciprocity L_i F_ij = L_j F_ji exactly; rows sum to 1 when the arcs close the
        enclosure.

    Examples
    --------
    >>> w = np.radians(30)
    >>> arcs = [(1.0, k * w, (k + 1) * w) for k in range(12)]
    >>> F = arc_view_factors(arcs)
    >>> bool(np.allclose(F.sum(axis=1), 1.0)), round(float(F[0, 0]), 6)
    (True, 0.011384)
    """
    arcs = np.asarray(arcs, dtype=float)
    if arcs.ndim != 2 or arcs.shape[1] != 3:
        raise InputError("arc_view_factors: expected a sequence of (radius, start, end) triples")
    r, a, b = arcs[:, 0], arcs[:, 1], arcs[:, 2]
    if np.any(b <= a):
        raise InputError("arc_view_factors: every arc needs end > start")
    if np.any(r < r_inner * (1 - 1e-12)):
        raise InputError("arc_view_factors: an arc lies inside the central cylinder")
    n = len(arcs)
    length = r * (b - a)

    def s(ri, ai, rj, aj):
        return geodesic_length(ri, ai, rj, aj, r_inner)

    I, J = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    ri, rj = r[I], r[J]
    wi, wj = (b - a)[I], (b - a)[J]
    # The strings between arcs i and j run on the side where their centres are closer (the
    # other side is blocked by the central cylinder or, with none, gives the same result):
    # unwrap j's angles about i's centre so that the travel of every string is a plain
    # difference of angles (coincident end points travel 0). Arcs up to half a turn wide
    # cannot see each other through both sides, so one side suffices.
    ci = 0.5 * (a + b)[I]
    cj = ci + np.angle(np.exp(1j * (0.5 * (a + b)[J] - ci)))
    ai, bi = ci - 0.5 * wi, ci + 0.5 * wi
    aj, bj = cj - 0.5 * wj, cj + 0.5 * wj

    def s(rp, ap, rq, aq):
        return _channel_length(rp, rq, np.abs(aq - ap), r_inner)

    # Crossed minus uncrossed is never negative; which pairing is the crossed one depends on
    # whether the arcs are concave-concave or concave-convex, so take the magnitude.
    d = s(ri, ai, rj, aj) + s(ri, bi, rj, bj) - s(ri, ai, rj, bj) - s(ri, bi, rj, aj)
    F = np.abs(d) / (2.0 * length[I])
    # self-view of a concave arc: its own chord (string) is the only opening
    for i in range(n):
        if r[i] > r_inner * (1 + 1e-12):
            F[i, i] = 1.0 - geodesic_length(r[i], a[i], r[i], b[i], r_inner) / length[i]
        else:
            F[i, i] = 0.0
    return F


def gray_exchange(F, area, emittance) -> np.ndarray:
    """Radiative conductors GR [m²] of a gray diffuse enclosure (Gebhart absorption factors).

    Parameters
    ----------
    F : ndarray (n, n)
        View factors (rows summing to 1 for a closed enclosure; an open enclosure loses the
        rest to a black 0 K environment that the caller accounts for).
    area : ndarray (n,) [m²]
    emittance : ndarray (n,)
        Hemispherical emittance = absorptance (gray), 0 < ε ≤ 1.

    Returns
    -------
    ndarray (n, n) [m²]
        GR_ij = ε_i A_i 𝔅_ij with 𝔅 = (I − F ρ)⁻¹ F ε (ρ = 1 − ε), so the net exchange between
        i and j is σ GR_ij (T_i⁴ − T_j⁴); symmetric for a reciprocal F.

    Examples
    --------
    >>> F = np.array([[0.0, 1.0], [1.0, 0.0]])       # two infinite parallel plates
    >>> GR = gray_exchange(F, np.ones(2), np.array([0.5, 0.5]))
    >>> round(float(GR[0, 1]), 6)                     # 1/(1/ε1 + 1/ε2 − 1)
    0.333333
    """
    F = np.asarray(F, dtype=float)
    area = np.asarray(area, dtype=float)
    eps = np.asarray(emittance, dtype=float)
    if np.any(eps <= 0) or np.any(eps > 1):
        raise InputError("gray_exchange: emittances must lie in (0, 1]")
    n = len(area)
    B = np.linalg.solve(np.eye(n) - F * (1.0 - eps)[None, :], F * eps[None, :])
    GR = (eps * area)[:, None] * B
    return 0.5 * (GR + GR.T)


def annulus_end_view_factors(r_inner: float, r_outer: float, length: float, n_rays: int = 2**18):
    """View factors from one end of a coaxial annular cavity to its walls and its other end.

    The cavity lies between a cylinder of radius `r_inner` (the boom; 0 for none) and the inner
    face of a cylinder of radius `r_outer` (the shield), from z = 0 to z = `length`. Diffuse
    rays leave the annular end z = 0 (uniform over its area, cosine-distributed about +z) and
    the first surface each one meets is counted: the outer face of the inner cylinder, the
    inner face of the outer cylinder, or the far end z = `length`. The rays are the points of a
    low-discrepancy sequence (Roberts' R₃: deterministic, error ~1e-4 absolute for 2¹⁸ rays);
    results are cached per geometry.

    Parameters
    ----------
    r_inner, r_outer : float [m]
        0 ≤ r_inner < r_outer.
    length : float [m]
    n_rays : int
        Number of rays (rounded up to a power of two, at most 2²²).

    Returns
    -------
    dict
        ``inner``, ``outer``, ``end``: F from the end annulus to each (they sum to 1).

    References
    ----------
    Modest, *Radiative Heat Transfer*, 3rd ed., §4.2 (view factors) and §8 (Monte Carlo).
    Roberts, "The unreasonable effectiveness of quasirandom sequences" (2018), the R_d sequence.
    The disc-to-disc closed form (r_inner = 0) and the finite concentric cylinders of Howell's
    catalogue (C-91) check it in the tests.

    Examples
    --------
    Two coaxial discs of radius 1 one radius apart: (3 − √5)/2 = 0.382.

    >>> round(annulus_end_view_factors(0.0, 1.0, 1.0)["end"], 2)
    0.38
    """
    r1, r2, ln = float(r_inner), float(r_outer), float(length)
    if not (0.0 <= r1 < r2) or not ln > 0:
        raise InputError(f"annulus view factors: expected 0 <= r_inner < r_outer and length > 0, got "
                         f"{r1:g}, {r2:g}, {ln:g}")
    m = int(np.ceil(np.log2(max(int(n_rays), 16))))
    if m > 22:
        raise InputError(f"annulus view factors: n_rays {n_rays} above 2**22")
    return dict(_annulus_end_counts(r1, r2, ln, m))


def _r3_points(n: int) -> np.ndarray:
    """The first n points of Roberts' R₃ low-discrepancy sequence in [0, 1)³:
    frac(½ + k (1/g, 1/g², 1/g³)), g the real root of x⁴ = x + 1."""
    g = 1.2207440846057596
    alpha = np.array([1.0 / g, 1.0 / g**2, 1.0 / g**3])
    k = np.arange(1, n + 1, dtype=float)[:, None]
    return np.mod(0.5 + k * alpha[None, :], 1.0)


def _first_hits(px, z0, d, r1, r2, ln):
    """Index of the first surface (0 inner cylinder, 1 outer cylinder, 2 an end plane) met by
    rays from (px, 0, z0) along d = (dx, dy, dz), inside the annulus r1 ≤ r ≤ r2, 0 ≤ z ≤ ln."""
    dx, dy, dz = d
    a = dx * dx + dy * dy
    b = 2.0 * px * dx
    with np.errstate(divide="ignore", invalid="ignore"):
        # outer cylinder, seen from inside: the far (positive) root
        t_out = np.where(a > 0, (-b + np.sqrt(np.maximum(b * b - 4.0 * a * (px * px - r2 * r2), 0.0))) / (2.0 * a),
                         np.inf)
        if r1 > 0:
            disc = b * b - 4.0 * a * (px * px - r1 * r1)
            t_in = np.where((a > 0) & (disc > 0) & (b < 0), (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a),
                            np.inf)
        else:
            t_in = np.full_like(px, np.inf)
        t_end = np.where(dz > 0, (ln - z0) / dz, np.where(dz < 0, -z0 / dz, np.inf))
    return np.argmin(np.stack([t_in, t_out, t_end]), axis=0)


def _cosine_directions(u1, u2, normal_x: float):
    """Cosine-distributed unit vectors about ±x (normal_x = ±1), as (dx, dy, dz)."""
    st = np.sqrt(u1)
    psi = 2.0 * np.pi * u2
    return normal_x * np.sqrt(1.0 - u1), st * np.cos(psi), st * np.sin(psi)


@functools.lru_cache(maxsize=64)
def _annulus_end_counts(r1: float, r2: float, ln: float, m: int):
    u = _r3_points(2**m)
    r = np.sqrt(r1 * r1 + u[:, 0] * (r2 * r2 - r1 * r1))
    st = np.sqrt(u[:, 1])
    psi = 2.0 * np.pi * u[:, 2]
    d = (st * np.cos(psi), st * np.sin(psi), np.sqrt(1.0 - u[:, 1]))
    counts = np.bincount(_first_hits(r, np.zeros_like(r), d, r1, r2, ln), minlength=3) / r.size
    return (("inner", float(counts[0])), ("outer", float(counts[1])), ("end", float(counts[2])))


@functools.lru_cache(maxsize=64)
def _annulus_wall_counts(r1: float, r2: float, ln: float, wall: str, m: int):
    u = _r3_points(2**m)
    z0 = u[:, 0] * ln
    if wall == "inner":
        px, d = np.full_like(z0, r1), _cosine_directions(u[:, 1], u[:, 2], 1.0)
    else:
        px, d = np.full_like(z0, r2), _cosine_directions(u[:, 1], u[:, 2], -1.0)
    counts = np.bincount(_first_hits(px, z0, d, r1, r2, ln), minlength=3) / z0.size
    return (("inner", float(counts[0])), ("outer", float(counts[1])), ("ends", float(counts[2])))


def annulus_wall_view_factors(r_inner: float, r_outer: float, length: float, wall: str = "inner",
                              n_rays: int = 2**18):
    """View factors from one wall of a coaxial annular cavity, open at both ends, to the walls
    and the two ends (averaged over the wall).

    Diffuse rays leave the outer face of the inner cylinder (``wall="inner"``, radius
    `r_inner` > 0) or the inner face of the outer cylinder (``wall="outer"``), uniformly along
    0 ≤ z ≤ `length`, and the first surface met is counted (as `annulus_end_view_factors`).
    Better conditioned than the end route for short cavities, where few end rays reach a wall.

    Parameters
    ----------
    r_inner, r_outer : float [m]
    length : float [m]
    wall : {"inner", "outer"}
    n_rays : int

    Returns
    -------
    dict
        ``inner``, ``outer``, ``ends`` (they sum to 1; ``inner`` is 0 from the inner wall).

    Examples
    --------
    Finite concentric cylinders (Howell C-91): from the outer face of radius 2 to the inner
    cylinder of radius 1, both 5 long: F = 0.429.

    >>> round(annulus_wall_view_factors(1.0, 2.0, 5.0, "outer")["inner"], 3)
    0.429
    """
    r1, r2, ln = float(r_inner), float(r_outer), float(length)
    if not (0.0 < r1 < r2) or not ln > 0:
        raise InputError(f"annulus view factors: expected 0 < r_inner < r_outer and length > 0, got "
                         f"{r1:g}, {r2:g}, {ln:g}")
    if wall not in ("inner", "outer"):
        raise InputError(f"annulus view factors: wall: expected 'inner' or 'outer', got {wall!r}")
    m = int(np.ceil(np.log2(max(int(n_rays), 16))))
    if m > 22:
        raise InputError(f"annulus view factors: n_rays {n_rays} above 2**22")
    return dict(_annulus_wall_counts(r1, r2, ln, wall, m))
