"""Nodes connected through clutter: a segment whose joint path runs through an obstacle between two clear nodes
is travelled by the transfer planner; the runs of nodes and the connections joined into one trajectory."""

from __future__ import annotations

import numpy as np
import pytest

from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import IKParameters, Target
from hyperik.kinematics.solver import solve
from hyperik.mission.load import load_mission_dict
from hyperik.planning.motion_check import MotionChecker
from hyperik.planning.nodes import scene_of
from hyperik.planning.output import summary
from hyperik.planning.plan import plan_mission
from hyperik.planning.timing import time_parameterize
from hyperik.planning.trajectory import at_rest, evaluate, join

CHAIN = Chain(16, 0.1, np.pi / 2)
Q_A = np.radians([0, 30, 10, 0, 0, 20, 20, 0, 0, 10, -20, 0, 0, 10, 10, 0])
Q_B = np.radians([0, -30, -10, 20, 0, -20, 20, 10, 0, -10, 20, 0, 10, 0, 10, 0])


def _blocked_segment(**trajectory) -> dict:
    """Two nodes whose plain solutions are clear by 60 mm, and a sphere (a tank) where the straight joint motion
    between those solutions passes: 100 mm deep at the middle of the motion."""
    targets = [forward_kinematics(CHAIN, q) for q in (Q_A, Q_B)]
    first = solve(CHAIN, Target(targets[0].p_base_tip, targets[0].k_base_tip), IKParameters())
    second = solve(CHAIN, Target(targets[1].p_base_tip, targets[1].k_base_tip), IKParameters(),
                   q_reference=first.q_rad)
    middle = forward_kinematics(CHAIN, 0.5 * (first.q_rad + second.q_rad)).p_base_points[5]
    return {
        "name": "segment-through-a-tank", "seed": 0,
        "manipulator": {"dof": 16, "link_length_m": 0.1, "link_radius_m": 0.02, "joint_limit_deg": 90,
                        "max_joint_velocity_deg_s": 20, "max_joint_acceleration_deg_s2": 40},
        "environment": {"primitives": [{"kind": "sphere", "radius_m": 0.08, "origin_m": middle.tolist(),
                                        "name": "tank"}], "clearance_margin_m": 0.01},
        "trajectory": {"kind": "waypoints", **trajectory, "nodes": [
            {"t_s": 0, "position_m": targets[0].p_base_tip.tolist(), "direction": targets[0].k_base_tip.tolist()},
            {"t_s": 5, "position_m": targets[1].p_base_tip.tolist(), "direction": targets[1].k_base_tip.tolist()},
        ]},
        "timing": {"mode": "toppra", "sample_hz": 20},
    }


@pytest.fixture(scope="module")
def connected():
    mission = load_mission_dict(_blocked_segment(), "segment.yaml")
    return mission, plan_mission(mission)


def test_the_straight_motion_between_the_two_clear_nodes_runs_through_the_tank():
    mission = load_mission_dict(_blocked_segment(), "segment.yaml")
    checker = MotionChecker(mission.chain, scene_of(mission), 0.01)
    ends = [solve(mission.chain, n.target, mission.ik).q_rad for n in mission.nodes]
    assert checker.clear(np.array(ends)).all()
    blocked = checker.first_blocked(np.array(ends))
    assert blocked is not None and "tank" in blocked.why
    assert checker.least_clearance_m(np.array(ends)) < -0.05


def test_a_segment_through_an_obstacle_between_two_clear_nodes_is_connected(connected):
    mission, plan = connected
    assert plan.success, plan.reason
    assert [c.left for c in plan.connections] == [0] and plan.connections[0].transfer.found
    assert not any(n.inserted for n in plan.nodes)
    traj = plan.trajectory
    # the nodes' rows are the nodes' configurations exactly, the first and last rows among them
    np.testing.assert_array_equal(traj.q_rad[traj.node_rows], [n.result.q_rad for n in plan.nodes])
    assert traj.node_rows[0] == 0 and traj.node_rows[-1] == traj.t_s.size - 1
    # clear by the margin and within the limits on samples ten times denser than the planner's own check
    t = np.linspace(traj.t_s[0], traj.t_s[-1], 20 * traj.t_s.size)
    q = evaluate(traj, t)[0]
    checker = MotionChecker(mission.chain, scene_of(mission), mission.environment.clearance_margin_m)
    assert checker.clear(q).all()
    assert plan.min_clearance_dense_m >= 0.01
    assert traj.max_velocity_ratio <= 1.0 + 1e-9 and traj.max_acceleration_ratio <= 1.0 + 1e-9
    block = summary(plan)["connections"]
    assert len(block) == 1 and block[0]["between_nodes"] == [0, 1] and block[0]["found"]


