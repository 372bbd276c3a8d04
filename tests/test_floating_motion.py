"""The floating base's motion along a trajectory, a joined one too (one function, part by part), what it adds to
nodes.csv, and the environment seen from a moving base (planning/free_floating.py, floating_scene.py)."""

from __future__ import annotations

import numpy as np
import pytest

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec
from hyperik.dynamics.base_motion import PathPieces, path_motion, pose_change
from hyperik.dynamics.mass import MassModel
from hyperik.dynamics.poses import InertialTarget, identity_pose, pose_matrix, to_inertial
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import Target
from hyperik.planning.floating_scene import DriftingScene, FollowedScene, MovedScene
from hyperik.planning.free_floating import FloatingTargets, NodeTargets, phase_turns_rad, trajectory_motion
from hyperik.planning.timing import time_parameterize
from hyperik.planning.trajectory import join, path_of, path_parts


@pytest.fixture(scope="module")
def arm():
    chain = Chain(12, 0.15)
    bodies = MassModel.of(chain.n_ujoints, chain.link_length_m, 0.0225, 200.0, [40.0, 50.0, 50.0],
                          base_com_m=[-0.5, 0.0, 0.0], link_mass_kg=3.0, payload_kg=1.0).bodies
    return chain, bodies


def timed(q: np.ndarray):
    return time_parameterize(q, np.full(q.shape[1], 0.2), np.full(q.shape[1], 0.4), 20.0, "toppra")


def test_the_base_along_a_joined_trajectory_continues_part_after_part(arm):
    chain, bodies = arm
    rng = np.random.default_rng(4)
    a, b, c = (timed(rng.uniform(-0.6, 0.6, (3, 12))) for _ in range(3))
    b = timed(np.vstack([a.q_rad[-1], rng.uniform(-0.6, 0.6, (2, 12))]))
    c = timed(np.vstack([b.q_rad[-1], rng.uniform(-0.6, 0.6, (2, 12))]))
    joined, owner = join([a, b, c], 1)
    start = np.array([0.1, -0.2, 0.05, np.cos(0.2), 0.0, np.sin(0.2), 0.0])
    whole = trajectory_motion(chain, bodies, joined, None, start)
    # by hand: each part's own path from where the one before left the base, at its own times
    pose, expected, offset = start, [], 0.0
    for k, part in enumerate((a, b, c)):
        own = joined.t_s[owner == k] - offset
        spline, u = path_of(part, np.concatenate([part.t_s[:1], own, part.t_s[-1:]]))
        motion = path_motion(chain, bodies, PathPieces(spline.x, spline.c), u, pose)
        expected.append(motion.poses[1:-1])
        pose, offset = motion.poses[-1], offset + part.duration_s
    assert pose_change(whole.poses, np.concatenate(expected)) < 1e-8
    np.testing.assert_array_equal(whole.poses[0], start)
    assert whole.halving_change < 1e-9 and whole.max_attitude_rad > 1e-3
    # a part's poses do not depend on where the base started, but for being carried along (left-invariance)
    shifted = trajectory_motion(chain, bodies, joined)
    moved = np.array([_compose(start, p) for p in shifted.poses])
    assert pose_change(whole.poses, moved) < 1e-8
    # the parts and the times in them
    parts = path_parts(joined)
    np.testing.assert_array_equal(np.concatenate([p[2] for p in parts]), np.arange(joined.t_s.size))
    assert all(np.all(np.diff(p[1]) >= 0) for p in parts)  # each part's path parameter from its start to its end
    assert [abs(p[2].size - int(np.sum(owner == k))) <= 1 for k, p in enumerate(parts)] == [True] * 3


def _compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    T = pose_matrix(a) @ pose_matrix(b)
    w = np.sqrt(max(1.0 + np.trace(T[:3, :3]), 0.0)) / 2.0
    x = (T[2, 1] - T[1, 2]) / (4 * w)
    y = (T[0, 2] - T[2, 0]) / (4 * w)
    z = (T[1, 0] - T[0, 1]) / (4 * w)
    return np.array([*T[:3, 3], w, x, y, z])


def test_the_turn_of_each_phase_is_measured_from_its_start():
    angles = np.array([0.0, 0.1, 0.3, 0.3, 0.25, 0.6])
    poses = np.column_stack([np.zeros((6, 3)), np.cos(angles / 2), np.zeros(6), np.zeros(6), np.sin(angles / 2)])
    turns = dict(phase_turns_rad(poses, ("approach", "mission", "retreat"), np.array([0, 0, 0, 1, 1, 2])))
    assert turns["approach"] == pytest.approx(0.3, abs=1e-12)
    assert turns["mission"] == pytest.approx(0.05, abs=1e-12)
    assert turns["retreat"] == 0.0


