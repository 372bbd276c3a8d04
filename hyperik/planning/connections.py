"""Nodes connected through clutter.

Where the mission leaves the tool's path between two nodes free (no ``max_path_deviation_m``) and is timed
time-optimally, a segment whose timed joint path comes below the clearance margin (or past a joint limit) is
not mended by inserting nodes on the straight Cartesian line between its nodes, which may run through an
obstacle: the two nodes' configurations are connected by the transfer planner instead
(:func:`hyperik.planning.phases.timed_transfer`: the straight joint motion, else the guided retreat, else
RRTConnect; shortened, timed and checked densely), as the approach and the retreat are.  The mission's
trajectory is then timed in runs of nodes (one time-optimal spline through each run) joined by their
connections (:func:`timed_runs`): the arm comes to rest at both ends of a connection.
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
    """Whether the plan's bad segments are connected (the mission's path between nodes free, its timing
    time-optimal, its base one that follows a joined path) rather than mended by inserted nodes."""
    mission = solver.mission
    return mission.max_path_deviation_m is None and mission.timing.mode == "toppra" and solver.base.connects


def connect(solver: NodeSolver, nodes: list[NodePlan], left: int) -> Connection:
    """The connection of plan nodes ``left`` and ``left + 1`` (its transfer not ``found`` where the planner
    finds no clear path or cannot time it, with the reason)."""
    from hyperik.planning.phases import timed_transfer  # (and OMPL: a plan that connects nodes imports them)
    from hyperik.planning.sampling import SamplingSettings

    mission = solver.mission
    sampling = SamplingSettings(time_limit_s=mission.transfer_time_limit_s, seed=mission.seed)
    q_from, q_to = nodes[left].result.q_rad, nodes[left + 1].result.q_rad
    # planned from the left node (the planner's "node") to the right one (its "outside" configuration)
    return Connection(left, timed_transfer(solver, PHASE, q_to, q_from, sampling))


def timed_runs(mission: Mission, nodes: list[NodePlan], connections: dict[int, Connection]) -> TimedTrajectory:
    """The mission's trajectory through ``nodes``: each run of nodes between connections timed by one
    time-optimal spline (a run of one node: the arm at rest there), the runs joined by the connections'
    trajectories, the nodes' rows those of the runs."""
    n = mission.chain.dof
    vmax = np.full(n, mission.max_joint_velocity_rad_s)
    amax = np.full(n, mission.max_joint_acceleration_rad_s2)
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
