"""The approach and the retreat: a clear joint path between a configuration the user gives (the stowed arm)
and the mission's first or last node, then its timing.

A transfer is planned from the outside configuration to the node (a retreat is the reverse of that), clear on
the dense check (:mod:`hyperik.planning.motion_check`):

1. ``direct``: the straight joint motion, where it is clear; otherwise
2. ``guided``: the arm led out of the structure along its own body and on to the outside configuration by
   resolved-rate steps that hold the clearance (:mod:`hyperik.planning.retreat`), deterministic; and
3. ``RRTConnect``: OMPL's planner in joint space (:mod:`hyperik.planning.sampling`), seeded, from the outside
   configuration towards the node: one short attempt (:data:`SECOND_WAY_CHECKS`) while the guided retreat
   is led out; where that does not get out, attempts until the time limit (the short one was their first)
   and then one short attempt more with the next seed.

Each path found is shortened by OMPL's simplification (shortcuts, fewer vertices) where that keeps it clear and
makes it shorter (all at once), and the shortest is kept (the guided one where they are as long).  The sampling
work runs in forked child processes (:mod:`hyperik.planning.sampling`), beside the guided retreat: the answer
is the same as one after the other.  The kept path is
subdivided so that the timing's spline through its vertices stays near the straight pieces,
and timed by toppra under the mission's joint limits (:func:`hyperik.planning.timing.time_parameterize`); the
timed curve is checked densely again and subdivided further where the spline leaves the clear path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from hyperik.errors import SolverError
from hyperik.planning.motion_check import CHECK_STEP_RAD, MotionChecker, path_length_rad, segment_samples
from hyperik.planning.retreat import retreat_path
from hyperik.planning.sampling import SamplingSettings, connect, start_connect, start_simplify
from hyperik.planning.timing import TimingError, TimingOptions, time_parameterize
from hyperik.planning.trajectory import TimedTrajectory, evaluate

PHASES = ("approach", "retreat")
TIMING_STEP_RAD = float(np.radians(3.0))  # the largest joint motion between two vertices the timing is given
MAX_TIMING_ROUNDS = 4  # subdivisions of the vertices where the timed curve leaves the clear path
TIMING_OPTIONS = TimingOptions(gridpoints_per_segment=10)  # the vertices are close: fewer gridpoints each
PLANNING_ALLOWANCE_M = 0.002  # planned with the margin this much larger, the timed path may cut its corners
PLANNING_LIMIT_ALLOWANCE_RAD = float(np.radians(0.5))  # and the joint limits this much narrower
# configurations the sampling planner may check for a second way where the guided retreat found one: on the
# generated approaches of benchmarks/approach.py its single attempt needs a median of about 4,000
SECOND_WAY_CHECKS = 5_000


@dataclass(frozen=True)
class Transfer:
    """A planned approach or retreat.

    ``waypoints_rad`` (W, n) the clear joint path, from the first configuration of the phase to its last (the
    user's start then node 0, or the last node then the user's end); ``planner`` which step found it
    (``direct``, ``guided`` or ``RRTConnect``) and ``seed`` the seed of the sampling planner's attempt that
    found it (:func:`hyperik.planning.sampling.connect`; the mission's seed otherwise); ``planning_time_s`` the time to
    find and shorten it; ``raw_length_rad`` the joint-path length as found and ``path_length_rad`` after the
    shortening (rad, the sum of the Euclidean norms of the joint steps).  ``found`` False: ``reason`` says what
    blocked it and ``blocked_q_rad`` (n,) is the first configuration of the straight motion that is not
    clear.  ``trajectory`` is the timed path (None until timed or when timing failed), ``dense`` its dense
    samples (:func:`time_transfer`).
    """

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


def plan_transfer(checker: MotionChecker, phase: str, q_outside_rad: np.ndarray, q_node_rad: np.ndarray,
                  sampling: SamplingSettings) -> Transfer:
    """A clear joint path between the user's configuration ``q_outside_rad`` and the node's ``q_node_rad`` (n,)
    rad: from the first to the second for the approach, the other way for the retreat.  Both ends must be
    clear (the mission's check and the node's solve see to that).  The path is kept from the node outwards
    (the guided retreat leads that way; the sampling planner's path, found from the outside in, is turned
    round) and turned round for the approach."""
    t0 = time.perf_counter()
    q_out = np.asarray(q_outside_rad, dtype=float)
    q_in = np.asarray(q_node_rad, dtype=float)
    straight = np.array([q_in, q_out])
    seed = sampling.seed
    blocked = checker.first_blocked(straight)
    if blocked is None:
        path, planner, raw = straight, "direct", path_length_rad(straight)
    else:
        # from the outside in: on the benchmark's generated problems RRTConnect found paths from the outside
        # configuration to the node where it found none the other way in 30 s (benchmarks/README.md).  One short
        # attempt runs (in its own process) while the guided retreat is led out: a second way that may be
        # shorter, or the first of the restarts where the guided retreat does not get out
        short_job = start_connect(checker, q_out, q_in, sampling, max_attempts=1, first_checks=SECOND_WAY_CHECKS)
        guided = _guided(checker, q_in, q_out)
        sampled = short_job.result()
        found = [] if guided is None else [("guided", guided, seed)]  # (planner, path from the node out, seed)
        if guided is None:
            # the restarts' first attempt is the short one, only longer: where that found a way it is the same
            sampled = sampled if sampled.found else connect(checker, q_out, q_in, sampling)
            if not sampled.found:
                return Transfer(
                    phase, False, np.zeros((0, q_out.size)), sampling.planner, sampling.seed,
                    time.perf_counter() - t0, float("nan"), float("nan"),
                    f"the straight joint motion is blocked ({blocked.why}), the guided retreat does not get "
                    f"out, and {sampling.planner} found no clear path in {sampling.time_limit_s:g} s (seed "
                    f"{sampling.seed}{_more(sampled.attempts, sampled.seed)}, {sampled.checks} configurations "
                    "checked)",
                    blocked_q_rad=blocked.q_rad,
                )
            # a way found late by restarts tends to be long: one short attempt more, with the next seed
            again = connect(checker, q_out, q_in, replace(sampling, seed=sampled.seed + 1), max_attempts=1,
                            first_checks=SECOND_WAY_CHECKS)
            found.append((sampling.planner, sampled.waypoints_rad[::-1].copy(), sampled.seed))  # node first
            sampled = again
        if sampled.found:
            found.append((sampling.planner, sampled.waypoints_rad[::-1].copy(), sampled.seed))
        # every way shortened, at once (each in its own process); the shortest kept, the first where as long
        jobs = [start_simplify(checker, raw_path, s) for _, raw_path, s in found]
        best = None
        for (name, raw_path, s), job in zip(found, jobs):
            short = _kept(checker, raw_path, job.result())
            if best is None or path_length_rad(short) < path_length_rad(best[2]):
                best = (name, raw_path, short, s)
        planner, raw_path, path, seed = best
        raw = path_length_rad(raw_path)
    if phase == "approach":
        path = path[::-1].copy()
    return Transfer(phase, True, path, planner, seed, time.perf_counter() - t0, raw, path_length_rad(path))


def _more(attempts: int, last_seed: int) -> str:
    return f" to {last_seed}, {attempts} attempts" if attempts > 1 else ""


def _guided(checker: MotionChecker, q_node: np.ndarray, q_outside: np.ndarray) -> np.ndarray | None:
    """The retreat from the node to ``q_outside`` by :func:`hyperik.planning.retreat.retreat_path`, verified on
    the dense check; None where it stalls or does not reach ``q_outside``."""
    if checker.scene is None:
        return None
    try:
        found = retreat_path(checker.chain, checker.scene, q_node, checker.margin_m, q_outside=q_outside)
    except SolverError:
        return None
    if found.ends != "line" or checker.first_blocked(found.q_rad) is not None:
        return None
    return found.q_rad


def _kept(checker: MotionChecker, waypoints: np.ndarray, short: np.ndarray) -> np.ndarray:
    """``short`` (a simplification of the clear path ``waypoints``) where it is clear on the dense check and
    shorter, else the path."""
    if path_length_rad(short) < path_length_rad(waypoints) and checker.first_blocked(short) is None:
        return short
    return waypoints


def subdivided(waypoints_rad: np.ndarray, step_rad: float) -> np.ndarray:
    """The vertices (V, n) of the same piecewise-straight path with none of its joints moving more than
    ``step_rad`` between two of them (the given vertices kept)."""
    w = np.asarray(waypoints_rad, dtype=float)
    pieces = [segment_samples(w[i], w[i + 1], step_rad)[:-1] for i in range(len(w) - 1)]
    return np.concatenate([*pieces, w[-1:]])


def time_transfer(checker: MotionChecker, transfer: Transfer, max_velocity_rad_s: float,
                  max_acceleration_rad_s2: float, sample_hz: float
                  ) -> tuple[TimedTrajectory | None, DenseCheck | None, str | None]:
    """The time-optimal trajectory along a found transfer's path, at rest at both ends, clear on dense
    samples, and those samples; or None, None and why not.  Where toppra's spline between the vertices leaves the clear path, the
    vertices there are subdivided (at most :data:`MAX_TIMING_ROUNDS` times)."""
    step = TIMING_STEP_RAD
    n = transfer.waypoints_rad.shape[1]
    why = None
    for _ in range(MAX_TIMING_ROUNDS + 1):
        vertices = subdivided(transfer.waypoints_rad, step)
        try:
            traj = time_parameterize(vertices, np.full(n, max_velocity_rad_s), np.full(n, max_acceleration_rad_s2),
                                     sample_hz, "toppra", options=TIMING_OPTIONS)
        except TimingError as exc:
            return None, None, f"the {transfer.phase}'s path could not be timed: {exc}"
        dense = dense_check(checker, traj, max_velocity_rad_s)
        ok = dense.clear(checker)
        if np.all(ok):
            return traj, dense, None
        k = int(np.argmin(ok))
        why = f"the timed {transfer.phase} leaves the clear path at t = {dense.t_s[k]:.3f} s ({checker.describe(dense.q_rad[k])})"
        step /= 2.0
    return None, None, why


@dataclass(frozen=True)
class DenseCheck:
    """A timed trajectory on dense samples: times ``t_s`` (K,), joints ``q_rad`` (K, n), clearance ``clearance_m``
    (K,) m."""

    t_s: np.ndarray
    q_rad: np.ndarray
    clearance_m: np.ndarray

    def clear(self, checker: MotionChecker) -> np.ndarray:
        """(K,) whether each sample is within the joint limits and clear by the checker's margin."""
        inside = np.max(np.abs(self.q_rad), axis=1) <= checker.chain.joint_limit_rad + 1e-12
        return inside & (self.clearance_m >= checker.margin_m)


def dense_check(checker: MotionChecker, traj: TimedTrajectory, max_velocity_rad_s: float) -> DenseCheck:
    """The trajectory's rows and enough samples between them that no joint moves more than the check step."""
    grid = np.arange(traj.t_s[0], traj.t_s[-1], CHECK_STEP_RAD / max_velocity_rad_s)
    t = np.union1d(traj.t_s, grid)
    q = evaluate(traj, t)[0]
    return DenseCheck(t, q, checker.clearance(q))
