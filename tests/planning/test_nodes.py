"""The node solves of a plan: why an arm less clear than the default one was chosen (issue 22)."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from hyperik.clearance.settings import SearchSettings
from hyperik.mission import load_mission
from hyperik.planning.nodes import default_note
from hyperik.planning.plan import plan_mission

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"
SETTINGS = SearchSettings(margin_m=0.01)  # cap 30 mm, 10 mm of clearance a radian of joint step


def _solution(chosen_m, default_m, q_chosen, q_default):
    arm = lambda q: SimpleNamespace(success=True, q_rad=np.array(q, dtype=float))
    return SimpleNamespace(result=arm(q_chosen), clearance_m=chosen_m, default_result=arm(q_default),
                           default_clearance_m=default_m)


def test_an_arm_as_clear_as_the_default_has_no_note():
    assert default_note(_solution(0.020, 0.021, [0, 0], [1, 0]), np.zeros(2), SETTINGS, lambda: False) == ""
    assert default_note(_solution(0.025, 0.020, [0, 0], [1, 0]), np.zeros(2), SETTINGS, lambda: False) == ""


def test_continuity_is_named_with_both_joint_steps_where_it_outweighs_the_clearance():
    # the default 12 mm clearer but 2 rad farther: 20 mm of continuity outweigh it
    note = default_note(_solution(0.013, 0.025, [0.1, 0], [2.1, 0]), np.zeros(2), SETTINGS, lambda: False)
    assert note == ("less clear than the default arm (25.0 mm): continuity: it is 2.10 rad of joint motion from the "
                    "previous node, this arm 0.10 rad, and the search counts 10 mm of clearance a radian")
    # 0.5 rad farther is only 5 mm: not continuity, the other terms
    other = default_note(_solution(0.013, 0.025, [0.1, 0], [0.6, 0]), np.zeros(2), SETTINGS, lambda: False)
    assert other.endswith("the search's other terms (the motion from the previous node, the base) scored it better")


def test_a_blocked_motion_to_the_default_and_the_cap_are_named():
    blocked = default_note(_solution(0.013, 0.025, [0, 0], [0, 0]), np.zeros(2), SETTINGS, lambda: True)
    assert blocked.endswith("the straight joint motion from the previous node to the default arm is blocked")
    capped = default_note(_solution(0.035, 0.060, [0, 0], [1, 0]), np.zeros(2), SETTINGS, lambda: False)
    assert capped.endswith("both are past the search's 30 mm cap, so the nearer arm in joint space is kept")


def test_the_users_24dof_node_says_why_its_arm_is_less_clear_than_the_default_in_nodes_csv(tmp_path):
    """Issue 22: node 1 of a 24-DOF mission among five primitives chose an arm far less clear than the default
    one (13.8 mm against 60 mm then), unexplained."""
    from hyperik.planning.output import write_plan
    from hyperik.report.plan_files import read_plan

    plan = plan_mission(load_mission(BENCHMARKS / "clutter_24dof.yaml"))
    assert plan.success, plan.reason
    noted = [n for n in plan.nodes if n.note]
    assert noted and all(n.clearance_m < n.default_clearance_m for n in noted)
    assert all(n.note.startswith(f"less clear than the default arm ({1e3 * n.default_clearance_m:.1f} mm): ")
               for n in noted)
    assert not [n for n in plan.nodes if not n.note and n.clearance_m < n.default_clearance_m - 0.002]
    out = write_plan(plan, tmp_path / "out", "x: 1\n", with_report=False)
    table = read_plan(out).nodes
    assert [t for t in table.note if t] == [n.note for n in noted]


def test_a_target_near_full_reach_gets_a_backbone_long_enough_to_reach_it(monkeypatch):
    """Clutter mission 12 (issue 19): node 0 of a 36-DOF arm, at 94% of its reach, failed at once, "curve
    length 1.193 m is shorter than the distance to the target": the mission's rho 1.7 made every backbone the
    solve tried too short.  The planner lengthens the backbone (rho up to 2) for such a node and plans it;
    nearer targets keep the mission's knobs."""
    from hyperik.kinematics.chain import Chain, forward_kinematics
    from hyperik.kinematics.parameters import (
        REACH_LENGTH_SLACK,
        IKParameters,
        Target,
        default_curve_length,
        reaching,
    )
    from hyperik.kinematics.solver import solve
    from hyperik.mission import load_mission_dict
    from hyperik.planning import nodes

    chain, knobs = Chain(36, 0.0765), IKParameters()
    p = np.array([1.2032930545788156, 0.4754526537763925, -0.049303168881560874])  # the mission's node 0
    k = np.array([0.660183250252625, 0.17972062095639552, -0.7292863460184399])
    distance = np.linalg.norm(p)
    assert 0.93 < distance / (18 * 0.0765) < 0.95 and default_curve_length(chain, knobs) < distance
    failed = solve(chain, Target(p, k), knobs)
    assert not failed.success and failed.reason.startswith("backbone: curve length 1.193 m is shorter than")
    longer = reaching(chain, knobs, p)
    assert longer.rho_target == longer.rho and 1.7 < longer.rho <= 2.0
    assert default_curve_length(chain, longer) >= REACH_LENGTH_SLACK * distance - 1e-12 or longer.rho == 2.0
    assert solve(chain, Target(p, k), longer).success
    assert reaching(chain, knobs, 0.5 * p) is knobs  # near: the mission's own
    assert reaching(chain, knobs, p * default_curve_length(chain, knobs) / distance) is knobs  # just reached
    near = forward_kinematics(chain, np.tile(np.radians([12.0, 0.0]), 18))
    data = {
        "name": "reach", "seed": 0,
        "manipulator": {"dof": 36, "link_length_m": 0.0765, "link_radius_m": 0.012, "joint_limit_deg": 90,
                        "max_joint_velocity_deg_s": 10, "max_joint_acceleration_deg_s2": 20},
        "trajectory": {"kind": "waypoints", "nodes": [
            {"t_s": 0, "position_m": p.tolist(), "direction": k.tolist()},
            {"t_s": 5, "position_m": near.p_base_tip.tolist(), "direction": near.k_base_tip.tolist()}]},
        "timing": {"mode": "toppra", "sample_hz": 20},
    }
    mission = load_mission_dict(data, "reach.yaml")
    plan = plan_mission(mission)
    assert plan.success, plan.reason
    first = plan.nodes[0].result
    assert first.position_error_m <= 1e-9 and first.direction_error_rad <= 1e-9
    monkeypatch.setattr(nodes, "reaching", lambda chain, params, p_base_tip: params)  # as before
    before = plan_mission(mission, seed_retries=0)
    assert not before.success and "curve length 1.193 m is shorter" in before.reason


