"""The approach and the retreat (:mod:`hyperik.planning.transfer`) planned against the scene the base gives,
timed, checked where the environment is and joined to the mission's trajectory, each row with its phase."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hyperik import forked
from hyperik.clearance.gradients import clearance_terms
from hyperik.jit import work_clock
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.planning.failure import node_name, transfer_failure
from hyperik.planning.motion_check import MotionChecker
from hyperik.planning.nodes import NodeSolver
from hyperik.planning.path_check import WorstClearance
from hyperik.planning.result import MISSION, Plan, Progress
from hyperik.planning.retreat import box_clearances_m
from hyperik.planning.sampling import SamplingSettings
from hyperik.planning.trajectory import join
from hyperik.planning.transfer import (
    PLANNING_ALLOWANCE_M,
    PLANNING_LIMIT_ALLOWANCE_RAD,
    Transfer,
    plan_transfer,
    time_transfer,
)


def with_transfers(solver: NodeSolver, plan: Plan, report: Progress) -> Plan:
    """``plan`` (a planned mission) with its approach and retreat planned, timed, checked and joined.  Where the
    base allows (``transfers_apart``) and no other thread runs (:func:`hyperik.forked.can_fork`: the child
    may load kernels and import modules, whose locks another thread could hold), the retreat is planned in a
    forked child beside the approach: the same work on the same state, so the same transfer, in the time of
    the longer."""
    mission = solver.mission
    sampling = _sampling(mission)
    ends = [(phase, q) for phase, q in (("approach", mission.start_q_rad), ("retreat", mission.end_q_rad))
            if q is not None]
    if ends:
        _load_transfer_kernels(solver)
    ahead = None
    if len(ends) == 2 and solver.base.transfers_apart:
        def retreat() -> tuple[Transfer, float]:
            return _timed_planned(solver, plan, "retreat", ends[1][1], -1, sampling)[1:]

        ahead = forked.start(retreat)
    try:
        return _with_transfers(solver, plan, report, ends, sampling, ahead)
    finally:
        if ahead is not None:
            ahead.stop()


def _load_transfer_kernels(solver: NodeSolver) -> None:
    """Load the transfers' compiled kernels here, once, not again in each forked child that calls them (the
    retreat's, the sampling planner's: OMPL's edge check is called only there)."""
    solver.checker.load_kernels()
    if solver.scene is not None:
        terms = clearance_terms(solver.scene, solver.chain, np.zeros(solver.chain.dof), solver.margin_m)
        box_clearances_m(np.array([np.zeros(3), np.ones(3)]), terms.points, solver.scene.link_radius_m)


def _timed_planned(solver: NodeSolver, plan: Plan, phase: str, q_user: np.ndarray, end: int,
                   sampling: SamplingSettings) -> tuple[Plan, Transfer, float]:
    """:func:`_planned` between ``q_user`` and the plan's node ``end`` (0 or -1), and its time (s)."""
    t0 = work_clock()
    planned, transfer = _planned(solver, plan, phase, q_user, plan.nodes[end].result.q_rad, sampling)
    return planned, transfer, work_clock() - t0


def _with_transfers(solver: NodeSolver, plan: Plan, report: Progress, ends: list, sampling: SamplingSettings,
                    ahead: forked.Job | None) -> Plan:
    done: dict[str, Transfer] = {}
    stages = dict(plan.stage_times_s)
    for phase, q_user in ends:
        report(phase, 0, 1)
        end = 0 if phase == "approach" else -1
        if phase == "retreat" and ahead is not None:  # (the base moves no mission: the plan stays as it is)
            transfer, stages[f"{phase}_s"] = ahead.result()
        else:
            plan, transfer, stages[f"{phase}_s"] = _timed_planned(solver, plan, phase, q_user, end, sampling)
        done[phase] = transfer
        if not plan.success:
            return replace(plan, stage_times_s=stages, **{phase: transfer})
        if not transfer.found:
            where = "trajectory.start" if end == 0 else "trajectory.end"
            failure = transfer_failure(phase, where, node_name(list(plan.nodes), end), transfer.reason)
            return replace(plan, success=False, reason=failure.line, details=failure.details,
                           stage_times_s=stages, **{phase: transfer})
        report(phase, 1, 1)
    return solver.base.joined(_joined(solver, plan, done, stages))


def _planned(solver: NodeSolver, plan: Plan, phase: str, q_user: np.ndarray, q_node: np.ndarray,
             sampling: SamplingSettings) -> tuple[Plan, Transfer]:
    """The plan and the transfer between the user's configuration and the node's, planned, timed and checked
    (:meth:`hyperik.planning.base.BaseStrategy.transfer_checked`, which may move the mission), at most
    ``transfer_attempts`` times, each against the scene the check before gave, with a wider margin."""
    scene = solver.base.transfer_scene(phase, plan)
    attempt = 0
    while attempt < solver.base.transfer_attempts:
        checker = solver.checker if scene is solver.scene else MotionChecker(solver.chain, scene, solver.margin_m)
        if attempt and not checker.clear(np.array([q_user, q_node])).all():
            break  # the ends are not clear in the scene the last check gave: the last attempt's failure stands
        extra_m = attempt * solver.base.transfer_allowance_m  # a wider margin each time the check finds less
        transfer = _transfer(solver, checker, phase, q_user, q_node, sampling, extra_m)
        if not transfer.found:
            scene = solver.base.transfer_unfound(phase, plan, scene)
            if scene is None:
                return plan, transfer
            continue  # (the base's other scene begins the attempts)
        attempt += 1
        plan, transfer, scene = solver.base.transfer_checked(
            phase, plan, transfer, lambda t, q: _retimed(solver, t, q))
        if transfer.found or not plan.success:
            break
        q_node = plan.nodes[0 if phase == "approach" else -1].result.q_rad
    return plan, transfer


