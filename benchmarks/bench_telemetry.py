"""Benchmarks of the telemetry stage against peers on the same records.

1. Modal identification accuracy and time: jitterlab ERA vs pyyeti ERA on one free decay;
   jitterlab SSI-cov vs pyOMA2 SSI-cov on one ambient record (truth 0.100/0.120/0.600 Hz,
   zeta 1.0/0.7/0.5 %). Peers are optional: skipped with a note if not installed.
2. Welch throughput: streaming from Parquet (bounded memory) vs scipy.signal.welch in memory,
   time ratio and peak memory (tracemalloc), plus the extrapolated one-year 40 Hz archive.

Run:  OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_telemetry.py [--quick]
(one BLAS thread: on a shared 2-core machine OpenBLAS threads oversubscribe and slow LAPACK
 calls by 10-100x for every library alike).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import logging  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from jitterlab.telemetry import modal_id, spectra  # noqa: E402
from jitterlab.telemetry.synthetic import TRUTH_HST, modal_ambient, modal_free_decay  # noqa: E402


def _errors(freqs, zetas):
    """Max relative frequency and damping errors against TRUTH_HST (nearest identified pole)."""
    freqs, zetas = np.asarray(freqs, float), np.asarray(zetas, float)
    if freqs.size == 0:
        return np.inf, np.inf
    ef, ez = [], []
    for f, z in TRUTH_HST:
        i = int(np.argmin(np.abs(freqs - f)))
        ef.append(abs(freqs[i] / f - 1))
        ez.append(abs(zetas[i] / z - 1))
    return max(ef), max(ez)


class _Acc:
    """Mean time and mean / worst of the per-record max errors over several noise seeds."""

    def __init__(self):
        self.dt, self.ef, self.ez = [], [], []

    def add(self, dt, ef, ez):
        self.dt.append(dt)
        self.ef.append(ef)
        self.ez.append(ez)

    def row(self, name, ref=None):
        ratio = f"{np.mean(self.dt) / np.mean(ref.dt):6.2f}x" if ref else "   ref"
        print(f"  {name:32s} {np.mean(self.dt):7.3f} s {ratio}   |df/f| mean {100 * np.mean(self.ef):7.4f} % "
              f"worst {100 * np.max(self.ef):7.4f} %   |dzeta/zeta| mean {100 * np.mean(self.ez):6.2f} % "
              f"worst {100 * np.max(self.ez):6.2f} %")


def bench_era(fs=2.5, duration=800.0, noise=0.02, seeds=range(1, 6)):
    print(f"ERA, free decay: {duration:g} s at {fs:g} Hz, 3 outputs, noise {100 * noise:g} % of the initial "
          f"amplitude, {len(seeds)} noise seeds (max error over the 3 modes per record)")
    try:
        import pyyeti.era as pera
    except ImportError:
        pera = None
    jl, jl3, py = _Acc(), _Acc(), _Acc()
    t = np.arange(0, duration, 1 / fs)
    for seed in seeds:
        y = modal_free_decay(t, amplitudes=[1.0, 0.7, 0.5], phases=[0.3, 1.1, 2.0])
        y = y + noise * np.random.default_rng(seed).standard_normal(y.shape)
        t0 = time.perf_counter()
        res = modal_id.identify(y, fs, "era", orders=range(6, 31, 2), fmin_hz=0.03, fmax_hz=1.0, decimate=False)
        jl.add(time.perf_counter() - t0, *_errors([m.frequency_hz for m in res.modes],
                                                  [m.damping_ratio for m in res.modes]))
        t0 = time.perf_counter()
        res = modal_id.identify(y, fs, "era", orders=range(6, 31, 2), fmin_hz=0.03, fmax_hz=1.0, decimate=False,
                                n_rows=t.size // 3)
        jl3.add(time.perf_counter() - t0, *_errors([m.frequency_hz for m in res.modes],
                                                   [m.damping_ratio for m in res.modes]))
        if pera is not None:
            with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                e = pera.ERA(y, fs, auto=True, show_plot=False, verbose=False)
                py.add(time.perf_counter() - t0, *_errors(e.freqs_hz, e.zeta))
    jl.row("jitterlab ERA (default, 600 rows)")
    jl3.row("jitterlab ERA (n/3 block rows)", jl)
    if pera is None:
        print("  pyyeti not installed: skipped")
    else:
        py.row("pyyeti ERA (auto)", jl)


def bench_ssi(fs=2.5, duration=20000.0, noise=0.05, seeds=range(2, 12)):
    br = int(60 * fs)  # 60 s of lags per block row for both (3 periods of 0.05 Hz)
    print(f"SSI-cov, ambient: {duration:g} s at {fs:g} Hz, 3 outputs, white measurement noise {100 * noise:g} %, "
          f"{len(seeds)} seeds, {br} block rows for both")
    try:
        from pyoma2.algorithms import SSI
        from pyoma2.setup import SingleSetup

        logging.getLogger("pyoma2").setLevel(logging.ERROR)
    except ImportError:
        SSI = None
    jl, po = _Acc(), _Acc()
    n = int(duration * fs)
    for seed in seeds:
        y = modal_ambient(n, fs, seed=seed) + noise * np.random.default_rng(seed + 100).standard_normal((3, n))
        t0 = time.perf_counter()
        res = modal_id.identify(y, fs, "ssi", orders=range(6, 41, 2), fmin_hz=0.05, fmax_hz=1.0, decimate=False,
                                n_block_rows=br)
        jl.add(time.perf_counter() - t0, *_errors([m.frequency_hz for m in res.modes],
                                                  [m.damping_ratio for m in res.modes]))
        if SSI is not None:
            with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                ss = SingleSetup(y.T.copy(), fs=fs)
                alg = SSI(name="SSIcov", method="cov", br=br, ordmax=40)
                ss.add_algorithms(alg)
                ss.run_by_name("SSIcov")
                # pyOMA2 needs the user to pick poles: give it the true frequencies (its best case)
                ss.mpe("SSIcov", sel_freq=[f for f, _ in TRUTH_HST], order_in=40)
                po.add(time.perf_counter() - t0, *_errors(np.ravel(alg.result.Fn), np.ravel(alg.result.Xi)))
    jl.row("jitterlab SSI-cov (orders 6-40)")
    if SSI is None:
        print("  pyOMA2 not installed: skipped")
    else:
        po.row("pyOMA2 SSI-cov (order 40, picked)", jl)


def _peak_mem(fn):
    tracemalloc.start()
    t0 = time.perf_counter()
    out = fn()
    dt = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return out, dt, peak


def _child_rss(fn, q):
    import resource

    fn()
    q.put(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)


def _peak_rss(fn) -> float:
    """Peak resident memory [bytes] of `fn` run in a forked child, minus that of a no-op child
    (counts Arrow/C buffers that tracemalloc does not see)."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    out = []
    for f in (lambda: None, fn):
        q = ctx.Queue()
        pr = ctx.Process(target=_child_rss, args=(f, q))
        pr.start()
        out.append(q.get())
        pr.join()
    return out[1] - out[0]


