"""A failed plan's line: short, numbered by the mission's nodes, with what to try (issue 22)."""

from types import SimpleNamespace

import numpy as np
import pytest

from hyperik.clearance.collision import ClearanceReport
from hyperik.planning.failure import (
    CLEARANCE,
    DEVIATION,
    JOINT_LIMIT,
    LINE_CHARS,
    Failure,
    bounded,
    inserted_failure,
    node_failure,
    node_name,
    path_failure,
    span,
    transfer_failure,
)
from hyperik.planning.path_check import BadSegment


def nodes_of(*sources):
    """Stand-ins for a plan's nodes: only their mission index counts here (None: inserted)."""
    return [SimpleNamespace(source_index=s) for s in sources]


# mission nodes 0..3; 3 nodes inserted between 0 and 1, one between 2 and 3
NODES = nodes_of(0, None, None, None, 1, 2, None, 3)


def strut(clearance_m, t_s=5.49):
    return BadSegment(CLEARANCE, clearance_m, 0.01, t_s, near=ClearanceReport(clearance_m, 10, "truss strut 17"))


def test_inserted_nodes_are_named_between_the_mission_nodes():
    assert [node_name(NODES, i) for i in (0, 2, 4, 6, 7)] == [
        "mission node 0", "the node inserted between mission nodes 0 and 1", "mission node 1",
        "the node inserted between mission nodes 2 and 3", "mission node 3"]
    assert [span(NODES, i) for i in (0, 3, 4, 5, 6)] == [
        "between mission nodes 0 and 1", "between mission nodes 0 and 1", "between mission nodes 1 and 2",
        "between mission nodes 2 and 3", "between mission nodes 2 and 3"]


def test_the_issues_failure_is_one_short_line_numbered_by_mission_nodes():
    # the issue's plan: a node inside a strut, 40-odd segments still too close after the rounds of insertion
    nodes = nodes_of(0, *[None] * 40, 1, 2, 3)
    bad = {i: strut(-0.001 * i, t_s=2.4 + 0.1 * i) for i in range(2, 41)}
    failure = path_failure(nodes, bad, " in 6 rounds")
    line = failure.line
    assert len(line) <= LINE_CHARS and "\n" not in line, line
    assert line.startswith("the path between mission nodes 0 and 1: link 10 cuts 40.0 mm into truss strut 17")
    assert "40 nodes inserted in 6 rounds" in line and "; try: move mission node 0 or 1 away from truss strut 17" in line
    assert "plan node" not in line and "between nodes" not in line
    # the whole account is kept: every bad segment, with the plan's own node numbers beside
    assert failure.details.count("between mission nodes 0 and 1 (plan nodes") == len(bad)
    assert "(plan nodes 40 and 41): clearance -40.00 mm < margin 10.00 mm at t = 6.400 s" in failure.details


def test_the_worst_span_is_told_and_the_others_counted():
    bad = {0: BadSegment(DEVIATION, 0.031, 0.02, 1.0), 4: strut(0.004), 6: strut(0.002)}
    line = path_failure(NODES, bad, " in 6 rounds").line
    assert line.startswith("the path between mission nodes 2 and 3: link 10 is 2.0 mm from truss strut 17")
    # (the advice's other alternatives, adding a node or lowering the margin, left out where they do not fit)
    assert line.endswith("(margin 10 mm) (1 node inserted in 6 rounds; 2 more bad spans); try: move mission node 2 "
                         "or 3 away from truss strut 17")
    deviation = path_failure(NODES, {4: BadSegment(DEVIATION, 0.031, 0.02, 1.0)}, " in 6 rounds").line
    assert deviation == ("the path between mission nodes 1 and 2: the tool strays 31.0 mm from its path (allowed "
                         "20.0 mm) (0 nodes inserted in 6 rounds); try: add nodes between them, or raise "
                         "trajectory.max_path_deviation_m")
    joint = path_failure(NODES, {5: BadSegment(JOINT_LIMIT, np.radians(90.5), np.radians(90), 1.0, joint=7)},
                         " in 6 rounds").line
    assert "joint 7 overshoots its 90 deg limit by 0.50 deg" in joint and "raise manipulator.joint_limit_deg" in joint
    own = path_failure(NODES, {5: BadSegment(CLEARANCE, 0.003, 0.01, 1.0, near=ClearanceReport(0.003, 9, "link 3"))},
                       " in 6 rounds").line
    assert "link 9 is 3.0 mm from link 3" in own and "so that the arm folds less" in own


def test_an_inserted_node_without_solution_is_placed_between_mission_nodes():
    reason = ("joint limit: joint 7 (U4) needs 95.20 deg, beyond the 90 deg limit; try: allow a larger joint "
              "limit (at least 96 deg), or turn the tool direction or move the target so that the arm bends less")
    failure = inserted_failure(NODES, 5, strut(0.002), reason)
    assert len(failure.line) <= LINE_CHARS
    assert failure.line.startswith("a node inserted between mission nodes 2 and 3 has no solution (joint limit: ")
    assert "; try: move mission node 2 or 3 away from truss strut 17" in failure.line
    assert reason in failure.details and "plan nodes 5 and 6" in failure.details


def test_a_long_reason_keeps_its_first_advice():
    reason = ("joint limit: joint 7 (U4) needs 95.20 deg, beyond the 90 deg limit; try: allow a larger joint "
              "limit (at least 96 deg), or turn the tool direction or move the target so that the arm bends less "
              "there")
    failure = node_failure(nodes_of(0, 1, 2), 1, reason)
    assert failure.line == ("mission node 1: joint limit: joint 7 (U4) needs 95.20 deg, beyond the 90 deg limit; "
                            "try: allow a larger joint limit (at least 96 deg)")
    assert failure.details == f"mission node 1: {reason}"
    long = bounded("x" * 400 + "; try: " + "y" * 300)
    assert len(long) <= LINE_CHARS and "; try: " in long and long.endswith("...")
    assert bounded("  a short\nline ") == "a short line"


def test_a_transfer_failure_says_what_to_try():
    reason = ("the straight joint motion is blocked (link 3 against truss strut 2: clearance -4.10 mm), the guided "
              "retreat does not get out, and RRTConnect found no clear path in 30 s of CPU time (seed 0, 3 tries "
              "with seeds 0 to 2, 123456 configurations checked)")
    failure = transfer_failure("approach", "trajectory.start", "mission node 0", reason)
    assert len(failure.line) <= LINE_CHARS
    assert failure.line.startswith("the approach between trajectory.start and mission node 0: the straight joint")
    assert "(link 3 against truss strut 2: clearance -4.10 mm)" in failure.line
    assert failure.line.endswith("; try: a longer trajectory.transfer_time_limit_s")
    assert failure.details == f"the approach between trajectory.start and mission node 0: {reason}"


def test_a_failure_line_is_short_and_one_line():
    with pytest.raises(ValueError, match="one line"):
        Failure("x" * (LINE_CHARS + 1), "")
    with pytest.raises(ValueError, match="one line"):
        Failure("a\nb", "")
