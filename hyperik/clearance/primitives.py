"""Boxes and cylinders, compiled: the signed distance of a segment (a link's axis) to each, in the obstacle's
frame (posed ones come as rotations ``R`` (K, 3, 3), columns the local axes, and centres ``c`` (K, 3)).  A box
|x_i| <= half_i: apart, the least distance from the segment's ends to it and from the segment to its 12 edges;
inside, minus the translational depth on the separating axes.  A cylinder about the local z: the solid's
signed distance minimised along the segment by golden section (about 1e-12 of its length), never below.
"""

from __future__ import annotations

import numpy as np

from hyperik.clearance.capsules import _distance, _row2
from hyperik.jit import njit

GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
GOLDEN_ITERATIONS = 60
_EDGE_TOL = 1e-9  # a cross of a box axis with the segment shorter than this (relative) gives no direction


@njit
def _point_box(x0: float, x1: float, x2: float, half: np.ndarray) -> float:
    d0 = max(abs(x0) - half[0], 0.0)
    d1 = max(abs(x1) - half[1], 0.0)
    d2 = max(abs(x2) - half[2], 0.0)
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@njit
def segment_box(p: tuple, q: tuple, half: np.ndarray) -> float:
    """Signed distance (m) from the segment p-q (three numbers each) to the box |x_i| <= half_i (3,)."""
    apart = min(_point_box(p[0], p[1], p[2], half), _point_box(q[0], q[1], q[2], half))
    lo, hi = np.empty(3), np.empty(3)
    for axis in range(3):
        a, b = (axis + 1) % 3, (axis + 2) % 3
        for s1 in (-1.0, 1.0):
            for s2 in (-1.0, 1.0):
                lo[a], lo[b], lo[axis] = s1 * half[a], s2 * half[b], -half[axis]
                hi[a], hi[b], hi[axis] = lo[a], lo[b], half[axis]
                apart = min(apart, _distance(p, q, (lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2])))
    d = (q[0] - p[0], q[1] - p[1], q[2] - p[2])
    length = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    depth = np.inf
    u = np.empty(3)
    for k in range(6):
        if k < 3:
            u[0], u[1], u[2] = 0.0, 0.0, 0.0
            u[k] = 1.0
        else:  # e_i x d
            i = k - 3
            e = (1.0 if i == 0 else 0.0, 1.0 if i == 1 else 0.0, 1.0 if i == 2 else 0.0)
            u[0], u[1], u[2] = e[1] * d[2] - e[2] * d[1], e[2] * d[0] - e[0] * d[2], e[0] * d[1] - e[1] * d[0]
            norm = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
            if not norm > _EDGE_TOL * length:
                continue
            u[0], u[1], u[2] = u[0] / norm, u[1] / norm, u[2] / norm
        reach = abs(u[0]) * half[0] + abs(u[1]) * half[1] + abs(u[2]) * half[2]
        sp = u[0] * p[0] + u[1] * p[1] + u[2] * p[2]
        sq = u[0] * q[0] + u[1] * q[1] + u[2] * q[2]
        depth = min(depth, min(reach - min(sp, sq), reach + max(sp, sq)))
    return -depth if depth > 0.0 else apart


@njit
def _point_cylinder(x0: float, x1: float, x2: float, radius_m: float, half_m: float) -> float:
    dr = np.hypot(x0, x1) - radius_m
    dz = abs(x2) - half_m
    return np.hypot(max(dr, 0.0), max(dz, 0.0)) + min(max(dr, dz), 0.0)


@njit
def _cylinder_at(p: tuple, d: tuple, t: float, radius_m: float, half_m: float) -> float:
    return _point_cylinder(p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2], radius_m, half_m)


