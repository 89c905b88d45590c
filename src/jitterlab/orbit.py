"""Orbit and illumination: circular orbit, conical Earth shadow, sun and Earth directions, fluxes.

The first stage of the chain. Everything is a pure function of plain floats/arrays in SI;
`OrbitGeometry` bundles the derived quantities of one orbit and its methods only call these
functions.

Offers
------
OrbitConfig                     the ``[orbit]`` scenario table
orbital_period, mean_motion     Kepler, circular orbit
earth_angular_radius            rho = asin(R_shadow / r)
sun_earth_angle                 psi(u, beta): cos psi = -cos beta cos u
orbit_angle_at                  u(psi) = acos(-cos psi / cos beta)
disk_visible_fraction           visible fraction of the solar disk (disk-overlap area), in [0, 1]
eclipse_times                   umbra / penumbra / shadow durations and event times (analytic)
OrbitGeometry, orbit_geometry   one orbit's geometry with time-domain methods
time_grid                       time grid with the penumbra crossings resolved
sun_direction_eci, beta_angle_from_epoch   low-precision solar ephemeris -> beta angle
view_factor_plate_sphere        flat plate -> Earth sphere view factor (exact)
view_factor_cylinder_sphere     long cylinder -> Earth sphere view factor (circumferential mean)
plate_fluxes                    direct solar, albedo and Earth-IR flux on plates over time
orbit_summary                   the ``jitterlab orbit --json`` document

Geometry and conventions
------------------------
The orbit frame O has x along the projection of the Sun on the orbit plane (so orbit angle
``u = 0`` is orbital noon, the sub-solar point), z along the orbit normal, y = z × x. The Sun is
``s_O = (cos β, 0, sin β)`` and the spacecraft position ``r̂_O = (cos u, sin u, 0)``, so the angle
ψ between the Earth's centre and the Sun seen from the spacecraft obeys ``cos ψ = −cos β cos u``.
Time ``t = 0`` is orbital noon unless a caller shifts it. The Earth disk has angular radius
``ρ = asin(R/r)`` and the Sun ``α☉``: umbra for ψ < ρ − α☉, full Sun for ψ > ρ + α☉, penumbra
between, where the visible fraction of the solar disk is the disk-overlap area fraction.

The body frame (V1, V2, V3) is inertially fixed over an orbit (a telescope holds its target).
The HST attitude law keeps the Sun in the V1–V3 plane, ``s_B = (cos a, 0, sin a)`` with ``a`` the
Sun's angle from +V1 toward +V3 (`AttitudeConfig`), and the arrays turn about their drive axes
to face it (paper, Fig. 1). The
remaining freedom, a rotation about the Sun line, is ``roll_about_sun`` (orbit normal's
component perpendicular to the Sun along +V2 at zero).

References
----------
- docs/reference/verification.md (orbit cases) and hst-parameters.md §5.1.
- Gilmore, *Spacecraft Thermal Control Handbook*, 2nd ed., Aerospace Press 2002, App. (plate-to-
  sphere view factor).
- The Astronomical Almanac, "low-precision formulas for the Sun" (accuracy ~0.01 deg, 1950-2050).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math

import numpy as np

from jitterlab.config import param
from jitterlab.constants import MU_EARTH, R_EARTH, SOLAR_CONSTANT, SUN_ANGULAR_RADIUS
from jitterlab.errors import InputError

__all__ = [
    "OrbitConfig",
    "AttitudeConfig",
    "sun_direction_body",
    "scenario_orbit_geometry",
    "orbital_period",
    "mean_motion",
    "earth_angular_radius",
    "sun_earth_angle",
    "orbit_angle_at",
    "disk_visible_fraction",
    "EclipseTimes",
    "eclipse_times",
    "OrbitGeometry",
    "orbit_geometry",
    "time_grid",
    "sun_direction_eci",
    "beta_angle_from_epoch",
    "view_factor_plate_sphere",
    "view_factor_cylinder_sphere",
    "plate_fluxes",
    "orbit_summary",
]


@dataclasses.dataclass(frozen=True)
class OrbitConfig:
    """The ``[orbit]`` table of a scenario (SI; strings with units accepted in the TOML)."""

    altitude: float = param(611.16e3, unit="m", gt=0.0, le=100000e3,
                            doc="circular-orbit altitude above the equatorial radius",
                            source="paper: 330 n mi at the time of the disturbance (hst-parameters.md §4)")
    inclination: float = param(math.radians(28.5), unit="rad", ge=0.0, le=math.pi,
                               doc="orbit inclination", source="PUB: 28.5 deg (hst-parameters.md §4)")
    beta: float | None = param(None, unit="rad", ge=-math.pi / 2, le=math.pi / 2,
                               doc="beta angle (Sun elevation above the orbit plane); if absent, computed from epoch and raan")
    epoch: str | None = param(None, doc="ISO-8601 UTC epoch, used with raan to compute beta")
    raan: float | None = param(None, unit="rad", ge=-2 * math.pi, le=2 * math.pi,
                               doc="right ascension of the ascending node at the epoch")
    solar_constant: float = param(SOLAR_CONSTANT, unit="W/m**2", gt=0.0,
                                  doc="solar flux at 1 au", source="1367 W/m^2, 1990-era standard value")
    albedo: float = param(0.30, ge=0.0, le=1.0, estimate=True,
                          doc="Earth bond albedo", source="EST: orbit-average global value 0.30 (typical LEO thermal practice)")
    earth_ir: float = param(237.0, unit="W/m**2", ge=0.0, estimate=True,
                            doc="Earth outgoing long-wave flux at the top of the atmosphere",
                            source="EST: global mean OLR 237 W/m^2 (typical LEO thermal practice)")
    atmosphere_height: float = param(0.0, unit="m", ge=0.0, le=200e3,
                                     doc="height added to the Earth radius for the shadow (0: geometric, no atmosphere)")

    def __post_init__(self):
        if self.beta is None and (self.epoch is None or self.raan is None):
            raise InputError("beta: give beta, or both epoch and raan so that beta can be computed")
        if self.epoch is not None:
            _parse_epoch(self.epoch)


@dataclasses.dataclass(frozen=True)
class AttitudeConfig:
    """The ``[attitude]`` table: where the Sun is in the body frame, held over the orbit.

    The Sun lies in the V1-V3 plane at ``sun_angle_from_v1`` from +V1 toward +V3 (the paper's
    convention, Fig. 1): ``s_B = (cos a, 0, sin a)``. Every appendage's illumination, a
    Sun-tracking array's normal and so the thermoelastic tip-force directions follow from it.
    """

    sun_angle_from_v1: float = param(math.pi / 2, unit="rad", ge=-math.pi, le=math.pi,
                                     doc="Sun direction in the V1-V3 plane, angle from +V1 toward +V3")
    roll_about_sun: float = param(0.0, unit="rad", ge=-2 * math.pi, le=2 * math.pi,
                                  doc="rotation of the body about the Sun line (places the orbit normal; 0: the "
                                  "orbit normal's component normal to the Sun along +V2)")


def sun_direction_body(attitude: AttitudeConfig | None = None) -> np.ndarray:
    """Unit Sun vector in the body frame (V1, V2, V3).

    Examples
    --------
    >>> sun_direction_body(AttitudeConfig(sun_angle_from_v1=0.0)).tolist()
    [1.0, 0.0, 0.0]
    """
    a = (attitude or AttitudeConfig()).sun_angle_from_v1
    c, s = math.cos(a), math.sin(a)
    c, s = (0.0 if abs(c) < 1e-12 else c), (0.0 if abs(s) < 1e-12 else s)
    return np.array([c, 0.0, s]) + 0.0


# --------------------------------------------------------------------------- Kepler / geometry
def mean_motion(altitude, mu: float = MU_EARTH, r_earth: float = R_EARTH):
    """Mean motion n [rad/s] of a circular orbit at `altitude` [m].

    Examples
    --------
    >>> round(float(mean_motion(611.16e3)), 7)
    0.0010805
    """
    a = r_earth + np.asarray(altitude, dtype=float)
    return np.sqrt(mu / a**3)


def orbital_period(altitude, mu: float = MU_EARTH, r_earth: float = R_EARTH):
    """Period T [s] of a circular orbit at `altitude` [m]: T = 2π sqrt(a³/μ).

    Examples
    --------
    >>> round(float(orbital_period(611.16e3)) / 60.0, 2)   # 330 n mi
    96.92
    """
    return 2.0 * np.pi / mean_motion(altitude, mu, r_earth)


def earth_angular_radius(altitude, r_earth: float = R_EARTH, atmosphere_height: float = 0.0):
    """Angular radius ρ [rad] of the Earth's shadowing disk seen from `altitude` [m].

    ``ρ = asin((R + h_atm)/(R + h))``; `atmosphere_height` h_atm > 0 is an optional proxy for
    atmospheric absorption (off by default).

    Examples
    --------
    >>> round(math.degrees(earth_angular_radius(611.16e3)), 2)
    65.86
    """
    return np.arcsin((r_earth + atmosphere_height) / (r_earth + np.asarray(altitude, dtype=float)))


def sun_earth_angle(u, beta):
    """Angle ψ [rad] between the Earth's centre and the Sun seen from the spacecraft.

    ``cos ψ = −cos β cos u`` with `u` the orbit angle from orbital noon [rad].
    """
    return np.arccos(np.clip(-np.cos(beta) * np.cos(u), -1.0, 1.0))


def orbit_angle_at(psi, beta):
    """Orbit angle u ∈ [0, π] [rad] where ψ(u) = `psi`; NaN where ψ is never reached.

    ``u(ψ) = acos(−cos ψ / cos β)``.
    """
    c = -np.cos(psi) / np.cos(beta)
    with np.errstate(invalid="ignore"):
        return np.where(np.abs(c) <= 1.0, np.arccos(np.clip(c, -1.0, 1.0)), np.nan)


def disk_visible_fraction(separation, earth_radius, sun_radius: float = SUN_ANGULAR_RADIUS):
    """Visible fraction of the solar disk, f ∈ [0, 1], from the overlap of two disks.

    The Earth disk (angular radius `earth_radius`) and the solar disk (`sun_radius`) are treated
    as plane circles with centres `separation` apart (all in rad). The error of the planar
    treatment is of order α☉² ≈ 2e-5 relative, far below the flux uncertainty.

    Parameters
    ----------
    separation : array_like [rad]
        ψ, angle between the Earth's centre and the Sun's centre.
    earth_radius : float [rad]
        ρ.
    sun_radius : float [rad]
        α☉ (default 0.2666°).

    Returns
    -------
    ndarray
        1 − overlap area / (π α☉²).

    Examples
    --------
    >>> rho, a = 0.5, 0.01
    >>> float(disk_visible_fraction(rho, rho, a))   # Sun centre on the limb: about half visible
    0.5...
    >>> float(disk_visible_fraction(rho + a, rho, a)), float(disk_visible_fraction(rho - a, rho, a))
    (1.0, 0.0)
    """
    d = np.asarray(separation, dtype=float)
    R = float(earth_radius)
    r = float(sun_radius)
    if R <= r:
        raise InputError(f"earth_radius ({R}) must exceed sun_radius ({r})")
    full = d >= R + r
    hidden = d <= R - r
    mid = ~(full | hidden)
    area = np.zeros_like(d)
    area[hidden] = np.pi * r * r
    dm = d[mid]
    if dm.size:
        c1 = np.clip((dm * dm + r * r - R * R) / (2.0 * dm * r), -1.0, 1.0)
        c2 = np.clip((dm * dm + R * R - r * r) / (2.0 * dm * R), -1.0, 1.0)
        k = (-dm + r + R) * (dm + r - R) * (dm - r + R) * (dm + r + R)
        area[mid] = r * r * np.arccos(c1) + R * R * np.arccos(c2) - 0.5 * np.sqrt(np.maximum(k, 0.0))
    return np.clip(1.0 - area / (np.pi * r * r), 0.0, 1.0)


@dataclasses.dataclass(frozen=True)
class EclipseTimes:
    """Analytic shadow timing of one circular orbit (times from orbital noon, u = 0).

    Attributes
    ----------
    period : float [s]
    umbra : float [s]
        Duration with the solar disk fully hidden (ψ < ρ − α☉); 0 without umbra.
    shadow : float [s]
        Centre-line shadow duration (ψ < ρ): the eclipse of a point Sun.
    penumbra : float [s]
        One penumbra crossing (entry or exit), [u(ρ−α☉) − u(ρ+α☉)]/n. Where the orbit grazes
        the penumbra without reaching umbra, the time from first dimming to deepest point.
    penumbra_start, umbra_start, umbra_end, penumbra_end : float [s]
        Event times in [0, T): first dimming, full shadow, first light, full Sun. NaN if absent.
    sunlit_fraction : float
        Orbit mean of the visible solar-disk fraction f(t) (equals 1 − shadow/T to O(α☉²)).
    """

    period: float
    umbra: float
    shadow: float
    penumbra: float
    penumbra_start: float
    umbra_start: float
    umbra_end: float
    penumbra_end: float
    sunlit_fraction: float


def eclipse_times(altitude: float, beta: float, *, r_earth: float = R_EARTH, mu: float = MU_EARTH,
                  sun_radius: float = SUN_ANGULAR_RADIUS, atmosphere_height: float = 0.0) -> EclipseTimes:
    """Umbra, penumbra and centre-line shadow timing of a circular orbit (analytic).

    Parameters
    ----------
    altitude : float [m]
    beta : float [rad]
        |β| ≤ π/2.

    Returns
    -------
    EclipseTimes

    References
    ----------
    docs/reference/verification.md, "Orbit: circular orbit, conical shadow".

    Examples
    --------
    >>> e = eclipse_times(611.16e3, 0.0)
    >>> round(e.period / 60, 1), round(e.umbra / 60, 2), round(e.penumbra, 1)
    (96.9, 35.32, 8.6)
    """
    if not altitude > 0:
        raise InputError(f"altitude: expected a positive length, got {altitude} m")
    if not abs(beta) <= np.pi / 2:
        raise InputError(f"beta: expected |beta| <= 90 deg, got {math.degrees(beta):g} deg")
    n = float(mean_motion(altitude, mu, r_earth))
    T = 2.0 * np.pi / n
    rho = float(earth_angular_radius(altitude, r_earth, atmosphere_height))
    a = sun_radius
    u_full = float(orbit_angle_at(rho + a, beta))  # last full Sun before entry
    u_umb = float(orbit_angle_at(rho - a, beta))   # start of umbra
    u_ctr = float(orbit_angle_at(rho, beta))
    nan = float("nan")
    if np.isnan(u_full):  # never in penumbra
        return EclipseTimes(T, 0.0, 0.0, 0.0, nan, nan, nan, nan, 1.0)
    shadow = 0.0 if np.isnan(u_ctr) else 2.0 * (np.pi - u_ctr) / n
    if np.isnan(u_umb):
        umbra = 0.0
        pen = (np.pi - u_full) / n
        umbra_start = umbra_end = nan
    else:
        umbra = 2.0 * (np.pi - u_umb) / n
        pen = (u_umb - u_full) / n
        umbra_start, umbra_end = u_umb / n, (2.0 * np.pi - u_umb) / n
    sunlit = _mean_visible_fraction(u_full, beta, rho, a)
    return EclipseTimes(T, umbra, shadow, pen, u_full / n, umbra_start, umbra_end,
                        (2.0 * np.pi - u_full) / n, sunlit)


def _mean_visible_fraction(u_full, beta, rho, a):
    """Orbit mean of f: (1/2π)∫ f du, with the dimmed arc [u_full, 2π − u_full] integrated by
    Gauss-Legendre on each half (f is smooth inside a penumbra crossing)."""
    x, w = np.polynomial.legendre.leggauss(64)
    u_umb = float(orbit_angle_at(rho - a, beta))
    hi = np.pi if np.isnan(u_umb) else u_umb
    # penumbra part of one half (u_full..hi), then umbra contributes zero up to pi
    uu = 0.5 * (hi - u_full) * x + 0.5 * (hi + u_full)
    fpen = disk_visible_fraction(sun_earth_angle(uu, beta), rho, a)
    integral_half = u_full + 0.5 * (hi - u_full) * float(np.dot(w, fpen))  # fully lit 0..u_full
    return integral_half / np.pi


# ------------------------------------------------------------------------------ ephemeris/beta
def _parse_epoch(text: str) -> _dt.datetime:
    try:
        t = _dt.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise InputError(f"epoch: expected an ISO-8601 UTC time such as '1990-05-01T12:00:00Z', got {text!r}") from None
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.timezone.utc)
    return t.astimezone(_dt.timezone.utc)


def _julian_date(t: _dt.datetime) -> float:
    j2000 = _dt.datetime(2000, 1, 1, 12, 0, 0, tzinfo=_dt.timezone.utc)
    return 2451545.0 + (t - j2000).total_seconds() / 86400.0


def sun_direction_eci(epoch_utc: str) -> np.ndarray:
    """Unit vector to the Sun in the mean equatorial frame of date (low-precision ephemeris).

    The Astronomical Almanac's low-precision formulas (about 0.01° from 1950 to 2050); UTC is
    used for TT (a ~1 min offset, 0.0004° of solar longitude).

    Examples
    --------
    >>> s = sun_direction_eci("2000-03-20T07:35:00Z")   # March equinox 2000
    >>> bool(abs(s[0] - 1.0) < 1e-4)
    True
    """
    jd = _julian_date(_parse_epoch(epoch_utc))
    n = jd - 2451545.0
    L = math.radians((280.460 + 0.9856474 * n) % 360.0)
    g = math.radians((357.528 + 0.9856003 * n) % 360.0)
    lam = L + math.radians(1.915) * math.sin(g) + math.radians(0.020) * math.sin(2 * g)
    eps = math.radians(23.439 - 0.0000004 * n)
    return np.array([math.cos(lam), math.cos(eps) * math.sin(lam), math.sin(eps) * math.sin(lam)])


def beta_angle_from_epoch(epoch_utc: str, inclination: float, raan: float) -> float:
    """Beta angle [rad] from an epoch, inclination and RAAN: β = asin(ĥ · ŝ).

    ĥ = (sin i sin Ω, −sin i cos Ω, cos i) is the orbit normal in the equatorial frame.

    Examples
    --------
    >>> b = beta_angle_from_epoch("2000-03-20T07:35:00Z", math.radians(28.5), math.radians(90))
    >>> round(math.degrees(b), 2)
    28.5
    """
    s = sun_direction_eci(epoch_utc)
    h = np.array([math.sin(inclination) * math.sin(raan), -math.sin(inclination) * math.cos(raan),
                  math.cos(inclination)])
    return float(math.asin(float(np.clip(h @ s, -1.0, 1.0))))


# ------------------------------------------------------------------------------- view factors
def view_factor_plate_sphere(lam, rho):
    """View factor from a flat plate to a sphere (the Earth) [-], exact.

    Parameters
    ----------
    lam : array_like [rad]
        Angle between the plate's outward normal and the nadir direction.
    rho : float [rad]
        Angular radius of the sphere, sin ρ = R/r.

    Notes
    -----
    With H = r/R: F = cos λ / H² when the whole disk is in front of the plate
    (λ ≤ π/2 − ρ); zero when it is wholly behind (λ ≥ π/2 + ρ); in between
    F = ½ − (1/π) asin(√(H²−1)/(H sin λ)) + (1/(πH²)) [cos λ acos(−√(H²−1) cot λ)
    − √(H²−1) √(1 − H² cos² λ)].

    References
    ----------
    Gilmore (2002), view factor of a plate to a sphere; also Howell's catalogue of configuration
    factors, case "differential planar element to sphere".

    Examples
    --------
    >>> rho = math.asin(1 / 1.1)
    >>> round(float(view_factor_plate_sphere(0.0, rho)), 6)   # facing nadir: (R/r)^2
    0.826446
    """
    lam = np.asarray(lam, dtype=float)
    s2 = math.sin(rho) ** 2
    H = 1.0 / math.sin(rho)
    sq = math.sqrt(H * H - 1.0)
    out = np.zeros_like(lam)
    full = lam <= np.pi / 2 - rho
    out[full] = np.cos(lam[full]) * s2
    part = (~full) & (lam < np.pi / 2 + rho)
    lp = lam[part]
    if lp.size:
        sl = np.sin(lp)
        cl = np.cos(lp)
        term1 = 0.5 - np.arcsin(np.clip(sq / (H * sl), -1.0, 1.0)) / np.pi
        cot = cl / sl
        term2 = (cl * np.arccos(np.clip(-sq * cot, -1.0, 1.0))
                 - sq * np.sqrt(np.maximum(1.0 - H * H * cl * cl, 0.0))) / (np.pi * H * H)
        out[part] = term1 + term2
    return np.clip(out, 0.0, 1.0)


def view_factor_cylinder_sphere(axis_angle, rho, n_facets: int = 360):
    """Mean view factor from the lateral surface of a long cylinder to the Earth [-].

    The circumferential average of `view_factor_plate_sphere` over the cylinder's surface
    normals (periodic trapezoidal rule, `n_facets` points): per unit lateral area.

    Parameters
    ----------
    axis_angle : float [rad]
        Angle between the cylinder axis and the nadir direction (π/2: axis horizontal).
    rho : float [rad]

    Examples
    --------
    >>> rho = math.asin(1 / 1.1)
    >>> round(float(view_factor_cylinder_sphere(0.0, rho)), 4) == round(float(view_factor_plate_sphere(math.pi / 2, rho)), 4)
    True
    """
    phi = 2.0 * np.pi * (np.arange(n_facets) + 0.5) / n_facets
    # normals perpendicular to the axis; nadir = (sin a, 0, cos a) in a frame with the axis on z
    cos_lam = np.sin(axis_angle) * np.cos(phi)
    lam = np.arccos(np.clip(cos_lam, -1.0, 1.0))
    return float(np.mean(view_factor_plate_sphere(lam, rho)))


# ------------------------------------------------------------------------- orbit geometry class
def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _body_from_orbit(beta: float, s_B, roll_about_sun: float) -> np.ndarray:
    """Direction-cosine matrix C_BO (v_B = C_BO v_O) of the inertially held body frame."""
    s_O = np.array([math.cos(beta), 0.0, math.sin(beta)])
    h_O = np.array([0.0, 0.0, 1.0])
    perp = h_O - (h_O @ s_O) * s_O
    if np.linalg.norm(perp) < 1e-12:  # beta = +-90 deg: orbit normal along the Sun
        perp = np.array([0.0, 1.0, 0.0])
    e1, e2 = s_O, _unit(perp)
    e3 = np.cross(e1, e2)
    s_B = np.asarray(s_B, dtype=float)
    v2 = np.array([0.0, 1.0, 0.0])
    b2 = math.cos(roll_about_sun) * v2 + math.sin(roll_about_sun) * np.cross(s_B, v2)
    b3 = np.cross(s_B, b2)
    return np.column_stack([s_B, b2, b3]) @ np.vstack([e1, e2, e3])


@dataclasses.dataclass(frozen=True)
class OrbitGeometry:
    """Derived geometry of one circular orbit; methods evaluate it on a time grid.

    Attributes
    ----------
    altitude, beta, rho, sun_radius, n : float [m, rad, rad, rad, rad/s]
    solar_constant, albedo, earth_ir : float [W/m², -, W/m²]
    eclipse : EclipseTimes
    C_BO : ndarray (3, 3)
        Orbit frame -> body frame.
    """

    altitude: float
    beta: float
    rho: float
    sun_radius: float
    n: float
    solar_constant: float
    albedo: float
    earth_ir: float
    eclipse: EclipseTimes
    C_BO: np.ndarray = dataclasses.field(repr=False)

    @property
    def period(self) -> float:
        """Orbital period [s]."""
        return self.eclipse.period

    def orbit_angle(self, t):
        """Orbit angle u(t) = n t [rad] (t = 0 at orbital noon)."""
        return self.n * np.asarray(t, dtype=float)

    def visible_fraction(self, t):
        """Visible fraction of the solar disk f(t) ∈ [0, 1]."""
        return disk_visible_fraction(sun_earth_angle(self.orbit_angle(t), self.beta), self.rho, self.sun_radius)

    @property
    def sun_B(self) -> np.ndarray:
        """Unit vector to the Sun in the body frame (constant over the orbit)."""
        return self.C_BO @ np.array([math.cos(self.beta), 0.0, math.sin(self.beta)])

    def nadir_B(self, t) -> np.ndarray:
        """Unit nadir vectors in the body frame, shape (len(t), 3)."""
        u = self.orbit_angle(np.atleast_1d(t))
        r_O = np.column_stack([np.cos(u), np.sin(u), np.zeros_like(u)])
        return -(r_O @ self.C_BO.T)

    def subsolar_cosine(self, t):
        """Cosine of the solar zenith angle at the sub-satellite point (cos β cos u)."""
        return math.cos(self.beta) * np.cos(self.orbit_angle(t))

    def plate_fluxes(self, normals_B, t):
        """Direct, albedo and Earth-IR fluxes on plates (see `plate_fluxes`)."""
        return plate_fluxes(self, normals_B, t)


def orbit_geometry(cfg: OrbitConfig, attitude: AttitudeConfig | None = None) -> OrbitGeometry:
    """Build the `OrbitGeometry` of a validated ``[orbit]`` table (beta from epoch if needed)
    and the ``[attitude]`` that places the Sun in the body frame (default: along +V3)."""
    att = attitude or AttitudeConfig()
    beta = cfg.beta if cfg.beta is not None else beta_angle_from_epoch(cfg.epoch, cfg.inclination, cfg.raan)
    ecl = eclipse_times(cfg.altitude, beta, atmosphere_height=cfg.atmosphere_height)
    return OrbitGeometry(
        altitude=cfg.altitude,
        beta=beta,
        rho=float(earth_angular_radius(cfg.altitude, atmosphere_height=cfg.atmosphere_height)),
        sun_radius=SUN_ANGULAR_RADIUS,
        n=float(mean_motion(cfg.altitude)),
        solar_constant=cfg.solar_constant,
        albedo=cfg.albedo,
        earth_ir=cfg.earth_ir,
        eclipse=ecl,
        C_BO=_body_from_orbit(beta, sun_direction_body(att), att.roll_about_sun),
    )


def scenario_orbit_geometry(scenario) -> OrbitGeometry:
    """The `OrbitGeometry` of a scenario: its ``[orbit]`` with its ``[attitude]``."""
    return orbit_geometry(scenario.require("orbit"), getattr(scenario, "attitude", None))


def plate_fluxes(geom: OrbitGeometry, normals_B, t):
    """Incident fluxes [W/m²] on flat plates with outward normals `normals_B` over times `t`.

    Parameters
    ----------
    geom : OrbitGeometry
    normals_B : array_like (k, 3)
        Outward unit normals in the body frame.
    t : array_like (m,) [s]

    Returns
    -------
    direct, albedo, ir : ndarray (k, m) [W/m²]
        Direct solar ``S f(t) max(n·s, 0)``; albedo ``S a F(λ) max(cos θ_ss, 0)`` (the usual
        engineering approximation with the sub-satellite solar zenith angle θ_ss); Earth IR
        ``q_IR F(λ)``; F the plate-to-sphere view factor, λ the angle from the normal to nadir.
        Multiply by the surface's absorptance (solar, albedo) or emittance (IR). Shadowing by
        other bodies is the caller's business.
    """
    nB = _unit(np.atleast_2d(normals_B))
    t = np.atleast_1d(np.asarray(t, dtype=float))
    f = geom.visible_fraction(t)
    cos_sun = nB @ geom.sun_B
    direct = geom.solar_constant * np.maximum(cos_sun, 0.0)[:, None] * f[None, :]
    nadir = geom.nadir_B(t)
    lam = np.arccos(np.clip(nB @ nadir.T, -1.0, 1.0))
    F = view_factor_plate_sphere(lam, geom.rho)
    albedo = geom.solar_constant * geom.albedo * F * np.maximum(geom.subsolar_cosine(t), 0.0)[None, :]
    ir = geom.earth_ir * F
    return direct, albedo, ir


# --------------------------------------------------------------------------------- time grids
def time_grid(geom: OrbitGeometry, t_start: float, t_end: float, dt: float, dt_fine: float | None = None,
              margin: float | None = None) -> np.ndarray:
    """A time grid [s] from `t_start` to `t_end` with step `dt`, refined to `dt_fine` around
    every penumbra crossing (within `margin` of its start and end; default one penumbra
    duration plus 30 s) so that the illumination ramp is resolved.

    Examples
    --------
    >>> g = orbit_geometry(OrbitConfig(beta=0.0))
    >>> t = time_grid(g, 0.0, g.period, 10.0, 0.25)
    >>> bool(np.all(np.diff(t) > 0)) and float(np.diff(t).min()) <= 0.25
    True
    """
    if not dt > 0 or (dt_fine is not None and not dt_fine > 0):
        raise InputError(f"time_grid: steps must be positive, got dt={dt}, dt_fine={dt_fine}")
    if not t_end > t_start:
        raise InputError(f"time_grid: t_end ({t_end}) must exceed t_start ({t_start})")
    nsteps = max(1, int(math.ceil((t_end - t_start) / dt - 1e-9)))
    pieces = [np.linspace(t_start, t_end, nsteps + 1)]
    e = geom.eclipse
    if dt_fine is not None and e.penumbra > 0:
        m = margin if margin is not None else e.penumbra + 30.0
        T = e.period
        spans = []
        if np.isnan(e.umbra_start):
            spans.append((e.penumbra_start, e.penumbra_end))
        else:
            spans += [(e.penumbra_start, e.umbra_start), (e.umbra_end, e.penumbra_end)]
        k0 = math.floor((t_start - T) / T)
        k1 = math.ceil(t_end / T) + 1
        for k in range(k0, k1):
            for a, b in spans:
                lo, hi = max(t_start, a + k * T - m), min(t_end, b + k * T + m)
                if hi > lo:
                    nf = max(1, int(math.ceil((hi - lo) / dt_fine)))
                    pieces.append(np.linspace(lo, hi, nf + 1))
    t = np.unique(np.concatenate(pieces))
    # drop points closer than a small fraction of the fine step (merging two grids)
    tol = 1e-3 * (dt_fine if dt_fine else dt)
    keep = np.concatenate([[True], np.diff(t) > tol])
    keep[-1] = True
    return t[keep]


def orbit_summary(geom: OrbitGeometry) -> dict:
    """The ``jitterlab orbit --json`` document (and the ``orbit`` part of ``run``'s summary)."""
    e = geom.eclipse
    return {
        "altitude_km": geom.altitude / 1e3,
        "beta_deg": math.degrees(geom.beta),
        "period_s": e.period,
        "eclipse_s": e.umbra,
        "shadow_s": e.shadow,
        "penumbra_s": e.penumbra,
        "sunlit_fraction": e.sunlit_fraction,
        "earth_angular_radius_deg": math.degrees(geom.rho),
        "beta_eclipse_limit_deg": math.degrees(geom.rho + geom.sun_radius),
        "events_s": {
            "penumbra_start": _nan_to_none(e.penumbra_start),
            "umbra_start": _nan_to_none(e.umbra_start),
            "umbra_end": _nan_to_none(e.umbra_end),
            "penumbra_end": _nan_to_none(e.penumbra_end),
        },
    }


def _nan_to_none(x):
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)
