"""Sampling-based planning in joint space with OMPL: RRTConnect between two configurations and OMPL's path
simplification (shortcutting, vertex reduction, B-spline smoothing), both with the dense check of
:class:`hyperik.planning.motion_check.MotionChecker` as the validity test.  This is the only module of hyperik
that imports OMPL, and it imports it on first use.

Seeds: OMPL draws from one process-wide generator, which takes its seed (``ompl.util.RNG.setSeed``) only before
its first use in the process; later seeds are ignored, so a second plan in the same process (a test run, a
sweep worker's next case, a library user's loop) would continue the first's random numbers.  Every call here
therefore runs in a forked child process (:mod:`hyperik.forked`) in which OMPL's generator has not been used,
and seeds it there: the same problem and seed give the same path in any process, as long as the planner finds
it before its time limit.  The child imports nothing (OMPL is imported here first) and writes nothing, so it
forks while other Python threads run too (a Dask worker's, a test run's).  Where the process cannot fork (not
Linux) the call runs here, and its result is the same only in a fresh process.  OMPL takes a seed of 0 as 1, so
hyperik's seed s is OMPL's s + 1: every seed draws its own numbers.

Restarts: RRTConnect's time to a path in a narrow passage is heavy-tailed (on the same problem one seed finds
it in a second, another not in 30 s), so :func:`connect` spends its time limit on attempts of growing length,
each a fresh tree with the next seed (``seed``, ``seed + 1``, ...), and records the seed of the attempt that
found the path.  An attempt's length is counted in configurations checked (``FIRST_ATTEMPT_CHECKS``, then
twice the one before), not in seconds, so which attempt finds the path does not depend on the machine's
speed: the time limit only ends the last attempt.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hyperik import forked
from hyperik.errors import InvalidInputError, SolverError
from hyperik.planning.motion_check import CHECK_STEP_RAD, MotionChecker, path_length_rad

PLANNERS = ("RRTConnect",)
FIRST_ATTEMPT_CHECKS = 20_000  # configurations the first attempt may check; each further one twice as many
SHORTEN_ROUNDS = 3  # rounds of shortcuts after the first simplification, at most
SHORTCUT_ATTEMPTS = 400  # shortcuts tried in a round (a quarter of them in a row without gain end it)
SHORTEN_GAIN = 0.01  # a round that shortens the path by less than this fraction is the last (see simplify)


@dataclass(frozen=True)
class SamplingSettings:
    """How the sampling planner runs: ``planner`` (one of :data:`PLANNERS`), its ``time_limit_s``, the
    ``seed`` of OMPL's generator."""

    planner: str = "RRTConnect"
    time_limit_s: float = 30.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise InvalidInputError(f"planner: must be one of {', '.join(PLANNERS)}, got {self.planner!r}")
        limit = float(self.time_limit_s)
        if not np.isfinite(limit) or limit <= 0:
            raise InvalidInputError(f"time_limit_s: must be a positive number, got {self.time_limit_s!r}")
        object.__setattr__(self, "time_limit_s", limit)
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or not 0 < int(self.seed) + 1 <= 2**31:
            raise InvalidInputError(f"seed: must be a whole number in [0, 2^31 - 1), got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))


@dataclass(frozen=True)
class SampledPath:
    """What the planner found: ``found``, the path's ``waypoints_rad`` (W, n) (empty when not found), the
    planning time (s), the joint-path length (rad) before simplification, how many configurations the
    validity test measured, how many ``attempts`` were made and the ``seed`` of the last (the one that found
    the path)."""

    found: bool
    waypoints_rad: np.ndarray
    planning_time_s: float
    raw_length_rad: float
    checks: int
    attempts: int = 1
    seed: int = 0


def _ompl_seed(seed: int) -> int:
    """OMPL's seed for hyperik's ``seed`` (>= 0): one more, since OMPL takes a seed of 0 as 1 (and seeds 0 and 1
    would draw the same numbers)."""
    return int(seed) + 1


def _ompl():
    try:
        from ompl import base, geometric, util
    except ImportError as exc:  # pragma: no cover - ompl is a dependency
        raise SolverError(f"the sampling planner needs OMPL's Python bindings (pip install ompl): {exc}") from exc
    util.setLogLevel(util.LOG_NONE)
    return base, geometric, util


class _Space:
    """The joint space of ``checker``'s chain as an OMPL problem whose validity test is the checker's."""

    def __init__(self, checker: MotionChecker) -> None:
        base, geometric, _ = _ompl()
        self.base, self.geometric = base, geometric
        n = checker.chain.dof
        self.n = n
        self.space = base.RealVectorStateSpace(n)
        bounds = base.RealVectorBounds(n)
        bounds.setLow(-checker.chain.joint_limit_rad)
        bounds.setHigh(checker.chain.joint_limit_rad)
        self.space.setBounds(bounds)
        self.setup = geometric.SimpleSetup(self.space)
        buffer = np.empty((1, n))

        def valid(state) -> bool:
            for j in range(n):
                buffer[0, j] = state[j]
            return bool(checker.clear(buffer)[0])

        self._valid = valid  # kept alive as long as OMPL holds it
        self.setup.setStateValidityChecker(valid)
        self.info = self.setup.getSpaceInformation()
        self.info.setStateValidityCheckingResolution(CHECK_STEP_RAD / self.space.getMaximumExtent())
        self._motions = _motion_validator(base, self.info, checker, n)  # kept alive as OMPL holds it
        self.info.setMotionValidator(self._motions)

    def state(self, q: np.ndarray):
        s = self.space.allocState()
        for j in range(self.n):
            s[j] = float(q[j])
        return s

    def path(self, waypoints: np.ndarray):
        p = self.geometric.PathGeometric(self.info)
        for q in waypoints:
            p.append(self.state(q))
        return p

    def waypoints(self, path) -> np.ndarray:
        return np.array([[path.getState(i)[j] for j in range(self.n)] for i in range(path.getStateCount())])


def _motion_validator(base, info, checker: MotionChecker, n: int):
    """An OMPL motion validator that checks a whole edge in one call of ``checker.motion_clear``: its dense
    samples (no joint moving more than ``CHECK_STEP_RAD`` between two), certified where the clearance allows,
    both ends included (OMPL's own validator takes the first as valid and samples by the Euclidean norm)."""

    class Motions(base.MotionValidator):
        def __init__(self) -> None:
            super().__init__(info)
            self.a, self.b = np.empty(n), np.empty(n)

        def checkMotion(self, s1, s2) -> bool:
            a, b = self.a, self.b
            for j in range(n):
                a[j], b[j] = s1[j], s2[j]
            return checker.motion_clear(a, b)

    return Motions()


def connect(checker: MotionChecker, q_start_rad: np.ndarray, q_goal_rad: np.ndarray,
            settings: SamplingSettings, max_attempts: int | None = None,
            first_checks: int | None = None) -> SampledPath:
    """A clear joint path from ``q_start_rad`` to ``q_goal_rad`` (n,) rad by ``settings.planner`` within its
    time limit, by restarts (see the module; at most ``max_attempts`` of them where given, the first checking
    at most ``first_checks`` configurations, :data:`FIRST_ATTEMPT_CHECKS` unless given), not yet simplified; both ends must be clear (the caller checks
    them).  Runs in a forked child (see the module)."""
    return start_connect(checker, q_start_rad, q_goal_rad, settings, max_attempts, first_checks).result()


def start_connect(checker: MotionChecker, q_start_rad: np.ndarray, q_goal_rad: np.ndarray,
                  settings: SamplingSettings, max_attempts: int | None = None,
                  first_checks: int | None = None) -> forked.Job:
    """:func:`connect` started in its forked child: the job's ``result()`` is its :class:`SampledPath` (the
    same, whatever this process does meanwhile)."""
    _ompl()  # imported here, not in the child
    return forked.start(lambda: _connect(checker, q_start_rad, q_goal_rad, settings, max_attempts, first_checks),
                        with_threads=True)


def _connect(checker: MotionChecker, q_start_rad: np.ndarray, q_goal_rad: np.ndarray,
             settings: SamplingSettings, max_attempts: int | None, first_checks: int | None) -> SampledPath:
    base, _, util = _ompl()
    space = _Space(checker)
    checks0 = checker.checks
    t0 = time.perf_counter()
    deadline = t0 + settings.time_limit_s
    budget, attempts, seed = first_checks or FIRST_ATTEMPT_CHECKS, 0, settings.seed
    while attempts == 0 or (time.perf_counter() < deadline and (max_attempts is None or attempts < max_attempts)):
        seed = settings.seed + attempts
        attempts += 1
        util.RNG.setSeed(_ompl_seed(seed))
        space.setup.clear()
        space.setup.setStartAndGoalStates(space.state(q_start_rad), space.state(q_goal_rad))
        space.setup.setPlanner(space.geometric.RRTConnect(space.info))
        end_checks = checker.checks + budget

        def done(end_checks: int = end_checks) -> bool:
            return checker.checks >= end_checks or time.perf_counter() >= deadline

        space.setup.solve(base.PlannerTerminationCondition(done))
        if space.setup.haveExactSolutionPath():
            waypoints = space.waypoints(space.setup.getSolutionPath())
            waypoints[0], waypoints[-1] = q_start_rad, q_goal_rad
            return SampledPath(True, waypoints, time.perf_counter() - t0, path_length_rad(waypoints),
                               checker.checks - checks0, attempts, seed)
        budget *= 2
    return SampledPath(False, np.zeros((0, space.n)), time.perf_counter() - t0, float("nan"),
                       checker.checks - checks0, attempts, seed)


def simplify(checker: MotionChecker, waypoints_rad: np.ndarray, seed: int) -> np.ndarray:
    """OMPL's simplification of the clear path through ``waypoints_rad`` (W, n), its ends kept exactly; the
    result is clear by the same test.  ``PathSimplifier.simplifyMax`` (shortcuts, fewer vertices, smoothing),
    then rounds of further shortcuts (:data:`SHORTCUT_ATTEMPTS` partial shortcuts and vertex reductions, and
    ``simplifyMax`` again) while a round shortens the path by more than :data:`SHORTEN_GAIN` of its length, at
    most :data:`SHORTEN_ROUNDS`: one ``simplifyMax`` leaves a sampled path far from the shortest its shortcuts
    can reach (on the truss mission's approach, 4.35 rad where a round more gives 3.91), while a round whose
    ``simplifyMax`` smooths a long path costs 0.04-0.15 s for a gain of a few tenths of a per cent (the thread
    mission's approach, 40 DOF: its third round took 0.20 s for 0.2%).  Runs in a forked child (see the
    module)."""
    return start_simplify(checker, waypoints_rad, seed).result()


def start_simplify(checker: MotionChecker, waypoints_rad: np.ndarray, seed: int) -> forked.Job:
    """:func:`simplify` started in its forked child: the job's ``result()`` is the simplified path."""
    _ompl()  # imported here, not in the child
    return forked.start(lambda: _simplify(checker, waypoints_rad, seed), with_threads=True)


def _simplify(checker: MotionChecker, waypoints_rad: np.ndarray, seed: int) -> np.ndarray:
    _, _, util = _ompl()
    space = _Space(checker)
    util.RNG.setSeed(_ompl_seed(seed))
    space.info.setup()
    path = space.path(np.asarray(waypoints_rad, dtype=float))
    simplifier = space.geometric.PathSimplifier(space.info)
    simplifier.simplifyMax(path)
    for _ in range(SHORTEN_ROUNDS):
        before = path.length()
        simplifier.partialShortcutPath(path, SHORTCUT_ATTEMPTS, SHORTCUT_ATTEMPTS // 4)
        simplifier.reduceVertices(path, SHORTCUT_ATTEMPTS, SHORTCUT_ATTEMPTS // 4)
        simplifier.simplifyMax(path)
        if path.length() > before * (1.0 - SHORTEN_GAIN):
            break
    out = space.waypoints(path)
    out[0], out[-1] = waypoints_rad[0], waypoints_rad[-1]
    return out
