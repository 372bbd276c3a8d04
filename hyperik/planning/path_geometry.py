"""The tool's Cartesian path between nodes: straight segments or a circle arc, deviations from it, and targets
interpolated along it.  Pure numpy; metres and radians."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.errors import InvalidInputError


@dataclass(frozen=True)
class Circle:
    """A circle: ``centre_m`` (3,), unit ``normal`` (3,), ``radius_m``."""

    centre_m: np.ndarray
    normal: np.ndarray
    radius_m: float


def circle_through(p: np.ndarray) -> Circle:
    """The circle through points ``p`` (W, 3), W >= 3, taken from the first, middle and last point."""
    if p.shape[0] < 3:
        raise InvalidInputError("a circle needs at least three nodes")
    a, b, c = p[0], p[p.shape[0] // 2], p[-1]
    ab, ac = b - a, c - a
    n = np.cross(ab, ac)
    nn = n @ n
    if nn < 1e-24:
        raise InvalidInputError("the circle's nodes are collinear")
    centre = a + (np.cross(n, ab) * (ac @ ac) + np.cross(ac, n) * (ab @ ab)) / (2 * nn)
    return Circle(centre, n / np.sqrt(nn), float(np.linalg.norm(a - centre)))


def distance_to_segment(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (K,) of points ``x`` (K, 3) from the segment a-b."""
    d = b - a
    dd = d @ d
    t = np.zeros(x.shape[0]) if dd == 0 else np.clip((x - a) @ d / dd, 0.0, 1.0)
    return np.linalg.norm(x - (a + t[:, None] * d), axis=1)


def _arc(circle: Circle, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The in-plane axes (3,) of ``circle`` from its centre towards a, and the angle (rad) of the arc a-b."""
    e1 = (a - circle.centre_m) / np.linalg.norm(a - circle.centre_m)
    e2 = np.cross(circle.normal, e1)
    return e1, e2, np.arctan2((b - circle.centre_m) @ e2, (b - circle.centre_m) @ e1)


def distance_to_arc(x: np.ndarray, circle: Circle, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (K,) of points ``x`` (K, 3) from the arc of ``circle`` from a to b (the shorter way round)."""
    c = circle.centre_m
    e1, e2, end = _arc(circle, a, b)
    ang = np.clip(np.arctan2((x - c) @ e2, (x - c) @ e1), min(0.0, end), max(0.0, end))
    nearest = c + circle.radius_m * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
    return np.linalg.norm(x - nearest, axis=1)


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angles (rad) between directions (..., 3)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def slerp(k0: np.ndarray, k1: np.ndarray, u: float) -> np.ndarray:
    """Unit vector a fraction ``u`` of the way from unit ``k0`` to unit ``k1`` along the great circle."""
    dot = float(np.clip(k0 @ k1, -1.0, 1.0))
    omega = np.arccos(dot)
    if omega < 1e-9:
        v = (1 - u) * k0 + u * k1
    elif np.pi - omega < 1e-9:
        raise InvalidInputError("cannot interpolate between opposite tool directions")
    else:
        v = (np.sin((1 - u) * omega) * k0 + np.sin(u * omega) * k1) / np.sin(omega)
    return v / np.linalg.norm(v)


def point_between(a: np.ndarray, b: np.ndarray, u: float, circle: Circle | None = None) -> np.ndarray:
    """The point a fraction ``u`` of the way from a to b: along the straight segment, or along the arc."""
    if circle is None:
        return (1 - u) * a + u * b
    e1, e2, end = _arc(circle, a, b)
    return circle.centre_m + circle.radius_m * (np.cos(u * end) * e1 + np.sin(u * end) * e2)
