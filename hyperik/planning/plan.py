"""``hyperik plan``: from a mission to a verified, time-parameterized joint trajectory.

1. The nodes in order (:mod:`hyperik.planning.nodes`), each from the previous node's backbone and joint branch;
   with a scene and ``optimize`` on, the clearance search (:mod:`hyperik.clearance.node`) chooses psi and rho.
   The base strategy (:mod:`hyperik.planning.base`) gives each node's target in the base frame and the scene
   as seen from the base.
2. The joint path through the nodes is timed (:mod:`hyperik.planning.timing`): time-optimal under the joint
   velocity and acceleration limits (toppra), or on the nodes' own schedule with cubic splines.
3. The whole path is checked, not only the nodes (:mod:`hyperik.planning.path_check`): the tool's deviation
   from its Cartesian path between nodes, the joint limits and the clearance on dense samples.  Where one of
   them fails, a node is inserted in that segment (solved the same way), and the path is timed and checked
   again (at most ``MAX_REFINEMENT_ROUNDS`` times).
4. Where the mission gives a start or an end configuration, the approach and the retreat are planned, timed,
   checked and joined to the mission's trajectory (:mod:`hyperik.planning.phases`).
The result is a :class:`hyperik.planning.result.Plan` that says whether it succeeded and, if not, where and
why.  With the clearance search on, a failed plan is planned again with the next optimizer seeds.

Times are measured by :func:`hyperik.jit.work_clock`, which stands still while kernels compile: a first plan
on a machine compiles them (``Plan.compile_s``), and that is not solving.  Before the first node, the compiled
kernels are loaded by one solve of an easy target (stage ``kernels_s``), so that their loading in a fresh
process is not counted as the first node's solve time either.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from hyperik.jit import compile_time_s, work_clock
from hyperik.mission import Mission
from hyperik.planning.failure import Failure, node_failure, path_failure
from hyperik.planning.nodes import NodeSolver, check_configurations, node_stages
from hyperik.planning.path_check import PathCheck, check_path
from hyperik.planning.phases import with_transfers
from hyperik.planning.result import NodePlan, Plan
from hyperik.planning.timing import TimingError, time_parameterize
from hyperik.planning.trajectory import TimedTrajectory

MAX_REFINEMENT_ROUNDS = 6
SEED_RETRIES = 2  # further optimizer seeds a failed plan is tried with, when the clearance search is on

Progress = Callable[[str, int, int], None]  # stage, done, total


def plan_mission(mission: Mission, progress: Progress | None = None, seed_retries: int = SEED_RETRIES) -> Plan:
    """Plan ``mission``; the returned plan's ``success`` and ``reason`` say how it went.

    With the clearance search on, a plan that fails is planned again from the start with the optimizer seeds
    that follow the mission's (seed + 1, seed + 2, ...), at most ``seed_retries`` times: the seeds are fixed, so
    the result stays deterministic, and the plan records every seed it tried.
    """
    start_s, compiled_s = work_clock(), compile_time_s()
    check_configurations(mission)
    plan = _plan_seeds(mission, progress, seed_retries)
    if plan.success and mission.transfers:
        plan = with_transfers(NodeSolver(mission), plan, progress or (lambda stage, done, total: None))
    plan = replace(plan, planning_s=work_clock() - start_s, compile_s=compile_time_s() - compiled_s)
    env = mission.environment
    if env is None or not env.meshes:
        return plan
    from hyperik.clearance.meshes import mesh_model

    base = mission.source_path.parent
    return replace(plan, meshes=tuple(mesh_model(m, base).record() for m in env.meshes))


def _plan_seeds(mission: Mission, progress: Progress | None, seed_retries: int) -> Plan:
    base_seed = mission.optimize.seed
    env = mission.environment
    searching = mission.optimize.enabled and mission.optimize.clearance and env is not None and not env.is_empty
    tried: list[int] = []
    earlier_s = 0.0
    for k in range(seed_retries + 1 if searching else 1):
        t0 = work_clock()
        plan = _plan_once(mission, progress, base_seed + k if searching else None)
        tried.append(base_seed + k)
        if plan.success or not searching:
            break
        earlier_s += work_clock() - t0
    if not searching:
        return plan
    stages = dict(plan.stage_times_s, earlier_seeds_s=earlier_s)
    return replace(plan, optimizer_seed=tried[-1], optimizer_seeds_tried=tuple(tried), stage_times_s=stages)


def _plan_once(mission: Mission, progress: Progress | None, search_seed: int | None) -> Plan:
    report = progress or (lambda stage, done, total: None)
    stages: dict[str, float] = {}
    t0 = work_clock()
    solver = NodeSolver(mission, search_seed)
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
            return _failed(mission, nodes, failure, len(nodes) - 1, stages)
    report("nodes", len(mission.nodes), len(mission.nodes))
    stages.update(node_stages(work_clock() - t0, nodes))
    return solver.base.settled_plan(
        nodes, solver.search, lambda nodes: _path(solver, nodes, stages, report),
        lambda nodes, reason, i: _failed(mission, nodes, Failure.of(reason), i, stages))


def _path(solver: NodeSolver, nodes: list[NodePlan], stages: dict[str, float], report: Progress) -> Plan:
    """Time the joint path through the solved ``nodes``, check it densely and insert nodes where it is bad."""
    mission = solver.mission
    stages["timing_s"] = stages["check_s"] = stages["refine_s"] = 0.0
    for round_no in range(MAX_REFINEMENT_ROUNDS + 1):
        report("path", round_no, MAX_REFINEMENT_ROUNDS + 1)
        t1 = work_clock()
        try:
            traj = _time(mission, nodes)
        except TimingError as exc:
            stages["timing_s"] += work_clock() - t1
            return _failed(mission, nodes, Failure.of(f"timing: {exc}"), None, stages)
        stages["timing_s"] += work_clock() - t1
        t1 = work_clock()
        check = check_path(solver, nodes, traj)
        stages["check_s"] += work_clock() - t1
        if not check.bad_segments:
            report("path", MAX_REFINEMENT_ROUNDS + 1, MAX_REFINEMENT_ROUNDS + 1)
            plan = Plan(
                mission, tuple(nodes), traj, check.p_tip, check.k_tip, check.clearance_rows, True, None,
                max_path_deviation_m=check.max_deviation_m, min_clearance_dense_m=check.min_clearance_m,
                worst=check.worst, stage_times_s=stages, row_phase=np.zeros(traj.t_s.size, dtype=int),
            )
            return plan
        if round_no == MAX_REFINEMENT_ROUNDS:
            break
        t1 = work_clock()
        failure = solver.insert_nodes(nodes, check.bad_segments)
        stages["refine_s"] += work_clock() - t1
        if failure is not None:
            return _failed(mission, nodes, failure[1], failure[0], stages, traj, check)
    failure = path_failure(nodes, check.bad_segments, f" in {MAX_REFINEMENT_ROUNDS} rounds")
    return _failed(mission, nodes, failure, None, stages, traj, check)


def _time(mission: Mission, nodes: list[NodePlan]) -> TimedTrajectory:
    """The mission's timing of the joint path through ``nodes``."""
    q = np.array([n.result.q_rad for n in nodes])
    timing = mission.timing
    n = mission.chain.dof
    vmax = np.full(n, mission.max_joint_velocity_rad_s)
    amax = np.full(n, mission.max_joint_acceleration_rad_s2)
    if timing.mode == "schedule":
        return time_parameterize(q, vmax, amax, timing.sample_hz, "schedule", np.array([nd.t_s for nd in nodes]))
    return time_parameterize(q, vmax, amax, timing.sample_hz, "toppra")


def _failed(
    mission: Mission,
    nodes: list[NodePlan],
    failure: Failure,
    failed_node: int | None,
    stages: dict[str, float],
    traj: TimedTrajectory | None = None,
    check: PathCheck | None = None,
) -> Plan:
    empty = np.zeros((0, 3))
    return Plan(
        mission, tuple(nodes), traj,
        check.p_tip if check else empty, check.k_tip if check else empty,
        check.clearance_rows if check else np.zeros(0),
        False, failure.line, failed_node,
        max_path_deviation_m=check.max_deviation_m if check else float("nan"),
        min_clearance_dense_m=check.min_clearance_m if check else float("nan"),
        worst=check.worst if check else None,
        stage_times_s=stages, details=failure.details,
    )
