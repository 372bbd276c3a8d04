"""The base's reaction to the joint motion of a free-floating servicer: with no external force and zero
initial momentum, P and L stay zero.  In base coordinates (origin U1), with ``v`` the base origin's velocity
and ``w`` the base's angular velocity, both in base axes (pinocchio's free-flyer velocity):

    P = M v + w x s + h_P(q, dq)                 = 0
    L = s x v + J0 w + h_L(q, dq)   (about U1)   = 0

M the total mass, s = M c its first moment, J0 its inertia about U1, h the momentum of the joint rates with
the base at rest.  Eliminating v: ``Jc w = -(h_L - c x h_P)`` (Jc about the centre of mass), ``v = -h_P / M
+ c x w``.  h and (M, s, J0) come from one sweep from the tip (:func:`arm_momentum`): joint i turns the bodies
beyond it (mass m+, first moment s+, J0+) about z through o, their momentum ``(z x (s+ - m+ o), J0+ z - s+ x
(z x o))`` per unit rate.  :func:`system_momentum` computes P and L body by body from the base outwards, as
the check.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.dynamics.mass import Bodies
from hyperik.jit import njit
from hyperik.kinematics.chain import ArmSpec, Chain, frames_into
from hyperik.kinematics.linalg import solve_into

COMPOSITE = 13  # mass, first moment (3), inertia about U1 (3 x 3, row by row)


class TwistScratch(NamedTuple):
    """Work arrays of :func:`base_twist_into` for an n-DOF arm: ``frames`` (n+1, 4, 4), ``comp`` (13,), ``h``
    (6,), ``jc`` (3, 3)."""

    frames: np.ndarray
    comp: np.ndarray
    h: np.ndarray
    jc: np.ndarray


@njit
def twist_scratch(dof: int) -> TwistScratch:
    return TwistScratch(np.zeros((dof + 1, 4, 4)), np.zeros(COMPOSITE), np.zeros(6), np.zeros((3, 3)))


@njit
def _cross_into(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> tuple:
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit
def _turn_into(frame: np.ndarray, inertia: np.ndarray, out: np.ndarray) -> None:
    """``out += R I R^T`` (3, 3) for the rotation R in the top-left of ``frame`` and ``inertia`` (3, 3)."""
    for r in range(3):
        a0 = frame[r, 0] * inertia[0, 0] + frame[r, 1] * inertia[1, 0] + frame[r, 2] * inertia[2, 0]
        a1 = frame[r, 0] * inertia[0, 1] + frame[r, 1] * inertia[1, 1] + frame[r, 2] * inertia[2, 1]
        a2 = frame[r, 0] * inertia[0, 2] + frame[r, 1] * inertia[1, 2] + frame[r, 2] * inertia[2, 2]
        for c in range(3):
            out[r, c] += a0 * frame[c, 0] + a1 * frame[c, 1] + a2 * frame[c, 2]


@njit
def _add_mass(comp: np.ndarray, mass: float, p: tuple) -> None:
    """Add a point ``mass`` at ``p`` (3-tuple, base frame) to the composite ``comp``."""
    comp[0] += mass
    pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2]
    for r in range(3):
        comp[1 + r] += mass * p[r]
        for c in range(3):
            comp[4 + 3 * r + c] += mass * ((pp if r == c else 0.0) - p[r] * p[c])


@njit
def _link_centre(frames: np.ndarray, i: int, link_length_m: float) -> tuple:
    """The middle of the link that ends at the origin of DH frame ``i`` (even), along that frame's x axis."""
    f = frames[i]
    half = 0.5 * link_length_m
    return f[0, 3] - half * f[0, 0], f[1, 3] - half * f[1, 0], f[2, 3] - half * f[2, 0]


