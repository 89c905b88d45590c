"""Paper checks of the coupled HST model (Foster, Tinker, Nurre & Till 1995; R10 for 0.12/0.66 Hz).

The in-plane frequencies and the wings' split come from EST parameters chosen to match the paper
(see hst-1990.toml), so those are consistency checks of the documented parameter set, not
independent validation; the out-of-plane frequencies follow from the boom that the thermal
network also uses.
"""

import numpy as np
import pytest

from jitterlab.config import load_scenario
from jitterlab.structure import build_coupled_system, coupled_modal_model, load_dof_groups, modal_response


@pytest.fixture(scope="module")
def hst():
    return build_coupled_system(load_scenario("hst-1990"))


@pytest.mark.xfail(strict=True, reason="the FE boom now has the EI of the BI-STEM sleeves that the thermal "
                   "network and the loads use (131-156 N m^2 instead of a separate 80.7 N m^2 tube): the first "
                   "out-of-plane modes are 0.128 / 0.138 Hz, above the paper's 0.1-0.12 Hz")
def test_hst_paper_out_of_plane_frequencies(hst):
    m = hst.model
    f = dict(zip(m.labels, m.frequencies_hz))
    # paper / R10: out-of-plane ≈ 0.1-0.12 Hz
    assert 0.10 <= f["-V2 wing out-of-plane 1"] <= 0.12 and 0.11 <= f["+V2 wing out-of-plane 1"] <= 0.13


def test_hst_paper_frequencies(hst):
    m = hst.model
    f = dict(zip(m.labels, m.frequencies_hz))
    # paper / R10: in-plane ≈ 0.6-0.66 Hz, the wings ≈10 % apart (Fig. 22; measured 8 %)
    assert f["+V2 wing out-of-plane 1"] / f["-V2 wing out-of-plane 1"] == pytest.approx(1.10, abs=0.03)
    assert 0.55 <= f["-V2 wing in-plane 1"] <= 0.62 and 0.62 <= f["+V2 wing in-plane 1"] <= 0.70
    assert m.damping_ratio[6] == 0.01 and np.all(m.damping_ratio[:6] == 0)
    g = load_dof_groups(m)
    assert set(g) == {"+V2", "-V2"} and g["+V2"]["drum"] == [f"+V2/drum:{a}" for a in ("V1", "V2", "V3", "rot_V1", "rot_V2", "rot_V3")] and len(g["-V2"]["fwd"]) == 27
    # per blanket: 5 points (two boom tips, the spreader bar's centre and its two rail ends) × 3
    # forces, and 4 boom ends (two booms' tips and roots) × 3 moments


def test_paper_transition_v1_two_orders_below(hst):
    # paper: tip forces along V1 with the array plane in V2-V3 -> V1 response ~1e-2 of V2/V3
    # the paper's transition geometry: the Sun along +V1, the arrays facing it (plane V2-V3)
    m = coupled_modal_model(load_scenario("hst-1990", {"attitude.sun_angle_from_v1": "0 deg"}))
    t = np.arange(0, 300.0, 0.05)
    shape = np.where(t < 60, np.sin(np.pi * t / 120), 1.0)
    F = np.zeros((len(t), len(m.load_dofs)))
    for k, name in enumerate(m.load_dofs):
        if "boom" in name and name.endswith(":V1"):
            F[:, k] = shape * (1.0 if "/fwd/" in name else -1.0)
    r = modal_response(m, t, F)
    flex = r.qd[:, ~m.rigid_mask()] @ m.phi_cg[:, ~m.rigid_mask()].T
    peak = np.abs(flex[:, 3:]).max(axis=0)
    assert peak[0] < 0.03 * max(peak[1], peak[2])


def test_axes_of_the_paper_telemetry(hst):
    # paper (Figs. 10-12): ~0.1 Hz dominant about V1 and V2, ~0.6 Hz about V3. With the arrays
    # facing +V3 (the Sun along +V3), out-of-plane wing modes rotate the body about V1 (fwd/aft
    # in phase) or V2 (anti-phase), in-plane modes about V3.
    m = hst.model
    for j, label in enumerate(m.labels):
        if label.startswith("rigid"):
            continue
        rot = np.abs(m.phi_cg[3:, j]) / np.abs(m.phi_cg[3:, j]).max()
        if label.endswith(("wing out-of-plane 1", "wing out-of-plane 2")):
            assert rot[2] < 0.05 and max(rot[0], rot[1]) == 1.0
        if label.endswith("wing in-plane 1"):
            assert rot[2] == 1.0 and rot[0] < 0.1 and rot[1] < 0.1
