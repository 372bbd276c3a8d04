"""Signed clearance of arms of capsule links against a triangle mesh, compiled, through its tree: apart, the
axis's distance to the triangles less the radius; touching or inside, minus the depth of the axis's deepest
point less the radius.  Inside is a winding number of at least 1/2 (overlapping closed parts count as their
union, an open sheet has none).  On a closed mesh the winding number is a whole number that changes by one
where the axis crosses a triangle, so an arm needs it at its base alone (counting the crossings from beyond the
mesh's box), then the crossings of the links that touch the surface; on an open mesh it is evaluated where
needed (Barill et al.'s approximation), and the side may change away from the surface at a hole.  Distances
are within ``DISTANCE_SLACK_M`` above the exact: clearances within 1e-5 m apart and 4e-5 m inside.
"""

from __future__ import annotations

import numpy as np

from hyperik.clearance.bvh import TriangleTree
from hyperik.clearance.capsules import _point
from hyperik.clearance.mesh_queries import (
    corners,
    node_box,
    point_box_distance,
    point_distance,
    point_triangle_sq,
    segment_crossings,
    segment_distance,
    winding_number,
)
from hyperik.jit import njit

DEPTH_TOL_M = 3e-5
DISTANCE_SLACK_M = 1e-5  # distances are found to within this above the exact (depths within it and DEPTH_TOL_M)
TOUCH_M = 1e-9  # a segment nearer than this to a triangle is taken as touching it
MAX_CROSSINGS = 256  # crossings of one link recorded (more are counted, not ordered)
_PIECES = 128  # pending pieces of a depth search


@njit
def _triangle_distance(x: np.ndarray, tree: TriangleTree, k: int) -> float:
    if k < 0:
        return np.inf
    a, b, c = corners(tree.triangles, k)
    return np.sqrt(point_triangle_sq(_point(x), a, b, c))


@njit
def _piece(a: np.ndarray, b: np.ndarray, t0: float, t1: float, x0: np.ndarray, x1: np.ndarray) -> None:
    """The points ``x0``, ``x1`` (3,) at t0 and t1 along the segment a-b."""
    for r in range(3):
        x0[r] = a[r] + t0 * (b[r] - a[r])
        x1[r] = a[r] + t1 * (b[r] - a[r])


