"""``hyperik plan``: from a mission to a verified, time-parameterized joint trajectory.

1. IK per node with continuity: each node starts from the previous node's backbone and joint branch; with a
   scene and ``optimize`` on, the clearance search (:mod:`hyperik.clearance.node`) chooses psi and rho.
2. The joint path through the nodes is timed (:mod:`hyperik.planning.timing`): time-optimal under the joint velocity and
   acceleration limits (toppra), or on the nodes' own schedule with cubic splines.
3. The whole path is checked, not only the nodes: forward kinematics of dense samples gives the tool's path,
   its deviation from the Cartesian segment (or arc) between nodes, the joint limits and the clearance.  Where
   the clearance drops below the margin, the tool leaves its path by more than ``max_path_deviation_m``, or a
   joint overshoots its limit, a node is inserted there (solved the same way), and the path is timed and
   checked again.
4. Where the mission gives a start or an end configuration, the approach from the start to the first node
   and the retreat from the last node to the end (:mod:`hyperik.planning.transfer`) are planned, timed and
   checked densely, and the three parts are joined into one trajectory whose rows say their phase.
The result is a :class:`Plan` that says whether it succeeded and, if not, where and why.

Times are measured by :func:`hyperik.jit.work_clock`, which stands still while kernels compile: a first plan
on a machine compiles them (``Plan.compile_s``), and that is not solving.  Before the first node, the compiled
kernels are loaded by one solve of an easy target (stage ``kernels_s``), so that their loading in a fresh
process is not counted as the first node's solve time either.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from hyperik.jit import compile_time_s, work_clock
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import IKParameters, Target
from hyperik.kinematics.result import IKResult
from hyperik.kinematics.solver import solve, warm_parameters
from hyperik.mission import Mission, MissionError
from hyperik.planning.motion_check import CHECK_STEP_RAD, MotionChecker
from hyperik.planning.path_geometry import (
    Circle,
    circle_through,
    distance_to_arc,
    distance_to_segment,
    point_between,
    slerp,
)
from hyperik.planning.sampling import SamplingSettings
from hyperik.planning.timing import TimedTrajectory, TimingError, evaluate, join, time_parameterize
from hyperik.planning.transfer import (
    PLANNING_ALLOWANCE_M,
    PLANNING_LIMIT_ALLOWANCE_RAD,
    Transfer,
    plan_transfer,
    time_transfer,
)

if TYPE_CHECKING:
    from hyperik.planning.free_floating import FloatingMotion

MAX_REFINEMENT_ROUNDS = 6
MAX_INSERTED_PER_SEGMENT = 16
SEED_RETRIES = 2  # further optimizer seeds a failed plan is tried with, when the clearance search is on
MISSION = "mission"
KERNEL_LOAD_EVALUATIONS = 60  # the clearance search's budget on the target that loads the kernels

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class NodePlan:
    """One node of the plan.  ``source_index`` is the mission node it came from (None for an inserted node);
    ``t_s`` its time on the mission's schedule (inserted nodes: interpolated); ``clearance_m`` the smallest
    clearance of the arm there, ``default_clearance_m`` that of the arm with the mission's default psi and rho
    (+inf without an environment); ``solve_time_s`` the node's whole time, ``ik_time_s`` the part of it in the
    plain IK solve (:func:`hyperik.kinematics.solver.solve`; the rest is the clearance search), both in s
    without compiling."""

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

    @property
    def inserted(self) -> bool:
        return self.source_index is None


@dataclass(frozen=True)
class Plan:
    """A planned mission.  ``trajectory`` is None when the plan failed before timing.  ``p_base_tip``,
    ``k_base_tip`` (K, 3) and ``clearance_m`` (K,) belong to the trajectory's rows.  ``reason`` says why a
    failed plan failed; ``failed_node`` is the plan node index where the failure sits, if any.  ``meshes``: what
    each mesh file of the environment holds (:meth:`hyperik.clearance.meshes.MeshModel.record`: its triangles,
    whether it is closed, warnings).  ``approach`` and ``retreat`` are the planned transfers (None where the
    mission gives no start or end); ``phases`` names the trajectory's parts and ``row_phase`` (K,) says for
    each row the index of its part in ``phases``.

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
    free_floating: FloatingMotion | None = None  # the base's motion, where it floats
    planning_s: float = 0.0
    compile_s: float = 0.0

    @property
    def solve_time_s(self) -> float:
        return float(sum(n.solve_time_s for n in self.nodes))


