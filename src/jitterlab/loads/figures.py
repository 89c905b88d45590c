"""Figure analogues of the loads stage (paper Figs. 12, 21 and 22), written by ``jitterlab loads --out``.

Offers
------
write_figures(result, directory)   PNG files; returns their paths
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from jitterlab.constants import ARCSEC
from jitterlab.io import literal_text

__all__ = ["write_figures"]


def write_figures(result, directory) -> list[Path]:
    """Write ``fig21_tip_forces.png``, ``fig22_transition_rates.png`` (when a structural model
    was available), ``fig12_orbit_rates.png`` and ``slips_orbit.png`` into `directory`.

    Parameters
    ----------
    result : jitterlab.loads.LoadsResult
    directory : path
    """
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from jitterlab.loads.transition import quarter_sine_loads

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    out = []
    ds = result.dataset
    # Fig. 21: tip forces
    fig, ax = plt.subplots(figsize=(7, 4))
    if "transition_time" in ds.coords:
        t = ds["transition_time"].values
    else:
        t = np.arange(0.0, 300.0, 0.5)
    cfg_names, F = _quarter_sine_from(result, t, quarter_sine_loads)
    for name, col in zip(cfg_names, F.T):
        if name.startswith("+V2") and "inboard" in name:
            ax.plot(t, col, label=name)
    ax.set_xlabel("time from sun entry [s]")
    ax.set_ylabel("tip force [N]")
    ax.set_title("Quarter-sine tip forces (paper Fig. 21 analogue)")
    if ax.get_lines():
        ax.legend(fontsize=7)
    fig.tight_layout()
    p = d / "fig21_tip_forces.png"
    literal_text(fig).savefig(p, dpi=110)
    plt.close(fig)
    out.append(p)
    if "transition_rate" in ds:
        fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
        for i, axn in enumerate(("V1", "V2", "V3")):
            axes[i].plot(t, ds["transition_rate"].values[:, i] / ARCSEC, label="quarter-sine tip forces")
            axes[i].plot(t, ds["transition_thermal_rate"].values[:, i] / ARCSEC, label="thermal-stage loads", alpha=0.7)
            axes[i].set_ylabel(f"{axn} rate [arcsec/s]")
        axes[0].legend(fontsize=7)
        axes[-1].set_xlabel("time from sun entry [s]")
        axes[0].set_title("Open-loop c.g. rates (paper Fig. 22 analogue)")
        fig.tight_layout()
        p = d / "fig22_transition_rates.png"
        literal_text(fig).savefig(p, dpi=110)
        plt.close(fig)
        out.append(p)
    if "orbit_rate" in ds:  # the orbit was simulated
        fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
        to = ds["time"].values
        for i, axn in enumerate(("V1", "V2", "V3")):
            axes[i].plot(to / 60.0, ds["orbit_rate"].values[:, i] / ARCSEC, lw=0.5)
            axes[i].set_ylabel(f"{axn} [arcsec/s]")
        for e in result.mechanisms.slip_events:
            axes[0].axvline(e["t_s"] / 60.0, color="r", lw=0.3, alpha=0.4)
        axes[-1].set_xlabel("time from orbital noon [min] (red: slips)")
        axes[0].set_title("Open-loop c.g. rates over the orbit: thermal bending + stick-slip (cf. paper Fig. 12)")
        fig.tight_layout()
        p = d / "fig12_orbit_rates.png"
        literal_text(fig).savefig(p, dpi=110)
        plt.close(fig)
        out.append(p)
    if "mechanism_x" not in ds:
        return out
    fig, ax = plt.subplots(figsize=(9, 4))
    to = ds["time"].values
    for m in ds["mechanism"].values:
        x = ds["mechanism_x"].sel(mechanism=m).values
        if np.ptp(x) > 0:
            ax.plot(to / 60.0, x / np.max(np.abs(x)), label=str(m), lw=0.8)
    ax.set_xlabel("time from orbital noon [min]")
    ax.set_ylabel("position / max")
    ax.set_title(f"Mechanism positions over the orbit ({len(result.mechanisms.slip_events)} slips)")
    if ax.get_lines():
        ax.legend(fontsize=7)
    fig.tight_layout()
    p = d / "slips_orbit.png"
    literal_text(fig).savefig(p, dpi=110)
    plt.close(fig)
    out.append(p)
    return out


def _quarter_sine_from(result, t, quarter_sine_loads):
    cfg = result.config
    from jitterlab.loads.transition import merge_columns

    cfgs = result.configs or {cfg.wing: cfg}
    return merge_columns([quarter_sine_loads(t, c) for c in cfgs.values()])
