"""Capsules, compiled: segment distances, and the signed clearance of arms of capsule links (axis ``points``
(M+1, 3) m) against capsule obstacles (a segment ``a``-``b`` and a radius: struts with a ball at every node,
spheres) and between their own links: exact, negative by the translational depth where they overlap.  The
loops read points as tuples straight from their arrays (:func:`_row`), never through a view such as
``points[b, j]``, which is reference-counted, atomically, each time it is made.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.jit import njit

_TINY = 1e-300


def own_links_ceiling_m(link_length_m: float, link_radius_m: float) -> float:
    """The most an arm's least clearance can be (m), wherever the environment is: links two apart are joined by
    one link, so their clearance is at most ``link_length_m - 2 * link_radius_m`` (a straight arm's)."""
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
def _closest(p1: tuple, q1: tuple, p2: tuple, q2: tuple) -> tuple[float, float, float, float, float]:
    """The closest points of the segments p1-q1 and p2-q2 (the second may be a point, the first not): their
    parameters s and t in [0, 1] and the vector (3 numbers) from the second's to the first's.  The lines'
    closest s clamped (0 for parallel lines), t for it clamped, then s again for that t: exact to rounding."""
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
    return s, t, rx + s * d1x - t * d2x, ry + s * d1y - t * d2y, rz + s * d1z - t * d2z


@njit
def _distance(p1: tuple, q1: tuple, p2: tuple, q2: tuple) -> float:
    _, _, gx, gy, gz = _closest(p1, q1, p2, q2)
    return np.sqrt(gx * gx + gy * gy + gz * gz)


@njit
def _point(v: np.ndarray) -> tuple[float, float, float]:
    return v[0], v[1], v[2]


@njit
def _row(x: np.ndarray, i: int) -> tuple[float, float, float]:
    return x[i, 0], x[i, 1], x[i, 2]


@njit
def _row2(x: np.ndarray, b: int, i: int) -> tuple[float, float, float]:
    return x[b, i, 0], x[b, i, 1], x[b, i, 2]


@njit
def _link_obstacle(points: np.ndarray, b: int, j: int, caps: Capsules, k: int) -> float:
    return _distance(_row2(points, b, j), _row2(points, b, j + 1), _row(caps.a, k), _row(caps.b, k))


@njit
def _link_link(points: np.ndarray, b: int, i: int, j: int) -> float:
    return _distance(_row2(points, b, i), _row2(points, b, i + 1), _row2(points, b, j), _row2(points, b, j + 1))


@njit
def segment_distances(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """The distances (N,) between segments p1-q1 and p2-q2, ends (N, 3) each (the second may be a point)."""
    out = np.empty(p1.shape[0])
    for i in range(p1.shape[0]):
        out[i] = _distance(_row(p1, i), _row(q1, i), _row(p2, i), _row(q2, i))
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
    a lower bound of its clearance (from one link's middle to the other segment, less that link's half length
    and both radii) lies below the least found so far."""
    n_arms, n_links = points.shape[0], points.shape[1] - 1
    out = np.full(n_arms, cap_m)
    centre = np.empty((n_links, 3))
    half = np.empty(n_links)
    for b in range(n_arms):
        for j in range(n_links):
            sq = 0.0
            for r in range(3):
                centre[j, r] = 0.5 * (points[b, j, r] + points[b, j + 1, r])
                sq += (points[b, j + 1, r] - points[b, j, r]) ** 2
            half[j] = 0.5 * np.sqrt(sq)
        best = cap_m
        for j in range(n_links):
            for k in range(caps.radius_m.shape[0]):
                if _farther(_row(centre, j), _row(caps.a, k), _row(caps.b, k), half[j] + radius_m + caps.radius_m[k],
                            best):
                    continue
                best = min(best, _link_obstacle(points, b, j, caps, k) - caps.radius_m[k] - radius_m)
        for k in range(pairs.shape[0]):
            i, j = pairs[k, 0], pairs[k, 1]
            if _farther(_row(centre, i), _row2(points, b, j), _row2(points, b, j + 1), half[i] + 2.0 * radius_m, best):
                continue
            best = min(best, _link_link(points, b, i, j) - 2.0 * radius_m)
        out[b] = best
    return out


@njit
def _farther(c: tuple, a: tuple, b: tuple, reach: float, bound: float) -> bool:
    """Whether every point within ``reach`` of the point ``c`` lies more than ``bound`` from the segment a-b."""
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


@njit
def _unit_between(g: tuple, d1: np.ndarray, d2: np.ndarray) -> tuple[float, float, float]:
    """The unit vector along ``g`` (3 numbers), from the obstacle's closest point to the link's; where the two
    axes meet (g = 0) a direction across both, d1 x d2, or across d1 alone."""
    norm = np.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
    if norm > _TINY:
        return g[0] / norm, g[1] / norm, g[2] / norm
    for k in range(4):
        if k == 0:
            e0, e1, e2 = d2[0], d2[1], d2[2]
        else:
            e0, e1, e2 = (1.0 if k == 1 else 0.0), (1.0 if k == 2 else 0.0), (1.0 if k == 3 else 0.0)
        c0, c1, c2 = d1[1] * e2 - d1[2] * e1, d1[2] * e0 - d1[0] * e2, d1[0] * e1 - d1[1] * e0
        norm = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        if norm > 1e-9 * max(np.sqrt(d1[0] ** 2 + d1[1] ** 2 + d1[2] ** 2), _TINY):
            return c0 / norm, c1 / norm, c2 / norm
    return 1.0, 0.0, 0.0


@njit
def _add_witness(jac: np.ndarray, j: int, s: float, n: tuple, sign: float, row: np.ndarray) -> None:
    """``row += sign n . ((1 - s) J_j + s J_j+1)`` (n,): the rate along ``n`` of the point at s on link j per
    joint rate, from the axis points' Jacobians ``jac`` (M+1, 3, n)."""
    for i in range(row.shape[0]):
        a = n[0] * jac[j, 0, i] + n[1] * jac[j, 1, i] + n[2] * jac[j, 2, i]
        b = n[0] * jac[j + 1, 0, i] + n[1] * jac[j + 1, 1, i] + n[2] * jac[j + 1, 2, i]
        row[i] += sign * ((1.0 - s) * a + s * b)


@njit
def capsule_terms(
    points: np.ndarray, jac: np.ndarray, caps: Capsules, pairs: np.ndarray, radius_m: float, below_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The clearance terms of one arm below ``below_m`` against the capsule obstacles and between the link
    pairs ``pairs`` (P, 2), of its axis ``points`` (M+1, 3) m with Jacobians ``jac`` (M+1, 3, n) m/rad: the
    values (T,) m, the gradients (T, n) m/rad (the unit vector between the closest points applied to how they
    move), the link (T,) and what it meets (T,): the capsule's index, or -1 - i for link i."""
    n_links, n = points.shape[0] - 1, jac.shape[2]
    n_caps, n_pairs = caps.radius_m.shape[0], pairs.shape[0]
    size = n_links * n_caps + n_pairs
    values = np.empty(size)
    link = np.empty(size, np.int64)
    other = np.empty(size, np.int64)
    wit = np.empty((size, 5))  # s, t, unit direction
    centre = np.empty((n_links, 3))
    half = np.empty(n_links)
    for j in range(n_links):
        sq = 0.0
        for r in range(3):
            centre[j, r] = 0.5 * (points[j, r] + points[j + 1, r])
            sq += (points[j + 1, r] - points[j, r]) ** 2
        half[j] = 0.5 * np.sqrt(sq)
    count = 0
    for j in range(n_links):
        for k in range(n_caps):
            if _farther(_row(centre, j), _row(caps.a, k), _row(caps.b, k), half[j] + radius_m + caps.radius_m[k], below_m):
                continue
            s, t, gx, gy, gz = _closest(_row(points, j), _row(points, j + 1), _row(caps.a, k), _row(caps.b, k))
            value = np.sqrt(gx * gx + gy * gy + gz * gz) - caps.radius_m[k] - radius_m
            if not value < below_m:
                continue
            u = _unit_between((gx, gy, gz), points[j + 1] - points[j], caps.b[k] - caps.a[k])
            values[count], link[count], other[count] = value, j, k
            wit[count, 0], wit[count, 1], wit[count, 2], wit[count, 3], wit[count, 4] = s, t, u[0], u[1], u[2]
            count += 1
    for k in range(n_pairs):
        i, j = pairs[k, 0], pairs[k, 1]
        if _farther(_row(centre, i), _row(points, j), _row(points, j + 1), half[i] + 2.0 * radius_m, below_m):
            continue
        s, t, gx, gy, gz = _closest(_row(points, i), _row(points, i + 1), _row(points, j), _row(points, j + 1))
        value = np.sqrt(gx * gx + gy * gy + gz * gz) - 2.0 * radius_m
        if not value < below_m:
            continue
        u = _unit_between((gx, gy, gz), points[i + 1] - points[i], points[j + 1] - points[j])
        values[count], link[count], other[count] = value, i, -1 - j
        wit[count, 0], wit[count, 1], wit[count, 2], wit[count, 3], wit[count, 4] = s, t, u[0], u[1], u[2]
        count += 1
    gradients = np.zeros((count, n))
    for c in range(count):
        u = (wit[c, 2], wit[c, 3], wit[c, 4])
        _add_witness(jac, link[c], wit[c, 0], u, 1.0, gradients[c])
        if other[c] < 0:
            _add_witness(jac, -1 - other[c], wit[c, 1], u, -1.0, gradients[c])
    return values[:count].copy(), gradients, link[:count].copy(), other[:count].copy()
