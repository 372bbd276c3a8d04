"""Triangles, compiled: the distance from a point and from a segment to a triangle, and the solid angle a
triangle subtends at a point.

A triangle is row ``k`` of an array ``tri`` (F, 3, 3) m: its three corners.  Points and segment ends are (3,)
arrays in the same frame.  These are the exact pieces that the mesh queries (:mod:`hyperik.clearance.mesh_queries`)
apply to the triangles their tree cannot rule out.
"""

from __future__ import annotations

import numpy as np

from hyperik.clearance.capsules import _distance
from hyperik.jit import njit

_TINY = 1e-300


@njit
def point_triangle_sq(x: np.ndarray, tri: np.ndarray, k: int) -> float:
    """Squared distance (m^2) from the point ``x`` (3,) to triangle ``k`` of ``tri`` (F, 3, 3): the closest point
    found by the triangle's Voronoi regions (vertices, edges, face), exact up to rounding."""
    ax, ay, az = tri[k, 0, 0], tri[k, 0, 1], tri[k, 0, 2]
    abx, aby, abz = tri[k, 1, 0] - ax, tri[k, 1, 1] - ay, tri[k, 1, 2] - az
    acx, acy, acz = tri[k, 2, 0] - ax, tri[k, 2, 1] - ay, tri[k, 2, 2] - az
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
def _edge_distance(p: np.ndarray, q: np.ndarray, tri: np.ndarray, k: int, i: int, j: int) -> float:
    """Distance (m) from the segment p-q to the edge from corner i to corner j of triangle k."""
    return _distance(
        (p[0], p[1], p[2]), (q[0], q[1], q[2]), (tri[k, i, 0], tri[k, i, 1], tri[k, i, 2]),
        (tri[k, j, 0], tri[k, j, 1], tri[k, j, 2]),
    )


@njit
def segment_triangle_distance(p: np.ndarray, q: np.ndarray, tri: np.ndarray, k: int, crossing: np.ndarray) -> float:
    """Distance (m) from the segment p-q (3,) each, not a point, to triangle ``k`` of ``tri`` (F, 3, 3).

    Two convex sets are nearest either where they meet or at a point of the boundary of one of them: so the
    least of the distances from p and q to the triangle, from the segment to its three edges and, where the
    segment passes through the triangle's plane, from that crossing point (3,) scratch ``crossing``) to it."""
    best = min(point_triangle_sq(p, tri, k), point_triangle_sq(q, tri, k))
    ax, ay, az = tri[k, 0, 0], tri[k, 0, 1], tri[k, 0, 2]
    abx, aby, abz = tri[k, 1, 0] - ax, tri[k, 1, 1] - ay, tri[k, 1, 2] - az
    acx, acy, acz = tri[k, 2, 0] - ax, tri[k, 2, 1] - ay, tri[k, 2, 2] - az
    nx, ny, nz = aby * acz - abz * acy, abz * acx - abx * acz, abx * acy - aby * acx
    sp = nx * (p[0] - ax) + ny * (p[1] - ay) + nz * (p[2] - az)
    sq = nx * (q[0] - ax) + ny * (q[1] - ay) + nz * (q[2] - az)
    if (sp <= 0.0 <= sq or sq <= 0.0 <= sp) and sp != sq:
        u = sp / (sp - sq)
        for r in range(3):
            crossing[r] = p[r] + u * (q[r] - p[r])
        best = min(best, point_triangle_sq(crossing, tri, k))
    d = np.sqrt(best)
    d = min(d, _edge_distance(p, q, tri, k, 0, 1))
    d = min(d, _edge_distance(p, q, tri, k, 1, 2))
    return min(d, _edge_distance(p, q, tri, k, 2, 0))


@njit
def solid_angle(x: np.ndarray, tri: np.ndarray, k: int) -> float:
    """Signed solid angle (sr) that triangle ``k`` of ``tri`` (F, 3, 3) subtends at the point ``x`` (3,):
    positive where x sees the corners counter-clockwise, i.e. lies behind the triangle's right-hand normal (van
    Oosterom and Strackee's formula).  Over a closed outward-oriented surface the angles add up to 4 pi at a point
    inside and to 0 outside."""
    ax, ay, az = tri[k, 0, 0] - x[0], tri[k, 0, 1] - x[1], tri[k, 0, 2] - x[2]
    bx, by, bz = tri[k, 1, 0] - x[0], tri[k, 1, 1] - x[1], tri[k, 1, 2] - x[2]
    cx, cy, cz = tri[k, 2, 0] - x[0], tri[k, 2, 1] - x[1], tri[k, 2, 2] - x[2]
    la = np.sqrt(ax * ax + ay * ay + az * az)
    lb = np.sqrt(bx * bx + by * by + bz * bz)
    lc = np.sqrt(cx * cx + cy * cy + cz * cz)
    num = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    den = la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (ax * cx + ay * cy + az * cz) * lb
    den += (bx * cx + by * cy + bz * cz) * la
    return 2.0 * np.arctan2(num, den)
