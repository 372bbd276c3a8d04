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

from hyperik.jit import njit
from hyperik.kinematics.chain import Chain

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
    ref = np.zeros(chain.dof) if q_reference is None else np.asarray(q_reference, dtype=float)
    return close_chain(
        np.ascontiguousarray(p_base_points, dtype=float), chain.link_length_m, chain.joint_limit_rad, ref,
        q_reference is not None,
    )


@njit
def _wrap(x: float) -> float:
    return (x + np.pi) % (2 * np.pi) - np.pi


@njit
def close_chain(
    points: np.ndarray, link_length_m: float, limit_rad: float, q_reference: np.ndarray, has_reference: bool
) -> tuple[np.ndarray, bool]:
    """:func:`joint_angles_from_points`, compiled: points (M+1, 3) m, q_reference (n,) (read only when
    ``has_reference``); returns (q (n,), all inside the limits)."""
    m = points.shape[0] - 1
    q = np.empty(2 * m)
    R = np.eye(3)
    rot = np.empty((3, 3))
    ok = True
    d = np.empty(3)
    for j in range(m):
        sign = 1.0 if j % 2 == 0 else -1.0
        for k in range(3):
            acc = 0.0
            for r in range(3):
                acc += R[r, k] * (points[j + 1, r] - points[j, r])
            d[k] = acc / link_length_m
        b = np.arcsin(min(max(sign * d[2], -1.0), 1.0))
        if np.hypot(d[0], d[1]) < SINGULAR_TOL:
            a = q_reference[2 * j] if has_reference else 0.0
        else:
            a = np.arctan2(d[1], d[0])
        a2, b2 = _wrap(a + np.pi), _wrap(np.pi - b)
        in1 = max(abs(a), abs(b)) <= limit_rad + LIMIT_ROUNDING_RAD
        in2 = max(abs(a2), abs(b2)) <= limit_rad + LIMIT_ROUNDING_RAD
        if in1 and in2 and has_reference:
            r0, r1 = q_reference[2 * j], q_reference[2 * j + 1]
            if abs(_wrap(a2 - r0)) + abs(_wrap(b2 - r1)) < abs(_wrap(a - r0)) + abs(_wrap(b - r1)):
                in1 = False
        if in1:
            ca, cb = min(max(a, -limit_rad), limit_rad), min(max(b, -limit_rad), limit_rad)
        elif in2:
            ca, cb = min(max(a2, -limit_rad), limit_rad), min(max(b2, -limit_rad), limit_rad)
        else:
            ok = False
            if max(abs(a2), abs(b2)) < max(abs(a), abs(b)):
                ca, cb = a2, b2
            else:
                ca, cb = a, b
        q[2 * j], q[2 * j + 1] = ca, cb
        # R <- R Rz(ca) Rx(+-90 deg) Rz(cb), the rotation of DH rows (ca, alpha_a) and (cb, 0)
        alpha = sign * np.pi / 2
        c1, s1, c2, s2 = np.cos(ca), np.sin(ca), np.cos(cb), np.sin(cb)
        cal, sal = np.cos(alpha), np.sin(alpha)
        # Rz(ca) Rx(alpha)
        a00, a01, a02 = c1, -s1 * cal, s1 * sal
        a10, a11, a12 = s1, c1 * cal, -c1 * sal
        a20, a21, a22 = 0.0, sal, cal
        # (Rz Rx) Rz(cb) Rx(0)
        p00, p01, p02 = a00 * c2 + a01 * s2, -a00 * s2 + a01 * c2, a02
        p10, p11, p12 = a10 * c2 + a11 * s2, -a10 * s2 + a11 * c2, a12
        p20, p21, p22 = a20 * c2 + a21 * s2, -a20 * s2 + a21 * c2, a22
        for r in range(3):
            rot[r, 0] = R[r, 0] * p00 + R[r, 1] * p10 + R[r, 2] * p20
            rot[r, 1] = R[r, 0] * p01 + R[r, 1] * p11 + R[r, 2] * p21
            rot[r, 2] = R[r, 0] * p02 + R[r, 1] * p12 + R[r, 2] * p22
        R[:, :] = rot
    return q, ok
