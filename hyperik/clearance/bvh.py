"""A bounding volume hierarchy of a triangle mesh, compiled, built top down: each node a contiguous range of
the triangles (in leaf order), their oriented box (axes from the corners' covariance, so that a tessellated
diagonal strut gets a box as thin as itself) and the moments the fast winding number needs (Barill et al.
2018).  A node of more than ``LEAF_SIZE`` triangles is split at the median of their centroids along the box
axis where they spread most.  Node 0 is the root; the children of an inner node are ``left`` and ``left + 1``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.jit import njit

LEAF_SIZE = 8
MAX_DEPTH = 96  # the median split halves the triangles at every level: 2**96 triangles would be needed to reach it


class TriangleTree(NamedTuple):
    """A mesh's triangles and their tree (F triangles, N nodes), in one frame (m).

    ``triangles`` (F, 3, 3): corners, in leaf order.  Per node: its range of triangles, its first child (-1
    for a leaf), its oriented box (centre, rows of unit axes, half sizes) and moments (area vector m^2,
    centroid, radius).  ``closed``: whether every edge bounds exactly two triangles."""

    triangles: np.ndarray
    first: np.ndarray
    count: np.ndarray
    left: np.ndarray
    centre: np.ndarray
    axes: np.ndarray
    half_m: np.ndarray
    area: np.ndarray
    moment_centre: np.ndarray
    moment_radius_m: np.ndarray
    closed: bool


def build_tree(triangles: np.ndarray, closed: bool) -> TriangleTree:
    """The tree of the triangles (F, 3, 3) m (F >= 1); ``closed`` as :class:`TriangleTree` has it."""
    tri = np.ascontiguousarray(triangles, dtype=float).reshape(-1, 3, 3)
    # a split leaves at least LEAF_SIZE // 2 triangles on each side: at most 2 F / (LEAF_SIZE // 2) nodes
    n_nodes = 2 * (len(tri) // (LEAF_SIZE // 2)) + 1
    order, *per_node, used = _build(tri, n_nodes)  # (first, count, left, centre, axes, half, area, moments)
    return TriangleTree(np.ascontiguousarray(tri[order]), *(x[:used].copy() for x in per_node), bool(closed))


@njit
def _node_frame(tri: np.ndarray, order: np.ndarray, start: int, end: int, axes: np.ndarray) -> None:
    """Unit axes (rows of ``axes`` (3, 3)) of the oriented box of triangles order[start:end]: the eigenvectors
    of their corners' covariance."""
    mean = np.zeros(3)
    n = 3.0 * (end - start)
    for i in range(start, end):
        for c in range(3):
            for r in range(3):
                mean[r] += tri[order[i], c, r]
    mean /= n
    cov = np.zeros((3, 3))
    for i in range(start, end):
        for c in range(3):
            for r in range(3):
                dr = tri[order[i], c, r] - mean[r]
                for s in range(r, 3):
                    cov[r, s] += dr * (tri[order[i], c, s] - mean[s])
    for r in range(3):
        for s in range(r):
            cov[r, s] = cov[s, r]
    if not np.all(np.isfinite(cov)) or np.max(np.abs(cov)) == 0.0:
        axes[:, :] = np.eye(3)
        return
    _, vectors = np.linalg.eigh(cov)
    for r in range(3):
        for s in range(3):
            axes[r, s] = vectors[s, r]


