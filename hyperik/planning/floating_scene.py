"""The environment as the arm on a free-floating base sees it (the arm's points moved from the base frame to
where the base is): at one pose (:class:`MovedScene`), drifting along a reference motion
(:class:`DriftingScene`), or drifting with the arm along any path from a known pose (:class:`FollowedScene`), as
a :class:`hyperik.clearance.collision.CollisionScene` (None: free space).
"""

from __future__ import annotations

import numpy as np

from hyperik.dynamics.base_motion import PathPieces, path_motion
from hyperik.dynamics.poses import points_to_base, pose_matrix, to_inertial
from hyperik.kinematics.chain import forward_kinematics

STEP_RAD = float(np.radians(0.25))  # the largest joint motion of a Runge-Kutta step along a followed path


class MovedScene:
    """The environment ``scene`` seen from a base at ``pose`` (7,)."""

    def __init__(self, scene, pose: np.ndarray) -> None:
        self.scene = scene
        self.pose = np.asarray(pose, dtype=float)

    def _moved(self, points: np.ndarray) -> np.ndarray:
        return to_inertial(self.pose, points)

    def pose_of(self, points: np.ndarray) -> np.ndarray:
        return self.pose

    @property
    def seen_from(self):
        """(the fixed scene, the base's pose (7,)) for the compiled motion check; None in free space."""
        return None if self.scene is None else (self.scene, self.pose)

    def clearance_batch(self, points: np.ndarray, cap_m: float = np.inf) -> np.ndarray:
        if self.scene is None:
            return np.full(np.asarray(points).shape[0], np.inf)
        return self.scene.clearance_batch(self._moved(points), cap_m)

    def clearance(self, points: np.ndarray) -> float:
        return float("inf") if self.scene is None else float(self.scene.clearance(self._moved(points)))

    def worst(self, points: np.ndarray):
        return None if self.scene is None else self.scene.worst(self._moved(points))

    def clearance_terms_batch(self, points: np.ndarray) -> np.ndarray:
        return self.scene.clearance_terms_batch(self._moved(points))

    @property
    def link_radius_m(self) -> float:
        return float("nan") if self.scene is None else self.scene.link_radius_m

    def clearance_terms(self, points: np.ndarray, points_jac: np.ndarray, below_m: float = np.inf):
        """The scene's clearance terms of the arm moved, its Jacobians (M+1, 3, n) turned (the base held)."""
        if self.scene is None:
            n = np.asarray(points_jac).shape[-1]
            return np.zeros(0), np.zeros((0, n)), np.zeros(0, np.int64), np.zeros(0, np.int64)
        pose = self.pose_of(points)
        R = pose_matrix(pose)[:3, :3]
        turned = np.einsum("ij,mjn->min", R, np.asarray(points_jac, dtype=float))
        return self.scene.clearance_terms(to_inertial(pose, points), turned, below_m)

    @property
    def bounds_m(self) -> np.ndarray | None:
        """(2, 3) the axis-aligned box in the base frame around the obstacles' box as the base sees it."""
        box = None if self.scene is None else self.scene.bounds_m
        if box is None:
            return None
        corners = np.array(np.meshgrid(*box.T)).reshape(3, -1).T  # (8, 3) inertial
        seen = points_to_base(self.pose, corners)
        return np.array([seen.min(axis=0), seen.max(axis=0)])


class DriftingScene(MovedScene):
    """``scene`` seen from a base drifting along a reference motion: ``arms`` (K, M+1, 3) in the base frame,
    ``poses`` (K, 7) the base there.  An arm is measured from the pose at the nearest reference arm (least sum
    of squared distances); the box is seen from the last pose."""

    def __init__(self, scene, arms: np.ndarray, poses: np.ndarray) -> None:
        super().__init__(scene, np.asarray(poses, dtype=float)[-1])
        self.arms = np.ascontiguousarray(np.asarray(arms, dtype=float).reshape(len(poses), -1))
        self.arm_norms = np.sum(self.arms**2, axis=1)
        self.poses = np.asarray(poses, dtype=float)

    seen_from = None  # the base moves with the arm: no one pose to check motions from

    def _nearest(self, many: np.ndarray) -> np.ndarray:
        flat = many.reshape(len(many), -1)
        return np.argmin(self.arm_norms[None, :] - 2.0 * flat @ self.arms.T, axis=1)

    def _moved(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=float)
        many = p if p.ndim == 3 else p[None]
        moved = to_inertial(self.poses[self._nearest(many)], many)
        return moved if p.ndim == 3 else moved[0]

    def pose_of(self, points: np.ndarray) -> np.ndarray:
        return self.poses[self._nearest(np.asarray(points, dtype=float)[None])[0]]


class FollowedScene(MovedScene):
    """``scene`` seen from a base at ``pose`` (7,) where a path starts, drifting with the arm of ``chain`` on
    ``bodies`` (no momentum) along it.  A path's samples in order are measured where the base really is
    (:meth:`clearances_along`); a lone configuration or motion is seen from ``pose``, as by
    :class:`MovedScene` (the compiled checks)."""

    def __init__(self, scene, pose: np.ndarray, chain, bodies) -> None:
        super().__init__(scene, pose)
        self.chain, self.bodies = chain, bodies

    def at(self, pose: np.ndarray) -> MovedScene:
        """The obstacles seen from the base at ``pose`` (7,), held there."""
        return MovedScene(self.scene, pose)

    def to_start(self, pose: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Points (..., 3) in the base frame at ``pose`` (7,) in the base frame where the path starts."""
        return points_to_base(self.pose, to_inertial(pose, points))

    def from_start(self, pose: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Points (..., 3) in the base frame where the path starts in the base frame at ``pose`` (7,)."""
        return points_to_base(pose, to_inertial(self.pose, points))

    def after(self, pose: np.ndarray, q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
        """(7,) the base's pose after the straight joint motion ``q_a`` -> ``q_b`` (n,) from ``pose``."""
        return self.poses_along(np.array([q_a, q_b]), pose)[-1]

    def poses_along(self, q_rad: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
        """(K, 7) the base's poses along the straight motions through ``q_rad`` (K, n), from ``start`` (default
        ``pose``) at the first: Runge-Kutta steps of at most :data:`STEP_RAD` of joint motion."""
        q = np.asarray(q_rad, dtype=float)
        start = self.pose if start is None else np.asarray(start, dtype=float)
        if len(q) < 2:
            return np.array([start] * len(q)).reshape(-1, 7)
        coeffs = np.zeros((4, len(q) - 1, q.shape[1]))
        coeffs[2], coeffs[3] = np.diff(q, axis=0), q[:-1]
        pieces = PathPieces(np.arange(len(q), dtype=float), coeffs)
        steps = max(int(np.ceil(np.max(np.abs(coeffs[2])) / STEP_RAD)), 1)
        return path_motion(self.chain, self.bodies, pieces, np.arange(len(q), dtype=float), start, steps).poses

    def clearances_along(self, q_rad: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
        """(K,) the clearance (m) of each sample of the path through ``q_rad`` (K, n) where the base is then."""
        arms = forward_kinematics(self.chain, np.asarray(q_rad, dtype=float)).p_base_points
        if self.scene is None:
            return np.full(len(arms), np.inf)
        return self.scene.clearance_batch(to_inertial(self.poses_along(q_rad, start), arms))
