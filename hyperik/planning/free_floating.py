"""A plan on a free-floating servicer: the base's reaction along the path, inertial targets, a quiet base, the
approach and the retreat.

With a mission's ``base.free_floating``, every joint motion turns and shifts the base (momentum conservation,
:mod:`hyperik.dynamics`), and the environment stays where it was, in the inertial frame (the base frame at
t = 0, where the approach starts, or the mission where it has none).  The planner of
:mod:`hyperik.planning.plan` asks a :class:`FloatingBase` (its base strategy, :mod:`hyperik.planning.base`).
Every pose of the base along a path comes from one function, :func:`hyperik.dynamics.base_motion.path_motion`
(over a joined trajectory part by part: :func:`hyperik.planning.floating_motion.trajectory_motion`).

1. **Nodes in order.**  Before node i is solved, the base's pose there is estimated: from the pose and joints of
   node i-1, along the straight joint path to node i's arm, that arm solved plainly for the target as seen
   from the estimated base (``ESTIMATE_ROUNDS`` times, for inertial targets).  Node 0's pose is the inertial
   origin, or, planned again from where an approach left the base (:meth:`FloatingBase.replan_from`), that
   pose.  The clearance search at the node measures the
   arm against the environment moved into that base frame (:class:`hyperik.planning.floating_scene.MovedScene`).
2. **Inertial targets.**  The drift depends on the whole path (the system is nonholonomic): the targets of every
   node are moved into the base frame where the base really is at that node on the joint path through all the
   nodes (:func:`hyperik.planning.joint_path.joint_path`, integrated from the base's pose at node 0), and each
   node solved again with its own knobs (backbone, psi, rho: :func:`hyperik.kinematics.solver.solve_with`),
   round after round, until the tool meets every node within ``SETTLE_TOLERANCE`` in the inertial frame
   (``MAX_SETTLE_ROUNDS`` at most, else the plan fails and says by how much it misses).  An inserted node keeps
   the inertial pose it was inserted at.
3. **A quiet base** (``optimize.base_attitude``): :mod:`hyperik.planning.quiet_base`.
4. **The path check** measures the arm against the environment where the base really is at every dense sample,
   and, for inertial targets, the tool's path in the inertial frame (:meth:`FloatingBase.samples_in_environment`).
   Where it inserts nodes (searched for clearance only), step 2 runs again.
5. **The approach and the retreat.**  A transfer is planned against the environment seen from the base at its
   node (:meth:`FloatingBase.transfer_scene`), timed, and checked where the base really is: its pose integrated
   along the timed path, from the inertial origin for the approach and from the mission's end for the retreat
   (:meth:`FloatingBase.transfer_checked`).  Where the arm comes below the margin there, it is planned again
   against the environment seen from the base drifting as it did
   (:class:`hyperik.planning.floating_scene.DriftingScene`), ``TRANSFER_ATTEMPTS`` plans in all.
6. **The mission starts where the approach leaves the base** (:meth:`FloatingBase.transfer_checked`).  The node
   targets in the base frame depend on that pose, and the approach's end (node 0's joints) on them: the
   mission is settled again (step 2) and checked (step 4) from the pose where the approach ends, the
   approach's last waypoint moved to the new node 0 and the approach timed and checked again (step 5), round
   after round, until the approach ends within ``START_TOLERANCE`` of the pose the mission was settled from
   (``MAX_START_ROUNDS`` at most).  It converges as a fixed point does, linearly: moving the approach's end
   by dq moves the base by the arm's share of the system's momentum of that motion, a fraction of what the
   re-targeting moved the tool (on the truss servicer the gap shrinks 3.7 times a round at 400 kg, 5 times at
   1200 kg: 8 to 14 rounds from the first approach's end to ``START_TOLERANCE``).  Where a round fails (a node cannot be
   re-targeted, or the path or the approach comes below the margin, since the nodes were searched with the
   base elsewhere), the mission is planned again from where the approach left the base, its nodes searched
   seeing the environment from there (:meth:`FloatingBase.replan_from`, ``MAX_BASE_ROUNDS`` plans at most,
   :mod:`hyperik.planning.plan`).
7. **The result** (:class:`hyperik.planning.floating_motion.FloatingMotion`): the base's pose at every trajectory
   row, approach and retreat included, the tool's inertial pose, the largest attitude and position drift, the
   nodes' targets in both frames, and the total momentum computed body by body along the path (the check of
   the base's reaction: it should be ~0).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from hyperik.dynamics.base_motion import PathPieces, path_motion, pose_change, straight_path
from hyperik.dynamics.momentum import base_twist, system_momentum
from hyperik.dynamics.poses import (
    InertialTarget,
    directions_to_inertial,
    identity_pose,
    to_inertial,
)
from hyperik.kinematics.chain import forward_kinematics
from hyperik.kinematics.parameters import Target
from hyperik.kinematics.solver import solve, solve_with
from hyperik.planning.failure import node_name
from hyperik.planning.floating_motion import (
    FloatingMotion,
    FloatingTargets,
    MomentumCheck,
    NodeTargets,
    phase_turns_rad,
    trajectory_motion,
)
from hyperik.planning.floating_scene import DriftingScene, MovedScene
from hyperik.planning.joint_path import joint_path
from hyperik.planning.path_geometry import point_between, slerp
from hyperik.planning.result import MISSION
from hyperik.planning.trajectory import TimedTrajectory
from hyperik.planning.transfer import DenseCheck

ESTIMATE_ROUNDS = 4  # plain solves of a node for the first estimate of its base pose (inertial targets)
SETTLE_TOLERANCE = 1e-8  # the tool meets every node in the inertial frame within this (m, rad)
MAX_SETTLE_ROUNDS = 40
MAX_PASSES = 8  # settle, time and check the path, again where the check inserted nodes
LINE_STEP_RAD = 0.1  # the search's estimate of a node's drift: RK4 steps of at most this joint motion
MAX_LINE_STEPS = 16
TRANSFER_ATTEMPTS = 4  # plans of a transfer, each against the drift of the one before where that was not clear
# a transfer is planned against the drift of an estimate (the nodes' poses, the attempt before): where it leaves the
# estimate the base drifts otherwise; each further attempt plans with this much more margin
TRANSFER_ALLOWANCE_M = 0.003
START_TOLERANCE = 2e-9  # the approach ends this near (m, rad) the base's pose the mission was settled from
MAX_START_ROUNDS = 16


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
    obstacles of ``scene`` (None: free space); ``start`` the base's pose (7,) at node 0 where an earlier plan
    asked this one to start from (:meth:`replan_from`), else None.  It keeps beside the plan's nodes estimates of
    the base's pose at each node (by the node's time ``t_s`` on the mission's schedule), the
    :class:`hyperik.dynamics.poses.InertialTarget` of every node (for inertial targets), the base's pose at node
    0 the mission is settled from (``start_pose``), and the arm of the previous mission node the next one's drift
    starts from.  Where the base's attitude is in the objective it asks for a search at every node
    (``searches``)."""

    transfer_attempts = TRANSFER_ATTEMPTS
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
        self.anchor = (self.start_pose, None)  # (pose, joints) of the last mission node, where the next one's drift starts
        from hyperik.planning.quiet_base import QuietBase

        self.quiet = QuietBase.of(self, mission.optimize)
        self.searches = self.quiet is not None
        self.connects = False  # its path check follows one spline through the nodes, not runs joined by connections
        self.search = None  # the node search's settings, given with the solved nodes (settled_plan)
        self.settle_rounds = 0  # the rounds of re-targeting the inertial targets took, in all
        self._path: Callable | None = None  # the plan's timing and check of solved nodes (settled_plan)
        self._failed: Callable | None = None
        self._replan: np.ndarray | None = None  # where the next plan should start from (replan_from)
        self._checked: dict[str, str | None] = {}  # phase -> where its last check found the least clearance

    # ------------------------------------------------------------------------------------ the nodes in order

    def node_target(self, index: int, node, previous) -> Target:
        """The base-frame target of mission node ``index`` (a :class:`hyperik.mission.model.Node`) in the first
        plan, ``previous`` the plan's previous node (None at the first), and the estimate of the base's pose
        there, kept for its search.  Node 0's pose is ``start_pose``: the inertial origin, or where an earlier
        plan's approach left the base."""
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
        """The base's pose after the straight joint path q0 -> q1 (n,) from ``start`` (7,): ``LINE_STEP_RAD`` of
        joint motion a step at most, 2 to ``MAX_LINE_STEPS`` steps."""
        steps = int(np.clip(np.ceil(float(np.max(np.abs(q1 - q0), initial=0.0)) / LINE_STEP_RAD), 2, MAX_LINE_STEPS))
        return path_motion(self.chain, self.bodies, straight_path(q0, q1), np.array([0.0, 1.0]), start, steps).poses[-1]

    @staticmethod
    def _in_base(pose: np.ndarray, target: InertialTarget | Target) -> Target:
        """A node's target in the base frame at ``pose`` (a base-frame target as it is)."""
        return target.in_base(pose) if isinstance(target, InertialTarget) else target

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
        if not self.inertial:
            return Target(point_between(left.target.p_base_tip, right.target.p_base_tip, 0.5, circle),
                          slerp(left.target.k_base_tip, right.target.k_base_tip, 0.5))
        a, b = self.targets[left.t_s], self.targets[right.t_s]
        self.targets[t_s] = InertialTarget(point_between(a.p_tip, b.p_tip, 0.5, circle), slerp(a.k_tip, b.k_tip, 0.5))
        self.poses[t_s] = self.pose_near(t_s)
        return self.targets[t_s].in_base(self.poses[t_s])

    # ---------------------------------------------------------------------------------------- the path check

    def samples_in_environment(self, traj: TimedTrajectory, nodes, t_s: np.ndarray, points: np.ndarray,
                               tip: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The path check's samples where the environment is: the arm's points (S, M+1, 3) at times ``t_s`` (S,,
        increasing, the trajectory's rows among them) in the inertial frame; the tool's points (S, 3) and the
        nodes' targets ``ends`` (W, 3) too where the targets are inertial (else as given).  The base's poses at
        the nodes are kept as their estimates."""
        poses = trajectory_motion(self.chain, self.bodies, traj, t_s, self.start_pose).poses
        for node, row in zip(nodes, traj.node_rows, strict=True):
            self.poses[node.t_s] = poses[np.searchsorted(t_s, traj.t_s[row])]
        moved = to_inertial(poses, points)
        if not self.inertial:
            return moved, tip, ends
        return moved, to_inertial(poses, tip), np.array([self.targets[n.t_s].p_tip for n in nodes])

    # ---------------------------------------------------------------------------------- the inertial targets

    def settled_plan(self, nodes: list, search, path: Callable, failed: Callable):
        """The plan of the solved ``nodes`` (searched with the settings ``search``): for inertial targets
        settled (step 2 of the module docstring), the base quieted where the mission asks (step 3), then timed
        and checked by ``path(nodes)`` (a :class:`hyperik.planning.result.Plan`), again where the check inserted
        nodes; ``failed(nodes, reason, node)`` makes the plan of a failure."""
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
                return self.finished(plan)
            nodes = list(plan.nodes)
        return self._failed(nodes, f"inertial targets: nodes were still inserted after {MAX_PASSES} passes", None)

    def settled(self, nodes: list) -> tuple[list, int, tuple[str, int | None] | None]:
        """The nodes re-targeted round after round until the tool meets each in the inertial frame; the rounds
        taken; and (reason, node) where that fails."""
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
        """(W, 7) the base's pose at each node on the joint path through them all (the path the timing times),
        from ``start_pose`` at the first."""
        m = self.mission
        q = np.array([n.result.q_rad for n in nodes])
        spline, u = joint_path(q, m.max_joint_velocity_rad_s, m.max_joint_acceleration_rad_s2, m.timing.mode,
                               np.array([n.t_s for n in nodes]))
        if spline is None:
            return np.tile(self.start_pose, (len(nodes), 1))
        return path_motion(self.chain, self.bodies, PathPieces(spline.x, spline.c), u, self.start_pose).poses

    def misses(self, nodes: list, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """How far (m) and by what angle (rad) the tool at each node, its base at ``poses`` (W, 7), misses the
        node's inertial target."""
        fk = forward_kinematics(self.chain, np.array([n.result.q_rad for n in nodes]))
        p = to_inertial(poses, fk.p_base_tip)
        k = directions_to_inertial(poses, fk.k_base_tip)
        want_p = np.array([self.targets[n.t_s].p_tip for n in nodes])
        want_k = np.array([self.targets[n.t_s].k_tip for n in nodes])
        return np.linalg.norm(p - want_p, axis=1), _angle_between(k, want_k)

    def _retargeted(self, nodes: list, poses: np.ndarray) -> tuple[list, tuple[str, int] | None]:
        """Every node solved again with its own knobs for its inertial target seen from ``poses`` (W, 7)."""
        out = []
        for i, (node, pose) in enumerate(zip(nodes, poses, strict=True)):
            target = self.targets[node.t_s].in_base(pose)
            result = solve_with(self.chain, target, node.params, q_reference=node.result.q_rad)
            if not result.success:
                why = f"{node_name(nodes, i)}: re-targeted into the drifted base frame: {result.reason}"
                return nodes, (why, i)
            out.append(replace(node, target=target, result=result))
        return out, None

    # ------------------------------------------------------------------------------- the approach and retreat

    def _transfer_start(self, phase: str, plan) -> np.ndarray:
        """The base's pose where ``phase`` starts: the inertial origin for the approach, the mission's end (its
        last row) for the retreat."""
        if phase == "approach":
            return identity_pose()
        rows = np.flatnonzero(plan.row_phase == plan.phases.index(MISSION)) if plan.row_phase is not None else [-1]
        return plan.base.poses[rows[-1]]

    def transfer_scene(self, phase: str, plan) -> MovedScene | None:
        """The environment seen from the base at the transfer's node: where the mission's nodes were settled
        from for the approach (node 0), where the mission ends for the retreat."""
        if self.scene is None:
            return None
        return MovedScene(self.scene, self.start_pose if phase == "approach" else self._transfer_start(phase, plan))

    def transfer_checked(self, phase: str, plan, transfer, retime):
        """The timed ``transfer`` checked where the environment is (steps 5 and 6 of the module docstring): for
        the approach, first the mission made to start where it leaves the base and the approach to end at the
        mission's node 0 (:meth:`_met_at_start`; ``retime(transfer, q_node)`` moves a transfer's node end and
        times it again).  Then the base's pose integrated along its timed path from where the phase starts, the
        clearance of its dense samples in the inertial frame.  Returns the plan, the transfer (its ``dense`` so
        measured; not found, with the reason, where a sample comes below the margin) and the scene a further
        attempt plans against: the environment seen from the base drifting as it did here
        (:class:`hyperik.planning.floating_scene.DriftingScene`; None in free space)."""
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
        """(7,) the base's pose where the timed ``approach`` leaves it (from the inertial origin)."""
        traj = approach.trajectory
        return trajectory_motion(self.chain, self.bodies, traj, traj.t_s[-1:]).poses[-1]

    def _met_at_start(self, plan, approach, retime):
        """``plan`` settled from where ``approach`` leaves the base and the approach's end moved to the settled
        node 0, round after round until they agree within ``START_TOLERANCE`` (a fixed point: step 6 of the
        module docstring), then the mission timed and checked from there; the plan, the approach and None, or
        why it failed."""
        checked = False
        for _ in range(MAX_START_ROUNDS):
            end = self._end_of(approach)
            if pose_change(end[None], self.start_pose[None]) < START_TOLERANCE:
                if checked:
                    return plan, approach, None
                moved = self._settled_path(list(plan.nodes), quiet=False)  # timed and checked from there
                if not moved.success:
                    return moved, approach, f"the mission, from where the approach leaves the base: {moved.reason}"
                checked, plan = True, moved
                if np.array_equal(moved.nodes[0].result.q_rad, approach.waypoints_rad[-1]):
                    return plan, approach, None
            else:
                self.start_pose = end
                if self.inertial:
                    nodes, used, failure = self.settled(list(plan.nodes))
                    self.settle_rounds += used
                    if failure is not None:
                        return plan, approach, f"the mission, from where the approach leaves the base: {failure[0]}"
                    plan, checked = replace(plan, nodes=tuple(nodes)), False
            if not np.array_equal(plan.nodes[0].result.q_rad, approach.waypoints_rad[-1]):
                approach = retime(approach, plan.nodes[0].result.q_rad)
            if not approach.found:
                return plan, approach, f"approach, its end moved to the re-targeted node 0: {approach.reason}"
        gap = pose_change(self._end_of(approach)[None], self.start_pose[None])
        return plan, approach, (f"approach: after {MAX_START_ROUNDS} rounds the mission still starts {gap:.3g} "
                                "(m, rad) away from where the approach leaves the base")

    def _in_environment(self, phase: str, plan, transfer):
        """The timed ``transfer`` measured where the base really is (see :meth:`transfer_checked`), and the
        drifting scene of that motion."""
        dense = transfer.dense
        motion = trajectory_motion(self.chain, self.bodies, transfer.trajectory, dense.t_s,
                                   self._transfer_start(phase, plan))
        if self.scene is None:
            self._checked[phase] = None
            return replace(transfer, dense=replace(dense, clearance_m=np.full(dense.t_s.size, np.inf))), None
        arms = forward_kinematics(self.chain, dense.q_rad).p_base_points
        clearance = self.scene.clearance_batch(to_inertial(motion.poses, arms))
        k = int(np.argmin(clearance))
        self._checked[phase] = f"{phase}, t = {dense.t_s[k]:.3f} s of it: " + str(
            self.scene.worst(to_inertial(motion.poses[k], arms[k])))
        checked = replace(transfer, dense=DenseCheck(dense.t_s, dense.q_rad, clearance))
        drifting = DriftingScene(self.scene, arms, motion.poses)
        low = clearance < self.margin_m
        if not np.any(low):
            return checked, drifting
        k = int(np.argmax(low))
        why = (f"where the base really is (it drifts {np.degrees(motion.max_attitude_rad):.2f} deg, "
               f"{1e3 * motion.max_position_m:.1f} mm), the timed {phase} comes to {1e3 * clearance[k]:.2f} mm < "
               f"margin {1e3 * self.margin_m:.2f} mm at t = {dense.t_s[k]:.3f} s "
               f"({self.scene.worst(to_inertial(motion.poses[k], arms[k]))})")
        return replace(checked, found=False, reason=why), drifting

    def replan_from(self, plan) -> np.ndarray | None:
        """Where the mission should be planned again from, the base's pose at node 0 (7,): where the approach
        left the base when the plan failed there (the mission could not be settled or checked from there, or
        the approach, checked where the base really is, was not clear); None where the plan stands or the pose
        is where this plan started."""
        if plan.success or self._replan is None:
            return None
        return self._replan

    # ------------------------------------------------------------------------------------------- the result

    def finished(self, plan):
        """``plan`` (of the mission alone) with its :class:`FloatingMotion` from ``start_pose`` and each node's
        clearance where the base really is."""
        return self._with_motion(plan, self.start_pose)

    def joined(self, plan):
        """The plan joined from the approach, the mission and the retreat (:mod:`hyperik.planning.phases`,
        whose least clearance is that of the mission's and the transfers' dense checks, all made where the base
        really is) with its :class:`FloatingMotion` over all of them from the inertial origin, the clearance
        on every row where the base really is, and where the least clearance lies told in the inertial frame."""
        plan = self._with_motion(plan, identity_pose())
        for transfer in (plan.approach, plan.retreat):
            if transfer is not None and float(np.min(transfer.dense.clearance_m)) <= plan.min_clearance_dense_m:
                plan = replace(plan, worst=self._checked[transfer.phase])
        return plan

    def _with_motion(self, plan, start: np.ndarray):
        """``plan`` with the base's motion along its rows from ``start`` (7,), the clearance on its rows and at
        its nodes where the base really is, and the tool's misses of the nodes' targets."""
        traj = plan.trajectory
        motion = trajectory_motion(self.chain, self.bodies, traj, None, start)
        poses = motion.poses
        p_tip = to_inertial(poses, plan.p_base_tip)
        k_tip = directions_to_inertial(poses, plan.k_base_tip)
        rows = traj.node_rows
        mission_rows = [(n, r) for n, r in zip(plan.nodes, rows, strict=True) if not n.inserted]
        idx = np.array([r for _, r in mission_rows])
        if self.inertial:
            want_p = np.array([self.targets[n.t_s].p_tip for n, _ in mission_rows])
            want_k = np.array([self.targets[n.t_s].k_tip for n, _ in mission_rows])
            at_p, at_k = p_tip[idx], k_tip[idx]
        else:
            want_p = np.array([n.target.p_base_tip for n, _ in mission_rows])
            want_k = np.array([n.target.k_base_tip for n, _ in mission_rows])
            at_p, at_k = plan.p_base_tip[idx], plan.k_base_tip[idx]
        clearance = plan.clearance_m
        if self.scene is not None:
            clearance = self.scene.clearance_batch(
                to_inertial(poses, forward_kinematics(self.chain, traj.q_rad).p_base_points))
        row_phase = plan.row_phase if plan.row_phase is not None else np.zeros(traj.t_s.size, dtype=int)
        floating = FloatingMotion(
            self.mission.targets_frame, motion, p_tip, k_tip, self._momentum(traj),
            (float(np.linalg.norm(at_p - want_p, axis=1).max()), float(_angle_between(at_k, want_k).max())),
            self.settle_rounds, self.node_targets(plan.nodes), phase_turns_rad(poses, plan.phases, row_phase),
        )
        nodes = tuple(replace(n, clearance_m=float(clearance[r])) for n, r in zip(plan.nodes, rows, strict=True))
        return replace(plan, nodes=nodes, base=floating, clearance_m=clearance)

    def node_targets(self, nodes) -> NodeTargets | None:
        """The inertial targets of ``nodes`` (None for base-frame targets)."""
        if not self.inertial:
            return None
        return NodeTargets(np.array([self.targets[n.t_s].p_tip for n in nodes]).reshape(-1, 3),
                           np.array([self.targets[n.t_s].k_tip for n in nodes]).reshape(-1, 3))

    def failed_motion(self, nodes) -> FloatingTargets:
        """What a plan that failed before its motion was known records of the base: the nodes' targets."""
        known = [n for n in nodes if n.t_s in self.targets] if self.inertial else nodes
        return FloatingTargets(self.mission.targets_frame, self.node_targets(known) if len(known) == len(nodes)
                               else None)

    def _momentum(self, traj: TimedTrajectory) -> MomentumCheck:
        """The total momentum on the rows, body by body with the base twist of each row."""
        twists = base_twist(self.chain, self.bodies, traj.q_rad, traj.dq_rad_s)
        linear = angular = ratio = 0.0
        for q, dq, twist in zip(traj.q_rad, traj.dq_rad_s, np.atleast_2d(twists), strict=True):
            h, scale = system_momentum(q, dq, twist, self.chain.spec, self.bodies)
            lin, ang = float(np.linalg.norm(h[:3])), float(np.linalg.norm(h[3:]))
            linear, angular = max(linear, lin), max(angular, ang)
            if scale[0] > 0:
                ratio = max(ratio, lin / scale[0], ang / scale[1])
        return MomentumCheck(linear, angular, ratio)


def joints_of(nodes: list) -> list[np.ndarray]:
    """The nodes' joints, each (n,) rad."""
    return [n.result.q_rad for n in nodes]
