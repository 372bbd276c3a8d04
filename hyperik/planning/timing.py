"""Time parameterization of joint paths: time-optimal under joint limits, or on a given node schedule.

Two modes turn mission waypoints ``q_nodes_rad`` (W, n) into a :class:`TimedTrajectory` sampled at
``sample_hz`` with one extra row exactly at each node's time:

``"toppra"`` (default)
    A natural cubic spline q(s) through the waypoints over the path parameter s in [0, 1], the cumulative
    chord length of the waypoints in velocity-scaled joint space ``|(q_j+1 - q_j) / v_max|`` as a fraction of
    the whole.  toppra then finds the fastest s(t) under the joint velocity and acceleration limits with the
    path velocity ds/dt zero at both ends, so the arm starts and stops at rest (zero joint velocity).  Its
    solution (constant path acceleration on each grid interval) obeys the limits at the gridpoints only; it
    is checked on ``dense_samples_per_interval`` samples per grid interval and the grid is doubled until the
    dense ratios are within ``1 + limit_tolerance``.  What excess remains over 1 is removed by slowing the
    whole trajectory uniformly (``time_scale``), so the reported ratios are <= 1 on the dense samples.  The
    joint acceleration is piecewise continuous (it steps at gridpoints); positions and velocities are smooth.
    Waypoints within ``merge_tolerance_rad`` of the previous kept one (max-norm) are merged into it: they
    share its time and row.

``"schedule"``
    Clamped cubic splines (zero velocity at both ends) through the nodes at the caller's node times, with no
    time optimization; the velocity and acceleration ratios against the limits are computed exactly from the
    spline pieces and reported (> 1: the schedule breaks the limits by that factor).

The spline between waypoints can overshoot the joint range the waypoints respect: ``max_abs_q_rad`` on the
result and :func:`joint_limit_excess_rad` say by how much.  This is the only module of hyperik that uses
toppra.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from hyperik.errors import InvalidInputError, SolverError

MODES = ("toppra", "schedule")
MAX_ROWS = 10_000_000  # sample rows a trajectory may have
_SAMPLE_DEDUP_FRACTION = 1e-6  # a sample this close (in periods) to a node time gives way to the node row
_DENSE_CHUNK_VALUES = 2_000_000  # bound on samples x joints evaluated at once in the dense check

_TOPPRA_LOGGER = logging.getLogger("toppra")
if _TOPPRA_LOGGER.level == logging.NOTSET:  # its failures become TimingError; keep its chatter out of the CLI
    _TOPPRA_LOGGER.setLevel(logging.ERROR)


class TimingError(SolverError):
    """The time parameterization failed (for instance toppra found no feasible path velocity profile)."""


@dataclass(frozen=True)
class TimingOptions:
    """Knobs of the ``"toppra"`` mode.

    ``limit_tolerance``: relative excess over the limits the dense check accepts before the grid is refined.
    ``gridpoints_per_segment``: initial grid intervals per waypoint segment (at least ``min_gridpoints`` in
    all, at least 4 per segment, spread along s).  ``max_gridpoints``: the grid is not refined beyond this.
    ``dense_samples_per_interval``: samples per grid interval in the dense check (>= 10).
    ``merge_tolerance_rad``: waypoints closer than this (max over joints, rad) to the previous kept waypoint
    are merged into it.
    """

    limit_tolerance: float = 0.01
    gridpoints_per_segment: int = 40
    min_gridpoints: int = 100
    max_gridpoints: int = 8000
    dense_samples_per_interval: int = 10
    merge_tolerance_rad: float = 1e-6

    def __post_init__(self) -> None:
        if not (np.isfinite(self.limit_tolerance) and 0.0 <= self.limit_tolerance < 1.0):
            raise InvalidInputError(f"limit_tolerance: must be in [0, 1), got {self.limit_tolerance!r}")
        for name, low in (
            ("gridpoints_per_segment", 1),
            ("min_gridpoints", 2),
            ("dense_samples_per_interval", 10),
        ):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < low:
                raise InvalidInputError(f"{name}: must be an integer >= {low}, got {value!r}")
        if (
            not isinstance(self.max_gridpoints, (int, np.integer))
            or self.max_gridpoints < self.min_gridpoints
        ):
            raise InvalidInputError(
                f"max_gridpoints: must be an integer >= min_gridpoints ({self.min_gridpoints}), "
                f"got {self.max_gridpoints!r}"
            )
        if not (np.isfinite(self.merge_tolerance_rad) and self.merge_tolerance_rad >= 0.0):
            raise InvalidInputError(
                f"merge_tolerance_rad: must be a finite number >= 0, got {self.merge_tolerance_rad!r}"
            )


@dataclass(frozen=True)
class _PathTiming:
    """q(t) = q(s(t)): ``path`` a CubicSpline s -> q (rad); s(t) quadratic on each grid interval.

    ``s_grid`` (N+1,) s at the gridpoints, ``t_grid`` (N+1,) their times (s), ``sd_grid`` (N+1,) path velocity
    ds/dt there, ``sdd`` (N,) constant path acceleration on each interval.
    """

    path: CubicSpline
    s_grid: np.ndarray
    t_grid: np.ndarray
    sd_grid: np.ndarray
    sdd: np.ndarray

    def stretched(self, factor: float) -> _PathTiming:
        """The same path run ``factor`` times slower (times x factor)."""
        return _PathTiming(
            self.path, self.s_grid, self.t_grid * factor, self.sd_grid / factor, self.sdd / factor**2
        )

    def _at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, ds/dt and the grid interval at times ``t_s``."""
        i = np.clip(np.searchsorted(self.t_grid, t_s, side="right") - 1, 0, len(self.sdd) - 1)
        tau = t_s - self.t_grid[i]
        s = np.clip(
            self.s_grid[i] + self.sd_grid[i] * tau + 0.5 * self.sdd[i] * tau**2, self.s_grid[i], self.s_grid[i + 1]
        )
        s = np.where(t_s >= self.t_grid[-1], self.s_grid[-1], s)
        return s, np.maximum(self.sd_grid[i] + self.sdd[i] * tau, 0.0), i

    def parameter(self, t_s: np.ndarray) -> np.ndarray:
        """The path parameter s at times ``t_s``."""
        return self._at(np.asarray(t_s, dtype=float))[0]

    def __call__(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t_s = np.asarray(t_s, dtype=float)
        s, sd, i = self._at(t_s)
        sdd = self.sdd[i]
        dq_ds = self.path(s, 1)
        q = self.path(s)
        dq = dq_ds * sd[:, None]
        ddq = self.path(s, 2) * (sd**2)[:, None] + dq_ds * sdd[:, None]
        return q, dq, ddq


@dataclass(frozen=True)
class _ScheduleCurve:
    """q(t) a CubicSpline t -> q (rad) through the nodes at their times."""

    spline: CubicSpline

    @property
    def path(self) -> CubicSpline:
        return self.spline

    def parameter(self, t_s: np.ndarray) -> np.ndarray:
        """The path parameter (the time itself) at times ``t_s``."""
        return np.asarray(t_s, dtype=float)

    def __call__(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t_s = np.asarray(t_s, dtype=float)
        return self.spline(t_s), self.spline(t_s, 1), self.spline(t_s, 2)


@dataclass(frozen=True)
class _RestCurve:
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
    """A timed joint trajectory.

    ``t_s`` (K,) strictly increasing times (s): every ``1 / sample_hz`` from the start plus each node time;
    ``q_rad``, ``dq_rad_s``, ``ddq_rad_s2`` (K, n) joint positions, velocities, accelerations there.
    ``node_times_s`` (W,) the time of each input node, ``node_rows`` (W,) the row at that time (merged nodes
    share one).  ``max_velocity_rad_s``, ``max_acceleration_rad_s2`` (n,) the limits it was checked against;
    ``velocity_ratio``, ``acceleration_ratio`` (n,) the largest |dq| / v_max and |ddq| / a_max of each joint
    on the dense check; ``max_abs_q_rad`` (n,) the largest |q| of each joint there.  ``gridpoints`` is the
    number of toppra gridpoints (0 in ``"schedule"`` mode), ``time_scale`` (>= 1) the uniform slow-down
    applied after the grid refinement, ``merged_nodes`` the indices of input nodes merged into an earlier one.
    ``curve`` is the continuous trajectory behind the rows; evaluate it between rows with :func:`evaluate`.
    """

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
        arrays = {
            "t_s": (t, (k,), float),
            "q_rad": (q, (k, n), float),
            "dq_rad_s": (self.dq_rad_s, (k, n), float),
            "ddq_rad_s2": (self.ddq_rad_s2, (k, n), float),
            "node_times_s": (self.node_times_s, (w,), float),
            "node_rows": (self.node_rows, (w,), np.int64),
            "max_velocity_rad_s": (self.max_velocity_rad_s, (n,), float),
            "max_acceleration_rad_s2": (self.max_acceleration_rad_s2, (n,), float),
            "velocity_ratio": (self.velocity_ratio, (n,), float),
            "acceleration_ratio": (self.acceleration_ratio, (n,), float),
            "max_abs_q_rad": (self.max_abs_q_rad, (n,), float),
        }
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
        """Largest |dq| / v_max over joints and dense samples (> 1: the limit is broken by that factor)."""
        return float(np.max(self.velocity_ratio))

    @property
    def max_acceleration_ratio(self) -> float:
        """Largest |ddq| / a_max over joints and dense samples (> 1: the limit is broken by that factor)."""
        return float(np.max(self.acceleration_ratio))


def evaluate(traj: TimedTrajectory, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint positions (K, n) rad, velocities (K, n) rad/s, accelerations (K, n) rad/s^2 at ``t_s`` (K,) s.

    Before the start and after the end the arm is at rest at its first and last pose (zero velocity and
    acceleration).
    """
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
    """The geometric joint path behind ``traj``, a cubic spline q(u) (rad), and the path parameter u at times
    ``t_s`` (default: its rows; clipped to its span): u = s in ``"toppra"`` mode, u = t in ``"schedule"`` mode;
    None and zeros for an arm at rest.  What depends on the path but not on its timing (the base's reaction to
    the joints) is integrated over u."""
    curve = traj.curve
    if curve is None:
        raise InvalidInputError("traj: has no curve (it was not built by hyperik.planning.timing)")
    t = traj.t_s if t_s is None else np.clip(np.asarray(t_s, dtype=float).reshape(-1), traj.t_s[0], traj.t_s[-1])
    if isinstance(curve, _RestCurve):
        return None, np.zeros(t.size)
    return curve.path, curve.parameter(t)


def joint_limit_excess_rad(traj: TimedTrajectory, q_limit_rad: float | np.ndarray) -> np.ndarray:
    """By how much (rad, >= 0) each joint's dense path exceeds the symmetric range |q| <= ``q_limit_rad``.

    ``q_limit_rad`` a scalar or (n,); returns (n,), zero for joints that stay inside.
    """
    limit = np.broadcast_to(np.asarray(q_limit_rad, dtype=float), (traj.dof,))
    if not np.all(np.isfinite(limit)) or np.any(limit < 0):
        raise InvalidInputError("q_limit_rad: must be finite and >= 0")
    return np.maximum(traj.max_abs_q_rad - limit, 0.0)


def time_parameterize(
    q_nodes_rad: np.ndarray,
    max_velocity_rad_s: float | np.ndarray,
    max_acceleration_rad_s2: float | np.ndarray,
    sample_hz: float = 100.0,
    mode: str = "toppra",
    node_times_s: np.ndarray | None = None,
    options: TimingOptions | None = None,
) -> TimedTrajectory:
    """Time the joint path through ``q_nodes_rad`` (W, n), W >= 2, rad.

    ``max_velocity_rad_s``, ``max_acceleration_rad_s2``: positive limits, scalar or (n,).  ``mode``
    ``"toppra"`` (time-optimal, ``node_times_s`` must be None) or ``"schedule"`` (``node_times_s`` (W,)
    strictly increasing, s).  Raises :class:`TimingError` when toppra finds no parameterization.
    """
    q, vmax, amax, hz = _check_common(q_nodes_rad, max_velocity_rad_s, max_acceleration_rad_s2, sample_hz)
    if mode == "toppra":
        if node_times_s is not None:
            raise InvalidInputError("node_times_s: only used in mode 'schedule'; toppra mode finds the times")
        return _time_optimal(q, vmax, amax, hz, options or TimingOptions())
    if mode == "schedule":
        if node_times_s is None:
            raise InvalidInputError("node_times_s: required in mode 'schedule'")
        return _on_schedule(q, vmax, amax, hz, node_times_s)
    raise InvalidInputError(f"mode: must be one of {MODES}, got {mode!r}")


def _check_common(q_nodes_rad, vmax, amax, sample_hz) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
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
    hz = float(sample_hz)
    if not np.isfinite(hz) or hz <= 0:
        raise InvalidInputError(f"sample_hz: must be positive and finite, got {sample_hz!r}")
    return q, limits[0], limits[1], hz


def _sample_times(t_start_s: float, t_end_s: float, node_times_s: np.ndarray, hz: float) -> np.ndarray:
    """(K,) times every 1 / hz from ``t_start_s`` up to ``t_end_s``, plus the node times (which win ties)."""
    count = int(np.floor((t_end_s - t_start_s) * hz + 1e-9)) + 1
    if not 0 < count <= MAX_ROWS:
        raise InvalidInputError(
            f"sample_hz: {hz:g} Hz over the {t_end_s - t_start_s:.6g} s trajectory gives {count} rows, more "
            f"than the {MAX_ROWS} allowed; lower sample_hz or raise the limits"
        )
    samples = t_start_s + np.arange(count) / hz
    nodes = np.unique(node_times_s)
    after = (
        np.clip(np.searchsorted(nodes, samples), 1, len(nodes) - 1)
        if len(nodes) > 1
        else np.zeros(count, int)
    )
    gap = np.minimum(np.abs(samples - nodes[after]), np.abs(samples - nodes[np.maximum(after - 1, 0)]))
    return np.union1d(samples[gap >= _SAMPLE_DEDUP_FRACTION / hz], nodes)


def _rows_of(t_s: np.ndarray, node_times_s: np.ndarray) -> np.ndarray:
    """The row of ``t_s`` (K,) at each of ``node_times_s`` (W,); :class:`TimedTrajectory` checks them."""
    return np.searchsorted(t_s, node_times_s)


def _merge_close(q: np.ndarray, tol_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of kept waypoints (J,) and, for each of the W waypoints, the index among the kept (W,)."""
    kept = [0]
    owner = np.zeros(q.shape[0], dtype=int)
    for i in range(1, q.shape[0]):
        if np.max(np.abs(q[i] - q[kept[-1]])) > tol_rad:
            kept.append(i)
        owner[i] = len(kept) - 1
    return np.array(kept), owner


def _path_parameter(q_knots: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> tuple[np.ndarray, float]:
    """Path parameter s (J,) in [0, 1] at the waypoints (J, n), and a rough duration (s) of the path.

    s is the velocity-scaled chord length |(q_j+1 - q_j) / v_max| as a fraction of the whole.  The duration
    estimate (each segment its full-speed time or its rest-to-rest bang-bang time, whichever is longer) is the
    time unit toppra works in, which keeps its path velocity and acceleration near 1 whatever the units and
    sizes of the limits.
    """
    step = np.abs(np.diff(q_knots, axis=0))
    with np.errstate(over="ignore"):
        chords = np.linalg.norm(step / vmax, axis=1)
        estimate_s = float(
            np.sum(np.maximum(np.max(step / vmax, axis=1), 2.0 * np.sqrt(np.max(step / amax, axis=1))))
        )
        s_knots = np.append(0.0, np.cumsum(chords)) / np.sum(chords)
    if not (np.all(np.isfinite(s_knots)) and np.all(np.diff(s_knots) > 0) and 0 < estimate_s < np.inf):
        raise InvalidInputError(
            "max_velocity_rad_s, max_acceleration_rad_s2: too small for the size of the path "
            "(its duration overflows)"
        )
    s_knots[-1] = 1.0
    return s_knots, estimate_s


def _natural_path(q_knots: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> tuple[CubicSpline, np.ndarray, float]:
    """The ``"toppra"`` mode's path through the kept waypoints (J, n): the natural cubic spline q(s), s (J,) at
    the waypoints (:func:`_path_parameter`) and the rough duration (s)."""
    s_knots, time_unit_s = _path_parameter(q_knots, vmax, amax)
    return CubicSpline(s_knots, q_knots, bc_type="natural"), s_knots, time_unit_s


def joint_path(
    q_nodes_rad: np.ndarray,
    max_velocity_rad_s: float | np.ndarray,
    max_acceleration_rad_s2: float | np.ndarray,
    mode: str = "toppra",
    node_times_s: np.ndarray | None = None,
    options: TimingOptions | None = None,
) -> tuple[CubicSpline | None, np.ndarray]:
    """The geometric path that :func:`time_parameterize` with the same arguments times, without timing it: the
    cubic spline q(u) (rad) and the path parameter u (W,) at each node (u = s in ``"toppra"`` mode, the node
    time in ``"schedule"`` mode; None and zeros where every node merges into the first)."""
    q, vmax, amax, _ = _check_common(q_nodes_rad, max_velocity_rad_s, max_acceleration_rad_s2, 1.0)
    if mode == "schedule":
        times = np.array(node_times_s, dtype=float).reshape(-1)
        return CubicSpline(times, q, bc_type="clamped"), times
    if mode != "toppra":
        raise InvalidInputError(f"mode: must be one of {MODES}, got {mode!r}")
    kept, owner = _merge_close(q, (options or TimingOptions()).merge_tolerance_rad)
    if len(kept) == 1:
        return None, np.zeros(q.shape[0])
    path, s_knots, _ = _natural_path(q[kept], vmax, amax)
    return path, s_knots[owner]


def _grid(s_knots: np.ndarray, intervals: int) -> tuple[np.ndarray, np.ndarray]:
    """Gridpoints (N+1,) spread along s, containing every knot; and the gridpoint index of each knot (J,)."""
    lengths = np.diff(s_knots)
    per_segment = np.maximum(4, np.ceil(intervals * lengths / s_knots[-1]).astype(int))
    pieces = [s_knots[j] + lengths[j] * np.arange(m) / m for j, m in enumerate(per_segment)]
    grid = np.append(np.concatenate(pieces), s_knots[-1])
    knot_index = np.append(0, np.cumsum(per_segment))
    grid[knot_index] = s_knots
    return grid, knot_index


def _joint_limit_constraints(vmax: np.ndarray, amax: np.ndarray) -> list:
    """toppra constraints |dq| <= vmax (n,) and |ddq| <= amax (n,), in toppra's time unit."""
    import toppra.constraint  # imported on first use: importing toppra takes about a second

    return [
        toppra.constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax])),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-amax, amax])),
    ]


