"""``hyperik plan``: from a mission to a verified, time-parameterized joint trajectory.  The nodes in order
(:mod:`hyperik.planning.nodes`), the joint path through them timed and checked densely, a bad segment mended
by an inserted node or, where the mission leaves the path free, a connection; then the approach and the
retreat (:mod:`hyperik.planning.phases`), and the mission planned again where the base asks
(:meth:`hyperik.planning.base.BaseStrategy.replan_from`).  Times are measured by
:func:`hyperik.jit.work_clock`, which stands still while kernels compile (``Plan.compile_s``).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from hyperik.jit import compile_time_s, work_clock
from hyperik.mission import Mission
from hyperik.planning.compile import searches
from hyperik.planning.connections import connect, connects, joint_limits, timed_runs
from hyperik.planning.failure import Failure, connection_failure, node_failure, path_failure
from hyperik.planning.nodes import NodeSolver, check_configurations, node_stages
from hyperik.planning.path_check import BadSegment, PathCheck, check_path
from hyperik.planning.result import Connection, NodePlan, Plan, Progress
from hyperik.planning.timing import TimingError, time_parameterize
from hyperik.planning.trajectory import TimedTrajectory

MAX_REFINEMENT_ROUNDS = 6
MAX_BASE_ROUNDS = 4  # plans of the mission at most, each from where the base asked the one before to start
SEED_RETRIES = 2  # further optimizer seeds a failed plan is tried with, when the clearance search is on


def plan_mission(mission: Mission, progress: Progress | None = None, seed_retries: int = SEED_RETRIES) -> Plan:
    """Plan ``mission``; with the clearance search on, a failed plan is planned again with the seeds that
    follow the mission's (seed + 1, ...), at most ``seed_retries`` times, every seed tried recorded."""
    start_s, compiled_s = work_clock(), compile_time_s()
    report = progress or (lambda stage, done, total: None)
    check_configurations(mission)
    base_start, earlier_s = None, 0.0
    for round_no in range(MAX_BASE_ROUNDS):
        t0 = work_clock()
        plan, solver = _plan_seeds(mission, report, seed_retries, base_start)
        if plan.success and mission.transfers:
            from hyperik.planning.phases import with_transfers  # (and OMPL, for the transfers alone)

            plan = with_transfers(solver, plan, report)
        base_start = solver.base.replan_from(plan)
        if base_start is None or round_no + 1 == MAX_BASE_ROUNDS:
            break
        earlier_s += work_clock() - t0
    if round_no:
        plan = replace(plan, stage_times_s=dict(plan.stage_times_s, earlier_base_rounds_s=earlier_s))
        if not plan.success:
            plan = replace(plan, reason=f"{plan.reason} (plan {round_no + 1} of the mission, made from where the "
                                        "base asked the one before to start)")
    plan = replace(plan, planning_s=work_clock() - start_s, compile_s=compile_time_s() - compiled_s)
    env = mission.environment
    if env is None or not env.meshes:
        return plan
    from hyperik.clearance.meshes import mesh_model

    base = mission.source_path.parent
    return replace(plan, meshes=tuple(mesh_model(m, base).record() for m in env.meshes))


def _plan_seeds(mission: Mission, report: Progress, seed_retries: int, base_start) -> tuple[Plan, NodeSolver]:
    """The mission's nodes and path planned (the seed retries), and the plan's node solver."""
    base_seed = mission.optimize.seed
    searching = searches(mission)
    tried: list[int] = []
    earlier_s = 0.0
    for k in range(seed_retries + 1 if searching else 1):
        t0 = work_clock()
        plan, solver = _plan_once(mission, report, base_seed + k if searching else None, base_start)
        tried.append(base_seed + k)
        if plan.success or not searching:
            break
        earlier_s += work_clock() - t0
    if not searching:
        return plan, solver
    stages = dict(plan.stage_times_s, earlier_seeds_s=earlier_s)
    return replace(plan, optimizer_seed=tried[-1], optimizer_seeds_tried=tuple(tried), stage_times_s=stages), solver


def _plan_once(mission: Mission, report: Progress, search_seed: int | None, base_start
               ) -> tuple[Plan, NodeSolver]:
    stages: dict[str, float] = {}
    t0 = work_clock()
    solver = NodeSolver(mission, search_seed, base_start)
    stages["setup_s"] = work_clock() - t0
    t0 = work_clock()
    solver.load_kernels()
    stages["kernels_s"] = work_clock() - t0
    nodes: list[NodePlan] = []
    t0 = work_clock()
    for i, node in enumerate(mission.nodes):
        report("nodes", i, len(mission.nodes))
        previous = nodes[-1] if nodes else None
        planned = solver.solve(i, node.t_s, solver.base.node_target(i, node, previous), previous)
        nodes.append(planned)
        if not planned.result.success:
            stages.update(node_stages(work_clock() - t0, nodes))
            failure = node_failure(nodes, i, planned.result.reason)
            return _failed(solver, nodes, failure, len(nodes) - 1, stages), solver
    report("nodes", len(mission.nodes), len(mission.nodes))
    stages.update(node_stages(work_clock() - t0, nodes))
    plan = solver.base.settled_plan(nodes, solver.search, lambda nodes: _path(solver, nodes, stages, report),
                                    lambda nodes, why, i: _failed(solver, nodes, Failure.of(why), i, stages))
    return plan, solver


