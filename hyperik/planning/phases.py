"""The plan's phases: the approach from the mission's start configuration to its first node and the retreat from
its last node to the end configuration (:func:`hyperik.planning.transfer.plan_transfer`), planned, timed,
checked densely and joined to the mission's own trajectory, each row carrying its phase."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from hyperik.jit import work_clock
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.planning.failure import node_name, transfer_failure
from hyperik.planning.motion_check import MotionChecker
from hyperik.planning.nodes import NodeSolver
from hyperik.planning.result import MISSION, Plan
from hyperik.planning.sampling import SamplingSettings
from hyperik.planning.trajectory import join
from hyperik.planning.transfer import (
    PLANNING_ALLOWANCE_M,
    PLANNING_LIMIT_ALLOWANCE_RAD,
    Transfer,
    plan_transfer,
    time_transfer,
)

Progress = Callable[[str, int, int], None]  # stage, done, total


def with_transfers(solver: NodeSolver, plan: Plan, report: Progress) -> Plan:
    """``plan`` (a planned mission) with its approach and retreat: planned, timed, checked and joined to it."""
    mission = solver.mission
    sampling = SamplingSettings(time_limit_s=mission.transfer_time_limit_s, seed=mission.seed)
    ends = {"approach": (mission.start_q_rad, plan.nodes[0]), "retreat": (mission.end_q_rad, plan.nodes[-1])}
    done: dict[str, Transfer] = {}
    stages = dict(plan.stage_times_s)
    for phase, (q_user, node) in ends.items():
        if q_user is None:
            continue
        report(phase, 0, 1)
        t0 = work_clock()
        transfer = _transfer(solver, phase, q_user, node.result.q_rad, sampling)
        if transfer.found:
            traj, dense, why = time_transfer(solver.checker, transfer, mission.max_joint_velocity_rad_s,
                                             mission.max_joint_acceleration_rad_s2, mission.timing.sample_hz)
            transfer = replace(transfer, trajectory=traj, dense=dense, found=traj is not None, reason=why)
        stages[f"{phase}_s"] = work_clock() - t0
        done[phase] = transfer
        if not transfer.found:
            where = "trajectory.start" if phase == "approach" else "trajectory.end"
            named = node_name(list(plan.nodes), 0 if phase == "approach" else -1)
            failure = transfer_failure(phase, where, named, transfer.reason)
            return replace(plan, success=False, reason=failure.line, details=failure.details,
                           stage_times_s=stages, **{phase: transfer})
        report(phase, 1, 1)
    return _joined(solver, plan, done, stages)


def _transfer(solver: NodeSolver, phase: str, q_user: np.ndarray, q_node: np.ndarray, sampling: SamplingSettings
              ) -> Transfer:
    """The transfer planned with the margin widened and the joint limits narrowed by the planning allowances
    (so that the timed spline, which cuts the path's corners a little, keeps both), or with the margin and
    the limits themselves where that fails."""
    chain = solver.chain
    narrow = Chain(chain.dof, chain.link_length_m, chain.joint_limit_rad - PLANNING_LIMIT_ALLOWANCE_RAD)
    wide = MotionChecker(narrow, solver.scene, solver.margin_m + PLANNING_ALLOWANCE_M)
    if wide.clear(np.array([q_user, q_node])).all():
        transfer = plan_transfer(wide, phase, q_user, q_node, sampling)
        if transfer.found:
            return transfer
    return plan_transfer(solver.checker, phase, q_user, q_node, sampling)


def _joined(solver: NodeSolver, plan: Plan, transfers: dict[str, Transfer], stages: dict[str, float]) -> Plan:
    """The plan with its trajectory joined from the approach, the mission and the retreat, the tool's path and
    the clearance on every row, and the least clearance of the dense checks of all three."""
    parts, phases = [], []
    if "approach" in transfers:
        parts.append(transfers["approach"].trajectory)
        phases.append("approach")
    main = len(parts)
    parts.append(plan.trajectory)
    phases.append(MISSION)
    if "retreat" in transfers:
        parts.append(transfers["retreat"].trajectory)
        phases.append("retreat")
    traj, row_phase = join(parts, main)
    mine = row_phase == main
    rows = forward_kinematics(solver.chain, traj.q_rad)
    clearance = np.empty(traj.t_s.size)
    clearance[mine] = plan.clearance_m
    clearance[~mine] = solver.checker.clearance(traj.q_rad[~mine])
    least, worst = plan.min_clearance_dense_m, plan.worst
    for phase, transfer in transfers.items():
        dense = transfer.dense  # as the transfer's timing checked it
        j = int(np.argmin(dense.clearance_m))
        if dense.clearance_m[j] < least:
            least = float(dense.clearance_m[j])
            worst = f"{phase}, t = {dense.t_s[j]:.3f} s of it: {solver.checker.describe(dense.q_rad[j])}"
    return replace(
        plan, trajectory=traj, p_base_tip=rows.p_base_tip, k_base_tip=rows.k_base_tip, clearance_m=clearance,
        min_clearance_dense_m=least, worst=worst, stage_times_s=stages, approach=transfers.get("approach"),
        retreat=transfers.get("retreat"), phases=tuple(phases), row_phase=row_phase,
    )
