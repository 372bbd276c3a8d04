"""The nodes of a plan solved one after another (:class:`NodeSolver`): the plain IK solve or, with a scene and
``optimize``, the clearance search (:mod:`hyperik.clearance.node`); nodes inserted between two; the mission's
start and end configurations checked.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from hyperik.jit import helper_running, wait_for_helper, work_clock
from hyperik.kinematics.chain import forward_kinematics
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import Target, reaching
from hyperik.kinematics.solver import solve, warm_parameters
from hyperik.mission import Mission, MissionError
from hyperik.planning.base import base_strategy
from hyperik.planning.failure import Failure, inserted_failure, path_failure
from hyperik.planning.motion_check import MotionChecker
from hyperik.planning.path_geometry import Circle, circle_through
from hyperik.planning.result import NodePlan

KERNEL_LOAD_EVALUATIONS = 60  # the clearance search's budget on the target that loads the kernels
_KERNELS_LOADED: set[tuple[bool, bool]] = set()  # what load_kernels has loaded in this process (a sweep worker)
MAX_INSERTED_PER_SEGMENT = 16
EQUAL_CLEARANCE_M = 0.002  # two node answers this close in clearance are equally clear
STEP_SAMPLES = 12  # samples of the straight motion from the previous node a trial's step cost measures
STEP_WEIGHT = 1.0  # objective (m) per metre the step's least clearance falls short of the margin


def scene_of(mission: Mission):
    """The mission's :class:`hyperik.clearance.collision.CollisionScene`, or None in free space."""
    env = mission.environment
    if env is None or env.is_empty:
        return None
    from hyperik.clearance.collision import CollisionScene

    return CollisionScene(env, mission.link_radius_m, mission.source_path.parent)


def check_configurations(mission: Mission, scene=None) -> None:
    """Raise :class:`hyperik.mission.MissionError` where the mission's start or end configuration is not clear
    of the environment and of the arm's own links by the margin, or where a node given in the environment's
    frame is blocked (:func:`hyperik.clearance.blocked.blocked_pose`); ``scene``: the mission's, if built."""
    from hyperik.clearance.blocked import blocked_pose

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
    for i, node in enumerate(mission.nodes if scene is not None else ()):
        if node.frame != mission.environment_frame:
            continue  # a base-frame node of a floating base: where it lies in the scene depends on the motion
        why = blocked_pose(mission.chain, Target(node.p_tip, node.k_tip), scene, margin)
        if why is not None:
            field = f"trajectory.nodes[{i}].position_m" if mission.trajectory_kind == "waypoints" else "trajectory"
            problems.append((field, f"node {i} ({', '.join(f'{x:g}' for x in node.p_tip)} m): {why}"))
    if problems:
        raise MissionError(str(mission.source_path), problems)


def default_note(sol, q_step: np.ndarray | None, settings, default_step_blocked: Callable[[], bool]) -> str:
    """Why the search's answer ``sol`` (:class:`hyperik.clearance.node.NodeSolution`) is less clear than the
    default arm (the mission's psi and rho) by more than ``EQUAL_CLEARANCE_M``, else "": the motion to the
    default arm is blocked (``default_step_blocked()``, asked only then: it checks a motion), both are past
    the cap, or the continuity term (the joint step from ``q_step`` (n,) rad) outweighs the difference."""
    default = sol.default_result
    chosen_mm, default_mm = 1e3 * sol.clearance_m, 1e3 * sol.default_clearance_m
    if not (default.success and sol.result.success and chosen_mm < default_mm - 1e3 * EQUAL_CLEARANCE_M):
        return ""
    head = f"less clear than the default arm ({default_mm:.1f} mm): "
    cap_mm = 1e3 * settings.clearance_cap_m
    if default_step_blocked():
        return head + "the straight joint motion from the previous node to the default arm is blocked"
    if chosen_mm >= cap_mm:
        return head + f"both are past the search's {cap_mm:g} mm cap, so the nearer arm in joint space is kept"
    if q_step is not None:
        step_default = float(np.linalg.norm(default.q_rad - q_step))
        step_chosen = float(np.linalg.norm(sol.result.q_rad - q_step))
        weight_mm = 1e3 * settings.joint_step_weight_m_per_rad
        if weight_mm * (step_default - step_chosen) >= min(default_mm, cap_mm) - chosen_mm:
            return head + (f"continuity: it is {step_default:.2f} rad of joint motion from the previous node, this "
                           f"arm {step_chosen:.2f} rad, and the search counts {weight_mm:g} mm of clearance a radian")
    return head + "the search's other terms (the motion from the previous node, the base) scored it better"


def easy_target(chain) -> Target:
    """The target that loads the kernels: the tip of the arm bent evenly by a quarter of its joint limit (at
    most 0.3 rad a joint)."""
    pose = forward_kinematics(chain, np.full(chain.dof, min(0.25 * chain.joint_limit_rad, 0.3)))
    return Target(pose.p_base_tip, pose.k_base_tip)