class _Context:
    """What every node solve of one plan shares: the mission, its scene, the search settings."""

    def __init__(self, mission: Mission, search_seed: int | None = None) -> None:
        self.mission = mission
        self.chain = mission.chain
        self.scene = scene_of(mission)
        self.search = None
        env = mission.environment
        if self.scene is not None:
            seed = mission.optimize.seed if search_seed is None else search_seed
            self.search = mission.search_settings(seed=seed)
        self.margin_m = env.clearance_margin_m if env is not None else 0.0
        self.checker = MotionChecker(self.chain, self.scene, self.margin_m)
        self.circle: Circle | None = None
        if mission.trajectory_kind == "circle" and len(mission.nodes) >= 3:
            self.circle = circle_through(np.array([n.p_base_tip for n in mission.nodes]))
        self.search_seed = search_seed
        self.floating = None  # the base's reaction, where it floats (hyperik.planning.free_floating)
        if mission.free_floating:
            from hyperik.planning.free_floating import Floating

            self.floating = Floating(self)

    def node_scene(self, t_s: float):
        """The scene a node's search measures: the environment as it is, or seen from the floating base's
        estimated pose at ``t_s``."""
        return self.scene if self.floating is None else self.floating.node_scene(self.scene, t_s)

    def clearance(self, points: np.ndarray | None) -> float:
        if self.scene is None or points is None:
            return float("inf")
        return float(self.scene.clearance(points))

    def solve(self, source_index: int | None, t_s: float, target: Target, previous: NodePlan | None) -> NodePlan:
        t0 = work_clock()
        base = self.mission.ik
        q_prev = previous.result.q_rad if previous is not None and previous.result.success else None
        # The previous node's chosen knobs (backbone, and psi/rho where the search chose them) start this one.
        warm = previous.params if previous is not None and previous.result.success else None
        if self.search is not None:
            from hyperik.clearance.node import solve_node

            sol = solve_node(self.chain, target, self.node_scene(t_s), base, self.search, q_previous=q_prev,
                             warm=warm)
            return NodePlan(
                source_index, t_s, target, sol.result, sol.clearance_m, sol.default_clearance_m, sol.params,
                work_clock() - t0, sol.evaluations, sol.default_result.solve_time_s,
            )
        result = solve(self.chain, target, base, q_reference=q_prev, warm=warm)
        clearance = self.clearance(result.p_base_points) if result.success else float("nan")
        params = warm_parameters(result.parameters, base) if result.success else base
        return NodePlan(
            source_index, t_s, target, result, clearance, clearance, params, work_clock() - t0,
            result.attempts, result.solve_time_s,
        )


def scene_of(mission: Mission):
    """The mission's :class:`hyperik.clearance.collision.CollisionScene`, or None in free space."""
    env = mission.environment
    if env is None or env.is_empty:
        return None
    from hyperik.clearance.collision import CollisionScene

    return CollisionScene(env, mission.link_radius_m, mission.source_path.parent)


