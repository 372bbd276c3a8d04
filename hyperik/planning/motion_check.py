"""Whether joint configurations and the straight joint motions between them are clear: joint limits, and the
clearance to the environment and between the arm's own links against the margin, on samples dense enough that
no joint moves more than :data:`CHECK_STEP_RAD` between two of them.

The same check serves the mission's path (:mod:`hyperik.planning.plan`) and the approach and retreat
(:mod:`hyperik.planning.transfer`), and it is the validity test the sampling planner is given
(:mod:`hyperik.planning.sampling`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics

CHECK_STEP_RAD = float(np.radians(0.25))  # the largest joint motion between two samples of a dense check
_CHUNK = 4096  # configurations measured at once


def segment_samples(q_a: np.ndarray, q_b: np.ndarray, step_rad: float = CHECK_STEP_RAD) -> np.ndarray:
    """(K, n) configurations on the straight joint motion from ``q_a`` to ``q_b`` (n,) rad, both ends included,
    no joint moving more than ``step_rad`` between two of them."""
    q_a, q_b = np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float)
    count = max(1, int(np.ceil(np.max(np.abs(q_b - q_a), initial=0.0) / step_rad)))
    s = np.linspace(0.0, 1.0, count + 1)[:, None]
    q = q_a + (q_b - q_a) * s
    q[-1] = q_b  # the end exactly (the product: to rounding)
    return q


def path_samples(waypoints_rad: np.ndarray, step_rad: float = CHECK_STEP_RAD) -> tuple[np.ndarray, np.ndarray]:
    """Dense samples (K, n) of the piecewise-straight joint path through ``waypoints_rad`` (W, n), and the
    segment (K,) each sample lies on (the last waypoint counts to the last segment)."""
    w = np.asarray(waypoints_rad, dtype=float)
    if w.ndim != 2 or w.shape[0] < 1:
        raise InvalidInputError(f"waypoints_rad: expected shape (W, n), got {w.shape}")
    if w.shape[0] == 1:
        return w.copy(), np.zeros(1, dtype=int)
    pieces, owner = [], []
    for i in range(w.shape[0] - 1):
        q = segment_samples(w[i], w[i + 1], step_rad)
        q = q if i == w.shape[0] - 2 else q[:-1]
        pieces.append(q)
        owner.append(np.full(len(q), i))
    return np.concatenate(pieces), np.concatenate(owner)


def path_length_rad(waypoints_rad: np.ndarray) -> float:
    """The joint-path length (rad): the sum of the Euclidean norms of the steps between waypoints (W, n)."""
    w = np.asarray(waypoints_rad, dtype=float)
    return float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1))) if len(w) > 1 else 0.0


@dataclass(frozen=True)
class Blocked:
    """The first sample of a path that is not clear: its segment, its joints (n,) rad, its clearance (m) and
    what it is (a joint beyond its limit, or the link and what it meets)."""

    segment: int
    q_rad: np.ndarray
    clearance_m: float
    why: str


class MotionChecker:
    """The arm of ``chain`` among the obstacles of ``scene`` (a :class:`hyperik.clearance.collision.CollisionScene`,
    or None for free space), clear where every joint is within its limit and the clearance is at least
    ``margin_m``.  ``checks`` counts the configurations measured."""

    def __init__(self, chain: Chain, scene, margin_m: float) -> None:
        self.chain = chain
        self.scene = scene
        self.margin_m = float(margin_m)
        self.checks = 0
        self._limit = chain.joint_limit_rad + 1e-12

    def clearance(self, q_rad: np.ndarray) -> np.ndarray:
        """(K,) least clearance (m) of the arm at each configuration (K, n); +inf without a scene."""
        q = np.atleast_2d(np.asarray(q_rad, dtype=float))
        self.checks += len(q)
        if self.scene is None:
            return np.full(len(q), np.inf)
        out = np.empty(len(q))
        for start in range(0, len(q), _CHUNK):
            part = q[start : start + _CHUNK]
            out[start : start + _CHUNK] = self.scene.clearance_batch(forward_kinematics(self.chain, part).p_base_points)
        return out

    def clear(self, q_rad: np.ndarray) -> np.ndarray:
        """(K,) whether each configuration (K, n) is within the limits and clear by the margin."""
        q = np.atleast_2d(np.asarray(q_rad, dtype=float))
        inside = np.max(np.abs(q), axis=1) <= self._limit
        ok = inside.copy()
        if np.any(inside):
            ok[inside] = self.clearance(q[inside]) >= self.margin_m
        return ok

    def describe(self, q_rad: np.ndarray) -> str:
        """What keeps one configuration (n,) from being clear, or its clearance if it is."""
        q = np.asarray(q_rad, dtype=float)
        over = np.flatnonzero(np.abs(q) > self._limit)
        if len(over):
            j = int(over[0])
            return (f"joint {j + 1} at {np.degrees(q[j]):.2f} deg is beyond its limit "
                    f"+/-{np.degrees(self.chain.joint_limit_rad):g} deg")
        if self.scene is None:
            return "clear (free space)"
        return str(self.scene.worst(forward_kinematics(self.chain, q).p_base_points))

    def least_clearance_m(self, waypoints_rad: np.ndarray, step_rad: float = CHECK_STEP_RAD) -> float:
        """The least clearance (m) on the dense samples of the path through ``waypoints_rad`` (W, n)."""
        return float(self.clearance(path_samples(waypoints_rad, step_rad)[0]).min())

    def first_blocked(self, waypoints_rad: np.ndarray) -> Blocked | None:
        """The first sample of the path through ``waypoints_rad`` (W, n) that is not clear, or None."""
        q, segment = path_samples(waypoints_rad)
        ok = self.clear(q)
        if np.all(ok):
            return None
        k = int(np.argmin(ok))
        c = float(self.clearance(q[k])[0]) if np.max(np.abs(q[k])) <= self._limit else float("nan")
        return Blocked(int(segment[k]), q[k].copy(), c, self.describe(q[k]))
