"""Benchmarks of the structure stage.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_structure.py [--big] [--transient-only]``
or ``... bench_structure.py --cb-compare [--big] [--repeat 3]`` (the block shift-invert Lanczos
against ARPACK on the same wing model, alternating fresh subprocesses, medians)
or ``... bench_structure.py --cb-before OLD_SRC [--big] [--repeat 3] [--arpack]`` (the block method
of another source tree, e.g. ``git archive`` of an earlier commit's ``src``, against this tree's,
alternating fresh subprocesses, medians, the load average before each run; ``--arpack`` adds one
ARPACK run of this tree as the accuracy reference)
(one BLAS thread keeps the timings stable on a shared, oversubscribed machine).

1. Craig–Bampton of refined HST wing models (~20k and, with --big, ~200k DOF; 50 fixed-interface
   modes): wall time and peak resident memory (each case in a fresh subprocess); against
   SDynPy's dense ``System.reduce_craig_bampton`` on the same matrices where that fits
   (a ~2.4k-DOF model here: SDynPy factors and diagonalises dense n x n matrices).
2. Modal transient, 100 modes over one orbit (5815 s) at 40 Hz: jitterlab's exact FOH
   recursion against ``scipy.signal.lsim`` on the same 200-state block-diagonal state-space
   system (lsim also uses the exact first-order hold, so both should agree to round-off).
"""

from __future__ import annotations

import dataclasses
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np


def wing_model(boom_elements, n_strips):
    from jitterlab.config import load_scenario
    from jitterlab.spacecraft import appendage_frame
    from jitterlab.structure.config import StructureConfig
    from jitterlab.structure.wing import build_wing

    sc = load_scenario("hst-1990", {"spacecraft.appendages.+V2.blanket.n_strips": n_strips})
    wing = sc.spacecraft.appendages["+V2"]
    cfg = dataclasses.replace(StructureConfig(), boom_elements=boom_elements)
    w = build_wing(wing, appendage_frame("+V2", wing, (0.0, 0.0, 1.0)), cfg)
    from jitterlab.structure.fe import COMPONENTS

    b = [w.fe.dof_index(w.attach_node, c) for c in COMPONENTS]
    return w.fe, b


def cb_case(boom_elements, n_strips, n_modes=50, eigensolver="block", save=None):
    from jitterlab.structure.craig_bampton import craig_bampton

    t0 = time.perf_counter()
    fe, b = wing_model(boom_elements, n_strips)
    t1 = time.perf_counter()
    cb = craig_bampton(fe.K, fe.M, b, n_modes, check=False, eigensolver=eigensolver)  # block / arpack explicitly
    t2 = time.perf_counter()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    if save:
        np.save(save, cb.fixed_interface_frequencies_hz)
    return {"n_dof": fe.n_dof, "build_s": t1 - t0, "cb_s": t2 - t1, "peak_rss_MiB": rss,
            "f1_hz": float(cb.fixed_interface_frequencies_hz[0]), "ortho": cb.orthogonality_error}


def cb_compare(boom_elements, n_strips, repeat):
    """Block Lanczos against ARPACK on the same model, alternating fresh subprocesses; medians."""
    import statistics
    import tempfile

    times = {"block": [], "arpack": []}
    rss = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeat):
            for s in ("block", "arpack"):
                r = _sub("cb_case", boom_elements, n_strips, 50, s, f"{tmp}/{s}.npy")
                times[s].append(r["cb_s"])
                rss[s] = r["peak_rss_MiB"]
                n_dof = r["n_dof"]
        fb, fa = np.load(f"{tmp}/block.npy"), np.load(f"{tmp}/arpack.npy")
    mb, ma = statistics.median(times["block"]), statistics.median(times["arpack"])
    print(f"CB {n_dof} DOF, 50 modes, median of {repeat}: block Lanczos {mb:.1f} s "
          f"({', '.join(f'{t:.1f}' for t in times['block'])}; peak RSS {rss['block']:.0f} MiB), ARPACK {ma:.1f} s "
          f"({', '.join(f'{t:.1f}' for t in times['arpack'])}; {rss['arpack']:.0f} MiB), ratio {ma / mb:.2f}x; "
          f"max rel diff of the 50 fixed-interface frequencies {np.max(np.abs(fb - fa) / fa):.1e}")