def check_configurations(mission: Mission, scene=None) -> None:
    """Raise :class:`hyperik.mission.MissionError` where the mission's start or end configuration is not clear
    of the environment and of the arm's own links by the clearance margin (naming the link and what it
    meets).  ``scene``: the mission's scene if already built."""
    scene = scene if scene is not None else scene_of(mission)
    margin = mission.environment.clearance_margin_m if mission.environment is not None else 0.0
    checker = MotionChecker(mission.chain, scene, margin)
    problems = []
    for key, q in (("start", mission.start_q_rad), ("end", mission.end_q_rad)):
        repeated = key == "end" and mission.start_q_rad is not None and np.array_equal(q, mission.start_q_rad)
        if q is None or repeated or checker.clear(q)[0]:
            continue
        problems.append((f"trajectory.{key}.joints_deg",
                         f"the arm there is not clear by the margin of {1e3 * margin:g} mm: {checker.describe(q)}"))
    if problems:
        raise MissionError(str(mission.source_path), problems)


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
        plan = _with_transfers(_Context(mission), plan, progress or (lambda stage, done, total: None))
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
    ctx = _Context(mission, search_seed)
    stages["setup_s"] = work_clock() - t0
    t0 = work_clock()
    _load_kernels(ctx)
    stages["kernels_s"] = work_clock() - t0
    nodes: list[NodePlan] = []
    t0 = work_clock()
    for i, node in enumerate(mission.nodes):
        report("nodes", i, len(mission.nodes))
        target = node.target if ctx.floating is None else ctx.floating.target_of(i, node, nodes[-1] if nodes else None)
        planned = ctx.solve(i, node.t_s, target, nodes[-1] if nodes else None)
        nodes.append(planned)
        if not planned.result.success:
            stages.update(_node_stages(work_clock() - t0, nodes))
            return _failed(mission, nodes, f"node {i}: {planned.result.reason}", len(nodes) - 1, stages)
    report("nodes", len(mission.nodes), len(mission.nodes))
    stages.update(_node_stages(work_clock() - t0, nodes))
    if ctx.floating is not None:
        return ctx.floating.plan(nodes, lambda nodes: _path(ctx, nodes, stages, report),
                                 lambda nodes, reason, i: _failed(mission, nodes, reason, i, stages))
    return _path(ctx, nodes, stages, report)


def _path(ctx: _Context, nodes: list[NodePlan], stages: dict[str, float], report: Progress) -> Plan:
    """Time the joint path through the solved ``nodes``, check it densely and insert nodes where it is bad."""
    mission = ctx.mission
    stages["timing_s"] = stages["check_s"] = stages["refine_s"] = 0.0
    for round_no in range(MAX_REFINEMENT_ROUNDS + 1):
        report("path", round_no, MAX_REFINEMENT_ROUNDS + 1)
        t1 = work_clock()
        try:
            traj = _time(mission, nodes)
        except TimingError as exc:
            stages["timing_s"] += work_clock() - t1
            return _failed(mission, nodes, f"timing: {exc}", None, stages)
        stages["timing_s"] += work_clock() - t1
        t1 = work_clock()
        check = _check_path(ctx, nodes, traj)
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
        failure = _refine(ctx, nodes, check.bad_segments)
        stages["refine_s"] += work_clock() - t1
        if failure is not None:
            return _failed(mission, nodes, failure[1], failure[0], stages, traj, check)
    return _failed(mission, nodes, "the path could not be made good: " + check.describe(), None, stages, traj, check)


def _with_transfers(ctx: _Context, plan: Plan, report: Progress) -> Plan:
    """``plan`` (a planned mission) with its approach and retreat: planned, timed, checked and joined to it."""
    mission = ctx.mission
    sampling = SamplingSettings(time_limit_s=mission.transfer_time_limit_s, seed=mission.seed)
    ends = {"approach": (mission.start_q_rad, plan.nodes[0]), "retreat": (mission.end_q_rad, plan.nodes[-1])}
    done: dict[str, Transfer] = {}
    stages = dict(plan.stage_times_s)
    for phase, (q_user, node) in ends.items():
        if q_user is None:
            continue
        report(phase, 0, 1)
        t0 = work_clock()
        transfer = _transfer(ctx, phase, q_user, node.result.q_rad, sampling)
        if transfer.found:
            traj, dense, why = time_transfer(ctx.checker, transfer, mission.max_joint_velocity_rad_s,
                                             mission.max_joint_acceleration_rad_s2, mission.timing.sample_hz)
            transfer = replace(transfer, trajectory=traj, dense=dense, found=traj is not None, reason=why)
        stages[f"{phase}_s"] = work_clock() - t0
        done[phase] = transfer
        if not transfer.found:
            where = "trajectory.start" if phase == "approach" else "trajectory.end"
            node_name = "the first node" if phase == "approach" else "the last node"
            return replace(
                plan, success=False, reason=f"{phase} between {where} and {node_name}: {transfer.reason}",
                stage_times_s=stages, **{phase: transfer},
            )
        report(phase, 1, 1)
    return _joined(ctx, plan, done, stages)


