"""The base's pose along a joint path q(u) (piecewise cubic, :class:`PathPieces`), integrated from the
momentum equations: the twist is linear in the rates, so the motion depends on the path alone, not its
timing.  With v, w the twist per unit u: ``dp/du = R v``, ``dQ/du = Q (0, w) / 2`` (Q w x y z), by classical
Runge-Kutta steps of equal length between output points and knots, the quaternion normalized after each.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.dynamics.mass import Bodies
from hyperik.dynamics.momentum import TwistScratch, base_twist_into, twist_scratch
from hyperik.dynamics.poses import attitude_angle_rad, identity_pose, quaternion_matrix_into
from hyperik.errors import SolverError
from hyperik.jit import njit
from hyperik.kinematics.chain import ArmSpec, Chain

HALVING_TOLERANCE = 1e-9  # halving the steps changes no output pose by this much (m; rad of attitude)
BASE_STEPS = 64  # steps over the whole path before any halving
MAX_HALVINGS = 12


class PathPieces(NamedTuple):
    """A piecewise cubic joint path: ``breaks`` (P+1,) the parameter at the piece ends, ``coeffs`` (4, P, n)
    each piece's coefficients, highest power first, in powers of (u - breaks[piece])."""

    breaks: np.ndarray
    coeffs: np.ndarray


class _Scratch(NamedTuple):
    q: np.ndarray
    dq: np.ndarray
    twist: np.ndarray
    rot: np.ndarray
    k: np.ndarray  # (4, 7) the Runge-Kutta stages
    trial: np.ndarray  # (7,)
    worst: np.ndarray  # (2,) the largest attitude angle (rad) and distance from the inertial origin (m) so far
    twist_work: TwistScratch


@njit
def _scratch(dof: int) -> _Scratch:
    return _Scratch(np.zeros(dof), np.zeros(dof), np.zeros(6), np.zeros((3, 3)), np.zeros((4, 7)), np.zeros(7),
                    np.zeros(2), twist_scratch(dof))


@njit
def _path_at(path: PathPieces, u: float, q: np.ndarray, dq: np.ndarray) -> None:
    """q(u) and dq/du (n,) of ``path`` into ``q`` and ``dq`` (the end pieces extended beyond the breaks)."""
    breaks = path.breaks
    piece = min(max(np.searchsorted(breaks, u, side="right") - 1, 0), breaks.shape[0] - 2)
    h = u - breaks[piece]
    c = path.coeffs
    for j in range(q.shape[0]):
        c0, c1, c2, c3 = c[0, piece, j], c[1, piece, j], c[2, piece, j], c[3, piece, j]
        q[j] = ((c0 * h + c1) * h + c2) * h + c3
        dq[j] = (3.0 * c0 * h + 2.0 * c1) * h + c2


@njit
def _rate(pose: np.ndarray, u: float, path: PathPieces, arm: ArmSpec, bodies: Bodies, s: _Scratch,
          out: np.ndarray) -> None:
    """d(pose)/du (7,) at ``pose`` (7,) and path parameter ``u``."""
    _path_at(path, u, s.q, s.dq)
    base_twist_into(s.q, s.dq, arm, bodies, s.twist_work, s.twist)
    quaternion_matrix_into(pose[3:], s.rot)
    v, w = s.twist[:3], s.twist[3:]
    for r in range(3):
        out[r] = s.rot[r, 0] * v[0] + s.rot[r, 1] * v[1] + s.rot[r, 2] * v[2]
    qw, qx, qy, qz = pose[3], pose[4], pose[5], pose[6]
    out[3] = 0.5 * (-qx * w[0] - qy * w[1] - qz * w[2])
    out[4] = 0.5 * (qw * w[0] + qy * w[2] - qz * w[1])
    out[5] = 0.5 * (qw * w[1] + qz * w[0] - qx * w[2])
    out[6] = 0.5 * (qw * w[2] + qx * w[1] - qy * w[0])


@njit
def _advance(pose: np.ndarray, u0: float, u1: float, steps: int, path: PathPieces, arm: ArmSpec, bodies: Bodies,
             s: _Scratch) -> None:
    """Integrate ``pose`` (7,) in place from u0 to u1 in ``steps`` equal Runge-Kutta steps, raising
    ``s.worst`` to the largest attitude angle and distance from the inertial origin at the step ends."""
    k, trial, worst = s.k, s.trial, s.worst
    for step in range(steps):
        ua = u0 + (u1 - u0) * step / steps
        ub = u0 + (u1 - u0) * (step + 1) / steps
        h = ub - ua
        _rate(pose, ua, path, arm, bodies, s, k[0])
        for stage in range(1, 4):
            frac = 1.0 if stage == 3 else 0.5
            for r in range(7):
                trial[r] = pose[r] + frac * h * k[stage - 1, r]
            _rate(trial, ua + frac * h, path, arm, bodies, s, k[stage])
        for r in range(7):
            pose[r] += h / 6.0 * (k[0, r] + 2.0 * k[1, r] + 2.0 * k[2, r] + k[3, r])
        norm = np.sqrt(pose[3] ** 2 + pose[4] ** 2 + pose[5] ** 2 + pose[6] ** 2)
        for r in range(3, 7):
            pose[r] /= norm
        worst[0] = max(worst[0], attitude_angle_rad(pose[3:]))
        worst[1] = max(worst[1], np.sqrt(pose[0] ** 2 + pose[1] ** 2 + pose[2] ** 2))


