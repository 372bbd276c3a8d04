"""Placing joints on the backbone polyline (paper sections 4.3.2 and 4.4.1, eqs. 6-7 and 12-13).

The backbone is sampled as a polyline; a joint is fitted where the polyline, scanned from a starting sample
towards s = 0, first crosses the sphere of radius r about a given centre.  The crossing point is found exactly on
the crossed segment (a quadratic), and then projected so that its distance from the centre is r to the last bit.
"""

from __future__ import annotations

import numpy as np

SCAN_WINDOW = 160  # vertices below the start scanned before the rest of the curve


def first_crossing_below(
    curve: np.ndarray, centre: np.ndarray, radius_m: float, start: float
) -> tuple[np.ndarray, float] | None:
    """The first point below parameter ``start`` where ``curve`` meets the sphere (centre, radius).

    curve: (K+1, 3) polyline, vertex j at s = j / K; centre: (3,); start: a vertex position in [0, K] (float,
    the index along the polyline).  Scanning downwards from ``start`` (exclusive), returns (point (3,), position)
    of the first sign change of ``|X - centre| - radius``, or None when the polyline never crosses.
    """
    j0 = int(np.floor(start))
    if j0 < 1:
        return None
    # The crossing is usually near the start: scan a window below it first, the rest only where that finds none.
    m = _first_change(curve[max(j0 - SCAN_WINDOW, 0) : j0 + 1], centre, radius_m)
    if m is None and j0 > SCAN_WINDOW:
        m = _first_change(curve[: j0 + 1], centre, radius_m)
    if m is None:
        return None
    hi = j0 - m  # vertex above the crossing
    lo = hi - 1
    a, b = curve[lo], curve[hi]
    t = _segment_sphere(a, b, centre, radius_m)
    point = a + t * (b - a)
    return point, lo + t


def _first_change(part: np.ndarray, centre: np.ndarray, radius_m: float) -> int | None:
    """Steps down from the last vertex of ``part`` to the first sign change of ``|X - centre| - radius`` (or
    to an exact zero below the top vertex, which may itself sit on the sphere); None when there is none."""
    g = (np.linalg.norm(part - centre, axis=1) - radius_m)[::-1]  # g[0] is the top vertex, going down
    sign = np.sign(g)
    change = np.flatnonzero((sign[1:] * sign[:-1] < 0) | (sign[1:] == 0))
    return int(change[0]) if change.size else None


def _segment_sphere(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float) -> float:
    """Parameter t in [0, 1] of a point on segment a-b at distance r from c (the root nearest b)."""
    d = b - a
    f = a - c
    qa = d @ d
    qb = 2 * f @ d
    qc = f @ f - r * r
    if qa <= 0:
        return 1.0
    disc = max(qb * qb - 4 * qa * qc, 0.0)
    sq = np.sqrt(disc)
    roots = [(-qb - sq) / (2 * qa), (-qb + sq) / (2 * qa)]
    inside = [t for t in roots if -1e-9 <= t <= 1 + 1e-9]
    t = max(inside) if inside else min(max(roots[1], 0.0), 1.0)
    return float(min(max(t, 0.0), 1.0))


def at_distance(centre: np.ndarray, point: np.ndarray, radius_m: float) -> np.ndarray:
    """``point`` moved along the ray from ``centre`` so that it lies exactly ``radius_m`` away."""
    v = point - centre
    return centre + v * (radius_m / np.linalg.norm(v))