class NodeSolver:
    """What the node solves of one plan of ``mission`` share: its scene, the search settings (seeded by
    ``search_seed``, else the mission's seed), the base strategy (from ``base_start``,
    :func:`hyperik.planning.base.base_strategy`) and the motion check."""

    def __init__(self, mission: Mission, search_seed: int | None = None, base_start=None) -> None:
        self.mission = mission
        self.chain = mission.chain
        self.scene = scene_of(mission)
        self.base = base_strategy(mission, self.scene, base_start)
        self.search = None
        if self.scene is not None or self.base.searches:
            seed = mission.optimize.seed if search_seed is None else search_seed
            self.search = mission.search_settings(seed=seed)
        env = mission.environment
        self.margin_m = env.clearance_margin_m if env is not None else 0.0
        self.checker = MotionChecker(self.chain, self.scene, self.margin_m)
        self.circle: Circle | None = None
        if mission.trajectory_kind == "circle" and len(mission.nodes) >= 3:
            self.circle = circle_through(np.array([n.p_tip for n in mission.nodes]))

    def solve(self, source_index: int | None, t_s: float, target: Target, previous: NodePlan | None) -> NodePlan:
        """The node at ``t_s`` for ``target`` (base frame), continuing from ``previous``; solved again with a
        longer backbone where none of the mission's reaches (:func:`hyperik.kinematics.parameters.reaching`)."""
        node = self._solve(source_index, t_s, target, previous, self.mission.ik)
        if node.result.failure is Outcome.BACKBONE:
            longer = reaching(self.chain, self.mission.ik, target.p_base_tip)
            if longer is not self.mission.ik:
                again = self._solve(source_index, t_s, target, previous, longer)
                node = replace(again, solve_time_s=again.solve_time_s + node.solve_time_s) if again.result.success \
                    else node
        return node

    def _solve(self, source_index, t_s, target, previous: NodePlan | None, base) -> NodePlan:
        t0 = work_clock()
        q_prev = previous.result.q_rad if previous is not None and previous.result.success else None
        # The previous node's chosen knobs (backbone, and psi/rho where the search chose them) start this one.
        warm = previous.params if previous is not None and previous.result.success else None
        if self.search is not None:
            return self._searched(source_index, t_s, target, q_prev, warm, t0, q_prev, base)
        result = solve(self.chain, target, base, q_reference=q_prev, warm=warm)
        clearance = self.clearance(result.p_base_points) if result.success else float("nan")
        params = warm_parameters(result.parameters, base) if result.success else base
        return NodePlan(
            source_index, t_s, target, result, clearance, clearance, params, work_clock() - t0,
            result.attempts, result.solve_time_s,
        )

    def solve_between(self, t_s: float, target: Target, left: NodePlan, right: NodePlan) -> NodePlan:
        """A node inserted between ``left`` and ``right``: searched from the joint-space midpoint of the two
        and the left one's backbone, so that it lies between them; without the search, solved from the left."""
        if self.search is None or not (left.result.success and right.result.success):
            return self.solve(None, t_s, target, left)
        q_mid = 0.5 * (left.result.q_rad + right.result.q_rad)
        return self._searched(None, t_s, target, q_mid, left.params, work_clock(), None, self.mission.ik)

    def _searched(self, source_index, t_s, target, q_reference, warm, t0: float, step_from, knobs) -> NodePlan:
        """The node searched for clearance from ``knobs``; where the straight motion from ``step_from`` (the
        previous node's joints, or None) to the answer is blocked, searched again with it in the objective
        (:class:`StepCost`), that answer kept where it is as clear and its motion clear."""
        from hyperik.clearance.node import solve_node

        scene = self.base.node_scene(t_s)
        sol = solve_node(self.chain, target, scene, knobs, self.search, q_previous=q_reference, warm=warm)
        evaluations = sol.evaluations
        if self._step_blocked(step_from, sol, scene):
            again = solve_node(self.chain, target, scene, knobs, self.search, q_previous=q_reference,
                               warm=warm, cost=StepCost(self.chain, scene, step_from, self.search.margin_m))
            evaluations += again.evaluations
            as_clear = again.clearance_m >= min(sol.clearance_m - EQUAL_CLEARANCE_M, self.search.clearance_cap_m)
            if again.success and as_clear and not self._step_blocked(step_from, again, scene):
                sol = again
        note = default_note(sol, q_reference, self.search,
                            lambda: self._motion_blocked(step_from, sol.default_result.q_rad, scene))
        return NodePlan(
            source_index, t_s, target, sol.result, sol.clearance_m, sol.default_clearance_m, sol.params,
            work_clock() - t0, evaluations, sol.default_result.solve_time_s, note,
        )

    def _step_blocked(self, q_reference: np.ndarray | None, sol, scene) -> bool:
        """Whether the straight joint motion from ``q_reference`` to a clear answer ``sol`` is blocked in
        ``scene`` (False for an answer not clear anyway)."""
        if not sol.success or not sol.clearance_m >= self.search.margin_m:
            return False
        return self._motion_blocked(q_reference, sol.result.q_rad, scene)

    def _motion_blocked(self, q_from: np.ndarray | None, q_to: np.ndarray, scene) -> bool:
        """Whether the straight joint motion from ``q_from`` (None: none) to ``q_to`` comes below the margin,
        or past a joint limit, in ``scene``."""
        if q_from is None:
            return False
        checker = MotionChecker(self.chain, scene, self.search.margin_m)
        return checker.first_blocked(np.array([q_from, q_to])) is not None

    def clearance(self, points: np.ndarray | None) -> float:
        if self.scene is None or points is None:
            return float("inf")
        return float(self.scene.clearance(points))

    def load_kernels(self) -> None:
        """Load the compiled kernels a node solve uses (half a second of loading, not solving), once a process:
        one solve of :func:`easy_target`, searched where the plan searches.  While a first compile's helper
        compiles the first pass (:mod:`hyperik.planning.compile`), this process compiles the rest."""
        kind = (self.search is not None, self.scene is not None and bool(self.scene.meshes))
        if kind in _KERNELS_LOADED:
            return
        _KERNELS_LOADED.add(kind)
        chain, target = self.chain, easy_target(self.chain)
        if self.search is None:
            result = solve(chain, target, self.mission.ik)
            self.clearance(result.p_base_points)
            return
        from hyperik.clearance.node import load_search_kernels, solve_node

        if helper_running():  # a first compile: the first pass in the helper, the rest here meanwhile
            self.checker.load_kernels()
            load_search_kernels(chain, target, self.scene, self.mission.ik, self.search)
        wait_for_helper()
        solve_node(chain, target, self.scene, self.mission.ik,
                   replace(self.search, max_evaluations=KERNEL_LOAD_EVALUATIONS))

    def insert_nodes(self, nodes: list[NodePlan], bad_segments: dict) -> tuple[int, Failure] | None:
        """Insert a node in the middle of every bad segment of ``nodes`` (in place; ``bad_segments``: segment
        -> :class:`hyperik.planning.path_check.BadSegment`); (node, failure) where one fails."""
        for i in sorted(bad_segments, reverse=True):
            left, right = nodes[i], nodes[i + 1]
            inserted_here = sum(1 for n in nodes if n.inserted)
            if inserted_here > MAX_INSERTED_PER_SEGMENT * (len(self.mission.nodes) - 1):
                pending = {k: why for k, why in bad_segments.items() if k <= i}  # (their numbers still hold)
                return i, path_failure(nodes, pending, f", {inserted_here} in all, too many")
            t = 0.5 * (left.t_s + right.t_s)
            planned = self.solve_between(t, self.base.inserted_target(left, right, t, self.circle), left, right)
            if not planned.result.success:
                return i, inserted_failure(nodes, i, bad_segments[i], planned.result.reason)
            nodes.insert(i + 1, planned)
        return None


