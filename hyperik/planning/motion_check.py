"""Whether joint configurations and the straight motions between them are clear: within the joint limits and
at least the margin from the environment and the arm's own links, on samples :data:`CHECK_STEP_RAD` apart.
A motion is checked in one compiled call (:mod:`hyperik.planning.motion_kernel`) with the dense check's
answer; a scene seen from a drifting base (:class:`~hyperik.planning.floating_scene.DriftingScene`) sample by
sample.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.planning.motion_kernel import (
    CLEAR,
    MotionModel,
    configurations_clear,
    least_on_samples,
    motion_clear,
    walk_motions,
)

CHECK_STEP_RAD = float(np.radians(0.25))  # the largest joint motion between two samples of a dense check
_CHUNK = 4096  # configurations measured at once
COARSE_STRIDE = 16  # a sampled scene's motion: every this many-th sample measured first (4 deg of joint motion)


def segment_samples(q_a: np.ndarray, q_b: np.ndarray, step_rad: float = CHECK_STEP_RAD) -> np.ndarray:
    """(K, n) samples of the straight motion ``q_a`` -> ``q_b`` (n,), both ends, ``step_rad`` apart."""
    q_a, q_b = np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float)
    count = int(step_counts(q_a[None], q_b[None], step_rad)[0])
    s = np.linspace(0.0, 1.0, count + 1)[:, None]
    q = q_a + (q_b - q_a) * s
    q[-1] = q_b  # the end exactly (the product: to rounding)
    return q


def path_samples(waypoints_rad: np.ndarray, step_rad: float = CHECK_STEP_RAD) -> tuple[np.ndarray, np.ndarray]:
    """Dense samples (K, n) of the path through ``waypoints_rad`` (W, n) and each one's segment (K,)."""
    w = np.asarray(waypoints_rad, dtype=float)
    if w.ndim != 2 or w.shape[0] < 1:
        raise InvalidInputError(f"waypoints_rad: expected shape (W, n), got {w.shape}")
    if w.shape[0] == 1:
        return w.copy(), np.zeros(1, dtype=int)
    owner = np.repeat(np.arange(len(w) - 1), step_counts(w[:-1], w[1:], step_rad))
    return subdivided(w, step_rad), np.append(owner, len(w) - 2)


def subdivided(waypoints_rad: np.ndarray, step_rad: float) -> np.ndarray:
    """The vertices (V, n) of the same path, no joint moving more than ``step_rad`` between two."""
    w = np.asarray(waypoints_rad, dtype=float)
    pieces = [segment_samples(w[i], w[i + 1], step_rad)[:-1] for i in range(len(w) - 1)]
    return np.concatenate([*pieces, w[-1:]])


def step_counts(q_a: np.ndarray, q_b: np.ndarray, step_rad: float = CHECK_STEP_RAD) -> np.ndarray:
    """(S,) the steps of each straight motion q_a[s] -> q_b[s] ((S, n) each)."""
    most = np.max(np.abs(np.asarray(q_b, dtype=float) - np.asarray(q_a, dtype=float)), axis=1, initial=0.0)
    return np.maximum(1, np.ceil(most / step_rad)).astype(np.int64)


def certificate_rates(chain: Chain, radius_m: float, pairs: np.ndarray) -> np.ndarray:
    """(M + P, n) m/rad: how fast each term (the M links, then the ``pairs`` (P, 2)) may change per rad of
    each joint (see :mod:`hyperik.planning.motion_kernel`)."""
    n, m, L = chain.dof, chain.n_ujoints, chain.link_length_m
    ujoint = np.arange(n) // 2
    link = np.arange(m)[:, None]
    env = np.where(ujoint[None] <= link, (link + 1 - ujoint[None]) * L + radius_m, 0.0)
    a, b = pairs[:, :1], pairs[:, 1:]
    own = np.where((ujoint[None] > a) & (ujoint[None] <= b), (b + 1 - ujoint[None]) * L + radius_m, 0.0)
    return np.ascontiguousarray(np.vstack([env, own.reshape(-1, n)]))


