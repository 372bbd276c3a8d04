"""The base the arm rides on, as one strategy the planner calls (:class:`BaseStrategy`, a base fixed in the
inertial frame; :class:`hyperik.planning.free_floating.FloatingBase`, a free-floating servicer's): the plan
loop and the phases know nothing of the base itself.  A plan carries its base's :class:`BaseMotion`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hyperik.kinematics.parameters import Target
from hyperik.planning.path_geometry import Circle, point_between, slerp
from hyperik.report.plan_files import TARGET_COLUMNS

if TYPE_CHECKING:
    from hyperik.mission import Mission
    from hyperik.mission.model import Node
    from hyperik.planning.failure import Failure
    from hyperik.planning.result import NodePlan, Plan
    from hyperik.planning.trajectory import TimedTrajectory
    from hyperik.planning.transfer import Transfer

PathOf = Callable[[list], "Plan"]  # times and checks the solved nodes (inserting nodes where needed)
FailedOf = Callable[[list, "str | Failure", "int | None"], "Plan"]  # the plan of a failure: nodes, why, node
Retime = Callable[["Transfer", np.ndarray], "Transfer"]  # a transfer with its node end moved to joints, retimed


@dataclass(frozen=True)
class BaseMotion:
    """The base along a plan's K trajectory rows, as the plan's files record it; this one, a fixed base's,
    stays where it is and adds nothing to the files."""

    def summary_block(self, mission: Mission) -> dict:
        """What the base adds to summary.json (its keys and values)."""
        return {}

    def trajectory_columns(self, rows: int) -> tuple[tuple[str, ...], np.ndarray]:
        """The names of the columns the base adds to trajectory.csv and their values (``rows``, c)."""
        return (), np.zeros((rows, 0))

    def target_columns(self, nodes) -> tuple[tuple[str, ...], np.ndarray]:
        """The names of the columns of the plan's nodes' targets in nodes.csv and their values (W, c)."""
        return TARGET_COLUMNS, np.array([np.r_[n.target.p_base_tip, n.target.k_base_tip] for n in nodes]).reshape(-1, 6)


class BaseStrategy:
    """What the planner asks of the base, answered here for a base fixed in the inertial frame: all is where
    the mission gives it (``scene`` None: free space)."""

    searches = False  # whether the base asks for a search at the nodes even without a scene to clear
    connects = True  # whether its path check follows a path joined from parts (hyperik.planning.connections)
    transfer_attempts = 1  # how often a transfer is planned, each against the scene the check before gave
    transfers_apart = True  # whether the retreat may be planned beside the approach (neither moves the mission)
    transfer_allowance_m = 0.0  # how much more margin each further attempt at a transfer plans with

    def __init__(self, scene) -> None:
        self.scene = scene

    def node_target(self, index: int, node: Node, previous: NodePlan | None) -> Target:
        """The base-frame target of a mission node (given in the inertial frame, perhaps)."""
        return node.target

    def inserted_target(self, left: NodePlan, right: NodePlan, t_s: float, circle: Circle | None) -> Target:
        """The base-frame target of a node inserted between two."""
        return target_between(left.target, right.target, circle)

    def node_scene(self, t_s: float):
        """The environment as the arm at a node sees it from its base."""
        return self.scene

    def settled_plan(self, nodes: list, search, path: PathOf, failed: FailedOf) -> Plan:
        """The plan of the solved ``nodes``: their path; or failed at once where the search left a node below
        the margin."""
        if search is not None and self.scene is not None:
            from hyperik.planning.failure import blocked_node_failure

            for i, node in enumerate(nodes):
                if node.result.success and node.clearance_m < search.margin_m:
                    worst = self.scene.worst(node.result.p_base_points)
                    return failed(nodes, blocked_node_failure(nodes, i, worst, search.margin_m), i)
        return path(nodes)

    def samples_in_environment(self, traj: TimedTrajectory, nodes: list, t_s: np.ndarray, points: np.ndarray,
                               tip: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The path check's samples moved to where the environment is."""
        return points, tip, ends

    def transfer_scene(self, phase: str, plan: Plan):
        """The scene a transfer is planned against."""
        return self.scene

    def transfer_unfound(self, phase: str, plan: Plan, scene) -> object | None:
        """The scene to plan a transfer against again where none was found against ``scene``, or None: the
        failure stands."""
        return None

    def transfer_checked(self, phase: str, plan: Plan, transfer: Transfer, retime: Retime
                         ) -> tuple[Plan, Transfer, object]:
        """The plan, the transfer checked where the environment is, the scene a further attempt uses."""
        return plan, transfer, self.scene

    def joined(self, plan: Plan) -> Plan:
        """The plan joined from the approach, the mission and the retreat, finished."""
        return plan

    def replan_from(self, plan: Plan):
        """Where the mission should be planned again from, or None (here: never)."""

    def failed_motion(self, nodes: list) -> BaseMotion:
        """What a plan that failed before its motion was known records of the base."""
        return BaseMotion()


def target_between(left: Target, right: Target, circle: Circle | None) -> Target:
    """Half way between two targets: along the circle's arc where the mission is a circle."""
    return Target(point_between(left.p_base_tip, right.p_base_tip, 0.5, circle),
                  slerp(left.k_base_tip, right.k_base_tip, 0.5))


def base_strategy(mission: Mission, scene, start=None) -> BaseStrategy:
    """The base strategy of ``mission``; ``start`` where an earlier round asked it to start from, or None."""
    if mission.mass is None:
        return BaseStrategy(scene)
    from hyperik.planning.free_floating import FloatingBase

    return FloatingBase(mission, scene, start)
