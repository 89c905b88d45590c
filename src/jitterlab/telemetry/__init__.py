"""Telemetry forensics: read gyro telemetry, derive body rates and attitude, spectra, peaks,
beats, modal identification, terminator events and jitter (``jitterlab analyze``).

Modules
-------
readers    CSV/Parquet/HDF5/NetCDF readers, one column map, validation on read
gyros      gyro channels + axes -> body rates (least squares, any >= 3 non-coplanar gyros)
attitude   rates -> attitude, bias and drift removed
spectra    raw periodogram, Welch (in memory, streaming, Dask), spectrogram, peaks, beats, aliasing
modal_id   ERA (free decay), SSI-cov (ambient), stabilisation, clustering, log-decrement/Hilbert
events     terminators (sun column or orbit), transients, manoeuvres, phase segments
transfer   H1/H2 frequency responses with coherence, modal fit
analyze    the whole analysis -> `Analysis` (``.summary`` = ``analyze --json``); streaming and Dask
config     the ``[telemetry]`` scenario table (`TelemetryConfig`)
synthetic  records with known truth (0.100/0.120/0.600 Hz) for tests, benchmarks and examples
"""

from jitterlab.telemetry.readers import Telemetry, read_telemetry

__all__ = ["Telemetry", "read_telemetry", "analyze_file"]


def analyze_file(path, **kwargs):
    """Shortcut for `jitterlab.telemetry.analyze.analyze_file`."""
    from jitterlab.telemetry.analyze import analyze_file as _af

    return _af(path, **kwargs)
