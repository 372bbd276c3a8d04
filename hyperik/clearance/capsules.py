"""Capsules, compiled: the distance between two segments, and the signed clearance of arms of capsule links
against capsule obstacles (truss struts with a ball at every node, spheres) and between their own links.

An arm is its axis polyline ``points`` (M+1, 3) m; link j is ``points[j]..points[j+1]``, a capsule of the link
radius.  A capsule obstacle is a segment ``a``-``b`` (a point where they coincide) and a radius.  The clearance
of two capsules is the distance of their segments minus both radii: exact, negative by the translational depth
where they overlap, continuous through contact.

The least clearance of an arm (:func:`least_clearances`) skips every pair that is already farther apart than
the least clearance found so far (or than a cap, where clearance beyond it is not wanted), by a cheap lower
bound, so that only the pairs near each other are measured exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.jit import njit

_TINY = 1e-300


def own_links_ceiling_m(link_length_m: float, link_radius_m: float) -> float:
    """The most an arm's least clearance can be (m), wherever the environment is: links two apart (the nearest
    pair of non-adjacent links, which the least clearance measures) are joined by one link, so their ends are
    ``link_length_m`` apart and their clearance is at most ``link_length_m - 2 * link_radius_m``; a straight
    stretch of arm has exactly that."""
    return float(link_length_m) - 2.0 * float(link_radius_m)


class Capsules(NamedTuple):
    """K capsule obstacles: segment ends ``a``, ``b`` (K, 3) m and radii ``radius_m`` (K,)."""

    a: np.ndarray
    b: np.ndarray
    radius_m: np.ndarray


def capsules(a: np.ndarray, b: np.ndarray, radius_m: np.ndarray) -> Capsules:
    """The capsule obstacles of segment ends ``a``, ``b`` (K, 3) m and radii (K,)."""
    return Capsules(
        np.ascontiguousarray(a, dtype=float).reshape(-1, 3), np.ascontiguousarray(b, dtype=float).reshape(-1, 3),
        np.ascontiguousarray(radius_m, dtype=float).reshape(-1),
    )


@njit
def _distance(p1: tuple, q1: tuple, p2: tuple, q2: tuple) -> float:
    """Distance (m) between the segments p1-q1 and p2-q2, each end three numbers; the second may be a point, the
    first not.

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
def _point(v: np.ndarray) -> tuple[float, float, float]:
    return v[0], v[1], v[2]


@njit
def _link_obstacle(points: np.ndarray, b: int, j: int, caps: Capsules, k: int) -> float:
    """The distance of link j of arm b to the segment of capsule k."""
    return _distance(_point(points[b, j]), _point(points[b, j + 1]), _point(caps.a[k]), _point(caps.b[k]))


@njit
def _link_link(points: np.ndarray, b: int, i: int, j: int) -> float:
    """The distance of links i and j of arm b."""
    return _distance(_point(points[b, i]), _point(points[b, i + 1]), _point(points[b, j]), _point(points[b, j + 1]))


@njit
def segment_distances(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """The distances (N,) between N pairs of segments p1-q1 and p2-q2, the ends (N, 3) each (the second of a
    pair may be a point, the first not)."""
    out = np.empty(p1.shape[0])
    for i in range(p1.shape[0]):
        out[i] = _distance(_point(p1[i]), _point(q1[i]), _point(p2[i]), _point(q2[i]))
    return out


@njit
def link_clearances(points: np.ndarray, caps: Capsules, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Clearance (B, M) of every link of the arms ``points`` (B, M+1, 3) to its nearest capsule obstacle, and
    that obstacle's index (B, M); +inf and 0 where there are none."""
    n_arms, n_links = points.shape[0], points.shape[1] - 1
    best = np.full((n_arms, n_links), np.inf)
    which = np.zeros((n_arms, n_links), dtype=np.int64)
    for b in range(n_arms):
        for j in range(n_links):
            for k in range(caps.radius_m.shape[0]):
                d = _link_obstacle(points, b, j, caps, k) - caps.radius_m[k] - radius_m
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
            out[b, k] = _link_link(points, b, pairs[k, 0], pairs[k, 1]) - 2.0 * radius_m
    return out


@njit
def least_clearances(
    points: np.ndarray, caps: Capsules, pairs: np.ndarray, radius_m: float, cap_m: float
) -> np.ndarray:
    """The least clearance (B,) of each arm ``points`` (B, M+1, 3), to the capsule obstacles and between the
    link pairs ``pairs`` (P, 2), or ``cap_m`` where it is larger (+inf: no cap).  A pair is measured only where
    a lower bound of its clearance, the distance from one link's middle to the other segment less the link's
    half length and both radii, lies below the least clearance found so far."""
    n_arms, n_links = points.shape[0], points.shape[1] - 1
    out = np.full(n_arms, cap_m)
    centre = np.empty((n_links, 3))
    half = np.empty(n_links)
    for b in range(n_arms):
        for j in range(n_links):
            p, q = points[b, j], points[b, j + 1]
            sq = 0.0
            for r in range(3):
                centre[j, r] = 0.5 * (p[r] + q[r])
                sq += (q[r] - p[r]) ** 2
            half[j] = 0.5 * np.sqrt(sq)
        best = cap_m
        for j in range(n_links):
            for k in range(caps.radius_m.shape[0]):
                if _farther(centre[j], caps.a[k], caps.b[k], half[j] + radius_m + caps.radius_m[k], best):
                    continue
                best = min(best, _link_obstacle(points, b, j, caps, k) - caps.radius_m[k] - radius_m)
        for k in range(pairs.shape[0]):
            i, j = pairs[k, 0], pairs[k, 1]
            if _farther(centre[i], points[b, j], points[b, j + 1], half[i] + 2.0 * radius_m, best):
                continue
            best = min(best, _link_link(points, b, i, j) - 2.0 * radius_m)
        out[b] = best
    return out


@njit
def _farther(c: np.ndarray, a: np.ndarray, b: np.ndarray, reach: float, bound: float) -> bool:
    """Whether every point within ``reach`` of the point ``c`` lies more than ``bound`` from the segment a-b:
    the distance from c to the segment exceeds ``bound + reach``."""
    gap = bound + reach
    if gap < 0.0:
        return True
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    ex, ey, ez = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    length2 = dx * dx + dy * dy + dz * dz
    t = 0.0
    if length2 > 0.0:
        t = min(max((ex * dx + ey * dy + ez * dz) / length2, 0.0), 1.0)
    fx, fy, fz = ex - t * dx, ey - t * dy, ez - t * dz
    return fx * fx + fy * fy + fz * fz > gap * gap
