"""Blocked nodes (hyperik.clearance.blocked, hyperik.clearance.refine): a node every modal backbone is blocked at
is cleared by the joint-space refinement, exactly on its pose and recorded as such; the refined arm keeps the
joint branch nearest the previous node; a pose no arm can reach clear fails at once with its reason; a node the
search clears is answered by the search alone; and `hyperik plan` plans the blocked mission."""

import json
from pathlib import Path

import numpy as np
import pytest

from hyperik.clearance.blocked import blocked_pose, refined_result
from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec
from hyperik.clearance.node import NodeProblem, _search, solve_node
from hyperik.clearance.refine import RefineSettings, refine
from hyperik.cli.main import main
from hyperik.errors import InvalidInputError
from hyperik.kinematics.arm_angles import group_parameters
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import IKParameters, Target
from hyperik.kinematics.result import MODAL_CLEARANCE, pose_errors
from hyperik.kinematics.solver import solve
from hyperik.mission.load import load_mission
from hyperik.planning.nodes import scene_of

MISSION = Path(__file__).parent / "data" / "blocked_node.yaml"
# The known clear arm of node 0 (the mission file says how it was built); node 1 has its first joint 4 deg on.
Q_CLEAR_DEG = np.array([-43.0, 74.3, 40.3, 10.5, -28.5, -47.3, -21.2, 59.3, -42.5, -13.5, -44.5, 42.9,
                        -39.9, -16.7, -57.4, 12.5, -9.7, 31.6, -61.6, -11.0, 7.2, 35.8, 85.0, 19.4])


@pytest.fixture(scope="module")
def blocked():
    mission = load_mission(MISSION)
    return mission, scene_of(mission), mission.search_settings()


@pytest.fixture(scope="module")
def node0(blocked):
    mission, scene, settings = blocked
    return solve_node(mission.chain, mission.nodes[0].target, scene, mission.ik, settings)


def test_the_blocked_node_has_a_clear_arm_by_construction(blocked):
    mission, scene, settings = blocked
    for node, turn in zip(mission.nodes, (0.0, 4.0)):
        q = np.radians(Q_CLEAR_DEG + np.eye(24)[0] * turn)
        assert max(pose_errors(mission.chain, node.target, q)) < 1e-8  # the file's targets, to 1e-9 rounding
        assert scene.clearance(forward_kinematics(mission.chain, q).p_base_points) >= settings.margin_m + 0.012


def test_refinement_clears_a_node_every_modal_backbone_blocks(blocked, node0):
    mission, scene, settings = blocked
    chain, target = mission.chain, mission.nodes[0].target
    # the default arm and the usual search end inside an obstacle
    assert node0.default_clearance_m < 0 and node0.search_clearance_m < 0
    # the refinement clears it, on the exact pose, inside the limits, and says so
    r = node0.result
    assert r.success and r.parameters.method == MODAL_CLEARANCE
    assert node0.clearance_m >= settings.margin_m and node0.refine_steps > 0
    points = forward_kinematics(chain, r.q_rad).p_base_points
    assert node0.clearance_m == scene.clearance(points)
    position, direction = pose_errors(chain, target, r.q_rad)
    assert position <= 1e-9 and direction <= 1e-9
    assert r.position_error_m == position and r.direction_error_rad == direction
    assert np.max(np.abs(r.q_rad)) <= chain.joint_limit_rad
    # psi and rho are measured on the refined arm
    layout = chain.layout
    psi, rho = group_parameters(points, np.full(layout.n_groups, np.nan), layout.top, chain.link_length_m)
    np.testing.assert_array_equal(r.parameters.psi_rad, psi)
    np.testing.assert_array_equal(r.parameters.rho, rho)
    assert np.all(np.isfinite(rho)) and np.all(rho <= 2.0 + 1e-12)
    assert r.parameters.to_dict()["method"] == "modal+clearance" and r.parameters.delta is None


def test_the_search_alone_ends_inside_the_panel(blocked):
    mission, scene, settings = blocked
    node = NodeProblem(mission.chain, mission.nodes[0].target, scene, mission.ik, settings, None, None, None)
    _, answer = _search(node, 0.0)
    assert answer.result.success and answer.clearance_m < 0
    assert "panel" in scene.worst(answer.result.p_base_points).against


def test_refine_holds_the_pose_and_raises_the_least_clearance(blocked):
    mission, scene, _ = blocked
    chain, target = mission.chain, mission.nodes[0].target
    start = solve(chain, target, mission.ik)
    assert start.success
    refined = refine(chain, target, scene, start.q_rad, RefineSettings(goal_m=0.03))
    points = forward_kinematics(chain, refined.q_rad).p_base_points
    assert refined.clearance_m == scene.clearance(points) and refined.start_clearance_m < refined.clearance_m
    assert max(pose_errors(chain, target, refined.q_rad)) <= 1e-12
    assert refined.accepted <= refined.steps <= RefineSettings(goal_m=0.03).max_steps
    with pytest.raises(InvalidInputError, match="trust_rad"):
        RefineSettings(goal_m=0.03, trust_rad=0.0)


