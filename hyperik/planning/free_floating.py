"""A plan on a free-floating servicer (:class:`FloatingBase`): every joint motion turns and shifts the base
(momentum conservation, :mod:`hyperik.dynamics`), while the environment stays in the inertial frame (the base
frame at t = 0).  Each node is searched from its base pose estimated along the straight joint path from the one
before; the drift depends on the whole path (the system is nonholonomic), so inertial targets are re-targeted
where the base is on the joint path through all the nodes until the tool meets each within ``SETTLE_TOLERANCE``.
The path and the transfers are checked where the base really is, and the mission settled again from where the
approach leaves the base until they meet within ``START_TOLERANCE`` (a fixed point: the gap shrinks 8 to 11
times a round on the truss servicer, and the rounds head for where it ends, :func:`_extrapolated`).  What the
base adds to the plan's files: :class:`FloatingMotion`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from hyperik.dynamics.base_motion import PathMotion, PathPieces, path_motion, pose_change, straight_path
from hyperik.dynamics.mass import Bodies
from hyperik.dynamics.momentum import base_twist, system_momentum
from hyperik.dynamics.poses import InertialTarget, directions_to_inertial, identity_pose, to_inertial
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import Target
from hyperik.kinematics.solver import solve, solve_with
from hyperik.planning.base import BaseMotion, BaseStrategy, target_between
from hyperik.planning.failure import node_name
from hyperik.planning.floating_scene import DriftingScene, FollowedScene, MovedScene
from hyperik.planning.joint_path import joint_path
from hyperik.planning.path_geometry import angle_between, point_between, slerp
from hyperik.planning.result import MISSION
from hyperik.planning.trajectory import TimedTrajectory, path_parts
from hyperik.planning.transfer import DenseCheck
from hyperik.report.plan_files import (
    BASE_COLUMNS,
    BASE_TARGET_COLUMNS,
    INERTIAL_TARGET_COLUMNS,
    INERTIAL_TOOL_COLUMNS,
)

ESTIMATE_ROUNDS = 4  # plain solves of a node for the first estimate of its base pose (inertial targets)
SETTLE_TOLERANCE = 1e-8  # the tool meets every node in the inertial frame within this (m, rad)
MAX_SETTLE_ROUNDS = 40
MAX_PASSES = 8  # settle, time and check the path, again where the check inserted nodes
LINE_STEP_RAD = 0.1  # the search's estimate of a node's drift: RK4 steps of at most this joint motion
MAX_LINE_STEPS = 16
TRANSFER_ATTEMPTS = 4  # plans of a transfer, each against the drift of the one before where that was not clear
TRANSFER_ALLOWANCE_M = 0.003  # more margin each further attempt plans with (the base drifts off the estimate)
START_TOLERANCE = 2e-9  # the approach ends this near (m, rad) the base's pose the mission was settled from
MAX_START_ROUNDS = 16
COLUMNS = BASE_COLUMNS + INERTIAL_TOOL_COLUMNS  # what a floating base adds to trajectory.csv


def trajectory_motion(chain: Chain, bodies: Bodies, traj: TimedTrajectory, t_s: np.ndarray | None = None,
                      start: np.ndarray | None = None) -> PathMotion:
    """The base's motion along ``traj`` from ``start`` (7,) (default: the origin), its poses at ``t_s``
    (default: the rows); each part of a joined trajectory integrated over its own path."""
    t = traj.t_s if t_s is None else np.asarray(t_s, dtype=float).reshape(-1)
    poses = np.empty((t.size, 7))
    pose = identity_pose() if start is None else np.asarray(start, dtype=float)
    attitude, position, change, steps = 0.0, float(np.linalg.norm(pose[:3])), 0.0, 0
    for spline, u, which in path_parts(traj, t):
        if spline is None:  # an arm at rest: the base stays
            poses[which] = pose
            continue
        part = path_motion(chain, bodies, PathPieces(spline.x, spline.c), u, pose)
        poses[which] = part.poses[1:-1]
        pose = part.poses[-1]
        attitude, position = max(attitude, part.max_attitude_rad), max(position, part.max_position_m)
        change, steps = max(change, part.halving_change), steps + part.steps
    return PathMotion(poses, attitude, position, change, steps)


@dataclass(frozen=True)
class NodeTargets:
    """The inertial targets of a plan's W nodes: points ``p_tip`` (W, 3) m and directions ``k_tip`` (W, 3)."""

    p_tip: np.ndarray
    k_tip: np.ndarray

    def __post_init__(self) -> None:
        if self.p_tip.ndim != 2 or self.p_tip.shape[1] != 3 or self.k_tip.shape != self.p_tip.shape:
            raise InvalidInputError(f"node targets: expected (W, 3) and (W, 3), got {self.p_tip.shape}, "
                                    f"{self.k_tip.shape}")


