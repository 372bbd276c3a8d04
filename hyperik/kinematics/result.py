"""Inverse-kinematics results that check themselves.

A success is only ever reported after :func:`verify` has run forward kinematics on the joint angles and found
the end point within 1e-9 m and the end direction within 1e-9 rad of the target, every joint inside its limits.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.kinematics.arm_angles import group_parameters
from hyperik.kinematics.chain import Chain, pose_check

if TYPE_CHECKING:  # pragma: no cover
    from hyperik.kinematics.layout import Layout
    from hyperik.kinematics.solver import IKParameters, Target

POSITION_TOL_M = 1e-9
DIRECTION_TOL_RAD = 1e-9


class Failure(enum.Enum):
    """Why an IK attempt failed; ``rank`` orders them from the earliest stage to the latest."""

    OUT_OF_REACH = "out of reach"
    BACKBONE = "backbone"
    FIT = "fit"
    RHO = "rho"
    JOINT_LIMIT = "joint limit"
    VERIFY = "verification"

    @property
    def rank(self) -> int:
        return list(Failure).index(self)


@dataclass(frozen=True)
class SolvedParameters:
    """The parameters that describe one modal-method solution.

    ``psi_rad`` (N,) and ``rho`` (N,) (in L) hold the G set groups then one derived tail group: rho_N is the
    chord from the last backbone-fitted odd joint two links up the chain (to T where M is even), psi_N the arm
    angle of the joint between, both measured.  ``delta`` is the common rho shift, ``coefficients`` the five
    mode coefficients (a1, a2, a3, e_phi, e_mu), ``root`` their index in the order tried
    (:func:`hyperik.kinematics.modal.ordered_roots`).
    """

    psi_rad: np.ndarray
    rho: np.ndarray
    delta: float | None
    curve_length_m: float
    coefficients: np.ndarray
    root: int
    start_direction: tuple[float, float, float]
    roll_rad: float
    end_tangent_weight: float

    @classmethod
    def from_points(
        cls,
        psi: np.ndarray,
        points: np.ndarray | None,
        link_length_m: float,
        layout: Layout,
        delta: float | None,
        curve_length_m: float,
        coefficients: np.ndarray,
        root: int,
        params: IKParameters,
    ) -> SolvedParameters:
        psi = np.ascontiguousarray(psi, dtype=float)
        if points is None:
            psi_all, rho = np.append(psi, np.nan), np.full(layout.n_groups + 1, np.nan)
        else:
            psi_all, rho = group_parameters(np.ascontiguousarray(points, dtype=float), psi, layout.top, link_length_m)
        return cls.measured(psi_all, rho, delta, curve_length_m, coefficients, root, params)

    @classmethod
    def measured(
        cls,
        psi_all: np.ndarray,
        rho: np.ndarray,
        delta: float | None,
        curve_length_m: float,
        coefficients: np.ndarray,
        root: int,
        params: IKParameters,
    ) -> SolvedParameters:
        """From the arm's measured psi and rho (G+1,) each (:func:`hyperik.kinematics.arm_angles.group_parameters`)."""
        return cls(
            psi_rad=psi_all,
            rho=rho,
            delta=delta,
            curve_length_m=float(curve_length_m),
            coefficients=np.asarray(coefficients, dtype=float),
            root=int(root),
            start_direction=tuple(params.start_direction),
            roll_rad=float(params.roll_rad),
            end_tangent_weight=float(params.end_tangent_weight),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "psi_rad": [_jsonable(x) for x in self.psi_rad],
            "rho": [_jsonable(x) for x in self.rho],
            "delta": self.delta,
            "curve_length_m": self.curve_length_m,
            "coefficients": [float(x) for x in self.coefficients],
            "root": self.root,
            "start_direction": list(self.start_direction),
            "roll_rad": self.roll_rad,
            "end_tangent_weight": self.end_tangent_weight,
        }


