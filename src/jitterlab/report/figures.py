"""Figures of a chain run: the analogues of the paper's figures, one function each.

Every figure function takes a `jitterlab.chain.ChainResult` and returns a matplotlib
`Figure`, or None when the run lacks what the figure shows (a stage that did not run, or a
dataset without the variables). Figures are built on `matplotlib.figure.Figure` directly, with
no pyplot state, so rendering is safe in worker processes and tests.

Offers
------
FIGURES                 (name, title, function) of every figure, in report order
build_figures           ChainResult -> {name: (title, caption, Figure)} (FIGURES + one Bode per controller)
render_figures          ChainResult -> {name: (title, caption, png bytes)}, optionally from the stage cache
figure_key              the stage-cache key of a rendered figure (what it shows, the code, matplotlib)
caption_of              a figure function's caption (its first docstring paragraph)
controller_names        controllers whose loop responses a run holds
figure_png              Figure -> PNG bytes
illumination_figure, disturbance_figure, spectra_figure, gradient_figure, tip_force_figure,
cg_response_figure, frequency_response_figure, bode_figure, jitter_figure

Variable conventions read from the stage datasets (each stage documents its own): closed-loop
``attitude_V1..3`` [rad] and ``rate_V1..3`` [rad/s] (control), variables with ``gradient`` in the
name [K] (thermal), with ``force`` in the name [N] (loads), ``cg_rot_V1..3`` or ``rot_V1..3``
[rad] (structure, open loop), variables along a ``frequency`` dimension (control frequency
responses), ``los_window_rms`` [rad] (pointing).

References
----------
Foster, Tinker, Nurre & Till (1995): Figs. 6-12 (flight data at the terminators, spectra),
17-20 (boom gradients), 21 (tip forces), 22 (c.g. response, beating), 24-27 (controller
frequency responses, jitter before and after).
"""

from __future__ import annotations

import io
from collections.abc import Callable

import numpy as np

from jitterlab.constants import ARCSEC
from jitterlab.io import literal_text
from jitterlab.report.format import format_percent, format_value

__all__ = [
    "FIGURES",
    "render_figures",
    "figure_key",
    "figure_png",
    "illumination_figure",
    "disturbance_figure",
    "spectra_figure",
    "gradient_figure",
    "tip_force_figure",
    "cg_response_figure",
    "frequency_response_figure",
    "bode_figure",
    "jitter_figure",
    "build_figures",
    "caption_of",
    "controller_names",
]

AXES = ("V1", "V2", "V3")


def _figure(nrows=1, ncols=1, height=3.2, sharex=False):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, height * nrows), layout="constrained")
    axs = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    return fig, axs


