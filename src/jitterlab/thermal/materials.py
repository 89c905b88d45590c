"""Material properties for the thermal network: NIST fits of AISI 304 stainless steel and
tabulated materials whose heat capacity integrates exactly (for energy bookkeeping).

Offers
------
ss304_conductivity(T)      k(T) [W/(m K)], NIST fit 4-300 K, handbook slope above
ss304_specific_heat(T)     c_p(T) [J/(kg K)], NIST fit 4-300 K, handbook slope above
SS304_DENSITY              7900 kg/m^3
TabulatedMaterial          k(T) and c_p(T) on a uniform grid, piecewise-linear; enthalpy h(T)
                           is the exact integral of that c_p (piecewise quadratic)
tabulate(name, k_fn, cp_fn, density)   build a `TabulatedMaterial` from two functions
constant_material(name, k, cp, density)  temperature-independent material
ss304()                    the tabulated 304 stainless steel used by the BI-STEM builder

Why tabulate: the network stores energy as enthalpy H = m h(T). With c_p linear between grid
points, h is an exact piecewise quadratic and dh/dT is exactly the c_p used in the Newton
Jacobian, so "stored + emitted = absorbed" closes to round-off every step.

References
----------
- NIST Cryogenic Material Properties, "304 Stainless (UNS S30400)": log10 k = Σ a_i (log10 T)^i,
  log10 c_p = Σ b_i (log10 T)^i, both 4-300 K (coefficients in docs/reference/
  hst-parameters.md §4).
- Incropera & DeWitt, *Fundamentals of Heat and Mass Transfer*, Table A.1, AISI 304:
  k = 14.9, 16.6 W/(m K) and c_p = 477, 515 J/(kg K) at 300, 400 K (used for the slope of the
  extrapolation above 300 K, where the NIST c_p polynomial turns down unphysically).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = [
    "ss304_conductivity",
    "ss304_specific_heat",
    "SS304_DENSITY",
    "TabulatedMaterial",
    "tabulate",
    "constant_material",
    "ss304",
]

_K_COEF = (-1.4087, 1.3982, 0.2543, -0.6260, 0.2334, 0.4256, -0.4658, 0.1650, -0.0199)
_CP_COEF = (22.0061, -127.5528, 303.647, -381.0098, 274.0328, -112.9212, 24.7593, -2.239153, 0.0)
_T_FIT_MAX = 300.0
_T_FIT_MIN = 4.0
# Handbook slopes above 300 K (Incropera Table A.1, 300 -> 400 K), applied from the NIST value at
# 300 K so that the curves are continuous.
_K_SLOPE_HOT = (16.6 - 14.9) / 100.0
_CP_SLOPE_HOT = (515.0 - 477.0) / 100.0

#: Density of AISI 304 [kg/m^3] (Incropera Table A.1).
SS304_DENSITY = 7900.0


def _logpoly(coef, T):
    x = np.log10(T)
    return 10.0 ** np.polyval(coef[::-1], x)


def ss304_conductivity(T):
    """Thermal conductivity of AISI 304 stainless steel, k(T) [W/(m K)].

    NIST fit between 4 and 300 K; above 300 K the NIST value at 300 K continued with the
    handbook slope 0.017 W/(m K²); below 4 K the 4 K value.

    Parameters
    ----------
    T : array_like [K]

    Returns
    -------
    ndarray [W/(m K)]

    References
    ----------
    NIST cryogenic material properties (304 stainless); Incropera & DeWitt Table A.1.

    Examples
    --------
    >>> np.round(ss304_conductivity([100.0, 200.0, 300.0]), 2)
    array([ 9.22, 12.63, 15.31])
    """
    T = np.asarray(T, dtype=float)
    Tc = np.clip(T, _T_FIT_MIN, _T_FIT_MAX)
    k = _logpoly(_K_COEF, Tc)
    k300 = _logpoly(_K_COEF, _T_FIT_MAX)
    return np.where(T > _T_FIT_MAX, k300 + _K_SLOPE_HOT * (T - _T_FIT_MAX), k)


def ss304_specific_heat(T):
    """Specific heat of AISI 304 stainless steel, c_p(T) [J/(kg K)].

    NIST fit between 4 and 300 K; above 300 K the NIST value at 300 K continued with the
    handbook slope 0.38 J/(kg K²) (the NIST polynomial itself falls steeply above 300 K, outside
    its fitted range); below 4 K the 4 K value.

    Parameters
    ----------
    T : array_like [K]

    Returns
    -------
    ndarray [J/(kg K)]

    Examples
    --------
    >>> np.round(ss304_specific_heat([100.0, 200.0, 300.0, 400.0]))
    array([275., 416., 469., 507.])
    """
    T = np.asarray(T, dtype=float)
    Tc = np.clip(T, _T_FIT_MIN, _T_FIT_MAX)
    cp = _logpoly(_CP_COEF, Tc)
    cp300 = _logpoly(_CP_COEF, _T_FIT_MAX)
    return np.where(T > _T_FIT_MAX, cp300 + _CP_SLOPE_HOT * (T - _T_FIT_MAX), cp)


@dataclasses.dataclass(frozen=True, eq=False)
class TabulatedMaterial:
    """k(T), c_p(T) on a uniform temperature grid, linear between points, constant beyond.

    Attributes
    ----------
    name : str
    T0 : float [K]
        First grid temperature.
    dT : float [K]
        Grid spacing.
    k : ndarray [W/(m K)]
    cp : ndarray [J/(kg K)]
    h : ndarray [J/kg]
        Enthalpy at the grid points, h(T0) = 0, exact integral of the piecewise-linear c_p.
    density : float [kg/m^3]
    """

    name: str
    T0: float
    dT: float
    k: np.ndarray = dataclasses.field(repr=False)
    cp: np.ndarray = dataclasses.field(repr=False)
    h: np.ndarray = dataclasses.field(repr=False)
    density: float = 0.0

    def conductivity(self, T):
        """k(T) [W/(m K)] (linear interpolation of the table)."""
        return np.interp(T, self.T0 + self.dT * np.arange(self.k.size), self.k)

    def specific_heat(self, T):
        """c_p(T) [J/(kg K)] (linear interpolation of the table)."""
        return np.interp(T, self.T0 + self.dT * np.arange(self.cp.size), self.cp)

    def enthalpy(self, T):
        """h(T) = ∫ c_p dT from T0 [J/kg], exact for the piecewise-linear c_p.

        Examples
        --------
        >>> m = constant_material("c", 1.0, 2.0, 3.0)
        >>> float(m.enthalpy(m.T0 + 10.0))
        20.0
        """
        T = np.asarray(T, dtype=float)
        x = (T - self.T0) / self.dT
        last = self.cp.size - 1
        i = np.clip(np.floor(x).astype(int), 0, last - 1)
        u = np.clip(x - i, 0.0, 1.0)
        c0 = self.cp[i]
        c1 = self.cp[i + 1]
        out = self.h[i] + self.dT * (c0 * u + 0.5 * (c1 - c0) * u * u)
        # constant c_p beyond the table on both sides
        out = np.where(x > last, self.h[last] + self.cp[last] * (T - (self.T0 + last * self.dT)), out)
        out = np.where(x < 0, self.cp[0] * (T - self.T0), out)
        return out


def tabulate(name: str, k_fn, cp_fn, density: float, T_min: float = 2.0, T_max: float = 1000.0,
             dT: float = 1.0) -> TabulatedMaterial:
    """Tabulate two property functions on a uniform grid (see `TabulatedMaterial`).

    Parameters
    ----------
    name : str
    k_fn, cp_fn : callable
        T [K] -> k [W/(m K)], c_p [J/(kg K)].
    density : float [kg/m^3]
    T_min, T_max, dT : float [K]
        Grid. Linear interpolation of the NIST curves on a 1 K grid differs from the curves by
        less than 0.01 % above 50 K.

    Examples
    --------
    >>> m = tabulate("ss", ss304_conductivity, ss304_specific_heat, SS304_DENSITY)
    >>> round(float(m.specific_heat(200.0)), 1), round(float(m.conductivity(300.0)), 2)
    (416.4, 15.31)
    """
    n = int(round((T_max - T_min) / dT)) + 1
    T = T_min + dT * np.arange(n)
    k = np.asarray(k_fn(T), dtype=float)
    cp = np.asarray(cp_fn(T), dtype=float)
    h = np.concatenate([[0.0], np.cumsum(0.5 * (cp[1:] + cp[:-1]) * dT)])
    return TabulatedMaterial(name=name, T0=T_min, dT=dT, k=k, cp=cp, h=h, density=float(density))


def constant_material(name: str, k: float, cp: float, density: float) -> TabulatedMaterial:
    """A temperature-independent material (a two-point table).

    Parameters
    ----------
    name : str
    k : float [W/(m K)]
        Conductivity.
    cp : float [J/(kg K)]
        Specific heat.
    density : float [kg/m³]

    Examples
    --------
    >>> m = constant_material("teflon", 0.25, 1000.0, 2150.0)
    >>> float(m.specific_heat(123.0)), float(m.conductivity(400.0))
    (1000.0, 0.25)
    """
    return tabulate(name, lambda T: np.full_like(T, k), lambda T: np.full_like(T, cp), density,
                    T_min=0.0, T_max=1.0, dT=1.0)


def ss304() -> TabulatedMaterial:
    """The tabulated AISI 304 stainless steel (NIST k, c_p; density 7900 kg/m³).

    Examples
    --------
    >>> m = ss304()
    >>> round(float(m.conductivity(150.0)), 2), m.density
    (11.17, 7900.0)
    """
    return tabulate("ss304", ss304_conductivity, ss304_specific_heat, SS304_DENSITY)