def _solve_toppra(q_knots, s_knots, grid, constraints: list) -> np.ndarray:
    """Path velocity ds/dt (N+1,) at the gridpoints of the time-optimal profile, at rest at both ends."""
    import toppra
    import toppra.algorithm
    import toppra.exceptions

    geometric = toppra.SplineInterpolator(s_knots, q_knots, bc_type="natural")
    try:
        instance = toppra.algorithm.TOPPRA(
            constraints,
            geometric,
            gridpoints=grid,
            solver_wrapper="seidel",
            parametrizer="ParametrizeConstAccel",
        )
        trajectory = instance.compute_trajectory(0.0, 0.0)
    except toppra.exceptions.ToppraError as error:
        raise TimingError(
            f"toppra failed on {len(grid)} gridpoints, {q_knots.shape[1]} joints: {error}"
        ) from error
    if trajectory is None:
        code = instance.problem_data.return_code
        raise TimingError(
            f"toppra found no time parameterization of the {q_knots.shape[0]}-waypoint, "
            f"{q_knots.shape[1]}-joint path on {len(grid)} gridpoints (return code {code}): under these "
            "joint velocity and acceleration limits it has no feasible, or no numerically tractable, path "
            "velocity profile"
        )
    sd = np.asarray(instance.problem_data.sd_vec, dtype=float)
    if sd.shape != grid.shape or not np.all(np.isfinite(sd)) or np.any(sd < 0):
        raise TimingError(f"toppra returned an invalid path velocity profile on {len(grid)} gridpoints")
    return sd