def test_a_refined_arm_keeps_the_joint_branch_nearest_the_previous_node():
    # Beyond 90 deg limits both branches of a U-joint can lie inside them: (a, b) and (a - pi, pi - b).
    chain = Chain(12, 0.12, joint_limit_rad=np.radians(150))
    q = np.radians([10, 20, 100, 30, -15, 25, 5, -30, 20, 10, -10, 15])
    target = Target(forward_kinematics(chain, q).p_base_tip, forward_kinematics(chain, q).k_base_tip)
    modal = solve(chain, target, IKParameters())
    flipped = q.copy()
    flipped[2:4] = [q[2] - np.pi, np.pi - q[3]]  # U2 on its other branch (the joints beyond it follow)
    points = forward_kinematics(chain, q).p_base_points
    for previous in (q, flipped, None):
        result = refined_result(chain, target, q, modal, previous)
        assert result.success and result.parameters.method == MODAL_CLEARANCE
        np.testing.assert_allclose(result.p_base_points, points, atol=1e-12)  # the same arm
        near = flipped if previous is flipped else q
        np.testing.assert_allclose(result.q_rad[:4], near[:4], atol=1e-9)
    assert not np.allclose(refined_result(chain, target, q, modal, flipped).q_rad, q)


def _tool_at(point, direction=(1.0, 0.0, 0.0)):
    return Target(np.asarray(point, dtype=float), np.asarray(direction, dtype=float))


@pytest.mark.parametrize(
    ("point", "direction", "says"),
    [
        ((0.25, 0.1, 0.0), (1, 0, 0), "the tool point lies inside box 'panel'"),
        ((0.29, 0.1, 0.0), (-1, 0, 0), "nearer than the link radius and the margin"),
        ((0.35, 0.1, 0.0), (1, 0, 0), "the last link, fixed by the pose"),
    ],
)
def test_a_pose_no_arm_reaches_clear_fails_at_once_with_its_reason(blocked, point, direction, says):
    mission, scene, settings = blocked
    sol = solve_node(mission.chain, _tool_at(point, direction), scene, mission.ik, settings)
    assert not sol.success and sol.result.failure is Outcome.BLOCKED
    reason = sol.result.reason
    assert reason.startswith("blocked: ") and says in reason and "box 'panel'" in reason
    assert "try: move the target" in reason and "clearance_margin_m" in reason
    assert sol.evaluations == 0 and sol.backbones == 0  # nothing was searched


def test_a_clear_pose_is_not_blocked(blocked):
    mission, scene, settings = blocked
    assert blocked_pose(mission.chain, mission.nodes[0].target, scene, settings.margin_m) is None
    assert blocked_pose(mission.chain, _tool_at((0.45, 0.1, 0.0)), scene, settings.margin_m) is None


def test_a_node_the_search_clears_is_the_search_s_answer(blocked):
    mission, _, settings = blocked
    chain, target = mission.chain, mission.nodes[0].target
    far = CollisionScene(EnvironmentSpec(primitives=(PrimitiveSpec("sphere", radius_m=0.05,
                                                                   pose=Pose((0.0, 0.6, 0.6))),)), 0.02)
    sol = solve_node(chain, target, far, mission.ik, settings)
    _, alone = _search(NodeProblem(chain, target, far, mission.ik, settings, None, None, None), 0.0)
    assert sol.clearance_m >= settings.margin_m and sol.result.parameters.method == "modal"
    assert sol.refine_steps == 0 and sol.search_clearance_m == sol.clearance_m
    np.testing.assert_array_equal(sol.result.q_rad, alone.result.q_rad)
    assert sol.evaluations == alone.evaluations and sol.backbones == alone.backbones


def test_hyperik_plan_plans_the_blocked_mission(capsys, tmp_path):
    out = tmp_path / "plan"
    code = main(["plan", str(MISSION), "--out", str(out), "--no-report", "--quiet"])
    assert code == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and summary["inserted_nodes"] == 0
    assert summary["node_methods"] == ["modal+clearance", "modal+clearance"]
    assert summary["min_clearance_m"] >= summary["clearance_margin_m"]
    assert summary["max_position_error_m"] <= 1e-9 and summary["max_direction_error_rad"] <= 1e-9
    rows = (out / "nodes.csv").read_text().splitlines()
    head = rows[0].split(",")
    for row in rows[1:]:
        cells = dict(zip(head, row.split(",")))
        assert float(cells["clearance_m"]) >= 0.01 and float(cells["default_clearance_m"]) < 0
        assert all(cells[f"rho_{g}"] != "" for g in range(1, 7))  # measured on the refined arm