def cb_before_after(boom_elements, n_strips, repeat, before_src, arpack):
    """This tree's block Lanczos against another tree's (`before_src`), alternating fresh
    subprocesses (one BLAS thread each), medians; optionally one ARPACK run as the reference."""
    import statistics
    import tempfile

    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "src")
    trees = {"before": os.path.abspath(before_src), "after": os.path.abspath(here)}
    times = {"before": [], "after": []}
    rss, loads = {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeat):
            for name in ("before", "after"):
                loads.append(os.getloadavg()[0])
                r = _sub("cb_case", boom_elements, n_strips, 50, "block", f"{tmp}/{name}.npy",
                         pythonpath=trees[name])
                times[name].append(r["cb_s"])
                rss[name] = r["peak_rss_MiB"]
                n_dof = r["n_dof"]
                print(f"  {name}: reduce {r['cb_s']:.2f} s, peak RSS {r['peak_rss_MiB']:.0f} MiB "
                      f"(load {loads[-1]:.2f})", file=sys.stderr, flush=True)
        f = {name: np.load(f"{tmp}/{name}.npy") for name in times}
        if arpack:
            loads.append(os.getloadavg()[0])
            r = _sub("cb_case", boom_elements, n_strips, 50, "arpack", f"{tmp}/arpack.npy",
                     pythonpath=trees["after"])
            f["arpack"] = np.load(f"{tmp}/arpack.npy")
            print(f"  arpack: reduce {r['cb_s']:.2f} s, peak RSS {r['peak_rss_MiB']:.0f} MiB "
                  f"(load {loads[-1]:.2f})", file=sys.stderr, flush=True)
    mb, ma = statistics.median(times["before"]), statistics.median(times["after"])
    print(f"CB {n_dof} DOF, 50 modes, block Lanczos, median of {repeat}: before {mb:.1f} s "
          f"({', '.join(f'{t:.1f}' for t in times['before'])}; peak RSS {rss['before']:.0f} MiB), after {ma:.1f} s "
          f"({', '.join(f'{t:.1f}' for t in times['after'])}; {rss['after']:.0f} MiB), ratio {mb / ma:.2f}x; "
          f"load average (1 min) {min(loads):.2f}-{max(loads):.2f}")
    rel = lambda a, b: float(np.max(np.abs(a - b) / b))  # noqa: E731
    line = f"max rel diff of the 50 fixed-interface frequencies: after vs before {rel(f['after'], f['before']):.1e}"
    if arpack:
        line += (f", after vs ARPACK {rel(f['after'], f['arpack']):.1e}, before vs ARPACK "
                 f"{rel(f['before'], f['arpack']):.1e} (ARPACK {r['cb_s']:.1f} s)")
    print(line)


def sdynpy_case(boom_elements, n_strips, n_modes=50):
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    import sdynpy as sdpy

    from jitterlab.structure.craig_bampton import craig_bampton

    fe, b = wing_model(boom_elements, n_strips)
    K, M = fe.K.toarray(), fe.M.toarray()
    t0 = time.perf_counter()
    cb = craig_bampton(fe.K, fe.M, b, n_modes, check=False)
    t1 = time.perf_counter()
    coords = sdpy.coordinate_array(np.arange(1, fe.n_dof + 1), 1)
    sys_ = sdpy.System(coords, M, K)
    t2 = time.perf_counter()
    red = sys_.reduce_craig_bampton(np.array(b), n_modes)
    t3 = time.perf_counter()
    import scipy.linalg

    f_ours = cb.free_frequencies_hz()[6:26]
    lam = scipy.linalg.eigh(red.K, red.M, eigvals_only=True)
    f_sd = np.sqrt(np.clip(lam, 0, None))[6:26] / (2 * np.pi)
    return {"n_dof": fe.n_dof, "jitterlab_s": t1 - t0, "sdynpy_s": t3 - t2,
            "max_rel_diff_free_freq": float(np.max(np.abs(f_ours - f_sd) / f_sd))}


