"""Even (arm-angle) joints placed between two fitted joints (paper section 4.4.2, eqs. 15-22).

The joint lies on the circle of points at distance L from both neighbours P_a (base side) and P_b (tip side):
centre O, their midpoint, radius R = sqrt(L^2 - (rho/2)^2).  Frame of the circle: z = unit(P_a - O) (towards
the base-side neighbour), x = the in-plane direction of the reference plane, perpendicular to the chord,
pointing AWAY from U1 (the base origin); y = z cross x.  The joint is ``O + R (cos psi x + sin psi y)``: psi = 0
is the reference-plane point on the far side from U1, psi = pi the one towards it, and positive psi turns
right-handedly about z.

Reference plane: through U1, P_a and P_b (eq. 15, with its (y - y1), (z - z1) typo corrected).  Where the three
are collinear (always for the first group, whose P_a is U1) the plane through the chord that contains the base
Z0 direction is used, x being the part of +Z0 perpendicular to the chord; where the chord is along Z0, +X0.
"""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit

COLLINEAR_TOL = 1e-9


def reference_direction(p_a: np.ndarray, p_b: np.ndarray, p_u1: np.ndarray) -> tuple[np.ndarray, bool]:
    """The unit in-plane direction x (3,) of the reference plane, and whether the fallback plane was used."""
    return _reference_direction(*(np.asarray(p, dtype=float) for p in (p_a, p_b, p_u1)))


@njit
def _norm(v: np.ndarray) -> float:
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@njit
def _dot(u: np.ndarray, v: np.ndarray) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@njit
def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])


@njit
def _reference_direction(p_a: np.ndarray, p_b: np.ndarray, p_u1: np.ndarray) -> tuple[np.ndarray, bool]:
    chord = p_b - p_a
    c_hat = chord / _norm(chord)
    mid = 0.5 * (p_a + p_b)
    away = mid - p_u1
    perp = away - _dot(away, c_hat) * c_hat
    scale = max(_norm(chord), _norm(away), 1.0)
    if _norm(perp) > COLLINEAR_TOL * scale:
        return perp / _norm(perp), False
    for i in range(2):
        axis = np.array([0.0, 0.0, 1.0]) if i == 0 else np.array([1.0, 0.0, 0.0])
        perp = axis - _dot(axis, c_hat) * c_hat
        if _norm(perp) > 1e-6:
            return perp / _norm(perp), True
    return perp, True  # unreachable: a chord cannot be parallel to both Z0 and X0


def place_arm_joint(
    p_a: np.ndarray, p_b: np.ndarray, psi_rad: float, link_length_m: float, p_u1: np.ndarray
) -> np.ndarray:
    """Position (3,) of the joint at distance L from ``p_a`` and ``p_b`` selected by the arm angle ``psi_rad``.

    Requires 0 < |p_b - p_a| <= 2 L; the point is exact: both distances equal L to rounding.
    """
    return arm_joint(
        np.asarray(p_a, dtype=float), np.asarray(p_b, dtype=float), float(psi_rad), float(link_length_m),
        np.asarray(p_u1, dtype=float),
    )


@njit
def arm_joint(p_a: np.ndarray, p_b: np.ndarray, psi_rad: float, link_length_m: float, p_u1: np.ndarray) -> np.ndarray:
    """:func:`place_arm_joint`, compiled (float arrays (3,))."""
    mid = 0.5 * (p_a + p_b)
    half = 0.5 * _norm(p_b - p_a)
    radius = np.sqrt(max(link_length_m**2 - half**2, 0.0))
    z = (p_a - mid) / half
    x, _ = _reference_direction(p_a, p_b, p_u1)
    y = _cross(z, x)
    return mid + radius * (np.cos(psi_rad) * x + np.sin(psi_rad) * y)


@njit
def place_arm_joints(points: np.ndarray, psi_rad: np.ndarray, link_length_m: float) -> None:
    """Put the arm-angle joints U2, U4, ... (positions 1, 3, ..., 2G-1) of ``points`` (M+1, 3) in place."""
    for g in range(psi_rad.shape[0]):
        points[2 * g + 1] = arm_joint(points[2 * g], points[2 * g + 2], psi_rad[g], link_length_m, points[0])


def arm_angles_of_points(points: np.ndarray, n_groups: int, top: int, link_length_m: float) -> np.ndarray:
    """psi_1..psi_G (G,) rad measured on an arm's joint positions (M+1, 3) m."""
    psi = np.full(n_groups, np.nan)
    return group_parameters(np.ascontiguousarray(points, dtype=float), psi, top, link_length_m)[0][:n_groups]


@njit
def group_parameters(
    points: np.ndarray, psi_rad: np.ndarray, top: int, link_length_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The measured (psi (G+1,) rad, rho (G+1,) in L) of a solved arm's joint positions ``points`` (M+1, 3) m:
    the G set groups' arm angles ``psi_rad`` (G,) as given (measured where a value is NaN) and their chords
    |U_{2g-1} U_{2g+1}| / L, then the tail group from the last backbone-fitted odd joint (position ``top``) two
    links up the chain, its psi NaN where that chord vanishes and both NaN where the chain has no such tail."""
    g = psi_rad.shape[0]
    psi_all = np.full(g + 1, np.nan)
    rho = np.full(g + 1, np.nan)
    for i in range(g):
        rho[i] = _norm(points[2 * i + 2] - points[2 * i]) / link_length_m
        given = psi_rad[i]
        psi_all[i] = given if np.isfinite(given) else _arm_angle(points[2 * i], points[2 * i + 2], points[2 * i + 1], points[0])
    if top + 2 < points.shape[0]:
        rho[g] = _norm(points[top + 2] - points[top]) / link_length_m
        if rho[g] > 1e-9:
            psi_all[g] = _arm_angle(points[top], points[top + 2], points[top + 1], points[0])
    return psi_all, rho


def arm_angle_of(p_a: np.ndarray, p_b: np.ndarray, p_joint: np.ndarray, p_u1: np.ndarray) -> float:
    """The arm angle (rad, in (-pi, pi]) of a joint position between ``p_a`` and ``p_b``: the inverse of
    :func:`place_arm_joint`."""
    return _arm_angle(*(np.asarray(p, dtype=float) for p in (p_a, p_b, p_joint, p_u1)))


@njit
def _arm_angle(p_a: np.ndarray, p_b: np.ndarray, p_joint: np.ndarray, p_u1: np.ndarray) -> float:
    mid = 0.5 * (p_a + p_b)
    z = (p_a - mid) / _norm(p_a - mid)
    x, _ = _reference_direction(p_a, p_b, p_u1)
    y = _cross(z, x)
    v = p_joint - mid
    return np.arctan2(_dot(v, y), _dot(v, x))
