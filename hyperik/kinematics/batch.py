"""Many pose targets at once: :func:`solve_batch` and its self-checking :class:`BatchResult`.  With the search
on, all go through the compiled first pass in one call, each answer the one ``solve`` gives it alone."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.jit import work_clock
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import IKParameters, Target, row_norms
from hyperik.kinematics.problem import build_problem, first_pass_of
from hyperik.kinematics.result import POSITION_TOL_M, IKResult, pose_errors
from hyperik.kinematics.solver import answer_of, solve


@dataclass(frozen=True)
class BatchResult:
    """K answers: ``q_rad`` (K, n), NaN rows where unsolved; ``success``, ``attempts``, ``position_error_m``,
    ``direction_error_rad`` and ``solve_time_s`` (K,) (with the search on, the pass's time per target);
    ``wall_time_s`` the whole batch, compiling left out; ``results`` the K IKResults, built when asked for."""

    q_rad: np.ndarray
    success: np.ndarray
    attempts: np.ndarray
    position_error_m: np.ndarray
    direction_error_rad: np.ndarray
    solve_time_s: np.ndarray
    wall_time_s: float
    _result: Callable[[int], IKResult] = field(repr=False, compare=False)

    @classmethod
    def of(cls, results: list[IKResult], wall_time_s: float, dof: int) -> BatchResult:
        q = np.array([r.q_rad if r.success else np.full(dof, np.nan) for r in results]).reshape(len(results), dof)
        return cls(
            q, np.array([r.success for r in results], dtype=bool), np.array([r.attempts for r in results], dtype=int),
            np.array([r.position_error_m for r in results], dtype=float),
            np.array([r.direction_error_rad for r in results], dtype=float),
            np.array([r.solve_time_s for r in results], dtype=float), wall_time_s, results.__getitem__,
        )

    @cached_property
    def results(self) -> tuple[IKResult, ...]:
        return tuple(self._result(i) for i in range(len(self)))

    def __len__(self) -> int:
        return self.success.shape[0]

    @property
    def found(self) -> bool:
        """Every target solved."""
        return bool(np.all(self.success))

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.success)) if len(self) else 1.0

    def check(self, chain: Chain, p_base_tip: np.ndarray, k_base_tip: np.ndarray) -> float:
        """The largest position error (m) of the solved rows by forward kinematics; AssertionError where one
        misses its target by more than the IK tolerance."""
        worst = 0.0
        for i in np.flatnonzero(self.success):
            pos, _ = pose_errors(chain, Target(p_base_tip[i], k_base_tip[i]), self.q_rad[i])
            assert pos <= POSITION_TOL_M, f"target {i}: position error {pos:.3e} m"
            worst = max(worst, pos)
        return worst


def solve_batch(
    chain: Chain,
    p_base_tip: np.ndarray,
    k_base_tip: np.ndarray,
    params: IKParameters = IKParameters(),
    search: bool = True,
) -> BatchResult:
    """Solve K targets ``p_base_tip`` (K, 3) m, ``k_base_tip`` (K, 3) (non-zero), each as ``solve`` would."""
    t_start = work_clock()
    p, k_given, k = _checked_rows(p_base_tip, k_base_tip)
    count = p.shape[0]
    if not count or not search or params.root is not None:
        results = [solve(chain, Target(p[i], k_given[i]), params, search=search) for i in range(count)]
        return BatchResult.of(results, work_clock() - t_start, chain.dof)
    problem = build_problem(chain, params)
    answers = first_pass_of(p, k, None, problem, problem, True)
    per_target = (work_clock() - t_start) / count
    success = answers.outcome == Outcome.SOLVED
    return BatchResult(
        q_rad=np.where(success[:, None], answers.q, np.nan),
        success=success,
        attempts=answers.tried.astype(int),
        position_error_m=np.where(success, answers.check[:, 0], np.nan),
        direction_error_rad=np.where(success, answers.check[:, 1], np.nan),
        solve_time_s=np.full(count, per_target),
        wall_time_s=work_clock() - t_start,
        _result=lambda i: answer_of(chain, answers, i, per_target),
    )


def _checked_rows(p_base_tip: np.ndarray, k_base_tip: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p, k as given, unit k as :class:`Target` makes it) (K, 3), or raise naming the argument and row."""
    p = np.array(p_base_tip, dtype=float)
    k = np.array(k_base_tip, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInputError(f"p_base_tip: expected shape (K, 3), got {p.shape}")
    if k.shape != p.shape:
        raise InvalidInputError(f"k_base_tip: expected shape {p.shape} like p_base_tip, got {k.shape}")
    for name, rows in (("p_base_tip", p), ("k_base_tip", k)):
        bad = np.flatnonzero(~np.all(np.isfinite(rows), axis=1))
        if bad.size:
            raise InvalidInputError(f"{name}: row {bad[0]} must be a finite 3-vector, got {rows[bad[0]]}")
    norms = row_norms(k)
    zero = np.flatnonzero(norms < 1e-12)
    if zero.size:
        raise InvalidInputError(f"k_base_tip: row {zero[0]} must be a non-zero 3-vector")
    return p, k, k / norms[:, None]
