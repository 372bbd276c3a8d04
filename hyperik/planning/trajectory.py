"""A timed joint trajectory (:class:`TimedTrajectory`): rows at ``sample_hz`` plus one row exactly at each
node's time, and the curve they were sampled from; :func:`join` puts trajectories one after another.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from hyperik.errors import InvalidInputError

MODES = ("toppra", "schedule")
MAX_ROWS = 10_000_000  # sample rows a trajectory may have
_SAMPLE_DEDUP_FRACTION = 1e-6  # a sample this close (in periods) to a node time gives way to the node row


@dataclass(frozen=True)
class RestCurve:
    """The arm at rest at ``q_rad`` (n,): the path of waypoints that all merged into one."""

    q_rad: np.ndarray

    def __call__(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = np.asarray(t_s, dtype=float).shape[0]
        zeros = np.zeros((k, self.q_rad.shape[0]))
        return np.broadcast_to(self.q_rad, (k, self.q_rad.shape[0])).copy(), zeros, zeros.copy()


def _frozen_array(name: str, value: Any, shape: tuple[int, ...], dtype: type = float) -> np.ndarray:
    a = np.array(value, dtype=dtype)
    if a.shape != shape:
        raise InvalidInputError(f"{name}: must have shape {shape}, got {a.shape}")
    if dtype is float and not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name}: must be finite")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class TimedTrajectory:
    """A timed joint trajectory: ``t_s`` (K,) increasing times (s), ``q_rad``, ``dq_rad_s``, ``ddq_rad_s2``
    (K, n); ``node_rows`` (W,) the row at each node's time (merged nodes share one); ``velocity_ratio``,
    ``acceleration_ratio`` (n,) each joint's largest |dq| / v_max and |ddq| / a_max on the dense check and
    ``max_abs_q_rad`` its largest |q|; ``gridpoints`` toppra's (0: ``"schedule"``); ``time_scale`` (>= 1) the
    slow-down after the grid refinement; ``curve`` the continuous trajectory (:func:`evaluate`)."""

    mode: str
    t_s: np.ndarray
    q_rad: np.ndarray
    dq_rad_s: np.ndarray
    ddq_rad_s2: np.ndarray
    node_times_s: np.ndarray
    node_rows: np.ndarray
    max_velocity_rad_s: np.ndarray
    max_acceleration_rad_s2: np.ndarray
    velocity_ratio: np.ndarray
    acceleration_ratio: np.ndarray
    max_abs_q_rad: np.ndarray
    gridpoints: int = 0
    time_scale: float = 1.0
    merged_nodes: tuple[int, ...] = ()
    curve: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InvalidInputError(f"mode: must be one of {MODES}, got {self.mode!r}")
        t = np.array(self.t_s, dtype=float).reshape(-1)
        if t.size < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise InvalidInputError("t_s: must be a non-empty, finite, strictly increasing 1-D array")
        k = t.size
        q = np.array(self.q_rad, dtype=float)
        if q.ndim != 2 or q.shape[0] != k or q.shape[1] < 1:
            raise InvalidInputError(f"q_rad: must have shape ({k}, n), got {q.shape}")
        n = q.shape[1]
        w = np.asarray(self.node_times_s).reshape(-1).size
        per_joint = ("max_velocity_rad_s", "max_acceleration_rad_s2", "velocity_ratio", "acceleration_ratio",
                     "max_abs_q_rad")
        arrays = {
            "t_s": (t, (k,), float),
            "q_rad": (q, (k, n), float),
            "dq_rad_s": (self.dq_rad_s, (k, n), float),
            "ddq_rad_s2": (self.ddq_rad_s2, (k, n), float),
            "node_times_s": (self.node_times_s, (w,), float),
            "node_rows": (self.node_rows, (w,), np.int64),
        } | {name: (getattr(self, name), (n,), float) for name in per_joint}
        for name, (value, shape, dtype) in arrays.items():
            object.__setattr__(self, name, _frozen_array(name, value, shape, dtype))
        if w < 1 or np.any(self.node_rows < 0) or np.any(self.node_rows >= k):
            raise InvalidInputError(f"node_rows: must be {w} row indices in [0, {k})")
        if not np.array_equal(self.t_s[self.node_rows], self.node_times_s):
            raise InvalidInputError("node_rows: the rows' times must equal node_times_s")
        if not (np.isfinite(self.time_scale) and self.time_scale >= 1.0):
            raise InvalidInputError(f"time_scale: must be >= 1, got {self.time_scale!r}")
        object.__setattr__(self, "merged_nodes", tuple(int(i) for i in self.merged_nodes))

    @property
    def dof(self) -> int:
        return int(self.q_rad.shape[1])

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def max_velocity_ratio(self) -> float:
        """Largest |dq| / v_max (> 1: the limit is broken by that factor)."""
        return float(np.max(self.velocity_ratio))

    @property
    def max_acceleration_ratio(self) -> float:
        """Largest |ddq| / a_max (> 1: the limit is broken by that factor)."""
        return float(np.max(self.acceleration_ratio))


def evaluate(traj: TimedTrajectory, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joints (K, n) rad, rad/s, rad/s^2 at ``t_s`` (K,) s; at rest at the ends' poses outside the span."""
    t = np.asarray(t_s, dtype=float).reshape(-1)
    if not np.all(np.isfinite(t)):
        raise InvalidInputError("t_s: must be finite")
    if traj.curve is None:
        raise InvalidInputError("traj: has no curve to evaluate (it was not built by hyperik.planning.timing)")
    t0, t1 = traj.t_s[0], traj.t_s[-1]
    q, dq, ddq = traj.curve(np.clip(t, t0, t1))
    outside = (t < t0) | (t > t1)
    if np.any(outside):
        q[t < t0] = traj.q_rad[0]
        q[t > t1] = traj.q_rad[-1]
        dq[outside] = 0.0
        ddq[outside] = 0.0
    return q, dq, ddq


