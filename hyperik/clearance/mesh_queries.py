"""Queries of a triangle mesh and its tree (:class:`hyperik.clearance.bvh.TriangleTree`), compiled: distances
from a point or a segment to a triangle and to the mesh, crossings, and the generalised winding number.  The
distances descend the tree nearest box first, skipping every node farther than the nearest triangle so far or
than a ``cutoff``; the winding number takes the dipole of every node far enough (Barill et al.).  Points,
boxes and triangles are tuples (:func:`node_box`, :func:`corners`), so that the functions applied to every
node and triangle pay no reference counting (a third of the time of a motion check against a mesh).
"""

from __future__ import annotations

import numpy as np

from hyperik.clearance.bvh import MAX_DEPTH, TriangleTree
from hyperik.clearance.capsules import _distance, _point
from hyperik.jit import njit

WINDING_BETA = 2.5
_STACK = 2 * MAX_DEPTH + 2
_TINY = 1e-300
_TOUCH_M = 1e-9  # a node's bound below this may still touch the segment (rounding of its box)

Point = tuple[float, float, float]
Box = tuple[Point, tuple[Point, Point, Point], Point]  # an oriented box: its centre, its unit axes, its half sizes


@njit
def corners(tri: np.ndarray, k: int) -> tuple[Point, Point, Point]:
    """The corners of triangle ``k`` of ``tri`` (F, 3, 3)."""
    return ((tri[k, 0, 0], tri[k, 0, 1], tri[k, 0, 2]), (tri[k, 1, 0], tri[k, 1, 1], tri[k, 1, 2]),
            (tri[k, 2, 0], tri[k, 2, 1], tri[k, 2, 2]))


@njit
def point_triangle_sq(x: Point, a: Point, b: Point, c: Point) -> float:
    """Squared distance (m^2) from the point ``x`` to the triangle a, b, c: the closest point found by the
    triangle's Voronoi regions (vertices, edges, face), exact to rounding."""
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
    """Distance (m) from the segment p-q (not a point) to the triangle a, b, c: the least of the distances from
    p and q to the triangle, from the segment to its edges and, where the segment crosses the triangle's plane,
    from that crossing (two convex sets are nearest where they meet or at a point of one's boundary)."""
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
    """Signed solid angle (sr) that the triangle a, b, c subtends at the point ``x``: positive where x lies
    behind the triangle's right-hand normal (van Oosterom and Strackee's formula)."""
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


@njit
def node_box(tree: TriangleTree, n: int) -> Box:
    """The oriented box of node ``n``: its centre, its axes (rows) and its half sizes (m)."""
    a = tree.axes
    return ((tree.centre[n, 0], tree.centre[n, 1], tree.centre[n, 2]),
            ((a[n, 0, 0], a[n, 0, 1], a[n, 0, 2]), (a[n, 1, 0], a[n, 1, 1], a[n, 1, 2]),
             (a[n, 2, 0], a[n, 2, 1], a[n, 2, 2])),
            (tree.half_m[n, 0], tree.half_m[n, 1], tree.half_m[n, 2]))


@njit
def point_box_distance(x: Point, box: Box) -> float:
    """Distance (m) from the point ``x`` to the oriented ``box`` (0 inside it)."""
    centre, axes, half = box
    d2 = 0.0
    for r in range(3):
        s = 0.0
        for c in range(3):
            s += axes[r][c] * (x[c] - centre[c])
        e = abs(s) - half[r]
        if e > 0.0:
            d2 += e * e
    return np.sqrt(d2)


