"""Boxes and cylinders, compiled: the signed distance of segments (the links' axes) to them, for many arms at once.

A box is ``|x_i| <= half_i`` in its own frame, a cylinder the solid ``hypot(x, y) <= radius, |z| <= half`` in its
own; an obstacle's pose maps its frame to the base frame (a 4 x 4 ``T_base_local``), and points are taken into
it by ``R^T (p - c)``.

- box: apart, the least of the distances from the segment's ends to the box and from the segment to the 12
  box edges (exact: a segment's nearest point to a box is an end or lies against an edge); axis inside or
  through the box, minus the translational depth of the segment, found on the separating-axis directions (the 3
  face normals and the crosses of the segment with the 3 edge directions).
- cylinder: the convex signed distance of the solid cylinder, minimised along the segment by golden section
  (``GOLDEN_ITERATIONS``: the bracket shrinks to 0.618**60, about 3e-13 of the segment).  Where the minimum is
  negative (the axis inside) the caller measures the depth another way
  (:meth:`hyperik.clearance.collision.CollisionScene`: fcl's EPA).
"""

from __future__ import annotations

import numpy as np

from hyperik.clearance.capsules import _distance, _point
from hyperik.jit import njit

GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
GOLDEN_ITERATIONS = 60


@njit
def _local(T: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """``out = R^T (x - c)`` (3,): the base-frame point ``x`` in the frame of the pose ``T`` (4, 4)."""
    d0, d1, d2 = x[0] - T[0, 3], x[1] - T[1, 3], x[2] - T[2, 3]
    for j in range(3):
        out[j] = d0 * T[0, j] + d1 * T[1, j] + d2 * T[2, j]


@njit
def _point_box(x: np.ndarray, half: np.ndarray) -> float:
    acc = 0.0
    for i in range(3):
        d = max(abs(x[i]) - half[i], 0.0)
        acc += d * d
    return np.sqrt(acc)


@njit
def segment_box(p: np.ndarray, q: np.ndarray, half: np.ndarray) -> float:
    """Signed distance (m) from the segment p-q (3,) to the box ``|x_i| <= half_i`` (3,), in the box frame:
    the distance apart, minus the translational penetration depth inside (see the module)."""
    apart = min(_point_box(p, half), _point_box(q, half))
    for axis in range(3):
        o1, o2 = (axis + 1) % 3, (axis + 2) % 3
        for s1 in (-1.0, 1.0):
            for s2 in (-1.0, 1.0):
                a = np.zeros(3)
                b = np.zeros(3)
                a[o1], a[o2], a[axis] = s1 * half[o1], s2 * half[o2], -half[axis]
                b[o1], b[o2], b[axis] = s1 * half[o1], s2 * half[o2], half[axis]
                apart = min(apart, _distance(_point(p), _point(q), _point(a), _point(b)))
    d0, d1, d2 = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    length = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    depth = np.inf
    axis_vec = np.empty(3)
    for k in range(6):
        if k < 3:
            axis_vec[:] = 0.0
            axis_vec[k] = 1.0
        else:  # e_i x d
            i = k - 3
            e0, e1, e2 = (1.0 if i == 0 else 0.0), (1.0 if i == 1 else 0.0), (1.0 if i == 2 else 0.0)
            c0, c1, c2 = e1 * d2 - e2 * d1, e2 * d0 - e0 * d2, e0 * d1 - e1 * d0
            norm = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            if not norm > 1e-9 * length:
                continue
            axis_vec[0], axis_vec[1], axis_vec[2] = c0 / norm, c1 / norm, c2 / norm
        reach = abs(axis_vec[0]) * half[0] + abs(axis_vec[1]) * half[1] + abs(axis_vec[2]) * half[2]
        sp = axis_vec[0] * p[0] + axis_vec[1] * p[1] + axis_vec[2] * p[2]
        sq = axis_vec[0] * q[0] + axis_vec[1] * q[1] + axis_vec[2] * q[2]
        depth = min(depth, min(reach - min(sp, sq), reach + max(sp, sq)))
    return -depth if depth > 0.0 else apart


@njit
def point_cylinder(x: np.ndarray, radius: float, half: float) -> float:
    """Signed distance (m) from the point ``x`` (3,) to the solid cylinder about z of ``radius`` and half length
    ``half``, centred (negative inside)."""
    dr = np.hypot(x[0], x[1]) - radius
    dz = abs(x[2]) - half
    return np.hypot(max(dr, 0.0), max(dz, 0.0)) + min(max(dr, dz), 0.0)


@njit
def _along(p: np.ndarray, q: np.ndarray, t: float, out: np.ndarray) -> np.ndarray:
    for i in range(3):
        out[i] = p[i] + t * (q[i] - p[i])
    return out


@njit
def segment_cylinder(p: np.ndarray, q: np.ndarray, radius: float, half: float) -> float:
    """The least signed distance (m) of the points of the segment p-q (3,) to the cylinder of
    :func:`point_cylinder` (in its frame), by golden section (convex along the segment)."""
    x = np.empty(3)
    best = min(point_cylinder(p, radius, half), point_cylinder(q, radius, half))
    lo, hi = 0.0, 1.0
    x1, x2 = hi - GOLDEN * (hi - lo), lo + GOLDEN * (hi - lo)
    f1 = point_cylinder(_along(p, q, x1, x), radius, half)
    f2 = point_cylinder(_along(p, q, x2, x), radius, half)
    for _ in range(GOLDEN_ITERATIONS):
        if f1 < f2:
            hi = x2
            x_new = hi - GOLDEN * (hi - lo)
            f_new = point_cylinder(_along(p, q, x_new, x), radius, half)
            x2, f2, x1, f1 = x1, f1, x_new, f_new
        else:
            lo = x1
            x_new = lo + GOLDEN * (hi - lo)
            f_new = point_cylinder(_along(p, q, x_new, x), radius, half)
            x1, f1, x2, f2 = x2, f2, x_new, f_new
    return min(best, min(f1, f2))


@njit
def box_clearances(points: np.ndarray, T: np.ndarray, half: np.ndarray, radius_m: float) -> np.ndarray:
    """Clearance (B, M, K) m of every link (radius ``radius_m``) of the arms ``points`` (B, M+1, 3) to each of K
    boxes posed by ``T`` (K, 4, 4) with half extents ``half`` (K, 3)."""
    n_arms, n_links, n_boxes = points.shape[0], points.shape[1] - 1, T.shape[0]
    out = np.empty((n_arms, n_links, n_boxes))
    pl, ql = np.empty(3), np.empty(3)
    for b in range(n_arms):
        for j in range(n_links):
            for k in range(n_boxes):
                _local(T[k], points[b, j], pl)
                _local(T[k], points[b, j + 1], ql)
                out[b, j, k] = segment_box(pl, ql, half[k]) - radius_m
    return out


@njit
def cylinder_distances(points: np.ndarray, T: np.ndarray, radius: np.ndarray, half: np.ndarray) -> np.ndarray:
    """The least signed distance (B, M, K) m of the axis of every link of the arms ``points`` (B, M+1, 3) to each
    of K cylinders posed by ``T`` (K, 4, 4), of radii ``radius`` (K,) and half lengths ``half`` (K,)."""
    n_arms, n_links, n_cyl = points.shape[0], points.shape[1] - 1, T.shape[0]
    out = np.empty((n_arms, n_links, n_cyl))
    pl, ql = np.empty(3), np.empty(3)
    for b in range(n_arms):
        for j in range(n_links):
            for k in range(n_cyl):
                _local(T[k], points[b, j], pl)
                _local(T[k], points[b, j + 1], ql)
                out[b, j, k] = segment_cylinder(pl, ql, radius[k], half[k])
    return out


@njit
def segment_boxes(p: np.ndarray, q: np.ndarray, half: np.ndarray) -> np.ndarray:
    """:func:`segment_box` of N segments p-q (N, 3) each against its box ``half`` (N, 3), in the boxes' frames."""
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        out[i] = segment_box(p[i], q[i], half[i])
    return out


@njit
def point_cylinders(x: np.ndarray, radius: np.ndarray, half: np.ndarray) -> np.ndarray:
    """:func:`point_cylinder` of N points ``x`` (N, 3) each against its cylinder (N,), (N,)."""
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = point_cylinder(x[i], radius[i], half[i])
    return out


@njit
def segment_cylinders(p: np.ndarray, q: np.ndarray, radius: np.ndarray, half: np.ndarray) -> np.ndarray:
    """:func:`segment_cylinder` of N segments p-q (N, 3) each against its cylinder (N,), (N,)."""
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        out[i] = segment_cylinder(p[i], q[i], radius[i], half[i])
    return out
