"""``jitterlab reduce``: Craig–Bampton reduction of the user's own mass and stiffness matrices."""

from __future__ import annotations

from pathlib import Path

import typer

from jitterlab.cli._common import OUT_HELP, emit_json, output_dir, print_table
from jitterlab.errors import InputError


def register(app: typer.Typer) -> None:
    @app.command("reduce")
    def reduce_cmd(
        mass: Path = typer.Option(..., "--mass", help="Mass matrix M (.mtx, .npy, .npz; .op4 with the nastran extra)."),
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

        if modes < 0:
            raise InputError(f"--modes: expected an integer >= 0, got {modes}")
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
            with atomic_path(out) as tmp:
                with open(tmp, "wb") as fh:
                    np.savez(fh, K=cb.K, M=cb.M, boundary=cb.boundary,
                             fixed_interface_frequencies_hz=cb.fixed_interface_frequencies_hz, frequencies_hz=f_free)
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
