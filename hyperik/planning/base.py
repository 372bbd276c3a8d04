"""The base the arm rides on, as one strategy the planner calls (:class:`BaseStrategy`): the plan loop and
the phases know nothing of the base itself.

A plan carries its base's :class:`BaseMotion`: what the base adds to the plan's files.  :class:`FixedBase` is
a base fixed in the inertial frame; :class:`hyperik.planning.free_floating.FloatingBase` a free-floating
servicer's.  :func:`base_strategy` chooses by the mission.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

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


class BaseMotion(Protocol):
    """The base along a plan's K trajectory rows, as the plan's files record it."""

    def summary_block(self, mission: Mission) -> dict:
        """What the base adds to summary.json (its keys and values)."""

    def trajectory_columns(self, rows: int) -> tuple[tuple[str, ...], np.ndarray]:
        """The names of the columns the base adds to trajectory.csv and their values (``rows``, c)."""

    def target_columns(self, nodes) -> tuple[tuple[str, ...], np.ndarray]:
        """The names of the columns of the plan's nodes' targets in nodes.csv and their values (W, c)."""


class BaseStrategy(Protocol):
    """What the planner asks of the base."""

    searches: bool  # whether the base asks for a search at the nodes even without a scene to clear
    connects: bool  # whether its path check follows a path joined from parts (hyperik.planning.connections)
    transfer_attempts: int  # how often a transfer is planned, each against the scene the check before gave
    transfer_allowance_m: float  # how much more margin each further attempt at a transfer plans with

    def node_target(self, index: int, node: Node, previous: NodePlan | None) -> Target:
        """The base-frame target of a mission node (given in the inertial frame, perhaps)."""

    def inserted_target(self, left: NodePlan, right: NodePlan, t_s: float, circle: Circle | None) -> Target:
        """The base-frame target of a node inserted between two."""

    def node_scene(self, t_s: float):
        """The environment as the arm at a node sees it from its base."""

    def settled_plan(self, nodes: list, search, path: PathOf, failed: FailedOf) -> Plan:
        """The plan of the solved nodes."""

    def samples_in_environment(self, traj: TimedTrajectory, nodes: list, t_s: np.ndarray, points: np.ndarray,
                               tip: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The path check's samples moved to where the environment is."""

    def transfer_scene(self, phase: str, plan: Plan):
        """The scene a transfer is planned against."""

    def transfer_checked(self, phase: str, plan: Plan, transfer: Transfer, retime: Retime
                         ) -> tuple[Plan, Transfer, object]:
        """The plan, the transfer checked where the environment is, the scene a further attempt uses."""

    def joined(self, plan: Plan) -> Plan:
        """The plan joined from the approach, the mission and the retreat, finished."""

    def replan_from(self, plan: Plan):
        """Where the mission should be planned again from, or None."""

    def failed_motion(self, nodes: list) -> BaseMotion:
        """What a plan that failed before its motion was known records of the base."""


@dataclass(frozen=True)
class FixedBaseMotion:
    """A fixed base along a plan: it stays where it is, and adds nothing to the files."""

    def summary_block(self, mission: Mission) -> dict:
        return {}

    def trajectory_columns(self, rows: int) -> tuple[tuple[str, ...], np.ndarray]:
        return (), np.zeros((rows, 0))

    def target_columns(self, nodes) -> tuple[tuple[str, ...], np.ndarray]:
        return TARGET_COLUMNS, np.array([np.r_[n.target.p_base_tip, n.target.k_base_tip] for n in nodes]).reshape(-1, 6)


class FixedBase:
    """A base fixed in the inertial frame: all is where the mission gives it (``scene`` None: free space)."""

    searches = False
    connects = True
    transfer_attempts = 1
    transfer_allowance_m = 0.0

    def __init__(self, scene) -> None:
        self.scene = scene

    def node_target(self, index: int, node: Node, previous: NodePlan | None) -> Target:
        return node.target

    def inserted_target(self, left: NodePlan, right: NodePlan, t_s: float, circle: Circle | None) -> Target:
        return target_between(left.target, right.target, circle)

    def node_scene(self, t_s: float):
        return self.scene

    def settled_plan(self, nodes: list, search, path: PathOf, failed: FailedOf) -> Plan:
        """The path through ``nodes``; or failed at once where the search left a node below the margin."""
        if search is not None and self.scene is not None:
            from hyperik.planning.failure import blocked_node_failure

            for i, node in enumerate(nodes):
                if node.result.success and node.clearance_m < search.margin_m:
                    worst = self.scene.worst(node.result.p_base_points)
                    return failed(nodes, blocked_node_failure(nodes, i, worst, search.margin_m), i)
        return path(nodes)

    def samples_in_environment(self, traj: TimedTrajectory, nodes: list, t_s: np.ndarray, points: np.ndarray,
                               tip: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return points, tip, ends

    def transfer_scene(self, phase: str, plan: Plan):
        return self.scene

    def transfer_checked(self, phase: str, plan: Plan, transfer: Transfer, retime: Retime
                         ) -> tuple[Plan, Transfer, object]:
        return plan, transfer, self.scene

    def joined(self, plan: Plan) -> Plan:
        return plan

    def replan_from(self, plan: Plan):
        return None

    def failed_motion(self, nodes: list) -> BaseMotion:
        return FixedBaseMotion()


def target_between(left: Target, right: Target, circle: Circle | None) -> Target:
    """Half way between two targets: along the circle's arc where the mission is a circle."""
    return Target(point_between(left.p_base_tip, right.p_base_tip, 0.5, circle),
                  slerp(left.k_base_tip, right.k_base_tip, 0.5))


def base_strategy(mission: Mission, scene, start=None) -> BaseStrategy:
    """The base strategy of ``mission``; ``start`` where an earlier round asked it to start from, or None."""
    if mission.mass is None:
        return FixedBase(scene)
    from hyperik.planning.free_floating import FloatingBase

    return FloatingBase(mission, scene, start)