def path_of(traj: TimedTrajectory, t_s: np.ndarray | None = None) -> tuple[CubicSpline | None, np.ndarray]:
    """The geometric joint path behind ``traj``, a cubic spline q(u) (rad) (None for an arm at rest), and u at
    times ``t_s`` (default: its rows; clipped): u = s in ``"toppra"`` mode, t in ``"schedule"`` mode."""
    t = traj.t_s if t_s is None else np.asarray(t_s, dtype=float).reshape(-1)
    spline, u, _ = _part(traj.curve, traj.t_s[0], traj.t_s[-1], t, np.arange(t.size))
    return spline, u[1:-1]


def path_parts(traj: TimedTrajectory, t_s: np.ndarray | None = None) -> list[tuple[CubicSpline | None, np.ndarray,
                                                                                  np.ndarray]]:
    """:func:`path_of` part by part of a joined trajectory: each part's spline, u (U,) at its start, at the
    times of ``t_s`` (default: the rows) in it and at its end, and those times' indices (U - 2,).  A time on
    the boundary of two parts counts to the later one."""
    t = traj.t_s if t_s is None else np.asarray(t_s, dtype=float).reshape(-1)
    curve = traj.curve
    if not isinstance(curve, _JoinedCurve):
        return [_part(curve, traj.t_s[0], traj.t_s[-1], t, np.arange(t.size))]
    ends = np.append(curve.starts_s[1:], traj.t_s[-1])
    part = np.clip(np.searchsorted(curve.starts_s, t, side="right") - 1, 0, len(curve.curves) - 1)
    return [_part(c, curve.starts_s[p] - shift, ends[p] - shift, t - shift, np.flatnonzero(part == p))
            for p, (c, shift) in enumerate(zip(curve.curves, curve.shifts_s, strict=True))]


def _part(curve, start_s: float, end_s: float, t_s: np.ndarray, which: np.ndarray):
    if curve is None:
        raise InvalidInputError("traj: has no curve (it was not built by hyperik.planning.timing)")
    times = np.clip(np.concatenate([[start_s], t_s[which], [end_s]]), start_s, end_s)
    if isinstance(curve, RestCurve):
        return None, np.zeros(times.size), which
    return curve.path, curve.parameter(times), which


def joint_limit_excess_rad(traj: TimedTrajectory, q_limit_rad: float | np.ndarray) -> np.ndarray:
    """(n,) by how much (rad, >= 0) each joint's dense path exceeds |q| <= ``q_limit_rad``."""
    limit = np.broadcast_to(np.asarray(q_limit_rad, dtype=float), (traj.dof,))
    if not np.all(np.isfinite(limit)) or np.any(limit < 0):
        raise InvalidInputError("q_limit_rad: must be finite and >= 0")
    return np.maximum(traj.max_abs_q_rad - limit, 0.0)


def sample_times(t_start_s: float, t_end_s: float, node_times_s: np.ndarray, hz: float) -> np.ndarray:
    """(K,) times every 1 / hz from ``t_start_s`` up to ``t_end_s``, plus the node times (which win ties)."""
    count = int(np.floor((t_end_s - t_start_s) * hz + 1e-9)) + 1
    if not 0 < count <= MAX_ROWS:
        raise InvalidInputError(f"sample_hz: {hz:g} Hz over the {t_end_s - t_start_s:.6g} s trajectory "
                                f"gives {count} rows, more than the {MAX_ROWS} allowed; lower sample_hz or "
                                "raise the limits")
    samples = t_start_s + np.arange(count) / hz
    nodes = np.unique(node_times_s)
    after = (np.clip(np.searchsorted(nodes, samples), 1, len(nodes) - 1) if len(nodes) > 1
             else np.zeros(count, int))
    gap = np.minimum(np.abs(samples - nodes[after]), np.abs(samples - nodes[np.maximum(after - 1, 0)]))
    return np.union1d(samples[gap >= _SAMPLE_DEDUP_FRACTION / hz], nodes)


