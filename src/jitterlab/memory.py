"""Memory settings of jitterlab's own processes (the CLI, its Dask workers, a big reduction).

numpy asks the kernel for transparent huge pages (``madvise(MADV_HUGEPAGE)``) on every array
above 4 MiB. Where the kernel's ``transparent_hugepage/defrag`` is ``madvise`` (a common
default, and that of the 2-core virtual machines this project is measured on), the first touch
of each 2 MiB page of such an array may compact memory synchronously. The chain allocates many
large, short-lived arrays (frequency responses of 7 000 points × 3 axes × 120 load DOFs,
orbit histories, Krylov bases). On those machines this cost seconds of system time in every
``jitterlab run`` and made the control stage's analysis of four controllers about four times
slower in a fresh process than once its memory was warm (benchmarks/RESULTS.md, "speed, fifth
pass"; the Craig–Bampton reduction of a 2·10⁵-DOF wing, "third pass").

No result depends on the page size. The CLI therefore runs with numpy's huge-page requests
off (`small_pages`), and so do the Dask workers it starts (they inherit the environment
variable ``NUMPY_MADVISE_HUGEPAGE=0``, which numpy reads at import). A user who sets
``NUMPY_MADVISE_HUGEPAGE`` keeps their choice. The library itself changes nothing on import.

Offers
------
numpy_huge_pages(enabled)   set numpy's huge-page requests for this process; the previous setting
small_pages()               context: this process and the processes it starts without them
"""

from __future__ import annotations

import contextlib
import os

__all__ = ["numpy_huge_pages", "small_pages", "HUGEPAGE_VARIABLE"]

#: numpy's own switch, read when numpy is imported (0: no huge-page requests).
HUGEPAGE_VARIABLE = "NUMPY_MADVISE_HUGEPAGE"


def numpy_huge_pages(enabled: bool) -> bool | None:
    """Turn numpy's huge-page requests for new arrays on or off in this process.

    Returns the previous setting, or None where this numpy has no such switch (then nothing
    changes).
    """
    try:
        from numpy._core.multiarray import _set_madvise_hugepage
    except ImportError:  # numpy < 2
        try:
            from numpy.core.multiarray import _set_madvise_hugepage
        except ImportError:
            return None
    return bool(_set_madvise_hugepage(bool(enabled)))


@contextlib.contextmanager
def small_pages():
    """Run the enclosed code (and the processes it starts) without numpy's huge-page requests,
    unless the user set ``NUMPY_MADVISE_HUGEPAGE``; both settings are restored on exit."""
    if os.environ.get(HUGEPAGE_VARIABLE) is not None:
        yield
        return
    os.environ[HUGEPAGE_VARIABLE] = "0"
    previous = numpy_huge_pages(False)
    try:
        yield
    finally:
        os.environ.pop(HUGEPAGE_VARIABLE, None)
        if previous is not None:
            numpy_huge_pages(previous)
