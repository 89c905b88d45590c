"""``jitterlab reduce``: Craig–Bampton reduction of the user's own mass and stiffness matrices."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import OUT_HELP, emit_json, output_dir, print_table
from jitterlab.errors import InputError


#: Most entries of the dense reduction bases (constraint modes + kept normal modes), float64.
MAX_DENSE_ENTRIES = 1 << 28


def register(app: typer.Typer) -> None:
    @app.command("reduce")
    def reduce_cmd(
        mass: Path = typer.Option(..., "--mass", help="Mass matrix M (.mtx, .npy, .npz or Nastran .op4, text or binary)."),
        stiffness: Path = typer.Option(..., "--stiffness", help="Stiffness matrix K, same size and formats as M."),
        boundary: Path = typer.Option(..., "--boundary", help="Text file of zero-based boundary DOF indices."),
        modes: int = typer.Option(..., "--modes", help="Fixed-interface normal modes to keep (0: Guyan)."),
        out: Path | None = typer.Option(None, "--out", help=OUT_HELP + " Gets reduced.npz (K, M, boundary, "
                                        "fixed_interface_frequencies_hz, frequencies_hz). A path ending in .npz "
                                        "names that file itself, as before."),
        json_out: bool = typer.Option(False, "--json", help="Print one JSON document on stdout."),
    ):
        """Craig-Bampton reduction; reports fixed-interface and reduced free-interface frequencies."""
        import numpy as np

        from jitterlab.io import atomic_path
        from jitterlab.structure.craig_bampton import craig_bampton, validate_matrices
        from jitterlab.structure.matrices_io import read_boundary, read_matrix

        if not 0 <= modes <= 100_000:
            raise InputError(f"--modes: expected an integer 0..100000, got {modes}")
        if out is not None and out.suffix.lower() != ".npz":
            if out.suffix and not out.is_dir():
                raise InputError(f"--out: expected an output directory or a .npz file name, got {out}")
            out = output_dir(out) / "reduced.npz"
        M = read_matrix(mass, "--mass")
        K = read_matrix(stiffness, "--stiffness")
        b = read_boundary(boundary)
        K, M, b = validate_matrices(K, M, b, names=("--stiffness", "--mass", "--boundary"))
        if modes > K.shape[0] - len(b):
            raise InputError(f"--modes: expected at most {K.shape[0] - len(b)} (the number of interior DOFs), got {modes}")
        # the constraint modes and the kept normal modes are dense: n_interior x (boundary + modes)
        dense = (K.shape[0] - len(b)) * (len(b) + modes)
        if dense > MAX_DENSE_ENTRIES:
            raise InputError(f"--boundary/--modes: {len(b)} boundary DOFs + {modes} modes on {K.shape[0] - len(b)} "
                             f"interior DOFs need {dense:,} dense entries; at most {MAX_DENSE_ENTRIES:,} (2 GiB)")
        cb = craig_bampton(K, M, b, modes, check=False)
        f_free = cb.free_frequencies_hz()
        summary = {
            "n_dof": int(cb.n_dof),
            "n_boundary": int(cb.n_boundary),
            "n_modes": int(cb.n_modes),
            "fixed_interface_frequencies_hz": cb.fixed_interface_frequencies_hz.tolist(),
            "frequencies_hz": f_free.tolist(),
            "orthogonality_error": cb.orthogonality_error,
        }
        if out is not None:
            try:
                with atomic_path(out, clean_stale=True) as tmp:
                    with open(tmp, "wb") as fh:
                        np.savez(fh, K=cb.K, M=cb.M, boundary=cb.boundary,
                                 fixed_interface_frequencies_hz=cb.fixed_interface_frequencies_hz,
                                 frequencies_hz=f_free)
            except OSError as exc:
                raise InputError(f"--out: cannot write {out} ({exc.strerror or exc})") from None
            summary["out"] = str(out)
        if json_out:
            emit_json(summary)
            return
        print_table(f"Craig-Bampton reduction ({cb.n_dof} DOF -> {cb.n_boundary} + {cb.n_modes})", [
            ("boundary DOFs", str(cb.n_boundary)),
            ("fixed-interface modes", str(cb.n_modes)),
            ("lowest fixed-interface [Hz]", ", ".join(f"{f:.4g}" for f in cb.fixed_interface_frequencies_hz[:6]) or "-"),
            ("lowest free-interface [Hz]", ", ".join(f"{f:.4g}" for f in f_free[:8])),
        ])