@njit
def arm_momentum(frames: np.ndarray, dq: np.ndarray, link_length_m: float, bodies: Bodies, comp: np.ndarray,
                 h: np.ndarray) -> None:
    """The momentum ``h`` (6,) = (h_P, h_L about U1), base coordinates, of the joint rates ``dq`` (n,) with the
    base at rest, and the composite ``comp`` (13,) of every body, the base's included, for the arm's
    ``frames`` (n+1, 4, 4)."""
    n = dq.shape[0]
    comp[:] = 0.0
    h[:] = 0.0
    spin = comp[4:].reshape(3, 3)  # the composite's inertia about U1, row by row
    for i in range(n, 0, -1):
        if i == n and bodies.payload_kg > 0:
            f = frames[n]
            _add_mass(comp, bodies.payload_kg, (f[0, 3], f[1, 3], f[2, 3]))
        if i % 2 == 0:
            j = i // 2 - 1
            _add_mass(comp, bodies.link_mass_kg[j], _link_centre(frames, i, link_length_m))
            _turn_into(frames[i], bodies.link_inertia_kgm2[j], spin)
        rate = dq[i - 1]
        if rate == 0.0:
            continue
        f = frames[i - 1]
        z0, z1, z2, o0, o1, o2 = f[0, 2], f[1, 2], f[2, 2], f[0, 3], f[1, 3], f[2, 3]
        m, s0, s1, s2 = comp[0], comp[1], comp[2], comp[3]
        lin = _cross_into(z0, z1, z2, s0 - m * o0, s1 - m * o1, s2 - m * o2)
        zo = _cross_into(z0, z1, z2, o0, o1, o2)
        szo = _cross_into(s0, s1, s2, zo[0], zo[1], zo[2])
        for r in range(3):
            jz = comp[4 + 3 * r] * z0 + comp[5 + 3 * r] * z1 + comp[6 + 3 * r] * z2
            h[r] += rate * lin[r]
            h[3 + r] += rate * (jz - szo[r])
    c = bodies.base_com_m
    _add_mass(comp, bodies.base_mass_kg, (c[0], c[1], c[2]))
    spin += bodies.base_inertia_kgm2


@njit
def twist_from_momentum(comp: np.ndarray, h: np.ndarray, jc: np.ndarray, twist: np.ndarray) -> None:
    """The base twist ``twist`` (6,) = (v, w) that cancels the arm's momentum ``h`` (6,); ``jc`` scratch."""
    mass = comp[0]
    c0, c1, c2 = comp[1] / mass, comp[2] / mass, comp[3] / mass
    cc = c0 * c0 + c1 * c1 + c2 * c2
    c = (c0, c1, c2)
    for r in range(3):
        for k in range(3):
            jc[r, k] = comp[4 + 3 * r + k] - mass * ((cc if r == k else 0.0) - c[r] * c[k])
    ch = _cross_into(c0, c1, c2, h[0], h[1], h[2])
    for r in range(3):
        twist[3 + r] = -(h[3 + r] - ch[r])
    w = twist[3:]
    solve_into(jc, w)
    cw = _cross_into(c0, c1, c2, w[0], w[1], w[2])
    for r in range(3):
        twist[r] = -h[r] / mass + cw[r]


@njit
def base_twist_into(q: np.ndarray, dq: np.ndarray, arm: ArmSpec, bodies: Bodies, scratch: TwistScratch,
                    twist: np.ndarray) -> None:
    """The base twist ``twist`` (6,) = (v m/s, w rad/s), base coordinates, of joint rates ``dq`` (n,) rad/s at
    joints ``q`` (n,) rad, with zero momentum (the rates may be per unit of any path parameter instead)."""
    frames_into(q, arm.cos_alpha, arm.sin_alpha, arm.a, scratch.frames)
    arm_momentum(scratch.frames, dq, arm.link_length_m, bodies, scratch.comp, scratch.h)
    twist_from_momentum(scratch.comp, scratch.h, scratch.jc, twist)


@njit
def base_twists(q: np.ndarray, dq: np.ndarray, arm: ArmSpec, bodies: Bodies) -> np.ndarray:
    """(B, 6) base twists (:func:`base_twist_into`) of joints ``q`` (B, n) and rates ``dq`` (B, n)."""
    out = np.zeros((q.shape[0], 6))
    scratch = twist_scratch(q.shape[1])
    for b in range(q.shape[0]):
        base_twist_into(q[b], dq[b], arm, bodies, scratch, out[b])
    return out


