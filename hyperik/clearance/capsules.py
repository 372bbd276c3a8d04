"""Capsules, compiled: the distance between two segments, and the signed clearance of arms of capsule links
against capsule obstacles (truss struts with a ball at every node, spheres) and between their own links.

An arm is its axis polyline ``points`` (M+1, 3) m; link j is ``points[j]..points[j+1]``, a capsule of the link
radius.  A capsule obstacle is a segment ``a``-``b`` (a point where they coincide) and a radius.  The clearance
of two capsules is the distance of their segments minus both radii: exact, negative by the translational depth
where they overlap, continuous through contact.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.jit import njit

_TINY = 1e-300


class Capsules(NamedTuple):
    """K capsule obstacles: segment ends ``a``, ``b`` (K, 3) m and radii ``radius_m`` (K,)."""

    a: np.ndarray
    b: np.ndarray
    radius_m: np.ndarray


@njit
def segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """Distance (m) between the segments p1-q1 and p2-q2 (3,); the second may be a point, the first not.

    The closest points of the two lines, s clamped to the first segment (0 for parallel lines), then t for
    that s clamped to the second, then s again for that t: exact up to rounding."""
    d1x, d1y, d1z = q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2]
    d2x, d2y, d2z = q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2]
    rx, ry, rz = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
    a = max(d1x * d1x + d1y * d1y + d1z * d1z, _TINY)
    e = d2x * d2x + d2y * d2y + d2z * d2z
    b = d1x * d2x + d1y * d2y + d1z * d2z
    c = d1x * rx + d1y * ry + d1z * rz
    f = d2x * rx + d2y * ry + d2z * rz
    denom = a * e - b * b
    s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > 0.0 else 0.0
    t = min(max((b * s + f) / e, 0.0), 1.0) if e > 0.0 else 0.0
    s = min(max((b * t - c) / a, 0.0), 1.0)
    gx, gy, gz = rx + s * d1x - t * d2x, ry + s * d1y - t * d2y, rz + s * d1z - t * d2z
    return np.sqrt(gx * gx + gy * gy + gz * gz)


@njit
def segment_distances(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """:func:`segment_distance` of N pairs of segments, the ends (N, 3) each: (N,)."""
    out = np.empty(p1.shape[0])
    for i in range(p1.shape[0]):
        out[i] = segment_distance(p1[i], q1[i], p2[i], q2[i])
    return out


@njit
def link_clearances(points: np.ndarray, caps: Capsules, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Clearance (B, M) of every link of the arms ``points`` (B, M+1, 3) to its nearest capsule obstacle, and
    that obstacle's index (B, M); +inf and 0 where there are none."""
    n_arms, n_pts = points.shape[0], points.shape[1]
    best = np.full((n_arms, n_pts - 1), np.inf)
    which = np.zeros((n_arms, n_pts - 1), dtype=np.int64)
    for b in range(n_arms):
        for j in range(n_pts - 1):
            for k in range(caps.radius_m.shape[0]):
                d = segment_distance(points[b, j], points[b, j + 1], caps.a[k], caps.b[k]) - caps.radius_m[k] - radius_m
                if d < best[b, j]:
                    best[b, j], which[b, j] = d, k
    return best, which


@njit
def self_clearances(points: np.ndarray, pairs: np.ndarray, radius_m: float) -> np.ndarray:
    """Clearance (B, P) between the link pairs ``pairs`` (P, 2) (0-based, non-adjacent) of the arms ``points``
    (B, M+1, 3): both radii subtracted."""
    out = np.empty((points.shape[0], pairs.shape[0]))
    for b in range(points.shape[0]):
        for k in range(pairs.shape[0]):
            i, j = pairs[k, 0], pairs[k, 1]
            d = segment_distance(points[b, i], points[b, i + 1], points[b, j], points[b, j + 1])
            out[b, k] = d - 2.0 * radius_m
    return out


@njit
def least_clearances(points: np.ndarray, caps: Capsules, pairs: np.ndarray, radius_m: float) -> np.ndarray:
    """The least clearance (B,) of each arm ``points`` (B, M+1, 3): to the capsule obstacles and between the
    link pairs ``pairs`` (P, 2); +inf where there is neither."""
    out = np.full(points.shape[0], np.inf)
    env, _ = link_clearances(points, caps, radius_m)
    own = self_clearances(points, pairs, radius_m)
    for b in range(points.shape[0]):
        for j in range(env.shape[1]):
            out[b] = min(out[b], env[b, j])
        for k in range(own.shape[1]):
            out[b] = min(out[b], own[b, k])
    return out
