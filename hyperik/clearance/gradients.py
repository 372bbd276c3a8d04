"""The clearance terms of an arm (one link against one obstacle, or a pair of non-adjacent links) and their
joint gradients (m/rad): a term's rates per motion of the link's end points through the chain's point
Jacobians.  Capsules and pairs of links are analytic (:func:`hyperik.clearance.capsules.capsule_terms`);
boxes, cylinders and meshes forward differences of ``FD_STEP_M``, all from 6 arms (:func:`perturbed_arms`:
each link has one even and one odd end), measured by the scene's own formula (meshes without slack, so that
each is the distance to its nearest triangle).  Exact wherever the closest points are unique; at a kink, one
side's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.kinematics.chain import Chain
from hyperik.kinematics.jacobian import point_jacobians

FD_STEP_M = 1e-7  # the end-point step of the forward differences (m)


@dataclass(frozen=True)
class ClearanceTerms:
    """The clearance terms of one arm below a bound: its axis ``points`` (M+1, 3) m with Jacobians
    ``points_jac`` (M+1, 3, n) m/rad; per term, ``values_m`` (T,) m, ``gradient_m_per_rad`` (T, n), ``link``
    (T,) and what it meets, ``other`` (T,): an index into the scene's ``names``, or -1 - i for link i."""

    points: np.ndarray
    points_jac: np.ndarray
    values_m: np.ndarray
    gradient_m_per_rad: np.ndarray
    link: np.ndarray
    other: np.ndarray

    def __post_init__(self) -> None:
        t, n = self.values_m.shape[0], self.points_jac.shape[2]
        if self.gradient_m_per_rad.shape != (t, n) or self.link.shape != (t,) or self.other.shape != (t,):
            raise ValueError("ClearanceTerms: values, gradients, links and others must agree in length")
        if self.points.shape != self.points_jac.shape[:2]:
            raise ValueError("ClearanceTerms: points (M+1, 3) and their Jacobians (M+1, 3, n) must agree")

    @property
    def least_m(self) -> float:
        """The least term (m), +inf where there is none below the bound."""
        return float(self.values_m.min()) if self.values_m.size else float("inf")


def clearance_terms(scene, chain: Chain, q: np.ndarray, below_m: float = np.inf) -> ClearanceTerms:
    """The clearance terms of the arm at joints ``q`` (n,) rad below ``below_m`` (m), with their joint
    gradients, measured by ``scene`` (any scene with ``clearance_terms``)."""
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
    of :func:`perturbed_arms` and the point Jacobians ``jac`` (M+1, 3, n)."""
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