def transient_case(n_modes=100, rate_hz=40.0, duration_s=5815.0):
    import scipy.signal

    from jitterlab.structure.transient import modal_foh_response

    rng = np.random.default_rng(1)
    w = 2 * np.pi * np.concatenate([[0.0] * 6, np.sort(rng.uniform(0.1, 5.0, n_modes - 6))])
    z = np.where(w > 0, 0.01, 0.0)
    h = 1.0 / rate_hz
    t = np.arange(int(round(duration_s * rate_hz)) + 1) * h
    f = np.zeros((len(t), n_modes))
    ramp = np.clip(t / 60.0, 0, 1) * (t < 600)
    f[:] = ramp[:, None] * rng.normal(size=n_modes)[None, :] * 1e-3
    modal_foh_response(w[:2], z[:2], h, f[:10, :2])       # numba compile (cached) outside the timing
    best = np.inf
    for _ in range(3):  # best of 3: the shared machine's load varies
        t0 = time.perf_counter()
        q, qd = modal_foh_response(w, z, h, f)
        best = min(best, time.perf_counter() - t0)
    t0, t1 = 0.0, best
    from jitterlab.structure.transient import _recur, foh_coefficients

    Phi, G0, G1 = foh_coefficients(w, z, h)
    kernel = np.inf
    for _ in range(3):  # the compiled recursion alone, into already-touched output arrays
        t4 = time.perf_counter()
        _recur(np.ascontiguousarray(Phi), np.ascontiguousarray(G0), np.ascontiguousarray(G1), f,
               np.zeros((n_modes, 2)), q, qd)
        kernel = min(kernel, time.perf_counter() - t4)
    A = np.zeros((2 * n_modes, 2 * n_modes))
    B = np.zeros((2 * n_modes, n_modes))
    for j in range(n_modes):
        A[2 * j, 2 * j + 1] = 1.0
        A[2 * j + 1, 2 * j] = -w[j] ** 2
        A[2 * j + 1, 2 * j + 1] = -2 * z[j] * w[j]
        B[2 * j + 1, j] = 1.0
    C = np.eye(2 * n_modes)
    t2 = time.perf_counter()
    _, y, _ = scipy.signal.lsim((A, B, C, np.zeros((2 * n_modes, n_modes))), f, t, interp=True)
    t3 = time.perf_counter()
    ours = np.empty_like(y)
    ours[:, 0::2], ours[:, 1::2] = q, qd
    err = float(np.max(np.abs(ours - y)) / np.max(np.abs(y)))
    return {"n_modes": n_modes, "n_steps": len(t), "jitterlab_s": t1 - t0, "lsim_s": t3 - t2,
            "speedup": (t3 - t2) / (t1 - t0), "max_diff_rel_to_peak": err, "kernel_s": kernel}


def _sub(fn, *args, pythonpath=None):
    here = os.path.dirname(os.path.abspath(__file__))
    code = f"import json, sys; sys.path.insert(0, {here!r}); import bench_structure as b; print(json.dumps(b.{fn}{args!r}))"
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    big = "--big" in sys.argv
    if "--cb-before" in sys.argv:
        rep = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
        cb_before_after(*((1000, 30) if big else (200, 12)), rep, sys.argv[sys.argv.index("--cb-before") + 1],
                        "--arpack" in sys.argv)
        sys.exit(0)
    if "--cb-compare" in sys.argv:
        rep = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
        cb_compare(*((1000, 30) if big else (200, 12)), rep)
        sys.exit(0)
    if "--transient-only" in sys.argv:
        r = transient_case()
        print(f"transient {r['n_modes']} modes x {r['n_steps']} steps: jitterlab {r['jitterlab_s']:.3f} s, lsim "
              f"{r['lsim_s']:.2f} s, speedup {r['speedup']:.0f}x, max diff {r['max_diff_rel_to_peak']:.1e} of peak; "
              f"recursion kernel alone {r['kernel_s']:.3f} s ({r['lsim_s'] / r['kernel_s']:.0f}x)")
        sys.exit(0)
    cases = [(200, 12)] + ([(1000, 30)] if big else [])
    for ne, ns in cases:
        r = _sub("cb_case", ne, ns)
        print(f"CB {r['n_dof']:>7d} DOF, 50 modes: build {r['build_s']:.2f} s, reduce {r['cb_s']:.2f} s, "
              f"peak RSS {r['peak_rss_MiB']:.0f} MiB, f1 {r['f1_hz']:.4f} Hz, ortho err {r['ortho']:.1e}")
    r = _sub("sdynpy_case", 25, 12)
    print(f"CB {r['n_dof']} DOF vs SDynPy: jitterlab {r['jitterlab_s']:.3f} s, SDynPy {r['sdynpy_s']:.3f} s, "
          f"ratio {r['sdynpy_s'] / r['jitterlab_s']:.1f}x, max rel diff of 20 free-interface freqs "
          f"{r['max_rel_diff_free_freq']:.1e}")
    r = transient_case()
    print(f"transient {r['n_modes']} modes x {r['n_steps']} steps: jitterlab {r['jitterlab_s']:.3f} s, lsim "
          f"{r['lsim_s']:.2f} s, speedup {r['speedup']:.0f}x, max diff {r['max_diff_rel_to_peak']:.1e} of peak; "
          f"recursion kernel alone {r['kernel_s']:.3f} s ({r['lsim_s'] / r['kernel_s']:.0f}x)")

