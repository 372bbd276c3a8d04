import numpy as np
import pytest

from hyperik.kinematics import Target, solve
from hyperik.kinematics.arm_angles import arm_angle_of, group_parameters, place_arm_joint, reference_direction
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.parameters import IKParameters

L = 0.15
U1 = np.zeros(3)


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.0, np.pi])
def test_joint_is_one_link_from_both_neighbours_and_psi_round_trips(psi):
    a = np.array([0.3, 0.1, 0.05])
    b = a + np.array([0.2, 0.12, -0.05])
    p = place_arm_joint(a, b, psi, L, U1)
    assert abs(np.linalg.norm(p - a) - L) < 1e-15
    assert abs(np.linalg.norm(p - b) - L) < 1e-15
    assert abs(np.angle(np.exp(1j * (arm_angle_of(a, b, p, U1) - psi)))) < 1e-12


def test_psi_zero_is_in_the_reference_plane_away_from_u1():
    a = np.array([0.3, 0.0, 0.0])
    b = np.array([0.3, 0.25, 0.0])
    p0 = place_arm_joint(a, b, 0.0, L, U1)
    p_pi = place_arm_joint(a, b, np.pi, L, U1)
    assert abs(p0[2]) < 1e-15 and abs(p_pi[2]) < 1e-15  # in the plane through U1, a, b (z = 0)
    assert p0[0] > 0.3 > p_pi[0]  # psi = 0 on the far side from U1


def test_positive_psi_turns_right_handedly_about_the_base_side_direction():
    a = np.array([0.3, 0.0, 0.0])
    b = np.array([0.3, 0.25, 0.0])
    p = place_arm_joint(a, b, np.pi / 2, L, U1)
    # z axis = towards a = -Y, x = +X, so y = z cross x = (-Y) x X = +Z
    assert p[2] > 0


def test_first_group_uses_the_plane_containing_z0():
    a = U1
    b = np.array([0.25, 0.0, 0.0])
    x, fallback = reference_direction(a, b, U1)
    assert fallback
    np.testing.assert_allclose(x, [0, 0, 1])
    p = place_arm_joint(a, b, 0.0, L, U1)
    assert p[2] > 0 and abs(p[1]) < 1e-15


def test_chord_along_z0_falls_back_to_x0():
    a = np.array([0.0, 0.0, 0.1])
    b = np.array([0.0, 0.0, 0.35])
    x, fallback = reference_direction(a, b, U1)
    assert fallback
    np.testing.assert_allclose(x, [1, 0, 0])


def test_group_parameters_measure_the_chords_and_the_tail_arm_angle_of_a_solved_arm():
    chain = Chain(14, L)  # M = 7: G = 2 set groups, then the tail group U5-U6-U7
    pose = forward_kinematics(chain, np.radians(np.linspace(-30, 35, 14)))
    psi = (0.2, -0.4)
    res = solve(chain, Target(pose.p_base_tip, pose.k_base_tip), IKParameters(psi_rad=psi))
    assert res.success
    pts = res.p_base_points
    layout = Layout(chain.n_ujoints)
    psi_all, rho = group_parameters(pts, np.array(psi), layout.top, L)
    assert np.allclose(psi_all[:2], psi, atol=0, rtol=0)
    assert rho[0] == pytest.approx(np.linalg.norm(pts[2] - pts[0]) / L, abs=1e-15)
    assert rho[1] == pytest.approx(np.linalg.norm(pts[4] - pts[2]) / L, abs=1e-15)
    assert rho[2] == pytest.approx(np.linalg.norm(pts[layout.top + 2] - pts[layout.top]) / L, abs=1e-15)
    tail = arm_angle_of(pts[layout.top], pts[layout.top + 2], pts[layout.top + 1], pts[0])
    assert psi_all[2] == pytest.approx(tail, abs=1e-15)
    # the solved arm's psi_1, psi_2 are the ones asked for, measured back from its joint positions
    for g in range(2):
        assert arm_angle_of(pts[2 * g], pts[2 * g + 2], pts[2 * g + 1], pts[0]) == pytest.approx(psi[g], abs=1e-9)
    assert np.array_equal(res.parameters.rho, rho) and np.array_equal(res.parameters.psi_rad, psi_all)