def _transfer(ctx: _Context, phase: str, q_user: np.ndarray, q_node: np.ndarray, sampling: SamplingSettings
              ) -> Transfer:
    """The transfer planned with the margin widened and the joint limits narrowed by the planning allowances
    (so that the timed spline, which cuts the path's corners a little, keeps both), or with the margin and
    the limits themselves where that fails."""
    chain = ctx.chain
    narrow = Chain(chain.dof, chain.link_length_m, chain.joint_limit_rad - PLANNING_LIMIT_ALLOWANCE_RAD)
    wide = MotionChecker(narrow, ctx.scene, ctx.margin_m + PLANNING_ALLOWANCE_M)
    if wide.clear(np.array([q_user, q_node])).all():
        transfer = plan_transfer(wide, phase, q_user, q_node, sampling)
        if transfer.found:
            return transfer
    return plan_transfer(ctx.checker, phase, q_user, q_node, sampling)


def _joined(ctx: _Context, plan: Plan, transfers: dict[str, Transfer], stages: dict[str, float]) -> Plan:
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
    rows = forward_kinematics(ctx.chain, traj.q_rad)
    clearance = np.empty(traj.t_s.size)
    clearance[mine] = plan.clearance_m
    clearance[~mine] = ctx.checker.clearance(traj.q_rad[~mine])
    least, worst = plan.min_clearance_dense_m, plan.worst
    for phase, transfer in transfers.items():
        dense = transfer.dense  # as the transfer's timing checked it
        j = int(np.argmin(dense.clearance_m))
        if dense.clearance_m[j] < least:
            least = float(dense.clearance_m[j])
            worst = f"{phase}, t = {dense.t_s[j]:.3f} s of it: {ctx.checker.describe(dense.q_rad[j])}"
    return replace(
        plan, trajectory=traj, p_base_tip=rows.p_base_tip, k_base_tip=rows.k_base_tip, clearance_m=clearance,
        min_clearance_dense_m=least, worst=worst, stage_times_s=stages, approach=transfers.get("approach"),
        retreat=transfers.get("retreat"), phases=tuple(phases), row_phase=row_phase,
    )


def _load_kernels(ctx: _Context) -> None:
    """Load the compiled kernels a node solve uses (or compile them, the first time on a machine): one solve of
    an easy target, the forward kinematics of the arm bent evenly by a quarter of its joint limit (at most
    0.3 rad a joint), with a small clearance search where the plan searches.  Their first use in a process
    costs about half a second, which is loading, not solving."""
    chain = ctx.chain
    q = np.full(chain.dof, min(0.25 * chain.joint_limit_rad, 0.3))
    pose = forward_kinematics(chain, q)
    target = Target(pose.p_base_tip, pose.k_base_tip)
    if ctx.search is None:
        result = solve(chain, target, ctx.mission.ik)
        ctx.clearance(result.p_base_points)
        return
    from hyperik.clearance.node import solve_node

    solve_node(chain, target, ctx.scene, ctx.mission.ik, replace(ctx.search, max_evaluations=KERNEL_LOAD_EVALUATIONS))


def _time(mission: Mission, nodes: list[NodePlan]) -> TimedTrajectory:
    q = np.array([n.result.q_rad for n in nodes])
    timing = mission.timing
    n = mission.chain.dof
    vmax = np.full(n, mission.max_joint_velocity_rad_s)
    amax = np.full(n, mission.max_joint_acceleration_rad_s2)
    if timing.mode == "schedule":
        return time_parameterize(q, vmax, amax, timing.sample_hz, "schedule", np.array([nd.t_s for nd in nodes]))
    return time_parameterize(q, vmax, amax, timing.sample_hz, "toppra")


