"""Physical constants used across jitterlab (SI).

Values and their sources:

- ``R_EARTH`` 6378.137 km, WGS-84 equatorial radius.
- ``MU_EARTH`` 3.986004418e14 m^3/s^2, IERS/WGS-84 gravitational parameter.
- ``SUN_ANGULAR_RADIUS`` 0.2666 deg, mean apparent solar radius at 1 au (Astronomical Almanac);
  the value used in docs/reference/verification.md.
- ``SOLAR_CONSTANT`` 1367 W/m^2, the 1990-era standard value (hst-parameters.md §4); the modern
  TSI is 1361 W/m^2. Scenarios may override it.
- ``STEFAN_BOLTZMANN`` 5.670374419e-8 W/(m^2 K^4), CODATA 2018 (exact in SI 2019).
- ``ARCSEC`` one arcsecond in radians.
- ``STAGES`` the chain's stage names, in order (not a constant of nature: kept here so that it
  imports without the stages).
"""

import math

R_EARTH = 6378.137e3
MU_EARTH = 3.986004418e14
SUN_ANGULAR_RADIUS = math.radians(0.2666)
SOLAR_CONSTANT = 1367.0
STEFAN_BOLTZMANN = 5.670374419e-8
ARCSEC = math.pi / (180.0 * 3600.0)
DEG = math.pi / 180.0
G0 = 9.80665

#: The chain's stages, in the order they run (`jitterlab.chain` runs them; defined here so that
#: validating a scenario does not import the stages' machinery).
STAGES = ("orbit", "thermal", "loads", "structure", "control", "pointing")
