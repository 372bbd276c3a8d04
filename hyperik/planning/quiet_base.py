"""A quiet free-floating base (``optimize.base_attitude``): the settled mission nodes searched again, sweep
after sweep, for the least base attitude along the joint path through them, traded against joint motion (each
segment's largest joint move, what a time-optimal timing pays for) at ``joint_motion_weight_m_per_deg`` over
``base_attitude_weight_m_per_deg`` (at weight 0, on the truss servicer, 38 % less attitude for joint moves 3
times as large: ``benchmarks/quiet_base.py``).  A new arm is kept where, settled again, the path is clear and
scores lower.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hyperik.dynamics.base_motion import PathPieces, path_motion
from hyperik.dynamics.poses import attitude_angles_rad, to_inertial
from hyperik.kinematics.chain import forward_kinematics
from hyperik.planning.floating_scene import MovedScene
from hyperik.planning.free_floating import FloatingBase, joints_of

HARD_MARGIN_M = 1.0  # objective added to a trial below the clearance margin where the base's attitude counts
QUIET_SWEEPS = 12  # sweeps over the nodes at most
QUIET_GAIN = 0.01  # the sweeps end where one lowers the score by less than this fraction
PATH_STEPS = 8  # Runge-Kutta steps between nodes in the search's measure of the base's attitude
AROUND_SAMPLES = 24  # samples of the path from node k-1 to k+1 each quiet-base trial of node k is measured on
CHECK_SAMPLES = 241  # samples of the whole path a quiet-base change is checked on before it is kept
MEAN_SAMPLES = 33  # samples of the whole path whose mean base attitude the quiet-base search also counts
MEAN_WEIGHT = 0.5  # ... at this fraction of the largest: it lowers the whole curve, not one peak at a time


def joint_motion_rad(joints: list[np.ndarray]) -> float:
    """The joint motion (rad) through ``joints`` (each (n,)): the sum of each step's largest move."""
    return float(np.sum(np.max(np.abs(np.diff(np.array(joints), axis=0)), axis=1)))


@dataclass(frozen=True)
class PathMeasure:
    """Along a joint path: the largest and the mean base attitude (rad), and on the samples asked for the
    least clearance (m, +inf without an environment) and whether the joints stay inside their limits."""

    max_attitude_rad: float
    mean_attitude_rad: float
    clearance_m: float
    inside: bool


