"""The chain's Jacobians against finite differences of forward kinematics: every axis point, the tip and the tool
direction."""

import numpy as np
import pytest

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.jacobian import point_jacobians, tool_jacobian


@pytest.mark.parametrize("dof", [4, 14, 24, 40])
def test_point_jacobians_match_central_differences(dof):
    chain = Chain(dof, 0.12)
    q = np.random.default_rng(dof).uniform(-1.2, 1.2, dof)
    points, jac = point_jacobians(chain, q)
    assert points.shape == (chain.n_ujoints + 1, 3) and jac.shape == (chain.n_ujoints + 1, 3, dof)
    np.testing.assert_allclose(points, forward_kinematics(chain, q).p_base_points, atol=1e-15)
    h = 1e-6
    step = h * np.eye(dof)
    up = forward_kinematics(chain, q + step).p_base_points  # (n, M+1, 3)
    down = forward_kinematics(chain, q - step).p_base_points
    fd = np.moveaxis((up - down) / (2 * h), 0, -1)
    np.testing.assert_allclose(jac, fd, atol=1e-9)
    # U1 never moves, and point j moves with the joints below it only
    assert not jac[0].any()
    for j in range(1, chain.n_ujoints):
        assert not jac[j][:, 2 * j:].any()


def test_tool_jacobian_moves_the_tip_and_turns_the_direction():
    chain = Chain(20, 0.15)
    q = np.random.default_rng(1).uniform(-1.0, 1.0, 20)
    J = tool_jacobian(chain, q)
    h = 1e-6
    up = forward_kinematics(chain, q + h * np.eye(20))
    down = forward_kinematics(chain, q - h * np.eye(20))
    np.testing.assert_allclose(J[:3], ((up.p_base_tip - down.p_base_tip) / (2 * h)).T, atol=1e-9)
    k = forward_kinematics(chain, q).k_base_tip
    dk = ((up.k_base_tip - down.k_base_tip) / (2 * h)).T  # (3, n): omega x k
    np.testing.assert_allclose(np.cross(J[3:].T, k).T, dk, atol=1e-9)
    # the tip's rows are the last axis point's
    np.testing.assert_array_equal(J[:3], point_jacobians(chain, q)[1][-1])


def test_jacobians_check_their_joints():
    with pytest.raises(InvalidInputError, match="joints"):
        point_jacobians(Chain(12, 0.1), np.zeros(10))
