"""The clearance terms of an arm and their joint gradients (m/rad): what a step in joint space does to each
distance.  A term is one link against one obstacle, or one pair of non-adjacent links; the least clearance is
the least term.  A gradient is the term's rate per motion of the link's two end points applied through the
chain's point Jacobians (:mod:`hyperik.kinematics.jacobian`):

- capsule obstacles (truss struts, spheres) and pairs of links: analytic
  (:func:`hyperik.clearance.capsules.capsule_terms`);
- boxes, cylinders and meshes: forward differences of ``FD_STEP_M``, all from 6 arms besides the arm itself
  (:func:`perturbed_arms`: the even points moved along x, y or z in three, the odd points in the other three;
  each link has one even and one odd end), measured by the scene's own clearance of each link and obstacle,
  mesh distances exactly (no slack), so that each is the distance to its nearest triangle.

Exact (to the differences' rounding) wherever the closest points are unique; at a kink, one side's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.kinematics.chain import Chain
from hyperik.kinematics.jacobian import point_jacobians

FD_STEP_M = 1e-7  # the end-point step of the forward differences (m)


@dataclass(frozen=True)
class ClearanceTerms:
    """The clearance terms of one arm below a bound: the arm's axis ``points`` (M+1, 3) m and their Jacobians
    ``points_jac`` (M+1, 3, n) m/rad; for each of T terms its value ``values_m`` (T,) m, its gradient
    ``gradient_m_per_rad`` (T, n), its ``link`` (T,) (0-based) and what that link meets, ``other`` (T,): an index
    into the scene's ``names`` (an obstacle), or -1 - i for link i (a pair of links)."""

    points: np.ndarray
    points_jac: np.ndarray
    values_m: np.ndarray
    gradient_m_per_rad: np.ndarray
    link: np.ndarray
    other: np.ndarray

    @property
    def least_m(self) -> float:
        """The least term (m), +inf where there is none below the bound."""
        return float(self.values_m.min()) if self.values_m.size else float("inf")


def clearance_terms(scene, chain: Chain, q: np.ndarray, below_m: float = np.inf) -> ClearanceTerms:
    """The clearance terms of the arm at joints ``q`` (n,) rad that lie below ``below_m`` (m), with their joint
    gradients, measured by ``scene`` (a :class:`hyperik.clearance.collision.CollisionScene`, or any scene with its
    ``clearance_terms``)."""
    points, jac = point_jacobians(chain, q)
    values, gradients, link, other = scene.clearance_terms(points, jac, float(below_m))
    return ClearanceTerms(points, jac, values, gradients, link, other)


def perturbed_arms(points: np.ndarray, step_m: float = FD_STEP_M) -> np.ndarray:
    """(7, M+1, 3): the arm ``points`` (M+1, 3), then the arm with its even points (0, 2, ..) moved by
    ``step_m`` along x, y, z, then with its odd points moved the same way."""
    arms = np.repeat(points[None], 7, axis=0)
    for parity in (0, 1):
        for axis in range(3):
            arms[1 + 3 * parity + axis, parity::2, axis] += step_m
    return arms


def end_point_gradients(
    values: np.ndarray, link: np.ndarray, other: np.ndarray, jac: np.ndarray, step_m: float = FD_STEP_M
) -> np.ndarray:
    """The joint gradients (T, n) of the terms ``values[0, link, other]`` from their values (7, M, K) on the arms
    of :func:`perturbed_arms` (forward differences per end point) and the point Jacobians ``jac``
    (M+1, 3, n)."""
    base = values[0, link, other]
    rows = np.zeros((link.size, jac.shape[2]))
    for end in (0, 1):  # the link's first end point (index link), then its second (link + 1)
        point = link + end
        parity = point % 2
        rates = np.stack(
            [(values[1 + 3 * parity + axis, link, other] - base) / step_m for axis in range(3)], axis=1
        )  # (T, 3)
        rows += np.einsum("ta,tan->tn", rates, jac[point])
    return rows