@dataclass
class _PathCheck:
    p_tip: np.ndarray
    k_tip: np.ndarray
    clearance_rows: np.ndarray
    max_deviation_m: float
    min_clearance_m: float
    worst: str | None
    bad_segments: dict[int, str]  # segment index -> why

    def describe(self) -> str:
        return "; ".join(f"between nodes {i} and {i + 1}: {why}" for i, why in sorted(self.bad_segments.items()))


def _check_path(ctx: _Context, nodes: list[NodePlan], traj: TimedTrajectory) -> _PathCheck:
    """Forward kinematics, deviation, joint limits and clearance on the rows and between them."""
    chain = ctx.chain
    rows = forward_kinematics(chain, traj.q_rad)
    # Dense samples: the rows, the midpoints between them, and a grid fine enough that no joint moves more than
    # CHECK_STEP_RAD between samples whatever the output rate.
    t_mid = 0.5 * (traj.t_s[1:] + traj.t_s[:-1])
    step_s = CHECK_STEP_RAD / ctx.mission.max_joint_velocity_rad_s
    t_grid = np.arange(traj.t_s[0], traj.t_s[-1], step_s)[1:]
    t_mid = np.unique(np.concatenate([t_mid, t_grid]))
    t_mid = t_mid[~np.isin(t_mid, traj.t_s)]
    q_mid = evaluate(traj, t_mid)[0]
    mid = forward_kinematics(chain, q_mid)
    t_all = np.concatenate([traj.t_s, t_mid])
    order = np.argsort(t_all, kind="stable")
    t_all = t_all[order]
    p_all = np.concatenate([rows.p_base_tip, mid.p_base_tip])[order]
    q_all = np.concatenate([traj.q_rad, q_mid])[order]
    pts_all = np.concatenate([rows.p_base_points, mid.p_base_points])[order]
    node_t = traj.t_s[traj.node_rows]
    seg = np.clip(np.searchsorted(node_t, t_all, side="right") - 1, 0, len(nodes) - 2)
    bad: dict[int, str] = {}
    ends = np.array([n.target.p_base_tip for n in nodes])
    if ctx.floating is not None:  # the environment (and inertial targets) where the floating base really is
        pts_all, p_all, ends = ctx.floating.in_inertial(traj, nodes, t_all, pts_all, p_all, ends)
    # Deviation of the tool from the Cartesian path between nodes.
    dev = np.zeros(t_all.size)
    for i in range(len(nodes) - 1):
        sel = seg == i
        a, b = ends[i], ends[i + 1]
        if ctx.circle is not None:
            dev[sel] = distance_to_arc(p_all[sel], ctx.circle, a, b)
        else:
            dev[sel] = distance_to_segment(p_all[sel], a, b)
    limit_dev = ctx.mission.max_path_deviation_m
    if limit_dev is not None:
        for i in np.unique(seg[dev > limit_dev]):
            bad[int(i)] = f"the tool leaves its path by {1e3 * dev[seg == i].max():.2f} mm > {1e3 * limit_dev:.2f} mm"
    # Joint limits between the nodes (the spline can overshoot).
    over = np.max(np.abs(q_all), axis=1) > chain.joint_limit_rad + 1e-12
    for i in np.unique(seg[over]):
        bad.setdefault(int(i), "a joint overshoots its limit between the nodes")
    clearance_rows = np.full(traj.t_s.size, np.inf)
    min_clear = float("inf")
    worst = None
    if ctx.scene is not None:
        clear_all = ctx.scene.clearance_batch(pts_all)
        clearance_rows = clear_all[np.argsort(order, kind="stable")[: traj.t_s.size]]
        j = int(np.argmin(clear_all))
        min_clear = float(clear_all[j])
        worst = f"t = {t_all[j]:.3f} s: {ctx.scene.worst(pts_all[j])}"
        low = clear_all < ctx.margin_m
        for i in np.unique(seg[low]):
            k = int(np.argmin(np.where(seg == i, clear_all, np.inf)))
            bad.setdefault(
                int(i),
                f"clearance {1e3 * clear_all[k]:.2f} mm < margin {1e3 * ctx.margin_m:.2f} mm at t = {t_all[k]:.3f} s "
                f"({ctx.scene.worst(pts_all[k])})",
            )
    return _PathCheck(rows.p_base_tip, rows.k_base_tip, clearance_rows, float(dev.max(initial=0.0)), min_clear,
                      worst, bad)


