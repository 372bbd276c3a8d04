"""The geometric joint path through a mission's waypoints before it is timed: merged waypoints, the path
parameter, the natural cubic spline q(s)."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from hyperik.clearance.environment import positive_number
from hyperik.errors import InvalidInputError
from hyperik.planning.trajectory import MODES

MERGE_TOLERANCE_RAD = 1e-6  # waypoints this close (max over joints) to the previous kept one merge into it


def checked_inputs(q_nodes_rad, vmax, amax, sample_hz) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    q = np.array(q_nodes_rad, dtype=float)
    if q.ndim != 2 or q.shape[0] < 2 or q.shape[1] < 1:
        raise InvalidInputError(f"q_nodes_rad: must have shape (W, n) with W >= 2 and n >= 1, got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise InvalidInputError("q_nodes_rad: must be finite")
    n = q.shape[1]
    limits = []
    for name, value in (("max_velocity_rad_s", vmax), ("max_acceleration_rad_s2", amax)):
        a = np.asarray(value, dtype=float)
        if a.ndim > 1 or (a.ndim == 1 and a.shape != (n,)):
            raise InvalidInputError(f"{name}: must be a scalar or have shape ({n},), got {a.shape}")
        a = np.broadcast_to(a, (n,)).copy()
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise InvalidInputError(f"{name}: every limit must be positive and finite")
        limits.append(a)
    return q, limits[0], limits[1], positive_number("sample_hz", sample_hz)


def merge_close(q: np.ndarray, tol_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of kept waypoints (J,) and, for each of the W waypoints, the index among the kept (W,)."""
    kept = [0]
    owner = np.zeros(q.shape[0], dtype=int)
    for i in range(1, q.shape[0]):
        if np.max(np.abs(q[i] - q[kept[-1]])) > tol_rad:
            kept.append(i)
        owner[i] = len(kept) - 1
    return np.array(kept), owner


def natural_path(q_knots: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> tuple[CubicSpline, np.ndarray, float]:
    """The natural cubic spline q(s) through the kept waypoints (J, n); the path parameter s (J,) in [0, 1] at
    them, the velocity-scaled chord length; and a rough duration (s), each segment's full-speed or bang-bang
    time: toppra's time unit, which keeps its path velocity and acceleration near 1."""
    step = np.abs(np.diff(q_knots, axis=0))
    with np.errstate(over="ignore"):
        chords = np.linalg.norm(step / vmax, axis=1)
        bang_bang = 2.0 * np.sqrt(np.max(step / amax, axis=1))
        estimate_s = float(np.sum(np.maximum(np.max(step / vmax, axis=1), bang_bang)))
        s_knots = np.append(0.0, np.cumsum(chords)) / np.sum(chords)
    if not (np.all(np.isfinite(s_knots)) and np.all(np.diff(s_knots) > 0) and 0 < estimate_s < np.inf):
        raise InvalidInputError("max_velocity_rad_s, max_acceleration_rad_s2: too small for the size of the "
                                "path (its duration overflows)")
    s_knots[-1] = 1.0
    return CubicSpline(s_knots, q_knots, bc_type="natural"), s_knots, estimate_s


def joint_path(q_nodes_rad: np.ndarray, max_velocity_rad_s: float | np.ndarray,
               max_acceleration_rad_s2: float | np.ndarray, mode: str = "toppra",
               node_times_s: np.ndarray | None = None) -> tuple[CubicSpline | None, np.ndarray]:
    """The path :func:`hyperik.planning.timing.time_parameterize` times: the cubic spline q(u) (rad) and u
    (W,) at each node (s, or the node time in ``"schedule"`` mode; None and zeros where all nodes merge)."""
    q, vmax, amax, _ = checked_inputs(q_nodes_rad, max_velocity_rad_s, max_acceleration_rad_s2, 1.0)
    if mode == "schedule":
        times = np.array(node_times_s, dtype=float).reshape(-1)
        return CubicSpline(times, q, bc_type="clamped"), times
    if mode != "toppra":
        raise InvalidInputError(f"mode: must be one of {MODES}, got {mode!r}")
    kept, owner = merge_close(q, MERGE_TOLERANCE_RAD)
    if len(kept) == 1:
        return None, np.zeros(q.shape[0])
    path, s_knots, _ = natural_path(q[kept], vmax, amax)
    return path, s_knots[owner]
