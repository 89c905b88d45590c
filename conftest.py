"""Session-wide test settings.

- BLAS threads: the CI and development machines have 2 cores, and pytest runs one test at a time;
  threaded OpenBLAS on small LAPACK problems there is 10-100x slower than one thread (measured:
  a 900x60 QR 0.01 s -> 1.15 s under load). One thread for the whole session.
- stage cache: `jitterlab run` in a test writes its stage cache into a session directory.
- numpy print options: some peer packages (pyyeti) change them globally on import, which would
  change the output of every later doctest; each test gets them restored.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # effective if numpy is not imported yet
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")  # sdynpy (a peer) imports Qt
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

_BLAS_LIMIT = threadpool_limits(limits=1, user_api="blas")


@pytest.fixture(autouse=True)
def _restore_numpy_printoptions():
    saved = np.get_printoptions()
    yield
    np.set_printoptions(**saved)


@pytest.fixture(autouse=True, scope="session")
def _stage_cache_in_a_session_directory(tmp_path_factory):
    """``jitterlab run`` caches stage results on disk: the tests' runs use a directory of
    their own (``$JITTERLAB_CACHE_DIR``), never the user's cache."""
    old = os.environ.get("JITTERLAB_CACHE_DIR")
    os.environ["JITTERLAB_CACHE_DIR"] = str(tmp_path_factory.mktemp("stage-cache"))
    yield
    if old is None:
        os.environ.pop("JITTERLAB_CACHE_DIR", None)
    else:
        os.environ["JITTERLAB_CACHE_DIR"] = old