class QuietBase:
    """The quiet-base search of ``floating``: objective metres per rad of base attitude, of joint motion."""

    def __init__(self, floating: FloatingBase, attitude_weight_m_per_rad: float, joint_weight_m_per_rad: float
                 ) -> None:
        self.floating = floating
        self.attitude_weight_m_per_rad = attitude_weight_m_per_rad
        self.joint_weight_m_per_rad = joint_weight_m_per_rad
        self.ratio = joint_weight_m_per_rad / attitude_weight_m_per_rad  # rad of attitude per rad of joint motion

    @classmethod
    def of(cls, floating: FloatingBase, optimize) -> QuietBase | None:
        """The search an ``optimize`` block asks for, or None."""
        if not (optimize.enabled and optimize.base_attitude):
            return None
        return cls(floating, float(np.degrees(optimize.base_attitude_weight_m_per_deg)),
                   float(np.degrees(optimize.joint_motion_weight_m_per_deg)))

    def quieter(self, nodes: list) -> list:
        """The solved (settled) mission ``nodes`` searched again one after another (see the module)."""
        from hyperik.clearance.node import solve_node

        f = self.floating
        times = [n.t_s for n in nodes]
        score = self.score(joints_of(nodes), times)
        for _ in range(QUIET_SWEEPS):
            before = score
            for k, node in enumerate(nodes):
                q_prev = nodes[k - 1].result.q_rad if k else None
                sol = solve_node(f.chain, node.target, MovedScene(f.scene, f.pose_near(node.t_s)), f.mission.ik,
                                 f.search, q_previous=q_prev, warm=node.params,
                                 cost=_PathAttitudeCost(self, joints_of(nodes), times, k))
                if not sol.success or sol.clearance_m < min(f.margin_m, node.clearance_m):
                    continue
                trial = replace(node, result=sol.result, clearance_m=sol.clearance_m, params=sol.params,
                                solve_time_s=node.solve_time_s + sol.time_s,
                                evaluations=node.evaluations + sol.evaluations)
                changed, kept_poses = nodes[:k] + [trial] + nodes[k + 1:], dict(f.poses)
                if f.inertial:
                    changed, _, failure = f.settled(changed)
                    if failure is not None:
                        f.poses = kept_poses
                        continue
                lower = self.score(joints_of(changed), times)
                if lower < score - 1e-9 and self.clear_along(changed):
                    nodes, score = changed, lower
                else:
                    f.poses = kept_poses
            if score > (1.0 - QUIET_GAIN) * before:
                break
        return nodes

    def measure(self, joints: list[np.ndarray], times: list[float], k: int | None) -> PathMeasure:
        """:class:`PathMeasure` along the joint path through ``joints`` at ``times``, the clearance and the
        limits on ``AROUND_SAMPLES`` from node k-1 to k+1 (``k`` None: ``CHECK_SAMPLES`` over the whole path)."""
        f = self.floating
        spline, u = f.joint_path(joints, times)
        if spline is None:
            return PathMeasure(0.0, 0.0, np.inf, True)
        if k is None:
            samples = np.linspace(u[0], u[-1], CHECK_SAMPLES)
        else:
            samples = np.linspace(u[max(k - 1, 0)], u[min(k + 1, u.size - 1)], AROUND_SAMPLES)
        grid = np.linspace(u[0], u[-1], MEAN_SAMPLES)
        motion = path_motion(f.chain, f.bodies, PathPieces(spline.x, spline.c), np.concatenate([u, samples, grid]),
                             steps_per_piece=PATH_STEPS)
        at_samples, at_grid = motion.poses[u.size:u.size + samples.size], motion.poses[u.size + samples.size:]
        mean = float(np.mean(attitude_angles_rad(np.ascontiguousarray(at_grid[:, 3:]))))
        q = spline(samples)
        inside = bool(np.max(np.abs(q)) <= f.chain.joint_limit_rad + 1e-12)
        if f.scene is None:
            return PathMeasure(motion.max_attitude_rad, mean, np.inf, inside)
        points = to_inertial(f.start_pose, to_inertial(at_samples, forward_kinematics(f.chain, q).p_base_points))
        return PathMeasure(motion.max_attitude_rad, mean, float(np.min(f.scene.clearance_batch(points))), inside)

    def clear_along(self, nodes: list) -> bool:
        """Whether the joint path through ``nodes`` keeps the limits and the margin on its samples."""
        measured = self.measure(joints_of(nodes), [n.t_s for n in nodes], None)
        return measured.inside and measured.clearance_m >= self.floating.margin_m

    def score(self, joints: list[np.ndarray], times: list[float]) -> float:
        """The largest base attitude (rad) along the path through ``joints`` plus the weighed joint motion."""
        f = self.floating
        spline, u = f.joint_path(joints, times)
        drift = 0.0 if spline is None else path_motion(
            f.chain, f.bodies, PathPieces(spline.x, spline.c), u, steps_per_piece=PATH_STEPS).max_attitude_rad
        return drift + self.ratio * joint_motion_rad(joints) if self.ratio else drift


class _PathAttitudeCost:
    """The quiet-base term of node ``k``'s search, a trial's joints in the place of ``joints[k]``: the attitude
    weight times the largest attitude along the path plus ``MEAN_WEIGHT`` times the mean, the joint weight times
    its segments' joint motion, and ``HARD_MARGIN_M`` plus the deficit (so that it slopes) below the margin."""

    def __init__(self, quiet: QuietBase, joints: list, times: list[float], k: int) -> None:
        self.quiet, self.joints, self.times, self.k = quiet, list(joints), list(times), k
        self.q_prev = joints[k - 1] if k > 0 else None
        self.q_next = joints[k + 1] if k + 1 < len(joints) else None

    def __call__(self, q: np.ndarray, clearance_m: np.ndarray) -> np.ndarray:
        quiet, f, joints = self.quiet, self.quiet.floating, list(self.joints)
        q = np.atleast_2d(q)
        value = HARD_MARGIN_M * (np.asarray(clearance_m) < f.margin_m)
        for b, trial in enumerate(q):
            joints[self.k] = trial
            measured = quiet.measure(joints, self.times, self.k)
            value[b] += quiet.attitude_weight_m_per_rad * (measured.max_attitude_rad
                                                           + MEAN_WEIGHT * measured.mean_attitude_rad)
            if measured.clearance_m < f.margin_m or not measured.inside:
                value[b] += HARD_MARGIN_M + max(f.margin_m - measured.clearance_m, 0.0)
        if quiet.joint_weight_m_per_rad:
            for neighbour in (self.q_prev, self.q_next):
                if neighbour is not None:
                    value += quiet.joint_weight_m_per_rad * np.max(np.abs(q - neighbour), axis=1)
        if self.q_next is not None:  # the step to the next node, as the search weighs the one from the previous
            value += f.search.joint_step_weight_m_per_rad * np.linalg.norm(self.q_next - q, axis=1)
        return value