def _jsonable(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


@dataclass(frozen=True)
class IKResult:
    """One IK answer.  ``success`` implies verified: errors within tolerance, joints in limits."""

    success: bool
    q_rad: np.ndarray | None
    position_error_m: float
    direction_error_rad: float
    failure: Failure | None
    reason: str | None
    parameters: SolvedParameters | None
    requested: IKParameters | None = None
    p_base_points: np.ndarray | None = field(default=None, repr=False)
    solve_time_s: float = 0.0
    attempts: int = 1

    @classmethod
    def failed(
        cls,
        failure: Failure,
        reason: str,
        requested: IKParameters,
        parameters: SolvedParameters | None = None,
    ) -> IKResult:
        return cls(
            success=False,
            q_rad=None,
            position_error_m=float("nan"),
            direction_error_rad=float("nan"),
            failure=failure,
            reason=f"{failure.value}: {reason}",
            parameters=parameters,
            requested=requested,
        )

    @property
    def q_deg(self) -> np.ndarray | None:
        return None if self.q_rad is None else np.degrees(self.q_rad)


def pose_errors(chain: Chain, target: Target, q: np.ndarray) -> tuple[float, float]:
    """(position error m, direction error rad) of joint vector ``q`` (n,) against ``target``."""
    pos_err, dir_err, _ = _checked_errors(chain, target, q)
    return pos_err, dir_err


def _checked_errors(chain: Chain, target: Target, q: np.ndarray) -> tuple[float, float, float]:
    """(position error m, direction error rad, largest |q_i| rad) by forward kinematics, or raise naming the
    problem with ``q``."""
    q = chain.check_joints(q)
    if q.ndim != 1:
        raise InvalidInputError(f"joints: expected {chain.dof} values, one joint vector, got shape {q.shape}")
    pos_err, dir_err, worst = pose_check(
        np.ascontiguousarray(q), chain.dh_alpha_rad, chain.dh_a_m, target.p_base_tip, target.k_base_tip
    )
    return float(pos_err), float(dir_err), float(worst)


def verify(
    chain: Chain,
    target: Target,
    q: np.ndarray,
    parameters: SolvedParameters,
    points: np.ndarray | None = None,
) -> IKResult:
    """Check ``q`` by forward kinematics and the joint limits; a success only if both hold."""
    pos_err, dir_err, worst = _checked_errors(chain, target, q)
    return checked_result(chain, q, pos_err, dir_err, worst, parameters, points)


def checked_result(
    chain: Chain,
    q: np.ndarray,
    pos_err: float,
    dir_err: float,
    worst: float,
    parameters: SolvedParameters,
    points: np.ndarray | None = None,
    attempts: int = 1,
    solve_time_s: float = 0.0,
) -> IKResult:
    """The result of joint vector ``q`` (n,) whose forward kinematics put the end point ``pos_err`` m and the
    end direction ``dir_err`` rad from the target, its largest |q_i| being ``worst`` rad: a success only if all
    three are within the tolerances and the joint limit.  :func:`verify` computes the three; the compiled first
    pass (:mod:`hyperik.kinematics.first_pass`) hands over its own, computed by the same forward kinematics."""
    problems = []
    if not pos_err <= POSITION_TOL_M:
        problems.append(f"position error {pos_err:.3e} m > {POSITION_TOL_M:g} m")
    if not dir_err <= DIRECTION_TOL_RAD:
        problems.append(f"direction error {dir_err:.3e} rad > {DIRECTION_TOL_RAD:g} rad")
    if not worst <= chain.joint_limit_rad:
        problems.append(f"a joint at {np.degrees(worst):.4f} deg exceeds the limit")
    ok = not problems
    return IKResult(
        success=ok,
        q_rad=np.asarray(q, dtype=float),
        position_error_m=float(pos_err),
        direction_error_rad=float(dir_err),
        failure=None if ok else Failure.VERIFY,
        reason=None if ok else f"{Failure.VERIFY.value}: " + "; ".join(problems),
        parameters=parameters,
        p_base_points=points,
        solve_time_s=solve_time_s,
        attempts=attempts,
    )