def _path(solver: NodeSolver, nodes: list[NodePlan], stages: dict[str, float], report: Progress) -> Plan:
    """Time the joint path through the solved ``nodes``, check it densely and mend it where it is bad
    (connections where the mission's path is free, else inserted nodes)."""
    mission = solver.mission
    stages["timing_s"] = stages["check_s"] = stages["refine_s"] = 0.0
    connections: dict[int, Connection] = {}
    for round_no in range(MAX_REFINEMENT_ROUNDS + 1):
        report("path", round_no, MAX_REFINEMENT_ROUNDS + 1)
        t1 = work_clock()
        try:
            traj = _time(mission, nodes, connections)
        except TimingError as exc:
            stages["timing_s"] += work_clock() - t1
            return _failed(solver, nodes, Failure.of(f"timing: {exc}"), None, stages)
        stages["timing_s"] += work_clock() - t1
        t1 = work_clock()
        check = check_path(solver, nodes, traj)
        stages["check_s"] += work_clock() - t1
        if not check.bad_segments:
            report("path", MAX_REFINEMENT_ROUNDS + 1, MAX_REFINEMENT_ROUNDS + 1)
            return Plan(
                mission, tuple(nodes), traj, check.p_tip, check.k_tip, check.clearance_rows, True, None,
                max_path_deviation_m=check.max_deviation_m, min_clearance_dense_m=check.min_clearance_m,
                worst=check.worst, stage_times_s=stages, row_phase=np.zeros(traj.t_s.size, dtype=int),
                connections=tuple(connections[i] for i in sorted(connections)),
            )
        if round_no == MAX_REFINEMENT_ROUNDS:
            break
        t1 = work_clock()
        if connects(solver):
            failure = _connect(solver, nodes, check.bad_segments, connections)
        else:
            failure = solver.insert_nodes(nodes, check.bad_segments)
        stages["refine_s"] += work_clock() - t1
        if failure is not None:
            return _failed(solver, nodes, failure[1], failure[0], stages, traj, check)
    failure = path_failure(nodes, check.bad_segments, f" in {MAX_REFINEMENT_ROUNDS} rounds")
    return _failed(solver, nodes, failure, None, stages, traj, check)


def _connect(solver: NodeSolver, nodes: list[NodePlan], bad_segments: dict[int, BadSegment],
             connections: dict[int, Connection]) -> tuple[int, Failure] | None:
    """Connect every bad segment's nodes (into ``connections``); (node, failure) where one cannot be."""
    for i in sorted(bad_segments):
        if i in connections:  # its transfer was checked clear: what is still bad is not the connection's
            return i, path_failure(nodes, {i: bad_segments[i]}, ", connected by the transfer planner")
        connection = connect(solver, nodes, i)
        if not connection.transfer.found:
            return i, connection_failure(nodes, i, bad_segments[i], connection.transfer.reason)
        connections[i] = connection
    return None


def _time(mission: Mission, nodes: list[NodePlan], connections: dict[int, Connection]) -> TimedTrajectory:
    """The mission's timing of the joint path through ``nodes``, in runs joined by ``connections``."""
    if connections:
        return timed_runs(mission, nodes, connections)
    timing = mission.timing
    times = np.array([nd.t_s for nd in nodes]) if timing.mode == "schedule" else None
    q = np.array([n.result.q_rad for n in nodes])
    return time_parameterize(q, *joint_limits(mission), timing.sample_hz, timing.mode, times)


def _failed(solver: NodeSolver, nodes: list[NodePlan], failure: Failure, failed_node: int | None,
            stages: dict[str, float], traj: TimedTrajectory | None = None,
            check: PathCheck | None = None) -> Plan:
    empty = np.zeros((0, 3))
    return Plan(
        solver.mission, tuple(nodes), traj,
        check.p_tip if check else empty, check.k_tip if check else empty,
        check.clearance_rows if check else np.zeros(0),
        False, failure.line, failed_node,
        max_path_deviation_m=check.max_deviation_m if check else float("nan"),
        min_clearance_dense_m=check.min_clearance_m if check else float("nan"),
        worst=check.worst if check else None,
        stage_times_s=stages, details=failure.details, base=solver.base.failed_motion(nodes),
    )