@njit
def segment_box_bound(p: Point, q: Point, box: Box) -> float:
    """A lower bound (m) of the distance from the segment p-q to the oriented ``box``: the largest projection
    gap on the box axes e_r and on the directions e_r x (q - p)."""
    centre, axes, h = box
    pl0 = pl1 = pl2 = 0.0
    ql0 = ql1 = ql2 = 0.0
    for c in range(3):
        pc, qc = p[c] - centre[c], q[c] - centre[c]
        pl0 += axes[0][c] * pc
        pl1 += axes[1][c] * pc
        pl2 += axes[2][c] * pc
        ql0 += axes[0][c] * qc
        ql1 += axes[1][c] * qc
        ql2 += axes[2][c] * qc
    g0 = max(min(pl0, ql0) - h[0], -h[0] - max(pl0, ql0), 0.0)
    g1 = max(min(pl1, ql1) - h[1], -h[1] - max(pl1, ql1), 0.0)
    g2 = max(min(pl2, ql2) - h[2], -h[2] - max(pl2, ql2), 0.0)
    best = np.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
    d0, d1, d2 = ql0 - pl0, ql1 - pl1, ql2 - pl2
    # e_0 x d = (0, -d2, d1): the segment projects to one value, the box to +/- (|d2| h1 + |d1| h2)
    norm = d1 * d1 + d2 * d2
    if norm > _TINY:
        best = max(best, (abs(d1 * pl2 - d2 * pl1) - abs(d2) * h[1] - abs(d1) * h[2]) / np.sqrt(norm))
    norm = d0 * d0 + d2 * d2
    if norm > _TINY:
        best = max(best, (abs(d2 * pl0 - d0 * pl2) - abs(d2) * h[0] - abs(d0) * h[2]) / np.sqrt(norm))
    norm = d0 * d0 + d1 * d1
    if norm > _TINY:
        best = max(best, (abs(d0 * pl1 - d1 * pl0) - abs(d1) * h[0] - abs(d0) * h[1]) / np.sqrt(norm))
    return best


@njit
def segment_distance(tree: TriangleTree, p: np.ndarray, q: np.ndarray, cutoff_m: float, slack_m: float) -> float:
    """Distance (m) from the segment p-q (3,) each (not a point) to the mesh where it is below ``cutoff_m``,
    to within ``slack_m`` above it (near a finely tessellated curve many triangles lie within a rounding error
    of the nearest), else ``cutoff_m``; a segment touching the surface (nearer than 1e-9 m) gets the first
    touching distance."""
    best = cutoff_m
    pt, qt, tri = _point(p), _point(q), tree.triangles
    nodes = np.empty(_STACK, np.int64)
    bounds = np.empty(_STACK)
    nodes[0] = 0  # the root (read back below as any node is: a literal 0 would compile a kernel of its own)
    bounds[0] = segment_box_bound(pt, qt, node_box(tree, nodes[0]))
    top = 1
    while top > 0:
        top -= 1
        n = nodes[top]
        # the slack never skips a node that may touch the segment: touching is decided exactly
        threshold = max(best - slack_m, min(best, 2.0 * _TOUCH_M))
        if bounds[top] >= threshold:
            continue
        lc = tree.left[n]
        if lc < 0:
            for k in range(tree.first[n], tree.first[n] + tree.count[n]):
                a, b, c = corners(tri, k)
                best = min(best, segment_triangle_distance(pt, qt, a, b, c))
            if best <= _TOUCH_M:
                return best
            continue
        bl, br = segment_box_bound(pt, qt, node_box(tree, lc)), segment_box_bound(pt, qt, node_box(tree, lc + 1))
        top = _push_pair(nodes, bounds, top, lc, bl, br, threshold)
    return best


