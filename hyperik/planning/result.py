"""What a plan is: its nodes (:class:`NodePlan`) and the whole (:class:`Plan`), which says whether it succeeded
and, if not, where and why."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from hyperik.kinematics.parameters import IKParameters, Target
from hyperik.kinematics.result import IKResult
from hyperik.mission import Mission
from hyperik.planning.base import BaseMotion, FixedBaseMotion
from hyperik.planning.trajectory import TimedTrajectory

if TYPE_CHECKING:  # the transfers' modules (OMPL among them) are imported by a plan that has them
    from hyperik.planning.transfer import Transfer

MISSION = "mission"  # the name of the mission's own phase, between the approach and the retreat


@dataclass(frozen=True)
class Connection:
    """The segment from plan node ``left`` to node ``left + 1`` travelled by the transfer planner's
    ``transfer`` (timed, checked densely) instead of the spline through the nodes
    (:mod:`hyperik.planning.connections`)."""

    left: int
    transfer: Transfer


@dataclass(frozen=True)
class NodePlan:
    """One node of the plan.  ``source_index`` is the mission node it came from (None for an inserted node);
    ``t_s`` its time on the mission's schedule (inserted nodes: interpolated); ``clearance_m`` the smallest
    clearance of the arm there, ``default_clearance_m`` that of the arm with the mission's default psi and rho
    (+inf without an environment); ``solve_time_s`` the node's whole time, ``ik_time_s`` the part of it in the
    plain IK solve (:func:`hyperik.kinematics.solver.solve`; the rest is the clearance search), both in s
    without compiling.  ``note``: why the arm chosen is less clear than the default one, where it is
    (:func:`hyperik.planning.nodes.default_note`), else ""."""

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
    """A planned mission.  ``trajectory`` is None when the plan failed before timing.  ``p_base_tip``,
    ``k_base_tip`` (K, 3) and ``clearance_m`` (K,) belong to the trajectory's rows.  ``reason`` says why a
    failed plan failed, in one line (numbered by the mission's nodes, with what to try), ``details`` the whole
    account (:mod:`hyperik.planning.failure`); ``failed_node`` is the plan node index where the failure sits,
    if any.  ``meshes``: what each mesh file of the environment holds
    (:meth:`hyperik.clearance.meshes.MeshModel.record`: its triangles, whether it is closed, warnings).
    ``approach`` and ``retreat`` are the planned transfers (None where the
    mission gives no start or end); ``phases`` names the trajectory's parts and ``row_phase`` (K,) says for
    each row the index of its part in ``phases``; ``base`` is the base's motion along the rows and what it
    adds to the files (:class:`hyperik.planning.base.BaseMotion`); ``connections`` the segments between nodes
    that the transfer planner travels (:class:`Connection`).

    How long it took (s, on this machine; not part of the result): ``stage_times_s`` by stage, ``planning_s``
    the whole, both without compiling; ``compile_s`` the time spent compiling kernels meanwhile (0 where
    they came from the cache)."""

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
    base: BaseMotion = field(default_factory=FixedBaseMotion)  # the base's motion along the rows
    connections: tuple[Connection, ...] = ()
    planning_s: float = 0.0
    compile_s: float = 0.0
    details: str | None = None

    @property
    def solve_time_s(self) -> float:
        return float(sum(n.solve_time_s for n in self.nodes))