def _path_timing(path: CubicSpline, grid: np.ndarray, sd: np.ndarray) -> _PathTiming:
    ds = np.diff(grid)
    mean_sd = 0.5 * (sd[:-1] + sd[1:])
    if np.any(mean_sd <= 0):
        i = int(np.argmax(mean_sd <= 0))
        raise TimingError(
            f"toppra brought the path to a standstill between s = {grid[i]:.6g} and {grid[i + 1]:.6g}"
        )
    dt = ds / mean_sd
    t_grid = np.append(0.0, np.cumsum(dt))
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
    return _PathTiming(path, grid, t_grid, sd, sdd)


def _dense_check(curve, t_grid: np.ndarray, per_interval: int, vmax, amax) -> tuple[np.ndarray, ...]:
    """Per-joint max |dq| / vmax, |ddq| / amax, |q| (each (n,)) on ``per_interval`` samples per interval."""
    n = vmax.shape[0]
    fractions = np.arange(per_interval) / per_interval
    chunk = max(1, _DENSE_CHUNK_VALUES // (per_interval * n))
    v_ratio, a_ratio, q_abs = np.zeros(n), np.zeros(n), np.zeros(n)
    for start in range(0, len(t_grid) - 1, chunk):
        t0 = t_grid[start : start + chunk + 1]
        t = (t0[:-1, None] + np.diff(t0)[:, None] * fractions[None, :]).reshape(-1)
        if start + chunk >= len(t_grid) - 1:
            t = np.append(t, t_grid[-1])
        q, dq, ddq = curve(t)
        v_ratio = np.maximum(v_ratio, np.max(np.abs(dq), axis=0) / vmax)
        a_ratio = np.maximum(a_ratio, np.max(np.abs(ddq), axis=0) / amax)
        q_abs = np.maximum(q_abs, np.max(np.abs(q), axis=0))
    return v_ratio, a_ratio, q_abs


def _time_optimal(q, vmax, amax, hz, options: TimingOptions) -> TimedTrajectory:
    kept, owner = _merge_close(q, options.merge_tolerance_rad)
    merged = tuple(int(i) for i in np.flatnonzero(np.diff(owner, prepend=-1) == 0))
    q_knots = q[kept]
    n = q.shape[1]
    if len(kept) == 1:
        zeros = np.zeros((1, n))
        return TimedTrajectory(
            "toppra", [0.0], q_knots, zeros, zeros, np.zeros(q.shape[0]), np.zeros(q.shape[0], dtype=int),
            vmax, amax, np.zeros(n), np.zeros(n), np.abs(q_knots[0]), 0, 1.0, merged, _RestCurve(q_knots[0]),
        )  # fmt: skip
    path, s_knots, time_unit_s = _natural_path(q_knots, vmax, amax)
    constraints = _joint_limit_constraints(vmax * time_unit_s, amax * time_unit_s**2)
    intervals = max(options.min_gridpoints - 1, options.gridpoints_per_segment * (len(kept) - 1))
    while True:
        grid, knot_index = _grid(s_knots, intervals)
        sd = _solve_toppra(q_knots, s_knots, grid, constraints)
        curve = _path_timing(path, grid, sd).stretched(time_unit_s)
        v_ratio, a_ratio, q_abs = _dense_check(
            curve, curve.t_grid, options.dense_samples_per_interval, vmax, amax
        )
        worst = max(v_ratio.max(), a_ratio.max())
        if worst <= 1.0 + options.limit_tolerance or 2 * (len(grid) - 1) + 1 > options.max_gridpoints:
            break
        intervals = 2 * (len(grid) - 1)
    scale = max(1.0, float(v_ratio.max()), float(np.sqrt(a_ratio.max())))
    if scale > 1.0:
        curve = curve.stretched(scale)
        v_ratio, a_ratio = v_ratio / scale, a_ratio / scale**2
    node_times = curve.t_grid[knot_index][owner]
    t_s = _sample_times(0.0, float(curve.t_grid[-1]), node_times, hz)
    q_rows, dq_rows, ddq_rows = curve(t_s)
    q_rows[_rows_of(t_s, node_times[kept])] = q_knots  # the nodes' rows exactly (the spline: to rounding)
    return TimedTrajectory(
        "toppra", t_s, q_rows, dq_rows, ddq_rows, node_times, _rows_of(t_s, node_times), vmax, amax,
        v_ratio, a_ratio, q_abs, len(grid), scale, merged, curve,
    )  # fmt: skip


def _cubic_max_abs(spline: CubicSpline) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact per-joint max |q|, |dq|, |ddq| (each (n,)) of a cubic spline over its breakpoints.

    On each piece q = c0 h^3 + c1 h^2 + c2 h + c3 (h from the piece start): |ddq| (linear) peaks at a piece
    end, |dq| also where ddq = 0, |q| also where dq = 0; candidate points outside the piece are clipped onto
    it.
    """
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


def _on_schedule(q, vmax, amax, hz, node_times_s) -> TimedTrajectory:
    times = np.array(node_times_s, dtype=float).reshape(-1)
    if times.shape != (q.shape[0],) or not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise InvalidInputError(
            f"node_times_s: must be {q.shape[0]} finite, strictly increasing times (one per node), "
            f"got {times!r}"
        )
    spline = joint_path(q, vmax, amax, "schedule", times)[0]
    curve = _ScheduleCurve(spline)
    q_abs, dq_abs, ddq_abs = _cubic_max_abs(spline)
    t_s = _sample_times(float(times[0]), float(times[-1]), times, hz)
    q_rows, dq_rows, ddq_rows = curve(t_s)
    q_rows[_rows_of(t_s, times)] = q  # the nodes' rows exactly (the spline: to rounding)
    return TimedTrajectory(
        "schedule", t_s, q_rows, dq_rows, ddq_rows, times, _rows_of(t_s, times), vmax, amax,
        dq_abs / vmax, ddq_abs / amax, q_abs, 0, 1.0, (), curve,
    )  # fmt: skip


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


def join(parts: list[TimedTrajectory], main: int) -> tuple[TimedTrajectory, np.ndarray]:
    """The trajectories ``parts`` one after the other, each starting where and when the one before it ends (at
    rest, as toppra's and the schedule's trajectories start and stop), and the part (K,) each row belongs to.

    A part's first row is dropped where it repeats the end of the part before, except for part ``main``, whose
    nodes are the joined trajectory's nodes (its times shifted) and whose mode it keeps; its first row is kept
    and the row before it dropped instead.  The ratios to the limits are the largest of the parts.
    """
    if not 0 <= main < len(parts):
        raise InvalidInputError(f"main: must index one of the {len(parts)} parts, got {main}")
    shifts, starts, t_rows, q_rows, dq_rows, ddq_rows, owner = [], [], [], [], [], [], []
    end_s = 0.0
    for p, part in enumerate(parts):
        shift = end_s - float(part.t_s[0])
        keep = np.ones(part.t_s.size, dtype=bool)
        if p > 0 and p != main:
            keep[0] = False
        if p + 1 == main and part.t_s.size > 1:
            keep[-1] = False
        shifts.append(shift)
        starts.append(end_s)
        t_rows.append(part.t_s[keep] + shift)
        q_rows.append(part.q_rad[keep])
        dq_rows.append(part.dq_rad_s[keep])
        ddq_rows.append(part.ddq_rad_s2[keep])
        owner.append(np.full(int(keep.sum()), p))
        end_s = float(part.t_s[-1]) + shift
    m = parts[main]
    t = np.concatenate(t_rows)
    node_times = m.node_times_s + shifts[main]
    first = sum(len(r) for r in t_rows[:main])
    ratio = [np.max([getattr(x, name) for x in parts], axis=0)
             for name in ("velocity_ratio", "acceleration_ratio", "max_abs_q_rad")]
    curve = _JoinedCurve(np.array(starts), np.array(shifts), tuple(x.curve for x in parts))
    joined = TimedTrajectory(
        m.mode, t, np.concatenate(q_rows), np.concatenate(dq_rows), np.concatenate(ddq_rows), node_times,
        m.node_rows + first, m.max_velocity_rad_s, m.max_acceleration_rad_s2, *ratio,
        sum(x.gridpoints for x in parts), max(x.time_scale for x in parts), m.merged_nodes, curve,
    )  # fmt: skip
    return joined, np.concatenate(owner)