def _target_columns(nodes, targets: NodeTargets | None) -> tuple[tuple[str, ...], np.ndarray]:
    """The nodes.csv columns of the targets: base-frame (``target_base_*``), inertial where given."""
    base = np.array([np.r_[n.target.p_base_tip, n.target.k_base_tip] for n in nodes]).reshape(-1, 6)
    if targets is None:
        return BASE_TARGET_COLUMNS, base
    return BASE_TARGET_COLUMNS + INERTIAL_TARGET_COLUMNS, np.column_stack([base, targets.p_tip, targets.k_tip])


@dataclass(frozen=True)
class MomentumCheck:
    """The largest total momentum (kg m/s, kg m^2/s), and either against the parts' magnitudes that cancel."""

    max_linear: float
    max_angular: float
    max_ratio: float


@dataclass(frozen=True)
class FloatingTargets(BaseMotion):
    """A free-floating base whose plan failed before its motion was known: the nodes' targets."""

    targets_frame: str
    targets: NodeTargets | None = None

    def summary_block(self, mission) -> dict:
        return {"free_floating": _masses(self.targets_frame, mission)}

    def target_columns(self, nodes) -> tuple[tuple[str, ...], np.ndarray]:
        return _target_columns(nodes, self.targets)


@dataclass(frozen=True)
class FloatingMotion(BaseMotion):
    """The free-floating base along a plan's K trajectory rows: ``motion`` its poses (K, 7) in the inertial
    frame (position m, quaternion w x y z) and drift (:class:`hyperik.dynamics.base_motion.PathMotion`);
    ``p_tip``, ``k_tip`` (K, 3) the tool's inertial pose; ``target_error`` the tool's largest miss (m, rad) of
    the mission's nodes in their targets' frame; ``targets`` the nodes' inertial targets (None for base-frame
    targets); ``phase_turns_rad`` each phase's largest turn of the base from its start (rad)."""

    targets_frame: str
    motion: PathMotion
    p_tip: np.ndarray
    k_tip: np.ndarray
    momentum: MomentumCheck
    target_error: tuple[float, float]
    settle_rounds: int = 0
    targets: NodeTargets | None = None
    phase_turns_rad: tuple[tuple[str, float], ...] = ()

    @property
    def poses(self) -> np.ndarray:
        return self.motion.poses

    @property
    def max_attitude_rad(self) -> float:
        return self.motion.max_attitude_rad

    @property
    def max_position_m(self) -> float:
        return self.motion.max_position_m

    @property
    def max_target_error_m(self) -> float:
        return self.target_error[0]

    @property
    def max_target_error_rad(self) -> float:
        return self.target_error[1]

    def summary_block(self, mission) -> dict:
        return {"free_floating": _masses(self.targets_frame, mission) | {
            "max_base_attitude_drift_deg": math.degrees(self.max_attitude_rad),
            "max_base_position_drift_m": self.max_position_m,
            "max_base_turn_by_phase_deg": {name: math.degrees(turn) for name, turn in self.phase_turns_rad},
            "max_linear_momentum_kg_m_s": self.momentum.max_linear,
            "max_angular_momentum_kg_m2_s": self.momentum.max_angular,
            "max_momentum_ratio": self.momentum.max_ratio,
            "max_target_position_error_m": self.target_error[0],
            "max_target_direction_error_rad": self.target_error[1],
            "settle_rounds": self.settle_rounds,
            "integration_steps": self.motion.steps,
            "integration_halving_change": self.motion.halving_change,
            "base_attitude_in_objective": bool(mission.optimize.enabled and mission.optimize.base_attitude),
        }}

    def trajectory_columns(self, rows: int) -> tuple[tuple[str, ...], np.ndarray]:
        return COLUMNS, np.column_stack([self.poses, self.p_tip, self.k_tip])

    def target_columns(self, nodes) -> tuple[tuple[str, ...], np.ndarray]:
        return _target_columns(nodes, self.targets)


