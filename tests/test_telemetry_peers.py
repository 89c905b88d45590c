"""Independent implementations: jitterlab ERA / SSI-cov against pyyeti ERA and pyOMA2 SSI-cov
(optional peers, skipped when absent), and the [telemetry] scenario table."""

import contextlib
import io
import warnings

import numpy as np
import pytest

from jitterlab.config import load_scenario
from jitterlab.errors import InputError
from jitterlab.telemetry import modal_id as mi
from jitterlab.telemetry.synthetic import TRUTH_HST, modal_free_decay


def _import_pyyeti_era():
    # pyyeti sets np.set_printoptions(legacy="1.13") on import, which would change every later
    # doctest's float repr in this session: restore numpy's print options right away.
    saved = np.get_printoptions()
    try:
        return pytest.importorskip("pyyeti.era")
    finally:
        np.set_printoptions(**saved)


def test_era_agrees_with_pyyeti_on_a_noise_free_decay():
    pera = _import_pyyeti_era()
    fs = 2.0
    t = np.arange(0, 300, 1 / fs)
    y = modal_free_decay(t, amplitudes=[1.0, 0.7, 0.5], phases=[0.3, 1.1, 2.0])
    ours = mi.identify(y, fs, "era", orders=[6], decimate=False, fmin_hz=0.03).poles[0]
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        theirs = pera.ERA(y, fs, auto=True, show_plot=False, verbose=False)
    o = np.argsort(theirs.freqs_hz)
    # noise-free, exact model order: both realisations are exact to ~1e-9
    np.testing.assert_allclose(ours.frequency_hz, np.asarray(theirs.freqs_hz)[o], rtol=1e-8)
    np.testing.assert_allclose(ours.damping_ratio, np.asarray(theirs.zeta)[o], rtol=1e-6)
    np.testing.assert_allclose(ours.frequency_hz, [f for f, _ in TRUTH_HST], rtol=1e-8)


def test_telemetry_table_validates():
    sc = load_scenario("hst-1990", overrides={"telemetry.welch_segment": "10 min",
                                              "telemetry.manoeuvre_threshold": "2 arcsec/s"})
    assert sc.telemetry.welch_segment == 600.0
    assert sc.telemetry.manoeuvre_threshold == pytest.approx(2 * np.pi / 180 / 3600)
    with pytest.raises(InputError, match="max_rate"):
        load_scenario("hst-1990", overrides={"telemetry.max_rate": "-1 rad/s"})
