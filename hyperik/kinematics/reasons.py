"""Why an attempt failed, in words: the reason of a failed result, from the outcome and the details the compiled
kernels return (:class:`hyperik.kinematics.attempt.Attempt`)."""

from __future__ import annotations

import numpy as np

from hyperik.kinematics.attempt import SHORT_CURVE_DETAIL
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.odd_joints import ADJUSTED
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.result import verification_problems

NO_FIRST_ROOT = "the first start reaches no backbone coefficients"
NO_ROOT = "no backbone coefficients reach the target"


def reason_of(chain: Chain, outcome: Outcome, detail: int, value: float, check: np.ndarray) -> str:
    """The reason (without the outcome's label) of a failed attempt."""
    L, m = chain.link_length_m, chain.n_ujoints
    if outcome is Outcome.OUT_OF_REACH:
        if detail == 1:
            return f"the target is {value:.4g} m from the base, beyond the arm's length {m * L:.4g} m"
        return (
            f"the last U-joint would sit {value:.4g} m from the base, beyond the {(m - 1) * L:.4g} m "
            "the other links reach"
        )
    if outcome is Outcome.BACKBONE:
        if detail == SHORT_CURVE_DETAIL:
            return f"curve length {value:.4g} m is shorter than the distance to the target"
        return NO_FIRST_ROOT
    if outcome is Outcome.FIT:
        return f"fitting failed at U{detail}" if detail > 0 else f"|U1 U2| = {value:.6f} L, not one link"
    if outcome is Outcome.RHO:
        if detail == ADJUSTED:
            return f"no rho adjustment brings rho_1 into [sqrt 2, 2] L (nearest: {value:.4f} L)"
        return f"rho_1 = {value:.4f} L lies outside [sqrt 2, 2] L"
    if outcome is Outcome.JOINT_LIMIT:
        return (
            f"joint {detail + 1} (U{detail // 2 + 1}) needs {np.degrees(value):.2f} deg, beyond the "
            f"{np.degrees(chain.joint_limit_rad):.4g} deg limit"
        )
    return "; ".join(verification_problems(tuple(check), chain.joint_limit_rad))