def test_a_node_whose_modal_arms_all_pierce_a_panel_is_cleared_from_random_arms_or_fails_at_once(monkeypatch):
    """Clutter mission 2 (issue 19): at node 1 every modal arm, refined or not, kept a link through a thin
    panel (-35.0 mm: a link piercing a plate keeps its depth wherever it pierces, so no gradient leads it out),
    and the plan then spent 30 s in the transfer planner before failing between nodes 0 and 1.  Random arms
    projected onto the pose and refined clear it; without them, the plan fails at that node at once, naming
    the link and the panel."""
    from hyperik.clearance import blocked

    mission = load_mission(Path(__file__).resolve().parent.parent / "missions" / "pierced_panel_20dof.yaml")
    margin = mission.environment.clearance_margin_m
    plan = plan_mission(mission, seed_retries=0)
    assert plan.success, plan.reason
    node = plan.nodes[1]
    assert node.result.parameters.method == "joint+clearance" and node.clearance_m >= margin
    assert node.result.position_error_m <= 1e-9 and node.result.direction_error_rad <= 1e-9
    monkeypatch.setattr(blocked, "RANDOM_STARTS", 0)  # as before
    before = plan_mission(mission, seed_retries=0)
    assert not before.success and before.failed_node == 1 and before.connections == ()
    assert before.reason.startswith("mission node 1: blocked: link 6 of the clearest arm found is -35.0 mm from "
                                    "box 'panel 1' (margin 10 mm); try: move the target away from box 'panel 1'")
    assert len(before.reason) <= 200