def bench_welch(n=4_000_000, fs=40.0, seg_s=512.0, batch_rows=1 << 18):
    import pandas as pd
    from scipy import signal

    from jitterlab.telemetry.readers import iter_batches

    rng = np.random.default_rng(0)
    x = rng.standard_normal(n)
    nperseg = int(seg_s * fs)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "archive.parquet"
        pd.DataFrame({"t": np.arange(n) / fs, "v2": x}).to_parquet(p, row_group_size=batch_rows)
        size_mb = p.stat().st_size / 2**20
        del x
        print(f"Welch, {n:,} samples at {fs:g} Hz ({n / fs / 3600:.1f} h), Parquet {size_mb:.0f} MiB, "
              f"{seg_s:g}-s segments, batches of {batch_rows:,} rows")

        def in_memory():
            xx = pd.read_parquet(p, columns=["v2"])["v2"].to_numpy()
            return signal.welch(xx, fs, nperseg=nperseg)

        def streaming():
            chunks = (b["v2"] for b in iter_batches(p, ("t", "v2"), batch_rows))
            return spectra.welch_stream(chunks, fs, nperseg)

        (f0, p0), dt_m, mem_m = _peak_mem(in_memory)
        (f1, p1, nav, ns), dt_s, mem_s = _peak_mem(streaming)
        rss_m, rss_s = _peak_rss(in_memory), _peak_rss(streaming)
    assert np.allclose(p0, p1, rtol=1e-9), "streaming and in-memory Welch disagree"
    print("  (peak: Python heap by tracemalloc / resident set of a forked child above a no-op child)")
    print(f"  scipy.signal.welch in memory  {dt_m:7.2f} s   peak {mem_m / 2**20:7.1f} / {rss_m / 2**20:7.1f} MiB   (ref)")
    print(f"  jitterlab welch_stream        {dt_s:7.2f} s   peak {mem_s / 2**20:7.1f} / {rss_s / 2**20:7.1f} MiB   "
          f"time {dt_s / dt_m:.2f}x, heap {mem_s / mem_m:.3f}x, RSS {rss_s / max(rss_m, 1):.3f}x; PSDs equal to 1e-9")
    year = 365 * 86400 * fs
    rate = ns / dt_s
    print(f"  one year at {fs:g} Hz: {year:,.0f} samples; in memory: {year * 8 / 2**30:.1f} GiB for the column "
          f"alone (scipy.welch needs several such arrays); streaming: peak ~{max(mem_s, rss_s) / 2**20:.0f} MiB (batch-bound, "
          f"independent of length), ~{year / rate / 60:.0f} min at the measured {rate / 1e6:.2f} Msample/s")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller records (a smoke run)")
    a = ap.parse_args()
    bench_era(duration=400.0 if a.quick else 800.0, seeds=range(1, 3) if a.quick else range(1, 6))
    print()
    bench_ssi(duration=8000.0 if a.quick else 20000.0, seeds=range(2, 3) if a.quick else range(2, 12))
    print()
    bench_welch(n=400_000 if a.quick else 4_000_000)


if __name__ == "__main__":
    main()
