"""``jitterlab analyze FILE``: telemetry forensics (spectra, peaks, beats, modes, events, jitter)."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from jitterlab.cli._common import OUT_HELP, emit_json, print_table
from jitterlab.errors import InputError

#: Files larger than this are analysed in streaming mode (bounded memory) unless --no-stream.
STREAM_ABOVE_BYTES = 2 << 30


def register(app: typer.Typer) -> None:
    @app.command("analyze")
    def analyze_cmd(
        file: Path = typer.Argument(..., help="Telemetry file: .csv, .parquet, .h5/.hdf5 or .nc (DESIGN.md schema)."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
        out: Path = typer.Option(None, "--out", help=OUT_HELP + " Gets analysis.json and the figures."),
        rate_unit: str = typer.Option("rad/s", "--rate-unit", help="Unit of v1..v3 / g1..gN (e.g. deg/s, arcsec/s)."),
        gyro_axes: Path = typer.Option(None, "--gyro-axes",
                                       help="Gyro input axes file (one 'V1 V2 V3' unit vector per gyro g1..gN)."),
        window_s: float = typer.Option(60.0, "--window-s", help="Jitter window [s], > 0."),
        requirement_arcsec: float = typer.Option(0.007, "--requirement-arcsec",
                                                 help="LOS jitter requirement, rms over the window [arcsec]."),
        altitude_km: float = typer.Option(None, "--altitude-km",
                                          help="Circular-orbit altitude [km] for terminators when there is no sun column."),
        beta_deg: float = typer.Option(0.0, "--beta-deg", help="Beta angle [deg] (with --altitude-km)."),
        noon_s: float = typer.Option(None, "--noon-s", help="Record time of orbital noon [s] (with --altitude-km)."),
        expected_hz: list[float] = typer.Option(None, "--expected-hz",
                                                help="Model frequency [Hz] to check against Nyquist (repeatable)."),
        stream: bool = typer.Option(None, "--stream/--no-stream",
                                    help="Bounded-memory streaming (Parquet/CSV); default: on for files > 2 GiB."),
        chunk_rows: int = typer.Option(1 << 18, "--chunk-rows", help="Rows per batch in streaming mode."),
    ):
        """Analyse gyro telemetry: spectra, peaks, beats, modes (ERA/SSI), events, jitter."""
        from jitterlab.constants import ARCSEC
        from jitterlab.io import staged_directory, write_json

        if not (math.isfinite(window_s) and window_s > 0):
            raise InputError(f"--window-s: expected a positive window in s, got {window_s:g}")
        if not (math.isfinite(requirement_arcsec) and requirement_arcsec > 0):
            raise InputError(f"--requirement-arcsec: expected a positive angle, got {requirement_arcsec:g}")
        if not 1024 <= chunk_rows <= 1 << 24:
            raise InputError(f"--chunk-rows: expected 1024 to {1 << 24} rows, got {chunk_rows}")
        for f_hz in expected_hz or ():
            if not (math.isfinite(f_hz) and f_hz > 0):
                raise InputError(f"--expected-hz: expected a positive, finite frequency in Hz, got {f_hz:g}")
        if noon_s is not None and not math.isfinite(noon_s):
            raise InputError(f"--noon-s: expected a finite record time in s, got {noon_s:g}")
        if noon_s is not None and altitude_km is None:
            raise InputError("--noon-s: only used with --altitude-km (terminators from the orbit)")
        if not file.is_file():
            raise InputError(f"FILE: no such file {str(file)!r}")
        orbit = None
        if altitude_km is not None:
            from jitterlab.orbit import OrbitConfig

            from jitterlab.cli.orbit import check_altitude_km

            check_altitude_km(altitude_km)
            if not (math.isfinite(beta_deg) and abs(beta_deg) <= 90):
                raise InputError(f"--beta-deg: expected -90..90 deg, got {beta_deg:g}")
            if noon_s is None:
                raise InputError("--noon-s: required with --altitude-km (record time of orbital noon, s)")
            orbit = OrbitConfig(altitude=altitude_km * 1e3, beta=math.radians(beta_deg))
        requirement = requirement_arcsec * ARCSEC
        if stream is None:
            stream = file.stat().st_size > STREAM_ABOVE_BYTES and file.suffix.lower() in (".parquet", ".pq", ".csv")
        if stream:
            if gyro_axes is not None:
                raise InputError("--stream: gyro channels are not supported in streaming mode; convert to v1..v3")
            from jitterlab.telemetry.analyze import stream_summary

            summary = stream_summary(file, rate_unit=rate_unit, batch_rows=chunk_rows, window=window_s,
                                     requirement=requirement)
            an = None
        else:
            from jitterlab.telemetry.analyze import analyze, write_figures
            from jitterlab.telemetry.readers import read_telemetry

            tel = read_telemetry(file, rate_unit=rate_unit, gyro_axes=gyro_axes)
            an = analyze(tel, requirement=requirement, window=window_s, orbit=orbit, t_noon_s=noon_s,
                         expected_hz=tuple(expected_hz or ()))
            summary = an.summary
        if out is not None:
            try:
                with staged_directory(out) as stage:  # all-or-nothing; --out naming a file is a user error
                    if an is not None:
                        write_figures(an, stage / "figures")
                    write_json(stage / "analysis.json", summary)
            except OSError as exc:
                raise InputError(f"--out: cannot write {out} ({exc.strerror or exc})") from None
        if json_out:
            emit_json(summary)
            return
        rows = [("sample rate", f"{summary['sample_rate_hz']:.6g} Hz"),
                ("duration", f"{summary['duration_s']:.1f} s")]
        for ax, d in summary["axes"].items():
            pk = ", ".join(f"{p['frequency_hz']:.4f}" for p in d["peaks"][:4]) or "none"
            rows.append((f"{ax} rms rate / peaks", f"{d['rms_rate_rad_s']:.3g} rad/s / {pk} Hz"))
        for m in summary["modes"]:
            rows.append((f"mode ({m['axis']})", f"{m['frequency_hz']:.5f} Hz, zeta {m['damping_ratio']:.4f}"))
        for b in summary["beats"]:
            rows.append((f"beat ({b['axis']})", f"{b['beat_period_s']:.1f} s"))
        j = summary["jitter"] or {}
        if j.get("fraction_within_requirement") is not None:
            rows.append(("within requirement", f"{100 * j['fraction_within_requirement']:.1f} % of windows"))
        for w in summary["warnings"]:
            rows.append(("warning", w))
        print_table(f"Telemetry analysis: {file.name}", rows)
