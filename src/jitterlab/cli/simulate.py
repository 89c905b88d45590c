"""``jitterlab simulate-telemetry``: gyro telemetry of a simulated orbit, in the telemetry schema."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import OUT_HELP, emit_json, output_dir, parse_set, progress, stderr_console


def register(app: typer.Typer) -> None:
    @app.command("simulate-telemetry")
    def simulate_cmd(
        scenario: str = typer.Argument("hst-1990", help="Built-in scenario name or path to a TOML file."),
        set_: list[str] = typer.Option([], "--set", help="PATH=VALUE: set a scenario key (dotted, as in "
                                       "'scenarios --show --json'; units as in TOML). Repeatable."),
        out: Path = typer.Option(..., "--out", help=OUT_HELP + " Gets telemetry.<format> (and "
                                 "telemetry.axes.csv with --gyros). A path ending in .csv, .parquet, .h5 or .nc "
                                 "names the telemetry file itself, as before."),
        fmt: str = typer.Option("parquet", "--format", help="Telemetry file type in --out DIR: csv, parquet, h5, nc."),
        duration_s: float = typer.Option(None, "--duration-s", help="Record length [s] (default: the whole simulation). Shorter than an orbit, only that much is flown: the record is the whole orbit's first part, sample for sample."),
        rate_hz: float = typer.Option(10.0, "--rate-hz", help="Sample rate [Hz], at most the control rate."),
        seed: int = typer.Option(0, "--seed", help="Seed of the sensor noise."),
        gyros: bool = typer.Option(False, "--gyros", help="Write six skewed gyro channels g1..g6 and an axes file "
                                   "(<out>.axes.csv) instead of body rates v1..v3."),
        arw_deg_rt_h: float = typer.Option(1e-5, "--arw-deg-rt-h",
                                           help="Gyro angle random walk [deg/sqrt(h)] (EST default); 0: noise-free."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
        no_cache: bool = typer.Option(False, "--no-cache", help="Recompute every stage: neither read nor "
                                      "write the stage cache (as for `run`)."),
    ):
        """Simulate an orbit with the whole chain and write its gyro telemetry.

        The stages come from the stage cache when a run of the same inputs stored them (`run`,
        an earlier `simulate-telemetry`), so that a record then costs in proportion to its length.
        """
        from jitterlab.chain import STAGES, run_chain
        from jitterlab.config import load_scenario
        from jitterlab.errors import InputError
        from jitterlab.simulate import WRITERS, TelemetryNoise, telemetry_from_chain, write_telemetry

        if f".{fmt.lower()}" not in WRITERS:
            raise InputError(f"--format: expected one of {', '.join(s.lstrip('.') for s in sorted(WRITERS))}, "
                             f"got {fmt!r}")
        if out.suffix.lower() in WRITERS:
            target = out  # a telemetry file name (the form before --out DIR)
        elif out.suffix and not out.is_dir():
            raise InputError(f"--out: unknown telemetry file type {out.suffix!r}; expected a directory or a file "
                             f"ending in one of {', '.join(sorted(WRITERS))}")
        else:
            output_dir(out)
            target = out / f"telemetry.{fmt.lower()}"
        import math

        if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
            raise InputError(f"--duration-s: expected a positive, finite duration, got {duration_s:g}")
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise InputError(f"--rate-hz: expected a positive, finite rate, got {rate_hz:g}")
        if seed < 0:
            raise InputError(f"--seed: expected a non-negative integer, got {seed}")
        noise = TelemetryNoise(arw_deg_rt_h) if arw_deg_rt_h != 0 else None
        overrides = parse_set(set_)
        sc = load_scenario(scenario, overrides or None)
        if (duration_s is not None and sc.control is not None and sc.control.simulation_duration == 0
                and sc.orbit is not None):
            # a record shorter than the orbit: fly only that much (the same samples as the whole
            # orbit's first part, `jitterlab.control.stage.noise_steps`), so the cost goes with it
            from jitterlab.orbit import scenario_orbit_geometry

            if duration_s < scenario_orbit_geometry(sc).period:
                sc = load_scenario(scenario, {**overrides, "control.simulation_duration": float(duration_s)})
        if sc.control is not None and rate_hz > sc.control.sample_rate_hz * (1 + 1e-9):
            # checked again on the simulation's own rate; refused here before the chain runs
            raise InputError(f"--rate-hz: expected at most the control rate {sc.control.sample_rate_hz:g} Hz, "
                             f"got {rate_hz:g}")
        cache = None
        if not no_cache:
            from jitterlab.cache import StageCache

            cache = StageCache()
        with progress(f"simulate {sc.name}", total=len(STAGES)) as advance:
            result = run_chain(sc, on_stage=lambda name: advance(1, description=f"stage: {name}"),
                               until="control", cache=cache)
        frame, axes = telemetry_from_chain(result, duration_s=duration_s, rate_hz=rate_hz, seed=seed,
                                           gyros=gyros, noise=noise)
        written = write_telemetry(frame, target, axes=axes)
        doc = {"scenario": sc.name, "files": [str(p) for p in written], "n_samples": len(frame),
               "sample_rate_hz": rate_hz, "duration_s": float(frame["t"].iloc[-1]),
               "columns": list(frame.columns), "t0_from_noon_s": frame.attrs.get("t0_from_noon_s"),
               "gyro_noise_arw_deg_rt_h": arw_deg_rt_h}
        if json_out:
            emit_json(doc)
        else:
            stderr_console.print(f"wrote {', '.join(doc['files'])}: {doc['n_samples']} samples at {rate_hz:g} Hz")
