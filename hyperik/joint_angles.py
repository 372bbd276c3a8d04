"""Closed-form joint angles from the positions of the universal joints (paper section 4.5, eqs. 23-34).

U-joint j is the pair of DH rows ``Rz(theta_a) Rx(alpha_a) Rz(theta_b) Tx(L)`` with alpha_a = +90 deg for the
PY joints (odd j) and -90 deg for the YP joints (even j).  Expressed in the frame before the joint, the unit
direction to the next point is ``d = (cos a cos b, sin a cos b, sign * sin b)``, sign = +1 for PY and -1 for YP
(the paper prints the opposite signs in eqs. 23 and 29).  Each joint has two branches: b = asin(sign d_z) with
a = atan2(d_y, d_x), or b' = pi - b with a' = a + pi (wrapped).  The branch kept is the one inside the limits
nearest a reference (the previous node's solution), else the one with the smaller largest angle.  An angle
within ``LIMIT_ROUNDING_RAD`` beyond its limit (a joint exactly at the limit, computed with rounding) is clipped
onto it.  Where the next link lies along the joint's first axis (cos b = 0) the angle a is free: the reference's
value is kept, or 0.
"""

from __future__ import annotations

import numpy as np

from hyperik.chain import Chain, dh_transforms

LIMIT_ROUNDING_RAD = 1e-12
SINGULAR_TOL = 1e-12


def wrap_angle(x: np.ndarray | float) -> np.ndarray | float:
    """Angles (rad) wrapped into [-pi, pi)."""
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def joint_angles_from_points(
    chain: Chain, p_base_points: np.ndarray, q_reference: np.ndarray | None = None
) -> tuple[np.ndarray, bool]:
    """Joint angles (n,) that put U1..UM and T at ``p_base_points`` (M+1, 3), and whether all are in limits.

    Consecutive points must be exactly one link length apart; then forward kinematics of the result returns
    them to rounding.  ``q_reference`` (n,) picks the branch nearest to it where both are in limits.
    """
    m = chain.n_ujoints
    L = chain.link_length_m
    limit = chain.joint_limit_rad
    R = np.eye(3)
    q = np.empty(chain.dof)
    ok = True
    for j in range(m):
        sign = 1.0 if j % 2 == 0 else -1.0
        d = R.T @ (p_base_points[j + 1] - p_base_points[j]) / L
        b = float(np.arcsin(np.clip(sign * d[2], -1.0, 1.0)))
        if np.hypot(d[0], d[1]) < SINGULAR_TOL:
            a = float(q_reference[2 * j]) if q_reference is not None else 0.0
        else:
            a = float(np.arctan2(d[1], d[0]))
        branches = [(a, b), (float(wrap_angle(a + np.pi)), float(wrap_angle(np.pi - b)))]
        inside = [
            tuple(float(np.clip(x, -limit, limit)) for x in br)
            for br in branches
            if max(abs(br[0]), abs(br[1])) <= limit + LIMIT_ROUNDING_RAD
        ]
        if inside:
            if q_reference is not None and len(inside) == 2:
                ref = q_reference[2 * j : 2 * j + 2]
                inside.sort(key=lambda br: abs(wrap_angle(br[0] - ref[0])) + abs(wrap_angle(br[1] - ref[1])))
            chosen = inside[0]
        else:
            ok = False
            chosen = min(branches, key=lambda br: max(abs(br[0]), abs(br[1])))
        q[2 * j], q[2 * j + 1] = chosen
        A = dh_transforms(np.array(chosen), chain.dh_alpha_rad[2 * j : 2 * j + 2], np.zeros(2))
        R = R @ A[0, :3, :3] @ A[1, :3, :3]
    return q, ok
