"""Many pose targets at once: :func:`solve_batch` and its self-checking :class:`BatchResult`.

With the search on and no root named, the targets' first passes (:func:`hyperik.kinematics.first_pass.batch_first_pass`)
run in one compiled call and their answers are verified together by forward kinematics; only the targets it
leaves unsolved go through :func:`hyperik.kinematics.solver.solve` one by one (the second pass, or the reason of a failure).
The answers are those :func:`hyperik.kinematics.solver.solve` gives for each target alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, tip_errors
from hyperik.kinematics.first_pass import run_batch_first_pass
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.parameters import row_norms
from hyperik.kinematics.result import DIRECTION_TOL_RAD, POSITION_TOL_M, IKResult, pose_errors
from hyperik.kinematics.solver import IKParameters, Target, first_pass_result, solve


@dataclass(frozen=True)
class BatchResult:
    """K answers.  ``q_rad`` (K, n) holds NaN rows where a target was not solved; ``success``, ``attempts``,
    ``position_error_m``, ``direction_error_rad`` and ``solve_time_s`` are (K,) (for the targets solved in the
    compiled pass, ``solve_time_s`` is that pass's time per target); ``wall_time_s`` is the whole batch.
    ``results`` gives the K :class:`hyperik.kinematics.result.IKResult` (built when first asked for)."""

    q_rad: np.ndarray
    success: np.ndarray
    attempts: np.ndarray
    position_error_m: np.ndarray
    direction_error_rad: np.ndarray
    solve_time_s: np.ndarray
    wall_time_s: float
    _build: dict[int, IKResult] = field(default_factory=dict, repr=False, compare=False)
    _first: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        k = self.success.shape[0]
        if self.q_rad.ndim != 2 or self.q_rad.shape[0] != k:
            raise InvalidInputError(f"q_rad: expected shape ({k}, n), got {self.q_rad.shape}")
        for name in ("success", "attempts", "position_error_m", "direction_error_rad", "solve_time_s"):
            if getattr(self, name).shape != (k,):
                raise InvalidInputError(f"{name}: expected shape ({k},), got {getattr(self, name).shape}")

    @cached_property
    def results(self) -> tuple[IKResult, ...]:
        """The K results: the ones the full search made, and (built now) those of the compiled first pass."""
        return tuple(self._build[i] if i in self._build else self._first(i) for i in range(len(self)))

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
    length but zero), each as :func:`hyperik.kinematics.solver.solve` would with the same ``params``."""
    t_start = time.perf_counter()
    p, k_given, k = _checked_rows(p_base_tip, k_base_tip)
    count = p.shape[0]
    q = np.full((count, chain.dof), np.nan)
    success = np.zeros(count, dtype=bool)
    attempts = np.zeros(count, dtype=int)
    pos_err = np.full(count, np.nan)
    dir_err = np.full(count, np.nan)
    times = np.full(count, np.nan)
    build: dict[int, IKResult] = {}
    first: Any = None
    good = np.zeros(count, dtype=bool)
    layout = Layout(chain.n_ujoints)
    if count and search and params.root is None and layout.n_groups >= 1:
        t0 = time.perf_counter()
        done, knobs, qs, pts, deltas, coeffs, tried, checks, psi_all, rho = run_batch_first_pass(chain, params, p, k)
        err_p, err_k = _tip_errors(chain, qs, p, k)
        good = done & (err_p <= POSITION_TOL_M) & (err_k <= DIRECTION_TOL_RAD)
        good &= np.all(np.abs(np.nan_to_num(qs, nan=np.inf)) <= chain.joint_limit_rad, axis=1)
        per_target = (time.perf_counter() - t0) / count
        q[good], success[good], attempts[good] = qs[good], True, tried[good]
        pos_err[good], dir_err[good], times[good] = err_p[good], err_k[good], per_target

        def first(i: int) -> IKResult:
            return first_pass_result(
                chain, params, knobs[i], int(tried[i]), psi_all[i], rho[i], float(deltas[i]), coeffs[i], qs[i],
                pts[i], float(err_p[i]), float(err_k[i]), float(checks[i, 2]), per_target,
            )

    for i in np.flatnonzero(~good):
        r = solve(chain, Target(p[i], k_given[i]), params, search=search)
        build[int(i)] = r
        success[i], attempts[i], times[i] = r.success, r.attempts, r.solve_time_s
        pos_err[i], dir_err[i] = r.position_error_m, r.direction_error_rad
        if r.success:
            q[i] = r.q_rad
    return BatchResult(q, success, attempts, pos_err, dir_err, times, time.perf_counter() - t_start, build, first)


def _checked_rows(p_base_tip: np.ndarray, k_base_tip: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(end points (K, 3), end directions as given (K, 3), unit end directions (K, 3)), or raise naming the
    argument, the row and the problem; the unit directions are those :class:`hyperik.kinematics.solver.Target` makes."""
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


def _tip_errors(chain: Chain, q: np.ndarray, p: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and direction (rad) errors (K,) of the end frames of ``q`` (K, n) (NaN rows give inf):
    the library's forward kinematics on every answer at once."""
    ok = np.all(np.isfinite(q), axis=1)
    err_p = np.full(q.shape[0], np.inf)
    err_k = np.full(q.shape[0], np.inf)
    if np.any(ok):
        err_p[ok], err_k[ok] = tip_errors(
            np.ascontiguousarray(q[ok]), chain.dh_alpha_rad, chain.dh_a_m, np.ascontiguousarray(p[ok]),
            np.ascontiguousarray(k[ok]),
        )
    return err_p, err_k
