"""Time parameterization of joint paths (the one toppra import).

``"toppra"``: toppra finds the fastest s(t) along the natural cubic spline q(s) of
:mod:`hyperik.planning.joint_path` under the joint velocity and acceleration limits, at rest at both ends.  It
obeys the limits at the gridpoints only: checked on dense samples, the grid is doubled until the ratios are
within ``1 + limit_tolerance``, and what excess remains removed by slowing the whole trajectory uniformly
(``time_scale``).  The joint acceleration steps at gridpoints; positions and velocities are smooth.
``"schedule"``: clamped cubic splines through the nodes at the mission's own times, the ratios to the limits
computed exactly from the spline pieces (> 1: broken).  Either spline can overshoot the joint range of the
waypoints: ``max_abs_q_rad`` says by how much.
"""

from __future__ import annotations

import importlib
import logging
import sys
import types
from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import CubicSpline

from hyperik.errors import InvalidInputError, SolverError
from hyperik.planning.joint_path import (
    MERGE_TOLERANCE_RAD,
    checked_inputs,
    joint_path,
    merge_close,
    natural_path,
)
from hyperik.planning.trajectory import MODES, TimedTrajectory, at_rest, sample_times

_DENSE_CHUNK_VALUES = 2_000_000  # bound on samples x joints evaluated at once in the dense check

_TOPPRA_LOGGER = logging.getLogger("toppra")
if _TOPPRA_LOGGER.level == logging.NOTSET:  # its failures become TimingError; keep its chatter out of the CLI
    _TOPPRA_LOGGER.setLevel(logging.ERROR)


class TimingError(SolverError):
    """The time parameterization failed (for instance toppra found no feasible path velocity profile)."""


@dataclass(frozen=True)
class TimingOptions:
    """Knobs of the ``"toppra"`` mode."""

    limit_tolerance: float = 0.01  # relative excess over the limits the dense check accepts
    gridpoints_per_segment: int = 40  # initial grid intervals per segment (at least 4)
    min_gridpoints: int = 100  # ... and at least this many in all
    max_gridpoints: int = 8000  # the grid is not refined beyond this
    dense_samples_per_interval: int = 10  # samples per grid interval in the dense check
    merge_tolerance_rad: float = MERGE_TOLERANCE_RAD  # waypoints this close to the previous kept one merge

    def __post_init__(self) -> None:
        if not (np.isfinite(self.limit_tolerance) and 0.0 <= self.limit_tolerance < 1.0):
            raise InvalidInputError(f"limit_tolerance: must be in [0, 1), got {self.limit_tolerance!r}")
        for name, low in (("gridpoints_per_segment", 1), ("min_gridpoints", 2),
                          ("dense_samples_per_interval", 10)):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < low:
                raise InvalidInputError(f"{name}: must be an integer >= {low}, got {value!r}")
        grid_max = self.max_gridpoints
        if not isinstance(grid_max, (int, np.integer)) or grid_max < self.min_gridpoints:
            raise InvalidInputError(f"max_gridpoints: must be an integer >= min_gridpoints "
                                    f"({self.min_gridpoints}), got {grid_max!r}")
        if not (np.isfinite(self.merge_tolerance_rad) and self.merge_tolerance_rad >= 0.0):
            raise InvalidInputError(f"merge_tolerance_rad: must be a finite number >= 0, "
                                    f"got {self.merge_tolerance_rad!r}")


