"""The environment as the arm on a free-floating base sees it (the arm's points moved from the base frame to
where the base is): at one pose (:class:`MovedScene`) or drifting along a reference motion
(:class:`DriftingScene`), as a :class:`hyperik.clearance.collision.CollisionScene` (None: free space).
"""

from __future__ import annotations

import numpy as np

from hyperik.dynamics.poses import pose_matrix, to_inertial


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
        T = pose_matrix(self.pose)
        seen = (corners - T[:3, 3]) @ T[:3, :3]  # R^T (x - p), row by row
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
