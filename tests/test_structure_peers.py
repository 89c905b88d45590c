"""Craig-Bampton against an independent implementation (SDynPy, a peer: tests only, never imported
by the package). SDynPy's reduction is dense LAPACK; both must give the same reduced model."""

import numpy as np
import pytest
import scipy.linalg

from jitterlab.structure.craig_bampton import craig_bampton
from jitterlab.structure.fe import COMPONENTS, BeamSection, FEAssembler


def test_cb_free_interface_frequencies_match_sdynpy(monkeypatch):
    monkeypatch.setenv("QT_QPA_PLATFORM", "offscreen")  # SDynPy imports Qt; no display here
    sdpy = pytest.importorskip("sdynpy")
    fe = FEAssembler()
    nodes = fe.add_nodes([f"n{i}" for i in range(13)], [(0.25 * i, 0.01 * i, 0) for i in range(13)])
    fe.add_beams(nodes[:-1], nodes[1:], BeamSection.thin_tube(70e9, 27e9, 2700.0, 0.05, 2e-3), orientation=(0, 0, 1))
    fe.add_point_mass(nodes[6], 2.0, inertia=np.diag([0.1, 0.2, 0.3]), offset=(0, 0.2, 0.1))
    m = fe.build()
    b = np.array([m.dof_index("n0", c) for c in COMPONENTS])
    ours = craig_bampton(m.K, m.M, b, 10).free_frequencies_hz()
    red = sdpy.System(sdpy.coordinate_array(np.arange(1, m.n_dof + 1), 1), m.M.toarray(),
                      m.K.toarray()).reduce_craig_bampton(b, 10)
    lam = scipy.linalg.eigh(red.K, red.M, eigvals_only=True)
    theirs = np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi)
    # same subspace, two LAPACK paths: agreement to the eigen-solvers' round-off (~1e-10)
    np.testing.assert_allclose(ours[6:], theirs[6:], rtol=1e-8)
    assert ours[:6].max() < 1e-3 and theirs[:6].max() < 1e-3      # six rigid-body modes kept