@njit
def segment_cylinder(p: tuple, q: tuple, radius_m: float, half_m: float) -> float:
    """The least signed distance (m) of the points of the segment p-q to the solid cylinder of ``radius_m`` and
    half length ``half_m`` about z, by golden section."""
    d = (q[0] - p[0], q[1] - p[1], q[2] - p[2])
    best = min(_point_cylinder(p[0], p[1], p[2], radius_m, half_m), _point_cylinder(q[0], q[1], q[2], radius_m, half_m))
    lo, hi = 0.0, 1.0
    x1, x2 = hi - GOLDEN * (hi - lo), lo + GOLDEN * (hi - lo)
    f1, f2 = _cylinder_at(p, d, x1, radius_m, half_m), _cylinder_at(p, d, x2, radius_m, half_m)
    for _ in range(GOLDEN_ITERATIONS):
        if f1 < f2:
            hi = x2
            x_new = hi - GOLDEN * (hi - lo)
            x2, f2 = x1, f1
            x1, f1 = x_new, _cylinder_at(p, d, x_new, radius_m, half_m)
        else:
            lo = x1
            x_new = lo + GOLDEN * (hi - lo)
            x1, f1 = x2, f2
            x2, f2 = x_new, _cylinder_at(p, d, x_new, radius_m, half_m)
    return min(best, min(f1, f2))


@njit
def local_point(x: tuple, R: np.ndarray, c: np.ndarray, k: int) -> tuple[float, float, float]:
    """The base point ``x`` (3 numbers) in the frame of obstacle k: ``(x - c[k]) R[k]``."""
    y0, y1, y2 = x[0] - c[k, 0], x[1] - c[k, 1], x[2] - c[k, 2]
    return (
        y0 * R[k, 0, 0] + y1 * R[k, 1, 0] + y2 * R[k, 2, 0],
        y0 * R[k, 0, 1] + y1 * R[k, 1, 1] + y2 * R[k, 2, 1],
        y0 * R[k, 0, 2] + y1 * R[k, 1, 2] + y2 * R[k, 2, 2],
    )


@njit
def _box_lower_bound(p: tuple, q: tuple, half: np.ndarray) -> float:
    """A lower bound (m) of the signed distance from the segment p-q to the box |x_i| <= half_i: the largest
    gap between their extents along one of the box's axes, else -inf (the segment may enter the box)."""
    gap = -np.inf
    for i in range(3):
        gap = max(gap, min(p[i], q[i]) - half[i], -half[i] - max(p[i], q[i]))
    return gap if gap > 0.0 else -np.inf


@njit
def box_distances(points: np.ndarray, R: np.ndarray, c: np.ndarray, half: np.ndarray,
                  enough_m: np.ndarray) -> np.ndarray:
    """(B, M, K) signed distance (m) of every link axis of the arms ``points`` (B, M+1, 3) to every box (posed
    by ``R``, ``c``, half extents ``half`` (K, 3)).  Where a lower bound (:func:`_box_lower_bound`) is at
    least ``enough_m[b]`` (B,), it stands for the distance: no value below ``enough_m`` is missed (+inf: all
    exact)."""
    n_arms, n_links, n_boxes = points.shape[0], points.shape[1] - 1, half.shape[0]
    out = np.empty((n_arms, n_links, n_boxes))
    for b in range(n_arms):
        for k in range(n_boxes):
            for j in range(n_links):
                p, q = local_point(_row2(points, b, j), R, c, k), local_point(_row2(points, b, j + 1), R, c, k)
                if enough_m[b] < np.inf:
                    low = _box_lower_bound(p, q, half[k])
                    if low >= enough_m[b]:
                        out[b, j, k] = low
                        continue
                out[b, j, k] = segment_box(p, q, half[k])
    return out


