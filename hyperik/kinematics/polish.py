"""The joint-space polish, compiled: where no backbone setting keeps the joints inside their limits, damped
least squares (Levenberg-Marquardt) from the nearest modal answer on the tip position (3) and tool direction
(2), a joint at its limit that a step would push further out held there.  The answer is no longer modal
(``parameters.method`` says so)."""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.attempt import DIRECTION_TOL_RAD, POSITION_TOL_M
from hyperik.kinematics.chain import ArmSpec, chain_frames, tip_errors
from hyperik.kinematics.jacobian import tool_jacobian_into
from hyperik.kinematics.linalg import cross, solve_into

MAX_ITERATIONS = 60
STOP_M = 1e-13  # the polish stops when the tip is this close (m), and the direction this close (rad)
MAX_STEP_RAD = 0.3  # the largest joint step of one iteration
DAMPING_START = 1e-3
DAMPING_MIN = 1e-12
DAMPING_MAX = 1e4


@njit
def _residual(q: np.ndarray, arm: ArmSpec, p_tip: np.ndarray, k_tip: np.ndarray, scale: float) -> tuple:
    """(frames (n+1, 4, 4), the task error (5,): the tip's miss over ``scale`` and the direction's across
    itself, its squared norm, the basis (2, 3) across the direction)."""
    frames = chain_frames(q.reshape(1, -1), arm.alpha, arm.a)[0]
    tip = frames[-1]
    k = tip[:3, 0]
    helper = np.array([1.0, 0.0, 0.0]) if abs(k[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.empty((2, 3))
    u[0] = cross(helper, k)
    u[0] /= np.sqrt(np.sum(u[0] * u[0]))
    u[1] = cross(k, u[0])
    turn = cross(k, k_tip)  # the rotation that takes k onto the target direction (sin of the angle)
    e = np.empty(5)
    for r in range(3):
        e[r] = (p_tip[r] - tip[r, 3]) / scale
    e[3] = u[0, 0] * turn[0] + u[0, 1] * turn[1] + u[0, 2] * turn[2]
    e[4] = u[1, 0] * turn[0] + u[1, 1] * turn[1] + u[1, 2] * turn[2]
    return frames, e, np.sum(e * e), u


@njit
def _jacobian(frames: np.ndarray, u: np.ndarray, scale: float, free: np.ndarray) -> np.ndarray:
    """(5, n): the task's rates per joint rate, the joints not ``free`` zero columns."""
    n = frames.shape[0] - 1
    tool = np.empty((6, n))
    tool_jacobian_into(frames, tool)
    J = np.zeros((5, n))
    for i in range(n):
        if not free[i]:
            continue
        J[0, i] = tool[0, i] / scale
        J[1, i] = tool[1, i] / scale
        J[2, i] = tool[2, i] / scale
        J[3, i] = u[0, 0] * tool[3, i] + u[0, 1] * tool[4, i] + u[0, 2] * tool[5, i]
        J[4, i] = u[1, 0] * tool[3, i] + u[1, 1] * tool[4, i] + u[1, 2] * tool[5, i]
    return J


@njit
def pose_rows(q: np.ndarray, arm: ArmSpec, p_tip: np.ndarray, k_tip: np.ndarray) -> np.ndarray:
    """(5, n): the task Jacobian at ``q`` (n,) unscaled, tip velocity (m/rad) and the direction's turn across
    itself (rad/rad): a step that holds the pose to first order (the target only fixes the basis)."""
    frames, _, _, u = _residual(q, arm, p_tip, k_tip, 1.0)
    return _jacobian(frames, u, 1.0, np.ones(q.shape[0], dtype=np.bool_))


@njit
def _step(J: np.ndarray, e: np.ndarray, damping: float) -> np.ndarray:
    """The step ``J^T (J J^T + damping I)^-1 e`` (n,), at most ``MAX_STEP_RAD`` a joint."""
    n = J.shape[1]
    A = np.zeros((5, 5))
    for r in range(5):
        for c in range(r, 5):
            acc = 0.0
            for i in range(n):
                acc += J[r, i] * J[c, i]
            A[r, c] = A[c, r] = acc
        A[r, r] += damping
    y = e.copy()
    solve_into(A, y)
    dq = np.zeros(n)
    for i in range(n):
        for r in range(5):
            dq[i] += J[r, i] * y[r]
    largest = np.max(np.abs(dq))
    if largest > MAX_STEP_RAD:
        dq *= MAX_STEP_RAD / largest
    return dq


@njit(inline="always")  # (its one caller is targets_pass: compiled once, inside first_pass)
def polish(q0: np.ndarray, arm: ArmSpec, p_tip: np.ndarray, k_tip: np.ndarray) -> tuple[bool, np.ndarray, np.ndarray]:
    """Joints within the limits from ``q0`` (n,) rad towards ``p_tip``, unit ``k_tip`` (3,): (whether within
    the IK tolerances, the joints, their check (3,) as an attempt's)."""
    n = q0.shape[0]
    lim = arm.limit_rad
    scale = arm.link_length_m * (n // 2)  # the arm's length: the tip's miss counts in arm lengths
    q = np.minimum(np.maximum(q0, -lim), lim)
    frames, e, cost, u = _residual(q, arm, p_tip, k_tip, scale)
    damping = DAMPING_START
    free = np.ones(n, dtype=np.bool_)
    for _ in range(MAX_ITERATIONS):
        if np.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2) * scale < STOP_M and np.sqrt(e[3] ** 2 + e[4] ** 2) < STOP_M:
            break
        free[:] = True
        dq = _step(_jacobian(frames, u, scale, free), e, damping)
        held = False
        for i in range(n):
            if abs(q[i]) >= lim and q[i] * dq[i] > 0:
                free[i] = False
                held = True
        if held:
            dq = _step(_jacobian(frames, u, scale, free), e, damping)
        q_try = np.minimum(np.maximum(q + dq, -lim), lim)
        frames_try, e_try, cost_try, u_try = _residual(q_try, arm, p_tip, k_tip, scale)
        if cost_try < cost:
            q, frames, e, cost, u = q_try, frames_try, e_try, cost_try, u_try
            damping = max(damping / 4.0, DAMPING_MIN)
        else:
            damping *= 8.0
            if damping > DAMPING_MAX:
                break
    pos, ang = tip_errors(q.reshape(1, -1), arm.alpha, arm.a, p_tip.reshape(1, 3), k_tip.reshape(1, 3))
    worst = np.max(np.abs(q))
    ok = pos[0] <= POSITION_TOL_M and ang[0] <= DIRECTION_TOL_RAD and worst <= lim
    return ok, q, np.array([pos[0], ang[0], worst])
