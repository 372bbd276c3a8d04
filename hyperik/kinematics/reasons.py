"""Why an attempt failed, in words (from an :class:`hyperik.kinematics.attempt.Attempt`'s details), then what
the user can change (``...; try: ...``), in the words of the target and the arm."""

from __future__ import annotations

import numpy as np

from hyperik.kinematics.attempt import SHORT_CURVE_DETAIL
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.odd_joints import ADJUSTED
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import RHO_MAX
from hyperik.kinematics.result import verification_problems

TRY = "; try: "
MOVE_OR_TURN = "move the target a little or turn its direction"
NO_ROOT_HINT = (f"{MOVE_OR_TURN} (targets at the edge of the reach, or with the tool pointing back at the base, "
                "are the hardest)")
NO_FIRST_ROOT = "the first start reaches no backbone coefficients" + TRY + NO_ROOT_HINT
NO_ROOT = "no backbone coefficients reach the target" + TRY + NO_ROOT_HINT


def reason_of(chain: Chain, outcome: Outcome, detail: int, value: float, check: np.ndarray) -> str:
    """The reason (without the outcome's label) of a failed attempt, with what to try."""
    L, m = chain.link_length_m, chain.n_ujoints
    if outcome is Outcome.OUT_OF_REACH:
        if detail == 1:
            return (f"the target is {value:.4g} m from the base, beyond the arm's length {m * L:.4g} m"
                    f"{TRY}move the target within {m * L:.4g} m of the base, or use a longer arm (more joints or "
                    "longer links)")
        return (
            f"the last U-joint would sit {value:.4g} m from the base, beyond the {(m - 1) * L:.4g} m "
            f"the other links reach{TRY}turn the tool direction to point more away from the base, or move the "
            "target nearer the base (the last joint sits one link behind the target, against the tool direction)"
        )
    if outcome is Outcome.BACKBONE:
        if detail == SHORT_CURVE_DETAIL:
            return (f"curve length {value:.4g} m is shorter than the distance to the target{TRY}give larger rho "
                    "values or a larger rho target (a longer backbone), or move the target nearer the base")
        return NO_FIRST_ROOT
    if outcome is Outcome.FIT:
        text = f"fitting failed at U{detail}" if detail > 0 else f"|U1 U2| = {value:.6f} L, not one link"
        return f"{text}{TRY}{MOVE_OR_TURN}, or give other rho values"
    if outcome is Outcome.RHO:
        if detail == ADJUSTED:
            way = "nearer the base" if value > RHO_MAX else "farther from the base"
            return (f"no rho adjustment brings rho_1 into [sqrt 2, 2] L (nearest: {value:.4f} L){TRY}move the "
                    f"target {way} or turn its direction, or give another rho target")
        return (f"rho_1 = {value:.4f} L lies outside [sqrt 2, 2] L{TRY}switch the rho adjustment on (rho_adjust), "
                "or give other rho values")
    if outcome is Outcome.JOINT_LIMIT:
        needed_deg = abs(float(np.degrees(value)))
        return (
            f"joint {detail + 1} (U{detail // 2 + 1}) needs {np.degrees(value):.2f} deg, beyond the "
            f"{np.degrees(chain.joint_limit_rad):.4g} deg limit{TRY}allow a larger joint limit (at least "
            f"{np.ceil(needed_deg):.0f} deg), or turn the tool direction or move the target so that the arm bends "
            "less there"
        )
    return ("; ".join(verification_problems(tuple(check), chain.joint_limit_rad))
            + f"{TRY}nothing in the input: this is a bug of hyperik; please report it with the target and the arm")