@njit
def cylinder_distances(points: np.ndarray, R: np.ndarray, c: np.ndarray, radius_m: np.ndarray,
                       half_m: np.ndarray) -> np.ndarray:
    """(B, M, K) least signed distance (m) of every link axis of the arms ``points`` (B, M+1, 3) to every
    cylinder (posed by ``R``, ``c``; radii and half lengths (K,))."""
    n_arms, n_links, n_cyl = points.shape[0], points.shape[1] - 1, radius_m.shape[0]
    out = np.empty((n_arms, n_links, n_cyl))
    for b in range(n_arms):
        for k in range(n_cyl):
            for j in range(n_links):
                p, q = local_point(_row2(points, b, j), R, c, k), local_point(_row2(points, b, j + 1), R, c, k)
                out[b, j, k] = segment_cylinder(p, q, radius_m[k], half_m[k])
    return out


@njit
def least_to_primitives(points: np.ndarray, obs, radius_m: float,
                        least_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The least (B,) of ``least_m`` (B,) and each arm's clearance (m) to the boxes and cylinders of ``obs``
    (:class:`~hyperik.clearance.collision.Obstacles`), exact wherever below, for the arms ``points`` (B, M+1,
    3) of links of ``radius_m``, but where a link's axis enters a cylinder; those links that could still go
    below it, (arm, link, cylinder) (P, 3), their signed distance (P,) (negative) and their signed distance to
    the cylinder's bounding box (P,) (at most the capsule's clearance plus ``radius_m``)."""
    n_arms, n_links = points.shape[0], points.shape[1] - 1
    n_box, n_cyl = obs.box_half.shape[0], obs.cyl_radius.shape[0]
    least = least_m.copy()
    where = np.empty((n_arms * n_links * n_cyl, 3), dtype=np.int64)
    depth = np.empty(n_arms * n_links * n_cyl)
    box_bound = np.empty(n_arms * n_links * n_cyl)
    bounding = np.empty(3)
    count = 0
    for b in range(n_arms):
        best = least[b]
        for k in range(n_box):
            for j in range(n_links):
                p = local_point(_row2(points, b, j), obs.box_R, obs.box_c, k)
                q = local_point(_row2(points, b, j + 1), obs.box_R, obs.box_c, k)
                if _box_lower_bound(p, q, obs.box_half[k]) - radius_m >= best:
                    continue
                best = min(best, segment_box(p, q, obs.box_half[k]) - radius_m)
        for k in range(n_cyl):
            r_k, h_k = obs.cyl_radius[k], obs.cyl_half[k]
            for j in range(n_links):
                p = local_point(_row2(points, b, j), obs.cyl_R, obs.cyl_c, k)
                q = local_point(_row2(points, b, j + 1), obs.cyl_R, obs.cyl_c, k)
                if _distance(p, q, (0.0, 0.0, -h_k), (0.0, 0.0, h_k)) - r_k - radius_m >= best:
                    continue
                sd = segment_cylinder(p, q, r_k, h_k)
                if sd >= 0.0:
                    best = min(best, sd - radius_m)
                    continue
                bounding[0], bounding[1], bounding[2] = r_k, r_k, h_k
                where[count, 0], where[count, 1], where[count, 2] = b, j, k
                depth[count] = sd
                box_bound[count] = segment_box(p, q, bounding)
                count += 1
        least[b] = best
    return least, where[:count], depth[:count], box_bound[:count]


@njit
def segment_box_distances(p: np.ndarray, q: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(N,) signed distance (m) of the segments p-q (N, 3) to boxes |x_i| <= half_i (N, 3), in their frames."""
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        out[i] = segment_box((p[i, 0], p[i, 1], p[i, 2]), (q[i, 0], q[i, 1], q[i, 2]), half[i])
    return out


@njit
def segment_cylinder_distances(p: np.ndarray, q: np.ndarray, radius_m: np.ndarray, half_m: np.ndarray) -> np.ndarray:
    """(N,) least signed distance (m) of the segments p-q (N, 3) to cylinders (N,) about z, in their frames."""
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        out[i] = segment_cylinder((p[i, 0], p[i, 1], p[i, 2]), (q[i, 0], q[i, 1], q[i, 2]), radius_m[i], half_m[i])
    return out