@njit
def integrate_path(path: PathPieces, events: np.ndarray, steps: np.ndarray, start: np.ndarray, arm: ArmSpec,
                   bodies: Bodies) -> tuple[np.ndarray, np.ndarray]:
    """Poses (E, 7) at the path parameters ``events`` (E,) (not decreasing) from ``start`` (7,) at events[0],
    ``steps`` (E-1,) Runge-Kutta steps between each pair; and ``worst`` (2,) at any step."""
    s = _scratch(path.coeffs.shape[2])
    out = np.zeros((events.shape[0], 7))
    pose = start.copy()
    out[0] = pose
    s.worst[0], s.worst[1] = attitude_angle_rad(pose[3:]), np.sqrt(pose[0] ** 2 + pose[1] ** 2 + pose[2] ** 2)
    for e in range(1, events.shape[0]):
        if events[e] > events[e - 1]:
            _advance(pose, events[e - 1], events[e], steps[e - 1], path, arm, bodies, s)
        out[e] = pose
    return out, s.worst.copy()


def pose_change(a: np.ndarray, b: np.ndarray) -> float:
    """The largest difference between two arrays of poses (K, 7): of position (m) or of attitude, the angle
    (rad) of the rotation between them, ``4 asin(|Q_a - Q_b| / 2)`` with the quaternions' signs matched."""
    position = np.max(np.linalg.norm(a[:, :3] - b[:, :3], axis=1), initial=0.0)
    sign = np.where(np.sum(a[:, 3:] * b[:, 3:], axis=1) < 0, -1.0, 1.0)[:, None]
    gap = np.linalg.norm(a[:, 3:] - sign * b[:, 3:], axis=1)
    return float(max(position, np.max(4.0 * np.arcsin(np.minimum(gap / 2.0, 1.0)), initial=0.0)))


class PathMotion(NamedTuple):
    """The base along a path: its poses (K, 7) at the path parameters asked for, the largest attitude angle
    and distance from the inertial origin at any step, how much the last halving of the steps changed the
    poses (m, rad; NaN where the steps were fixed) and the number of steps."""

    poses: np.ndarray
    max_attitude_rad: float
    max_position_m: float
    halving_change: float
    steps: int


def straight_path(q0: np.ndarray, q1: np.ndarray) -> PathPieces:
    """The straight joint move from ``q0`` to ``q1`` (n,) rad as one piece over u in [0, 1]."""
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    coeffs = np.zeros((4, 1, q0.size))
    coeffs[2, 0], coeffs[3, 0] = q1 - q0, q0
    return PathPieces(np.array([0.0, 1.0]), coeffs)


def path_motion(chain: Chain, bodies: Bodies, path: PathPieces, u: np.ndarray, start: np.ndarray | None = None,
                steps_per_piece: int | None = None) -> PathMotion:
    """The base's poses at the path parameters ``u`` (K,) along ``path``, from the pose ``start`` (7,)
    (default: the inertial origin) at the least of ``u``.  ``steps_per_piece`` None: the steps are halved
    until the poses settle (``HALVING_TOLERANCE``); else that many fixed Runge-Kutta steps a piece of the path
    (the search's cheaper measure)."""
    u = np.asarray(u, dtype=float)
    breaks = np.ascontiguousarray(path.breaks, dtype=float)
    knots = breaks[(breaks > u.min()) & (breaks < u.max())]
    events, where = np.unique(np.concatenate([u, knots]), return_inverse=True)
    where = where[: u.size]
    first = identity_pose() if start is None else np.asarray(start, dtype=float)
    path = PathPieces(breaks, np.ascontiguousarray(path.coeffs, dtype=float))
    if steps_per_piece is not None:
        piece = np.clip(np.searchsorted(breaks, events[:-1], side="right") - 1, 0, breaks.size - 2)
        span = np.maximum(breaks[piece + 1] - breaks[piece], 1e-300)
        steps = np.maximum(np.ceil(steps_per_piece * np.diff(events) / span), 1).astype(np.int64)
        poses, worst = integrate_path(path, events, steps, first, chain.spec, bodies)
        return PathMotion(poses[where], float(worst[0]), float(worst[1]), float("nan"), int(steps.sum()))
    base = np.maximum(1, np.ceil(np.diff(events) / max(events[-1] - events[0], 1e-300) * BASE_STEPS)).astype(np.int64)
    previous = None
    for halving in range(MAX_HALVINGS + 1):
        steps = base * 2**halving
        poses, worst = integrate_path(path, events, steps, first, chain.spec, bodies)
        if previous is not None:
            change = pose_change(previous, poses)
            if change < HALVING_TOLERANCE:
                return PathMotion(poses[where], float(worst[0]), float(worst[1]), change, int(steps.sum()))
        previous = poses
    raise SolverError(f"the base's pose did not settle to {HALVING_TOLERANCE:g} after {MAX_HALVINGS} "
                      f"halvings of the step (last change {change:.3g})")
