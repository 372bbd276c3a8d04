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
    assert default_note(_solution(0.020, 0.021, [0, 0], [1, 0]), np.zeros(2), SETTINGS, False) == ""
    assert default_note(_solution(0.025, 0.020, [0, 0], [1, 0]), np.zeros(2), SETTINGS, False) == ""


def test_continuity_is_named_with_both_joint_steps_where_it_outweighs_the_clearance():
    # the default 12 mm clearer but 2 rad farther: 20 mm of continuity outweigh it
    note = default_note(_solution(0.013, 0.025, [0.1, 0], [2.1, 0]), np.zeros(2), SETTINGS, False)
    assert note == ("less clear than the default arm (25.0 mm): continuity: it is 2.10 rad of joint motion from the "
                    "previous node, this arm 0.10 rad, and the search counts 10 mm of clearance a radian")
    # 0.5 rad farther is only 5 mm: not continuity, the other terms
    other = default_note(_solution(0.013, 0.025, [0.1, 0], [0.6, 0]), np.zeros(2), SETTINGS, False)
    assert other.endswith("the search's other terms (the motion from the previous node, the base) scored it better")


def test_a_blocked_motion_to_the_default_and_the_cap_are_named():
    blocked = default_note(_solution(0.013, 0.025, [0, 0], [0, 0]), np.zeros(2), SETTINGS, True)
    assert blocked.endswith("the straight joint motion from the previous node to the default arm is blocked")
    capped = default_note(_solution(0.035, 0.060, [0, 0], [1, 0]), np.zeros(2), SETTINGS, False)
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
