import numpy as np

from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.joint_angles import joint_angles_from_points


def test_round_trip_recovers_joints_inside_90_degree_limits():
    chain = Chain(22, 0.1)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, 22)
        pts = forward_kinematics(chain, q).p_base_points
        q2, ok = joint_angles_from_points(chain, pts)
        assert ok
        # With +/-90 deg limits only one branch is inside, so the joints themselves come back.
        np.testing.assert_allclose(q2, q, atol=1e-9)
        np.testing.assert_allclose(forward_kinematics(chain, q2).p_base_points, pts, atol=1e-13)


def test_out_of_limit_configuration_is_reported():
    chain = Chain(8, 0.1, np.radians(30))
    q = np.radians([0, 0, 50, 0, 0, 0, 0, 0])
    pts = forward_kinematics(chain, q).p_base_points
    _, ok = joint_angles_from_points(chain, pts)
    assert not ok


def test_branch_nearest_the_reference_when_both_are_inside_wide_limits():
    chain = Chain(4, 0.1, np.pi)
    q = np.radians([30.0, 20.0, -10.0, 40.0])
    pts = forward_kinematics(chain, q).p_base_points
    # The other branch of U1: a + pi, pi - b, followed by the matching change of U2.
    q_other, ok = joint_angles_from_points(chain, pts, q_reference=np.radians([-150.0, 160.0, 0.0, 0.0]))
    assert ok
    assert abs(np.degrees(q_other[0]) + 150) < 1e-9 and abs(np.degrees(q_other[1]) - 160) < 1e-9
    np.testing.assert_allclose(forward_kinematics(chain, q_other).p_base_points, pts, atol=1e-13)
    q_same, _ = joint_angles_from_points(chain, pts, q_reference=q)
    np.testing.assert_allclose(q_same, q, atol=1e-12)


def test_branches_at_exactly_the_limit():
    # Joints at exactly +/-90 deg: the next link lies on the boundary of the reachable hemisphere, where the
    # two branches meet the limit; the one kept must be inside the limits and reproduce the positions.
    chain = Chain(8, 0.1)
    for q_deg in ([90, 0, 0, -90, 45, 90, -90, 0], [-90, 90, 0, 0, 0, 0, 90, -90], [0, 90, 90, 0, -90, 0, 0, 90]):
        q = np.radians(q_deg)
        pts = forward_kinematics(chain, q).p_base_points
        q2, ok = joint_angles_from_points(chain, pts)
        assert ok, q_deg
        assert np.max(np.abs(q2)) <= np.pi / 2
        np.testing.assert_allclose(forward_kinematics(chain, q2).p_base_points, pts, atol=1e-12)
