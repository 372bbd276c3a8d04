"""Sampling-based planning in joint space with OMPL (the one module that imports it, on first use):
RRTConnect between two configurations and OMPL's path simplification, both with the dense check of
:class:`hyperik.planning.motion_check.MotionChecker` as the validity test.

Seeds: OMPL's process-wide generator takes its seed only before its first use in the process, so every call
here runs in a forked child (:mod:`hyperik.forked`) in which it has not been used, and seeds it there: the
same problem and seed give the same path in any process (where the process cannot fork, only in a fresh one).
OMPL takes a seed of 0 as 1, so hyperik's seed s is OMPL's s + 1.

Restarts: RRTConnect's time to a path in a narrow passage is heavy-tailed, so :func:`connect` spends its time
limit on attempts of growing length, each a fresh tree with the next seed, and records the seed that found the
path.  An attempt's length is counted in configurations checked (``FIRST_ATTEMPT_CHECKS``, then twice the one
before), not in seconds, so which attempt finds the path does not depend on the machine's speed; the limit is the
child's CPU time, so a machine busy with other work waits longer but finds the same path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hyperik import forked
from hyperik.errors import InvalidInputError, SolverError
from hyperik.planning.motion_check import CHECK_STEP_RAD, MotionChecker

PLANNER = "RRTConnect"
FIRST_ATTEMPT_CHECKS = 20_000  # configurations the first attempt may check; each further one twice as many
SHORTEN_ROUNDS = 3  # rounds of shortcuts after the first simplification, at most
SHORTCUT_ATTEMPTS = 400  # shortcuts tried in a round (a quarter of them in a row without gain end it)
SHORTEN_GAIN = 0.01  # a round that shortens the path by less than this fraction is the last (see simplify)


@dataclass(frozen=True)
class SamplingSettings:
    """How the sampling planner (:data:`PLANNER`) runs: ``time_limit_s`` (CPU s of its process), ``seed``."""

    time_limit_s: float = 30.0
    seed: int = 0

    def __post_init__(self) -> None:
        limit = float(self.time_limit_s)
        if not np.isfinite(limit) or limit <= 0:
            raise InvalidInputError(f"time_limit_s: must be a positive number, got {self.time_limit_s!r}")
        object.__setattr__(self, "time_limit_s", limit)
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or not 0 < int(self.seed) + 1 <= 2**31:
            raise InvalidInputError(f"seed: must be a whole number in [0, 2^31 - 1), got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))


@dataclass(frozen=True)
class SampledPath:
    """What the planner found: the path's ``waypoints_rad`` (W, n) (empty when not found), the configurations
    checked, the ``attempts`` and the ``seed`` of the last; ``shortened_rad`` (V, n) that path simplified
    (:func:`simplify`'s steps, in the same child), where the call asked for it."""

    found: bool
    waypoints_rad: np.ndarray
    checks: int
    attempts: int
    seed: int
    shortened_rad: np.ndarray | None = None  # where asked for: the path simplified in the same child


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
        self.geometric = geometric
        self.n = n = checker.chain.dof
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
        info = self.info

        class Motions(base.MotionValidator):
            """A whole edge, both ends included, in one ``checker.motion_clear`` (OMPL's own validator takes
            the first end as valid and samples by the Euclidean norm)."""

            def __init__(self) -> None:
                super().__init__(info)
                self.a, self.b = np.empty(n), np.empty(n)
                self.test = checker.edge_test(self.a, self.b)

            def checkMotion(self, s1, s2) -> bool:
                a, b = self.a, self.b
                for j in range(n):
                    a[j], b[j] = s1[j], s2[j]
                return self.test()

        self._motions = Motions()  # kept alive as long as OMPL holds it
        self.info.setMotionValidator(self._motions)

    def state(self, q: np.ndarray):
        s = self.space.allocState()
        for j in range(self.n):
            s[j] = float(q[j])
        return s

    def waypoints(self, path) -> np.ndarray:
        return np.array([[path.getState(i)[j] for j in range(self.n)] for i in range(path.getStateCount())])

    def simplified(self, waypoints_rad: np.ndarray, give_up_rad: float = np.inf) -> np.ndarray:
        """The clear path through ``waypoints_rad`` (W, n) simplified (:func:`simplify`), its ends kept; as the
        first ``simplifyMax`` leaves it where that is longer than ``give_up_rad`` (a way that would not be
        kept)."""
        path = self.geometric.PathGeometric(self.info)
        for q in np.asarray(waypoints_rad, dtype=float):
            path.append(self.state(q))
        simplifier = self.geometric.PathSimplifier(self.info)
        simplifier.simplifyMax(path)
        for _ in range(SHORTEN_ROUNDS if path.length() <= give_up_rad else 0):
            before = path.length()
            simplifier.partialShortcutPath(path, SHORTCUT_ATTEMPTS, SHORTCUT_ATTEMPTS // 4)
            simplifier.reduceVertices(path, SHORTCUT_ATTEMPTS, SHORTCUT_ATTEMPTS // 4)
            simplifier.simplifyMax(path)
            if path.length() > before * (1.0 - SHORTEN_GAIN):
                break
        out = self.waypoints(path)
        out[0], out[-1] = waypoints_rad[0], waypoints_rad[-1]
        return out


def connect(checker: MotionChecker, q_start_rad: np.ndarray, q_goal_rad: np.ndarray,
            settings: SamplingSettings, max_attempts: int | None = None,
            first_checks: int | None = None) -> SampledPath:
    """A clear joint path between the clear ends ``q_start_rad``, ``q_goal_rad`` (n,) by restarts, forked."""
    return start_connect(checker, q_start_rad, q_goal_rad, settings, max_attempts, first_checks).result()


def start_connect(checker: MotionChecker, q_start_rad: np.ndarray, q_goal_rad: np.ndarray,
                  settings: SamplingSettings, max_attempts: int | None = None,
                  first_checks: int | None = None, shorten_give_up_rad: float | None = None) -> forked.Job:
    """:func:`connect` started in its forked child: the job's ``result()`` is its :class:`SampledPath`;
    ``shorten_give_up_rad``: the path found is also simplified there, on the generator as the planner left it
    (one child, not two), its later rounds left out where the first leaves it longer than this (rad;
    :meth:`_Space.simplified`); None: not simplified."""
    _ompl()  # imported here, not in the child
    checker.load_kernels()  # (and the checks' kernels loaded: OMPL's edge check runs only in the children)

    def child() -> SampledPath:
        base, _, util = _ompl()
        space = _Space(checker)
        checks0 = checker.checks
        deadline = time.process_time() + settings.time_limit_s
        budget, attempts, seed = first_checks or FIRST_ATTEMPT_CHECKS, 0, settings.seed
        while attempts == 0 or (time.process_time() < deadline
                                and (max_attempts is None or attempts < max_attempts)):
            seed = settings.seed + attempts
            attempts += 1
            util.RNG.setSeed(int(seed) + 1)  # OMPL takes a seed of 0 as 1
            space.setup.clear()
            space.setup.setStartAndGoalStates(space.state(q_start_rad), space.state(q_goal_rad))
            space.setup.setPlanner(space.geometric.RRTConnect(space.info))
            end_checks = checker.checks + budget

            def done(end_checks: int = end_checks) -> bool:
                return checker.checks >= end_checks or time.process_time() >= deadline

            space.setup.solve(base.PlannerTerminationCondition(done))
            if space.setup.haveExactSolutionPath():
                waypoints = space.waypoints(space.setup.getSolutionPath())
                waypoints[0], waypoints[-1] = q_start_rad, q_goal_rad
                give_up = shorten_give_up_rad
                shortened = None if give_up is None else space.simplified(waypoints, give_up)
                return SampledPath(True, waypoints, checker.checks - checks0, attempts, seed, shortened)
            budget *= 2
        return SampledPath(False, np.zeros((0, space.n)), checker.checks - checks0, attempts, seed)

    return forked.start(child, with_threads=True)


def simplify(checker: MotionChecker, waypoints_rad: np.ndarray, seed: int) -> np.ndarray:
    """OMPL's simplification of the clear path through ``waypoints_rad`` (W, n), its ends kept, in a forked
    child: ``simplifyMax``, then rounds of partial shortcuts, vertex reductions and ``simplifyMax`` while one
    gains more than :data:`SHORTEN_GAIN` (one ``simplifyMax`` left the truss approach at 4.35 rad where a
    round more gives 3.91; a late round costs 0.04-0.2 s for a few tenths of a per cent)."""
    return start_simplify(checker, waypoints_rad, seed).result()


def start_simplify(checker: MotionChecker, waypoints_rad: np.ndarray, seed: int) -> forked.Job:
    """:func:`simplify` started in its forked child: the job's ``result()`` is the simplified path."""
    _ompl()  # imported here, not in the child
    checker.load_kernels()

    def child() -> np.ndarray:
        _, _, util = _ompl()
        space = _Space(checker)
        util.RNG.setSeed(int(seed) + 1)
        space.info.setup()
        return space.simplified(waypoints_rad)

    return forked.start(child, with_threads=True)
