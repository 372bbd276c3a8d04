"""Triangles, compiled: the distance from a point and from a segment to a triangle, and the solid angle a
triangle subtends at a point.

A triangle is given by its three corners ``a``, ``b``, ``c`` (:func:`corners`: row ``k`` of an array ``tri``
(F, 3, 3) m), points and segment ends as tuples (x, y, z) m (:func:`hyperik.clearance.capsules._point`) in the
same frame: these functions take no arrays, so that the mesh queries (:mod:`hyperik.clearance.mesh_queries`),
which apply them to every triangle their tree cannot rule out, pay no reference counting per triangle (an array
passed to a compiled function is counted in and out; that was a third of the time of a motion check against a
mesh).
"""

from __future__ import annotations

import numpy as np

from hyperik.clearance.capsules import _distance
from hyperik.jit import njit

_TINY = 1e-300

Point = tuple[float, float, float]


@njit
def corners(tri: np.ndarray, k: int) -> tuple[Point, Point, Point]:
    """The corners of triangle ``k`` of ``tri`` (F, 3, 3)."""
    return ((tri[k, 0, 0], tri[k, 0, 1], tri[k, 0, 2]), (tri[k, 1, 0], tri[k, 1, 1], tri[k, 1, 2]),
            (tri[k, 2, 0], tri[k, 2, 1], tri[k, 2, 2]))


@njit
def point_triangle_sq(x: Point, a: Point, b: Point, c: Point) -> float:
    """Squared distance (m^2) from the point ``x`` to the triangle a, b, c: the closest point found by the
    triangle's Voronoi regions (vertices, edges, face), exact up to rounding."""
    ax, ay, az = a
    abx, aby, abz = b[0] - ax, b[1] - ay, b[2] - az
    acx, acy, acz = c[0] - ax, c[1] - ay, c[2] - az
    apx, apy, apz = x[0] - ax, x[1] - ay, x[2] - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    # s, t: the closest point is a + s (b - a) + t (c - a)
    if d1 <= 0.0 and d2 <= 0.0:
        s, t = 0.0, 0.0
    else:
        bpx, bpy, bpz = apx - abx, apy - aby, apz - abz
        d3 = abx * bpx + aby * bpy + abz * bpz
        d4 = acx * bpx + acy * bpy + acz * bpz
        cpx, cpy, cpz = apx - acx, apy - acy, apz - acz
        d5 = abx * cpx + aby * cpy + abz * cpz
        d6 = acx * cpx + acy * cpy + acz * cpz
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            s, t = 1.0, 0.0
        elif d6 >= 0.0 and d5 <= d6:
            s, t = 0.0, 1.0
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            s, t = d1 / max(d1 - d3, _TINY), 0.0
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            s, t = 0.0, d2 / max(d2 - d6, _TINY)
        elif va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
            w = (d4 - d3) / max((d4 - d3) + (d5 - d6), _TINY)
            s, t = 1.0 - w, w
        else:
            inv = 1.0 / max(va + vb + vc, _TINY)
            s, t = vb * inv, vc * inv
    gx = apx - s * abx - t * acx
    gy = apy - s * aby - t * acy
    gz = apz - s * abz - t * acz
    return gx * gx + gy * gy + gz * gz


@njit
def segment_triangle_distance(p: Point, q: Point, a: Point, b: Point, c: Point) -> float:
    """Distance (m) from the segment p-q (not a point) to the triangle a, b, c.

    Two convex sets are nearest either where they meet or at a point of the boundary of one of them: so the
    least of the distances from p and q to the triangle, from the segment to its three edges and, where the
    segment passes through the triangle's plane, from that crossing point to it."""
    best = min(point_triangle_sq(p, a, b, c), point_triangle_sq(q, a, b, c))
    ax, ay, az = a
    abx, aby, abz = b[0] - ax, b[1] - ay, b[2] - az
    acx, acy, acz = c[0] - ax, c[1] - ay, c[2] - az
    nx, ny, nz = aby * acz - abz * acy, abz * acx - abx * acz, abx * acy - aby * acx
    sp = nx * (p[0] - ax) + ny * (p[1] - ay) + nz * (p[2] - az)
    sq = nx * (q[0] - ax) + ny * (q[1] - ay) + nz * (q[2] - az)
    if (sp <= 0.0 <= sq or sq <= 0.0 <= sp) and sp != sq:
        u = sp / (sp - sq)
        crossing = (p[0] + u * (q[0] - p[0]), p[1] + u * (q[1] - p[1]), p[2] + u * (q[2] - p[2]))
        best = min(best, point_triangle_sq(crossing, a, b, c))
    d = np.sqrt(best)
    d = min(d, _distance(p, q, a, b))
    d = min(d, _distance(p, q, b, c))
    return min(d, _distance(p, q, c, a))


@njit
def solid_angle(x: Point, a: Point, b: Point, c: Point) -> float:
    """Signed solid angle (sr) that the triangle a, b, c subtends at the point ``x``: positive where x sees the
    corners counter-clockwise, i.e. lies behind the triangle's right-hand normal (van Oosterom and Strackee's
    formula).  Over a closed outward-oriented surface the angles add up to 4 pi at a point inside and to 0
    outside."""
    ax, ay, az = a[0] - x[0], a[1] - x[1], a[2] - x[2]
    bx, by, bz = b[0] - x[0], b[1] - x[1], b[2] - x[2]
    cx, cy, cz = c[0] - x[0], c[1] - x[1], c[2] - x[2]
    la = np.sqrt(ax * ax + ay * ay + az * az)
    lb = np.sqrt(bx * bx + by * by + bz * bz)
    lc = np.sqrt(cx * cx + cy * cy + cz * cz)
    num = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    den = la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (ax * cx + ay * cy + az * cz) * lb
    den += (bx * cx + by * cy + bz * cz) * la
    return 2.0 * np.arctan2(num, den)
