"""The steps of one modified-modal solution, built once and re-solved cheaply.

A :class:`Backbone` is built for a target and the backbone knobs (:func:`build_backbones`, one per coefficient
root).  On it, :func:`fit_odd_joints` places U_M (released: ``T - L k``), the one-link fits and the equivalent
links with the rho adjustment; :func:`place_even_joints` puts the arm-angle joints for given psi; and
:func:`close_joints` turns the positions into joint angles.  The clearance search re-runs only the last two
(or the last three) for each trial of psi (and rho), never the backbone solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics import backbone as bb
from hyperik.kinematics import odd_joints as odd
from hyperik.kinematics.arm_angles import place_arm_joints
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.joint_angles import joint_angles_from_points
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN, IKParameters, Target
from hyperik.kinematics.result import Failure

# The backbone is sampled with at least 256 intervals and at least 4 per link (the fitting's sphere radius is a
# link or more, so a crossing never hides inside one interval).  512 intervals gave the same coverage on 3000
# targets at 12-40 DOF, 8-10% slower.
CURVE_SAMPLES = 256
SAMPLES_PER_LINK = 4


def curve_samples(chain: Chain) -> int:
    return max(CURVE_SAMPLES, SAMPLES_PER_LINK * chain.n_ujoints)


@dataclass(frozen=True)
class Backbone:
    """One mode-function backbone for one target.

    ``R_base_bb`` (3, 3) maps backbone-frame vectors to the base frame; ``coefficients`` (5,) are a1, a2, a3,
    e_phi, e_mu (rad); ``root`` is their index in :func:`ordered_roots`; ``p_base_curve`` (K+1, 3) the sampled curve in
    the base frame (m), X(0) at the origin.
    """

    R_base_bb: np.ndarray
    curve_length_m: float
    coefficients: np.ndarray
    root: int
    p_base_curve: np.ndarray


@dataclass(frozen=True)
class OddFit:
    """Joint positions (M+1, 3) with U_M, the one-link fits and the odd joints placed (the arm-angle positions
    hold NaN), the common rho shift ``delta`` (in L), or the failure and its reason."""

    points: np.ndarray | None
    delta: float | None
    failure: Failure | None = None
    reason: str | None = None


def backbone_frame(start_direction: np.ndarray, roll_rad: float) -> np.ndarray:
    """R_base_bb (3, 3): columns are the backbone frame's X, Y, Z axes in the base frame.

    Y is the start tangent; with roll 0, Z is the part of +Z0 perpendicular to it (+Y0 where the tangent is
    along Z0); a roll turns X and Z right-handedly about Y.
    """
    return _frame(np.asarray(start_direction, dtype=float), float(roll_rad))


@njit
def _frame(start_direction: np.ndarray, roll_rad: float) -> np.ndarray:
    y = start_direction / np.sqrt(start_direction[0] ** 2 + start_direction[1] ** 2 + start_direction[2] ** 2)
    zp = np.array([0.0, 0.0, 1.0]) - y[2] * y
    if np.sqrt(zp[0] ** 2 + zp[1] ** 2 + zp[2] ** 2) < 1e-6:
        zp = np.array([0.0, 1.0, 0.0]) - y[1] * y
    zp = zp / np.sqrt(zp[0] ** 2 + zp[1] ** 2 + zp[2] ** 2)
    x = np.array([y[1] * zp[2] - y[2] * zp[1], y[2] * zp[0] - y[0] * zp[2], y[0] * zp[1] - y[1] * zp[0]])
    c, s = np.cos(roll_rad), np.sin(roll_rad)
    R = np.empty((3, 3))
    R[:, 0] = c * x - s * zp
    R[:, 1] = y
    R[:, 2] = s * x + c * zp
    return R


@njit
def frame_problem(
    start_direction: np.ndarray, roll_rad: float, k_base_tip: np.ndarray, end_tangent_weight: float,
    p_base_tip: np.ndarray,
) -> tuple[np.ndarray, float, float, np.ndarray]:
    """R_base_bb, (e_phi, e_mu) for the end tangent ``(1 - w) t0 + w k`` and the target in the backbone frame."""
    R = _frame(start_direction, roll_rad)
    t0 = R[:, 1]
    w = end_tangent_weight
    tau = (1 - w) * t0 + w * k_base_tip
    if np.sqrt(tau[0] ** 2 + tau[1] ** 2 + tau[2] ** 2) < 1e-6:
        tau = t0.copy()
    tau_bb = np.zeros(3)
    p_bb = np.zeros(3)
    for i in range(3):
        for j in range(3):
            tau_bb[i] += R[j, i] * tau[j]
            p_bb[i] += R[j, i] * p_base_tip[j]
    e_phi, e_mu = bb.end_coefficients(tau_bb)
    return R, e_phi, e_mu, p_bb


def default_curve_length(chain: Chain, params: IKParameters) -> float:
    """``L (rho_target + sum rho_2..rho_G + links from the last fitted odd joint to T)`` in metres."""
    layout = Layout(chain.n_ujoints)
    g = layout.n_groups
    chords = (params.rho_target + float(np.sum(params.rho_values(g)))) if g >= 1 else 0.0
    return chain.link_length_m * (chords + layout.tail_links)


def reach_failure(chain: Chain, target: Target) -> str | None:
    """Why the target cannot be reached at all (tip or last U-joint too far from the base), or None."""
    L = chain.link_length_m
    m = chain.n_ujoints
    p = target.p_base_tip
    dist = math.sqrt(p @ p)
    if dist > m * L * (1 + 1e-12):
        return f"the target is {dist:.4g} m from the base, beyond the arm's length {m * L:.4g} m"
    w = p - L * target.k_base_tip
    wrist = math.sqrt(w @ w)
    if wrist > (m - 1) * L * (1 + 1e-12):
        return (
            f"the last U-joint would sit {wrist:.4g} m from the base, beyond the {(m - 1) * L:.4g} m "
            "the other links reach"
        )
    return None


@dataclass(frozen=True)
class BackboneProblem:
    """The coefficient solve ``X(1) = target`` for one target and the backbone knobs of ``params``.

    ``R_base_bb`` (3, 3) maps backbone-frame vectors to the base frame; ``p_bb_tip`` (3,) is the target in the
    backbone frame (m); ``e_phi``, ``e_mu`` (rad) the end-direction coefficients; ``first_start`` (3,) the
    start tried alone before the others (the coefficients guess, else the straight curve a = 0).
    """

    R_base_bb: np.ndarray
    curve_length_m: float
    e_phi: float
    e_mu: float
    p_bb_tip: np.ndarray
    first_start: np.ndarray
    guess: np.ndarray | None


def backbone_problem(
    chain: Chain, target: Target, params: IKParameters
) -> tuple[BackboneProblem | None, tuple[Failure, str] | None]:
    """Build the coefficient solve, or say why there is none (curve shorter than the distance to the target)."""
    length = params.curve_length_m or default_curve_length(chain, params)
    guess = None if params.coefficients_guess is None else np.asarray(params.coefficients_guess, dtype=float)
    return problem_for_knobs(
        target, np.asarray(params.start_direction), params.roll_rad, length, params.end_tangent_weight, guess
    )


def problem_for_knobs(
    target: Target,
    start_direction: np.ndarray,
    roll_rad: float,
    curve_length_m: float,
    end_tangent_weight: float,
    guess: np.ndarray | None,
) -> tuple[BackboneProblem | None, tuple[Failure, str] | None]:
    """:func:`backbone_problem` from the backbone knobs themselves (the curve length spelled out)."""
    length = curve_length_m
    p = target.p_base_tip
    if length < math.sqrt(p @ p) * (1 + 1e-6):
        return None, (Failure.BACKBONE, f"curve length {length:.4g} m is shorter than the distance to the target")
    R, e_phi, e_mu, p_bb = frame_problem(
        np.asarray(start_direction, dtype=float), float(roll_rad), target.k_base_tip, float(end_tangent_weight), p
    )
    first = guess if guess is not None else np.zeros(3)
    return BackboneProblem(R, float(length), e_phi, e_mu, p_bb, first, guess), None


def first_root(problem: BackboneProblem) -> np.ndarray | None:
    """The root (5,) Newton reaches from ``problem.first_start`` alone, or None."""
    roots = bb.solve_coefficients(
        problem.p_bb_tip, problem.curve_length_m, problem.e_phi, problem.e_mu, starts=problem.first_start[None, :]
    )
    return roots[0] if roots.shape[0] else None


def ordered_roots(problem: BackboneProblem, first: np.ndarray | None) -> np.ndarray:
    """Every root found (R, 5), in the order to try them: ``first`` (the first start's root) when there is
    one, then the others nearest the guess first, or by bending energy without a guess."""
    starts = bb.default_starts()
    if problem.guess is not None:
        starts = np.vstack([problem.guess[None, :], starts])
    roots = bb.solve_coefficients(problem.p_bb_tip, problem.curve_length_m, problem.e_phi, problem.e_mu, starts)
    if problem.guess is not None and roots.shape[0]:
        dist = np.max(np.abs(roots[:, :3] - problem.guess), axis=1)
        roots = roots[np.argsort(dist, kind="stable")]
    if first is None:
        return roots
    others = roots[np.max(np.abs(roots - first), axis=1) > bb.ROOT_DEDUP] if roots.shape[0] else roots
    return np.vstack([first[None, :], others])


def make_backbone(
    chain: Chain, target: Target, params: IKParameters, problem: BackboneProblem, coeffs: np.ndarray, index: int
) -> Backbone:
    """The sampled backbone of one root (its index in :func:`ordered_roots`)."""
    layout = Layout(chain.n_ujoints)
    curve_length, R = problem.curve_length_m, problem.R_base_bb
    if layout.n_groups == 0 and chain.n_ujoints >= 3 and params.curve_length_m is None:
        # No equivalent link to adjust: only the curve length can put U2 one link from U1.
        found = _length_for_one_link_chain(chain, layout, target, R, curve_length, coeffs)
        if found is not None:
            curve_length, coeffs = found
    curve = bb.sample_curve(coeffs, curve_length, curve_samples(chain)) @ R.T
    return Backbone(R, float(curve_length), coeffs, index, curve)


def build_backbones(
    chain: Chain, target: Target, params: IKParameters
) -> tuple[list[Backbone], tuple[Failure, str] | None]:
    """The backbones for the target and the backbone knobs of ``params``, in the order to try them
    (:func:`ordered_roots`; only ``params.root`` where it names one).

    Returns (backbones, None), or ([], (failure, reason)) when there is none.
    """
    problem, failure = backbone_problem(chain, target, params)
    if problem is None:
        return [], failure
    roots = ordered_roots(problem, first_root(problem))
    if roots.shape[0] == 0:
        return [], NO_ROOT
    order = list(range(roots.shape[0]))
    if params.root is not None:
        if params.root >= roots.shape[0]:
            return [], (Failure.BACKBONE, f"root {params.root} does not exist ({roots.shape[0]} found)")
        order = [params.root]
    return [make_backbone(chain, target, params, problem, roots[r], r) for r in order], None


NO_ROOT = (Failure.BACKBONE, "no backbone coefficients reach the target")


def _base_points(chain: Chain, target: Target) -> np.ndarray:
    """(M+1, 3): U1 at the origin, U_M released to ``T - L k`` (eq. 5), T; NaN elsewhere."""
    m = chain.n_ujoints
    pts = np.full((m + 1, 3), np.nan)
    pts[0] = 0.0
    pts[m] = target.p_base_tip
    pts[m - 1] = target.p_base_tip - chain.link_length_m * target.k_base_tip
    return pts


def fit_tail(
    chain: Chain, layout: Layout, target: Target, curve: np.ndarray
) -> tuple[np.ndarray, float] | tuple[None, int]:
    """The joints every trial on a backbone shares: U_M released to ``T - L k`` and the one-link fits below it.

    Returns (points (M+1, 3) with U1 at the origin, T, U_M and the one-link fits placed and NaN elsewhere, the
    curve position of the last fitted joint), or (None, the 1-based U-joint where the backbone ran out).
    """
    pts = _base_points(chain, target)
    joint, pos = odd.fit_down(curve, pts, chain.link_length_m, layout.top, layout.n_groups, np.zeros(0), True)
    return (None, joint) if joint else (pts, pos)


def fit_odd_joints(chain: Chain, target: Target, backbone: Backbone, params: IKParameters) -> OddFit:
    """Fit the backbone joints for ``params.rho`` with the rho adjustment (a root-find on Delta)."""
    layout = Layout(chain.n_ujoints)
    rho0 = params.rho_values(layout.n_groups)
    outcome, delta, pts, joint, leftover = odd.fit_odd(
        backbone.p_base_curve, _base_points(chain, target), chain.link_length_m, layout.top, layout.n_groups,
        rho0, float(params.rho_target), bool(params.rho_adjust), RHO_MIN, RHO_MAX,
    )
    if outcome == odd.FIT_OK:
        return OddFit(pts, float(delta))
    return OddFit(*_fit_failure(outcome, delta, pts, joint, leftover))


def _fit_failure(outcome: int, delta: float, pts: np.ndarray, joint: int, leftover: float) -> tuple:
    """(points, delta, failure, reason) of a failed :func:`hyperik.kinematics.odd_joints.fit_odd`."""
    if outcome == odd.FIT_RAN_OUT:
        return None, None, Failure.FIT, f"fitting failed at U{joint}"
    if outcome == odd.FIT_NO_RHO:
        return None, None, Failure.RHO, "no rho adjustment brings rho_1 into [sqrt 2, 2] L"
    if outcome == odd.FIT_LEFTOVER_OUT:
        return pts, float(delta), Failure.RHO, f"rho_1 = {leftover:.4f} L lies outside [sqrt 2, 2] L"
    return pts, float(delta), Failure.FIT, f"|U1 U2| = {leftover:.6f} L, not one link"


def place_even_joints(chain: Chain, points: np.ndarray, psi_rad: np.ndarray) -> np.ndarray:
    """A copy of ``points`` (M+1, 3) with the arm-angle joints U2, U4, ... placed for ``psi_rad`` (G,)."""
    layout = Layout(chain.n_ujoints)
    out = np.array(points, dtype=float)
    place_arm_joints(out, np.asarray(psi_rad, dtype=float)[: layout.n_groups], chain.link_length_m)
    return out


def close_joints(
    chain: Chain, points: np.ndarray, q_reference: np.ndarray | None = None
) -> tuple[np.ndarray, str | None]:
    """Joint angles (n,) for complete joint positions, and None or the joint-limit reason."""
    q, in_limits = joint_angles_from_points(chain, points, q_reference)
    if in_limits:
        return q, None
    over = np.flatnonzero(np.abs(q) > chain.joint_limit_rad)
    j = int(over[0]) if over.size else 0
    return q, (
        f"joint {j + 1} (U{j // 2 + 1}) needs {np.degrees(q[j]):.2f} deg, beyond the "
        f"{np.degrees(chain.joint_limit_rad):.4g} deg limit"
    )


def _nan_to(x: float, fallback: float) -> float:
    return x if np.isfinite(x) else fallback


def _length_for_one_link_chain(
    chain: Chain, layout: Layout, target: Target, R: np.ndarray, length0: float, coeffs0: np.ndarray
) -> tuple[float, np.ndarray] | None:
    """Curve length (and coefficients, followed by continuation from ``coeffs0``) at which one-link fitting
    down the backbone leaves U2 exactly one link from U1; None if no length in a range around ``length0``
    does."""
    from scipy.optimize import brentq  # only chains without equivalent links (M <= 3) come here

    L = chain.link_length_m
    p_bb = R.T @ target.p_base_tip

    def residual(length: float) -> tuple[float, np.ndarray | None]:
        roots = bb.solve_coefficients(p_bb, length, coeffs0[3], coeffs0[4], starts=coeffs0[None, :3])
        if roots.shape[0] == 0:
            return np.nan, None
        curve = bb.sample_curve(roots[0], length, curve_samples(chain)) @ R.T
        pts = _base_points(chain, target)
        joint, _ = odd.fit_down(curve, pts, L, layout.top, layout.n_groups, np.zeros(0), False)
        if joint:
            return np.nan, None
        return odd.leftover_rho(pts, layout.n_groups, L) - 1.0, roots[0]

    dist = float(np.linalg.norm(target.p_base_tip))
    grid = np.linspace(max(dist * 1.001, length0 - 1.5 * L), length0 + 1.5 * L, 13)
    vals = np.array([residual(x)[0] for x in grid])
    for i in range(len(grid) - 1):
        if np.isfinite(vals[i]) and np.isfinite(vals[i + 1]) and vals[i] * vals[i + 1] <= 0:
            fb = vals[i]
            x = brentq(lambda v, fb=fb: _nan_to(residual(v)[0], fb), grid[i], grid[i + 1], xtol=1e-14)
            f, c = residual(x)
            if c is not None and abs(f) < 1e-10:
                return x, c
    return None
