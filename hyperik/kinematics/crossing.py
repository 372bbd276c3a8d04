"""Placing joints on the backbone polyline (paper sections 4.3.2 and 4.4.1, eqs. 6-7 and 12-13).

The backbone is sampled as a polyline; a joint is fitted where the polyline, scanned from a starting sample
towards s = 0, first crosses the sphere of radius r about a given centre.  The crossing point is found exactly on
the crossed segment (a quadratic), and then projected so that its distance from the centre is r to the last bit.
"""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit


def first_crossing_below(
    curve: np.ndarray, centre: np.ndarray, radius_m: float, start: float
) -> tuple[np.ndarray, float] | None:
    """The first point below parameter ``start`` where ``curve`` meets the sphere (centre, radius).

    curve: (K+1, 3) polyline, vertex j at s = j / K; centre: (3,); start: a vertex position in [0, K] (float,
    the index along the polyline).  Scanning downwards from ``start`` (exclusive), returns (point (3,), position)
    of the first sign change of ``|X - centre| - radius``, or None when the polyline never crosses.
    """
    curve = np.ascontiguousarray(curve, dtype=float)
    lo, t = crossed_segment(curve, np.asarray(centre, dtype=float), float(radius_m), float(start), longest_segment(curve))
    return None if lo < 0 else (curve[lo] + t * (curve[lo + 1] - curve[lo]), lo + t)


@njit
def longest_segment(curve: np.ndarray) -> float:
    """The longest segment (m) of the polyline ``curve`` (K+1, 3), with a margin for rounding: the step bound
    :func:`crossed_segment` skips by."""
    longest = 0.0
    for j in range(curve.shape[0] - 1):
        dx, dy, dz = curve[j + 1, 0] - curve[j, 0], curve[j + 1, 1] - curve[j, 1], curve[j + 1, 2] - curve[j, 2]
        longest = max(longest, np.sqrt(dx * dx + dy * dy + dz * dz))
    return longest * (1 + 1e-9)


@njit
def crossed_segment(
    curve: np.ndarray, centre: np.ndarray, radius_m: float, start: float, step_m: float
) -> tuple[int, float]:
    """The first crossing below ``start`` of the sphere (``centre``, ``radius_m``) by the polyline ``curve``
    (K+1, 3): (its segment's lower vertex or -1 for none, the parameter t in [0, 1] on that segment).

    The sign of ``g_j = |X_j - centre| - radius`` is followed from the top vertex ``floor(start)`` down; the
    crossing is the first vertex pair of opposite signs, or an exact zero below the top vertex (the top vertex
    may itself sit on the sphere).  ``step_m`` bounds every segment's length (:func:`longest_segment`): g changes
    by at most that much from one vertex to the next, so the vertices within ``|g_j| / step_m - 1`` below vertex j
    keep its sign and are passed over unread; the crossing found is the one a vertex-by-vertex scan finds.
    """
    j0 = int(np.floor(start))
    if j0 < 1:
        return -1, np.nan
    g_above = _gap(curve, j0, centre, radius_m)
    j = j0 - 1
    while j >= 0:
        g = _gap(curve, j, centre, radius_m)
        if g == 0.0 or (g_above > 0.0 and g < 0.0) or (g_above < 0.0 and g > 0.0):
            return j, _segment_sphere(curve, j, centre, radius_m)
        g_above = g
        skip = int(min(abs(g) / step_m, j)) - 1 if step_m > 0.0 else 0
        j -= 1 + max(skip, 0)
    return -1, np.nan


@njit
def fit_joint(
    curve: np.ndarray, pts: np.ndarray, joint: int, centre: int, radius_m: float, start: float, step_m: float
) -> float:
    """Place ``pts[joint]`` at the first crossing below ``start`` of the sphere of radius ``radius_m`` about
    ``pts[centre]``, moved to exactly that radius (:func:`place_at_distance`); returns the crossing's position
    on the curve, or -1 (``pts`` unchanged) where there is none."""
    c = pts[centre]
    lo, t = crossed_segment(curve, c, radius_m, start, step_m)
    if lo < 0:
        return -1.0
    x = curve[lo, 0] + t * (curve[lo + 1, 0] - curve[lo, 0])
    y = curve[lo, 1] + t * (curve[lo + 1, 1] - curve[lo, 1])
    z = curve[lo, 2] + t * (curve[lo + 1, 2] - curve[lo, 2])
    place_at_distance(c, x, y, z, radius_m, pts[joint])
    return lo + t


@njit
def curve_reach(curve: np.ndarray, centre: np.ndarray, radius_m: float, start: float) -> float:
    """How far (m) the curve's vertices at or below position ``start`` get outside the sphere (centre, radius):
    the largest ``|X_j - centre| - radius``; negative where they all stay inside (the shortfall of a fit that
    finds no crossing)."""
    best = -np.inf
    for j in range(int(np.floor(start)) + 1):
        best = max(best, _gap(curve, j, centre, radius_m))
    return best


@njit
def _gap(curve: np.ndarray, j: int, centre: np.ndarray, radius_m: float) -> float:
    dx, dy, dz = curve[j, 0] - centre[0], curve[j, 1] - centre[1], curve[j, 2] - centre[2]
    return np.sqrt(dx * dx + dy * dy + dz * dz) - radius_m


@njit
def _segment_sphere(curve: np.ndarray, lo: int, c: np.ndarray, r: float) -> float:
    """Parameter t in [0, 1] of a point on the segment from vertex ``lo`` to ``lo + 1`` at distance r from c
    (the root nearest the upper vertex)."""
    d0, d1, d2 = curve[lo + 1, 0] - curve[lo, 0], curve[lo + 1, 1] - curve[lo, 1], curve[lo + 1, 2] - curve[lo, 2]
    f0, f1, f2 = curve[lo, 0] - c[0], curve[lo, 1] - c[1], curve[lo, 2] - c[2]
    qa = d0 * d0 + d1 * d1 + d2 * d2
    qb = 2 * (f0 * d0 + f1 * d1 + f2 * d2)
    qc = f0 * f0 + f1 * f1 + f2 * f2 - r * r
    if qa <= 0:
        return 1.0
    sq = np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))
    r1, r2 = (-qb - sq) / (2 * qa), (-qb + sq) / (2 * qa)
    if -1e-9 <= r2 <= 1 + 1e-9:
        t = r2
    elif -1e-9 <= r1 <= 1 + 1e-9:
        t = r1
    else:
        t = min(max(r2, 0.0), 1.0)
    return min(max(t, 0.0), 1.0)


@njit
def place_at_distance(centre: np.ndarray, x: float, y: float, z: float, radius_m: float, out: np.ndarray) -> None:
    """The point (x, y, z) moved along the ray from ``centre`` (3,) so that it lies exactly ``radius_m`` away,
    into ``out`` (3,)."""
    vx, vy, vz = x - centre[0], y - centre[1], z - centre[2]
    scale = radius_m / np.sqrt(vx * vx + vy * vy + vz * vz)
    out[0] = centre[0] + vx * scale
    out[1] = centre[1] + vy * scale
    out[2] = centre[2] + vz * scale


def at_distance(centre: np.ndarray, point: np.ndarray, radius_m: float) -> np.ndarray:
    """``point`` (3,) moved along the ray from ``centre`` (3,) so that it lies exactly ``radius_m`` away."""
    out = np.empty(3)
    place_at_distance(np.asarray(centre, dtype=float), *(float(v) for v in point), float(radius_m), out)
    return out
