"""The modal steps for a batch of trials on one backbone (pure numpy): B sphere crossings, B arm-angle joints and
B sets of joint angles at once, each giving what its one-at-a-time counterpart in :mod:`hyperik.kinematics.crossing`,
:mod:`hyperik.kinematics.arm_angles` and :mod:`hyperik.kinematics.joint_angles` gives (tests/test_clearance_search.py checks that).  The
clearance search evaluates a whole optimizer generation with them."""

from __future__ import annotations

import numpy as np

from hyperik.kinematics.arm_angles import COLLINEAR_TOL
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.joint_angles import LIMIT_ROUNDING_RAD, SINGULAR_TOL, wrap_angle


def first_crossings_below(
    curve: np.ndarray, centre: np.ndarray, radius_m: np.ndarray, start: np.ndarray, window: int = 160
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`hyperik.kinematics.crossing.first_crossing_below` for B spheres at once.

    ``curve`` (K+1, 3) polyline, ``centre`` (B, 3) m, ``radius_m`` (B,), ``start`` (B,) vertex positions.
    Returns the crossing points (B, 3) moved to exactly the radius, their positions (B,), whether each was
    found (B,) and, for each, how far the curve below ``start`` gets outside its sphere (B,) m (negative where
    it never leaves it: the shortfall of a failed fit; only computed for those).  Rows not found hold NaN.
    The scan looks at ``window`` vertices below the start first and at the rest only where that finds nothing.
    """
    j0 = np.floor(start).astype(int)
    lo, found = _scan_down(curve, centre, radius_m, j0, window)
    reach = np.full(len(j0), np.inf)
    again = ~found & (j0 > window)
    if np.any(again):
        lo_a, found_a = _scan_down(curve, centre[again], radius_m[again], j0[again], int(j0[again].max()))
        lo[again], found[again] = lo_a, found_a
    missing = ~found
    if np.any(missing):
        d = np.linalg.norm(curve[None, :, :] - centre[missing, None, :], axis=-1) - radius_m[missing, None]
        below = np.arange(curve.shape[0])[None, :] <= j0[missing, None]
        reach[missing] = np.where(below, d, -np.inf).max(axis=1)
    lo = np.where(found, lo, 0)
    a, b = curve[lo], curve[lo + 1]
    seg = b - a
    f = a - centre
    qa = np.einsum("ij,ij->i", seg, seg)
    qb = 2 * np.einsum("ij,ij->i", f, seg)
    qc = np.einsum("ij,ij->i", f, f) - radius_m**2
    sq = np.sqrt(np.maximum(qb * qb - 4 * qa * qc, 0.0))
    qa_safe = np.where(qa > 0, qa, 1.0)
    r1, r2 = (-qb - sq) / (2 * qa_safe), (-qb + sq) / (2 * qa_safe)
    in1 = (r1 >= -1e-9) & (r1 <= 1 + 1e-9)
    in2 = (r2 >= -1e-9) & (r2 <= 1 + 1e-9)
    t = np.where(in2, r2, np.where(in1, r1, np.clip(r2, 0.0, 1.0)))
    t = np.where(qa > 0, np.clip(t, 0.0, 1.0), 1.0)
    point = a + t[:, None] * seg
    v = point - centre
    point = centre + v * (radius_m / np.sqrt(np.einsum("ij,ij->i", v, v)))[:, None]
    point[~found] = np.nan
    pos = np.where(found, lo + t, np.nan)
    return point, pos, found, reach


def _scan_down(
    curve: np.ndarray, centre: np.ndarray, radius_m: np.ndarray, j0: np.ndarray, width: int
) -> tuple[np.ndarray, np.ndarray]:
    """The lower vertex (B,) of the first segment below vertex ``j0`` (B,) that crosses each sphere, looking at
    ``width`` segments at most, and whether one was found (B,).  A crossing is a sign change of
    ``|X - centre| - radius`` or an exact zero at the lower vertex, as in :mod:`hyperik.kinematics.crossing`."""
    steps = np.arange(width + 1)
    idx = j0[:, None] - steps[None, :]  # (B, W+1), descending vertex numbers
    valid = idx >= 0
    pts = curve[np.maximum(idx, 0)]
    diff = pts - centre[:, None, :]
    s = np.sign(np.sqrt(np.einsum("bkj,bkj->bk", diff, diff)) - radius_m[:, None])
    cond = ((s[:, :-1] * s[:, 1:] < 0) | (s[:, 1:] == 0)) & valid[:, 1:]
    found = cond.any(axis=1)
    first = np.argmax(cond, axis=1)
    return j0 - first - 1, found


def reference_directions(p_a: np.ndarray, p_b: np.ndarray, p_u1: np.ndarray) -> np.ndarray:
    """:func:`hyperik.kinematics.arm_angles.reference_direction` for (B, 3) arrays: the unit in-plane directions (B, 3)."""
    chord = p_b - p_a
    chord_n = np.linalg.norm(chord, axis=1)
    c_hat = chord / chord_n[:, None]
    away = 0.5 * (p_a + p_b) - p_u1
    perp = away - np.einsum("ij,ij->i", away, c_hat)[:, None] * c_hat
    perp_n = np.linalg.norm(perp, axis=1)
    scale = np.maximum(np.maximum(chord_n, np.linalg.norm(away, axis=1)), 1.0)
    z0 = np.array([0.0, 0.0, 1.0])
    x0 = np.array([1.0, 0.0, 0.0])
    fz = z0 - c_hat[:, 2:3] * c_hat
    fx = x0 - c_hat[:, 0:1] * c_hat
    fz_n, fx_n = np.linalg.norm(fz, axis=1), np.linalg.norm(fx, axis=1)
    fallback = np.where((fz_n > 1e-6)[:, None], fz / fz_n[:, None], fx / fx_n[:, None])
    use = (perp_n > COLLINEAR_TOL * scale)[:, None]
    return np.where(use, perp / np.where(perp_n > 0, perp_n, 1.0)[:, None], fallback)


def place_arm_joints(
    p_a: np.ndarray, p_b: np.ndarray, psi_rad: np.ndarray, link_length_m: float, p_u1: np.ndarray
) -> np.ndarray:
    """:func:`hyperik.kinematics.arm_angles.place_arm_joint` for B joints: p_a, p_b, p_u1 (B, 3), psi (B,); returns (B, 3)."""
    mid = 0.5 * (p_a + p_b)
    half = 0.5 * np.linalg.norm(p_b - p_a, axis=1)
    radius = np.sqrt(np.maximum(link_length_m**2 - half**2, 0.0))
    z = (p_a - mid) / half[:, None]
    x = reference_directions(p_a, p_b, p_u1)
    y = np.cross(z, x)
    return mid + radius[:, None] * (np.cos(psi_rad)[:, None] * x + np.sin(psi_rad)[:, None] * y)


def joint_angles_batch(
    chain: Chain, points: np.ndarray, q_reference: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`hyperik.kinematics.joint_angles.joint_angles_from_points` for B arms: points (B, M+1, 3) m.

    Returns the joint angles (B, n) rad, with the same branch choice (and the same clipping of a joint at its
    limit, the same free angle where cos b = 0), and how far each arm's worst joint lies beyond the limit (B,)
    rad (0 when all are inside).
    """
    n_arms = points.shape[0]
    L, limit = chain.link_length_m, chain.joint_limit_rad
    alpha = chain.dh_alpha_rad
    R = np.broadcast_to(np.eye(3), (n_arms, 3, 3))
    q = np.empty((n_arms, chain.dof))
    excess = np.zeros(n_arms)
    for j in range(chain.n_ujoints):
        sign = 1.0 if j % 2 == 0 else -1.0
        d = np.einsum("bji,bj->bi", R, points[:, j + 1] - points[:, j]) / L
        b1 = np.arcsin(np.clip(sign * d[:, 2], -1.0, 1.0))
        free = 0.0 if q_reference is None else q_reference[2 * j]
        a1 = np.where(np.hypot(d[:, 0], d[:, 1]) < SINGULAR_TOL, free, np.arctan2(d[:, 1], d[:, 0]))
        a2, b2 = wrap_angle(a1 + np.pi), wrap_angle(np.pi - b1)
        m1 = np.maximum(np.abs(a1), np.abs(b1))
        m2 = np.maximum(np.abs(a2), np.abs(b2))
        in1, in2 = m1 <= limit + LIMIT_ROUNDING_RAD, m2 <= limit + LIMIT_ROUNDING_RAD
        second = (~in1 & in2) | (~in1 & ~in2 & (m2 < m1))
        if q_reference is not None:
            ref_a, ref_b = q_reference[2 * j], q_reference[2 * j + 1]
            c1 = np.abs(wrap_angle(np.clip(a1, -limit, limit) - ref_a)) + np.abs(wrap_angle(np.clip(b1, -limit, limit) - ref_b))
            c2 = np.abs(wrap_angle(np.clip(a2, -limit, limit) - ref_a)) + np.abs(wrap_angle(np.clip(b2, -limit, limit) - ref_b))
            second |= in1 & in2 & (c2 < c1)
        ta, tb = np.where(second, a2, a1), np.where(second, b2, b1)
        inside = np.where(second, in2, in1)
        ta = np.where(inside, np.clip(ta, -limit, limit), ta)
        tb = np.where(inside, np.clip(tb, -limit, limit), tb)
        excess = np.maximum(excess, np.maximum(np.maximum(np.abs(ta), np.abs(tb)) - limit, 0.0))
        q[:, 2 * j], q[:, 2 * j + 1] = ta, tb
        R = R @ _rz_rx(ta, alpha[2 * j]) @ _rz_rx(tb, alpha[2 * j + 1])
    return q, excess


def _rz_rx(theta: np.ndarray, alpha: float) -> np.ndarray:
    """Rotations Rz(theta) Rx(alpha) (B, 3, 3) for angles theta (B,)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    out = np.zeros(theta.shape + (3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = ct, -st * ca, st * sa
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = st, ct * ca, -ct * sa
    out[:, 2, 1], out[:, 2, 2] = sa, ca
    return out
