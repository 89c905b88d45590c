"""Illumination of a boom over one orbit: visible solar fraction and fluxes on a few facets.

Run:  .venv/bin/python examples/orbit_illumination.py [--beta-deg 20]
"""

import argparse
import math

import numpy as np

from jitterlab.config import load_scenario
from jitterlab.orbit import orbit_geometry, time_grid, view_factor_cylinder_sphere


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--beta-deg", type=float, default=0.0)
    args = ap.parse_args()
    sc = load_scenario("hst-1990", overrides={"orbit.beta": f"{args.beta_deg} deg"})
    g = orbit_geometry(sc.orbit)
    e = g.eclipse
    print(f"period {e.period:.1f} s, umbra {e.umbra:.1f} s, penumbra {e.penumbra:.2f} s per crossing")
    t = time_grid(g, e.umbra_end - 20, e.penumbra_end + 60, dt=5.0, dt_fine=0.5)
    # four facets of a boom whose axis is along V1: toward the Sun (+V3), sideways, away
    normals = np.array([[0, 0, 1], [0, 1, 0], [0, 0, -1], [0, -1, 0]], dtype=float)
    direct, albedo, ir = g.plate_fluxes(normals, t)
    for k in range(0, len(t), max(1, len(t) // 12)):
        print(f"t={t[k]:8.1f} s  f={g.visible_fraction(t[k]).item():.3f}  "
              f"direct(+V3)={direct[0, k]:7.1f}  albedo(-V3)={albedo[2, k]:6.1f}  IR(-V3)={ir[2, k]:6.1f} W/m^2")
    print(f"cylinder (axis horizontal) to Earth view factor: {view_factor_cylinder_sphere(math.pi / 2, g.rho):.4f}")


if __name__ == "__main__":
    main()
