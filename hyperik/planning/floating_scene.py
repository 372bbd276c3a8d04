"""The environment as the arm on a free-floating base sees it: the obstacles stay in the inertial frame, the arm's
points come in the base frame and are moved to where the base is before they are measured.

:class:`MovedScene` puts the base at one pose (a node's search, the path check's estimate, a transfer planned
from where the base is at its node); :class:`DriftingScene` lets the base drift along a reference motion (a
transfer's own, as integrated): each arm is measured from the pose of the base at the nearest arm of the
reference.  Both offer what the clearance search, the motion checks and the guided retreat use of a
:class:`hyperik.clearance.collision.CollisionScene`; ``scene`` None is free space (every clearance +inf).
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
        """Arm points (B, M+1, 3) or (M+1, 3) in the base frame, in the inertial frame."""
        return to_inertial(self.pose, points)

    def pose_of(self, points: np.ndarray) -> np.ndarray:
        """(7,) the base's pose from which the arm ``points`` (M+1, 3) is measured."""
        return self.pose

    @property
    def seen_from(self):
        """(the fixed scene, the base's pose (7,)) for the compiled motion check
        (:class:`hyperik.planning.motion_check.MotionChecker`); None in free space."""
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
        """The clearance terms and their joint gradients of :meth:`hyperik.clearance.collision.CollisionScene.
        clearance_terms`, the arm's points moved and their Jacobians (M+1, 3, n) turned into the inertial frame by
        the base's pose (:meth:`pose_of`; the base held there: its own motion with the joints is left out)."""
        if self.scene is None:
            n = np.asarray(points_jac).shape[-1]
            return np.zeros(0), np.zeros((0, n)), np.zeros(0, np.int64), np.zeros(0, np.int64)
        pose = self.pose_of(points)
        R = pose_matrix(pose)[:3, :3]
        turned = np.einsum("ij,mjn->min", R, np.asarray(points_jac, dtype=float))
        return self.scene.clearance_terms(to_inertial(pose, points), turned, below_m)

    @property
    def bounds_m(self) -> np.ndarray | None:
        """(2, 3) the axis-aligned box in the base frame around the obstacles' box as the base sees it (it holds
        every obstacle; a little larger where the base has turned)."""
        box = None if self.scene is None else self.scene.bounds_m
        if box is None:
            return None
        corners = np.array(np.meshgrid(*box.T)).reshape(3, -1).T  # (8, 3) inertial
        T = pose_matrix(self.pose)
        seen = (corners - T[:3, 3]) @ T[:3, :3]  # R^T (x - p), row by row
        return np.array([seen.min(axis=0), seen.max(axis=0)])


class DriftingScene(MovedScene):
    """The environment ``scene`` seen from a base that drifts along a reference motion: ``arms`` (K, M+1, 3) the
    arm's points in the base frame at K samples of it, ``poses`` (K, 7) the base there.  An arm is measured from
    the pose at the reference arm nearest to it (the least sum of squared distances of their points), so a motion
    near the reference sees the environment about where its base will be.  The box around the obstacles is
    seen from the reference's last pose."""

    def __init__(self, scene, arms: np.ndarray, poses: np.ndarray) -> None:
        super().__init__(scene, np.asarray(poses, dtype=float)[-1])
        self.arms = np.ascontiguousarray(np.asarray(arms, dtype=float).reshape(len(poses), -1))
        self.arm_norms = np.sum(self.arms**2, axis=1)
        self.poses = np.asarray(poses, dtype=float)

    seen_from = None  # the base moves with the arm: no one pose to check motions from

    def _nearest(self, many: np.ndarray) -> np.ndarray:
        """(B,) the reference arm nearest to each of the arms ``many`` (B, M+1, 3)."""
        flat = many.reshape(len(many), -1)
        return np.argmin(self.arm_norms[None, :] - 2.0 * flat @ self.arms.T, axis=1)

    def _moved(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=float)
        many = p if p.ndim == 3 else p[None]
        moved = to_inertial(self.poses[self._nearest(many)], many)
        return moved if p.ndim == 3 else moved[0]

    def pose_of(self, points: np.ndarray) -> np.ndarray:
        return self.poses[self._nearest(np.asarray(points, dtype=float)[None])[0]]
