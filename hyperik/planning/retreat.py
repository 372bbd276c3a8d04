"""The guided retreat: a clear joint path from a configuration deep inside the structure to one with every
link outside its bounding box (its reverse is the approach).

Each step is resolved-rate motion with the redundancy spent on clearance, a small QP in the joint step ``dq``:
the tip's task in least squares, every clearance term near the margin held by its linearisation
``c + g dq >= margin + standoff`` (at most ``PUSH_M`` gained), the joints within their limits and
``JOINT_STEP_RAD``; a step is kept where the straight segment to it is clear, else halved.  The tip is led
(1) back along the arm's own axis until it is outside the box, (2) straight away from the box's centre until
every link is, (3) with ``q_outside``, every point of the arm towards its place there until the straight
segment to it is clear.  Deterministic: no random numbers, a fixed order of operations.

In a scene that follows a drifting base (:class:`hyperik.planning.floating_scene.FollowedScene`) each step is
seen from where the base then is, its pose integrated along the walk, and the guides and the box stay in the
base frame where the walk began (:class:`_Way`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.gradients import ClearanceTerms, clearance_terms
from hyperik.clearance.primitives import segment_box_distances
from hyperik.errors import InvalidInputError, SolverError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.planning.motion_check import MotionChecker, path_length_rad, segment_samples
from hyperik.planning.path_geometry import angle_between

DIRECTION_TOL_RAD = 1e-6  # a given tool direction must agree with the one of q_goal to this
STEP_M = 0.005  # the tip's advance per step
JOINT_STEP_RAD = np.radians(1.0)  # the largest change of a joint in one step
STANDOFF_M = 0.01  # the clearance a step seeks above the margin
REACH_M = 0.03  # terms within the margin plus this enter a step
PUSH_M = 0.003  # the most a term is asked to gain in one step
DAMPING_M_PER_RAD = 0.005  # the tip error one radian of joint motion weighs as
TRACK_TOL_M = 0.002  # the tip's progress waits while it is farther than this from its target
MAX_STEPS = 4000  # steps of one phase at most
STALL_STEPS = 100  # a phase stops after this many steps without progress
HALVINGS = 6  # how often a blocked step is halved before the phase stalls
LINE_EVERY = 10  # steps between checks of the segment to q_outside
GATHER_M = 0.05  # the most a point is asked to move towards its place at q_outside in one step

# A step's least-squares task at a scale of the full step: rows J (r, n) and the wanted change e (r,) m.
TaskOf = Callable[[ClearanceTerms, float], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Retreat:
    """A retreat: waypoints ``q_rad`` (K, n) from ``q_goal``; how it ends (``"outside"`` the box by the
    margin, or ``"line"``: at ``q_outside``); its least dense clearance (m) and length (rad)."""

    q_rad: np.ndarray
    ends: str
    clearance_m: float
    length_rad: float


def box_clearances_m(box_m: np.ndarray, points: np.ndarray, radius_m: float) -> np.ndarray:
    """(M,) signed distances (m) of the capsule links of ``points`` (M+1, 3) from the box ``box_m`` (2, 3)."""
    centre, half = box_m.mean(axis=0), (box_m[1] - box_m[0]) / 2.0
    halves = np.ascontiguousarray(np.broadcast_to(half, (len(points) - 1, 3)))
    return segment_box_distances(points[:-1] - centre, points[1:] - centre, halves) - radius_m


def point_box_distance_m(box_m: np.ndarray, point: np.ndarray) -> float:
    """Signed distance (m) of ``point`` (3,) from the box ``box_m`` (2, 3), negative inside."""
    centre, half = box_m.mean(axis=0), (box_m[1] - box_m[0]) / 2.0
    d = np.abs(point - centre) - half
    return float(np.linalg.norm(np.maximum(d, 0.0)) + min(d.max(), 0.0))


def least_squares_with_inequalities(A: np.ndarray, b: np.ndarray, C: np.ndarray, d: np.ndarray
                                    ) -> np.ndarray | None:
    """The x (n,) minimising ``|A x - b|`` subject to ``C x >= d``, ``A`` (r, n) of full column rank; None
    where infeasible.  A least-distance problem in ``y = R x - c`` (``A = Q R``) solved by non-negative least
    squares (Lawson and Hanson, Solving Least Squares Problems, ch. 23)."""
    return _Reduced(A, b, C).solve(d)


class _Reduced:
    """:func:`least_squares_with_inequalities` factored once for any number of right-hand sides ``d``."""

    def __init__(self, A: np.ndarray, b: np.ndarray, C: np.ndarray) -> None:
        Q, self.R = np.linalg.qr(A)
        self.c = Q.T @ b
        self.E = np.linalg.solve(self.R.T, C.T).T  # C R^-1
        self.Ec = self.E @ self.c
        self.unit = np.zeros(A.shape[1] + 1)
        self.unit[-1] = 1.0

    def solve(self, d: np.ndarray) -> np.ndarray | None:
        f = d - self.Ec
        M = np.vstack([self.E.T, f[None]])
        u, _ = nnls(M, self.unit, maxiter=50 * len(f))
        residual = M @ u - self.unit
        if abs(residual[-1]) < 1e-12:
            return None
        y = -residual[:-1] / residual[-1]
        return np.linalg.solve(self.R, y + self.c)


def _solve_step(checker: MotionChecker, q: np.ndarray, lin: ClearanceTerms, J: np.ndarray, e: np.ndarray,
                joint_step_rad: float) -> np.ndarray | None:
    """The joint step (n,) rad (see the module) towards ``J dq = e``, within ``joint_step_rad``; None where
    infeasible."""
    n = q.shape[0]
    eye = np.eye(n)
    A = np.vstack([J, DAMPING_M_PER_RAD * eye])
    b = np.concatenate([e, np.zeros(n)])
    margin_m, terms = checker.margin_m, lin.values_m
    near = terms < margin_m + REACH_M
    limit = checker.chain.joint_limit_rad
    low, high = np.maximum(-joint_step_rad, -limit - q), np.minimum(joint_step_rad, limit - q)
    problem = _Reduced(A, b, np.vstack([lin.gradient_m_per_rad[near], eye, -eye]))
    short = margin_m + STANDOFF_M - terms[near]  # how far each near term is below its aim
    # the terms gain up to PUSH_M; where they cannot, they keep what they have; else they keep above the margin
    for need in (np.minimum(short, PUSH_M), np.minimum(short, 0.0), (margin_m - terms[near]) / 2.0):
        dq = problem.solve(np.concatenate([need, low, -high]))
        if dq is not None:
            return dq
    return None


class _Way:
    """The checks of a walk from ``q_start`` (n,) in ``scene``: one checker; where the scene follows a drifting
    base (:class:`hyperik.planning.floating_scene.FollowedScene`), one from the base's pose at each
    configuration reached, integrated step by step from ``q_start``."""

    def __init__(self, chain: Chain, scene, margin_m: float, q_start: np.ndarray) -> None:
        self.chain = chain
        self.checker = MotionChecker(chain, scene, margin_m)
        self._poses = {q_start.tobytes(): scene.pose} if self.checker.follows else None

    def at(self, q: np.ndarray) -> MotionChecker:
        """The checker of the steps from ``q`` (a configuration reached)."""
        if self._poses is None:
            return self.checker
        return self.checker.seen_at(self.checker.scene.at(self._poses[q.tobytes()]))

    def reached(self, q: np.ndarray, q_next: np.ndarray) -> None:
        """Record the step ``q`` -> ``q_next`` (n,) taken."""
        if self._poses is not None:
            self._poses[q_next.tobytes()] = self.checker.scene.after(self._poses[q.tobytes()], q, q_next)

    def to_start(self, q: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Points (..., 3) of the base frame at ``q`` (reached) in the base frame at ``q_start``."""
        return points if self._poses is None else self.checker.scene.to_start(self._poses[q.tobytes()], points)

    def from_start(self, q: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Points (..., 3) of the base frame at ``q_start`` in the base frame at ``q`` (reached)."""
        return points if self._poses is None else self.checker.scene.from_start(self._poses[q.tobytes()], points)

    def line_clear(self, q: np.ndarray, q_end: np.ndarray) -> bool:
        """Whether the straight motion from ``q`` (reached) to ``q_end`` is clear on its dense samples."""
        if self._poses is None:
            return bool(self.checker.motions_clear(q, q_end)[0])
        samples = segment_samples(q, q_end)
        values = self.checker.scene.clearances_along(samples, self._poses[q.tobytes()])
        return bool(np.max(np.abs(q_end)) <= self.chain.joint_limit_rad and np.all(values >= self.checker.margin_m))


def _advance(way: _Way, q: np.ndarray, task_of: TaskOf) -> tuple[np.ndarray, float] | None:
    """The next configuration (n,) from ``q`` towards ``task_of(lin, scale)`` and the scale, halved while the
    segment to it is blocked; None when every halving is."""
    checker = way.at(q)
    lin = clearance_terms(checker.scene, checker.chain, q, checker.margin_m + REACH_M)
    limit = checker.chain.joint_limit_rad
    scale = 1.0
    for _ in range(HALVINGS + 1):
        dq = _solve_step(checker, q, lin, *task_of(lin, scale), scale * JOINT_STEP_RAD)
        if dq is None:
            return None
        q_next = np.clip(q + dq, -limit, limit)
        if checker.motions_clear(q, q_next)[0]:
            way.reached(q, q_next)
            return q_next, scale
        scale /= 2.0
    return None


def _polyline(vertices: np.ndarray) -> Callable[[float], np.ndarray]:
    """The point (3,) at arc length s (m) along the polyline through ``vertices`` (V, 3) m, consecutive ones
    distinct (clamped to its ends)."""
    arc_m = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(vertices, axis=0), axis=1))])

    def point(s_m: float) -> np.ndarray:
        s_m = min(max(s_m, 0.0), arc_m[-1])
        i = min(int(np.searchsorted(arc_m, s_m, side="right")) - 1, len(arc_m) - 2)
        t = (s_m - arc_m[i]) / (arc_m[i + 1] - arc_m[i])
        return vertices[i] + t * (vertices[i + 1] - vertices[i])

    return point


def _lead(way: _Way, q: np.ndarray, guide: Callable[[float], np.ndarray],
          done: Callable[[np.ndarray], bool]) -> tuple[list[np.ndarray], bool]:
    """Lead the tip along ``guide(s)`` (s in m, advanced by ``STEP_M`` while the tip keeps up) from ``q`` (n,)
    until ``done``, at most ``MAX_STEPS`` steps: the configurations after ``q`` and whether done."""
    path: list[np.ndarray] = []
    along = 0.0  # the guide's parameter the tip has reached
    moved = 0  # the step at which it last moved on
    for k in range(MAX_STEPS):
        if done(q):
            return path, True
        if k - moved > STALL_STEPS:
            return path, False

        def task_of(lin: ClearanceTerms, scale: float, along: float = along, q: np.ndarray = q
                    ) -> tuple[np.ndarray, np.ndarray]:
            return lin.points_jac[-1], way.from_start(q, guide(along + scale * STEP_M)) - lin.points[-1]

        stepped = _advance(way, q, task_of)
        if stepped is None:
            return path, False
        q, scale = stepped
        path.append(q)
        tip = way.to_start(q, forward_kinematics(way.chain, q).p_base_tip)
        if np.linalg.norm(tip - guide(along + scale * STEP_M)) <= TRACK_TOL_M:
            along += scale * STEP_M
            moved = k
    return path, done(q)


def _gather(way: _Way, q: np.ndarray, q_outside: np.ndarray) -> tuple[list[np.ndarray], bool]:
    """Every point of the arm from ``q`` (n,) straight towards its place at ``q_outside`` (n,) (phase 3): the
    configurations reached after ``q`` and whether the segment to ``q_outside`` is clear."""
    n = q.shape[0]
    points_out = forward_kinematics(way.chain, q_outside).p_base_points
    path: list[np.ndarray] = []

    def task_of(lin: ClearanceTerms, scale: float) -> tuple[np.ndarray, np.ndarray]:
        e = points_out - lin.points
        e *= scale * min(1.0, GATHER_M / max(np.max(np.linalg.norm(e, axis=1)), 1e-300))
        return lin.points_jac.reshape(-1, n), e.ravel()

    best_m, moved = np.inf, 0  # the farthest point's distance from its place, and when it last shrank
    for k in range(MAX_STEPS):
        if k % LINE_EVERY == 0 and way.line_clear(q, q_outside):
            return path, True
        far_m = np.max(np.linalg.norm(forward_kinematics(way.chain, q).p_base_points - points_out, axis=1))
        if far_m < best_m - TRACK_TOL_M:
            best_m, moved = far_m, k
        elif k - moved > STALL_STEPS:
            break
        stepped = _advance(way, q, task_of)
        if stepped is None:
            break
        q = stepped[0]
        path.append(q)
    return path, way.line_clear(q, q_outside)


def _checked_goal(chain: Chain, scene: CollisionScene, q_goal: np.ndarray, k_goal: np.ndarray | None,
                  margin_m: float) -> np.ndarray:
    """``q_goal`` (n,) checked: inside the limits, clear, its tool along ``k_goal`` where given."""
    q = chain.check_joints(q_goal)
    if q.ndim != 1:
        raise InvalidInputError(f"q_goal: expected one joint vector of {chain.dof}, got shape {q.shape}")
    if np.max(np.abs(q)) > chain.joint_limit_rad + 1e-12:
        raise InvalidInputError("q_goal: a joint lies beyond the joint limit")
    pose = forward_kinematics(chain, q)
    if k_goal is not None:
        k = np.asarray(k_goal, dtype=float)
        if k.shape != (3,) or not np.all(np.isfinite(k)) or np.linalg.norm(k) == 0:
            raise InvalidInputError(f"k_goal: expected a non-zero direction (3,), got {k_goal!r}")
        turn = angle_between(pose.k_base_tip, k)
        if turn > DIRECTION_TOL_RAD:
            raise InvalidInputError(f"k_goal: {np.degrees(turn):.3g} deg from the tool direction of q_goal")
    clearance = scene.clearance(pose.p_base_points)
    if clearance < margin_m:
        raise InvalidInputError(f"q_goal: clearance {clearance * 1e3:.2f} mm, below the margin")
    return q


def retreat_path(chain: Chain, scene: CollisionScene, q_goal: np.ndarray, margin_m: float,
                 k_goal: np.ndarray | None = None, q_outside: np.ndarray | None = None) -> Retreat:
    """A clear joint path from ``q_goal`` (n,) rad out of the structure of ``scene`` (see the module).

    ``k_goal`` (3,), where given, must be the tool direction of ``q_goal``.  With ``q_outside`` (n,) the path
    ends there where it can (``ends == "line"``), else outside the box.  Raises :class:`InvalidInputError` for
    a bad input and :class:`SolverError` where the retreat stalls."""
    q = _checked_goal(chain, scene, q_goal, k_goal, margin_m)
    box = scene.bounds_m
    if box is None:
        return _finish(chain, scene, [q], "outside")
    way = _Way(chain, scene, float(margin_m), q)
    radius = scene.link_radius_m

    def outside(x: np.ndarray) -> bool:  # (the box, the guides and the points in the base frame at q_goal)
        points = way.to_start(x, forward_kinematics(chain, x).p_base_points)
        return bool(np.all(box_clearances_m(box, points, radius) >= margin_m))

    path = [q]
    if outside(q):
        return _finish(chain, scene, path, "outside")
    if q_outside is not None and way.line_clear(q, q_outside):
        return _finish(chain, scene, path + [chain.check_joints(q_outside)], "line")
    # 1. retrace the arm's axis from the tip
    trail = _polyline(forward_kinematics(chain, q).p_base_points[::-1])

    def tip_out(x: np.ndarray) -> bool:
        return point_box_distance_m(box, way.to_start(x, forward_kinematics(chain, x).p_base_tip)) > radius + margin_m

    path += _lead(way, q, trail, lambda x: tip_out(x) or outside(x))[0]
    if not tip_out(path[-1]) and not outside(path[-1]):
        raise SolverError(f"retreat: the tip stalled inside the structure after {len(path) - 1} steps")
    # 2. pull the tip away from the box's centre
    exit_m = way.to_start(path[-1], forward_kinematics(chain, path[-1]).p_base_tip)
    away = (exit_m - box.mean(axis=0)) / np.linalg.norm(exit_m - box.mean(axis=0))
    pulled, out = _lead(way, path[-1], lambda s: exit_m + s * away, outside)
    if q_outside is None:
        if not out:
            raise SolverError(f"retreat: a link stalled inside the structure after {len(path + pulled) - 1} "
                              "steps")
        return _finish(chain, scene, path + pulled, "outside")
    # 3. every point towards its place at q_outside: from where the pull ended, else from the tip's exit
    q_out = chain.check_joints(q_outside)
    for start in [path + pulled, path] if pulled else [path]:
        gathered, clear = _gather(way, start[-1], q_out)
        if clear:
            return _finish(chain, scene, start + gathered + [q_out], "line")
    if not out:
        raise SolverError("retreat: a link stalled inside the structure, and no way on to q_outside was "
                          "found")
    return _finish(chain, scene, path + pulled, "outside")


def _finish(chain: Chain, scene: CollisionScene, path: list[np.ndarray], ends: str) -> Retreat:
    q = np.array(path)
    return Retreat(q, ends, MotionChecker(chain, scene, 0.0).least_clearance_m(q), path_length_rad(q))
