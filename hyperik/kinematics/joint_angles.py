"""Closed-form joint angles from the positions of the universal joints (paper section 4.5, eqs. 23-34).

In the frame before U-joint j the unit direction to the next point is ``d = (cos a cos b, sin a cos b,
sign sin b)``, sign +1 for PY (odd j), -1 for YP (the paper prints the opposite signs in eqs. 23 and 29).  Of
the branches (a, b) and (a + pi, pi - b) the one inside the limits nearest the reference is kept, else the one
with the smaller largest angle; an angle within ``LIMIT_ROUNDING_RAD`` beyond a limit is clipped onto it;
where cos b = 0 the free angle a is the reference's, or 0.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.chain import ArmSpec, Chain, dh_step

LIMIT_ROUNDING_RAD = 1e-12
SINGULAR_TOL = 1e-12


class JointReference(NamedTuple):
    """The joints ``q`` (n,) rad whose branches an answer keeps nearest, where ``given``."""

    q: np.ndarray
    given: bool


def reference_of(chain: Chain, q_reference: np.ndarray | None) -> JointReference:
    """The kernels' form of an optional joint reference (n,) rad."""
    if q_reference is None:
        return JointReference(np.zeros(chain.dof), False)
    return JointReference(np.ascontiguousarray(q_reference, dtype=float), True)


def wrap_angle(x: np.ndarray | float) -> np.ndarray | float:
    """Angles (rad) wrapped into [-pi, pi)."""
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def joint_angles_from_points(
    chain: Chain, p_base_points: np.ndarray, q_reference: np.ndarray | None = None
) -> tuple[np.ndarray, bool]:
    """Joint angles (n,) that put U1..UM, T at ``p_base_points`` (M+1, 3) m, one link apart, and whether all
    are in limits; ``q_reference`` (n,) picks the branch nearest it."""
    return close_chain(np.ascontiguousarray(p_base_points, dtype=float), chain.spec, reference_of(chain, q_reference))


@njit
def _wrap(x: float) -> float:
    return (x + np.pi) % (2 * np.pi) - np.pi


@njit
def close_chain(points: np.ndarray, arm: ArmSpec, ref: JointReference) -> tuple[np.ndarray, bool]:
    """:func:`joint_angles_from_points`, compiled."""
    m = points.shape[0] - 1
    limit_rad = arm.limit_rad
    q = np.empty(2 * m)
    frame = np.eye(4)
    mid = np.empty((4, 4))
    ok = True
    d = np.empty(3)
    for j in range(m):
        sign = 1.0 if j % 2 == 0 else -1.0
        for k in range(3):
            acc = 0.0
            for r in range(3):
                acc += frame[r, k] * (points[j + 1, r] - points[j, r])
            d[k] = acc / arm.link_length_m
        sb = min(max(sign * d[2], -1.0), 1.0)
        b = np.arcsin(sb)
        rho = np.hypot(d[0], d[1])
        singular = rho < SINGULAR_TOL
        if singular:
            a = ref.q[2 * j] if ref.given else 0.0
        else:
            a = np.arctan2(d[1], d[0])
        a2, b2 = _wrap(a + np.pi), _wrap(np.pi - b)
        in1 = max(abs(a), abs(b)) <= limit_rad + LIMIT_ROUNDING_RAD
        in2 = max(abs(a2), abs(b2)) <= limit_rad + LIMIT_ROUNDING_RAD
        if in1 and in2 and ref.given:
            r0, r1 = ref.q[2 * j], ref.q[2 * j + 1]
            if abs(_wrap(a2 - r0)) + abs(_wrap(b2 - r1)) < abs(_wrap(a - r0)) + abs(_wrap(b - r1)):
                in1 = False
        second = not in1 and (in2 or max(abs(a2), abs(b2)) < max(abs(a), abs(b)))
        ca, cb = (a2, b2) if second else (a, b)
        if in1 or in2:
            qa, qb = min(max(ca, -limit_rad), limit_rad), min(max(cb, -limit_rad), limit_rad)
        else:
            ok, qa, qb = False, ca, cb
        # the cosines and sines from the direction itself where the angles are its own (four calls fewer)
        if singular or qa != ca or qb != cb:
            trig_a, trig_b = (np.cos(qa), np.sin(qa)), (np.cos(qb), np.sin(qb))
        else:
            flip = -1.0 if second else 1.0
            trig_a = (flip * d[0] / rho, flip * d[1] / rho)
            trig_b = (flip * np.sqrt(1.0 - sb * sb), sb)
        q[2 * j], q[2 * j + 1] = qa, qb
        i = 2 * j
        dh_step(frame, (trig_a[0], trig_a[1], arm.cos_alpha[i], arm.sin_alpha[i]), arm.a[i], mid)
        dh_step(mid, (trig_b[0], trig_b[1], arm.cos_alpha[i + 1], arm.sin_alpha[i + 1]), arm.a[i + 1], frame)
    return q, ok
