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
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _ds(result, stage):
    import xarray as xr

    ds = getattr(getattr(result, stage, None), "dataset", None)
    return ds if isinstance(ds, xr.Dataset) else None


def _time(ds, var):
    dim = ds[var].dims[0]
    return np.asarray(ds[dim].values, dtype=float) if dim in ds.coords else np.arange(ds.sizes[dim], dtype=float)


def _closed_loop(result):
    """Closed-loop attitude (3, n) [rad] and time (n,) from the control stage, or None."""
    ds = _ds(result, "control")
    if ds is None or not all(f"attitude_{a}" in ds for a in AXES):
        return None
    t = _time(ds, "attitude_V1")
    att = np.vstack([np.asarray(ds[f"attitude_{a}"].values, dtype=float).reshape(t.size, -1)[:, 0] for a in AXES])
    return t, att


def illumination_figure(result):
    """Visible fraction of the solar disk around the eclipse (orbit stage)."""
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
    """Closed-loop attitude about V1..V3 after orbital sunrise and sunset (paper Figs. 6-9)."""
    cl = _closed_loop(result)
    if cl is None or getattr(result, "orbit", None) is None:
        return None
    t, att = cl
    e = result.orbit.geometry.eclipse
    events = [(e.umbra_end, "night-to-day (sunrise)"), (e.penumbra_start, "day-to-night (sunset)")]
    fig, axs = _figure(2, 1, height=3.0)
    T = e.period
    for ax, (t_ev, label) in zip(axs[:, 0], events):
        if not np.isfinite(t_ev):
            ax.set_title(f"{label}: no eclipse")
            continue
        tt = (t - t_ev + 0.25 * window_s) % T - 0.25 * window_s
        m = tt < window_s
        order = np.argsort(tt[m])
        for k, a in enumerate(AXES):
            ax.plot(tt[m][order], (att[k] - np.mean(att[k]))[m][order] / ARCSEC, lw=0.8, label=a)
        ax.set(xlabel=f"time from {label.split()[0]} terminator [s]", ylabel="attitude [arcsec]", title=label)
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    return fig


def spectra_figure(result):
    """Power spectral density of the closed-loop attitude per axis (paper Figs. 10-12)."""
    from scipy.signal import welch

    cl = _closed_loop(result)
    if cl is None:
        return None
    t, att = cl
    dt = np.diff(t)
    if t.size < 64 or np.ptp(dt) > 1e-6 * np.median(dt):
        return None
    fs = 1.0 / np.median(dt)
    nper = int(min(t.size, 2 ** int(np.log2(max(64, 200.0 * fs)))))  # ~200 s segments: 0.005 Hz bins
    fig, axs = _figure(1, 1, height=3.4)
    ax = axs[0, 0]
    for k, a in enumerate(AXES):
        f, p = welch(att[k] / ARCSEC, fs=fs, nperseg=nper)
        ax.loglog(f[1:], p[1:], lw=0.9, label=a)
    ax.set(xlabel="frequency [Hz]", ylabel="PSD [arcsec²/Hz]", xlim=(0.01, min(fs / 2, 5.0)))
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    return fig


def _plot_matching(result, stage, pred, ylabel, scale=1.0, title=""):
    ds = _ds(result, stage)
    if ds is None:
        return None
    names = [v for v in ds.data_vars if pred(v) and ds[v].ndim >= 1 and ds[v].dtype.kind == "f"]
    if not names:
        return None
    fig, axs = _figure(1, 1, height=3.4)
    ax = axs[0, 0]
    for v in names[:8]:
        t = _time(ds, v)
        y = np.asarray(ds[v].values, dtype=float).reshape(t.size, -1)
        label = ds[v].attrs.get("long_name", v)
        for j in range(min(y.shape[1], 4)):
            ax.plot(t, y[:, j] * scale, lw=0.9, label=label if y.shape[1] == 1 else f"{label} [{j}]")
    dim = ds[names[0]].dims[0]
    ax.set(xlabel=f"{dim} [{ds[dim].attrs.get('units', 's')}]" if dim in ds.coords else dim, ylabel=ylabel,
           title=title)
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    return fig


def gradient_figure(result):
    """Boom temperature gradients over the orbit (paper Figs. 17-20)."""
    return _plot_matching(result, "thermal", lambda v: "gradient" in v.lower(), "temperature gradient [K]")


def tip_force_figure(result):
    """Equivalent solar-array tip forces (paper Fig. 21)."""
    return _plot_matching(result, "loads", lambda v: "force" in v.lower(), "force [N]")


def cg_response_figure(result):
    """Open-loop c.g. rotation of the coupled system (paper Fig. 22, beating)."""
    return _plot_matching(result, "structure", lambda v: "rot_v" in v.lower(), "c.g. rotation [arcsec]",
                          scale=1.0 / ARCSEC)


def frequency_response_figure(result):
    """Controller frequency responses: variables of the control stage along a frequency axis."""
    ds = _ds(result, "control")
    if ds is None:
        return None
    fdims = [d for d in ds.dims if "freq" in d.lower()]
    if not fdims:
        return None
    fd = fdims[0]
    names = [v for v in ds.data_vars if ds[v].dims and ds[v].dims[0] == fd and ds[v].dtype.kind == "f"]
    if not names:
        return None
    f = np.asarray(ds[fd].values, dtype=float)
    fig, axs = _figure(1, 1, height=3.6)
    ax = axs[0, 0]
    for v in names[:10]:
        y = np.asarray(ds[v].values, dtype=float).reshape(f.size, -1)
        labels = [str(x) for x in ds[ds[v].dims[1]].values] if ds[v].ndim == 2 and ds[v].dims[1] in ds.coords else None
        for j in range(y.shape[1]):
            ax.semilogx(f, y[:, j], lw=0.9, label=f"{v} {labels[j]}" if labels else v)
    ax.set(xlabel=f"frequency [{ds[fd].attrs.get('units', 'Hz')}]", ylabel=ds[names[0]].attrs.get("units", ""))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return fig


def jitter_figure(result):
    """Windowed line-of-sight jitter over the orbit against the requirement (paper Figs. 26-27)."""
    ds = _ds(result, "pointing")
    if ds is None or "los_window_rms" not in ds:
        return None
    t = _time(ds, "los_window_rms")
    fig, axs = _figure(1, 1, height=3.2)
    ax = axs[0, 0]
    ax.semilogy(t, np.maximum(ds["los_window_rms"].values / ARCSEC, 1e-6), lw=0.9, label=result.scenario.name)
    req = result.pointing.summary.get("requirement_arcsec")
    if req:
        ax.axhline(req, color="k", ls="--", lw=1, label=f"requirement {req:g} arcsec")
    ax.set(xlabel="time from orbital noon [s]", ylabel="windowed LOS rms [arcsec]")
    ax.legend()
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


def render_figures(result, dpi: int = 90) -> dict[str, tuple[str, str, bytes]]:
    """Render every figure the run supports: name -> (title, caption, PNG bytes).

    A figure whose data is absent is left out (its name is not in the result).
    """
    out = {}
    for name, title, fn in FIGURES:
        fig = fn(result)
        if fig is not None:
            out[name] = (title, (fn.__doc__ or "").strip().splitlines()[0], figure_png(fig, dpi=dpi))
    return out