@dataclass(frozen=True)
class _JoinedCurve:
    """Consecutive curves: part p runs from ``starts_s[p]``, evaluated at its own time ``t - shifts_s[p]``."""

    starts_s: np.ndarray
    shifts_s: np.ndarray
    curves: tuple

    def __call__(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t_s = np.asarray(t_s, dtype=float)
        part = np.clip(np.searchsorted(self.starts_s, t_s, side="right") - 1, 0, len(self.curves) - 1)
        out = None
        for p, curve in enumerate(self.curves):
            sel = part == p
            if not np.any(sel):
                continue
            values = curve(t_s[sel] - self.shifts_s[p])
            if out is None:
                out = tuple(np.empty((t_s.shape[0], v.shape[1])) for v in values)
            for o, v in zip(out, values):
                o[sel] = v
        return out


def join(parts: list[TimedTrajectory], main: int | tuple[int, ...]) -> tuple[TimedTrajectory, np.ndarray]:
    """The trajectories ``parts`` one after the other, each starting where and when the one before ends (at
    rest), and the part (K,) of each row; the nodes and the mode those of the ``main`` part (or increasing
    parts).  The row where two parts meet is kept once: a ``main`` part's own."""
    mains = (main,) if isinstance(main, (int, np.integer)) else tuple(main)
    if not mains or any(not 0 <= m < len(parts) for m in mains) or list(mains) != sorted(set(mains)):
        raise InvalidInputError(f"main: must be increasing indices of the {len(parts)} parts, got {main}")
    shifts, starts, kept, end_s = [], [], [], 0.0
    for p, part in enumerate(parts):
        keep = np.ones(part.t_s.size, dtype=bool)
        keep[0] = p == 0 or p in mains
        if p + 1 in mains and part.t_s.size > 1:
            keep[-1] = False
        shifts.append(end_s - float(part.t_s[0]))
        starts.append(end_s)
        kept.append(keep)
        end_s = float(part.t_s[-1]) + shifts[-1]

    def rows(name: str) -> np.ndarray:
        return np.concatenate([getattr(part, name)[keep] for part, keep in zip(parts, kept)])

    m = parts[mains[0]]
    t = np.concatenate([part.t_s[keep] + shift for part, keep, shift in zip(parts, kept, shifts)])
    node_times = np.concatenate([parts[k].node_times_s + shifts[k] for k in mains])
    node_rows = np.concatenate([parts[k].node_rows + sum(int(keep.sum()) for keep in kept[:k]) for k in mains])
    before = np.cumsum([0] + [parts[k].node_times_s.size for k in mains])
    merged = tuple(int(i + before[j]) for j, k in enumerate(mains) for i in parts[k].merged_nodes)
    ratio = [np.max([getattr(x, name) for x in parts], axis=0)
             for name in ("velocity_ratio", "acceleration_ratio", "max_abs_q_rad")]
    curve = _JoinedCurve(np.array(starts), np.array(shifts), tuple(x.curve for x in parts))
    joined = TimedTrajectory(
        m.mode, t, rows("q_rad"), rows("dq_rad_s"), rows("ddq_rad_s2"), node_times,
        node_rows, m.max_velocity_rad_s, m.max_acceleration_rad_s2, *ratio,
        sum(x.gridpoints for x in parts), max(x.time_scale for x in parts), merged, curve,
    )  # fmt: skip
    return joined, np.concatenate([np.full(int(keep.sum()), p) for p, keep in enumerate(kept)])


def at_rest(q_rad: np.ndarray, max_velocity_rad_s: np.ndarray, max_acceleration_rad_s2: np.ndarray,
            mode: str = "toppra") -> TimedTrajectory:
    """The arm at rest at ``q_rad`` (n,): one row, at t = 0, its one node."""
    q = np.asarray(q_rad, dtype=float).reshape(1, -1)
    n = q.shape[1]
    zeros = np.zeros((1, n))
    return TimedTrajectory(mode, [0.0], q, zeros, zeros, [0.0], [0], max_velocity_rad_s, max_acceleration_rad_s2,
                           np.zeros(n), np.zeros(n), np.abs(q[0]), 0, 1.0, (), RestCurve(q[0]))