def test_a_connected_plan_is_the_same_when_planned_again(connected):
    mission, plan = connected
    again = plan_mission(mission)
    np.testing.assert_array_equal(again.trajectory.q_rad, plan.trajectory.q_rad)
    assert again.connections[0].transfer.seed == plan.connections[0].transfer.seed


def test_with_a_path_deviation_limit_the_segment_is_mended_by_inserted_nodes_not_connected():
    mission = load_mission_dict(_blocked_segment(max_path_deviation_m=0.5), "segment.yaml")
    plan = plan_mission(mission)
    assert plan.connections == ()
    assert plan.success or "between mission nodes" in plan.reason


def test_runs_of_nodes_and_connections_join_with_the_runs_nodes():
    vmax, amax = np.full(3, 1.0), np.full(3, 2.0)
    run = time_parameterize(np.array([[0.0, 0, 0], [0.5, 0.2, 0], [1.0, 0, 0]]), vmax, amax, 20.0)
    link = time_parameterize(np.array([[1.0, 0, 0], [1.0, 1.0, 0]]), vmax, amax, 20.0)
    rest = at_rest(np.array([1.0, 1.0, 0]), vmax, amax)
    joined, part = join([run, link, rest], (0, 2))
    assert joined.node_times_s.size == 4
    np.testing.assert_array_equal(joined.q_rad[joined.node_rows], [[0, 0, 0], [0.5, 0.2, 0], [1, 0, 0], [1, 1, 0]])
    assert joined.node_rows[-1] == joined.t_s.size - 1 and part[-1] == 2
    assert joined.duration_s == pytest.approx(run.duration_s + link.duration_s)
    assert np.all(np.diff(joined.t_s) > 0)
    with pytest.raises(Exception, match="main"):
        join([run, link], (1, 0))


def test_a_trial_whose_motion_from_the_previous_node_crosses_the_tank_costs_its_shortfall():
    from hyperik.planning.nodes import STEP_WEIGHT, StepCost

    mission = load_mission_dict(_blocked_segment(), "segment.yaml")
    scene = scene_of(mission)
    first, second = (solve(mission.chain, n.target, mission.ik).q_rad for n in mission.nodes)
    cost = StepCost(mission.chain, scene, first, 0.01)
    blocked, clear = cost(np.array([second, first + 0.01]), np.zeros(2))
    assert clear == 0.0
    least = MotionChecker(mission.chain, scene, 0.01).least_clearance_m(np.array([first, second]))
    # sampled at STEP_SAMPLES points, the shortfall is at most the dense one and of its size
    assert 0.5 * STEP_WEIGHT * (0.01 - least) < blocked <= STEP_WEIGHT * (0.01 - least) + 1e-12
    # measured capped at the margin, the shortfall is the exactly measured samples' to the bit
    samples = first + (second - first) * cost.u[:, None]
    exact = scene.clearance_batch(forward_kinematics(mission.chain, samples).p_base_points).min()
    assert blocked == STEP_WEIGHT * max(0.01 - exact, 0.0)


def test_with_the_search_on_a_node_whose_motion_is_blocked_either_way_keeps_its_answer_and_is_connected():
    data = _blocked_segment()
    data["optimize"] = {"clearance": True, "variables": ["psi", "rho"], "seed": 0, "max_evaluations": 1500}
    plan = plan_mission(load_mission_dict(data, "segment.yaml"))
    assert plan.success and [c.left for c in plan.connections] == [0]
    assert all(n.clearance_m >= 0.01 for n in plan.nodes)
