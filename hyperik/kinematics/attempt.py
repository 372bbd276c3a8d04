"""One attempt of the modified modal method, compiled: the backbone frame, the root Newton reaches from a
start, the sampled curve, U_M released to ``T - L k`` (eq. 5), the odd joints, the arm-angle joints, the joint
angles and a forward-kinematics check.  :func:`on_curve` is the part after the curve.  A failed
:class:`Attempt`'s ``detail`` and ``value``:

- OUT_OF_REACH: detail 1 the tip, 2 the last U-joint; value its distance from the base (m);
- BACKBONE: detail 1 the curve is shorter than the distance to the target (value: its length, m), 0 the
  Newton start reaches no coefficients;
- FIT: detail the 1-based U-joint where the backbone ran out, or 0 where no equivalent link exists and
  |U1 U2| (value, in L) is not one link;
- RHO: value rho_1 in L that lies outside [sqrt 2, 2]; detail :data:`hyperik.kinematics.odd_joints.ADJUSTED`
  where no rho adjustment brings it inside (the nearest); ``q`` the arm as near as that link allows;
- JOINT_LIMIT: detail the first joint (0-based) beyond its limit, value its angle (rad);
- VERIFY: the check holds the errors.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.arm_angles import place_arm_joints
from hyperik.kinematics.backbone import Rules, first_roots, frame_problem, polyline_in_frame
from hyperik.kinematics.chain import ArmSpec, tip_errors
from hyperik.kinematics.joint_angles import JointReference, close_chain
from hyperik.kinematics.odd_joints import fit_down, fit_odd, leftover_rho
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import ArmShape

POSITION_TOL_M = 1e-9
DIRECTION_TOL_RAD = 1e-9
REACH_SLACK = 1e-12  # relative: a target exactly at the arm's reach counts as reachable
SHORT_CURVE = 1e-6  # relative: a backbone must be longer than the distance to the target by this much
NO_ROOT_DETAIL, SHORT_CURVE_DETAIL = 0, 1  # the details of a BACKBONE failure


class Attempt(NamedTuple):
    """What one attempt came to: ``q`` (n,) rad and ``points`` (M+1, 3) m, the rho shift ``delta`` (L), the
    root ``coefficients`` (5,) and ``curve_length_m``, ``check`` (3,): position error m, direction error rad,
    largest |q_i| rad."""

    outcome: int
    detail: int
    value: float
    q: np.ndarray
    points: np.ndarray
    delta: float
    coefficients: np.ndarray
    curve_length_m: float
    check: np.ndarray


@njit
def reach(p_tip: np.ndarray, k_tip: np.ndarray, n_ujoints: int, link_length_m: float) -> tuple[int, float]:
    """(0, or 1 where the tip, 2 where the last U-joint ``T - L k`` lies beyond reach; its distance m)."""
    dist = np.sqrt(p_tip[0] ** 2 + p_tip[1] ** 2 + p_tip[2] ** 2)
    if dist > n_ujoints * link_length_m * (1 + REACH_SLACK):
        return 1, dist
    w0, w1, w2 = p_tip[0] - link_length_m * k_tip[0], p_tip[1] - link_length_m * k_tip[1], p_tip[2] - link_length_m * k_tip[2]
    wrist = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if wrist > (n_ujoints - 1) * link_length_m * (1 + REACH_SLACK):
        return 2, wrist
    return 0, dist


@njit
def base_points(p_tip: np.ndarray, k_tip: np.ndarray, n_ujoints: int, link_length_m: float) -> np.ndarray:
    """(M+1, 3): U1 at the origin, U_M released to ``T - L k`` (eq. 5), T; NaN elsewhere."""
    m = n_ujoints
    pts = np.full((m + 1, 3), np.nan)
    pts[0] = 0.0
    pts[m] = p_tip
    pts[m - 1] = p_tip - link_length_m * k_tip
    return pts


@njit
def along_links(points: np.ndarray, link_length_m: float) -> np.ndarray:
    """The chain (M+1, 3) of links L long from ``points[0]`` along the directions of ``points``' segments."""
    out = np.empty_like(points)
    out[0] = points[0]
    for j in range(points.shape[0] - 1):
        d = points[j + 1] - points[j]
        out[j + 1] = out[j] + d * (link_length_m / np.sqrt(np.sum(d * d)))
    return out


@njit
def failed(outcome: int, detail: int, value: float, n: int, m: int) -> Attempt:
    return Attempt(
        outcome, detail, value, np.full(n, np.nan), np.full((m + 1, 3), np.nan), np.nan, np.full(5, np.nan), np.nan,
        np.full(3, np.nan),
    )