@njit
def point_distance(tree: TriangleTree, x: np.ndarray, cutoff_m: float, slack_m: float) -> tuple[float, int]:
    """Distance (m) from the point ``x`` (3,) to the mesh, to within ``slack_m`` above it (as
    :func:`segment_distance`), and the triangle at that distance (its row in ``tree.triangles``) where the
    distance is below ``cutoff_m``; otherwise ``cutoff_m`` and -1."""
    best2 = cutoff_m * cutoff_m if np.isfinite(cutoff_m) else np.inf
    which = -1
    xt, tri = _point(x), tree.triangles
    nodes = np.empty(_STACK, np.int64)
    bounds = np.empty(_STACK)
    nodes[0] = 0  # the root (as in segment_distance)
    bounds[0] = point_box_distance(xt, node_box(tree, nodes[0]))
    top = 1
    while top > 0:
        top -= 1
        n = nodes[top]
        if bounds[top] >= np.sqrt(best2) - slack_m:
            continue
        lc = tree.left[n]
        if lc < 0:
            for k in range(tree.first[n], tree.first[n] + tree.count[n]):
                a, b, c = corners(tri, k)
                d2 = point_triangle_sq(xt, a, b, c)
                if d2 < best2:
                    best2, which = d2, k
            continue
        bl, br = point_box_distance(xt, node_box(tree, lc)), point_box_distance(xt, node_box(tree, lc + 1))
        top = _push_pair(nodes, bounds, top, lc, bl, br, np.sqrt(best2) - slack_m)
    if which < 0:
        return cutoff_m, -1
    return np.sqrt(best2), which


@njit
def _push_pair(nodes: np.ndarray, bounds: np.ndarray, top: int, lc: int, bl: float, br: float, best: float) -> int:
    """Push the children lc, lc + 1 of bounds bl, br that lie below ``best``, the nearer one last (so it is
    opened first); returns the new top of the stack."""
    near, far, b_near, b_far = lc, lc + 1, bl, br
    if br < bl:
        near, far, b_near, b_far = lc + 1, lc, br, bl
    if b_far < best:
        nodes[top], bounds[top] = far, b_far
        top += 1
    if b_near < best:
        nodes[top], bounds[top] = near, b_near
        top += 1
    return top


@njit
def winding_number(tree: TriangleTree, x: np.ndarray) -> float:
    """Generalised winding number of the mesh at the point ``x`` (3,): the solid angle of its triangles seen
    from x over 4 pi; 1 inside a closed outward-oriented surface, 0 outside, n inside n overlapping parts,
    between -1/2 and 1/2 about an open sheet."""
    total = 0.0
    xt, tri = _point(x), tree.triangles
    nodes = np.empty(_STACK, np.int64)
    nodes[0] = 0
    top = 1
    beta2 = WINDING_BETA * WINDING_BETA
    while top > 0:
        top -= 1
        n = nodes[top]
        dx = tree.moment_centre[n, 0] - x[0]
        dy = tree.moment_centre[n, 1] - x[1]
        dz = tree.moment_centre[n, 2] - x[2]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 > beta2 * tree.moment_radius_m[n] ** 2:
            total += (tree.area[n, 0] * dx + tree.area[n, 1] * dy + tree.area[n, 2] * dz) / (d2 * np.sqrt(d2))
        elif tree.left[n] < 0:
            for k in range(tree.first[n], tree.first[n] + tree.count[n]):
                a, b, c = corners(tri, k)
                total += solid_angle(xt, a, b, c)
        else:
            nodes[top], nodes[top + 1] = tree.left[n], tree.left[n] + 1
            top += 2
    return total / (4.0 * np.pi)


@njit
def winding_numbers(tree: TriangleTree, points: np.ndarray) -> np.ndarray:
    """(P,) :func:`winding_number` at each of the points (P, 3)."""
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = winding_number(tree, points[i])
    return out


@njit
def _edge_sign(e: float, px: float, py: float, qx: float, qy: float) -> float:
    """The edge function e = qx py - qy px of the edge P->Q about the segment's line, its sign where e is 0 as
    seen from a line moved by (epsilon, epsilon^2): antisymmetric in P and Q, so of two triangles sharing the
    edge exactly one counts a line through it (and one of a fan a line through their common corner)."""
    if e != 0.0:
        return e
    if qy != py:
        return qy - py
    return px - qx


