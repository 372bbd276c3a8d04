"""Queries of a triangle tree (:class:`hyperik.clearance.bvh.TriangleTree`), compiled: the distance from a
segment or a point to the mesh, and the generalised winding number at a point.

The distances descend the tree nearest box first and skip every node whose box lies farther than the nearest
triangle found so far, or than a ``cutoff`` beyond which the caller needs no exact value: a query near the
surface opens O(log F) nodes.  A node's lower bound for a segment is the largest gap between the projections
of the segment and of the node's box on the box's three axes and on the three directions square to both the
segment and one box axis (the separating directions of a segment and a box, which decide their distance unless
a segment end is nearest to a box corner), so it stays tight for a link passing a long strut.

The winding number adds the solid angles of the triangles near the point exactly and of every node farther
than ``WINDING_BETA`` times its moment radius by its dipole, the first term of Barill et al.'s expansion:
O(log F) terms, off by far less than the 1/2 that decides inside from outside.

Inside a query the points, the boxes and the triangles are tuples (:func:`node_box`,
:func:`hyperik.clearance.triangles.corners`): the functions applied to every node and triangle take no array,
and so pay no reference counting.
"""

from __future__ import annotations

import numpy as np

from hyperik.clearance.bvh import MAX_DEPTH, TriangleTree
from hyperik.clearance.capsules import _point
from hyperik.clearance.triangles import (
    Point,
    corners,
    point_triangle_sq,
    segment_triangle_distance,
    solid_angle,
)
from hyperik.jit import njit

WINDING_BETA = 2.5
_STACK = 2 * MAX_DEPTH + 2
_TINY = 1e-300
_TOUCH_M = 1e-9  # a node's bound below this may still touch the segment (rounding of its box)


Box = tuple[Point, tuple[Point, Point, Point], Point]  # an oriented box: its centre, its unit axes, its half sizes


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
def point_node_distance(tree: TriangleTree, n: int, x: np.ndarray) -> float:
    """Distance (m) from the point ``x`` (3,) to the box of node ``n`` (0 inside it)."""
    return point_box_distance(_point(x), node_box(tree, n))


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
    to within ``slack_m`` above it (a node is opened only if it could be nearer by more than that: near a
    finely tessellated curve many triangles lie within a rounding error of the nearest); otherwise
    ``cutoff_m``, which the distance then is not below.  A segment touching the surface (closer than 1e-9 m)
    gets its first touching distance."""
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
    """The edge function e = qx py - qy px of the edge P->Q about the segment's line, as seen from a line moved
    by (epsilon, epsilon^2) in the projection plane: its sign where e is 0.  The rule is antisymmetric in P and Q,
    so of two triangles sharing the edge exactly one counts a line through it (and one of a fan a line through
    their common corner)."""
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
    ``sign_out``, unsorted.  Returns how many were recorded (at most len(t_out)) and the sum of all the signs:
    on a closed mesh the change of the winding number from p to q.

    The test is watertight (Woop, Benthin and Wald 2013): the corners are sheared into a frame along the
    segment, and the three edge functions of a triangle are computed from the corners alone, so that an edge
    shared by two triangles gets exactly opposite values in both; a line through an edge or a corner counts
    once, by :func:`_edge_sign`.  A triangle seen edge-on (its plane holds the segment) is not crossed."""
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