def figure_png(fig, dpi: int = 90) -> bytes:
    """PNG bytes of a Figure (Agg canvas)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    literal_text(fig).savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _ds(result, stage):
    import xarray as xr

    ds = getattr(getattr(result, stage, None), "dataset", None)
    return ds if isinstance(ds, xr.Dataset) else None


def _tdim(da):
    """The time-like dimension of a variable (first dim whose name contains 'time')."""
    for d in da.dims:
        if "time" in d:
            return d
    return da.dims[0] if da.dims else None


def _coord(ds, dim):
    return np.asarray(ds[dim].values, dtype=float) if dim in ds.coords else np.arange(ds.sizes[dim], dtype=float)


def _closed_loop(result):
    """Closed-loop attitude (3, n) [rad] and time (n,) from the control stage, or None."""
    ds = _ds(result, "control")
    if ds is None or not all(f"attitude_{a}" in ds for a in AXES):
        return None
    d = _tdim(ds["attitude_V1"])
    t = _coord(ds, d)
    att = np.vstack([np.asarray(ds[f"attitude_{a}"].transpose(d, ...).values, dtype=float).reshape(t.size, -1)[:, 0]
                     for a in AXES])
    return t, att


def _open_loop_rates(result):
    """Open-loop c.g. rates (3, n) [rad/s] over the orbit from the loads stage, or None."""
    ds = _ds(result, "loads")
    if ds is None or "orbit_rate" not in ds:
        return None
    da = ds["orbit_rate"]
    d = _tdim(da)
    return _coord(ds, d), np.asarray(da.transpose(d, ...).values, dtype=float).T


def _events(result):
    e = result.orbit.geometry.eclipse
    return e, [(e.umbra_end, "night-to-day (sunrise)"), (e.penumbra_start, "day-to-night (sunset)")]


def _drawn(data, plot):
    """``plot(data)``, or None when the run lacks the data (``data`` is None)."""
    return None if data is None else plot(data)


def _illumination_data(result):
    ds = _ds(result, "orbit")
    if ds is None or "f" not in ds:
        return None
    e = result.orbit.geometry.eclipse
    t = np.asarray(ds["time"].values)
    f = ds["f"].values
    panels = []
    for t_ev, label in ((e.penumbra_start, "sunset"), (e.umbra_end, "sunrise")):
        if not np.isfinite(t_ev):
            panels.append(None)
            continue
        m = (t > t_ev - 30) & (t < t_ev + 40)
        panels.append({"label": label, "t": t[m] - t_ev, "f": f[m]})
    return {"panels": panels}


def _illumination_plot(d):
    fig, axs = _figure(1, 2, height=2.6)
    for ax, p in zip(axs[0], d["panels"]):
        if p is None:
            continue
        ax.plot(p["t"], p["f"])
        ax.set(xlabel=f"time from {p['label']} penumbra edge [s]", ylabel="visible solar disk [-]", title=p["label"])
        ax.grid(alpha=0.3)
    return fig


def illumination_figure(result):
    """Visible fraction of the solar disk through the penumbra at sunset and sunrise (orbit stage)."""
    return _drawn(_illumination_data(result), _illumination_plot)


def _disturbance_data(result, window_s: float = 600.0):
    if getattr(result, "orbit", None) is None:
        return None
    cl = _closed_loop(result)
    if cl is not None:
        t, y = cl
        y = (y - y.mean(axis=1, keepdims=True)) / ARCSEC
        ylabel, kind = "attitude [arcsec]", "closed loop"
    else:
        ol = _open_loop_rates(result)
        if ol is None:
            return None
        t, y = ol
        y = y / ARCSEC
        ylabel, kind = "c.g. rate [arcsec/s]", "open loop (no control stage)"
    e, events = _events(result)
    panels = []
    for t_ev, label in events:
        if not np.isfinite(t_ev):
            panels.append({"label": label, "t": None, "y": None})
            continue
        tt = (t - t_ev + 0.1 * window_s) % e.period - 0.1 * window_s
        m = tt < window_s
        order = np.argsort(tt[m])
        panels.append({"label": label, "t": tt[m][order], "y": [y[k][m][order] for k in range(len(AXES))]})
    return {"ylabel": ylabel, "kind": kind, "panels": panels}


def _disturbance_plot(d):
    fig, axs = _figure(2, 1, height=3.0)
    for ax, p in zip(axs[:, 0], d["panels"]):
        label = p["label"]
        if p["t"] is None:
            ax.set_title(f"{label}: no eclipse")
            continue
        for k, a in enumerate(AXES):
            ax.plot(p["t"], p["y"][k], lw=0.7, label=a)
        ax.set(xlabel=f"time from {label.split()[0]} terminator [s]", ylabel=d["ylabel"],
               title=f"{label}, {d['kind']}")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    return fig


def disturbance_figure(result, window_s: float = 600.0):
    """Attitude (closed loop) or open-loop c.g. rate about V1..V3 after orbital sunrise and sunset
    (paper Figs. 6-9)."""
    return _drawn(_disturbance_data(result, window_s), _disturbance_plot)


def _spectra_data(result):
    cl = _closed_loop(result)
    if cl is not None:
        (t, y), unit = cl, "arcsec²/Hz"
    else:
        ol = _open_loop_rates(result)
        if ol is None:
            return None
        (t, y), unit = ol, "(arcsec/s)²/Hz, open loop"
    dt = np.diff(t)
    if t.size < 64 or np.ptp(dt) > 1e-6 * np.median(dt):
        return None
    return {"fs": 1.0 / np.median(dt), "n": t.size, "y": y, "unit": unit}


def _spectra_plot(d):
    from scipy.signal import welch

    fs, y, unit = d["fs"], d["y"], d["unit"]
    nper = int(min(d["n"], 2 ** int(np.ceil(np.log2(400.0 * fs)))))  # >= 400 s segments: 0.0025 Hz bins
    fig, axs = _figure(1, 1, height=3.4)
    ax = axs[0, 0]
    top = 0.0
    for k, a in enumerate(AXES):
        f, p = welch(y[k] / ARCSEC, fs=fs, nperseg=nper)
        ax.loglog(f[1:], np.maximum(p[1:], 1e-30), lw=0.9, label=a)
        top = max(top, float(np.max(p[1:])))
    # eight decades below the strongest line: what lies lower is rounding, not signal
    ax.set(xlabel="frequency [Hz]", ylabel=f"PSD [{unit}]", xlim=(0.01, min(fs / 2, 5.0)))
    if top > 0:
        ax.set_ylim(top * 1e-8, top * 3)
    for f0 in (0.1, 0.12, 0.6):
        ax.axvline(f0, color="0.6", lw=0.6, ls=":")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    return fig


def spectra_figure(result):
    """Power spectral density per axis of the closed-loop attitude (or the open-loop c.g. rate)
    over the orbit (paper Figs. 10-12)."""
    return _drawn(_spectra_data(result), _spectra_plot)


def _gradient_data(result):
    ds = _ds(result, "thermal")
    if ds is None or "gradient" not in ds:
        return None
    da = ds["gradient"]
    d = _tdim(da)
    t = _coord(ds, d)
    y = np.asarray(da.transpose(d, ...).values, dtype=float).reshape(t.size, -1)
    other = [x for x in da.dims if x != d]
    labels = [str(v) for v in ds[other[0]].values] if other and other[0] in ds.coords else [""] * y.shape[1]
    return {"t": t, "y": y, "labels": labels, "t_light": ds.attrs.get("first_light_s", ds.attrs.get("sun_entry_s"))}


def _gradient_plot(d):
    t, y, labels, t_light = d["t"], d["y"], d["labels"], d["t_light"]
    fig, axs = _figure(1, 2, height=3.2)
    for j in range(y.shape[1]):
        axs[0, 0].plot(t, y[:, j], lw=0.9, label=labels[j])
        if t_light is not None:
            m = (t > t_light - 60) & (t < t_light + 400)
            axs[0, 1].plot(t[m] - t_light, y[m, j], lw=0.9, marker=".", ms=2, label=labels[j])
    axs[0, 0].set(xlabel="time from orbital noon [s]", ylabel="gradient across the boom [K]", title="one orbit")
    axs[0, 1].set(xlabel="time from first light [s]", ylabel="gradient [K]", title="after sun entry")
    for ax in axs[0]:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return fig


def gradient_figure(result):
    """Boom cross-section temperature gradient over the orbit and after first light, per
    thermal case (paper Figs. 17-20)."""
    return _drawn(_gradient_data(result), _gradient_plot)


def _tip_force_data(result, window_s: float = 600.0):
    ds = _ds(result, "loads")
    if ds is None or "force" not in ds:
        return None
    da = ds["force"]
    d = _tdim(da)
    other = [x for x in da.dims if x != d]
    if len(other) != 1:
        return None
    names = [str(v) for v in ds[other[0]].values]
    pick = [i for i, n in enumerate(names) if "tip" in n] or list(range(len(names)))
    t = _coord(ds, d)
    y = np.asarray(da.transpose(d, ...).values, dtype=float)
    t_entry = (getattr(result.loads, "summary", {}) or {}).get("sun_entry_s")
    if t_entry is None:
        t_entry = result.orbit.geometry.eclipse.umbra_end if getattr(result, "orbit", None) else t[0]
    tt = (t - t_entry + 60.0) % (t[-1] - t[0] + np.median(np.diff(t))) - 60.0
    m = tt < window_s
    order = np.argsort(tt[m])
    amp = np.ptp(y[m][:, pick], axis=0)
    top = [pick[i] for i in np.argsort(amp)[::-1][:8]]
    return {"t": tt[m][order], "names": [names[i] for i in top],
            "y": [(y[m, i] - y[m, i][order][0])[order] for i in top]}


def _tip_force_plot(d):
    fig, axs = _figure(1, 1, height=3.6)
    ax = axs[0, 0]
    for name, y in zip(d["names"], d["y"]):
        ax.plot(d["t"], y, lw=0.8, label=name)
    ax.set(xlabel="time from sun entry [s]", ylabel="load change since sun entry [N]")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)
    return fig


def tip_force_figure(result, window_s: float = 600.0):
    """Solar-array boom-tip loads after sun entry (paper Fig. 21)."""
    return _drawn(_tip_force_data(result, window_s), _tip_force_plot)


def _cg_response_data(result):
    ds = _ds(result, "loads")
    names = [v for v in ("transition_rate", "transition_thermal_rate") if ds is not None and v in ds]
    if not names:
        return None
    panels = []
    for v in names:
        da = ds[v]
        d = _tdim(da)
        panels.append({"t": _coord(ds, d), "y": np.asarray(da.transpose(d, ...).values, dtype=float),
                       "title": da.attrs.get("long_name", v)})
    return {"panels": panels}


def _cg_response_plot(d):
    fig, axs = _figure(len(d["panels"]), 1, height=2.8)
    for ax, p in zip(axs[:, 0], d["panels"]):
        t, y = p["t"], p["y"]
        for k, a in enumerate(AXES[: y.shape[1]]):
            ax.plot(t, y[:, k] / ARCSEC, lw=0.8, label=a)
        ax.set(xlabel="time from sun entry [s]", ylabel="c.g. rate [arcsec/s]", title=p["title"])
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    return fig


def cg_response_figure(result):
    """Open-loop c.g. rates of the coupled system after sun entry: quarter-sine and
    physics-derived tip forces (paper Fig. 22; the beating of the two wings)."""
    return _drawn(_cg_response_data(result), _cg_response_plot)


def _modal_frf(model, f_hz):
    """Rotation per unit torque about each body axis of a modal model [rad/(N·m)], (3, n_f).

    H_a(ω) = Σ_k φ_a,k² / (ω_k² − ω² + 2iζ_kω_kω) over all modes (rigid ones give −1/(I ω²)).
    """
    w = 2 * np.pi * np.asarray(f_hz)[None, :]
    wk = model.omega[:, None]
    zk = np.asarray(model.damping_ratio)[:, None]
    den = wk**2 - w**2 + 2j * zk * wk * w
    rot = np.asarray(model.phi_cg)[3:6]
    return np.vstack([np.sum(rot[a][:, None] ** 2 / den, axis=0) for a in range(3)])


def _control_fr(result, var):
    """(f_hz, controllers, values (nc, nf, ...)) of a control frequency response, or None.

    Looked up by dimension name, not position: the control stage stores its responses with
    dims (``controller``, ``frequency``, ``axis``[, ...]).
    """
    ds = _ds(result, "control")
    if ds is None or var not in ds:
        return None
    da = ds[var]
    fd = next((d for d in da.dims if "freq" in d.lower()), None)
    if fd is None:
        return None
    if "controller" in da.dims:
        da = da.transpose("controller", fd, ...)
        names = [str(x) for x in ds["controller"].values]
        vals = np.asarray(da.values, dtype=float)
    else:
        da = da.transpose(fd, ...)
        names = [getattr(getattr(result.scenario, "control", None), "active", "controller")]
        vals = np.asarray(da.values, dtype=float)[None]
    return _coord(ds, fd), names, vals


def _frequency_response_data(result):
    fr = _control_fr(result, "torque_to_los")
    if fr is not None:
        f, names, vals = fr  # vals (nc, nf, axis, torque_axis)
        return {"closed_loop": True, "f": f, "names": names,
                "y": [[vals[c, :, k, k] / ARCSEC for k in range(len(AXES))] for c in range(len(names))]}
    model = getattr(getattr(result, "structure", None), "model", None)
    if model is None:
        return None
    f = np.logspace(-2, 0.5, 1500)
    H = _modal_frf(model, f)
    return {"closed_loop": False, "f": f, "y": [np.abs(H[k]) * (2 * np.pi * f) ** 2 for k in range(len(AXES))]}


def _frequency_response_plot(d):
    fig, axs = _figure(1, 3, height=3.2)
    f = d["f"]
    if d["closed_loop"]:
        for k, a in enumerate(AXES):
            ax = axs[0, k]
            for c, name in enumerate(d["names"]):
                ax.loglog(f, d["y"][c][k], lw=0.9, label=name)
            ax.set(xlabel="frequency [Hz]", title=f"{a}: torque {a} → attitude {a}")
            ax.grid(alpha=0.3, which="both")
        axs[0, 0].set_ylabel("|θ/τ| [arcsec/(N·m)]")
        axs[0, 0].legend(fontsize=7)
        fig.suptitle("closed loop, per controller")
        return fig
    for k, a in enumerate(AXES):
        ax = axs[0, k]
        ax.loglog(f, d["y"][k], lw=0.9)
        ax.set(xlabel="frequency [Hz]", title=f"{a}: |θ/τ|·ω²")
        ax.grid(alpha=0.3, which="both")
    axs[0, 0].set_ylabel("|rotation / torque| · ω² [1/(kg·m²)]")
    fig.suptitle("open-loop coupled structure (no control stage)")
    return fig


def frequency_response_figure(result):
    """Closed-loop response of the attitude to a body-torque disturbance, |θ/τ| about each axis,
    for every controller of the run (paper Figs. 23-25: the compensators lower it at the array
    frequencies). Without a control stage: the open-loop rotation of the coupled structure per
    unit torque."""
    return _drawn(_frequency_response_data(result), _frequency_response_plot)


def _bode_data(result, controller: str):
    got = [_control_fr(result, v) for v in ("loop_gain_db", "loop_phase_deg", "sensitivity_db")]
    if any(g is None for g in got) or controller not in got[0][1]:
        return None
    c = got[0][1].index(controller)
    gain, phase, sens = (g[2][c] for g in got)  # (nf, axis)
    summary = getattr(getattr(result, "control", None), "summary", {}) or {}
    summ = (summary.get("controllers") or {}).get(controller, {})
    return {"controller": controller, "f": got[0][0], "gain": gain,
            "phase": np.rad2deg(np.unwrap(np.deg2rad(phase), axis=0)),  # continuous through ±180°
            "sens": sens, "fd": summary.get("disturbance_frequencies_hz") or [],
            **{k: summ.get(k) for k in ("gain_margin_db", "phase_margin_deg", "gain_margin_frequency_hz",
                                        "phase_margin_frequency_hz")}}


def _bode_plot(d):
    from matplotlib.ticker import MultipleLocator

    f, gain, phase, sens, fd = d["f"], d["gain"], d["phase"], d["sens"], d["fd"]
    fig, axs = _figure(3, 1, height=2.3, sharex=True)
    for k, a in enumerate(AXES):
        axs[0, 0].semilogx(f, gain[:, k], lw=0.9, label=a)
        axs[1, 0].semilogx(f, phase[:, k], lw=0.9, label=a)
        axs[2, 0].semilogx(f, sens[:, k], lw=0.9, label=a)
    axs[0, 0].axhline(0.0, color="k", lw=0.6)
    lo, hi = float(np.nanmin(phase)), float(np.nanmax(phase))
    for k in range(int(np.floor((lo + 180.0) / 360.0)), int(np.ceil((hi + 180.0) / 360.0)) + 1):
        axs[1, 0].axhline(-180.0 + 360.0 * k, color="k", lw=0.6)  # the −180° (mod 360°) lines
    axs[2, 0].axhline(0.0, color="k", lw=0.6)
    for ax in axs[:, 0]:
        for f0 in fd:
            ax.axvline(f0, color="0.6", lw=0.6, ls=":")
        ax.grid(alpha=0.3, which="both")
    axs[0, 0].set(ylabel="|L| [dB]", ylim=(max(-80.0, float(np.nanmin(gain))), min(120.0, float(np.nanmax(gain)) + 5)))
    axs[1, 0].set(ylabel="∠L [deg]", ylim=(lo - 20.0, hi + 20.0))
    axs[1, 0].yaxis.set_major_locator(MultipleLocator(90.0))
    axs[2, 0].set(ylabel="|S| [dB]", xlabel="frequency [Hz]",
                  ylim=(max(-80.0, float(np.nanmin(sens))), float(np.nanmax(sens)) + 3))
    gm, pm = d["gain_margin_db"], d["phase_margin_deg"]
    fgm, fpm = d["gain_margin_frequency_hz"], d["phase_margin_frequency_hz"]
    if isinstance(fgm, float) and np.isfinite(fgm):
        axs[0, 0].axvline(fgm, color="C3", lw=0.8, ls="--", label=f"GM {format_value(gm)} dB")
    if isinstance(fpm, float) and np.isfinite(fpm):
        axs[1, 0].axvline(fpm, color="C4", lw=0.8, ls="--", label=f"PM {format_value(pm)}°")
    axs[0, 0].legend(fontsize=7, ncol=4)
    axs[1, 0].legend(fontsize=7, ncol=4)
    axs[0, 0].set_title(f"controller {d['controller']}")
    return fig


def bode_figure(result, controller: str):
    """Loop-at-a-time loop gain |L| and phase, and sensitivity |S| = |1/(1 + L)|, per axis, of
    one controller on the run's plant, with the disturbance frequencies and the controller's
    gain and phase margins marked (python-control's ``stability_margins`` on this frequency
    response gives the same margins)."""
    return _drawn(_bode_data(result, controller), _bode_plot)


def _jitter_data(result, comparisons=None):
    runs = [(f"{result.scenario.name} ({getattr(result.scenario.control, 'active', 'active')}, flown)", result)]
    runs += [(f"controller {name}", r) for name, r in (comparisons or {}).items()]
    runs = [(label, r) for label, r in runs if _ds(r, "pointing") is not None and "los_window_rms" in _ds(r, "pointing")]
    if not runs:
        return None
    curves = []
    for label, r in runs:
        ds = _ds(r, "pointing")
        da = ds["los_window_rms"]
        t = _coord(ds, _tdim(da))
        frac = (getattr(r.pointing, "summary", {}) or {}).get("fraction_within_requirement")
        extra = f", {format_percent(frac)} within" if isinstance(frac, float) else ""
        step = max(1, t.size // 20000)  # plotting resolution only
        curves.append({"label": label + extra, "t": t[::step],
                       "y": np.maximum(np.asarray(da.values, dtype=float)[::step] / ARCSEC, 1e-6)})
    return {"curves": curves, "requirement": (getattr(result.pointing, "summary", {}) or {}).get("requirement_arcsec")}


def _jitter_plot(d):
    fig, axs = _figure(1, 1, height=3.4)
    ax = axs[0, 0]
    for c in d["curves"]:
        ax.semilogy(c["t"], c["y"], lw=0.8, label=c["label"])
    req = d["requirement"]
    if req:
        ax.axhline(req, color="k", ls="--", lw=1, label=f"requirement {req:g} arcsec")
    ax.set(xlabel="time from orbital noon [s]", ylabel="windowed LOS rms [arcsec]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return fig


def jitter_figure(result, comparisons=None):
    """Windowed line-of-sight jitter over the orbit against the requirement, for the flown
    controller and the scenario's other controllers on the same loads (paper Figs. 26-27:
    jitter before and after the control-system changes)."""
    return _drawn(_jitter_data(result, comparisons), _jitter_plot)


#: (name, title, function) of every figure, in report order.
FIGURES: tuple[tuple[str, str, Callable], ...] = (
    ("illumination", "Illumination at the terminators", illumination_figure),
    ("disturbance", "Day and night disturbance profiles", disturbance_figure),
    ("spectra", "Spectra of the closed-loop attitude", spectra_figure),
    ("gradients", "Boom temperature gradients", gradient_figure),
    ("tip_forces", "Solar-array tip forces", tip_force_figure),
    ("cg_response", "c.g. response of the coupled system", cg_response_figure),
    ("frequency_responses", "Disturbance-to-attitude frequency responses", frequency_response_figure),
    ("jitter", "Jitter against the requirement", jitter_figure),
)


def caption_of(fn) -> str:
    """The caption of a figure function: the first paragraph of its docstring, in full."""
    doc = (fn.__doc__ or "").strip()
    para = doc.split("\n\n")[0]
    return " ".join(line.strip() for line in para.splitlines())


def controller_names(result) -> list[str]:
    """Controllers whose loop responses the run holds (in the control dataset's order)."""
    fr = _control_fr(result, "loop_gain_db")
    return list(fr[1]) if fr is not None else []


#: figure function -> (data, plot): what it reads from a run, and how it draws that alone
_PARTS: dict[Callable, tuple[Callable, Callable]] = {
    illumination_figure: (_illumination_data, _illumination_plot),
    disturbance_figure: (_disturbance_data, _disturbance_plot),
    spectra_figure: (_spectra_data, _spectra_plot),
    gradient_figure: (_gradient_data, _gradient_plot),
    tip_force_figure: (_tip_force_data, _tip_force_plot),
    cg_response_figure: (_cg_response_data, _cg_response_plot),
    frequency_response_figure: (_frequency_response_data, _frequency_response_plot),
    bode_figure: (_bode_data, _bode_plot),
    jitter_figure: (_jitter_data, _jitter_plot),
}


def _makers(result, comparisons):
    """(name, title, caption, data, plot) of every figure the run may support, in report order:
    ``data()`` is what the figure shows (None: the run lacks it), ``plot(data)`` its Figure."""
    for name, title, fn in FIGURES:
        data_of, plot = _PARTS[fn]
        yield name, title, caption_of(fn), (lambda d=data_of: d(result, comparisons) if d is _jitter_data
                                            else d(result)), plot
    data_of, plot = _PARTS[bode_figure]
    for c in controller_names(result):
        yield (f"bode_{c}", f"Loop gain and sensitivity, controller {c}", caption_of(bode_figure),
               lambda c=c: data_of(result, c), plot)


#: Figures that show the other controllers' runs (`render_figures`' `comparisons`).
WITH_COMPARISONS = frozenset({"jitter"})


def build_figures(result, comparisons=None):
    """Every figure the run supports, unrendered: name -> (title, caption, Figure).

    The static `FIGURES` in order, then one ``bode_<controller>`` per controller of the run.
    """
    out = {}
    for name, title, caption, data_of, plot in _makers(result, comparisons):
        data = data_of()
        if data is not None:
            out[name] = (title, caption, plot(data))
    return out


def figure_key(name: str, data, dpi: int) -> str | None:
    """Key of a rendered figure in the stage cache: SHA-256 of what it shows (`data`, every array
    to the bit), its name, the resolution, jitterlab's code digest (which covers the plotting
    code), the matplotlib and Pillow versions and matplotlib's style settings; None if `data`
    holds a value that cannot be hashed exactly (the figure is then rendered, not cached)."""
    import hashlib
    from importlib import metadata

    import matplotlib

    from jitterlab.cache import content_key

    style = sorted((k, repr(v)) for k, v in dict.items(matplotlib.rcParams) if not k.startswith("backend"))
    return content_key("figure", {"figure": name, "dpi": int(dpi), "data": data,
                                  "matplotlib": matplotlib.__version__, "pillow": metadata.version("pillow"),
                                  "style": hashlib.sha256(repr(style).encode()).hexdigest()})


def render_figures(result, dpi: int = 90, comparisons=None, done=None, skip=(),
                   cache=None) -> dict[str, tuple[str, str, bytes]]:
    """Render every figure the run supports: name -> (title, caption, PNG bytes).

    A figure whose data is absent is left out (its name is not in the result). `comparisons`
    (controller name -> ChainResult of the same loads with that controller, `jitterlab.chain.rerun`)
    adds curves to the jitter figure. The caption is the figure function's first docstring
    paragraph (`caption_of`). `done`: figures already rendered (by an earlier call at the same
    `dpi`), taken as they are; `skip`: names not to render (e.g. `WITH_COMPARISONS` while those
    runs are still under way). `cache` (`jitterlab.cache.StageCache`): a figure showing the same
    data as one rendered before (`figure_key`) is read from it, the others are stored in it.
    """
    out = {}
    for name, title, caption, data_of, plot in _makers(result, comparisons):
        if name in skip:
            continue
        if done is not None and name in done:
            out[name] = done[name]
            continue
        data = data_of()
        if data is None:
            continue
        key = figure_key(name, data, dpi) if cache is not None else None
        png = cache.load_figure(key) if key is not None else None
        if png is None:
            png = figure_png(plot(data), dpi=dpi)
            if key is not None:
                cache.store_figure(key, png)
        out[name] = (title, caption, png)
    return out