def path_length_rad(waypoints_rad: np.ndarray) -> float:
    """The joint-path length (rad): the sum of the norms of the steps between waypoints (W, n)."""
    w = np.asarray(waypoints_rad, dtype=float)
    return float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1))) if len(w) > 1 else 0.0


def _writable(q: np.ndarray) -> np.ndarray:
    """A writable C-ordered 2-D float copy of q: the compiled checks compile for one kind of array."""
    return np.array(np.atleast_2d(q), dtype=float, order="C")


@dataclass(frozen=True)
class Blocked:
    """The first sample of a path that is not clear: its segment, joints (n,) rad, clearance (m) and why."""

    segment: int
    q_rad: np.ndarray
    clearance_m: float
    why: str


class MotionChecker:
    """The arm of ``chain`` in ``scene`` (None: free space), clear within the joint limits and at least
    ``margin_m`` from everything.  ``checks`` counts the configurations measured.  A scene with neither
    ``obstacles`` nor ``seen_from`` is checked sample by sample (``sampled``); one that follows a drifting base
    (``clearances_along``) measures a path's samples where the base is then (``follows``)."""

    def __init__(self, chain: Chain, scene, margin_m: float) -> None:
        self.chain = chain
        self.scene = scene
        self.margin_m = float(margin_m)
        self.checks = 0
        self._limit = chain.joint_limit_rad + 1e-12
        self._model: MotionModel | None = None
        self.sampled = scene is not None and not (hasattr(scene, "obstacles") or getattr(scene, "seen_from", None))
        self.follows = scene is not None and hasattr(scene, "clearances_along")

    @property
    def model(self) -> MotionModel:
        """What the compiled checks take (built on first use), of the scene or the one it is ``seen_from``."""
        if self._model is None:
            from hyperik.clearance.mesh_clearance import point_winding
            from hyperik.dynamics.poses import pose_matrix

            scene, pose = getattr(self.scene, "seen_from", (self.scene, None))
            T = np.eye(4) if pose is None else pose_matrix(np.asarray(pose, dtype=float))
            spec = self.chain.spec
            pairs = scene.self_pairs(self.chain.n_ujoints)
            tolerance = scene.lipschitz_tolerance_m
            winding = np.array([point_winding(m.tree, np.ascontiguousarray(T[:3, 3])) for m in scene.meshes],
                               dtype=np.int64)
            self._model = MotionModel(
                np.cos(spec.alpha), np.sin(spec.alpha), np.ascontiguousarray(spec.a, dtype=float), scene.obstacles,
                winding, pairs, certificate_rates(self.chain, scene.link_radius_m, pairs), scene.link_radius_m,
                self.margin_m, 0.0 if tolerance is None else tolerance, tolerance is not None, self._limit,
                np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]), pose is not None,
            )
        return self._model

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

    def clearance_along(self, q_rad: np.ndarray) -> np.ndarray:
        """(K,) :meth:`clearance` of the samples ``q_rad`` (K, n) of one path in order: where the scene follows a
        drifting base (``follows``), each where the base is when the arm gets there along the path."""
        if not self.follows:
            return self.clearance(q_rad)
        q = np.atleast_2d(np.asarray(q_rad, dtype=float))
        self.checks += len(q)
        return self.scene.clearances_along(q)

    def seen_at(self, scene) -> MotionChecker:
        """This checker for ``scene``: the same obstacles seen from another pose of the base, its compiled model
        shared but for the pose (``scene.pose``) where the obstacles hold no mesh."""
        other = MotionChecker(self.chain, scene, self.margin_m)
        if self.scene is not None and not len(self.model.base_winding):
            from hyperik.dynamics.poses import pose_matrix

            T = pose_matrix(np.asarray(scene.pose, dtype=float))
            other._model = self.model._replace(R_scene_base=np.ascontiguousarray(T[:3, :3]),
                                                p_scene_base=np.ascontiguousarray(T[:3, 3]))
        return other

    def clear(self, q_rad: np.ndarray) -> np.ndarray:
        """(K,) whether each configuration (K, n) is clear."""
        q = _writable(q_rad)
        inside = np.max(np.abs(q), axis=1) <= self._limit
        if self.scene is None:
            return inside
        if self.sampled:
            ok = inside.copy()
            ok[inside] = self.clearance(q[inside]) >= self.margin_m
            return ok
        self.checks += int(np.count_nonzero(inside))
        return configurations_clear(self.model, q)

    def motions_clear(self, q_a_rad: np.ndarray, q_b_rad: np.ndarray) -> np.ndarray:
        """(S,) whether each straight motion q_a[s] -> q_b[s] ((S, n) or (n,)) is clear densely."""
        return self.motions_checked(q_a_rad, q_b_rad)[0]

    def motions_checked(self, q_a_rad: np.ndarray, q_b_rad: np.ndarray, step_rad: float = CHECK_STEP_RAD
                        ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`motions_clear`, and (S,) whether each motion is certified clear between its samples too."""
        q_a, q_b = _writable(q_a_rad), _writable(q_b_rad)
        counts = step_counts(q_a, q_b, step_rad)
        if self.scene is None:  # free space: the joint limits, which a straight motion keeps where its ends do
            ok = (np.max(np.abs(q_a), axis=1) <= self._limit) & (np.max(np.abs(q_b), axis=1) <= self._limit)
            return ok, ok.copy()
        if self.sampled:
            ok = np.array([self._samples_clear(segment_samples(a, b, step_rad)) for a, b in zip(q_a, q_b)])
            return ok, np.zeros_like(ok)
        blocked, throughout, measured = walk_motions(self.model, q_a, q_b, counts, False)
        self.checks += int(measured)
        return blocked == CLEAR, throughout

    def _samples_clear(self, samples: np.ndarray) -> bool:
        """Whether every one of a motion's samples (K, n) is clear, measured every :data:`COARSE_STRIDE`-th (and
        the last) first: a blocked motion is found on a few of its samples, a clear one measures each once."""
        coarse = np.zeros(len(samples), dtype=bool)
        coarse[::COARSE_STRIDE] = True
        coarse[-1] = True
        if not np.all(self.clear(samples[coarse])):
            return False
        return bool(coarse.all() or np.all(self.clear(samples[~coarse])))

    def motion_clear(self, q_a_rad: np.ndarray, q_b_rad: np.ndarray) -> bool:
        """:meth:`motions_clear` of one motion q_a -> q_b (writable (n,) each) in one call: an edge's test."""
        if self.scene is None or self.sampled:
            return bool(self.motions_clear(q_a_rad, q_b_rad)[0])
        clear, measured = motion_clear(self.model, q_a_rad, q_b_rad, CHECK_STEP_RAD)
        self.checks += int(measured)
        return bool(clear)

    def edge_test(self, q_a_rad: np.ndarray, q_b_rad: np.ndarray) -> Callable[[], bool]:
        """:meth:`motion_clear` of the motion between the buffers ``q_a_rad``, ``q_b_rad`` (writable, C-ordered
        (n,) float each) as they are when it is called: the sampling planner's edge test, its kernel's dispatch
        resolved here once for these buffers' types."""
        if self.scene is None or self.sampled:
            return lambda: self.motion_clear(q_a_rad, q_b_rad)
        model = self.model
        kernel = motion_clear.typed(model, q_a_rad, q_b_rad, CHECK_STEP_RAD)

        def test() -> bool:
            clear, measured = kernel(model, q_a_rad, q_b_rad, CHECK_STEP_RAD)
            self.checks += int(measured)
            return bool(clear)

        return test

    def path_clear(self, waypoints_rad: np.ndarray, step_rad: float = CHECK_STEP_RAD) -> bool:
        """Whether the piecewise-straight path through ``waypoints_rad`` (W, n) is clear on its dense samples."""
        w = np.asarray(waypoints_rad, dtype=float)
        if len(w) == 1:
            return bool(self.clear(w)[0])
        return bool(np.all(self.motions_checked(w[:-1], w[1:], step_rad)[0]))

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
        return self.least_clearance_on(path_samples(waypoints_rad, step_rad)[0])[0]

    def least_clearance_on(self, q_rad: np.ndarray) -> tuple[float, int]:
        """The least :meth:`clearance` (m) over ``q_rad`` (K, n) (a path's dense samples) and its first
        sample, measured only where the certified bound allows (inside a cylinder perhaps one near it)."""
        q = _writable(q_rad)
        if self.scene is None:
            return float("inf"), 0
        if self.sampled or self.follows:
            values = self.clearance_along(q)
            k = int(np.argmin(values))
            return float(values[k]), k
        travel = np.zeros_like(q)
        np.cumsum(np.abs(np.diff(q, axis=0)), axis=0, out=travel[1:])
        arcs = np.ascontiguousarray(travel @ self.model.rates.T)
        k, measured = least_on_samples(self.model, q, arcs)
        self.checks += int(measured)
        return float(self.clearance(q[k])[0]), int(k)

    def load_kernels(self) -> None:
        """Run each compiled check once, while a helper compiles the first pass; the count of checks kept."""
        checks = self.checks
        q = np.zeros((2, self.chain.dof))
        q[1] = min(0.1, 0.25 * self.chain.joint_limit_rad)
        self.clear(q)
        self.motions_checked(q[:1], q[1:])
        self.motion_clear(q[0].copy(), q[1].copy())
        self.least_clearance_on(q)
        self.checks = checks

    def first_blocked(self, waypoints_rad: np.ndarray) -> Blocked | None:
        """The first dense sample of the path through ``waypoints_rad`` (W, n) that is not clear, or None."""
        w = np.asarray(waypoints_rad, dtype=float)
        if w.ndim != 2 or w.shape[0] < 1:
            raise InvalidInputError(f"waypoints_rad: expected shape (W, n), got {w.shape}")
        if self.follows:  # each sample where the drifting base is then
            q, segment = path_samples(w)
            values = self.clearance_along(q)
            ok = (np.max(np.abs(q), axis=1) <= self._limit) & (values >= self.margin_m)
            if np.all(ok):
                return None
            k = int(np.argmin(ok))
            if np.max(np.abs(q[k])) > self._limit:
                return Blocked(int(segment[k]), q[k].copy(), float("nan"), self.describe(q[k]))
            seen = self.scene.at(self.scene.poses_along(q[: k + 1])[-1])  # from where the base is there
            why = str(seen.worst(forward_kinematics(self.chain, q[k]).p_base_points))
            return Blocked(int(segment[k]), q[k].copy(), float(values[k]), why)
        if self.scene is None or self.sampled or len(w) == 1:
            q, segment = path_samples(w)
            ok = self.clear(q)
            if np.all(ok):
                return None
            k = int(np.argmin(ok))
            return self._blocked(int(segment[k]), q[k])
        q_a, q_b = _writable(w[:-1]), _writable(w[1:])
        counts = step_counts(q_a, q_b)
        blocked, _, measured = walk_motions(self.model, q_a, q_b, counts, True)
        self.checks += int(measured)
        hit = np.flatnonzero(blocked >= 0)
        if not len(hit):
            return None
        i = int(hit[0])
        k = int(blocked[i])
        if k == counts[i] and i < len(counts) - 1:  # a piece's end is the next piece's start
            i, k = i + 1, 0
        return self._blocked(i, segment_samples(w[i], w[i + 1])[k])

    def _blocked(self, segment: int, q: np.ndarray) -> Blocked:
        c = float(self.clearance(q)[0]) if np.max(np.abs(q)) <= self._limit else float("nan")
        return Blocked(segment, q.copy(), c, self.describe(q))
