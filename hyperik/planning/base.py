"""The base the arm rides on, as one strategy that the planner calls.

The plan loop (:mod:`hyperik.planning.plan`) asks a base strategy, and knows nothing of the base itself:

- :meth:`~BaseStrategy.node_target`: the base-frame target of a mission node (a free-floating base's nodes may
  be given in the inertial frame);
- :meth:`~BaseStrategy.inserted_target`: the base-frame target of a node inserted between two;
- :meth:`~BaseStrategy.node_scene`: the environment as the arm at a node sees it from its base;
- :meth:`~BaseStrategy.settled_plan`: the plan of the solved nodes (a free-floating base settles inertial
  targets and quiets the base around the path's timing and check first);
- :meth:`~BaseStrategy.samples_in_environment`: the path check's samples moved to where the environment is;
- for the approach and the retreat (:mod:`hyperik.planning.phases`): :meth:`~BaseStrategy.transfer_scene`, the
  scene a transfer is planned against, :meth:`~BaseStrategy.transfer_checked`, the check of a timed transfer in
  the environment's frame (a floating base first makes the mission start where the approach leaves it), and
  the scene a further attempt plans against (``transfer_attempts`` in all), and :meth:`~BaseStrategy.joined`,
  the plan joined from the three;
- :meth:`~BaseStrategy.replan_from`: where the base asks for the mission to be planned again from (a
  free-floating base, when the approach left it too far from where the mission's nodes were searched);
- :meth:`~BaseStrategy.failed_motion`: what a plan that failed before its motion was known records of the base.

A plan carries its base's :class:`BaseMotion` along its rows: what the base adds to the plan's files.
:class:`FixedBase` is a base fixed in the inertial frame; :class:`hyperik.planning.free_floating.FloatingBase`
is a free-floating servicer's.  :func:`base_strategy` chooses by the mission.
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
    """What the planner asks of the base (see the module's docstring)."""

    searches: bool  # whether the base asks for a search at the nodes even without a scene to clear
    connects: bool  # whether its path check follows a path joined from parts (hyperik.planning.connections)
    transfer_attempts: int  # how often a transfer is planned, each against the scene the check before gave
    transfer_allowance_m: float  # how much more margin each further attempt at a transfer plans with

    def node_target(self, index: int, node: Node, previous: NodePlan | None) -> Target: ...

    def inserted_target(self, left: NodePlan, right: NodePlan, t_s: float, circle: Circle | None) -> Target: ...

    def node_scene(self, t_s: float): ...

    def settled_plan(self, nodes: list, search, path: PathOf, failed: FailedOf) -> Plan: ...

    def samples_in_environment(self, traj: TimedTrajectory, nodes: list, t_s: np.ndarray, points: np.ndarray,
                               tip: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def transfer_scene(self, phase: str, plan: Plan): ...

    def transfer_checked(self, phase: str, plan: Plan, transfer: Transfer, retime: Retime
                         ) -> tuple[Plan, Transfer, object]: ...

    def joined(self, plan: Plan) -> Plan: ...

    def replan_from(self, plan: Plan): ...

    def failed_motion(self, nodes: list) -> BaseMotion: ...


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
    """A base fixed in the inertial frame: the nodes' targets, the scene and the path's samples are where the
    mission gives them.  ``scene`` is the mission's collision scene (None in free space)."""

    searches = False
    connects = True
    transfer_attempts = 1
    transfer_allowance_m = 0.0

    def __init__(self, scene) -> None:
        self.scene = scene

    def node_target(self, index: int, node: Node, previous: NodePlan | None) -> Target:
        return node.target

    def inserted_target(self, left: NodePlan, right: NodePlan, t_s: float, circle: Circle | None) -> Target:
        """Half way between the neighbours' targets: along the circle's arc where the mission is a circle."""
        return Target(point_between(left.target.p_base_tip, right.target.p_base_tip, 0.5, circle),
                      slerp(left.target.k_base_tip, right.target.k_base_tip, 0.5))

    def node_scene(self, t_s: float):
        return self.scene

    def settled_plan(self, nodes: list, search, path: PathOf, failed: FailedOf) -> Plan:
        """The path through ``nodes``; or, where the clearance search left a mission node below the margin, the
        plan failed there at once (the scene is where the node saw it: no path through that arm is clear)."""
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
        """The mission's scene: the base stays where it is."""
        return self.scene

    def transfer_checked(self, phase: str, plan: Plan, transfer: Transfer, retime: Retime
                         ) -> tuple[Plan, Transfer, object]:
        """The plan and the transfer as its timing checked it (against the mission's scene, where the
        environment is)."""
        return plan, transfer, self.scene

    def joined(self, plan: Plan) -> Plan:
        return plan

    def replan_from(self, plan: Plan):
        return None

    def failed_motion(self, nodes: list) -> BaseMotion:
        return FixedBaseMotion()


def base_strategy(mission: Mission, scene, start=None) -> BaseStrategy:
    """The base strategy of ``mission`` (fixed, or free-floating where the mission gives the base's mass);
    ``start``: where an earlier round of the plan asked the mission to be planned again from
    (:meth:`BaseStrategy.replan_from`; None the first time)."""
    if mission.mass is None:
        return FixedBase(scene)
    from hyperik.planning.free_floating import FloatingBase

    return FloatingBase(mission, scene, start)
