"""The ``"schedule"`` timing: clamped cubic splines through the nodes at the mission's own times, the ratios
to the velocity and acceleration limits computed exactly from the spline pieces (> 1: broken)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from hyperik.errors import InvalidInputError
from hyperik.planning.joint_path import joint_path
from hyperik.planning.trajectory import TimedTrajectory, rows_of, sample_times


@dataclass(frozen=True)
class ScheduleCurve:
    """q(t), a CubicSpline t -> q (rad) through the nodes at their times (the path parameter is the time)."""

    path: CubicSpline

    def parameter(self, t_s: np.ndarray) -> np.ndarray:
        return np.asarray(t_s, dtype=float)

    def __call__(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t_s = np.asarray(t_s, dtype=float)
        return self.path(t_s), self.path(t_s, 1), self.path(t_s, 2)


def _cubic_max_abs(spline: CubicSpline) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact per-joint max |q|, |dq|, |ddq| (each (n,)) of a cubic spline: on each piece (h from its start)
    |ddq| peaks at an end, |dq| also where ddq = 0, |q| also where dq = 0 (clipped onto the piece)."""
    c0, c1, c2, c3 = spline.c
    width = np.diff(spline.x)[:, None] * np.ones_like(c0)

    def peak(coeffs: list[np.ndarray], roots: list[np.ndarray]) -> np.ndarray:
        best = np.zeros(c0.shape[1])
        for h in [np.zeros_like(c0), width, *roots]:
            h = np.clip(np.nan_to_num(h, nan=0.0, posinf=0.0, neginf=0.0), 0.0, width)
            value = np.zeros_like(c0)
            for c in coeffs:
                value = value * h + c
            best = np.maximum(best, np.max(np.abs(value), axis=0))
        return best

    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = -c1 / (3.0 * c0)  # ddq = 6 c0 h + 2 c1 = 0
        a, b, c = 3.0 * c0, 2.0 * c1, c2  # dq = a h^2 + b h + c = 0, the numerically stable pair of roots
        disc = b * b - 4.0 * a * c
        root = np.where(disc >= 0, -0.5 * (b + np.copysign(np.sqrt(np.abs(disc)), b)), np.nan)
        q_roots = [root / a, c / root]
    q_peak = peak([c0, c1, c2, c3], q_roots)
    dq_peak = peak([3.0 * c0, 2.0 * c1, c2], [vertex])
    ddq_peak = peak([6.0 * c0, 2.0 * c1], [])
    return q_peak, dq_peak, ddq_peak


def on_schedule(q, vmax, amax, hz, node_times_s) -> TimedTrajectory:
    times = np.array(node_times_s, dtype=float).reshape(-1)
    if times.shape != (q.shape[0],) or not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise InvalidInputError(f"node_times_s: must be {q.shape[0]} finite, strictly increasing times (one "
                                f"per node), got {times!r}")
    spline = joint_path(q, vmax, amax, "schedule", times)[0]
    curve = ScheduleCurve(spline)
    q_abs, dq_abs, ddq_abs = _cubic_max_abs(spline)
    t_s = sample_times(float(times[0]), float(times[-1]), times, hz)
    q_rows, dq_rows, ddq_rows = curve(t_s)
    q_rows[rows_of(t_s, times)] = q  # the nodes' rows exactly (the spline: to rounding)
    return TimedTrajectory(
        "schedule", t_s, q_rows, dq_rows, ddq_rows, times, rows_of(t_s, times), vmax, amax,
        dq_abs / vmax, ddq_abs / amax, q_abs, 0, 1.0, (), curve,
    )  # fmt: skip