def test_inertial_targets_and_the_node_columns():
    pose = np.array([0.1, 0.0, -0.2, np.cos(0.3), 0.0, 0.0, np.sin(0.3)])
    target = Target(np.array([0.7, 0.1, 0.2]), np.array([0.0, 2.0, 0.0]))
    inertial = InertialTarget.of(pose, target)
    back = inertial.in_base(pose)
    np.testing.assert_allclose(back.p_base_tip, target.p_base_tip, atol=1e-15)
    np.testing.assert_allclose(back.k_base_tip, [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(inertial.p_tip, to_inertial(pose, target.p_base_tip), atol=1e-15)
    with pytest.raises(InvalidInputError, match="direction"):
        InertialTarget(np.zeros(3), np.zeros(3))

    class Node:
        def __init__(self, t):
            self.target = t

    names, values = FloatingTargets("inertial", NodeTargets(inertial.p_tip[None], inertial.k_tip[None])
                                    ).target_columns([Node(back)])
    assert names[:3] == ("target_base_x", "target_base_y", "target_base_z")
    assert names[6:9] == ("target_inertial_x", "target_inertial_y", "target_inertial_z")
    np.testing.assert_array_equal(values[0, 6:9], inertial.p_tip)
    names, values = FloatingTargets("base").target_columns([Node(target)])
    assert len(names) == 6 and names[0] == "target_base_x"
    with pytest.raises(InvalidInputError):
        NodeTargets(np.zeros((2, 3)), np.zeros((3, 3)))


def box_scene(radius_m: float = 0.0225) -> CollisionScene:
    env = EnvironmentSpec(primitives=(PrimitiveSpec("box", size_m=(0.2, 0.2, 0.2), pose=Pose((0.9, 0.0, 0.0))),),
                          clearance_margin_m=0.01)
    return CollisionScene(env, radius_m)


def test_a_moved_scene_measures_the_arm_where_the_base_is():
    scene = box_scene()
    chain = Chain(12, 0.15)
    arms = forward_kinematics(chain, np.zeros((1, 12))).p_base_points
    # the base moved 0.3 m towards the box: the straight arm (0.9 m, its tip at the box's centre) goes deeper
    near = MovedScene(scene, np.array([0.3, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(near.clearance_batch(arms), scene.clearance_batch(arms + [0.3, 0.0, 0.0]))
    assert MovedScene(None, identity_pose()).clearance_batch(arms)[0] == np.inf
    # the box around the obstacles seen from a turned base holds every corner of the box
    turn = np.array([0.0, 0.0, 0.0, np.cos(0.2), 0.0, 0.0, np.sin(0.2)])
    seen = MovedScene(scene, turn).bounds_m
    corners = np.array(np.meshgrid(*scene.bounds_m.T)).reshape(3, -1).T
    R = pose_matrix(turn)[:3, :3]
    in_base = corners @ R  # R^T x, row by row
    assert np.all(in_base >= seen[0] - 1e-12) and np.all(in_base <= seen[1] + 1e-12)


def test_a_drifting_scene_measures_each_arm_from_the_pose_of_the_nearest_reference_arm():
    scene = box_scene()
    chain = Chain(12, 0.15)
    q = np.linspace(0.0, 0.4, 5)[:, None] * np.ones((1, 12)) * np.array([0, 1] * 6)
    arms = forward_kinematics(chain, q).p_base_points
    poses = np.column_stack([np.linspace(0.0, 0.2, 5), np.zeros((5, 2)), np.ones(5), np.zeros((5, 3))])
    drifting = DriftingScene(scene, arms, poses)
    # an arm near reference arm k is measured from pose k
    nudged = forward_kinematics(chain, q + 1e-3).p_base_points
    expected = [MovedScene(scene, poses[k]).clearance_batch(nudged[k:k + 1])[0] for k in range(5)]
    np.testing.assert_allclose(drifting.clearance_batch(nudged), expected)
    assert drifting.clearance(nudged[3]) == pytest.approx(expected[3])


def test_a_followed_scene_measures_a_path_where_the_base_drifts_along_it(arm):
    chain, bodies = arm
    scene = box_scene()
    start = np.array([0.05, 0.0, 0.0, np.cos(0.1), 0.0, 0.0, np.sin(0.1)])
    followed = FollowedScene(scene, start, chain, bodies)
    path = np.linspace(0.0, 1.0, 161)[:, None] * np.array([0.0, 0.6] * 6)[None]  # every other joint to 0.6 rad
    # the poses along it, one Runge-Kutta step a sample, are those of the path integrated finely
    coeffs = np.zeros((4, 1, 12))
    coeffs[2, 0], coeffs[3, 0] = path[-1] - path[0], path[0]
    fine = path_motion(chain, bodies, PathPieces(np.array([0.0, 1.0]), coeffs), np.linspace(0.0, 1.0, 161), start)
    poses = followed.poses_along(path)
    assert pose_change(poses, fine.poses) < 1e-9 and fine.max_attitude_rad > 0.05
    np.testing.assert_array_equal(poses[0], start)
    assert pose_change(followed.after(start, path[0], path[-1])[None], fine.poses[-1:]) < 1e-6
    # each sample measured where the base is then, not where it started
    arms = forward_kinematics(chain, path).p_base_points
    np.testing.assert_allclose(followed.clearances_along(path), scene.clearance_batch(to_inertial(poses, arms)))
    assert np.max(np.abs(followed.clearances_along(path) - followed.clearance_batch(arms))) > 1e-3
    # the frames of the start and of a later pose, one way and back
    p = np.array([[0.3, -0.1, 0.2]])
    np.testing.assert_allclose(followed.from_start(poses[-1], followed.to_start(poses[-1], p)), p, atol=1e-15)
    np.testing.assert_allclose(to_inertial(start, followed.to_start(poses[-1], p)), to_inertial(poses[-1], p),
                               atol=1e-15)


def test_a_checker_of_a_followed_scene_finds_where_the_drift_blocks_a_path(arm):
    from hyperik.planning.motion_check import MotionChecker

    chain, bodies = arm
    env = EnvironmentSpec(primitives=(PrimitiveSpec("box", size_m=(0.2, 0.2, 0.2), pose=Pose((0.06, 0.46, 0.28))),),
                          clearance_margin_m=0.01)
    scene = CollisionScene(env, 0.0225)
    path = np.array([np.zeros(12), np.array([0.0, 0.6] * 6)])  # the tip ends 0.2 m above the box
    still = MotionChecker(chain, MovedScene(scene, identity_pose()), 0.01)
    followed = FollowedScene(scene, identity_pose(), chain, bodies)
    moving = MotionChecker(chain, followed, 0.01)
    assert moving.follows and not still.follows
    # clear where the base held still, into the box where it drifts as the arm bends
    assert still.first_blocked(path) is None and still.least_clearance_m(path) > 0.04
    blocked = moving.first_blocked(path)
    assert blocked is not None and blocked.segment == 0 and blocked.clearance_m < 0.01
    assert f"{1e3 * blocked.clearance_m:.2f} mm" in blocked.why  # what blocks it, seen from where the base is
    q_dense = np.linspace(0.0, 1.0, 241)[:, None] * path[1][None]
    assert moving.least_clearance_m(path) == pytest.approx(float(np.min(followed.clearances_along(q_dense))),
                                                           abs=1e-12)
    assert moving.least_clearance_m(path) < 0.0
    # a way the planners found (their edges checked from one pose) is kept only where clear along its way
    from hyperik.planning.transfer import _kept

    assert _kept(moving, path, path, False) is None
    assert _kept(still, path, path, False) is path
    clear_way = np.array([np.zeros(12), np.array([0.0, 0.1] * 6)])
    assert moving.first_blocked(clear_way) is None and _kept(moving, clear_way, clear_way, False) is clear_way


def test_the_start_pose_rounds_head_for_the_fixed_point_of_a_steady_contraction():
    """The poses the mission is settled from, round by round: on a linear contraction (the approach's end moving
    r times as far as its start), the extrapolated rounds reach the fixed point within 2e-9 in fewer rounds than
    taking each end as the next start; a gap that turns (no steady factor) is taken as it is."""
    from hyperik.planning.free_floating import START_TOLERANCE, _extrapolated

    fixed = np.array([0.05, -0.02, 0.01, *np.array([1.0, 0.02, -0.01, 0.03]) / np.linalg.norm([1.0, 0.02, -0.01, 0.03])])
    turn = np.diag([1.0, 0.9, 1.1, 1.0, 1.0, 0.95, 1.05])

    def end_of(start):  # where the approach leaves the base, settled from ``start``
        return fixed + 0.12 * turn @ (start - fixed)

    def rounds(step) -> int:
        start, gaps = identity_pose(), []
        for k in range(30):
            end = end_of(start)
            if pose_change(end[None], start[None]) < START_TOLERANCE:
                return k
            gaps.append(end - start)
            start = step(start, gaps)
        return 30

    plain = rounds(lambda start, gaps: start + gaps[-1])
    faster = rounds(_extrapolated)
    assert faster < plain <= 10
    # a gap that turns back is taken as it is, the quaternion kept a unit one
    start = identity_pose()
    gaps = [np.r_[0.01, 0, 0, 0, 0.01, 0, 0], np.r_[-0.005, 0.004, 0, 0, -0.004, 0, 0]]
    np.testing.assert_allclose(_extrapolated(start, gaps)[:3], start[:3] + gaps[-1][:3])
    assert abs(np.linalg.norm(_extrapolated(start, gaps)[3:]) - 1.0) < 1e-15