def node_stages(nodes_s: float, nodes: list[NodePlan]) -> dict[str, float]:
    """The node stage's wall time and its parts: the plain IK solves, and the rest (the clearance search)."""
    ik_s = float(sum(n.ik_time_s for n in nodes))
    return {"nodes_s": nodes_s, "nodes_ik_s": ik_s, "nodes_search_s": max(nodes_s - ik_s, 0.0)}


class StepCost:
    """A trial's cost (:data:`hyperik.clearance.trials.TrialCost`): ``STEP_WEIGHT`` times how far the least
    clearance of the straight motion from ``q_from`` (n,) rad to it, at ``STEP_SAMPLES`` points, falls short
    of ``margin_m``.  A preference, not a check: the chosen answer's motion is checked densely afterwards."""

    def __init__(self, chain, scene, q_from: np.ndarray, margin_m: float) -> None:
        self.chain, self.scene, self.q_from, self.margin_m = chain, scene, np.asarray(q_from, dtype=float), margin_m
        self.u = np.linspace(0.0, 1.0, STEP_SAMPLES + 2)[1:-1]

    def __call__(self, q: np.ndarray, clearance_m: np.ndarray) -> np.ndarray:
        q = np.atleast_2d(q)
        samples = self.q_from + (q[:, None, :] - self.q_from) * self.u[None, :, None]  # (B, S, n)
        points = forward_kinematics(self.chain, samples.reshape(-1, q.shape[1])).p_base_points
        # (capped at the margin: a sample clearer than that costs nothing, so it need not be measured exactly)
        least = self.scene.clearance_batch(points, self.margin_m).reshape(q.shape[0], -1).min(axis=1)
        return STEP_WEIGHT * np.maximum(self.margin_m - least, 0.0)