@njit
def on_curve(
    curve: np.ndarray, base: np.ndarray, arm: ArmSpec, shape: ArmShape, ref: JointReference, p_tip: np.ndarray,
    k_tip: np.ndarray,
) -> Attempt:
    """The attempt on a sampled curve (K+1, 3) m in the base frame, ``base`` from :func:`base_points`; its
    coefficients and curve length left NaN."""
    L = arm.link_length_m
    outcome, delta, pts, joint, leftover = fit_odd(curve, base, L, arm.top, shape)
    n = arm.alpha.shape[0]
    if outcome == Outcome.RHO:
        # the arm as near as rho_1 allows, along the links' directions: where the polish may start
        place_arm_joints(pts, shape.psi, L)
        q, _ = close_chain(along_links(pts, L), arm, ref)
        none = np.full(5, np.nan)
        return Attempt(outcome, joint, leftover, q, pts, delta, none, np.nan, np.full(3, np.nan))
    if outcome != Outcome.SOLVED:
        value = leftover if joint == 0 else np.nan
        return failed(outcome, joint, value, n, base.shape[0] - 1)
    place_arm_joints(pts, shape.psi, L)
    q, inside = close_chain(pts, arm, ref)
    worst = 0.0
    first_over = -1
    for i in range(n):
        worst = max(worst, abs(q[i]))
        if first_over < 0 and abs(q[i]) > arm.limit_rad:
            first_over = i
    check = np.array([np.nan, np.nan, worst])
    none = np.full(5, np.nan)
    if not inside:
        j = max(first_over, 0)
        return Attempt(Outcome.JOINT_LIMIT, j, q[j], q, pts, delta, none, np.nan, check)
    pos, ang = tip_errors(q.reshape(1, -1), arm.alpha, arm.a, p_tip.reshape(1, 3), k_tip.reshape(1, 3))
    check[0], check[1] = pos[0], ang[0]
    ok = pos[0] <= POSITION_TOL_M and ang[0] <= DIRECTION_TOL_RAD and worst <= arm.limit_rad
    return Attempt(Outcome.SOLVED if ok else Outcome.VERIFY, 0, np.nan, q, pts, delta, none, np.nan, check)


@njit(inline="always")  # (its one caller is targets_pass: compiled once, inside first_pass)
def attempt(
    row: np.ndarray, start: np.ndarray, arm: ArmSpec, rules: Rules, shape: ArmShape, ref: JointReference,
    target: tuple,
) -> Attempt:
    """The attempt of setting ``row`` (6,) from Newton ``start`` (3,) on ``target`` (p_tip, unit k_tip)."""
    p_tip, k_tip = target
    n = arm.alpha.shape[0]
    m = n // 2
    dist = np.sqrt(p_tip[0] ** 2 + p_tip[1] ** 2 + p_tip[2] ** 2)
    if row[4] < dist * (1 + SHORT_CURVE):
        return failed(Outcome.BACKBONE, np.int64(SHORT_CURVE_DETAIL), row[4], n, m)
    R, e_phi, e_mu, p_bb = frame_problem(row, k_tip, p_tip)
    c = np.empty((1, 5))
    c[0, 0:3] = start
    c[0, 3], c[0, 4] = e_phi, e_mu
    roots, found = first_roots(c, p_bb.reshape(1, 3), row[4:5].copy(), rules)
    if not found[0]:
        return failed(Outcome.BACKBONE, np.int64(NO_ROOT_DETAIL), np.nan, n, m)
    curve = polyline_in_frame(roots[0], row[4], R, rules.intervals)
    a = on_curve(curve, base_points(p_tip, k_tip, m, arm.link_length_m), arm, shape, ref, p_tip, k_tip)
    return Attempt(a.outcome, a.detail, a.value, a.q, a.points, a.delta, roots[0], row[4], a.check)


# --------------------------------------------------------------------------------------------------------
# chains without equivalent links: the curve length that leaves U2 one link from U1


@njit
def one_link_fit(length: float, ctx: tuple) -> tuple[float, np.ndarray]:
    """(|U1 U2| / L - 1 or NaN, the root followed from ``ctx[0]``) on the curve of length ``length``;
    ``ctx`` = (first root (5,), R, p_bb, rules, base points, L, top)."""
    root0, R, p_bb, rules, base, link_length_m, top = ctx
    c = root0.reshape(1, 5).copy()
    lengths = np.full(1, length)
    roots, found = first_roots(c, p_bb.reshape(1, 3), lengths, rules)
    if not found[0]:
        return np.nan, root0
    curve = polyline_in_frame(roots[0], length, R, rules.intervals)
    pts = base.copy()
    joint, _ = fit_down(curve, pts, link_length_m, top, np.zeros(0))
    if joint != 0:
        return np.nan, root0
    return leftover_rho(pts, 0, link_length_m) - 1.0, roots[0]
