"""The ModalModel contract (jitterlab.modal) as produced by the structure stage."""

import numpy as np
import pytest

from jitterlab.errors import InputError
from jitterlab.modal import ModalModel
from jitterlab.config import load_scenario
from jitterlab.structure import coupled_modal_model, modal_response

BUS = load_scenario("hst-1990").spacecraft.bus


@pytest.fixture(scope="module")
def model():
    return coupled_modal_model(load_scenario("hst-1990", {"structure.max_flexible_modes": 12}))


def test_contract_shapes_and_rigid_modes(model):
    assert model.n_modes == 18 and model.rigid_mask().sum() == 6
    assert model.phi_cg.shape == (6, 18) and model.phi_loads.shape == (len(model.load_dofs), 18)
    # the rigid-body c.g. block is the inverse square root of the vehicle mass matrix:
    # a 1 N force along V1 on the free telescope gives acceleration 1/m
    m = BUS.mass
    acc = model.phi_cg[:, :6] @ model.phi_cg[:, :6].T
    assert acc[0, 0] == pytest.approx(1.0 / m, rel=1e-12)


def test_body_torque_through_phi_cg_gives_rigid_rate(model):
    # generalised forces of a body torque about V2: tau @ phi_cg[rot]; after a short pulse the
    # rigid-body rate is J⁻¹·impulse (flexible modes add only oscillation about it)
    t = np.arange(0, 20.0, 0.025)
    tau = np.zeros((len(t), 3))
    tau[:, 1] = np.where(t <= 1.0, 1.0, 0.0)
    r = modal_response(model, t, tau @ model.phi_cg[3:], generalized=True)
    rigid = r.qd[:, :6] @ model.phi_cg[:, :6].T
    J = BUS.inertia_matrix
    expected = np.linalg.solve(J, [0.0, 1.0, 0.0])   # per N·m·s of impulse
    # the FOH ramp from 1 to 0 between t = 1 and 1.025 s adds half a step: impulse 1.0125
    np.testing.assert_allclose(rigid[-1, 3:], expected * 1.0125, rtol=1e-9)


def test_select_and_validation(model):
    sub = model.select(~model.rigid_mask())
    assert sub.n_modes == 12 and np.all(sub.frequencies_hz > 0)
    with pytest.raises(InputError, match="ascending"):
        ModalModel(np.array([1.0, 0.5]), np.zeros(2), ("a", "b"), np.zeros((6, 2)), (), np.zeros((0, 2)))
