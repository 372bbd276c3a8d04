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

COLLINEAR_TOL = 1e-9


def reference_direction(p_a: np.ndarray, p_b: np.ndarray, p_u1: np.ndarray) -> tuple[np.ndarray, bool]:
    """The unit in-plane direction x (3,) of the reference plane, and whether the fallback plane was used."""
    chord = p_b - p_a
    c_hat = chord / np.linalg.norm(chord)
    mid = 0.5 * (p_a + p_b)
    away = mid - p_u1
    perp = away - (away @ c_hat) * c_hat
    scale = max(np.linalg.norm(chord), np.linalg.norm(away), 1.0)
    if np.linalg.norm(perp) > COLLINEAR_TOL * scale:
        return perp / np.linalg.norm(perp), False
    for axis in (np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])):
        perp = axis - (axis @ c_hat) * c_hat
        if np.linalg.norm(perp) > 1e-6:
            return perp / np.linalg.norm(perp), True
    raise AssertionError("unreachable: a chord cannot be parallel to both Z0 and X0")


def place_arm_joint(
    p_a: np.ndarray, p_b: np.ndarray, psi_rad: float, link_length_m: float, p_u1: np.ndarray
) -> np.ndarray:
    """Position (3,) of the joint at distance L from ``p_a`` and ``p_b`` selected by the arm angle ``psi_rad``.

    Requires 0 < |p_b - p_a| <= 2 L; the point is exact: both distances equal L to rounding.
    """
    mid = 0.5 * (p_a + p_b)
    half = 0.5 * np.linalg.norm(p_b - p_a)
    radius = np.sqrt(max(link_length_m**2 - half**2, 0.0))
    z = (p_a - mid) / half
    x, _ = reference_direction(p_a, p_b, p_u1)
    y = np.cross(z, x)
    return mid + radius * (np.cos(psi_rad) * x + np.sin(psi_rad) * y)


def arm_angle_of(p_a: np.ndarray, p_b: np.ndarray, p_joint: np.ndarray, p_u1: np.ndarray) -> float:
    """The arm angle (rad, in (-pi, pi]) of a joint position between ``p_a`` and ``p_b``: the inverse of
    :func:`place_arm_joint`."""
    mid = 0.5 * (p_a + p_b)
    z = (p_a - mid) / np.linalg.norm(p_a - mid)
    x, _ = reference_direction(p_a, p_b, p_u1)
    y = np.cross(z, x)
    v = p_joint - mid
    return float(np.arctan2(v @ y, v @ x))
