"""The ``[telemetry]`` scenario table: settings of the telemetry analysis (``jitterlab analyze``).

All defaults are engineering choices (EST) explained beside each field; the jitter requirement
and window come from ``[pointing]`` (`jitterlab.pointing.PointingConfig`).
"""

from __future__ import annotations

import dataclasses

from jitterlab.config import param

__all__ = ["TelemetryConfig"]


@dataclasses.dataclass(frozen=True)
class TelemetryConfig:
    """Analysis settings.

    Attributes
    ----------
    rate_unit : str             unit of the rate columns (pint syntax)
    max_rate : float [rad/s]    magnitudes above it are implausible (reported, excluded)
    welch_segment : float [s]   Welch segment length (sets the frequency resolution)
    transition : float [s]      length of the "transition" phase after a terminator
    manoeuvre_threshold : float [rad/s]   10-s mean rate above which a slew is masked
    """

    rate_unit: str = param("rad/s", doc="unit of v1..v3 / g1..gN in the telemetry files")
    max_rate: float = param(
        0.05, unit="rad/s", gt=0.0, estimate=True,
        doc="implausibility threshold of a body rate",
        source="EST: HST slews at ~0.1 deg/s = 1.7e-3 rad/s; 0.05 rad/s (2.9 deg/s) is beyond any slew")
    welch_segment: float = param(
        512.0, unit="s", gt=0.0, estimate=True,
        doc="Welch segment length",
        source="EST: 2 bins of 1/512 Hz (0.0039 Hz) resolve the paper's 0.10/0.12 Hz pair (0.02 Hz apart)")
    transition: float = param(
        300.0, unit="s", gt=0.0, estimate=True,
        doc="length of the transition phase after a terminator",
        source="paper: terminator transition events lasted 3-5 min")
    manoeuvre_threshold: float = param(
        1e-5, unit="rad/s", gt=0.0, estimate=True,
        doc="10-s moving-mean rate above which a manoeuvre is masked",
        source="EST: 2 arcsec/s, far above 0.1 Hz jitter rates (~0.1 arcsec/s) and below slews (~360 arcsec/s)")
