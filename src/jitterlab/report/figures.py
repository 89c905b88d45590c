"""Figures of a chain run: the analogues of the paper's figures, one function each.

Every figure function takes a `jitterlab.chain.ChainResult` and returns a matplotlib
`Figure`, or None when the run lacks what the figure shows (a stage that did not run, or a
dataset without the variables). Figures are built on `matplotlib.figure.Figure` directly, with
no pyplot state, so rendering is safe in worker processes and tests.

Offers
------
FIGURES                 (name, title, function) of every figure, in report order
render_figures          ChainResult -> {name: (title, caption, png bytes)}
figure_png              Figure -> PNG bytes
illumination_figure, disturbance_figure, spectra_figure, gradient_figure, tip_force_figure,
cg_response_figure, frequency_response_figure, jitter_figure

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

__all__ = [
    "FIGURES",
    "render_figures",
    "figure_png",
    "illumination_figure",
    "disturbance_figure",
    "spectra_figure",
    "gradient_figure",
    "tip_force_figure",
    "cg_response_figure",
    "frequency_response_figure",
    "jitter_figure",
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


def illumination_figure(result):
    """Visible fraction of the solar disk through the penumbra at sunset and sunrise (orbit stage)."""
    ds = _ds(result, "orbit")
    if ds is None or "f" not in ds:
        return None
    e = result.orbit.geometry.eclipse
    t = np.asarray(ds["time"].values)
    fig, axs = _figure(1, 2, height=2.6)
    for ax, (t_ev, label) in zip(axs[0], ((e.penumbra_start, "sunset"), (e.umbra_end, "sunrise"))):
        if not np.isfinite(t_ev):
            continue
        m = (t > t_ev - 30) & (t < t_ev + 40)
        ax.plot(t[m] - t_ev, ds["f"].values[m])
        ax.set(xlabel=f"time from {label} penumbra edge [s]", ylabel="visible solar disk [-]", title=label)
        ax.grid(alpha=0.3)
    return fig


def disturbance_figure(result, window_s: float = 600.0):
    """Attitude (closed loop) or open-loop c.g. rate about V1..V3 after orbital sunrise and sunset
    (paper Figs. 6-9)."""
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
    fig, axs = _figure(2, 1, height=3.0)
    for ax, (t_ev, label) in zip(axs[:, 0], events):
        if not np.isfinite(t_ev):
            ax.set_title(f"{label}: no eclipse")
            continue
        tt = (t - t_ev + 0.1 * window_s) % e.period - 0.1 * window_s
        m = tt < window_s
        order = np.argsort(tt[m])
        for k, a in enumerate(AXES):
            ax.plot(tt[m][order], y[k][m][order], lw=0.7, label=a)
        ax.set(xlabel=f"time from {label.split()[0]} terminator [s]", ylabel=ylabel, title=f"{label}, {kind}")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    return fig


def spectra_figure(result):
    """Power spectral density per axis of the closed-loop attitude (or the open-loop c.g. rate)
    over the orbit (paper Figs. 10-12)."""
    from scipy.signal import welch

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
    fs = 1.0 / np.median(dt)
    nper = int(min(t.size, 2 ** int(np.ceil(np.log2(400.0 * fs)))))  # >= 400 s segments: 0.0025 Hz bins
    fig, axs = _figure(1, 1, height=3.4)
    ax = axs[0, 0]
    for k, a in enumerate(AXES):
        f, p = welch(y[k] / ARCSEC, fs=fs, nperseg=nper)
        ax.loglog(f[1:], np.maximum(p[1:], 1e-30), lw=0.9, label=a)
    ax.set(xlabel="frequency [Hz]", ylabel=f"PSD [{unit}]", xlim=(0.01, min(fs / 2, 5.0)))
    for f0 in (0.1, 0.12, 0.6):
        ax.axvline(f0, color="0.6", lw=0.6, ls=":")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    return fig


def gradient_figure(result):
    """Boom cross-section temperature gradient over the orbit and after first light, per
    thermal case (paper Figs. 17-20)."""
    ds = _ds(result, "thermal")
    if ds is None or "gradient" not in ds:
        return None
    da = ds["gradient"]
    d = _tdim(da)
    t = _coord(ds, d)
    y = np.asarray(da.transpose(d, ...).values, dtype=float).reshape(t.size, -1)
    other = [x for x in da.dims if x != d]
    labels = [str(v) for v in ds[other[0]].values] if other and other[0] in ds.coords else [""] * y.shape[1]
    t_light = ds.attrs.get("first_light_s", ds.attrs.get("sun_entry_s"))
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


def tip_force_figure(result, window_s: float = 600.0):
    """Solar-array boom-tip loads after sun entry (paper Fig. 21)."""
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
    fig, axs = _figure(1, 1, height=3.6)
    ax = axs[0, 0]
    for i in top:
        ax.plot(tt[m][order], (y[m, i] - y[m, i][order][0])[order], lw=0.8, label=names[i])
    ax.set(xlabel="time from sun entry [s]", ylabel="load change since sun entry [N]")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)
    return fig


def cg_response_figure(result):
    """Open-loop c.g. rates of the coupled system after sun entry: quarter-sine and
    physics-derived tip forces (paper Fig. 22; the beating of the two wings)."""
    ds = _ds(result, "loads")
    names = [v for v in ("transition_rate", "transition_thermal_rate") if ds is not None and v in ds]
    if not names:
        return None
    fig, axs = _figure(len(names), 1, height=2.8)
    for ax, v in zip(axs[:, 0], names):
        da = ds[v]
        d = _tdim(da)
        t = _coord(ds, d)
        y = np.asarray(da.transpose(d, ...).values, dtype=float)
        for k, a in enumerate(AXES[: y.shape[1]]):
            ax.plot(t, y[:, k] / ARCSEC, lw=0.8, label=a)
        ax.set(xlabel="time from sun entry [s]", ylabel="c.g. rate [arcsec/s]", title=da.attrs.get("long_name", v))
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    return fig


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


def frequency_response_figure(result):
    """Frequency responses: the control stage's loop responses when it ran, else the open-loop
    rotation of the coupled structure per unit torque (paper Figs. 24-25)."""
    ds = _ds(result, "control")
    fdims = [d for d in ds.dims if "freq" in d.lower()] if ds is not None else []
    names = []
    if fdims:
        fd = fdims[0]
        names = [v for v in ds.data_vars if ds[v].dims and ds[v].dims[0] == fd and ds[v].dtype.kind == "f"]
    fig, axs = _figure(1, 1, height=3.6)
    ax = axs[0, 0]
    if names:
        f = _coord(ds, fd)
        for v in names[:10]:
            y = np.asarray(ds[v].values, dtype=float).reshape(f.size, -1)
            other = ds[v].dims[1] if ds[v].ndim == 2 else None
            labels = [str(x) for x in ds[other].values] if other in ds.coords else None
            for j in range(y.shape[1]):
                ax.semilogx(f, y[:, j], lw=0.9, label=f"{v} {labels[j]}" if labels else v)
        ax.set(xlabel=f"frequency [{ds[fd].attrs.get('units', 'Hz')}]", ylabel=ds[names[0]].attrs.get("units", ""))
    else:
        model = getattr(getattr(result, "structure", None), "model", None)
        if model is None:
            return None
        f = np.logspace(-2, 0.5, 1500)
        H = _modal_frf(model, f)
        for k, a in enumerate(AXES):
            ax.loglog(f, np.abs(H[k]) * (2 * np.pi * f) ** 2, lw=0.9, label=f"{a}: |θ/τ|·ω²")
        ax.set(xlabel="frequency [Hz]", ylabel="|rotation / torque| · ω² [1/(kg·m²)]",
               title="open-loop coupled structure (no control stage)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return fig


def jitter_figure(result, comparisons=None):
    """Windowed line-of-sight jitter over the orbit against the requirement, for the flown
    controller and the scenario's other controllers on the same loads (paper Figs. 26-27:
    jitter before and after the control-system changes)."""
    runs = [(f"{result.scenario.name} ({getattr(result.scenario.control, 'active', 'active')}, flown)", result)]
    runs += [(f"controller {name}", r) for name, r in (comparisons or {}).items()]
    runs = [(label, r) for label, r in runs if _ds(r, "pointing") is not None and "los_window_rms" in _ds(r, "pointing")]
    if not runs:
        return None
    fig, axs = _figure(1, 1, height=3.4)
    ax = axs[0, 0]
    for label, r in runs:
        ds = _ds(r, "pointing")
        da = ds["los_window_rms"]
        t = _coord(ds, _tdim(da))
        frac = (getattr(r.pointing, "summary", {}) or {}).get("fraction_within_requirement")
        extra = f", {100 * frac:.0f} % within" if isinstance(frac, float) else ""
        step = max(1, t.size // 20000)  # plotting resolution only
        ax.semilogy(t[::step], np.maximum(np.asarray(da.values, dtype=float)[::step] / ARCSEC, 1e-6), lw=0.8,
                    label=label + extra)
    req = (getattr(result.pointing, "summary", {}) or {}).get("requirement_arcsec")
    if req:
        ax.axhline(req, color="k", ls="--", lw=1, label=f"requirement {req:g} arcsec")
    ax.set(xlabel="time from orbital noon [s]", ylabel="windowed LOS rms [arcsec]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return fig


#: (name, title, function) of every figure, in report order.
FIGURES: tuple[tuple[str, str, Callable], ...] = (
    ("illumination", "Illumination at the terminators", illumination_figure),
    ("disturbance", "Day and night disturbance profiles", disturbance_figure),
    ("spectra", "Spectra of the closed-loop attitude", spectra_figure),
    ("gradients", "Boom temperature gradients", gradient_figure),
    ("tip_forces", "Solar-array tip forces", tip_force_figure),
    ("cg_response", "c.g. response of the coupled system", cg_response_figure),
    ("frequency_responses", "Controller frequency responses", frequency_response_figure),
    ("jitter", "Jitter against the requirement", jitter_figure),
)


def render_figures(result, dpi: int = 90, comparisons=None) -> dict[str, tuple[str, str, bytes]]:
    """Render every figure the run supports: name -> (title, caption, PNG bytes).

    A figure whose data is absent is left out (its name is not in the result). `comparisons`
    (controller name -> ChainResult of the same loads with that controller, `jitterlab.chain.rerun`)
    adds curves to the jitter figure.
    """
    out = {}
    for name, title, fn in FIGURES:
        fig = fn(result, comparisons) if fn is jitter_figure else fn(result)
        if fig is not None:
            out[name] = (title, (fn.__doc__ or "").strip().splitlines()[0], figure_png(fig, dpi=dpi))
    return out
