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
    found, point, pos = crossing_below(
        np.ascontiguousarray(curve, dtype=float), np.asarray(centre, dtype=float), float(radius_m), float(start)
    )
    return (point, pos) if found else None


@njit
def crossing_below(
    curve: np.ndarray, centre: np.ndarray, radius_m: float, start: float
) -> tuple[bool, np.ndarray, float]:
    """:func:`first_crossing_below`, compiled: (found, point (3,) or NaN, position or NaN).

    The sign of ``g_j = |X_j - centre| - radius`` is followed from the top vertex ``floor(start)`` down; the
    crossing is the first vertex pair of opposite signs, or an exact zero below the top vertex (the top vertex
    may itself sit on the sphere).
    """
    point = np.full(3, np.nan)
    j0 = int(np.floor(start))
    if j0 < 1:
        return False, point, np.nan
    g_above = _gap(curve, j0, centre, radius_m)
    hi = -1
    for j in range(j0 - 1, -1, -1):
        g = _gap(curve, j, centre, radius_m)
        if g == 0.0 or (g_above > 0.0 and g < 0.0) or (g_above < 0.0 and g > 0.0):
            hi = j + 1
            break
        g_above = g
    if hi < 0:
        return False, point, np.nan
    lo = hi - 1
    t = _segment_sphere(curve[lo], curve[hi], centre, radius_m)
    for k in range(3):
        point[k] = curve[lo, k] + t * (curve[hi, k] - curve[lo, k])
    return True, point, lo + t


@njit
def _gap(curve: np.ndarray, j: int, centre: np.ndarray, radius_m: float) -> float:
    dx, dy, dz = curve[j, 0] - centre[0], curve[j, 1] - centre[1], curve[j, 2] - centre[2]
    return np.sqrt(dx * dx + dy * dy + dz * dz) - radius_m


@njit
def _segment_sphere(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float) -> float:
    """Parameter t in [0, 1] of a point on segment a-b at distance r from c (the root nearest b)."""
    d = b - a
    f = a - c
    qa = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    qb = 2 * (f[0] * d[0] + f[1] * d[1] + f[2] * d[2])
    qc = f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - r * r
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
def place_at_distance(centre: np.ndarray, point: np.ndarray, radius_m: float) -> np.ndarray:
    """:func:`at_distance`, compiled: centre (3,), point (3,), both float arrays."""
    v = point - centre
    return centre + v * (radius_m / np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))


def at_distance(centre: np.ndarray, point: np.ndarray, radius_m: float) -> np.ndarray:
    """``point`` moved along the ray from ``centre`` so that it lies exactly ``radius_m`` away."""
    return place_at_distance(np.asarray(centre, dtype=float), np.asarray(point, dtype=float), float(radius_m))