def _refine(ctx: _Context, nodes: list[NodePlan], bad_segments: dict[int, str]) -> tuple[int, str] | None:
    """Insert a node in the middle of every bad segment (in place).  Returns (node, reason) on failure."""
    for i in sorted(bad_segments, reverse=True):
        left, right = nodes[i], nodes[i + 1]
        inserted_here = sum(1 for n in nodes if n.inserted)
        if inserted_here > MAX_INSERTED_PER_SEGMENT * (len(ctx.mission.nodes) - 1):
            return i, f"too many nodes inserted; still {bad_segments[i]} between nodes {i} and {i + 1}"
        p = point_between(left.target.p_base_tip, right.target.p_base_tip, 0.5, ctx.circle)
        k = slerp(left.target.k_base_tip, right.target.k_base_tip, 0.5)
        t = 0.5 * (left.t_s + right.t_s)
        target = Target(p, k) if ctx.floating is None else ctx.floating.between(left, right, t, ctx.circle)
        planned = _solve_between(ctx, t, target, left, right)
        if not planned.result.success:
            return i, f"an intermediate node between nodes {i} and {i + 1} ({bad_segments[i]}): {planned.result.reason}"
        nodes.insert(i + 1, planned)
    return None


def _solve_between(ctx: _Context, t_s: float, target: Target, left: NodePlan, right: NodePlan) -> NodePlan:
    """An inserted node between ``left`` and ``right``.  With the clearance search, the joint-space midpoint of
    the two neighbours is its joint reference (the branches, the seed and the joint step the search keeps
    small) and the left neighbour's backbone is searched first, so that the new arm lies between its
    neighbours instead of wherever the left one would lead; without it, the plain solve from the left one."""
    if ctx.search is None or not (left.result.success and right.result.success):
        return ctx.solve(None, t_s, target, left)
    from hyperik.clearance.node import solve_node

    t0 = work_clock()
    q_mid = 0.5 * (left.result.q_rad + right.result.q_rad)
    sol = solve_node(ctx.chain, target, ctx.node_scene(t_s), ctx.mission.ik, ctx.search, q_previous=q_mid,
                     warm=left.params)
    return NodePlan(
        None, t_s, target, sol.result, sol.clearance_m, sol.default_clearance_m, sol.params,
        work_clock() - t0, sol.evaluations, sol.default_result.solve_time_s,
    )


def _node_stages(nodes_s: float, nodes: list[NodePlan]) -> dict[str, float]:
    """The node stage's wall time and its parts: the plain IK solves, and the rest (the clearance search)."""
    ik_s = float(sum(n.ik_time_s for n in nodes))
    return {"nodes_s": nodes_s, "nodes_ik_s": ik_s, "nodes_search_s": max(nodes_s - ik_s, 0.0)}


def _failed(
    mission: Mission,
    nodes: list[NodePlan],
    reason: str,
    failed_node: int | None,
    stages: dict[str, float],
    traj: TimedTrajectory | None = None,
    check: _PathCheck | None = None,
) -> Plan:
    empty = np.zeros((0, 3))
    return Plan(
        mission, tuple(nodes), traj,
        check.p_tip if check else empty, check.k_tip if check else empty,
        check.clearance_rows if check else np.zeros(0),
        False, reason, failed_node,
        max_path_deviation_m=check.max_deviation_m if check else float("nan"),
        min_clearance_dense_m=check.min_clearance_m if check else float("nan"),
        worst=check.worst if check else None,
        stage_times_s=stages,
    )
