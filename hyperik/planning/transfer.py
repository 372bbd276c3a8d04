"""The approach and the retreat: a clear joint path between a configuration the user gives (the stowed arm)
and the mission's first or last node, planned from the node outwards, then timed.

The path is the straight joint motion (``direct``) where clear; else the guided retreat
(:mod:`hyperik.planning.retreat`) and a short ``RRTConnect`` attempt beside it (:data:`SECOND_WAY_CHECKS`),
or, where the guided retreat does not get out, restarts until the time limit and one short attempt more.
Each path found is shortened by OMPL's simplification (in forked children, at once) and the shortest kept.
Where that is longer than :data:`SECOND_LOOK_RATIO` times the straight joint motion, a second look: short
attempts with the next seeds (:data:`SECOND_LOOK_WAYS`), each shortened in its own child, the shortest of all
kept (benchmarks/README.md: a way RRTConnect finds is often shorter than the guided retreat's); not where the
checker follows a drifting base, whose kept ways are checked along their drift (the floating truss retreat's
second look cost 0.38 s and kept no other way).
Where the checker follows a drifting base (``MotionChecker.follows``), whose motions OMPL checks from one pose,
a path is kept only where it is clear along its way, and nothing restarts where the first two find nothing.
The kept path is subdivided so that the timing's spline stays near it, timed by toppra, checked densely, and
subdivided further where the spline leaves the clear path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from hyperik import forked
from hyperik.errors import SolverError
from hyperik.planning.joint_path import joint_path
from hyperik.planning.motion_check import CHECK_STEP_RAD, MotionChecker, path_length_rad, subdivided
from hyperik.planning.retreat import retreat_path
from hyperik.planning.sampling import (
    PLANNER,
    SampledPath,
    SamplingSettings,
    connect,
    start_connect,
    start_simplify,
)
from hyperik.planning.timing import TimingError, TimingOptions, time_parameterize
from hyperik.planning.trajectory import TimedTrajectory, evaluate

PHASES = ("approach", "retreat")
TIMING_STEP_RAD = float(np.radians(3.0))  # the largest joint motion between two vertices the timing is given
MAX_TIMING_ROUNDS = 4  # subdivisions of the vertices where the timed curve leaves the clear path
TIMING_OPTIONS = TimingOptions(gridpoints_per_segment=5)  # the vertices are close (TIMING_STEP_RAD): few gridpoints
PLANNING_ALLOWANCE_M = 0.002  # planned with the margin this much larger, the timed path may cut its corners
PLANNING_LIMIT_ALLOWANCE_RAD = float(np.radians(0.5))  # and the joint limits this much narrower
SECOND_WAY_CHECKS = 5_000  # the short attempt's checks (benchmarks/approach.py: a median 4,000 needed)
SECOND_LOOK_RATIO = 1.2  # a shortest way longer than this times the straight joint motion: a second look
SECOND_LOOK_WAYS = 2  # its short attempts, with the seeds after the first's
SECOND_LOOK_GIVE_UP = 1.15  # a way its first simplification leaves this much longer than the best: no further


@dataclass(frozen=True)
class Transfer:
    """A planned approach or retreat: ``waypoints_rad`` (W, n) the clear joint path in the phase's order;
    ``planner`` which step found it and ``seed`` that of the sampling attempt that did (else the mission's);
    ``planning_time_s`` the time to find and shorten it; the joint-path lengths (rad) as found and shortened.
    Not ``found``: ``reason`` and ``blocked_q_rad`` (n,), the straight motion's first blocked sample.
    ``trajectory`` the timed path (None until timed), ``dense`` its dense samples (:func:`time_transfer`)."""

    phase: str
    found: bool
    waypoints_rad: np.ndarray
    planner: str
    seed: int
    planning_time_s: float
    raw_length_rad: float
    path_length_rad: float
    reason: str | None = None
    trajectory: TimedTrajectory | None = None
    blocked_q_rad: np.ndarray | None = None
    dense: DenseCheck | None = None  # the timed trajectory on dense samples, as its timing checked it

    @property
    def duration_s(self) -> float:
        return self.trajectory.duration_s if self.trajectory is not None else float("nan")

    def with_node_end(self, q_node_rad: np.ndarray) -> Transfer:
        """The same path with its node end (the approach's last waypoint, the retreat's first) moved to
        ``q_node_rad`` (n,), not yet timed."""
        waypoints = self.waypoints_rad.copy()
        waypoints[0 if self.phase == "retreat" else -1] = q_node_rad
        return replace(self, waypoints_rad=waypoints, path_length_rad=path_length_rad(waypoints),
                       trajectory=None, dense=None)

    def timed_path(self, max_velocity_rad_s: float, max_acceleration_rad_s2: float) -> tuple[object, np.ndarray]:
        """The geometric path :func:`time_transfer` times first (its vertices at most
        :data:`TIMING_STEP_RAD` apart): the spline q(u) and u at each vertex
        (:func:`hyperik.planning.joint_path.joint_path`)."""
        return joint_path(subdivided(self.waypoints_rad, TIMING_STEP_RAD), max_velocity_rad_s,
                          max_acceleration_rad_s2)


def plan_transfer(checker: MotionChecker, phase: str, q_outside_rad: np.ndarray, q_node_rad: np.ndarray,
                  sampling: SamplingSettings) -> Transfer:
    """A clear joint path between the clear ends ``q_outside_rad`` and ``q_node_rad`` (n,) rad (see the
    module), kept from the node outwards and turned round for the approach."""
    t0 = time.perf_counter()
    q_out = np.asarray(q_outside_rad, dtype=float)
    q_in = np.asarray(q_node_rad, dtype=float)
    straight = np.array([q_in, q_out])
    planner, raw_path, path, seed = "direct", straight, straight, sampling.seed
    blocked = checker.first_blocked(straight)
    if blocked is not None:
        # from the outside in: RRTConnect found paths that way where it found none the other way in 30 s
        # (benchmarks/README.md); the short attempt runs in its own process beside the guided retreat
        short_job = start_connect(checker, q_out, q_in, sampling, max_attempts=1, first_checks=SECOND_WAY_CHECKS)
        found, sampled, why = _found_ways(checker, q_in, q_out, sampling, short_job)
        if why is not None:
            why = f"the straight joint motion is blocked ({blocked.why}), {why}"
            return _not_found(phase, PLANNER, sampling.seed, t0, why, blocked.q_rad)
        kept = _shortened(checker, found)
        best = min((path_length_rad(way[2]) for way in kept), default=np.inf)
        if not checker.follows and best > SECOND_LOOK_RATIO * float(np.linalg.norm(q_out - q_in)):
            kept += _more_ways(checker, q_out, q_in, sampling, sampled, best)
        if not kept:
            why = (f"the straight joint motion is blocked ({blocked.why}), and no way found ("
                   f"{', '.join(way[0] for way in found)}) is clear where the drifting base really is")
            return _not_found(phase, found[0][0], sampling.seed, t0, why, blocked.q_rad)
        planner, raw_path, path, seed = min(kept, key=lambda way: path_length_rad(way[2]))
    if phase == "approach":
        path = path[::-1].copy()
    return Transfer(phase, True, path, planner, seed, time.perf_counter() - t0, path_length_rad(raw_path),
                    path_length_rad(path))


def _found_ways(checker: MotionChecker, q_in: np.ndarray, q_out: np.ndarray, sampling: SamplingSettings,
                short_job: forked.Job) -> tuple[list[tuple], SampledPath, str | None]:
    """The first look's ways (planner, path from the node out, seed), the last sampling attempt, and why
    nothing is found (a clause; else None): the guided retreat's way and the short attempt's (``short_job``);
    where the guided retreat does not get out, restarts until the time limit and one short attempt more."""
    guided = _guided(checker, q_in, q_out)
    sampled = short_job.result()
    found = [] if guided is None else [("guided", guided, sampling.seed)]
    if guided is None and checker.follows and not sampled.found:  # restarts would not see the drift
        why = f"and neither the guided retreat nor a short {PLANNER} attempt found a way as the base drifts"
        return [], sampled, why
    if guided is None:
        # the restarts' first attempt is the short one, only longer: where that found a way it is the same
        sampled = sampled if sampled.found else connect(checker, q_out, q_in, sampling)
        if not sampled.found:
            more = f" to {sampled.seed}, {sampled.attempts} attempts" if sampled.attempts > 1 else ""
            return [], sampled, (f"the guided retreat does not get out, and {PLANNER} found no clear path in "
                                 f"{sampling.time_limit_s:g} s of CPU time (seed {sampling.seed}{more}, "
                                 f"{sampled.checks} configurations checked)")
        # a way found late by restarts tends to be long: one short attempt more, with the next seed
        again = connect(checker, q_out, q_in, replace(sampling, seed=sampled.seed + 1), max_attempts=1,
                        first_checks=SECOND_WAY_CHECKS)
        found.append((PLANNER, sampled.waypoints_rad[::-1].copy(), sampled.seed))  # node first
        sampled = again
    if sampled.found:
        found.append((PLANNER, sampled.waypoints_rad[::-1].copy(), sampled.seed))
    return found, sampled, None


def _shortened(checker: MotionChecker, found: list[tuple]) -> list[tuple]:
    """Every way ``found`` (planner, path from the node out, seed) shortened, at once (each in its own
    process): (planner, path, shortened path, seed), those not clear left out (:func:`_kept`)."""
    jobs = [start_simplify(checker, raw_path, s) for _, raw_path, s in found]
    kept = [(name, raw_path, _kept(checker, raw_path, job.result(), name == "guided"), s)
            for (name, raw_path, s), job in zip(found, jobs, strict=True)]
    return [way for way in kept if way[2] is not None]


def _more_ways(checker: MotionChecker, q_out: np.ndarray, q_in: np.ndarray, sampling: SamplingSettings,
               sampled: SampledPath, best_rad: float) -> list[tuple]:
    """The ways of a second look, as :func:`_shortened` gives them: the short attempts of the
    :data:`SECOND_LOOK_WAYS` seeds after ``sampled``'s, each shortened in its own child, no further where its
    first simplification leaves it :data:`SECOND_LOOK_GIVE_UP` times longer than the first look's shortest,
    ``best_rad``."""
    give_up_rad = SECOND_LOOK_GIVE_UP * best_rad
    jobs = [start_connect(checker, q_out, q_in, replace(sampling, seed=sampled.seed + 1 + k), max_attempts=1,
                          first_checks=SECOND_WAY_CHECKS, shorten_give_up_rad=give_up_rad)
            for k in range(SECOND_LOOK_WAYS)]
    kept = []
    for way in (job.result() for job in jobs):
        if way.found:
            raw_path = way.waypoints_rad[::-1].copy()
            short = way.shortened_rad[::-1].copy()
            kept.append((PLANNER, raw_path, _kept(checker, raw_path, short, False), way.seed))
    return [way for way in kept if way[2] is not None]


def _not_found(phase: str, planner: str, seed: int, t0: float, why: str, blocked_q_rad: np.ndarray) -> Transfer:
    """The transfer of ``phase`` not found, and why: ``blocked_q_rad`` (n,) the straight motion's first blocked
    sample, ``t0`` the start of its planning (time.perf_counter)."""
    return Transfer(phase, False, np.zeros((0, blocked_q_rad.size)), planner, seed, time.perf_counter() - t0,
                    float("nan"), float("nan"), why, blocked_q_rad=blocked_q_rad)


def _guided(checker: MotionChecker, q_node: np.ndarray, q_outside: np.ndarray) -> np.ndarray | None:
    """The guided retreat from the node to ``q_outside``, verified densely; None where it fails."""
    if checker.scene is None:
        return None
    try:
        found = retreat_path(checker.chain, checker.scene, q_node, checker.margin_m, q_outside=q_outside)
    except SolverError:
        return None
    return found.q_rad if found.ends == "line" and checker.first_blocked(found.q_rad) is None else None


def _kept(checker: MotionChecker, waypoints: np.ndarray, short: np.ndarray, verified: bool) -> np.ndarray | None:
    """``short`` (a simplification of ``waypoints``) where it is clear and shorter, else ``waypoints``; where
    the checker follows a drifting base (whose motions the planners check from one pose), either only where it
    is clear along its way, else None.  ``verified``: ``waypoints`` was checked by ``checker`` already (the
    guided retreat's, :func:`_guided`)."""
    shorter = path_length_rad(short) < path_length_rad(waypoints)
    if shorter and checker.first_blocked(short) is None:
        return short
    clear = verified or not checker.follows or checker.first_blocked(waypoints) is None
    return waypoints if clear else None


def time_transfer(checker: MotionChecker, transfer: Transfer, max_velocity_rad_s: float,
                  max_acceleration_rad_s2: float, sample_hz: float
                  ) -> tuple[TimedTrajectory | None, DenseCheck | None, str | None]:
    """The time-optimal trajectory along a found transfer's path, clear on its dense samples, and those; or
    None, None and why not.  Subdivided where the spline leaves the clear path (:data:`MAX_TIMING_ROUNDS`)."""
    step = TIMING_STEP_RAD
    why = None
    for _ in range(MAX_TIMING_ROUNDS + 1):
        vertices = subdivided(transfer.waypoints_rad, step)
        try:
            traj = time_parameterize(vertices, max_velocity_rad_s, max_acceleration_rad_s2, sample_hz, "toppra",
                                     options=TIMING_OPTIONS)
        except TimingError as exc:
            return None, None, f"the {transfer.phase}'s path could not be timed: {exc}"
        dense = dense_check(checker, traj, max_velocity_rad_s)
        ok = dense.clear(checker)
        if np.all(ok):
            return traj, dense, None
        k = int(np.argmin(ok))
        why = (f"the timed {transfer.phase} leaves the clear path at t = {dense.t_s[k]:.3f} s "
               f"({checker.describe(dense.q_rad[k])})")
        step /= 2.0
    return None, None, why


@dataclass(frozen=True)
class DenseCheck:
    """A timed trajectory on dense samples: ``t_s`` (K,), ``q_rad`` (K, n), ``clearance_m`` (K,) m."""

    t_s: np.ndarray
    q_rad: np.ndarray
    clearance_m: np.ndarray

    def clear(self, checker: MotionChecker) -> np.ndarray:
        """(K,) whether each sample is within the joint limits and clear by the margin."""
        inside = np.max(np.abs(self.q_rad), axis=1) <= checker.chain.joint_limit_rad + 1e-12
        return inside & (self.clearance_m >= checker.margin_m)


def dense_check(checker: MotionChecker, traj: TimedTrajectory, max_velocity_rad_s: float) -> DenseCheck:
    """The trajectory's rows and enough samples between them that no joint moves more than the check step."""
    grid = np.arange(traj.t_s[0], traj.t_s[-1], CHECK_STEP_RAD / max_velocity_rad_s)
    t = np.union1d(traj.t_s, grid)
    q = evaluate(traj, t)[0]
    return DenseCheck(t, q, checker.clearance_along(q))
