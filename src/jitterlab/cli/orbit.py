"""``jitterlab orbit``: circular-orbit period, umbra, penumbra and sunlit fraction."""

from __future__ import annotations

import math

import typer

from jitterlab.cli._common import emit_json, print_table
from jitterlab.errors import InputError


def check_altitude_km(altitude_km: float, option: str = "--altitude-km") -> None:
    """Refuse an altitude outside the scenario's own range for ``[orbit] altitude``.

    The bound is the one `jitterlab.orbit.OrbitConfig` declares (one definition).
    """
    import dataclasses

    from jitterlab.orbit import OrbitConfig

    hi_km = next(f for f in dataclasses.fields(OrbitConfig) if f.name == "altitude").metadata["le"] / 1e3
    if not (math.isfinite(altitude_km) and 0 < altitude_km <= hi_km):
        raise InputError(f"{option}: expected an altitude in km, > 0 and <= {hi_km:g}, got {altitude_km:g}")


def register(app: typer.Typer) -> None:
    @app.command("orbit")
    def orbit_cmd(
        altitude_km: float = typer.Option(..., "--altitude-km", help="Circular-orbit altitude [km], > 0."),
        beta_deg: float = typer.Option(..., "--beta-deg", help="Beta angle [deg], -90..90."),
        atmosphere_km: float = typer.Option(0.0, "--atmosphere-km",
                                            help="Height added to the Earth radius for the shadow [km] (0: geometric)."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
    ):
        """Period, umbra (eclipse_s), one penumbra crossing (penumbra_s) and sunlit fraction."""
        from jitterlab.orbit import OrbitConfig, orbit_geometry, orbit_summary

        check_altitude_km(altitude_km)
        if not (math.isfinite(beta_deg) and abs(beta_deg) <= 90.0):
            raise InputError(f"--beta-deg: expected a beta angle between -90 and 90 deg, got {beta_deg:g}")
        if not (math.isfinite(atmosphere_km) and 0.0 <= atmosphere_km <= 200.0):
            raise InputError(f"--atmosphere-km: expected 0..200 km, got {atmosphere_km:g}")
        if altitude_km <= atmosphere_km:
            raise InputError(f"--altitude-km: must exceed --atmosphere-km ({atmosphere_km:g} km)")
        cfg = OrbitConfig(altitude=altitude_km * 1e3, beta=math.radians(beta_deg),
                          atmosphere_height=atmosphere_km * 1e3)
        summary = orbit_summary(orbit_geometry(cfg))
        if json_out:
            emit_json(summary)
            return
        print_table(
            f"Circular orbit, {altitude_km:g} km, beta {beta_deg:g} deg",
            [
                ("period", f"{summary['period_s']:.1f} s ({summary['period_s'] / 60:.2f} min)"),
                ("umbra (eclipse)", f"{summary['eclipse_s']:.1f} s ({summary['eclipse_s'] / 60:.2f} min)"),
                ("penumbra, one crossing", f"{summary['penumbra_s']:.2f} s"),
                ("sunlit fraction", f"{summary['sunlit_fraction']:.4f}"),
                ("eclipse limit |beta|", f"{summary['beta_eclipse_limit_deg']:.2f} deg"),
            ],
        )
