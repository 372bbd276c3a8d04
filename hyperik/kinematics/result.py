"""Inverse-kinematics results that check themselves: a success only where forward kinematics puts the end
point within 1e-9 m and the end direction within 1e-9 rad of the target, every joint inside its limits."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.kinematics.attempt import DIRECTION_TOL_RAD, POSITION_TOL_M
from hyperik.kinematics.chain import Chain, pose_check
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import BackboneSetting, Target, trusted

Failure = Outcome  # why an attempt failed: an outcome other than SOLVED

MODAL = "modal"
MODAL_POLISH = "modal+polish"
MODAL_CLEARANCE = "modal+clearance"
JOINT_CLEARANCE = "joint+clearance"  # a random arm projected onto the pose and refined: every modal arm stayed blocked


@dataclass(frozen=True)
class SolvedParameters:
    """The parameters that describe one solution.

    ``psi_rad`` (G+1,) rad and ``rho`` (G+1,) in L: the G groups, then the tail group measured
    (:func:`hyperik.kinematics.arm_angles.group_parameters`); ``delta`` the rho shift, ``coefficients`` (a1,
    a2, a3, e_phi, e_mu), ``root`` their index in the order tried, ``backbone`` with its curve length.
    ``method``: ``modal``, ``modal+polish`` (the joint-space polish finished it; psi measured), or
    ``modal+clearance`` (the clearance refinement moved it; psi and rho measured, ``delta`` None).
    """

    psi_rad: np.ndarray
    rho: np.ndarray
    delta: float | None
    coefficients: np.ndarray
    root: int
    backbone: BackboneSetting
    method: str = MODAL

    @property
    def curve_length_m(self) -> float:
        return float(self.backbone.curve_length_m)

    def to_dict(self) -> dict[str, Any]:
        backbone = self.backbone.to_dict()
        return {
            "psi_rad": [_jsonable(x) for x in self.psi_rad],
            "rho": [_jsonable(x) for x in self.rho],
            "delta": self.delta,
            "curve_length_m": backbone.pop("curve_length_m"),
            "coefficients": [float(x) for x in self.coefficients],
            "root": self.root,
            **backbone,
            "method": self.method,
        }


def verification_problems(check: tuple[float, float, float], limit_rad: float) -> list[str]:
    """What an answer's check (position error m, direction error rad, largest |q_i| rad) finds wrong."""
    pos_err, dir_err, worst = (float(x) for x in check)
    problems = []
    if not pos_err <= POSITION_TOL_M:
        problems.append(f"position error {pos_err:.3e} m > {POSITION_TOL_M:g} m")
    if not dir_err <= DIRECTION_TOL_RAD:
        problems.append(f"direction error {dir_err:.3e} rad > {DIRECTION_TOL_RAD:g} rad")
    if not worst <= limit_rad:
        problems.append(f"a joint at {np.degrees(worst):.4f} deg exceeds the limit")
    return problems


def _jsonable(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


@dataclass(frozen=True)
class IKResult:
    """One IK answer.  ``success`` implies verified: errors within tolerance, joints in limits."""

    success: bool
    q_rad: np.ndarray | None
    position_error_m: float
    direction_error_rad: float
    failure: Outcome | None
    reason: str | None
    parameters: SolvedParameters | None
    p_base_points: np.ndarray | None = field(default=None, repr=False)
    solve_time_s: float = 0.0
    attempts: int = 1

    @classmethod
    def failed(cls, failure: Outcome, reason: str, attempts: int = 1, solve_time_s: float = 0.0) -> IKResult:
        """A failure; ``reason`` is what went wrong, prefixed here with the failure's label."""
        return cls(
            success=False, q_rad=None, position_error_m=float("nan"), direction_error_rad=float("nan"),
            failure=failure, reason=f"{failure.label}: {reason}", parameters=None, solve_time_s=solve_time_s,
            attempts=attempts,
        )

    @property
    def q_deg(self) -> np.ndarray | None:
        return None if self.q_rad is None else np.degrees(self.q_rad)


def pose_errors(chain: Chain, target: Target, q: np.ndarray) -> tuple[float, float]:
    """(position error m, direction error rad) of joint vector ``q`` (n,) against ``target``."""
    return _checked_errors(chain, target, q)[:2]


def _checked_errors(chain: Chain, target: Target, q: np.ndarray) -> tuple[float, float, float]:
    """(position error m, direction error rad, largest |q_i| rad) of one ``q`` (n,) by forward kinematics."""
    q = chain.check_joints(q)
    if q.ndim != 1:
        raise InvalidInputError(f"joints: expected {chain.dof} values, one joint vector, got shape {q.shape}")
    pos_err, dir_err, worst = pose_check(
        np.ascontiguousarray(q), chain.spec.alpha, chain.spec.a, target.p_base_tip, target.k_base_tip
    )
    return float(pos_err), float(dir_err), float(worst)


def verify(
    chain: Chain, target: Target, q: np.ndarray, parameters: SolvedParameters, points: np.ndarray | None = None
) -> IKResult:
    """The result of ``q`` (n,) checked by forward kinematics and the joint limits."""
    return checked_result(chain, q, _checked_errors(chain, target, q), parameters, points)


def checked_result(
    chain: Chain,
    q: np.ndarray,
    check: tuple[float, float, float],
    parameters: SolvedParameters,
    points: np.ndarray | None = None,
    attempts: int = 1,
    solve_time_s: float = 0.0,
) -> IKResult:
    """The result of ``q`` (n,) whose ``check`` (position error m, direction error rad, largest |q_i| rad)
    forward kinematics gave: a success only where all three are within the tolerances."""
    pos_err, dir_err, worst = float(check[0]), float(check[1]), float(check[2])
    ok = pos_err <= POSITION_TOL_M and dir_err <= DIRECTION_TOL_RAD and worst <= chain.joint_limit_rad
    reason = None if ok else f"{Outcome.VERIFY.label}: " + "; ".join(verification_problems(check, chain.joint_limit_rad))
    return trusted(
        IKResult, success=ok, q_rad=np.asarray(q, dtype=float), position_error_m=pos_err, direction_error_rad=dir_err,
        failure=None if ok else Outcome.VERIFY, reason=reason, parameters=parameters, p_base_points=points,
        solve_time_s=solve_time_s, attempts=attempts,
    )
