"""What a plan is: its nodes (:class:`NodePlan`) and the whole (:class:`Plan`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from hyperik.kinematics.parameters import IKParameters, Target
from hyperik.kinematics.result import IKResult
from hyperik.mission import Mission
from hyperik.planning.base import BaseMotion
from hyperik.planning.trajectory import TimedTrajectory

if TYPE_CHECKING:  # the transfers' modules (OMPL among them) are imported by a plan that has them
    from hyperik.planning.transfer import Transfer

MISSION = "mission"  # the name of the mission's own phase, between the approach and the retreat
Progress = Callable[[str, int, int], None]  # what a plan reports of its stages: stage, done, total


@dataclass(frozen=True)
class Connection:
    """The segment from plan node ``left`` to ``left + 1`` travelled by the transfer planner's timed
    ``transfer`` instead of the spline through the nodes (:mod:`hyperik.planning.connections`)."""

    left: int
    transfer: Transfer


@dataclass(frozen=True)
class NodePlan:
    """One node of the plan: ``source_index`` the mission node it came from (None: inserted); ``t_s`` its time
    on the mission's schedule; ``clearance_m`` the arm's, ``default_clearance_m`` that with the default psi
    and rho (m); ``solve_time_s`` its whole time, ``ik_time_s`` that of the plain IK solve (s, without
    compiling); ``note`` why the arm is less clear than the default one, where it is (else "")."""

    source_index: int | None
    t_s: float
    target: Target
    result: IKResult
    clearance_m: float
    default_clearance_m: float
    params: IKParameters
    solve_time_s: float
    evaluations: int = 0
    ik_time_s: float = 0.0
    note: str = ""

    @property
    def inserted(self) -> bool:
        return self.source_index is None


@dataclass(frozen=True)
class Plan:
    """A planned mission.  ``trajectory`` None where it failed before timing; ``p_base_tip``, ``k_base_tip``
    (K, 3) and ``clearance_m`` (K,) on its rows; ``reason`` a failure's line, ``details`` its whole account,
    ``failed_node`` the plan node where it sits; ``meshes`` each mesh file's record; ``row_phase`` (K,) each
    row's index in ``phases``.  How long it took (s, not part of the result): ``stage_times_s``, ``planning_s``
    (both without compiling) and ``compile_s``."""

    mission: Mission
    nodes: tuple[NodePlan, ...]
    trajectory: TimedTrajectory | None
    p_base_tip: np.ndarray
    k_base_tip: np.ndarray
    clearance_m: np.ndarray
    success: bool
    reason: str | None
    failed_node: int | None = None
    max_path_deviation_m: float = float("nan")
    min_clearance_dense_m: float = float("inf")
    worst: str | None = None
    stage_times_s: dict[str, float] = field(default_factory=dict)
    optimizer_seed: int | None = None
    optimizer_seeds_tried: tuple[int, ...] = ()
    meshes: tuple[dict, ...] = ()
    approach: Transfer | None = None
    retreat: Transfer | None = None
    phases: tuple[str, ...] = (MISSION,)
    row_phase: np.ndarray | None = None
    base: BaseMotion = field(default_factory=BaseMotion)  # the base's motion along the rows
    connections: tuple[Connection, ...] = ()
    planning_s: float = 0.0
    compile_s: float = 0.0
    details: str | None = None

    @property
    def solve_time_s(self) -> float:
        return float(sum(n.solve_time_s for n in self.nodes))
