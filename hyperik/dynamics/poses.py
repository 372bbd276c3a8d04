"""Poses of the base in the inertial frame (the base frame at t = 0) as 7-vectors (position m, unit quaternion
w x y z): a pose ``X`` maps base coordinates into inertial ones, ``x_inertial = R(X) x_base + p(X)``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.jit import njit
from hyperik.kinematics.parameters import Target


def identity_pose() -> np.ndarray:
    """(7,) the base at the origin of the inertial frame, unturned."""
    return np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


@njit
def quaternion_matrix_into(quat: np.ndarray, out: np.ndarray) -> None:
    """The rotation matrix (3, 3) of the unit quaternion ``quat`` (4,) = (w, x, y, z) into ``out``."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    out[0, 0], out[0, 1], out[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    out[1, 0], out[1, 1], out[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    out[2, 0], out[2, 1], out[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)


@njit
def attitude_angle_rad(quat: np.ndarray) -> float:
    """The angle (rad, in [0, pi]) of the rotation of the unit quaternion ``quat`` (4,) = (w, x, y, z)."""
    return 2.0 * np.arctan2(np.sqrt(quat[1] ** 2 + quat[2] ** 2 + quat[3] ** 2), abs(quat[0]))


@njit
def attitude_angles_rad(quats: np.ndarray) -> np.ndarray:
    """(K,) the rotation angles (rad) of unit quaternions (K, 4) (:func:`attitude_angle_rad`)."""
    out = np.zeros(quats.shape[0])
    for k in range(quats.shape[0]):
        out[k] = attitude_angle_rad(quats[k])
    return out


@njit
def rotation_vectors_rad(quats: np.ndarray) -> np.ndarray:
    """(K, 3) the rotation vectors (unit axis times angle, rad, in [0, pi]) of unit quaternions (K, 4)."""
    out = np.zeros((quats.shape[0], 3))
    for k in range(quats.shape[0]):
        q = quats[k]
        sine = np.sqrt(q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
        if sine > 0.0:
            scale = attitude_angle_rad(q) / sine * (-1.0 if q[0] < 0.0 else 1.0)
            for j in range(3):
                out[k, j] = scale * q[1 + j]
    return out


@njit
def pose_matrices(poses: np.ndarray) -> np.ndarray:
    """(K, 4, 4) homogeneous matrices of poses (K, 7)."""
    out = np.zeros((poses.shape[0], 4, 4))
    for k in range(poses.shape[0]):
        quaternion_matrix_into(poses[k, 3:], out[k])
        out[k, :3, 3] = poses[k, :3]
        out[k, 3, 3] = 1.0
    return out


def pose_matrix(pose: np.ndarray) -> np.ndarray:
    """(4, 4) the homogeneous matrix of one pose (7,)."""
    return pose_matrices(np.ascontiguousarray(np.asarray(pose, dtype=float).reshape(1, 7)))[0]


def to_inertial(poses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (K, ..., 3) in the base frame at poses (K, 7) (or one pose (7,)) as inertial points."""
    T = pose_matrices(np.ascontiguousarray(np.atleast_2d(poses), dtype=float))
    pts = np.asarray(points, dtype=float)
    if T.shape[0] == 1:
        return pts @ T[0, :3, :3].T + T[0, :3, 3]
    shape = (T.shape[0],) + (1,) * (pts.ndim - 2) + (3, 3)
    return np.einsum("k...ij,k...j->k...i", T[:, :3, :3].reshape(shape), pts) + T[:, :3, 3].reshape(shape[:-1])


def points_to_base(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Inertial points (..., 3) in the base frame of one pose (7,): R^T (x - p), row by row."""
    T = pose_matrix(pose)
    return (np.asarray(points, dtype=float) - T[:3, 3]) @ T[:3, :3]


def directions_to_inertial(poses: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Directions (K, 3) in the base frame at poses (K, 7) as inertial directions (turned, not moved)."""
    T = pose_matrices(np.ascontiguousarray(np.atleast_2d(poses), dtype=float))
    return np.einsum("kij,kj->ki", T[:, :3, :3], np.atleast_2d(directions))


def to_base(pose: np.ndarray, point: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An inertial point (3,) and direction (3,) in the base frame of ``pose`` (7,)."""
    T = pose_matrix(pose)
    R = T[:3, :3]
    return R.T @ (np.asarray(point, dtype=float) - T[:3, 3]), R.T @ np.asarray(direction, dtype=float)


@dataclass(frozen=True, eq=False)
class InertialTarget:
    """A tool target in the inertial frame: point ``p_tip`` (3,) m and direction ``k_tip`` (3,) (normalized
    here)."""

    p_tip: np.ndarray
    k_tip: np.ndarray

    def __post_init__(self) -> None:
        p, k = np.array(self.p_tip, dtype=float).reshape(-1), np.array(self.k_tip, dtype=float).reshape(-1)
        if p.shape != (3,) or k.shape != (3,) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(k))):
            raise InvalidInputError(f"inertial target: expected a finite point and direction (3,), got {p}, {k}")
        norm = float(np.linalg.norm(k))
        if norm < 1e-12:
            raise InvalidInputError("inertial target: the direction must be a non-zero 3-vector")
        object.__setattr__(self, "p_tip", p)
        object.__setattr__(self, "k_tip", k / norm)

    def in_base(self, pose: np.ndarray) -> Target:
        """The base-frame target of this one, the base at ``pose`` (7,)."""
        return Target(*to_base(pose, self.p_tip, self.k_tip))

    @classmethod
    def of(cls, pose: np.ndarray, target: Target) -> InertialTarget:
        """Where the base-frame ``target`` lies in the inertial frame, the base at ``pose`` (7,)."""
        T = pose_matrix(pose)
        return cls(T[:3, :3] @ target.p_base_tip + T[:3, 3], T[:3, :3] @ target.k_base_tip)
