"""Figures of the structure stage: the array mode shapes (paper Fig. 14).

Offers
------
plot_mode_shapes(csys, path, n=6)   first `n` flexible coupled modes, both wings, undeformed grey
"""

from __future__ import annotations

import numpy as np

from jitterlab.io import atomic_path, literal_text

__all__ = ["plot_mode_shapes"]


def plot_mode_shapes(csys, path, n: int = 6) -> None:
    """Draw the first `n` flexible modes of a `CoupledArraySystem` (3-D wire frames) to `path` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    flex = [j for j, k in enumerate(csys.keep) if k >= 6][:n]
    cols = min(3, max(1, len(flex)))
    rows = max(1, int(np.ceil(len(flex) / cols)))
    fig = plt.figure(figsize=(5 * cols, 4 * rows))
    for p, j in enumerate(flex):
        ax = fig.add_subplot(rows, cols, p + 1, projection="3d")
        amp = []
        shapes = []
        for k, wing in enumerate(csys.wings):
            u = csys.physical_shapes(k, [csys.keep[j]])[:, 0].reshape(-1, 6)[:, :3]
            shapes.append(u)
            amp.append(np.abs(u).max())
        s = 1.0 / max(max(amp), 1e-30)
        for k, wing in enumerate(csys.wings):
            xyz = wing.fe.xyz
            ax.scatter(xyz[:, 0], xyz[:, 1], xyz[:, 2], s=1, c="0.7")
            d = xyz + s * shapes[k]
            ax.scatter(d[:, 0], d[:, 1], d[:, 2], s=2, c="C0" if k == 0 else "C3")
        m = csys.model
        ax.set_title(f"{m.labels[j]}\n{m.frequencies_hz[j]:.3f} Hz", fontsize=9)
        ax.set_xlabel("V1 [m]")
        ax.set_ylabel("V2 [m]")
        ax.set_zlabel("V3 [m]")
    fig.suptitle("Coupled solar-array modes (cf. paper Fig. 14); shapes scaled to 1 m")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        literal_text(fig).savefig(tmp, dpi=90, format="png")
    plt.close(fig)
