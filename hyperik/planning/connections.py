"""Nodes connected through clutter: where the mission leaves the tool's path between nodes free (no
``max_path_deviation_m``) and is timed time-optimally, a bad segment is connected by the transfer planner
(:func:`hyperik.planning.phases.timed_transfer`) rather than mended by nodes inserted on the straight line
between its nodes, which may run through an obstacle.  The trajectory is then timed in runs of nodes joined by
their connections, at rest at both ends of each (:func:`timed_runs`).
"""

from __future__ import annotations

import numpy as np

from hyperik.mission import Mission
from hyperik.planning.nodes import NodeSolver
from hyperik.planning.result import Connection, NodePlan
from hyperik.planning.timing import time_parameterize
from hyperik.planning.trajectory import TimedTrajectory, at_rest, join

PHASE = "connection"  # the name a connection's transfer carries


def connects(solver: NodeSolver) -> bool:
    """Whether the plan's bad segments are connected rather than mended by inserted nodes."""
    mission = solver.mission
    return mission.max_path_deviation_m is None and mission.timing.mode == "toppra" and solver.base.connects


def connect(solver: NodeSolver, nodes: list[NodePlan], left: int) -> Connection:
    """The connection of plan nodes ``left`` and ``left + 1`` (not ``found``, with the reason)."""
    from hyperik.planning.phases import timed_transfer  # (and OMPL: a plan that connects nodes imports them)

    q_from, q_to = nodes[left].result.q_rad, nodes[left + 1].result.q_rad
    # planned from the left node (the planner's "node") to the right one (its "outside" configuration)
    return Connection(left, timed_transfer(solver, PHASE, q_to, q_from))


def joint_limits(mission: Mission) -> tuple[np.ndarray, np.ndarray]:
    """The mission's joint velocity (rad/s) and acceleration (rad/s^2) limits, (n,) each."""
    n = mission.chain.dof
    return np.full(n, mission.max_joint_velocity_rad_s), np.full(n, mission.max_joint_acceleration_rad_s2)


def timed_runs(mission: Mission, nodes: list[NodePlan], connections: dict[int, Connection]) -> TimedTrajectory:
    """The trajectory through ``nodes``: each run between connections timed by one spline, joined by them."""
    vmax, amax = joint_limits(mission)
    q = np.array([node.result.q_rad for node in nodes])
    cuts = sorted(connections)
    starts = [0] + [i + 1 for i in cuts]
    ends = [i + 1 for i in cuts] + [len(nodes)]
    parts: list[TimedTrajectory] = []
    runs: list[int] = []
    for k, (a, b) in enumerate(zip(starts, ends, strict=True)):
        runs.append(len(parts))
        parts.append(time_parameterize(q[a:b], vmax, amax, mission.timing.sample_hz, "toppra") if b - a > 1
                     else at_rest(q[a], vmax, amax))
        if k < len(cuts):
            parts.append(connections[cuts[k]].transfer.trajectory)
    return join(parts, tuple(runs))[0]
