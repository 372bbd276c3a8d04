"""A plan on a free-floating servicer: the base's reaction along the path, inertial targets, a quiet base.

With a mission's ``base.free_floating``, every joint motion turns and shifts the base (momentum conservation,
:mod:`hyperik.dynamics`), and the environment stays where it was, in the inertial frame (the base frame at
t = 0).  The planner of :mod:`hyperik.planning.plan` asks a :class:`FloatingBase` (its base strategy,
:mod:`hyperik.planning.base`):

1. **Nodes in order.**  Before node i is solved, the base's pose there is estimated: from the pose and joints of
   node i-1, along the straight joint path to node i's arm (:func:`hyperik.dynamics.base_motion.line_motion`),
   that arm solved plainly for the target as seen from the estimated base (``ESTIMATE_ROUNDS`` times, for
   inertial targets).  The clearance search at the node measures the arm against the environment moved into
   that base frame (:class:`MovedScene`).
2. **Inertial targets.**  The drift depends on the whole path (the system is nonholonomic): the targets of every
   node are moved into the base frame where the base really is at that node on the joint path through all the
   nodes (:func:`hyperik.planning.joint_path.joint_path`, integrated), and each node solved again with its own
   knobs (backbone, psi, rho: :func:`hyperik.kinematics.solver.solve_with`), round after round, until the tool
   meets every node within ``SETTLE_TOLERANCE`` in the inertial frame (``MAX_SETTLE_ROUNDS`` at most, else the
   plan fails and says by how much it misses).  An inserted node keeps the inertial pose it was inserted at.
3. **A quiet base** (``optimize.base_attitude``): the settled mission nodes are searched again, one after
   another, until a sweep gains less than ``QUIET_GAIN`` (``QUIET_SWEEPS`` at most, :meth:`FloatingBase.quieter`):
   each trial of node k costs the largest base attitude along the joint path through all the nodes with it at
   k, and ``MEAN_WEIGHT`` times the mean attitude along it, in metres of objective per degree, beside its
   clearance; a trial below the margin at the node, or whose path from node k-1 to k+1 comes below it or
   past a joint limit (in the inertial frame), costs ``HARD_MARGIN_M`` more, so that the margin stays hard.  A
   new arm is kept where, settled again, the whole path stays clear and its largest attitude is smaller.
4. **The path check** measures the arm against the environment where the base really is at every dense sample,
   and, for inertial targets, the tool's path in the inertial frame (:meth:`FloatingBase.samples_in_environment`).  Where it
   inserts nodes (searched for clearance only), step 2 runs again.
5. **The result** (:class:`FloatingMotion`): the base's pose at every trajectory row, the tool's inertial pose,
   the largest attitude and position drift, and the total momentum computed body by body along the path (the
   check of the base's reaction: it should be ~0).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from hyperik.dynamics.base_motion import PathPieces, integrate_path, line_motion, path_motion
from hyperik.dynamics.momentum import base_twist, system_momentum
from hyperik.dynamics.poses import (
    attitude_angles_rad,
    directions_to_inertial,
    identity_pose,
    pose_matrix,
    to_base,
    to_inertial,
)
from hyperik.kinematics.chain import forward_kinematics
from hyperik.kinematics.parameters import Target
from hyperik.kinematics.solver import solve, solve_with
from hyperik.planning.failure import node_name
from hyperik.planning.floating_motion import FloatingMotion
from hyperik.planning.joint_path import joint_path
from hyperik.planning.trajectory import TimedTrajectory, path_of

ESTIMATE_ROUNDS = 4  # plain solves of a node for the first estimate of its base pose (inertial targets)
SETTLE_TOLERANCE = 1e-8  # the tool meets every node in the inertial frame within this (m, rad)
MAX_SETTLE_ROUNDS = 40
MAX_PASSES = 8  # settle, time and check the path, again where the check inserted nodes
LINE_STEP_RAD = 0.1  # the search's estimate of a node's drift: RK4 steps of at most this joint motion
MAX_LINE_STEPS = 16
HARD_MARGIN_M = 1.0  # objective added to a trial below the clearance margin where the base's attitude counts
QUIET_SWEEPS = 12  # sweeps over the nodes at most, each searched again for the quietest base along the whole path
QUIET_GAIN = 0.01  # the sweeps end where one lowers the largest attitude by less than this fraction
PATH_STEPS = 8  # Runge-Kutta steps between nodes in the search's measure of the base's attitude
AROUND_SAMPLES = 24  # samples of the path from node k-1 to k+1 each quiet-base trial of node k is measured on
CHECK_SAMPLES = 241  # samples of the whole path a quiet-base change is checked on before it is kept
MEAN_SAMPLES = 33  # samples of the whole path whose mean base attitude the quiet-base search also counts
MEAN_WEIGHT = 0.5  # ... at this fraction of the largest: the search lowers the whole curve, not one peak at a time


class MovedScene:
    """The environment as seen from a base at ``pose`` (7,): arm points given in the base frame are moved into
    the inertial frame, where the obstacles are, before they are measured.  ``scene`` None is free space
    (every clearance +inf).  Offers what the clearance search and the path check use of a
    :class:`hyperik.clearance.collision.CollisionScene`."""

    def __init__(self, scene, pose: np.ndarray) -> None:
        self.scene = scene
        self.pose = np.asarray(pose, dtype=float)

    def _moved(self, points: np.ndarray) -> np.ndarray:
        return to_inertial(self.pose, points)

    def clearance_batch(self, points: np.ndarray, cap_m: float = np.inf) -> np.ndarray:
        if self.scene is None:
            return np.full(np.asarray(points).shape[0], np.inf)
        return self.scene.clearance_batch(self._moved(points), cap_m)

    def clearance(self, points: np.ndarray) -> float:
        return float("inf") if self.scene is None else float(self.scene.clearance(self._moved(points)))

    def worst(self, points: np.ndarray):
        return None if self.scene is None else self.scene.worst(self._moved(points))


def _angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angles (rad) between unit directions (..., 3)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def _blend(a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    """A pose (7,) a fraction ``u`` of the way from pose ``a`` to ``b`` (positions straight, attitude nlerp)."""
    out = (1 - u) * a + u * b
    if a[3:] @ b[3:] < 0:
        out[3:] = (1 - u) * a[3:] - u * b[3:]
    out[3:] /= np.linalg.norm(out[3:])
    return out


class FloatingBase:
    """The base strategy of a free-floating servicer (:mod:`hyperik.planning.base`) for ``mission`` among the
    obstacles of ``scene`` (None: free space).  It keeps beside the plan's nodes estimates of the base's pose
    at each node (by the node's time ``t_s`` on the mission's schedule), the inertial target of every node
    (stored as :class:`hyperik.kinematics.parameters.Target` values in the inertial frame), and the arm of the
    previous mission node the next one's drift starts from.  Where the base's attitude is in the objective it
    asks for a search at every node (``searches``)."""

    def __init__(self, mission, scene) -> None:
        self.scene = scene
        self.mission, self.chain, self.bodies = mission, mission.chain, mission.mass.bodies
        self.inertial = mission.targets_frame == "inertial"
        env = mission.environment
        self.margin_m = env.clearance_margin_m if env is not None else 0.0
        self.poses: dict[float, np.ndarray] = {0.0: identity_pose()}
        self.targets: dict[float, Target] = (
            {n.t_s: Target(n.p_tip, n.k_tip) for n in mission.nodes} if self.inertial else {})
        self.anchor: tuple[np.ndarray, np.ndarray] | None = None  # (pose, joints) of the last mission node
        opt = mission.optimize
        self.attitude_weight_m_per_rad = (
            float(np.degrees(opt.base_attitude_weight_m_per_deg)) if opt.enabled and opt.base_attitude else None
        )
        self.searches = self.attitude_weight_m_per_rad is not None
        self.search = None  # the node search's settings, given with the solved nodes (settled_plan)

    # ------------------------------------------------------------------------------------ the nodes in order

    def node_target(self, index: int, node, previous) -> Target:
        """The base-frame target of mission node ``index`` (a :class:`hyperik.mission.model.Node`) in the first
        plan, ``previous`` the plan's previous node (None at the first), and the estimate of the base's pose
        there, kept for its search."""
        given = Target(node.p_tip, node.k_tip)  # in the node's own frame
        if previous is None or not previous.result.success:
            self.anchor = (identity_pose(), None) if previous is None else self.anchor
            return given
        q_prev = previous.result.q_rad
        start = identity_pose() if self.anchor is None or self.anchor[1] is None else self._after(*self.anchor, q_prev)
        self.poses[previous.t_s] = start
        self.anchor = (start, q_prev)
        pose = start
        for _ in range(ESTIMATE_ROUNDS):
            target = self._in_base(pose, given) if self.inertial else given
            plain = solve(self.chain, target, self.mission.ik, q_reference=q_prev, warm=previous.params)
            if not plain.success:
                break
            pose = self._after(start, q_prev, plain.q_rad)
            if not self.inertial:
                break
        self.poses[node.t_s] = pose
        return self._in_base(pose, given) if self.inertial else given

    def _after(self, start: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """The base's pose after the straight joint path q0 -> q1 from ``start``."""
        return line_motion(self.chain, self.bodies, q0, q1[None], start, _line_steps(q0, q1[None]))[0][0]

    def _in_base(self, pose: np.ndarray, target: Target) -> Target:
        return Target(*to_base(pose, target.p_base_tip, target.k_base_tip))

    def pose_near(self, t_s: float) -> np.ndarray:
        """The estimate of the base's pose at node time ``t_s``: a node's own, else blended from the nodes'
        around it."""
        if t_s in self.poses:
            return self.poses[t_s]
        times = np.array(sorted(self.poses))
        i = int(np.searchsorted(times, t_s))
        if i == 0 or i == times.size:
            return self.poses[float(times[min(i, times.size - 1)])]
        a, b = float(times[i - 1]), float(times[i])
        return _blend(self.poses[a], self.poses[b], (t_s - a) / (b - a))

    def node_scene(self, t_s: float) -> MovedScene:
        """The scene the search at node time ``t_s`` measures: the environment seen from the estimated base."""
        return MovedScene(self.scene, self.pose_near(t_s))

    def inserted_target(self, left, right, t_s: float, circle) -> Target:
        """The base-frame target of a node inserted at ``t_s`` between plan nodes ``left`` and ``right``: half
        way between their targets, in the inertial frame for inertial targets (kept there)."""
        from hyperik.planning.path_geometry import point_between, slerp

        a, b = (self.targets[left.t_s], self.targets[right.t_s]) if self.inertial else (left.target, right.target)
        middle = Target(point_between(a.p_base_tip, b.p_base_tip, 0.5, circle),
                        slerp(a.k_base_tip, b.k_base_tip, 0.5))
        if not self.inertial:
            return middle
        self.targets[t_s] = middle
        self.poses[t_s] = self.pose_near(t_s)
        return self._in_base(self.poses[t_s], middle)

    # ---------------------------------------------------------------------------------------- the path check

    def samples_in_environment(self, traj: TimedTrajectory, nodes, t_s: np.ndarray, points: np.ndarray,
                               tip: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The path check's samples where the environment is: the arm's points (S, M+1, 3) at times ``t_s`` (S,,
        increasing, the trajectory's rows among them) in the inertial frame; the tool's points (S, 3) and the nodes' targets ``ends`` (W, 3) too where the
        targets are inertial (else as given).  The base's poses at the nodes are kept as their estimates."""
        spline, u = path_of(traj, t_s)
        if spline is None:
            return points, tip, ends
        poses = path_motion(self.chain, self.bodies, PathPieces(spline.x, spline.c), u)[0]
        for node, row in zip(nodes, traj.node_rows, strict=True):
            self.poses[node.t_s] = poses[np.searchsorted(t_s, traj.t_s[row])]
        moved = to_inertial(poses, points)
        if not self.inertial:
            return moved, tip, ends
        return moved, to_inertial(poses, tip), np.array([self.targets[n.t_s].p_base_tip for n in nodes])

    # ------------------------------------------------------------------------------------------ a quiet base

    def quieter(self, nodes: list) -> list:
        """The solved (for inertial targets, settled) mission ``nodes`` searched again one after another,
        until a sweep lowers it by less than ``QUIET_GAIN`` of itself (``QUIET_SWEEPS`` at most), each for the
        least largest attitude along the joint path through all of them
        (the others as they are, :class:`_PathAttitudeCost`).  A node's new arm is kept where it keeps the
        clearance margin at the node (or the node's own clearance, where that is below it) and, with every node
        settled again, the whole path stays clear and inside the joint limits (:meth:`clear_along`) and its
        largest attitude is smaller."""
        from hyperik.clearance.node import solve_node

        times = [n.t_s for n in nodes]
        drift = self.path_drift(_joints(nodes), times)
        for _ in range(QUIET_SWEEPS):
            before = drift
            for k, node in enumerate(nodes):
                q_prev = nodes[k - 1].result.q_rad if k else None
                sol = solve_node(self.chain, node.target, MovedScene(self.scene, self.pose_near(node.t_s)),
                                 self.mission.ik, self.search, q_previous=q_prev, warm=node.params,
                                 cost=_PathAttitudeCost(self, _joints(nodes), times, k))
                if not sol.success or sol.clearance_m < min(self.margin_m, node.clearance_m):
                    continue
                trial = replace(node, result=sol.result, clearance_m=sol.clearance_m, params=sol.params,
                                solve_time_s=node.solve_time_s + sol.time_s,
                                evaluations=node.evaluations + sol.evaluations)
                changed, kept_poses = nodes[:k] + [trial] + nodes[k + 1:], dict(self.poses)
                if self.inertial:
                    changed, _, failure = self._settled(changed)
                    if failure is not None:
                        self.poses = kept_poses
                        continue
                lower = self.path_drift(_joints(changed), times)
                if lower < drift - 1e-9 and self.clear_along(changed):
                    nodes, drift = changed, lower
                else:
                    self.poses = kept_poses
            if drift > (1.0 - QUIET_GAIN) * before:
                break
        return nodes

    def path_measure(self, joints: list[np.ndarray], times: list[float], k: int | None
                     ) -> tuple[float, float, float, bool]:
        """Along the joint path through ``joints`` at ``times`` (the timing's spline): the largest base attitude
        (rad; at least ``PATH_STEPS`` Runge-Kutta steps between nodes), the mean attitude (rad) on
        ``MEAN_SAMPLES`` even samples of the path parameter, the least clearance (m, in the inertial frame;
        +inf without an environment) and whether the joints stay inside their limits, these two on
        ``AROUND_SAMPLES`` samples from node k-1 to node k+1 (``k`` None: ``CHECK_SAMPLES`` over the whole
        path)."""
        m = self.mission
        spline, u = joint_path(np.array(joints), m.max_joint_velocity_rad_s, m.max_joint_acceleration_rad_s2,
                               m.timing.mode, np.array(times))
        if spline is None:
            return 0.0, 0.0, np.inf, True
        u = np.ascontiguousarray(u, dtype=float)
        if k is None:
            samples = np.linspace(u[0], u[-1], CHECK_SAMPLES)
        else:
            samples = np.linspace(u[max(k - 1, 0)], u[min(k + 1, u.size - 1)], AROUND_SAMPLES)
        grid = np.linspace(u[0], u[-1], MEAN_SAMPLES)
        events = np.unique(np.concatenate([u, samples, grid]))
        piece = np.clip(np.searchsorted(u, events[:-1], side="right") - 1, 0, u.size - 2)
        span = np.maximum(u[piece + 1] - u[piece], 1e-300)
        steps = np.maximum(np.ceil(PATH_STEPS * np.diff(events) / span), 1).astype(np.int64)
        poses, worst = integrate_path(PathPieces(spline.x, spline.c), events, steps, identity_pose(),
                                      self.chain.spec, self.bodies)
        mean = float(np.mean(attitude_angles_rad(np.ascontiguousarray(poses[np.searchsorted(events, grid), 3:]))))
        q = spline(samples)
        inside = bool(np.max(np.abs(q)) <= self.chain.joint_limit_rad + 1e-12)
        if self.scene is None:
            return float(worst[0]), mean, np.inf, inside
        points = to_inertial(poses[np.searchsorted(events, samples)], forward_kinematics(self.chain, q).p_base_points)
        return float(worst[0]), mean, float(np.min(self.scene.clearance_batch(points))), inside

    def clear_along(self, nodes: list) -> bool:
        """Whether the joint path through ``nodes`` keeps the joint limits and the clearance margin (in the
        inertial frame) on ``CHECK_SAMPLES`` samples."""
        _, _, clearance, inside = self.path_measure(_joints(nodes), [n.t_s for n in nodes], None)
        return inside and clearance >= self.margin_m

    def path_drift(self, joints: list[np.ndarray], times: list[float]) -> float:
        """The largest base attitude (rad) along the joint path through ``joints`` (the timing's spline,
        :func:`hyperik.planning.joint_path.joint_path`, with the nodes' ``times``), ``PATH_STEPS`` Runge-Kutta
        steps between nodes: the search's measure of a quiet base."""
        m = self.mission
        spline, u = joint_path(np.array(joints), m.max_joint_velocity_rad_s, m.max_joint_acceleration_rad_s2,
                               m.timing.mode, np.array(times))
        if spline is None:
            return 0.0
        steps = np.full(u.size - 1, PATH_STEPS, dtype=np.int64)
        return float(integrate_path(PathPieces(spline.x, spline.c), np.ascontiguousarray(u), steps, identity_pose(),
                                    self.chain.spec, self.bodies)[1][0])

    # ---------------------------------------------------------------------------------- the inertial targets

    def settled_plan(self, nodes: list, search, path: Callable, failed: Callable):
        """The plan of the solved ``nodes`` (searched with the settings ``search``): for inertial targets
        settled (step 2 of the module docstring), then timed and checked by ``path(nodes)`` (a
        :class:`hyperik.planning.result.Plan`), again where the check inserted nodes; ``failed(nodes, reason,
        node)`` makes the plan of a failure."""
        self.search = search
        rounds = 0
        for passed in range(MAX_PASSES):
            if self.inertial:
                nodes, used, failure = self._settled(nodes)
                rounds += used
                if failure is not None:
                    return failed(nodes, *failure)
            if passed == 0 and self.attitude_weight_m_per_rad is not None:
                nodes = self.quieter(nodes)  # (settled again inside, for inertial targets)
            plan = path(list(nodes))  # (a copy: the check inserts its nodes into the list it is given)
            if not plan.success:
                return plan
            if not self.inertial or len(plan.nodes) == len(nodes):
                return self.finished(plan, rounds)
            nodes = list(plan.nodes)
        return failed(nodes, f"inertial targets: nodes were still inserted after {MAX_PASSES} passes", None)

    def _settled(self, nodes: list) -> tuple[list, int, tuple[str, int | None] | None]:
        """The nodes re-targeted round after round until the tool meets each in the inertial frame; the rounds
        taken; and (reason, node) where that fails."""
        for node in nodes:  # an inserted node keeps the inertial pose it was inserted at
            if node.t_s not in self.targets:
                self.targets[node.t_s] = self._inertial_target(self.pose_near(node.t_s), node.target)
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

    def _inertial_target(self, pose: np.ndarray, target: Target) -> Target:
        T = pose_matrix(pose)
        return Target(T[:3, :3] @ target.p_base_tip + T[:3, 3], T[:3, :3] @ target.k_base_tip)

    def node_poses(self, nodes: list) -> np.ndarray:
        """(W, 7) the base's pose at each node on the joint path through them all (the path the timing times)."""
        m = self.mission
        q = np.array([n.result.q_rad for n in nodes])
        spline, u = joint_path(q, m.max_joint_velocity_rad_s, m.max_joint_acceleration_rad_s2, m.timing.mode,
                               np.array([n.t_s for n in nodes]))
        if spline is None:
            return np.tile(identity_pose(), (len(nodes), 1))
        return path_motion(self.chain, self.bodies, PathPieces(spline.x, spline.c), u)[0]

    def misses(self, nodes: list, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """How far (m) and by what angle (rad) the tool at each node, its base at ``poses`` (W, 7), misses the
        node's inertial target."""
        fk = forward_kinematics(self.chain, np.array([n.result.q_rad for n in nodes]))
        p = to_inertial(poses, fk.p_base_tip)
        k = directions_to_inertial(poses, fk.k_base_tip)
        want_p = np.array([self.targets[n.t_s].p_base_tip for n in nodes])
        want_k = np.array([self.targets[n.t_s].k_base_tip for n in nodes])
        return np.linalg.norm(p - want_p, axis=1), _angle_between(k, want_k)

    def _retargeted(self, nodes: list, poses: np.ndarray) -> tuple[list, tuple[str, int] | None]:
        """Every node solved again with its own knobs for its inertial target seen from ``poses`` (W, 7)."""
        out = []
        for i, (node, pose) in enumerate(zip(nodes, poses, strict=True)):
            target = self._in_base(pose, self.targets[node.t_s])
            result = solve_with(self.chain, target, node.params, q_reference=node.result.q_rad)
            if not result.success:
                why = f"{node_name(nodes, i)}: re-targeted into the drifted base frame: {result.reason}"
                return nodes, (why, i)
            out.append(replace(node, target=target, result=result))
        return out, None

    # ------------------------------------------------------------------------------------------- the result

    def finished(self, plan, rounds: int):
        """``plan`` with its :class:`FloatingMotion` and each node's clearance as the path check measured it
        (in the inertial frame)."""
        traj = plan.trajectory
        spline, u = path_of(traj)
        if spline is None:
            poses, worst_attitude, worst_position, change, steps = (
                np.tile(identity_pose(), (traj.t_s.size, 1)), 0.0, 0.0, 0.0, 0)
        else:
            poses, worst_attitude, worst_position, change, steps = path_motion(
                self.chain, self.bodies, PathPieces(spline.x, spline.c), u)
        p_tip = to_inertial(poses, plan.p_base_tip)
        k_tip = directions_to_inertial(poses, plan.k_base_tip)
        linear, angular, ratio = self._momentum(traj)
        rows = traj.node_rows
        mission_rows = [(n, r) for n, r in zip(plan.nodes, rows, strict=True) if not n.inserted]
        if self.inertial:
            want = [self.targets[n.t_s] for n, _ in mission_rows]
            at_p, at_k = p_tip, k_tip
        else:
            want = [n.target for n, _ in mission_rows]
            at_p, at_k = plan.p_base_tip, plan.k_base_tip
        idx = np.array([r for _, r in mission_rows])
        miss_p = np.linalg.norm(at_p[idx] - np.array([w.p_base_tip for w in want]), axis=1)
        miss_k = _angle_between(at_k[idx], np.array([w.k_base_tip for w in want]))
        motion = FloatingMotion(
            self.mission.targets_frame, poses, p_tip, k_tip, worst_attitude, worst_position, change, steps,
            linear, angular, ratio, float(miss_p.max()), float(miss_k.max()), rounds,
        )
        nodes = tuple(replace(n, clearance_m=float(plan.clearance_m[r])) for n, r in zip(plan.nodes, rows,
                                                                                          strict=True))
        return replace(plan, nodes=nodes, base=motion)

    def _momentum(self, traj: TimedTrajectory) -> tuple[float, float, float]:
        """The largest norms of the total linear and angular momentum on the rows, body by body with the base
        twist of each row, and the largest of either against the scale of its parts."""
        twists = base_twist(self.chain, self.bodies, traj.q_rad, traj.dq_rad_s)
        linear = angular = ratio = 0.0
        for q, dq, twist in zip(traj.q_rad, traj.dq_rad_s, np.atleast_2d(twists), strict=True):
            h, scale = system_momentum(q, dq, twist, self.chain.spec, self.bodies)
            lin, ang = float(np.linalg.norm(h[:3])), float(np.linalg.norm(h[3:]))
            linear, angular = max(linear, lin), max(angular, ang)
            if scale[0] > 0:
                ratio = max(ratio, lin / scale[0], ang / scale[1])
        return linear, angular, ratio


def _line_steps(q0: np.ndarray, q1: np.ndarray) -> int:
    """RK4 steps of the straight joint paths q0 (n,) -> q1 (B, n): at most ``LINE_STEP_RAD`` of any joint."""
    largest = float(np.max(np.abs(q1 - q0), initial=0.0))
    return int(np.clip(np.ceil(largest / LINE_STEP_RAD), 2, MAX_LINE_STEPS))


class _PathAttitudeCost:
    """The quiet-base term of node ``k``'s search, the other nodes as they are: a trial's arm (joints q) in the
    place of ``joints[k]`` (the nodes' joints, each (n,) rad, at ``times``) costs the largest base attitude
    along the joint path through them and ``MEAN_WEIGHT`` times its mean, times the weight
    (:meth:`FloatingBase.path_measure`); ``HARD_MARGIN_M``
    where its clearance is below the margin, where that path from node k-1 to k+1 comes below it (plus the
    deficit, so that it slopes) or past a joint limit; and the joint step to the next node, weighed as the
    search weighs the step from the previous."""

    def __init__(self, floating: FloatingBase, joints: list, times: list[float], k: int) -> None:
        self.floating, self.joints, self.times, self.k = floating, list(joints), list(times), k
        self.q_next = joints[k + 1] if k + 1 < len(joints) else None

    def __call__(self, q: np.ndarray, clearance_m: np.ndarray) -> np.ndarray:
        f, joints = self.floating, list(self.joints)
        q = np.atleast_2d(q)
        value = HARD_MARGIN_M * (np.asarray(clearance_m) < f.margin_m)
        for b, trial in enumerate(q):
            joints[self.k] = trial
            drift, mean, clearance, inside = f.path_measure(joints, self.times, self.k)
            value[b] += f.attitude_weight_m_per_rad * (drift + MEAN_WEIGHT * mean)
            if clearance < f.margin_m or not inside:
                value[b] += HARD_MARGIN_M + max(f.margin_m - clearance, 0.0)
        if self.q_next is not None:  # the step to the next node, as the search weighs the one from the previous
            value += f.search.joint_step_weight_m_per_rad * np.linalg.norm(self.q_next - q, axis=1)
        return value


def _joints(nodes: list) -> list[np.ndarray]:
    return [n.result.q_rad for n in nodes]