@njit
def _body_momentum(out: np.ndarray, scale: np.ndarray, mass: float, p: tuple, vel: tuple, spin: np.ndarray,
                   omega: tuple) -> None:
    """Add the momentum of ``mass`` at ``p`` moving with ``vel``, its inertia ``spin`` (3, 3, base axes)
    turning with ``omega``, to ``out`` (6,) = (P, L about U1), and its parts' magnitudes to ``scale`` (2,)."""
    lp = _cross_into(p[0], p[1], p[2], mass * vel[0], mass * vel[1], mass * vel[2])
    own = np.zeros(3)
    for r in range(3):
        own[r] = spin[r, 0] * omega[0] + spin[r, 1] * omega[1] + spin[r, 2] * omega[2]
        out[r] += mass * vel[r]
        out[3 + r] += lp[r] + own[r]
    scale[0] += mass * np.sqrt(vel[0] ** 2 + vel[1] ** 2 + vel[2] ** 2)
    scale[1] += np.sqrt(lp[0] ** 2 + lp[1] ** 2 + lp[2] ** 2) + np.sqrt(own[0] ** 2 + own[1] ** 2 + own[2] ** 2)


@njit
def system_momentum(q: np.ndarray, dq: np.ndarray, twist: np.ndarray, arm: ArmSpec, bodies: Bodies
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The whole system's momentum (6,) = (P kg m/s, L about U1 kg m^2/s), base coordinates, of joints ``q``
    (n,), rates ``dq`` (n,) and base twist ``twist`` (6,), body by body from the velocities propagated outwards
    from the base; and its scale (2,): the sums of the magnitudes of the bodies' linear and angular parts."""
    n = q.shape[0]
    frames = np.zeros((n + 1, 4, 4))
    frames_into(q, arm.cos_alpha, arm.sin_alpha, arm.a, frames)
    out, scale = np.zeros(6), np.zeros(2)
    w0, w1, w2 = twist[3], twist[4], twist[5]
    v0, v1, v2 = twist[0], twist[1], twist[2]
    c = bodies.base_com_m
    vc = _cross_into(w0, w1, w2, c[0], c[1], c[2])
    _body_momentum(out, scale, bodies.base_mass_kg, (c[0], c[1], c[2]), (v0 + vc[0], v1 + vc[1], v2 + vc[2]),
                   bodies.base_inertia_kgm2, (w0, w1, w2))
    half = 0.5 * arm.link_length_m
    spin = np.zeros((3, 3))
    for i in range(1, n + 1):
        f, g = frames[i - 1], frames[i]
        w0, w1, w2 = w0 + dq[i - 1] * f[0, 2], w1 + dq[i - 1] * f[1, 2], w2 + dq[i - 1] * f[2, 2]
        step = _cross_into(w0, w1, w2, g[0, 3] - f[0, 3], g[1, 3] - f[1, 3], g[2, 3] - f[2, 3])
        v0, v1, v2 = v0 + step[0], v1 + step[1], v2 + step[2]
        if i % 2 == 0:
            back = _cross_into(w0, w1, w2, -half * g[0, 0], -half * g[1, 0], -half * g[2, 0])
            j = i // 2 - 1
            spin[:] = 0.0
            _turn_into(g, bodies.link_inertia_kgm2[j], spin)
            _body_momentum(out, scale, bodies.link_mass_kg[j], _link_centre(frames, i, arm.link_length_m),
                           (v0 + back[0], v1 + back[1], v2 + back[2]), spin, (w0, w1, w2))
    if bodies.payload_kg > 0:
        g = frames[n]
        _body_momentum(out, scale, bodies.payload_kg, (g[0, 3], g[1, 3], g[2, 3]), (v0, v1, v2),
                       np.zeros((3, 3)), (w0, w1, w2))
    return out, scale


def base_twist(chain: Chain, bodies: Bodies, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Base twists (B, 6) = (v m/s, w rad/s), base coordinates, with zero momentum, of joints ``q`` and rates
    ``dq`` (each (n,) or (B, n)); (6,) for one joint vector."""
    q2, dq2 = np.atleast_2d(chain.check_joints(q)), np.atleast_2d(chain.check_joints(dq))
    out = base_twists(np.ascontiguousarray(q2), np.ascontiguousarray(dq2), chain.spec, bodies)
    return out[0] if np.ndim(q) == 1 else out