@njit
def deepest(tree: TriangleTree, a: np.ndarray, b: np.ndarray, floor_m: float, slack_m: float) -> float:
    """The largest distance (m) from a point of the segment a-b (3,) each to the mesh, within DEPTH_TOL_M (and
    the distances' ``slack_m``), where it exceeds ``floor_m``; otherwise some value not above it.  Branch and
    bound: on a piece of the segment the distance is at most the mean of its end values plus half the piece's
    length, and at most the larger end distance to the triangle nearest either end (convex along a line)."""
    length = np.sqrt((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 + (b[2] - a[2]) ** 2)
    da, ka = point_distance(tree, a, np.inf, slack_m)
    db, kb = point_distance(tree, b, np.inf, slack_m)
    best = max(da, db)
    t0s, t1s = np.empty(_PIECES), np.empty(_PIECES)
    d0s, d1s = np.empty(_PIECES), np.empty(_PIECES)
    k0s, k1s = np.empty(_PIECES, np.int64), np.empty(_PIECES, np.int64)
    x0, x1, xm = np.empty(3), np.empty(3), np.empty(3)
    t0s[0], t1s[0], d0s[0], d1s[0], k0s[0], k1s[0] = 0.0, 1.0, da, db, ka, kb
    top = 1
    while top > 0:
        top -= 1
        t0, t1, d0, d1, k0, k1 = t0s[top], t1s[top], d0s[top], d1s[top], k0s[top], k1s[top]
        span = (t1 - t0) * length
        _piece(a, b, t0, t1, x0, x1)
        upper = min(0.5 * (d0 + d1 + span), max(d0, _triangle_distance(x1, tree, k0)))
        upper = min(upper, max(d1, _triangle_distance(x0, tree, k1)))
        if upper <= max(best, floor_m) + DEPTH_TOL_M or top + 2 > _PIECES:
            continue
        tm = 0.5 * (t0 + t1)
        _piece(a, b, tm, tm, xm, xm)
        dm, km = point_distance(tree, xm, np.inf, slack_m)
        best = max(best, dm)
        t0s[top], t1s[top], d0s[top], d1s[top], k0s[top], k1s[top] = t0, tm, d0, dm, k0, km
        t0s[top + 1], t1s[top + 1], d0s[top + 1], d1s[top + 1], k0s[top + 1], k1s[top + 1] = tm, t1, dm, d1, km, k1
        top += 2
    return best


@njit
def _inside(tree: TriangleTree, x: np.ndarray, winding: int) -> bool:
    """Whether ``x`` is inside: on a closed mesh where its whole winding number ``winding`` is not 0, on an
    open one where the winding number evaluated there exceeds 1/2 in magnitude."""
    if tree.closed:
        return winding != 0
    return abs(winding_number(tree, x)) > 0.5


@njit
def point_winding(tree: TriangleTree, x: np.ndarray) -> int:
    """The whole winding number of a closed mesh at ``x`` (3,): 0 outside the root box, else the signed count of
    the crossings of a segment to x from a point beyond the box.  On an open mesh: 1 where the winding number
    exceeds 1/2, else 0."""
    if point_box_distance(_point(x), node_box(tree, np.int64(0))) > 0.0:  # the root (int64: 0 compiles anew)
        return 0
    if not tree.closed:
        return 1 if abs(winding_number(tree, x)) > 0.5 else 0
    # a direction of no special alignment, out past the root box's largest extent
    reach = 2.0 * (tree.half_m[0, 0] + tree.half_m[0, 1] + tree.half_m[0, 2]) + 1.0
    start = np.empty(3)
    start[0], start[1], start[2] = x[0] + 0.5773 * reach, x[1] + 0.6181 * reach, x[2] + 0.5329 * reach
    t, s = np.empty(1), np.empty(1, np.int64)
    return segment_crossings(tree, start, x, t, s)[1]


@njit
def link_clearance(
    tree: TriangleTree, p: np.ndarray, q: np.ndarray, winding_p: int, radius_m: float, bound_m: float,
    slack_m: float,
) -> tuple[float, int]:
    """Clearance (m) of the link p-q (3,) each of radius ``radius_m`` to the mesh, exact (distances to within
    ``slack_m``) where it lies below ``bound_m`` (otherwise a value not below it), and the winding number at q,
    given ``winding_p`` at p (see :func:`point_winding`)."""
    cutoff = bound_m + radius_m
    d = segment_distance(tree, p, q, max(cutoff, 2.0 * TOUCH_M), slack_m)
    x0, x1 = np.empty(3), np.empty(3)
    if d > TOUCH_M:
        _piece(p, q, 0.5, 0.5, x0, x1)
        if not _inside(tree, x0, winding_p):
            return d - radius_m, winding_p
        return -deepest(tree, p, q, max(-cutoff, 0.0), slack_m) - radius_m, winding_p
    ts, signs = np.empty(MAX_CROSSINGS), np.empty(MAX_CROSSINGS, np.int64)
    n, change = segment_crossings(tree, p, q, ts, signs)
    # order the crossings along the link (few: insertion sort)
    for i in range(1, n):
        t, s, j = ts[i], signs[i], i - 1
        while j >= 0 and ts[j] > t:
            ts[j + 1], signs[j + 1] = ts[j], signs[j]
            j -= 1
        ts[j + 1], signs[j + 1] = t, s
    depth = 0.0
    winding, start = winding_p, 0.0
    for i in range(n + 1):
        end = ts[i] if i < n else 1.0
        if end > start:
            _piece(p, q, 0.5 * (start + end), 0.5 * (start + end), x0, x1)
            if _inside(tree, x0, winding):
                _piece(p, q, start, end, x0, x1)
                depth = max(depth, deepest(tree, x0, x1, max(depth, -cutoff), slack_m))
        if i < n:
            winding += signs[i]
            start = end
    if depth == 0.0:  # touching from outside (or along an open sheet)
        return d - radius_m, winding_p + change
    return -depth - radius_m, winding_p + change


@njit
def _arm(points: np.ndarray, b: int, tree: TriangleTree, radius_m: float, bound_m: float, tighten: bool,
         out: np.ndarray, slack_m: float) -> float:
    """Clearance ``out`` (M,) of every link of arm ``b`` of ``points`` (B, M+1, 3), exact below ``bound_m`` and,
    with ``tighten``, below the least clearance of the links before it; returns the arm's least clearance
    (or a value not below the bound)."""
    winding = point_winding(tree, points[b, 0])
    least = bound_m
    for j in range(points.shape[1] - 1):
        value, winding = link_clearance(
            tree, points[b, j], points[b, j + 1], winding, radius_m, least if tighten else bound_m, slack_m
        )
        out[j] = value
        least = min(least, value)
    return least


@njit
def mesh_link_clearances(points: np.ndarray, tree: TriangleTree, radius_m: float, slack_m: float, bound_m: float
                         ) -> np.ndarray:
    """Clearance (B, M) m of every link of the arms ``points`` (B, M+1, 3) m to the mesh, each exact where
    below ``bound_m`` (+inf: all), its distances to within ``slack_m`` (0: the nearest triangle's own, smooth
    where it stays the nearest, as a finite difference wants).  (No defaults: an omitted argument is a type of
    its own, a second compile.)"""
    out = np.empty((points.shape[0], points.shape[1] - 1))
    for b in range(points.shape[0]):
        _arm(points, b, tree, radius_m, bound_m, False, out[b], slack_m)
    return out


@njit
def mesh_least_clearances(points: np.ndarray, tree: TriangleTree, radius_m: float, bound_m: np.ndarray) -> np.ndarray:
    """The least clearance (B,) m of the links of each arm ``points`` (B, M+1, 3) m to the mesh where it lies
    below the arm's ``bound_m`` (B,); elsewhere ``bound_m``."""
    out = np.empty(points.shape[0])
    links = np.empty(points.shape[1] - 1)
    for b in range(points.shape[0]):
        out[b] = min(_arm(points, b, tree, radius_m, bound_m[b], True, links, DISTANCE_SLACK_M), bound_m[b])
    return out
