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
    x0, x1, x2, fallback = _reference_direction(*(np.asarray(p, dtype=float) for p in (p_a, p_b, p_u1)))
    return np.array([x0, x1, x2]), fallback


@njit
def _norm(v: np.ndarray) -> float:
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@njit
def _reference_direction(p_a: np.ndarray, p_b: np.ndarray, p_u1: np.ndarray) -> tuple[float, float, float, bool]:
    """The reference direction x as three numbers, and whether the fallback plane was used; allocates nothing."""
    c0, c1, c2 = p_b[0] - p_a[0], p_b[1] - p_a[1], p_b[2] - p_a[2]
    chord = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    h0, h1, h2 = c0 / chord, c1 / chord, c2 / chord
    w0 = 0.5 * (p_a[0] + p_b[0]) - p_u1[0]
    w1 = 0.5 * (p_a[1] + p_b[1]) - p_u1[1]
    w2 = 0.5 * (p_a[2] + p_b[2]) - p_u1[2]
    along = w0 * h0 + w1 * h1 + w2 * h2
    e0, e1, e2 = w0 - along * h0, w1 - along * h1, w2 - along * h2
    scale = max(chord, np.sqrt(w0 * w0 + w1 * w1 + w2 * w2), 1.0)
    norm = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if norm > COLLINEAR_TOL * scale:
        return e0 / norm, e1 / norm, e2 / norm, False
    for i in range(2):
        a0, a1, a2 = (0.0, 0.0, 1.0) if i == 0 else (1.0, 0.0, 0.0)
        along = a0 * h0 + a1 * h1 + a2 * h2
        e0, e1, e2 = a0 - along * h0, a1 - along * h1, a2 - along * h2
        norm = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        if norm > 1e-6:
            return e0 / norm, e1 / norm, e2 / norm, True
    return e0, e1, e2, True  # unreachable: a chord cannot be parallel to both Z0 and X0


@njit
def circle_frame(p_a: np.ndarray, p_b: np.ndarray, p_u1: np.ndarray) -> tuple:
    """The circle of the joint between ``p_a`` and ``p_b`` (3,): its centre (3 numbers), the half chord (m),
    and its frame z (towards ``p_a``), x (the reference direction), y = z x x, each three numbers."""
    m0, m1, m2 = 0.5 * (p_a[0] + p_b[0]), 0.5 * (p_a[1] + p_b[1]), 0.5 * (p_a[2] + p_b[2])
    d0, d1, d2 = p_b[0] - p_a[0], p_b[1] - p_a[1], p_b[2] - p_a[2]
    half = 0.5 * np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    z0, z1, z2 = (p_a[0] - m0) / half, (p_a[1] - m1) / half, (p_a[2] - m2) / half
    x0, x1, x2, _ = _reference_direction(p_a, p_b, p_u1)
    y0, y1, y2 = z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0
    return (m0, m1, m2), half, (z0, z1, z2), (x0, x1, x2), (y0, y1, y2)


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
    out = np.empty(3)
    _arm_joint_into(p_a, p_b, psi_rad, link_length_m, p_u1, out)
    return out


@njit
def _arm_joint_into(
    p_a: np.ndarray, p_b: np.ndarray, psi_rad: float, link_length_m: float, p_u1: np.ndarray, out: np.ndarray
) -> None:
    mid, half, _, x, y = circle_frame(p_a, p_b, p_u1)
    radius = np.sqrt(max(link_length_m**2 - half**2, 0.0))
    c, s = np.cos(psi_rad), np.sin(psi_rad)
    out[0] = mid[0] + radius * (c * x[0] + s * y[0])
    out[1] = mid[1] + radius * (c * x[1] + s * y[1])
    out[2] = mid[2] + radius * (c * x[2] + s * y[2])


@njit
def place_arm_joints(points: np.ndarray, psi_rad: np.ndarray, link_length_m: float) -> None:
    """Put the arm-angle joints U2, U4, ... (positions 1, 3, ..., 2G-1) of ``points`` (M+1, 3) in place."""
    for g in range(psi_rad.shape[0]):
        _arm_joint_into(points[2 * g], points[2 * g + 2], psi_rad[g], link_length_m, points[0], points[2 * g + 1])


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
    mid, _, _, x, y = circle_frame(p_a, p_b, p_u1)
    v0, v1, v2 = p_joint[0] - mid[0], p_joint[1] - mid[1], p_joint[2] - mid[2]
    return np.arctan2(v0 * y[0] + v1 * y[1] + v2 * y[2], v0 * x[0] + v1 * x[1] + v2 * x[2])