def _masses(targets_frame: str, mission) -> dict:
    return {"targets_frame": targets_frame, "base_mass_kg": mission.mass.base_mass_kg,
            "arm_mass_kg": mission.mass.arm_mass_kg}


def phase_turns_rad(poses: np.ndarray, phases: tuple[str, ...], row_phase: np.ndarray) -> tuple[tuple[str, float], ...]:
    """Each of ``phases`` with rows (``row_phase`` (K,)): the largest turn (rad) of ``poses`` on them."""
    out = []
    for i, name in enumerate(phases):
        rows = np.flatnonzero(row_phase == i)
        if rows.size:
            quats, first = poses[rows, 3:], poses[rows[0], 3:]
            sign = np.where(quats @ first < 0, -1.0, 1.0)[:, None]  # q and -q are one attitude
            gap = np.linalg.norm(quats - sign * first, axis=1)
            out.append((name, float(np.max(4.0 * np.arcsin(np.minimum(gap / 2.0, 1.0))))))
    return tuple(out)


def _blend(a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    """A pose (7,) a fraction ``u`` of the way from pose ``a`` to ``b`` (positions straight, attitude nlerp)."""
    out = (1 - u) * a + u * b
    if a[3:] @ b[3:] < 0:
        out[3:] = (1 - u) * a[3:] - u * b[3:]
    out[3:] /= np.linalg.norm(out[3:])
    return out


class FloatingBase(BaseStrategy):
    """The base strategy of a free-floating servicer in ``scene``, from ``start`` (7,) (:meth:`replan_from`)
    or the origin; it keeps the estimated base pose and the inertial target at each node time ``t_s``."""

    transfer_attempts = TRANSFER_ATTEMPTS
    transfers_apart = False  # the retreat starts where the approach and the mission leave the base
    transfer_allowance_m = TRANSFER_ALLOWANCE_M

    def __init__(self, mission, scene, start: np.ndarray | None = None) -> None:
        self.scene = scene
        self.mission, self.chain, self.bodies = mission, mission.chain, mission.mass.bodies
        self.inertial = mission.targets_frame == "inertial"
        env = mission.environment
        self.margin_m = env.clearance_margin_m if env is not None else 0.0
        self.start_pose = identity_pose() if start is None else np.asarray(start, dtype=float)
        self.poses: dict[float, np.ndarray] = {0.0: self.start_pose}
        self.targets: dict[float, InertialTarget] = (
            {n.t_s: InertialTarget(n.p_tip, n.k_tip) for n in mission.nodes} if self.inertial else {})
        self.anchor = (self.start_pose, None)  # (pose, joints) of the last mission node: the next one's drift
        from hyperik.planning.quiet_base import QuietBase

        self.quiet = QuietBase.of(self, mission.optimize)
        self.searches = self.quiet is not None
        self.connects = False  # one spline through the nodes, not runs joined by connections
        self.search = None  # the node search's settings (settled_plan)
        self.settle_rounds = 0  # rounds of re-targeting, in all
        self._path: Callable | None = None  # the plan's timing and check of solved nodes (settled_plan)
        self._failed: Callable | None = None
        self._replan: np.ndarray | None = None  # where the next plan should start from (replan_from)
        self._checked: dict[str, str | None] = {}  # phase -> where its last check found the least clearance
        self._last_end: tuple[object, np.ndarray] | None = None  # (the path measured by _end_of, its end pose)

    def node_target(self, index: int, node, previous) -> Target:
        """Mission node ``index``'s target seen from the base pose estimated there (kept)."""
        given = self.targets[node.t_s] if self.inertial else node.target
        if previous is None:
            self.poses[node.t_s] = self.start_pose
            return self._in_base(self.start_pose, given)
        q_prev = previous.result.q_rad
        start = self.anchor[0] if self.anchor[1] is None else self._after(*self.anchor, q_prev)
        self.poses[previous.t_s] = start
        self.anchor = (start, q_prev)
        pose = start
        for _ in range(ESTIMATE_ROUNDS):
            plain = solve(self.chain, self._in_base(pose, given), self.mission.ik, q_reference=q_prev,
                          warm=previous.params)
            if not plain.success:
                break
            pose = self._after(start, q_prev, plain.q_rad)
            if not self.inertial:
                break
        self.poses[node.t_s] = pose
        return self._in_base(pose, given)

    def _after(self, start: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """The base's pose after the straight joint path q0 -> q1 (n,) from ``start`` (7,)."""
        steps = int(np.clip(np.ceil(float(np.max(np.abs(q1 - q0), initial=0.0)) / LINE_STEP_RAD), 2, MAX_LINE_STEPS))
        return path_motion(self.chain, self.bodies, straight_path(q0, q1), np.array([0.0, 1.0]), start, steps).poses[-1]

    @staticmethod
    def _in_base(pose: np.ndarray, target: InertialTarget | Target) -> Target:
        """A node's target in the base frame at ``pose`` (a base-frame target as it is)."""
        return target.in_base(pose) if isinstance(target, InertialTarget) else target

    def pose_near(self, t_s: float) -> np.ndarray:
        """The estimated base pose at node time ``t_s``: a node's own, else blended from its neighbours'."""
        if t_s in self.poses:
            return self.poses[t_s]
        times = np.array(sorted(self.poses))
        i = int(np.searchsorted(times, t_s))
        if i == 0 or i == times.size:
            return self.poses[float(times[min(i, times.size - 1)])]
        a, b = float(times[i - 1]), float(times[i])
        return _blend(self.poses[a], self.poses[b], (t_s - a) / (b - a))

    def node_scene(self, t_s: float) -> MovedScene:
        return MovedScene(self.scene, self.pose_near(t_s))

    def inserted_target(self, left, right, t_s: float, circle) -> Target:
        """Half way between ``left``'s and ``right``'s targets, in the inertial frame for inertial targets."""
        if not self.inertial:
            return target_between(left.target, right.target, circle)
        a, b = self.targets[left.t_s], self.targets[right.t_s]
        self.targets[t_s] = InertialTarget(point_between(a.p_tip, b.p_tip, 0.5, circle), slerp(a.k_tip, b.k_tip, 0.5))
        self.poses[t_s] = self.pose_near(t_s)
        return self.targets[t_s].in_base(self.poses[t_s])

    def samples_in_environment(self, traj: TimedTrajectory, nodes, t_s: np.ndarray, points: np.ndarray,
                               tip: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The arm's points (S, M+1, 3) at times ``t_s`` (S,) in the inertial frame, and the tool's points and
        the nodes' targets too for inertial targets; the base's poses at the nodes kept as their estimates."""
        poses = trajectory_motion(self.chain, self.bodies, traj, t_s, self.start_pose).poses
        for node, row in zip(nodes, traj.node_rows, strict=True):
            self.poses[node.t_s] = poses[np.searchsorted(t_s, traj.t_s[row])]
        moved = to_inertial(poses, points)
        if not self.inertial:
            return moved, tip, ends
        return moved, to_inertial(poses, tip), self._wanted(nodes)[0]

    def settled_plan(self, nodes: list, search, path: Callable, failed: Callable):
        """The plan of the solved ``nodes``: settled, made quiet (:mod:`hyperik.planning.quiet_base`), timed
        and checked by ``path``."""
        self.search, self._path, self._failed = search, path, failed
        return self._settled_path(nodes, quiet=self.quiet is not None)

    def _settled_path(self, nodes: list, quiet: bool):
        for passed in range(MAX_PASSES):
            if self.inertial:
                nodes, used, failure = self.settled(nodes)
                self.settle_rounds += used
                if failure is not None:
                    return self._failed(nodes, *failure)
            if passed == 0 and quiet:
                nodes = self.quiet.quieter(nodes)  # (settled again inside, for inertial targets)
            plan = self._path(list(nodes))  # (a copy: the check inserts its nodes into the list it is given)
            if not plan.success:
                return plan
            if not self.inertial or len(plan.nodes) == len(nodes):
                return self._with_motion(plan, self.start_pose)
            nodes = list(plan.nodes)
        return self._failed(nodes, f"inertial targets: nodes were still inserted after {MAX_PASSES} passes", None)

    def settled(self, nodes: list) -> tuple[list, int, tuple[str, int | None] | None]:
        """The nodes re-targeted until met, the rounds taken, and (reason, node) where that fails."""
        for node in nodes:  # an inserted node keeps the inertial pose it was inserted at
            if node.t_s not in self.targets:
                self.targets[node.t_s] = InertialTarget.of(self.pose_near(node.t_s), node.target)
        for used in range(MAX_SETTLE_ROUNDS + 1):
            poses = self.node_poses(nodes)
            for node, pose in zip(nodes, poses, strict=True):
                self.poses[node.t_s] = pose
            position, direction = self.misses(nodes, poses)
            worst = int(np.argmax(np.maximum(position, direction)))
            if max(position[worst], direction[worst]) < SETTLE_TOLERANCE:
                return nodes, used, None
            if used == MAX_SETTLE_ROUNDS:
                break
            nodes, failure = self._retargeted(nodes, poses)
            if failure is not None:
                return nodes, used, failure
        why = (f"inertial targets: after {MAX_SETTLE_ROUNDS} rounds of re-targeting in the drifted base frame the "
               f"tool still misses {node_name(nodes, worst)} by {position[worst]:.3g} m, "
               f"{direction[worst]:.3g} rad")
        return nodes, MAX_SETTLE_ROUNDS, (why, worst)

    def node_poses(self, nodes: list) -> np.ndarray:
        """(W, 7) the base's pose at each node on the joint path through them all, from ``start_pose``."""
        spline, u = self.joint_path(joints_of(nodes), [n.t_s for n in nodes])
        if spline is None:
            return np.tile(self.start_pose, (len(nodes), 1))
        return path_motion(self.chain, self.bodies, PathPieces(spline.x, spline.c), u, self.start_pose).poses

    def joint_path(self, joints: list, times: list):
        """The mission's :func:`hyperik.planning.joint_path.joint_path` through ``joints`` at ``times``."""
        m = self.mission
        return joint_path(np.array(joints), m.max_joint_velocity_rad_s, m.max_joint_acceleration_rad_s2,
                          m.timing.mode, np.array(times))

    def misses(self, nodes: list, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(W,) m and (W,) rad: the tool's misses of the inertial targets, the base at ``poses`` (W, 7)."""
        fk = forward_kinematics(self.chain, np.array(joints_of(nodes)))
        want_p, want_k = self._wanted(nodes)
        return (np.linalg.norm(to_inertial(poses, fk.p_base_tip) - want_p, axis=1),
                angle_between(directions_to_inertial(poses, fk.k_base_tip), want_k))

    def _retargeted(self, nodes: list, poses: np.ndarray) -> tuple[list, tuple[str, int] | None]:
        """Every node solved again with its own knobs for its target seen from ``poses`` (W, 7)."""
        out = []
        for i, (node, pose) in enumerate(zip(nodes, poses, strict=True)):
            target = self.targets[node.t_s].in_base(pose)
            result = solve_with(self.chain, target, node.params, q_reference=node.result.q_rad)
            if not result.success:
                why = f"{node_name(nodes, i)}: re-targeted into the drifted base frame: {result.reason}"
                return nodes, (why, i)
            out.append(replace(node, target=target, result=result))
        return out, None

    def _transfer_start(self, phase: str, plan) -> np.ndarray:
        """The base's pose where ``phase`` starts: the origin, or where the mission ends."""
        if phase == "approach":
            return identity_pose()
        rows = np.flatnonzero(plan.row_phase == plan.phases.index(MISSION)) if plan.row_phase is not None else [-1]
        return plan.base.poses[rows[-1]]

    def transfer_scene(self, phase: str, plan) -> MovedScene | None:
        """The environment seen from the base at the transfer's node: for the retreat, which starts there,
        followed as the base drifts along a path (:class:`FollowedScene`)."""
        if self.scene is None:
            return None
        if phase == "approach":
            return MovedScene(self.scene, self.start_pose)
        return FollowedScene(self.scene, self._transfer_start(phase, plan), self.chain, self.bodies)

    def transfer_unfound(self, phase: str, plan, scene) -> MovedScene | None:
        """Where no retreat is clear along its way as the base drifts (:class:`FollowedScene`), the retreat is
        planned against the environment seen from the base where it starts, then against the drift the check
        of each attempt measures; else None."""
        return MovedScene(scene.scene, scene.pose) if isinstance(scene, FollowedScene) else None

    def transfer_checked(self, phase: str, plan, transfer, retime):
        """The plan, the transfer measured where the base really is (not found below the margin; the approach
        first meets the mission's start, :meth:`_met_at_start`), and the drifting scene a further attempt plans
        against (None in free space)."""
        if phase == "approach":
            plan, transfer, failure = self._met_at_start(plan, transfer, retime)
            if failure is not None:
                self._replan = self._end_of(transfer) if transfer.trajectory is not None else None
                return replace(plan, success=False, reason=failure), transfer, None
        checked, drifting = self._in_environment(phase, plan, transfer)
        if phase == "approach":
            self._replan = None if checked.found else self._end_of(checked)
        return plan, checked, drifting

    def _end_of(self, approach) -> np.ndarray:
        """(7,) the base's pose where ``approach`` leaves it (from the inertial origin): along its timed
        trajectory, or where it is not timed yet, along the path its timing is given (the drift depends on the
        path alone: the same pose where the timing keeps that path)."""
        traj = approach.trajectory
        key = traj if traj is not None else approach.waypoints_rad  # (the same object: the same path, measured once)
        if self._last_end is not None and self._last_end[0] is key:
            return self._last_end[1]
        if traj is not None:
            end = trajectory_motion(self.chain, self.bodies, traj, traj.t_s[-1:]).poses[-1]
        else:
            m = self.mission
            spline, _ = approach.timed_path(m.max_joint_velocity_rad_s, m.max_joint_acceleration_rad_s2)
            end = path_motion(self.chain, self.bodies, PathPieces(spline.x, spline.c), np.array([0.0, 1.0, 1.0])).poses[-1]
        self._last_end = (key, end)
        return end

    def _met_at_start(self, plan, approach, retime):
        """The plan and the approach settled until the approach ends where the mission starts, and None; or
        why they do not meet.  The approach's end is moved to the mission's node 0 untimed each round and timed
        where they meet, its end measured again on the timed path."""
        checked, gaps = False, []
        for _ in range(MAX_START_ROUNDS):
            end = self._end_of(approach)
            if pose_change(end[None], self.start_pose[None]) < START_TOLERANCE:
                if approach.trajectory is None:
                    approach = retime(approach, approach.waypoints_rad[-1])
                    if not approach.found:
                        return plan, approach, f"approach, its end moved to the re-targeted node 0: {approach.reason}"
                    continue
                if checked:
                    return plan, approach, None
                moved = self._settled_path(list(plan.nodes), quiet=False)  # timed and checked from there
                if not moved.success:
                    return moved, approach, f"the mission, from where the approach leaves the base: {moved.reason}"
                checked, plan = True, moved
                if np.array_equal(moved.nodes[0].result.q_rad, approach.waypoints_rad[-1]):
                    return plan, approach, None
            else:
                gaps.append(end - self.start_pose)
                self.start_pose = _extrapolated(self.start_pose, gaps)
                if self.inertial:
                    nodes, used, failure = self.settled(list(plan.nodes))
                    self.settle_rounds += used
                    if failure is not None:
                        return plan, approach, f"the mission, from where the approach leaves the base: {failure[0]}"
                    plan, checked = replace(plan, nodes=tuple(nodes)), False
            if not np.array_equal(plan.nodes[0].result.q_rad, approach.waypoints_rad[-1]):
                approach = approach.with_node_end(plan.nodes[0].result.q_rad)
        if approach.trajectory is None:
            approach = retime(approach, approach.waypoints_rad[-1])
        gap = pose_change(self._end_of(approach)[None], self.start_pose[None])
        return plan, approach, (f"approach: after {MAX_START_ROUNDS} rounds the mission still starts {gap:.3g} "
                                "(m, rad) away from where the approach leaves the base")

    def _in_environment(self, phase: str, plan, transfer):
        """The timed ``transfer`` measured where the base really is, and the drifting scene of that motion."""
        dense = transfer.dense
        motion = trajectory_motion(self.chain, self.bodies, transfer.trajectory, dense.t_s,
                                   self._transfer_start(phase, plan))
        if self.scene is None:
            self._checked[phase] = None
            return replace(transfer, dense=replace(dense, clearance_m=np.full(dense.t_s.size, np.inf))), None
        arms = forward_kinematics(self.chain, dense.q_rad).p_base_points
        clearance = self.scene.clearance_batch(to_inertial(motion.poses, arms))

        def worst(k: int):
            return self.scene.worst(to_inertial(motion.poses[k], arms[k]))

        k = int(np.argmin(clearance))
        self._checked[phase] = f"{phase}, t = {dense.t_s[k]:.3f} s of it: {worst(k)}"
        checked = replace(transfer, dense=DenseCheck(dense.t_s, dense.q_rad, clearance))
        drifting = DriftingScene(self.scene, arms, motion.poses)
        low = clearance < self.margin_m
        if not np.any(low):
            return checked, drifting
        k = int(np.argmax(low))
        why = (f"where the base really is (it drifts {np.degrees(motion.max_attitude_rad):.2f} deg, "
               f"{1e3 * motion.max_position_m:.1f} mm), the timed {phase} comes to {1e3 * clearance[k]:.2f} mm < "
               f"margin {1e3 * self.margin_m:.2f} mm at t = {dense.t_s[k]:.3f} s "
               f"({worst(k)})")
        return replace(checked, found=False, reason=why), drifting

    def replan_from(self, plan) -> np.ndarray | None:
        """(7,) where the approach left the base, where the plan failed there; else None."""
        return None if plan.success else self._replan

    def joined(self, plan):
        """The joined plan with its motion from the origin, the worst clearance where the base really is."""
        plan = self._with_motion(plan, identity_pose())
        for transfer in (plan.approach, plan.retreat):
            if transfer is not None and float(np.min(transfer.dense.clearance_m)) <= plan.min_clearance_dense_m:
                plan = replace(plan, worst=self._checked[transfer.phase])
        return plan

    def _with_motion(self, plan, start: np.ndarray):
        """``plan`` with its :class:`FloatingMotion` from ``start`` (7,), clearances where the base is."""
        traj = plan.trajectory
        motion = trajectory_motion(self.chain, self.bodies, traj, None, start)
        poses = motion.poses
        p_tip = to_inertial(poses, plan.p_base_tip)
        k_tip = directions_to_inertial(poses, plan.k_base_tip)
        rows = traj.node_rows
        known = [n for n in plan.nodes if not n.inserted]
        idx = rows[[not n.inserted for n in plan.nodes]]
        if self.inertial:
            want_p, want_k = self._wanted(known)
            at_p, at_k = p_tip[idx], k_tip[idx]
        else:
            want_p = np.array([n.target.p_base_tip for n in known])
            want_k = np.array([n.target.k_base_tip for n in known])
            at_p, at_k = plan.p_base_tip[idx], plan.k_base_tip[idx]
        clearance = plan.clearance_m
        if self.scene is not None:
            clearance = self.scene.clearance_batch(
                to_inertial(poses, forward_kinematics(self.chain, traj.q_rad).p_base_points))
        row_phase = plan.row_phase if plan.row_phase is not None else np.zeros(traj.t_s.size, dtype=int)
        floating = FloatingMotion(
            self.mission.targets_frame, motion, p_tip, k_tip, self._momentum(traj),
            (float(np.linalg.norm(at_p - want_p, axis=1).max()), float(angle_between(at_k, want_k).max())),
            self.settle_rounds, self.node_targets(plan.nodes), phase_turns_rad(poses, plan.phases, row_phase),
        )
        nodes = tuple(replace(n, clearance_m=float(clearance[r])) for n, r in zip(plan.nodes, rows, strict=True))
        return replace(plan, nodes=nodes, base=floating, clearance_m=clearance)

    def _wanted(self, nodes) -> tuple[np.ndarray, np.ndarray]:
        """The inertial targets of ``nodes``: points (W, 3) m and directions (W, 3)."""
        return (np.array([self.targets[n.t_s].p_tip for n in nodes]).reshape(-1, 3),
                np.array([self.targets[n.t_s].k_tip for n in nodes]).reshape(-1, 3))

    def node_targets(self, nodes) -> NodeTargets | None:
        return NodeTargets(*self._wanted(nodes)) if self.inertial else None

    def failed_motion(self, nodes) -> FloatingTargets:
        known = [n for n in nodes if n.t_s in self.targets] if self.inertial else nodes
        return FloatingTargets(self.mission.targets_frame, self.node_targets(known) if len(known) == len(nodes)
                               else None)

    def _momentum(self, traj: TimedTrajectory) -> MomentumCheck:
        twists = base_twist(self.chain, self.bodies, traj.q_rad, traj.dq_rad_s)
        linear = angular = ratio = 0.0
        for q, dq, twist in zip(traj.q_rad, traj.dq_rad_s, np.atleast_2d(twists), strict=True):
            h, scale = system_momentum(q, dq, twist, self.chain.spec, self.bodies)
            lin, ang = float(np.linalg.norm(h[:3])), float(np.linalg.norm(h[3:]))
            linear, angular = max(linear, lin), max(angular, ang)
            if scale[0] > 0:
                ratio = max(ratio, lin / scale[0], ang / scale[1])
        return MomentumCheck(linear, angular, ratio)


def _extrapolated(start: np.ndarray, gaps: list[np.ndarray]) -> np.ndarray:
    """The next pose (7,) to settle the mission from, given the ``gaps`` (7,) each between where the approach
    left the base and where the mission was settled from, round by round, the last from ``start``: the approach's
    end (``start + gaps[-1]``), or where the rounds head where their gaps shrink by a steady factor r below a half
    (the fixed point of a linear contraction, ``start + gaps[-1] / (1 - r)``; the truss servicer's shrink
    8 to 11 times a round).  Where it is reached is decided by the gap alone, as before."""
    step = gaps[-1]
    if len(gaps) >= 2:
        before = gaps[-2]
        r = float(step @ before) / max(float(before @ before), 1e-300)
        steady = float(step @ before) > 0.9 * float(np.linalg.norm(step) * np.linalg.norm(before))
        if steady and 0.0 < r < 0.5:
            step = step / (1.0 - r)
    pose = start + step
    pose[3:] /= np.linalg.norm(pose[3:])
    return pose


def joints_of(nodes: list) -> list[np.ndarray]:
    """The nodes' joints, each (n,) rad."""
    return [n.result.q_rad for n in nodes]
