"""The whole telemetry analysis (``jitterlab analyze``): one `Telemetry` in, one `Analysis` out.

Sequence (no physics here, only calls): events (terminators, transients, manoeuvres masked) ->
contiguous usable segments -> per-axis Welch spectra, peaks, beats, aliasing -> modal
identification (ERA on the largest transients' free decays -> ``modes``; SSI-cov on the longest
ambient segment, outside transients and transitions -> ``modes_ambient_ssi``, and ``modes`` too
when there is no free decay) -> attitude and jitter per window (`jitterlab.pointing`, the same code as
the pointing stage) -> with torque columns, the transfer-function test (``transfer`` key).

Files larger than memory go through `stream_summary`: Parquet/CSV batches (bounded memory),
streaming Welch (`spectra.welch_stream` kernel) and tumbling-window jitter. `welch_parquet_dask`
runs the same Welch kernel on a Dask cluster.

Offers
------
Analysis            result: `.summary` (the ``analyze --json`` document) + arrays for figures
analyze             Telemetry -> Analysis
analyze_file        path -> Analysis
write_figures       Analysis -> PNGs (time history, spectra, spectrogram, stabilisation)
stream_summary      bounded-memory summary of a huge Parquet/CSV file
window_jitter       tumbling-window LOS jitter of body rates (used by stream_summary)
welch_parquet_dask  Welch PSD of one Parquet column on Dask
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from jitterlab.constants import ARCSEC
from jitterlab.errors import InputError
from jitterlab.io import literal_text
from jitterlab.pointing import AXES, jitter_metrics
from jitterlab.telemetry import events as ev_mod
from jitterlab.telemetry import modal_id, spectra
from jitterlab.telemetry.attitude import integrate_rates
from jitterlab.telemetry.readers import Telemetry, iter_batches, read_telemetry

__all__ = ["Analysis", "analyze", "analyze_file", "write_figures", "stream_summary", "window_jitter",
           "welch_parquet_dask"]


@dataclasses.dataclass(frozen=True)
class Analysis:
    """Result of `analyze`.

    Attributes
    ----------
    summary : dict          the ``analyze --json`` document (DESIGN.md keys, plus extras)
    telemetry : Telemetry
    attitude : ndarray (3, n) [rad]   NaN outside usable segments
    spectra : dict axis -> (f [Hz], psd [(rad/s)²/Hz])
    raw_spectra : dict axis -> (f [Hz], amplitude [rad/s])   the paper's raw periodogram
    identification : modal_id.Identification or None          for the stabilisation diagram
    events : events.EventSet
    segments : list of (i0, i1)
    nperseg : int
    """

    summary: dict
    telemetry: Telemetry = dataclasses.field(repr=False)
    attitude: np.ndarray = dataclasses.field(repr=False)
    spectra: dict = dataclasses.field(repr=False)
    raw_spectra: dict = dataclasses.field(repr=False)
    identification: Any = dataclasses.field(repr=False)
    events: Any = dataclasses.field(repr=False)
    segments: list = dataclasses.field(repr=False)
    nperseg: int = 0


def _assign_axis(shape: np.ndarray) -> str:
    return AXES[int(np.argmax(np.abs(shape)))] if shape.size == 3 else "V1"


def _merge_modes(found: list[tuple[str, Any]], rel_tol: float = 0.01) -> list[dict]:
    """Merge modes identified on several records: median per frequency cluster, spread as the
    uncertainty when more than one record saw the mode."""
    if not found:
        return []
    found = sorted(found, key=lambda x: x[1].frequency_hz)
    groups: list[list] = [[found[0]]]
    for item in found[1:]:
        if item[1].frequency_hz / groups[-1][-1][1].frequency_hz - 1 < rel_tol:
            groups[-1].append(item)
        else:
            groups.append([item])
    out = []
    for g in groups:
        f = np.array([m.frequency_hz for _, m in g])
        z = np.array([m.damping_ratio for _, m in g])
        best = max(g, key=lambda x: x[1].n_poles)[1]
        out.append({
            "axis": _assign_axis(best.shape),
            "frequency_hz": float(np.median(f)),
            "damping_ratio": float(np.median(z)),
            "frequency_std_hz": float(np.std(f, ddof=1)) if f.size > 1 else best.frequency_std_hz,
            "damping_std": float(np.std(z, ddof=1)) if z.size > 1 else best.damping_std,
            "method": g[0][0],
            "n_records": len(g),
        })
    return out


def _identify(tel: Telemetry, rates, evs, segments, peaks_hz: list[float], warnings: list[str]):
    fs = tel.sample_rate_hz
    if not peaks_hz:
        warnings.append("modal identification skipped: no spectral peaks")
        return [], None, []
    fmin = max(0.3 * min(peaks_hz), 2.0 / tel.duration_s)
    fmax = min(1.5 * max(peaks_hz), 0.95 * fs / 2)
    period = 1.0 / min(peaks_hz)
    found: list[tuple[str, Any]] = []
    ident = None
    transients = sorted(evs.of_kind("transient"), key=lambda e: -(e.t_end_s - e.t_start_s))
    for e in transients[:5]:
        # free decay: from the activity maximum (excitation over) to the end of the event + margin
        i0 = int(np.searchsorted(tel.t, e.t_start_s))
        i1 = int(np.searchsorted(tel.t, e.t_end_s + 5 * period))
        seg = next(((a, b) for a, b in segments if a <= i0 < b), None)
        if seg is None:
            continue
        i1 = min(i1, seg[1])
        act = np.nan_to_num(evs.activity[i0:i1])
        ipk = i0 + int(np.argmax(act)) + int(round(fs * 10.0))
        if (i1 - ipk) / fs < 8 * period:
            continue
        y = rates[:, ipk:i1] - np.mean(rates[:, ipk:i1], axis=1, keepdims=True)
        try:
            # each mode re-identified over its own decay (`modal_id.identify_decay`)
            dec, res = modal_id.identify_decay(y, fs, fmin_hz=fmin, fmax_hz=fmax, orders=range(2, 31, 2),
                                               mpc_min=0.5, return_identification=True)
        except InputError:
            continue
        found += [("era", modal_id.IdentifiedMode(
            frequency_hz=d["frequency_hz"], damping_ratio=d["damping_ratio"], frequency_std_hz=d["frequency_std_hz"],
            damping_std=d["damping_std"], n_poles=d["n_poles"], shape=np.asarray(d["shape"]))) for d in dec]
        if ident is None or len(res.modes) > len(ident.modes):
            ident = res
    # ambient segments: usable, outside transients and transition phases
    amb_mask = np.zeros(tel.t.size, bool)
    for a, b in segments:
        amb_mask[a:b] = True
    amb_mask &= evs.phase != "transition"
    for e in transients:
        amb_mask &= ~((tel.t >= e.t_start_s) & (tel.t <= e.t_end_s))
    ambient = [r for r in ev_mod.runs(amb_mask)]
    longest_amb = max(ambient, key=lambda s: s[1] - s[0]) if ambient else None
    ssi_modes: list[dict] = []
    if longest_amb is not None and (longest_amb[1] - longest_amb[0]) / fs >= 50 * period:
        y = rates[:, longest_amb[0]:longest_amb[1]]
        res = modal_id.identify(y, fs, "ssi", orders=range(2, 41, 2), fmin_hz=fmin, fmax_hz=fmax,
                                min_period_s=3 * period)
        ssi_modes = _merge_modes([("ssi", m) for m in res.modes])
        for m in ssi_modes:
            m["t_start_s"] = float(tel.t[longest_amb[0]])
            m["t_end_s"] = float(tel.t[longest_amb[1] - 1])
        if not found:
            found = [("ssi", m) for m in res.modes]
            ident = res
    elif not found:
        warnings.append("modal identification skipped: no free decay long enough for ERA and no ambient "
                        f"segment of 50 periods ({50 * period:.0f} s) for SSI")
    return _merge_modes(found), ident, ssi_modes


def _jitter(tel, att, segments, phase, requirement, window):
    """Jitter per window over the usable segments, aggregated (same metrics as the pointing stage)."""
    long = [s for s in segments if tel.t[s[1] - 1] - tel.t[s[0]] >= window]
    use = long or ([max(segments, key=lambda s: s[1] - s[0])] if segments else [])
    if not use:
        return None
    n_full = 0
    n_within = 0.0
    worst = 0.0
    sq = np.zeros(3)
    cnt = 0
    peak = np.zeros(3)
    los = np.full(tel.t.size, np.nan)  # windowed LOS rms at full-window samples
    for i0, i1 in use:
        tt = tel.t[i0:i1]
        a = {ax: att[k, i0:i1] for k, ax in enumerate(AXES)}
        m = jitter_metrics(tt, a, requirement, window)
        nf = int(m.full_window.sum())
        n_full += nf
        n_within += m.fraction_within_requirement * nf
        worst = max(worst, m.worst_window_rms)
        for k, ax in enumerate(AXES):
            sq[k] += m.rms[ax] ** 2 * (i1 - i0)
            peak[k] = max(peak[k], m.peak[ax])
        cnt += i1 - i0
        los[i0:i1] = np.where(m.full_window, m.los_window_rms, np.nan)
    rms = np.sqrt(sq / cnt)
    # per-phase statistics of the windowed LOS rms (label of the window's centre sample)
    phases = {}
    if phase is not None:
        have = np.isfinite(los)
        for label in np.unique(phase[have]):
            sel = have & (phase == label)
            phases[str(label)] = {"fraction_of_time": float(sel.sum() / have.sum()),
                                  "fraction_within_requirement": float(np.mean(los[sel] <= requirement)),
                                  "median_window_rms_arcsec": float(np.median(los[sel]) / ARCSEC),
                                  "worst_window_rms_arcsec": float(np.max(los[sel]) / ARCSEC)}
    return {
        "window_s": float(window),
        "requirement_arcsec": requirement / ARCSEC,
        "rms_arcsec": {ax: float(rms[k] / ARCSEC) for k, ax in enumerate(AXES)},
        "peak_arcsec": {ax: float(peak[k] / ARCSEC) for k, ax in enumerate(AXES)},
        "fraction_within_requirement": float(n_within / n_full) if n_full else None,
        "worst_window_rms_arcsec": float(worst / ARCSEC),
        "phases": phases,
    }


def _transfer(tel: Telemetry, seg, warnings: list[str]) -> dict | None:
    """Transfer-function test per axis from the torque columns (input) to the rates (output).

    H1 is unbiased only when the torque holds an injected test signal independent of the
    disturbances (the paper's on-orbit test); with a pure feedback torque it estimates the
    controller's inverse instead. Stated in the result's ``note``.
    """
    from jitterlab.telemetry.transfer import fit_modal_frf, frf_estimate

    i0, i1 = seg
    out = {"note": "H1 = G_uy/G_uu from torque_v* to v*; valid for an injected test torque, "
                   "biased under pure feedback"}
    for k, ax in enumerate(AXES):
        u = tel.torque[k, i0:i1]
        y = tel.rates[k, i0:i1]
        if not (np.all(np.isfinite(u)) and np.std(u) > 0):
            continue
        # long segments: a lightly damped mode's half-power band (2 zeta f, 0.002 Hz at 0.1 Hz
        # and 1 %) must span several bins or window bias flattens the resonance
        nps = (i1 - i0) // 8
        if nps < 64:
            continue
        fr = frf_estimate(u, y, tel.sample_rate_hz, nps)
        entry = {"median_coherence": float(np.median(fr.coherence[1:])), "n_averages": fr.n_averages}
        try:
            fit = fit_modal_frf(fr)
            entry.update(modes=list(fit.modes), inertia_kg_m2=fit.inertia, delay_s=fit.delay_s,
                         band_hz=list(fit.band_hz), converged=fit.converged)
            if not fit.converged:
                warnings.append(f"transfer function {ax}: the modal fit did not converge within "
                                f"{fit.n_evaluations} evaluations; its modes are the last iterate")
        except InputError as exc:
            warnings.append(f"transfer function {ax}: {exc}")
        out[ax] = entry
    return out


def analyze(tel: Telemetry, requirement: float = 3.4e-8, window: float = 60.0, orbit=None,
            t_noon_s: float | None = None, expected_hz=(), seg_s: float = 512.0, n_peaks: int = 6,
            identify_modes: bool = True, transition_s: float = 300.0,
            manoeuvre_threshold: float = 1e-5) -> Analysis:
    """Analyse validated telemetry.

    Parameters
    ----------
    tel : Telemetry
    requirement : float [rad]       LOS jitter requirement (default 0.007 arcsec)
    window : float [s]              jitter window
    orbit : OrbitConfig, optional   with `t_noon_s`, terminators when there is no sun column
    expected_hz : sequence [Hz]     model frequencies to check against Nyquist (aliasing)
    seg_s : float [s]               Welch segment length (512 s resolves 0.10/0.12 Hz)
    n_peaks : int                   peaks reported per axis
    identify_modes : bool           run ERA/SSI
    transition_s : float [s]        transition phase after a terminator
    manoeuvre_threshold : float [rad/s]   slew detection (see `events.detect_manoeuvres`)

    Returns
    -------
    Analysis
    """
    warnings = list(tel.warnings)
    fs = tel.sample_rate_hz
    rates = tel.rates
    evs = ev_mod.find_events(tel.t, np.nan_to_num(rates), tel.valid, sun=tel.sun, orbit=orbit, t_noon_s=t_noon_s,
                             transition_s=transition_s, manoeuvre_threshold=manoeuvre_threshold)
    if evs.of_kind("manoeuvre"):
        warnings.append(f"{len(evs.of_kind('manoeuvre'))} manoeuvre(s) masked (with 60 s settling margins)")
    segments = tel.segments(min_samples=16, mask=evs.usable)
    if not segments:
        raise InputError(f"{tel.source}: no contiguous run of at least 16 usable samples")
    longest = max(b - a for a, b in segments)
    nperseg = spectra.default_nperseg(longest, fs, seg_s)
    axes = {}
    spec = {}
    raw = {}
    beats = []
    all_peaks = []
    lseg = max(segments, key=lambda s: s[1] - s[0])
    usable = np.zeros(tel.t.size, bool)
    for a, b in segments:
        usable[a:b] = True
    for k, ax in enumerate(AXES):
        x = rates[k]
        xu = x[usable]
        f, p, navg = spectra.welch_segments(x, [s for s in segments if s[1] - s[0] >= nperseg], fs, nperseg)
        spec[ax] = (f, p)
        raw[ax] = spectra.raw_periodogram(x[lseg[0]:lseg[1]], fs)
        fr_, ar_ = raw[ax]
        raw_peak = float(fr_[1:][np.argmax(ar_[1:])]) if fr_.size > 1 else None
        ps = spectra.find_spectral_peaks(f, p, fs, nperseg, n_max=n_peaks, fmin_hz=2 * fs / nperseg)
        all_peaks += [pk.frequency_hz for pk in ps.peaks]
        warnings += spectra.aliasing_warnings(f, p, fs, ps, axis=ax)
        for bt in spectra.detect_beats(ps, tel.duration_s):
            env = spectra.envelope_beat_period(x[lseg[0]:lseg[1]], fs, *bt.frequencies_hz)
            beats.append({"axis": ax, "frequencies_hz": list(bt.frequencies_hz), "beat_period_s": bt.beat_period_s,
                          "envelope_period_s": env})
        axes[ax] = {
            "rms_rate_rad_s": float(np.std(xu)),
            "peaks": [{"frequency_hz": pk.frequency_hz, "amplitude": pk.amplitude} for pk in ps.peaks],
            "resolution_hz": ps.resolution_hz,
            "bin_hz": ps.bin_hz,
            "welch_averages": navg,
            "raw_periodogram_peak_hz": raw_peak,
        }
    f0 = spec["V1"][0]
    warnings += spectra.aliasing_warnings(f0, np.zeros_like(f0), fs, None, expected_hz=expected_hz)
    # distinct peak frequencies (within one resolution) across axes
    uniq: list[float] = []
    for fpk in sorted(all_peaks):
        if not uniq or fpk - uniq[-1] > 2 * fs / nperseg:
            uniq.append(fpk)
    modes, ident, modes_ssi = ([], None, [])
    if identify_modes:
        modes, ident, modes_ssi = _identify(tel, rates, evs, segments, uniq, warnings)
        for md in modes:  # independent damping of isolated decays: Hilbert envelope, log decrement
            near = [u for u in uniq if abs(u - md["frequency_hz"]) > 0.05 * md["frequency_hz"]]
            sep = min((abs(u - md["frequency_hz"]) for u in near), default=np.inf)
            md["damping_ratio_hilbert"] = None
            md["damping_ratio_log_decrement"] = None
            if md["method"] == "era" and sep > 0.5 * md["frequency_hz"]:
                k = AXES.index(md["axis"])
                bw = min(0.3, 0.5 * sep / md["frequency_hz"]) * md["frequency_hz"]
                for key, fn in (("damping_ratio_hilbert", modal_id.hilbert_damping),
                                ("damping_ratio_log_decrement", modal_id.log_decrement_damping)):
                    try:
                        md[key] = fn(tel.t[lseg[0]:lseg[1]], rates[k, lseg[0]:lseg[1]], md["frequency_hz"],
                                     bandwidth_hz=bw)
                    except InputError:
                        pass
    for b in beats:  # the identified modes give the pair (and so the beat) more precisely
        res = 2 * fs / nperseg
        pair = [min(modes, key=lambda m: abs(m["frequency_hz"] - f), default=None) for f in b["frequencies_hz"]]
        ok = all(m is not None and abs(m["frequency_hz"] - f) <= res for m, f in zip(pair, b["frequencies_hz"]))
        b["beat_period_from_modes_s"] = (1.0 / abs(pair[1]["frequency_hz"] - pair[0]["frequency_hz"])
                                         if ok and pair[0] is not pair[1] else None)
    att = integrate_rates(tel.t, np.nan_to_num(rates), segments)
    jit = _jitter(tel, att, segments, evs.phase, requirement, window)
    transfer = _transfer(tel, lseg, warnings) if tel.torque is not None else None
    summary = {
        "source": tel.source,
        "sample_rate_hz": fs,
        "duration_s": tel.duration_s,
        "epoch": tel.epoch,
        "gyros_used": list(tel.gyros_used),
        "axes": axes,
        "modes": modes,
        "modes_ambient_ssi": modes_ssi,
        "beats": beats,
        "events": [e.as_dict() for e in evs.events],
        "jitter": jit,
        "warnings": warnings,
    }
    if transfer is not None:
        summary["transfer"] = transfer
    return Analysis(summary=summary, telemetry=tel, attitude=att, spectra=spec, raw_spectra=raw,
                    identification=ident, events=evs, segments=segments, nperseg=nperseg)


def analyze_file(path, rate_unit: str = "rad/s", gyro_axes=None, **kwargs) -> Analysis:
    """`read_telemetry` then `analyze`."""
    return analyze(read_telemetry(path, rate_unit=rate_unit, gyro_axes=gyro_axes), **kwargs)


def write_figures(an: Analysis, outdir) -> list[Path]:
    """Time history, spectra, spectrogram and stabilisation diagram as PNGs in `outdir`.

    All figures are drawn before any is written; each file is written atomically.
    """
    from matplotlib.figure import Figure

    from jitterlab.io import atomic_path

    tel = an.telemetry
    figs = {}
    fig = Figure(figsize=(10, 7))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for k, ax in enumerate(AXES):
        ax1.plot(tel.t, tel.rates[k] / ARCSEC, lw=0.6, label=ax)
        ax2.plot(tel.t, an.attitude[k] / ARCSEC, lw=0.6, label=ax)
    for e in an.events.events:
        if e.kind in ("sunrise", "sunset", "manoeuvre"):
            ax1.axvspan(e.t_start_s, max(e.t_end_s, e.t_start_s + tel.nominal_dt), color="0.8")
    ax1.set_ylabel("rate [arcsec/s]")
    ax2.set_ylabel("attitude [arcsec]")
    ax2.set_xlabel("time [s]")
    ax1.legend(loc="upper right")
    figs["time_history.png"] = fig

    fig = Figure(figsize=(10, 7))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    def _pos(y):  # log axes need positive values (an all-zero channel stays plottable)
        return np.maximum(y, max(float(np.max(y)) * 1e-12, 1e-300))

    for ax in AXES:
        f, p = an.spectra[ax]
        a1.semilogy(f[1:], _pos(p[1:]), lw=0.8, label=ax)
        fr, amp = an.raw_spectra[ax]
        a2.semilogy(fr[1:], _pos(amp[1:]), lw=0.6, label=ax)
    a1.set_ylabel("Welch PSD [(rad/s)²/Hz]")
    a2.set_ylabel("raw periodogram [rad/s]")
    a2.set_xlabel("frequency [Hz]")
    a1.legend()
    figs["spectra.png"] = fig

    fig = Figure(figsize=(10, 5))
    axs = fig.subplots()
    k = int(np.argmax([an.summary["axes"][ax]["rms_rate_rad_s"] for ax in AXES]))
    i0, i1 = max(an.segments, key=lambda s: s[1] - s[0])
    nps = max(16, min(an.nperseg // 4, (i1 - i0) // 4))
    f, tt, sxx = spectra.spectrogram(tel.rates[k, i0:i1], tel.sample_rate_hz, nps)
    axs.pcolormesh(tt + tel.t[i0], f, 10 * np.log10(np.maximum(sxx, max(float(sxx.max()) * 1e-12, 1e-300))),
                   shading="auto")
    axs.set_xlabel("time [s]")
    axs.set_ylabel("frequency [Hz]")
    axs.set_title(f"spectrogram, {AXES[k]} rate [dB]")
    figs["spectrogram.png"] = fig

    fig = Figure(figsize=(8, 6))
    axs = fig.subplots()
    ident = an.identification
    if ident is not None:
        for p, st in zip(ident.poles, ident.stable):
            axs.plot(p.frequency_hz[~st], np.full((~st).sum(), p.order), "x", color="0.6", ms=4)
            axs.plot(p.frequency_hz[st], np.full(st.sum(), p.order), "o", color="C3", ms=4)
        for md in ident.modes:
            axs.axvline(md.frequency_hz, color="C0", lw=0.8)
        axs.set_title(f"stabilisation diagram ({ident.method.upper()}): o stable, x not")
    else:
        axs.set_title("stabilisation diagram: no identification run")
    axs.set_xlabel("frequency [Hz]")
    axs.set_ylabel("model order")
    figs["stabilisation.png"] = fig

    outdir = Path(outdir)
    written = []
    for name, fig in figs.items():
        with atomic_path(outdir / name) as tmp:
            literal_text(fig).savefig(tmp, dpi=100, format="png")
        written.append(outdir / name)
    return written


def window_jitter(t, v2, v3, window: float) -> np.ndarray:
    """LOS jitter of tumbling (non-overlapping) windows from V2/V3 *rates* [rad/s] -> [rad] each.

    Within each window the rates are integrated (trapezoid) and the mean and a linear trend
    (gyro bias) removed; the result is sqrt(rms_V2² + rms_V3²). Incomplete windows are skipped. Used by `stream_summary`, where
    a whole-record drift fit is not possible in bounded memory.
    """
    t = np.asarray(t, float)
    edges = np.floor((t - t[0]) / window).astype(np.int64)
    out = []
    for w in np.unique(edges):
        sel = edges == w
        if sel.sum() < 4:
            continue
        tt = t[sel]
        if tt[-1] - tt[0] < window - 2.0 * np.median(np.diff(tt)):
            continue  # incomplete window (end of record or run)
        tot = 0.0
        for x in (v2[sel], v3[sel]):
            ang = np.concatenate(([0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * np.diff(tt))))
            c = np.polyfit(tt - tt.mean(), ang, 1)
            tot += np.mean((ang - np.polyval(c, tt - tt.mean())) ** 2)
        out.append(np.sqrt(tot))
    return np.array(out)


#: Longest Welch segment of the streaming analysis [samples] (8 MiB per axis as float64).
STREAM_MAX_NPERSEG = 1 << 20


def stream_summary(path, rate_unit: str = "rad/s", batch_rows: int = 1 << 18, seg_s: float = 512.0,
                   window: float = 60.0, requirement: float = 3.4e-8, n_peaks: int = 6) -> dict:
    """Bounded-memory analysis of a Parquet/CSV file with ``t, v1, v2, v3`` columns.

    Memory is O(batch_rows + nperseg) per axis, whatever the file length: Welch sums are
    accumulated per batch (same kernel as `spectra.welch_psd`), jitter over tumbling windows
    (`window_jitter`). Gaps restart the accumulation (reported). Terminators come from a ``sun``
    column (the two samples around each 0.5 crossing). Returns the ``analyze --json`` keys;
    ``modes`` is empty (identification needs the record in memory; a warning says so).
    """
    from jitterlab.telemetry.readers import rate_unit_factor

    factor = rate_unit_factor(rate_unit)
    from jitterlab.telemetry.readers import file_columns

    warnings = ["streaming mode: modal identification and transient events not computed (record not held in "
                "memory); terminators from the sun column only"]
    has_sun = "sun" in file_columns(path)
    batches = iter_batches(path, ("t", "v1", "v2", "v3", "sun") if has_sun else ("t", "v1", "v2", "v3"), batch_rows)
    first = next(batches, None)
    if first is None or first["t"].size < 2:
        raise InputError(f"{path}: no data rows")
    dt = float(np.median(np.diff(first["t"])))
    if not (np.isfinite(dt) and dt > 0 and np.isfinite(1.0 / dt)):
        raise InputError(f"{path}: median sample spacing {dt:g} s; expected a positive, finite spacing")
    fs = 1.0 / dt
    # Welch segments of seg_s, but no longer than STREAM_MAX_NPERSEG samples (memory bound; a
    # faster record gets a coarser resolution, reported) and no shorter than 16
    nperseg = int(min(max(round(seg_s * fs), 16), STREAM_MAX_NPERSEG))
    if nperseg < round(seg_s * fs):
        warnings.append(f"streaming mode: Welch segments of {nperseg} samples ({nperseg * dt:.3g} s) instead of "
                        f"{seg_s:g} s at {fs:.6g} Hz (memory bound of {STREAM_MAX_NPERSEG} samples)")
    step = nperseg - nperseg // 2
    win = spectra._window(nperseg)
    bufs = {ax: np.empty(0) for ax in AXES}
    tot = {ax: np.zeros(nperseg // 2 + 1) for ax in AXES}
    nseg = {ax: 0 for ax in AXES}
    s1 = {ax: 0.0 for ax in AXES}
    s2 = {ax: 0.0 for ax in AXES}
    n_total = 0
    t_first = first["t"][0]
    t_last = None
    jit: list[np.ndarray] = []
    carry = {k: np.empty(0) for k in ("t", "v2", "v3")}
    n_gaps = 0
    n_nan = 0

    state = {"prev_ok": False, "sun_t": None, "sun_day": None}
    terminators: list[dict] = []

    def sun_events(t, sun):
        ok = np.isfinite(sun)
        tt, day = t[ok], sun[ok] >= 0.5
        if tt.size == 0:
            return
        if state["sun_day"] is not None:
            tt = np.concatenate(([state["sun_t"]], tt))
            day = np.concatenate(([state["sun_day"]], day))
        for i in np.flatnonzero(day[1:] != day[:-1]):
            terminators.append({"t_start_s": float(tt[i] - t_first), "t_end_s": float(tt[i + 1] - t_first),
                                "kind": "sunset" if day[i] else "sunrise"})
        state["sun_t"], state["sun_day"] = tt[-1], bool(day[-1])

    def flush():
        for ax in AXES:
            bufs[ax] = np.empty(0)
        for key in carry:
            carry[key] = np.empty(0)

    def consume(b):
        nonlocal n_total, t_last, n_gaps, n_nan
        t = b["t"]
        if has_sun:
            sun_events(t, b["sun"])
        r = {ax: b[f"v{k + 1}"] * factor for k, ax in enumerate(AXES)}
        ok = np.all([np.isfinite(r[ax]) for ax in AXES], axis=0)
        n_nan += int((~ok).sum())
        prev_t = np.concatenate(([t_last if t_last is not None else t[0] - dt], t[:-1]))
        gap = (t - prev_t) > 1.5 * dt
        n_gaps += int(gap.sum())
        prev_ok = np.concatenate(([state["prev_ok"]], ok[:-1]))
        new_run = ok & (gap | ~prev_ok)
        for i0, i1 in ev_mod.runs(ok):
            cuts = [i0] + [int(i) for i in np.flatnonzero(gap[i0 + 1:i1]) + i0 + 1] + [i1]
            for a0, a1 in zip(cuts[:-1], cuts[1:]):
                if new_run[a0] or a0 > i0:
                    flush()
                sl = slice(a0, a1)
                for ax in AXES:
                    x = r[ax][sl]
                    s1[ax] += x.sum()
                    s2[ax] += (x * x).sum()
                    buf = np.concatenate((bufs[ax], x))
                    tt_, n_ = spectra.welch_sums(buf, nperseg, step, win, "constant")
                    tot[ax] += tt_
                    nseg[ax] += n_
                    bufs[ax] = buf[n_ * step:] if n_ else buf
                for key, arr in (("t", t[sl]), ("v2", r["V2"][sl]), ("v3", r["V3"][sl])):
                    carry[key] = np.concatenate((carry[key], arr))
                # emit the complete jitter windows, keep the incomplete tail
                t0 = carry["t"][0]
                nwin = int(np.floor((carry["t"][-1] - t0) / window))
                if nwin >= 1:
                    m = carry["t"] < t0 + nwin * window
                    jit.append(window_jitter(carry["t"][m], carry["v2"][m], carry["v3"][m], window))
                    for key in carry:
                        carry[key] = carry[key][~m]
                n_total += a1 - a0
        state["prev_ok"] = bool(ok[-1])
        t_last = t[-1]

    consume(first)
    for b in batches:
        consume(b)
    duration = float(t_last - t_first + dt)
    if n_gaps:
        warnings.append(f"time: {n_gaps} gaps; spectra and jitter windows restart after each")
    if n_nan:
        warnings.append(f"{n_nan} samples with missing/NaN rates excluded")
    axes = {}
    beats = []
    for ax in AXES:
        if nseg[ax] == 0:
            raise InputError(f"{path}: record shorter than one {seg_s:g}-s Welch segment")
        f, p = spectra._finish(tot[ax], nseg[ax], fs, win, nperseg)
        ps = spectra.find_spectral_peaks(f, p, fs, nperseg, n_max=n_peaks, fmin_hz=2 * fs / nperseg)
        warnings += spectra.aliasing_warnings(f, p, fs, ps, axis=ax)
        beats += [{"axis": ax, "frequencies_hz": list(b.frequencies_hz), "beat_period_s": b.beat_period_s}
                  for b in spectra.detect_beats(ps, duration)]
        mean = s1[ax] / n_total
        axes[ax] = {"rms_rate_rad_s": float(np.sqrt(max(s2[ax] / n_total - mean * mean, 0.0))),
                    "peaks": [{"frequency_hz": q.frequency_hz, "amplitude": q.amplitude} for q in ps.peaks],
                    "resolution_hz": ps.resolution_hz, "bin_hz": ps.bin_hz, "welch_averages": nseg[ax]}
    jw = np.concatenate(jit) if jit else np.empty(0)
    return {
        "source": str(path),
        "sample_rate_hz": fs,
        "duration_s": duration,
        "axes": axes,
        "modes": [],
        "beats": beats,
        "events": terminators,
        "jitter": {"window_s": window, "requirement_arcsec": requirement / ARCSEC,
                   "rms_arcsec": None,
                   "fraction_within_requirement": float(np.mean(jw <= requirement)) if jw.size else None,
                   "worst_window_rms_arcsec": float(jw.max() / ARCSEC) if jw.size else None,
                   "n_windows": int(jw.size), "windows": "tumbling"},
        "warnings": warnings,
    }


def welch_parquet_dask(path, column: str = "v2", seg_s: float = 512.0, fs: float | None = None,
                       scheduler=None, blocksize_rows: int | None = None):
    """Welch PSD of one Parquet column on Dask (any scheduler, a distributed cluster included).

    Reads the column lazily with ``dask.dataframe.read_parquet`` and runs `spectra.welch_dask`
    (the same `spectra.welch_sums` kernel). `fs` defaults to 1/median spacing of the first row
    group's ``t``. Returns ``(f, psd, n_averages)``.
    """
    import dask.dataframe as dd
    import pyarrow.parquet as pq

    pf = pq.ParquetFile(path)
    names = {n.lower(): n for n in pf.schema_arrow.names}
    if column.lower() not in names:
        raise InputError(f"{path}: missing column {column!r}")
    if fs is None:
        t = pf.read_row_group(0, columns=[names["t"]]).column(0).to_numpy()
        fs = 1.0 / float(np.median(np.diff(t)))
    ddf = dd.read_parquet(path, columns=[names[column.lower()]])
    x = ddf[names[column.lower()]].to_dask_array(lengths=True)
    if blocksize_rows:
        x = x.rechunk(blocksize_rows)
    nperseg = int(round(seg_s * fs))
    return spectra.welch_dask(x, fs, nperseg, scheduler=scheduler)

