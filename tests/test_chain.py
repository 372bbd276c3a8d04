import numpy as np
import pytest
from conftest import PAPER_TABLE2_DEG

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, dh_transform, forward_kinematics


def test_straight_arm_lies_along_base_x():
    chain = Chain(20, 0.15)
    pose = forward_kinematics(chain, np.zeros(20))
    np.testing.assert_allclose(pose.p_base_tip, [1.5, 0, 0], atol=1e-15)
    np.testing.assert_allclose(pose.k_base_tip, [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(pose.p_base_ujoint[:, 0], 0.15 * np.arange(10), atol=1e-15)


def test_paper_table2_lands_on_the_section_5_1_circle():
    chain = Chain(12, 1 / 6)
    pose = forward_kinematics(chain, np.radians(PAPER_TABLE2_DEG))
    centre = np.array([0.3, 0.3, 0.5])
    radius = np.linalg.norm(pose.p_base_tip - centre, axis=1)
    # The table's 0.01 deg rounding moves the tip by up to a few 1e-4 m.
    np.testing.assert_allclose(radius, 0.15, atol=3.5e-4)
    np.testing.assert_allclose(pose.p_base_tip[:, 2], 0.5, atol=3.5e-4)
    # First and last rows: start and end of the quarter arc (x = xo + R sin a, y = yo + R cos a).
    np.testing.assert_allclose(pose.p_base_tip[0], [0.3, 0.45, 0.5], atol=3.5e-4)
    np.testing.assert_allclose(pose.p_base_tip[-1], [0.45, 0.3, 0.5], atol=3.5e-4)
    np.testing.assert_allclose(pose.k_base_tip[0], [0.483, -0.085, 0.872], atol=1e-3)


def test_batch_equals_single_and_links_have_length_L():
    chain = Chain(14, 0.1)
    rng = np.random.default_rng(3)
    q = rng.uniform(-1.5, 1.5, (5, 14))
    batch = forward_kinematics(chain, q)
    for i in range(5):
        one = forward_kinematics(chain, q[i])
        np.testing.assert_allclose(one.T_base_frame, batch.T_base_frame[i], atol=1e-15)
    pts = batch.p_base_points
    np.testing.assert_allclose(np.linalg.norm(np.diff(pts, axis=1), axis=2), 0.1, atol=1e-14)
    R = batch.T_base_frame[..., :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-13)
    # the end direction is the last link's direction
    np.testing.assert_allclose(batch.k_base_tip, (pts[:, -1] - pts[:, -2]) / 0.1, atol=1e-12)


def test_dh_matrix_matches_its_factors():
    theta, alpha, a = 0.3, -np.pi / 2, 0.2
    Rz = np.eye(4)
    Rz[:2, :2] = [[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]]
    Tx = np.eye(4)
    Tx[0, 3] = a
    Rx = np.eye(4)
    Rx[1:3, 1:3] = [[np.cos(alpha), -np.sin(alpha)], [np.sin(alpha), np.cos(alpha)]]
    np.testing.assert_allclose(dh_transform(theta, alpha, a), Rz @ Tx @ Rx, atol=1e-15)


def test_dh_rows_repeat_every_four():
    chain = Chain(8, 0.5)
    np.testing.assert_allclose(np.degrees(chain.dh_alpha_rad), [90, 0, -90, 0, 90, 0, -90, 0])
    np.testing.assert_allclose(chain.dh_a_m, [0, 0.5, 0, 0.5, 0, 0.5, 0, 0.5])


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"dof": 21, "link_length_m": 0.1}, "dof"),
        ({"dof": 2, "link_length_m": 0.1}, "dof"),
        ({"dof": 402, "link_length_m": 0.1}, "dof"),
        ({"dof": 20, "link_length_m": 0.0}, "link_length_m"),
        ({"dof": 20, "link_length_m": float("nan")}, "link_length_m"),
        ({"dof": 20, "link_length_m": 0.1, "joint_limit_rad": 0.0}, "joint_limit"),
        ({"dof": 20, "link_length_m": 0.1, "joint_limit_rad": 4.0}, "joint_limit"),
    ],
)
def test_bad_chains_name_the_field(kwargs, field):
    with pytest.raises(InvalidInputError, match=field):
        Chain(**kwargs)


def test_wrong_joint_count_is_rejected():
    with pytest.raises(InvalidInputError, match="expected 12"):
        forward_kinematics(Chain(12, 0.1), np.zeros(10))