@njit
def _select(key: np.ndarray, order: np.ndarray, lo: int, hi: int, k: int) -> None:
    """Reorder order[lo:hi] so that key[order[k]] is its k-th smallest key, the smaller ones before it and the
    larger after (Hoare's selection)."""
    while hi - lo > 1:
        a, b, c = key[order[lo]], key[order[(lo + hi - 1) // 2]], key[order[hi - 1]]
        pivot = max(min(a, b), min(max(a, b), c))
        i, j = lo, hi - 1
        while i <= j:
            while key[order[i]] < pivot:
                i += 1
            while key[order[j]] > pivot:
                j -= 1
            if i <= j:
                order[i], order[j] = order[j], order[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j + 1
        elif k >= i:
            lo = i
        else:
            return


@njit
def _build(tri: np.ndarray, n_nodes: int):
    n_tri = tri.shape[0]
    order = np.arange(n_tri)
    key = np.empty(n_tri)
    first = np.zeros(n_nodes, np.int64)
    count = np.zeros(n_nodes, np.int64)
    left = np.full(n_nodes, -1, np.int64)
    centre = np.zeros((n_nodes, 3))
    axes = np.zeros((n_nodes, 3, 3))
    half = np.zeros((n_nodes, 3))
    area = np.zeros((n_nodes, 3))
    mc = np.zeros((n_nodes, 3))
    mr = np.zeros(n_nodes)
    lo3, hi3 = np.empty(3), np.empty(3)
    stack = np.empty((MAX_DEPTH * 2 + 2, 3), np.int64)
    stack[0, 0], stack[0, 1], stack[0, 2] = 0, 0, n_tri
    top, used = 1, 1
    while top > 0:
        top -= 1
        node, start, end = stack[top, 0], stack[top, 1], stack[top, 2]
        first[node], count[node] = start, end - start
        _node_frame(tri, order, start, end, axes[node])
        # the box: the extent of the corners along the axes; the moments of the triangles
        lo3[:] = np.inf
        hi3[:] = -np.inf
        weight = 0.0
        for i in range(start, end):
            t = order[i]
            ux, uy, uz = tri[t, 1, 0] - tri[t, 0, 0], tri[t, 1, 1] - tri[t, 0, 1], tri[t, 1, 2] - tri[t, 0, 2]
            vx, vy, vz = tri[t, 2, 0] - tri[t, 0, 0], tri[t, 2, 1] - tri[t, 0, 1], tri[t, 2, 2] - tri[t, 0, 2]
            ax, ay, az = 0.5 * (uy * vz - uz * vy), 0.5 * (uz * vx - ux * vz), 0.5 * (ux * vy - uy * vx)
            area[node, 0] += ax
            area[node, 1] += ay
            area[node, 2] += az
            a = np.sqrt(ax * ax + ay * ay + az * az)
            weight += a
            for r in range(3):
                mc[node, r] += a * (tri[t, 0, r] + tri[t, 1, r] + tri[t, 2, r]) / 3.0
            for c in range(3):
                for r in range(3):
                    s = axes[node, r, 0] * tri[t, c, 0] + axes[node, r, 1] * tri[t, c, 1]
                    s += axes[node, r, 2] * tri[t, c, 2]
                    lo3[r] = min(lo3[r], s)
                    hi3[r] = max(hi3[r], s)
        for r in range(3):
            half[node, r] = 0.5 * (hi3[r] - lo3[r])
        for s in range(3):
            centre[node, s] = 0.0
            for r in range(3):
                centre[node, s] += axes[node, r, s] * 0.5 * (hi3[r] + lo3[r])
        if weight > 0.0:
            for r in range(3):
                mc[node, r] /= weight
        else:
            mc[node, :] = centre[node]
        radius2 = 0.0
        for i in range(start, end):
            for c in range(3):
                d2 = 0.0
                for r in range(3):
                    d2 += (tri[order[i], c, r] - mc[node, r]) ** 2
                radius2 = max(radius2, d2)
        mr[node] = np.sqrt(radius2)
        if end - start <= LEAF_SIZE:
            continue
        # split at the median of the centroids along the axis where they spread most
        best_axis, best_spread = 0, -1.0
        for r in range(3):
            cmin, cmax = np.inf, -np.inf
            for i in range(start, end):
                t = order[i]
                s = 0.0
                for c in range(3):
                    s += axes[node, r, 0] * tri[t, c, 0] + axes[node, r, 1] * tri[t, c, 1]
                    s += axes[node, r, 2] * tri[t, c, 2]
                cmin, cmax = min(cmin, s), max(cmax, s)
            if cmax - cmin > best_spread:
                best_axis, best_spread = r, cmax - cmin
        for i in range(start, end):
            t = order[i]
            s = 0.0
            for c in range(3):
                for r in range(3):
                    s += axes[node, best_axis, r] * tri[t, c, r]
            key[t] = s
        mid = (start + end) // 2
        _select(key, order, start, end, mid)
        left[node] = used
        stack[top, 0], stack[top, 1], stack[top, 2] = used, start, mid
        stack[top + 1, 0], stack[top + 1, 1], stack[top + 1, 2] = used + 1, mid, end
        top += 2
        used += 2
    # leaf ranges index the sorted triangles
    return order, first, count, left, centre, axes, half, area, mc, mr, used
