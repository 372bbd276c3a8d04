"""Many pose targets at once: :func:`solve_batch` and its self-checking :class:`BatchResult`.

The targets are solved one after another on the calling thread (each solve's hot loops are compiled); the
result stacks the answers into arrays and keeps every :class:`hyperik.result.IKResult`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hyperik.chain import Chain
from hyperik.errors import InvalidInputError
from hyperik.ik import IKParameters, Target, solve
from hyperik.result import POSITION_TOL_M, IKResult, pose_errors


@dataclass(frozen=True)
class BatchResult:
    """K answers.  ``q_rad`` (K, n) holds NaN rows where a target was not solved; ``success``, ``attempts``,
    ``position_error_m``, ``direction_error_rad`` and ``solve_time_s`` are (K,); ``results`` the K IKResults;
    ``wall_time_s`` the whole batch."""

    q_rad: np.ndarray
    success: np.ndarray
    attempts: np.ndarray
    position_error_m: np.ndarray
    direction_error_rad: np.ndarray
    solve_time_s: np.ndarray
    results: tuple[IKResult, ...]
    wall_time_s: float

    def __post_init__(self) -> None:
        k = len(self.results)
        if self.q_rad.ndim != 2 or self.q_rad.shape[0] != k:
            raise InvalidInputError(f"q_rad: expected shape ({k}, n), got {self.q_rad.shape}")
        for name in ("success", "attempts", "position_error_m", "direction_error_rad", "solve_time_s"):
            if getattr(self, name).shape != (k,):
                raise InvalidInputError(f"{name}: expected shape ({k},), got {getattr(self, name).shape}")

    @property
    def found(self) -> bool:
        """Every target solved."""
        return bool(np.all(self.success))

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.success)) if len(self.results) else 1.0

    def check(self, chain: Chain, p_base_tip: np.ndarray, k_base_tip: np.ndarray) -> float:
        """Re-run forward kinematics on every solved row against the targets; the largest position error (m).

        Raises AssertionError when a row marked solved misses its target by more than the IK tolerance."""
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
    """Solve K targets: end points ``p_base_tip`` (K, 3) m and end directions ``k_base_tip`` (K, 3) (any
    length but zero), each with :func:`hyperik.ik.solve` and the same ``params``."""
    p = np.asarray(p_base_tip, dtype=float)
    k = np.asarray(k_base_tip, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInputError(f"p_base_tip: expected shape (K, 3), got {p.shape}")
    if k.shape != p.shape:
        raise InvalidInputError(f"k_base_tip: expected shape {p.shape} like p_base_tip, got {k.shape}")
    t_start = time.perf_counter()
    results = tuple(solve(chain, Target(p[i], k[i]), params, search=search) for i in range(p.shape[0]))
    wall = time.perf_counter() - t_start
    q = np.full((len(results), chain.dof), np.nan)
    for i, r in enumerate(results):
        if r.success:
            q[i] = r.q_rad
    return BatchResult(
        q_rad=q,
        success=np.array([r.success for r in results], dtype=bool),
        attempts=np.array([r.attempts for r in results], dtype=int),
        position_error_m=np.array([r.position_error_m for r in results], dtype=float),
        direction_error_rad=np.array([r.direction_error_rad for r in results], dtype=float),
        solve_time_s=np.array([r.solve_time_s for r in results], dtype=float),
        results=results,
        wall_time_s=wall,
    )