@njit
def segment_crossings(
    tree: TriangleTree, p: np.ndarray, q: np.ndarray, t_out: np.ndarray, sign_out: np.ndarray
) -> tuple[int, int]:
    """Where the segment p-q (3,) each passes through the mesh: the parameters t in (0, 1] of its crossings
    (x = p + t (q - p)) into ``t_out`` and +1 (entering: against the triangle's normal) or -1 into
    ``sign_out``, unsorted.  Returns how many were recorded (at most len(t_out)) and the sum of all the signs,
    on a closed mesh the change of the winding number from p to q.  Watertight (Woop, Benthin and Wald 2013):
    a shared edge gets exactly opposite edge functions in both triangles; one seen edge-on is not crossed."""
    d0, d1, d2 = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    kz = 0
    if abs(d1) > abs(d0):
        kz = 1
    if abs(d2) > max(abs(d0), abs(d1)):
        kz = 2
    kx, ky = (kz + 1) % 3, (kz + 2) % 3
    dz = q[kz] - p[kz]
    if dz < 0.0:
        kx, ky = ky, kx
    sx, sy, sz = (q[kx] - p[kx]) / dz, (q[ky] - p[ky]) / dz, 1.0 / dz
    nodes = np.empty(_STACK, np.int64)
    nodes[0] = 0
    top, recorded, total = 1, 0, 0
    corner = np.empty((3, 3))
    pt, qt, tri = _point(p), _point(q), tree.triangles
    while top > 0:
        top -= 1
        n = nodes[top]
        if segment_box_bound(pt, qt, node_box(tree, n)) > _TOUCH_M:
            continue
        if tree.left[n] >= 0:
            nodes[top], nodes[top + 1] = tree.left[n], tree.left[n] + 1
            top += 2
            continue
        for k in range(tree.first[n], tree.first[n] + tree.count[n]):
            for c in range(3):
                rz = tri[k, c, kz] - p[kz]
                corner[c, 0] = tri[k, c, kx] - p[kx] - sx * rz
                corner[c, 1] = tri[k, c, ky] - p[ky] - sy * rz
                corner[c, 2] = sz * rz
            ax, ay, bx, by, cx, cy = corner[0, 0], corner[0, 1], corner[1, 0], corner[1, 1], corner[2, 0], corner[2, 1]
            u = _edge_sign(cx * by - cy * bx, bx, by, cx, cy)
            v = _edge_sign(ax * cy - ay * cx, cx, cy, ax, ay)
            w = _edge_sign(bx * ay - by * ax, ax, ay, bx, by)
            if not ((u > 0.0 and v > 0.0 and w > 0.0) or (u < 0.0 and v < 0.0 and w < 0.0)):
                continue
            uu, vv, ww = cx * by - cy * bx, ax * cy - ay * cx, bx * ay - by * ax
            det = uu + vv + ww
            if det == 0.0:
                continue
            t = (uu * corner[0, 2] + vv * corner[1, 2] + ww * corner[2, 2]) / det
            if not (0.0 < t <= 1.0):
                continue
            # the normal against the direction of travel: entering
            e1x, e1y, e1z = tri[k, 1, 0] - tri[k, 0, 0], tri[k, 1, 1] - tri[k, 0, 1], tri[k, 1, 2] - tri[k, 0, 2]
            e2x, e2y, e2z = tri[k, 2, 0] - tri[k, 0, 0], tri[k, 2, 1] - tri[k, 0, 1], tri[k, 2, 2] - tri[k, 0, 2]
            nd = (e1y * e2z - e1z * e2y) * d0 + (e1z * e2x - e1x * e2z) * d1 + (e1x * e2y - e1y * e2x) * d2
            if nd == 0.0:
                continue
            s = 1 if nd < 0.0 else -1
            total += s
            if recorded < t_out.shape[0]:
                t_out[recorded], sign_out[recorded] = t, s
                recorded += 1
    return recorded, total