@dataclass(frozen=True)
class _PathTiming:
    """q(t) = q(s(t)), ``path`` a CubicSpline s -> q (rad), s(t) quadratic on each grid interval: ``s_grid``,
    ``t_grid`` (s), ``sd_grid`` ds/dt (N+1,) at the gridpoints, ``sdd`` (N,) on each interval."""

    path: CubicSpline
    s_grid: np.ndarray
    t_grid: np.ndarray
    sd_grid: np.ndarray
    sdd: np.ndarray

    def stretched(self, factor: float) -> _PathTiming:
        """The same path run ``factor`` times slower (times x factor)."""
        return _PathTiming(self.path, self.s_grid, self.t_grid * factor, self.sd_grid / factor,
                           self.sdd / factor**2)

    def _at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, ds/dt and the grid interval at times ``t_s``."""
        i = np.clip(np.searchsorted(self.t_grid, t_s, side="right") - 1, 0, len(self.sdd) - 1)
        tau = t_s - self.t_grid[i]
        s = np.clip(self.s_grid[i] + self.sd_grid[i] * tau + 0.5 * self.sdd[i] * tau**2,
                    self.s_grid[i], self.s_grid[i + 1])
        s = np.where(t_s >= self.t_grid[-1], self.s_grid[-1], s)
        return s, np.maximum(self.sd_grid[i] + self.sdd[i] * tau, 0.0), i

    def parameter(self, t_s: np.ndarray) -> np.ndarray:
        return self._at(np.asarray(t_s, dtype=float))[0]

    def __call__(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t_s = np.asarray(t_s, dtype=float)
        s, sd, i = self._at(t_s)
        dq_ds = self.path(s, 1)
        ddq = self.path(s, 2) * (sd**2)[:, None] + dq_ds * self.sdd[i][:, None]
        return self.path(s), dq_ds * sd[:, None], ddq


def time_parameterize(q_nodes_rad: np.ndarray, max_velocity_rad_s: float | np.ndarray,
                      max_acceleration_rad_s2: float | np.ndarray, sample_hz: float = 100.0,
                      mode: str = "toppra", node_times_s: np.ndarray | None = None,
                      options: TimingOptions | None = None) -> TimedTrajectory:
    """The joint path through ``q_nodes_rad`` (W, n), W >= 2, rad, timed under the limits (scalar or (n,)),
    sampled at ``sample_hz`` with one row exactly at each node's time: ``"toppra"`` (time-optimal) or
    ``"schedule"`` (at ``node_times_s`` (W,)).  Raises :class:`TimingError` where toppra finds no timing."""
    q, vmax, amax, hz = checked_inputs(q_nodes_rad, max_velocity_rad_s, max_acceleration_rad_s2, sample_hz)
    if mode == "toppra":
        if node_times_s is not None:
            raise InvalidInputError("node_times_s: only used in mode 'schedule'; toppra mode finds the times")
        return _time_optimal(q, vmax, amax, hz, options or TimingOptions())
    if mode == "schedule":
        if node_times_s is None:
            raise InvalidInputError("node_times_s: required in mode 'schedule'")
        return on_schedule(q, vmax, amax, hz, node_times_s)
    raise InvalidInputError(f"mode: must be one of {MODES}, got {mode!r}")


def _grid(s_knots: np.ndarray, intervals: int) -> tuple[np.ndarray, np.ndarray]:
    """Gridpoints (N+1,) spread along s, containing every knot; and the gridpoint index of each knot (J,)."""
    lengths = np.diff(s_knots)
    per_segment = np.maximum(4, np.ceil(intervals * lengths / s_knots[-1]).astype(int))
    pieces = [s_knots[j] + lengths[j] * np.arange(m) / m for j, m in enumerate(per_segment)]
    grid = np.append(np.concatenate(pieces), s_knots[-1])
    knot_index = np.append(0, np.cumsum(per_segment))
    grid[knot_index] = s_knots
    return grid, knot_index


class _DeferredModule(types.ModuleType):
    """A stand-in for a module that is imported on the first use of any of its names."""

    def __getattr__(self, name: str):
        return getattr(importlib.import_module(self.__name__), name)


def _toppra() -> types.ModuleType:
    """toppra imported without the ``matplotlib.pyplot`` it imports for its own plots (0.3-1.3 s of start-up):
    stand-ins take their place meanwhile, then leave ``sys.modules`` to the real ones."""
    if "toppra" in sys.modules or "matplotlib" in sys.modules:
        import toppra

        return toppra
    mpl, pyplot = _DeferredModule("matplotlib"), _DeferredModule("matplotlib.pyplot")
    mpl.pyplot = pyplot
    sys.modules["matplotlib"], sys.modules["matplotlib.pyplot"] = mpl, pyplot
    try:
        import toppra
        import toppra.algorithm
        import toppra.constraint
        import toppra.exceptions
    finally:
        for name, stand_in in (("matplotlib", mpl), ("matplotlib.pyplot", pyplot)):
            if sys.modules.get(name) is stand_in:
                del sys.modules[name]
    return toppra


def _solve_toppra(q_knots, s_knots, grid, constraints: list) -> np.ndarray:
    """Path velocity ds/dt (N+1,) at the gridpoints of the time-optimal profile, at rest at both ends."""
    toppra = _toppra()
    geometric = toppra.SplineInterpolator(s_knots, q_knots, bc_type="natural")
    try:
        instance = toppra.algorithm.TOPPRA(constraints, geometric, gridpoints=grid, solver_wrapper="seidel",
                                           parametrizer="ParametrizeConstAccel")
        trajectory = instance.compute_trajectory(0.0, 0.0)
    except toppra.exceptions.ToppraError as error:
        raise TimingError(f"toppra failed on {len(grid)} gridpoints, {q_knots.shape[1]} joints: "
                          f"{error}") from error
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
        raise TimingError(f"toppra brought the path to a standstill between s = {grid[i]:.6g} and "
                          f"{grid[i + 1]:.6g}")
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
    return _PathTiming(path, grid, np.append(0.0, np.cumsum(ds / mean_sd)), sd, sdd)


def _dense_check(curve: _PathTiming, per_interval: int, vmax, amax) -> tuple[np.ndarray, ...]:
    """Per-joint max |dq| / vmax, |ddq| / amax, |q| (each (n,)) on ``per_interval`` samples per interval."""
    t_grid, n = curve.t_grid, vmax.shape[0]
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
    kept, owner = merge_close(q, options.merge_tolerance_rad)
    merged = tuple(int(i) for i in np.flatnonzero(np.diff(owner, prepend=-1) == 0))
    q_knots = q[kept]
    if len(kept) == 1:
        return replace(at_rest(q_knots[0], vmax, amax), node_times_s=np.zeros(q.shape[0]),
                       node_rows=np.zeros(q.shape[0], dtype=int), merged_nodes=merged)
    path, s_knots, time_unit_s = natural_path(q_knots, vmax, amax)
    v, a = vmax * time_unit_s, amax * time_unit_s**2  # the limits in toppra's time unit
    toppra = _toppra()
    constraints = [toppra.constraint.JointVelocityConstraint(np.column_stack([-v, v])),
                   toppra.constraint.JointAccelerationConstraint(np.column_stack([-a, a]))]
    intervals = max(options.min_gridpoints - 1, options.gridpoints_per_segment * (len(kept) - 1))
    while True:
        grid, knot_index = _grid(s_knots, intervals)
        sd = _solve_toppra(q_knots, s_knots, grid, constraints)
        curve = _path_timing(path, grid, sd).stretched(time_unit_s)
        v_ratio, a_ratio, q_abs = _dense_check(curve, options.dense_samples_per_interval, vmax, amax)
        worst = max(v_ratio.max(), a_ratio.max())
        if worst <= 1.0 + options.limit_tolerance or 2 * (len(grid) - 1) + 1 > options.max_gridpoints:
            break
        intervals = 2 * (len(grid) - 1)
    scale = max(1.0, float(v_ratio.max()), float(np.sqrt(a_ratio.max())))
    if scale > 1.0:
        curve = curve.stretched(scale)
        v_ratio, a_ratio = v_ratio / scale, a_ratio / scale**2
    node_times = curve.t_grid[knot_index][owner]
    t_s = sample_times(0.0, float(curve.t_grid[-1]), node_times, hz)
    q_rows, dq_rows, ddq_rows = curve(t_s)
    q_rows[np.searchsorted(t_s, node_times[kept])] = q_knots  # the nodes' rows exactly (the spline: rounded)
    return TimedTrajectory(
        "toppra", t_s, q_rows, dq_rows, ddq_rows, node_times, np.searchsorted(t_s, node_times), vmax, amax,
        v_ratio, a_ratio, q_abs, len(grid), scale, merged, curve,
    )  # fmt: skip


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
    q_rows[np.searchsorted(t_s, times)] = q  # the nodes' rows exactly (the spline: to rounding)
    return TimedTrajectory(
        "schedule", t_s, q_rows, dq_rows, ddq_rows, times, np.searchsorted(t_s, times), vmax, amax,
        dq_abs / vmax, ddq_abs / amax, q_abs, 0, 1.0, (), curve,
    )  # fmt: skip
