"""Even (arm-angle) joints placed between two fitted joints (paper section 4.4.2, eqs. 15-22).

The joint lies on the circle at distance L from both neighbours P_a (base side) and P_b (tip side): centre
O their midpoint, radius sqrt(L^2 - (rho/2)^2), frame z = unit(P_a - O), x in the reference plane across the
chord pointing AWAY from U1, y = z x x; the joint is ``O + R (cos psi x + sin psi y)``.  The reference plane
passes through U1, P_a and P_b (eq. 15, its typo corrected); where they are collinear (always for the first
group), the plane through the chord and +Z0 (+X0 where the chord is along Z0).
"""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit

COLLINEAR_TOL = 1e-9


def reference_direction(p_a: np.ndarray, p_b: np.ndarray, p_u1: np.ndarray) -> tuple[np.ndarray, bool]:
    """The unit direction x (3,) of the reference plane, and whether the fallback plane was used."""
    x0, x1, x2, fallback = _reference_direction(*(np.asarray(p, dtype=float) for p in (p_a, p_b, p_u1)))
    return np.array([x0, x1, x2]), fallback


@njit
def _norm(v: np.ndarray) -> float:
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@njit
def _reference_direction(p_a: np.ndarray, p_b: np.ndarray, p_u1: np.ndarray) -> tuple[float, float, float, bool]:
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
    """The circle between ``p_a`` and ``p_b`` (3,): centre, half chord (m), frame z, x, y (each 3 numbers)."""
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
    """The joint (3,) at distance L from ``p_a`` and ``p_b`` (0 < |p_b - p_a| <= 2 L) at arm angle psi."""
    out = np.empty(3)
    a, b, u1 = (np.asarray(p, dtype=float) for p in (p_a, p_b, p_u1))
    _arm_joint_into(a, b, float(psi_rad), float(link_length_m), u1, out)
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
    """Place the arm-angle joints (positions 1, 3, ..., 2G-1) of ``points`` (M+1, 3) m in place."""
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
    """(psi (G+1,) rad, rho (G+1,) in L) of an arm's joints ``points`` (M+1, 3) m: the G groups' ``psi_rad``
    (G,) as given (measured where NaN) and chords, then the tail group from position ``top`` two links up (NaN
    where there is none; its psi NaN where its chord vanishes)."""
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
    """The arm angle (rad, in (-pi, pi]) of ``p_joint``: the inverse of :func:`place_arm_joint`."""
    return _arm_angle(*(np.asarray(p, dtype=float) for p in (p_a, p_b, p_joint, p_u1)))


@njit
def _arm_angle(p_a: np.ndarray, p_b: np.ndarray, p_joint: np.ndarray, p_u1: np.ndarray) -> float:
    mid, _, _, x, y = circle_frame(p_a, p_b, p_u1)
    v0, v1, v2 = p_joint[0] - mid[0], p_joint[1] - mid[1], p_joint[2] - mid[2]
    return np.arctan2(v0 * y[0] + v1 * y[1] + v2 * y[2], v0 * x[0] + v1 * x[1] + v2 * x[2])