def _sampling(mission) -> SamplingSettings:
    return SamplingSettings(time_limit_s=mission.transfer_time_limit_s, seed=mission.seed)


def timed_transfer(solver: NodeSolver, phase: str, q_outside: np.ndarray, q_node: np.ndarray) -> Transfer:
    """The transfer of ``phase`` between ``q_outside`` and ``q_node`` (n,) rad against the mission's own
    scene, timed and checked densely (a connection between nodes); not ``found`` where either fails."""
    return _transfer(solver, solver.checker, phase, q_outside, q_node, _sampling(solver.mission))


def _timed(solver: NodeSolver, checker: MotionChecker, transfer: Transfer) -> Transfer:
    """A found transfer timed under the mission's limits and checked densely by ``checker``."""
    mission = solver.mission
    traj, dense, why = time_transfer(checker, transfer, mission.max_joint_velocity_rad_s,
                                     mission.max_joint_acceleration_rad_s2, mission.timing.sample_hz)
    return replace(transfer, trajectory=traj, dense=dense, found=traj is not None, reason=why)


def _retimed(solver: NodeSolver, transfer: Transfer, q_node: np.ndarray) -> Transfer:
    """``transfer`` with its node end moved to ``q_node`` (n,), timed again (the base checks clearance)."""
    return _timed(solver, MotionChecker(solver.chain, None, solver.margin_m), transfer.with_node_end(q_node))


def _transfer(solver: NodeSolver, checker: MotionChecker, phase: str, q_user: np.ndarray, q_node: np.ndarray,
              sampling: SamplingSettings, extra_m: float = 0.0) -> Transfer:
    """The transfer planned with the planning allowances (and ``extra_m`` more margin), so that the timed
    spline, which cuts corners, keeps the margin and the limits, else with ``checker``'s own; then timed and
    checked by ``checker`` (not ``found`` where planning or timing fails)."""
    chain = solver.chain
    narrow = Chain(chain.dof, chain.link_length_m, chain.joint_limit_rad - PLANNING_LIMIT_ALLOWANCE_RAD)
    wide = MotionChecker(narrow, checker.scene, checker.margin_m + PLANNING_ALLOWANCE_M + extra_m)
    if wide.clear(np.array([q_user, q_node])).all():
        transfer = plan_transfer(wide, phase, q_user, q_node, sampling)
        if transfer.found:
            return _timed(solver, checker, transfer)
    transfer = plan_transfer(checker, phase, q_user, q_node, sampling)
    return _timed(solver, checker, transfer) if transfer.found else transfer


def _joined(solver: NodeSolver, plan: Plan, transfers: dict[str, Transfer], stages: dict[str, float]) -> Plan:
    """The plan with its trajectory joined from the approach, the mission and the retreat, the tool's path and
    clearance on every row, and the least dense clearance of all three on the joined clock."""
    phases = [p for p in ("approach", MISSION, "retreat") if p in transfers or p == MISSION]
    parts = [plan.trajectory if p == MISSION else transfers[p].trajectory for p in phases]
    main = phases.index(MISSION)
    traj, row_phase = join(parts, main)
    mine = row_phase == main
    rows = forward_kinematics(solver.chain, traj.q_rad)
    clearance = np.empty(traj.t_s.size)
    clearance[mine] = plan.clearance_m
    clearance[~mine] = solver.checker.clearance(traj.q_rad[~mine])
    shift_s = dict(zip(phases, traj.curve.shifts_s, strict=True))  # each part's clock on the joined one
    least = plan.min_clearance_dense_m
    worst = None if plan.worst is None else plan.worst.later(shift_s[MISSION])
    for phase, transfer in transfers.items():
        dense = transfer.dense  # as the transfer's timing checked it
        j = int(np.argmin(dense.clearance_m))
        if dense.clearance_m[j] < least:
            least = float(dense.clearance_m[j])
            worst = WorstClearance(dense.t_s[j] + shift_s[phase], phase, solver.checker.describe(dense.q_rad[j]))
    return replace(
        plan, trajectory=traj, p_base_tip=rows.p_base_tip, k_base_tip=rows.k_base_tip, clearance_m=clearance,
        min_clearance_dense_m=least, worst=worst, stage_times_s=stages, approach=transfers.get("approach"),
        retreat=transfers.get("retreat"), phases=tuple(phases), row_phase=row_phase,
    )
