"""Placing joints on the backbone polyline (paper sections 4.3.2 and 4.4.1, eqs. 6-7 and 12-13): where the
polyline, scanned towards s = 0, first crosses a sphere about a centre, exactly on the crossed segment (a
quadratic), then projected onto the radius to the last bit."""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit


def first_crossing_below(
    curve: np.ndarray, centre: np.ndarray, radius_m: float, start: float
) -> tuple[np.ndarray, float] | None:
    """(point (3,), position) of the first crossing below ``start`` of the sphere by ``curve``, or None."""
    curve = np.ascontiguousarray(curve, dtype=float)
    lo, t = crossed_segment(curve, np.asarray(centre, dtype=float), float(radius_m), float(start), longest_segment(curve))
    return None if lo < 0 else (curve[lo] + t * (curve[lo + 1] - curve[lo]), lo + t)


@njit
def longest_segment(curve: np.ndarray) -> float:
    """The longest segment (m) of ``curve`` (K+1, 3), with a margin for rounding: the bound to skip by."""
    longest = 0.0
    for j in range(curve.shape[0] - 1):
        dx, dy, dz = curve[j + 1, 0] - curve[j, 0], curve[j + 1, 1] - curve[j, 1], curve[j + 1, 2] - curve[j, 2]
        longest = max(longest, np.sqrt(dx * dx + dy * dy + dz * dz))
    return longest * (1 + 1e-9)


@njit
def crossed_segment(
    curve: np.ndarray, centre: np.ndarray, radius_m: float, start: float, step_m: float
) -> tuple[int, float]:
    """The first crossing below ``start`` of the sphere (``centre``, ``radius_m``) by ``curve`` (K+1, 3):
    (the segment's lower vertex or -1, the parameter t in [0, 1] on it).

    The sign of ``g_j = |X_j - centre| - radius`` is followed down from vertex ``floor(start)``: the first
    opposite sign, or an exact zero below the top.  g changes by at most ``step_m`` a segment, so the vertices
    within ``|g_j| / step_m - 1`` below j keep its sign and are skipped: the crossing a full scan finds.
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
    """Place ``pts[joint]`` at the first crossing below ``start`` of the sphere of ``radius_m`` about
    ``pts[centre]``, at exactly that radius; its curve position, or -1 (``pts`` unchanged) for none."""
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
    """The largest ``|X_j - centre| - radius`` (m) of the vertices at or below ``start``; negative where all
    lie inside (the shortfall of a fit that finds no crossing)."""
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
    """t in [0, 1] on the segment from vertex ``lo`` at distance r from c (the root nearest ``lo + 1``)."""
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
    """The point (x, y, z) moved along the ray from ``centre`` (3,) to exactly ``radius_m``, into ``out``."""
    vx, vy, vz = x - centre[0], y - centre[1], z - centre[2]
    scale = radius_m / np.sqrt(vx * vx + vy * vy + vz * vz)
    out[0] = centre[0] + vx * scale
    out[1] = centre[1] + vy * scale
    out[2] = centre[2] + vz * scale


def at_distance(centre: np.ndarray, point: np.ndarray, radius_m: float) -> np.ndarray:
    """``point`` (3,) moved along the ray from ``centre`` (3,) to exactly ``radius_m``."""
    out = np.empty(3)
    place_at_distance(np.asarray(centre, dtype=float), *(float(v) for v in point), float(radius_m), out)
    return out
