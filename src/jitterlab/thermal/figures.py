"""Figures of the thermal stage in the manner of the paper's Figs. 17-20 and 27.

Offers
------
write_figures(result, directory, unshielded=None)   PNGs: fig17_temperatures, fig18_gradient_orbit,
    fig19_gradient_sun_entry, fig20_gradient_rate, and fig27_shield (when a shielded and an
    unshielded result are both given). Returns the paths written.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from jitterlab.io import literal_text

__all__ = ["write_figures"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def write_figures(result, directory, unshielded=None) -> list[Path]:
    """Write the thermal figures of a `ThermalResult` into `directory` (created if needed).

    Parameters
    ----------
    result : jitterlab.thermal.ThermalResult
    directory : path
    unshielded : ThermalResult, optional
        The same scenario without the shield, for the Fig. 27 comparison.
    """
    plt = _plt()
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    ds = result.dataset
    t = ds["time"].values
    t_entry = float(ds.attrs["first_light_s"])
    boom = ds["sleeve"].values != "shield"
    paths = []

    def save(fig, name):
        p = d / f"{name}.png"
        fig.tight_layout()
        literal_text(fig).savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

    fig, ax = plt.subplots(figsize=(7, 4))
    for c in ds["case"].values:
        T = ds["temperature"].sel(case=c).values[:, boom]
        ax.plot(t / 60, T.max(axis=1) - 273.15, label=f"{c}: hottest")
        ax.plot(t / 60, T.min(axis=1) - 273.15, "--", label=f"{c}: coolest")
    ax.set(xlabel="time from orbital noon [min]", ylabel="temperature [°C]",
           title="Boom temperatures over the orbit (cf. paper Fig. 17)")
    ax.legend(fontsize=8)
    save(fig, "fig17_temperatures")

    fig, ax = plt.subplots(figsize=(7, 4))
    for c in ds["case"].values:
        ax.plot(t / 60, ds["gradient"].sel(case=c).values, label=c)
    ax.set(xlabel="time from orbital noon [min]", ylabel="gradient [K]",
           title="Boom temperature gradient over the orbit (cf. Fig. 18)")
    ax.legend(fontsize=8)
    save(fig, "fig18_gradient_orbit")

    sel = (t >= t_entry - 20) & (t <= t_entry + 300)
    fig, ax = plt.subplots(figsize=(7, 4))
    for c in ds["case"].values:
        ax.plot(t[sel] - t_entry, ds["gradient"].sel(case=c).values[sel], label=c)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.axvline(float(ds.attrs["sun_entry_s"]) - t_entry, color="0.6", lw=0.8, ls=":")
    ax.set(xlabel="time after first light [s]", ylabel="gradient [K]",
           title="Gradient at the eclipse-sunlight transition (cf. Fig. 19)")
    ax.legend(fontsize=8)
    save(fig, "fig19_gradient_sun_entry")

    fig, ax = plt.subplots(figsize=(7, 4))
    for c in ds["case"].values:
        g = ds["gradient"].sel(case=c).values
        ax.plot(t[sel] - t_entry, np.gradient(g, t)[sel], label=c)
    ax.set(xlabel="time after first light [s]", ylabel="dG/dt [K/s]",
           title="Rate of change of the gradient (cf. Fig. 20)")
    ax.legend(fontsize=8)
    save(fig, "fig20_gradient_rate")

    if unshielded is not None:
        wc = ds.attrs["worst_case"]
        u = unshielded.dataset
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(t[sel] - t_entry, u["gradient"].sel(case=wc).values[sel], label="without shield")
        ax.plot(t[sel] - t_entry, ds["gradient"].sel(case=wc).values[sel], label="with shield")
        ax.set(xlabel="time after first light [s]", ylabel="gradient [K]",
               title=f"Shield reduces the boom gradient ({wc}; cf. Fig. 27)")
        ax.legend(fontsize=8)
        save(fig, "fig27_shield")
    return paths
